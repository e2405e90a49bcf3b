"""How an emulated servo's horn moves, loads and heats, and the present registers that say so.

The AX follows its goal under the Moving Speed with its compliance (dead band of the
Compliance Margin, torque rising over the Compliance Slope up to the Torque Limit), or spins
in wheel mode. The X and MX(2.0) series follow their profile's trajectory
(:mod:`~modbot.hardware.emulator.profile`) in the position modes, ramp to the Goal Velocity in
Velocity Control Mode, push with the Goal PWM / Goal Current in PWM / Current Control Mode;
their proportional region comes from the Position P Gain. Speed follows its target with a
first-order lag. Load is the effort the motion needs; a motor that pushes at its output limit
without moving (a stop, a load it cannot lift) is stalled, and a stall that lasts
``overload_s`` is an Overload Error. Temperature rises first-order with sustained load.

The present registers are published from this state: position, velocity, load or current,
PWM, the trajectory, Moving and Moving Status, Realtime Tick, voltage, temperature.
"""

from __future__ import annotations

import math
from collections import deque

from modbot.hardware.control_tables import ServoModel
from modbot.hardware.emulator.dynamics import (
    OVERLOAD_AT_LIMIT,
    OVERLOAD_STILL_TICKS_S,
    X_DEFAULT_P_GAIN,
    X_SLOPE_TICKS_AT_DEFAULT_GAIN,
    ServoDynamics,
    ax_slope_ticks,
)
from modbot.hardware.emulator.memory import EXTENDED_GOAL
from modbot.hardware.emulator.profile import VELOCITY_UNIT, Profile, ProfileSettings
from modbot.hardware.thermal import heat_step

_MAX_STEP_S = 0.001  # integration step of the motion model
OVERHEATING, VOLTAGE, OVERLOAD = 0x04, 0x01, 0x20  # the same bits in AX status errors and X hardware errors
#: Modes of the X series' Operating Mode (11).
CURRENT, VELOCITY, POSITION, EXTENDED, CURRENT_POSITION, PWM = 0, 1, 3, 4, 5, 16
POSITION_MODES = frozenset({POSITION, EXTENDED, CURRENT_POSITION})
#: Moving Status (123) bits (e-Manual, Moving Status).
IN_POSITION, PROFILE_ONGOING, FOLLOWING_ERROR = 0x01, 0x02, 0x08


class ServoMotion:
    """The motion half of :class:`~modbot.hardware.emulator.servo.EmulatedServo` (see there)."""

    model: ServoModel
    dynamics: ServoDynamics
    _pos: float  # ticks, the horn's angle (no Homing Offset)
    _vel: float  # ticks/s
    _load: float  # signed fraction of the maximum
    _temp: float
    _ambient: float
    _last: float  # the clock's time the model was advanced to
    _booted_at: float
    _goals: deque[tuple[float, float]]  # (written at, raw goal)
    _profile: Profile
    _stall_s: float
    _overloaded: bool

    # the servo half provides these
    def get(self, name: str) -> int:
        raise NotImplementedError

    def value(self, name: str) -> int:
        raise NotImplementedError

    def _set(self, name: str, value: int) -> None:
        raise NotImplementedError

    def _driving(self) -> bool:
        raise NotImplementedError

    def _profile_settings(self) -> ProfileSettings:
        raise NotImplementedError

    def _publish_voltage_bits(self, volts: float) -> None:
        raise NotImplementedError

    # --- what the registers ask ---------------------------------------------------------
    def _mode(self) -> int:
        """The X series' Operating Mode; the AX's joint mode as POSITION, wheel mode as PWM."""
        if self.model.protocol == 1:
            wheel = self.get("cw_angle_limit") == 0 and self.get("ccw_angle_limit") == 0
            return PWM if wheel else POSITION
        return self.get("operating_mode")

    def _wheel_mode(self) -> bool:
        return self.model.protocol == 1 and self._mode() == PWM

    def _position_mode(self) -> bool:
        return self._mode() in POSITION_MODES

    def _vmax(self) -> float:
        """No-load speed in ticks/s."""
        return self.dynamics.max_speed_rad_s / self.model.rad_per_tick

    def _torque_available(self) -> float:
        """Output limit as a fraction of the maximum."""
        m = self.model
        if m.protocol == 1:
            return min(self.get("torque_limit"), self.get("max_torque")) / 1023.0
        limit = min(abs(self.value("goal_pwm")), self.get("pwm_limit")) / float(m.torque_max)
        if self._mode() in (CURRENT, CURRENT_POSITION) and m.current_unit_ma is not None:
            current = min(abs(self.value("goal_current")), self.get("current_limit")) * m.current_unit_ma
            limit = min(limit, current / 1000.0 / m.stall_current_a)
        return limit

    def _compliance(self, error: float) -> tuple[float, float]:
        """(dead band, proportional-region width) in ticks for an error of this sign."""
        d = self.dynamics
        if self.model.protocol == 1:
            side = "cw" if error > 0 else "ccw"
            margin = self.get(f"{side}_compliance_margin") + d.deadband_ticks
            return margin, ax_slope_ticks(self.get(f"{side}_compliance_slope"))
        gain = max(self.get("position_p_gain"), 1)
        return d.deadband_ticks, max(2.0, X_SLOPE_TICKS_AT_DEFAULT_GAIN * X_DEFAULT_P_GAIN / gain)

    def _goal_window(self) -> tuple[float, float]:
        """Where the horn's goal may be, in raw ticks (Homing Offset removed)."""
        m = self.model
        if m.protocol == 1:
            return float(self.get("cw_angle_limit")), float(self.get("ccw_angle_limit"))
        if self._mode() != POSITION:
            return -float(EXTENDED_GOAL), float(EXTENDED_GOAL)
        offset = self.value("homing_offset")
        return self.value("min_position_limit") - offset, self.value("max_position_limit") - offset

    def _effective_goal(self, now: float) -> float:
        """The goal the servo acts on: the one written dead_time ago, inside its limits (raw ticks)."""
        if self.dynamics.dead_time_s > 0:
            cutoff = now - self.dynamics.dead_time_s
            while len(self._goals) > 1 and self._goals[1][0] <= cutoff:
                self._goals.popleft()
                self._goal_arrives(self._goals[0][1])
        goal = self._goals[0][1] if self._goals else self._pos
        lo, hi = self._goal_window()
        return min(max(goal, lo), hi)

    def _goal_arrives(self, goal: float) -> None:
        """A goal reaches the motor: the X series starts its profile to it."""
        if self.model.protocol == 2 and self._position_mode():
            lo, hi = self._goal_window()
            self._profile.start(min(max(goal, lo), hi), self._profile_settings())

    # --- one step ---------------------------------------------------------------------------
    def _target_velocity(self, h: float, now: float, tl: float) -> tuple[float, float, float]:
        """(velocity the motor drives toward, the effort when it cannot move, the goal it
        moves to or nan) for a step of h seconds while it drives."""
        d, vmax = self.dynamics, self._vmax()
        mode = self._mode()
        if mode in (PWM, CURRENT):
            if self._wheel_mode():
                units = self.get("moving_speed")
                fraction = (units & 0x3FF) / 1023.0 * (-1.0 if units & 0x400 else 1.0)
            elif mode == PWM:
                fraction = self.value("goal_pwm") / float(self.model.torque_max)
            else:
                fraction = math.copysign(tl, self.value("goal_current"))
                return self._pushed(fraction, vmax), 0.0, math.nan
            return fraction * vmax, 0.0, math.nan
        if mode == VELOCITY:
            self._profile.step(h)
            return self._profile.velocity, 0.0, math.nan
        if self.model.protocol == 2:
            self._effective_goal(now)  # goals whose dead time is over start their profile
            self._profile.step(h)
            goal, feed = self._profile.position, self._profile.velocity
        else:
            goal, feed = self._effective_goal(now), 0.0
        error = goal - self._pos
        margin, slope = self._compliance(error)
        u = min(1.0, (abs(error) - margin) / slope) if abs(error) > margin else 0.0
        cap = self._speed_cap() if self.model.protocol == 1 else vmax
        v = feed + math.copysign(u * cap, error) if u > 0 else feed
        direction = math.copysign(1.0, v if v else error)
        budget = tl - d.friction_load + d.external_load * direction
        v_limit = (budget / d.viscous_load * vmax if d.viscous_load > 0 else math.inf) if budget > 0 else 0.0
        v = math.copysign(min(abs(v), v_limit, vmax), v)
        effort = direction * tl if v_limit == 0.0 and u > 0 else 0.0
        return v, effort, goal

    def _pushed(self, fraction: float, vmax: float) -> float:
        """The speed a constant torque (fraction of the maximum) settles at against the drag."""
        d = self.dynamics
        net = abs(fraction) - d.friction_load + d.external_load * math.copysign(1.0, fraction)
        if net <= 0 or d.viscous_load <= 0:
            return 0.0 if net <= 0 else math.copysign(vmax, fraction)
        return math.copysign(min(vmax, net / d.viscous_load * vmax), fraction)

    def _speed_cap(self) -> float:
        """Top speed (ticks/s) the AX's Moving Speed allows (0: its no-load speed)."""
        top = self.dynamics.max_speed_rad_s
        units = self.get("moving_speed") & 0x3FF
        if units:
            top = min(top, units * self.model.speed_unit_rpm * 2.0 * math.pi / 60.0)
        return top / self.model.rad_per_tick

    def _step(self, h: float, now: float) -> None:
        d = self.dynamics
        drive = self._driving()
        tl = self._torque_available()
        v_target, effort, goal = self._target_velocity(h, now, tl) if drive else (0.0, 0.0, math.nan)
        alpha = 1.0 - math.exp(-h / d.lag_s) if d.lag_s > 0 else 1.0
        self._vel += (v_target - self._vel) * alpha
        new = self._pos + self._vel * h
        settled_goal = self.model.protocol == 1 or not self._profile.ongoing
        if settled_goal and not math.isnan(goal) and abs(v_target) > 0 and (goal - new) * (goal - self._pos) < 0:
            new, self._vel = goal, 0.0  # arrives: no overshoot
        lo, hi = self._travel()
        if not lo <= new <= hi:
            if drive and v_target and (new - lo) * (new - hi) > 0:
                effort = math.copysign(tl, v_target)  # pushing into the end stop
            new, self._vel = min(max(new, lo), hi), 0.0
        self._pos = new
        self._load = self._needed_load(drive, effort, tl)
        self._track_stall(h, tl if drive else 0.0)
        self._relax_temperature(h)

    def _travel(self) -> tuple[float, float]:
        """Where the horn can be: the AX's 300 degrees, one turn in Position Control Mode
        (present position 0 ~ 4,095), anywhere in the multi-turn modes."""
        if self.model.protocol == 1 or self._mode() == POSITION:
            return 0.0, float(self.model.max_tick)
        return -math.inf, math.inf

    def _needed_load(self, drive: bool, effort: float, tl: float) -> float:
        if not drive:
            return 0.0
        d, vmax = self.dynamics, self._vmax()
        need = -d.external_load
        if abs(self._vel) > 1e-6:
            need += math.copysign(d.friction_load + d.viscous_load * abs(self._vel) / vmax, self._vel)
        elif effort:
            need = effort
        return min(max(need, -tl), tl)

    def _track_stall(self, h: float, tl: float) -> None:
        """A motor at its output limit that does not move is stalled; a stall that lasts
        overload_s is an Overload Error ("persistent load that exceeds maximum output")."""
        stalled = tl > 0 and abs(self._load) >= tl * OVERLOAD_AT_LIMIT and abs(self._vel) < OVERLOAD_STILL_TICKS_S
        self._stall_s = self._stall_s + h if stalled else 0.0
        if self._stall_s >= self.dynamics.overload_s:
            self._overloaded = True

    def _relax_temperature(self, h: float) -> None:
        d = self.dynamics
        ambient = self._ambient if d.ambient_c is None else d.ambient_c
        self._temp = float(heat_step(self._temp, ambient, d.heating_c, d.thermal_time_s, self._load, h))

    def _settled(self, now: float) -> bool:
        """At rest with nothing to do: no speed, no profile running, the goal reached (within
        its dead band, to half a tick), no goal still on its way, no stall being timed."""
        if abs(self._vel) > 1e-3 or self._stall_s > 0 or self._profile.ongoing:
            return False
        if self.dynamics.dead_time_s > 0 and len(self._goals) > 1:
            return False
        if not self._driving():
            return True
        mode = self._mode()
        if mode == PWM:
            return self.get("moving_speed") & 0x3FF == 0 if self.model.protocol == 1 else self.value("goal_pwm") == 0
        if mode == CURRENT:
            return self.value("goal_current") == 0
        if mode == VELOCITY:
            return self._profile.velocity == 0
        goal = self._profile.position if self.model.protocol == 2 else self._effective_goal(now)
        margin, _ = self._compliance(goal - self._pos)
        return abs(goal - self._pos) <= margin + 0.5

    def _hold(self, dt: float) -> None:
        """dt seconds at rest: the motor holds against the outside load; the temperature relaxes."""
        self._vel = 0.0
        tl = self._torque_available()
        self._load = min(max(-self.dynamics.external_load, -tl), tl) if self._driving() else 0.0
        self._relax_temperature(dt)

    def _advance(self, now: float) -> None:
        """Step the model from its last time to `now`."""
        dt, self._last = now - self._last, now
        t = now - dt
        while dt > 1e-12:
            if self._settled(t):
                self._hold(dt)  # the load is constant: one exact step
                break
            h = min(dt, _MAX_STEP_S)
            t += h
            self._step(h, t)
            dt -= h

    # --- the present registers --------------------------------------------------------------
    def _publish_motion(self) -> None:
        m = self.model
        speed_units = self._vel * m.rad_per_tick * 60.0 / (2.0 * math.pi) / m.speed_unit_rpm
        volts = self.dynamics.supply_v - self.dynamics.sag_v * abs(self._load)
        self._set(m.voltage_field, max(0, round(volts / m.voltage_unit)))
        self._set("present_temperature", max(0, round(self._temp)))
        if m.protocol == 1:
            self._set("present_position", round(min(max(self._pos, 0.0), m.max_tick)))
            magnitude = min(1023, round(abs(speed_units)))
            self._set("present_speed", magnitude | (0x400 if speed_units < 0 else 0))
            load = min(1023, round(abs(self._load) * 1023))
            self._set("present_load", load | (0x400 if self._load < 0 else 0))
        else:
            self._publish_x(speed_units)
        self._publish_voltage_bits(volts)

    def _publish_x(self, speed_units: float) -> None:
        m, offset = self.model, self.value("homing_offset")
        self._set("present_position", round(self._pos) + offset)
        self._set("present_velocity", round(speed_units))
        if m.current_unit_ma is not None:
            self._set("present_current", round(self._load * m.stall_current_a * 1000.0 / m.current_unit_ma))
        else:
            self._set("present_load", round(self._load * 1000))
        back_emf = self._vel / self._vmax() if self._driving() else 0.0
        pwm = max(-1.0, min(1.0, self._load + back_emf * (1.0 - abs(self._load))))
        self._set("present_pwm", round(pwm * m.torque_max))
        p = self._profile
        position_mode = self._position_mode() and self._driving()
        self._set("velocity_trajectory", round(p.velocity / VELOCITY_UNIT) if self._driving() else 0)
        self._set("position_trajectory", round(p.position) + offset if position_mode else round(self._pos) + offset)
        threshold = self.get("moving_threshold") * VELOCITY_UNIT
        self._set("moving", int(abs(self._vel) > threshold or (position_mode and p.ongoing)))
        status = p.kind if self._driving() else 0
        if position_mode:
            if p.ongoing:
                status |= PROFILE_ONGOING
            margin, slope = self._compliance(p.target - self._pos)
            if not p.ongoing and abs(p.target - self._pos) <= margin + 1.0:
                status |= IN_POSITION
            if abs(p.position - self._pos) > 2.0 * slope:
                status |= FOLLOWING_ERROR
        self._set("moving_status", status)
        self._set("realtime_tick", round((self._last - self._booted_at) * 1000.0) % 32768)
