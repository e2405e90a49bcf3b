"""A tune against the bench twin in this process, on any clock (a virtual one runs faster than
real time): what `benchmarks/closed_loop.py` calls to tune elites on a perturbed twin.

    from modbot.tuning.twin import TuneBudget, tune_on_twin
    bench = build_twin(robot, world, clock)            # modbot.twin.build
    result = tune_on_twin(bench, clock, out, TuneBudget(trials=30, seconds=22.0, seed=1))
    result.best.distance, result.baseline.distance, result.best_file

The trials go through the same play session as on a bench (`play_on_hardware`: verify,
set-up, ramp, limits, torque release) over the twin's emulated bus; before each trial the
twin is reset to its start (as its control channel's `reset` does); the distance is the
twin's ground truth over the fitness window (TruthMeasure), or any other Measure given.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from modbot.errors import ModbotError
from modbot.events import SILENT, Events
from modbot.hardware.config import HardwareConfig, parse_hardware_config
from modbot.hardware.emulator import FakeSerialFactory
from modbot.hardware.pacing import Clock
from modbot.robot.channels import robot_channels
from modbot.tuning.measure import Measure, TruthMeasure
from modbot.tuning.run import TrialProposer, Tune, TuneResult, check_counts
from modbot.tuning.search import MAX_SEED, wave_bounds
from modbot.tuning.trial import BusBench

if TYPE_CHECKING:
    from modbot.adaptation import BayesSettings
    from modbot.gaits.stored import StoredGaitMap
    from modbot.twin.build import TwinBench
    from modbot.twin.physics import Twin


class ResetTwin:
    """The start of every trial on an in-process twin: its robot back at the start pose."""

    def __init__(self, twin: Twin) -> None:
        self.twin = twin

    def wait(self, k: int) -> None:
        self.twin.reset()


def twin_config(bench: TwinBench, latency_ms: float = 1.0) -> HardwareConfig:
    """A hardware config for the twin's bus: the robot file's servos and model, 50 Hz."""
    robot = bench.robot
    servos = [{"id": j.servo_id, "inverted": j.inverted, "offset": j.offset} for j in robot.joints]
    doc = {"port": "twin", "model": robot.joints[0].model, "latency_ms": latency_ms, "servos": servos}
    return parse_hardware_config(doc, "the twin's bus")


@dataclass(frozen=True)
class TuneBudget:
    """How much a tune does: `trials` in all (the baseline included) of `seconds` of gait
    each, CMA-ES seeded with `seed`; checked when it is made."""

    trials: int = 30
    seconds: float = 22.0
    seed: int = 0

    def __post_init__(self) -> None:
        check_counts(self.trials, self.seconds)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed <= MAX_SEED:
            raise ModbotError(f"the seed must be an integer in 0..{MAX_SEED}, got {str(self.seed)[:40]}")


def tune_on_twin(
    bench: TwinBench,
    clock: Clock,
    out: Path,
    budget: TuneBudget | None = None,
    *,
    config: HardwareConfig | None = None,
    measure: Measure | None = None,
    events: Events = SILENT,
    proposer: TrialProposer | None = None,
) -> TuneResult:
    """Tune `bench.robot` on the twin `bench` whose clock is `clock` (see the module);
    `proposer`: what the trials play (default: tune's CMA-ES; `adapt_on_twin`'s gait map)."""
    budget = budget or TuneBudget()
    config = config or twin_config(bench)
    factory = FakeSerialFactory(bench.bus, clock=clock)
    bounds = wave_bounds([c.limits for c in robot_channels(bench.robot, config)])
    return Tune(
        robot=bench.robot,
        out=Path(out),
        trials=budget.trials,
        seconds=budget.seconds,
        seed=budget.seed,
        bounds=bounds,
        bench=BusBench(config.port, config, serial_factory=factory, clock=clock, kind="twin"),
        measure=measure or TruthMeasure(bench.twin),
        start=ResetTwin(bench.twin),
        say=events.info,
        proposer=proposer,
    ).run()


@dataclass(frozen=True)
class TwinParts:
    """What an adaptation on the twin may take other than the defaults: the bench's config
    (default: `twin_config`) and the measure (default: the twin's truth)."""

    config: HardwareConfig | None = None
    measure: Measure | None = None


def adapt_on_twin(
    bench: TwinBench,
    clock: Clock,
    out: Path,
    gaits: StoredGaitMap,
    budget: TuneBudget | None = None,
    *,
    settings: BayesSettings | None = None,
    parts: TwinParts | None = None,
    events: Events = SILENT,
) -> TuneResult:
    """`modbot adapt` on the in-process twin: `bench.robot` over the gait map `gaits` (the
    same body), each trial reset, played over the twin's bus and measured by its truth; at
    most `budget.trials`, the optimiser's `settings` (default: the paper's, the map's prior);
    `parts`: the bench's config and the measure (default: `twin_config`, the twin's truth)."""
    from modbot.adaptation import BayesSettings
    from modbot.tuning.adapt import map_proposer

    budget = budget or TuneBudget(trials=20)
    parts = parts or TwinParts()
    config, measure = parts.config or twin_config(bench), parts.measure
    bounds = wave_bounds([c.limits for c in robot_channels(bench.robot, config)])
    chosen = settings or BayesSettings(max_trials=budget.trials)
    camera = measure is not None and measure.kind == "camera"
    proposer, _ = map_proposer(gaits, bench.robot, bounds, chosen, budget.seed, events, camera=camera)
    return tune_on_twin(bench, clock, out, budget, config=config, measure=measure, events=events, proposer=proposer)
