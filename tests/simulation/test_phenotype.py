"""Realisation and the MuJoCo model: pruning of modules that intersect another module or
the ground (exactly their subtree), descriptors of the realised body, hand-computed
positions, and masses / inertias / actuator limits of the compiled model."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from modbot.genome.library import load_library
from modbot.genome.operators import random_genome
from modbot.genome.tree import Genome, rect, servo
from modbot.simulation.builder import build_model
from modbot.simulation.phenotype import realise

H = 0.0305 + 0.002  # root centre height: half a cube above the 2 mm spawn clearance
R = 0.061  # rect edge
S = 0.103  # servo length
W = (0.5, 1.0, 0.0, 0.0)


def paths(genome: Genome) -> set[str]:
    return {p for p, _, _ in genome.walk()}


def subtree(genome: Genome, top: str) -> set[str]:
    return {p for p in paths(genome) if p == top or p.startswith(top + "/")}


def realised(ph) -> set[str]:  # type: ignore[no-untyped-def]
    return {m.path for m in ph.modules}


def position(ph, path: str) -> np.ndarray:  # type: ignore[no-untyped-def]
    return next(m.position for m in ph.modules if m.path == path)


# ---------------------------------------------------------------- pruning


def test_branch_hitting_a_sibling_is_pruned_with_its_subtree() -> None:
    """root+x (rect) grows a rect towards +y; root+y (rect) grows one towards +x: both
    would sit at (0.061, 0.061). Breadth-first, +x/+y is placed first, so +y/+x and its
    own child are not realised — and nothing else is touched."""
    g = Genome(
        rect(
            **{
                "+x": rect(**{"+y": rect()}),
                "+y": rect(**{"+x": rect(**{"+z": rect()}), "+z": rect()}),
                "-x": servo(W),
            }
        )
    )
    ph = realise(g)
    gone = subtree(g, "+y/+x")
    assert gone == {"+y/+x", "+y/+x/+z"}
    assert realised(ph) == paths(g) - gone
    assert ph.dropped == (("+y/+x", "intersects module +x/+y"),)
    np.testing.assert_allclose(position(ph, "+x/+y"), [R, R, H], atol=1e-12)
    assert ph.descriptors == (5, 1)  # root, +x, +y, +x/+y, +y/+z; one servo
    assert g.counts() == (7, 1)  # the genotype has two more
    assert ph.size == 6


def test_ring_coming_back_onto_the_root_is_pruned() -> None:
    """+x -> +y -> +y -> +y walks around a square back onto the root (depth 4)."""
    g = Genome(rect(**{"+x": rect(**{"+y": rect(**{"+y": rect(**{"+y": rect(), "-x": rect()})})})}))
    ph = realise(g)
    np.testing.assert_allclose(position(ph, "+x/+y"), [R, R, H], atol=1e-12)
    np.testing.assert_allclose(position(ph, "+x/+y/+y"), [0.0, R, H], atol=1e-12)
    np.testing.assert_allclose(position(ph, "+x/+y/+y/-x"), [0.0, R, H + R], atol=1e-12)
    assert ph.dropped == (("+x/+y/+y/+y", "intersects module root"),)
    assert realised(ph) == paths(g) - {"+x/+y/+y/+y"}
    assert ph.descriptors == (5, 0)


def test_branch_going_into_the_ground_is_pruned_with_its_subtree() -> None:
    """A flat servo on +x has its -z socket 2 mm above the floor: a rect there is in the ground."""
    g = Genome(
        rect(**{"+x": servo(W, 0, **{"-z": rect(**{"+x": rect(), "-y": servo(W)}), "+x": rect(), "+z": servo(W)})})
    )
    ph = realise(g)
    gone = subtree(g, "+x/-z")
    assert len(gone) == 3
    assert realised(ph) == paths(g) - gone
    assert ph.dropped == (("+x/-z", "intersects the ground"),)
    assert ph.descriptors == (2, 2)
    np.testing.assert_allclose(position(ph, "+x/+x"), [0.0305 + S + 0.0305, 0, H], atol=1e-12)
    np.testing.assert_allclose(position(ph, "+x/+z"), [0.0305 + 0.0515, 0, H + 0.0305 + 0.0515], atol=1e-12)


def test_turning_the_servo_over_lifts_the_branch_out_of_the_ground() -> None:
    """Orientation 2 turns the servo half a turn about its connection axis: -z points up."""
    g = Genome(rect(**{"+x": servo(W, 2, **{"-z": rect()})}))
    ph = realise(g)
    assert ph.dropped == ()
    np.testing.assert_allclose(position(ph, "+x/-z"), [0.082, 0, H + R], atol=1e-12)


def test_touching_modules_are_not_an_intersection() -> None:
    """A full plus-shaped layer: neighbours share faces only, so all 5 + 4 modules stand."""
    g = Genome(rect(**{s: rect() for s in ("+x", "+y", "-x", "-y", "+z")}))
    g.root.children["+z"].children.update({s: rect() for s in ("+x", "+y", "-x", "-y")})
    ph = realise(g)
    assert ph.dropped == () and ph.size == 10


def test_limits_past_size_and_depth_are_dropped() -> None:
    deep = rect()
    for _ in range(5):
        deep = rect(**{"+z": deep})
    ph = realise(Genome(deep))
    assert ph.size == 5  # depths 0..4
    assert [r for _, r in ph.dropped] == ["deeper than the depth limit 4"]
    ph = realise(Genome(rect(**{"+x": rect(**{"+x": rect()})})), max_modules=2)
    assert ph.size == 2 and ph.dropped == (("+x/+x", "past the size limit 2"),)


def test_realised_random_bodies_never_overlap() -> None:
    lib = load_library()
    for seed in range(100):
        ph = realise(random_genome(np.random.default_rng(seed)))
        assert ph.modules[0].path == "" and ph.modules[0].type == "rect"
        m, j = ph.descriptors
        assert m >= 1 and m + j == ph.size <= 20
        for i, a in enumerate(ph.modules):
            assert a.position[2] - a.half_extents[2] >= -lib.overlap_tolerance
            for b in ph.modules[i + 1 :]:
                depth = a.half_extents + b.half_extents - np.abs(a.position - b.position)
                assert not (depth > lib.overlap_tolerance).all(), (seed, a.path, b.path)
            if a.parent is not None:
                assert ph.modules[a.parent].path == a.path.rpartition("/")[0]


# ---------------------------------------------------------------- positions


def test_hand_computed_positions_and_frames() -> None:
    g = Genome(rect(**{"+x": rect(), "-y": servo(W, 0, **{"+x": rect()}), "+z": servo(W, 1)}))
    ph = realise(g)
    np.testing.assert_allclose(position(ph, ""), [0, 0, H], atol=1e-12)
    assert pytest.approx(0.0325) == H
    np.testing.assert_allclose(position(ph, "+x"), [R, 0, H], atol=1e-12)
    np.testing.assert_allclose(position(ph, "-y"), [0, -(0.0305 + 0.0515), H], atol=1e-12)
    np.testing.assert_allclose(position(ph, "-y/+x"), [0, -(0.0305 + S + 0.0305), H], atol=1e-12)
    np.testing.assert_allclose(position(ph, "+z"), [0, 0, H + 0.0305 + 0.0515], atol=1e-12)
    by = {m.path: m for m in ph.modules}
    # a child's inward axis is its parent socket's normal
    np.testing.assert_array_equal(by["+x"].rotation @ [0, 0, 1], [1, 0, 0])
    np.testing.assert_array_equal(by["-y"].rotation @ [1, 0, 0], [0, -1, 0])
    np.testing.assert_array_equal(by["+z"].rotation @ [1, 0, 0], [0, 0, 1])
    # orientation 1: a quarter turn about the connection axis, so the joint axis is horizontal
    assert abs(by["+z"].rotation @ [0, 0, 1])[2] == 0
    np.testing.assert_array_equal(by["-y"].rotation @ [0, 0, 1], [0, 0, 1])
    np.testing.assert_allclose(by["-y"].half_extents, [0.0305, 0.0515, 0.0305], atol=1e-12)


def test_servo_on_plus_x_of_root() -> None:
    ph = realise(Genome(rect(**{"+x": servo(W)})))
    np.testing.assert_allclose(position(ph, "+x"), [0.0305 + 0.0515, 0, H], atol=1e-12)


def test_model_bodies_sit_where_the_phenotype_says() -> None:
    for seed in range(15):
        ph = realise(random_genome(np.random.default_rng(seed)))
        robot = build_model(ph)
        data = mujoco.MjData(robot.model)
        mujoco.mj_forward(robot.model, data)
        for pm, body in zip(ph.modules, robot.module_bodies):
            np.testing.assert_allclose(data.xpos[body], pm.position, atol=1e-9)
            np.testing.assert_allclose(data.xmat[body].reshape(3, 3), pm.rotation, atol=1e-9)


# ---------------------------------------------------------------- model physics


def box_inertia(m: float, x: float, y: float, z: float) -> np.ndarray:
    return m / 12 * np.array([y * y + z * z, x * x + z * z, x * x + y * y])


def test_masses_and_inertias_match_box_formulas() -> None:
    g = Genome(rect(**{"+x": servo(W, 1, **{"+x": rect()}), "-x": rect()}))
    robot = build_model(realise(g))
    model = robot.model

    def name(n):
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n)

    for b in ("m0", "m2", "m3"):
        assert model.body_mass[name(b)] == pytest.approx(0.100)
        np.testing.assert_allclose(model.body_inertia[name(b)], box_inertia(0.1, R, R, R), rtol=1e-9)
    for b in ("m1", "m1_moving"):
        assert model.body_mass[name(b)] == pytest.approx(0.0825)
        np.testing.assert_allclose(model.body_inertia[name(b)], box_inertia(0.0825, 0.0515, R, R), rtol=1e-9)
    # each half's centre of mass is at the middle of its half
    np.testing.assert_allclose(model.body_ipos[name("m1")], [-0.0515 / 2, 0, 0], atol=1e-12)
    np.testing.assert_allclose(model.body_ipos[name("m1_moving")], [0.0515 / 2, 0, 0], atol=1e-12)
    assert model.body_mass.sum() == pytest.approx(3 * 0.100 + 2 * 0.0825)
    assert model.nbody == 1 + 3 + 2


def test_actuator_and_joint_parameters() -> None:
    g = Genome(rect(**{"+x": servo(W, 1), "-x": servo(W, 0), "+y": rect()}))
    model = build_model(realise(g)).model
    assert model.nu == 2 and model.njnt == 3  # free root + two hinges
    np.testing.assert_allclose(model.actuator_forcerange, [[-1.8, 1.8]] * 2)
    np.testing.assert_allclose(model.actuator_ctrlrange, [[-1.57, 1.57]] * 2)
    assert model.actuator_forcelimited.all() and model.actuator_ctrllimited.all()
    kp = 1.8 / 0.162
    np.testing.assert_allclose(model.actuator_gainprm[:, 0], kp)
    np.testing.assert_allclose(model.actuator_biasprm[:, :2], [[0.0, -kp]] * 2)
    hinges = model.jnt_type == mujoco.mjtJoint.mjJNT_HINGE
    assert hinges.sum() == 2
    np.testing.assert_allclose(model.jnt_range[hinges], [[-1.57, 1.57]] * 2)
    dofs = model.jnt_dofadr[hinges]
    np.testing.assert_allclose(model.dof_damping[dofs], 1.8 / 10)
    np.testing.assert_allclose(model.dof_armature[dofs], 0.001)
    np.testing.assert_allclose(model.dof_damping[:6], 0.0)  # the free root is not damped
    np.testing.assert_allclose(model.jnt_axis[hinges], [[0, 0, 1]] * 2)


def test_floor_and_options() -> None:
    model = build_model(realise(Genome(rect()))).model
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    assert model.geom_type[floor] == mujoco.mjtGeom.mjGEOM_PLANE
    assert model.geom_friction[floor][0] == pytest.approx(0.9)
    assert model.opt.timestep == pytest.approx(0.005)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.opt.solver == mujoco.mjtSolver.mjSOL_NEWTON
    np.testing.assert_allclose(model.opt.gravity, [0, 0, -9.81])


def test_no_load_speed_is_the_speed_limit() -> None:
    """Held fixed, with a setpoint far away, the saturated joint turns at ~no-load speed:
    torque 1.8 N·m against back-EMF damping 0.18 N·m·s → 10 rad/s."""
    g = Genome(rect(**{"+z": servo(W, 0)}))
    robot = build_model(realise(g))
    model = robot.model
    model.opt.gravity[:] = 0
    data = mujoco.MjData(model)
    hinge = int(np.flatnonzero(model.jnt_type == mujoco.mjtJoint.mjJNT_HINGE)[0])
    dof = model.jnt_dofadr[hinge]
    qadr = model.jnt_qposadr[hinge]
    data.qpos[qadr] = -1.5
    data.ctrl[:] = 1.57
    model.body_mass[1] = 1e6  # make the root immovable so only the horn turns
    model.body_inertia[1] = 1e6
    mujoco.mj_setConst(model, data)
    speed = 0.0
    for _ in range(40):
        mujoco.mj_step(model, data)
        speed = max(speed, data.qvel[dof])
    assert 8.0 < speed <= 10.0 + 1e-6
