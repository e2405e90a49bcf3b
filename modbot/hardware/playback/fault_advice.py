"""What a servo's own alarm during a play means, what the play had measured, and what to change.

A servo that sets an error bit of its Shutdown mask drops its own torque (an AX its Torque
Limit to 0, an X its Torque Enable), and the play ramps the others down and releases them.
Its status packet says only which bit; the play's own reads say what led there: the
servo's last load, temperature and voltage, and how far its horn was from the goal sent to
it. So the line a stopped play ends with names the servo, when, what it measured and what
to change (issue 31, item 3), as the bench's own limits do (hardware/playback/limits.py).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from modbot.hardware.errors import ServoFaultError
from modbot.hardware.playback.log import LogRows

#: Where a play is from torque-on until its wave begins (what an error there says).
IN_THE_RAMP = "during the ramp to the start pose"
_OF_THE_WAVE = " s of the wave"
#: How a play says where it is in its wave (ControlLoop.where): `WAVE_AT.format(t)`.
WAVE_AT = "at t = {:.2f}" + _OF_THE_WAVE

# Each advice keeps the whole line (port, servo, register, where, advice) within the command
# line's MAX_LINE, so that what to change is never the part cut off.
_OVERLOAD_IN_THE_RAMP = (
    "it pushed at its torque limit without reaching its pose: it cannot lift the robot there; set the robot in "
    "its start pose by hand, raise the config's torque_limit, or play an elite of a run that watches the ramp"
)
_OVERLOAD_IN_THE_WAVE = (
    "its firmware cut its torque after a load past its torque limit it could not move{measured}; raise the "
    "config's torque_limit or play an elite `modbot cells --risk` ranks safer; `modbot servos reboot` clears it"
)
_OVERHEATING = (
    "it passed its own Temperature Limit{measured}; let it cool with its torque off, and keep the config's "
    "limits.max_temperature_c below that limit so that the bench stops first"
)
_VOLTAGE = (
    "its supply left its voltage limits{measured}; measure the supply at the servos under load, and shorten or "
    "thicken its cable"
)


@dataclass(frozen=True)
class LastRead:
    """A servo's last answered read in the wave: when (s of the wave), its load (signed
    fraction of its maximum), temperature (degC), voltage (V), and its horn's distance from
    the goal sent that tick (rad); NaN where not measured."""

    t: float
    load: float
    temperature: float
    voltage: float
    off_goal: float

    def words(self, *quantities: str) -> str:
        """` (last read, t = 7.28 s: 84% load, horn 0.42 rad from its goal)`."""
        said = {
            "load": f"{abs(self.load):.0%} load",
            "off_goal": f"horn {abs(self.off_goal):.2f} rad from its goal",
            "temperature": f"{self.temperature:.0f} °C",
            "voltage": f"{self.voltage:.1f} V",
        }
        parts = [said[q] for q in quantities if math.isfinite(getattr(self, q))]
        return f" (last read, t = {self.t:.2f} s: {', '.join(parts)})" if parts else ""


def last_read(rows: LogRows, ids: Sequence[int], servo_id: int) -> LastRead | None:
    """`servo_id`'s last read of the wave that answered (None: none did, or not on this bus)."""
    if servo_id not in ids:
        return None
    j = list(ids).index(servo_id)
    for i in range(len(rows.states) - 1, -1, -1):
        position, load, voltage, temperature = (float(np.asarray(a)[j]) for a in rows.states[i])
        if math.isfinite(position):
            goal = float(np.asarray(rows.commanded[i])[j])
            return LastRead(rows.times[i], load, temperature, voltage, position - goal)
    return None


def fault_advice(exc: BaseException, where: str, rows: LogRows, ids: Sequence[int]) -> BaseException:
    """`exc` with its meaning, what the play measured and what to change added to its line,
    when it is a servo's overload, overheating or input-voltage alarm with torque on (the
    ramp or the wave); any other error as it is."""
    in_wave = where.endswith(_OF_THE_WAVE)
    if not isinstance(exc, ServoFaultError) or not (in_wave or where == IN_THE_RAMP):
        return exc
    read = last_read(rows, ids, exc.servo_id) if in_wave else None

    def measured(*quantities: str) -> str:
        return read.words(*quantities) if read is not None else ""

    if "overload" in exc.words:
        advice = (
            _OVERLOAD_IN_THE_RAMP
            if not in_wave
            else _OVERLOAD_IN_THE_WAVE.format(measured=measured("load", "off_goal"))
        )
    elif "overheating" in exc.words:
        advice = _OVERHEATING.format(measured=measured("temperature", "load"))
    elif "input voltage error" in exc.words:
        advice = _VOLTAGE.format(measured=measured("voltage"))
    else:
        return exc
    exc.args = (f"{exc} {where}: {advice}",)
    return exc
