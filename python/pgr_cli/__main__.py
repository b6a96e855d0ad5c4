"""``python -m pgr_cli`` = ``pgr``."""

from .cli import main

main()
