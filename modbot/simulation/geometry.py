"""Exact right-angle rotations: every module sits at a multiple of 90 degrees, so frames are
integer matrices and a module's world bounding box is its box (no float drift, exact tests)."""

from __future__ import annotations

import numpy as np

IDENTITY = np.eye(3, dtype=int)


def _axis(v: np.ndarray) -> np.ndarray:
    a = np.rint(np.asarray(v, dtype=float)).astype(int)
    if np.abs(a).sum() != 1:
        raise ValueError(f"expected a signed unit axis, got {v}")
    return np.asarray(a)


def _cross_matrix(k: np.ndarray) -> np.ndarray:
    return np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]], dtype=int)


def rotation_about(axis: np.ndarray, quarter_turns: int) -> np.ndarray:
    """Rotation of quarter_turns x 90 degrees about a unit axis (Rodrigues with exact sin/cos)."""
    k = _cross_matrix(_axis(axis))
    s, c = [(0, 1), (1, 0), (0, -1), (-1, 0)][quarter_turns % 4]
    rotation: np.ndarray = IDENTITY + s * k + (1 - c) * (k @ k)
    return rotation


def rotation_aligning(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit axis a onto unit axis b (a fixed choice when opposite)."""
    a, b = _axis(a), _axis(b)
    if (a == b).all():
        return IDENTITY.copy()
    if (a == -b).all():
        perp = np.roll(np.abs(a), 1)  # a basis axis perpendicular to a
        return rotation_about(perp, 2)
    return rotation_about(np.cross(a, b), 1)


def box_overlap(c1: np.ndarray, h1: np.ndarray, c2: np.ndarray, h2: np.ndarray, tol: float) -> bool:
    """True when two axis-aligned boxes share more than tol along every axis."""
    depth = (h1 + h2) - np.abs(c1 - c2)
    return bool((depth > tol).all())
