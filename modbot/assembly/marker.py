"""The robot marker in the assembly guide: where it goes on this robot, how high it stands
and how far its centre lies from the root's (the place itself: modbot.simulation.marker_place)."""

from __future__ import annotations

from modbot.robot.file import RobotFile, module_names
from modbot.simulation.marker_place import PLATE_SIDE_M, PLATE_THICKNESS_M, MarkerPlace, marker_place
from modbot.simulation.marker_view import FACING_ENOUGH, FACING_LIMIT_DEG


def robot_marker(robot: RobotFile) -> MarkerPlace | None:
    """The marker's place on the robot a robot file builds (names as in its assembly guide)."""
    phenotype = robot.phenotype()
    return marker_place(phenotype, module_names(phenotype, {j.path: j.servo_id for j in robot.joints}))


def _offset_words(offset: tuple[float, float]) -> str:
    parts = []
    for value, plus, minus in ((offset[0], "in front of", "behind"), (offset[1], "to the left of", "to the right of")):
        if abs(value) >= 0.0005:
            parts.append(f"{abs(value) * 1000:.0f} mm {plus if value > 0 else minus}")
    return " and ".join(parts)


def marker_facing(robot: RobotFile, place: MarkerPlace | None) -> float | None:
    """The share of its gait's fitness window in which the marker faces a camera above
    (simulation/marker_view.py; None: the robot has no place for it)."""
    if place is None:
        return None
    from modbot.simulation.marker_view import facing_up_share

    return facing_up_share(robot.phenotype(), place)


def marker_lines(place: MarkerPlace | None, root_name: str = "R1", facing: float | None = None) -> list[str]:
    """The guide's lines on the marker (no trailing blank); `facing`: the share of the gait's
    fitness window in which it faces a camera above (marker_facing)."""
    head = "The robot marker (camera tracking: print it with `modbot markers`; docs/tracking.md)"
    if place is None:
        return [
            head,
            "  this robot has no free face rigid with its root and nothing above it: it cannot carry the marker;",
            "  fix a plate or mast to the root by hand, and track with `modbot track` (its track is the marker's)",
        ]
    lines = [head]
    if place.on_plate:
        lines.append(
            f"  make a marker plate: a flat square of {PLATE_SIDE_M * 1000:.0f} mm "
            f"({PLATE_THICKNESS_M * 1000:.0f} mm card or plywood), matte white on top, nothing above it"
        )
        lines.append(f"  fix it {place.words.removeprefix('on a marker plate ')}")
    where = "on the plate" if place.on_plate else place.words
    lines.append(f"  stick the marker centred {where}, its arrow towards the robot's front (+X of {root_name})")
    offset = _offset_words(place.offset_m)
    if offset:
        lines.append(f"  its centre is then {offset} {root_name}'s centre: the track is moved back by that")
    low, high = place.height_m - place.drop_m, place.height_m + place.lift_m
    lift = (
        f" ({low * 1000:.0f} to {high * 1000:.0f} mm in the start pose or slumped limp)" if high > low + 0.001 else ""
    )
    lines.append(
        f"  it stands {place.height_m * 1000:.0f} mm above the floor{lift}: `play --camera` and `tune --camera` "
        "check --marker-mm against that height"
    )
    if place.on_plate:
        lines.append("  turn every joint through its range by hand once: nothing may strike the plate")
    if facing is not None and facing < FACING_ENOUGH:
        share = (
            f"for {100 * facing:.0f} % of the 2..22 s fitness window only, so a camera will miss it much of the time"
            if round(100 * facing) > 0
            else "at no time of the 2..22 s fitness window, so a camera will not see it"
        )
        lines.append(
            f"  its gait tilts the root: in simulation the marker faces a camera above (within "
            f"{FACING_LIMIT_DEG:.0f}° of straight up) {share} and `play --camera` may give no distance: measure "
            "this robot with a tape (`modbot gap add`) or the twin's truth"
        )
    return lines
