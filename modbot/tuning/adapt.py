"""`modbot adapt` and `modbot.adapt`: a damaged robot's gait found over its gait map (docs/adapt.md).

    adapted = adapt(AdaptRequest(robot=RobotName("robot.yaml"), gaits="gaits/a", out="adapt/a", sim=True))
    adapted.result.best.distance, adapted.result.best_file, adapted.result.stopped

Everything but the proposer is `tune`'s (tuning/session.py `plan_trials`): the robot and the
bench, the bounds, the measure, the start gate, the transfer log, the resumable trial store
and each trial through the play session. The proposer is map-based Bayesian optimisation
(`modbot.adaptation.MapBayesOpt`) over the map's elites that lie inside the bench's bounds:
each trial plays the gait of highest upper confidence bound, its measured distance is told,
and the adaptation stops at the criterion or at `trials`. The store's "generation" column
holds the gait's index among the candidates, and its settings the map's digest and the
optimiser's settings, so a resume replays the stored trials into the same proposals (else a
one-line refusal) and a folder holding a tune or an adaptation over another map is refused.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from modbot.adaptation import BayesSettings, MapBayesOpt
from modbot.adaptation.optimiser import MAX_TRIALS, PRIORS, STOP_BOUNDS
from modbot.errors import ModbotError
from modbot.events import SILENT, Events
from modbot.gaits.stored import StoredGaitMap, load_gait_map
from modbot.robot.file import RobotFile
from modbot.robot.source import RobotChoice
from modbot.storage.tune_store import StoredTrial
from modbot.tuning.request import TuneRequest
from modbot.tuning.run import TuneResult
from modbot.tuning.search import Bounds
from modbot.tuning.session import Ask, plan_trials


@dataclass(frozen=True, kw_only=True)
class AdaptRequest(TuneRequest):
    """An adaptation of `robot` over the gait map in `gaits` (a `modbot gaits` folder of the
    same body) into `out`: at most `trials` (default 20), each `seconds` of gait; `prior`
    "map" (the map's fitness, Cully et al.) or the ablation's "data" / "zero"; `stop_on`
    "mean" (the paper's criterion), "ucb" or "none" (the cap only). Everything else as a tune
    (TuneRequest: the measure, the bench, the start, the world of `sim`)."""

    gaits: str | os.PathLike[str]
    trials: int = 20
    prior: str = "map"
    stop_on: str = "mean"

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "gaits", Path(os.fspath(self.gaits)))
        if not isinstance(self.trials, int) or self.trials > MAX_TRIALS:
            raise ModbotError(f"--trials of an adaptation must be an integer in 1..{MAX_TRIALS}, got {self.trials}")
        if self.prior not in PRIORS:
            raise ModbotError(f"--prior is one of {', '.join(PRIORS)}, not {str(self.prior)[:40]!r}")
        if self.stop_on not in STOP_BOUNDS:
            raise ModbotError(f"--stop-on is one of {', '.join(STOP_BOUNDS)}, not {str(self.stop_on)[:40]!r}")

    def settings(self) -> BayesSettings:
        return BayesSettings(prior=self.prior, stop_on=self.stop_on, max_trials=self.trials)


@dataclass(frozen=True)
class Adapted:
    """A finished adaptation: its trials (a TuneResult: best, best.yaml, why it stopped), the
    robot, the map it searched and the map's indices of its candidate gaits."""

    result: TuneResult
    choice: RobotChoice
    gaits: StoredGaitMap
    candidates: tuple[int, ...]

    def gait_of(self, trial: StoredTrial) -> int:
        """The map's elite (index into `gaits.elites`) that `trial` played."""
        return self.candidates[trial.generation]


class MapTrials:
    """The trial proposer of an adaptation: MapBayesOpt over `params` (the candidates' waves),
    `descriptors` and `fitness` (their duty factors and simulated distance)."""

    def __init__(
        self, params: np.ndarray, descriptors: np.ndarray, fitness: np.ndarray, settings: BayesSettings, seed: int
    ) -> None:
        self.params = params
        self.opt = MapBayesOpt(descriptors, fitness, settings, seed=seed)

    def settings(self) -> str | None:
        bayes = self.opt.settings.to_dict()
        bayes.pop("max_trials")  # the cap is the loop's: a larger --trials goes on with the same proposals
        return json.dumps({"map": self.opt.fingerprint(), "bayes": bayes}, sort_keys=True)

    def replay(self, done: list[StoredTrial]) -> None:
        for t in done:
            if not 0 <= t.generation < len(self.params) or not np.allclose(
                t.params, self.params[t.generation], rtol=0, atol=1e-12
            ):
                raise ModbotError(f"trial {t.k} is not a gait of this map: the store was edited")
        self.opt.replay([(t.generation, t.distance) for t in done])

    def next(self, k: int) -> tuple[int, np.ndarray, str]:
        p = self.opt.ask()
        what = f"gait {p.index} of the map, expected {p.mean:.3f} +- {p.sigma:.3f} m"
        return p.index, self.params[p.index], what

    def record(self, k: int, distance: float) -> None:
        self.opt.tell(distance)

    def stop(self) -> str | None:
        stop = self.opt.stop()
        if stop is None or stop.reason != "expected":
            return None  # the trial cap is the loop's
        return (
            f"adapt: stopped after {self.opt.trials} trials: the best measured, {stop.best:.4f} m, is at least "
            f"{self.opt.settings.stop_fraction:g} of the best the model expects of any gait ({stop.threshold:.4f} m)"
        )


def same_body(a: RobotFile, b: RobotFile) -> bool:
    """True when two robot files are one body (modules, places, orientations and joints)."""

    def body(r: RobotFile) -> list[tuple[str, str, int]]:
        return [(m.path, m.type, int(m.orientation)) for m in r.phenotype().modules]

    return body(a) == body(b) and len(a.joints) == len(b.joints)


def candidates(gaits: StoredGaitMap, bounds: Bounds) -> tuple[int, ...]:
    """The map's elites a bench of these bounds can play (all, for a map made with its config)."""
    return tuple(k for k, e in enumerate(gaits.elites) if bounds.contains(np.asarray(e.params, dtype=float)))


def camera_followable(gaits: StoredGaitMap, robot: RobotFile, chosen: tuple[int, ...]) -> tuple[int, ...]:
    """The gaits of `chosen` that keep the robot marker facing a camera above for FACING_ENOUGH
    of the fitness window in simulation (simulation/marker_view.py, the assembly guide's rule):
    a gait that rocks the marker away gives the camera no distance, and the twin and a
    careful bench replay it alike, so its retries fail too and end the adaptation. All of
    them when the robot has no place for the marker."""
    from modbot.robot.file import module_names, robot_with
    from modbot.simulation.marker_place import marker_place
    from modbot.simulation.marker_view import FACING_ENOUGH, facing_up_share

    phenotype = robot.phenotype()
    place = marker_place(phenotype, module_names(phenotype, {}), lift=False)
    if place is None:
        return chosen
    shares = [
        facing_up_share(robot_with(robot, np.asarray(gaits.elites[k].params, dtype=float)).phenotype(), place)
        for k in chosen
    ]
    return tuple(k for k, share in zip(chosen, shares, strict=True) if share >= FACING_ENOUGH)


def map_proposer(
    gaits: StoredGaitMap,
    robot: RobotFile,
    bounds: Bounds,
    settings: BayesSettings,
    seed: int,
    events: Events,
    *,
    camera: bool = False,
) -> tuple[MapTrials, tuple[int, ...]]:
    """The proposer over the gaits of `gaits` that `robot`'s bench (`bounds`) can play (and,
    measured by a `camera`, that the camera can follow: camera_followable), and their indices in
    the map; refused for a map of another body or with no such gait."""
    if not same_body(gaits.robot, robot):
        raise ModbotError(f"{gaits.path}: this gait map is of another body than ROBOT: make one with `modbot gaits`")
    chosen = candidates(gaits, bounds)
    if not chosen:
        raise ModbotError(f"{gaits.path}: no gait of this map is inside the bench's joint limits (map it with them)")
    if len(chosen) < len(gaits.elites):
        events.warning(
            f"adapt: {len(gaits.elites) - len(chosen)} of the map's {len(gaits.elites)} gaits leave the bench's joint "
            "limits and are left out (make the map with --hardware)"
        )
    if camera:
        followed = camera_followable(gaits, robot, chosen)
        if not followed:
            events.warning("adapt: every gait of the map rocks the robot marker away from a camera above: all kept")
        elif len(followed) < len(chosen):
            events.warning(
                f"adapt: {len(chosen) - len(followed)} of {len(chosen)} gaits rock the robot marker away from a camera "
                "above for more than a fifth of the window (in simulation) and are left out: the camera could not "
                "measure them"
            )
            chosen = followed
    index = list(chosen)
    params = np.array([gaits.elites[k].params for k in index], dtype=float)
    proposer = MapTrials(params, gaits.descriptors()[index], gaits.fitness()[index], settings, seed)
    best = float(gaits.fitness()[index].max())
    events.info(f"adapt: {len(index)} gaits of {gaits.path}, the best simulated {best:.4f} m")
    return proposer, chosen


def adapt(request: AdaptRequest, events: Events = SILENT, ask: Ask | None = None) -> Adapted:
    """Put the adaptation together (tune's paths, the map's proposer; see the module) and run it."""
    gaits = load_gait_map(Path(os.fspath(request.gaits)))
    plan, choice = plan_trials(request, events, ask, what="adapt")
    camera = plan.measure.kind == "camera"
    settings = request.settings()
    proposer, chosen = map_proposer(gaits, plan.robot, plan.bounds, settings, request.seed, events, camera=camera)
    plan.proposer = proposer
    return Adapted(plan.run(), choice, gaits, chosen)
