"""``python -m phevsim.cli``: the command line."""
from .main import main

main()
