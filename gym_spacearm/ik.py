"""The rotation error the scripted expert steers by.

The controller's damped-least-squares IK is compiled per world (:func:`gym_spacearm.kernels.ik_step`).
"""

from __future__ import annotations

import numpy as np


def rotation_error(current: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Rotation vector (rad, world frame) that turns frame ``current`` into ``target``.

    :param current: ``(3, 3)`` rotation matrix (columns are the frame's axes in world coordinates).
    :param target: ``(3, 3)`` rotation matrix.
    """
    rel = target @ current.T
    cos = np.clip((np.trace(rel) - 1.0) / 2.0, -1.0, 1.0)
    angle = np.arccos(cos)
    axis = np.array([rel[2, 1] - rel[1, 2], rel[0, 2] - rel[2, 0], rel[1, 0] - rel[0, 1]])
    sin = np.sin(angle)
    if sin < 1e-6:
        return 0.5 * axis
    return axis * (angle / (2.0 * sin))
