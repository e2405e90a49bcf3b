"""benchmarks/transfer.py's figure 6: `calibrate --robot` on every test world, what it knows.

On each test world the plays of the nominal seed-1 run's 1st, 3rd, ... 9th best elites are
fitted (`modbot.calibration.robot.calibrate_from_recordings`, what `calibrate --robot` runs:
its default keys, friction, stall torque, no-load speed, mass, dead time and dead band) and the other 5
are predicted on the bench's control path, with the shipped physics and with the fitted
world (benchmarks/closed_loop.py `predictions`, as `cells --risk` evaluates). A key's true
value is the test world's: its floor friction factor, servo factors, mass factor (every
module; one module of each robot is x1.3 more), dead time (the servo's; the twin's latching of
Present Position adds up to a step on top, calibration.md) and dead band (its own and half its
backlash: one band, the twin's and the fit's model).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from closed_loop import best_cells, in_processes, predictions

from modbot.calibration.robot import calibrate_from_recordings
from modbot.robot.source import robot_from_cell
from modbot.simulation.world import World
from transfer import Figure, Played, median

#: Which value of a test world each fitted key is (its true value).
TRUE_KEY = {"friction": "friction", "stall_torque": "stall_torque", "no_load_speed": "no_load_speed", "mass": "mass"}


@dataclass(frozen=True)
class FitJob:
    run: Path
    world: int
    fitted: tuple[tuple[tuple[int, int], Path], ...]
    held: tuple[tuple[tuple[int, int], Path], ...]


@dataclass(frozen=True)
class Fitted:
    world: int
    values: dict[str, float]
    interval: dict[str, tuple[float, float]]
    correlation: dict[tuple[str, str], float]
    suggestions: tuple[str, ...]
    fitted_world: World
    seconds: float
    rollouts: int


def fit_job(job: FitJob) -> Fitted:
    def robot(cell: tuple[int, int]):  # type: ignore[no-untyped-def]
        return robot_from_cell(cell, job.run).robot

    t0 = time.perf_counter()
    cal = calibrate_from_recordings([(robot(c), p) for c, p in job.fitted], [(robot(c), p) for c, p in job.held])
    spread = cal.uncertainty
    assert spread is not None
    return Fitted(
        job.world,
        dict(cal.fit.values),
        dict(spread.interval),
        dict(spread.correlation),
        spread.suggestions,
        cal.world,
        time.perf_counter() - t0,
        cal.fit.rollouts,
    )


def true_value(key: str, values: dict[str, float]) -> float:
    """A test world's value of a fitted key (the dead band: its own and half its backlash, the
    one band the twin and the fit model)."""
    if key == "deadband":
        return values["deadband"] + values["backlash"] / 2.0
    return values["delay"] if key == "delay" else values[TRUE_KEY[key]]


def figure_calibration(
    run: Path, plays: Sequence[Played], worlds: list[dict[str, float]], n: int, workers: int
) -> Figure:
    """6: on every test world, fit from the plays of the 1st, 3rd, ... of the n best that ran to
    their end there, check the intervals and the error predicting the others that did (fitted
    from every recording with goals, stopped ones too, the held-out error fell 1.28x median
    where from whole plays it fell 2.07x: a stop and its ramp-down are no gait to fit)."""
    cells = best_cells(run, n)
    by = {(p.cell, p.world): p for p in plays if p.run == run.name}
    jobs = []
    for w in range(len(worlds)):  # whole plays: one the bench stopped holds its stop and ramp-down, or nothing
        ran = [c for c in cells if by[(c, w)].stopped is None]
        fit_cells, check = ran[0::2], ran[1::2]
        fit_plays, held_plays = (tuple((c, by[(c, w)].recording) for c in part) for part in (fit_cells, check))
        jobs.append(FitJob(run, w, fit_plays, held_plays))
    t0 = time.perf_counter()
    fits: list[Fitted] = list(in_processes(fit_job, jobs, workers))
    print(f"\n[6] calibrate --robot on {len(fits)} test worlds ({time.perf_counter() - t0:.0f} s):")
    inside: dict[str, int] = {}
    gains = []
    for f, job in zip(fits, jobs, strict=True):
        truth = worlds[f.world]
        check = [c for c, _ in job.held]
        marks = []
        for key, (lo, hi) in f.interval.items():
            t = true_value(key, truth)
            ok = lo - 1e-9 <= t <= hi + 1e-9
            inside[key] = inside.get(key, 0) + int(ok)
            marks.append(f"{key} {f.values[key]:.3g} ({lo:.3g}..{hi:.3g}; true {t:.3g}{'' if ok else ' OUTSIDE'})")
        print(
            f"  world {f.world} ({len(job.fitted)} plays fitted, {len(check)} held out; {f.seconds:.0f} s, "
            f"{f.rollouts} simulations): " + ", ".join(marks)
        )
        strong = [f"{a}~{b} {c:+.2f}" for (a, b), c in f.correlation.items() if abs(c) >= 0.7]
        if strong:
            print(f"    correlated: {', '.join(strong)}")
        for s in f.suggestions:
            print(f"    suggests: {s}")
        held = {c: by[(c, f.world)] for c in check}
        shipped, fitted, gain = predictions(run, check, held, f.fitted_world, workers, bench_path=True)
        gains.append(gain)
        print(f"    held-out median error {median(shipped):.4f} -> {median(fitted):.4f} m ({gain:.2f}x)")
    n = len(fits)
    covered = ", ".join(f"{k} {v} of {n}" for k, v in inside.items())
    ok = all(v >= min(4, n - 1) for v in inside.values()) and median(gains) >= 2.0
    result = (
        f"true value inside the interval: {covered}; held-out error on the bench's path falls "
        + ", ".join(f"{g:.2f}x" for g in gains)
        + f" (median {median(gains):.2f}x)"
    )
    return Figure(6, "calibration knows what it cannot tell apart", result, ok and not math.isnan(median(gains)))
