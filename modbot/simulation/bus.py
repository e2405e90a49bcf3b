"""The MuJoCo backend of the servo bus: the simulated modules of a built robot.

Goals become the position actuators' controls, `advance(dt)` steps the physics, and
torque off disables actuation (the joints keep their back-EMF damping, like a shorted
motor). The same playback loop and clamped wave controller that drive real servos drive
these, so a simulated and a real recording of one robot line up.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from modbot.hardware.bus import JointState, ServoBus
from modbot.hardware.channels import ServoChannel
from modbot.hardware.control_tables import AX_18A
from modbot.simulation.builder import RobotModel
from modbot.simulation.dead_band import actuator_controls, joint_forces


def default_channels(n_joints: int) -> list[ServoChannel]:
    """IDs 1..n in joint order, AX-18A: the mapping a robot file gives by default."""
    return [ServoChannel(i + 1, AX_18A) for i in range(n_joints)]


class MujocoBus(ServoBus):
    """Simulated servos; robot time is simulation time, advanced in whole physics steps."""

    def __init__(self, robot: RobotModel, channels: Sequence[ServoChannel] | None = None) -> None:
        super().__init__(channels or default_channels(robot.n_joints))
        if robot.n_joints != self.n_joints:
            raise ValueError(f"robot has {robot.n_joints} joints but {self.n_joints} channels were given")
        self.robot = robot
        self.model = robot.model
        self.data: mujoco.MjData | None = None
        joints = robot.n_joints
        self._qadr = np.array(
            [self.model.jnt_qposadr[self.model.actuator_trnid[a, 0]] for a in range(joints)], dtype=int
        )
        self._stall = np.abs(self.model.actuator_forcerange[:joints]).max(axis=1)
        self._steps = 0

    def open(self) -> None:
        """A fresh simulation state at the model's initial pose (robot time 0)."""
        if self.data is None:
            self.data = mujoco.MjData(self.model)
            mujoco.mj_forward(self.model, self.data)
            self._steps = 0

    def set_state(self, state: np.ndarray) -> None:
        """Start from this full physics state (simulation/bench_start.py: the slumped robot),
        at robot time 0."""
        d = self._d()
        mujoco.mj_setState(self.model, d, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        d.time = 0.0
        mujoco.mj_forward(self.model, d)
        self._steps = 0

    def close(self) -> None:
        """Drop the simulation state."""
        self.data = None

    def _d(self) -> mujoco.MjData:
        if self.data is None:
            raise RuntimeError("the simulated bus is not open")
        return self.data

    def _probe(self, ids: Sequence[int]) -> dict[int, str | None]:
        """The simulated robot has exactly its channels' servos: their models, None elsewhere."""
        models = self.expected_models()
        return {i: models.get(i) for i in ids}

    def _mismatch_prefix(self) -> str:
        return "simulated robot does not match"

    def set_torque(self, enabled: bool) -> None:
        """Torque off disables actuation; the joints keep their damping (a shorted motor)."""
        flag = int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)
        if enabled:
            self.model.opt.disableflags &= ~flag
        else:
            self.model.opt.disableflags |= flag

    @property
    def torque_enabled(self) -> bool:
        """Whether the actuators act (set_torque(True) since the last release)."""
        return not self.model.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)

    def _send_goals(self, goals_rad: np.ndarray) -> None:
        """The clamped goals become the position actuators' controls."""
        self._d().ctrl[:] = actuator_controls(self.model, goals_rad)

    def read_state(self) -> JointState:
        """Joint angles and actuator load (fraction of stall); voltage, temperature NaN."""
        d = self._d()
        n = self.n_joints
        load = joint_forces(self.model, d.actuator_force) / self._stall if n else np.zeros(0)
        nan = np.full(n, np.nan)
        return JointState(d.qpos[self._qadr].copy(), load, nan, nan.copy(), float(d.time))

    def clock(self) -> float:
        """Simulation time as whole steps x timestep (exactly the evaluation's k * dt)."""
        return self._steps * float(self.model.opt.timestep)

    def advance(self, dt: float) -> float:
        """Step the physics by dt in whole timesteps (at least one); returns simulation time."""
        d = self._d()
        steps = max(1, int(round(dt / self.model.opt.timestep)))
        for _ in range(steps):
            mujoco.mj_step(self.model, d)
        self._steps += steps
        return float(d.time)

    # --- simulation-only views, for logging ---------------------------------------------
    # After mj_step, qpos is the new state but xpos/xquat still describe the old one, so
    # positions come from qpos (root) or from a fresh forward-kinematics pass (modules).
    def root_position(self) -> np.ndarray:
        """The root module's position now (its free joint's translation)."""
        position: np.ndarray = self._d().qpos[0:3].copy()
        return position

    def module_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """(n_modules, 3) positions and (n_modules, 4) wxyz quaternions of every module body now."""
        d = self._d()
        mujoco.mj_kinematics(self.model, d)
        ids = np.array(self.robot.module_bodies)
        return d.xpos[ids].copy(), d.xquat[ids].copy()
