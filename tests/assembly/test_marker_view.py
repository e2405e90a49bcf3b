"""Will a camera above see the marker while the robot walks (simulation/marker_view.py)? The
share of the fitness window in which the marker's face points within 50° of straight up, on
the gait's own rollout, and the guide's warning when it is too small to give a distance."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from modbot.assembly.marker import marker_facing, marker_lines, robot_marker
from modbot.robot.source import choose_robot
from modbot.simulation.evaluate import EvalSettings
from modbot.simulation.marker_view import FACING_LIMIT_DEG, facing_up_share

WALKER = Path(__file__).resolve().parents[2] / "examples" / "walker.json"
SHORT = EvalSettings(warmup=0.5, duration=2.0)


def test_a_level_gait_faces_the_camera_and_a_sideways_face_never_does() -> None:
    robot = choose_robot(WALKER, None, None).robot
    place = robot_marker(robot)
    assert place is not None
    assert facing_up_share(robot.phenotype(), place, SHORT) == 1.0  # the walker keeps its root level
    sideways = dataclasses.replace(place, up_local=np.array([1.0, 0.0, 0.0]))  # the root's front face
    assert facing_up_share(robot.phenotype(), sideways, SHORT) == 0.0
    assert marker_facing(robot, place) == 1.0


def test_the_guide_warns_when_the_gait_turns_the_marker_away() -> None:
    place = robot_marker(choose_robot(WALKER, None, None).robot)
    assert not any("tilts the root" in line for line in marker_lines(place, facing=1.0))
    warned = [line for line in marker_lines(place, facing=0.4) if "tilts the root" in line]
    assert len(warned) == 1 and "for 40 % of the 2..22 s fitness window only" in warned[0]
    assert "modbot gap add" in warned[0]
    (never,) = [line for line in marker_lines(place, facing=0.004) if "tilts the root" in line]
    assert "at no time of the 2..22 s fitness window, so a camera will not see it" in never and "0 %" not in never


def test_the_limit_is_the_callers_to_set() -> None:
    """A face 20° from the root's top faces up within 45° all the time on the walker, whose
    root rocks a little, less often within the guide's 30° and never within 5°."""
    robot = choose_robot(WALKER, None, None).robot
    place = robot_marker(robot)
    assert place is not None
    tilt = np.radians(20.0)
    tilted = dataclasses.replace(place, up_local=np.array([np.sin(tilt), 0.0, np.cos(tilt)]))
    assert facing_up_share(robot.phenotype(), tilted, SHORT, limit_deg=45.0) == 1.0
    assert 0.0 < facing_up_share(robot.phenotype(), tilted, SHORT) < 1.0
    assert facing_up_share(robot.phenotype(), tilted, SHORT, limit_deg=FACING_LIMIT_DEG) < 1.0
    assert facing_up_share(robot.phenotype(), tilted, SHORT, limit_deg=5.0) == 0.0


def test_the_guides_limit_is_inside_the_tilt_the_tracker_takes() -> None:
    """simulation does not import tracking: the guide's limit is checked against the tracker's
    square check (a diagonal foreshortened to cos(tilt) within SHAPE_TOL)."""
    import math

    from modbot.tracking.track import SHAPE_TOL

    assert FACING_LIMIT_DEG <= math.degrees(math.acos(1.0 - SHAPE_TOL)) <= FACING_LIMIT_DEG + 5.0
