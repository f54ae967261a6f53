"""The arm's control law's settings: the control modes, the limits and gains, the home posture.

The law itself (an action to arm-joint and finger servo targets, through damped-least-squares IK
on the gripper-centre Jacobian in ``ee_delta`` mode or joint deltas in ``joint`` mode, under the
speed limit and speed and separation monitoring) is compiled per world:
:func:`gym_spacearm.kernels.world_control`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gym_spacearm.checks import check_fields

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
