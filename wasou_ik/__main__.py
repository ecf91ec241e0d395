"""``python -m wasou_ik`` runs the command line (see :func:`wasou_ik.cli.console`)."""

from .cli import console

console()
