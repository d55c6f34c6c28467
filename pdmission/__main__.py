"""``python -m pdmission``: the same command line as ``pdmission``."""

from .cli import main

main()
