"""Achieved control rate and period jitter driving 10 emulated servos on a pty.

The emulator runs in its own process (`python -m modbot.hardware.emulator`) so the bus is a
real pty between two programs, as with a U2D2. Each tick is what playback does: one SYNC_WRITE
of goals, bus.advance(period), then reading the state (protocol 1.0: one read per servo;
protocol 2.0: one SYNC_READ). "max" is the rate with no pacing: the bus's own throughput.

    python benchmarks/control_loop.py [--seconds 3]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

import numpy as np

from modbot.hardware.channels import ServoChannel
from modbot.hardware.control_tables import get_model
from modbot.hardware.dynamixel_bus import DynamixelBus

IDS = list(range(1, 11))


class _NoPacing:
    """Pacer stand-in for the 'as fast as the bus allows' run (advance does not sleep)."""

    elapsed = 0.0

    def reset(self) -> None: ...

    def advance(self, dt: float) -> float:
        return 0.0


def run(model: str, rate: float | None, seconds: float) -> dict[str, float]:
    emulator = subprocess.Popen(
        [sys.executable, "-m", "modbot.hardware.emulator", "--ids", "1-10", "--model", model],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        assert emulator.stdout is not None
        port = emulator.stdout.readline().strip()
        channels = [ServoChannel(i, get_model(model)) for i in IDS]
        bus = DynamixelBus(port, channels, latency_ms=3.0, pacer=_NoPacing() if rate is None else None)  # type: ignore[arg-type]
        period = 1.0 / rate if rate else 0.0
        stamps = []
        with bus:
            bus.verify()
            bus.enable_torque()
            t_end = time.monotonic() + seconds
            k = 0
            while time.monotonic() < t_end:
                bus.write_goals(np.full(len(IDS), 0.3 * np.sin(0.05 * k)))
                bus.advance(period)
                bus.read_state()
                stamps.append(time.monotonic())
                k += 1
        periods = np.diff(stamps) * 1000.0
        return {
            "ticks": len(stamps),
            "rate": 1000.0 / periods.mean(),
            "p50": float(np.percentile(periods, 50)),
            "p99": float(np.percentile(periods, 99)),
            "max": float(periods.max()),
        }
    finally:
        emulator.terminate()
        emulator.wait(timeout=5)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0)
    args = parser.parse_args()
    print(f"{'model':<11} {'target':>7} {'ticks':>6} {'achieved Hz':>11} {'p50 ms':>7} {'p99 ms':>7} {'max ms':>7}")
    for model in ("AX-18A", "XL430-W250"):
        for rate in (50.0, None):
            r = run(model, rate, args.seconds)
            target = f"{rate:.0f} Hz" if rate else "max"
            print(
                f"{model:<11} {target:>7} {r['ticks']:>6} {r['rate']:>11.1f} {r['p50']:>7.2f} "
                f"{r['p99']:>7.2f} {r['max']:>7.2f}"
            )


if __name__ == "__main__":
    main()
