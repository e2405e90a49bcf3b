"""Servo-abstraction layer: the ServoBus interface here; dynamixel/, backends/, emulator/ and playback/ below.

Light imports only here (no serial, no SDK), so a simulated backend can use the interface
without the Dynamixel stack: import DynamixelBus from modbot.hardware.dynamixel.bus.
"""

from modbot.hardware.bus import JointState, ServoBus
from modbot.hardware.channels import ServoChannel, TickConverter
from modbot.hardware.control_tables import MODELS, ServoModel, get_model
from modbot.hardware.verify import ServoMismatch, VerifyReport

__all__ = [
    "MODELS",
    "JointState",
    "ServoBus",
    "ServoChannel",
    "ServoMismatch",
    "ServoModel",
    "TickConverter",
    "VerifyReport",
    "get_model",
]
