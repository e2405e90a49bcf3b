"""Hardware error kinds, so callers (and tests) can tell a dead link from a hurt servo."""

from __future__ import annotations

from typing import TYPE_CHECKING

from modbot.errors import ConfigError, HardwareError

if TYPE_CHECKING:
    from modbot.hardware.bus import VerifyReport


class PortError(HardwareError):
    """The serial port cannot be opened: missing, busy or not permitted."""


class CommError(HardwareError):
    """A servo did not answer correctly within the bounded number of tries."""


class ServoFaultError(HardwareError):
    """A servo answered but reports an error bit (overload, overheating, voltage, ...)."""

    def __init__(self, message: str, servo_id: int, words: list[str]) -> None:
        super().__init__(message)
        self.servo_id = servo_id
        self.words = words


class BusMismatchError(HardwareError):
    """The servos on the bus are not the ones the robot expects; carries the full report."""

    def __init__(self, message: str, report: VerifyReport) -> None:
        super().__init__(message)
        self.report = report


class InvalidGoalError(HardwareError):
    """A goal angle is not a finite number; it was refused and nothing was written."""


class PlaybackStopped(HardwareError):
    """Playback was stopped from outside (SIGTERM); torque has been released."""


class HardwareConfigError(ConfigError):
    """A hardware_configs/*.yaml file is malformed, has an unknown key or a bad value."""
