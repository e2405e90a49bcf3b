"""Play a robot file: on the Dynamixel bus of a bench, or through the MuJoCo backend.

Both go through the same playback loop and the same clamped wave controller; both record
the same joint streams to Rerun. The recording is closed (flushed) on every exit path,
so a play cut short by Ctrl-C, SIGTERM or a fault leaves a valid file of what happened.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from modbot.assembly.robot_file import RobotFile
from modbot.control.wave import WaveController
from modbot.deploy.channels import expected_models, robot_channels
from modbot.deploy.recording import PlayRecorder
from modbot.hardware.bus import JointState
from modbot.hardware.hardware_config import HardwareConfig
from modbot.hardware.mujoco_bus import MujocoBus
from modbot.hardware.playback import PlaybackLog, play
from modbot.simulation.builder import build_model
from modbot.simulation.physics import PhysicsSettings, default_physics


@dataclass(frozen=True)
class PlayOutcome:
    """How a play went and where its recording is."""

    log: PlaybackLog
    recording: Path
    warnings: tuple[str, ...]
    root_displacement: float | None = None  # simulation: XY distance from warm-up end to the end


def play_on_hardware(
    robot: RobotFile,
    port: str,
    config: HardwareConfig,
    duration: float,
    recording: Path,
    *,
    spawn: bool = False,
    ramp_speed: float = 0.5,
) -> PlayOutcome:
    """Verify the bus against the robot, ramp, play, release torque; record to Rerun.

    The bus is the config's (make_bus: baud, retries, latency, speed and torque limits) on
    `port`, driving the robot's joints with the bench's calibration.
    """
    bus = config.make_bus(port, channels=robot_channels(robot, config))
    recorder = PlayRecorder(robot, "real", recording, spawn=spawn)
    try:
        with bus:
            log = play(
                bus,
                WaveController(robot.wave_params()),
                duration,
                control_rate_hz=config.control_rate_hz,
                ramp_speed=ramp_speed,
                expected=expected_models(robot),
                on_tick=recorder.joint_tick,
            )
    finally:
        recorder.close()
    return PlayOutcome(log, recorder.path, tuple(recorder.warnings))


def play_in_simulation(
    robot: RobotFile,
    duration: float,
    recording: Path,
    *,
    rate_hz: float | None = None,
    warmup: float = 2.0,
    physics: PhysicsSettings | None = None,
    spawn: bool = False,
    ramp_speed: float | None = None,
) -> PlayOutcome:
    """Play through the MuJoCo backend and record joints, module poses and the root's path.

    By default the control rate is the physics rate and there is no ramp, exactly like the
    fitness evaluation, so the root's displacement between `warmup` and the end is the
    elite's fitness. A hardware-like play (e.g. 50 Hz with a ramp) is one option away.
    """
    ph = physics or default_physics()
    robot_model = build_model(robot.phenotype(), ph)
    bus = MujocoBus(robot_model, robot_channels(robot))
    rate = rate_hz or 1.0 / ph.timestep
    recorder = PlayRecorder(robot, "sim", recording, spawn=spawn)
    roots: list[np.ndarray] = []

    def on_tick(t: float, commanded: np.ndarray, state: JointState) -> None:
        recorder.joint_tick(t, commanded, state)
        positions, quats = bus.module_poses()
        recorder.pose_tick(t + 1.0 / rate, positions, quats)  # poses after this tick's period
        roots.append(positions[0])

    try:
        with bus:
            log = play(
                bus,
                WaveController(robot.wave_params()),
                duration,
                control_rate_hz=rate,
                ramp_speed=ramp_speed or float("inf"),
                expected=expected_models(robot),
                on_tick=on_tick,
            )
    finally:
        recorder.close()
    start = int(round(warmup * rate)) - 1
    displacement = None
    if roots and 0 <= start < len(roots):
        displacement = float(np.linalg.norm(roots[-1][:2] - roots[start][:2]))
    return PlayOutcome(log, recorder.path, tuple(recorder.warnings), displacement)
