"""Where the robot marker goes on a realised body: every robot gets a place an overhead camera sees.

The camera tracks the marker; the fitness is the root module's distance, so the marker must
be rigid with the root: on the root, on a Rect joined to it through Rects only, or on the
fixed half (the body) of a servo mounted on one of those. The first place that is free and
has nothing above it (the realised body, joints at zero) is taken, in this order:

1. the top face of the root, then the top face of a Rect rigid with it (the sticker alone);
2. a **marker plate** (a flat square of :data:`PLATE_SIDE_M`, card or plywood, on a small
   bracket) beside a free side face of one of those Rects, its top level with that Rect's top;
3. a marker plate on spacers :data:`PLATE_RAISE_M` above the upward side of a servo's fixed
   half rigid with the root, reaching out over its moving half, away from its parent.

The place's height above the floor (the robot resting on it, joints at zero; a start pose
whose legs lift the root raises it, and the robot slumped on its limp servos, as it sits before
a play turns the torque on and the camera is checked, tilts or lowers it: both kept as a
range, LIMP_SETTLE_S of the limp body simulated) and its centre's offset from
the root's centre (robot frame) are what tracking needs (modbot.tracking.mount, built by
modbot.deploy.camera.marker_mount): the height bounds ``--marker-mm``, the offset is turned
with the marker's heading and taken off, so the track is the root's. The assembly guide says
where it goes (modbot.assembly.marker), the bench twin draws it there (modbot.twin.scene).
The plate is not in the simulation's model (it weighs a few grams) and its swept clearance
is not checked: the guide says to turn the joints through their range by hand once and see
that nothing strikes it.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from modbot.genome.library import RECT, SERVO, load_library
from modbot.simulation.phenotype import Phenotype, PlacedModule

#: The sticker's side (m): the default 60 mm marker's black square and its white quiet zone
#: of one marker bit a side (modbot.tracking.markers; tests/assembly/test_marker_place.py
#: keeps the two equal, simulation does not import tracking).
STICKER_SIDE_M = 0.08
#: The marker plate: its side and thickness (m), its gap from the face it is fixed beside,
#: and how high its spacers lift it above a servo's fixed half.
PLATE_SIDE_M = round(STICKER_SIDE_M + 0.004, 4)
PLATE_THICKNESS_M = 0.003
PLATE_GAP_M = 0.002
PLATE_RAISE_M = 0.012
#: Boxes closer than this (m) only touch.
TOUCH_M = 0.001
_UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class Box:
    """An axis-aligned box in the world (the body at zero joints) and who it belongs to."""

    centre: np.ndarray
    half: np.ndarray
    owner: tuple[int, str]  # module index and "body", "fixed" or "moving"


@dataclass(frozen=True)
class MarkerPlace:
    """The place of the marker on one robot: the module carrying it (a servo's fixed half
    when `half` is "fixed"), the sticker's centre in that module's frame and in the world
    (zero joints), the plate (None: on the face itself), the words of the guide, its height
    above the floor in the start pose and its offset from the root's centre (robot frame)."""

    module: int
    half: str
    centre_local: np.ndarray
    front_local: np.ndarray  # the robot's front (the marker's top edge) in the module's frame
    up_local: np.ndarray
    plate_local: np.ndarray | None  # the plate's centre in the module's frame
    words: str
    height_m: float
    offset_m: tuple[float, float]
    lift_m: float = 0.0  # how much higher it may stand (the start pose, the servos limp)
    drop_m: float = 0.0  # how much lower it may sit (the servos limp)

    @property
    def on_plate(self) -> bool:
        return self.plate_local is not None

    def short_words(self) -> str:
        return self.words.split(";")[0]


def _boxes(phenotype: Phenotype) -> list[Box]:
    lib = load_library()
    out = []
    for pm in phenotype.modules:
        if not pm.movable:
            out.append(Box(pm.position, pm.half_extents, (pm.index, "body")))
            continue
        halves = lib[pm.type].halves
        assert halves is not None
        for name, (x0, x1, _) in halves.items():
            size = np.array([x1 - x0, *lib[pm.type].size[1:]])
            centre = pm.position + pm.rotation @ np.array([(x0 + x1) / 2, 0.0, 0.0])
            out.append(Box(centre, np.abs(pm.rotation) @ (size / 2), (pm.index, name)))
    return out


def _rigid(phenotype: Phenotype) -> list[PlacedModule]:
    """The root and every module joined to it through Rects only (a servo: its fixed half)."""
    rigid: set[int] = set()
    out = []
    for pm in phenotype.modules:
        if pm.parent is None or (pm.parent in rigid and phenotype.modules[pm.parent].type == RECT):
            rigid.add(pm.index)
            out.append(pm)
    return out


def _free(box: Box, lo: float, boxes: list[Box], carrier: tuple[int, str]) -> bool:
    """Nothing but the carrier overlaps the box, nor rises above its bottom `lo` over its footprint."""
    for other in boxes:
        if other.owner == carrier:
            continue
        overlap = (box.half[:2] + other.half[:2]) - np.abs(box.centre[:2] - other.centre[:2])
        if (overlap > TOUCH_M).all() and other.centre[2] + other.half[2] > lo + TOUCH_M:
            return False
    return True


@dataclass(frozen=True)
class _Candidate:
    carrier: PlacedModule
    half: str
    centre: np.ndarray  # the sticker's centre (world, zero joints)
    plate: np.ndarray | None  # the plate's centre (world)
    words: str


def _occupied(phenotype: Phenotype, pm: PlacedModule) -> set[str]:
    return {m.socket for m in phenotype.modules if m.parent == pm.index and m.socket is not None}


def _candidates(phenotype: Phenotype, names: list[str]) -> Iterator[_Candidate]:
    lib = load_library()
    rigid = _rigid(phenotype)
    rects = [pm for pm in rigid if pm.type == RECT]
    for pm in rects:  # 1: a top face
        for sock in lib[pm.type].sockets:
            if sock.name not in _occupied(phenotype, pm) and (pm.rotation @ sock.normal)[2] > 0.5:
                what = f"on the top face ({sock.name.upper()}) of {names[pm.index]}"
                yield _Candidate(pm, "body", pm.position + pm.rotation @ sock.position, None, what)
    for pm in rects:  # 2: a plate beside a side face
        top = pm.position[2] + pm.half_extents[2]
        for sock in lib[pm.type].sockets:
            normal = pm.rotation @ sock.normal
            if sock.name in _occupied(phenotype, pm) or abs(normal[2]) > 0.5:
                continue
            face = pm.position + pm.rotation @ sock.position
            plate = face + normal * (PLATE_GAP_M + PLATE_SIDE_M / 2)
            plate[2] = top - PLATE_THICKNESS_M / 2
            what = (
                f"on a marker plate on a small bracket beside the {sock.name.upper()} face of {names[pm.index]}, "
                "level with its top"
            )
            yield _Candidate(pm, "body", plate + _UP * PLATE_THICKNESS_M / 2, plate, what)
    for pm in rigid:  # 3: a plate over a servo's fixed half
        if pm.type != SERVO or pm.parent is None:
            continue
        out = pm.rotation @ np.array([1.0, 0.0, 0.0])  # from the parent towards the moving half
        if abs(out[2]) > 0.5:
            continue  # standing up: its moving half is above the fixed half
        x0, _, _ = (lib[pm.type].halves or {})["fixed"]
        back = pm.position + pm.rotation @ np.array([x0, 0.0, 0.0])
        plate = back + out * (PLATE_SIDE_M / 2)
        plate[2] = pm.position[2] + pm.half_extents[2] + PLATE_RAISE_M + PLATE_THICKNESS_M / 2
        what = (
            f"on a marker plate on {PLATE_RAISE_M * 1000:.0f} mm spacers over the fixed half of {names[pm.index]}, "
            "reaching out over its moving half"
        )
        yield _Candidate(pm, "fixed", plate + _UP * PLATE_THICKNESS_M / 2, plate, what)


def marker_place(phenotype: Phenotype, names: list[str], *, lift: bool = True) -> MarkerPlace | None:
    """The marker's place on the realised body (see the module; `names`: each module's name
    in the guide), or None when it has none. `lift`: measure how much higher it stands in the
    start pose (a model is built: the height is a range, none to that much higher)."""
    boxes = _boxes(phenotype)
    low = min(float(b.centre[2] - b.half[2]) for b in boxes)
    root = phenotype.modules[0]
    front = root.rotation @ np.array([1.0, 0.0, 0.0])
    for c in _candidates(phenotype, names):
        side = PLATE_SIDE_M if c.plate is not None else STICKER_SIDE_M
        footprint = Box(c.centre, np.array([side / 2, side / 2, PLATE_THICKNESS_M / 2]), (c.carrier.index, c.half))
        bottom = c.centre[2] - (PLATE_THICKNESS_M if c.plate is not None else 0.0)
        if not _free(footprint, bottom, boxes, footprint.owner):
            continue
        rot, pos = c.carrier.rotation.astype(float), c.carrier.position
        shift = root.rotation.T @ (c.centre - root.position)
        return MarkerPlace(
            module=c.carrier.index,
            half=c.half,
            centre_local=rot.T @ (c.centre - pos),
            front_local=rot.T @ front,
            up_local=rot.T @ _UP,
            plate_local=None if c.plate is None else rot.T @ (c.plate - pos),
            words=c.words,
            height_m=float(c.centre[2] - low),
            offset_m=(float(shift[0]), float(shift[1])),
            **(_height_range(phenotype, c.centre, float(c.centre[2] - low)) if lift else {}),
        )
    return None


#: How long the limp body is left to slump (s): from the start pose, every servo without torque.
LIMP_SETTLE_S = 2.0


def _height_range(phenotype: Phenotype, centre: np.ndarray, height: float) -> dict[str, float]:
    """`lift_m` and `drop_m` of a marker at `centre` (world, joints at zero) `height` above the
    floor: the start pose's lift of the root, and where the marker sits once the body has
    slumped on its limp servos (the pose a camera is checked in)."""
    limp = limp_marker_height(phenotype, centre)
    up = max(start_lift(phenotype), limp - height)
    return {"lift_m": max(0.0, up), "drop_m": max(0.0, height - limp)}


def limp_marker_height(phenotype: Phenotype, centre: np.ndarray) -> float:
    """The height (m) of the point `centre` (world, joints at zero; rigid with the root) once the
    robot, set down on the floor in its start pose (where the twin's reset and a tune's trials
    leave it), has slumped for LIMP_SETTLE_S on servos without torque (the actuators off)."""
    import mujoco

    from modbot.simulation.builder import build_model, lift_onto_floor, start_pose_qpos

    model = build_model(phenotype).model
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)
    data = mujoco.MjData(model)
    data.qpos[:] = lift_onto_floor(model, start_pose_qpos(model, phenotype)[0], 0.0)
    root = phenotype.modules[0]
    in_root = root.rotation.T.astype(float) @ (np.asarray(centre, dtype=float) - root.position)
    for _ in range(int(round(LIMP_SETTLE_S / model.opt.timestep))):
        mujoco.mj_step(model, data)
    if not np.isfinite(data.qpos).all():
        return float(data.qpos[2]) if np.isfinite(data.qpos[2]) else 0.0
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, data.qpos[3:7])
    return float(data.qpos[2] + (rot.reshape(3, 3) @ in_root)[2])


def start_lift(phenotype: Phenotype) -> float:
    """How much higher (m) the root stands on the floor in the start pose (every joint at its
    wave's t = 0 setpoint, what a play ramps to) than with every joint at zero."""
    from modbot.simulation.builder import build_model, lift_onto_floor, start_pose_qpos

    model = build_model(phenotype).model
    if not phenotype.joints:
        return 0.0
    zero = lift_onto_floor(model, model.qpos0, 0.0)
    start = lift_onto_floor(model, start_pose_qpos(model, phenotype)[0], 0.0)
    return float(start[2] - zero[2])
