"""``python -m egbench.cli`` runs the command line."""

from egbench.cli import main

main()
