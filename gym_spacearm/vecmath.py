"""Vector helpers shared by the reward and tactile functions; they broadcast over leading axes and
take numpy arrays or torch tensors (:mod:`gym_spacearm.ops`)."""

from __future__ import annotations

import numpy as np

from gym_spacearm.ops import namespace

#: Norms below this (N, or m for directions) count as zero when normalising.
TINY = 1e-9


def norm(vector: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis: ``(..., 3) -> (...)``."""
    return namespace(vector).sqrt((vector * vector).sum(-1))


_NEXT, _AFTER = [1, 2, 0], [2, 0, 1]
_NEXT_INDEX, _AFTER_INDEX = np.array(_NEXT), np.array(_AFTER)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` over the last axis (3), broadcasting: ``np.cross``'s arithmetic (each component
    ``a_j b_k - a_k b_j``, so the same bits) at a fraction of its per-call cost on small batches
    (numpy's ``take`` along the last axis is the cheapest gather of the rotated components)."""
    if type(a) is np.ndarray and type(b) is np.ndarray:
        return (a.take(_NEXT_INDEX, -1) * b.take(_AFTER_INDEX, -1)
                - a.take(_AFTER_INDEX, -1) * b.take(_NEXT_INDEX, -1))
    return a[..., _NEXT] * b[..., _AFTER] - a[..., _AFTER] * b[..., _NEXT]


def clip(x: np.ndarray, low, high) -> np.ndarray:
    """``np.clip(x, low, high)`` (the same values, NaN kept) as two ufunc calls, without its wrapper."""
    xp = namespace(x)
    return xp.minimum(xp.maximum(x, low), high)


def unit(vector: np.ndarray) -> np.ndarray:
    """``vector / ||vector||`` along the last axis; zero where the norm is (numerically) zero."""
    xp = namespace(vector)
    return vector / xp.maximum(xp.sqrt((vector * vector).sum(-1, keepdims=True)), TINY)


def quat_axes(quat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The x and z axes (columns 0 and 2 of the rotation matrix) of unit quaternions ``quat``
    ``(..., 4)`` in MuJoCo's order ``(w, x, y, z)``: two ``(..., 3)`` arrays, in the frame the
    quaternion is expressed in (world for ``xquat`` and ``site_xquat``)."""
    xp = namespace(quat)
    w, x, y, z = quat[..., 0], quat[..., 1], quat[..., 2], quat[..., 3]
    x_axis = xp.stack([1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)], axis=-1)
    z_axis = xp.stack([2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)], axis=-1)
    return x_axis, z_axis


def _quat_to_matrix_map() -> np.ndarray:
    """``(16, 9)``: the rotation matrix (row-major) of a unit quaternion ``q`` as ``outer(q, q)``
    (flattened) times this; MuJoCo's ``mju_quat2Mat`` formula (``q00 + q11 - q22 - q33``, ...)."""
    entries = {0: {(0, 0): 1, (1, 1): 1, (2, 2): -1, (3, 3): -1}, 4: {(0, 0): 1, (1, 1): -1, (2, 2): 1, (3, 3): -1},
               8: {(0, 0): 1, (1, 1): -1, (2, 2): -1, (3, 3): 1},
               1: {(1, 2): 2, (0, 3): -2}, 2: {(1, 3): 2, (0, 2): 2}, 3: {(1, 2): 2, (0, 3): 2},
               5: {(2, 3): 2, (0, 1): -2}, 6: {(1, 3): 2, (0, 2): -2}, 7: {(2, 3): 2, (0, 1): 2}}
    table = np.zeros((16, 9))
    for entry, terms in entries.items():
        for (i, j), weight in terms.items():
            table[4 * i + j, entry] = weight
    return table


#: ``outer(q, q).reshape(16) @ QUAT_TO_MATRIX`` is the row-major rotation matrix of unit ``q``.
QUAT_TO_MATRIX = _quat_to_matrix_map()


def quat_to_matrix(quat: np.ndarray, table: np.ndarray = QUAT_TO_MATRIX) -> np.ndarray:
    """``(..., 3, 3)`` the rotation matrices of unit quaternions ``quat`` ``(..., 4)`` ``(w, x, y, z)``:
    one product and one matrix product, whatever the batch (few array calls for one world).
    ``table`` is :data:`QUAT_TO_MATRIX`, given as a tensor on ``quat``'s device for tensors."""
    batch = tuple(quat.shape[:-1])
    products = (quat[..., :, None] * quat[..., None, :]).reshape(batch + (16,))
    return (products @ table).reshape(batch + (3, 3))
