"""Tactile features of the paper's equation (1), as functions that broadcast over a batch.

Every function takes arrays with a trailing axis of 3 for vectors (``(..., 3)``) and returns the
leading shape ``(...)`` for scalars. Each evaluates the compiled world function the step engine
runs (:func:`gym_spacearm.kernels.tactile_pieces`), so the features have one definition.

Sign convention: ``f_i`` is the force that fingertip pad ``i`` applies **to the object**, in the
world frame (N). A pad pressing on the object from its left therefore gives a force pointing from
the pad towards the object's centre of mass, and ``cos(theta_i)`` is close to +1 in a good grasp.
"""

from __future__ import annotations

import numpy as np

#: Layout of the tactile feature vector returned by :func:`tactile_features` (13 values).
TACTILE_FEATURE_NAMES: tuple[str, ...] = (
    "f_lf_x", "f_lf_y", "f_lf_z",
    "f_rf_x", "f_rf_y", "f_rf_z",
    "f_lf_norm", "f_rf_norm",
    "symmetry",
    "cos_theta_lf", "cos_theta_rf",
    "contact_lf", "contact_rf",
)


def _kernels():
    from gym_spacearm import kernels

    return kernels


def tactile_features(
    f_lf: np.ndarray,
    f_rf: np.ndarray,
    p_lf: np.ndarray,
    p_rf: np.ndarray,
    com: np.ndarray,
    contact_threshold: float,
) -> np.ndarray:
    """The 13 tactile features, in the order of :data:`TACTILE_FEATURE_NAMES` (the default layout's):
    :func:`gym_spacearm.kernels.tactile_pieces`, the step engine's definition.

    :param f_lf: ``(..., 3)`` left pad force on the object, world frame (N).
    :param f_rf: ``(..., 3)`` right pad force on the object, world frame (N).
    :param p_lf: ``(..., 3)`` left fingertip position (m).
    :param p_rf: ``(..., 3)`` right fingertip position (m).
    :param com: ``(..., 3)`` object centre of mass (m).
    :param contact_threshold: force norm (N) at and above which a pad counts as in contact.
    :return: ``(..., 13)`` float array.
    """
    K = _kernels()
    vectors = (f_lf, f_rf, p_lf, p_rf, com)
    batch = K.batch_of(*(np.shape(v)[:-1] for v in vectors))
    out = np.empty((int(np.prod(batch, dtype=int)), len(TACTILE_FEATURE_NAMES)))
    K.tactile_rows(*(K.as_rows(v, batch, 3) for v in vectors), float(contact_threshold), out)
    return K.like_inputs(out.reshape(batch + (len(TACTILE_FEATURE_NAMES),)), *vectors)


def force_symmetry(f_lf: np.ndarray, f_rf: np.ndarray) -> np.ndarray:
    """``s = | ||f_lf|| - ||f_rf|| |`` (N): the force imbalance, 0 for a balanced grasp."""
    zero = np.zeros(3)
    features = tactile_features(f_lf, f_rf, zero, zero, zero, np.inf)
    return features[..., TACTILE_FEATURE_NAMES.index("symmetry")]


def force_alignment(force: np.ndarray, tip_pos: np.ndarray, com: np.ndarray) -> np.ndarray:
    """``cos(theta_i) = f_i/||f_i|| . (c - p_i)/||c - p_i||``, in [-1, 1]; 0 where ``f_i = 0``.

    :param force: ``(..., 3)`` force the pad applies to the object (N).
    :param tip_pos: ``(..., 3)`` fingertip position ``p_i`` (m).
    :param com: ``(..., 3)`` the object's centre of mass ``c`` (m).
    """
    features = tactile_features(force, np.zeros(3), tip_pos, tip_pos, com, np.inf)
    return features[..., TACTILE_FEATURE_NAMES.index("cos_theta_lf")]
