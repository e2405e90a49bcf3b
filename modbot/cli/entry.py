"""The `modbot` console script and `python -m modbot`: SIGTERM ends modbot like Ctrl-C from
the first instruction on, before the command line (and what it loads) is imported, so a
signal in the first moments is exit 130 with one line, never a silent exit 143."""

from __future__ import annotations

import signal
import sys
from typing import NoReturn

from modbot.simulation.interrupts import interrupt


def run() -> NoReturn:
    """Install the handler, then load and run the command line."""
    signal.signal(signal.SIGTERM, interrupt)
    try:
        from modbot.cli.main import main
    except KeyboardInterrupt:  # a signal while the command line was still loading: nothing was made yet
        print("modbot: interrupted", file=sys.stderr)
        sys.exit(130)
    sys.exit(main())
