"""`modbot adapt` against `modbot tune` on damaged bench twins, measured by the twin's camera (issue 29; docs/adapt.md).

    python benchmarks/adapt.py [--evaluations 1000] [--map-evaluations 1000] [--seconds 8] [--seed 29]
        [--robots 3] [--damages 4] [--tune-trials 30] [--adapt-trials 10] [--camera-fps 15]
        [--workers 2] [--out DIR] [--report]

1. a short MAP-Elites run (`modbot evolve`, seed 1) whose evaluation window is as long as a
   trial here (`--seconds`: 2 s warm-up, then the window), and its best 3 elites of 3-6 joints
   whose marker the camera can follow (on a face rigid with the root, not on a plate beside
   it, and facing up for at least 80 % of the window in simulation, as the assembly guide
   asks, but within the tilt the tracker takes, 32 deg, not the guide's 50); an elite passed
   over is said, with why;
2. a gait map of each (`modbot.gaits`, `--map-evaluations` simulations, the shipped AX-18A
   bench's joint limits);
3. one twin world for each robot x damage, drawn at random (`--seed`, printed) as
   benchmarks/transfer.py draws its test worlds (its ranges and Latin hypercube: friction,
   masses with one module x1.3, stall torque, no-load speed, dead time, backlash, dead band,
   the supply), and the damage on top (a weak servo x0.3, a limp servo, a seized joint at
   0 deg: on the joint whose limp servo costs the elite the most distance in simulation, on
   the search's world; a lost module: the one whose loss, with what hangs below it, costs
   it the most there, of those that leave at least half of its joints: a damage that costs
   nothing asks no adaptation);
4. on each world, the robot's bench twin in this process on a virtual clock, each trial
   played over its bus through the play session and measured by the twin's camera through
   `modbot adapt --camera`'s path from the tracker on (tuning.measure.CameraMeasure of a
   PlayCamera, the robot's marker mount, checked at every trial): the camera's frames are
   rendered by the renderer `modbot emulator --robot --camera` serves its MJPEG from (the
   same scene, marker, floor board, camera and JPEGs), at `--camera-fps` frames a simulated
   second on the play's control ticks, and handed with their virtual times to the play
   camera's tracker (see TwinFilm); the twin's truth over the same play is kept beside it,
   only to say how far the camera was from it. With the damage: the untuned elite (tune's
   trial 1), `tune` (CMA-ES) at 10 and at 30 trials, `adapt` within 10 trials (the paper's
   criterion may stop it earlier; its first trial is the map's best gait), and the ablation
   (the same optimiser without the map's prior, `prior="data"`, 10 trials). Without it, on
   the same world: the untuned elite and the map's best gait (adapt's first proposal);
5. the table, the camera against the truth, the medians the issue asks for, what the damage
   costs and how much of adapt's lead is the map, every goal checked against its limits,
   and every play a servo's protection ended, with the servo and whether it is the damaged one.

The trials take the time their computation takes, not the robot's, and measure the same
whatever the machine's load (rendering and tracking take no simulated time: the same run
twice gives the same figures to the last digit): about 1.2-3 s of wall time per 8 s play on
a loaded 2-core machine, half of it rendering and tracking, two twins at a time with
--workers 2, some 10-20 minutes in all for the defaults (and some 1.2 MB of recording a
trial in OUT). Not a timed test: it measures; what it prints goes into docs/adapt.md as
measured.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import math
import multiprocessing
import re
import statistics
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml
from closed_loop import HARDWARE, GoalLog, bench_config, load_line, modbot, run_settings, twin_bench

from modbot.deploy.camera import PlayCamera
from modbot.errors import ModbotError
from modbot.events import Events
from modbot.hardware.config import HardwareConfig
from modbot.hardware.errors import LimitExceededError, ServoFaultError, ServoSetupError
from modbot.robot.file import RobotFile
from modbot.robot.source import robot_from_cell
from modbot.simulation.world import World, parse_world
from modbot.storage.tune_store import TuneStore, tune_store_path
from modbot.tracking.live import FedTracker
from modbot.tracking.markers import DEFAULT_MARKER_MM
from modbot.tracking.mjpeg import decode_jpeg
from modbot.tracking.preflight import CHECK_FRAMES, check_frames
from modbot.tracking.track import SHAPE_TOL
from modbot.tuning.measure import CameraMeasure, MeasurementLost, TruthWatcher
from transfer import HEAVY_MODULE, TEST_RANGES, heavy_module, test_world_values, world_document

if TYPE_CHECKING:
    from modbot.deploy.camera import CameraOutcome, PlayWatcher
    from modbot.deploy.recording import PlayRecorder
    from modbot.deploy.session import PlayOutcome
    from modbot.hardware.pacing import VirtualClock
    from modbot.tracking.mount import MarkerMount
    from modbot.tuning.run import TuneResult
    from modbot.twin.build import TwinBench
    from modbot.twin.camera import FrameRenderer
    from modbot.twin.physics import Twin

DAMAGES = ("weak x0.3", "limp", "seized", "lost module")
SEARCH = {"initial_population": 100, "batch_size": 50}
#: What is played with the damage, and on the same world without it.
DAMAGED, UNDAMAGED = ("tune", "adapt", "ablation"), ("untuned", "map best")
DEFAULT_SEED = 29


# --- the worlds ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Target:
    """Where a robot's damages strike: the joint whose servo, made limp, costs its elite the most
    distance in simulation (the weak, limp and seized servo's), and the module whose loss costs it
    the most among those that leave at least half of its joints (the lost module's); chosen on
    the search's own world, before any twin world is drawn, with what each costs there."""

    joint: str
    module: str
    words: str


def harm_targets(run: Path, cell: tuple[int, int]) -> Target:
    """The damages' target on this elite (see Target): one simulation a joint and a module."""
    import dataclasses

    from modbot.simulation.evaluate import evaluate
    from modbot.storage import open_archive

    settings = run_settings(run)
    robot = robot_from_cell(cell, run).robot
    genome = open_archive(run).elite(cell).genome
    joints = robot.phenotype().joints

    def walked(entry: dict[str, object]) -> float:
        world = parse_world({"damage": [entry]}, f"the damage {entry}")
        return evaluate(genome, dataclasses.replace(settings, world=world)).fitness or 0.0

    whole = evaluate(genome, settings).fitness or 0.0
    limp = min((walked({"kind": "limp", "joint": j.path or "root"}), j.path or "root") for j in joints)
    left = {j.path: sum(1 for k in joints if not (k.path == j.path or k.path.startswith(f"{j.path}/"))) for j in joints}
    lost = min((walked({"kind": "lost", "module": p}), p) for p, n in left.items() if p and 2 * n >= len(joints))
    words = (
        f"undamaged {whole:.3f} m in simulation; limp {limp[1]} {limp[0]:.3f} m (the costliest joint), "
        f"lost {lost[1]} {lost[0]:.3f} m (the costliest module that leaves half of the joints)"
    )
    return Target(limp[1], lost[1], words)


def damage_entry(target: Target, kind: str) -> dict[str, object]:
    """The damage `kind` at its target (see the module docstring)."""
    if kind == "weak x0.3":
        return {"kind": "weak", "joint": target.joint, "factor": 0.3}
    if kind == "limp":
        return {"kind": "limp", "joint": target.joint}
    if kind == "seized":
        return {"kind": "seized", "joint": target.joint, "angle": 0.0}
    return {"kind": "lost", "module": target.module}


def damaged_servos(robot: RobotFile, target: Target, kind: str) -> frozenset[int]:
    """The IDs of the servos the damage `kind` harms (a lost module's: all of those below it)."""
    entry = damage_entry(target, kind)
    if entry["kind"] == "lost":
        lost = str(entry["module"])
        below = [j for j in robot.joints if not lost or j.path == lost or j.path.startswith(f"{lost}/")]
        return frozenset(j.servo_id for j in below)
    path = "" if entry["joint"] == "root" else str(entry["joint"])
    return frozenset(j.servo_id for j in robot.joints if j.path == path)


@dataclass(frozen=True)
class Draw:
    """One robot x damage's twin world: transfer.py's test-world values and the heavy module."""

    index: int
    values: dict[str, float]
    heavy: str
    target: Target

    def document(self, damage: str | None) -> dict[str, Any]:
        """The world file (docs/twin.md): the draw, and `damage` on top (None: undamaged)."""
        doc = world_document(self.values, self.heavy)
        if damage is not None:
            doc["damage"] = [damage_entry(self.target, damage)]
        return doc

    def line(self) -> str:
        v = self.values
        return (
            f"friction x{v['friction']:.2f}, mass x{v['mass']:.2f} ({self.heavy or 'root'} x{HEAVY_MODULE:g}), "
            f"stall x{v['stall_torque']:.2f}, speed x{v['no_load_speed']:.2f}, dead time {1000 * v['delay']:.0f} ms, "
            f"backlash {v['backlash']:.3f} rad, dead band {v['deadband']:.4f} rad, "
            f"supply {v['voltage']:.2f} V at {v['resistance']:.2f} Ohm"
        )


Key = tuple[tuple[int, int], str]  # (cell, damage)


def draw_worlds(run: Path, keys: list[Key], seed: int, targets: dict[tuple[int, int], Target]) -> dict[Key, Draw]:
    """One world per robot x damage, drawn from `seed` (the heavy module too, from the seed and the world's place)."""
    values = test_world_values(len(keys), seed)
    draws = {}
    for i, ((cell, damage), v) in enumerate(zip(keys, values)):
        robot = robot_from_cell(cell, run).robot
        draws[(cell, damage)] = Draw(i, v, heavy_module(robot, 1000 * seed + i), targets[cell])
    return draws


# --- the twin and its camera --------------------------------------------------------------
#: What the tracker calls the twin's camera in what it says.
CAMERA_NAME = "the twin's camera"
#: The most tilt from straight up at which the tracker takes the marker, whichever way it
#: tilts: tilted about a diagonal, the other diagonal is foreshortened by cos(tilt), and a
#: quad whose diagonals differ by more than SHAPE_TOL is refused as not the marker
#: (tracking/track.py): 31.8 deg for 0.15 (the assembly guide's rule, 30 deg, is inside it:
#: simulation/marker_view.py; about a side the tracker would take 42 deg).
TRACKED_TILT_DEG = math.degrees(math.acos(1.0 - SHAPE_TOL))


@contextmanager
def camera_twin(robot: RobotFile, world: World, config: HardwareConfig, size: tuple[int, int]
) -> Iterator[tuple[TwinBench, VirtualClock, FrameRenderer]]:  # fmt: skip
    """The robot's twin in `world` on a virtual clock, its bus timed like the config's adapter
    (closed_loop.twin_bench), its scene as `modbot emulator --robot --camera` draws it
    (twin.scene.decorate_scene: the overhead camera, the marker, the floor board) and the
    renderer that camera serves its MJPEG from (twin.camera.FrameRenderer, frames of `size`)."""
    from modbot.twin.camera import CameraSettings, FrameRenderer
    from modbot.twin.scene import decorate_scene

    bench, clock = twin_bench(robot, world, config, decorate_scene(robot.phenotype(), world, size))
    renderer = FrameRenderer(bench.twin.model, CameraSettings(0, size[0], size[1]))
    try:
        yield bench, clock, renderer
    finally:
        renderer.close()


class TwinFilm:
    """The twin's camera on the play's virtual clock, measured from the tracker on as `modbot
    adapt --camera` measures (tuning.measure.CameraMeasure of a PlayCamera): before each play,
    frames of the robot at rest are checked as a camera is (tracking.preflight.check_frames,
    a TrackingError before anything moves); during it, at the first control tick at or after
    each of the camera's frame times (`fps` a simulated second), the twin's state is rendered
    by the camera's renderer, its JPEG decoded as the MJPEG path decodes it and fed, stamped
    with the tick's time on the clock, to the PlayCamera's tracker (a FedTracker), whose ticks
    put it on the play's time and whose window gives the distance. Rendering takes no simulated
    time: the frames are the same whatever the machine's load. `seconds`: the wall time spent
    rendering and tracking."""

    def __init__(
        self, twin: Twin, clock: VirtualClock, renderer: FrameRenderer, fps: float, mount: MarkerMount | None
    ) -> None:
        self.twin, self.clock, self.renderer, self.mount = twin, clock, renderer, mount
        self.period = 1.0 / fps
        self.seconds = 0.0

    def frame(self) -> np.ndarray:
        """The twin's state now, as the camera's MJPEG gives it to the tracker (grayscale)."""
        jpeg = self.renderer.frame(self.twin.snapshot().tobytes())
        return decode_jpeg(jpeg, CAMERA_NAME)

    def watcher(self) -> PlayWatcher:
        """A fresh camera for one play, checked first (the robot at rest, as often as the check reads)."""
        t0 = time.perf_counter()
        still = self.frame()
        frames = ((still, k * self.period) for k in range(CHECK_FRAMES))
        check_frames(CAMERA_NAME, frames, marker_mm=DEFAULT_MARKER_MM, mount=self.mount)
        fed = FedTracker(CAMERA_NAME, mount=self.mount, timing="the twin's virtual clock")
        camera = PlayCamera(CAMERA_NAME, marker_mm=DEFAULT_MARKER_MM, mount=self.mount, clock=self.clock, live=fed)
        self.seconds += time.perf_counter() - t0
        return _Filmed(self, camera, fed)


class _Filmed:
    """One play filmed: a frame at the first tick at or after each frame time, then the camera's tick."""

    def __init__(self, film: TwinFilm, camera: PlayCamera, fed: FedTracker) -> None:
        self.film, self.camera, self.fed = film, camera, fed
        self.due: float | None = None  # the next frame's time on the clock

    def start(self) -> None:
        self.camera.start()

    def on_tick(self, t: float) -> None:
        film, now = self.film, self.film.clock()
        if self.due is None or now >= self.due:
            t0 = time.perf_counter()
            self.fed.feed(film.frame(), now)
            film.seconds += time.perf_counter() - t0
            due = now if self.due is None else self.due
            self.due = due + film.period * (math.floor((now - due) / film.period) + 1)
        self.camera.on_tick(t)

    def finish(self, recorder: PlayRecorder | None = None) -> CameraOutcome:
        return self.camera.finish(recorder)


class CameraAndTruth:
    """`modbot adapt --camera`'s measure (the camera's distance is what each trial stores),
    with the twin's truth over the same play kept beside it: `pairs` holds (camera, truth, camera
    frames a second in the window) of every stored trial, `lost` counts the plays the camera
    measured nothing of (not stored; the tune retries them)."""

    kind = "camera"

    def __init__(self, camera: CameraMeasure, twin: Twin) -> None:
        self.camera, self.twin = camera, twin
        self.pairs: list[tuple[float, float, float]] = []
        self.lost = 0
        self.truth: CameraOutcome | None = None

    def watcher(self) -> PlayWatcher | None:
        camera = self.camera.watcher()
        assert camera is not None
        return _Beside(camera, TruthWatcher(self.twin), self)

    def distance(self, outcome: PlayOutcome) -> float:
        try:
            distance = self.camera.distance(outcome)
        except MeasurementLost:
            self.lost += 1
            raise
        truth = self.truth.distance_m if self.truth is not None else None
        seen = outcome.camera.window if outcome.camera is not None else None
        fps = seen.frames / (seen.end - seen.start) if seen is not None and seen.end > seen.start else float("nan")
        self.pairs.append((distance, float("nan") if truth is None else truth, fps))
        return distance


class _Beside:
    """The camera watching a play, the twin's truth sampled on the same ticks."""

    def __init__(self, camera: PlayWatcher, truth: TruthWatcher, owner: CameraAndTruth) -> None:
        self.camera, self.truth, self.owner = camera, truth, owner

    def start(self) -> None:
        self.camera.start()

    def on_tick(self, t: float) -> None:
        self.camera.on_tick(t)
        self.truth.on_tick(t)

    def finish(self, recorder: PlayRecorder | None = None) -> CameraOutcome:
        self.owner.truth = self.truth.finish()
        return self.camera.finish(recorder)


# --- one tune or adaptation ---------------------------------------------------------------
@dataclass(frozen=True)
class Budget:
    """What every job shares: a trial's length, tune's and adapt's caps, the camera's frames."""

    seconds: float = 8.0
    tune_trials: int = 30
    adapt_trials: int = 10
    camera: tuple[int, int, float] = (640, 480, 15.0)  # width, height, frames a second


@dataclass(frozen=True)
class Job:
    run: Path
    cell: tuple[int, int]
    damage: str
    what: str  # DAMAGED (on the damaged world) or UNDAMAGED (on the same world without the damage)
    out: Path
    gaits: Path
    draw: Draw
    budget: Budget

    @property
    def folder(self) -> Path:
        return self.out / f"{self.what.replace(' ', '_')}-{self.cell[0]}-{self.cell[1]}-{self.damage.replace(' ', '_')}"


@dataclass(frozen=True)
class Ended:
    """What ended a tune or an adaptation before its end (its stored trials count)."""

    line: str
    protection: bool  # a servo's protection (an alarm, a temperature or voltage limit, a servo a stop left limp)
    servo: int | None
    damaged: bool  # that servo is one the damage harms

    @classmethod
    def of(cls, exc: ModbotError, damaged: frozenset[int]) -> Ended:
        protection = isinstance(exc, ServoFaultError | LimitExceededError | ServoSetupError)
        servo = getattr(exc, "servo_id", None)
        if not isinstance(servo, int) or servo < 0:
            found = re.search(r"\bID (\d+)", str(exc))
            servo = int(found.group(1)) if found else None
        return cls(str(exc), protection, servo, servo in damaged)

    def who(self) -> str:
        if self.servo is None:
            return "no servo named"
        return f"ID {self.servo}, {'the damaged servo' if self.damaged else 'an undamaged servo'}"


@dataclass(frozen=True)
class Outcome:
    job: Job
    distances: tuple[float, ...]  # the camera's, as stored (none stored: a 0)
    stopped: bool
    outside: tuple[str, ...]
    wall: float
    pairs: tuple[tuple[float, float, float], ...] = ()  # (camera, truth, fps) of each stored trial
    lost: int = 0
    camera_s: float = 0.0  # wall time rendering and tracking the camera's frames
    ended: Ended | None = None
    stored: int = 0  # trials stored


def play_trials(job: Job, bench: TwinBench, clock: VirtualClock, config: HardwareConfig, measure: CameraAndTruth,
    events: Events) -> TuneResult:  # fmt: skip
    from modbot.adaptation import BayesSettings
    from modbot.gaits.stored import load_gait_map
    from modbot.tuning.twin import TuneBudget, TwinParts, adapt_on_twin, tune_on_twin

    given = job.budget
    if job.what in ("tune", "untuned"):
        budget = TuneBudget(trials=given.tune_trials if job.what == "tune" else 1, seconds=given.seconds, seed=1)
        return tune_on_twin(bench, clock, job.folder, budget, config=config, measure=measure, events=events)
    settings = {
        "adapt": BayesSettings(max_trials=given.adapt_trials),
        "ablation": BayesSettings(prior="data", stop_on="none", max_trials=given.adapt_trials),
        "map best": BayesSettings(max_trials=1),  # adapt's first proposal: the map's best gait
    }[job.what]
    budget = TuneBudget(trials=settings.max_trials, seconds=given.seconds, seed=1)
    parts = TwinParts(config=config, measure=measure)
    gaits = load_gait_map(job.gaits)
    return adapt_on_twin(bench, clock, job.folder, gaits, budget, settings=settings, parts=parts, events=events)


def run_job(job: Job) -> Outcome:
    from modbot.deploy.camera import marker_mount

    robot = robot_from_cell(job.cell, job.run).robot
    config = bench_config(robot)
    damage = job.damage if job.what in DAMAGED else None
    source = f"world {job.draw.index}" + (f" + {damage}" if damage else "")
    world = parse_world(job.draw.document(damage), source)
    name = f"{job.cell[0]},{job.cell[1]} {job.damage} {job.what}"

    def say(line: str) -> None:
        print(f"  {name}: {line}", file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    width, height, fps = job.budget.camera
    with camera_twin(robot, world, config, (width, height)) as (bench, clock, renderer):
        spy = GoalLog(bench)
        film = TwinFilm(bench.twin, clock, renderer, fps, marker_mount(robot))
        measure = CameraAndTruth(CameraMeasure(film.watcher), bench.twin)
        ended = None
        try:
            result = play_trials(job, bench, clock, config, measure, Events(info=say, warning=say))
            distances, stopped = tuple(t.distance for t in result.trials), result.stopped is not None
        except ModbotError as exc:  # a protection, a lost camera: torque released, its stored trials count
            say(f"ended by {exc}")
            harmed = damaged_servos(robot, job.draw.target, job.damage) if damage else frozenset()
            ended, stopped, distances = Ended.of(exc, harmed), False, ()
            if tune_store_path(job.folder).exists():
                with TuneStore.open(job.folder, read_only=True) as store:
                    distances = tuple(t.distance for t in store.trials(len(robot.joints)))
    wall = time.perf_counter() - t0
    outside = tuple(spy.outside(config, robot))
    pairs, lost = tuple(measure.pairs), measure.lost
    return Outcome(job, distances or (0.0,), stopped, outside, wall, pairs, lost, film.seconds, ended, len(distances))


# --- the robots and their maps ------------------------------------------------------------
def best_elites(run: Path, n: int) -> list[tuple[int, int]]:
    """The best n elites of 3-6 joints whose marker the camera can follow: on a face rigid
    with the root (a plate beside the root lies below the limbs that swing over it), and
    facing up within the tracker's tilt (TRACKED_TILT_DEG; the assembly guide's 30 deg is inside it)
    for at least the guide's share of the run's fitness window in simulation (assembly/marker.py).
    The others are passed over, and said."""
    from modbot.assembly.marker import FACING_ENOUGH, robot_marker
    from modbot.simulation.marker_view import FACING_LIMIT_DEG, facing_up_share
    from modbot.storage import open_archive

    settings = run_settings(run)
    chosen = []
    for cell in open_archive(run).filled():  # best fitness first
        if not 3 <= cell[1] <= 6:
            continue
        robot = robot_from_cell(cell, run).robot
        place = robot_marker(robot)
        if place is None or place.on_plate:
            where = "no place for it" if place is None else place.words
            print(f"  {cell}: passed over: the marker {where}")
            continue
        facing = facing_up_share(robot.phenotype(), place, settings, limit_deg=TRACKED_TILT_DEG)
        if facing < FACING_ENOUGH:
            guide = facing_up_share(robot.phenotype(), place, settings)
            print(
                f"  {cell}: passed over: the marker {place.words} faces up within the tracker's "
                f"{TRACKED_TILT_DEG:.0f} deg {facing:.0%} of the window, under {FACING_ENOUGH:.0%} "
                f"(within the guide's {FACING_LIMIT_DEG:.0f} deg: {guide:.0%})"
            )
            continue
        chosen.append(cell)
        if len(chosen) == n:
            break
    return chosen


def make_maps(run: Path, cells: list[tuple[int, int]], out: Path, evaluations: int, workers: int) -> dict:
    from modbot.gaits.make import GaitMapRequest, make_gait_map

    maps = {}
    for cell in cells:
        t0 = time.perf_counter()
        folder = out / f"gaits-{cell[0]}-{cell[1]}"
        request = GaitMapRequest(
            robot=f"{cell[0]},{cell[1]}",
            run=run,
            out=folder,
            evaluations=evaluations,
            seed=1,
            hardware=HARDWARE,
            workers=workers,
        )
        made = make_gait_map(request)
        maps[cell] = (folder, made, time.perf_counter() - t0)
    return maps


def arguments() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--evaluations", type=int, default=1000, help="the run's budget (default: 1000)")
    p.add_argument("--map-evaluations", type=int, default=1000, help="each gait map's (default: 1000)")
    p.add_argument("--seconds", type=float, default=8.0, help="a trial's length, 2 s + the window (default: 8)")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help=f"the twin worlds' draw (default: {DEFAULT_SEED})")
    p.add_argument("--robots", type=int, default=3)
    p.add_argument("--damages", type=int, default=len(DAMAGES), help="the first N damages (a smoke run)")
    p.add_argument("--tune-trials", type=int, default=30)
    p.add_argument("--adapt-trials", type=int, default=10, help="adapt's and the ablation's cap (default: 10)")
    p.add_argument("--camera-size", default="640x480", help="the twin camera's frames, WxH (default: 640x480)")
    p.add_argument("--camera-fps", type=float, default=15.0, help="the twin camera's rate (default: 15)")
    p.add_argument("--workers", type=int, default=2, help="processes for the run, the maps and the twins")
    p.add_argument("--out", type=Path, default=None)
    p.add_argument("--report", action="store_true", help="with --out: the table again from OUT/outcomes.json, no play")
    return p.parse_args()


def load_outcomes(path: Path) -> list[Outcome]:
    """The outcomes a run kept (`OUT/outcomes.json`), to print its report again."""
    outcomes = []
    for o in json.loads(path.read_text()):
        j, d, b = o["job"], o["job"]["draw"], o["job"]["budget"]
        draw = Draw(d["index"], d["values"], d["heavy"], Target(**d["target"]))
        budget = Budget(b["seconds"], b["tune_trials"], b["adapt_trials"], tuple(b["camera"]))
        job = Job(
            Path(j["run"]), tuple(j["cell"]), j["damage"], j["what"], Path(j["out"]), Path(j["gaits"]), draw, budget
        )
        outcomes.append(
            Outcome(
                job,
                tuple(o["distances"]),
                o["stopped"],
                tuple(o["outside"]),
                o["wall"],
                tuple(tuple(p) for p in o["pairs"]),
                o["lost"],
                o["camera_s"],
                Ended(**o["ended"]) if o["ended"] else None,
                o["stored"],
            )
        )
    return outcomes


def main() -> None:
    args = arguments()
    out = args.out or Path(tempfile.mkdtemp(prefix="modbot-adapt-bench-"))
    out.mkdir(parents=True, exist_ok=True)
    t_all = time.perf_counter()
    if args.report:
        report(load_outcomes(out / "outcomes.json"), args, 0.0)
        return
    print(load_line())
    run = out / "run"
    cfg = out / "run.yaml"
    cfg.write_text(yaml.safe_dump({**SEARCH, "evaluation": {"warmup": 2.0, "duration": args.seconds - 2.0}}))
    if not (run / "run.sqlite").exists():
        evolve = ["evolve", "--algorithm", "map-elites", "--config", str(cfg), "--evaluations", str(args.evaluations)]
        modbot([*evolve, "--seed", "1", "--out", str(run), "--workers", str(args.workers), "--quiet"])
    cells = best_elites(run, args.robots)
    print(f"robots: the best {len(cells)} elites of 3-6 joints of {run} whose marker the camera sees: {cells}")
    maps = make_maps(run, cells, out, args.map_evaluations, args.workers)
    print("\ngait maps:")
    for cell, (folder, _made, wall) in maps.items():
        from modbot.gaits.stored import load_gait_map

        stored = load_gait_map(folder)
        print(
            f"  {cell}: {len(stored.elites)} of {stored.cells} cells ({len(stored.elites) / stored.cells:.0%}), "
            f"{stored.evaluations} simulations, {wall:.0f} s on {args.workers} workers, "
            f"best {float(stored.fitness().max()):.3f} m"
        )
    keys = [(c, d) for c in cells for d in DAMAGES[: args.damages]]
    targets = {c: harm_targets(run, c) for c in cells}
    print("\nwhere the damages strike (each robot's costliest joint and module, in simulation):")
    for cell, target in targets.items():
        print(f"  {cell}: {target.words}")
    draws = draw_worlds(run, keys, args.seed, targets)
    ranges = ", ".join(f"{k} {lo:g}..{hi:g}" for k, (lo, hi) in TEST_RANGES.items())
    print(f"\ntwin worlds, drawn with --seed {args.seed} (benchmarks/transfer.py's test worlds: {ranges}):")
    for (cell, damage), draw in draws.items():
        print(f"  {draw.index:>2} {cell[0]},{cell[1]} {damage:<12} {draw.line()}")
    width, height = (int(v) for v in args.camera_size.lower().split("x"))
    budget = Budget(args.seconds, args.tune_trials, args.adapt_trials, (width, height, args.camera_fps))
    jobs = [Job(run, c, d, w, out, maps[c][0], draws[(c, d)], budget) for c, d in keys for w in (*DAMAGED, *UNDAMAGED)]
    jobs.sort(key=lambda j: j.what != "tune")  # the longest first
    with cf.ProcessPoolExecutor(args.workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        outcomes = list(pool.map(run_job, jobs))
    kept = out / "outcomes.json"  # every job's stored distances, (camera, truth, fps) pairs and ending
    kept.write_text(json.dumps([asdict(o) for o in outcomes], default=str, indent=1))
    print(f"\neach tune's and adaptation's trials: {kept}")
    report(outcomes, args, time.perf_counter() - t_all)


# --- the report ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Row:
    """One robot x damage: its five tunes and adaptations, and the distances the table shows."""

    cell: tuple[int, int]
    damage: str
    of: dict[str, Outcome]  # by what was played (DAMAGED, UNDAMAGED)

    @property
    def clean(self) -> float:  # the untuned elite without the damage
        return self.of["untuned"].distances[0]

    @property
    def clean_map(self) -> float:  # the map's best gait without the damage
        return self.of["map best"].distances[0]

    @property
    def untuned(self) -> float:  # tune's trial 1: the elite's own gait with the damage
        return self.of["tune"].distances[0]

    def tune(self, trials: int | None = None) -> float:
        return max(self.of["tune"].distances[:trials])

    @property
    def best_tune(self) -> float:
        return self.tune()

    @property
    def first(self) -> float:  # adapt's first trial: the map's best gait with the damage
        return self.of["adapt"].distances[0]

    @property
    def adapt(self) -> float:
        return max(self.of["adapt"].distances)

    @property
    def ablation(self) -> float:
        return max(self.of["ablation"].distances)

    def errors(self) -> list[tuple[float, float]]:
        """(|camera - truth|, truth) of every stored trial of the row."""
        return [(abs(c - tr), tr) for o in self.of.values() for c, tr, _ in o.pairs if tr == tr]

    def line(self, cap: int) -> str:
        """The table's row; a `!` after the best of a tune or adaptation: it ended early (listed below)."""

        def flag(what: str) -> str:
            return "!" if self.of[what].ended is not None else " "

        a = self.of["adapt"]
        err = [e for e, _ in self.errors()]
        worst = f"{1000 * max(err):6.1f}mm" if err else "-"
        early = "*" if a.stopped and len(a.distances) < cap else " "
        return (
            f"  {self.cell[0]},{self.cell[1]:<4} {self.damage:<12} {self.clean:8.3f}{flag('untuned')}"
            f"{self.clean_map:8.3f}{flag('map best')}{self.untuned:8.3f} {self.tune(10):8.3f} "
            f"{self.tune():8.3f}{flag('tune')}{self.first:8.3f} {self.adapt:8.3f}{flag('adapt')}"
            f"{len(a.distances):>5}{early} {self.ablation:11.3f}{flag('ablation')}{worst:>8}"
        )


def _median(values: list[float]) -> float:
    return statistics.median(values) if values else float("nan")


def _ratios(rows: list[Row], a: str, b: str) -> float:
    """The median over rows of a / b (properties of Row; b = 0: infinite)."""
    return _median([getattr(r, a) / getattr(r, b) if getattr(r, b) > 0 else float("inf") for r in rows])


def report(outcomes: list[Outcome], args: argparse.Namespace, wall: float) -> None:
    by = {(o.job.cell, o.job.damage, o.job.what): o for o in outcomes}
    keys = sorted({(o.job.cell, o.job.damage) for o in outcomes}, key=lambda k: (k[0], DAMAGES.index(k[1])))
    rows = [Row(c, d, {w: by[(c, d, w)] for w in (*DAMAGED, *UNDAMAGED)}) for c, d in keys]
    n_adapt = args.adapt_trials
    print(
        f"\n{args.seconds:g} s trials (window {args.seconds - 2:g} s), distances in m measured by the twin's camera "
        f"({args.camera_size} at {args.camera_fps:g} fps), each robot x damage on its own twin world:"
    )
    cols = ("untuned", "map best", "untuned", "tune@10", f"tune@{args.tune_trials}", "adapt#1", f"adapt@{n_adapt}")
    print(f"  {'':20} {'-- undamaged --':>17}  {'-- damaged ' + '-' * 43:<52}")
    print(
        f"  {'robot':>6} {'damage':<12} " + " ".join(f"{c:>8}" for c in cols)
        + f" {'trials':>6} {f'ablation@{n_adapt}':>11} {'cam err':>8}"
    )  # fmt: skip
    for row in rows:
        print(row.line(n_adapt))
    print(f"  (* adapt stopped by its criterion before {n_adapt} trials; adapt#1 is its first trial, the map's best)")
    print("  (!: it ended early, see below; cam err: the largest |camera - truth| of the row's stored trials)")
    camera_summary(outcomes)
    n, tune_at = len(rows), f"tune@{args.tune_trials}"
    print(f"\nmedian adapt@{n_adapt} / {tune_at}: {_ratios(rows, 'adapt', 'best_tune'):.2f} (the issue asks >= 0.80)")
    print(f"median adapt@{n_adapt} / untuned elite: {_ratios(rows, 'adapt', 'untuned'):.2f} (the issue asks >= 1.5)")
    ahead_tune, ahead_abl = sum(r.adapt > r.tune(10) for r in rows), sum(r.adapt > r.ablation for r in rows)
    print(f"adapt ahead of tune at 10 trials: {ahead_tune} of {n}; ahead of the ablation: {ahead_abl} of {n}")
    at10 = {
        "adapt": [r.adapt for r in rows],
        "tune": [r.tune(10) for r in rows],
        "ablation": [r.ablation for r in rows],
    }
    paired = {k: _median([a / b if b > 0 else math.inf for a, b in zip(at10["adapt"], v)]) for k, v in at10.items()}
    print(
        "at 10 trials, the median distance: " + ", ".join(f"{k} {_median(v):.3f} m" for k, v in at10.items())
        + f"; median adapt / tune {paired['tune']:.2f}, adapt / ablation {paired['ablation']:.2f}"
    )  # fmt: skip
    print(
        f"what the damage costs: median untuned damaged / undamaged {_ratios(rows, 'untuned', 'clean'):.2f}; "
        f"the map's best damaged / undamaged {_ratios(rows, 'first', 'clean_map'):.2f}"
    )
    print(
        f"how much is the map: median map best / untuned elite, undamaged {_ratios(rows, 'clean_map', 'clean'):.2f}; "
        f"adapt@{n_adapt} / its first trial (the map's best, damaged) {_ratios(rows, 'adapt', 'first'):.2f}"
    )
    endings(outcomes)
    trials = sum(o.stored for o in outcomes)
    whole = f"; {wall:.0f} s in all" if wall > 0 else " (reported again from outcomes.json)"
    print(f"{trials} trials, {sum(o.wall for o in outcomes):.0f} s of trial wall time{whole}")
    print(load_line())


def camera_summary(outcomes: list[Outcome]) -> None:
    """How far the camera's distances were from the truth's, its frame rate, its lost plays."""
    pairs = [p for o in outcomes for p in o.pairs]
    absolute = [abs(c - tr) for c, tr, _ in pairs if tr == tr]
    relative = [abs(c - tr) / tr for c, tr, _ in pairs if tr == tr and tr >= 0.05]
    fps = [f for _, _, f in pairs if f == f]
    nan = float("nan")
    print(
        f"\nthe camera against the twin's truth over the same window, {len(absolute)} stored trials: |camera - truth| "
        f"median {1000 * _median(absolute):.1f} mm, max {1000 * max(absolute, default=nan):.1f} mm; "
        f"where the truth is >= 5 cm ({len(relative)} trials) median {100 * _median(relative):.1f} %, "
        f"max {100 * max(relative, default=nan):.1f} %"
    )
    print(
        f"camera frames in the window: median {_median(fps):.1f} a second (min {min(fps, default=nan):.1f}); "
        f"plays the camera measured nothing of (not stored, retried): {sum(o.lost for o in outcomes)}; "
        f"rendering and tracking its frames took {sum(o.camera_s for o in outcomes):.0f} s of the "
        f"{sum(o.wall for o in outcomes):.0f} s of trial wall time"
    )


def endings(outcomes: list[Outcome]) -> None:
    """Goals outside their limits, and every tune or adaptation that ended early and why."""
    outside = [f"{o.job.cell} {o.job.damage} {o.job.what}: {line}" for o in outcomes for line in o.outside]
    print(f"goals outside their limits: {len(outside)}" + ("".join(f"\n  {line}" for line in outside[:10])))
    ended = [(o, o.ended) for o in outcomes if o.ended is not None]
    protection = [(o, e) for o, e in ended if e.protection]
    undamaged = sum(not e.damaged for _, e in protection)
    print(f"ended by a servo's protection: {len(protection)}; stopped on an undamaged servo: {undamaged}")
    for o, e in protection:
        print(f"  {o.job.cell} {o.job.damage} {o.job.what} after {o.stored} trials ({e.who()}): {e.line}")
    other = [(o, e) for o, e in ended if not e.protection]
    if other:
        print(f"ended otherwise (a lost camera, ...): {len(other)}")
    for o, e in other:
        print(f"  {o.job.cell} {o.job.damage} {o.job.what} after {o.stored} trials: {e.line}")


if __name__ == "__main__":
    main()
