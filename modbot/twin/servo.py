"""An emulated servo whose horn is a joint of the twin: registers in, physics out.

Everything of :class:`~modbot.hardware.emulator.servo.EmulatedServo` stays (the control
table, protocol behaviour, status levels, faults, error bits, shutdown); only its motion
model is replaced. ``update`` advances the twin's physics to the clock's time and reads
the joint back (present position and speed in ticks, load from the actuator force as a
signed fraction of the stall torque, + toward higher ticks, the twin's temperature and
bus voltage); every publish hands the registers to the twin as the joint's
:class:`~modbot.twin.physics.Drive`.

The joint's stop is a mechanical stop: driven into it the servo pushes at its output limit
without moving, a stall, so its present load is the full load, the twin heats it, and after
``dynamics.overload_s`` it raises its Overload Error, which its Shutdown mask turns into
torque off (X) or a zero Torque Limit (AX), as the plain emulated servo does. The X series'
profile (Profile Velocity and Acceleration, velocity- or time-based) is the twin's setpoint
trajectory; its trajectory registers and Moving Status report that trajectory.
"""

from __future__ import annotations

import math
from dataclasses import replace

from modbot.hardware.control_tables import ServoModel
from modbot.hardware.emulator.dynamics import X_DEFAULT_P_GAIN, ax_slope_ticks
from modbot.hardware.emulator.servo import EmulatedServo
from modbot.twin.physics import Twin

#: The AX's factory Compliance Slope register and margin: the search's servo at these.
AX_FACTORY_SLOPE = 32
AX_FACTORY_MARGIN = 1


class TwinServo(EmulatedServo):
    """Servo `servo_id` on joint `joint` (actuator order) of `twin`.

    sign/offset map the joint angle q to the servo's angle as the robot file does
    (servo angle = sign * q + offset, ticks around the model's centre).
    """

    def __init__(
        self,
        servo_id: int,
        model: ServoModel,
        twin: Twin,
        joint: int,
        *,
        inverted: bool = False,
        offset: float = 0.0,
        temperature: int = 32,
    ) -> None:
        self.twin = twin
        self.joint = joint
        self.sign = -1.0 if inverted else 1.0
        self.offset = offset
        self._voltage_fault: float | None = None
        self.model = model
        q0 = float(twin.data.qpos[twin.built.qpos_adr[joint]])
        super().__init__(
            servo_id, model, position=int(round(self._ticks(q0))), clock=twin.clock, temperature=temperature
        )
        self._lock = twin.lock  # one lock for the physics and every servo on it
        self.dynamics = replace(self.dynamics, sag_v=0.0)
        self.twin.temperature[joint] = float(temperature)
        self.update()

    # --- units ----------------------------------------------------------------------------
    def _ticks(self, q: float) -> float:
        return self.model.centre + (self.sign * q + self.offset) / self.model.rad_per_tick

    def _angle(self, ticks: float) -> float:
        return self.sign * ((ticks - self.model.centre) * self.model.rad_per_tick - self.offset)

    # --- the model ------------------------------------------------------------------------
    def update(self) -> None:
        """Advance the twin to now and read the joint into the present registers."""
        with self._lock:
            self.twin.advance()
            now = self._clock()
            dt, self._last = max(0.0, now - self._last), now
            q, v, load = self.twin.joint(self.joint)
            self._pos = min(max(self._ticks(q), 0.0), float(self.model.max_tick))
            self._vel = self.sign * v / self.model.rad_per_tick
            self._load = self.sign * load
            self._temp = float(self.twin.temperature[self.joint])
            # at its output limit: the registers' share of what this (maybe damaged) motor can give
            strength = float(self.twin.built.strength[self.joint])
            self._track_stall(dt, self._torque_available() * strength if self._driving() else 0.0)
            self._follow_trajectory()
            self._publish()

    def _follow_trajectory(self) -> None:
        """The profile's registers from the twin's setpoint, which is the trajectory."""
        k, p, d = self.joint, self._profile, self.twin.drives
        if not d.enabled[k]:
            return
        p.position = self._ticks(float(self.twin.setpoint[k]))
        moving_cap = math.isfinite(float(d.speed_cap[k]))
        p.velocity = self.sign * float(self.twin.setpoint_vel[k]) / self.model.rad_per_tick if moving_cap else 0.0
        p.ongoing = abs(float(d.goal[k]) - float(self.twin.setpoint[k])) > 1e-9

    def _publish(self) -> None:
        volts = self.twin.bus_voltage if self._voltage_fault is None else self._voltage_fault
        if self.dynamics.supply_v != volts:
            self.dynamics = replace(self.dynamics, supply_v=volts)
        super()._publish()
        self._hand_over()

    def _hand_over(self) -> None:
        """The registers as the joint's drive (see the physics module)."""
        m, d, k = self.model, self.twin.drives, self.joint
        # 0 (the factory value of Moving Speed and Profile Velocity) is no profile: the
        # servo's own top speed, the search's. The X's Velocity Limit bounds what Profile
        # Velocity may be set to, not the speed of a position move without a profile.
        units = self.get(m.speed_field)
        if m.protocol == 1:
            force = min(self.get("torque_limit"), self.get("max_torque"))
            slope = ax_slope_ticks(self.get("cw_compliance_slope")) + ax_slope_ticks(self.get("ccw_compliance_slope"))
            kp_scale = 2 * AX_FACTORY_SLOPE / slope
            margin = (self.get("cw_compliance_margin") + self.get("ccw_compliance_margin")) / 2.0
            band = max(0.0, margin - AX_FACTORY_MARGIN)
        else:
            force = min(self.get("goal_pwm"), self.get("pwm_limit"))
            kp_scale = max(self.get("position_p_gain"), 1) / X_DEFAULT_P_GAIN
            band = 0.0
        enabled = self._driving() and self._position_mode()
        force_scale = force / float(m.torque_default)
        external = self.sign * self.dynamics.external_load
        if (enabled, kp_scale, force_scale, external) != (d.enabled[k], d.kp_scale[k], d.force_scale[k], d.external[k]):
            d.enabled[k], d.kp_scale[k], d.force_scale[k], d.external[k] = enabled, kp_scale, force_scale, external
            d.changed = True
        d.goal[k] = self._angle(self._effective_goal(self._clock()))
        if m.protocol == 1:
            d.speed_cap[k] = units * m.speed_unit_rpm * 2.0 * math.pi / 60.0 if units else math.inf
        else:  # the profile its last goal started (Profile Velocity 0: a step, no cap)
            d.speed_cap[k] = self._profile.top * m.rad_per_tick
            d.accel_cap[k] = self._profile.accel * m.rad_per_tick
        d.deadband[k] = (band + self.dynamics.deadband_ticks) * m.rad_per_tick
        d.heating_c[k] = self.dynamics.heating_c
        d.thermal_time_s[k] = self.dynamics.thermal_time_s
        d.ambient_c[k] = self._ambient if self.dynamics.ambient_c is None else self.dynamics.ambient_c

    def write(self, address: int, data: bytes) -> None:
        """A write acts from the next physics step (the one in progress runs on the old registers)."""
        with self._lock:
            self.twin.advance(through=True)
            super().write(address, data)
            goal, size = self.model.field("goal_position")
            if self.joint == 0 and address <= goal and goal + size <= address + len(data):
                self.twin.goal_arrived()

    # --- what only the outside can do -------------------------------------------------------
    def set_voltage(self, volts: float) -> None:
        """This servo reads `volts` from now on (a fault: a bad connector, a low supply)."""
        with self._lock:
            self._voltage_fault = float(volts)
            self.update()

    def set_temperature(self, celsius: float) -> None:
        with self._lock:
            self.twin.advance()
            self.twin.temperature[self.joint] = float(celsius)
            self.update()

    def turn_by_hand(self, ticks: float) -> None:
        with self._lock:
            self.twin.advance()
            adr = self.twin.built.qpos_adr[self.joint]
            self.twin.data.qpos[adr] = self._angle(float(ticks))
            self.twin.data.qvel[self.twin.built.dof_adr[self.joint]] = 0.0
            self.update()

    def _settled(self, now: float) -> bool:
        """Moving is 0 once the horn is still (under a tick per 0.1 s: a joint under load
        never stands perfectly still) and at its goal within the compliance margin, or once
        the motor has no torque left to move it (a shut-down AX)."""
        if abs(self._vel) > 10.0:
            return False
        if not self._driving() or self._torque_available() <= 0:
            return True
        goal = self._effective_goal(now)
        margin, _ = self._compliance(goal - self._pos)
        return abs(goal - self._pos) <= margin + 1.0
