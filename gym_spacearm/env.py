"""``SpaceArmGrasp-v0``: approach, grasp and lift a cube with a wall-mounted arm in microgravity."""

from __future__ import annotations

import atexit
import math
import weakref
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import mujoco
import numpy as np
from gymnasium import spaces, utils
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv

from gym_spacearm import rewards as R
from gym_spacearm.checks import check_fields
from gym_spacearm.curriculum import DEFAULT_STAGE, DEFAULT_STAGES, REWARD_TERMS, SUCCESS_KEYS, Stage, check_stage
from gym_spacearm.ik import damped_least_squares
from gym_spacearm.measure import Readings, measure
from gym_spacearm.microgravity import (
    DEFAULT_VARIANT,
    Conditions,
    MicrogravityConfig,
    check_variants,
    draw_conditions,
    initial_velocity,
    velcro_hold_force,
)
from gym_spacearm.objects import OBJECT_KINDS, ObjectKind, object_kind_index
from gym_spacearm.tactile import TACTILE_FEATURE_NAMES
from gym_spacearm.vecmath import norm

#: The scene, shipped inside the package.
MODEL_PATH = Path(__file__).parent / "assets" / "spacearm_grasp.xml"

#: Physics steps of 4 ms (the MJCF's timestep) per control step: 5, so the controller runs at 50 Hz
#: (``dt = 0.02 s``). 4 ms halves the physics cost of 2 ms and held every scripted grasp.
FRAME_SKIP = 5
#: Episode length set at registration: 400 control steps = 8 s of simulated time. At the cabin-safe
#: speeds (0.25 m/s, slower near the object) the scripted expert lifts after 3.8-3.9 s (median;
#: examples/microgravity_report.py); 8 s leave a policy room to recover from a slip or a drift.
MAX_EPISODE_STEPS = 400

CONTROL_MODES: tuple[str, ...] = ("ee_delta", "joint")
N_ARM_JOINTS = 7


#: m: the finger joints' travel in the MJCF (``range="0 0.06"``): the most ``finger_opening`` can be.
FINGER_RANGE = 0.06


@dataclass(frozen=True)
class ControlConfig:
    """Scales and gains of the two control modes, and the cabin-safe speed limit.

    The gripper-centre speed is limited to ``max_speed`` = 250 mm/s, the reduced speed of
    ISO 10218-1:2011 (5.6), the industrial-robot standard for an arm that shares space with people:
    a crewed cabin is such a space, and a free-floating object struck faster flies off. The limit
    holds in both control modes: the commanded joint displacement is scaled down until the
    gripper centre's predicted displacement ``||J_p dq||`` is at most ``max_speed * dt``.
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
    # m: and their lead moves the gripper centre at most this far. A position servo (kp 2500,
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


@dataclass(frozen=True)
class ResetConfig:
    """Randomisation of the start state."""

    object_x: tuple[float, float] = (0.42, 0.62)   # m, range of the object centre on the locker
    object_y: tuple[float, float] = (-0.18, 0.18)  # m
    object_yaw: float = 0.3                        # rad, yaw drawn from [-object_yaw, object_yaw]
    joint_noise: float = 0.05                      # rad, uniform noise on the home arm posture

    def __post_init__(self) -> None:
        check_fields(self, finite_range=("object_x", "object_y"), nonnegative=("object_yaw", "joint_noise"))


#: Arm posture at reset (rad): the gripper above the locker, pointing at it.
HOME_ARM_QPOS = np.array([0.0, -0.3, 0.0, -2.4, 0.0, 2.1, 0.785])
#: Height (m, world z) of the velcro pad's top surface.
PAD_TOP = 0.115

# Observation bounds (finite, per quantity): values are clipped into them.
_POS, _AXIS, _VEL, _ANGVEL = 2.0, 1.0, 10.0, 50.0
_FORCE = 200.0


def _box(pieces: list[tuple[str, int, float, float]]) -> tuple[spaces.Box, tuple[str, ...]]:
    low, high, names = [], [], []
    for name, size, lo, hi in pieces:
        low += [lo] * size
        high += [hi] * size
        names += [name] if size == 1 else [f"{name}_{i}" for i in range(size)]
    return (spaces.Box(np.array(low, np.float32), np.array(high, np.float32), dtype=np.float32),
            tuple(names))


#: Geometry modality: (name, size, low, high). Positions in m, velocities in m/s and rad/s.
GEOMETRY_LAYOUT: tuple[tuple[str, int, float, float], ...] = (
    ("mid_rel_obj", 3, -_POS, _POS),      # p_mid - p_obj: gripper centre relative to the object
    ("lf_rel_obj", 3, -_POS, _POS),       # p_lf - p_obj: left fingertip relative to the object
    ("rf_rel_obj", 3, -_POS, _POS),       # p_rf - p_obj
    ("approach_axis", 3, -_AXIS, _AXIS),  # gripper approach axis (palm -> fingertips), unit
    ("closing_axis", 3, -_AXIS, _AXIS),   # gripper closing axis (left -> right fingertip), unit
    ("gap", 1, 0.0, 0.2),                 # gap_eef: fingertip distance
    ("obj_linvel", 3, -_VEL, _VEL),       # object linear velocity
    ("obj_angvel", 3, -_ANGVEL, _ANGVEL),  # object angular velocity
    ("obj_x_axis", 3, -_AXIS, _AXIS),     # object frame x axis (cube face normal)
    ("obj_z_axis", 3, -_AXIS, _AXIS),     # object frame z axis (cube face normal)
    ("grip_linvel", 3, -_VEL, _VEL),      # gripper-centre linear velocity
    ("carry", 1, -_POS, _POS),            # h: object displacement along the lift axis since both pads closed on it
    ("arm_qpos", 7, -1.0, 1.0),           # arm joint positions, scaled to [-1, 1] over their range
)
TACTILE_LAYOUT: tuple[tuple[str, int, float, float], ...] = (
    ("f_lf", 3, -_FORCE, _FORCE),            # left pad force on the object, world frame (N)
    ("f_rf", 3, -_FORCE, _FORCE),            # right pad force on the object (N)
    ("f_lf_norm", 1, 0.0, 2 * _FORCE),       # ||f_lf||
    ("f_rf_norm", 1, 0.0, 2 * _FORCE),       # ||f_rf||
    ("symmetry", 1, 0.0, 2 * _FORCE),        # s = | ||f_lf|| - ||f_rf|| |
    ("cos_theta_lf", 1, -1.0, 1.0),          # alignment of f_lf with the tip -> centre-of-mass direction
    ("cos_theta_rf", 1, -1.0, 1.0),
    ("contact_lf", 1, 0.0, 1.0),             # 1_lf_t
    ("contact_rf", 1, 0.0, 1.0),             # 1_rf_t
)
SEMANTIC_LAYOUT: tuple[tuple[str, int, float, float], ...] = (
    ("kind_onehot", len(OBJECT_KINDS), 0.0, 1.0),  # object class
    ("side", 1, 0.0, 0.1),                         # s_obj (m)
    ("mass", 1, 0.0, 10.0),                        # kg (after the reset's mass scale)
    ("attached", 1, 0.0, 1.0),                     # 1 in the "velcro" variant (the object was mounted)
)
GEOMETRY_SPACE, GEOMETRY_NAMES = _box(list(GEOMETRY_LAYOUT))
TACTILE_SPACE, TACTILE_NAMES = _box(list(TACTILE_LAYOUT))
SEMANTIC_SPACE, SEMANTIC_NAMES = _box(list(SEMANTIC_LAYOUT))
assert len(TACTILE_NAMES) == len(TACTILE_FEATURE_NAMES)

MODALITIES: tuple[str, ...] = ("geometry", "tactile", "semantic")

#: MuJoCo warnings that mean this step's state or control is not to be trusted: NaN / inf / huge
#: accelerations, positions, velocities (MuJoCo resets the data), controls (it zeroes them), and
#: a full contact or constraint buffer (contacts were dropped). ``mjWARN_INERTIA`` is a model check.
_DIVERGENCE_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                        mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADCTRL,
                        mujoco.mjtWarning.mjWARN_CONTACTFULL, mujoco.mjtWarning.mjWARN_CNSTRFULL)


def _close_renderer_at_exit(ref: weakref.ref) -> None:
    """Close a still-open env's renderer while the interpreter still works: at teardown, the GL
    bindings are half gone and the viewer's ``__del__`` prints a traceback instead of freeing."""
    env = ref()
    renderer = getattr(env, "mujoco_renderer", None) if env is not None else None
    if renderer is not None:
        renderer.close()


def _index(ids: np.ndarray) -> slice | np.ndarray:
    """``ids`` as a slice when they are consecutive (a view instead of a copying fancy index)."""
    if len(ids) and np.array_equal(ids, np.arange(ids[0], ids[0] + len(ids))):
        return slice(int(ids[0]), int(ids[0]) + len(ids))
    return ids


def _clip_norm(vector: np.ndarray, limit: float) -> np.ndarray:
    """``vector`` scaled down, where needed, to a norm of at most ``limit``; ``(..., 3)``."""
    return vector * np.minimum(1.0, limit / np.maximum(norm(vector), 1e-12))[..., None]


def separation_speed_limit(velocity: np.ndarray, target_offset: np.ndarray, target_velocity: np.ndarray,
                           cc: ControlConfig) -> np.ndarray:
    """The commanded gripper ``velocity`` (m/s, ``(B, 3)``) with its speed relative to the object
    capped by the separation: ``||v - v_obj|| <= max(approach_rate * r, min_relative_speed)``, with
    ``r = ||target_offset||`` (``p_obj - p_mid``, m) and ``v_obj = target_velocity``."""
    relative = velocity - target_velocity
    allowed = np.maximum(cc.approach_rate * norm(target_offset), cc.min_relative_speed)
    return target_velocity + _clip_norm(relative, allowed)


def joint_targets(action: np.ndarray, q: np.ndarray, ctrl: np.ndarray, jacobian: np.ndarray,
                  cc: ControlConfig, arm_range: np.ndarray, dt: float,
                  control_mode: str = "ee_delta", target_offset: np.ndarray | None = None,
                  target_velocity: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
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
    :return: arm joint targets ``(B, 7)`` (rad) and the finger target ``(B,)`` (m).
    """
    step = cc.max_speed * dt
    monitored = target_offset is not None and target_velocity is not None
    if control_mode == "ee_delta":
        velocity = _clip_norm(action[..., :3] * cc.max_speed, cc.max_speed)
        if monitored:
            velocity = _clip_norm(separation_speed_limit(velocity, target_offset, target_velocity, cc),
                                  cc.max_speed)
        twist = np.concatenate([velocity * dt,
                                _clip_norm(action[..., 3:6] * (cc.max_angular_speed * dt),
                                           cc.max_angular_speed * dt)], axis=-1)
        dq = damped_least_squares(jacobian, twist, cc.ik_damping, HOME_ARM_QPOS - q, cc.posture_gain)
    else:
        dq = action[..., :N_ARM_JOINTS] * cc.max_joint_step
    low, high = arm_range[:, 0], arm_range[:, 1]
    # The speed limit: scale dq so that the gripper centre moves at most max_speed * dt (a joint at
    # its limit does not move, so the prediction leaves it out).
    dq = np.clip(q + dq, low, high) - q
    displacement = (jacobian[..., :3, :] @ dq[..., None])[..., 0]
    scale = np.minimum(1.0, step / np.maximum(norm(displacement), 1e-12))
    if monitored and control_mode != "ee_delta":
        wanted = displacement * scale[..., None] / dt
        limited = separation_speed_limit(wanted, target_offset, target_velocity, cc)
        scale = scale * np.minimum(1.0, norm(limited) / np.maximum(norm(wanted), 1e-12))
    dq = dq * scale[..., None]
    # Joint targets integrate the deltas (so the arm moves by the commanded amount despite the
    # position servo's lag), bounded to a lead over the measured joints (no wind-up on contact).
    lead = np.clip(np.clip(ctrl + dq, low, high) - q, -cc.max_target_lead, cc.max_target_lead)
    ahead = norm((jacobian[..., :3, :] @ lead[..., None])[..., 0])
    lead = lead * np.minimum(1.0, cc.max_gripper_lead / np.maximum(ahead, 1e-12))[..., None]
    target = np.clip(q + lead, low, high)
    # The gripper is open unless commanded closed: commands in [0, 1] open it fully, [-1, 0) close
    # it in proportion (-1: closed). A policy that has not learned the gripper yet meets an object
    # with open fingers, as a binary gripper's "open" default does; a continuous close stays gentle.
    return target, (1.0 + np.minimum(action[..., -1], 0.0)) * cc.finger_opening


def modality_observations(f: dict[str, Any], semantic: np.ndarray) -> dict[str, np.ndarray]:
    """The three modalities (float32, clipped into their bounds) of frame ``f``; batch shape ``B``.

    :param f: a frame of :func:`gym_spacearm.measure.measure`.
    :param semantic: ``(B, 6)`` the semantic cues (float32), copied.
    """
    return {
        "geometry": f["geometry"].clip(GEOMETRY_SPACE.low, GEOMETRY_SPACE.high).astype(np.float32),
        "tactile": f["tactile"].clip(TACTILE_SPACE.low, TACTILE_SPACE.high).astype(np.float32),
        "semantic": semantic.copy(),
    }


@dataclass
class EpisodeState:
    """Per-episode state, kept in one place so it can gain a batch axis.

    :param conditions: what the reset drew (variant, object kind, scales, drift and tumble).
    :param hold_origin: the object's lift-axis coordinate (m) when both pads last closed on it, NaN
        while they do not both touch it (the origin of the carry ``h``).
    :param peak_gripper_speed: m/s, the largest gripper-centre speed of the episode so far.
    :param peak_pad_force: N, the largest pad force on the object of the episode so far.
    """

    stage: int = DEFAULT_STAGE
    conditions: Conditions = field(default_factory=lambda: Conditions(DEFAULT_VARIANT, 0))
    object_start: np.ndarray = field(default_factory=lambda: np.zeros(3))
    previous_action: np.ndarray = field(default_factory=lambda: np.zeros(7))
    success_latched: bool = False
    hold_origin: np.ndarray = field(default_factory=lambda: np.array(np.nan))
    peak_gripper_speed: float = 0.0
    peak_pad_force: float = 0.0

    @property
    def kind(self) -> int:
        """Index of the episode's object kind in :data:`gym_spacearm.objects.OBJECT_KINDS`."""
        return self.conditions.kind


class SpaceArmGraspEnv(MujocoEnv, utils.EzPickle):
    r"""
    ## Description
    A 7-DoF arm with Franka-Panda kinematics and joint limits is mounted on a wall panel of a
    space-station cabin. In microgravity (``gravity = 0``) it must approach a cube at a stowage
    locker, grasp it between the two fingertip pads of its parallel gripper, and lift it: carry it
    at least ``lift_height`` (0.10 m) along the lift axis while holding it. This follows the task
    of "Multimodal Spiking Neural Network for Space Robotic Manipulation" (Zhang et al.), whose
    problem is "unexpected drift and rotation of target objects during contact in microgravity".

    ``variant`` (:mod:`gym_spacearm.microgravity`) sets the cube's start: ``"drifting"`` (the
    default) floats free with a random drift of 0.5-2 cm/s and tumble of 0.05-0.3 rad/s;
    ``"floating"`` floats free at rest; ``"velcro"`` sits on the locker's velcro pad, held by a
    pull-off force of 15 m/s^2 times its mass. A free cube keeps its momentum: cabin air (MuJoCo's
    fluid model, 1.2 kg/m^3, 1.8e-5 Pa s) takes minutes to slow it, and a touch sets it moving.
    The arm moves at cabin-safe speed: the gripper centre at most 0.25 m/s (ISO 10218-1's reduced
    speed), and pad forces above 25 N are penalised.

    Axes: MuJoCo's world z is the normal of the wall panel and of the locker top; it is the paper's
    Y ("up", lift) axis. The paper's X-Z plane is MuJoCo's x-y plane.

    ## Action Space
    ``Box(-1, 1, (7,), float32)``; values outside [-1, 1] are clipped.
    In ``control_mode="ee_delta"`` (default), converted to joint targets by damped-least-squares
    differential IK on ``mj_jacSite`` of the gripper centre:

    | Num | Action                                   | Min | Max | Unit at +-1           |
    |-----|------------------------------------------|-----|-----|-----------------------|
    | 0   | gripper-centre velocity along x          | -1  | 1   | 0.25 m/s              |
    | 1   | gripper-centre velocity along y          | -1  | 1   | 0.25 m/s              |
    | 2   | gripper-centre velocity along z (lift)   | -1  | 1   | 0.25 m/s              |
    | 3   | rotation rate about world x              | -1  | 1   | 1.5 rad/s             |
    | 4   | rotation rate about world y              | -1  | 1   | 1.5 rad/s             |
    | 5   | rotation rate about world z              | -1  | 1   | 1.5 rad/s             |
    | 6   | gripper: >= 0 open, -1 closed            | -1  | 1   | 0.06 m per finger     |

    The translation ``action[0:3]`` and rotation ``action[3:6]`` are clipped to a norm of 1, so the
    commanded speed never exceeds ``ControlConfig.max_speed`` (0.25 m/s) in any direction.
    In ``control_mode="joint"`` the action is ``Box(-1, 1, (8,), float32)``: seven arm joint
    deltas (0.05 rad per step at +-1) followed by the gripper opening as above. In both modes the
    joint step is scaled down where it would move the gripper centre faster than ``max_speed``.

    ## Observation Space
    The base environment returns a ``Dict`` of three modalities; ``obs_mode="multimodal"`` (the
    default of ``gymnasium.make``) concatenates them in the order geometry, tactile, semantic into a
    58-dim float32 ``Box``, ``obs_mode="unimodal"`` keeps geometry only (39), ``obs_mode="dict"``
    returns the ``Dict``. Positions are in the world frame, m; velocities m/s and rad/s; forces N.

    | Num   | Observation                                              | Modality | Unit  |
    |-------|----------------------------------------------------------|----------|-------|
    | 0-2   | gripper centre minus object centre, ``p_mid - p_obj``    | geometry | m     |
    | 3-5   | left fingertip minus object centre                       | geometry | m     |
    | 6-8   | right fingertip minus object centre                      | geometry | m     |
    | 9-11  | gripper approach axis (palm to fingertips)               | geometry | unit  |
    | 12-14 | gripper closing axis (left to right fingertip)           | geometry | unit  |
    | 15    | fingertip gap ``gap_eef``                                | geometry | m     |
    | 16-18 | object linear velocity                                   | geometry | m/s   |
    | 19-21 | object angular velocity                                  | geometry | rad/s |
    | 22-24 | object x axis                                            | geometry | unit  |
    | 25-27 | object z axis                                            | geometry | unit  |
    | 28-30 | gripper-centre linear velocity                           | geometry | m/s   |
    | 31    | carry ``h``: lift-axis displacement since the pads closed | geometry | m     |
    | 32-38 | arm joint positions scaled to [-1, 1] over their range   | geometry | -     |
    | 39-41 | left pad force on the object ``f_lf``                    | tactile  | N     |
    | 42-44 | right pad force on the object ``f_rf``                   | tactile  | N     |
    | 45    | ``\|\|f_lf\|\|``                                         | tactile  | N     |
    | 46    | ``\|\|f_rf\|\|``                                         | tactile  | N     |
    | 47    | symmetry ``s``                                           | tactile  | N     |
    | 48    | ``cos(theta_lf)``                                        | tactile  | -     |
    | 49    | ``cos(theta_rf)``                                        | tactile  | -     |
    | 50    | left pad contact flag ``1_lf_t``                         | tactile  | -     |
    | 51    | right pad contact flag ``1_rf_t``                        | tactile  | -     |
    | 52-54 | object class one-hot                                     | semantic | -     |
    | 55    | object side ``s_obj``                                    | semantic | m     |
    | 56    | object mass (after the reset's mass scale)               | semantic | kg    |
    | 57    | attached (the ``"velcro"`` variant)                      | semantic | -     |

    ## Rewards
    Per control step, ``reward = sum_term w_stage[term] * raw_term`` with the stage's weights from
    :data:`gym_spacearm.curriculum.DEFAULT_STAGES` and the parameters of
    :class:`gym_spacearm.rewards.RewardConfig`. ``info["reward_<term>"]`` holds each weighted term
    and ``info["raw_<term>"]`` the unweighted one.

    | Term          | Formula                                                                   | Stages |
    |---------------|---------------------------------------------------------------------------|--------|
    | `geo`         | ``sum_i alpha_i (1 - tanh(lambda_i d_i))``, eq. (2)                       | 1 2 3  |
    | `sym` | ``alpha_4 (1 - tanh(lambda_4 \|y_lf - y_rf\|)) + gamma_1 max(0, delta_1 - \|y_mid - y_obj\|)``, eq. (3) | 1 2 3 |
    | `hover`       | ``-exp(lambda_5 (\|y_mid - y_obj\| - delta_2))``, eq. (4)                 | 1 2 3  |
    | `t_g`         | gap kernel + 1/2 (balance + force alignment + contact flags), eq. (5)     | 2 3    |
    | `p_l`         | ``alpha_8 y_eef . (-y) + alpha_9 min(gamma_2 (h + delta_3), gamma_2)``, eq. (6) | 3 |
    | `success`     | 1 while the stage's success criterion holds                               | 1 2 3  |
    | `action_rate` | ``-mean((a_t - a_{t-1})^2)``                                              | 1 2 3  |
    | `collision`   | -1 while an arm link touches the cabin (wall panel, locker)               | 1 2 3  |
    | `contact_force` | ``-clip((F - F_safe) / F_safe, 0, 1)``, ``F`` the larger pad force, ``F_safe`` 25 N | 1 2 3 |
    | `workspace`   | -1 when the object leaves the workspace (the episode terminates)          | 1 2 3  |

    ## Starting State
    The arm starts at its home posture plus uniform joint noise of +-0.05 rad, gripper open. The
    object's kind is drawn uniformly from :data:`gym_spacearm.objects.OBJECT_KINDS` (or fixed by
    ``object_kind``); its centre uniformly in x in [0.42, 0.62] m, y in [-0.18, 0.18] m over the
    locker, its yaw in [-0.3, 0.3] rad. The variant is drawn from ``variant`` (a name, or a
    sequence to draw from uniformly per reset). Free variants float 1-6 cm above the locker;
    ``"drifting"`` adds a drift and tumble in uniformly random directions. Mass and friction are
    scaled by factors drawn from ``MicrogravityConfig.mass_scale`` and ``friction_scale`` (1 by
    default). ``reset(options=...)`` fixes any of ``variant``, ``object_kind``, ``mass_scale``,
    ``friction_scale``, ``float_height``, ``drift_speed``, ``tumble_rate`` for one episode; the
    reset's ``info`` reports what was drawn.

    ## Episode End
    Terminates when the object drifts more than ``workspace_radius`` (0.45 m) from its start.
    Truncated after 400 steps (8 s) by ``TimeLimit``, and at once on a physics divergence (MuJoCo
    warning or non-finite state), with ``info["physics_error"]`` saying what happened. Every step's
    ``info`` carries ``peak_gripper_speed`` (m/s) and ``peak_pad_force`` (N), the episode's maxima
    so far.

    ## Arguments
    ``control_mode`` ("ee_delta", "joint"), ``stage`` (1, 2, 3; default 3, the full task),
    ``object_kind`` (a name from ``OBJECT_KINDS`` or None for random), ``variant`` ("velcro",
    "floating", "drifting", or a sequence of them), ``microgravity_config``, ``reward_config``,
    ``stages``, ``control_config``, ``reset_config``, ``render_mode`` ("human", "rgb_array",
    "depth_array"), ``width``, ``height``, ``camera_name``. ``obs_mode`` ("multimodal", "unimodal",
    "dict") is applied by ``gymnasium.make``.

    ## Version History
    * v0, package 0.2.0: real microgravity. Task variants (``variant``; the ``object_mount`` and
      ``initial_drift`` arguments are gone), cabin air from MuJoCo's fluid model instead of joint
      damping, a velcro hold that scales with mass, the 0.25 m/s speed limit with speed and
      separation monitoring, a 12 cm gripper that is open unless commanded closed and closes at
      most 0.1 m/s per finger, the ``contact_force`` penalty, 400-step episodes, stricter nested
      success flags and the carry ``h`` in observation slot 31. Models trained on 0.1.0 do not
      transfer.
    * v0, package 0.1.0: initial release.
    """

    metadata = {"render_modes": ["human", "rgb_array", "depth_array"], "render_fps": 50}
    #: Name of every entry of each modality, in order.
    feature_names = {"geometry": GEOMETRY_NAMES, "tactile": TACTILE_NAMES, "semantic": SEMANTIC_NAMES}

    def __init__(
        self,
        control_mode: str = "ee_delta",
        stage: int = DEFAULT_STAGE,
        object_kind: str | None = None,
        variant: str | Sequence[str] = DEFAULT_VARIANT,
        microgravity_config: MicrogravityConfig | None = None,
        reward_config: R.RewardConfig | None = None,
        stages: tuple[Stage, ...] = DEFAULT_STAGES,
        control_config: ControlConfig | None = None,
        reset_config: ResetConfig | None = None,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
        camera_name: str = "overview",
        frame_skip: int = FRAME_SKIP,
    ) -> None:
        if control_mode not in CONTROL_MODES:
            raise ValueError(f"control_mode must be one of {list(CONTROL_MODES)}, got {control_mode!r}")
        self.variants = check_variants(variant)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        for name, value, cls in (("microgravity_config", microgravity_config, MicrogravityConfig),
                                 ("reward_config", reward_config, R.RewardConfig),
                                 ("control_config", control_config, ControlConfig),
                                 ("reset_config", reset_config, ResetConfig)):
            if value is not None and not isinstance(value, cls):
                raise ValueError(f"{name} must be a {cls.__name__} or None, got {value!r}")
        for name, value in (("frame_skip", frame_skip), ("width", width), ("height", height)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"{name} must be an int >= 1, got {value!r}")
        self.stages = tuple(stages)
        stage = check_stage(stage, self.stages)
        self._fixed_kind = None if object_kind is None else object_kind_index(object_kind)
        utils.EzPickle.__init__(self, control_mode, stage, object_kind, variant, microgravity_config,
                                reward_config, stages, control_config, reset_config, render_mode,
                                width, height, camera_name, frame_skip)
        self.control_mode = control_mode
        self.microgravity_config = microgravity_config or MicrogravityConfig()
        self._reset_options: dict[str, Any] | None = None   # the options of the reset in progress
        self.reward_config = reward_config or R.RewardConfig()
        self.control_config = control_config or ControlConfig()
        self.reset_config = reset_config or ResetConfig()

        observation_space = spaces.Dict(
            {"geometry": GEOMETRY_SPACE, "tactile": TACTILE_SPACE, "semantic": SEMANTIC_SPACE})
        MujocoEnv.__init__(
            self, str(MODEL_PATH), frame_skip, observation_space, render_mode=render_mode,
            width=width, height=height, camera_name=camera_name,
            default_camera_config={"distance": 1.9, "azimuth": 145.0, "elevation": -28.0,
                                   "lookat": np.array([0.35, 0.0, 0.25])},
        )
        cameras = [self.model.camera(i).name for i in range(self.model.ncam)]
        if camera_name is not None and camera_name not in cameras:
            raise ValueError(f"camera_name must be one of {cameras} or None, got {camera_name!r}")
        n_act = 7 if control_mode == "ee_delta" else N_ARM_JOINTS + 1
        self.action_space = spaces.Box(-1.0, 1.0, (n_act,), dtype=np.float32)
        self._resolve_ids()
        self._state = EpisodeState(stage=stage, previous_action=np.zeros(n_act))
        self._pending_stage = stage
        self._has_reset = False
        if render_mode is not None:  # an env left open frees its GL context before the interpreter's teardown
            atexit.register(_close_renderer_at_exit, weakref.ref(self))

    # ------------------------------------------------------------------ set-up
    def _resolve_ids(self) -> None:
        """Look up every name once; keep ids, addresses and scratch buffers."""
        m = self.model
        self._arm_joints = [m.joint(f"joint{i}").id for i in range(1, N_ARM_JOINTS + 1)]
        self._arm_qadr = _index(np.array([m.jnt_qposadr[j] for j in self._arm_joints]))
        self._arm_dadr = _index(np.array([m.jnt_dofadr[j] for j in self._arm_joints]))
        self._arm_range = m.jnt_range[self._arm_joints].copy()
        self._arm_act = _index(np.array([m.actuator(f"act_joint{i}").id for i in range(1, N_ARM_JOINTS + 1)]))
        self._finger_act = np.array([m.actuator("act_finger_left").id, m.actuator("act_finger_right").id])
        self._finger_qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in ("finger_left", "finger_right")])
        self._adhesion_act = m.actuator("velcro_adhesion").id
        self._grip_site = m.site("grip_site").id
        self._lf_site = m.site("left_tip").id
        self._rf_site = m.site("right_tip").id
        self._obj_body = m.body("object").id
        obj_joint = m.joint("object_free").id
        self._obj_qadr = m.jnt_qposadr[obj_joint]
        self._obj_dadr = m.jnt_dofadr[obj_joint]
        self._obj_geom = m.geom("object_geom").id
        self._lf_sensor = m.sensor_adr[m.sensor("left_pad_contact").id]
        self._rf_sensor = m.sensor_adr[m.sensor("right_pad_contact").id]
        self._cabin_sensor = m.sensor_adr[m.sensor("arm_cabin_contact").id]
        # A contact sensor's netforce reading is (found, fx, fy, fz, ...): both pads' forces, (2, 3).
        self._pad_force_idx = np.array([self._lf_sensor, self._rf_sensor])[:, None] + np.arange(1, 4)
        self._jacp = np.zeros((3, m.nv))
        self._jacr = np.zeros((3, m.nv))
        self._tip_sites = np.array([self._grip_site, self._lf_site, self._rf_site])
        self._qpos_scale = 2.0 / (self._arm_range[:, 1] - self._arm_range[:, 0])
        self._obj_friction = m.geom_friction[self._obj_geom].copy()
        m.opt.density = self.microgravity_config.air_density
        m.opt.viscosity = self.microgravity_config.air_viscosity
        self.control_dt = m.opt.timestep * self.frame_skip

    # ------------------------------------------------------------------ curriculum
    @property
    def stage(self) -> int:
        """The stage (1-3) of the current episode."""
        return self._state.stage

    def set_stage(self, stage: int) -> None:
        """Select the curriculum stage (1, 2 or 3); it takes effect at the next ``reset``."""
        self._pending_stage = check_stage(stage, self.stages)

    # ------------------------------------------------------------------ reset
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode; ``options`` may fix any of :data:`gym_spacearm.microgravity.RESET_OPTIONS`
        for this episode (``variant``, ``object_kind``, ``mass_scale``, ``friction_scale``,
        ``float_height``, ``drift_speed``, ``tumble_rate``)."""
        self._reset_options = options
        try:
            return super().reset(seed=seed, options=options)
        finally:
            self._reset_options = None

    def reset_model(self) -> dict[str, np.ndarray]:
        rng = self.np_random
        cfg = self.reset_config
        state = self._state
        c = draw_conditions(rng, self.variants, self._fixed_kind, self.microgravity_config,
                            self._reset_options)
        state.stage = self._pending_stage
        state.conditions = c
        state.previous_action[:] = 0.0
        state.success_latched = False
        state.hold_origin = np.array(np.nan)
        state.peak_gripper_speed = state.peak_pad_force = 0.0
        kind = OBJECT_KINDS[state.kind]
        self._apply_object(kind, c)

        qpos = self.init_qpos.copy()
        qvel = np.zeros(self.model.nv)
        qpos[self._arm_qadr] = HOME_ARM_QPOS + rng.uniform(-cfg.joint_noise, cfg.joint_noise, N_ARM_JOINTS)
        qpos[self._finger_qadr] = self.control_config.finger_opening
        yaw = rng.uniform(-cfg.object_yaw, cfg.object_yaw)
        a = self._obj_qadr
        qpos[a:a + 3] = (rng.uniform(*cfg.object_x), rng.uniform(*cfg.object_y),
                         PAD_TOP + kind.side / 2.0 + c.float_height)
        qpos[a + 3:a + 7] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        qvel[self._obj_dadr:self._obj_dadr + 6] = initial_velocity(rng, c)
        self.set_state(qpos, qvel)
        self.data.ctrl[self._arm_act] = qpos[self._arm_qadr]
        self.data.ctrl[self._finger_act] = self.control_config.finger_opening
        self.data.ctrl[self._adhesion_act] = 1.0 if c.variant == "velcro" else 0.0
        state.object_start = self.data.xpos[self._obj_body].copy()
        self._semantic = self._semantic_cues()
        self._has_reset = True
        self.last_frame = self._measure()
        return self._observation(self.last_frame)

    @property
    def conditions(self) -> Conditions:
        """What the current episode's reset drew (variant, object kind, scales, drift, tumble)."""
        return self._state.conditions

    @property
    def object_mass(self) -> float:
        """kg, the current object's mass (its kind's, times the reset's mass scale)."""
        return float(self.model.body_mass[self._obj_body])

    def _apply_object(self, kind: ObjectKind, c: Conditions) -> None:
        """Write the kind's size, mass, inertia and colour, the scales and the velcro into the model."""
        m, g, b = self.model, self._obj_geom, self._obj_body
        half = kind.side / 2.0
        mass = kind.mass * c.mass_scale
        m.geom_size[g] = half
        m.geom_rbound[g] = math.sqrt(3.0) * half
        m.geom_aabb[g, 3:] = half
        m.geom_rgba[g] = kind.rgba
        m.geom_friction[g] = self._obj_friction * (c.friction_scale, 1.0, 1.0)
        m.body_mass[b] = mass
        m.body_inertia[b] = mass * kind.side ** 2 / 6.0
        m.actuator_gainprm[self._adhesion_act, 0] = velcro_hold_force(mass, self.microgravity_config)
        # Mass-dependent constants (body_invweight0, ...) that the constraint solver scales by.
        mujoco.mj_setConst(m, self.data)

    def _get_reset_info(self) -> dict[str, Any]:
        c = self._state.conditions
        return {"stage": self._state.stage, "object_kind": OBJECT_KINDS[self._state.kind].name,
                "variant": c.variant, "mass_scale": c.mass_scale, "friction_scale": c.friction_scale,
                "drift_speed": c.drift_speed, "tumble_rate": c.tumble_rate}

    # ------------------------------------------------------------------ step
    def step(self, action: np.ndarray):
        if not self._has_reset:
            raise RuntimeError("step() before reset(): call reset() first")
        action = self._check_action(action)
        self._apply_action(action)
        mujoco.mj_step(self.model, self.data, nstep=self.frame_skip)
        error = self._physics_error()
        if error:
            return self._diverged(error, action)
        frame = self._measure()
        self.last_frame = frame
        st = self._state
        st.hold_origin = frame["hold_origin"]
        st.peak_gripper_speed = max(st.peak_gripper_speed, float(frame["grip_speed"]))
        st.peak_pad_force = max(st.peak_pad_force, float(frame["pad_force_max"]))
        reward, info = self._get_rew(frame, action)
        st.previous_action[:] = action
        terminated = bool(frame["out_of_workspace"])
        if self.render_mode == "human":
            self.render()
        return self._observation(frame), reward, terminated, False, info

    def _check_action(self, action) -> np.ndarray:
        action = np.asarray(action, dtype=np.float64)
        if action.shape != self.action_space.shape:
            raise ValueError(
                f"action must have shape {self.action_space.shape} for control_mode="
                f"{self.control_mode!r}, got shape {action.shape}")
        if not np.isfinite(action).all():
            raise ValueError(f"action contains NaN or inf: {action.tolist()}")
        return np.clip(action, -1.0, 1.0)

    def _apply_action(self, action: np.ndarray) -> None:
        """Turn a normalised action into position-actuator targets."""
        q, ctrl, jac = np.empty(N_ARM_JOINTS), np.empty(N_ARM_JOINTS), np.empty((6, N_ARM_JOINTS))
        self._control_inputs_into(q, ctrl, jac, ())
        f = self.last_frame
        self._write_controls(*joint_targets(action, q, ctrl, jac, self.control_config, self._arm_range,
                                            self.control_dt, self.control_mode,
                                            f["p_obj"] - f["p_mid"], f["obj_linvel"]))

    def _control_inputs_into(self, q: np.ndarray, ctrl: np.ndarray, jac: np.ndarray,
                             i: int | tuple[()]) -> None:
        """Write row ``i`` of the control inputs: the arm joints ``q`` (rad), their current targets
        ``ctrl`` and the gripper centre's ``(6, 7)`` Jacobian ``jac``."""
        m, d = self.model, self.data
        q[i] = d.qpos[self._arm_qadr]
        ctrl[i] = d.ctrl[self._arm_act]
        mujoco.mj_jacSite(m, d, self._jacp, self._jacr, self._grip_site)
        jac[i][:3] = self._jacp[:, self._arm_dadr]
        jac[i][3:] = self._jacr[:, self._arm_dadr]

    def _write_controls(self, arm_target: np.ndarray, finger_target: np.ndarray) -> None:
        """Write the servo targets; the finger targets move towards ``finger_target`` (m) at most
        ``max_finger_speed`` per second."""
        d = self.data
        d.ctrl[self._arm_act] = arm_target
        step = self.control_config.max_finger_speed * self.control_dt
        current = d.ctrl[self._finger_act]
        d.ctrl[self._finger_act] = current + np.clip(finger_target - current, -step, step)

    def _physics_error(self, check_state: bool = True) -> str:
        """A description of a physics divergence in the last step, or ``""``.

        MuJoCo detects NaN, inf and huge values in qpos, qvel and qacc itself: it warns and resets
        the data. Both leave a trace read here: the warning counters and, for safety (unless
        ``check_state`` is off, for a caller that checks its readings itself), the state.
        """
        d = self.data
        counts = d.warning.number  # every counter in one call
        for warning in _DIVERGENCE_WARNINGS:
            if counts[warning] > 0:
                return f"MuJoCo warning {warning.name} at t={d.time:.3f}s"
        if check_state and not math.isfinite(d.qvel.sum() + d.qpos.sum()):
            return f"non-finite state at t={d.time:.3f}s"
        return ""

    def _diverged(self, error: str, action: np.ndarray):
        """Truncate the episode after a physics divergence; the next ``reset`` recovers."""
        obs = self._observation(self.last_frame)
        info = {f"reward_{t}": 0.0 for t in REWARD_TERMS}
        info.update({f"raw_{t}": 0.0 for t in REWARD_TERMS})
        st = self._state
        info.update({k: False for k in SUCCESS_KEYS}, is_success=False, stage=st.stage,
                    lift=0.0, carry=0.0, peak_gripper_speed=st.peak_gripper_speed,
                    peak_pad_force=st.peak_pad_force, physics_error=error)
        return obs, 0.0, False, True, info

    # ------------------------------------------------------------------ observe
    def _read(self) -> Readings:
        """This step's raw readings from MuJoCo, in new arrays (a frame outlives the next step)."""
        readings = Readings.empty()
        self._read_into(readings, ())
        return readings

    def _read_into(self, r: Readings, i: int | tuple[()]) -> None:
        """Write this step's raw readings into row ``i`` of ``r`` (``()`` for unbatched readings)."""
        m, d = self.model, self.data
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, self._obj_body, r.obj_vel[i], 0)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, self._grip_site, r.grip_vel[i], 0)
        sd = d.sensordata
        r.tips[i] = d.site_xpos[self._tip_sites]
        r.grip_xmat[i] = d.site_xmat[self._grip_site]
        r.obj_pos[i] = d.xpos[self._obj_body]
        r.obj_xmat[i] = d.xmat[self._obj_body]
        r.arm_qpos[i] = d.qpos[self._arm_qadr]
        r.pad_forces[i] = sd[self._pad_force_idx]
        r.cabin_force[i] = sd[self._cabin_sensor]

    def _measure(self) -> dict[str, Any]:
        """The frame (:func:`gym_spacearm.measure.measure`) of the current state, no batch axis."""
        st = self._state
        return measure(self._read(), st.object_start, st.hold_origin, OBJECT_KINDS[st.kind].side,
                       self._arm_range[:, 0], self._qpos_scale, self.reward_config)

    def _observation(self, f: dict[str, Any]) -> dict[str, np.ndarray]:
        """The three modalities of the measured frame ``f``."""
        return modality_observations(f, self._semantic)

    def _semantic_cues(self) -> np.ndarray:
        """Object class one-hot, side (m), mass (kg), attached flag: constant within an episode."""
        kind = OBJECT_KINDS[self._state.kind]
        semantic = np.zeros(len(SEMANTIC_NAMES), dtype=np.float32)
        semantic[self._state.kind] = 1.0
        semantic[len(OBJECT_KINDS):] = (kind.side, self.object_mass,
                                        float(self._state.conditions.variant == "velcro"))
        return semantic

    # ------------------------------------------------------------------ reward
    def raw_reward_terms(self, f: dict[str, np.ndarray], action: np.ndarray) -> dict[str, float]:
        """Every reward term of :data:`REWARD_TERMS`, unweighted, for the measured frame ``f``."""
        st = self._state
        success = f[self.stages[st.stage - 1].success_key]
        raw = R.raw_reward_terms(f, action, st.previous_action, success, self.reward_config)
        return {term: float(value) for term, value in raw.items()}

    def _get_rew(self, f: dict[str, np.ndarray], action: np.ndarray) -> tuple[float, dict[str, Any]]:
        st = self._state
        stage = self.stages[st.stage - 1]
        raw = self.raw_reward_terms(f, action)
        info: dict[str, Any] = {}
        reward = 0.0
        for term, value in raw.items():
            weighted = stage.reward_weights[term] * value
            info[f"reward_{term}"] = weighted
            reward += weighted
        for term, value in raw.items():
            info[f"raw_{term}"] = value
        st.success_latched = st.success_latched or bool(f[stage.success_key])
        info.update(
            approached=bool(f["approached"]), grasped=bool(f["grasped"]), lifted=bool(f["lifted"]),
            is_success=st.success_latched, stage=st.stage, lift=float(f["lift"]), carry=float(f["carry"]),
            peak_gripper_speed=st.peak_gripper_speed, peak_pad_force=st.peak_pad_force,
        )
        return reward, info
