"""Servo profiles for tests: a calibrated servo that walks differently from the shipped one."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from modbot.calibration.bench import write_profile
from modbot.config.servo_profile import ServoProfile
from modbot.simulation.servo import ServoParams, shipped_servo

#: Slower, softer, later than the shipped servo (what a worn AX-18A at a low speed limit might be).
SLOW_SERVO: ServoParams = dataclasses.replace(
    shipped_servo(), no_load_speed=3.0, compliance_slope=0.3, armature=0.004, frictionloss=0.02, delay=0.03
)


def profile_file(path: Path, servo: ServoParams = SLOW_SERVO, **fit: object) -> Path:
    """A servo profile file as `modbot calibrate` writes it (fit: the RMS before and after)."""
    details = {"servos": [1], "rms_before": 0.2, "rms_after": 0.01, **fit}
    return write_profile(ServoProfile(servo, details), path)
