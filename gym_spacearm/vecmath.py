"""Array helpers for the env's own checks (numpy arrays or torch tensors, :mod:`gym_spacearm.ops`),
a 3-vector cross product for the scripted expert, and the smallest norm the task's arithmetic
divides by."""

from __future__ import annotations

import numpy as np

from gym_spacearm.ops import namespace

#: Norms below this (N, or m for directions) count as zero when normalising.
TINY = 1e-9


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross(a, b)`` of two ``(3,)`` float vectors, bit for bit (each component one product
    minus another, rounded as numpy rounds them), without ``np.cross``'s axis handling: a few
    microseconds less per call, which the scripted expert makes three times a step."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def clip(x: np.ndarray, low, high) -> np.ndarray:
    """``np.clip(x, low, high)`` (the same values, NaN kept) as two ufunc calls, without its wrapper."""
    xp = namespace(x)
    return xp.minimum(xp.maximum(x, low), high)
