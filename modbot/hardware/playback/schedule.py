"""The slot grid of a control loop on the bus's own timeline, and the bus's measured time."""

from __future__ import annotations

from modbot.hardware.bus import ServoBus

#: A tick later than this behind its slot drops the slots it missed instead of catching up.
MAX_LAG_S = 0.25


class Schedule:
    """Slots on the bus's schedule (``bus.schedule()``, advanced with ``bus.advance``).

    A pacing backend sleeps to exactly these deadlines. A slot missed by more than max_lag
    is skipped, with every slot after it up to the first one still ahead: no burst to catch
    up, no drift.
    """

    def __init__(self, bus: ServoBus, period: float, max_lag: float = MAX_LAG_S) -> None:
        self.bus, self.period, self.max_lag = bus, period, max_lag
        self.at = bus.schedule()
        self.skipped = 0

    def now(self) -> float:
        """The bus's measured time, or the scheduled time on a backend without a clock."""
        measured = self.bus.clock()
        return self.at if measured is None else measured

    def rebase(self) -> None:
        """Start the grid now if the schedule is more than half a period behind (a set-up
        or a ramp took longer than planned), so a phase's first slot is its start."""
        late = self.now() - self.at
        if late > self.period / 2:
            self.bus.advance(late)
            self.at += late

    def next(self, catch_up: bool = True) -> int:
        """Wait for the next slot (or the first one still ahead); returns the slots skipped.

        catch_up=False: a loop whose ticks take longer than a period cannot catch up, so
        any late slot is skipped at once rather than after max_lag.
        """
        target = self.at + self.period
        late = self.now() - target
        limit = self.max_lag if catch_up else 0.0
        skipped = int(late // self.period) + 1 if late > limit else 0
        target += skipped * self.period
        self.bus.advance(target - self.at)
        self.at = target
        self.skipped += skipped
        return skipped
