"""The bus budget: what one control tick costs on the wire, and the rate and read-back it allows.

A pure function of the bus (baud rate, the servos' Return Delay Time, the USB adapter's
latency per reply, the protocol, the number of servos and the packet sizes) and of the
host's own time per transfer (the Python SDK and the OS: ~0.5 ms measured by
benchmarks/control_loop.py), so `modbot play` can say before anything moves what the bench
can do, and a test can check it.

Per tick the goals go out in one SYNC_WRITE (no reply: no latency). The state comes back
servo by servo on protocol 1.0 (one READ each: instruction, return delay, status, and the
adapter's latency for every reply) and in one SYNC_READ on protocol 2.0 (one instruction,
the statuses back to back, the latency once). A byte is 10 bits on the wire.

:func:`plan_rate` turns a budget and a requested rate into what the play does: the rate
and how many servos it reads back each tick (a rotating subset when not all fit; goals
always go to every servo). A tick must fit in HEADROOM of its period, the rest is left to
the host (Python, the OS) and jitter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from modbot.hardware.errors import RateBudgetError

BITS_PER_BYTE = 10
#: Share of a control period the bus may use; the rest is for the host.
HEADROOM = 0.8
#: The host's time per transfer (send an instruction, take and parse its reply), measured.
HOST_S = 0.0005
#: Bytes of the per-tick state block (present position .. temperature) and of a goal.
STATE_BYTES = {1: 8, 2: 21}
GOAL_BYTES = {1: 2, 2: 4}


def sync_write_bytes(protocol: int, n_servos: int, data_bytes: int) -> int:
    """Length of a SYNC_WRITE of `data_bytes` to each of `n_servos` servos."""
    header = 8 if protocol == 1 else 14
    return header + n_servos * (1 + data_bytes)


def read_bytes(protocol: int, data_bytes: int) -> tuple[int, int]:
    """(instruction, status) lengths of a READ of `data_bytes` from one servo."""
    return (8, 6 + data_bytes) if protocol == 1 else (14, 11 + data_bytes)


def sync_read_bytes(n_servos: int, data_bytes: int) -> tuple[int, int]:
    """(instruction, one status) lengths of a protocol 2.0 SYNC_READ."""
    return 14 + n_servos, 11 + data_bytes


@dataclass(frozen=True, kw_only=True)
class BusBudget:
    """Wire time of one control tick (see the module docstring); times in seconds."""

    protocol: int
    baudrate: int
    n_servos: int
    return_delay_s: float
    latency_s: float
    goal_bytes: int
    state_bytes: int
    host_s: float = HOST_S

    @property
    def byte_s(self) -> float:
        return BITS_PER_BYTE / self.baudrate

    @property
    def write_s(self) -> float:
        """The goals' SYNC_WRITE."""
        return sync_write_bytes(self.protocol, self.n_servos, self.goal_bytes) * self.byte_s + self.host_s

    @property
    def read_one_s(self) -> float:
        """Protocol 1.0: one servo's READ, reply and adapter latency."""
        ins, status = read_bytes(self.protocol, self.state_bytes)
        return (ins + status) * self.byte_s + self.return_delay_s + self.latency_s + self.host_s

    def read_s(self, k: int) -> float:
        """Reading the state of k servos."""
        if k <= 0:
            return 0.0
        if self.protocol == 1:
            return k * self.read_one_s
        ins, status = sync_read_bytes(k, self.state_bytes)
        wire = ins * self.byte_s + k * (self.return_delay_s + status * self.byte_s)
        return wire + self.latency_s + self.host_s

    def tick_s(self, k: int | None = None) -> float:
        """One tick: goals to all servos, state of k of them (default: all)."""
        return self.write_s + self.read_s(self.n_servos if k is None else k)

    def max_rate_hz(self, k: int | None = None, headroom: float = HEADROOM) -> float:
        """The highest control rate at which a tick reading k servos fits in headroom."""
        return headroom / self.tick_s(k)

    def lines(self) -> list[str]:
        """The budget in words, for the user, before anything moves."""
        reads = (
            f"one READ per servo ({1e3 * self.read_one_s:.2f} ms each, "
            f"{1e3 * self.latency_s:g} ms of it adapter latency)"
            if self.protocol == 1
            else f"one SYNC_READ of all ({1e3 * self.read_s(self.n_servos):.2f} ms)"
        )
        return [
            f"bus budget: {self.n_servos} servos, protocol {self.protocol}.0, {self.baudrate} baud, return delay "
            f"{1e6 * self.return_delay_s:.0f} us, adapter latency {1e3 * self.latency_s:g} ms per reply, "
            f"host {1e3 * self.host_s:g} ms per transfer",
            f"  per tick: goals in one SYNC_WRITE ({1e3 * self.write_s:.2f} ms), state by {reads}: "
            f"{1e3 * self.tick_s():.2f} ms with every servo read, so at most {self.max_rate_hz():.1f} Hz "
            f"({HEADROOM:.0%} of each period for the bus)",
        ]


def bus_budget(
    *,
    protocol: int,
    baudrate: int,
    n_servos: int,
    return_delay_s: float = 500e-6,
    latency_s: float = 0.016,
    goal_bytes: int | None = None,
    state_bytes: int | None = None,
    host_s: float = HOST_S,
) -> BusBudget:
    """The budget of a bus; goal/state sizes default to modbot's per-protocol packets,
    host_s to the host time per transfer measured by the benchmark (0: the wire alone)."""
    if protocol not in (1, 2):
        raise ValueError(f"protocol must be 1 or 2, got {protocol}")
    if n_servos < 1 or baudrate <= 0:
        raise ValueError("a bus budget needs at least one servo and a positive baud rate")
    if not (math.isfinite(return_delay_s) and math.isfinite(latency_s)) or return_delay_s < 0 or latency_s < 0:
        raise ValueError("return delay and latency must be finite and >= 0")
    return BusBudget(
        protocol=protocol,
        baudrate=baudrate,
        n_servos=n_servos,
        return_delay_s=return_delay_s,
        latency_s=latency_s,
        goal_bytes=GOAL_BYTES[protocol] if goal_bytes is None else goal_bytes,
        state_bytes=STATE_BYTES[protocol] if state_bytes is None else state_bytes,
        host_s=host_s,
    )


@dataclass(frozen=True)
class RatePlan:
    """What a play does on this bus: its rate and how many servos it reads per tick."""

    budget: BusBudget
    requested_hz: float
    rate_hz: float
    reads_per_tick: int

    @property
    def full_readback(self) -> bool:
        return self.reads_per_tick >= self.budget.n_servos

    @property
    def lowered(self) -> bool:
        return self.rate_hz < self.requested_hz

    def lines(self) -> list[str]:
        """What the play will do, in words (and what would make it better)."""
        n, k = self.budget.n_servos, self.reads_per_tick
        if not self.lowered and self.full_readback:
            return [f"  plan: {self.rate_hz:g} Hz, every servo written and read every tick"]
        out = []
        if self.lowered:
            out.append(
                f"  plan: {self.requested_hz:g} Hz does not fit even reading one servo per tick: "
                f"playing at {self.rate_hz:.1f} Hz (the gait keeps its timing; it is sampled more coarsely)"
            )
        if not self.full_readback:
            every = math.ceil(n / k)
            out.append(
                f"  plan: goals to all {n} servos every tick at {self.rate_hz:.1f} Hz; state of {k} servo"
                f"{'s' if k > 1 else ''} per tick, in turn (each servo every {every} ticks, "
                f"{self.rate_hz / every:.1f} Hz)"
            )
        if self.budget.latency_s > 0.002:
            out.append(
                "  tip: set the adapter's latency timer to 1 ms (docs/hardware.md, 'Latency timer') and "
                "latency_ms: 1 in the hardware config"
            )
        return out


def plan_rate(budget: BusBudget, requested_hz: float, *, strict: bool = False, headroom: float = HEADROOM) -> RatePlan:
    """The rate and read-back for a requested rate (see the module docstring).

    Keeps the requested rate whenever one read per tick fits, reading as many servos as fit;
    otherwise lowers the rate, reading several servos per tick as long as that costs less
    than 10 % of the rate. strict=True refuses (RateBudgetError) anything but the requested
    rate with every servo read each tick.
    """
    if not (math.isfinite(requested_hz) and requested_hz > 0):
        raise ValueError(f"the control rate must be a positive number, got {requested_hz}")
    n = budget.n_servos
    rates = [min(requested_hz, budget.max_rate_hz(k, headroom)) for k in range(1, n + 1)]
    best = max(rates)
    if best >= requested_hz:
        k = max(i + 1 for i, r in enumerate(rates) if r >= requested_hz)
    else:
        k = max(i + 1 for i, r in enumerate(rates) if r >= 0.9 * best)
    plan = RatePlan(budget, requested_hz, rates[k - 1], k)
    if strict and (plan.lowered or not plan.full_readback):
        raise RateBudgetError(
            f"--strict-rate: {requested_hz:g} Hz with all {n} servos read every tick needs "
            f"{1e3 * budget.tick_s():.1f} ms of bus per tick, which allows {budget.max_rate_hz():.1f} Hz; "
            "lower control_rate_hz, set the adapter's latency timer to 1 ms (and latency_ms: 1), lower "
            "return_delay_us, or drop --strict-rate to read a rotating subset"
        )
    return plan
