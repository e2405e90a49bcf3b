"""How an emulated servo moves, loads, heats and sags: one small parameter record per model.

This is the emulator's own servo model, not MuJoCo's actuator: present position follows the
goal under the moving-speed limit with the AX's compliance behaviour (a dead band of the
Compliance Margin, then torque rising over the Compliance Slope up to the Torque Limit); the
X series has no compliance registers, so its proportional region comes from the Position P
Gain. Speed follows its target with a first-order lag, and the goal can act after a dead
time. Present load is the effort the motion needs (friction, viscous drag, an external
load); temperature follows the one thermal model of modbot (hardware/thermal.py: first order
toward ambient + rise x load^2, the model's published estimate); input voltage sags with load.

Tests (and servo calibration) change a servo's behaviour with ``dataclasses.replace`` on
``EmulatedServo.dynamics``, e.g. a slower top speed, a larger dead band or a lag.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from modbot.hardware.control_tables import MODELS, ServoModel
from modbot.hardware.thermal import thermal_model_for

_AX18 = thermal_model_for("AX-18A")

#: Proportional-region width (ticks) of an X-series servo at its factory Position P Gain.
X_SLOPE_TICKS_AT_DEFAULT_GAIN = 40.0
#: Factory Position P Gain of the X series (XL430 e-Manual, address 84).
X_DEFAULT_P_GAIN = 640


#: The overload alarm's rule (motion.py, and the evaluation's protection: simulation/protection.py):
#: a load within this fraction of the output limit is at the limit, and a horn slower than this
#: many position ticks a second is not moving.
OVERLOAD_AT_LIMIT = 0.999
OVERLOAD_STILL_TICKS_S = 1.0


@dataclass(frozen=True)
class ServoDynamics:
    """Motion, load, thermal and supply parameters of one emulated servo.

    max_speed_rad_s: no-load speed; the speed register can only lower it.
    lag_s: time constant of the speed's response (motor and gear inertia); 0 = none.
    dead_time_s: the servo acts on the goal written this long ago; 0 = at once.
    deadband_ticks: dead band added to the Compliance Margin (backlash); the X series' only one.
    friction_load, viscous_load: load (fraction of the maximum) to move at all / extra at top speed.
    external_load: signed load an outside force puts on the horn (+ pushes toward higher ticks).
    ambient_c: temperature with no load (None: the servo's starting temperature).
    heating_c: temperature rise at sustained full load; thermal_time_s its time constant (the
    model's hardware/thermal.py estimate; the AX-18A's by default).
    supply_v: the supply's voltage; sag_v: how much it drops at full load.
    overload_s: how long the motor may push at its output limit without moving before it
    reports an Overload Error (the e-Manual: "persistent load that exceeds maximum output";
    it gives no time, this is the emulator's).
    boot_s: how long a reboot or factory reset keeps the servo deaf (the e-Manual gives none).
    """

    max_speed_rad_s: float
    lag_s: float = 0.01
    dead_time_s: float = 0.0
    deadband_ticks: float = 0.0
    friction_load: float = 0.04
    viscous_load: float = 0.12
    external_load: float = 0.0
    ambient_c: float | None = None
    heating_c: float = _AX18.rise_c
    thermal_time_s: float = _AX18.time_s
    supply_v: float = 12.0
    sag_v: float = 0.0
    overload_s: float = 1.0
    boot_s: float = 0.5

    def __post_init__(self) -> None:
        numbers = (self.max_speed_rad_s, self.lag_s, self.dead_time_s, self.deadband_ticks, self.thermal_time_s)
        if not all(math.isfinite(v) and v >= 0 for v in numbers) or self.max_speed_rad_s <= 0:
            raise ValueError(f"servo dynamics need finite, non-negative times and a positive speed: {self}")


def _default(model: ServoModel) -> ServoDynamics:
    thermal = thermal_model_for(model.name)
    return ServoDynamics(max_speed_rad_s=model.max_speed_rad_s, heating_c=thermal.rise_c, thermal_time_s=thermal.time_s)


#: The factory behaviour of every supported model.
DYNAMICS: Mapping[str, ServoDynamics] = MappingProxyType({name: _default(m) for name, m in MODELS.items()})


def dynamics_for(model: ServoModel) -> ServoDynamics:
    """The default dynamics of `model` (its datasheet no-load speed, factory gains)."""
    return DYNAMICS.get(model.name) or _default(model)


def ax_slope_ticks(register: int) -> float:
    """The representative Compliance Slope of an AX register value (e-Manual's 7 steps)."""
    for step in (128, 64, 32, 16, 8, 4):
        if register >= step:
            return float(step)
    return 2.0
