"""``SpaceArmGrasp-v1``: approach, grasp and lift a cube with a wall-mounted arm in microgravity.

The environment is the step engine (:class:`gym_spacearm.engine.GraspEngine`) with one world, on
this env's own ``MjModel`` / ``MjData`` (:class:`gym_spacearm.backend.DataBackend`), behind the
``gymnasium.Env`` API; rendering lives here. :class:`gym_spacearm.vector.SpaceArmGraspVectorEnv`
is the same engine with N worlds.
"""

from __future__ import annotations

import atexit
import weakref
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces, utils
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv

from gym_spacearm.backend import DataBackend
from gym_spacearm.engine import GraspEngine, ModelIndex, TaskSettings
from gym_spacearm.kernels import clip_actions
from gym_spacearm.layout import FEATURE_NAMES, TACTILE, modality_space
from gym_spacearm.microgravity import Conditions
from gym_spacearm.objects import OBJECT_KINDS
from gym_spacearm.tactile import TACTILE_FEATURE_NAMES

#: The scene, shipped inside the package.
MODEL_PATH = Path(__file__).parent / "assets" / "spacearm_grasp.xml"

#: Episode length set at registration: 400 control steps = 8 s of simulated time. At the cabin-safe
#: speeds (0.25 m/s, slower near the object) the scripted expert lifts after 3.8-3.9 s (median;
#: examples/microgravity_report.py); 8 s leave a policy room to recover from a slip or a drift.
MAX_EPISODE_STEPS = 400

assert len(TACTILE.names) == len(TACTILE_FEATURE_NAMES)


def _close_renderer_at_exit(ref: weakref.ref) -> None:
    """Close a still-open env's renderer while the interpreter still works: at teardown, the GL
    bindings are half gone and the viewer's ``__del__`` prints a traceback instead of freeing."""
    env = ref()
    renderer = getattr(env, "mujoco_renderer", None) if env is not None else None
    if renderer is not None:
        renderer.close()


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
    The arm moves at cabin-safe speed: every point of the gripper that can touch the object at most
    0.25 m/s (ISO 10218-1's reduced speed), and a finger's or the hand's force on the object above
    25 N is penalised.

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
    Per control step, ``reward = sum_term w_stage[term] * raw_term`` over the terms of
    ``reward_terms`` (:data:`gym_spacearm.rewards.DEFAULT_REWARD_TERMS`, records a user can add to),
    with the stage's weights from :data:`gym_spacearm.curriculum.DEFAULT_STAGES` and the parameters
    of :class:`gym_spacearm.rewards.RewardConfig` (named by meaning; the paper's symbols below).
    ``info["reward_<term>"]`` holds each weighted term and ``info["raw_<term>"]`` the unweighted one.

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
    ``info`` carries the episode's maxima so far: ``peak_contact_speed`` (m/s, the fastest of the
    gripper's points that can touch the object), ``peak_pad_force`` (N, the larger pad force) and
    ``peak_contact_force`` (N, the largest net force of a finger or the hand on the object).

    ## Arguments
    ``control_mode`` ("ee_delta", "joint"), ``stage`` (1, 2, 3; default 3, the full task),
    ``object_kind`` (a name from ``OBJECT_KINDS`` or None for random), ``variant`` ("velcro",
    "floating", "drifting", or a sequence of them), ``microgravity_config``, ``reward_config``,
    ``stages``, ``reward_terms``, ``control_config``, ``reset_config``, ``frame_skip`` (physics
    substeps per control step), ``render_mode`` ("human", "rgb_array", "depth_array"), ``width``,
    ``height``, ``camera_name``. The task's arguments are defined once, as the fields of
    :class:`gym_spacearm.engine.TaskSettings` (the vector env takes the same). ``obs_mode`` ("multimodal", "unimodal",
    "dict") is applied by ``gymnasium.make``.

    ## Version History
    * v1, package 0.7.0: the step's arithmetic compiled per world (:mod:`gym_spacearm.kernels`, numba),
      the same source for the CPU loop and one CUDA thread per world. Same task, spaces and
      semantics; every trajectory's last bits move (sums in the kernels' own order where numpy's
      used BLAS, a Cholesky solve for the IK, libm's tanh): over 300 steps of six worlds the
      observations stay within 7.7e-10 and the rewards within 2.8e-12 of 0.6.0's, and the recorded
      digests are 0.7.0's.
    * v0, package 0.5.0: one vector env class for numpy arrays and torch tensors
      (``gymnasium.make_vec(..., device=...)``), with Gymnasium's info contract for both; reward
      terms as records (``reward_terms=``); :class:`~gym_spacearm.rewards.RewardConfig`'s fields
      named by meaning. Same task, spaces and numbers: the recorded trajectories of the single,
      vector and tensor envs are bit-identical to 0.4.0's (``tests/test_trajectory_digests.py``).
    * v0, package 0.4.0: the engine's arithmetic written once for numpy and torch
      (:mod:`gym_spacearm.ops`), and the tensor env (``gymnasium.make_vec(..., device=...)``).
      Same task, spaces and numbers: the numpy engine's
      trajectories (float64 states, observations, rewards, infos) are bit-identical to 0.3.0's.
    * v0, package 0.3.0: one batched step engine (:class:`gym_spacearm.engine.GraspEngine`); the
      single env is its N = 1. Same task and spaces; observations are bit-identical to 0.2.0's over
      the checked episodes. The IK's batched solve replaces a Cholesky solve, so the float64 state
      differs from 0.2.0's in the last bits and rewards by up to 5e-15; the committed 0.2.0 model's
      evaluation reproduces its success rates and returns exactly.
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
    feature_names = FEATURE_NAMES

    def __init__(self, render_mode: str | None = None, width: int = 640, height: int = 480,
                 camera_name: str = "overview", **task: Any) -> None:
        """:param task: the task's arguments (Arguments above), keywords of
        :class:`gym_spacearm.engine.TaskSettings`, where they are defined; rendering is this class's own."""
        settings = TaskSettings.from_arguments(**task)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        for name, value in (("width", width), ("height", height)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"{name} must be an int >= 1, got {value!r}")
        utils.EzPickle.__init__(self, render_mode=render_mode, width=width, height=height, camera_name=camera_name,
                                **task)
        self.settings = settings
        self.control_mode = settings.control_mode
        self.stages = settings.stages
        self.variants = settings.variant
        self.microgravity_config = settings.microgravity_config
        self.reward_config = settings.reward_config
        self.reward_terms = settings.reward_terms
        self.control_config = settings.control_config
        self.reset_config = settings.reset_config
        self._reset_options: dict[str, Any] | None = None   # the options of the reset in progress

        observation_space = modality_space()
        MujocoEnv.__init__(
            self, str(MODEL_PATH), settings.frame_skip, observation_space, render_mode=render_mode,
            width=width, height=height, camera_name=camera_name,
            default_camera_config={"distance": 1.9, "azimuth": 145.0, "elevation": -28.0,
                                   "lookat": np.array([0.35, 0.0, 0.25])},
        )
        cameras = [self.model.camera(i).name for i in range(self.model.ncam)]
        if camera_name is not None and camera_name not in cameras:
            raise ValueError(f"camera_name must be one of {cameras} or None, got {camera_name!r}")
        self.action_space = spaces.Box(-1.0, 1.0, (settings.action_dim,), dtype=np.float32)
        settings.apply_to_model(self.model)
        #: The step engine, one world, on this env's model and data.
        self.engine = GraspEngine(DataBackend(self.model, self.data), settings)
        self.control_dt = self.engine.control_dt
        self._timestep = float(self.model.opt.timestep)   # s: the engine's control law is tuned to it
        self._has_reset = False
        if render_mode is not None:  # an env left open frees its GL context before the interpreter's teardown
            atexit.register(_close_renderer_at_exit, weakref.ref(self))

    @property
    def index(self) -> ModelIndex:
        """Ids and addresses of the arm, the gripper sites, the object and the sensors in :attr:`model`."""
        return self.engine.index

    # ------------------------------------------------------------------ curriculum
    @property
    def stage(self) -> int:
        """The stage (1-3) of the current episode."""
        return int(self.engine.stage[0])

    def set_stage(self, stage: int) -> None:
        """Select the curriculum stage (1, 2 or 3); it takes effect at the next ``reset``."""
        self.engine.set_stage(stage)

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

    def _check_model_timestep(self) -> None:
        """The model's physics step must stay the one the env was built with: the controller's gains,
        its speed limit per control step and ``dt`` all derive from it."""
        if self.model.opt.timestep != self._timestep:
            raise ValueError(f"model.opt.timestep must stay {self._timestep} s (the MJCF's; the control law, "
                             f"the speed limit and dt = {self.control_dt} s derive from it), got "
                             f"{self.model.opt.timestep}; set frame_skip= at make to change the control rate")

    def reset_model(self) -> dict[str, np.ndarray]:
        self._check_model_timestep()
        self.engine.reset(np.zeros(1, dtype=int), [self.np_random], self._reset_options)
        self._has_reset = True
        return self._observation()

    @property
    def conditions(self) -> Conditions:
        """What the current episode's reset drew (variant, object kind, scales, drift, tumble)."""
        return self.engine.conditions[0]

    @property
    def object_mass(self) -> float:
        """kg, the current object's mass (its kind's, times the reset's mass scale)."""
        return float(self.model.body_mass[self.index.obj_body])

    @property
    def last_frame(self) -> dict[str, Any]:
        """The current frame (:func:`gym_spacearm.kernels.world_frame`) without a batch axis: views of
        the engine's, current until the next step or reset."""
        return {key: value[0] for key, value in self.engine.frame.items()}

    def remeasure(self) -> dict[str, Any]:
        """Recompute the frame after changing :attr:`data` directly (run ``mj_forward`` first); the
        next step's control then sees the new state. Returns :attr:`last_frame`."""
        self.engine.remeasure()
        return self.last_frame

    def _get_reset_info(self) -> dict[str, Any]:
        c = self.conditions
        return {"stage": self.stage, "object_kind": OBJECT_KINDS[c.kind].name,
                "variant": c.variant, "mass_scale": c.mass_scale, "friction_scale": c.friction_scale,
                "drift_speed": c.drift_speed, "tumble_rate": c.tumble_rate}

    # ------------------------------------------------------------------ step
    def step(self, action: np.ndarray):
        if not self._has_reset:
            raise RuntimeError("step() before reset(): call reset() first")
        self._check_model_timestep()
        result = self.engine.step(self._check_action(action))
        reward, terminated, diverged, info = result.world_step(0)
        if result.errors:
            info["physics_error"] = result.errors[0]
        if self.render_mode == "human":
            self.render()
        return self._observation(), reward, terminated, diverged, info

    def _check_action(self, action) -> np.ndarray:
        try:
            action = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"action must be an array of numbers of shape {self.action_space.shape} in [-1, 1], "
                             f"got {action!r}") from None
        if action.shape != self.action_space.shape:
            raise ValueError(
                f"action must have shape {self.action_space.shape} for control_mode="
                f"{self.control_mode!r}, got shape {action.shape}")
        clipped = np.empty((1,) + action.shape)
        if not clip_actions(action, clipped):
            raise ValueError(f"action contains NaN or inf: {action.tolist()}")
        return clipped

    def _observation(self) -> dict[str, np.ndarray]:
        """The three modalities of the current frame (copies)."""
        return {m: value[0].copy() for m, value in self.engine.observations.items()}
