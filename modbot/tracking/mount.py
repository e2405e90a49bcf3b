"""Where the robot marker sits on the robot, and whether what the camera sees agrees.

`modbot assemble` gives every robot a place for the marker (modbot.simulation.marker_place): on a
free upward face rigid with the root, else on a plate beside one. A :class:`MarkerMount`
is that place as tracking needs it: the marker's height above the floor in the start pose
and its centre's offset from the root module's centre in the robot's frame (x its front,
the marker's top edge; y its left), so a track of the marker becomes a track of the root.

The camera measures the marker's height from its apparent size against the floor board's
known scale (modbot.tracking.floor). A height far from the mount's (or, with no robot
named, outside what any robot of modules shows) means a wrong ``--marker-mm`` or a board not
printed at actual size, and every distance would be scaled by it: refused, with the size
the board's scale suggests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: How far (m) the measured height may lie from the mount's, plus HEIGHT_TOLERANCE_SHARE of
#: the camera's height (the height's error grows with it; a 3 % wrong --marker-mm moves the
#: height by about 35 mm at 1.2 m, and every distance by 3 %).
HEIGHT_TOLERANCE_M = 0.03
HEIGHT_TOLERANCE_SHARE = 0.01
#: With no robot named: heights refused outside this (m), and warned about outside
#: USUAL_HEIGHT_M (a marker on a module's top face on the floor stands 63 mm up).
PLAUSIBLE_HEIGHT_M = (-0.02, 0.30)
USUAL_HEIGHT_M = (0.03, 0.15)


@dataclass(frozen=True)
class MarkerMount:
    """The marker's place on one robot (see the module)."""

    where: str  # in the assembly guide's words: "on the top face of R1 (the root)"
    height_m: float  # its height above the floor, the robot resting on it with its joints at zero
    offset_m: tuple[float, float] = (0.0, 0.0)  # from the root's centre, in the robot's frame
    lift_m: float = 0.0  # how much higher it may stand (legs that lift the root, the robot slumped limp)
    drop_m: float = 0.0  # how much lower it may sit (the robot slumped on its limp servos)

    @property
    def offset_norm_m(self) -> float:
        return math.hypot(*self.offset_m)


@dataclass(frozen=True)
class HeightCheck:
    """The marker's measured height against its mount: refused (`error`), warned or fine."""

    error: str | None
    warning: str | None


def check_height(
    measured_m: float, camera_m: float, ratio: float, marker_mm: float, mount: MarkerMount | None
) -> HeightCheck:
    """Whether the marker's measured height fits its mount (see the module). `ratio` is the
    measured size over the printed size; the suggestion is the size that would fit."""
    seen = f"the robot marker looks {1000 * measured_m:.0f} mm above the floor"
    if mount is not None:
        tolerance = HEIGHT_TOLERANCE_M + HEIGHT_TOLERANCE_SHARE * camera_m
        low, high = mount.height_m - mount.drop_m, mount.height_m + mount.lift_m
        if low - tolerance <= measured_m <= high + tolerance:
            return HeightCheck(None, None)
        nearest = low if measured_m < low else high
        expected_ratio = camera_m / max(camera_m - nearest, 1e-6)
        fits = marker_mm * ratio / expected_ratio
        up = f"{1000 * mount.height_m:.0f} mm" + (
            f" ({1000 * low:.0f} to {1000 * high:.0f} mm in its start pose or slumped on limp servos)"
            if high > low + 0.001
            else ""
        )
        return HeightCheck(
            f"{seen}, but it is {up} up {mount.where}: is --marker-mm {marker_mm:g} its printed size (the "
            f"board's scale says about {fits:.1f} mm), and was the board printed at actual size?",
            None,
        )
    lo, hi = PLAUSIBLE_HEIGHT_M
    if not lo <= measured_m <= hi:
        return HeightCheck(
            f"{seen}: is --marker-mm {marker_mm:g} its printed size, and was the board printed at actual size? "
            "(give --robot to check it against where the marker is)",
            None,
        )
    lo, hi = USUAL_HEIGHT_M
    if not lo <= measured_m <= hi:
        return HeightCheck(
            None,
            f"{seen}; on a module's top face it stands about 63 mm up: if that is where it is, --marker-mm "
            f"{marker_mm:g} is not its printed size and every distance is off by as much (give --robot to check)",
        )
    return HeightCheck(None, None)
