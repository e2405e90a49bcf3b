"""Where the camera is checked, the robot sits slumped on its limp servos (the torque is still
off): the marker's height range (simulation/marker_place.py) holds the height the twin shows
there, so `play --camera` does not refuse a right --marker-mm on a robot that slumps."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import VirtualClock
from modbot.genome import random_genome
from modbot.genome.tree import Genome, rect, servo
from modbot.robot.file import module_names, robot_from_genome
from modbot.simulation.marker_place import marker_place
from modbot.simulation.world import World
from modbot.tracking.mount import check_height
from modbot.twin.build import build_twin

W = (0.5, 1.0, 0.0, 0.1)


def _limp_twin_height(genome: Genome) -> tuple[float, float, float, float]:
    """(the twin's marker height after 2 s limp from its reset, the place's height, lift, drop)."""
    robot = robot_from_genome(genome)
    phenotype = robot.phenotype()
    place = marker_place(phenotype, module_names(phenotype, {}))
    assert place is not None
    carrier, root = phenotype.modules[place.module], phenotype.modules[0]
    centre = carrier.rotation.astype(float) @ place.centre_local + carrier.position
    in_root = root.rotation.T.astype(float) @ (centre - root.position)
    clock = VirtualClock(tick=0.0)
    bench = build_twin(robot, World(), clock)
    bench.twin.reset()
    for _ in range(100):  # torque off, as before a play: the servos are back-drivable
        clock.advance(0.02)
        bench.servos()[0].update()
    q = bench.twin.data.qpos
    rot = bench.twin.data.xmat[1].reshape(3, 3)
    return float(q[2] + (rot @ in_root)[2]), place.height_m, place.lift_m, place.drop_m


@pytest.mark.parametrize("seed", [3, 7, 11, 19])
def test_the_limp_robot_the_camera_sees_is_inside_the_marker_height_range(seed: int) -> None:
    genome = random_genome(np.random.default_rng(seed))
    seen, height, lift, drop = _limp_twin_height(genome)
    assert height - drop - 0.003 <= seen <= height + lift + 0.003
    from modbot.tracking.mount import MarkerMount

    mount = MarkerMount("here", height, (0.0, 0.0), lift, drop)
    assert check_height(seen, 1.2, 1.0, 60.0, mount).error is None


#: The quick start's cell 6,4 (seed 1): its servo on the root's top carries a long arm that,
#: limp, tips the root by about 18 degrees and lifts the marker plate beside it by some 40 mm.
TIPS_LIMP = Genome(
    rect(
        0,
        **{
            "+z": servo(
                (-1.413, 1.805, -5.598, 0.637),
                1,
                **{
                    "+x": rect(
                        0,
                        **{
                            "+z": rect(3, **{"+y": rect(1), "-y": rect(0)}),
                            "+y": servo(
                                (1.223, 0.543, -0.307, -0.447),
                                3,
                                **{
                                    "+x": servo((0.533, 0.566, -1.025, 1.162), 0),
                                    "+z": servo((-0.691, 0.874, 1.659, -0.597), 2),
                                },
                            ),
                        },
                    )
                },
            ),
            "+x": rect(1),
        },
    )
)


def test_a_robot_that_tips_when_limp_has_the_height_it_tips_to_in_its_range() -> None:
    seen, height, lift, drop = _limp_twin_height(TIPS_LIMP)
    assert seen > height + 0.03  # the case: well above its height on the floor with the joints at zero
    assert height - drop - 0.003 <= seen <= height + lift + 0.003
