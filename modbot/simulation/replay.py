"""Simulate a log of goals: the goals a play sent, at the times it sent them, in MuJoCo.

A real play's log has goals written at measured times and angles read at other measured
times. To compare a simulation with it, the simulation holds each goal from the physics
step it was sent in, or from the step boundary nearest its arrival (zero-order hold on the
step grid, like the evaluation's controls), runs
all steps in one `mujoco.rollout` (several models at once when they share one size, e.g. a
fit's perturbed parameters) and reads the joint angles at the log's times by linear
interpolation between steps.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
from mujoco import rollout

from modbot.simulation.dead_band import actuator_controls

_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS


def goal_controls(
    send_times: np.ndarray, goals: np.ndarray, timestep: float, duration: float, *, nearest: bool = False
) -> np.ndarray:
    """(nstep, nu) controls: step k holds the last goal sent at or before k·timestep (the
    first goal before it was sent: the pose the play started from). `nearest`: the last
    goal sent before the middle of step k, i.e. each goal acts from the step boundary
    nearest the time it arrived (a servo acts on a goal when it arrives, not on a grid: the
    nearest boundary is the unbiased quantisation, within half a step)."""
    nstep = max(1, int(np.ceil(duration / timestep)))
    starts = np.arange(nstep) * timestep + (timestep / 2 if nearest else 0.0)
    index = np.searchsorted(np.asarray(send_times, dtype=float), starts + 1e-12, side="right") - 1
    return np.asarray(goals, dtype=float).reshape(len(send_times), -1)[np.clip(index, 0, None)]


def initial_state(model: mujoco.MjModel, qpos: np.ndarray, held: np.ndarray) -> np.ndarray:
    """The full physics state at rest at `qpos`, with every actuator's control history (a
    delayed servo's) holding `held`, as if those goals had been held for a long time."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    return holding_state(model, data, held)


def holding_state(model: mujoco.MjModel, data: mujoco.MjData, held: np.ndarray) -> np.ndarray:
    """`data`'s full physics state with every actuator's control, and a delayed one's whole
    control history, at the goals `held` (joint angles), as if held for a long time."""
    controls = actuator_controls(model, held)
    data.ctrl[:] = controls
    for a in range(model.nu):
        n = int(model.actuator_history[a, 0])
        if n:
            mujoco.mj_initCtrlHistory(model, data, a, None, np.full((n, 1), float(controls[a])))
    mujoco.mj_forward(model, data)
    state = np.empty(mujoco.mj_stateSize(model, _STATE))
    mujoco.mj_getState(model, data, state, _STATE)
    return state


def rollout_qpos(
    models: Sequence[mujoco.MjModel], state0: np.ndarray, controls: np.ndarray, warmstart: np.ndarray | None = None
) -> np.ndarray:
    """(nbatch, nstep + 1, nq) positions, the initial one first, of each model from state0
    under the same controls (per joint: a dead band's pairs take their joint's); `warmstart`:
    the solver's (qacc_warmstart) in state0, so that a state taken from a running simulation
    goes on exactly as it would have."""
    model = models[0]
    controls = actuator_controls(model, controls)
    nstep = controls.shape[0]
    data = mujoco.MjData(model)
    out = np.empty((len(models), nstep, state0.size))
    warm = None if warmstart is None else np.asarray(warmstart, dtype=float)[None]
    rollout.rollout(list(models), data, state0[None], controls[None], nstep=nstep, state=out, initial_warmstart=warm)
    qpos0 = np.broadcast_to(state0[1 : 1 + model.nq], (len(models), 1, model.nq))
    return np.concatenate([qpos0, out[:, :, 1 : 1 + model.nq]], axis=1)  # FULLPHYSICS: [time, qpos, ...]


def sample(trajectory: np.ndarray, timestep: float, times: np.ndarray) -> np.ndarray:
    """Values of a (..., nstep + 1) per-step trajectory at `times` (s), linearly interpolated."""
    grid = np.arange(trajectory.shape[-1]) * timestep
    flat = trajectory.reshape(-1, trajectory.shape[-1])
    out = np.vstack([np.interp(times, grid, row) for row in flat])
    return out.reshape(*trajectory.shape[:-1], len(times))
