"""Whether a camera above will see the robot marker while the robot walks: the marker lies
on a face rigid with the root (simulation/marker_place.py), so it tilts as the root does, and
a gait that rolls or pitches the root turns it away from the camera. Measured on the gait's
own rollout (the evaluation's), over the fitness window: the share of the steps in which the
marker's face is within `FACING_LIMIT_DEG` of straight up.

The limit is the tracker's (modbot.tracking.track, whose square check this module cannot import:
tests/assembly/test_marker_view.py keeps the two together): a marker tilted about a diagonal
by t has its other diagonal foreshortened to cos(t), and the tracker refuses a quad whose
diagonals differ by more than its SHAPE_TOL of 0.15, so it takes a tilt up to acos(0.85) =
31.8° whichever way the root rocks (42° about a side); the guide's 30° stays inside it.
(It was 50°, an estimate of where ArUco's corner fit misses; the tracker refused such frames
first, and a robot the guide passed lost the camera: benchmarks/adapt.py found it.)"""

from __future__ import annotations

import numpy as np

from modbot.simulation.builder import build_model
from modbot.simulation.evaluate import EvalSettings, fitness_window, root_poses
from modbot.simulation.marker_place import MarkerPlace
from modbot.simulation.phenotype import Phenotype

#: Most tilt (degrees from facing straight up) at which a camera above is taken to see the marker.
FACING_LIMIT_DEG = 30.0
#: Below this share of the fitness window facing the camera a gait is one a camera cannot
#: measure (the tracker gives no distance once more than a quarter of the window's frames
#: miss the marker): the assembly guide warns, an adaptation measured by a camera leaves it out.
FACING_ENOUGH = 0.8


def _rotations(quat: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotation matrices of (n, 4) unit quaternions w, x, y, z."""
    w, x, y, z = (quat / np.linalg.norm(quat, axis=1, keepdims=True)).T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=1),
        ],
        axis=1,
    )


def facing_up_share(
    phenotype: Phenotype, place: MarkerPlace, settings: EvalSettings | None = None, limit_deg: float = FACING_LIMIT_DEG
) -> float:
    """The share (0..1) of the fitness window's steps in which the marker at `place` faces
    within `limit_deg` of straight up, the gait simulated as the evaluation does it
    (`settings`: default the paper's 2 + 20 s in the shipped world)."""
    settings = settings or EvalSettings()
    robot = build_model(phenotype, settings.resolved_physics(), servo=settings.servo, world=settings.world)
    times, pose = root_poses(robot, settings)
    root, carrier = phenotype.modules[0], phenotype.modules[place.module]
    # the marker's normal in the root body's frame (the carrier is rigid with the root)
    normal = root.rotation.T.astype(float) @ carrier.rotation.astype(float) @ place.up_local
    up = _rotations(pose[:, 3:7]) @ normal
    start, end = fitness_window(times, settings)
    window = up[max(start, 0) : end + 1, 2]
    if window.size == 0 or not np.isfinite(window).all():
        return 0.0
    return float(np.mean(window >= np.cos(np.radians(limit_deg))))
