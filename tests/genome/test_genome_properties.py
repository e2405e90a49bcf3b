"""Property-based tests of the genome operators (paper §III-A): every operator keeps every
invariant, crossover conserves modules, each morphological mutation changes exactly one
thing, operators are deterministic per seed and never mutate their inputs."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import chisquare

from modbot.control.wave import PARAM_NAMES, PARAM_RANGES
from modbot.genome.io import genome_to_dict
from modbot.genome.library import MAX_DEPTH, MAX_MODULES, RECT, SERVO, sockets_of
from modbot.genome.operators import (
    ADD,
    REMOVE,
    REORIENT,
    Limits,
    crossover,
    mutate_controller,
    mutate_morphology,
    random_genome,
)
from modbot.genome.tree import Genome, ModuleNode, rect, servo

SEEDS = st.integers(min_value=0, max_value=2**63 - 1)
OPS = st.lists(st.sampled_from(["morph", "cross", "ctrl"]), min_size=1, max_size=25)
SIGMAS = st.floats(min_value=0.0, max_value=1.0)

LOW = np.array([PARAM_RANGES[n][0] for n in PARAM_NAMES])
HIGH = np.array([PARAM_RANGES[n][1] for n in PARAM_NAMES])


# ---------------------------------------------------------------- helpers


def check_invariants(genome: Genome) -> None:
    """Every invariant a genome must hold after any operator."""
    assert genome.root.type == RECT
    assert genome.size() <= MAX_MODULES
    assert genome.depth() <= MAX_DEPTH
    seen: set[int] = set()
    for path, node, depth in genome.walk():
        assert id(node) not in seen, f"node object at {path!r} appears twice in the tree"
        seen.add(id(node))
        assert depth <= MAX_DEPTH
        assert node.type in (RECT, SERVO)
        assert isinstance(node.orientation, int) and 0 <= node.orientation <= 3
        valid = sockets_of(node.type)
        # dict keys are unique by construction; each must be a socket of the parent's type
        assert set(node.children) <= set(valid), (path, list(node.children))
        assert len(node.children) == len(set(node.children))
        if node.type == SERVO:
            assert node.wave is not None and node.wave.shape == (4,)
            assert np.isfinite(node.wave).all()
            assert (node.wave >= LOW).all() and (node.wave <= HIGH).all(), node.wave
        else:
            assert node.wave is None
    assert len(seen) == genome.size()


def signature(node: ModuleNode) -> tuple:
    """What a module is, ignoring where it hangs: type, orientation, wave (exact floats)."""
    wave = None if node.wave is None else tuple(float(v) for v in node.wave)
    return (node.type, node.orientation, wave)


def flat(genome: Genome) -> dict[str, tuple]:
    """path -> signature of every node."""
    return {path: signature(node) for path, node, _ in genome.walk()}


def module_multiset(*genomes: Genome) -> Counter:
    return Counter(signature(n) for g in genomes for n in g.nodes())


def node_ids(genome: Genome) -> set[int]:
    out = {id(n) for n in genome.nodes()}
    out |= {id(n.wave) for n in genome.nodes() if n.wave is not None}
    out.add(id(genome.root.children))
    return out


def under(path: str, prefix: str) -> bool:
    return path == prefix or path.startswith(prefix + "/")


# ---------------------------------------------------------------- invariants


@settings(max_examples=150, deadline=None)
@given(seed=SEEDS, ops=OPS, sigma=SIGMAS)
def test_any_operator_sequence_keeps_invariants(seed: int, ops: list[str], sigma: float) -> None:
    rng = np.random.default_rng(seed)
    a, b = random_genome(rng), random_genome(rng)
    check_invariants(a)
    check_invariants(b)
    for op in ops:
        if op == "morph":
            a, _ = mutate_morphology(a, rng)
        elif op == "ctrl":
            a = mutate_controller(a, rng, sigma)
        else:
            a, b = crossover(a, b, rng)
            check_invariants(b)
        check_invariants(a)
        a, b = b, a


@settings(max_examples=100, deadline=None)
@given(seed=SEEDS, ops=OPS)
def test_crossover_conserves_modules_and_shares_nothing(seed: int, ops: list[str]) -> None:
    rng = np.random.default_rng(seed)
    a, b = random_genome(rng), random_genome(rng)
    for _ in ops:  # crossing the offspring again exercises deeper, swapped trees
        before = module_multiset(a, b)
        size_before = a.size() + b.size()
        ca, cb = crossover(a, b, rng)
        assert module_multiset(ca, cb) == before
        assert ca.size() + cb.size() == size_before
        check_invariants(ca)
        check_invariants(cb)
        ids = [node_ids(g) for g in (a, b, ca, cb)]
        for i in range(4):
            for k in range(i + 1, 4):
                assert not ids[i] & ids[k], "a node object is shared after crossover"
        a, b = ca, cb


def test_crossover_swaps_a_branch_when_possible() -> None:
    """Two hand-built parents with one branch each: the branches trade places."""
    a = Genome(rect(**{"+x": servo((0.5, 1.0, 0.0, 0.1), orientation=2)}))
    b = Genome(rect(**{"-y": rect(orientation=3)}))
    ca, cb = crossover(a, b, np.random.default_rng(0))
    assert flat(ca) == {"": (RECT, 0, None), "+x": (RECT, 3, None)}
    assert flat(cb) == {"": (RECT, 0, None), "-y": (SERVO, 2, (0.5, 1.0, 0.0, 0.1))}


def test_crossover_without_a_legal_pair_returns_copies() -> None:
    a = Genome(rect())  # no non-root subtree
    b = random_genome(np.random.default_rng(3))
    ca, cb = crossover(a, b, np.random.default_rng(0))
    assert genome_to_dict(ca) == genome_to_dict(a) and genome_to_dict(cb) == genome_to_dict(b)
    assert ca.root is not a.root and cb.root is not b.root


def test_crossover_respects_limits_in_a_tight_case() -> None:
    """Swapping the 13-module branch into the other parent would exceed 20: only small swaps."""
    limits = Limits()

    def big() -> ModuleNode:  # 13 modules
        return rect(**{s: rect(**{t: rect() for t in ("+x", "+y", "-x")}) for s in ("+x", "+y", "-x")})

    a = Genome(rect(**{"+x": rect(**{"+x": rect(), "+y": rect()}), "+y": big()}))  # 17
    b = Genome(rect(**{"+x": rect(**{"+x": rect()}), "-x": big()}))  # 16
    assert (a.size(), b.size()) == (17, 16)
    for seed in range(30):
        ca, cb = crossover(a, b, np.random.default_rng(seed), limits)
        assert ca.size() <= 20 and cb.size() <= 20
        check_invariants(ca)
        check_invariants(cb)


# ---------------------------------------------------------------- morphological mutation


@settings(max_examples=200, deadline=None)
@given(seed=SEEDS, steps=st.integers(min_value=0, max_value=15))
def test_each_morphological_mutation_changes_exactly_one_thing(seed: int, steps: int) -> None:
    rng = np.random.default_rng(seed)
    g = random_genome(rng)
    for _ in range(steps + 1):
        child, kind = mutate_morphology(g, rng)
        check_invariants(child)
        old, new = flat(g), flat(child)
        if kind == ADD:
            assert child.size() == g.size() + 1
            added = set(new) - set(old)
            assert len(added) == 1 and set(old) <= set(new)
            (path,) = added
            assert not child.node_at(path).children  # a fresh, childless module
            assert all(new[p] == old[p] for p in old)
        elif kind == REMOVE:
            removed = set(old) - set(new)
            assert set(new) <= set(old) and removed
            top = min(removed, key=lambda p: p.count("/"))
            assert removed == {p for p in old if under(p, top)}  # exactly one whole subtree
            assert top != ""
            assert child.size() == g.size() - g.node_at(top).size()
            assert all(new[p] == old[p] for p in new)
        else:
            assert kind == REORIENT
            assert child.size() == g.size() and set(new) == set(old)
            changed = [p for p in old if new[p] != old[p]]
            assert len(changed) == 1 and changed[0] != ""
            (p,) = changed
            assert new[p][0] == old[p][0] and new[p][2] == old[p][2]  # type and wave kept
            assert new[p][1] != old[p][1]
        g = child


def test_mutation_of_a_lone_root_can_only_add() -> None:
    for seed in range(20):
        child, kind = mutate_morphology(Genome(rect()), np.random.default_rng(seed))
        assert kind == ADD and child.size() == 2


def test_mutation_of_a_full_genome_never_adds() -> None:
    full = Genome(rect(**{s: rect(**{t: rect() for t in ("+x", "+y", "-x")}) for s in ("+x", "+y", "-x", "-y")}))
    full.root.children["+z"] = rect(**{"+x": rect(), "+y": rect()})  # 1 + 16 + 3 = 20
    assert full.size() == 20
    kinds = {mutate_morphology(full, np.random.default_rng(s))[1] for s in range(40)}
    assert kinds == {REMOVE, REORIENT}


def test_all_three_mutations_occur() -> None:
    g = random_genome(np.random.default_rng(5))
    assert 1 < g.size() < 20
    kinds = Counter(mutate_morphology(g, np.random.default_rng(s))[1] for s in range(300))
    assert set(kinds) == {ADD, REMOVE, REORIENT}
    assert min(kinds.values()) > 60  # roughly one third each


# ---------------------------------------------------------------- controller mutation


@settings(max_examples=100, deadline=None)
@given(seed=SEEDS, sigma=SIGMAS, rounds=st.integers(min_value=1, max_value=30))
def test_controller_mutation_stays_in_range_and_keeps_morphology(seed: int, sigma: float, rounds: int) -> None:
    rng = np.random.default_rng(seed)
    g = random_genome(rng)
    shape = {p: (s[0], s[1]) for p, s in flat(g).items()}
    for _ in range(rounds):
        g = mutate_controller(g, rng, sigma)
        check_invariants(g)
    assert {p: (s[0], s[1]) for p, s in flat(g).items()} == shape


def test_controller_mutation_with_sigma_zero_changes_nothing() -> None:
    g = random_genome(np.random.default_rng(11))
    assert g.counts()[1] > 0
    assert genome_to_dict(mutate_controller(g, np.random.default_rng(0), 0.0)) == genome_to_dict(g)


def test_controller_mutation_actually_perturbs() -> None:
    g = Genome(rect(**{"+x": servo((0.0, 1.0, 0.0, 0.0))}))
    child = mutate_controller(g, np.random.default_rng(0), 0.1)
    assert not np.array_equal(child.node_at("+x").wave, g.node_at("+x").wave)


def test_controller_mutation_saturates_at_large_sigma() -> None:
    """sigma = 1 on a wave at the edge of its range: bounce-back keeps everything inside."""
    g = Genome(rect(**{"+x": servo(HIGH.copy()), "-x": servo(LOW.copy())}))
    rng = np.random.default_rng(1)
    for _ in range(200):
        g = mutate_controller(g, rng, 1.0)
        check_invariants(g)


# ---------------------------------------------------------------- random genomes


def test_random_genome_sizes_cover_1_to_20_uniformly() -> None:
    n = 2000
    sizes = [random_genome(np.random.default_rng(seed)).size() for seed in range(n)]
    counts = np.bincount(sizes, minlength=MAX_MODULES + 1)
    assert counts[0] == 0 and counts[1:].min() > 0 and len(counts) == MAX_MODULES + 1
    _, p = chisquare(counts[1:])  # expected n / 20 each
    assert p > 1e-4, counts


def test_random_genomes_use_both_types_and_all_orientations() -> None:
    nodes = [n for seed in range(200) for n in random_genome(np.random.default_rng(seed)).nodes()[1:]]
    assert {n.type for n in nodes} == {RECT, SERVO}
    assert {n.orientation for n in nodes} == {0, 1, 2, 3}


@settings(max_examples=50, deadline=None)
@given(seed=SEEDS, max_modules=st.integers(1, 20), max_depth=st.integers(1, 4))
def test_random_genome_respects_custom_limits(seed: int, max_modules: int, max_depth: int) -> None:
    g = random_genome(np.random.default_rng(seed), Limits(max_modules, max_depth))
    check_invariants(g)
    assert g.size() <= max_modules and g.depth() <= max_depth


# ---------------------------------------------------------------- determinism, purity


@settings(max_examples=60, deadline=None)
@given(seed=SEEDS, sigma=SIGMAS)
def test_operators_are_deterministic_per_seed(seed: int, sigma: float) -> None:
    def run() -> list[dict]:
        rng = np.random.default_rng(seed)
        a, b = random_genome(rng), random_genome(rng)
        m, kind = mutate_morphology(a, rng)
        c = mutate_controller(b, rng, sigma)
        x, y = crossover(m, c, rng)
        return [genome_to_dict(g) for g in (a, b, m, c, x, y)] + [{"kind": kind}]

    assert run() == run()


@settings(max_examples=60, deadline=None)
@given(seed=SEEDS, sigma=SIGMAS)
def test_operators_never_mutate_their_inputs(seed: int, sigma: float) -> None:
    rng = np.random.default_rng(seed)
    a, b = random_genome(rng), random_genome(rng)
    snap_a, snap_b = genome_to_dict(a), genome_to_dict(b)
    ids_a = node_ids(a)
    mutate_morphology(a, rng)
    mutate_controller(a, rng, max(sigma, 0.05))
    crossover(a, b, rng)
    crossover(b, a, rng)
    assert genome_to_dict(a) == snap_a and genome_to_dict(b) == snap_b
    assert node_ids(a) == ids_a


@pytest.mark.parametrize("op", ["random", "morph", "ctrl", "cross"])
def test_operators_leave_global_random_state_alone(op: str) -> None:
    state = np.random.get_state()[1].copy()
    rng = np.random.default_rng(0)
    g = random_genome(rng)
    if op == "morph":
        mutate_morphology(g, rng)
    elif op == "ctrl":
        mutate_controller(g, rng, 0.3)
    elif op == "cross":
        crossover(g, random_genome(rng), rng)
    assert np.array_equal(np.random.get_state()[1], state)
