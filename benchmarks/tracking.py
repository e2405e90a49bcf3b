"""Camera tracking against rendered videos with a known truth.

MuJoCo renders (off-screen, EGL) a box carrying the robot marker moving over the floor
board (tests/helpers/marker_scene.py): straight, along a curve, turning on the spot, and
straight with a hand over the marker for one second; 640×480 MJPEG at 15 and 30 fps; the
camera looking straight down or tilted 30° from vertical; bright and dim light. Each clip
goes through `modbot track`'s pipeline (decode, board, marker, floor mapping) with no
camera file (the uncalibrated default) and is compared with the truth at every frame:

* median position error (mm) over all frames (misses interpolated);
* distance error (%): the straight-line distance between t = 1 s and the clip's last
  second, tracked against true (the fitness is such a distance); n/a on the spot;
* heading error (median, degrees), frames that missed the marker;
* speed: seconds of video tracked per second of wall time on this machine (decode included).

    python benchmarks/tracking.py [--seconds 13] [--quick]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from helpers.marker_scene import curve, render_clip, spin, straight
from modbot.tracking.sources import VideoSource
from modbot.tracking.track import Tracker

PATHS = {
    "straight": (straight(speed=0.05), None),
    "curve": (curve(radius=0.25, speed=0.05), None),
    "on the spot": (spin(rate=0.6), None),
    "occluded 1 s": (straight(speed=0.05), (5.0, 6.0)),
}
#: (tilt from vertical in degrees, light level, its name)
VIEWS = [(0.0, 0.8, "bright"), (30.0, 0.8, "bright"), (0.0, 0.35, "dim"), (30.0, 0.35, "dim")]


def one(path_name: str, fps: float, tilt: float, light: float, seconds: float, folder: Path) -> dict[str, float]:
    path, hidden = PATHS[path_name]
    clip = render_clip(folder / "clip.avi", path, seconds=seconds, fps=fps, tilt_deg=tilt, light=light, occluded=hidden)
    began = time.perf_counter()
    tracker = Tracker()
    with VideoSource(str(clip.path)) as source:
        for gray, t in source.frames_for():
            tracker.feed(gray, t)
    track = tracker.finish()
    wall = time.perf_counter() - began
    error = np.hypot(track.x - clip.truth[:, 0], track.y - clip.truth[:, 1])
    heading = np.abs(np.angle(np.exp(1j * (track.heading - clip.truth[:, 2]))))
    a, b = 1.0, float(clip.t[-1]) - 1.0
    true_a, true_b = np.array(path(a)[:2]), np.array(path(b)[:2])
    true_d = float(np.linalg.norm(true_b - true_a))
    tracked_d = float(np.linalg.norm(track.position(b) - track.position(a)))
    return {
        "median_mm": 1000 * float(np.median(error)),
        "p95_mm": 1000 * float(np.percentile(error, 95)),
        "true_m": true_d,
        "distance_pct": 100 * (tracked_d - true_d) / true_d if true_d > 0.05 else math.nan,
        "heading_deg": math.degrees(float(np.median(heading))),
        "missed": float((~track.detected).sum()),
        "frames": float(len(track.t)),
        "speed": float(clip.t[-1] + 1 / fps) / wall,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=13.0, help="length of each clip (default 13)")
    parser.add_argument("--quick", action="store_true", help="one view per path and 15 fps only")
    args = parser.parse_args()
    views = VIEWS[:2] if args.quick else VIEWS
    rates = (15.0,) if args.quick else (15.0, 30.0)
    header = (
        f"{'path':<13} {'fps':>3} {'tilt':>4} {'light':<6} {'median mm':>9} {'p95 mm':>6} {'dist m':>6} "
        f"{'dist err %':>10} {'head deg':>8} {'missed':>8} {'x real time':>11}"
    )
    print(header)
    print("-" * len(header))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in PATHS:
            for fps in rates:
                for tilt, light, light_name in views:
                    r = one(name, fps, tilt, light, args.seconds, Path(tmp))
                    rows.append(r)
                    dist = "n/a" if math.isnan(r["distance_pct"]) else f"{r['distance_pct']:+.2f}"
                    print(
                        f"{name:<13} {fps:>3.0f} {tilt:>3.0f}° {light_name:<6} {r['median_mm']:>9.2f} "
                        f"{r['p95_mm']:>6.2f} {r['true_m']:>6.3f} {dist:>10} {r['heading_deg']:>8.2f} "
                        f"{r['missed']:>3.0f}/{r['frames']:<4.0f} {r['speed']:>10.1f}×",
                        flush=True,
                    )
    long = [abs(r["distance_pct"]) for r in rows if r["true_m"] >= 0.5]
    print(
        f"\nall clips: median position error {np.median([r['median_mm'] for r in rows]):.2f} mm "
        f"(worst clip {max(r['median_mm'] for r in rows):.2f}); distance error over paths >= 0.5 m: "
        f"max {max(long) if long else math.nan:.2f} % ({len(long)} clips); speed min "
        f"{min(r['speed'] for r in rows):.1f}× real time"
    )


if __name__ == "__main__":
    main()
