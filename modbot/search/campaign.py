"""Many runs at once: the repetitions of an experiment and the parameter sweep of Table I.

Each run has its own folder and store. Restarting a campaign skips finished runs and
resumes unfinished ones, so a killed experiment continues where it stopped; a campaign
manifest in the output folder stops a restart with different settings from mixing runs.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from modbot.config.schema import ALGORITHMS, RunConfig, resolve_config
from modbot.errors import ConfigError, ModbotError
from modbot.search.start import with_worlds_seed
from modbot.storage import RunStore, is_blank, store_path
from modbot.userfiles import parse_json, read_user_file, write_output

MANIFEST = "campaign.json"
#: Most repetitions of an experiment (the paper runs 30): a run folder each, every one listed
#: before the first starts, so a mistyped count is refused instead of filling the memory.
MAX_REPETITIONS = 1000

#: Table I of the paper: every combination is one sweep setting (3^4 = 81).
SWEEP_GRID: dict[str, tuple[float, ...]] = {
    "morphological_mutation": (0.05, 0.1, 0.2),
    "crossover": (0.05, 0.1, 0.2),
    "controller_mutation": (0.05, 0.1, 0.2),
    "controller_sigma": (0.01, 0.05, 0.1),
}


@dataclass(frozen=True)
class Job:
    """One run of a campaign."""

    out: Path
    config: RunConfig
    seed: int
    label: str


def derived_seed(master: int, *key: int) -> int:
    """A run's seed from the master seed and its position (algorithm, repetition, ...)."""
    return int(np.random.SeedSequence(master, spawn_key=tuple(key)).generate_state(1)[0] & 0x7FFFFFFF)


def split_config(user: dict[str, Any], algorithm: str) -> dict[str, Any]:
    """Shared keys plus the section named after the algorithm (e.g. `map-elites: {...}`)."""
    shared = {k: v for k, v in user.items() if k not in ALGORITHMS}
    own = user.get(algorithm, {})
    if not isinstance(own, dict):
        raise ConfigError(f"config: section {algorithm!r} must be a mapping")
    return {**shared, **own}


def parse_algorithms(text: str) -> list[str]:
    """`--algorithms ea,map-elites` -> the names; ConfigError for an unknown or empty list."""
    algos = [a.strip() for a in text.split(",") if a.strip()]
    bad = [a for a in algos if a not in ALGORITHMS]
    if bad or not algos:
        raise ConfigError(
            f"--algorithms: unknown {', '.join(bad) or '(none given)'} (choose from {', '.join(ALGORITHMS)})"
        )
    return algos


def check_manifest(out: Path, manifest: dict[str, Any], *, write: bool = True) -> None:
    """Write the manifest on first use (unless not `write`: only check); on restart refuse
    settings that differ."""
    path = out / MANIFEST
    if path.exists():
        try:
            old = parse_json(read_user_file(path, "campaign manifest", ConfigError), str(path), ConfigError)
        except ConfigError:
            raise ConfigError(f"{path} is unreadable; move it away to start a new campaign there") from None
        if old != manifest:
            older = _older(manifest, old)
            if older is not None:
                what, given = older
                raise ConfigError(
                    f"{out} holds a campaign started before {what} ({path}): to continue it as it was, give a "
                    f"--config with 'evaluation: {{{given}}}'"
                )
            k = _robust_of(old)
            if k is not None and _with_robust(manifest, k) == old:
                raise ConfigError(
                    f"{out} holds a campaign whose robots are simulated in {k} worlds each ({path}; K now "
                    f"defaults to 2): to continue it as it was, give --robust {k}"
                )
            raise ConfigError(f"{out} holds a campaign with other settings ({path}); use another --out")
        return
    if not write:
        return
    write_output(
        path, json.dumps(manifest, indent=2, sort_keys=True) + "\n", "campaign manifest", ConfigError, make_folder=True
    )


#: What older modbots left out of a campaign's configs, what that was, and the config that goes on
#: as they did: a campaign restarted by a newer modbot is refused with the way to finish it as begun.
_OLDER: tuple[tuple[tuple[str, ...], str, str], ...] = (
    (("start",), "the bench's start", "start: drop"),
    (("protection", "start"), "the thermal protection and the bench's start", "protection: false, start: drop"),
    (("protection",), "the thermal protection", "protection: false"),
    (("prune",), "pruning", "prune: false"),
)


def _older(manifest: dict[str, Any], old: Any) -> tuple[str, str] | None:
    """(what an older modbot's campaign `old` lacks, the evaluation config that goes on as it
    began), when `manifest` is it with only newer keys added; None otherwise."""
    variants: list[tuple[dict[str, Any], str, str]] = [(manifest, "", "")]
    begun = _protection_of(old)
    if begun is not None:  # its protection mapping may lack keys a newer modbot writes
        given = "protection: " + yaml.safe_dump(begun, default_flow_style=True, width=10**6).strip()
        for newest in range(1, len(_NEWER_PROTECTION) + 1):  # the keys older modbots lacked, newest first
            added = _NEWER_PROTECTION[-newest:]
            lean = _without_protection_keys(manifest, tuple(key for key, _ in added))
            variants.append((lean, " and ".join(words for _, words in added), given))
    for lean, what, given in variants:
        if what and lean == old:
            return what, given
        for keys, more, hint in _OLDER:
            if _without(lean, keys) == old:
                return (f"{more} and {what}" if what else more), (f"{given}, {hint}" if given else hint)
    return None


#: Keys of a config's protection mapping that newer modbots added (oldest first), and what they began.
_NEWER_PROTECTION: tuple[tuple[str, str], ...] = (
    ("watch_ramp", "the overload alarm was watched through the bench's ramp"),
    ("supply_law", "the servos' currents followed their duty"),
)


def _evaluations(manifest: Any) -> list[Any] | None:
    """Each config's `evaluation` of a manifest read from its file (None: not a manifest's configs)."""
    configs = manifest.get("configs") if isinstance(manifest, dict) else None
    if not isinstance(configs, dict):
        return None
    return [c.get("evaluation") if isinstance(c, dict) else None for c in configs.values()]


def _without_protection_keys(manifest: dict[str, Any], keys: tuple[str, ...]) -> dict[str, Any]:
    """The manifest as a modbot whose protection mappings had none of `keys` wrote it."""
    configs = {}
    for name, c in manifest.get("configs", {}).items():
        protection = c.get("evaluation", {}).get("protection")
        if isinstance(protection, dict) and any(k in protection for k in keys):
            lean = {k: v for k, v in protection.items() if k not in keys}
            c = {**c, "evaluation": {**c["evaluation"], "protection": lean}}
        configs[name] = c
    return {**manifest, "configs": configs}


def _protection_of(manifest: Any) -> dict[str, Any] | None:
    """The protection mapping the first config of a manifest read from its file has (None: none)."""
    for evaluation in _evaluations(manifest) or []:
        protection = evaluation.get("protection") if isinstance(evaluation, dict) else None
        if isinstance(protection, dict):
            return protection
    return None


def _without(manifest: dict[str, Any], keys: tuple[str, ...]) -> dict[str, Any]:
    """The manifest as a modbot without these evaluation keys wrote it (the configs' `keys` gone)."""
    configs = {
        name: {**c, "evaluation": {k: v for k, v in c.get("evaluation", {}).items() if k not in keys}}
        for name, c in manifest.get("configs", {}).items()
    }
    return {**manifest, "configs": configs}


def _robust_of(manifest: Any) -> int | None:
    """The K every config of a manifest read from its file simulates a robot in, when they all
    give the same one (None: not so, or not a manifest this modbot wrote)."""
    evaluations = _evaluations(manifest)
    if evaluations is None:
        return None
    counts = set()
    for evaluation in evaluations:
        k = evaluation.get("robust") if isinstance(evaluation, dict) else None
        if not isinstance(k, int) or isinstance(k, bool):
            return None
        counts.add(k)
    return counts.pop() if len(counts) == 1 else None


def _with_robust(manifest: dict[str, Any], k: int) -> dict[str, Any]:
    """The manifest with every robust config's K set to `k` (what an older default wrote)."""
    configs = {
        name: {**c, "evaluation": {**c["evaluation"], "robust": k}} if "robust" in c.get("evaluation", {}) else c
        for name, c in manifest.get("configs", {}).items()
    }
    return {**manifest, "configs": configs}


def experiment_jobs(
    out: Path, user: dict[str, Any], algorithms: list[str], repetitions: int, master_seed: int, evaluations: int | None
) -> list[Job]:
    """Every repetition of every algorithm, repetitions outermost so algorithms advance together."""
    if not 1 <= repetitions <= MAX_REPETITIONS:
        raise ConfigError(f"--repetitions must be 1..{MAX_REPETITIONS}, got {repetitions}")
    configs = {
        a: resolve_config(a, split_config(user, a), {"evaluations": evaluations}, new_run=True) for a in algorithms
    }
    jobs = []
    for r in range(repetitions):
        for a in algorithms:
            seed = derived_seed(master_seed, ALGORITHMS.index(a), r)
            jobs.append(Job(out / a / f"rep-{r:02d}", with_worlds_seed(configs[a], seed), seed, f"{a} rep {r}"))
    return jobs


def sweep_settings() -> list[dict[str, float]]:
    """Every combination of the sweep grid's variation rates."""
    keys = list(SWEEP_GRID)
    return [dict(zip(keys, values)) for values in itertools.product(*SWEEP_GRID.values())]


def setting_name(setting: dict[str, float]) -> str:
    """A short folder name for a sweep setting, e.g. `mm0.2-cx0.1-cm0.2-cs0.05`."""
    short = {"morphological_mutation": "mm", "crossover": "cx", "controller_mutation": "cm", "controller_sigma": "cs"}
    return "-".join(f"{short[k]}{v:g}" for k, v in setting.items())


def sweep_jobs(
    out: Path, user: dict[str, Any], algorithms: list[str], master_seed: int, evaluations: int | None
) -> list[Job]:
    """The 81 Table I settings of each algorithm, all with the algorithm's same seed."""
    jobs = []
    for a in algorithms:
        for setting in sweep_settings():
            cfg = resolve_config(a, {**split_config(user, a), **setting}, {"evaluations": evaluations}, new_run=True)
            seed = derived_seed(master_seed, ALGORITHMS.index(a))
            jobs.append(
                Job(out / a / setting_name(setting), with_worlds_seed(cfg, seed), seed, f"{a} {setting_name(setting)}")
            )
    return jobs


def _check_job(job: Job, store: RunStore) -> None:
    if store.config() != job.config.to_dict() or store.seed != job.seed:
        raise ConfigError(f"{job.out} holds a run with other settings; use another --out")


def job_status(job: Job) -> str | None:
    """The status of the job's stored run (read-only), None when it has no store yet;
    ConfigError when the store holds a run with other settings."""
    if not store_path(job.out).exists() or is_blank(store_path(job.out)):
        return None
    with RunStore.open(job.out) as store:
        _check_job(job, store)
        return store.status


def open_job(job: Job) -> RunStore:
    """The job's store: created if new, reopened (and checked to match) if it exists."""
    if store_path(job.out).exists() and not is_blank(store_path(job.out)):
        store = RunStore.open(job.out, readonly=False)
        try:
            store.verify()
            _check_job(job, store)
        except ModbotError:
            store.close()
            raise
        return store
    return RunStore.create(job.out, algorithm=job.config.algorithm, seed=job.seed, config=job.config.to_dict())


def final_metrics(run_dir: Path) -> dict[str, float | None]:
    """Best fitness ever, final QD-score and coverage of a finished run."""
    with RunStore.open(run_dir) as store:
        gens = store.generations()
    best = [g["max_fitness"] for g in gens if g["max_fitness"] is not None]
    last = gens[-1] if gens else {"qd_score": None, "coverage": None}
    return {"max_fitness": max(best) if best else None, "qd_score": last["qd_score"], "coverage": last["coverage"]}


def rank_sweep(jobs: Iterable[Job]) -> list[dict[str, Any]]:
    """Sweep settings per algorithm ranked by final max fitness, then QD-score."""
    rows = []
    for job in jobs:
        metrics = final_metrics(job.out)
        rows.append(
            {
                "algorithm": job.config.algorithm,
                **{k: getattr(job.config, k) for k in SWEEP_GRID},
                **metrics,
                "run": str(job.out),
            }
        )

    def key(r: dict[str, Any]) -> tuple[str, float, float]:
        return (r["algorithm"], -(r["max_fitness"] or -1.0), -(r["qd_score"] or 0.0))

    rows.sort(key=key)
    for _, group in itertools.groupby(rows, key=lambda r: r["algorithm"]):
        for rank, r in enumerate(group, 1):
            r["rank"] = rank
    return rows
