"""The command line: the typer app, option parsing, progress display."""
