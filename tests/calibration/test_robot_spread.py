"""The fitted world as a distribution (issue 31, item 4), without a fit: what is written is a
world distribution `--worlds` reads, centred on the fitted values, inside the fit's bounds."""

from __future__ import annotations

import math

import pytest

from modbot.calibration.robot_spread import Uncertainty, distribution_document
from modbot.simulation.world_distribution import parse_world_distribution

VALUES = {"friction": 0.6, "stall_torque": 1.1, "no_load_speed": 0.7, "mass": 1.2, "delay": 0.025, "deadband": 0.004}
SPREAD = Uncertainty(
    sd={"friction": 1.5, "stall_torque": 0.1, "no_load_speed": 0.0, "mass": 0.12, "delay": 0.0025, "deadband": 0.002},
    interval={
        "friction": (0.1, 5.0),
        "stall_torque": (0.9, 1.34),
        "no_load_speed": (0.7, 0.7),
        "mass": (0.94, 1.53),
        "delay": (0.02, 0.03),
        "deadband": (0.0, 0.008),
    },
    correlation={("mass", "stall_torque"): 0.91, ("friction", "mass"): 0.1},
    scale=1.0,
    suggestions=("mass and stall_torque (correlation +0.91): a hold",),
)


def test_the_distribution_is_centred_on_the_fit_and_stays_inside_its_bounds() -> None:
    doc = distribution_document(VALUES, SPREAD)
    assert doc["servo"]["scale"]["stall_torque"] == {"lognormal": [1.1, 0.1]}
    assert doc["servo"]["scale"]["no_load_speed"] == 0.7  # no spread: the value
    assert doc["servo"]["actuator"]["delay"] == {"range": [0.02, 0.03]} and doc["servo"]["deadband"] == {
        "range": [0.0, 0.008]
    }
    friction = doc["floor"]["friction_scale"]["lognormal"]  # a wide sd cut to the fit's bounds at 2 sd
    assert friction == [0.6, pytest.approx(math.log(0.6 / 0.1) / 2, rel=1e-5)]  # 0.1 is the lower bound
    dist = parse_world_distribution(doc, "fitted.worlds.yaml")  # what --worlds reads
    centre = dist.centre()
    assert centre.mass_scale == pytest.approx(1.2) and centre.servo_scale["stall_torque"] == pytest.approx(1.1)
    assert centre.actuator["delay"] == pytest.approx(0.025) and centre.deadband == pytest.approx(0.004)
    for w in dist.draw(0, 50):
        assert 0.1 / 0.9 - 1e-9 <= w.floor_friction[0] / 0.9 <= 5.0 + 1e-9


def test_the_lines_say_the_intervals_the_correlations_and_what_to_play() -> None:
    lines = SPREAD.lines(VALUES)
    assert (
        lines[0].startswith("uncertainty (+-2 sd): friction 0.6x (0.1..5)") and "delay 0.025 s (0.02..0.03)" in lines[0]
    )
    assert lines[1] == "correlated: mass~stall_torque +0.91 (beyond ±0.7: these plays cannot tell them apart)"
    assert lines[2] == "to separate them, play: mass and stall_torque (correlation +0.91): a hold"
    assert SPREAD.to_dict()["correlation"] == {"mass,stall_torque": 0.91, "friction,mass": 0.1}


class _FlatBand:
    """A fit's cost that cannot tell a dead band under 0.02 rad from none, and rises fast above."""

    keys = ("stall_torque", "deadband")

    def costs(self, xs: list[object]) -> object:
        import numpy as np

        from modbot.calibration.robot_fit import PARAMETERS

        band = np.array([PARAMETERS["deadband"].value(float(x[1])) for x in xs])  # type: ignore[index]
        return 3.0 + 400.0 * np.maximum(band - 0.02, 0.0) / 0.005


def test_a_dead_band_the_plays_cannot_pin_down_gets_the_interval_its_cost_allows() -> None:
    """The fit at the bound 0 with a Laplace interval of 0..0.001 rad: the scan finds the cost
    as low up to 0.02 rad, so the interval says so (the truth on a bench lay there, not at 0)."""
    import numpy as np

    from modbot.calibration.robot_fit import PARAMETERS
    from modbot.calibration.robot_spread import _profile_interval

    x = np.array([0.0, PARAMETERS["deadband"].coord(0.0)])
    lo, hi = _profile_interval(_FlatBand(), x, 1, 0.0, (0.0, 0.001), scale=1.0)  # type: ignore[arg-type]
    assert lo == 0.0 and hi == pytest.approx(0.02)
    narrow = _profile_interval(_FlatBand(), x, 1, 0.0, (0.0, 0.03), scale=1.0)  # type: ignore[arg-type]
    assert narrow == (0.0, 0.03)  # never narrower than the Laplace interval


class _FlatMass:
    """A fit's cost that is as low for a mass x0.75 to x1.35 as at x1 (plays that do not weigh the
    robot), and rises outside; its curvature at x1 is steep (the contacts' roughness)."""

    keys = ("mass",)
    fixed = ()  # no dead time scanned
    replays = (object(), object(), object())

    def costs(self, xs: list[object]) -> object:
        import numpy as np

        from modbot.calibration.robot_fit import PARAMETERS

        mass = np.array([PARAMETERS["mass"].value(float(x[0])) for x in xs])  # type: ignore[index]
        return 1.5 + 500.0 * (np.maximum(0.75 - mass, 0.0) + np.maximum(mass - 1.35, 0.0))

    def jac(self, x: object) -> object:
        import numpy as np

        return np.array([[40.0], [0.5]])  # a steep finite difference: sd 0.025 in log mass


def test_a_mass_the_plays_cannot_weigh_gets_the_interval_its_cost_allows_and_its_spread() -> None:
    """The Laplace interval from the steep step says x0.95..x1.05; the scan finds the cost as low
    from x0.75 to x1.35 and the interval and the distribution's spread say so."""
    import math

    from modbot.calibration.robot_fit import RobotFit
    from modbot.calibration.robot_spread import PROFILE_GRID, distribution_document, uncertainty
    from modbot.simulation.world import World

    fit = RobotFit(
        values={"mass": 1.0}, world=World(), cost_before=3.0, cost_after=1.5, rollouts=0, seconds=0.0, message=""
    )
    spread = uncertainty(_FlatMass(), fit)  # type: ignore[arg-type]
    lo, hi = spread.interval["mass"]
    inside = [v for v in PROFILE_GRID["mass"] if 0.75 <= v <= 1.35]
    assert (lo, hi) == (min(inside), max(inside)) and lo < 0.85 and hi > 1.25
    assert spread.sd["mass"] == (math.log(hi) - math.log(lo)) / 4.0
    assert distribution_document(fit.values, spread)["mass"]["scale"] == {
        "lognormal": [1.0, round(spread.sd["mass"], 6)]
    }
