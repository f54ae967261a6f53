"""From the simulator's raw readings to everything observations, rewards and success need.

:class:`Readings` holds what one step reads out of MuJoCo (site and body poses, velocities, the
pad contact sensors); :func:`measure` turns it into the *frame*: the geometry modality, the tactile
features of eq. (1) and the success flags. Every array has a leading batch shape ``B``: ``()`` for
the single environment, ``(N,)`` for the N worlds of :class:`~gym_spacearm.engine.GraspEngine`,
which therefore computes exactly what N single environments would.

Units: positions in m (world frame), velocities in m/s and rad/s, forces in N.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from gym_spacearm import rewards as R
from gym_spacearm.layout import LAYOUTS, Layout
from gym_spacearm.ops import namespace
from gym_spacearm.tactile import pad_feature_pieces
from gym_spacearm.vecmath import TINY, norm, quat_axes, unit


@dataclass
class Readings:
    """One step's raw simulator readings, leading batch shape ``B``.

    :param tips: ``(B, 3, 3)`` positions of the gripper centre, left and right fingertip sites.
    :param grip_quat: ``(B, 4)`` the gripper-centre site's orientation, ``(w, x, y, z)``.
    :param obj_pos: ``(B, 3)`` the object's position (its centre).
    :param obj_quat: ``(B, 4)`` the object's orientation, ``(w, x, y, z)``.
    :param obj_vel: ``(B, 6)`` the object's velocity, ``[angular, linear]``, world frame.
    :param grip_vel: ``(B, 6)`` the gripper-centre site's velocity, ``[angular, linear]``.
    :param contact_point_vel: ``(B, P, 3)`` m/s, the linear velocity of each gripper point that can
        touch the object (``gym_spacearm.engine.CONTACT_POINT_SITES``; the centre first).
    :param gripper_forces: ``(B, 3, 3)`` N, the net force of each gripper part (left finger, right
        finger, hand) on the object.
    :param arm_qpos: ``(B, 7)`` the arm's joint positions (rad).
    :param pad_forces: ``(B, 2, 3)`` the force each pad (left, right) applies to the object.
    :param cabin_force: ``(B,)`` the arm-cabin contact sensor's reading (> 0 while touching).
    """

    tips: np.ndarray
    grip_quat: np.ndarray
    obj_pos: np.ndarray
    obj_quat: np.ndarray
    obj_vel: np.ndarray
    grip_vel: np.ndarray
    contact_point_vel: np.ndarray
    gripper_forces: np.ndarray
    arm_qpos: np.ndarray
    pad_forces: np.ndarray
    cabin_force: np.ndarray


def measure(r: Readings, object_start: np.ndarray, hold_origin: np.ndarray, side: np.ndarray,
            arm_low: np.ndarray, arm_scale: np.ndarray, cfg: R.RewardConfig,
            layouts: Mapping[str, Layout] = LAYOUTS) -> dict[str, Any]:
    """The frame: the geometry modality, tactile features and success flags of readings ``r``.

    :param r: the readings, batch shape ``B``.
    :param object_start: ``(B, 3)`` the object's position at reset.
    :param hold_origin: ``(B,)`` the object's lift-axis coordinate (m) when both pads last closed
        on it, NaN while they do not both touch it; the frame's ``hold_origin`` is its update.
    :param side: ``(B,)`` the object's side ``s_obj`` (m).
    :param arm_low: ``(7,)`` lower joint limits (rad); with ``arm_scale`` (``2 / range``, 1/rad) the
        joint positions are scaled to [-1, 1] over their range.
    :param cfg: thresholds of the success criteria.
    :param layouts: the ``geometry`` and ``tactile`` layouts the vectors are packed in.
    :return: a dict of arrays: ``geometry`` ``(B, 39)`` and ``tactile`` ``(B, 13)`` packed in their
        layouts; every layout entry by its name (``p_mid``, ``gap``, ``f_lf``, ...) and the
        positions ``p_mid``, ``p_lf``, ``p_rf``, ``p_obj``; the flags ``approached``, ``grasped``,
        ``lifted``, ``collision`` and ``out_of_workspace``; ``lift`` is the displacement along the
        lift axis since reset, ``carry`` (``h``) the displacement since both pads closed on the
        object (0 while they do not both touch it), ``grip_speed`` the gripper-centre speed (m/s),
        ``contact_speed`` the fastest contact point's speed (m/s), ``pad_force_max`` the larger pad
        force (N), ``contact_force_max`` the largest net force of a gripper part on the object (N).
    """
    tips, p_obj = r.tips, r.obj_pos
    xp = namespace(p_obj)
    batch = tuple(p_obj.shape[:-1])
    p_mid, p_lf, p_rf = tips[..., 0, :], tips[..., 1, :], tips[..., 2, :]
    closing = p_rf - p_lf
    gap = xp.sqrt((closing * closing).sum(-1))
    height = p_obj[..., R.LIFT_AXIS]
    lift = height - object_start[..., R.LIFT_AXIS]
    # The contact sensors (geom1 = pad, body2 = object, reduce="netforce") report the net
    # world-frame force that the pad exerts on the object: pushing the object into a pad gives a
    # force pointing from that pad into the object (checked in tests/test_tactile.py).
    forces = r.pad_forces
    tip_to_com = unit(p_obj[..., None, :] - tips[..., 1:, :])  # (B, 2, 3): fingertip -> object centre
    tactile = pad_feature_pieces(forces, tip_to_com, cfg.contact_force)
    n_lf, n_rf = tactile["f_lf_norm"], tactile["f_rf_norm"]
    held = (tactile["contact_lf"] > 0) & (tactile["contact_rf"] > 0)
    hold_origin = xp.where(held, xp.where(xp.isnan(hold_origin), height, hold_origin), np.nan)
    carry = xp.where(held, height - hold_origin, 0.0)
    relative = tips - p_obj[..., None, :]                         # mid, left, right relative to the object
    grip_linvel = r.grip_vel[..., 3:]
    obj_x_axis, obj_z_axis = quat_axes(r.obj_quat)
    geometry = {
        "mid_rel_obj": relative[..., 0, :], "lf_rel_obj": relative[..., 1, :], "rf_rel_obj": relative[..., 2, :],
        "approach_axis": quat_axes(r.grip_quat)[1],               # the site's z axis
        "closing_axis": closing / xp.maximum(gap, TINY)[..., None],
        "gap": gap,
        "obj_linvel": r.obj_vel[..., 3:], "obj_angvel": r.obj_vel[..., :3],
        "obj_x_axis": obj_x_axis, "obj_z_axis": obj_z_axis,
        "grip_linvel": grip_linvel,
        "carry": carry,
        "arm_qpos": (r.arm_qpos - arm_low) * arm_scale - 1.0,
    }
    # Nested flags: a grasp (the cube between the pads, pressed on two faces) is also an approach,
    # also when it holds the cube off its centre (a 6 cm cube gripped near one edge, as the trained
    # policy held it, has its centre more than 2 cm from the gripper centre).
    grasped = R.is_grasped(p_lf, p_rf, p_obj, gap, side, n_lf, n_rf, cfg)
    approached = R.is_approached(p_mid, p_obj, cfg) | grasped
    drift = p_obj - object_start
    return {
        **geometry, **tactile,
        "geometry": layouts["geometry"].pack(geometry, batch), "tactile": layouts["tactile"].pack(tactile, batch),
        "p_mid": p_mid, "p_lf": p_lf, "p_rf": p_rf, "p_obj": p_obj,
        "lift": lift, "hold_origin": hold_origin, "side": side,
        "grip_speed": xp.sqrt((grip_linvel * grip_linvel).sum(-1)),
        "contact_speed": xp.amax(norm(r.contact_point_vel), axis=-1),
        "pad_force_max": xp.maximum(n_lf, n_rf),
        "contact_force_max": xp.amax(norm(r.gripper_forces), axis=-1),
        "dir_lf": tip_to_com[..., 0, :], "dir_rf": tip_to_com[..., 1, :],
        "approached": approached,
        "grasped": grasped,
        "lifted": R.is_lifted(grasped, carry, cfg),
        "collision": xp.as_float(r.cabin_force > 0),
        "out_of_workspace": (drift * drift).sum(-1) > cfg.workspace_radius ** 2,
    }
