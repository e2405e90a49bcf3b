"""Rerun recordings of a play, real or simulated, with the current Rerun API.

Joint streams (commanded and measured angle, load, temperature) are buffered and sent in
chunks with `send_columns`, so a long play costs a few calls a second and an interrupted
play has everything up to its last chunk — `close()` in a `finally` sends the rest. Real
and simulated plays of one robot share the recording id (derived from the genome) and a
`time` timeline that starts with the wave, under the roots `real/` and `sim/`: open both
files in one viewer and they line up in one recording.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import rerun as rr

from modbot.assembly.robot_file import RobotFile
from modbot.genome.io import genome_to_dict
from modbot.genome.library import load_library
from modbot.hardware.bus import JointState

APPLICATION_ID = "modbot"
TIMELINE = "time"


def recording_id(robot: RobotFile) -> str:
    """Same robot, same recording id: real and simulated files merge in the viewer."""
    digest = hashlib.sha256(json.dumps(genome_to_dict(robot.genome), sort_keys=True).encode()).hexdigest()
    return f"robot-{digest[:16]}"


def _writable(path: Path) -> bool:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "ab"):
            pass
        return True
    except OSError:
        return False


def choose_recording_path(wanted: Path) -> tuple[Path, str | None]:
    """`wanted` if it can be written, else a file in the temp folder, and a warning saying so."""
    if _writable(wanted):
        return wanted, None
    fallback = Path(tempfile.gettempdir()) / wanted.name
    if not _writable(fallback):
        fd, name = tempfile.mkstemp(suffix=".rrd")
        os.close(fd)
        fallback = Path(name)
    return fallback, f"cannot write {wanted}; recording to {fallback} instead"


@dataclass
class _Buffer:
    times: list[float] = field(default_factory=list)
    rows: dict[str, list[np.ndarray]] = field(default_factory=dict)

    def add(self, t: float, **values: np.ndarray) -> None:
        self.times.append(t)
        for k, v in values.items():
            self.rows.setdefault(k, []).append(np.asarray(v, dtype=float))

    def clear(self) -> None:
        self.times.clear()
        self.rows.clear()


class PlayRecorder:
    """Logs one play to an .rrd file (and optionally a spawned viewer)."""

    def __init__(self, robot: RobotFile, root: str, path: Path, *, spawn: bool = False, chunk_ticks: int = 50) -> None:
        self.robot = robot
        self.root = root
        self.path, warning = choose_recording_path(path)
        self.warnings: list[str] = [warning] if warning else []
        self.chunk_ticks = chunk_ticks
        self.rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id(robot))
        sinks: list[rr.sinks.LogSinkLike] = [rr.FileSink(str(self.path))]
        if spawn:
            try:
                self.rec.spawn(connect=False)
                sinks.append(rr.GrpcSink())
            except Exception as exc:  # noqa: BLE001 - no viewer binary / no display: keep the file
                self.warnings.append(f"no Rerun viewer could be started ({exc}); recording to {self.path} only")
        self.rec.set_sinks(*sinks)
        self._joint_names = [f"id{j.servo_id}" for j in robot.joints]
        self._joints = _Buffer()
        self._poses = _Buffer()
        self._root_path: list[np.ndarray] = []
        self._closed = False
        self._log_structure()

    # --- static content ---------------------------------------------------------------
    def _log_structure(self) -> None:
        phenotype = self.robot.phenotype()
        lib = load_library()
        lines = [f"{pm.index}: {pm.type} at {pm.path or 'root'}" for pm in phenotype.modules]
        ids = {j.path: j.servo_id for j in self.robot.joints}
        lines = [
            ln + (f" (servo ID {ids[pm.path]})" if pm.path in ids else "") for ln, pm in zip(lines, phenotype.modules)
        ]
        self.rec.log(f"{self.root}/robot/structure", rr.TextDocument("\n".join(lines)), static=True)
        centers = np.array([pm.position for pm in phenotype.modules])
        halves = np.array([pm.half_extents for pm in phenotype.modules])
        colors = np.array([lib[pm.type].rgba for pm in phenotype.modules])
        self.rec.log(
            f"{self.root}/robot/rest_pose", rr.Boxes3D(centers=centers, half_sizes=halves, colors=colors), static=True
        )
        self._sizes = np.array([lib[pm.type].size / 2.0 for pm in phenotype.modules])
        self._colors = colors

    # --- per tick -----------------------------------------------------------------------
    def joint_tick(self, t: float, commanded: np.ndarray, state: JointState) -> None:
        self._joints.add(
            t, commanded=commanded, measured=state.position, load=state.load, temperature=state.temperature
        )
        if len(self._joints.times) >= self.chunk_ticks:
            self._flush_joints()

    def pose_tick(self, t: float, positions: np.ndarray, quats_wxyz: np.ndarray) -> None:
        """Module poses (simulation): boxes in the world, and the root's path."""
        self._poses.add(t, positions=positions.reshape(-1), quats=quats_wxyz.reshape(-1))
        self._root_path.append(positions[0].copy())
        if len(self._poses.times) >= self.chunk_ticks:
            self._flush_poses()

    def _flush_joints(self) -> None:
        buf = self._joints
        if not buf.times:
            return
        index = [rr.TimeColumn(TIMELINE, duration=np.array(buf.times))]
        for stream, rows in buf.rows.items():
            values = np.vstack(rows)
            if stream in ("load", "temperature") and np.isnan(values).all():
                continue  # not measured by this backend
            for k, name in enumerate(self._joint_names):
                self.rec.send_columns(
                    f"{self.root}/joints/{name}/{stream}",
                    indexes=index,
                    columns=rr.Scalars.columns(scalars=values[:, k]),
                )
        buf.clear()

    def _flush_poses(self) -> None:
        buf = self._poses
        if not buf.times:
            return
        n = self._sizes.shape[0]
        times = np.array(buf.times)
        pos = np.vstack(buf.rows["positions"]).reshape(len(times), n, 3)
        quat = np.vstack(buf.rows["quats"]).reshape(len(times), n, 4)
        self.rec.send_columns(
            f"{self.root}/world/root",
            indexes=[rr.TimeColumn(TIMELINE, duration=times)],
            columns=rr.Points3D.columns(positions=pos[:, 0, :]),
        )
        for i, t in enumerate(times):
            self.rec.set_time(TIMELINE, duration=float(t))
            xyzw = quat[i][:, [1, 2, 3, 0]]
            self.rec.log(
                f"{self.root}/world/modules",
                rr.Boxes3D(
                    centers=pos[i],
                    half_sizes=self._sizes,
                    quaternions=[rr.Quaternion(xyzw=q) for q in xyzw],
                    colors=self._colors,
                ),
            )
        buf.clear()

    def close(self) -> None:
        """Send what is buffered, the root's whole path, and flush the file (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._flush_joints()
        self._flush_poses()
        if len(self._root_path) > 1:
            self.rec.log(f"{self.root}/world/root_path", rr.LineStrips3D([np.array(self._root_path)]), static=True)
        self.rec.flush()
        self.rec.disconnect()


def read_root_path(path: Path, root: str = "sim") -> tuple[np.ndarray, np.ndarray]:
    """(times, xyz) of the root as recorded in an .rrd file (for checks and analysis)."""
    from rerun.chunk import RrdReader

    times, xyz = [], []
    for chunk in RrdReader(path).stream().collect().stream():
        if chunk.entity_path != f"/{root}/world/root":
            continue
        batch = chunk.to_record_batch().to_pydict()
        times += [td.total_seconds() for td in batch[TIMELINE]]
        xyz += [p[0] for p in batch["Points3D:positions"]]
    order = np.argsort(times)
    return np.array(times)[order], np.array(xyz, dtype=float).reshape(-1, 3)[order]
