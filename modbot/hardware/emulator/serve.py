"""Run an emulated bus on a pty until interrupted (shared by `python -m` and `modbot emulator`)."""

from __future__ import annotations

import signal
import sys
import threading
from typing import TextIO

from modbot.errors import ModbotError
from modbot.hardware.control_tables import get_model
from modbot.hardware.emulator.bus import EmulatedBus
from modbot.hardware.emulator.pty_server import PtyEmulator


def parse_ids(text: str) -> list[int]:
    """'1,2,5-7' -> [1, 2, 5, 6, 7]; ModbotError on anything else or IDs outside 0..253."""
    ids: list[int] = []
    try:
        for part in text.split(","):
            part = part.strip()
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                ids.extend(range(lo, hi + 1))
            elif part:
                ids.append(int(part))
    except ValueError:
        raise ModbotError(f"bad ID list {text!r}: use e.g. 1,2,3 or 1-12") from None
    bad = [i for i in ids if not 0 <= i <= 253]
    if not ids or bad or len(set(ids)) != len(ids):
        raise ModbotError(f"bad ID list {text!r}: IDs must be distinct and in 0..253")
    return ids


def serve(ids: list[int], model: str, out: TextIO = sys.stdout) -> int:
    """Print the pty path, serve until SIGINT/SIGTERM, then print the final torque states."""
    try:
        spec = get_model(model)
    except KeyError as exc:
        raise ModbotError(str(exc.args[0])) from None
    bus = EmulatedBus.with_ids(ids, spec)
    done = threading.Event()
    old = signal.signal(signal.SIGTERM, lambda *_: done.set())
    with PtyEmulator(bus) as emulator:
        print(emulator.port, file=out, flush=True)
        print(
            f"emulating {len(ids)} x {spec.name} (protocol {spec.protocol}.0, IDs "
            f"{','.join(map(str, ids))}) on {emulator.port}; Ctrl-C to stop",
            file=sys.stderr,
            flush=True,
        )
        try:
            while not done.wait(0.2):
                pass
        except KeyboardInterrupt:
            pass
        finally:
            signal.signal(signal.SIGTERM, old)
    torque = ", ".join(f"{i}:{'on' if on else 'off'}" for i, on in bus.torque_states().items())
    print(f"stopped; torque {torque}", file=sys.stderr, flush=True)
    return 0
