"""The task's arithmetic for one world, written once and compiled: the control law before physics,
the read-out, frame, rewards and observations after it.

Every function here is plain Python on scalars, tuples of three (vectors) and the rows of world
``i`` of the engine's arrays, decorated with numba's ``register_jitable``: a compiled caller inlines
it for its own target, so :func:`control_worlds` and :func:`frame_worlds` (CPU, a loop over the
worlds) and a GPU kernel (one thread per world) run the same definition. Called from Python on
scalars (the tests do), each function is the plain Python it reads as.

Units: positions m (world frame), velocities m/s and rad/s, forces N, angles rad, time s.

The frame of a world is one row of a float64 buffer (:data:`FRAME_FIELDS`, by name and width) and
one row of a boolean buffer (:data:`FLAG_FIELDS`); :class:`~gym_spacearm.engine.GraspEngine` hands
them out as named views (:func:`gym_spacearm.kernels.world_frame`'s keys).
"""

from __future__ import annotations

import functools
import math
from dataclasses import fields

import numba
import numpy as np
from numba.extending import register_jitable

from gym_spacearm.control import HOME_ARM_QPOS, ControlConfig
from gym_spacearm.curriculum import SUCCESS_KEYS
from gym_spacearm.rewards import LIFT_AXIS, PLANE_AXES, REWARD_TERMS, RewardConfig
from gym_spacearm.vecmath import TINY

#: The float fields of a world's frame, ``(name, width)``, in the buffer's column order.
FRAME_FIELDS: tuple[tuple[str, int], ...] = (
    ("p_mid", 3), ("p_lf", 3), ("p_rf", 3), ("p_obj", 3),
    ("mid_rel_obj", 3), ("lf_rel_obj", 3), ("rf_rel_obj", 3),
    ("approach_axis", 3), ("closing_axis", 3), ("gap", 1),
    ("obj_linvel", 3), ("obj_angvel", 3), ("obj_x_axis", 3), ("obj_z_axis", 3),
    ("grip_linvel", 3), ("carry", 1), ("arm_qpos", 7),
    ("f_lf", 3), ("f_rf", 3), ("f_lf_norm", 1), ("f_rf_norm", 1), ("symmetry", 1),
    ("cos_theta_lf", 1), ("cos_theta_rf", 1), ("contact_lf", 1), ("contact_rf", 1),
    ("lift", 1), ("hold_origin", 1), ("side", 1), ("grip_speed", 1), ("contact_speed", 1),
    ("pad_force_max", 1), ("contact_force_max", 1), ("dir_lf", 3), ("dir_rf", 3), ("collision", 1),
)
#: The boolean fields of a world's frame, in the buffer's column order.
FLAG_FIELDS: tuple[str, ...] = (*SUCCESS_KEYS, "out_of_workspace")


def _columns() -> dict[str, int]:
    start, columns = 0, {}
    for name, width in FRAME_FIELDS:
        columns[name] = start
        start += width
    return columns


#: name -> first column of the field in the float frame buffer.
FRAME_COLUMNS: dict[str, int] = _columns()
#: The float frame buffer's width.
FRAME_WIDTH = sum(width for _, width in FRAME_FIELDS)
_C = FRAME_COLUMNS
(P_MID, P_LF, P_RF, P_OBJ, MID_REL, LF_REL, RF_REL, APPROACH, CLOSING, GAP, OBJ_LINVEL, OBJ_ANGVEL, OBJ_X, OBJ_Z,
 GRIP_LINVEL, CARRY, ARM_QPOS, F_LF, F_RF, N_LF, N_RF, SYMMETRY, COS_LF, COS_RF, CONTACT_LF, CONTACT_RF, LIFT,
 HOLD_ORIGIN, SIDE, GRIP_SPEED, CONTACT_SPEED, PAD_FORCE_MAX, CONTACT_FORCE_MAX, DIR_LF, DIR_RF, COLLISION) = (
    _C[name] for name, _ in FRAME_FIELDS)
APPROACHED, GRASPED, LIFTED, OUT_OF_WORKSPACE = range(len(FLAG_FIELDS))
#: The built-in reward terms' columns (the order of :data:`gym_spacearm.rewards.REWARD_TERMS`).
(T_GEO, T_SYM, T_HOVER, T_TG, T_PL, T_SUCCESS, T_ACTION_RATE, T_COLLISION, T_CONTACT_FORCE,
 T_WORKSPACE) = range(len(REWARD_TERMS))
Z = LIFT_AXIS
PLANE_A, PLANE_B = PLANE_AXES


def config_vector(config: RewardConfig | ControlConfig) -> np.ndarray:
    """A config's fields as a float64 vector, in the dataclass's field order (the kernels' indices)."""
    return np.array([float(getattr(config, f.name)) for f in fields(config)])


def _field_index(cls) -> dict[str, int]:
    return {f.name: i for i, f in enumerate(fields(cls))}


_R, _K = _field_index(RewardConfig), _field_index(ControlConfig)
(R_GEO_MEAN_W, R_GEO_CENTRE_W, R_GEO_PLANE_W, R_GEO_MEAN_L, R_GEO_CENTRE_L, R_GEO_PLANE_L, R_SYM_LEVEL_W,
 R_SYM_LEVEL_L, R_SYM_BAND_SLOPE, R_SYM_BAND_HALF, R_HOVER_RATE, R_HOVER_OFFSET, R_HOVER_MAX_EXP, R_TG_GAP_W,
 R_TG_GAP_L, R_TG_BALANCE_L, R_TG_GAP_MARGIN, R_TG_FORCE_SCALE, R_TG_GATE, R_POSE_W, R_LIFT_W, R_LIFT_CAP,
 R_LIFT_OFFSET, R_APPROACH_DISTANCE, R_CONTACT_FORCE, R_BALANCE_TOL, R_GRASP_GAP_OFFSET, R_GRASP_GAP_TOL,
 R_LIFT_HEIGHT, R_SAFE_FORCE, R_WORKSPACE_RADIUS) = (_R[name] for name in (
    "geo_mean_weight", "geo_centre_weight", "geo_plane_weight", "geo_mean_width", "geo_centre_width",
    "geo_plane_width", "sym_level_weight", "sym_level_width", "sym_band_slope", "sym_band_half_width", "hover_rate",
    "hover_offset", "hover_max_exponent", "tactile_gap_weight", "tactile_gap_width", "tactile_balance_width",
    "tactile_gap_margin", "tactile_force_scale", "gate_symmetry_on_contact", "pose_weight", "lift_progress_weight",
    "lift_progress_cap", "lift_progress_offset", "approach_distance", "contact_force", "balance_tolerance",
    "grasp_gap_offset", "grasp_gap_tolerance", "lift_height", "safe_contact_force", "workspace_radius"))
(K_MAX_SPEED, K_MAX_ANGULAR_SPEED, K_APPROACH_RATE, K_MIN_RELATIVE_SPEED, K_MAX_JOINT_STEP, K_IK_DAMPING,
 K_POSTURE_GAIN, K_FINGER_OPENING, K_MAX_FINGER_SPEED, K_MAX_TARGET_LEAD, K_MAX_GRIPPER_LEAD) = (_K[name] for name in (
    "max_speed", "max_angular_speed", "approach_rate", "min_relative_speed", "max_joint_step", "ik_damping",
    "posture_gain", "finger_opening", "max_finger_speed", "max_target_lead", "max_gripper_lead"))
_HOME = tuple(float(q) for q in HOME_ARM_QPOS)
N_JOINTS = len(_HOME)


# ---------------------------------------------------------------------------------------- vectors
@register_jitable
def row3(a, i, k):
    """``a[i, k, 0:3]`` as a tuple."""
    return (a[i, k, 0], a[i, k, 1], a[i, k, 2])


@register_jitable
def row3_2d(a, i):
    """``a[i, 0:3]`` as a tuple."""
    return (a[i, 0], a[i, 1], a[i, 2])


@register_jitable
def col3(buffer, i, c):
    """``buffer[i, c:c + 3]`` as a tuple."""
    return (buffer[i, c], buffer[i, c + 1], buffer[i, c + 2])


@register_jitable
def put3(buffer, i, c, v):
    """``buffer[i, c:c + 3] = v``."""
    buffer[i, c] = v[0]
    buffer[i, c + 1] = v[1]
    buffer[i, c + 2] = v[2]


@register_jitable
def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@register_jitable
def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@register_jitable
def scale(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


@register_jitable
def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@register_jitable
def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@register_jitable
def norm(a):
    return math.sqrt(dot(a, a))


@register_jitable
def unit(a):
    """``a / ||a||``; zero where the norm is below :data:`~gym_spacearm.vecmath.TINY`."""
    return scale(a, 1.0 / max(norm(a), TINY))


@register_jitable
def clip(x, low, high):
    return min(max(x, low), high)


@register_jitable
def clip_norm(v, limit):
    """``v`` scaled down, where needed, to a norm of at most ``limit``."""
    return scale(v, min(1.0, limit / max(norm(v), 1e-12)))


@register_jitable
def quat_x_axis(w, x, y, z):
    """Column 0 of the rotation matrix of unit quaternion ``(w, x, y, z)``."""
    return (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y))


@register_jitable
def quat_y_axis(w, x, y, z):
    return (2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x))


@register_jitable
def quat_z_axis(w, x, y, z):
    return (2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y))


# ---------------------------------------------------------------------------------------- rewards
@register_jitable
def tanh_kernel(distance, width):
    """``1 - tanh(width * distance)``."""
    return 1.0 - math.tanh(width * distance)


@register_jitable
def geo_reward(p_mid, p_lf, p_rf, p_obj, rc):
    """Eq. (2), :func:`gym_spacearm.rewards.r_geo`."""
    rel = sub(p_mid, p_obj)
    d = norm(rel)
    d_1 = (d + norm(sub(p_lf, p_obj)) + norm(sub(p_rf, p_obj))) / 3.0
    d_3 = math.hypot(rel[PLANE_A], rel[PLANE_B])
    return (rc[R_GEO_MEAN_W] * tanh_kernel(d_1, rc[R_GEO_MEAN_L])
            + rc[R_GEO_CENTRE_W] * tanh_kernel(d, rc[R_GEO_CENTRE_L])
            + rc[R_GEO_PLANE_W] * tanh_kernel(d_3, rc[R_GEO_PLANE_L]))


@register_jitable
def sym_reward(p_mid, p_lf, p_rf, p_obj, rc):
    """Eq. (3), :func:`gym_spacearm.rewards.r_sym`."""
    level = tanh_kernel(abs(p_lf[Z] - p_rf[Z]), rc[R_SYM_LEVEL_L])
    band = max(0.0, rc[R_SYM_BAND_HALF] - abs(p_mid[Z] - p_obj[Z]))
    return rc[R_SYM_LEVEL_W] * level + rc[R_SYM_BAND_SLOPE] * band


@register_jitable
def hover_reward(p_mid, p_obj, rc):
    """Eq. (4), :func:`gym_spacearm.rewards.r_hover`."""
    dy = abs(p_mid[Z] - p_obj[Z])
    return -math.exp(min(rc[R_HOVER_RATE] * (dy - rc[R_HOVER_OFFSET]), rc[R_HOVER_MAX_EXP]))


@register_jitable
def tactile_grasp_reward(gap, side, f_lf, f_rf, dir_lf, dir_rf, contact_lf, contact_rf, rc):
    """Eq. (5), :func:`gym_spacearm.rewards.r_tactile_grasp`."""
    gap_term = rc[R_TG_GAP_W] * math.exp(-rc[R_TG_GAP_L] * abs(gap - (side + rc[R_TG_GAP_MARGIN])))
    balance = tanh_kernel(abs(norm(f_lf) - norm(f_rf)), rc[R_TG_BALANCE_L])
    if rc[R_TG_GATE] != 0.0:
        balance = balance * contact_lf * contact_rf
    push = (clip(dot(f_lf, dir_lf) / rc[R_TG_FORCE_SCALE], -1.0, 1.0)
            + clip(dot(f_rf, dir_rf) / rc[R_TG_FORCE_SCALE], -1.0, 1.0))
    return gap_term + 0.5 * (balance + push + contact_lf + contact_rf)


@register_jitable
def pose_lift_reward(approach_axis, carry, holding, rc):
    """Eq. (6), :func:`gym_spacearm.rewards.r_pose_lift`."""
    pose = -approach_axis[Z]
    h = carry / rc[R_LIFT_HEIGHT]
    progress = min(rc[R_LIFT_CAP] * (h + rc[R_LIFT_OFFSET]), rc[R_LIFT_CAP])
    return rc[R_POSE_W] * pose + rc[R_LIFT_W] * progress * holding


@register_jitable
def contact_force_reward(contact_force_max, rc):
    """:func:`gym_spacearm.rewards.contact_force_penalty`."""
    return -clip((contact_force_max - rc[R_SAFE_FORCE]) / rc[R_SAFE_FORCE], 0.0, 1.0)


@register_jitable
def action_rate_reward(action, previous_action):
    """:func:`gym_spacearm.rewards.action_rate_penalty` of one action ``(n,)`` and the one before."""
    total = 0.0
    for j in range(action.shape[0]):
        delta = action[j] - previous_action[j]
        total += delta * delta
    return -(total / action.shape[0])


@register_jitable
def tactile_pieces(f_lf, f_rf, dir_lf, dir_rf, contact_force):
    """The scalar tactile features of eq. (1) from the pad forces on the object (N) and the unit
    directions from each fingertip to the object's centre: ``(||f_lf||, ||f_rf||, symmetry,
    cos_theta_lf, cos_theta_rf, contact_lf, contact_rf)``, the contacts 1.0 at and above
    ``contact_force`` (N), else 0.0."""
    n_lf, n_rf = norm(f_lf), norm(f_rf)
    return (n_lf, n_rf, abs(n_lf - n_rf), dot(unit(f_lf), dir_lf), dot(unit(f_rf), dir_rf),
            1.0 if n_lf >= contact_force else 0.0, 1.0 if n_rf >= contact_force else 0.0)


@register_jitable
def lifted(is_grasped, carry, rc):
    """:func:`gym_spacearm.rewards.is_lifted`."""
    return is_grasped and carry >= rc[R_LIFT_HEIGHT]


@register_jitable
def approached(p_mid, p_obj, rc):
    """:func:`gym_spacearm.rewards.is_approached` (without the grasp that also counts)."""
    rel = sub(p_mid, p_obj)
    return dot(rel, rel) <= rc[R_APPROACH_DISTANCE] ** 2


@register_jitable
def between(p_lf, p_rf, p_obj, side):
    """:func:`gym_spacearm.rewards.is_between`."""
    seg = sub(p_rf, p_lf)
    rel = sub(p_obj, p_lf)
    t = dot(rel, seg) / max(dot(seg, seg), 1e-12)
    off = sub(rel, scale(seg, t))
    return t >= 0.25 and t <= 0.75 and dot(off, off) <= (side / 2.0) ** 2


@register_jitable
def grasped(p_lf, p_rf, p_obj, gap, side, n_lf, n_rf, rc):
    """:func:`gym_spacearm.rewards.is_grasped`."""
    both = n_lf >= rc[R_CONTACT_FORCE] and n_rf >= rc[R_CONTACT_FORCE]
    balanced = abs(n_lf - n_rf) / max(n_lf + n_rf, 1e-9) <= rc[R_BALANCE_TOL]
    fits = abs(gap - (side + rc[R_GRASP_GAP_OFFSET])) <= rc[R_GRASP_GAP_TOL]
    return both and balanced and fits and between(p_lf, p_rf, p_obj, side)


# ---------------------------------------------------------------------------------------- the frame
@register_jitable
def world_frame(i, site_xpos, site_xquat, xpos, xquat, xipos, cvel, subtree_com, sensordata, qpos,
                contact_sites, contact_bodies, pad_force_idx, gripper_force_idx, arm_qadr, arm_low, arm_scale,
                bodies, object_start, hold_origin, side, rc, frame, flags):
    """Read world ``i``'s outputs and write its frame: ``frame[i]`` (:data:`FRAME_FIELDS`) and
    ``flags[i]`` (:data:`FLAG_FIELDS`). ``bodies`` is ``(grip_body, grip_root, obj_body, obj_root,
    cabin_sensor_adr)``; ``hold_origin`` the committed one (it is not updated here).

    The frame: the geometry and tactile layouts' entries by name (``mid_rel_obj``, ``gap``, ``f_lf``,
    ...; :mod:`gym_spacearm.layout`), the positions ``p_mid``, ``p_lf``, ``p_rf``, ``p_obj``; the
    flags ``approached``, ``grasped``, ``lifted`` (each implying the one before) and
    ``out_of_workspace``, and ``collision`` (1 while an arm link touches the cabin); ``lift``, the
    object's displacement along the lift axis since reset, ``carry`` (``h``) its displacement since
    both pads closed on it (0 while they do not both touch it), ``hold_origin`` the lift-axis
    coordinate where they closed (NaN while they do not); ``grip_speed`` the gripper-centre speed,
    ``contact_speed`` the fastest contact point's speed (m/s); ``pad_force_max`` the larger pad
    force and ``contact_force_max`` the largest net force of a gripper part on the object (N);
    ``dir_lf``, ``dir_rf`` the unit directions from each fingertip to the object's centre; ``side``.

    The pads' contact sensors (geom1 = pad, body2 = object, ``reduce="netforce"``) report the net
    world-frame force each pad exerts on the object: pushing the object into a pad gives a force
    pointing from that pad into the object (checked in ``tests/test_tactile.py``)."""
    grip_body, grip_root, obj_body, obj_root, cabin = bodies[0], bodies[1], bodies[2], bodies[3], bodies[4]
    p_mid = row3(site_xpos, i, contact_sites[0])
    p_lf = row3(site_xpos, i, contact_sites[1])
    p_rf = row3(site_xpos, i, contact_sites[2])
    p_obj = row3(xpos, i, obj_body)
    closing = sub(p_rf, p_lf)
    gap = norm(closing)
    height = p_obj[Z]
    s = side[i]
    # velocities: mj_objectVelocity's arithmetic (world frame, [angular, linear])
    com_grip = row3(subtree_com, i, grip_root)
    com_obj = row3(subtree_com, i, obj_root)
    w_obj = row3(cvel, i, obj_body)
    v_obj = sub((cvel[i, obj_body, 3], cvel[i, obj_body, 4], cvel[i, obj_body, 5]),
                cross(sub(row3(xipos, i, obj_body), com_obj), w_obj))
    w_grip = row3(cvel, i, grip_body)
    v_grip = sub((cvel[i, grip_body, 3], cvel[i, grip_body, 4], cvel[i, grip_body, 5]),
                 cross(sub(p_mid, com_grip), w_grip))
    contact_speed = 0.0
    for p in range(contact_sites.shape[0]):
        b = contact_bodies[p]
        w = row3(cvel, i, b)
        v = sub((cvel[i, b, 3], cvel[i, b, 4], cvel[i, b, 5]), cross(sub(row3(site_xpos, i, contact_sites[p]), com_grip), w))
        contact_speed = max(contact_speed, norm(v))
    contact_force_max = 0.0
    for k in range(gripper_force_idx.shape[0]):
        f = (sensordata[i, gripper_force_idx[k, 0]], sensordata[i, gripper_force_idx[k, 1]],
             sensordata[i, gripper_force_idx[k, 2]])
        contact_force_max = max(contact_force_max, norm(f))
    # tactile features of eq. (1)
    f_lf = (sensordata[i, pad_force_idx[0, 0]], sensordata[i, pad_force_idx[0, 1]], sensordata[i, pad_force_idx[0, 2]])
    f_rf = (sensordata[i, pad_force_idx[1, 0]], sensordata[i, pad_force_idx[1, 1]], sensordata[i, pad_force_idx[1, 2]])
    dir_lf = unit(sub(p_obj, p_lf))
    dir_rf = unit(sub(p_obj, p_rf))
    n_lf, n_rf, symmetry, cos_lf, cos_rf, contact_lf, contact_rf = tactile_pieces(f_lf, f_rf, dir_lf, dir_rf,
                                                                                  rc[R_CONTACT_FORCE])
    held = contact_lf > 0.0 and contact_rf > 0.0
    origin = hold_origin[i]
    if held:
        if math.isnan(origin):
            origin = height
        carry = height - origin
    else:
        origin = math.nan
        carry = 0.0
    grip_quat = (site_xquat[i, contact_sites[0], 0], site_xquat[i, contact_sites[0], 1],
                 site_xquat[i, contact_sites[0], 2], site_xquat[i, contact_sites[0], 3])
    obj_quat = (xquat[i, obj_body, 0], xquat[i, obj_body, 1], xquat[i, obj_body, 2], xquat[i, obj_body, 3])
    put3(frame, i, P_MID, p_mid)
    put3(frame, i, P_LF, p_lf)
    put3(frame, i, P_RF, p_rf)
    put3(frame, i, P_OBJ, p_obj)
    put3(frame, i, MID_REL, sub(p_mid, p_obj))
    put3(frame, i, LF_REL, sub(p_lf, p_obj))
    put3(frame, i, RF_REL, sub(p_rf, p_obj))
    put3(frame, i, APPROACH, quat_z_axis(grip_quat[0], grip_quat[1], grip_quat[2], grip_quat[3]))
    put3(frame, i, CLOSING, scale(closing, 1.0 / max(gap, TINY)))
    frame[i, GAP] = gap
    put3(frame, i, OBJ_LINVEL, v_obj)
    put3(frame, i, OBJ_ANGVEL, w_obj)
    put3(frame, i, OBJ_X, quat_x_axis(obj_quat[0], obj_quat[1], obj_quat[2], obj_quat[3]))
    put3(frame, i, OBJ_Z, quat_z_axis(obj_quat[0], obj_quat[1], obj_quat[2], obj_quat[3]))
    put3(frame, i, GRIP_LINVEL, v_grip)
    frame[i, CARRY] = carry
    for j in range(arm_qadr.shape[0]):
        frame[i, ARM_QPOS + j] = (qpos[i, arm_qadr[j]] - arm_low[j]) * arm_scale[j] - 1.0
    put3(frame, i, F_LF, f_lf)
    put3(frame, i, F_RF, f_rf)
    frame[i, N_LF] = n_lf
    frame[i, N_RF] = n_rf
    frame[i, SYMMETRY] = symmetry
    frame[i, COS_LF] = cos_lf
    frame[i, COS_RF] = cos_rf
    frame[i, CONTACT_LF] = contact_lf
    frame[i, CONTACT_RF] = contact_rf
    frame[i, LIFT] = height - object_start[i, Z]
    frame[i, HOLD_ORIGIN] = origin
    frame[i, SIDE] = s
    frame[i, GRIP_SPEED] = norm(v_grip)
    frame[i, CONTACT_SPEED] = contact_speed
    frame[i, PAD_FORCE_MAX] = max(n_lf, n_rf)
    frame[i, CONTACT_FORCE_MAX] = contact_force_max
    put3(frame, i, DIR_LF, dir_lf)
    put3(frame, i, DIR_RF, dir_rf)
    frame[i, COLLISION] = 1.0 if sensordata[i, cabin] > 0.0 else 0.0
    is_grasped = grasped(p_lf, p_rf, p_obj, gap, s, n_lf, n_rf, rc)
    drift = sub(p_obj, row3_2d(object_start, i))
    flags[i, GRASPED] = is_grasped
    flags[i, APPROACHED] = approached(p_mid, p_obj, rc) or is_grasped
    flags[i, LIFTED] = lifted(is_grasped, carry, rc)
    flags[i, OUT_OF_WORKSPACE] = dot(drift, drift) > rc[R_WORKSPACE_RADIUS] ** 2


@register_jitable
def world_rewards(i, frame, flags, stage, success_index, actions, previous_action, rc, raw):
    """World ``i``'s built-in reward terms, unweighted, into ``raw[i]`` (the order of
    :data:`gym_spacearm.rewards.REWARD_TERMS`); returns the stage's success flag."""
    p_mid, p_lf = col3(frame, i, P_MID), col3(frame, i, P_LF)
    p_rf, p_obj = col3(frame, i, P_RF), col3(frame, i, P_OBJ)
    contact_lf, contact_rf = frame[i, CONTACT_LF], frame[i, CONTACT_RF]
    success = flags[i, success_index[stage[i] - 1]]
    raw[i, T_GEO] = geo_reward(p_mid, p_lf, p_rf, p_obj, rc)
    raw[i, T_SYM] = sym_reward(p_mid, p_lf, p_rf, p_obj, rc)
    raw[i, T_HOVER] = hover_reward(p_mid, p_obj, rc)
    raw[i, T_TG] = tactile_grasp_reward(frame[i, GAP], frame[i, SIDE], col3(frame, i, F_LF), col3(frame, i, F_RF),
                                        col3(frame, i, DIR_LF), col3(frame, i, DIR_RF), contact_lf, contact_rf, rc)
    raw[i, T_PL] = pose_lift_reward(col3(frame, i, APPROACH), frame[i, CARRY], contact_lf * contact_rf, rc)
    raw[i, T_SUCCESS] = 1.0 if success else 0.0
    raw[i, T_ACTION_RATE] = action_rate_reward(actions[i], previous_action[i])
    raw[i, T_COLLISION] = -frame[i, COLLISION]
    raw[i, T_CONTACT_FORCE] = contact_force_reward(frame[i, CONTACT_FORCE_MAX], rc)
    raw[i, T_WORKSPACE] = -1.0 if flags[i, OUT_OF_WORKSPACE] else 0.0
    return success


# ---------------------------------------------------------------------------------------- control
@register_jitable
def hand_motion(jac, dq, offset):
    """The displacement (m) of a point at ``offset`` from the gripper centre, rigid with the hand,
    for joint displacements ``dq`` (7): ``J_p dq + (J_r dq) x offset`` (``jac`` ``(6, 7)``)."""
    c0 = c1 = c2 = r0 = r1 = r2 = 0.0
    for j in range(N_JOINTS):
        c0 += jac[0, j] * dq[j]
        c1 += jac[1, j] * dq[j]
        c2 += jac[2, j] * dq[j]
        r0 += jac[3, j] * dq[j]
        r1 += jac[4, j] * dq[j]
        r2 += jac[5, j] * dq[j]
    return add((c0, c1, c2), cross((r0, r1, r2), offset))


@register_jitable
def world_jacobian(i, site_xpos, cdof, subtree_com, arm_dadr, site, root, jac):
    """World ``i``'s Jacobian of ``site`` over the arm joints into ``jac`` ``(6, 7)`` (translation rows
    first), from the last forward pass: ``mj_jacSite``'s arithmetic."""
    offset = sub(row3(site_xpos, i, site), row3(subtree_com, i, root))
    for j in range(N_JOINTS):
        d = arm_dadr[j]
        rot = (cdof[i, d, 0], cdof[i, d, 1], cdof[i, d, 2])
        lin = add((cdof[i, d, 3], cdof[i, d, 4], cdof[i, d, 5]), cross(rot, offset))
        for r in range(3):
            jac[r, j] = lin[r]
            jac[3 + r, j] = rot[r]


@register_jitable
def separation_limit(velocity, target_offset, target_velocity, kc):
    """:func:`gym_spacearm.control.separation_speed_limit`."""
    allowed = max(kc[K_APPROACH_RATE] * norm(target_offset), kc[K_MIN_RELATIVE_SPEED])
    return add(target_velocity, clip_norm(sub(velocity, target_velocity), allowed))


@register_jitable
def world_fingers(i, actions, qvel, ctrl, finger_act, finger_dadr, kc, dt):
    """World ``i``'s finger servo targets, slew-limited towards the opening its action asks for
    (:func:`gym_spacearm.control.finger_servo_targets`), written into ``ctrl[i]``; returns how far
    each finger (left, right) may move this step (m): the commanded step or its current speed's."""
    wanted = (1.0 + min(actions[i, actions.shape[1] - 1], 0.0)) * kc[K_FINGER_OPENING]
    finger_step = kc[K_MAX_FINGER_SPEED] * dt
    now_left, now_right = ctrl[i, finger_act[0]], ctrl[i, finger_act[1]]
    left = now_left + clip(wanted - now_left, -finger_step, finger_step)
    right = now_right + clip(wanted - now_right, -finger_step, finger_step)
    ctrl[i, finger_act[0]] = left
    ctrl[i, finger_act[1]] = right
    return (max(abs(left - now_left), abs(qvel[i, finger_dadr[0]]) * dt),
            max(abs(right - now_right), abs(qvel[i, finger_dadr[1]]) * dt))


@register_jitable
def ik_step(i, actions, qpos, arm_qadr, jac, to, tv, kc, dt, work, dq):
    """World ``i``'s joint displacement (rad) for its ``ee_delta`` action, into ``dq``: the gripper
    twist under the speed limit and speed and separation monitoring, through damped least squares
    with the null-space pull towards the home posture (:func:`gym_spacearm.ik.damped_least_squares`)."""
    v = clip_norm(scale((actions[i, 0], actions[i, 1], actions[i, 2]), kc[K_MAX_SPEED]), kc[K_MAX_SPEED])
    v = clip_norm(separation_limit(v, to, tv, kc), kc[K_MAX_SPEED])
    turn = kc[K_MAX_ANGULAR_SPEED] * dt
    w = clip_norm(scale((actions[i, 3], actions[i, 4], actions[i, 5]), turn), turn)
    twist = (v[0] * dt, v[1] * dt, v[2] * dt, w[0], w[1], w[2])
    # (J J^T + lambda^2 I) x = [twist, J (q_home - q)]
    damping2 = kc[K_IK_DAMPING] * kc[K_IK_DAMPING]
    for r in range(6):
        for c in range(r + 1):
            s = 0.0
            for j in range(N_JOINTS):
                s += jac[r, j] * jac[c, j]
            work[r, c] = s
            work[c, r] = s
        work[r, r] += damping2
        pose = 0.0
        for j in range(N_JOINTS):
            pose += jac[r, j] * (_HOME[j] - qpos[i, arm_qadr[j]])
        work[r, 6] = twist[r]
        work[r, 7] = pose
    solve_spd_augmented(work)
    gain = kc[K_POSTURE_GAIN]
    for j in range(N_JOINTS):
        a = b = 0.0
        for r in range(6):
            a += jac[r, j] * work[r, 6]
            b += jac[r, j] * work[r, 7]
        dq[j] = a + gain * ((_HOME[j] - qpos[i, arm_qadr[j]]) - b)


@register_jitable
def speed_limit(jac, dq, offsets, slide, step):
    """The largest ``s`` in [0, 1] with every contact point's motion ``s ||J dq at it|| + slide`` at
    most ``step`` (m) (:func:`gym_spacearm.control.speed_limit_scale`)."""
    s = 1.0
    for p in range(offsets.shape[0]):
        room = max(step - slide[p], 0.0)
        motion = norm(hand_motion(jac, dq, (offsets[p, 0], offsets[p, 1], offsets[p, 2])))
        s = min(s, min(1.0, room / max(motion, 1e-12)))
    return s


@register_jitable
def world_control(i, actions, qpos, qvel, ctrl, site_xpos, cdof, subtree_com, target_offset, target_velocity,
                  arm_qadr, arm_dadr, arm_act, arm_range, finger_act, finger_dadr, finger_points, contact_sites,
                  grip_root, kc, dt, joint_mode, jac, work, dq, lead, offsets, slide):
    """World ``i``'s servo targets for its action, written into ``ctrl[i]``: the control law of
    :func:`gym_spacearm.control.joint_targets` and :func:`gym_spacearm.control.finger_servo_targets`
    on the last forward pass. ``jac`` ``(6, 7)``, ``work`` ``(6, 8)``, ``dq`` / ``lead`` ``(7,)``,
    ``offsets`` ``(P, 3)`` and ``slide`` ``(P,)`` are this world's scratch."""
    m_left, m_right = world_fingers(i, actions, qvel, ctrl, finger_act, finger_dadr, kc, dt)
    centre = row3(site_xpos, i, contact_sites[0])
    for p in range(contact_sites.shape[0]):
        point = row3(site_xpos, i, contact_sites[p])
        for k in range(3):
            offsets[p, k] = point[k] - centre[k]
        slide[p] = m_left * finger_points[0, p] + m_right * finger_points[1, p]
    world_jacobian(i, site_xpos, cdof, subtree_com, arm_dadr, contact_sites[0], grip_root, jac)
    to, tv = row3_2d(target_offset, i), row3_2d(target_velocity, i)
    if joint_mode:
        for j in range(N_JOINTS):
            dq[j] = actions[i, j] * kc[K_MAX_JOINT_STEP]
    else:
        ik_step(i, actions, qpos, arm_qadr, jac, to, tv, kc, dt, work, dq)
    for j in range(N_JOINTS):
        q = qpos[i, arm_qadr[j]]
        dq[j] = clip(q + dq[j], arm_range[j, 0], arm_range[j, 1]) - q
    # every contact point moves at most max_speed * dt (a joint at its limit does not move)
    s = speed_limit(jac, dq, offsets, slide, kc[K_MAX_SPEED] * dt)
    if joint_mode:
        wanted = scale(hand_motion(jac, dq, (0.0, 0.0, 0.0)), s / dt)
        s = s * min(1.0, norm(separation_limit(wanted, to, tv, kc)) / max(norm(wanted), 1e-12))
    # the targets integrate the deltas, bounded to a lead over the measured joints, and the lead
    # moves every point of the gripper at most max_gripper_lead
    for j in range(N_JOINTS):
        q = qpos[i, arm_qadr[j]]
        lead[j] = clip(clip(ctrl[i, arm_act[j]] + dq[j] * s, arm_range[j, 0], arm_range[j, 1]) - q,
                       -kc[K_MAX_TARGET_LEAD], kc[K_MAX_TARGET_LEAD])
    ahead = 0.0
    for p in range(contact_sites.shape[0]):
        ahead = max(ahead, norm(hand_motion(jac, lead, (offsets[p, 0], offsets[p, 1], offsets[p, 2]))))
    shrink = min(1.0, kc[K_MAX_GRIPPER_LEAD] / max(ahead, 1e-12))
    for j in range(N_JOINTS):
        ctrl[i, arm_act[j]] = clip(qpos[i, arm_qadr[j]] + lead[j] * shrink, arm_range[j, 0], arm_range[j, 1])


@register_jitable
def solve_spd_augmented(work):
    """Solve the 6x6 SPD system ``work[:, :6]`` for the two right-hand sides ``work[:, 6:8]``, in place."""
    for j in range(6):
        s = work[j, j]
        for k in range(j):
            s -= work[j, k] * work[j, k]
        d = math.sqrt(s)
        work[j, j] = d
        for r in range(j + 1, 6):
            s = work[r, j]
            for k in range(j):
                s -= work[r, k] * work[j, k]
            work[r, j] = s / d
    for c in range(6, 8):
        for r in range(6):
            s = work[r, c]
            for k in range(r):
                s -= work[r, k] * work[k, c]
            work[r, c] = s / work[r, r]
        for r in range(5, -1, -1):
            s = work[r, c]
            for k in range(r + 1, 6):
                s -= work[k, r] * work[k, c]
            work[r, c] = s / work[r, r]


@register_jitable
def world_air(i, xiquat, obj_body, angular, linear, stokes, drag, air_wrench, xfrc_applied):
    """Replace the air's last wrench on world ``i``'s object by the one at ``angular``, ``linear``
    (the last frame's velocities, world frame): :func:`gym_spacearm.cabin_air.object_air_wrench`."""
    w, x, y, z = xiquat[i, obj_body, 0], xiquat[i, obj_body, 1], xiquat[i, obj_body, 2], xiquat[i, obj_body, 3]
    ax, ay, az = quat_x_axis(w, x, y, z), quat_y_axis(w, x, y, z), quat_z_axis(w, x, y, z)   # body axes, world
    # the velocities in the inertial frame (R^T v), the wrench there, and back (R u)
    lin = (dot(ax, linear), dot(ay, linear), dot(az, linear))
    ang = (dot(ax, angular), dot(ay, angular), dot(az, angular))
    force = (-(stokes[i, 0, 0] * lin[0]) - drag[i, 0, 0] * abs(lin[0]) * lin[0],
             -(stokes[i, 0, 0] * lin[1]) - drag[i, 0, 1] * abs(lin[1]) * lin[1],
             -(stokes[i, 0, 0] * lin[2]) - drag[i, 0, 2] * abs(lin[2]) * lin[2])
    torque = (-(stokes[i, 1, 0] * ang[0]) - drag[i, 1, 0] * abs(ang[0]) * ang[0],
              -(stokes[i, 1, 0] * ang[1]) - drag[i, 1, 1] * abs(ang[1]) * ang[1],
              -(stokes[i, 1, 0] * ang[2]) - drag[i, 1, 2] * abs(ang[2]) * ang[2])
    world_force = add(add(scale(ax, force[0]), scale(ay, force[1])), scale(az, force[2]))
    world_torque = add(add(scale(ax, torque[0]), scale(ay, torque[1])), scale(az, torque[2]))
    for k in range(3):
        xfrc_applied[i, obj_body, k] += world_force[k] - air_wrench[i, k]
        xfrc_applied[i, obj_body, 3 + k] += world_torque[k] - air_wrench[i, 3 + k]
        air_wrench[i, k] = world_force[k]
        air_wrench[i, 3 + k] = world_torque[k]



@register_jitable
def world_commit(i, frame, hold_origin, target_offset, target_velocity, peaks, geo_obs, geo_cols, geo_low, geo_high,
                 tac_obs, tac_cols, tac_low, tac_high):
    """Carry world ``i``'s frame row into its episode state and its geometry and tactile observations
    (each slot the frame column ``*_cols[k]``, clipped to ``[*_low[k], *_high[k]]``)."""
    hold_origin[i] = frame[i, HOLD_ORIGIN]
    for k in range(3):
        target_offset[i, k] = frame[i, P_OBJ + k] - frame[i, P_MID + k]
        target_velocity[i, k] = frame[i, OBJ_LINVEL + k]
    peaks[i, 0] = max(peaks[i, 0], frame[i, CONTACT_SPEED])
    peaks[i, 1] = max(peaks[i, 1], frame[i, PAD_FORCE_MAX])
    peaks[i, 2] = max(peaks[i, 2], frame[i, CONTACT_FORCE_MAX])
    for k in range(geo_cols.shape[0]):
        geo_obs[i, k] = min(max(frame[i, geo_cols[k]], geo_low[k]), geo_high[k])
    for k in range(tac_cols.shape[0]):
        tac_obs[i, k] = min(max(frame[i, tac_cols[k]], tac_low[k]), tac_high[k])


# ---------------------------------------------------------------------------------------- CPU launchers
@numba.njit(cache=True, nogil=True)
def control_worlds(actions, qpos, qvel, ctrl, site_xpos, cdof, subtree_com, xiquat, xfrc_applied, target_offset,
                   target_velocity, frame, air_stokes, air_drag, air_wrench, arm_qadr, arm_dadr, arm_act, arm_range,
                   finger_act, finger_dadr, finger_points, contact_sites, grip_root, obj_body, kc, dt, joint_mode,
                   apply_control, apply_air):
    """Every world's control law (:func:`world_control`) with ``apply_control``, and the cabin air
    on its object at the last frame's velocities (:func:`world_air`) with ``apply_air``."""
    jac, work = np.empty((6, N_JOINTS)), np.empty((6, 8))
    dq, lead = np.empty(N_JOINTS), np.empty(N_JOINTS)
    offsets, slide = np.empty((contact_sites.shape[0], 3)), np.empty(contact_sites.shape[0])
    for i in range(actions.shape[0]):
        if apply_control:
            world_control(i, actions, qpos, qvel, ctrl, site_xpos, cdof, subtree_com, target_offset,
                          target_velocity, arm_qadr, arm_dadr, arm_act, arm_range, finger_act, finger_dadr,
                          finger_points, contact_sites, grip_root, kc, dt, joint_mode, jac, work, dq, lead, offsets,
                          slide)
        if apply_air:
            world_air(i, xiquat, obj_body, col3(frame, i, OBJ_ANGVEL), col3(frame, i, OBJ_LINVEL), air_stokes,
                      air_drag, air_wrench, xfrc_applied)


@numba.njit(cache=True, nogil=True)
def observe_worlds(worlds, commit, site_xpos, site_xquat, xpos, xquat, xipos, cvel, subtree_com, sensordata, qpos,
                   contact_sites, contact_bodies, pad_force_idx, gripper_force_idx, arm_qadr, arm_low, arm_scale,
                   bodies, object_start, hold_origin, side, rc, frame, flags, target_offset, target_velocity, peaks,
                   geo_obs, geo_cols, geo_low, geo_high, tac_obs, tac_cols, tac_low, tac_high):
    """The frames of the worlds where ``worlds`` is true; with ``commit``, carried into their state
    and observations (a reset's: :func:`world_frame`, :func:`world_commit`)."""
    for i in range(worlds.shape[0]):
        if worlds[i]:
            world_frame(i, site_xpos, site_xquat, xpos, xquat, xipos, cvel, subtree_com, sensordata, qpos,
                        contact_sites, contact_bodies, pad_force_idx, gripper_force_idx, arm_qadr, arm_low, arm_scale,
                        bodies, object_start, hold_origin, side, rc, frame, flags)
            if commit:
                world_commit(i, frame, hold_origin, target_offset, target_velocity, peaks, geo_obs, geo_cols,
                             geo_low, geo_high, tac_obs, tac_cols, tac_low, tac_high)


#: A step's results per world, after the ``2 * n_terms`` raw and weighted terms of its float block:
#: the reward, lift (m), carry (m) and the episode's peak contact speed (m/s), pad force and contact
#: force (N); and the columns of its boolean block: the three success flags, terminated, success so
#: far, diverged.
STEP_FLOATS: tuple[str, ...] = ("reward", "lift", "carry", "peak_contact_speed", "peak_pad_force",
                                "peak_contact_force")
STEP_BITS: tuple[str, ...] = ("approached", "grasped", "lifted", "terminated", "is_success", "diverged")
O_REWARD, O_LIFT, O_CARRY, O_PEAKS = 0, 1, 2, 3
B_TERMINATED, B_SUCCESS, B_DIVERGED = 3, 4, 5


@register_jitable
def world_diverged(i, warnings, divergence_ids, qpos, qvel):
    """Whether world ``i``'s last step raised one of ``divergence_ids``' warnings or left a
    non-finite state."""
    for k in range(divergence_ids.shape[0]):
        if warnings[i, divergence_ids[k]] != 0:
            return True
    total = 0.0
    for k in range(qpos.shape[1]):
        total += qpos[i, k]
    for k in range(qvel.shape[1]):
        total += qvel[i, k]
    return not math.isfinite(total)


@register_jitable
def world_score(i, builtin, term_columns, weights, stage, out):
    """World ``i``'s raw and weighted step terms and their sum (in the terms' order), into ``out[i]``."""
    n_terms = term_columns.shape[0]
    total = 0.0
    for t in range(n_terms):
        value = builtin[i, term_columns[t]]
        out[i, t] = value
        out[i, n_terms + t] = value * weights[stage[i] - 1, t]
        total += out[i, n_terms + t]
    out[i, 2 * n_terms + O_REWARD] = total


@register_jitable
def world_settle(i, warnings, divergence_ids, qpos, qvel, actions, previous_action, stage, success_index, weights,
                 term_columns, site_xpos, site_xquat, xpos, xquat, xipos, cvel, subtree_com, sensordata,
                 contact_sites, contact_bodies, pad_force_idx, gripper_force_idx, arm_qadr, arm_low, arm_scale,
                 bodies, object_start, hold_origin, side, rc, frame, flags, target_offset, target_velocity, peaks,
                 geo_obs, geo_cols, geo_low, geo_high, tac_obs, tac_cols, tac_low, tac_high, builtin,
                 success_latched, score_terms, out, bits):
    """After physics, world ``i``: its divergence check, frame, built-in reward terms (``builtin``),
    success, the commit of its state and observations, and its results: ``out[i]`` (raw terms,
    weighted terms, then :data:`STEP_FLOATS`) and ``bits[i]`` (:data:`STEP_BITS`).
    ``term_columns[t]`` is the built-in column of the step's term ``t``; with ``score_terms`` false
    (a user's term among them) the caller fills the terms and the reward. A diverged world scores
    nothing and keeps its last frame and observation. Returns whether it diverged."""
    base = 2 * term_columns.shape[0]
    diverged = world_diverged(i, warnings, divergence_ids, qpos, qvel)
    success = False
    if diverged:
        for t in range(base + O_PEAKS):
            out[i, t] = 0.0
        for t in range(builtin.shape[1]):
            builtin[i, t] = 0.0
        for k in range(B_SUCCESS):
            bits[i, k] = False
    else:
        world_frame(i, site_xpos, site_xquat, xpos, xquat, xipos, cvel, subtree_com, sensordata, qpos,
                    contact_sites, contact_bodies, pad_force_idx, gripper_force_idx, arm_qadr, arm_low, arm_scale,
                    bodies, object_start, hold_origin, side, rc, frame, flags)
        success = world_rewards(i, frame, flags, stage, success_index, actions, previous_action, rc, builtin)
        if score_terms:
            world_score(i, builtin, term_columns, weights, stage, out)
        world_commit(i, frame, hold_origin, target_offset, target_velocity, peaks, geo_obs, geo_cols, geo_low,
                     geo_high, tac_obs, tac_cols, tac_low, tac_high)
        for k in range(3):
            bits[i, k] = flags[i, k]
        bits[i, B_TERMINATED] = flags[i, OUT_OF_WORKSPACE]
        out[i, base + O_LIFT] = frame[i, LIFT]
        out[i, base + O_CARRY] = frame[i, CARRY]
    success_latched[i] = success_latched[i] or success
    bits[i, B_SUCCESS] = success_latched[i] and not diverged
    bits[i, B_DIVERGED] = diverged
    for k in range(3):
        out[i, base + O_PEAKS + k] = peaks[i, k]
    for k in range(actions.shape[1]):
        previous_action[i, k] = actions[i, k]
    return diverged


@numba.njit(cache=True, nogil=True)
def settle_worlds(warnings, divergence_ids, qpos, qvel, actions, previous_action, stage, success_index, weights,
                  term_columns, site_xpos, site_xquat, xpos, xquat, xipos, cvel, subtree_com, sensordata,
                  contact_sites, contact_bodies, pad_force_idx, gripper_force_idx, arm_qadr, arm_low, arm_scale,
                  bodies, object_start, hold_origin, side, rc, frame, flags, target_offset, target_velocity, peaks,
                  geo_obs, geo_cols, geo_low, geo_high, tac_obs, tac_cols, tac_low, tac_high, builtin,
                  success_latched, score_terms, out, bits):
    """:func:`world_settle` for every world; returns how many diverged."""
    n_diverged = 0
    for i in range(qpos.shape[0]):
        n_diverged += world_settle(
            i, warnings, divergence_ids, qpos, qvel, actions, previous_action, stage, success_index, weights,
            term_columns, site_xpos, site_xquat, xpos, xquat, xipos, cvel, subtree_com, sensordata, contact_sites,
            contact_bodies, pad_force_idx, gripper_force_idx, arm_qadr, arm_low, arm_scale, bodies, object_start,
            hold_origin, side, rc, frame, flags, target_offset, target_velocity, peaks, geo_obs, geo_cols, geo_low,
            geo_high, tac_obs, tac_cols, tac_low, tac_high, builtin, success_latched, score_terms, out, bits)
    return n_diverged


@numba.njit(cache=True, nogil=True)
def jacobian_worlds(site_xpos, cdof, subtree_com, arm_dadr, site, root, out):
    """Every world's Jacobian of ``site`` (:func:`world_jacobian`) into ``out`` ``(N, 6, 7)``."""
    for i in range(out.shape[0]):
        world_jacobian(i, site_xpos, cdof, subtree_com, arm_dadr, site, root, out[i])


@numba.njit(cache=True, nogil=True)
def clip_actions(actions, out):
    """``out = clip(actions, -1, 1)`` (same shape); False, with ``out`` unspecified, where an action
    is not finite."""
    flat, target = actions.reshape(-1), out.reshape(-1)
    for k in range(flat.shape[0]):
        a = flat[k]
        if not math.isfinite(a):
            return False
        target[k] = min(max(a, -1.0), 1.0)
    return True


# ---------------------------------------------------------------------------------------- array forms
# The world functions over rows of arrays, for the array API of gym_spacearm.rewards and
# gym_spacearm.tactile: ``(B, 3)`` vectors and ``(B,)`` scalars in, ``(B,)`` or ``(B, k)`` out.
@numba.njit(cache=True)
def geo_rows(p_mid, p_lf, p_rf, p_obj, rc, out):
    for i in range(out.shape[0]):
        out[i] = geo_reward(row3_2d(p_mid, i), row3_2d(p_lf, i), row3_2d(p_rf, i), row3_2d(p_obj, i), rc)


@numba.njit(cache=True)
def sym_rows(p_mid, p_lf, p_rf, p_obj, rc, out):
    for i in range(out.shape[0]):
        out[i] = sym_reward(row3_2d(p_mid, i), row3_2d(p_lf, i), row3_2d(p_rf, i), row3_2d(p_obj, i), rc)


@numba.njit(cache=True)
def hover_rows(p_mid, p_obj, rc, out):
    for i in range(out.shape[0]):
        out[i] = hover_reward(row3_2d(p_mid, i), row3_2d(p_obj, i), rc)


@numba.njit(cache=True)
def tactile_grasp_rows(gap, side, f_lf, f_rf, dir_lf, dir_rf, contact_lf, contact_rf, rc, out):
    for i in range(out.shape[0]):
        out[i] = tactile_grasp_reward(gap[i], side[i], row3_2d(f_lf, i), row3_2d(f_rf, i), row3_2d(dir_lf, i),
                                      row3_2d(dir_rf, i), contact_lf[i], contact_rf[i], rc)


@numba.njit(cache=True)
def pose_lift_rows(approach_axis, carry, holding, rc, out):
    for i in range(out.shape[0]):
        out[i] = pose_lift_reward(row3_2d(approach_axis, i), carry[i], holding[i], rc)


@numba.njit(cache=True)
def action_rate_rows(action, previous_action, out):
    for i in range(out.shape[0]):
        out[i] = action_rate_reward(action[i], previous_action[i])


@numba.njit(cache=True)
def contact_force_rows(contact_force_max, rc, out):
    for i in range(out.shape[0]):
        out[i] = contact_force_reward(contact_force_max[i], rc)


@numba.njit(cache=True)
def approached_rows(p_mid, p_obj, rc, out):
    for i in range(out.shape[0]):
        out[i] = approached(row3_2d(p_mid, i), row3_2d(p_obj, i), rc)


@numba.njit(cache=True)
def lifted_rows(is_grasped, carry, rc, out):
    for i in range(out.shape[0]):
        out[i] = lifted(is_grasped[i], carry[i], rc)


@numba.njit(cache=True)
def grasped_rows(p_lf, p_rf, p_obj, gap, side, n_lf, n_rf, rc, out):
    for i in range(out.shape[0]):
        out[i] = grasped(row3_2d(p_lf, i), row3_2d(p_rf, i), row3_2d(p_obj, i), gap[i], side[i], n_lf[i], n_rf[i], rc)


@numba.njit(cache=True)
def tactile_rows(f_lf, f_rf, p_lf, p_rf, com, contact_force, out):
    """The 13 tactile features (``f_lf``, ``f_rf``, then :func:`tactile_pieces`) per row into ``out``."""
    for i in range(out.shape[0]):
        a, b = row3_2d(f_lf, i), row3_2d(f_rf, i)
        c = row3_2d(com, i)
        pieces = tactile_pieces(a, b, unit(sub(c, row3_2d(p_lf, i))), unit(sub(c, row3_2d(p_rf, i))), contact_force)
        for k in range(3):
            out[i, k] = a[k]
            out[i, 3 + k] = b[k]
        for k in range(7):
            out[i, 6 + k] = pieces[k]


def as_rows(values, batch: tuple[int, ...], width: int = 0) -> np.ndarray:
    """``values`` broadcast to ``batch`` (``+ (width,)`` for vectors) as C-contiguous float64 rows
    ``(B,)`` or ``(B, width)``; a CPU tensor is read in place of a copy where it can be."""
    shape = batch + ((width,) if width else ())
    array = np.broadcast_to(np.asarray(values, dtype=np.float64), shape)
    return np.ascontiguousarray(array.reshape((-1, width) if width else (-1,)))


def batch_of(*shapes: tuple[int, ...]) -> tuple[int, ...]:
    """The broadcast leading shape of arguments' leading shapes."""
    return tuple(np.broadcast_shapes(*shapes))


def like_inputs(out: np.ndarray, *inputs):
    """``out`` as a tensor when any input is one (on the first tensor's device), else itself."""
    for x in inputs:
        if type(x).__module__.startswith("torch"):
            import torch

            return torch.as_tensor(out, device=x.device)
    return out


@functools.lru_cache(maxsize=32)
def cached_config_vector(config: RewardConfig | ControlConfig) -> np.ndarray:
    """:func:`config_vector`, once per (frozen, hashable) config; read-only."""
    vector = config_vector(config)
    vector.flags.writeable = False
    return vector
