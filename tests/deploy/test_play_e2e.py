"""From a run to a moving (emulated) robot, without hardware:
evolve -> cells -> assemble -> play on a pty-emulated Dynamixel bus -> .rrd -> torque off."""

from __future__ import annotations

import json
import os
import re
import subprocess
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from helpers import CliResult, assert_one_line_error, run_cli
from helpers.hardware import TorqueLog, bench_config, pty_bench
from helpers.search import TINY, copy_run
from modbot.deploy.recording import read_root_path
from modbot.hardware.emulator import PtyEmulator
from modbot.robot.file import load_robot_file
from modbot.storage import RunStore


def cli(*args: str, cwd: Path) -> CliResult:
    return run_cli(*args, cwd=cwd)


@pytest.fixture(scope="module")
def run(tiny_run: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A home folder holding a copy of the shared run as runs/me (its newest run)."""
    home = tmp_path_factory.mktemp("play")
    copy_run(tiny_run, home / "runs", "me")
    return home


def _cell_with_joints(home: Path, at_least: int = 2) -> tuple[int, int, float]:
    with RunStore.open(home / "runs/me") as store:
        elites = store.elites()
    (m, j), e = max(((k, v) for k, v in elites.items() if k[1] >= at_least), key=lambda kv: kv[1].fitness)
    return m, j, e.fitness


@pytest.fixture
def assembled(run: Path) -> tuple[Path, Path]:
    m, j, _ = _cell_with_joints(run)
    out = run / f"assembly-{m}-{j}"
    if not (out / "robot.yaml").exists():
        r = cli("assemble", f"{m},{j}", "--out", str(out), cwd=run)
        assert r.returncode == 0, r.stderr
    return run, out / "robot.yaml"


@pytest.fixture
def emulator(assembled: tuple[Path, Path], no_gc_pauses: None) -> Iterator[tuple[PtyEmulator, TorqueLog, list[int]]]:
    ids = list(load_robot_file(assembled[1]).servo_ids)
    with pty_bench(ids) as (emu, torque):
        yield emu, torque, ids


def _play_on(robot: Path, port: str, config: Path, recording: Path, *extra: str, cwd: Path) -> CliResult:
    """`modbot play` of a robot file on a bench, as a user runs it."""
    args = ("play", "--robot", str(robot), "--port", port, "--hardware", str(config), "--rerun", str(recording))
    return cli(*args, *extra, cwd=cwd)


def test_cells_lists_the_store(run: Path) -> None:
    r = cli("cells", cwd=run)
    assert r.returncode == 0, r.stderr
    m, j, fit = _cell_with_joints(run)
    assert f"{m},{j}" in r.stdout and f"{fit:.4f}" in r.stdout


def test_assemble_writes_guide_robot_file_and_picture(assembled: tuple[Path, Path]) -> None:
    _, robot_path = assembled
    out = robot_path.parent
    assert (out / "assembly.md").read_text().count("Dynamixel ID") >= 1
    from PIL import Image  # matplotlib depends on pillow

    image = np.asarray(Image.open(out / "robot.png").convert("RGB"))
    assert image.reshape(-1, 3).std(axis=0).max() > 5, "the picture is a single colour"
    robot = load_robot_file(robot_path)
    assert list(robot.servo_ids) == list(range(1, len(robot.joints) + 1))


def test_play_on_the_emulated_bus_end_to_end(assembled, emulator, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    home, robot_path = assembled
    emu, torque, ids = emulator
    hw = bench_config(tmp_path / "bench.yaml", ids)
    rec = tmp_path / "real.rrd"
    r = _play_on(robot_path, emu.port, hw, rec, "--duration", "1.0", "--ramp-speed", "20", cwd=home)
    assert r.returncode == 0, r.stderr
    assert "torque released" in r.stdout
    # torque went on for every servo, and is off on every servo now
    assert torque.switched_on() == set(ids)
    assert emu.bus.torque_states() == dict.fromkeys(ids, False)
    assert torque.writes[-1][1] == 0
    # the goals moved the servos off their centre
    assert any(emu.bus.servo(i).get("goal_position") != 512 for i in ids)
    # a valid recording with the joint streams
    v = subprocess.run(
        ["rerun", "rrd", "verify", str(rec)],
        capture_output=True,
        text=True,
        env={**os.environ, "RERUN_ANALYTICS": "off"},
    )
    assert v.returncode == 0, v.stderr
    from rerun.chunk import RrdReader

    rows: dict[str, int] = {}
    for chunk in RrdReader(rec).stream().collect().stream():
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    # every tick sent is recorded, read or a gap: as many as the play says it sent (50 at
    # 50 Hz for 1 s on an idle machine; a busy one drops late slots, the wave ends on time)
    played = re.search(r"(\d+) control ticks played \((\d+) failed\)", r.stdout)
    assert played is not None, r.stdout
    sent = int(played.group(1)) + int(played.group(2))
    assert 0 < sent <= 50
    # a robot of more servos than the bus can read each tick reads them in turn (the plan says
    # how many a tick): each is read on its share of the ticks, none skipped
    rotating = re.search(r"state of (\d+) servos per tick, in turn", r.stdout)
    per_tick = int(rotating.group(1)) if rotating else len(ids)
    measured = [rows[f"/real/joints/id{i}/measured"] for i in ids]
    for i in ids:
        assert rows[f"/real/joints/id{i}/commanded"] == sent
    assert sum(measured) == sent * per_tick, r.stdout
    assert max(measured) - min(measured) <= 1 and (rotating is not None or measured[0] == sent)
    assert rows["/real/robot/structure"] == 1


@pytest.mark.usefixtures("no_gc_pauses")
def test_missing_servo_nothing_moves(assembled, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    home, robot_path = assembled
    ids = list(load_robot_file(robot_path).servo_ids)
    with pty_bench(ids[:-1]) as (emu, torque):
        config = bench_config(tmp_path / "b.yaml", ids)
        r = _play_on(robot_path, emu.port, config, tmp_path / "m.rrd", "--duration", "0.5", cwd=home)
        assert_one_line_error(r, f"missing ID {ids[-1]}")
        assert not any(v == 1 for _, v in torque.writes), "torque must never come on"
        assert all(emu.bus.servo(i).get("goal_position") == 512 for i in ids[:-1])


@pytest.mark.usefixtures("no_gc_pauses")
def test_wrong_model_nothing_moves(assembled, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    home, robot_path = assembled
    ids = list(load_robot_file(robot_path).servo_ids)
    with pty_bench(ids, "AX-12A") as (emu, torque):
        config = bench_config(tmp_path / "b.yaml", ids)
        r = _play_on(robot_path, emu.port, config, tmp_path / "w.rrd", "--duration", "0.5", cwd=home)
        assert_one_line_error(r, f"ID {ids[0]} is AX-12A, expected AX-18A")
        assert not any(v == 1 for _, v in torque.writes)


def test_wrong_port_and_empty_cell(run: Path, assembled) -> None:  # type: ignore[no-untyped-def]
    _, robot_path = assembled
    assert_one_line_error(
        cli("play", "--robot", str(robot_path), "--port", "/dev/ttyDOESNOTEXIST", cwd=run), "/dev/ttyDOESNOTEXIST"
    )
    with RunStore.open(run / "runs/me") as store:
        filled = set(store.elites())
    empty = next((m, j) for m in range(1, 21) for j in range(21 - m) if (m, j) not in filled)
    r = cli("play", f"{empty[0]},{empty[1]}", "--port", "/dev/ttyUSB0", cwd=run)
    assert_one_line_error(r, "nearest filled cells")
    assert_one_line_error(cli("play", "15,9", "--sim", cwd=run), "infeasible")


def test_sim_recording_root_path_matches_the_fitness(run: Path, tmp_path: Path) -> None:
    m, j, fitness = _cell_with_joints(run, at_least=1)
    rec = tmp_path / "sim.rrd"
    r = cli("play", f"{m},{j}", "--sim", "--rerun", str(rec), cwd=run)
    assert r.returncode == 0, r.stderr
    times, xyz = read_root_path(rec)
    warmup, total = TINY["evaluation"]["warmup"], TINY["evaluation"]["warmup"] + TINY["evaluation"]["duration"]
    assert times[-1] == pytest.approx(total)
    start = int(np.argmin(np.abs(times - warmup)))
    assert float(np.linalg.norm(xyz[-1, :2] - xyz[start, :2])) == pytest.approx(fitness, rel=1e-6, abs=1e-9)
    from rerun.chunk import RrdReader

    paths = {c.entity_path for c in RrdReader(rec).stream().collect().stream()}
    assert {"/sim/world/modules", "/sim/world/root_path", "/sim/joints/id1/commanded"} <= paths


def test_firmware_for_a_cell(run: Path, tmp_path: Path) -> None:
    m, j, _ = _cell_with_joints(run)
    r = cli("firmware", f"{m},{j}", "--out", str(tmp_path / "fw"), cwd=run)
    assert r.returncode == 0, r.stderr
    header = (tmp_path / "fw" / "modbot_player" / "robot_params.h").read_text()
    assert header.count("{") >= j


# ---- issue 11: both servo families from a cell, and the assembly check ----------------------
@pytest.mark.usefixtures("no_gc_pauses")
def test_a_cell_plays_on_xl430_servos_the_hardware_config_names(run: Path, tmp_path: Path) -> None:
    m, j, _ = _cell_with_joints(run)
    out = tmp_path / "xl"
    assembled = cli("assemble", f"{m},{j}", "--out", str(out), "--model", "XL430-W250", cwd=run)
    assert assembled.returncode == 0, assembled.stderr
    robot = load_robot_file(out / "robot.yaml")
    ids = list(robot.servo_ids)
    config = bench_config(tmp_path / "xl.yaml", ids, "XL430-W250")
    with pty_bench(ids, "XL430-W250") as (emu, torque):
        r = cli(
            "play", f"{m},{j}", "--run", "runs/me", "--hardware", str(config), "--port", emu.port,
            "--duration", "0.5", "--ramp-speed", "20", "--rerun", str(tmp_path / "xl.rrd"), cwd=run,
        )  # fmt: skip
        assert r.returncode == 0, r.stderr
        assert "protocol 2.0" in r.stdout and "one SYNC_READ" in r.stdout  # the budget, before anything moved
        assert torque.switched_on() == set(ids)
        assert emu.bus.torque_states() == dict.fromkeys(ids, False)
        assert any(emu.bus.servo(i).get("goal_position") != 2048 for i in ids)


def test_an_ax_robot_file_on_an_xl430_bench_is_refused_with_the_fix(assembled, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    home, robot_path = assembled
    robot = load_robot_file(robot_path)
    config = bench_config(tmp_path / "xl.yaml", list(robot.servo_ids), "XL430-W250")
    r = cli("play", "--robot", str(robot_path), "--hardware", str(config), "--port", "/dev/ttyNOTOPENED", cwd=home)
    cell = robot.provenance.cell if robot.provenance else None
    assert cell is not None
    assert_one_line_error(
        r,
        "the bus is set up for XL430-W250 servos but the robot file was assembled for AX-18A",
        f"`modbot assemble {cell[0]},{cell[1]} --run ",
        "--model XL430-W250`",
    )


def test_the_assembly_check_as_pictures_and_on_the_bench(assembled, tmp_path: Path, no_gc_pauses: None) -> None:  # type: ignore[no-untyped-def]
    home, robot_path = assembled
    robot = load_robot_file(robot_path)
    r = cli("pose", "--robot", str(robot_path), "--sim", "--out", str(tmp_path / "poses"), cwd=home)
    assert r.returncode == 0, r.stderr
    from PIL import Image

    files = sorted((tmp_path / "poses").glob("pose-*.png"))
    assert [f.name for f in files][:2] == ["pose-00-zero.png", f"pose-01-id{robot.servo_ids[0]}.png"]
    assert len(files) == len(robot.joints) + 1
    pictures = [np.asarray(Image.open(f).convert("RGB"), dtype=float) for f in files]
    assert all(np.abs(p - pictures[0]).mean() > 0.5 for p in pictures[1:])  # each pose looks different
    assert r.stdout.count("to +30°") == len(robot.joints) and "guide step" in r.stdout
    ids = list(robot.servo_ids)
    with pty_bench(ids) as (emu, torque):
        check = cli(
            "pose", "--robot", str(robot_path), "--port", emu.port, "--hardware",
            str(bench_config(tmp_path / "b.yaml", ids)), "--hold", "0.1", "--speed", "5", cwd=home,
        )  # fmt: skip
        assert check.returncode == 0, check.stderr
        assert "torque released" in check.stdout and check.stdout.count("pose ") >= len(ids) + 1
        assert torque.switched_on() == set(ids)
        assert emu.bus.torque_states() == dict.fromkeys(ids, False)
        # each servo went to +30 degrees (its goal register) at some point
        plus30 = 512 + round(np.radians(30) / emu.bus.servo(ids[0]).model.rad_per_tick)
        assert all(max(v for n, v in emu.bus.servo(i).writes if n == "goal_position") >= plus30 - 1 for i in ids)


def _carried_at_the_box(home: Path) -> tuple[int, int]:
    """The best cell with joints whose robot carries the marker on its root's top face, as
    high as the rendered box carries it (helpers.marker_scene), so the camera's height check holds."""
    from helpers.marker_scene import BOX_HEIGHT
    from modbot.deploy.camera import marker_mount
    from modbot.robot.source import robot_from_cell

    with RunStore.open(home / "runs/me") as store:
        elites = store.elites()
    for (m, j), _ in sorted(elites.items(), key=lambda kv: -kv[1].fitness):
        mount = marker_mount(robot_from_cell((m, j), home / "runs/me", "AX-18A", newest=False).robot)
        if j >= 2 and mount is not None and abs(mount.height_m - BOX_HEIGHT) < 0.005:
            return m, j
    raise AssertionError("the tiny run has no elite with joints that carries the marker on its root")


def test_play_with_a_camera_logs_the_measured_distance(run: Path, tmp_path: Path, no_gc_pauses: None) -> None:
    """`play --camera VIDEO` (issue 21): the video of the marker box (rendered here) is the
    camera; the distance is printed with the simulated fitness, in the tracking JSON, and a
    trial of the robot's cell in the run's transfer log, which `modbot gap` shows as camera."""
    pytest.importorskip("cv2")
    from helpers.marker_scene import render_clip, straight

    home = run
    m, j = _carried_at_the_box(home)
    r = cli("assemble", f"{m},{j}", "--out", str(tmp_path / "asm"), cwd=home)
    assert r.returncode == 0, r.stderr
    robot_path = tmp_path / "asm" / "robot.yaml"
    ids = list(load_robot_file(robot_path).servo_ids)
    video = render_clip(tmp_path / "cam.avi", straight(speed=0.05), seconds=8.0, fps=8).path
    with pty_bench(ids) as (emu, _torque):
        rec, hw = tmp_path / "real.rrd", bench_config(tmp_path / "b.yaml", ids)
        r = _play_on(
            robot_path, emu.port, hw, rec, "--duration", "3.0", "--ramp-speed", "20", "--camera", str(video), cwd=home
        )
        assert r.returncode == 0, r.stderr
        assert emu.bus.torque_states() == dict.fromkeys(ids, False)
    checked, line = (x for x in r.stdout.splitlines() if x.startswith(f"camera {video}"))
    assert "the floor board seen" in checked and "the robot marker seen" in checked  # before anything moved
    assert "distance " in line and "simulated fitness" in line, line
    doc = json.loads((tmp_path / "real.tracking.json").read_text())
    # the fitness window of the robot's run (TINY: its warm-up 0.2 s, its end 0.7 s), all covered
    assert doc["camera"]["distance_m"] > 0 and doc["camera"]["window_s"] == pytest.approx([0.2, 0.7])
    assert doc["camera"]["covers_fitness"] and doc["camera"]["fitness_window_s"] == pytest.approx([0.2, 0.7])
    assert "logged as a trial of cell" in r.stdout
    g = cli("gap", "--run", "runs/me", cwd=home)
    assert g.returncode == 0, g.stderr
    assert g.stdout.splitlines()[1].split()[-1] == "source" and "camera" in g.stdout.splitlines()[2]
