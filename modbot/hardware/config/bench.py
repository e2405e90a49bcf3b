"""hardware_configs/*.yaml: one real servo bus, loaded with yaml.safe_load and validated strictly.

Every problem (unknown key, wrong type, value out of range) raises HardwareConfigError with
one line that names the file and the key, so a typo never silently becomes a default.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

from modbot.control.wave import JOINT_LIMITS
from modbot.hardware.channels import ServoChannel
from modbot.hardware.control_tables import MODELS, ServoModel, get_model
from modbot.hardware.dynamixel.port import SUPPORTED_BAUDRATES, SerialFactory
from modbot.hardware.errors import HardwareConfigError
from modbot.hardware.pacing import Clock
from modbot.hardware.playback.limits import SafetyLimits
from modbot.hardware.thermal import ThermalModel
from modbot.userfiles import parse_yaml, read_user_file
from modbot.validation import Value, excerpt

_TOP_KEYS = (
    "baudrate",
    "control_rate_hz",
    "joint_limits",
    "latency_ms",
    "limits",
    "model",
    "port",
    "protocol",
    "reply_timeout_ms",
    "retries",
    "return_delay_us",
    "servos",
    "speed_limit",
    "torque_limit",
)
_SERVO_KEYS = ("id", "inverted", "limits", "offset")
_LIMIT_KEYS = ("max_temperature_c", "max_voltage_v", "min_voltage_v", "sag_window_s", "thermal")
_THERMAL_KEYS = ("rise_c", "time_s")
#: Keys of the 2 s load window the thermal protection replaced (refused with the way forward).
_REPLACED = ("max_load", "max_load_s")
#: Factory Return Delay Time of both families (register 250 x 2 us).
FACTORY_RETURN_DELAY_US = 500


@dataclass(frozen=True, kw_only=True)
class HardwareConfig:
    """A validated bus description; `channels` order is the robot's joint order.

    Build it with :func:`parse_hardware_config` (or :func:`load_hardware_config`): the
    defaults of every optional setting live there, once.
    """

    port: str
    baudrate: int
    protocol: int
    model: str
    control_rate_hz: float
    speed_limit: float | None
    torque_limit: float | None
    retries: int
    latency_ms: float
    channels: tuple[ServoChannel, ...]
    source: str = "<dict>"
    return_delay_us: int = FACTORY_RETURN_DELAY_US
    reply_timeout_ms: float | None = None
    limits: SafetyLimits | None = None
    joint_limits: tuple[float, float] = JOINT_LIMITS  # of a servo the `servos` list does not name

    def register_limits(self) -> tuple[float | None, float | None]:
        """speed_limit and torque_limit as every servo will hold them (ServoModel.register_limits):
        rad/s, and a fraction of the factory torque (the simulated servo's); None: not written."""
        return self.servo_model.register_limits(self.speed_limit, self.torque_limit)

    @property
    def servo_model(self) -> ServoModel:
        return get_model(self.model)

    def channel(self, servo_id: int) -> ServoChannel:
        """The channel of a servo: its `servos` entry, else the model's defaults with the
        config's joint limits (a servo on the bench that no robot joint maps yet)."""
        for c in self.channels:
            if c.servo_id == servo_id:
                return c
        return ServoChannel(servo_id, self.servo_model, limits=self.joint_limits)

    @property
    def safety_limits(self) -> SafetyLimits:
        """The thresholds that stop a play (the config's, else the datasheet defaults)."""
        return self.limits or SafetyLimits.for_model(self.servo_model)

    def make_bus(
        self,
        port: str | None = None,
        serial_factory: SerialFactory | None = None,
        *,
        channels: Sequence[ServoChannel] | None = None,
        clock: Clock | None = None,
    ) -> DynamixelBus:
        """A DynamixelBus for this set-up: the one place a bench's bus settings become a bus.

        port overrides the config's (e.g. `--port`); channels override its servo list (e.g.
        a robot's joints with this bench's calibration, from deploy.channels.robot_channels);
        clock replaces the monotonic clock (an emulated bench on a virtual clock).
        """
        from modbot.hardware.dynamixel.bus import BusSettings, DynamixelBus

        settings = BusSettings(
            baudrate=self.baudrate,
            retries=self.retries,
            latency_ms=self.latency_ms,
            reply_timeout_ms=self.reply_timeout_ms,
            speed_limit=self.speed_limit,
            torque_limit=self.torque_limit,
            return_delay_us=self.return_delay_us,
        )
        channels = self.channels if channels is None else channels
        return DynamixelBus(port or self.port, channels, settings, serial_factory=serial_factory, clock=clock)


if TYPE_CHECKING:
    from collections.abc import Sequence

    from modbot.hardware.dynamixel.bus import DynamixelBus


def _joint_limits(value: Value) -> tuple[float, float]:
    """[low, high] in rad, inside the joints' mechanical range and increasing."""
    low, high = (
        item.number(lo=JOINT_LIMITS[0], hi=JOINT_LIMITS[1])
        for item in value.items(min_len=2, max_len=2, expected="[low, high] in rad")
    )
    if low >= high:
        raise value.fail(f"low {low} must be below high {high}")
    return low, high


def _limits(value: Value, model: ServoModel) -> SafetyLimits:
    """The `limits:` mapping over the datasheet defaults of `model`."""
    base = SafetyLimits.for_model(model)
    m = value.mapping(expected="a mapping of thresholds")
    for key in _REPLACED:
        if key in m:
            raise m[key].fail(
                "is gone: a load held for a while no longer stops a play (a leg pushing through its stance "
                "does that); the thermal protection does, from each servo's load (limits.thermal, "
                "docs/hardware.md): remove max_load and max_load_s"
            )
    m.only(_LIMIT_KEYS)
    thermal = base.thermal
    if "thermal" in m:
        t = m["thermal"].mapping(allowed=_THERMAL_KEYS, expected="a mapping with rise_c and time_s")
        thermal = ThermalModel(
            rise_c=t.get("rise_c", thermal.rise_c).number(lo=0.0, hi=1000.0),
            time_s=t.get("time_s", thermal.time_s).number(lo=1.0, hi=36000.0),
        )
    limits = SafetyLimits(
        max_temperature_c=m.get("max_temperature_c", base.max_temperature_c).number(lo=0.0, hi=100.0),
        min_voltage_v=m.get("min_voltage_v", base.min_voltage_v).number(lo=0.0, hi=30.0),
        max_voltage_v=m.get("max_voltage_v", base.max_voltage_v).number(lo=0.0, hi=30.0),
        thermal=thermal,
        servo_limit_c=base.servo_limit_c,
        sag_window_s=m.get("sag_window_s", base.sag_window_s).number(lo=0.0, hi=60.0),
        alarm_v=base.alarm_v,
    )
    if limits.min_voltage_v >= limits.max_voltage_v:
        raise value.fail(f"min_voltage_v {limits.min_voltage_v:g} must be below max_voltage_v {limits.max_voltage_v:g}")
    if limits.max_temperature_c >= limits.servo_limit_c:
        raise m["max_temperature_c"].fail(
            f"must be below the {model.name}'s own Temperature Limit ({limits.servo_limit_c:g} °C), where it "
            "shuts itself down: modbot stops a play before that"
        )
    return limits


def parse_hardware_config(data: Any, source: str = "<dict>") -> HardwareConfig:
    """Validate a parsed YAML mapping into a HardwareConfig (every default is set here, once)."""
    top = Value(data, source=source, error=HardwareConfigError).mapping(
        allowed=_TOP_KEYS, required=("port", "model", "servos")
    )
    port = top["port"].string(nonempty=True, expected="a device path such as /dev/ttyUSB0")
    name = top["model"].string(expected="a model name")
    try:
        model = get_model(name)
    except KeyError:
        raise top["model"].fail(f"unknown servo model {excerpt(name)} (known: {', '.join(MODELS)})") from None
    protocol = top.get("protocol", model.protocol).integer(lo=1, hi=2)
    if protocol != model.protocol:
        raise top["protocol"].fail(f"{model.name} speaks protocol {model.protocol}.0, not {protocol}")
    baud = top.get("baudrate", 1_000_000).integer(lo=9600, hi=4_500_000)
    if baud not in SUPPORTED_BAUDRATES:
        raise top["baudrate"].fail(f"{baud} is not a Dynamixel baud rate (e.g. 57600, 115200, 1000000)")
    rate = top.get("control_rate_hz", 50.0).number(lo=0.0, hi=1000.0, lo_open=True)
    speed = top.get("speed_limit")
    speed_limit = None if speed.is_null else speed.number(lo=0.0, hi=model.max_speed_rad_s, lo_open=True)
    torque = top.get("torque_limit")
    torque_limit = None if torque.is_null else torque.number(lo=0.0, hi=1.0, lo_open=True)
    retries = top.get("retries", 3).integer(lo=1, hi=20)
    latency = top.get("latency_ms", 16.0).number(lo=0.0, hi=100.0)
    return_delay = top.get("return_delay_us", FACTORY_RETURN_DELAY_US).integer(lo=0, hi=508)
    timeout = top.get("reply_timeout_ms")
    reply_timeout = None if timeout.is_null else timeout.number(lo=1.0, hi=2000.0)
    safety = _limits(top["limits"], model) if "limits" in top else None
    default_limits = _joint_limits(top["joint_limits"]) if "joint_limits" in top else JOINT_LIMITS

    channels: list[ServoChannel] = []
    for item in top["servos"].items(min_len=1, expected="a non-empty list of {id, inverted, offset}"):
        entry = item.mapping(allowed=_SERVO_KEYS, required=("id",), expected="a mapping with an id")
        sid = entry["id"].integer(lo=0, hi=253)
        if any(c.servo_id == sid for c in channels):
            raise entry["id"].fail(f"ID {sid} is listed twice")
        inverted = entry.get("inverted", False).boolean()
        offset = entry.get("offset", 0.0).number(lo=-math.pi, hi=math.pi)
        limits = _joint_limits(entry["limits"]) if "limits" in entry else default_limits
        channels.append(ServoChannel(sid, model, inverted, offset, limits))
    return HardwareConfig(
        port=port,
        baudrate=baud,
        protocol=protocol,
        model=model.name,
        control_rate_hz=rate,
        speed_limit=speed_limit,
        torque_limit=torque_limit,
        retries=retries,
        latency_ms=latency,
        channels=tuple(channels),
        source=source,
        return_delay_us=return_delay,
        reply_timeout_ms=reply_timeout,
        limits=safety,
        joint_limits=default_limits,
    )


def shipped_hardware_configs() -> list[str]:
    """Names of the configs shipped in the package (hardware_configs/*.yaml, `modbot.hardware_configs`)."""
    folder = resources.files("modbot.hardware_configs")
    return sorted(f.name.removesuffix(".yaml") for f in folder.iterdir() if f.name.endswith(".yaml"))


def _shipped_name(path: str | os.PathLike[str]) -> str | None:
    """The shipped config `path` names (a bare name, with or without .yaml, that is not a file here)."""
    name = os.fspath(path)
    p = Path(name)
    if p.exists() or p.name != name or name in ("", ".", ".."):
        return None
    stem = name.removesuffix(".yaml")
    if stem not in shipped_hardware_configs():
        shipped = ", ".join(shipped_hardware_configs())
        raise HardwareConfigError(f"{name}: no such hardware config file, nor a shipped one (shipped: {shipped})")
    return stem


def load_hardware_config(path: str | os.PathLike[str]) -> HardwareConfig:
    """Read and validate one hardware config: a file, or a shipped config by name.

    `--hardware emerge_ax18a_u2d2` so works from an installed wheel as well as in a checkout;
    an existing file always wins, so a local file of that name is never shadowed.
    """
    stem = _shipped_name(path)
    if stem is None:
        return _load_file(Path(path))
    with resources.as_file(resources.files("modbot.hardware_configs").joinpath(stem + ".yaml")) as found:
        return _load_file(Path(found))


def _load_file(p: Path) -> HardwareConfig:
    text = read_user_file(p, "hardware config", HardwareConfigError)
    data = parse_yaml(text, str(p), HardwareConfigError)
    return parse_hardware_config(data, str(p))
