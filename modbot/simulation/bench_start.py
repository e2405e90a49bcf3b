"""The bench's start in the evaluation: what a robot does before a bench play's gait begins.

A bench play does not start where the paper's evaluation does (the robot as built, its servos
jumping into the gait at full torque while it drops onto the floor). The robot is set down in
its start pose (every joint at its gait's t = 0 angle, where the twin's reset and a tune's
trials leave it), sits on servos without torque while the play checks the bus and sets the
servos up, and slumps under its own weight; the play then switches torque on and ramps every
joint from where it slumped to the start pose at `ramp_speed` (hardware/playback/ramps.py)
before the gait's clock starts. The gait begins from a robot that has just lifted itself on
its servos, and its first seconds can load the servos differently from the evaluation's
start: on a weak supply, that decides whether the bench stops the play at its first second
(benchmarks/transfer.py: a robot the evaluation let walk 13 s, the twin stopped at 1.1 s).

`BenchStart` simulates that start the way the twin does: the limp joints keep their damping and
friction (twin/physics.py: Torque Enable off zeroes the actuator's gain, simulation/dead_band.py
`set_drive`; `copy.copy` of a model is a deep copy), the ramp's goals go straight from the
slumped angles to the gait's first goals, no joint faster than `ramp_speed`, each clamped to
the joint limits as the bus clamps it (the playback loop's ramp, step for step: `play --sim`
from this start measures the fitness), and the evaluation's clock, its protection and its
fitness window start where the gait does.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import rollout

from modbot.control.wave import JOINT_LIMITS
from modbot.simulation.builder import lift_onto_floor
from modbot.simulation.dead_band import actuator_controls, joint_count, set_drive
from modbot.simulation.replay import holding_state, initial_state

#: How long the robot sits limp before torque comes on (s): a bench play's checks and set-up
#: (the twin's reset to its first torque enable takes 2 s; the slump is over in well under 1).
SLUMP_S = 1.0
#: The ramp's joint speed (rad/s): a bench play's default (deploy/plays.py BenchPlay).
RAMP_SPEED = 0.5
#: The largest slump and ramp speed a start accepts (s, rad/s): beyond them a start is a typo.
MAX_SLUMP_S = 30.0
MAX_RAMP_SPEED = 10.0

_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS


@dataclass(frozen=True)
class BenchStart:
    """The bench's start (module docstring): `slump_s` s limp in the start pose, then a ramp
    to the gait's first goals at `ramp_speed` rad/s."""

    slump_s: float = SLUMP_S
    ramp_speed: float = RAMP_SPEED

    def __post_init__(self) -> None:
        if not (math.isfinite(self.slump_s) and 0.0 <= self.slump_s <= MAX_SLUMP_S):
            raise ValueError(f"the start's slump must be 0..{MAX_SLUMP_S:g} s, got {self.slump_s!r}")
        if not (math.isfinite(self.ramp_speed) and 0.0 < self.ramp_speed <= MAX_RAMP_SPEED):
            raise ValueError(
                f"the start's ramp speed must be in (0, {MAX_RAMP_SPEED:g}] rad/s, got {self.ramp_speed!r}"
            )


def start_qpos(model: mujoco.MjModel, first_goals: np.ndarray) -> np.ndarray:
    """The robot set down on the floor with every joint at its gait's first goal."""
    qpos = model.qpos0.copy()
    n = joint_count(model)
    joints = model.actuator_trnid[:n, 0]
    qpos[model.jnt_qposadr[joints]] = first_goals
    return lift_onto_floor(model, qpos)


def slumped_state(model: mujoco.MjModel, first_goals: np.ndarray, slump_s: float) -> np.ndarray:
    """The full physics state after `slump_s` s limp from the start pose (time reset to 0),
    every actuator's delay history holding the slumped angle (torque comes on where it is)."""
    limp = copy.copy(model)
    n = joint_count(model)
    zeros = np.zeros(n)
    set_drive(limp, zeros, zeros, zeros, enabled=np.zeros(n, dtype=bool))
    state = initial_state(model, start_qpos(model, first_goals), first_goals)
    steps = int(round(slump_s / model.opt.timestep))
    data = mujoco.MjData(model)
    if steps:
        out = np.empty((1, steps, state.size))
        controls = np.broadcast_to(actuator_controls(model, first_goals), (1, steps, model.nu))
        rollout.rollout(limp, mujoco.MjData(limp), state[None], np.ascontiguousarray(controls), nstep=steps, state=out)
        state = out[0, -1]
    mujoco.mj_setState(model, data, state, _STATE)
    data.time = 0.0
    return holding_state(model, data, np.clip(slumped_angles(model, data.qpos), *JOINT_LIMITS))


def slumped_angles(model: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """The servo joints' angles in `qpos`, as a bus reads them (not clamped)."""
    joints = model.actuator_trnid[: joint_count(model), 0]
    angles: np.ndarray = np.asarray(qpos, dtype=float)[model.jnt_qposadr[joints]].copy()
    return angles


def ramp_goals(
    start: np.ndarray, goal: np.ndarray, speed: float, timestep: float, limits: tuple[float, float] = JOINT_LIMITS
) -> np.ndarray:
    """(steps, joints) goals of a straight ramp from `start` (the angles read) to `goal`, one a
    physics step, no joint faster than `speed` rad/s, ending exactly at `goal` (none when it
    is there), each clamped to the joint limits as the bus clamps them: the playback loop's
    ramp (hardware/playback/ramps.py `Ramp`) on the physics step's grid."""
    distance = float(np.max(np.abs(goal - start))) if start.size else 0.0
    steps = int(math.ceil(distance / (speed * timestep)))
    if steps <= 0:
        return np.empty((0, start.size))
    total = steps * timestep
    fractions = np.minimum(1.0, (np.arange(steps) * timestep + timestep) / total)
    goals: np.ndarray = np.clip(start + np.outer(fractions, goal - start), *limits)
    return goals


def bench_start(model: mujoco.MjModel, first_goals: np.ndarray, start: BenchStart) -> tuple[np.ndarray, np.ndarray]:
    """(the state torque comes on in, the ramp's goals per step) of the bench's start."""
    state = slumped_state(model, first_goals, start.slump_s)
    angles = slumped_angles(model, state[1 : 1 + model.nq])
    return state, ramp_goals(angles, np.asarray(first_goals, dtype=float), start.ramp_speed, model.opt.timestep)
