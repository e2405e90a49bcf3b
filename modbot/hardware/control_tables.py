"""Dynamixel control tables and model facts as plain data.

Each table maps a field name to ``(address, size_in_bytes)`` and carries the URL of the
ROBOTIS e-Manual page it was copied from, so a reviewer can check every number against its
source. Unit conversions elsewhere read these records; no address is hard-coded in a driver.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from dataclasses import field as dc_field
from types import MappingProxyType

ControlTable = Mapping[str, tuple[int, int]]

_AX_TABLE: dict[str, tuple[int, int]] = {
    # EEPROM area
    "model_number": (0, 2),
    "firmware_version": (2, 1),
    "id": (3, 1),
    "baud_rate": (4, 1),
    "return_delay_time": (5, 1),
    "cw_angle_limit": (6, 2),
    "ccw_angle_limit": (8, 2),
    "temperature_limit": (11, 1),
    "min_voltage_limit": (12, 1),
    "max_voltage_limit": (13, 1),
    "max_torque": (14, 2),
    "status_return_level": (16, 1),
    "alarm_led": (17, 1),
    "shutdown": (18, 1),
    # RAM area
    "torque_enable": (24, 1),
    "led": (25, 1),
    "cw_compliance_margin": (26, 1),
    "ccw_compliance_margin": (27, 1),
    "cw_compliance_slope": (28, 1),
    "ccw_compliance_slope": (29, 1),
    "goal_position": (30, 2),
    "moving_speed": (32, 2),
    "torque_limit": (34, 2),
    "present_position": (36, 2),
    "present_speed": (38, 2),
    "present_load": (40, 2),
    "present_voltage": (42, 1),
    "present_temperature": (43, 1),
    "registered": (44, 1),
    "moving": (46, 1),
    "lock": (47, 1),
    "punch": (48, 2),
}

_X_COMMON: dict[str, tuple[int, int]] = {
    # EEPROM area
    "model_number": (0, 2),
    "model_information": (2, 4),
    "firmware_version": (6, 1),
    "id": (7, 1),
    "baud_rate": (8, 1),
    "return_delay_time": (9, 1),
    "drive_mode": (10, 1),
    "operating_mode": (11, 1),
    "secondary_id": (12, 1),
    "protocol_type": (13, 1),
    "homing_offset": (20, 4),
    "moving_threshold": (24, 4),
    "temperature_limit": (31, 1),
    "max_voltage_limit": (32, 2),
    "min_voltage_limit": (34, 2),
    "pwm_limit": (36, 2),
    "velocity_limit": (44, 4),
    "max_position_limit": (48, 4),
    "min_position_limit": (52, 4),
    "shutdown": (63, 1),
    # RAM area
    "torque_enable": (64, 1),
    "led": (65, 1),
    "status_return_level": (68, 1),
    "registered_instruction": (69, 1),
    "hardware_error_status": (70, 1),
    "velocity_i_gain": (76, 2),
    "velocity_p_gain": (78, 2),
    "position_d_gain": (80, 2),
    "position_i_gain": (82, 2),
    "position_p_gain": (84, 2),
    "goal_pwm": (100, 2),
    "goal_velocity": (104, 4),
    "profile_acceleration": (108, 4),
    "profile_velocity": (112, 4),
    "goal_position": (116, 4),
    "realtime_tick": (120, 2),
    "moving": (122, 1),
    "moving_status": (123, 1),
    "present_pwm": (124, 2),
    "present_load": (126, 2),
    "present_velocity": (128, 4),
    "present_position": (132, 4),
    "velocity_trajectory": (136, 4),
    "position_trajectory": (140, 4),
    "present_input_voltage": (144, 2),
    "present_temperature": (146, 1),
}

# XM430 reports current instead of load at 126 and has current limit / goal current.
_XM_TABLE = {k: v for k, v in _X_COMMON.items() if k != "present_load"}
_XM_TABLE.update({"current_limit": (38, 2), "goal_current": (102, 2), "present_current": (126, 2)})


@dataclass(frozen=True)
class ServoModel:
    """Everything modbot needs to know about one servo model, straight from its manual.

    ``ticks`` positions span ``span_deg`` degrees (tick 0 .. ticks-1), ``centre`` is the
    tick of the joint's mechanical middle. ``speed_unit_rpm`` is the unit of the speed
    field (0 means "no limit" on both families); ``max_speed_rad_s`` the no-load speed.
    """

    name: str
    model_number: int
    protocol: int
    manual_url: str
    table: ControlTable = dc_field(repr=False)
    ticks: int
    span_deg: float
    centre: int
    speed_field: str
    speed_unit_rpm: float
    max_speed_rad_s: float
    torque_field: str
    torque_max: int
    voltage_field: str
    voltage_unit: float = 0.1
    load_field: str | None = "present_load"
    load_unit: float = 0.001  # fraction of maximum per unit (0.1 %)
    #: The servo's own Temperature Limit (factory value, deg C): it shuts down there.
    temperature_limit_c: int = 75
    #: Input voltage range of the datasheet (V).
    supply_v: tuple[float, float] = (9.0, 12.0)
    #: Factory Max Torque (AX) / PWM Limit (X) register value.
    torque_default: int = 1023

    @property
    def max_tick(self) -> int:
        return self.ticks - 1

    @property
    def rad_per_tick(self) -> float:
        return math.radians(self.span_deg) / self.ticks

    def speed_register(self, rad_s: float | None) -> int:
        """The speed-register value for `rad_s` (None or inf: 0, which means "no limit")."""
        if rad_s is None or math.isinf(rad_s):
            return 0
        rpm = rad_s * 60.0 / (2.0 * math.pi)
        return max(1, min(1023 if self.protocol == 1 else 32767, round(rpm / self.speed_unit_rpm)))

    def torque_register(self, fraction: float) -> int:
        """The Torque Limit (AX) / Goal PWM (X) value for `fraction` of the maximum."""
        return max(1, round(fraction * self.torque_max))

    def register_limits(self, speed_rad_s: float | None, torque: float | None) -> tuple[float | None, float | None]:
        """What a speed limit (rad/s) and a torque limit (fraction of the maximum) are once
        written to this servo's registers, in the simulated servo's terms: the speed its
        register holds (rad/s), and the torque as a fraction of the factory value (the
        torque the search's servo model has; what the bench twin scales its force by)."""
        speed = None
        if speed_rad_s is not None:
            speed = self.speed_register(speed_rad_s) * self.speed_unit_rpm * 2.0 * math.pi / 60.0
        scale = None if torque is None else min(self.torque_register(torque), self.torque_default) / self.torque_default
        return speed, scale

    def field(self, name: str) -> tuple[int, int]:
        """(address, size) of a field; KeyError names the model when it has no such field."""
        try:
            return self.table[name]
        except KeyError:
            raise KeyError(f"{self.name} has no control-table field {name!r}") from None


def _rpm_to_rad_s(rpm: float) -> float:
    return rpm * 2.0 * math.pi / 60.0


AX_12A = ServoModel(
    name="AX-12A",
    model_number=12,
    protocol=1,
    manual_url="https://emanual.robotis.com/docs/en/dxl/ax/ax-12a/",
    table=MappingProxyType(dict(_AX_TABLE)),
    ticks=1024,
    span_deg=300.0,
    centre=512,
    speed_field="moving_speed",
    speed_unit_rpm=0.111,
    max_speed_rad_s=_rpm_to_rad_s(59.0),
    torque_field="torque_limit",
    torque_max=1023,
    voltage_field="present_voltage",
    temperature_limit_c=70,
    supply_v=(9.0, 12.0),
    torque_default=1023,
)
#: The AX-18A is an AX-12A with a faster motor: same control table and units.
AX_18A = replace(
    AX_12A,
    name="AX-18A",
    model_number=18,
    manual_url="https://emanual.robotis.com/docs/en/dxl/ax/ax-18a/",
    max_speed_rad_s=_rpm_to_rad_s(97.0),
    temperature_limit_c=75,
    torque_default=983,
)
XL430_W250 = ServoModel(
    name="XL430-W250",
    model_number=1060,
    protocol=2,
    manual_url="https://emanual.robotis.com/docs/en/dxl/x/xl430-w250/",
    table=MappingProxyType(dict(_X_COMMON)),
    ticks=4096,
    span_deg=360.0,
    centre=2048,
    speed_field="profile_velocity",
    speed_unit_rpm=0.229,
    max_speed_rad_s=_rpm_to_rad_s(57.0),
    torque_field="goal_pwm",
    torque_max=885,
    voltage_field="present_input_voltage",
    temperature_limit_c=72,
    supply_v=(6.5, 12.0),
    torque_default=885,
)
XM430_W350 = ServoModel(
    name="XM430-W350",
    model_number=1020,
    protocol=2,
    manual_url="https://emanual.robotis.com/docs/en/dxl/x/xm430-w350/",
    table=MappingProxyType(_XM_TABLE),
    ticks=4096,
    span_deg=360.0,
    centre=2048,
    speed_field="profile_velocity",
    speed_unit_rpm=0.229,
    max_speed_rad_s=_rpm_to_rad_s(46.0),
    torque_field="goal_pwm",
    torque_max=885,
    voltage_field="present_input_voltage",
    load_field=None,
    temperature_limit_c=80,
    supply_v=(10.0, 14.8),
    torque_default=885,
)

#: Every supported model by name.
MODELS: Mapping[str, ServoModel] = MappingProxyType({m.name: m for m in (AX_12A, AX_18A, XL430_W250, XM430_W350)})
#: Model lookup by the number a servo reports at address 0.
MODELS_BY_NUMBER: Mapping[int, ServoModel] = MappingProxyType({m.model_number: m for m in MODELS.values()})


def get_model(name: str) -> ServoModel:
    """The model called ``name`` (case-insensitive); KeyError lists the known ones."""
    for key, model in MODELS.items():
        if key.lower() == name.strip().lower():
            return model
    raise KeyError(f"unknown servo model {name!r} (known: {', '.join(MODELS)})")


def model_name(model_number: int) -> str:
    """Human name for a reported model number, or 'unknown (N)'."""
    model = MODELS_BY_NUMBER.get(model_number)
    return model.name if model else f"unknown ({model_number})"


#: Protocol 2.0 Baud Rate register values (X-series e-Manual, address 8).
X_BAUD_REGISTER: Mapping[int, int] = MappingProxyType(
    {0: 9600, 1: 57600, 2: 115200, 3: 1_000_000, 4: 2_000_000, 5: 3_000_000, 6: 4_000_000, 7: 4_500_000}
)
#: Baud rates an AX servo can be set to that a host adapter also offers (register 4:
#: baud = 2 000 000 / (value + 1); the AX e-Manual's table).
AX_BAUD_RATES: tuple[int, ...] = (1_000_000, 500_000, 400_000, 250_000, 200_000, 115200, 57600, 19200, 9600)
#: A UART tolerates this relative baud-rate error (AX e-Manual: "less than 3 %").
BAUD_TOLERANCE = 0.03


#: The broadcast ID of both protocols: every servo obeys it, none may have it.
BROADCAST_ID = 254
#: Highest ID a servo can have: protocol 1.0 allows 0..253; protocol 2.0 allows 0..252
#: (its e-Manuals: 253 is reserved, 254 is broadcast).
MAX_SERVO_ID: dict[int, int] = {1: 253, 2: 252}


def servo_id_problem(protocol: int, servo_id: int) -> str | None:
    """Why `servo_id` cannot be a servo's ID under `protocol` (None when it can)."""
    top = MAX_SERVO_ID[protocol]
    if 0 <= servo_id <= top:
        return None
    extra = " (254 is the broadcast ID)" if servo_id == BROADCAST_ID else ""
    return f"ID {servo_id} is outside 0..{top}, the IDs of protocol {protocol}.0{extra}"


def baud_problem(protocol: int, baudrate: int) -> str | None:
    """Why a servo of `protocol` cannot be set to `baudrate` (None when it can)."""
    if baudrate <= 0:
        return f"{baudrate} is not a baud rate (e.g. 57600, 1000000)"
    try:
        baud_register(protocol, baudrate)
    except KeyError as exc:
        return str(exc.args[0])
    return None


def baud_rates(protocol: int) -> tuple[int, ...]:
    """Every baud rate a servo of this protocol can be set to (fastest first)."""
    if protocol == 1:
        return AX_BAUD_RATES
    return tuple(sorted((b for b in X_BAUD_REGISTER.values()), reverse=True))


def baud_from_register(protocol: int, value: int) -> float:
    """The baud rate a Baud Rate register value selects (AX: any value; X: its table)."""
    if protocol == 1:
        return 2_000_000 / (value + 1)
    if value not in X_BAUD_REGISTER:
        raise KeyError(f"Baud Rate register value {value} is not defined for protocol 2.0 servos")
    return float(X_BAUD_REGISTER[value])


def baud_register(protocol: int, baudrate: int) -> int:
    """The Baud Rate register value for `baudrate`; KeyError when the servos cannot run at it."""
    if baudrate <= 0:
        raise KeyError(f"{baudrate} is not a baud rate")
    if protocol == 1:
        value = max(0, min(254, round(2_000_000 / baudrate) - 1))
        if abs(baud_from_register(1, value) - baudrate) / baudrate > BAUD_TOLERANCE:
            raise KeyError(f"AX servos cannot run at {baudrate} baud (they can: {', '.join(map(str, AX_BAUD_RATES))})")
        return value
    for value, rate in X_BAUD_REGISTER.items():
        if rate == baudrate:
            return value
    raise KeyError(
        f"protocol 2.0 servos cannot run at {baudrate} baud "
        f"(they can: {', '.join(map(str, sorted(X_BAUD_REGISTER.values())))})"
    )


def bauds_match(a: float, b: float) -> bool:
    """Whether two ends at these baud rates understand each other (within the UART tolerance)."""
    return abs(a - b) / b <= BAUD_TOLERANCE


# Protocol 1.0 status error bits (AX e-Manual, "Status Packet").
P1_ERROR_BITS: Mapping[int, str] = MappingProxyType(
    {
        0x01: "input voltage error",
        0x02: "angle limit error",
        0x04: "overheating",
        0x08: "range error",
        0x10: "checksum error",
        0x20: "overload",
        0x40: "instruction error",
    }
)
# Protocol 2.0 Hardware Error Status bits (address 70, X-series e-Manual).
P2_HARDWARE_ERROR_BITS: Mapping[int, str] = MappingProxyType(
    {
        0x01: "input voltage error",
        0x04: "overheating",
        0x08: "motor encoder error",
        0x10: "electrical shock",
        0x20: "overload",
    }
)
# Protocol 2.0 status error numbers (low 7 bits of the error byte); bit 7 is the alert flag.
P2_ERROR_NUMBERS: Mapping[int, str] = MappingProxyType(
    {
        1: "result fail",
        2: "instruction error",
        3: "CRC error",
        4: "data range error",
        5: "data length error",
        6: "data limit error",
        7: "access error",
    }
)
P2_ALERT = 0x80


def decode_bits(bits: int, names: Mapping[int, str]) -> list[str]:
    """Words for every set bit, lowest first; unknown bits as hex."""
    words = [name for mask, name in names.items() if bits & mask]
    unknown = bits & ~sum(names)
    if unknown:
        words.append(f"unknown bits 0x{unknown:02x}")
    return words
