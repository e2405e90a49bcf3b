"""Rerun recordings of a play, real or simulated, with the current Rerun API.

Joint streams (commanded and measured angle, load, voltage, temperature) are buffered and
sent in chunks with `send_columns`, so a long play costs a few calls a second and an
interrupted play has everything up to its last chunk — `close()` in a `finally` sends the
rest. Every play is a recording of its own (its id: the robot's, from its genome, then the
kind of play and a fresh suffix), so two plays of one robot opened together stay two
recordings instead of overlaying each other; all share the `time` timeline (the measured time
since the wave started) under the roots `real/` and `sim/`, so the recordings line up in the
viewer's time panel. Only ticks
actually sent are recorded; a joint's measured streams have a row only where it was read
(a rotating read-back reads some joints per tick), a failed tick is a NaN row (a gap) and a
1 in `<root>/bus/failed_tick`; real plays also carry a `wall_clock` timeline, and their
tracking (`real/joints/<id>/error`, `real/tracking`), the play's facts (`real/play`: a JSON
document, and `real/bus/sent`: when each tick's goals had been written) and, with a camera,
the root's track on the floor (`real/camera/x`, `y`, `heading`, `detected`), which is what
`modbot calibrate --robot` reads back (deploy/play_file.py). `play --with-sim` adds the simulated
replay of the same ticks as a `sim/` tree in the same file (`PlayRecorder.companion`).

The file is written under a temporary name in the target folder and renamed into place
when the recorder closes (on every exit path), so a reader never sees half a file; a
symlink, device or FIFO at the target is refused before anything moves. A folder that cannot be written
is a one-line error before anything moves; there is no fallback location.
"""

from __future__ import annotations

import hashlib
import json
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import rerun as rr

from modbot.errors import ModbotError
from modbot.genome.io import genome_to_dict
from modbot.genome.library import load_library
from modbot.hardware.bus import JointState
from modbot.hardware.playback.log import PlaybackLog
from modbot.robot.file import RobotFile
from modbot.userfiles import check_output_path, publish, temporary_output

APPLICATION_ID = "modbot"
TIMELINE = "time"


def robot_id(robot: RobotFile) -> str:
    """The robot's own id (from its genome): the same for every play of one robot."""
    digest = hashlib.sha256(json.dumps(genome_to_dict(robot.genome), sort_keys=True).encode()).hexdigest()
    return f"robot-{digest[:16]}"


def recording_id(robot: RobotFile, kind: str) -> str:
    """A play's own recording id: the robot's id, the kind of play (real, sim) and a fresh
    suffix, so that no two plays merge into one recording in the viewer."""
    return f"{robot_id(robot)}-{kind}-{uuid.uuid4().hex[:12]}"


def structure_text(robot: RobotFile, *, orientations: bool = True) -> str:
    """The robot's modules, how each is turned on its socket, and the servo IDs as the
    recording's `<root>/robot/structure` text (`orientations=False`: as recordings made before
    the orientations were written say it, which a reader still accepts)."""
    phenotype = robot.phenotype()
    ids = {j.path: j.servo_id for j in robot.joints}
    return "\n".join(
        f"{pm.index}: {pm.type} at {pm.path or 'root'}"
        + (f" turned {pm.orientation}" if orientations else "")
        + (f" (servo ID {ids[pm.path]})" if pm.path in ids else "")
        for pm in phenotype.modules
    )


WALL_CLOCK = "wall_clock"
#: The format of the play's facts document (`<root>/play`).
PLAY_FORMAT = "modbot-play"
#: The streams of the camera's track of the root module (`<root>/camera/<name>`).
TRACK_STREAMS = ("x", "y", "heading", "detected")


def open_recording_file(wanted: Path) -> Path:
    """A new temporary file next to `wanted` (same folder, hidden name), to rename at the end.

    Through modbot's one writer (:mod:`modbot.userfiles`): ModbotError with one line when
    the folder cannot be created or written, when `wanted` is a folder, or a symbolic link,
    device or FIFO: the recording goes where the user said or nowhere.
    """
    if wanted.is_dir() and not wanted.is_symlink():
        raise ModbotError(f"cannot record to {wanted}: it is a folder; give a file name such as {wanted}/play.rrd")
    check_output_path(wanted, "recording", ModbotError)
    return temporary_output(wanted, "recording", ModbotError, make_folder=True)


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

    def __init__(
        self,
        robot: RobotFile,
        root: str,
        path: Path,
        *,
        spawn: bool = False,
        chunk_ticks: int = 50,
        wall_clock: bool = False,
        _stream: rr.RecordingStream | None = None,
    ) -> None:
        self.robot = robot
        self.root = root
        self.path = path
        self.warnings: list[str] = []
        self.chunk_ticks = chunk_ticks
        self.wall_clock = wall_clock
        self._owner = _stream is None
        if _stream is not None:  # a companion tree in another recorder's file
            self.rec = _stream
        else:
            self._partial = open_recording_file(path)
            self.rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id(robot, root))
            sinks: list[rr.sinks.LogSinkLike] = [rr.FileSink(str(self._partial))]
            if spawn:
                try:
                    self.rec.spawn(connect=False)
                    sinks.append(rr.GrpcSink())
                except Exception as exc:  # noqa: BLE001 - no viewer binary / no display: keep the file
                    self.warnings.append(f"no Rerun viewer could be started ({exc}); recording to {self.path} only")
            self.rec.set_sinks(*sinks)
        self._joint_names = [f"id{j.servo_id}" for j in robot.joints]
        self._joints = _Buffer()
        self._walls: list[float] = []
        self._poses = _Buffer()
        self._root_path: list[np.ndarray] = []
        self._closed = False
        self._log_structure()

    def companion(self, root: str) -> PlayRecorder:
        """Another entity tree (e.g. `sim/` beside `real/`) in this recorder's file, on the
        same timeline; close it before this one."""
        return PlayRecorder(self.robot, root, self.path, chunk_ticks=self.chunk_ticks, _stream=self.rec)

    def log_tracking(self, times: np.ndarray, errors: np.ndarray, summary: str) -> None:
        """The tracking of the play: each joint's measured minus commanded angle over time
        (`<root>/joints/<id>/error`, where it was read) and the summary as a text document."""
        for k, name in enumerate(self._joint_names):
            keep = np.isfinite(errors[:, k])
            if keep.any():
                self.rec.send_columns(
                    f"{self.root}/joints/{name}/error",
                    indexes=[rr.TimeColumn(TIMELINE, duration=np.asarray(times)[keep])],
                    columns=rr.Scalars.columns(scalars=errors[keep, k]),
                )
        self.rec.log(f"{self.root}/tracking", rr.TextDocument(summary, media_type=rr.MediaType.MARKDOWN), static=True)

    def log_play(
        self, log: PlaybackLog, *, speed_limit: float | None = None, torque_limit: float | None = None
    ) -> None:
        """What a replay of the play needs beyond the joint streams: when each tick's goals
        had been written (`<root>/bus/sent`, on the tick's time) and the play's facts as a
        JSON document (`<root>/play`: format, robot, ramp, ticks, completed, the last tick's time, and the speed and
        torque limits the bench wrote to every servo as the simulated servo takes them, rad/s
        and a fraction of the factory torque (HardwareConfig.register_limits); null where it
        wrote none)."""
        if len(log.times) and log.sent is not None:
            self.rec.send_columns(
                f"{self.root}/bus/sent",
                indexes=[rr.TimeColumn(TIMELINE, duration=log.times)],
                columns=rr.Scalars.columns(scalars=log.sent),
            )
        facts = {
            "format": PLAY_FORMAT,
            "version": 1,
            "robot": robot_id(self.robot),
            "ids": [j.servo_id for j in self.robot.joints],
            "ramp_s": log.ramp_duration,
            "ticks": int(len(log.times)),
            "completed": bool(log.completed),
            # exact: the timeline keeps whole nanoseconds, and the camera's window ends here
            "last_tick_s": float(log.times[-1]) if len(log.times) else None,
            "speed_limit_rad_s": speed_limit,
            "torque_limit": torque_limit,
        }
        self.rec.log(f"{self.root}/play", rr.TextDocument(json.dumps(facts)), static=True)

    def log_root_track(
        self, times: np.ndarray, x: np.ndarray, y: np.ndarray, heading: np.ndarray, detected: np.ndarray
    ) -> None:
        """The root module's track on the floor (m, m, rad, 1 where seen) at play times
        (s since the wave started): `<root>/camera/x|y|heading|detected`."""
        index = [rr.TimeColumn(TIMELINE, duration=np.asarray(times, dtype=float))]
        for name, values in zip(TRACK_STREAMS, (x, y, heading, detected)):
            self.rec.send_columns(
                f"{self.root}/camera/{name}",
                indexes=index,
                columns=rr.Scalars.columns(scalars=np.asarray(values, float)),
            )

    # --- static content ---------------------------------------------------------------
    def _log_structure(self) -> None:
        phenotype = self.robot.phenotype()
        lib = load_library()
        self.rec.log(f"{self.root}/robot/structure", rr.TextDocument(structure_text(self.robot)), static=True)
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
        """One tick sent and read (joints not read this tick are NaN in `state`). The measured
        streams are stamped when each joint was read (`state.sampled`, the wave's time, where
        the play knows it), the commanded one at `t`."""
        sampled = state.sampled if state.sampled is not None else np.full(len(self._joint_names), np.nan)
        self._add(t, commanded, state.position, state.load, state.voltage, state.temperature, sampled, failed=False)

    def gap(self, t: float, commanded: np.ndarray) -> None:
        """One tick sent whose read-back failed: a gap in the measured streams."""
        nan = np.full(len(self._joint_names), np.nan)
        self._add(t, commanded, nan, nan, nan, nan, nan, failed=True)

    def _add(self, t: float, commanded: np.ndarray, *measured: np.ndarray, failed: bool) -> None:
        position, load, voltage, temperature, sampled = measured
        self._joints.add(
            t,
            commanded=commanded,
            measured=position,
            load=load,
            voltage=voltage,
            temperature=temperature,
            sampled=sampled,
            failed=np.array([1.0 if failed else 0.0]),
        )
        self._walls.append(time.time())
        if len(self._joints.times) >= self.chunk_ticks:
            self._flush_joints()

    def pose_tick(self, t: float, positions: np.ndarray, quats_wxyz: np.ndarray) -> None:
        """Module poses (simulation): boxes in the world, and the root's path."""
        self._poses.add(t, positions=positions.reshape(-1), quats=quats_wxyz.reshape(-1))
        self._root_path.append(positions[0].copy())
        if len(self._poses.times) >= self.chunk_ticks:
            self._flush_poses()

    def _index(self, rows: np.ndarray, stamps: np.ndarray | None = None) -> list[rr.TimeColumn]:
        """The timelines of these rows: the tick's time, or `stamps` (per row) where finite."""
        times = np.asarray(self._joints.times)[rows]
        if stamps is not None:
            times = np.where(np.isfinite(stamps[rows]), stamps[rows], times)
        index = [rr.TimeColumn(TIMELINE, duration=times)]
        if self.wall_clock:
            index.append(rr.TimeColumn(WALL_CLOCK, timestamp=np.asarray(self._walls)[rows]))
        return index

    def _flush_joints(self) -> None:
        buf = self._joints
        if not buf.times:
            return
        every = np.ones(len(buf.times), dtype=bool)
        failed = np.vstack(buf.rows["failed"])[:, 0] > 0
        sampled = np.vstack(buf.rows["sampled"])
        for stream, rows in buf.rows.items():
            if stream in ("failed", "sampled"):
                continue
            values = np.vstack(rows)
            if stream in ("load", "voltage", "temperature") and np.isnan(values).all():
                continue  # not measured by this backend
            for k, name in enumerate(self._joint_names):
                keep = every if stream == "commanded" else failed | ~np.isnan(values[:, k])
                if not keep.any():
                    continue
                self.rec.send_columns(
                    f"{self.root}/joints/{name}/{stream}",
                    indexes=self._index(keep, None if stream == "commanded" else sampled[:, k]),
                    columns=rr.Scalars.columns(scalars=values[keep, k]),
                )
        self.rec.send_columns(
            f"{self.root}/bus/failed_tick",
            indexes=self._index(every),
            columns=rr.Scalars.columns(scalars=failed.astype(float)),
        )
        buf.clear()
        self._walls.clear()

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
        if not self._owner:
            return  # a companion: the owner flushes and moves the file
        self.rec.flush()
        self.rec.disconnect()
        publish(self._partial, self.path, "recording", ModbotError)  # a link planted meanwhile: refused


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
