"""`modbot adapt` (issue 29): a damaged robot's gait over its gait map, through tune's paths:
rehearsed in a damaged world (better than the undamaged elite's gait), resumed equal to an
uninterrupted adaptation, refused over another body or a tune's folder; on the in-process
twin on a virtual clock (damaged, measured by its truth; Ctrl-C mid-trial)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from helpers import VirtualClock
from helpers.gaits import TINY, body, choice
from modbot.adaptation import BayesSettings
from modbot.errors import ModbotError
from modbot.gaits.make import GaitMapRequest, make_gait_map
from modbot.gaits.stored import load_gait_map
from modbot.genome.tree import Genome, rect, servo
from modbot.hardware.errors import PlaybackInterrupted
from modbot.robot.file import load_robot_file, robot_from_genome
from modbot.simulation.world import parse_world
from modbot.storage.tune_store import TuneStore
from modbot.tuning.adapt import AdaptRequest, adapt
from modbot.tuning.measure import TruthMeasure, TruthWatcher
from modbot.tuning.request import TuneRequest
from modbot.tuning.run import BEST_NAME
from modbot.tuning.session import tune
from modbot.tuning.twin import TuneBudget, TwinParts, adapt_on_twin
from modbot.twin.build import TwinBench, build_twin

#: One leg of the test body (helpers.gaits.body) goes limp.
LIMP = "damage:\n  - {kind: limp, joint: '+x'}\n"


@pytest.fixture(scope="module")
def gait_map(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("gaits") / "map"
    make_gait_map(GaitMapRequest(robot=choice(), out=out, evaluations=60, seed=5, workers=1, search=TINY))
    return out


def _world(tmp_path: Path, text: str = LIMP) -> Path:
    path = tmp_path / "damaged.yaml"
    path.write_text(text)
    return path


def _adapt(tmp_path: Path, gaits: Path, name: str, **changes: object):  # type: ignore[no-untyped-def]
    values: dict[str, object] = {
        "robot": choice(),
        "gaits": gaits,
        "out": tmp_path / name,
        "sim": True,
        "trials": 5,
        "seconds": 3.0,
        "world": _world(tmp_path),
        "seed": 2,
    }
    values.update(changes)
    return adapt(AdaptRequest(**values))  # type: ignore[arg-type]


def _rows(out: Path) -> list[tuple[int, int, list[list[float]], float]]:
    with TuneStore.open(out, read_only=True) as store:
        return [(t.k, t.generation, t.params.tolist(), t.distance) for t in store.trials(2)]


def test_adapt_in_a_damaged_world_beats_the_undamaged_elites_gait(tmp_path: Path, gait_map: Path) -> None:
    stored = load_gait_map(gait_map)
    assert len(stored.elites) >= 4
    elite = tune(
        TuneRequest(robot=choice(), out=tmp_path / "elite", sim=True, trials=1, seconds=3.0, world=_world(tmp_path))
    )
    intact = tune(TuneRequest(robot=choice(), out=tmp_path / "intact", sim=True, trials=1, seconds=3.0))
    damaged_elite = elite.result.best.distance
    assert damaged_elite < intact.result.best.distance  # the damage harms the elite's own gait
    adapted = _adapt(tmp_path, gait_map, "a", trials=6, stop_on="none")
    result = adapted.result
    assert len(result.trials) == 6 and result.stopped is None
    assert result.best.distance > 1.1 * damaged_elite
    first = adapted.gait_of(result.trials[0])
    assert first == int(np.argmax(stored.fitness()))  # the map's best simulated gait first
    best = load_robot_file(tmp_path / "a" / BEST_NAME)
    assert np.array_equal(best.wave_params(), result.best.params)
    assert np.array_equal(result.best.params, stored.elites[adapted.gait_of(result.best)].params)
    assert all((tmp_path / "a" / f"trial-{k:03d}.rrd").is_file() for k in range(1, 7))


def test_the_criterion_stops_an_adaptation_before_its_cap(tmp_path: Path, gait_map: Path) -> None:
    said: list[str] = []
    from modbot.events import Events
    from modbot.tuning.adapt import AdaptRequest as R

    request = R(robot=choice(), gaits=gait_map, out=tmp_path / "s", sim=True, trials=20, seconds=3.0, seed=2)
    result = adapt(request, Events(info=said.append)).result
    assert result.stopped is not None and len(result.trials) < 20
    assert any(line.startswith("adapt: stopped after") for line in said)


def test_a_resumed_adaptation_equals_an_uninterrupted_one(tmp_path: Path, gait_map: Path) -> None:
    whole = _adapt(tmp_path, gait_map, "whole", trials=5, stop_on="none")
    _adapt(tmp_path, gait_map, "parts", trials=2, stop_on="none")
    parts = _adapt(tmp_path, gait_map, "parts", trials=5, stop_on="none")
    assert parts.result.resumed_from == 2
    assert _rows(tmp_path / "whole") == _rows(tmp_path / "parts")
    assert len({t.generation for t in whole.result.trials}) >= 2  # it moved through the map
    with pytest.raises(ModbotError, match="another proposer"):  # the same folder with the ablation
        _adapt(tmp_path, gait_map, "parts", trials=6, stop_on="none", prior="data")
    with pytest.raises(ModbotError, match="another --seed"):
        _adapt(tmp_path, gait_map, "parts", trials=6, stop_on="none", seed=3)


def test_an_adaptation_refuses_a_tunes_folder_another_body_and_bad_settings(tmp_path: Path, gait_map: Path) -> None:
    tune(TuneRequest(robot=choice(), out=tmp_path / "t", sim=True, trials=1, seconds=3.0, world=_world(tmp_path)))
    with pytest.raises(ModbotError, match="another proposer"):
        _adapt(tmp_path, gait_map, "t")
    other = Genome(rect(**{"+x": servo((0.8, 1.5, 0.0, 0.2), 1), "-x": servo((0.8, 1.5, 1.5, 0.2), 1)}))
    with pytest.raises(ModbotError, match="another body") as info:
        _adapt(tmp_path, gait_map, "o", robot=choice(other))
    assert "\n" not in str(info.value) and info.value.exit_code == 2
    for bad, words in (({"prior": "map2"}, "--prior"), ({"stop_on": "x"}, "--stop-on"), ({"trials": 1001}, "1..1000")):
        with pytest.raises(ModbotError, match=words):
            _adapt(tmp_path, gait_map, "b", **bad)
    with pytest.raises(ModbotError, match=r"no gait store|gaits\.sqlite|no gait"):
        _adapt(tmp_path, tmp_path / "nothing", "n")
    assert not (tmp_path / "o").exists() and not (tmp_path / "b").exists()


# ---- on the twin (in-process, virtual clock) -----------------------------------------------
def _twin(world_text: str = LIMP) -> tuple[TwinBench, VirtualClock]:
    clock = VirtualClock(tick=1e-6)
    return build_twin(robot_from_genome(body()), parse_world_text(world_text), clock), clock


def parse_world_text(text: str):  # type: ignore[no-untyped-def]
    from modbot.userfiles import parse_yaml

    return parse_world(parse_yaml(text, "damaged.yaml", ModbotError), "damaged.yaml")


def test_adapt_on_a_damaged_twin_measured_by_its_truth(tmp_path: Path, gait_map: Path) -> None:
    bench, clock = _twin()
    stored = load_gait_map(gait_map)
    result = adapt_on_twin(bench, clock, tmp_path / "a", stored, TuneBudget(3, 3.0, seed=2))
    assert 1 <= len(result.trials) <= 3 and all(t.distance >= 0 for t in result.trials)
    assert not any(s.torque_enabled for s in bench.bus.servos)  # released after the last trial
    gaits = {tuple(np.asarray(e.params).ravel()) for e in stored.elites}
    assert all(tuple(t.params.ravel()) in gaits for t in result.trials)  # every trial a gait of the map
    best = load_robot_file(tmp_path / "a" / BEST_NAME)
    assert np.array_equal(best.wave_params(), result.best.params)


class CtrlC(TruthWatcher):
    def on_tick(self, t: float) -> None:
        super().on_tick(t)
        if t > 1.0:
            raise KeyboardInterrupt


class Interrupting(TruthMeasure):
    def __init__(self, bench: TwinBench, at: int) -> None:
        super().__init__(bench.twin)
        self.calls, self.at = 0, at

    def watcher(self) -> TruthWatcher:
        self.calls += 1
        return CtrlC(self.twin) if self.calls == self.at else TruthWatcher(self.twin)


def test_ctrl_c_mid_trial_of_an_adaptation_releases_torque_and_stores_nothing_of_it(
    tmp_path: Path, gait_map: Path
) -> None:
    bench, clock = _twin()
    stored = load_gait_map(gait_map)
    settings = BayesSettings(stop_on="none", max_trials=3)
    with pytest.raises(PlaybackInterrupted, match="trial 2 not stored") as info:
        adapt_on_twin(
            bench,
            clock,
            tmp_path,
            stored,
            TuneBudget(3, 3.0),
            settings=settings,
            parts=TwinParts(measure=Interrupting(bench, 2)),
        )
    assert info.value.exit_code == 130
    assert not any(s.torque_enabled for s in bench.bus.servos)
    with TuneStore.open(tmp_path, read_only=True) as store:
        assert [t.k for t in store.trials(2)] == [1]


def test_modbot_adapt_is_the_use_case(tmp_path: Path, gait_map: Path) -> None:
    import modbot

    said: list[str] = []
    robot = tmp_path / "robot.yaml"
    from modbot.robot.file import save_robot_file

    save_robot_file(robot_from_genome(body()), robot)
    adapted = modbot.adapt(
        robot,
        gaits=gait_map,
        out=tmp_path / "api",
        sim=True,
        trials=2,
        seconds=3.0,
        stop_on="none",
        on_info=said.append,
    )
    assert len(adapted.result.trials) == 2 and adapted.result.best_file.is_file()
    assert any(line.startswith("trial 2/2: ") for line in said)


class Faulting(TruthMeasure):
    """Before trial 2's play, servo 2 starts reporting an overload."""

    def __init__(self, bench: TwinBench) -> None:
        super().__init__(bench.twin)
        self.bench, self.calls = bench, 0

    def watcher(self) -> TruthWatcher:
        self.calls += 1
        if self.calls == 2:
            from modbot.hardware.emulator.fault_spec import apply_fault

            apply_fault(self.bench.bus, "2:error=overload", 0.0)
        return TruthWatcher(self.twin)


class LosingOnce(TruthMeasure):
    """Trial 2's first measurement is lost (a camera that lost the robot), its retry is not."""

    def __init__(self, bench: TwinBench) -> None:
        super().__init__(bench.twin)
        self.calls = 0

    def distance(self, outcome):  # type: ignore[no-untyped-def]
        from modbot.tuning.measure import MeasurementLost

        self.calls += 1
        if self.calls == 2:
            raise MeasurementLost("the camera lost the marker")
        return super().distance(outcome)


def test_a_fault_or_a_lost_measurement_mid_adaptation(tmp_path: Path, gait_map: Path) -> None:
    """A servo alarmed before trial 2: the set-up reads it back and refuses before anything
    moves (trial 2 not stored, torque released); a lost measurement is retried."""
    from modbot.hardware.errors import ServoSetupError

    stored = load_gait_map(gait_map)
    settings = BayesSettings(stop_on="none", max_trials=3)
    bench, clock = _twin()
    with pytest.raises(ServoSetupError, match=r"trial 2 not stored .*ID 2: alarm on \(overload\)") as info:
        adapt_on_twin(
            bench,
            clock,
            tmp_path / "f",
            stored,
            TuneBudget(3, 3.0),
            settings=settings,
            parts=TwinParts(measure=Faulting(bench)),
        )
    assert info.value.exit_code == 3
    assert not any(s.torque_enabled for s in bench.bus.servos)
    with TuneStore.open(tmp_path / "f", read_only=True) as store:
        assert [t.k for t in store.trials(2)] == [1]
    bench, clock = _twin()
    result = adapt_on_twin(
        bench,
        clock,
        tmp_path / "l",
        stored,
        TuneBudget(3, 3.0),
        settings=settings,
        parts=TwinParts(measure=LosingOnce(bench)),
    )
    assert [t.k for t in result.trials] == [1, 2, 3]
    with TuneStore.open(tmp_path / "l", read_only=True) as store:
        assert store.failures() == [(2, "the camera lost the marker")]
    assert (tmp_path / "l" / "trial-002-retry1.rrd").is_file()


def test_measured_by_a_camera_an_adaptation_leaves_out_the_gaits_that_rock_the_marker_away(
    gait_map: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A gait whose marker faces a camera above for under 80 % of the window (simulation) would
    give the camera no distance, and its retries fail alike: left out, said, and the candidates
    (so a resume measured otherwise is refused by the map's fingerprint)."""
    import modbot.simulation.marker_view as view
    from modbot.simulation.marker_view import FACING_ENOUGH, facing_up_share
    from modbot.tuning.adapt import camera_followable, map_proposer
    from modbot.tuning.search import wave_bounds

    gaits = load_gait_map(gait_map)
    robot = choice().robot
    everything = tuple(range(len(gaits.elites)))
    real = camera_followable(gaits, robot, everything)
    from modbot.assembly.marker import robot_marker
    from modbot.robot.file import robot_with

    for k in everything:  # the guide's own share, on its own path, agrees with what is kept
        played = robot_with(robot, np.asarray(gaits.elites[k].params, dtype=float))
        place = robot_marker(played)
        assert place is not None
        assert (facing_up_share(played.phenotype(), place) >= FACING_ENOUGH) == (k in real)
    rocking = {k for k in everything if k % 3 == 0}  # say every third gait rocks the root
    shares = {gaits.elites[k].params[0][0]: (0.2 if k in rocking else 1.0) for k in everything}
    monkeypatch.setattr(view, "facing_up_share", lambda phenotype, place: shares[phenotype.wave_params()[0][0]])
    warned: list[str] = []
    from modbot.events import Events

    events = Events(info=lambda _: None, warning=warned.append)
    bounds = wave_bounds([(-2.6, 2.6)] * len(robot.joints))
    proposer, kept = map_proposer(gaits, robot, bounds, BayesSettings(), 1, events, camera=True)
    assert set(kept) == set(everything) - rocking
    assert warned == [
        f"adapt: {len(rocking)} of {len(everything)} gaits rock the robot marker away from a camera above for more "
        "than a fifth of the window (in simulation) and are left out: the camera could not measure them"
    ]
    plain, every = map_proposer(gaits, robot, bounds, BayesSettings(), 1, events, camera=False)
    assert every == everything and plain.settings() != proposer.settings()
