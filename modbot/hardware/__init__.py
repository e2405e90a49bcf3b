"""Servo-abstraction layer: one ServoBus interface, Dynamixel backend, emulator, playback.

Light imports only here (no serial, no SDK), so a simulated backend can use the interface
without the Dynamixel stack: import DynamixelBus from modbot.hardware.dynamixel_bus.
"""

from modbot.hardware.bus import JointState, ServoBus, ServoMismatch, VerifyReport
from modbot.hardware.channels import ServoChannel, TickConverter
from modbot.hardware.control_tables import MODELS, ServoModel, get_model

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
