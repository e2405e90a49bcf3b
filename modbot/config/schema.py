"""Run configurations: the paper's defaults per algorithm, user YAML merged on top, strictly
validated into a typed, frozen :class:`RunConfig`. Every error names the key and what was
expected, in one line."""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from modbot.config.bench_keys import protection_key, start_key
from modbot.config.servo_profile import ServoProfile, load_simulated_profile, parse_servo_profile
from modbot.config.world_keys import (
    DEFAULT_RECHECK_ELITES,
    DEFAULT_ROBUST,
    check_prune,
    pruning_by_default,
    robust_keys,
    world_key,
)
from modbot.errors import ConfigError
from modbot.genome.operators import Limits
from modbot.userfiles import parse_yaml, read_user_file
from modbot.validation import Section, Value, Wording, excerpt

if TYPE_CHECKING:  # the simulation (MuJoCo) is imported only when a run needs its settings
    from modbot.simulation.bench_start import BenchStart
    from modbot.simulation.evaluate import EvalSettings
    from modbot.simulation.protection import BenchProtection
    from modbot.simulation.world import World
    from modbot.simulation.world_distribution import WorldDistribution

ALGORITHMS: tuple[str, ...] = ("ea", "nsga2", "map-elites")
#: The algorithms with a fixed-size population (initial population = batch = population size).
POPULATION_ALGORITHMS: tuple[str, ...] = ("ea", "nsga2")

_TOP_KEYS = (
    "algorithm",
    "evaluations",
    "initial_population",
    "batch_size",
    "tournament_size",
    "morphological_mutation",
    "crossover",
    "controller_mutation",
    "controller_sigma",
    "max_generations",
    "evaluation",
    "limits",
)
_EVALUATION_KEYS = (
    "warmup",
    "duration",
    "timestep",
    "servo_profile",
    "control_rate_hz",
    "control_delay_s",
    "control_speed_limit",
    "control_torque_limit",
    "world",
    "worlds",
    "robust",
    "worlds_seed",
    "statistic",
    "redraw",
    "recheck",
    "recheck_elites",
    "prune",
    "sampling",
    "protection",
    "score_stopped",
    "start",
)
#: Longest control dead time a config may ask for (s).
MAX_CONTROL_DELAY_S = 1.0
#: Highest servo speed limit a config may ask for (rad/s): above it is a typo, not a servo.
MAX_CONTROL_SPEED = 100.0
_LIMITS_KEYS = ("max_modules", "max_depth")

#: Config messages quote the key and use Python's type names, as they always have:
#: ``c.yaml: 'crossover' = 1.5 is out of range [0, 1]``.
WORDING = Wording(
    top="config",
    wrong_type="'{path}' must be {expected}, got {got}",
    out_of_range="'{path}' = {value} is out of range {bounds}",
    not_one_of="'{path}' must be one of {options}, got {got}",
    unknown_key="unknown key '{key_path}' (allowed: {allowed})",
    missing_key="'{key_path}' is missing",
    problem="'{path}' {problem}",
    integer="int",
    number="float",
    finite="a finite float",
    string="str",
    mapping="a mapping",
)


@dataclass(frozen=True, kw_only=True)
class EvaluationConfig:
    """How each robot is evaluated: warm-up and measured seconds, the physics step (s), the
    servo (None: the shipped one of sim_models/modules.yaml; else a calibrated profile), and
    the control path: setpoints held at `control_rate_hz` (None: every physics step, the
    paper's) and applied `control_delay_s` late (a bench's dead time), with the speed limit
    (rad/s) and torque limit (fraction) a bench writes to its servos (None: not written);
    `world` a world file (floor friction, masses, servo values; None: the shipped physics,
    the paper's). `worlds`: a world distribution (docs/transfer.md): every robot is simulated
    in `robust` worlds drawn from it with `worlds_seed` (the run's seed) and scores their
    `statistic`: the same K worlds for every robot of the run, or with `redraw` K others every
    generation, the same for every robot of a generation (docs/transfer.md measured both: at
    the benchmark's budgets the redraw's best kept less of its fitness); with `recheck` M, the
    `recheck_elites` best of the map are simulated again at the run's end in M worlds of the
    distribution that the search never saw, out of the same budget (search/recheck.py); with
    `prune`, a MAP-Elites robot stops being simulated in more worlds once it cannot beat its
    cell's elite (search/pruning.py: the same run, cheaper); `sampling` how the K (and M)
    worlds are drawn: `independent` (the default) or `latin`, a Latin hypercube.
    `protection`: the bench's thermal protection (None: none; new runs have it, stored runs
    without the key keep none; its `score_stopped` what a gait it stops scores, the distance
    until the stop or 0). `start`:
    the bench's start (simulation/bench_start.py: slumped limp, ramped to the start pose, then
    the gait; None: the paper's drop into the gait; new runs have it, stored runs without the
    key keep the drop)."""

    warmup: float
    duration: float
    timestep: float
    servo_profile: ServoProfile | None = None
    control_rate_hz: float | None = None
    control_delay_s: float = 0.0
    control_speed_limit: float | None = None
    control_torque_limit: float | None = None
    world: World | None = None
    worlds: WorldDistribution | None = None
    robust: int | None = None
    worlds_seed: int | None = None
    statistic: str | None = None
    redraw: bool = False
    recheck: int = 0
    recheck_elites: int = DEFAULT_RECHECK_ELITES
    prune: bool = False
    sampling: str = "independent"
    protection: BenchProtection | None = None
    start: BenchStart | None = None

    @property
    def robust_count(self) -> int:
        """How many worlds every robot is simulated in (0 without a distribution: the one world)."""
        return 0 if self.worlds is None else (self.robust or DEFAULT_ROBUST)

    @property
    def latin(self) -> bool:
        """True when the run draws its worlds as a Latin hypercube (`sampling: latin`)."""
        return self.sampling == "latin"

    @property
    def recheck_cost(self) -> int:
        """Simulations the run keeps back from its search for the recheck (0: no recheck)."""
        return self.recheck * self.recheck_elites

    def recheck_settings(self) -> EvalSettings:
        """The recheck's settings: the search's, in `recheck` worlds of the distribution drawn
        from the run's worlds seed on a stream of their own (none of them a world the search drew)."""
        assert self.worlds is not None and self.recheck > 0
        drawn = self.worlds.draw_recheck(self.worlds_seed or 0, self.recheck, latin=self.latin)
        return dataclasses.replace(self.settings(), worlds=drawn)

    def worlds_line(self) -> str:
        """What the run simulates each robot in, in one line (`evolve`, `show`)."""
        if self.worlds is None:
            return "one world"
        from modbot.simulation.robust import DEFAULT_STATISTIC

        drawn = ("drawn afresh every generation" if self.redraw else "drawn once") + (
            " as a Latin hypercube" if self.latin else ""
        )
        return (
            f"{self.worlds.label()}: {self.robust_count} worlds a robot ({drawn}, with seed {self.worlds_seed or 0}), "
            f"fitness the {self.statistic or DEFAULT_STATISTIC} of their distances; varies {self.worlds.describe()}"
            + ("; a robot that cannot beat its cell's elite is not simulated in more worlds" if self.prune else "")
            + (f"; its {self.recheck_elites} best rechecked in {self.recheck} unseen worlds" if self.recheck else "")
        )

    @property
    def per_step_control(self) -> bool:
        """True for the paper's control path (then the stored config has no control keys)."""
        limits = (self.control_speed_limit, self.control_torque_limit)
        return self.control_rate_hz is None and self.control_delay_s == 0.0 and limits == (None, None)

    def settings(self, generation: int | None = None) -> EvalSettings:
        """The simulator's settings for these durations, this timestep, servo and control path;
        in a run that redraws its worlds, `generation`'s K worlds (None: the run's own draw,
        which names the distribution, seed and K in the result-reuse key)."""
        from modbot.simulation.control_path import ControlPath
        from modbot.simulation.evaluate import EvalSettings
        from modbot.simulation.physics import default_physics

        servo = self.servo_profile.actuator if self.servo_profile is not None else None
        control = None
        if not self.per_step_control:
            control = ControlPath(
                self.control_rate_hz, self.control_delay_s, self.control_speed_limit, self.control_torque_limit
            )
        physics = default_physics().with_timestep(self.timestep)
        settings = EvalSettings(self.warmup, self.duration, physics, servo, control, world=self.world)
        settings = dataclasses.replace(settings, protection=self.protection, start=self.start)
        if self.worlds is None:
            return settings
        seed = self.worlds_seed or 0
        if self.redraw and generation is not None:
            drawn = self.worlds.draw_generation(seed, generation, self.robust_count, latin=self.latin)
        else:
            drawn = self.worlds.draw(seed, self.robust_count, latin=self.latin)
        return dataclasses.replace(
            settings, world=self.worlds.centre(), worlds=drawn, statistic=self.statistic or settings.statistic
        )


@dataclass(frozen=True, kw_only=True)
class RunConfig:
    """A resolved, validated configuration of one run; `to_dict()` is what the run store keeps.

    `tournament_size` is None for MAP-Elites (its selection is uniform over the map).
    `evaluations` is the budget of simulations (a child identical to an evaluated robot
    reuses its result and is not counted); `max_generations`, when set, caps the number of
    generations however much budget is left.
    """

    algorithm: str
    evaluations: int
    initial_population: int
    batch_size: int
    tournament_size: int | None
    morphological_mutation: float
    crossover: float
    controller_mutation: float
    controller_sigma: float
    evaluation: EvaluationConfig
    limits: Limits
    max_generations: int | None = None

    @property
    def eval_settings(self) -> EvalSettings:
        """The evaluation settings every robot of the run is simulated with."""
        return self.evaluation.settings()

    @classmethod
    def from_mapping(cls, data: Any, source: str = "config") -> RunConfig:
        """Validate a complete config mapping (every key present); ConfigError names the key."""
        top = Value(data, source=source, error=ConfigError, wording=WORDING).mapping(allowed=_TOP_KEYS)
        algorithm = top["algorithm"].choice(ALGORITHMS)
        population = algorithm in POPULATION_ALGORITHMS
        if not population and "tournament_size" in top:
            raise top["tournament_size"].fail(f"does not apply to {algorithm} (selection is uniform)")
        config = cls(
            algorithm=algorithm,
            evaluations=top["evaluations"].integer(lo=1),
            initial_population=top["initial_population"].integer(lo=1),
            batch_size=top["batch_size"].integer(lo=1),
            tournament_size=top["tournament_size"].integer(lo=1) if population else None,
            morphological_mutation=_rate(top, "morphological_mutation"),
            crossover=_rate(top, "crossover"),
            controller_mutation=_rate(top, "controller_mutation"),
            controller_sigma=_rate(top, "controller_sigma"),
            evaluation=_evaluation(top["evaluation"]),
            limits=_limits(top["limits"]),
            max_generations=_optional_count(top, "max_generations"),
        )
        if population and config.initial_population != config.batch_size:
            raise ConfigError(
                f"{source}: for {algorithm} 'initial_population' must equal 'batch_size' "
                f"(the population size), got {config.initial_population} and {config.batch_size}"
            )
        check_prune(config.algorithm, config.evaluation.prune, config.evaluation.statistic, source)
        cost = config.evaluation.recheck_cost
        if cost >= config.evaluations:
            raise ConfigError(
                f"{source}: the recheck of the {config.evaluation.recheck_elites} best in {config.evaluation.recheck} "
                f"worlds takes {cost} simulations of the budget of {config.evaluations}, leaving none for the search"
            )
        return config

    def to_dict(self, *, explicit: bool = False) -> dict[str, Any]:
        """The plain mapping of this config (the run store's copy; `from_mapping` reads it back).

        The control keys are left out for the paper's per-step control, so configs stored
        before them compare equal; explicit=True writes them anyway (`modbot config show`)."""
        d: dict[str, Any] = {
            "algorithm": self.algorithm,
            "evaluations": self.evaluations,
            "initial_population": self.initial_population,
            "batch_size": self.batch_size,
        }
        if self.tournament_size is not None:
            d["tournament_size"] = self.tournament_size
        d.update(
            morphological_mutation=self.morphological_mutation,
            crossover=self.crossover,
            controller_mutation=self.controller_mutation,
            controller_sigma=self.controller_sigma,
        )
        if self.max_generations is not None:  # absent when unset, so older stores' configs compare equal
            d["max_generations"] = self.max_generations
        ev = self.evaluation
        d["evaluation"] = {"warmup": ev.warmup, "duration": ev.duration, "timestep": ev.timestep}
        if ev.servo_profile is not None:  # the whole profile, so a resumed run keeps its servo
            d["evaluation"]["servo_profile"] = ev.servo_profile.to_dict()
        if explicit or not ev.per_step_control:
            d["evaluation"].update(control_rate_hz=ev.control_rate_hz, control_delay_s=ev.control_delay_s)
        for key in ("control_speed_limit", "control_torque_limit"):  # only when set: stored configs compare equal
            if explicit or getattr(ev, key) is not None:
                d["evaluation"][key] = getattr(ev, key)
        if ev.world is not None:  # the whole world (absent without one: older stores compare equal)
            d["evaluation"]["world"] = ev.world.to_dict()
        if ev.worlds is not None:  # the whole distribution, and how it is drawn and scored
            d["evaluation"].update(_worlds_dict(ev))
        if ev.protection is not None:  # absent without it: older stores compare equal
            p = ev.protection
            d["evaluation"]["protection"] = {
                "stop_c": p.thermal.stop_c,
                "start_c": p.thermal.start_c,
                "rise_c": p.thermal.model.rise_c,
                "time_s": p.thermal.model.time_s,
            }
            for key in ("min_voltage_v", "sag_window_s", "overload_s"):  # absent when not simulated: older stores equal
                if getattr(p, key) is not None:
                    d["evaluation"]["protection"][key] = getattr(p, key)
            if p.watch_ramp:  # absent when not watched: older stores equal
                d["evaluation"]["protection"]["watch_ramp"] = True
            if p.supply_law != "load":  # absent for the law older stores used
                d["evaluation"]["protection"]["supply_law"] = p.supply_law
            if p.score_stopped != "distance":  # absent for the default: older stores equal
                d["evaluation"]["score_stopped"] = p.score_stopped
        if ev.start is not None:  # absent with the drop: older stores compare equal
            d["evaluation"]["start"] = {"slump_s": ev.start.slump_s, "ramp_speed": ev.start.ramp_speed}
        d["limits"] = {"max_modules": self.limits.max_modules, "max_depth": self.limits.max_depth}
        return d


def _rate(top: Section, key: str) -> float:
    return top[key].number(lo=0.0, hi=1.0)


def _optional_count(top: Section, key: str) -> int | None:
    value = top.get(key)
    return None if value.is_null else value.integer(lo=1)


def _evaluation(value: Value) -> EvaluationConfig:
    s = value.mapping(allowed=_EVALUATION_KEYS)
    timestep = s["timestep"].number(lo=0.0001, hi=0.005)
    rate = s.get("control_rate_hz")
    delay = s.get("control_delay_s")
    speed = s.get("control_speed_limit")
    torque = s.get("control_torque_limit")
    profile = _servo_profile(s.get("servo_profile"))
    return EvaluationConfig(
        warmup=s["warmup"].number(lo=0.0, hi=60.0),
        duration=s["duration"].number(lo=0.001, hi=3600.0),
        timestep=timestep,
        servo_profile=profile,
        control_rate_hz=None if rate.is_null else rate.number(lo=0.0, hi=1.0 / timestep, lo_open=True),
        control_delay_s=0.0 if delay.is_null else delay.number(lo=0.0, hi=MAX_CONTROL_DELAY_S),
        control_speed_limit=None if speed.is_null else speed.number(lo=0.0, hi=MAX_CONTROL_SPEED, lo_open=True),
        control_torque_limit=None if torque.is_null else torque.number(lo=0.0, hi=1.0, lo_open=True),
        world=world_key(s.get("world")),
        **robust_keys(s),
        protection=_scored_protection(s, profile),
        start=start_key(s.get("start")),
    )


def _scored_protection(s: Section, profile: ServoProfile | None) -> BenchProtection | None:
    """`protection` with `score_stopped` (distance, the default, or zero: what a gait the
    protection stops scores; simulation/protection.py), which needs a protection to act on."""
    protection = protection_key(s.get("protection"), profile)
    scored = s.get("score_stopped")
    if scored.is_null:
        return protection
    from modbot.simulation.protection import SCORES_STOPPED

    choice = scored.choice(SCORES_STOPPED)
    if protection is None:
        raise scored.fail("scores a gait the bench's protection stops, and this evaluation has no protection")
    return dataclasses.replace(protection, score_stopped=choice)


def _servo_profile(value: Value) -> ServoProfile | None:
    """`servo_profile:` is a profile file's path (read now, relative to the current folder)
    or, in a stored config, the profile's content; null or absent: the shipped servo."""
    if value.is_null:
        return None
    if isinstance(value.raw, str):
        return load_simulated_profile(value.string(nonempty=True))
    if isinstance(value.raw, dict):
        return parse_servo_profile(value.raw, f"{value.source}: {value.path}", ConfigError)
    raise value.fail(
        f"must be a servo profile file (from modbot calibrate) or its content, got {type(value.raw).__name__}"
    )


def _limits(value: Value) -> Limits:
    s = value.mapping(allowed=_LIMITS_KEYS)
    return Limits(max_modules=s["max_modules"].integer(lo=1, hi=20), max_depth=s["max_depth"].integer(lo=0, hi=4))


def default_config(algorithm: str) -> dict[str, Any]:
    """The paper's parameters for an algorithm (a fresh copy)."""
    if algorithm not in ALGORITHMS:
        raise ConfigError(f"unknown algorithm {excerpt(algorithm)} (choose from {', '.join(ALGORITHMS)})")
    text = resources.files("modbot.config").joinpath(f"{algorithm}.yaml").read_text()
    data: dict[str, Any] = yaml.safe_load(text)
    return data


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def read_config_file(path: str | Path) -> dict[str, Any]:
    """Parse a YAML config file (safe_load only) into a mapping; ConfigError on any problem."""
    p = Path(path)
    text = read_user_file(p, "config file", ConfigError)
    if not text.strip():  # a file cut to nothing is a mistake, not the defaults
        raise ConfigError(f"{p}: the config file is empty; give its settings, or leave out --config for the defaults")
    data = parse_yaml(text, str(p), ConfigError)
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{p}: expected a mapping of settings, got {type(data).__name__}")
    return data


def resolve_config(
    algorithm: str | None,
    user: dict[str, Any] | None = None,
    overrides: dict[str, Any] | None = None,
    source: str = "config",
    *,
    new_run: bool = False,
) -> RunConfig:
    """Defaults of the algorithm <- user file <- command-line overrides, then validate all
    (the user file with the defaults first, so a bad value in it is an error even where a
    command-line option overrides it). `new_run`: the config of a run about to start, which
    has the bench's thermal protection unless it says `protection: false` (a stored config
    without the key is a run from before it, and keeps none), the bench's start unless it
    says `start: drop`, and, robust MAP-Elites under lower-half or worst, pruning unless it says
    `prune: false`."""
    user = dict(user or {})
    algo = algorithm or user.get("algorithm")
    if algo is None:
        raise ConfigError(f"{source}: no algorithm given (use --algorithm or an 'algorithm' key)")
    if user.get("algorithm", algo) != algo:
        raise ConfigError(f"{source}: 'algorithm' is {excerpt(user['algorithm'])} but --algorithm is {algo!r}")
    merged = {**_merge(default_config(algo), user), "algorithm": algo}
    given = {k: v for k, v in (overrides or {}).items() if v is not None}
    if new_run and isinstance(merged.get("evaluation"), dict):
        merged["evaluation"].setdefault("protection", True)
        merged["evaluation"].setdefault("start", "bench")
    if given and user:  # the file's own values are checked too, also those an option replaces
        RunConfig.from_mapping(_with_option_worlds(merged, user, given), source)
    final = _merge(merged, given)
    return RunConfig.from_mapping(pruning_by_default(algo, final) if new_run else final, source)


def _worlds_dict(ev: EvaluationConfig) -> dict[str, Any]:
    """A robust run's keys as stored: each optional one only when set, so older stores compare equal."""
    assert ev.worlds is not None
    d: dict[str, Any] = {"worlds": ev.worlds.to_dict(), "robust": ev.robust_count, "worlds_seed": ev.worlds_seed or 0}
    if ev.statistic is not None:
        d["statistic"] = ev.statistic
    if ev.redraw:  # absent when drawn once
        d["redraw"] = True
    if ev.recheck:  # absent without a recheck
        d.update(recheck=ev.recheck, recheck_elites=ev.recheck_elites)
    if ev.prune:  # absent without pruning
        d["prune"] = True
    if ev.latin:  # absent when drawn independently (the default, and every run before the key)
        d["sampling"] = "latin"
    return d


def _with_option_worlds(merged: dict[str, Any], user: dict[str, Any], given: dict[str, Any]) -> dict[str, Any]:
    """The file's config for its own check, with the distribution of `--worlds` when the file
    has none: its `robust`, `worlds_seed` or `statistic` go with the option's worlds."""
    options, mine = given.get("evaluation"), user.get("evaluation")
    if not isinstance(options, dict) or "worlds" not in options or (isinstance(mine, dict) and "worlds" in mine):
        return merged
    return _merge(merged, {"evaluation": {"worlds": options["worlds"]}})
