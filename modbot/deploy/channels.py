"""The servo channels of a robot on a bus: the robot file's ID map, calibrated by the bench.

The robot file says which servo ID drives which joint (and its model); a hardware config
describes the physical servos of a bench. Where the config lists an ID, its inversion,
zero offset and joint limits win (they were measured on that servo); otherwise the robot
file's values stand. Every joint keeps its ID and its place in the joint order.
"""

from __future__ import annotations

from modbot.assembly.robot_file import RobotFile
from modbot.errors import ConfigError
from modbot.hardware.channels import ServoChannel
from modbot.hardware.control_tables import get_model
from modbot.hardware.hardware_config import HardwareConfig


def robot_channels(robot: RobotFile, config: HardwareConfig | None = None) -> list[ServoChannel]:
    """One channel per joint, in the robot's joint order."""
    calibrated = {c.servo_id: c for c in config.channels} if config else {}
    channels = []
    for joint in robot.joints:
        model = get_model(joint.model)
        if config is not None and model.name != config.model:
            raise ConfigError(
                f"{config.source}: the bus is set up for {config.model} servos but the robot's "
                f"servo ID {joint.servo_id} is a {model.name}"
            )
        bench = calibrated.get(joint.servo_id)
        if bench is not None:
            channels.append(ServoChannel(joint.servo_id, model, bench.inverted, bench.offset, bench.limits))
        else:
            channels.append(ServoChannel(joint.servo_id, model, joint.inverted, joint.offset))
    return channels


def expected_models(robot: RobotFile) -> dict[int, str]:
    """ID -> model the bus must show before anything moves."""
    return {j.servo_id: get_model(j.model).name for j in robot.joints}
