"""`python -m modbot`: SIGTERM ends modbot like Ctrl-C from here on, before any import."""

import signal
import sys

from modbot.simulation.interrupts import interrupt

signal.signal(signal.SIGTERM, interrupt)
try:
    from modbot.cli.main import main
except KeyboardInterrupt:  # a signal while the command line was still loading: nothing was made yet
    print("modbot: interrupted", file=sys.stderr)
    sys.exit(130)

sys.exit(main())
