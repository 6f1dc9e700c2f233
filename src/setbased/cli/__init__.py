"""Command-line interface (argument parsing, logging, progress bars)."""

__all__: list[str] = []
