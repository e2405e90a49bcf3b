"""Dynamixel servos on a serial port: the link (bytes, retries), the bus, servo set-up, bench tools.

The only part of modbot that talks bytes to real servos. Import from the modules themselves
(``modbot.hardware.dynamixel.bus`` ...): this package file stays empty so that importing one
of them does not load the SDK for the others.
"""
