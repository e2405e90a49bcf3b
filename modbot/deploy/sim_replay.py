"""The same play in MuJoCo: a real play's goals, on its own tick times, through the simulator.

After a play on the bench, the robot's MuJoCo model (with the shipped servo or a calibrated
profile) starts at rest in the start pose the bench ramped to (held for SETTLE_S first, so it
stands on the floor as the real robot did), holds each goal the bench sent
from the physics step it was sent in, and is read at the instants the bench read its servos
(simulation.replay: one rollout). Per joint, the RMS difference between the simulated and
the measured angles is the reality gap of the servo model on this gait.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from modbot.assembly.robot_file import RobotFile
from modbot.hardware.playback.loop import PlaybackLog
from modbot.simulation.builder import build_model, start_pose_qpos
from modbot.simulation.physics import PhysicsSettings, default_physics
from modbot.simulation.replay import goal_controls, initial_state, rollout_qpos, sample
from modbot.simulation.servo import ServoParams
from modbot.simulation.world import World

#: How long the simulated robot holds the start pose before t = 0 (s): it is built just
#: above the floor, and the bench's robot stood at rest there after its ramp.
SETTLE_S = 1.0


@dataclass(frozen=True)
class SimReplay:
    """The simulated play: joint angles (T, J) at the bench's read instants (NaN where the
    bench read nothing), and module positions (T, n, 3) / wxyz quaternions (T, n, 4) at
    the tick times."""

    angles: np.ndarray
    positions: np.ndarray
    quats: np.ndarray


@dataclass(frozen=True)
class JointGap:
    """Simulated minus measured angle of one joint: samples compared, RMS and max (rad)."""

    servo_id: int
    samples: int
    rms: float
    max: float

    def text(self) -> str:
        if not self.samples:
            return f"ID {self.servo_id}: not measured"
        return f"ID {self.servo_id}: RMS {self.rms:.3f} rad, max {self.max:.3f} rad ({self.samples} samples)"

    def to_dict(self) -> dict[str, Any]:
        finite = math.isfinite(self.rms)
        return {
            "id": self.servo_id,
            "samples": self.samples,
            "rms_rad": self.rms if finite else None,
            "max_rad": self.max if finite else None,
        }


def replay_log(
    robot: RobotFile,
    log: PlaybackLog,
    physics: PhysicsSettings | None = None,
    servo: ServoParams | None = None,
    world: World | None = None,
) -> SimReplay:
    """Simulate the robot under the goals of `log` (see the module docstring), in `world`
    (None: the shipped floor, masses and servo values)."""
    ph = physics or default_physics()
    built = build_model(robot.phenotype(), ph, servo=servo, world=world)
    model, dt = built.model, ph.timestep
    n = len(log.times)
    sent = log.sent if log.sent is not None else log.times
    when = log.sampled if log.sampled is not None else np.broadcast_to(log.times[:, None], log.measured.shape)
    finite = when[np.isfinite(when)]
    end = max(float(finite.max()) if finite.size else 0.0, float(log.times.max()) if n else 0.0) + dt
    qpos0, start = start_pose_qpos(model, built.phenotype)
    controls = goal_controls(sent, log.commanded, dt, end) if n else np.tile(start, (1, 1))
    settle = int(round(SETTLE_S / dt))  # the robot comes to rest on the floor in its start pose first
    held = np.tile(controls[0], (settle, 1))
    qpos = rollout_qpos([model], initial_state(model, qpos0, controls[0]), np.vstack([held, controls]))[0][settle:]
    qadr = [int(model.jnt_qposadr[model.actuator_trnid[a, 0]]) for a in range(model.nu)]
    angles = np.full(log.measured.shape, np.nan)
    for j, adr in enumerate(qadr):
        ok = np.isfinite(when[:, j])
        if ok.any():
            angles[ok, j] = sample(qpos[:, adr], dt, when[ok, j])
    data = mujoco.MjData(model)
    bodies = np.array(built.module_bodies)
    positions = np.empty((n, len(bodies), 3))
    quats = np.empty((n, len(bodies), 4))
    for k, t in enumerate(log.times):
        data.qpos[:] = qpos[min(int(round(t / dt)), qpos.shape[0] - 1)]
        mujoco.mj_kinematics(model, data)
        positions[k], quats[k] = data.xpos[bodies], data.xquat[bodies]
    return SimReplay(angles, positions, quats)


def sim_vs_real(log: PlaybackLog, replay: SimReplay, ids: Sequence[int]) -> tuple[JointGap, ...]:
    """Per joint, the simulated minus the measured angle where the bench read it."""
    measured = log.measured if log.failed is None else np.where(log.failed[:, None], np.nan, log.measured)
    out = []
    for j, servo_id in enumerate(ids):
        d = replay.angles[:, j] - measured[:, j]
        d = d[np.isfinite(d)]
        if not d.size:
            out.append(JointGap(servo_id, 0, math.nan, math.nan))
        else:
            out.append(JointGap(servo_id, int(d.size), float(np.sqrt(np.mean(d**2))), float(np.abs(d).max())))
    return tuple(out)
