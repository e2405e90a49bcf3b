"""How much of a gait the bench would clip: joint limits and servo end stops, before playing.

The simulation clamps a wave to the joints' range; a bench can clip more: a hardware
config's narrower joint limits, or a zero offset that turns the joint's range past the
servo's own travel (the goal register's end, 0..1023 on an AX, i.e. its end stop). The
share of the gait's samples where the goal the servo would get differs from the simulated
one says how much of the evolved motion the bench cannot reproduce.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from modbot.control.wave import WaveController
from modbot.hardware.channels import ServoChannel, TickConverter

SAMPLE_HZ = 200.0
MAX_SAMPLES = 200_000
#: A difference of more than this many ticks counts as clipped (rounding is half a tick).
TOLERANCE_TICKS = 1.0


@dataclass(frozen=True)
class Clipping:
    """One joint whose gait the bench clips."""

    servo_id: int
    share: float
    cause: str

    def message(self) -> str:
        return f"ID {self.servo_id}: {self.share:.0%} of the gait would be clipped by {self.cause}"


def gait_clipping(channels: Sequence[ServoChannel], controller: WaveController, duration: float) -> list[Clipping]:
    """Every joint whose goals on this bench differ from the simulated gait, with the share."""
    n = min(MAX_SAMPLES, max(2, int(duration * SAMPLE_HZ)))
    t = np.linspace(0.0, max(duration, 1e-9), n)
    simulated = np.atleast_2d(controller.setpoints(t))  # (T, J), clamped like the simulation
    conv = TickConverter(channels)
    bench = np.vstack([conv.to_rad(conv.to_ticks(row)) for row in simulated])
    out = []
    for j, channel in enumerate(conv.channels):
        tol = TOLERANCE_TICKS * channel.model.rad_per_tick
        clipped = np.abs(bench[:, j] - simulated[:, j]) > tol
        if not clipped.any():
            continue
        low, high = channel.limits
        by_limits = (simulated[clipped, j] < low - tol) | (simulated[clipped, j] > high + tol)
        if by_limits.all():
            cause = f"the joint limits [{low:+.2f}, {high:+.2f}] rad of the hardware config"
        else:
            ends = np.sort([conv.to_rad(conv.tick_low)[j], conv.to_rad(conv.tick_high)[j]])
            cause = (
                f"the servo's end stop: its offset {channel.offset:+.2f} rad"
                f"{' (inverted)' if channel.inverted else ''} leaves the joint [{ends[0]:+.2f}, {ends[1]:+.2f}] rad"
            )
        out.append(Clipping(channel.servo_id, float(clipped.mean()), cause))
    return out
