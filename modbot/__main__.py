"""`python -m modbot`."""

from modbot.cli.entry import run

run()
