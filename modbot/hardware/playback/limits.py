"""Temperature and input-voltage thresholds that stop a play (or refuse to start one).

Defaults come from the datasheets: stop 5 deg C below the servo's own Temperature Limit (so
modbot stops it gently before the servo's alarm shutdown drops it) and refuse an input
voltage outside the datasheet's range (its top widened by 5 % for a bench supply). During a
play the supply stops it when it stays low, not when a stance dips it for a moment
(`modbot.hardware.supply_sag`, the evaluation's rule too).

The temperature that counts is the higher of what the servo reads and what its load says it
is (`modbot.hardware.thermal`: the one thermal model of the bench, the twin and the
evaluation): a servo's sensor sits on its board, away from the motor, and lags it, so the
estimate from every load read (started at the temperature the servo read first, taken as
its ambient) stops a servo that heats before the sensor shows it. A load alone never stops a
play: a leg pushing through its stance holds its full torque for a moment and does no harm;
heat is what harms a servo. The checks are pure: they read a JointState and name the servo,
what it measured and what to change.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from modbot.hardware.bus import JointState
from modbot.hardware.control_tables import ServoModel
from modbot.hardware.supply_sag import SAG_WINDOW_S, SagWatch
from modbot.hardware.thermal import ThermalModel, thermal_model_for

#: How far back the mean load a thermal stop reports reaches (s).
LOAD_MEMORY_S = 60.0


@dataclass(frozen=True, kw_only=True)
class SafetyLimits:
    """Thresholds of one bench; see :meth:`for_model` for the datasheet defaults.

    `thermal`: how the servo heats under load (the model's published estimate by default);
    `servo_limit_c`: the servo's own Temperature Limit (where it shuts itself down);
    `sag_window_s`: how long the supply must average below `min_voltage_v` to stop a play;
    `alarm_v`: the servo's own input-voltage alarm, which a single read below stops it."""

    max_temperature_c: float
    min_voltage_v: float
    max_voltage_v: float
    thermal: ThermalModel
    servo_limit_c: float = 75.0
    sag_window_s: float = SAG_WINDOW_S
    alarm_v: float = 0.0

    @classmethod
    def for_model(cls, model: ServoModel) -> SafetyLimits:
        low, high = model.supply_v
        return cls(
            max_temperature_c=float(model.temperature_limit_c - 5),
            min_voltage_v=low,
            max_voltage_v=round(high * 1.05, 1),
            thermal=thermal_model_for(model.name),
            servo_limit_c=float(model.temperature_limit_c),
            alarm_v=model.voltage_alarm_v,
        )


@dataclass(frozen=True)
class LimitBreach:
    """One servo past one threshold."""

    servo_id: int
    quantity: str  # "temperature" | "voltage"
    value: float
    words: str  # "is at 76 °C (limit 70 °C)"

    def message(self) -> str:
        return f"ID {self.servo_id} {self.words}"


def _breaches(limits: SafetyLimits, ids: Sequence[int], state: JointState, *, low: bool) -> list[LimitBreach]:
    """Every threshold a read crosses; `low`: a read under the minimum voltage counts (at rest)."""
    out = []
    for sid, temp, volt in zip(ids, state.temperature, state.voltage):
        if math.isfinite(temp) and temp >= limits.max_temperature_c:
            out.append(
                LimitBreach(
                    sid, "temperature", float(temp), f"is at {temp:.0f} °C (limit {limits.max_temperature_c:g} °C)"
                )
            )
        if low and math.isfinite(volt) and volt < limits.min_voltage_v:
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
    return _breaches(limits, ids, state, low=True)


def thermal_advice(limits: SafetyLimits) -> str:
    """What to change when a servo heats too much (the end of a thermal stop's line: the
    whole line fits the command line's MAX_LINE)."""
    room = limits.servo_limit_c - 1
    return (
        "the gait holds this joint near its torque limit: lower its amplitude or its load, let the servo cool, "
        f"or, if your servos run cooler than modbot's estimate, set the config's limits.thermal (up to {room:g} °C)"
    )


def supply_advice(state: JointState) -> str:
    """What to change when the supply sags under the servos during a play (the end of its
    line: the whole line fits the command line's MAX_LINE)."""
    loads = [abs(float(x)) for x in state.load if math.isfinite(float(x))]
    n, k = len(state.load), len(loads)
    if k == n:
        drawn = f" ({n} servos at {sum(loads):.1f} of full load together)"
    elif loads:  # a rotating read-back reads some servos a tick
        drawn = f" ({k} of {n} servos read this tick, at {sum(loads):.1f} of full load)"
    else:
        drawn = ""
    return (
        f"the supply sags under the servos' current{drawn}: use a supply rated for their stall currents "
        "together, a shorter or thicker cable, or a gait loading fewer servos at once (a world file's "
        "`supply:` simulates yours)"
    )


class LimitGuard:
    """Checks each state read during a play; the first breach stops it.

    A servo's voltage stops it averaged over `limits.sag_window_s` of its reads, or below its
    own alarm in one (`modbot.hardware.supply_sag`). Each servo's temperature is also
    estimated from its loads (`limits.thermal`), from the
    first read that gave its temperature (its start and its ambient), each load held until
    the next read of it (measured times, so a rotating read-back is judged on the reads it has).
    """

    def __init__(self, limits: SafetyLimits, ids: Sequence[int]) -> None:
        self.limits = limits
        self.ids = tuple(ids)
        n = len(self.ids)
        self.estimate = np.full(n, np.nan)  # degC
        self._ambient = np.full(n, np.nan)
        self._load = np.zeros(n)  # the last load read, held until the next
        self._since = np.full(n, np.nan)  # when the estimate was last advanced
        self._heat = np.zeros(n)  # load^2 x s over the last LOAD_MEMORY_S (for the message)
        self._seconds = np.zeros(n)
        self._sag = [SagWatch(limits.min_voltage_v, limits.alarm_v, limits.sag_window_s) for _ in self.ids]

    def _advance(self, state: JointState, t: float) -> None:
        model = self.limits.thermal
        for j in range(len(self.ids)):
            temp, load = float(state.temperature[j]), float(state.load[j])
            if math.isnan(self.estimate[j]):
                if math.isfinite(temp):
                    self.estimate[j] = self._ambient[j] = temp
                    self._since[j] = t
                    self._load[j] = abs(load) if math.isfinite(load) else 0.0
                continue
            dt = t - self._since[j]
            if dt > 0:
                self.estimate[j] = float(model.step(self.estimate[j], self._ambient[j], self._load[j], dt))
                keep = max(0.0, 1.0 - dt / LOAD_MEMORY_S)
                self._heat[j] = self._heat[j] * keep + self._load[j] ** 2 * dt
                self._seconds[j] = self._seconds[j] * keep + dt
                self._since[j] = t
            if math.isfinite(load):
                self._load[j] = abs(load)

    def check(self, state: JointState, t: float) -> LimitBreach | None:
        found = _breaches(self.limits, self.ids, state, low=False) + self._sagged(state, t)
        self._advance(state, t)
        if found:
            first = found[0]
            if first.quantity == "temperature":
                return LimitBreach(first.servo_id, first.quantity, first.value, f"{first.words}: {self._advice()}")
            if first.value < self.limits.min_voltage_v:
                words = f"{first.words}: {supply_advice(state)}"
                return LimitBreach(first.servo_id, first.quantity, first.value, words)
            return first
        for j, estimate in enumerate(self.estimate):
            if math.isfinite(estimate) and estimate >= self.limits.max_temperature_c:
                return self._thermal_breach(j, float(estimate), float(state.temperature[j]))
        return None

    def _sagged(self, state: JointState, t: float) -> list[LimitBreach]:
        out = []
        for sid, watch, volt in zip(self.ids, self._sag, state.voltage, strict=True):
            if not math.isfinite(volt) or not watch.add(t, float(volt)):
                continue
            if volt < self.limits.alarm_v:
                words = f"is supplied {volt:.1f} V, below its own input-voltage alarm ({self.limits.alarm_v:g} V)"
                out.append(LimitBreach(sid, "voltage", float(volt), words))
            else:
                mean, span = watch.mean(), self.limits.sag_window_s
                words = f"is supplied {mean:.2f} V on average over {span:g} s (minimum {self.limits.min_voltage_v:g} V)"
                out.append(LimitBreach(sid, "voltage", mean, words))
        return out

    def _thermal_breach(self, j: int, estimate: float, read: float) -> LimitBreach:
        rms = math.sqrt(self._heat[j] / self._seconds[j]) if self._seconds[j] > 0 else float(self._load[j])
        seen = f"it reads {read:.0f} °C" if math.isfinite(read) else "not read this tick"
        words = (
            f"is estimated at {estimate:.1f} °C from its load (limit {self.limits.max_temperature_c:g} °C; "
            f"{seen}; RMS load {rms:.0%} over the last {min(self._seconds[j], LOAD_MEMORY_S):.0f} s): {self._advice()}"
        )
        return LimitBreach(self.ids[j], "temperature", estimate, words)

    def _advice(self) -> str:
        return thermal_advice(self.limits)
