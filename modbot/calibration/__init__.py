"""Servo calibration: excite one servo on the bench, fit the simulated servo to it."""
