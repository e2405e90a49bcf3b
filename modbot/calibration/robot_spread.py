"""What a robot-level fit cannot tell apart: each fitted key's uncertainty, the correlations
between keys, the plays that would separate them, and the fitted world as the centre of a
world distribution whose spread is that uncertainty (the next search's `--worlds`).

The uncertainty is the fit's Laplace approximation at its optimum: the residual's Jacobian J
(the fit's own finite differences, in its coordinates: log of a factor, a scaled value for
the dry friction) gives the covariance s^2 (J^T J)^-1, the weak prior included, with s^2 the
mean cost a play is left with at the optimum (2 x cost / plays, at least 1: each play's
residuals are normalised so it counts as about one observation, and a world that replays the
plays to within the residual's scales is as good as these plays can tell). Intervals are +-2
sd, in the key's own units. The dead time is discrete (the physics steps): its interval is
every step whose cost is within 2 s^2 of the best (Delta chi^2 = 4); every other key's is
widened the same way over a grid of its values, the others at their fit (PROFILE_GRID): the
Laplace approximation fails at a bound (the dead band's 0) and where the contacts make the
cost rough a step away. A widened interval widens the key's sd with it (a quarter of the
interval, in the fit's coordinate), so the distribution written has the interval's spread. Two
keys whose estimates correlate beyond 0.7 are, for these plays, one key; the suggestion names
the play that tells them apart.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from modbot.calibration.robot_fit import PARAMETERS, RobotFit, RobotProblem
from modbot.simulation.world_distribution import TRUNCATE_SD

#: Standard deviations either side of the fitted value an interval spans.
INTERVAL_SD = 2.0
#: Each key's interval is also scanned along a grid of its values (as the dead time's), the
#: others at their fit: every value whose cost is within 2 s^2 of the best is inside. A walking
#: robot's contacts make the cost rough, and the Laplace approximation's curvature, taken over
#: one finite-difference step, can say a key is pinned where the cost is flat a step further:
#: the dead band at its bound of 0 (its interval held the truth on 0 of 5 of
#: benchmarks/transfer.py's worlds without the scan), and the mass, which the coarse grid
#: does not vary (2 of 5 with the Laplace interval alone). PROFILE_GRID: the values scanned,
#: inside each key's bounds (factors: steps of 12 to 26 %, the whole range a bench has).
PROFILE_GRID: dict[str, tuple[float, ...]] = {
    "deadband": tuple(float(v) for v in np.linspace(0.0, 0.04, 9)),
    "friction": tuple(float(v) for v in np.geomspace(0.25, 4.0, 13)),
    "stall_torque": tuple(float(v) for v in np.geomspace(0.4, 2.5, 13)),
    "no_load_speed": tuple(float(v) for v in np.geomspace(0.4, 2.5, 13)),
    "mass": tuple(float(v) for v in np.geomspace(0.5, 2.0, 13)),
}
PROFILED = tuple(PROFILE_GRID)
#: |correlation| above which two keys are reported as not told apart.
CONFOUNDED = 0.7

#: The plays that separate two keys (by the pair, in sorted order), as a bench does them.
SEPARATING: dict[tuple[str, str], str] = {
    ("mass", "stall_torque"): (
        "a hold: the robot lifted onto a stand, its legs hanging and held still at several angles for a few "
        "seconds each (gravity loads each servo with a torque its mass alone sets), or a slow lift of one leg "
        "against gravity"
    ),
    (
        "mass",
        "no_load_speed",
    ): "a fast swing of a lifted leg (speed without the body's weight) beside the walking plays",
    ("no_load_speed", "stall_torque"): (
        "a slow sweep of a lifted leg (torque against gravity at low speed) and fast steps (top speed), or "
        "`modbot calibrate --port P --id N` on one servo for a servo profile"
    ),
    ("delay", "no_load_speed"): "small fast steps of one joint (a dead time shows before any speed builds up)",
    ("delay", "stall_torque"): "small fast steps of one joint with the robot lifted",
    ("deadband", "delay"): "small slow steps of one joint, each held (a dead band shows as steps that stop short)",
    (
        "deadband",
        "no_load_speed",
    ): "small slow steps of one joint, each held (a dead band shows as steps that stop short)",
    ("friction", "mass"): "a gait that slips (faster steps, a smoother floor), with the camera on it",
    ("friction", "stall_torque"): "a gait that slips (faster steps, a smoother floor), with the camera on it",
    ("friction", "no_load_speed"): "a gait that slips (faster steps, a smoother floor), with the camera on it",
}
GENERIC = "more plays of other gaits (other amplitudes and frequencies) of the same body"


@dataclass(frozen=True)
class Uncertainty:
    """Each fitted key's standard deviation (in its fit coordinate) and interval (its units), the
    correlations of the continuous keys, the residual scale s^2, and what to play next."""

    sd: dict[str, float]
    interval: dict[str, tuple[float, float]]
    correlation: dict[tuple[str, str], float]
    scale: float
    suggestions: tuple[str, ...]

    def lines(self, values: dict[str, float]) -> list[str]:
        """What the command prints."""
        units = {"frictionloss": " N·m", "delay": " s", "deadband": " rad"}
        out = [
            "uncertainty (+-2 sd): "
            + ", ".join(
                f"{k} {values[k]:.3g}{units.get(k, 'x')} ({lo:.3g}..{hi:.3g})" for k, (lo, hi) in self.interval.items()
            )
        ]
        pairs = [f"{a}~{b} {c:+.2f}" for (a, b), c in self.correlation.items() if abs(c) >= 0.5]
        if pairs:
            out.append(
                "correlated: " + ", ".join(pairs) + f" (beyond ±{CONFOUNDED:g}: these plays cannot tell them apart)"
            )
        out += [f"to separate them, play: {s}" for s in self.suggestions]
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "sd": self.sd,
            "interval": {k: list(v) for k, v in self.interval.items()},
            "correlation": {f"{a},{b}": c for (a, b), c in self.correlation.items()},
            "residual_scale": self.scale,
            "suggestions": list(self.suggestions),
        }


def uncertainty(problem: RobotProblem, fit: RobotFit) -> Uncertainty:
    """The fit's uncertainty at its optimum (module docstring); a few rollouts (one Jacobian,
    one scan of the dead time)."""
    keys = list(problem.keys)
    x = np.array([PARAMETERS[k].coord(fit.values[k]) for k in keys], dtype=float)
    plays = max(1, len(problem.replays))
    scale = max(1.0, 2.0 * fit.cost_after / plays)
    sd: dict[str, float] = {}
    interval: dict[str, tuple[float, float]] = {}
    correlation: dict[tuple[str, str], float] = {}
    if keys:
        jac = problem.jac(x)
        cov = scale * np.linalg.pinv(jac.T @ jac)
        sds = np.sqrt(np.maximum(np.diag(cov), 0.0))
        for k, xi, s in zip(keys, x, sds, strict=True):
            p = PARAMETERS[k]
            lo, hi = p.coord(p.lo), p.coord(p.hi)
            sd[k] = float(s)
            interval[k] = (float(p.value(max(lo, xi - INTERVAL_SD * s))), float(p.value(min(hi, xi + INTERVAL_SD * s))))
        for i, j in itertools.combinations(range(len(keys)), 2):
            denom = sds[i] * sds[j]
            c = float(cov[i, j] / denom) if denom > 0 else 0.0
            correlation[tuple(sorted((keys[i], keys[j])))] = c  # type: ignore[index]
    for k in PROFILED:
        if k in keys:
            interval[k] = _profile_interval(problem, x, keys.index(k), fit.values[k], interval[k], scale)
            p, (lo, hi) = PARAMETERS[k], interval[k]
            if lo > 0 or not p.log:  # the spread the distribution is written with: the interval's
                sd[k] = max(sd[k], (p.coord(hi) - p.coord(lo)) / (2.0 * INTERVAL_SD))
    if problem.fixed:
        interval["delay"], sd["delay"] = _delay_interval(problem, x, fit, scale)
    return Uncertainty(sd, interval, correlation, scale, _suggest(correlation, sd, keys))


def _profile_interval(
    problem: RobotProblem, x: np.ndarray, i: int, fitted: float, laplace: tuple[float, float], scale: float
) -> tuple[float, float]:
    """Key i's interval widened to every value of its profile grid whose cost (the others at
    their fit) is within 2 s^2 of the best, as the dead time's (one rollout each)."""
    p = PARAMETERS[problem.keys[i]]
    values = [v for v in PROFILE_GRID[problem.keys[i]] if p.lo <= v <= p.hi]
    xs = []
    for v in values:
        xv = x.copy()
        xv[i] = p.coord(float(v))
        xs.append(xv)
    costs = problem.costs([*xs, x])
    best = float(costs.min())
    inside = [float(v) for v, c in zip([*values, fitted], costs, strict=True) if c <= best + 2.0 * scale]
    return min(*inside, laplace[0]), max(*inside, laplace[1])


def _delay_interval(
    problem: RobotProblem, x: np.ndarray, fit: RobotFit, scale: float
) -> tuple[tuple[float, float], float]:
    """Every dead time whose cost at the fitted point is within 2 s^2 of the best (one rollout each)."""
    delays = problem.delays()
    costs = problem.costs([x] * len(delays), [{"delay": d} for d in delays])
    best = float(costs.min())
    inside = [d for d, c in zip(delays, costs, strict=True) if c <= best + 2.0 * scale]
    inside.append(fit.values["delay"])
    lo, hi = float(min(inside)), float(max(inside))
    return (lo, hi), (hi - lo) / (2.0 * INTERVAL_SD)


def _suggest(correlation: dict[tuple[str, str], float], sd: dict[str, float], keys: list[str]) -> tuple[str, ...]:
    out: list[str] = []
    for pair, c in sorted(correlation.items(), key=lambda item: -abs(item[1])):
        if abs(c) < CONFOUNDED:
            continue
        words = f"{pair[0]} and {pair[1]} (correlation {c:+.2f}): {SEPARATING.get(pair, GENERIC)}"
        if words not in out:
            out.append(words)
    loose = [k for k in keys if PARAMETERS[k].log and sd.get(k, 0.0) > 0.3]
    if loose:
        out.append(f"{', '.join(loose)} poorly determined (sd over 30 %): {GENERIC}")
    return tuple(out)


def distribution_document(values: dict[str, float], spread: Uncertainty) -> dict[str, Any]:
    """The fitted world as the centre of a world distribution (simulation/world_distribution.py):
    a factor log-normal with its fitted sd (in log space), the dead time and the dry friction a
    range over their interval; a key without spread keeps its value."""

    def value(key: str) -> Any:
        v = round(values[key], 6)
        s = spread.sd.get(key, 0.0)
        p = PARAMETERS[key]
        if s <= 0 or not math.isfinite(s):
            return v
        if p.log:  # truncated at 2 sd: inside the fit's bounds
            room = min(math.log(p.hi / v), math.log(v / p.lo)) / TRUNCATE_SD if v > 0 else 0.0
            s = min(s, room, 1.0)
            return {"lognormal": [v, round(s, 6)]} if s > 1e-6 else v
        lo, hi = spread.interval[key]
        return {"range": [round(lo, 6), round(hi, 6)]} if hi > lo else v

    doc: dict[str, Any] = {"format": "modbot-twin-world"}
    if "friction" in values:
        doc["floor"] = {"friction_scale": value("friction")}
    if "mass" in values:
        doc["mass"] = {"scale": value("mass")}
    servo: dict[str, Any] = {}
    scale = {k: value(k) for k in values if k not in ("friction", "frictionloss", "delay", "mass", "deadband")}
    if scale:
        servo["scale"] = scale
    actuator = {k: value(k) for k in ("delay", "frictionloss") if k in values}
    if actuator:
        servo["actuator"] = actuator
    if "deadband" in values:
        servo["deadband"] = value("deadband")
    if servo:
        doc["servo"] = servo
    return doc
