"""``SpaceArmGrasp-v0``: approach, grasp and lift a cube with a wall-mounted arm in microgravity."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces, utils
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv

from gym_spacearm import rewards as R
from gym_spacearm.curriculum import DEFAULT_STAGE, DEFAULT_STAGES, REWARD_TERMS, SUCCESS_KEYS, Stage, check_stage
from gym_spacearm.ik import damped_least_squares
from gym_spacearm.measure import Readings, measure
from gym_spacearm.objects import OBJECT_KINDS, object_kind_index
from gym_spacearm.tactile import TACTILE_FEATURE_NAMES
from gym_spacearm.vecmath import unit

#: The scene, shipped inside the package.
MODEL_PATH = Path(__file__).parent / "assets" / "spacearm_grasp.xml"

#: Physics steps of 4 ms (the MJCF's timestep) per control step: 5, so the controller runs at 50 Hz
#: (``dt = 0.02 s``). 4 ms halves the physics cost of 2 ms and held every scripted grasp.
FRAME_SKIP = 5
#: Episode length set at registration: 200 control steps = 4 s of simulated time.
MAX_EPISODE_STEPS = 200

CONTROL_MODES: tuple[str, ...] = ("ee_delta", "joint")
OBJECT_MOUNTS: tuple[str, ...] = ("velcro", "free")
N_ARM_JOINTS = 7


@dataclass(frozen=True)
class ControlConfig:
    """Scales and gains of the two control modes."""

    max_translation: float = 0.015  # m per control step for action[0:3] = +-1 (0.75 m/s at 50 Hz)
    max_rotation: float = 0.075     # rad per control step for action[3:6] = +-1 (3.75 rad/s)
    max_joint_step: float = 0.05    # rad per control step for action[0:7] = +-1 in "joint" mode
    ik_damping: float = 0.05        # DLS lambda (m, rad)
    posture_gain: float = 0.05      # null-space pull towards the home posture per step
    finger_opening: float = 0.045   # m per finger at gripper command +1 (fully open: gap 0.09 m)
    max_target_lead: float = 0.15   # rad: joint targets stay within this of the measured joints


@dataclass(frozen=True)
class ResetConfig:
    """Randomisation of the start state."""

    object_x: tuple[float, float] = (0.42, 0.62)   # m, range of the object centre on the locker
    object_y: tuple[float, float] = (-0.18, 0.18)  # m
    object_yaw: float = 0.3                        # rad, yaw drawn from [-object_yaw, object_yaw]
    joint_noise: float = 0.05                      # rad, uniform noise on the home arm posture
    free_float_height: tuple[float, float] = (0.01, 0.06)  # m above the locker in "free" mount
    air_drag: float = 0.005                        # N s/m (and N m s/rad): damping of the object's free joint
    adhesion: float = 6.0                          # N: pull-off force of the velcro attachment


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
    ("lift", 1, -_POS, _POS),             # h: object displacement along the lift axis since reset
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
    ("mass", 1, 0.0, 2.0),                         # kg
    ("attached", 1, 0.0, 1.0),                     # 1 if the object is mounted on velcro (object_mount)
)
GEOMETRY_SPACE, GEOMETRY_NAMES = _box(list(GEOMETRY_LAYOUT))
TACTILE_SPACE, TACTILE_NAMES = _box(list(TACTILE_LAYOUT))
SEMANTIC_SPACE, SEMANTIC_NAMES = _box(list(SEMANTIC_LAYOUT))
assert len(TACTILE_NAMES) == len(TACTILE_FEATURE_NAMES)

MODALITIES: tuple[str, ...] = ("geometry", "tactile", "semantic")

_DIVERGENCE_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                        mujoco.mjtWarning.mjWARN_BADQVEL)


def _index(ids: np.ndarray) -> slice | np.ndarray:
    """``ids`` as a slice when they are consecutive (a view instead of a copying fancy index)."""
    if len(ids) and np.array_equal(ids, np.arange(ids[0], ids[0] + len(ids))):
        return slice(int(ids[0]), int(ids[0]) + len(ids))
    return ids


def joint_targets(action: np.ndarray, q: np.ndarray, ctrl: np.ndarray, jacobian: np.ndarray | None,
                  cc: ControlConfig, arm_range: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position-actuator targets for a normalised action; broadcasts over a leading batch shape ``B``.

    :param action: ``(B, n_act)`` clipped action.
    :param q: ``(B, 7)`` measured arm joints (rad); ``ctrl`` ``(B, 7)`` their current targets.
    :param jacobian: ``(B, 6, 7)`` gripper-centre Jacobian (``ee_delta`` mode) or ``None`` (``joint``).
    :param cc: the scales and gains.
    :param arm_range: ``(7, 2)`` joint limits (rad).
    :return: arm joint targets ``(B, 7)`` (rad) and the finger target ``(B,)`` (m).
    """
    if jacobian is not None:
        twist = action[..., :6] * np.repeat([cc.max_translation, cc.max_rotation], 3)
        dq = damped_least_squares(jacobian, twist, cc.ik_damping, HOME_ARM_QPOS - q, cc.posture_gain)
    else:
        dq = action[..., :N_ARM_JOINTS] * cc.max_joint_step
    # Joint targets integrate the deltas (so the arm moves by the commanded amount despite the
    # position servo's lag), bounded to a lead over the measured joints (no wind-up on contact).
    target = np.clip(ctrl + dq, q - cc.max_target_lead, q + cc.max_target_lead)
    target = np.clip(target, arm_range[:, 0], arm_range[:, 1])
    return target, (action[..., -1] + 1.0) * 0.5 * cc.finger_opening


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
    """Per-episode state, kept in one place so it can gain a batch axis."""

    stage: int = DEFAULT_STAGE
    kind: int = 0
    object_start: np.ndarray = field(default_factory=lambda: np.zeros(3))
    previous_action: np.ndarray = field(default_factory=lambda: np.zeros(7))
    success_latched: bool = False


class SpaceArmGraspEnv(MujocoEnv, utils.EzPickle):
    r"""
    ## Description
    A 7-DoF arm with Franka-Panda kinematics and joint limits is mounted on a wall panel of a
    space-station cabin. In microgravity (``gravity = 0``) it must approach a cube that sits on a
    stowage locker, grasp it between the two fingertip pads of its parallel gripper, and lift it:
    pull it at least ``lift_height`` (0.10 m) clear of the locker along the lift axis. The cube is
    held by a weak velcro-like attachment (a MuJoCo ``adhesion`` actuator on the pad, 6 N pull-off
    force) that a firm pull overcomes; a bump makes it drift and spin, slowed only by cabin air
    drag (damping on its free joint). This follows the task of "Multimodal Spiking Neural Network
    for Space Robotic Manipulation" (Zhang et al.).

    Axes: MuJoCo's world z is the normal of the wall panel and of the locker top; it is the paper's
    Y ("up", lift) axis. The paper's X-Z plane is MuJoCo's x-y plane.

    ## Action Space
    ``Box(-1, 1, (7,), float32)``; values outside [-1, 1] are clipped.
    In ``control_mode="ee_delta"`` (default), converted to joint targets by damped-least-squares
    differential IK on ``mj_jacSite`` of the gripper centre:

    | Num | Action                                   | Min | Max | Unit at +-1           |
    |-----|------------------------------------------|-----|-----|-----------------------|
    | 0   | gripper-centre translation along x       | -1  | 1   | 0.015 m per step      |
    | 1   | gripper-centre translation along y       | -1  | 1   | 0.015 m per step      |
    | 2   | gripper-centre translation along z (lift)| -1  | 1   | 0.015 m per step      |
    | 3   | rotation about world x                   | -1  | 1   | 0.075 rad per step    |
    | 4   | rotation about world y                   | -1  | 1   | 0.075 rad per step    |
    | 5   | rotation about world z                   | -1  | 1   | 0.075 rad per step    |
    | 6   | gripper opening (-1 closed, +1 open)     | -1  | 1   | 0.045 m per finger    |

    In ``control_mode="joint"`` the action is ``Box(-1, 1, (8,), float32)``: seven arm joint
    deltas (0.05 rad per step at +-1) followed by the gripper opening as above.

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
    | 31    | lift ``h``: object displacement along the lift axis      | geometry | m     |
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
    | 56    | object mass                                              | semantic | kg    |
    | 57    | attached (velcro on)                                     | semantic | -     |

    ## Rewards
    Per control step, ``reward = sum_term w_stage[term] * raw_term`` with the stage's weights from
    :data:`gym_spacearm.curriculum.DEFAULT_STAGES` and the parameters of
    :class:`gym_spacearm.rewards.RewardConfig`. ``info["reward_<term>"]`` holds each weighted term
    and ``info["raw_<term>"]`` the unweighted one.

    | Term          | Formula                                                                   | Stages |
    |---------------|---------------------------------------------------------------------------|--------|
    | `geo`         | ``sum_i alpha_i (1 - tanh(lambda_i d_i))``, eq. (2)                       | 1 2 3  |
    | `sym`         | ``alpha_4 (1 - tanh(lambda_4 \|y_lf - y_rf\|)) + gamma_1 max(0, delta_1 - \|y_mid - y_obj\|)``, eq. (3) | 1 2 3 |
    | `hover`       | ``-exp(lambda_5 (\|y_mid - y_obj\| - delta_2))``, eq. (4)                 | 1 2 3  |
    | `t_g`         | gap kernel + 1/2 (balance + force alignment + contact flags), eq. (5)     | 2 3    |
    | `p_l`         | ``alpha_8 y_eef . (-y) + alpha_9 min(gamma_2 (h + delta_3), gamma_2)``, eq. (6) | 3 |
    | `success`     | 1 while the stage's success criterion holds                               | 1 2 3  |
    | `action_rate` | ``-mean((a_t - a_{t-1})^2)``                                              | 1 2 3  |
    | `collision`   | -1 while an arm link touches the cabin (wall panel, locker)               | 1 2 3  |
    | `workspace`   | -1 when the object leaves the workspace (the episode terminates)          | 1 2 3  |

    ## Starting State
    The arm starts at its home posture plus uniform joint noise of +-0.05 rad, gripper open. The
    object's kind is drawn uniformly from :data:`gym_spacearm.objects.OBJECT_KINDS` (or fixed by
    ``object_kind``); its centre uniformly in x in [0.42, 0.62] m, y in [-0.18, 0.18] m on the locker,
    its yaw in [-0.3, 0.3] rad. With ``object_mount="free"`` it floats 1-6 cm above the locker with
    a random drift of up to ``initial_drift`` m/s (and up to 10x that in rad/s of spin).

    ## Episode End
    Terminates when the object drifts more than ``workspace_radius`` (0.45 m) from its start.
    Truncated after 200 steps (4 s) by ``TimeLimit``, and at once on a physics divergence (MuJoCo
    warning or non-finite state), with ``info["physics_error"]`` saying what happened.

    ## Arguments
    ``control_mode`` ("ee_delta", "joint"), ``stage`` (1, 2, 3; default 3, the full task),
    ``object_kind`` (a name from ``OBJECT_KINDS`` or None for random), ``object_mount`` ("velcro",
    "free"), ``initial_drift`` (m/s, free mount), ``reward_config``, ``stages``, ``control_config``,
    ``reset_config``, ``render_mode`` ("human", "rgb_array", "depth_array"), ``width``, ``height``,
    ``camera_name``. ``obs_mode`` ("multimodal", "unimodal", "dict") is applied by ``gymnasium.make``.

    ## Version History
    * v0: initial release.
    """

    metadata = {"render_modes": ["human", "rgb_array", "depth_array"], "render_fps": 50}
    #: Name of every entry of each modality, in order.
    feature_names = {"geometry": GEOMETRY_NAMES, "tactile": TACTILE_NAMES, "semantic": SEMANTIC_NAMES}

    def __init__(
        self,
        control_mode: str = "ee_delta",
        stage: int = DEFAULT_STAGE,
        object_kind: str | None = None,
        object_mount: str = "velcro",
        initial_drift: float = 0.0,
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
        if object_mount not in OBJECT_MOUNTS:
            raise ValueError(f"object_mount must be one of {list(OBJECT_MOUNTS)}, got {object_mount!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        if not (isinstance(initial_drift, (int, float)) and math.isfinite(initial_drift) and initial_drift >= 0):
            raise ValueError(f"initial_drift must be a finite number >= 0 (m/s), got {initial_drift!r}")
        self.stages = tuple(stages)
        stage = check_stage(stage, self.stages)
        self._fixed_kind = None if object_kind is None else object_kind_index(object_kind)
        utils.EzPickle.__init__(self, control_mode, stage, object_kind, object_mount, initial_drift,
                                reward_config, stages, control_config, reset_config, render_mode,
                                width, height, camera_name, frame_skip)
        self.control_mode = control_mode
        self.object_mount = object_mount
        self.initial_drift = float(initial_drift)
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
        n_act = 7 if control_mode == "ee_delta" else N_ARM_JOINTS + 1
        self.action_space = spaces.Box(-1.0, 1.0, (n_act,), dtype=np.float32)
        self._resolve_ids()
        self._state = EpisodeState(stage=stage, previous_action=np.zeros(n_act))
        self._pending_stage = stage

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
        self.model.dof_damping[self._obj_dadr:self._obj_dadr + 6] = self.reset_config.air_drag
        self.model.actuator_gainprm[self._adhesion_act, 0] = self.reset_config.adhesion

    # ------------------------------------------------------------------ curriculum
    @property
    def stage(self) -> int:
        """The stage (1-3) of the current episode."""
        return self._state.stage

    def set_stage(self, stage: int) -> None:
        """Select the curriculum stage (1, 2 or 3); it takes effect at the next ``reset``."""
        self._pending_stage = check_stage(stage, self.stages)

    # ------------------------------------------------------------------ reset
    def reset_model(self) -> dict[str, np.ndarray]:
        rng = self.np_random
        cfg = self.reset_config
        state = self._state
        state.stage = self._pending_stage
        state.kind = int(rng.integers(len(OBJECT_KINDS))) if self._fixed_kind is None else self._fixed_kind
        state.previous_action[:] = 0.0
        state.success_latched = False
        kind = OBJECT_KINDS[state.kind]
        self._apply_object_kind(kind)

        qpos = self.init_qpos.copy()
        qvel = np.zeros(self.model.nv)
        qpos[self._arm_qadr] = HOME_ARM_QPOS + rng.uniform(-cfg.joint_noise, cfg.joint_noise, N_ARM_JOINTS)
        qpos[self._finger_qadr] = self.control_config.finger_opening
        height = kind.side / 2.0
        if self.object_mount == "free":
            height += rng.uniform(*cfg.free_float_height)
        yaw = rng.uniform(-cfg.object_yaw, cfg.object_yaw)
        a = self._obj_qadr
        qpos[a:a + 3] = (rng.uniform(*cfg.object_x), rng.uniform(*cfg.object_y), PAD_TOP + height)
        qpos[a + 3:a + 7] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        if self.object_mount == "free" and self.initial_drift > 0:
            v = self.initial_drift
            qvel[self._obj_dadr:self._obj_dadr + 3] = unit(rng.normal(size=3)) * rng.uniform(0, v)
            qvel[self._obj_dadr + 3:self._obj_dadr + 6] = rng.uniform(-10 * v, 10 * v, 3)
        self.set_state(qpos, qvel)
        self.data.ctrl[self._arm_act] = qpos[self._arm_qadr]
        self.data.ctrl[self._finger_act] = self.control_config.finger_opening
        self.data.ctrl[self._adhesion_act] = 1.0 if self.object_mount == "velcro" else 0.0
        state.object_start = self.data.xpos[self._obj_body].copy()
        self._semantic = self._semantic_cues()
        self.last_frame = self._measure()
        return self._observation(self.last_frame)

    def _apply_object_kind(self, kind) -> None:
        """Write the kind's size, mass, inertia and colour into the model."""
        m, g, b = self.model, self._obj_geom, self._obj_body
        half = kind.side / 2.0
        m.geom_size[g] = half
        m.geom_rbound[g] = math.sqrt(3.0) * half
        m.geom_aabb[g, 3:] = half
        m.geom_rgba[g] = kind.rgba
        m.body_mass[b] = kind.mass
        m.body_inertia[b] = kind.mass * kind.side ** 2 / 6.0
        # Mass-dependent constants (body_invweight0, ...) that the constraint solver scales by.
        mujoco.mj_setConst(m, self.data)

    def _get_reset_info(self) -> dict[str, Any]:
        return {"stage": self._state.stage, "object_kind": OBJECT_KINDS[self._state.kind].name}

    # ------------------------------------------------------------------ step
    def step(self, action: np.ndarray):
        action = self._check_action(action)
        self._apply_action(action)
        mujoco.mj_step(self.model, self.data, nstep=self.frame_skip)
        error = self._physics_error()
        if error:
            return self._diverged(error, action)
        frame = self._measure()
        self.last_frame = frame
        reward, info = self._get_rew(frame, action)
        self._state.previous_action[:] = action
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
        q, ctrl = np.empty(N_ARM_JOINTS), np.empty(N_ARM_JOINTS)
        jac = np.empty((6, N_ARM_JOINTS)) if self.control_mode == "ee_delta" else None
        self._control_inputs_into(q, ctrl, jac, ())
        self._write_controls(*joint_targets(action, q, ctrl, jac, self.control_config, self._arm_range))

    def _control_inputs_into(self, q: np.ndarray, ctrl: np.ndarray, jac: np.ndarray | None,
                             i: int | tuple[()]) -> None:
        """Write row ``i`` of the control inputs: the arm joints ``q`` (rad), their current targets
        ``ctrl`` and, in ``ee_delta`` mode, the gripper centre's ``(6, 7)`` Jacobian ``jac``."""
        m, d = self.model, self.data
        q[i] = d.qpos[self._arm_qadr]
        ctrl[i] = d.ctrl[self._arm_act]
        if jac is not None:
            mujoco.mj_jacSite(m, d, self._jacp, self._jacr, self._grip_site)
            jac[i][:3] = self._jacp[:, self._arm_dadr]
            jac[i][3:] = self._jacr[:, self._arm_dadr]

    def _write_controls(self, arm_target: np.ndarray, finger_target: np.ndarray) -> None:
        self.data.ctrl[self._arm_act] = arm_target
        self.data.ctrl[self._finger_act] = finger_target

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
        info.update({k: False for k in SUCCESS_KEYS}, is_success=False, stage=self._state.stage,
                    physics_error=error)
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
        return measure(self._read(), st.object_start, OBJECT_KINDS[st.kind].side, self._arm_range[:, 0],
                       self._qpos_scale, self.reward_config)

    def _observation(self, f: dict[str, Any]) -> dict[str, np.ndarray]:
        """The three modalities of the measured frame ``f``."""
        return modality_observations(f, self._semantic)

    def _semantic_cues(self) -> np.ndarray:
        """Object class one-hot, side (m), mass (kg), attached flag: constant within an episode."""
        kind = OBJECT_KINDS[self._state.kind]
        semantic = np.zeros(len(SEMANTIC_NAMES), dtype=np.float32)
        semantic[self._state.kind] = 1.0
        semantic[len(OBJECT_KINDS):] = (kind.side, kind.mass, float(self.object_mount == "velcro"))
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
            is_success=st.success_latched, stage=st.stage, lift=float(f["lift"]),
        )
        return reward, info
