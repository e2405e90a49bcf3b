"""A camera beside a play: the distance the real robot walked, on the play's clock.

The camera's frames are stamped on the host's monotonic clock (modbot.tracking.live); the
play's times count from the start of the wave on the bus's clock. Each control tick tells
the camera its play time t as it is handed over, on the same host: ``clock() - t`` is then
the offset between the two plus the tick's own work so far, so the smallest value over all
ticks is the offset (within the shortest tick's work, stated as the spread between that
and the median). Frame times minus the offset are play times, and the fitness window is
the paper's, 2..22 s after the gait started (t = 0 of the wave). A camera's own latency
(exposure to arrival) is not known to modbot and not corrected; a video file's times are
its own from the moment it was opened.

Whatever the camera does, the play goes on: a failure is said in one line and the distance
is missing, never an error of the play.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from modbot.errors import one_line

if TYPE_CHECKING:
    from modbot.deploy.recording import PlayRecorder
    from modbot.robot.file import RobotFile
    from modbot.tracking.live import FedTracker, LiveResult, LiveTracker
    from modbot.tracking.mount import MarkerMount
    from modbot.tracking.preflight import SourceCheck
    from modbot.tracking.track import Track, Window


@dataclass(frozen=True)
class CameraOutcome:
    """What the camera measured in one play."""

    source: str
    distance_m: float | None
    window: Window | None
    offset_s: float | None  # host clock minus play time
    offset_spread_s: float | None  # median minus minimum of the tick samples
    timing: str
    frames: int
    detected: int
    failure: str | None
    track: Track | None = None
    warnings: tuple[str, ...] = ()  # the tracker's: small board squares, an odd marker height
    fitness_window: tuple[float, float] = (2.0, 22.0)  # the robot's (its run's warm-up and end)

    @property
    def covers_fitness(self) -> bool:
        """The window measured is the whole fitness window (a shorter play's is not the
        fitness), to within one of the camera's frame intervals: the last frame before a play
        of exactly the window's length ends is as near its end as the camera sees."""
        if self.window is None:
            return False
        return self.window.end >= self.fitness_window[1] - self.frame_interval_s() - 1e-6

    def frame_interval_s(self) -> float:
        """The camera's median interval between frames (0 without a track)."""
        t = None if self.track is None else np.asarray(self.track.t, dtype=float)
        return 0.0 if t is None or t.size < 2 else float(np.median(np.diff(t)))

    def line(self, simulated: float | None) -> str:
        """One line for the terminal: the distance (with the simulated fitness) or why not."""
        sim = "" if simulated is None else f"; simulated fitness {simulated:.4f} m"
        if self.distance_m is None or self.window is None:
            why = self.failure or (self.window.summary() if self.window is not None else "no track")
            return f"camera {self.source}: the distance is missing ({why}){sim}"
        offset = (
            f"; play clock offset from {self.timing} within {1000 * (self.offset_spread_s or 0):.0f} ms"
            if self.offset_s is not None
            else ""
        )
        lo, hi = self.fitness_window
        short = (
            ""
            if self.covers_fitness
            else f" (a play shorter than the {lo:g}..{hi:g} s fitness window: not the fitness)"
        )
        return f"camera {self.source}: {self.window.summary()}{short}{sim}{offset}"

    def to_dict(self) -> dict[str, Any]:
        w = self.window
        return {
            "source": self.source,
            "distance_m": self.distance_m,
            "window_s": None if w is None else [w.start, w.end],
            "window_cut_short": None if w is None else w.cut_short,
            "fitness_window_s": list(self.fitness_window),
            "covers_fitness": self.covers_fitness,
            "refused": None if w is None else w.refused,
            "extrapolated_s": None if w is None else list(w.extrapolated_s),
            "path_m": None if w is None else w.path_m,
            "path_noise_m": None if w is None else w.path_noise_m,
            "frames_in_window": None if w is None else w.frames,
            "missed_in_window": None if w is None else w.missed,
            "rejected_in_window": None if w is None else w.rejected,
            "frames": self.frames,
            "detected": self.detected,
            "timing": self.timing,
            "offset_s": self.offset_s,
            "offset_spread_s": self.offset_spread_s,
            "failure": self.failure,
            "warnings": list(self.warnings),
        }


def marker_mount(robot: RobotFile) -> MarkerMount | None:
    """Where `robot` carries the marker, as tracking needs it (None: it has no place for it;
    modbot.simulation.marker_place, the names as in its assembly guide)."""
    from modbot.robot.file import module_names
    from modbot.simulation.marker_place import marker_place
    from modbot.tracking.mount import MarkerMount

    phenotype = robot.phenotype()
    place = marker_place(phenotype, module_names(phenotype, {j.path: j.servo_id for j in robot.joints}))
    if place is None:
        return None
    return MarkerMount(place.short_words(), place.height_m, place.offset_m, place.lift_m, place.drop_m)


def robot_file_mount(path: Path) -> MarkerMount:
    """Where the robot of a robot file (or genome file) carries the marker; a TrackingError
    when it has no place for it."""
    from modbot.robot.source import choose_robot
    from modbot.tracking.markers import TrackingError

    mount = marker_mount(choose_robot(None, None, path).robot)
    if mount is None:
        raise TrackingError(f"{path}: this robot has no place for the marker (see `modbot assemble`)")
    return mount


class PlayWatcher(Protocol):
    """What watches a play beside its control loop: a camera, or a twin's ground truth."""

    def start(self) -> None: ...

    def on_tick(self, t: float) -> None: ...

    def finish(self, recorder: PlayRecorder | None = None) -> CameraOutcome: ...


class PlayCamera:
    """Checks the source before the play (frames, board, marker: a bad one is an error
    before anything moves), tracks while it runs, and gives a :class:`CameraOutcome` after
    it, whatever happened. `mount` is where the robot carries the marker (its height bounds
    --marker-mm; an offset is taken back to the root); `window` the robot's fitness window
    (s after the gait starts: its run's warm-up and end, the paper's 2..22 by default).
    `live`: what tracks instead of a LiveTracker on `source` (a FedTracker its caller feeds
    frames made as the play runs, on `clock`); the source is then not checked here."""

    def __init__(
        self,
        source: str,
        *,
        marker_mm: float,
        camera_file: Path | None = None,
        mount: MarkerMount | None = None,
        window: tuple[float, float] = (2.0, 22.0),
        clock: Callable[[], float] = time.monotonic,
        live: LiveTracker | FedTracker | None = None,
    ) -> None:
        from modbot.tracking.live import LiveTracker
        from modbot.tracking.preflight import check_source

        intrinsics = None
        if camera_file is not None:
            from modbot.tracking.camera_file import load

            intrinsics = load(camera_file)
        self._clock = clock
        self.checked: SourceCheck | None = None
        if live is None:
            self.checked = check_source(source, marker_mm=marker_mm, intrinsics=intrinsics, mount=mount, clock=clock)
        self.live = live or LiveTracker(source, marker_mm=marker_mm, intrinsics=intrinsics, mount=mount, clock=clock)
        self.source = self.live.name
        self._samples: list[float] = []
        self._last_tick = -math.inf
        self.window = window

    def start(self) -> None:
        self.live.start()

    def on_tick(self, t: float) -> None:
        """Called by each control tick with its play time (s since the wave started)."""
        self._samples.append(self._clock() - t)
        self._last_tick = max(self._last_tick, t)

    def finish(self, recorder: PlayRecorder | None = None) -> CameraOutcome:
        """Stop tracking; the outcome (and the camera's trees in the recording). Never raises."""
        result = self.live.stop()
        try:
            outcome = self._outcome(result)
        except Exception as exc:  # noqa: BLE001 - the camera never breaks the play
            return CameraOutcome(self.source, None, None, None, None, result.timing, result.read, 0, one_line(str(exc)))
        if recorder is not None:
            try:
                _record(recorder, outcome, result, outcome.offset_s)
            except Exception as exc:  # noqa: BLE001 - nor the recording
                recorder.warnings.append(one_line(f"the camera's frames were not recorded: {exc}"))
        return outcome

    def _outcome(self, result: LiveResult) -> CameraOutcome:
        base = CameraOutcome(
            self.source, None, None, None, None, result.timing, result.read, 0, result.failure,
            fitness_window=self.window,
        )  # fmt: skip
        if not self._samples:
            return replace(base, failure=result.failure or "the play sent no tick: no play clock to put frames on")
        samples = np.asarray(self._samples)
        offset = float(samples.min())
        spread = float(np.median(samples) - offset)
        base = replace(base, offset_s=offset, offset_spread_s=spread)
        if result.track is None:
            return base
        track = result.track.shifted(offset)
        detected = int(track.detected.sum())
        base = replace(base, detected=detected, track=track, warnings=tuple(track.warnings))
        from modbot.tracking.markers import TrackingError

        lo, hi = self.window
        try:
            window = track.window(start=0.0, begin_s=lo, end_s=min(hi, self._last_tick))
        except TrackingError as exc:
            return replace(base, failure=base.failure or one_line(str(exc)))
        return replace(base, window=window, distance_m=window.distance_m)


def _record(recorder: PlayRecorder, outcome: CameraOutcome, result: LiveResult, offset: float | None) -> None:
    """`<root>/camera/frame` (kept frames, detection drawn), `<root>/camera/x|y|heading` and
    the path on the floor (`<root>/camera/floor_path`, the board's frame, z = 0), on the play's timeline."""
    import rerun as rr

    from modbot.deploy.recording import TIMELINE

    rec, root = recorder.rec, recorder.root
    if offset is not None:
        for t, image in result.frames:
            rec.set_time(TIMELINE, duration=max(0.0, t - offset))
            rec.log(f"{root}/camera/frame", rr.Image(image))
    track = outcome.track
    if track is None:
        return
    keep = track.t >= 0
    recorder.log_root_track(
        track.t[keep], track.x[keep], track.y[keep], track.heading[keep], track.detected[keep].astype(float)
    )
    points = np.column_stack([track.x[keep], track.y[keep], np.zeros(int(keep.sum()))])
    if len(points) > 1 and all(math.isfinite(v) for v in points.ravel()):
        rec.log(f"{root}/camera/floor_path", rr.LineStrips3D([points], colors=[[0, 200, 0]]), static=True)
