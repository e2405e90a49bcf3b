"""The genome of a modular robot: a tree of modules, each servo carrying its own wave.

A node's children hang on named sockets of its type; a servo node holds its joint's
(amplitude, frequency, phase, offset), so a controller travels with its module through
crossover. Paths such as "+x/-z" (socket names from the root) name a node.
"""

from __future__ import annotations

import copy
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from modbot.genome.library import RECT, SERVO, sockets_of


@dataclass
class ModuleNode:
    """One module of the genome tree."""

    type: str
    orientation: int = 0
    children: dict[str, ModuleNode] = field(default_factory=dict)
    wave: np.ndarray | None = None  # (4,) for servos, None for rects

    def __post_init__(self) -> None:
        if self.wave is not None:
            self.wave = np.asarray(self.wave, dtype=float).reshape(4)

    @property
    def movable(self) -> bool:
        return self.type == SERVO

    def size(self) -> int:
        return 1 + sum(c.size() for c in self.children.values())

    def height(self) -> int:
        """Depth of the deepest node below this one (a leaf has height 0)."""
        return 1 + max((c.height() for c in self.children.values()), default=-1)


def ordered_children(node: ModuleNode) -> list[tuple[str, ModuleNode]]:
    """Children in the socket order of the module type, whatever order they were attached in,
    so walks, realisation and servo IDs depend on the tree alone."""
    order = sockets_of(node.type)
    return sorted(node.children.items(), key=lambda item: order.index(item[0]))


@dataclass
class Genome:
    """A robot's genome: the root module (always a Rect) and everything attached to it."""

    root: ModuleNode

    def copy(self) -> Genome:
        return copy.deepcopy(self)

    def walk(self) -> Iterator[tuple[str, ModuleNode, int]]:
        """Breadth-first (path, node, depth), children in socket order."""
        queue: deque[tuple[str, ModuleNode, int]] = deque([("", self.root, 0)])
        while queue:
            path, node, depth = queue.popleft()
            yield path, node, depth
            for sock, child in ordered_children(node):
                queue.append((f"{path}/{sock}" if path else sock, child, depth + 1))

    def nodes(self) -> list[ModuleNode]:
        return [n for _, n, _ in self.walk()]

    def size(self) -> int:
        return self.root.size()

    def depth(self) -> int:
        return self.root.height()

    def node_at(self, path: str) -> ModuleNode:
        node = self.root
        for sock in filter(None, path.split("/")):
            node = node.children[sock]
        return node

    def parent_of(self, path: str) -> tuple[ModuleNode, str]:
        """The parent node of a non-root path and the socket the node hangs on."""
        parent_path, _, sock = path.rpartition("/")
        return self.node_at(parent_path), sock

    def counts(self) -> tuple[int, int]:
        """(non-movable, joint) module counts of the genotype (not the realised body)."""
        j = sum(1 for n in self.nodes() if n.movable)
        return self.size() - j, j


def rect(orientation: int = 0, **children: ModuleNode) -> ModuleNode:
    """Hand-build a Rect node; children by socket name (use `**{"+x": ...}`)."""
    return ModuleNode(RECT, orientation, dict(children))


def servo(
    wave: tuple[float, float, float, float] | np.ndarray = (0.0, 1.0, 0.0, 0.0),
    orientation: int = 0,
    **children: ModuleNode,
) -> ModuleNode:
    """Hand-build a Servo node with its wave parameters (amplitude, frequency, phase, offset)."""
    return ModuleNode(SERVO, orientation, dict(children), np.asarray(wave, dtype=float))
