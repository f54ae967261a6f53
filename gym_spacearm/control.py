"""The arm's control law: a normalised action to position-servo targets, at cabin-safe speed.

:func:`joint_targets` turns an action into arm-joint and finger targets, through damped-least-
squares IK on the gripper-centre Jacobian (``ee_delta`` mode) or joint deltas (``joint`` mode),
with the gripper-centre speed limit and speed and separation monitoring. It broadcasts over a
leading batch shape, so one call serves every world of :class:`~gym_spacearm.engine.GraspEngine`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gym_spacearm.checks import check_fields
from gym_spacearm.ik import damped_least_squares
from gym_spacearm.ops import namespace
from gym_spacearm.vecmath import clip, cross, norm

CONTROL_MODES: tuple[str, ...] = ("ee_delta", "joint")
N_ARM_JOINTS = 7


#: m: the finger joints' travel in the MJCF (``range="0 0.06"``): the most ``finger_opening`` can be.
FINGER_RANGE = 0.06


@dataclass(frozen=True)
class ControlConfig:
    """Scales and gains of the two control modes, and the cabin-safe speed limit.

    The speed of every point of the gripper that can touch the object (its centre, the fingertip
    pads and ends, the palm's corners) is limited to ``max_speed`` = 250 mm/s, the reduced speed of
    ISO 10218-1:2011 (5.6), the industrial-robot standard for an arm that shares space with people:
    a crewed cabin is such a space, and a free-floating object struck faster flies off. The limit
    holds in both control modes: the commanded joint displacement is scaled down until each point's
    predicted displacement (the hand's motion there, ``J_p dq + (J_r dq) x r``, plus its finger's
    slide) is at most ``max_speed * dt``.
    """

    max_speed: float = 0.25          # m/s: gripper-centre speed at ||action[0:3]|| >= 1 (and its limit)
    max_angular_speed: float = 1.5   # rad/s: gripper rotation rate at ||action[3:6]|| >= 1
    # Speed and separation monitoring (ISO/TS 15066, applied to the target object, as the range-
    # rate rule of rendezvous and capture does): near the object the gripper centre's speed
    # relative to it is at most max(approach_rate * range, min_relative_speed). A lunge into a
    # floating object then sends it off at under 0.1 m/s, which the arm can follow; moving with
    # the object (carrying it, or matching its drift) is not slowed.
    approach_rate: float = 1.5        # 1/s
    min_relative_speed: float = 0.04  # m/s
    max_joint_step: float = 0.05     # rad per control step for action[0:7] = +-1 in "joint" mode
    ik_damping: float = 0.05        # DLS lambda (m, rad)
    posture_gain: float = 0.05      # null-space pull towards the home posture per step
    finger_opening: float = 0.06    # m per finger at gripper command >= 0 (fully open: gap 0.12 m)
    # m/s per finger: the finger servo's target moves at most this fast (industrial parallel
    # grippers close at 20-150 mm/s). Unlimited, the 20 N servos closed the gap by 5.7 cm in one
    # 20 ms step (about 1.4 m/s per finger).
    max_finger_speed: float = 0.1
    max_target_lead: float = 0.15   # rad: joint targets stay within this of the measured joints
    # m: and their lead moves every point of the gripper at most this far. A position servo (kp 2500,
    # kv 120) runs at about (kp / kv) * lead, so 0.012 m caps a catch-up after a blocked motion at
    # about the speed limit instead of the 0.5 m/s a 0.15 rad lead allowed (measured).
    max_gripper_lead: float = 0.012

    def __post_init__(self) -> None:
        check_fields(self, positive=("max_speed", "max_angular_speed", "approach_rate", "min_relative_speed",
                                     "max_joint_step", "ik_damping", "max_finger_speed", "max_target_lead",
                                     "max_gripper_lead", "finger_opening"),
                     nonnegative=("posture_gain",))
        if self.finger_opening > FINGER_RANGE:
            raise ValueError(f"ControlConfig.finger_opening must be a number in (0, {FINGER_RANGE}] m (the "
                             f"fingers' joint range), got {self.finger_opening!r}")


#: Arm posture at reset (rad): the gripper above the locker, pointing at it.
HOME_ARM_QPOS = np.array([0.0, -0.3, 0.0, -2.4, 0.0, 2.1, 0.785])


def _clip_norm(vector: np.ndarray, limit: float) -> np.ndarray:
    """``vector`` scaled down, where needed, to a norm of at most ``limit``; ``(..., 3)``."""
    xp = namespace(vector)
    return vector * xp.minimum(1.0, limit / xp.maximum(norm(vector), 1e-12))[..., None]


def separation_speed_limit(velocity: np.ndarray, target_offset: np.ndarray, target_velocity: np.ndarray,
                           cc: ControlConfig) -> np.ndarray:
    """The commanded gripper ``velocity`` (m/s, ``(B, 3)``) with its speed relative to the object
    capped by the separation: ``||v - v_obj|| <= max(approach_rate * r, min_relative_speed)``, with
    ``r = ||target_offset||`` (``p_obj - p_mid``, m) and ``v_obj = target_velocity``."""
    relative = velocity - target_velocity
    allowed = namespace(relative).maximum(cc.approach_rate * norm(target_offset), cc.min_relative_speed)
    return target_velocity + _clip_norm(relative, allowed)


def point_displacements(jacobian: np.ndarray, dq: np.ndarray, point_offsets: np.ndarray) -> np.ndarray:
    """``(B, P, 3)`` m: the displacement of points rigidly attached to the hand, at offsets
    ``point_offsets`` ``(B, P, 3)`` from the gripper centre, for joint displacements ``dq`` ``(B, 7)``
    (``J_p dq + (J_r dq) x r``, with ``jacobian`` ``(B, 6, 7)`` of the gripper centre)."""
    centre = (jacobian[..., :3, :] @ dq[..., None])[..., 0]
    turn = (jacobian[..., 3:, :] @ dq[..., None])[..., 0]
    return centre[..., None, :] + cross(turn[..., None, :], point_offsets)


def speed_limit_scale(displacement: np.ndarray, extra: np.ndarray, limit: float) -> np.ndarray:
    """``(B,)`` the largest ``s`` in [0, 1] with ``s ||a_k|| + b_k <= limit`` for every point ``k``, so
    that ``||s a_k + d_k|| <= limit`` whatever the direction of a motion ``d_k`` of length at most
    ``b_k``: ``a = displacement`` ``(B, P, 3)`` (scaled by ``s``), ``b = extra`` ``(B, P)`` (the
    fingers' own slide, not scaled)."""
    xp = namespace(displacement)
    room = xp.maximum(limit - extra, 0.0)
    return xp.amin(xp.minimum(1.0, room / xp.maximum(norm(displacement), 1e-12)), axis=-1)


def finger_command(action: np.ndarray, cc: ControlConfig) -> np.ndarray:
    """``(B,)`` m: the finger opening ``action[..., -1]`` asks for. The gripper is open unless commanded
    closed: commands in [0, 1] open it fully, [-1, 0) close it in proportion (-1: closed). A policy
    that has not learned the gripper yet meets an object with open fingers, as a binary gripper's
    "open" default does; a continuous close stays gentle."""
    return (1.0 + namespace(action).minimum(action[..., -1], 0.0)) * cc.finger_opening


def joint_targets(action: np.ndarray, q: np.ndarray, ctrl: np.ndarray, jacobian: np.ndarray,
                  cc: ControlConfig, arm_range: np.ndarray, dt: float,
                  control_mode: str = "ee_delta", target_offset: np.ndarray | None = None,
                  target_velocity: np.ndarray | None = None, point_offsets: np.ndarray | None = None,
                  point_motion: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Position-actuator targets for a normalised action; broadcasts over a leading batch shape ``B``.

    :param action: ``(B, n_act)`` clipped action.
    :param q: ``(B, 7)`` measured arm joints (rad); ``ctrl`` ``(B, 7)`` their current targets.
    :param jacobian: ``(B, 6, 7)`` gripper-centre Jacobian (translation rows first), both modes:
        it is the IK's in ``ee_delta`` mode and the speed limit's in both.
    :param cc: the scales, gains and the speed limit.
    :param arm_range: ``(7, 2)`` joint limits (rad).
    :param dt: s, the control period.
    :param control_mode: ``"ee_delta"`` (action[0:6] is a gripper twist) or ``"joint"``.
    :param target_offset: ``(B, 3)`` ``p_obj - p_mid`` (m) and ``target_velocity`` ``(B, 3)`` the
        object's velocity (m/s): with both, speed and separation monitoring
        (:func:`separation_speed_limit`) applies (in ``joint`` mode by scaling the whole joint step).
    :param point_offsets: ``(B, P, 3)`` m, the points the speed limit holds at, from the gripper
        centre (default: the centre alone); ``point_motion`` ``(B, P)`` m, how far each point may move
        this step by what the arm does not drive (its finger's slide; default 0).
    :return: arm joint targets ``(B, 7)`` (rad) and the finger opening asked for ``(B,)`` (m,
        :func:`finger_command`).
    """
    step = cc.max_speed * dt
    xp = namespace(action)
    monitored = target_offset is not None and target_velocity is not None
    if control_mode == "ee_delta":
        velocity = _clip_norm(action[..., :3] * cc.max_speed, cc.max_speed)
        if monitored:
            velocity = _clip_norm(separation_speed_limit(velocity, target_offset, target_velocity, cc),
                                  cc.max_speed)
        twist = xp.concatenate([velocity * dt,
                                _clip_norm(action[..., 3:6] * (cc.max_angular_speed * dt),
                                           cc.max_angular_speed * dt)], axis=-1)
        dq = damped_least_squares(jacobian, twist, cc.ik_damping, xp.asarray(HOME_ARM_QPOS, q) - q, cc.posture_gain)
    else:
        dq = action[..., :N_ARM_JOINTS] * cc.max_joint_step
    low, high = arm_range[:, 0], arm_range[:, 1]
    if point_offsets is None:
        point_offsets = xp.zeros_like(q[..., None, :3])
    if point_motion is None:
        point_motion = 0.0
    # The speed limit: scale dq so that every point moves at most max_speed * dt (a joint at its
    # limit does not move, so the prediction leaves it out).
    dq = clip(q + dq, low, high) - q
    scale = speed_limit_scale(point_displacements(jacobian, dq, point_offsets), point_motion, step)
    if monitored and control_mode != "ee_delta":
        displacement = (jacobian[..., :3, :] @ dq[..., None])[..., 0]
        wanted = displacement * scale[..., None] / dt
        limited = separation_speed_limit(wanted, target_offset, target_velocity, cc)
        scale = scale * xp.minimum(1.0, norm(limited) / xp.maximum(norm(wanted), 1e-12))
    dq = dq * scale[..., None]
    # Joint targets integrate the deltas (so the arm moves by the commanded amount despite the
    # position servo's lag), bounded to a lead over the measured joints (no wind-up on contact).
    lead = clip(clip(ctrl + dq, low, high) - q, -cc.max_target_lead, cc.max_target_lead)
    ahead = xp.amax(norm(point_displacements(jacobian, lead, point_offsets)), axis=-1)
    lead = lead * xp.minimum(1.0, cc.max_gripper_lead / xp.maximum(ahead, 1e-12))[..., None]
    return clip(q + lead, low, high), finger_command(action, cc)


def finger_servo_targets(current: np.ndarray, wanted: np.ndarray, cc: ControlConfig, dt: float) -> np.ndarray:
    """The finger servos' next targets (m): ``current`` ``(B, 2)`` moved towards ``wanted`` ``(B,)``
    by at most ``max_finger_speed * dt`` (the slew limit of an industrial parallel gripper)."""
    step = cc.max_finger_speed * dt
    return current + clip(wanted[..., None] - current, -step, step)
