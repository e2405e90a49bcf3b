"""How faithful the bench twin is, how a perturbed world shows a gap, and whether it keeps real time.

For the best elites of a run (default: a tiny MAP-Elites run made here), each elite is
played on the twin exactly as `modbot play CELL --run RUN --port TWIN --duration 22
--with-sim` plays it (the same session function, in this process; the twin is a
`modbot emulator --robot CELL --run RUN` subprocess with a 1 ms adapter latency), and the
root's XY distance over the fitness window (2..22 s after the gait starts) is taken

* from the twin's truth (the `truth` command of its control channel; the gait starts where
  the wave's goals reached the twin: `goals`, their median offset from the times the log
  says they reached the bus): "twin",
* from the `--with-sim` replay of the play's own log, exactly as `modbot play --with-sim`
  simulates it (from the joint angles read after the ramp, the root set down on the floor
  as built; each goal from the step nearest the time the log says it reached the bus: its
  send stamp plus its packet's wire time): "with-sim", the issue's criterion,
* from MuJoCo's replay of the same goals started from the twin's own full state at the
  gait's start (`state`): at the log's arrival times ("replay") and at the times the goals
  reached the twin ("arrived": what the twin itself adds),
* and the run's stored fitness (the evaluation: a new setpoint every 5 ms physics step).

with-sim/stored - 1 is the control path (50 Hz goals over a bus, the ramp, the pose the
robot starts from), which the twin does not cause. "jitter" is the spread (5..95 %) of the
twin's arrival times about the log's (the step grid alone makes it up to 5 ms; more is the
loaded machine's scheduling of the host and the twin), and "±1 step" the gait's own
sensitivity: how much the arrived replay changes when its goals act one physics step
earlier or later. The same table follows with a world file (default
sim_models/worlds/perturbed.yaml), with the mean per-joint sim-vs-real RMS that `--with-sim`
reports. Last, real time: a 20-module robot on the twin with the camera at 640x480 and 10
fps while a play runs: the achieved real-time factor of the physics, its largest backlog,
and the camera's frame rate.

    python benchmarks/twin_fidelity.py [--run DIR] [--elites 10] [--world FILE]
        [--skip-plain] [--skip-world] [--skip-realtime] [--nice -10]
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from _twin import ENV, TwinProcess
from mujoco import rollout

from modbot.assembly.robot_file import RobotFile, robot_from_genome, save_robot_file
from modbot.deploy.robot_source import choose_robot
from modbot.deploy.session import play_on_hardware
from modbot.deploy.sim_replay import replay_log
from modbot.genome.tree import Genome, ModuleNode, rect, servo
from modbot.hardware.channels import ServoChannel, TickConverter
from modbot.hardware.control_tables import get_model
from modbot.hardware.dynamixel.config import parse_hardware_config
from modbot.hardware.errors import CommError
from modbot.hardware.playback.loop import PlaybackLog
from modbot.simulation.builder import build_model
from modbot.simulation.physics import default_physics
from modbot.simulation.replay import goal_controls, initial_state
from modbot.storage import open_archive

ROOT = Path(__file__).resolve().parents[1]
PERTURBED = ROOT / "sim_models" / "worlds" / "perturbed.yaml"
TINY_RUN = "evaluations: 400\ninitial_population: 100\nbatch_size: 50\n"
DURATION = 22.0
#: Safety limits of the benchmark's plays: a load held for up to an hour is allowed.
RELAXED = {"max_load_s": 3600.0}
#: How long the host waits for a reply: the twin is another process on a busy machine.
REPLY_MS = 150.0
WINDOW = (2.0, 22.0)
#: Plays of one elite tried before the benchmark gives up (a loaded machine can stall the
#: twin past the reply window during the set-up; the play then stops before anything moves).
TRIES = 3


def make_run(out: Path) -> Path:
    """A tiny MAP-Elites run at `out` (made once; later calls reuse it)."""
    if out.exists():
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    cfg = out.parent / "twin-fidelity-tiny.yaml"
    cfg.write_text(TINY_RUN)
    cmd = [sys.executable, "-m", "modbot", "evolve", "--algorithm", "map-elites", "--config", str(cfg)]
    cmd += ["--seed", "1", "--out", str(out), "--workers", "2", "--quiet"]
    subprocess.run(cmd, check=True, env=ENV)
    return out


def window_distance(t: np.ndarray, xy: np.ndarray, start: float) -> float:
    a = [np.interp(start + WINDOW[0], t, xy[:, k]) for k in range(2)]
    b = [np.interp(start + min(WINDOW[1], t[-1] - start), t, xy[:, k]) for k in range(2)]
    return float(math.hypot(b[0] - a[0], b[1] - a[1]))


def replay_from(
    robot: RobotFile, log: PlaybackLog, state: np.ndarray, shift: float, arrivals: np.ndarray | None = None
) -> float:
    """Root distance over the window of MuJoCo's replay of the goals the twin received (the
    log's, in the servos' ticks), on the search's model and servo, started from the twin's
    exact state `shift` s before the gait started (negative: after), each goal held from
    the step nearest the time the log says it reached the bus (at `arrivals` instead: the
    times it reached the twin)."""
    ph = default_physics()
    model = build_model(robot.phenotype(), ph).model
    dt = ph.timestep
    n = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    channels = [ServoChannel(j.servo_id, get_model(j.model), j.inverted, j.offset) for j in robot.joints]
    ticks = TickConverter(channels)
    goals = np.array([ticks.to_rad(ticks.to_ticks(g)) for g in log.commanded])
    sent = bus_arrivals(log) + shift
    if arrivals is not None:
        sent = np.asarray(arrivals, dtype=float)
    controls = goal_controls(sent, goals, dt, float(sent[-1]) + dt, nearest=True)
    data = mujoco.MjData(model)
    physics, warm = state[: state.size - model.nv], state[state.size - model.nv :]
    if physics.size != n:  # a world with another servo (its delay's history): carry qpos and qvel over
        start = initial_state(model, physics[1 : 1 + model.nq], goals[0])
        start[1 + model.nq : 1 + model.nq + model.nv] = physics[1 + model.nq : 1 + model.nq + model.nv]
        physics = start
    out = np.empty((1, controls.shape[0], n))
    rollout.rollout(model, data, physics[None], controls[None], initial_warmstart=warm[None], state=out)
    xy = np.vstack([state[1:3], out[0, :, 1:3]])  # FULLPHYSICS: [time, qpos...]; the root's x, y first
    return window_distance(np.arange(xy.shape[0]) * dt, xy, shift)


def bus_arrivals(log: PlaybackLog) -> np.ndarray:
    """When the play's goals reached the bus as the play knows it (send stamp + wire time)."""
    if log.arrived is not None:
        return log.arrived
    return log.sent if log.sent is not None else log.times


def gait_start(twin: TwinProcess, log: PlaybackLog) -> tuple[float, np.ndarray]:
    """When the gait started on the twin's truth clock, and when each of the wave's goals
    reached the twin (its first servo): the median offset of those arrivals from the times
    the log says they reached the bus."""
    arrivals = twin.control.goals()
    sent = bus_arrivals(log)
    n = min(len(arrivals), len(sent))
    # the ramp's goals come first and a stop may hold the pose after: the wave's run of
    # arrivals is the one whose offsets from the send times are the steadiest
    best = min(range(len(arrivals) - n + 1), key=lambda k: float(np.std(arrivals[k : k + n] - sent[:n])))
    wave = arrivals[best : best + n]
    return float(np.median(wave - sent[:n])), wave


@dataclass(frozen=True)
class Played:
    """One play on the twin: distances (m) over the window of the twin, of the replay from the
    twin's state at the log's arrival estimates, the same at the twin's arrival times, of the
    --with-sim replay; the mean sim-vs-real RMS (rad); the arrived replay's spread under a
    step of timing; the spread (5..95 %, ms) of the twin's arrivals about the log's."""

    twin: float
    same_pose: float
    arrived: float
    with_sim: float
    rms: float
    spread: float
    jitter_ms: float


def play_on_twin(
    robot: RobotFile, twin: TwinProcess, recording: Path, limits: dict[str, float] | None = None
) -> Played:
    """Play `robot` on the twin as `modbot play --with-sim` does; see Played."""
    servos = [{"id": j.servo_id, "inverted": j.inverted, "offset": j.offset} for j in robot.joints]
    config = parse_hardware_config(
        {
            "port": twin.port,
            "model": robot.joints[0].model,
            "latency_ms": 1,
            "reply_timeout_ms": REPLY_MS,
            **({"limits": limits} if limits else {}),
            "servos": servos,
        },
        "benchmark",
    )
    twin.control.reset()
    outcome = play_on_hardware(robot, twin.port, config, DURATION, recording, with_sim=True)
    log = outcome.log
    truth = twin.control.truth()
    start, arrivals = gait_start(twin, log)
    twin_d = window_distance(truth[:, 0], truth[:, 1:3], start)
    t_state, state, _ = twin.control.state(start)
    same_pose = replay_from(robot, log, state, start - t_state)
    arrived = replay_from(robot, log, state, start - t_state, arrivals - t_state)
    spread = timing_spread(robot, log, state, start - t_state, arrivals - t_state, arrived)
    replay = replay_log(robot, log)
    sim_d = window_distance(log.times, replay.positions[:, 0, :2], 0.0)
    rms = [g.rms for g in outcome.sim_gap if g.samples]
    late = arrivals - start - bus_arrivals(log)[: arrivals.size]  # the twin's step grid: up to one step
    jitter = 1000 * float(np.percentile(late, 95) - np.percentile(late, 5))
    return Played(twin_d, same_pose, arrived, sim_d, float(np.mean(rms)) if rms else math.nan, spread, jitter)


def timing_spread(
    robot: RobotFile, log: PlaybackLog, state: np.ndarray, shift: float, arrivals: np.ndarray, arrived: float
) -> float:
    """How much the gait itself amplifies a physics step of timing: the largest relative
    change of the arrived replay's distance when its goals act one step (5 ms) earlier or
    later, all of them or each at random (two seeds)."""
    dt = default_physics().timestep
    rng = np.random.default_rng(0)
    moved = [arrivals - dt, arrivals + dt] + [arrivals + dt * rng.choice([-1.0, 1.0], arrivals.size) for _ in range(2)]
    return max(abs(replay_from(robot, log, state, shift, np.sort(m)) / arrived - 1) for m in moved)


Row = tuple[str, float, Played]


def table(title: str, rows: Sequence[Row], tolerance: float) -> None:
    print(f"\n{title}")
    print(
        f"{'cell':>7} {'stored m':>9} {'with-sim m':>10} {'replay m':>9} {'arrived m':>10} {'twin m':>8} "
        f"{'twin/replay':>12} {'twin/arrived':>13} {'±1 step':>8} {'twin/with-sim':>14} {'with-sim/stored':>16} "
        f"{'RMS rad':>8} {'jitter ms':>10}"
    )
    within = inside = exact_n = sim_n = 0
    for cell, stored, p in rows:
        ratio = p.twin / p.same_pose - 1 if p.same_pose > 0 else math.nan
        exact = p.twin / p.arrived - 1 if p.arrived > 0 else math.nan
        control = p.with_sim / stored - 1 if stored > 0 else math.nan
        sim = p.twin / p.with_sim - 1 if p.with_sim > 0 else math.nan
        within += abs(ratio) <= tolerance
        inside += abs(ratio) <= max(tolerance, p.spread)
        exact_n += abs(exact) <= tolerance
        sim_n += abs(sim) <= tolerance
        print(
            f"{cell:>7} {stored:9.3f} {p.with_sim:10.3f} {p.same_pose:9.3f} {p.arrived:10.3f} {p.twin:8.3f} "
            f"{ratio:+11.1%} {exact:+12.1%} {p.spread:7.1%} {sim:+13.1%} {control:+15.1%} {p.rms:8.3f} "
            f"{p.jitter_ms:10.1f}"
        )
    n = len(rows)
    print(f"twin within {tolerance:.0%} of the replay at the goals' arrival times on the twin: {exact_n} of {n}")
    print(f"twin within {tolerance:.0%} of the replay at the play's own arrival times: {within} of {n}")
    print(f"  ... or within that replay's own ±1 step spread: {inside} of {n}")
    print(f"twin within {tolerance:.0%} of the --with-sim replay (from the measured pose): {sim_n} of {n}")


def fidelity(
    run: Path, cells: list[tuple[int, int]], stored: dict[tuple[int, int], float], world: Path | None, folder: Path
) -> list[Row]:
    rows: list[Row] = []
    for m, j in cells:
        name = f"{m},{j}"
        robot = choose_robot(name, run).robot
        for attempt in range(TRIES):
            twin = TwinProcess(name, run, world=world)
            try:
                # a servo of some elites holds its full load for seconds (the twin shows it; the
                # default limit would stop the play after 2 s): the comparison needs the whole gait
                played = play_on_twin(robot, twin, folder / f"{m}-{j}.rrd", RELAXED)
                break
            except CommError as exc:  # a loaded machine stalled the twin past the reply window
                if attempt == TRIES - 1:
                    raise
                print(f"  {name}: {exc}; again on a new twin", file=sys.stderr)
            finally:
                twin.close()
        rows.append((name, stored[(m, j)], played))
        print(
            f"  {name}: twin {played.twin:.3f} m, with-sim {played.with_sim:.3f} m, replay {played.same_pose:.3f} m, "
            f"arrived {played.arrived:.3f} m, ±1 step {played.spread:.1%}, jitter {played.jitter_ms:.1f} ms",
            file=sys.stderr,
        )
    return rows


def big_robot() -> RobotFile:
    """20 modules, 14 joints: five arms of a servo, a cube and one or two servos."""

    def arm(k: int) -> ModuleNode:
        tips = {"+y": servo((0.3, 1.0, 0.5, 0.0), 0)}
        if k < 4:  # the fifth arm carries one tip: 20 modules in all
            tips["-y"] = servo((0.3, 1.0, 0.2, 0.0), 0)
        return servo((0.4, 1.0, 0.3 * k, 0.0), 0, **{"+x": rect(**tips)})

    genome = Genome(rect(0, **{s: arm(i) for i, s in enumerate(("+x", "-x", "+y", "-y", "+z"))}))
    robot = robot_from_genome(genome)
    assert robot.phenotype().size == 20
    return robot


@contextlib.contextmanager
def elapsed() -> Iterator[list[float]]:
    box = [time.monotonic()]
    yield box
    box[0] = time.monotonic() - box[0]


def realtime(folder: Path) -> None:
    robot = big_robot()
    path = save_robot_file(robot, folder / "big.yaml")
    twin = TwinProcess(str(path), camera=("640x480", 10.0))
    try:
        twin.control.status()
        frames0 = twin.control.status()["frames"]
        with elapsed() as wall:
            # its servos hold heavy arms: a long stall is what this robot does, not a fault here
            play_on_twin(robot, twin, folder / "big.rrd", RELAXED)
        status = twin.control.status()
    finally:
        twin.close()
    fps = (status["frames"] - frames0) / wall[0]
    print(f"\nreal time: 20 modules ({len(robot.joints)} joints), camera 640x480 at 10 fps, a {DURATION:g} s play")
    print(
        f"  physics real-time factor {status['rtf']:.3f} (since the twin started), largest backlog "
        f"{1000 * status['max_lag']:.1f} ms during the play; camera {fps:.1f} fps over {wall[0]:.1f} s"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--run", type=Path, default=None, help="a run (default: a tiny MAP-Elites run made in ./twin-fidelity-run)"
    )
    parser.add_argument("--elites", type=int, default=10)
    parser.add_argument("--world", type=Path, default=PERTURBED)
    parser.add_argument("--skip-realtime", action="store_true")
    parser.add_argument("--skip-world", action="store_true", help="no table with the world file")
    parser.add_argument("--skip-plain", action="store_true", help="no table without a world file")
    parser.add_argument(
        "--nice",
        type=int,
        default=0,
        help="change this process's niceness (and so the twins' it starts) by N first: -10 (needs the "
        "privilege) lets the host and the twin keep their timing on a machine others load (default 0)",
    )
    args = parser.parse_args()
    if args.nice:
        try:
            print(f"niceness {os.nice(args.nice)} (the host and the twins)")
        except OSError as exc:
            print(f"niceness unchanged ({exc.strerror})")
    with tempfile.TemporaryDirectory(prefix="twin-fidelity-") as tmp:
        folder = Path(tmp)
        run = args.run or make_run(Path("twin-fidelity-run").resolve())
        archive = open_archive(run)
        cells = archive.filled()[: args.elites]
        stored = {c: archive.elite(c).fitness for c in cells}
        print(f"run {run} ({archive.algorithm}, seed {archive.seed}): the {len(cells)} best elites")
        if not args.skip_plain:
            table("no world file (the search's physics and servo):", fidelity(run, cells, stored, None, folder), 0.02)
        if not args.skip_world:
            table(f"world {args.world.name}:", fidelity(run, cells, stored, args.world, folder), 0.02)
        if not args.skip_realtime:
            realtime(folder)
    return 0


if __name__ == "__main__":
    sys.exit(main())
