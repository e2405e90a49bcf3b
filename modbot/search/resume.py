"""Continuing a run: which store, with what configuration, and when a larger budget may
extend it. The stored configuration and seed win; a request that would change them is an
error, never a silent change of the run (`modbot evolve --resume`, `Run.resume`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from modbot.config.schema import RunConfig
from modbot.config.servo_profile import load_simulated_profile
from modbot.errors import ConfigError, ModbotError
from modbot.search.request import EvolveRequest
from modbot.search.runner import EvolutionRun
from modbot.search.start import resume_conflict
from modbot.search.stops import RunStalledError
from modbot.search.stored import store_config
from modbot.simulation.world import load_world
from modbot.storage import STALLED, RunStore


@dataclass(frozen=True)
class ResumedRun:
    """The store to continue (open for writing), the configuration to continue it with (a
    larger budget when the request extends it), its seed, and why this environment would
    not simulate as the run began (another MuJoCo; None: the same)."""

    store: RunStore
    config: RunConfig
    seed: int
    simulator_change: str | None


def open_resumed(request: EvolveRequest) -> ResumedRun:
    """The existing store in ``request.out``, checked against the request; the store is
    changed only once the run is known to be able to use a larger budget (`extend`)."""
    out = request.out
    assert out is not None, "EvolveRequest(resume=True) has an out"
    store = RunStore.open(out, readonly=False)
    try:
        store.verify()  # continue only an intact store: a damaged value is one line, nothing written
        config = store_config(store)
        check_unchanged(request, config, store.seed)
        if store.status == STALLED:
            raise RunStalledError(f"{out} stopped without spending its budget: {store.stop_reason}")
        if request.evaluations is not None:
            config = dataclasses.replace(config, evaluations=request.evaluations)
        return ResumedRun(store, config, store.seed, store.simulator_change())
    except ModbotError:
        store.close()
        raise


def check_unchanged(request: EvolveRequest, config: RunConfig, seed: int) -> None:
    """Refuse a request that asks a stored run to be another run (config, algorithm, a
    smaller budget, seed, servo or world)."""
    out = request.out
    if request.config is not None:
        raise ConfigError(f"{out} keeps its own configuration; --config cannot change a run being resumed")
    if request.algorithm is not None and request.algorithm != config.algorithm:
        raise ConfigError(f"{out} is a {config.algorithm} run, not {request.algorithm}")
    if request.evaluations is not None and request.evaluations < config.evaluations:
        raise ConfigError(
            f"{out} has a budget of {config.evaluations} evaluations; a run can be extended to a "
            f"larger budget, not cut to {request.evaluations}"
        )
    if request.seed is not None and request.seed != seed:
        raise ConfigError(f"{out} was started with --seed {seed}, not {request.seed}")
    _check_same_servo(request, config, out)
    _check_same_world(request, config, out)
    conflict = resume_conflict(config, request.worlds, request.robust, request.recheck, request.prune)
    if conflict is not None:
        raise ConfigError(f"{out} {conflict}")


def _check_same_servo(request: EvolveRequest, config: RunConfig, out: Path | None) -> None:
    if request.servo_profile is None:
        return
    profile = load_simulated_profile(request.servo_profile)
    stored = config.evaluation.servo_profile
    if stored is None or profile.actuator != stored.actuator:
        raise ConfigError(
            f"{out} simulates {'the shipped servo' if stored is None else stored.label()}; "
            "--servo-profile cannot change a run being resumed"
        )


def _check_same_world(request: EvolveRequest, config: RunConfig, out: Path | None) -> None:
    if request.world is None:
        return
    world = load_world(request.world)
    kept = config.evaluation.world
    if kept is None or world.content() != kept.content():
        raise ConfigError(
            f"{out} simulates {'the shipped world' if kept is None else kept.label()}; "
            "--world cannot change a run being resumed"
        )


def extend(run: EvolutionRun, out: Path) -> None:
    """Record a larger budget in the store of a run being extended, if it can use it."""
    stored = run.store.config()
    if stored.get("evaluations") == run.config.evaluations:
        return
    end = run.ending()
    if end is not None and end[1] is not None:  # it ended for another reason than its budget
        raise ConfigError(f"{out} cannot be extended: it {end[1]}")
    run.store.extend_budget(run.config.to_dict())
    run.recheck = None  # the old end's; the extended run rechecks its own end
