"""Template of the exported Robotarium ``main.py`` (read as text, never imported)."""
