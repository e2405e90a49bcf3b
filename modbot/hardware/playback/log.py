"""What a play leaves behind: one row per control tick sent, collected while it runs."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from modbot.hardware.bus import JointState
from modbot.hardware.playback.rate_guard import RateReport
from modbot.hardware.verify import VerifyReport


@dataclass(frozen=True)
class PlaybackLog:
    """What happened during the play phase, one row per control tick sent (channel order).

    times: (T,) measured s since the wave started, the time each tick's setpoints were
    computed for; commanded: (T, J) rad, clamped goals sent; measured/load/voltage/
    temperature: (T, J), NaN where not read this tick or the tick failed; failed: (T,) the
    ticks whose read-back failed (gaps). rate: the rate guard's report. sent: (T,) s since the
    wave started at which each tick's goals had been written; sampled: (T, J) when each
    measured angle was sampled (stamped by the bus when it knows, e.g. a Dynamixel bus with
    the try that answered; else its estimate, `ServoBus.sample_times`), NaN where not read.
    The tracking and the sim-vs-real comparison use these two. arrived: (T,) s since the wave
    started at which each tick's goals had reached the servos, as the bus knows it (a
    Dynamixel bus: the instant its SYNC_WRITE was written plus the packet's time on the wire
    at the bus's baud rate; else `sent`). start_angles: (J,) rad, the joint angles read once
    the ramp had ended, just before the wave started (NaN where that read failed).
    """

    times: np.ndarray
    commanded: np.ndarray
    measured: np.ndarray
    load: np.ndarray
    voltage: np.ndarray
    temperature: np.ndarray
    report: VerifyReport
    ramp_duration: float
    failed_ticks: int
    completed: bool
    failed: np.ndarray | None = None
    rate: RateReport | None = None
    reads_per_tick: int = 0
    sent: np.ndarray | None = None
    sampled: np.ndarray | None = None
    arrived: np.ndarray | None = None
    start_angles: np.ndarray | None = None


@dataclass
class LogRows:
    """The rows of a PlaybackLog as the loop appends them."""

    n: int
    times: list[float] = field(default_factory=list)
    commanded: list[np.ndarray] = field(default_factory=list)
    states: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=list)
    failed: list[bool] = field(default_factory=list)
    sent: list[float] = field(default_factory=list)
    sampled: list[np.ndarray] = field(default_factory=list)
    arrived: list[float] = field(default_factory=list)
    start_angles: np.ndarray | None = None

    def tick(self, t: float, sent: float, commanded: np.ndarray, arrived: float | None = None) -> None:
        """A tick's goals went out (its read-back follows: `read` or `gap`)."""
        self.times.append(t)
        self.sent.append(sent)
        self.arrived.append(sent if arrived is None else arrived)
        self.commanded.append(commanded)

    def read(self, state: JointState, when: np.ndarray) -> None:
        self.states.append((state.position, state.load, state.voltage, state.temperature))
        self.sampled.append(np.where(np.isfinite(state.position), when, np.nan))
        self.failed.append(False)

    def gap(self) -> None:
        nan = np.full(self.n, np.nan)
        self.states.append((nan, nan, nan, nan))
        self.sampled.append(nan)
        self.failed.append(True)

    def log(
        self, report: VerifyReport, ramp_duration: float, completed: bool, rate: RateReport, reads_per_tick: int
    ) -> PlaybackLog:
        rows, n = len(self.times), self.n

        def stack(values: list[np.ndarray]) -> np.ndarray:
            return np.vstack(values) if rows else np.empty((0, n))

        return PlaybackLog(
            times=np.asarray(self.times, dtype=float),
            commanded=stack(self.commanded),
            measured=stack([s[0] for s in self.states]),
            load=stack([s[1] for s in self.states]),
            voltage=stack([s[2] for s in self.states]),
            temperature=stack([s[3] for s in self.states]),
            report=report,
            ramp_duration=ramp_duration,
            failed_ticks=sum(self.failed),
            completed=completed,
            failed=np.asarray(self.failed, dtype=bool),
            rate=rate,
            reads_per_tick=reads_per_tick,
            sent=np.asarray(self.sent, dtype=float),
            sampled=stack(self.sampled),
            arrived=np.asarray(self.arrived, dtype=float),
            start_angles=self.start_angles,
        )
