"""Cross toolchains for the firmware tests: found, or a skip with the reason, or (on CI) a failure.

A developer without Debian's gcc-arm-none-eabi / qemu-system-arm / arduino-core-avr gets a skip
that names the missing package; CI (the environment variable CI=true, as .ci/run sets it) must
have them, so there a missing tool fails the test instead of hiding it.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

#: apt package that provides each program or folder the firmware tests use.
PACKAGES = {
    "arm-none-eabi-gcc": "gcc-arm-none-eabi libnewlib-arm-none-eabi",
    "arm-none-eabi-readelf": "binutils-arm-none-eabi",
    "qemu-system-arm": "qemu-system-arm",
    "avr-gcc": "gcc-avr avr-libc (arduino-core-avr)",
    "avr-g++": "gcc-avr avr-libc (arduino-core-avr)",
}
#: Debian's arduino-core-avr: the Arduino AVR core (Arduino.h, HardwareSerial) and its variants.
ARDUINO_AVR = Path("/usr/share/arduino/hardware/arduino/avr")


def on_ci() -> bool:
    return os.environ.get("CI", "").lower() == "true"


def missing(what: str) -> None:
    """Skip on a developer's machine, fail on CI, naming what is missing."""
    message = f"{what} is not installed (apt-get install ...; .ci/run installs it)"
    if on_ci():
        pytest.fail(f"CI=true but {message}")
    pytest.skip(message)


def require_program(name: str) -> str:
    """The path of a program on PATH, or skip/fail as `missing` says."""
    path = shutil.which(name)
    if path is None:
        missing(f"{name} (Debian: {PACKAGES.get(name, name)})")
        raise AssertionError("unreachable")  # pragma: no cover - skip/fail raise
    return path


def require_arduino_avr() -> Path:
    """The Arduino AVR core folder from arduino-core-avr, or skip/fail."""
    if not (ARDUINO_AVR / "cores" / "arduino" / "Arduino.h").is_file():
        missing(f"the Arduino AVR core ({ARDUINO_AVR}, Debian: arduino-core-avr)")
    return ARDUINO_AVR
