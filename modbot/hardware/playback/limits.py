"""Temperature, input-voltage and load thresholds that stop a play (or refuse to start one).

Defaults come from the datasheets: stop 5 deg C below the servo's own Temperature Limit (so
modbot stops it gently before the servo's alarm shutdown drops it), refuse an input voltage
outside the datasheet's range (its top widened by 5 % for a bench supply), and stop a
servo whose load stays above 80 % of its maximum for 2 s (the e-Manual: stable motion needs
loads of 1/5 of the stall torque or less; 80 % held that long is a jammed or overloaded
joint). The checks are pure: they read a JointState and name the servo and the value.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from modbot.hardware.bus import JointState
from modbot.hardware.control_tables import ServoModel

DEFAULT_MAX_LOAD = 0.8
DEFAULT_MAX_LOAD_S = 2.0


@dataclass(frozen=True, kw_only=True)
class SafetyLimits:
    """Thresholds of one bench; see :meth:`for_model` for the datasheet defaults."""

    max_temperature_c: float
    min_voltage_v: float
    max_voltage_v: float
    max_load: float = DEFAULT_MAX_LOAD
    max_load_s: float = DEFAULT_MAX_LOAD_S

    @classmethod
    def for_model(cls, model: ServoModel) -> SafetyLimits:
        low, high = model.supply_v
        return cls(
            max_temperature_c=float(model.temperature_limit_c - 5),
            min_voltage_v=low,
            max_voltage_v=round(high * 1.05, 1),
        )


@dataclass(frozen=True)
class LimitBreach:
    """One servo past one threshold."""

    servo_id: int
    quantity: str  # "temperature" | "voltage" | "load"
    value: float
    words: str  # "is at 76 °C (limit 70 °C)"

    def message(self) -> str:
        return f"ID {self.servo_id} {self.words}"


def _breaches(limits: SafetyLimits, ids: Sequence[int], state: JointState) -> list[LimitBreach]:
    out = []
    for sid, temp, volt in zip(ids, state.temperature, state.voltage):
        if math.isfinite(temp) and temp >= limits.max_temperature_c:
            out.append(
                LimitBreach(
                    sid, "temperature", float(temp), f"is at {temp:.0f} °C (limit {limits.max_temperature_c:g} °C)"
                )
            )
        if math.isfinite(volt) and volt < limits.min_voltage_v:
            out.append(
                LimitBreach(
                    sid, "voltage", float(volt), f"is supplied {volt:.1f} V (minimum {limits.min_voltage_v:g} V)"
                )
            )
        if math.isfinite(volt) and volt > limits.max_voltage_v:
            out.append(
                LimitBreach(
                    sid, "voltage", float(volt), f"is supplied {volt:.1f} V (maximum {limits.max_voltage_v:g} V)"
                )
            )
    return out


def preflight(limits: SafetyLimits, ids: Sequence[int], state: JointState) -> list[LimitBreach]:
    """Every servo too hot or outside the voltage range before a play starts."""
    return _breaches(limits, ids, state)


class LimitGuard:
    """Checks each state read during a play; the first breach stops it.

    A load counts only once it has stayed above max_load for max_load_s (measured times
    of the reads, so a rotating read-back is judged on the reads it has).
    """

    def __init__(self, limits: SafetyLimits, ids: Sequence[int]) -> None:
        self.limits = limits
        self.ids = tuple(ids)
        self._over_since = np.full(len(self.ids), np.nan)

    def check(self, state: JointState, t: float) -> LimitBreach | None:
        found = _breaches(self.limits, self.ids, state)
        if found:
            return found[0]
        for j, load in enumerate(state.load):
            if not math.isfinite(load):
                continue
            if abs(load) <= self.limits.max_load:
                self._over_since[j] = np.nan
                continue
            if math.isnan(self._over_since[j]):
                self._over_since[j] = t
            held = t - self._over_since[j]
            if held >= self.limits.max_load_s:
                return LimitBreach(
                    self.ids[j],
                    "load",
                    float(load),
                    f"has held {abs(load):.0%} load for {held:.1f} s (limit {self.limits.max_load:.0%} "
                    f"for {self.limits.max_load_s:g} s)",
                )
        return None
