"""Realisation: from genome to the body that is actually built.

Modules are placed breadth-first, children in socket order, with all joints at zero. A module is not realised —
with its whole subtree — when it lies past the size or depth limit, or when its box
would intersect an already placed module or the ground (paper §III-A). The descriptors
(m, j) count the realised body.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from modbot.genome.library import MAX_DEPTH, MAX_MODULES, ModuleLibrary, load_library
from modbot.genome.tree import Genome, ModuleNode, ordered_children
from modbot.simulation.geometry import IDENTITY, box_overlap, rotation_about, rotation_aligning


@dataclass(frozen=True)
class PlacedModule:
    """A realised module: where it is (world frame, joints at zero) and where it hangs."""

    index: int
    path: str
    type: str
    parent: int | None
    socket: str | None
    depth: int
    orientation: int
    rotation: np.ndarray  # 3x3 integer, module frame -> world
    position: np.ndarray  # module origin in the world
    half_extents: np.ndarray  # world-axis half sizes of its box
    wave: np.ndarray | None

    @property
    def movable(self) -> bool:
        return self.wave is not None


@dataclass(frozen=True)
class Phenotype:
    """The realised body; `dropped` lists (path, reason) of modules that were not built."""

    modules: tuple[PlacedModule, ...]
    dropped: tuple[tuple[str, str], ...]

    @property
    def size(self) -> int:
        return len(self.modules)

    @property
    def joints(self) -> tuple[PlacedModule, ...]:
        """Servo modules in realisation order: the order of actuators and of servo IDs."""
        return tuple(m for m in self.modules if m.movable)

    @property
    def descriptors(self) -> tuple[int, int]:
        """(m, j): realised non-movable modules (root included) and joint modules."""
        j = len(self.joints)
        return self.size - j, j

    def wave_params(self) -> np.ndarray:
        """(n_joints, 4) wave parameters in joint order."""
        return np.array([m.wave for m in self.joints], dtype=float).reshape(-1, 4)


def realise(
    genome: Genome,
    library: ModuleLibrary | None = None,
    max_modules: int = MAX_MODULES,
    max_depth: int = MAX_DEPTH,
) -> Phenotype:
    """Place the genome's modules and drop those that cannot be built (see module doc)."""
    lib = library or load_library()
    placed: list[PlacedModule] = []
    dropped: list[tuple[str, str]] = []
    tol = lib.overlap_tolerance
    root_type = lib[genome.root.type]
    root_rot = rotation_about(root_type.inward, genome.root.orientation)
    root_pos = np.array([0.0, 0.0, root_type.size[2] / 2.0 + lib.spawn_clearance])
    # queue of (path, node, parent index, socket, depth, rotation, position)
    queue: deque[tuple[str, ModuleNode, int | None, str | None, int, np.ndarray, np.ndarray]] = deque(
        [("", genome.root, None, None, 0, root_rot, root_pos)]
    )
    while queue:
        path, node, parent, sock, depth, rot, pos = queue.popleft()
        mtype = lib[node.type]
        half = np.abs(rot) @ (mtype.size / 2.0)
        reason = None
        if depth > max_depth:
            reason = f"deeper than the depth limit {max_depth}"
        elif len(placed) >= max_modules:
            reason = f"past the size limit {max_modules}"
        elif pos[2] - half[2] < -tol:
            reason = "intersects the ground"
        else:
            for other in placed:
                if box_overlap(pos, half, other.position, other.half_extents, tol):
                    reason = f"intersects module {other.path or 'root'}"
                    break
        if reason is not None:
            dropped.append((path, reason))
            continue
        index = len(placed)
        placed.append(
            PlacedModule(
                index,
                path,
                node.type,
                parent,
                sock,
                depth,
                node.orientation,
                rot,
                pos,
                half,
                None if node.wave is None else node.wave.copy(),
            )
        )
        for csock, child in ordered_children(node):
            socket = mtype.socket(csock)
            ctype = lib[child.type]
            crot = (
                rot @ rotation_aligning(ctype.inward, socket.normal) @ rotation_about(ctype.inward, child.orientation)
            )
            attach = pos + rot @ socket.position
            cpos = attach - crot @ ctype.attach_point
            queue.append((f"{path}/{csock}" if path else csock, child, index, csock, depth + 1, crot, cpos))
    return Phenotype(tuple(placed), tuple(dropped))


__all__ = ["IDENTITY", "Phenotype", "PlacedModule", "realise"]
