"""A run configuration as commented YAML: `modbot config show` prints it, and it is a config
file to save, edit and pass back (`modbot evolve --config FILE`, `experiment`, `sweep`).

The text is the algorithm's defaults (paper Table III) with the user's file and the budget
merged on top, validated, every key explained by a comment.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from modbot.config.schema import read_config_file, resolve_config
from modbot.errors import ConfigError

#: One comment per top-level key, printed above it.
KEY_NOTES: dict[str, str] = {
    "algorithm": "ea, nsga2 or map-elites",
    "evaluations": "evaluation budget of the run (the paper: 100000)",
    "initial_population": "robots in the first generation (the paper: 200 for EA and NSGA-II, 1000 for MAP-Elites)",
    "batch_size": "robots per later generation (EA, NSGA-II: the population size, equal to initial_population)",
    "tournament_size": "parents are picked by tournaments of this size (EA, NSGA-II only)",
    "morphological_mutation": "probability that a child's body is mutated (add, remove or re-orient one module)",
    "crossover": "probability that a child is made by exchanging a subtree with a second parent",
    "controller_mutation": "probability that a child's wave parameters are mutated (Gaussian, all of them)",
    "controller_sigma": "sigma of that mutation, as a fraction of each parameter's range",
    "evaluation": "seconds of warm-up, seconds measured (fitness: XY distance of the root), physics step (s); "
    "control path: setpoints held at control_rate_hz (null: every physics step, the paper's) and applied "
    "control_delay_s late (a bench plays at e.g. 50 Hz with 20 ms of dead time), with the servos' "
    "control_speed_limit (rad/s) and control_torque_limit (fraction) registers (null: not written); "
    "protection: the bench's protection: heat, supply sag, overload alarm (false: none; docs/simulation.md), "
    "score_stopped: what a gait it stops scores (distance, the default: the distance until the stop; zero); "
    "start: bench (the robot slumped on limp servos, ramped to its start pose, then the gait, as a bench plays; "
    "drop: the paper's, the robot as built dropped into the gait); "
    "worlds: a world distribution, every robot simulated in robust of its worlds, and with recheck M the "
    "run's recheck_elites best simulated again at its end in M worlds its search never saw; prune (a new "
    "MAP-Elites run's default; false: every robot in all its worlds) a robot that cannot beat its cell's elite "
    "skips its other worlds; sampling (independent, the default; latin: the K worlds a Latin hypercube) "
    "how they are drawn (docs/transfer.md)",
    "limits": "body limits: most modules (eta) and deepest module (delta; the root is depth 0)",
}


def config_yaml(config: dict[str, Any], title: str) -> str:
    """A config mapping as commented YAML, one key after another in the stored order."""
    import yaml

    lines = [f"# {title}", "# Edit and pass it back with: modbot evolve --config FILE", ""]
    for key, value in config.items():
        note = KEY_NOTES.get(key)
        if note:
            lines.append(f"# {note}")
        lines.append(yaml.safe_dump({key: value}, sort_keys=False, default_flow_style=False).rstrip())
    return "\n".join(lines) + "\n"


@dataclass(frozen=True, kw_only=True)
class ConfigRequest:
    """The configuration a run of ``algorithm`` (None: the 'algorithm' key of ``config``)
    would use with the YAML file ``config`` and the budget ``evaluations`` on top."""

    algorithm: str | None = None
    config: Path | None = None
    evaluations: int | None = None

    def __post_init__(self) -> None:  # the algorithm and the budget's range are the config's to check
        evaluations = self.evaluations
        if evaluations is not None and (not isinstance(evaluations, int) or isinstance(evaluations, bool)):
            raise ConfigError(f"--evaluations must be a whole number, got {evaluations!r:.40}")


def config_text(request: ConfigRequest) -> str:
    """The resolved configuration of ``request`` as commented YAML."""
    user = read_config_file(request.config) if request.config else {}
    config = resolve_config(
        request.algorithm,
        user,
        {"evaluations": request.evaluations},
        source=str(request.config or "command line"),
        new_run=True,
    )
    source = "the defaults" if not request.config else f"the defaults + {request.config}"
    return config_yaml(config.to_dict(explicit=True), f"modbot run configuration: {config.algorithm}, from {source}")
