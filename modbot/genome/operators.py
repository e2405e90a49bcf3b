"""Variation operators of the paper (§III-A): random robots, morphological mutation,
branch-exchange crossover and controller mutation with bounce-back.

Every function takes an explicit numpy Generator; none touches global random state.
Operators work on copies and keep the genome within the limits: root a Rect, each socket
used once, at most MAX_MODULES modules, depth at most MAX_DEPTH, orientations 0..3, wave
parameters inside their ranges.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from modbot.control.wave import WaveParams, param_bounds
from modbot.genome.library import MAX_DEPTH, MAX_MODULES, MODULE_TYPES, RECT, SERVO, sockets_of
from modbot.genome.tree import Genome, ModuleNode

ADD, REMOVE, REORIENT = "add", "remove", "reorient"
#: What mutate_morphology reports when the limits leave no mutation possible.
NONE = "none"


@dataclass(frozen=True)
class Limits:
    """Size and depth limits of genomes (paper Table II: eta = 20, delta = 4)."""

    max_modules: int = MAX_MODULES
    max_depth: int = MAX_DEPTH


def random_module(rng: np.random.Generator) -> ModuleNode:
    """A fresh childless module of a random type and orientation (servos get a random wave)."""
    kind = MODULE_TYPES[int(rng.integers(len(MODULE_TYPES)))]
    orientation = int(rng.integers(4))
    wave = WaveParams.random(rng).as_array() if kind == SERVO else None
    return ModuleNode(kind, orientation, {}, wave)


def free_sockets(genome: Genome, limits: Limits = Limits()) -> list[tuple[str, ModuleNode, str]]:
    """(path, node, socket) of every empty socket where a child would respect the depth limit."""
    out = []
    for path, node, depth in genome.walk():
        if depth + 1 > limits.max_depth:
            continue
        for sock in sockets_of(node.type):
            if sock not in node.children:
                out.append((path, node, sock))
    return out


def _add_random_module(genome: Genome, rng: np.random.Generator, limits: Limits) -> bool:
    options = free_sockets(genome, limits)
    if not options or genome.size() >= limits.max_modules:
        return False
    _, node, sock = options[int(rng.integers(len(options)))]
    node.children[sock] = random_module(rng)
    return True


def random_genome(rng: np.random.Generator, limits: Limits = Limits()) -> Genome:
    """Random robot: size uniform in [1, max_modules], modules added at random free sockets."""
    target = int(rng.integers(1, limits.max_modules + 1))
    genome = Genome(ModuleNode(RECT))
    while genome.size() < target and _add_random_module(genome, rng, limits):
        pass
    return genome


def _non_root_paths(genome: Genome) -> list[str]:
    return [path for path, _, _ in genome.walk() if path]


def mutate_morphology(genome: Genome, rng: np.random.Generator, limits: Limits = Limits()) -> tuple[Genome, str]:
    """Apply exactly one of add / remove subtree / re-orient, chosen among those possible.

    Returns the mutated copy and the name of the mutation applied. A lone root that the
    limits forbid to grow (``max_modules`` 1 or ``max_depth`` 0) has no possible mutation:
    it comes back as an unchanged copy with :data:`NONE`, and no random number is drawn.
    """
    child = genome.copy()
    kinds = []
    if genome.size() < limits.max_modules and free_sockets(genome, limits):
        kinds.append(ADD)
    if genome.size() > 1:
        kinds += [REMOVE, REORIENT]
    if not kinds:
        return child, NONE
    kind = kinds[int(rng.integers(len(kinds)))]
    if kind == ADD:
        _add_random_module(child, rng, limits)
    else:
        paths = _non_root_paths(child)
        path = paths[int(rng.integers(len(paths)))]
        if kind == REMOVE:
            parent, sock = child.parent_of(path)
            del parent.children[sock]
        else:
            node = child.node_at(path)
            node.orientation = (node.orientation + int(rng.integers(1, 4))) % 4
    return child, kind


def _subtree_info(genome: Genome) -> list[tuple[str, int, int, int]]:
    """(path, depth, subtree size, subtree height) of every non-root node."""
    return [(p, d, n.size(), n.height()) for p, n, d in genome.walk() if p]


def crossover(a: Genome, b: Genome, rng: np.random.Generator, limits: Limits = Limits()) -> tuple[Genome, Genome]:
    """Branch exchange: swap one random non-root subtree of a with one of b.

    Among all pairs, only swaps that keep both children within the size and depth limits
    are candidates (so the limits hold and the module multiset is conserved); when no
    pair qualifies the parents are returned unchanged (as copies).
    """
    ca, cb = a.copy(), b.copy()
    info_a, info_b = _subtree_info(a), _subtree_info(b)
    size_a, size_b = a.size(), b.size()
    pairs = [
        (pa, pb)
        for pa, da, sa, ha in info_a
        for pb, db, sb, hb in info_b
        if size_a - sa + sb <= limits.max_modules
        and size_b - sb + sa <= limits.max_modules
        and da + hb <= limits.max_depth
        and db + ha <= limits.max_depth
    ]
    if not pairs:
        return ca, cb
    pa, pb = pairs[int(rng.integers(len(pairs)))]
    parent_a, sock_a = ca.parent_of(pa)
    parent_b, sock_b = cb.parent_of(pb)
    parent_a.children[sock_a], parent_b.children[sock_b] = (
        parent_b.children[sock_b],
        parent_a.children[sock_a],
    )
    return ca, cb


def bounce_back(v: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Reflect values that left [low, high] back inside (paper eq. 2).

    L(v) = low + (low - v) if v < low; high - (v - high) if v > high. A value more than
    one range outside keeps being reflected until it lands inside: that is a fold with
    period 2 (high - low), computed in closed form.
    """
    v = np.asarray(v, dtype=float)
    low = np.broadcast_to(np.asarray(low, dtype=float), v.shape)
    high = np.broadcast_to(np.asarray(high, dtype=float), v.shape)
    width = high - low
    u = np.mod(v - low, 2.0 * width)
    folded = low + np.where(u > width, 2.0 * width - u, u)
    return np.where((v >= low) & (v <= high), v, folded)


def mutate_controller(genome: Genome, rng: np.random.Generator, sigma: float) -> Genome:
    """Perturb every wave parameter with N(0, sigma * range), then bounce back into range."""
    child = genome.copy()
    low, high = param_bounds()
    scale = sigma * (high - low)
    for node in child.nodes():
        if node.wave is not None:
            node.wave = bounce_back(node.wave + rng.normal(0.0, scale), low, high)
    return child
