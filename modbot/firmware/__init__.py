"""The firmware side of a robot: its ``robot_params.h`` and ready-to-build copies of the sketches.

The C sources themselves ship as ``modbot.firmware_sources`` (the repository's ``firmware/``).
"""
