"""Command-line interface (argument parsing, logging, progress bars)."""
