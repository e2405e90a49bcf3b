"""Geoms added to a scene by hand are no model object, whatever the slot held before: MuJoCo's
mjv_initGeom keeps a slot's segid, objid and objtype, and a stale one made a decoration stand
in for a real geom in the segmentation (a build picture's module, now and then, not visible)."""

from __future__ import annotations

import mujoco
import numpy as np

from modbot.viewing.scene import add_marker, add_segment


def test_a_decoration_takes_no_id_from_the_slot_it_fills() -> None:
    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='0.1'/></worldbody></mujoco>")
    scn = mujoco.MjvScene(model, 4)
    for g in scn.geoms[:2]:  # what a freed scene's memory may hold: a real geom's ids
        g.segid, g.objid, g.objtype = 0, 0, mujoco.mjtObj.mjOBJ_GEOM
    assert add_segment(scn, np.zeros(3), np.ones(3), (1.0, 0.0, 0.0, 1.0), 0.01, mujoco.mjtGeom.mjGEOM_ARROW)
    assert add_marker(scn, (0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 1.0), 0.02)
    for g in scn.geoms[:2]:
        assert (g.segid, g.objid, g.objtype) == (-1, -1, mujoco.mjtObj.mjOBJ_UNKNOWN)
        assert g.category == mujoco.mjtCatBit.mjCAT_DECOR
