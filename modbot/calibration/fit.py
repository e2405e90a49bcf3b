"""Fitting the simulated servo to a bench record with scipy.optimize.least_squares.

The residual is the simulated minus the measured angle at every measured instant, the
simulation being one servo module on the bench (simulation.servo_bench) under exactly the
goals the bench sent, when it sent them. Fitted: the compliance slope (the position gain),
the no-load speed (the back-EMF damping, hence the top speed), the armature (the response's
lag), the dry friction (the dead band) and the command delay — and the stall torque when a
load arm makes it observable (unloaded, torque and inertia only appear as their ratio, so
the stall torque stays at the datasheet's, scaled by the bench's torque limit). Bounded,
in log space for the positive scales; the Jacobian's columns are simulated in one batched
`mujoco.rollout`.

The dead time is two fits: MuJoCo's actuator delay is smooth in the delay from one physics
step up, but any delay above 0 and below a step acts as a whole step. So the fit without a
dead time (delay 0: no control history) and the fit with one (delay from one timestep up)
each start from the best point of the grid in their branch, and the better one is kept.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import mujoco
import numpy as np
from scipy.optimize import least_squares

from modbot.calibration.record import BenchRecord
from modbot.simulation.physics import PhysicsSettings, default_physics
from modbot.simulation.servo import ServoParams
from modbot.simulation.servo_bench import Load, bench_model, simulate_bench

#: Fitted parameters: (low, high, log scale) — or the scale of a linear one.
BOUNDS: dict[str, tuple[float, float, bool, float]] = {
    "compliance_slope": (0.01, 1.5, True, 1.0),
    "no_load_speed": (0.3, 40.0, True, 1.0),
    "armature": (2e-5, 0.5, True, 1.0),
    "frictionloss": (0.0, 1.0, False, 0.1),
    "delay": (0.0, 0.15, False, 0.01),
    "stall_torque": (0.05, 10.0, True, 1.0),
}
UNLOADED = ("compliance_slope", "no_load_speed", "armature", "frictionloss", "delay")
LOADED = (*UNLOADED, "stall_torque")
#: Step of the finite differences, in the fitted coordinates.
DIFF_STEP = 1e-2
#: Default budget of the local fit (evaluations of the residual, Jacobians not counted).
MAX_EVALUATIONS = 40
#: The grid of starting points, simulated in one batch; the local fit starts from the best of
#: them. Delays (s); time constants of the speed's response (s), i.e. armature / damping,
#: since a servo's lag is what the armature buys; frictions as shares of the stall torque.
START_DELAYS = (0.0, 0.025, 0.05, 0.1)
START_TIME_CONSTANTS = (0.005, 0.02, 0.05, 0.1)
START_FRICTIONS = (0.0, 0.05, 0.15)


@dataclass(frozen=True)
class FitResult:
    """The fitted servo, the RMS error (rad) with the start and the fitted parameters, the
    wall time (s) and how many rollouts of the record it took."""

    params: ServoParams
    rms_before: float
    rms_after: float
    seconds: float
    evaluations: int


class _Problem:
    """The records, the fitted keys and the map between parameters and coordinates
    (`min_delay`: the delay's lower bound, when it is fitted)."""

    def __init__(
        self,
        records: Sequence[BenchRecord],
        start: ServoParams,
        keys: Sequence[str],
        physics: PhysicsSettings,
        min_delay: float = 0.0,
    ) -> None:
        self.records, self.start, self.keys, self.physics = list(records), start, tuple(keys), physics
        self.loads = list(dict.fromkeys(r.load for r in self.records))  # in order: the same sum every time
        self.rollouts = 0
        self._last: tuple[bytes, np.ndarray] | None = None
        low = {k: min_delay if k == "delay" else BOUNDS[k][0] for k in self.keys}
        self.lower = np.array([self._coord(k, low[k]) for k in self.keys])
        self.upper = np.array([self._coord(k, BOUNDS[k][1]) for k in self.keys])

    def _coord(self, key: str, value: float) -> float:
        _, _, log, scale = BOUNDS[key]
        return math.log(value) if log else value / scale

    def _value(self, key: str, x: float) -> float:
        _, _, log, scale = BOUNDS[key]
        return math.exp(x) if log else x * scale

    def x_of(self, params: ServoParams) -> np.ndarray:
        """The coordinates of `params` (clipped into the bounds)."""
        x = np.array([self._coord(k, getattr(params, k)) for k in self.keys])
        return np.asarray(np.clip(x, self.lower, self.upper), dtype=float)

    def params(self, x: np.ndarray) -> ServoParams:
        changes: dict[str, Any] = {k: self._value(k, float(v)) for k, v in zip(self.keys, x)}
        return replace(self.start, **changes)

    def _models(self, xs: Sequence[np.ndarray], load: Load | None) -> list[mujoco.MjModel]:
        return [bench_model(self.params(x), load, self.physics, max_delay=BOUNDS["delay"][1]) for x in xs]

    def residuals(self, xs: Sequence[np.ndarray]) -> np.ndarray:
        """(len(xs), samples) simulated minus measured, every record in turn."""
        parts = []
        for load in self.loads:
            models = self._models(xs, load)
            for r in (r for r in self.records if r.load == load):
                sim = simulate_bench(models, r.send_times, r.goals, r.sample_times, float(r.measured[0]))
                parts.append(sim - r.measured[None, :])
                self.rollouts += len(xs)
        return np.concatenate(parts, axis=1)

    def fun(self, x: np.ndarray) -> np.ndarray:
        """The residual at x (the last one is kept: least_squares asks for the Jacobian at
        the point it has just evaluated)."""
        key = np.asarray(x, dtype=float).tobytes()
        if self._last is None or self._last[0] != key:
            self._last = (key, np.asarray(self.residuals([x])[0], dtype=float))
        return self._last[1]

    def jac(self, x: np.ndarray) -> np.ndarray:
        steps = np.where(x + DIFF_STEP <= self.upper, DIFF_STEP, -DIFF_STEP)
        xs = [x + np.eye(len(x))[i] * steps[i] for i in range(len(x))]
        base = self.fun(x)
        return np.asarray(((self.residuals(xs) - base[None, :]) / steps[:, None]).T, dtype=float)


def top_speed(records: Sequence[BenchRecord]) -> float:
    """The fastest the servo was measured to turn (rad/s): the 99th percentile of its speed
    between samples, so a glitch does not count."""
    speeds = [np.abs(np.diff(r.measured) / np.maximum(np.diff(r.sample_times), 1e-6)) for r in records]
    return float(np.percentile(np.concatenate(speeds), 99))


def _starts(start: ServoParams, records: Sequence[BenchRecord]) -> list[ServoParams]:
    """Starting points for the local fit: the measured top speed, and a grid of delays,
    lags (the armature of each time constant) and frictions (dead bands)."""
    top = float(np.clip(top_speed(records), BOUNDS["no_load_speed"][0], BOUNDS["no_load_speed"][1]))
    lo, hi = BOUNDS["armature"][:2]
    out = [start]
    for delay in START_DELAYS:
        for tau in START_TIME_CONSTANTS:
            for share in START_FRICTIONS:
                friction = share * start.stall_torque
                speed = min(top * start.stall_torque / (start.stall_torque - friction), BOUNDS["no_load_speed"][1])
                armature = float(np.clip(tau * start.stall_torque / speed, lo, hi))  # tau = armature / damping
                out.append(replace(start, delay=delay, armature=armature, frictionloss=friction, no_load_speed=speed))
    return out


def rms(residual: np.ndarray) -> float:
    return float(np.sqrt(np.mean(residual**2))) if residual.size else math.nan


def fit_servo(
    records: Sequence[BenchRecord],
    start: ServoParams,
    *,
    physics: PhysicsSettings | None = None,
    max_evaluations: int = MAX_EVALUATIONS,
    clock: Callable[[], float] = time.perf_counter,
) -> FitResult:
    """Fit `start`'s free parameters to the records (the stall torque too when every record
    carried a load); the RMS errors are over every measured sample. `max_evaluations` is
    the budget of each of the two local fits."""
    if not records or any(r.sample_times.size < 10 for r in records):
        raise ValueError("a fit needs records with at least 10 measured samples")
    began = clock()
    ph = physics or default_physics()
    keys = LOADED if all(r.load is not None for r in records) else UNLOADED
    grid = _Problem(records, start, keys, ph)
    before = rms(grid.fun(grid.x_of(start)))
    starts = _starts(start, records)
    scores = [rms(r) for r in grid.residuals([grid.x_of(p) for p in starts])]
    rollouts = grid.rollouts
    best: tuple[float, ServoParams] | None = None
    for delayed in (False, True):
        branch = [k for k, p in enumerate(starts) if (p.delay > 0) == delayed]
        if not branch:
            continue
        first = starts[min(branch, key=lambda k: scores[k])]
        if delayed:  # smooth from one step up
            problem = _Problem(records, first, keys, ph, min_delay=ph.timestep)
        else:  # no dead time: the delay is not a coordinate at all
            problem = _Problem(records, replace(first, delay=0.0), [k for k in keys if k != "delay"], ph)
        result = least_squares(
            problem.fun,
            problem.x_of(first),
            jac=problem.jac,
            bounds=(problem.lower, problem.upper),
            method="trf",
            x_scale="jac",
            max_nfev=max_evaluations,
            xtol=1e-6,
            ftol=1e-8,
        )
        after = rms(problem.fun(result.x))
        rollouts += problem.rollouts
        if best is None or after < best[0]:
            best = (after, problem.params(result.x))
    assert best is not None
    after, fitted = best
    if not after <= before:  # never hand back something worse than the start
        fitted, after = start, before
    return FitResult(fitted, before, after, clock() - began, rollouts)
