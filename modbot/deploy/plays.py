"""What one play session needs, as records: a play on a bench's bus (`BenchPlay`), a play in
MuJoCo (`SimPlay`), and how a robot is simulated (`SimSetup`: the physics, the servo and the
world; a play in MuJoCo and the simulated replay of a bench play take it alike).

A use case builds them once its request is checked (deploy/play_robot.py, tuning/trial.py)
and hands them whole to `play_on_hardware` / `play_in_simulation` (deploy/session.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from modbot.hardware.config import HardwareConfig
from modbot.robot.file import RobotFile
from modbot.simulation.bench_start import BenchStart
from modbot.simulation.physics import PhysicsSettings
from modbot.simulation.servo import ServoParams
from modbot.simulation.world import World


@dataclass(frozen=True)
class SimSetup:
    """How the robot is simulated: `physics` (None: the shipped settings), `servo` (None: the
    shipped servo; a calibrated profile's actuator), `world` (None: the shipped floor, masses
    and servo values), and what the servo is called in a play's tracking JSON (`label`)."""

    physics: PhysicsSettings | None = None
    servo: ServoParams | None = None
    world: World | None = None
    label: str | None = None


@dataclass(frozen=True, kw_only=True)
class BenchPlay:
    """A play of `robot` on the bus of `port` as `config` describes it, for `duration` s of
    wave, recorded to `recording`; `with_sim`: then replayed in MuJoCo as it says (from the
    bench twin's own state with `twin_control`, HOST:PORT)."""

    robot: RobotFile
    port: str
    config: HardwareConfig
    duration: float
    recording: Path
    spawn: bool = False
    ramp_speed: float = 0.5
    strict_rate: bool = False
    with_sim: SimSetup | None = None
    twin_control: str | None = None


@dataclass(frozen=True, kw_only=True)
class SimPlay:
    """A play of `robot` through the MuJoCo backend for `duration` s, recorded to `recording`:
    at `rate_hz` (None: the physics rate) with a ramp at `ramp_speed` (None: the start's, or
    none), from the run's `start` (simulation/bench_start.py: slumped limp, then ramped to the
    start pose; None: the robot as built), exactly like the evaluation by default, so the
    root's displacement from `warmup` to the end is the fitness."""

    robot: RobotFile
    duration: float
    recording: Path
    rate_hz: float | None = None
    warmup: float = 2.0
    spawn: bool = False
    ramp_speed: float | None = None
    sim: SimSetup = field(default_factory=SimSetup)
    start: BenchStart | None = None
