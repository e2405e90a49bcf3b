"""The USB adapter's latency timer, read where Linux exposes it (FTDI chips: U2D2, USB2Dynamixel).

An FTDI chip holds received bytes until its buffer fills or its latency timer expires (16 ms
at factory settings), so every status packet can wait that long. Linux shows the timer in
sysfs; modbot reads it to plan the bus budget with the real value and to tell a user whose
hardware config claims another.
"""

from __future__ import annotations

import os
from pathlib import Path

SYSFS = Path("/sys/bus/usb-serial/devices")


def latency_timer_file(port: str, sysfs: Path = SYSFS) -> Path:
    """Where the latency timer of the adapter behind `port` lives (links are followed)."""
    return sysfs / Path(os.path.realpath(port)).name / "latency_timer"


def read_latency_timer(port: str, sysfs: Path = SYSFS) -> int | None:
    """The adapter's latency timer in ms, or None when the port has none (a pty, not Linux)."""
    try:
        return int(latency_timer_file(port, sysfs).read_text().strip())
    except (OSError, ValueError):
        return None
