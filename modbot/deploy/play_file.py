"""Reading a play back from its Rerun recording: goals, measured angles and the camera's track.

`modbot calibrate --robot` replays a bench play in MuJoCo from its `.rrd` alone, so everything
it needs is read here from the entity paths that deploy/recording.py writes (docs/calibration.md
lists them): per joint the commanded goal of every tick and the measured angle where it was
read (`real/joints/id<N>/commanded|measured`), when each tick's goals had been written
(`real/bus/sent`; a recording made before it was written gives the ticks' own times), the
play's facts (`real/play`: the robot, the ramp) and the camera's track of the root module
(`real/camera/x|y|detected`, only the frames that saw the marker). Any file that is not such a
recording, or of another robot, is a one-line ModbotError. What the Rerun reader says on the
way (a Python RerunWarning, the Rust SDK's log lines on stderr) never reaches the terminal as
it is: a recording cut short (no footer) is one warning of the play's own (`RecordedPlay.warnings`),
anything else the reader said another, in one line.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import sys
import tempfile
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from modbot.deploy.recording import PLAY_FORMAT, TIMELINE, structure_text
from modbot.errors import ModbotError, one_line
from modbot.robot.file import RobotFile

#: Largest recording read back (a long play with camera frames is tens of MB).
MAX_BYTES = 1 << 30
#: A recording's scalar streams: entity path -> (times, values).
Scalars = dict[str, tuple[list[float], list[float]]]


@dataclass(frozen=True)
class RecordedPlay:
    """One play as recorded: tick times (T,) and the goals sent at them (T, J) with the
    times they had been written (T,); per joint, the times (s of the wave) and the angles it
    was measured at; the root's track (t, x, y where the camera saw the marker), or None."""

    path: Path
    times: np.ndarray
    sent: np.ndarray
    commanded: np.ndarray
    sample_times: tuple[np.ndarray, ...]
    measured: tuple[np.ndarray, ...]
    track: tuple[np.ndarray, np.ndarray, np.ndarray] | None
    ramp_s: float | None
    has_sent: bool
    #: The speed (rad/s) and torque (fraction) limits the bench wrote to every servo (None:
    #: none, or a recording made before plays said so).
    speed_limit: float | None = None
    torque_limit: float | None = None
    #: What is wrong with the recording but did not stop it being read (one line each).
    warnings: tuple[str, ...] = ()
    #: The last tick's time exactly (s; None: a recording made before plays said so, whose
    #: timeline's whole nanoseconds stand in for it).
    last_tick_s: float | None = None

    def fitness_window(self) -> tuple[float, float]:
        """The window the play's camera measured its distance over: 2 s after the gait
        started to the play's last tick (at most 22 s)."""
        from modbot.tracking.window import WINDOW_END_S, WINDOW_START_S

        last = self.last_tick_s if self.last_tick_s is not None else float(self.times.max())
        return WINDOW_START_S, min(WINDOW_END_S, last)

    def window_distance(self, xy: np.ndarray | None = None) -> float | None:
        """The root's straight-line distance over :meth:`fitness_window`, taken as the play's
        camera takes it (modbot.tracking.window.end_position: each end from the sightings
        near it): of the camera's track, or of `xy` (N × 2, positions at the track's times:
        the simulated root). None without a track or with no sighting near an end."""
        if self.track is None:
            return None
        from modbot.tracking.window import end_position

        t = self.track[0]
        points = np.column_stack(self.track[1:]) if xy is None else np.asarray(xy, dtype=float)
        lo, hi = self.fitness_window()
        ends = [end_position(t, points, when) for when in (lo, hi)]
        if ends[0] is None or ends[1] is None or hi <= lo:
            return None
        return float(np.linalg.norm(ends[1][0] - ends[0][0]))


#: Colour and cursor codes of a terminal (the Rust SDK's log lines carry them).
_ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


@contextlib.contextmanager
def _stderr_kept(said: list[str]) -> Iterator[None]:
    """What is written to the process's stderr (file descriptor 2: the Rust SDK's logger
    writes there, not to sys.stderr) while the block runs, into `said`, not the terminal."""
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no stderr to keep
        yield
        return
    with tempfile.TemporaryFile() as kept:
        os.dup2(kept.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            kept.seek(0)
            said.extend(_ANSI.sub("", line).strip() for line in kept.read().decode("utf-8", "replace").splitlines())


def _decoded(path: Path) -> tuple[list[Any], list[str]]:
    """The recording's chunks and what the reader said while decoding them (its warnings and
    log lines), silenced: RUST_LOG for the SDK's logger, Python's warnings caught."""
    os.environ.setdefault("RUST_LOG", "error")  # read when the SDK first logs; a user's own wins
    from rerun.chunk import RrdReader

    said: list[str] = []
    with warnings.catch_warnings(record=True) as caught, _stderr_kept(said):
        warnings.simplefilter("always")
        try:
            chunks = list(RrdReader(path).stream().collect().stream())
        except Exception as exc:  # noqa: BLE001 - rerun's decoder raises its own kinds
            raise ModbotError(f"{path}: not a readable Rerun recording ({one_line(str(exc))[:160]})") from None
    return chunks, [str(w.message) for w in caught] + [line for line in said if line]


#: What the reader says of a recording cut short: no footer (its end lost), or its last message
#: incomplete (newer readers decode up to a cut inside a message).
_CUT_WORDS = ("no footer", "incomplete last message", "truncated rrd")


def _reader_warnings(path: Path, said: list[str]) -> tuple[str, ...]:
    """The reader's words as the play's warnings: a recording cut short is one warning."""
    out = []
    cut = [line for line in said if any(word in line.lower() for word in _CUT_WORDS)]
    if cut:
        out.append(
            f"{path}: the recording has no footer or ends inside a message: cut short (a play killed, a copy not "
            "finished) or written by an older Rerun; only what it holds is read"
        )
    other = [line for line in said if line not in cut]
    if other:
        out.append(f"{path}: the Rerun reader said: {one_line(other[0])[:200]}")
    return tuple(out)


def _columns(path: Path) -> tuple[Scalars, dict[str, str], tuple[str, ...]]:
    """Scalar streams (entity path -> times, values), text documents of a recording, and
    what is wrong with it that did not stop it being read."""
    scalars: dict[str, tuple[list[float], list[float]]] = {}
    texts: dict[str, str] = {}
    chunks, said = _decoded(path)
    for chunk in chunks:
        batch: dict[str, Any] = chunk.to_record_batch().to_pydict()
        name = chunk.entity_path.lstrip("/")
        if "Scalars:scalars" in batch and TIMELINE in batch:
            times, values = scalars.setdefault(name, ([], []))
            for td, v in zip(batch[TIMELINE], batch["Scalars:scalars"]):
                if td is not None and v:
                    times.append(td.total_seconds())
                    values.append(float(v[0]))
        elif batch.get("TextDocument:text"):
            text = batch["TextDocument:text"][-1]
            texts[name] = str(text[0] if isinstance(text, list) else text)
    return scalars, texts, _reader_warnings(path, said)


def _sorted(stream: tuple[list[float], list[float]]) -> tuple[np.ndarray, np.ndarray]:
    t, v = np.asarray(stream[0], dtype=float), np.asarray(stream[1], dtype=float)
    order = np.argsort(t, kind="stable")
    return t[order], v[order]


#: Plausible ranges of the register limits a play's facts may state (a servo's speed in
#: rad/s; a torque limit is a fraction of the maximum).
_LIMIT_RANGES = {"speed_limit_rad_s": 100.0, "torque_limit": 1.0}


def _limit(facts: dict[str, object], key: str) -> float | None:
    value = facts.get(key)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(key)
    number = float(value)
    if not (math.isfinite(number) and 0.0 < number <= _LIMIT_RANGES[key]):
        raise ValueError(key)
    return number


def _which_robot(path: Path, texts: dict[str, str], robots: Sequence[tuple[RobotFile, str]], root: str) -> int:
    """The index of the robot (of `robots`, each with its name) the recording is a play of:
    the same body (modules, sockets and, where the recording says them, orientations) and
    servo IDs (a gait of the same body, e.g. a tuned one, is the same robot: its goals are in
    the recording); a recording of none of them is refused."""
    structure = texts.get(f"{root}/robot/structure")
    if structure is None:
        raise ModbotError(f"{path}: not a recording of a bench play ({root}/robot/structure is missing)")
    for k, (robot, _) in enumerate(robots):
        if structure in (structure_text(robot), structure_text(robot, orientations=False)):
            return k
    names = ", ".join(name for _, name in robots)
    which = f"not {names}" if len(robots) == 1 else f"none of {names}"
    raise ModbotError(f"{path}: a recording of another robot ({which}); refused")


def _facts(
    path: Path, texts: dict[str, str], root: str
) -> tuple[float | None, float | None, float | None, float | None]:
    """The ramp (s), the register limits and the last tick's time (s) from the play's facts
    (None before they were recorded)."""
    facts_text = texts.get(f"{root}/play")
    if facts_text is None:
        return None, None, None, None
    try:
        facts = json.loads(facts_text)
        if facts["format"] != PLAY_FORMAT:
            raise ValueError
        last = facts.get("last_tick_s")
        last = None if last is None else float(last)
        if last is not None and not math.isfinite(last):
            raise ValueError
        limits = _limit(facts, "speed_limit_rad_s"), _limit(facts, "torque_limit")
        return float(facts["ramp_s"]), *limits, last
    except (ValueError, KeyError, TypeError, AttributeError):
        raise ModbotError(f"{path}: its {root}/play document is not a modbot play's") from None


def read_play(path: Path, robot: RobotFile, *, name: str = "the robot given", root: str = "real") -> RecordedPlay:
    """The play of `robot` (called `name` in errors) recorded in `path` (see the module docstring)."""
    return read_play_of(path, [(robot, name)], root=root)[1]


def read_play_of(
    path: Path, robots: Sequence[tuple[RobotFile, str]], *, root: str = "real"
) -> tuple[int, RecordedPlay]:
    """(which of `robots` played it, the play) of the recording at `path`: each robot with
    its name for the errors; the recording is read once, whichever robot it is of."""
    path = Path(path)
    _check_file(path)
    scalars, texts, said = _columns(path)
    which = _which_robot(path, texts, robots, root)
    robot = robots[which][0]
    ramp, speed_limit, torque_limit, last_tick = _facts(path, texts, root)
    names = [f"id{j.servo_id}" for j in robot.joints]
    times, commanded, sent, has_sent = _goals(path, scalars, names, root)
    sample_times, measured = _measured(scalars, names, root)
    return which, RecordedPlay(
        path,
        times,
        sent,
        commanded,
        sample_times,
        measured,
        _track(scalars, root),
        ramp,
        has_sent,
        speed_limit,
        torque_limit,
        said,
        last_tick,
    )


def _check_file(path: Path) -> None:
    """A recording that can be read: there, a regular file (a link to one is read), not too large."""
    if not path.exists():
        raise ModbotError(f"{path}: no such recording")
    if path.is_dir():
        raise ModbotError(
            f"cannot read the recording {path}: it is a folder, not a recording (.rrd); give the recordings in it "
            f"({path}/*.rrd)"
        )
    if not path.is_file():
        raise ModbotError(f"cannot read the recording {path}: not a regular file (a device, FIFO or socket)")
    if path.stat().st_size > MAX_BYTES:
        raise ModbotError(f"{path}: larger than {MAX_BYTES >> 20} MB; not read")


def _goals(
    path: Path, scalars: Scalars, names: list[str], root: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """(tick times, the goals sent at them, when each tick's goals had been written, whether
    the recording said so): every joint's goals on the same ticks, finite."""
    goals = [scalars.get(f"{root}/joints/{n}/commanded") for n in names]
    if not names or any(g is None or not g[0] for g in goals):
        raise ModbotError(f"{path}: the recording has no goals ({root}/joints/<id>/commanded): nothing to replay")
    columns = [_sorted(g) for g in goals if g is not None]
    times = columns[0][0]
    if any(c[0].shape != times.shape or not np.allclose(c[0], times) for c in columns):
        raise ModbotError(f"{path}: the joints' goals are not on the same ticks; not a modbot play")
    commanded = np.column_stack([c[1] for c in columns])
    sent_stream = scalars.get(f"{root}/bus/sent")
    sent = times
    if sent_stream is not None:
        st, sv = _sorted(sent_stream)
        if st.shape == times.shape and np.allclose(st, times):
            sent = sv
    if not all(np.isfinite(commanded).all(axis=0)) or not np.isfinite(sent).all():
        raise ModbotError(f"{path}: the recorded goals are not finite numbers")
    return times, commanded, sent, sent_stream is not None


def _measured(scalars: Scalars, names: list[str], root: str) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
    """Per joint, the times and angles it was measured at (finite ones only)."""
    sample_times, measured = [], []
    for n in names:
        m = scalars.get(f"{root}/joints/{n}/measured")
        mt, mv = _sorted(m) if m is not None else (np.empty(0), np.empty(0))
        ok = np.isfinite(mt) & np.isfinite(mv)
        sample_times.append(mt[ok])
        measured.append(mv[ok])
    return tuple(sample_times), tuple(measured)


def _track(scalars: Scalars, root: str) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The camera's track of the root (t, x, y where it saw the marker), None without one."""
    if f"{root}/camera/x" not in scalars:
        return None
    tt, x = _sorted(scalars[f"{root}/camera/x"])
    _, y = _sorted(scalars[f"{root}/camera/y"])
    seen = np.ones_like(x, dtype=bool)
    if f"{root}/camera/detected" in scalars:
        _, d = _sorted(scalars[f"{root}/camera/detected"])
        seen = d > 0.5 if d.shape == x.shape else seen
    ok = seen & np.isfinite(x) & np.isfinite(y)
    return (tt[ok], x[ok], y[ok]) if ok.sum() >= 2 else None
