"""Array helpers for the env's own checks (numpy arrays or torch tensors, :mod:`gym_spacearm.ops`),
and the smallest norm the task's arithmetic divides by."""

from __future__ import annotations

import numpy as np

from gym_spacearm.ops import namespace

#: Norms below this (N, or m for directions) count as zero when normalising.
TINY = 1e-9


def clip(x: np.ndarray, low, high) -> np.ndarray:
    """``np.clip(x, low, high)`` (the same values, NaN kept) as two ufunc calls, without its wrapper."""
    xp = namespace(x)
    return xp.minimum(xp.maximum(x, low), high)
