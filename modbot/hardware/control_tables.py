"""Dynamixel servo models: their control tables (data, in the ``tables_*`` modules beside this one) and
the facts of their datasheets.

A model's ``table`` maps a field name to ``(address, size_in_bytes)``; its ``fields`` keep the
whole e-Manual row (access, range, factory value, unit) for the emulator and the servo tools.
Each model carries the URL of the ROBOTIS e-Manual page its numbers were copied from, so a
reviewer can check every number against its source. No address is hard-coded in a driver.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from dataclasses import field as dc_field
from types import MappingProxyType

from modbot.hardware import tables_ax as ax
from modbot.hardware import tables_mx2 as mx2
from modbot.hardware import tables_x430 as x430
from modbot.hardware import tables_x540 as x540
from modbot.hardware import tables_xl330 as xl330
from modbot.hardware.table_rows import Field

ControlTable = Mapping[str, tuple[int, int]]


def _addresses(fields: Mapping[str, Field]) -> ControlTable:
    """name -> (address, size): what a driver needs of a table."""
    return MappingProxyType({name: (f.address, f.size) for name, f in fields.items()})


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
    #: Every field's e-Manual row (access, range, factory value, unit), by name.
    fields: Mapping[str, Field] = dc_field(default_factory=lambda: MappingProxyType({}), repr=False)
    #: First RAM address: the EEPROM area is below it (X: locked while the torque is on).
    eeprom_end: int = 64
    #: Stall torque (N.m) and its current (A) at `nominal_v`, from the datasheet.
    stall_torque_nm: float = 0.0
    stall_current_a: float = 0.0
    #: The supply an emulated servo runs at unless told otherwise (V).
    nominal_v: float = 12.0
    #: Unit of the current fields (mA); None for a model that senses no current.
    current_unit_ma: float | None = None
    #: Axes in one case, one ID each (the 2XL430-W250 has two).
    axes: int = 1
    #: The ROBOTIS-GIT/emanual commit the table was read at.
    source: str = ""

    @property
    def effort_field(self) -> str:
        """The field at the head of the state block that says how hard the motor pushes:
        Present Load (AX, XL430, MX-28) or Present Current (the models that sense current)."""
        return "present_current" if self.current_unit_ma is not None else "present_load"

    def effort_fraction(self, value: int) -> float:
        """Signed fraction of the maximum a Present Load / Present Current value is (protocol
        2.0; + toward higher ticks): 0.1 % units, or the current over the stall current."""
        if self.current_unit_ma is None:
            return value * self.load_unit
        return max(-1.0, min(1.0, value * self.current_unit_ma / 1000.0 / self.stall_current_a))

    @property
    def voltage_alarm_v(self) -> float:
        """The factory Min Voltage Limit (V): below it the servo raises its own Input Voltage
        Error (0 for a model whose table has none)."""
        found = self.fields.get("min_voltage_limit")
        return found.initial * self.voltage_unit if found is not None and found.initial is not None else 0.0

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


@dataclass(frozen=True)
class _Datasheet:
    """A model's datasheet line (the e-Manual's Specifications) beside its control table."""

    name: str
    page: str
    source: str
    no_load_rpm: float
    stall: tuple[float, float]  # (N.m, A) at `volts`
    supply: tuple[float, float]
    volts: float = 12.0
    current_unit_ma: float | None = None


_EMANUAL = "https://emanual.robotis.com/docs/en/dxl/"


def _ax(sheet: _Datasheet, fields: Mapping[str, Field]) -> ServoModel:
    return ServoModel(
        name=sheet.name,
        model_number=_initial(fields, "model_number"),
        protocol=1,
        manual_url=_EMANUAL + sheet.page,
        table=_addresses(fields),
        fields=fields,
        ticks=1024,
        span_deg=300.0,
        centre=512,
        speed_field="moving_speed",
        speed_unit_rpm=0.111,
        max_speed_rad_s=_rpm_to_rad_s(sheet.no_load_rpm),
        torque_field="torque_limit",
        torque_max=1023,
        voltage_field="present_voltage",
        temperature_limit_c=_initial(fields, "temperature_limit"),
        supply_v=sheet.supply,
        torque_default=_initial(fields, "max_torque"),
        eeprom_end=24,
        stall_torque_nm=sheet.stall[0],
        stall_current_a=sheet.stall[1],
        nominal_v=12.0,
        source=sheet.source,
    )


def _x(sheet: _Datasheet, fields: Mapping[str, Field], axes: int = 1) -> ServoModel:
    return ServoModel(
        name=sheet.name,
        model_number=_initial(fields, "model_number"),
        protocol=2,
        manual_url=_EMANUAL + sheet.page,
        table=_addresses(fields),
        fields=fields,
        ticks=4096,
        span_deg=360.0,
        centre=2048,
        speed_field="profile_velocity",
        speed_unit_rpm=0.229,
        max_speed_rad_s=_rpm_to_rad_s(sheet.no_load_rpm),
        torque_field="goal_pwm",
        torque_max=885,
        voltage_field="present_input_voltage",
        load_field="present_load" if "present_load" in fields else None,
        temperature_limit_c=_initial(fields, "temperature_limit"),
        supply_v=sheet.supply,
        torque_default=_initial(fields, "pwm_limit"),
        stall_torque_nm=sheet.stall[0],
        stall_current_a=sheet.stall[1],
        nominal_v=sheet.volts,
        current_unit_ma=sheet.current_unit_ma,
        axes=axes,
        source=sheet.source,
    )


def _initial(fields: Mapping[str, Field], name: str) -> int:
    value = fields[name].initial
    assert value is not None, name
    return value


# The datasheets (Specifications) at the recommended supply, except the XL430s' (11.1 V, the
# voltage modbot's search was tuned for; the twin and the emulator run them at 12 V).
AX_12A = _ax(_Datasheet("AX-12A", "ax/ax-12a/", "8d04b32", 59.0, (1.5, 1.5), (9.0, 12.0)), ax.AX_12A)
#: The AX-18A is an AX-12A with a faster motor: same control table and units.
AX_18A = _ax(_Datasheet("AX-18A", "ax/ax-18a/", "07fe860", 97.0, (1.8, 2.2), (9.0, 12.0)), ax.AX_18A)
XL430_W250 = _x(_Datasheet("XL430-W250", "x/xl430-w250/", "01ba971", 57.0, (1.4, 1.3), (6.5, 12.0)), x430.XL430_W250)
TWO_XL430_W250 = _x(
    _Datasheet("2XL430-W250", "x/2xl430-w250/", "01ba971", 57.0, (1.4, 1.3), (6.5, 12.0)), x430.TWO_XL430_W250, 2
)
XC430_W150 = _x(_Datasheet("XC430-W150", "x/xc430-w150/", "028a13d", 106.0, (1.6, 1.4), (6.5, 14.8)), x430.XC430_W150)
XM430_W350 = _x(
    _Datasheet("XM430-W350", "x/xm430-w350/", "0b774a3", 46.0, (4.1, 2.3), (10.0, 14.8), 12.0, 2.69), x430.XM430_W350
)
XM540_W270 = _x(
    _Datasheet("XM540-W270", "x/xm540-w270/", "028a13d", 30.0, (10.6, 4.4), (10.0, 14.8), 12.0, 2.69), x540.XM540_W270
)
XL330_M077 = _x(
    _Datasheet("XL330-M077", "x/xl330-m077/", "028a13d", 383.0, (0.215, 1.47), (3.7, 6.0), 5.0, 1.0), xl330.XL330_M077
)
XL330_M288 = _x(
    _Datasheet("XL330-M288", "x/xl330-m288/", "028a13d", 103.0, (0.52, 1.47), (3.7, 6.0), 5.0, 1.0), xl330.XL330_M288
)
#: The XC330 of this list is the XC330-M288 (the 5 V, 288:1 one; the T-variants run at 12 V).
XC330_M288 = _x(
    _Datasheet("XC330-M288", "x/xc330-m288/", "09317be", 81.0, (0.93, 1.80), (3.7, 6.0), 5.0, 1.0), xl330.XC330_M288
)
MX_28_2 = _x(_Datasheet("MX-28(2.0)", "mx/mx-28-2/", "07a9912", 55.0, (2.5, 1.4), (10.0, 14.8)), mx2.MX_28_2)
MX_64_2 = _x(
    _Datasheet("MX-64(2.0)", "mx/mx-64-2/", "07a9912", 63.0, (6.0, 4.1), (10.0, 14.8), 12.0, 3.36), mx2.MX_64_2
)
MX_106_2 = _x(
    _Datasheet("MX-106(2.0)", "mx/mx-106-2/", "07fe860", 45.0, (8.4, 5.2), (10.0, 14.8), 12.0, 3.36), mx2.MX_106_2
)

#: Every supported model by name.
_ALL = (
    AX_12A,
    AX_18A,
    XL430_W250,
    XM430_W350,
    XL330_M077,
    XL330_M288,
    XC330_M288,
    XC430_W150,
    XM540_W270,
    MX_28_2,
    MX_64_2,
    MX_106_2,
    TWO_XL430_W250,
)
MODELS: Mapping[str, ServoModel] = MappingProxyType({m.name: m for m in _ALL})
#: Model lookup by the number a servo reports at address 0.
MODELS_BY_NUMBER: Mapping[int, ServoModel] = MappingProxyType({m.model_number: m for m in MODELS.values()})


def _plain(name: str) -> str:
    """A model name without case, spaces or punctuation: "MX-28(2.0)" and "mx-28-2.0" match."""
    return "".join(c for c in name.lower() if c.isalnum())


def get_model(name: str) -> ServoModel:
    """The model called ``name`` (case and punctuation ignored); KeyError lists the known ones."""
    for key, model in MODELS.items():
        if _plain(key) == _plain(name):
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
