"""Vector helpers shared by the reward and tactile functions; they broadcast over leading axes."""

from __future__ import annotations

import numpy as np

#: Norms below this (N, or m for directions) count as zero when normalising.
TINY = 1e-9


def norm(vector: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis: ``(..., 3) -> (...)``."""
    return np.sqrt((vector * vector).sum(-1))


def unit(vector: np.ndarray) -> np.ndarray:
    """``vector / ||vector||`` along the last axis; zero where the norm is (numerically) zero."""
    return vector / np.maximum(np.sqrt((vector * vector).sum(-1, keepdims=True)), TINY)
