"""Protocol-level Dynamixel bus emulator: on a pty (real SDK path) or in-process (fast)."""

from modbot.hardware.emulator.bus import EmulatedBus
from modbot.hardware.emulator.dynamics import DYNAMICS, ServoDynamics, dynamics_for
from modbot.hardware.emulator.fake_port import FakeSerial, FakeSerialFactory
from modbot.hardware.emulator.faults import Faults
from modbot.hardware.emulator.pty_server import PtyEmulator
from modbot.hardware.emulator.servo import EmulatedServo
from modbot.hardware.emulator.timing import BusTiming, RealClock, Reply

__all__ = [
    "DYNAMICS",
    "BusTiming",
    "EmulatedBus",
    "EmulatedServo",
    "FakeSerial",
    "FakeSerialFactory",
    "Faults",
    "PtyEmulator",
    "RealClock",
    "Reply",
    "ServoDynamics",
    "dynamics_for",
]
