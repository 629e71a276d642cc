"""User-facing errors: the CLI prints them as one line, never a traceback."""


class SimgraspError(Exception):
    """An error caused by bad input (a file, an argument, a checkpoint), reported in one line."""
