"""Cost of one fitness evaluation against MuJoCo's own stepping speed.

For a 20-module and a 5-module robot this prints, side by side in one run (median of
REPEATS interleaved repetitions):

  raw      the compiled model stepped by `mujoco.mj_step` in a tight Python loop for the
           evaluation's number of steps (22 s / 5 ms = 4,400), fed the same setpoints
           (one array row copied into data.ctrl per step) so the physics does the same work;
           a second comparison holds the start pose (ctrl set once) instead;
  evaluate `modbot.simulation.evaluate.evaluate(genome)`: realise + build_model (MjSpec
           compile) + vectorised setpoints + `mujoco.rollout` + fitness / stability checks;
  naive    a per-step Python control loop: data.ctrl = WaveController.setpoints(t), mj_step;
  protected `evaluate` with the bench's protection (two sensors a joint recorded by the
           rollout, the heat, supply and overload checks);
  new run  `evaluate` as new runs evaluate: the protection and the bench's start (slumped
           limp for 1 s, ramped to the start pose at 0.5 rad/s, then the gait);

and the ratios evaluate / raw (target <= 1.05), naive / evaluate (speed-up),
protected / evaluate and new run / evaluate. A breakdown of `evaluate` into its parts shows where any overhead goes.

    python benchmarks/evaluation.py [--repeats 7]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import mujoco
import numpy as np
from mujoco import rollout

from modbot.control.wave import WaveController, wave_setpoints
from modbot.genome.operators import random_genome
from modbot.genome.tree import Genome, rect, servo
from modbot.simulation.bench_start import BenchStart
from modbot.simulation.builder import build_model
from modbot.simulation.evaluate import EvalSettings, evaluate, fitness_from_trajectory
from modbot.simulation.phenotype import realise
from modbot.simulation.protection import default_protection

_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS


def twenty_module_robot() -> tuple[str, Genome]:
    """The first random_genome seed whose genome has 20 modules that all get realised."""
    for seed in range(100_000):
        g = random_genome(np.random.default_rng(seed))
        if g.size() == 20 and realise(g).size == 20:
            return f"random seed {seed}", g
    raise RuntimeError("no 20-module robot found")


def five_module_robot() -> tuple[str, Genome]:
    """The two-legged walker of tests/simulation/test_timestep.py (3 rects, 2 servos)."""
    return "two-legged walker", Genome(
        rect(
            **{
                "+x": servo((1.2, 1.5, 0, 0), orientation=1, **{"+x": rect()}),
                "-x": servo((1.2, 1.5, 1.57, 0), orientation=1, **{"+x": rect()}),
            }
        )
    )


def timed(fn: Callable[[], object]) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def raw_steps(model: mujoco.MjModel, nstep: int, ctrl: np.ndarray) -> Callable[[], None]:
    data = mujoco.MjData(model)

    def run() -> None:
        mujoco.mj_resetData(model, data)
        data.ctrl[:] = ctrl
        step = mujoco.mj_step
        for _ in range(nstep):
            step(model, data)

    return run


def naive_loop(model: mujoco.MjModel, nstep: int, controller: WaveController) -> Callable[[], None]:
    data = mujoco.MjData(model)
    dt = model.opt.timestep

    def run() -> None:
        mujoco.mj_resetData(model, data)
        mujoco.mj_forward(model, data)
        for k in range(nstep):
            data.ctrl[:] = controller.setpoints(k * dt)
            mujoco.mj_step(model, data)

    return run


def rollout_constant(model: mujoco.MjModel, nstep: int, ctrl: np.ndarray) -> Callable[[], None]:
    """mujoco.rollout as evaluate calls it, but with raw's constant ctrl: same dynamics as raw."""
    data = mujoco.MjData(model)
    control = np.repeat(np.asarray(ctrl, dtype=float)[None, None], nstep, axis=1)

    def run() -> None:
        mujoco.mj_resetData(model, data)
        mujoco.mj_forward(model, data)
        state0 = np.empty(mujoco.mj_stateSize(model, _STATE))
        mujoco.mj_getState(model, data, state0, _STATE)
        state = np.empty((1, nstep, state0.size))
        rollout.rollout(model, data, state0[None], control, nstep=nstep, state=state)

    return run


def replay_loop(model: mujoco.MjModel, control: np.ndarray) -> Callable[[], None]:
    """Like naive, but with the setpoints precomputed: isolates the cost of the dynamics."""
    data = mujoco.MjData(model)

    def run() -> None:
        mujoco.mj_resetData(model, data)
        mujoco.mj_forward(model, data)
        for row in control:
            data.ctrl[:] = row
            mujoco.mj_step(model, data)

    return run


def step_stats(model: mujoco.MjModel, control: np.ndarray) -> tuple[float, float, float]:
    """Mean contacts, constraint rows and Newton iterations per step under a control sequence."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    ncon = nefc = niter = 0
    for row in control:
        data.ctrl[:] = row
        mujoco.mj_step(model, data)
        ncon += data.ncon
        nefc += data.nefc
        niter += int(data.solver_niter[0])
    n = len(control)
    return ncon / n, nefc / n, niter / n


def breakdown(genome: Genome, settings: EvalSettings) -> dict[str, float]:
    """evaluate() split into its stages (same code path as modbot.simulation.evaluate)."""
    out: dict[str, float] = {}
    t = time.perf_counter
    t0 = t()
    ph = realise(genome)
    t1 = t()
    robot = build_model(ph, settings.resolved_physics())
    t2 = t()
    model = robot.model
    nstep = round(settings.total / model.opt.timestep)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    state0 = np.empty(mujoco.mj_stateSize(model, _STATE))
    mujoco.mj_getState(model, data, state0, _STATE)
    t3 = t()
    times = np.arange(nstep) * model.opt.timestep
    control = wave_setpoints(ph.wave_params(), times)[None]
    t4 = t()
    state = np.empty((1, nstep, state0.size))
    rollout.rollout(model, data, state0[None], control, nstep=nstep, state=state)
    t5 = t()
    fitness_from_trajectory(state[0, :, 0], state[0, :, 1:4], settings)
    steps = np.linalg.norm(np.diff(state[0, :, 1:4], axis=0), axis=1)
    steps.max()
    t6 = t()
    out.update(realise=t1 - t0, build=t2 - t1, data_init=t3 - t2, setpoints=t4 - t3, rollout=t5 - t4, post=t6 - t5)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7, help="repetitions (median), default 7")
    args = parser.parse_args()
    settings = EvalSettings()
    protected = EvalSettings(protection=default_protection("AX-18A"))
    new_run = EvalSettings(protection=default_protection("AX-18A"), start=BenchStart())  # what a new run evaluates
    robots = [twenty_module_robot(), five_module_robot()]

    rows = []
    for label, genome in robots:
        ph = realise(genome)
        robot = build_model(ph)
        model = robot.model
        nstep = round(settings.total / model.opt.timestep)
        controller = WaveController(ph.wave_params())
        control = controller.setpoints(np.arange(nstep) * model.opt.timestep)
        runs = {
            "raw": raw_steps(model, nstep, controller.start_pose()),
            "evaluate": lambda g=genome: evaluate(g, settings),
            "protected": lambda g=genome: evaluate(g, protected),
            "new run": lambda g=genome: evaluate(g, new_run),
            "naive": naive_loop(model, nstep, controller),
            "replay": replay_loop(model, control),
            "rollout_const": rollout_constant(model, nstep, controller.start_pose()),
        }
        for fn in runs.values():  # warm caches, imports, allocator
            fn()
        samples: dict[str, list[float]] = {k: [] for k in runs}
        parts: dict[str, list[float]] = {}
        for _ in range(args.repeats):  # interleaved, so drift hits all alike
            for name, fn in runs.items():
                samples[name].append(timed(fn))
            for k, v in breakdown(genome, settings).items():
                parts.setdefault(k, []).append(v)
        med = {k: statistics.median(v) for k, v in samples.items()}
        best = {k: min(v) for k, v in samples.items()}
        stats = {
            "raw": step_stats(model, np.repeat(controller.start_pose()[None], nstep, axis=0)),
            "wave": step_stats(model, control),
        }
        rows.append((label, ph, model, nstep, med, {k: statistics.median(v) for k, v in parts.items()}, best, stats))

    print(
        f"mujoco {mujoco.__version__}, median of {args.repeats}, {settings.total:g} s at "
        f"dt = {settings.resolved_physics().timestep * 1000:g} ms\n"
    )
    head = (
        f"{'robot':28s} {'mods':>4s} {'nu':>3s} {'steps':>5s} {'raw ms':>8s} {'eval ms':>8s} "
        f"{'naive ms':>8s} {'eval/raw':>8s} {'naive/eval':>10s}"
    )
    print("headline - raw: mj_step in a tight loop over the same model, steps and setpoints")
    print(head)
    print("-" * len(head))
    for label, ph, model, nstep, med, *_ in rows:
        print(
            f"{label + f' ({ph.size} modules)':28s} {ph.size:4d} {model.nu:3d} {nstep:5d} "
            f"{med['replay'] * 1e3:8.1f} {med['evaluate'] * 1e3:8.1f} "
            f"{med['naive'] * 1e3:8.1f} {med['evaluate'] / med['replay']:8.3f} "
            f"{med['naive'] / med['evaluate']:10.2f}"
        )
    print("\nheld pose - raw with ctrl set once (the robot stands still: fewer solver iterations):")
    for label, ph, _, _, med, *_ in rows:
        print(
            f"{label + f' ({ph.size} modules)':28s} held raw {med['raw'] * 1e3:7.1f} ms  "
            f"eval/held raw {med['evaluate'] / med['raw']:.3f}"
        )
    print("\nwhere evaluate's time goes (ms, median):")
    keys = ("realise", "build", "data_init", "setpoints", "rollout", "post")
    print(f"{'robot':28s} " + " ".join(f"{k:>9s}" for k in keys) + f" {'wave rollout/raw':>16s}")
    for label, ph, _, _, med, parts, _, _ in rows:
        print(
            f"{label + f' ({ph.size} modules)':28s} "
            + " ".join(f"{parts[k] * 1e3:9.2f}" for k in keys)
            + f" {parts['rollout'] / med['raw']:16.3f}"
        )
    print("\nsame dynamics as raw (constant ctrl): rollout alone, and evaluate's fixed cost added:")
    for label, ph, _, _, med, parts, _, _ in rows:
        fixed = sum(parts[k] for k in keys if k != "rollout")
        print(
            f"{label + f' ({ph.size} modules)':28s} rollout/raw {med['rollout_const'] / med['raw']:.3f}"
            f"  (rollout + fixed {fixed * 1e3:.1f} ms)/raw "
            f"{(med['rollout_const'] + fixed) / med['raw']:.3f}"
        )
    print("\nthe bench's protection (heat, supply, overload alarm: two sensors a joint and their checks), and with")
    print("the bench's start too (1 s slumped, the ramp to the start pose), as new runs evaluate:")
    for label, ph, _, _, med, *_ in rows:
        print(
            f"{label + f' ({ph.size} modules)':28s} protected {med['protected'] * 1e3:7.1f} ms  "
            f"protected/evaluate {med['protected'] / med['evaluate']:.3f}  new run {med['new run'] * 1e3:7.1f} ms  "
            f"new run/evaluate {med['new run'] / med['evaluate']:.3f}"
        )
    print("\nbest of the repetitions (less sensitive to other load on the machine):")
    for label, ph, _, _, _, _, best, _ in rows:
        print(
            f"{label + f' ({ph.size} modules)':28s} eval/raw {best['evaluate'] / best['raw']:.3f}  "
            f"eval/replay {best['evaluate'] / best['replay']:.3f}  naive/eval "
            f"{best['naive'] / best['evaluate']:.2f}"
        )
    print("\nwork per step (mean contacts, constraint rows, Newton iterations):")
    for label, ph, _, _, _, _, _, stats in rows:
        r, w = stats["raw"], stats["wave"]
        print(
            f"{label + f' ({ph.size} modules)':28s} constant pose {r[0]:5.1f} {r[1]:6.1f} {r[2]:5.2f}"
            f"   wave {w[0]:5.1f} {w[1]:6.1f} {w[2]:5.2f}"
        )
    print(
        "\nraw (headline): the same precomputed setpoints as evaluate, written to data.ctrl per step;"
        "\nheld raw: ctrl set once (constant pose) - its contacts and solver work differ from a walking robot's."
    )


if __name__ == "__main__":
    main()
