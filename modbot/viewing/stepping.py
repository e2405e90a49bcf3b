"""A robot simulated step by step exactly as `evaluate` simulates it, for eyes to follow.

`RobotSim` owns the physics step (the wave controller's setpoint at the step's start time,
then `mj_step`; after the run's bench start, when it has one), the fitness window
(t = warmup .. warmup + duration) and the root's path.
Stepped to t = warmup + duration it measures the same fitness as `evaluate`. `LiveSession`
adds what a person at the viewer needs: real-time pacing against an injected clock, pause
and reset. Neither needs a display; the viewer and the video renderer drive them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from modbot.control.wave import WaveController
from modbot.simulation.bench_start import bench_start
from modbot.simulation.builder import RobotModel
from modbot.simulation.dead_band import actuator_controls
from modbot.simulation.evaluate import EvalSettings

WARMUP = "warm-up"
MEASURING = "measuring"
DONE = "done"

#: The root's path keeps one point per this many seconds of simulated time.
PATH_INTERVAL = 0.04
#: GLFW key codes of the viewer's keys.
KEY_SPACE = 32
KEY_BACKSPACE = 259


@dataclass(frozen=True)
class WindowStatus:
    """Where the simulation is relative to the fitness window, and the distance so far."""

    phase: str  # WARMUP, MEASURING or DONE
    time: float  # simulated seconds since the start
    warmup: float
    end: float
    distance: float | None  # XY distance of the root from the window's start (final once DONE)

    def lines(self) -> list[str]:
        """Two short lines for an overlay or a caption."""
        head = f"t = {self.time:5.2f} s"
        window = f"fitness window {self.warmup:g}-{self.end:g} s"
        if self.phase == WARMUP:
            return [head, f"warm-up: {window} opens in {self.warmup - self.time:.1f} s"]
        if self.phase == MEASURING:
            return [head, f"{window}: root moved {self.distance or 0.0:.3f} m so far"]
        return [head, f"{window} closed: fitness {self.distance or 0.0:.4f} m"]


class RobotSim:
    """Steps a compiled robot with its wave controller, as the fitness evaluation does."""

    def __init__(self, robot: RobotModel, settings: EvalSettings, data: mujoco.MjData | None = None) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = data if data is not None else mujoco.MjData(self.model)
        self.controller = WaveController(robot.phenotype.wave_params())
        self.settings = settings
        self.dt = float(self.model.opt.timestep)
        self.start_step = int(round(settings.warmup / self.dt))
        self.end_step = int(round(settings.total / self.dt))
        self._path_every = max(1, int(round(PATH_INTERVAL / self.dt)))
        self.reset()

    def reset(self) -> None:
        """Back to t = 0: the robot as built, joints straight (or, with the run's bench start,
        slumped and ramped back to its start pose, simulation/bench_start.py: where the
        evaluation's gait begins), the path empty."""
        mujoco.mj_resetData(self.model, self.data)
        start = self.settings.start
        if start is not None and self.model.nu:
            state, ramp = bench_start(self.model, self.controller.setpoints(0.0), start)
            mujoco.mj_setState(self.model, self.data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
            for goals in ramp:  # before the gait's clock starts, as the evaluation's ramp
                self.data.ctrl[:] = actuator_controls(self.model, goals)
                mujoco.mj_step(self.model, self.data)
            self.data.time = 0.0
        mujoco.mj_forward(self.model, self.data)
        self.steps = 0
        self.window_start: np.ndarray | None = None
        self.window_end: np.ndarray | None = None
        self.path: list[np.ndarray] = [self.root_position()]
        self.path_steps: list[int] = [0]
        if self.start_step == 0:
            self.window_start = self.root_position()[:2].copy()

    @property
    def time(self) -> float:
        """Simulated seconds since the start (steps x dt, as the evaluation counts them)."""
        return self.steps * self.dt

    def root_position(self) -> np.ndarray:
        """The root's xyz (its free joint comes first in qpos)."""
        return np.array(self.data.qpos[0:3], dtype=float)

    def step(self) -> None:
        """One physics step with the controller's setpoint at the step's start time."""
        if self.model.nu:
            self.data.ctrl[:] = actuator_controls(self.model, self.controller.setpoints(self.time))
        mujoco.mj_step(self.model, self.data)
        self.steps += 1
        if self.steps == self.start_step:
            self.window_start = self.root_position()[:2].copy()
        if self.steps == self.end_step:
            self.window_end = self.root_position()[:2].copy()
        if self.steps % self._path_every == 0:
            self.path.append(self.root_position())
            self.path_steps.append(self.steps)

    def step_to(self, steps: int) -> int:
        """Step until `steps` steps have been made since the start; returns the number made."""
        made = 0
        while self.steps < steps:
            self.step()
            made += 1
        return made

    def path_split(self) -> tuple[np.ndarray, np.ndarray]:
        """The root's path (n, 3) before the window opened and since (they share a point)."""
        pts = np.array([*self.path, self.root_position()])
        steps = np.array([*self.path_steps, self.steps])
        k = int(np.searchsorted(steps, self.start_step, side="right"))
        return pts[: max(k, 1)], pts[max(k - 1, 0) :]

    def status(self) -> WindowStatus:
        """The window's phase and the root's XY distance from the window's start."""
        s = self.settings
        if self.steps < self.start_step or self.window_start is None:
            return WindowStatus(WARMUP, self.time, s.warmup, s.total, None)
        if self.window_end is not None:
            return WindowStatus(
                DONE, self.time, s.warmup, s.total, float(np.linalg.norm(self.window_end - self.window_start))
            )
        now = self.root_position()[:2]
        return WindowStatus(MEASURING, self.time, s.warmup, s.total, float(np.linalg.norm(now - self.window_start)))


class LiveSession:
    """RobotSim paced to a clock, with pause and reset, for the interactive viewer.

    `advance(now)` steps the simulation up to the clock's time (times `speed`); when the
    simulation falls more than `max_lag` seconds behind (a slow machine, a window being
    dragged) it drops the backlog instead of racing to catch up.
    """

    def __init__(
        self,
        sim: RobotSim,
        *,
        clock: Callable[[], float],
        speed: float = 1.0,
        max_lag: float = 0.25,
    ) -> None:
        if not (speed > 0 and math.isfinite(speed)):
            raise ValueError(f"speed must be a positive number, got {speed}")
        self.sim = sim
        self.clock = clock
        self.speed = speed
        self.max_lag = max_lag
        self.paused = False
        self._reset_requested = False
        self._toggle_at: float | None = None  # when Space was pressed, until the next advance
        self._anchor(clock())

    def _anchor(self, now: float) -> None:
        self._wall0 = now
        self._steps0 = self.sim.steps

    def _target(self, now: float) -> int:
        """The step count the clock says the simulation should have reached at `now`."""
        return self._steps0 + int((now - self._wall0) * self.speed / self.sim.dt + 1e-9)

    def toggle_pause(self) -> None:
        """Pause, or resume from where it paused, at the next advance (a pause takes no
        simulated time). Safe to call from the viewer's key thread."""
        self._toggle_at = None if self._toggle_at is not None else self.clock()

    def request_reset(self) -> None:
        """Back to t = 0 at the next advance (safe to call from the viewer's key thread)."""
        self._reset_requested = True

    def on_key(self, keycode: int) -> None:
        """The viewer's keys: Space pauses or resumes, Backspace resets (GLFW key codes)."""
        if keycode == KEY_SPACE:
            self.toggle_pause()
        elif keycode == KEY_BACKSPACE:
            self.request_reset()

    def advance(self, now: float | None = None) -> int:
        """Step up to the clock's time; returns the number of physics steps made."""
        now = self.clock() if now is None else now
        if self._toggle_at is not None:
            pressed, self._toggle_at = self._toggle_at, None
            if self.paused:  # resume: the time since the key press is simulated time again
                self.paused = False
                self._anchor(pressed)
            else:  # pause: first catch up to the key press
                self.sim.step_to(self._target(pressed))
                self.paused = True
        if self._reset_requested or self.sim.data.time < self.sim.time - self.sim.dt / 2:
            # our reset, or the viewer's own (its Backspace rewinds data.time)
            self._reset_requested = False
            self.sim.reset()
            self._anchor(now)
            return 0
        if self.paused:
            self._anchor(now)
            return 0
        target = self._target(now)
        lag_steps = int(self.max_lag / self.sim.dt)
        if target - self.sim.steps > lag_steps:  # drop the backlog: catch up by max_lag at most
            target = self.sim.steps + lag_steps
            self._wall0, self._steps0 = now, target
        return self.sim.step_to(target)

    def lines(self) -> list[str]:
        """Overlay text: time, the fitness window, pause state and the keys."""
        status = self.sim.status()
        state = "paused" if self.paused else ("running" if self.speed == 1 else f"running at {self.speed:g}x")
        return [*status.lines(), f"{state}   [Space] pause/resume   [Backspace] reset"]
