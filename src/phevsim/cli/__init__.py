"""The command line, one module per command group (``phevsim --help`` lists them); ``main`` is the entry point."""
from .main import app, main

__all__ = ["app", "main"]
