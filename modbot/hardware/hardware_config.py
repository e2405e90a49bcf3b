"""hardware_configs/*.yaml: one real servo bus, loaded with yaml.safe_load and validated strictly.

Every problem (unknown key, wrong type, value out of range) raises HardwareConfigError with
one line that names the file and the key, so a typo never silently becomes a default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping


from modbot.control.wave import JOINT_LIMITS
from modbot.hardware.channels import ServoChannel
from modbot.hardware.control_tables import MODELS, get_model
from modbot.hardware.dynamixel_link import SUPPORTED_BAUDRATES, SerialFactory
from modbot.hardware.errors import HardwareConfigError
from modbot.userfiles import parse_yaml, read_user_file

_TOP_KEYS = {"port", "baudrate", "protocol", "model", "control_rate_hz", "speed_limit",
             "torque_limit", "retries", "latency_ms", "joint_limits", "servos"}
_SERVO_KEYS = {"id", "inverted", "offset", "limits"}


@dataclass(frozen=True)
class HardwareConfig:
    """A validated bus description; `servos` order is the robot's joint order."""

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

    def make_bus(self, port: str | None = None, serial_factory: SerialFactory | None = None, *,
                 channels: Sequence[ServoChannel] | None = None) -> "DynamixelBus":
        """A DynamixelBus for this set-up: the one place a bench's bus settings become a bus.

        port overrides the config's (e.g. `--port`); channels override its servo list (e.g.
        a robot's joints with this bench's calibration, from deploy.channels.robot_channels).
        """
        from modbot.hardware.dynamixel_bus import DynamixelBus

        return DynamixelBus(port or self.port, self.channels if channels is None else channels,
                            baudrate=self.baudrate, retries=self.retries,
                            latency_ms=self.latency_ms, speed_limit=self.speed_limit,
                            torque_limit=self.torque_limit, serial_factory=serial_factory)


if TYPE_CHECKING:
    from collections.abc import Sequence

    from modbot.hardware.dynamixel_bus import DynamixelBus


class _Checker:
    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, key: str, message: str) -> HardwareConfigError:
        return HardwareConfigError(f"{self.source}: {key}: {message}")

    def number(self, value: Any, key: str, lo: float, hi: float, *, integer: bool = False,
               lo_open: bool = False) -> float:
        kinds = (int,) if integer else (int, float)
        if isinstance(value, bool) or not isinstance(value, kinds):
            raise self.fail(key, f"expected {'an integer' if integer else 'a number'}, "
                                 f"got {type(value).__name__} {value!r}")
        if not math.isfinite(value) or value < lo or value > hi or (lo_open and value == lo):
            bound = f"({lo}, {hi}]" if lo_open else f"[{lo}, {hi}]"
            raise self.fail(key, f"{value!r} is outside {bound}")
        return value

    def limits(self, value: Any, key: str) -> tuple[float, float]:
        if not isinstance(value, list) or len(value) != 2:
            raise self.fail(key, f"expected [low, high] in rad, got {value!r}")
        lo = float(self.number(value[0], key, JOINT_LIMITS[0], JOINT_LIMITS[1]))
        hi = float(self.number(value[1], key, JOINT_LIMITS[0], JOINT_LIMITS[1]))
        if lo >= hi:
            raise self.fail(key, f"low {lo} must be below high {hi}")
        return lo, hi

    def unknown(self, data: Mapping[str, Any], allowed: set[str], where: str) -> None:
        extra = sorted(str(k) for k in data if k not in allowed)
        if extra:
            raise self.fail(f"{where}{extra[0]}", f"unknown key (allowed: {', '.join(sorted(allowed))})")


def parse_hardware_config(data: Any, source: str = "<dict>") -> HardwareConfig:
    """Validate a parsed YAML mapping into a HardwareConfig."""
    c = _Checker(source)
    if not isinstance(data, dict):
        raise HardwareConfigError(f"{source}: expected a mapping at the top level")
    c.unknown(data, _TOP_KEYS, "")
    for key in ("port", "model", "servos"):
        if key not in data:
            raise c.fail(key, "required key is missing")
    port = data["port"]
    if not isinstance(port, str) or not port:
        raise c.fail("port", f"expected a device path such as /dev/ttyUSB0, got {port!r}")
    if not isinstance(data["model"], str):
        raise c.fail("model", f"expected a model name, got {data['model']!r}")
    try:
        model = get_model(data["model"])
    except KeyError:
        raise c.fail("model", f"unknown servo model {data['model']!r} "
                              f"(known: {', '.join(MODELS)})") from None
    protocol = int(c.number(data.get("protocol", model.protocol), "protocol", 1, 2, integer=True))
    if protocol != model.protocol:
        raise c.fail("protocol", f"{model.name} speaks protocol {model.protocol}.0, not {protocol}")
    baud = int(c.number(data.get("baudrate", 1_000_000), "baudrate", 9600, 4_500_000,
                        integer=True))
    if baud not in SUPPORTED_BAUDRATES:
        raise c.fail("baudrate", f"{baud} is not a Dynamixel baud rate "
                                 f"(e.g. 57600, 115200, 1000000)")
    rate = float(c.number(data.get("control_rate_hz", 50.0), "control_rate_hz", 0.0, 1000.0,
                          lo_open=True))
    speed = data.get("speed_limit")
    speed = None if speed is None else float(
        c.number(speed, "speed_limit", 0.0, model.max_speed_rad_s, lo_open=True))
    torque = data.get("torque_limit")
    torque = None if torque is None else float(
        c.number(torque, "torque_limit", 0.0, 1.0, lo_open=True))
    retries = int(c.number(data.get("retries", 3), "retries", 1, 20, integer=True))
    latency = float(c.number(data.get("latency_ms", 16.0), "latency_ms", 0.0, 100.0))
    default_limits = c.limits(data["joint_limits"], "joint_limits") \
        if "joint_limits" in data else JOINT_LIMITS

    servos = data["servos"]
    if not isinstance(servos, list) or not servos:
        raise c.fail("servos", "expected a non-empty list of {id, inverted, offset}")
    channels: list[ServoChannel] = []
    seen: set[int] = set()
    for n, entry in enumerate(servos):
        where = f"servos[{n}]"
        if not isinstance(entry, dict):
            raise c.fail(where, f"expected a mapping with an id, got {entry!r}")
        c.unknown(entry, _SERVO_KEYS, f"{where}.")
        if "id" not in entry:
            raise c.fail(f"{where}.id", "required key is missing")
        sid = int(c.number(entry["id"], f"{where}.id", 0, 253, integer=True))
        if sid in seen:
            raise c.fail(f"{where}.id", f"ID {sid} is listed twice")
        seen.add(sid)
        inverted = entry.get("inverted", False)
        if not isinstance(inverted, bool):
            raise c.fail(f"{where}.inverted", f"expected true or false, got {inverted!r}")
        offset = float(c.number(entry.get("offset", 0.0), f"{where}.offset", -math.pi, math.pi))
        limits = c.limits(entry["limits"], f"{where}.limits") if "limits" in entry \
            else default_limits
        channels.append(ServoChannel(sid, model, inverted, offset, limits))
    return HardwareConfig(port, baud, protocol, model.name, rate, speed, torque, retries,
                          latency, tuple(channels), source)


def load_hardware_config(path: str | Path) -> HardwareConfig:
    """Read and validate one hardware config file."""
    p = Path(path)
    text = read_user_file(p, "hardware config", HardwareConfigError)
    data = parse_yaml(text, str(p), HardwareConfigError)
    return parse_hardware_config(data, str(p))
