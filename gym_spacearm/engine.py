"""The step engine: N worlds of the grasp task as ``(N, ...)`` arrays, the single env included (N = 1).

:class:`GraspEngine` owns the whole task over a :mod:`~gym_spacearm.backend` of N worlds: the
control law (IK on the batched Jacobian, :func:`gym_spacearm.control.joint_targets`), physics
(``backend.step``), the read-out of poses, velocities and contact sensors, the frame
(:func:`gym_spacearm.measure.measure`), the reward terms of eqs. (2)-(6), success flags,
observations and resets. Every one of them runs on the batch at once; there is one episode state,
kept here, and nothing else holds a copy of it.

The per-world Python left runs for the worlds that reset (one step in 400 per world), not on every
step: the random draw (:func:`gym_spacearm.start.draw_start`; each world owns its generator, so that
world ``i`` reproduces a single env seeded alike) and the bookkeeping of what was drawn
(:attr:`GraspEngine.conditions`); and, for a world that diverged, the message naming the cause.

:class:`~gym_spacearm.env.SpaceArmGraspEnv` is this engine with N = 1 behind ``gymnasium.Env``;
:class:`~gym_spacearm.vector.SpaceArmGraspVectorEnv` is it with N worlds behind ``VectorEnv``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Mapping, Sequence

import mujoco
import numpy as np

from gym_spacearm import rewards as R
from gym_spacearm.backend import SimulationBackend
from gym_spacearm.cabin_air import inertia_box, object_air_wrench, wrench_coefficients
from gym_spacearm.control import (
    CONTROL_MODES,
    HOME_ARM_QPOS,
    N_ARM_JOINTS,
    ControlConfig,
    finger_command,
    finger_servo_targets,
    joint_targets,
)
from gym_spacearm.curriculum import DEFAULT_STAGE, DEFAULT_STAGES, SUCCESS_KEYS, Stage, check_stage, check_stages
from gym_spacearm.layout import LAYOUTS, MODALITIES, Layout
from gym_spacearm.measure import Readings, measure
from gym_spacearm.microgravity import DEFAULT_VARIANTS, Conditions, MicrogravityConfig, check_variants
from gym_spacearm.objects import OBJECT_KINDS, object_kind_index
from gym_spacearm.ops import NUMPY, namespace
from gym_spacearm.start import PAD_TOP, ResetConfig, StartDraw, draw_start, half_height
from gym_spacearm.vecmath import QUAT_TO_MATRIX, clip, cross

#: Physics steps of 4 ms (the MJCF's timestep) per control step: 5, so the controller runs at 50 Hz
#: (``dt = 0.02 s``). 4 ms halves the physics cost of 2 ms and held every scripted grasp.
FRAME_SKIP = 5

#: MuJoCo warnings that mean this step's state or control is not to be trusted: NaN / inf / huge
#: accelerations, positions, velocities (MuJoCo resets the data), controls (it zeroes them), and
#: a full contact or constraint buffer (contacts were dropped). ``mjWARN_INERTIA`` is a model check.
DIVERGENCE_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                       mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADCTRL,
                       mujoco.mjtWarning.mjWARN_CONTACTFULL, mujoco.mjtWarning.mjWARN_CNSTRFULL)
_DIVERGENCE_IDS = np.array([int(w) for w in DIVERGENCE_WARNINGS])


@dataclass(frozen=True)
class TaskSettings:
    """The task's settings: the arguments of ``SpaceArmGrasp-v1`` (of the single env and the vector env
    alike, the one place they are written), validated and normalised when built; a ``ValueError``
    names a bad one. The reference is :class:`~gym_spacearm.env.SpaceArmGraspEnv`'s Arguments section.

    :param control_mode: one of :data:`gym_spacearm.control.CONTROL_MODES`.
    :param stage: the curriculum stage (1-based) of the first episodes.
    :param object_kind: a name of :data:`gym_spacearm.objects.OBJECT_KINDS`, or ``None`` (drawn per reset).
    :param variant: a variant or a sequence of them (one drawn per reset); a tuple once built.
    :param microgravity_config: the cabin's physics (``None``: the defaults).
    :param reward_config: the reward parameters (``None``: the defaults).
    :param stages: the curriculum's stages.
    :param reward_terms: the reward terms paid (:class:`gym_spacearm.rewards.RewardTerm`).
    :param control_config: the controller's limits (``None``: the defaults).
    :param reset_config: the start distribution (``None``: the defaults).
    :param frame_skip: physics substeps per control step.
    """

    control_mode: str = "ee_delta"
    stage: int = DEFAULT_STAGE
    object_kind: str | None = None
    variant: str | Sequence[str] = DEFAULT_VARIANTS
    microgravity_config: MicrogravityConfig | None = None
    reward_config: R.RewardConfig | None = None
    stages: tuple[Stage, ...] = DEFAULT_STAGES
    reward_terms: Sequence[R.RewardTerm] = R.DEFAULT_REWARD_TERMS
    control_config: ControlConfig | None = None
    reset_config: ResetConfig | None = None
    frame_skip: int = FRAME_SKIP

    def __post_init__(self) -> None:
        if self.control_mode not in CONTROL_MODES:
            raise ValueError(f"control_mode must be one of {list(CONTROL_MODES)}, got {self.control_mode!r}")
        for name, kind in (("microgravity_config", MicrogravityConfig), ("reward_config", R.RewardConfig),
                           ("control_config", ControlConfig), ("reset_config", ResetConfig)):
            value = getattr(self, name)
            if value is not None and not isinstance(value, kind):
                raise ValueError(f"{name} must be a {kind.__name__} or None, got {value!r}")
            object.__setattr__(self, name, value if value is not None else kind())
        if isinstance(self.frame_skip, bool) or not isinstance(self.frame_skip, (int, np.integer)) or self.frame_skip < 1:
            raise ValueError(f"frame_skip must be an int >= 1, got {self.frame_skip!r}")
        stages = check_stages(self.stages)
        reward_terms = R.check_reward_terms(self.reward_terms)
        names = [t.name for t in reward_terms]
        for k, st in enumerate(stages, 1):
            unknown = sorted(t for t, w in getattr(st, "reward_weights", {}).items() if t not in names and w != 0)
            if unknown:
                raise ValueError(f"stages[{k - 1}] ({getattr(st, 'name', st)!r}) weighs reward terms {unknown} that "
                                 f"are not among reward_terms {names}")
        if self.object_kind is not None:
            object_kind_index(self.object_kind)   # a ValueError names the kinds
        for name, value in (("variant", check_variants(self.variant)), ("stages", stages),
                            ("stage", check_stage(self.stage, stages)), ("reward_terms", reward_terms),
                            ("frame_skip", int(self.frame_skip))):
            object.__setattr__(self, name, value)

    @classmethod
    def from_arguments(cls, **arguments: Any) -> TaskSettings:
        """The settings of the env's keyword arguments; a ``ValueError`` names a bad or unknown one."""
        unknown = sorted(set(arguments) - {f.name for f in fields(cls)})
        if unknown:
            raise ValueError(f"unknown arguments {unknown}; the task's are {[f.name for f in fields(cls)]} "
                             "(and the single env's render_mode, width, height, camera_name)")
        return cls(**arguments)

    @property
    def object_kind_index(self) -> int | None:
        """The fixed object kind's index in :data:`gym_spacearm.objects.OBJECT_KINDS` (``None``: drawn)."""
        return None if self.object_kind is None else object_kind_index(self.object_kind)

    @property
    def action_dim(self) -> int:
        """7 in ``ee_delta`` mode (twist + gripper), 8 in ``joint`` mode (7 joint deltas + gripper)."""
        return 7 if self.control_mode == "ee_delta" else N_ARM_JOINTS + 1

    def apply_to_model(self, model: mujoco.MjModel) -> None:
        """Write the settings' global model options into ``model``, before a backend copies it: MuJoCo's
        own fluid model on every body for ``air_drag="all"``, else none (the engine applies the air to
        the object, :mod:`gym_spacearm.cabin_air`)."""
        air = self.microgravity_config
        everywhere = air.air_drag == "all"
        model.opt.density = air.air_density if everywhere else 0.0
        model.opt.viscosity = air.air_viscosity if everywhere else 0.0


#: The sites of the gripper's points that can touch the object, where the speed limit holds: the
#: gripper centre and the left and right pad centres first (the frame's tips, in that order), then
#: the pads' ends and the palm face's corners.
CONTACT_POINT_SITES: tuple[str, ...] = ("grip_site", "left_tip", "right_tip", "left_end", "right_end",
                                        "palm_corner_1", "palm_corner_2", "palm_corner_3", "palm_corner_4")
#: The contact sensors of the gripper's parts (net force of each on the object).
GRIPPER_PART_SENSORS: tuple[str, ...] = ("left_finger_contact", "right_finger_contact", "hand_contact")


class ModelIndex:
    """Every id and address the engine needs, looked up by name once."""

    def __init__(self, m: mujoco.MjModel) -> None:
        arm_joints = [m.joint(f"joint{i}").id for i in range(1, N_ARM_JOINTS + 1)]
        self.arm_qadr = np.array([m.jnt_qposadr[j] for j in arm_joints])
        self.arm_dadr = np.array([m.jnt_dofadr[j] for j in arm_joints])
        self.arm_range = m.jnt_range[arm_joints].copy()                       # (7, 2) rad
        self.arm_low = self.arm_range[:, 0]
        self.qpos_scale = 2.0 / (self.arm_range[:, 1] - self.arm_range[:, 0])
        self.arm_act = np.array([m.actuator(f"act_joint{i}").id for i in range(1, N_ARM_JOINTS + 1)])
        self.finger_act = np.array([m.actuator("act_finger_left").id, m.actuator("act_finger_right").id])
        self.finger_qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in ("finger_left", "finger_right")])
        self.finger_dadr = np.array([m.jnt_dofadr[m.joint(n).id] for n in ("finger_left", "finger_right")])
        self.adhesion_act = m.actuator("velcro_adhesion").id
        self.grip_site = m.site("grip_site").id
        self.grip_body = int(m.site_bodyid[self.grip_site])
        self.contact_sites = np.array([m.site(n).id for n in CONTACT_POINT_SITES])
        self.contact_bodies = m.site_bodyid[self.contact_sites].copy()
        # (2, P): 1 where a point moves with the finger's slide (left, right), else 0.
        fingers = [m.body(n).id for n in ("left_finger", "right_finger")]
        self.finger_points = np.stack([self.contact_bodies == f for f in fingers]).astype(float)
        self.grip_root = int(m.body_rootid[self.grip_body])
        self.obj_body = m.body("object").id
        self.obj_root = int(m.body_rootid[self.obj_body])
        obj_joint = m.joint("object_free").id
        self.obj_qadr = int(m.jnt_qposadr[obj_joint])
        self.obj_dadr = int(m.jnt_dofadr[obj_joint])
        self.obj_geom = m.geom("object_geom").id
        self.obj_friction = m.geom_friction[self.obj_geom].copy()
        left, right = (m.sensor_adr[m.sensor(n).id] for n in ("left_pad_contact", "right_pad_contact"))
        # A contact sensor's netforce reading is (found, fx, fy, fz, ...): both pads' forces, (2, 3).
        self.pad_force_idx = np.array([left, right])[:, None] + np.arange(1, 4)
        self.gripper_force_idx = np.array([m.sensor_adr[m.sensor(n).id] for n in GRIPPER_PART_SENSORS])[:, None] \
            + np.arange(1, 4)
        self.cabin_sensor = int(m.sensor_adr[m.sensor("arm_cabin_contact").id])
        # mj_jac's chain: the arm's dofs must be exactly the gripper's ancestors (as they are here).
        chain, dof = [], m.body_dofadr[self.grip_body] + m.body_dofnum[self.grip_body] - 1
        body = self.grip_body
        while dof < 0 and body > 0:
            body = m.body_parentid[body]
            dof = m.body_dofadr[body] + m.body_dofnum[body] - 1
        while dof >= 0:
            chain.append(int(dof))
            dof = m.dof_parentid[dof]
        if sorted(chain) != sorted(self.arm_dadr.tolist()):
            raise ValueError(f"the gripper site's dof chain {sorted(chain)} is not the arm's dofs {self.arm_dadr}")


@dataclass
class StepResult:
    """One engine step, every field ``(N, ...)``.

    :param reward: the weighted sum of the stage's terms; 0 for a diverged world.
    :param terminated: the object left the workspace.
    :param diverged: the physics diverged in this step: the world is to be truncated and reset; its
        observation is its last good one.
    :param errors: world -> what diverged (a MuJoCo warning or a non-finite state).
    :param weighted: ``(N, n_terms)`` weighted terms, ``raw`` the unweighted ones (in the order of
        ``terms``).
    :param flags: ``(N, 3)`` approached, grasped, lifted (order of ``SUCCESS_KEYS``).
    """

    reward: np.ndarray
    terminated: np.ndarray
    diverged: np.ndarray
    errors: dict[int, str]
    weighted: np.ndarray
    raw: np.ndarray
    flags: np.ndarray
    is_success: np.ndarray
    stage: np.ndarray
    lift: np.ndarray
    carry: np.ndarray
    peak_contact_speed: np.ndarray
    peak_pad_force: np.ndarray
    peak_contact_force: np.ndarray
    #: The reward terms' names, in the order of the columns of ``weighted`` and ``raw``.
    terms: tuple[str, ...] = R.REWARD_TERMS

    def info_columns(self) -> dict[str, np.ndarray]:
        """The step's info keys (``reward_<term>``, ``raw_<term>``, the success flags, ``is_success``,
        ``stage``, ``lift``, ``carry``, the episode's peaks of contact-point speed, pad force and
        contact force), each an ``(N,)`` array; ``physics_error`` is in
        :attr:`errors`. The single env takes row 0, the vector env the columns."""
        columns: dict[str, np.ndarray] = {}
        for j, term in enumerate(self.terms):
            columns[f"reward_{term}"] = self.weighted[:, j]
        for j, term in enumerate(self.terms):
            columns[f"raw_{term}"] = self.raw[:, j]
        for j, key in enumerate(SUCCESS_KEYS):
            columns[key] = self.flags[:, j]
        columns.update(is_success=self.is_success, stage=self.stage, lift=self.lift, carry=self.carry,
                       peak_contact_speed=self.peak_contact_speed, peak_pad_force=self.peak_pad_force,
                       peak_contact_force=self.peak_contact_force)
        return columns


class GraspEngine:
    """N worlds of ``SpaceArmGrasp`` on ``backend``; state, observations and results as ``(N, ...)``.

    :param backend: the simulator of N worlds (:class:`~gym_spacearm.backend.BatchBackend` or
        :class:`~gym_spacearm.backend.DataBackend`), made from a model the settings were applied to.
    :param settings: the task.
    :param layouts: the modality layouts (default :data:`gym_spacearm.layout.LAYOUTS`).

    After :meth:`reset`, :attr:`observations` holds each modality's ``(N, dim)`` float32 array and
    :attr:`frame` the last frame (:func:`gym_spacearm.measure.measure`, ``(N, ...)`` arrays).

    The arrays are the backend's kind: numpy for the C backends, torch tensors on the backend's
    device for a backend whose arrays are tensors (:class:`~gym_spacearm.warp_backend.WarpBackend`
    with ``arrays="torch"``, :class:`~gym_spacearm.backend.TorchViews`); the step's arithmetic then
    runs as torch ops there (:mod:`gym_spacearm.ops`), and only a reset's random draws are made on
    the host and written in.
    """

    def __init__(self, backend: SimulationBackend, settings: TaskSettings,
                 layouts: Mapping[str, Layout] = LAYOUTS) -> None:
        self.backend, self.settings = backend, settings
        self.layouts = dict(layouts)
        self.index = ModelIndex(backend.model)
        self.num_worlds = n = backend.num_worlds
        self.control_dt = backend.model.opt.timestep * settings.frame_skip
        self.qpos0 = backend.model.qpos0.copy()
        # Live arrays of the simulator.
        self._qpos, self._qvel, self._ctrl = (backend.state(k) for k in ("qpos", "qvel", "ctrl"))
        #: The arrays' namespace (numpy, or torch on the backend's device).
        self.xp = namespace(self._qpos)
        self._site_xpos, self._site_xquat = backend.output("site_xpos"), backend.output("site_xquat")
        self._xpos, self._xquat, self._xipos = (backend.output(k) for k in ("xpos", "xquat", "xipos"))
        self._xiquat, self._xfrc_applied = backend.output("xiquat"), backend.state("xfrc_applied")
        self._cvel, self._cdof = backend.output("cvel"), backend.output("cdof")
        self._subtree_com, self._sensordata = backend.output("subtree_com"), backend.output("sensordata")
        self._body_mass = backend.model_field("body_mass")
        self._body_inertia = backend.model_field("body_inertia")
        self._geom_size = backend.model_field("geom_size")
        self._geom_rbound = backend.model_field("geom_rbound")
        self._geom_aabb = backend.model_field("geom_aabb")
        self._geom_rgba = backend.model_field("geom_rgba")
        self._geom_friction = backend.model_field("geom_friction")
        self._gainprm = backend.model_field("actuator_gainprm")
        # Constants of the task, as arrays (on the backend's device); the object kinds' on the host,
        # where a reset draws.
        dev = self.device_array
        self._term_names = tuple(t.name for t in settings.reward_terms)
        self._weights = dev(np.array([[s.weight(t) for t in self._term_names] for s in settings.stages]))
        self._success_index = dev(np.array([SUCCESS_KEYS.index(s.success_key) for s in settings.stages]))
        self._kind_side = np.array([k.side for k in OBJECT_KINDS])
        self._kind_mass = np.array([k.mass for k in OBJECT_KINDS])
        self._kind_rgba = np.array([k.rgba for k in OBJECT_KINDS])
        self._rows = dev(np.arange(n))
        ix = self.index
        self._arm_range, self._arm_low, self._qpos_scale = dev(ix.arm_range), dev(ix.arm_low), dev(ix.qpos_scale)
        self._divergence_ids = dev(_DIVERGENCE_IDS)
        # The index arrays a step reads with, on the device (the model's ids, :class:`ModelIndex`).
        (self._arm_qadr, self._arm_dadr, self._pad_force_idx, self._arm_act, self._finger_act,
         self._contact_sites, self._contact_bodies, self._finger_points, self._gripper_force_idx, self._finger_dadr) = (
            dev(getattr(ix, name)) for name in ("arm_qadr", "arm_dadr", "pad_force_idx", "arm_act",
                                                "finger_act", "contact_sites", "contact_bodies", "finger_points",
                                                "gripper_force_idx", "finger_dadr"))
        # The one episode state.
        self.pending_stage = np.full(n, settings.stage)   # host: read only at a reset
        self.stage = dev(np.full(n, settings.stage))
        self.conditions: list[Conditions] = [Conditions(settings.variant[0], 0)] * n
        self.side = dev(np.zeros(n))
        # The constants of the air's wrench on each world's object (cabin_air.wrench_coefficients).
        self.air_coefficients = tuple(dev(c) for c in wrench_coefficients(np.ones((n, 3)), 0.0, 0.0))
        self._quat_to_matrix = dev(QUAT_TO_MATRIX)
        self.air_wrench = dev(np.zeros((n, 6)))  # the air's [force N, torque N m] in xfrc_applied now
        self.object_start = dev(np.zeros((n, 3)))
        self.hold_origin = dev(np.full(n, np.nan))
        self.previous_action = dev(np.zeros((n, settings.action_dim)))
        self.success_latched = dev(np.zeros(n, dtype=bool))
        self.peak_contact_speed = dev(np.zeros(n))
        self.peak_pad_force = dev(np.zeros(n))
        self.peak_contact_force = dev(np.zeros(n))
        self.observations = {m: dev(np.zeros((n, len(self.layouts[m])), dtype=np.float32)) for m in MODALITIES}
        self.frame: dict[str, Any] = {}
        # What each world's speed and separation monitor uses: the last frame's p_obj - p_mid (m) and
        # object velocity (m/s).
        self._target_offset = dev(np.zeros((n, 3)))
        self._target_velocity = dev(np.zeros((n, 3)))

    # ------------------------------------------------------------------ arrays
    def device_array(self, values: np.ndarray):
        """A host array as one of the engine's (itself for numpy; a tensor on the backend's device)."""
        return values if self.xp is NUMPY else self.xp.asarray(values, self._qpos)

    def _put(self, target, index, values) -> None:
        """``target[index] = values`` for host ``values`` (converted to ``target``'s dtype and device)."""
        if self.xp is NUMPY:
            target[index] = values
        else:
            target[index] = self.xp.asarray(np.asarray(values), target).to(target.dtype)

    # ------------------------------------------------------------------ curriculum
    def set_stage(self, stage: int, ids: np.ndarray | None = None) -> None:
        """Select the stage of worlds ``ids`` (all by default) from their next reset."""
        stage = check_stage(stage, self.settings.stages)
        self.pending_stage[slice(None) if ids is None else ids] = stage

    # ------------------------------------------------------------------ reset
    def reset(self, ids: np.ndarray, rngs: Sequence[np.random.Generator],
              options: Mapping[str, Any] | None = None) -> None:
        """Start new episodes in worlds ``ids`` (sorted, unique), drawing from ``rngs`` (one per id).

        The other worlds are untouched; the frame and observations of every world are current after it.
        """
        s = self.settings
        draws = [draw_start(rng, s.variant, s.object_kind_index, s.microgravity_config, s.reset_config, options)
                 for rng in rngs]
        self._write_start(np.asarray(ids), draws)

    def _write_start(self, ids: np.ndarray, draws: list[StartDraw]) -> None:
        s, ix, b = self.settings, self.index, self.backend
        conditions = [d.conditions for d in draws]
        kind = np.array([c.kind for c in conditions])
        mass_scale = np.array([c.mass_scale for c in conditions])
        friction_scale = np.array([c.friction_scale for c in conditions])
        float_height = np.array([c.float_height for c in conditions])
        attached = np.array([c.variant == "velcro" for c in conditions])
        b.reset(ids)
        # The object: its kind's size, mass, inertia and colour, the scales and the velcro.
        side = self._kind_side[kind]
        half = side / 2.0
        mass = self._kind_mass[kind] * mass_scale
        g, body, put = ix.obj_geom, ix.obj_body, self._put
        put(self._geom_size, (ids, g), half[:, None])
        put(self._geom_rbound, (ids, g), math.sqrt(3.0) * half)
        put(self._geom_aabb, (ids, g, slice(3, None)), half[:, None])
        put(self._geom_rgba, (ids, g), self._kind_rgba[kind])
        friction = np.repeat(ix.obj_friction[None], len(ids), axis=0)
        friction[:, 0] *= friction_scale
        put(self._geom_friction, (ids, g), friction)
        put(self._body_mass, (ids, body), mass)
        inertia = mass * side ** 2 / 6.0                # kg m^2: a uniform cube's, about every axis
        put(self._body_inertia, (ids, body), inertia[:, None])
        put(self._gainprm, (ids, ix.adhesion_act, 0), mass * s.microgravity_config.velcro_hold_acceleration)
        # Mass-dependent constants (body_invweight0, ...) that the constraint solver scales by.
        b.set_const(ids)
        # The start state.
        qpos = np.repeat(self.qpos0[None], len(ids), axis=0)
        qpos[:, ix.arm_qadr] = HOME_ARM_QPOS + np.array([d.joint_noise for d in draws])
        qpos[:, ix.finger_qadr] = s.control_config.finger_opening
        a = ix.obj_qadr
        qpos[:, a:a + 2] = [d.object_xy for d in draws]
        qpos[:, a + 2] = PAD_TOP + float_height + [half_height(d.object_quat, k) for d, k in zip(draws, side, strict=True)]
        qpos[:, a + 3:a + 7] = [d.object_quat for d in draws]
        qvel = np.zeros((len(ids), self._qvel.shape[1]))
        qvel[:, ix.obj_dadr:ix.obj_dadr + 6] = [d.object_velocity for d in draws]
        put(self._qpos, ids, qpos)
        put(self._qvel, ids, qvel)
        b.forward(ids)
        ctrl = self.xp.to_numpy(self._ctrl[ids])   # a host copy of the worlds' controls, filled and written back
        ctrl[:, ix.arm_act] = qpos[:, ix.arm_qadr]
        ctrl[:, ix.finger_act] = s.control_config.finger_opening
        ctrl[:, ix.adhesion_act] = attached
        put(self._ctrl, ids, ctrl)
        # The episode state.
        put(self.stage, ids, self.pending_stage[ids])
        for i, c in zip(ids.tolist(), conditions, strict=True):
            self.conditions[i] = c
        put(self.side, ids, side)
        air = s.microgravity_config
        box = inertia_box(mass, np.repeat(inertia[:, None], 3, axis=1))
        for target, values in zip(self.air_coefficients, wrench_coefficients(box, air.air_density, air.air_viscosity),
                                  strict=True):
            put(target, ids, values)
        self.object_start[ids] = self._xpos[ids, body]
        self.hold_origin[ids] = np.nan
        self.air_wrench[ids] = 0.0                # the reset cleared xfrc_applied
        self.previous_action[ids] = 0.0
        self.success_latched[ids] = False
        self.peak_contact_speed[ids] = 0.0
        self.peak_pad_force[ids] = 0.0
        self.peak_contact_force[ids] = 0.0
        put(self.observations["semantic"], ids, self.layouts["semantic"].pack(
            {"kind_onehot": np.eye(len(OBJECT_KINDS))[kind], "side": side, "mass": mass, "attached": attached},
            (len(ids),)))
        # Every world's frame and observation, current (the others' are unchanged by a forward of ids).
        frame = self._measure()
        self.frame = frame
        live = np.zeros(self.num_worlds, dtype=bool)
        live[ids] = True
        self._commit_frame(frame, self.device_array(live))

    # ------------------------------------------------------------------ step
    def step(self, actions: np.ndarray) -> StepResult:
        """Advance every world by one control step with ``actions`` ``(N, action_dim)`` (checked, clipped)."""
        s, xp = self.settings, self.xp
        self.apply_controls(actions)
        self.apply_cabin_air()
        self.backend.step(s.frame_skip)
        diverged, errors = self._divergence()
        with xp.errstate(invalid="ignore", over="ignore"):  # a diverged world may hold NaN: it is masked
            f = self._measure()
            flags = xp.concatenate([f[k][:, None] for k in SUCCESS_KEYS], axis=-1)       # (N, 3)
            success = flags[self._rows, self._success_index[self.stage - 1]]
            context = R.RewardContext(f, actions, self.previous_action, success, s.reward_config)
            raw_terms = xp.concatenate([self._term_column(term, context) for term in s.reward_terms], axis=-1)
        weighted = raw_terms * self._weights[self.stage - 1]
        live = ~diverged
        if errors:  # a diverged world scores nothing and keeps its last observation and frame
            weighted[diverged] = 0.0
            raw_terms[diverged] = 0.0
            flags[diverged] = False
            success[diverged] = False
            for key, value in self.frame.items():
                f[key] = xp.where(diverged.reshape((-1,) + (1,) * (value.ndim - 1)), value, f[key])
        self.success_latched |= success
        self.previous_action[:] = actions
        self.frame = f
        self._commit_frame(f, live)
        return StepResult(
            # sequential, in the terms' order (``sum`` over the terms, as a reader adds them up)
            reward=xp.cumsum(weighted, axis=-1)[:, -1], terminated=f["out_of_workspace"] & live, diverged=diverged,
            errors=errors,
            weighted=weighted, raw=raw_terms, flags=flags, is_success=self.success_latched & live,
            stage=xp.copy(self.stage), lift=xp.where(diverged, 0.0, f["lift"]),
            carry=xp.where(diverged, 0.0, f["carry"]),
            peak_contact_speed=xp.copy(self.peak_contact_speed), peak_pad_force=xp.copy(self.peak_pad_force),
            peak_contact_force=xp.copy(self.peak_contact_force),
            terms=self._term_names)

    def _term_column(self, term: R.RewardTerm, context: R.RewardContext) -> Any:
        """One term's values as an ``(N, 1)`` column; a ``ValueError`` names a term of another shape."""
        values = term(context)
        if getattr(values, "shape", None) != (self.num_worlds,):
            raise ValueError(f"reward term {term.name!r} must return one value per world, shape "
                             f"({self.num_worlds},), got {getattr(values, 'shape', type(values).__name__)}")
        return values[:, None]

    def apply_controls(self, actions: np.ndarray) -> None:
        """Write the servo targets of ``actions`` ``(N, action_dim)`` (clipped) into every world's
        controls: the control law on the last frame and the current Jacobian; physics is not stepped."""
        s, cc, xp = self.settings, self.settings.control_config, self.xp
        fingers_now = self._ctrl[:, self._finger_act]
        fingers = finger_servo_targets(fingers_now, finger_command(actions, cc), cc, self.control_dt)
        # How far each contact point may slide with its finger this step: the commanded step or the
        # finger's current speed (the servo's lag or catch-up), whichever is larger.
        moving = xp.maximum(xp.abs(fingers - fingers_now), xp.abs(self._qvel[:, self._finger_dadr]) * self.control_dt)
        slide = moving @ self._finger_points
        points = self._site_xpos[:, self._contact_sites]
        arm_target, _ = joint_targets(
            actions, self._qpos[:, self._arm_qadr], self._ctrl[:, self._arm_act], self._jacobian(), cc,
            self._arm_range, self.control_dt, s.control_mode, self._target_offset, self._target_velocity,
            point_offsets=points - points[:, :1], point_motion=slide)
        self._ctrl[:, self._arm_act] = arm_target
        self._ctrl[:, self._finger_act] = fingers

    def apply_cabin_air(self) -> None:
        """Add the air's wrench on the object (at the last frame's velocity) to its ``xfrc_applied``, in
        place of the last step's, where ``air_drag="object"``; held over the control step's substeps
        (:mod:`gym_spacearm.cabin_air`). A force a user applies there is kept."""
        air = self.settings.microgravity_config
        if air.air_drag != "object" or not self.frame:
            return
        f, body = self.frame, self.index.obj_body
        wrench = object_air_wrench(self._xiquat[:, body], f["obj_angvel"], f["obj_linvel"], self.air_coefficients,
                                   self._quat_to_matrix)
        self._xfrc_applied[:, body] += wrench - self.air_wrench
        self.air_wrench[:] = wrench

    def _commit_frame(self, f: dict[str, Any], live: np.ndarray) -> None:
        """Carry frame ``f`` into the episode state and observations of the ``live`` worlds."""
        xp = self.xp
        rows = slice(None) if live.all() else live        # every world: views, not fancy-index copies
        self.hold_origin[rows] = f["hold_origin"][rows]
        self._target_offset[rows] = (f["p_obj"] - f["p_mid"])[rows]
        self._target_velocity[rows] = f["obj_linvel"][rows]
        self.peak_contact_speed[rows] = xp.maximum(self.peak_contact_speed, f["contact_speed"])[rows]
        self.peak_pad_force[rows] = xp.maximum(self.peak_pad_force, f["pad_force_max"])[rows]
        self.peak_contact_force[rows] = xp.maximum(self.peak_contact_force, f["contact_force_max"])[rows]
        for m in ("geometry", "tactile"):
            layout, observation = self.layouts[m], self.observations[m]
            value = clip(f[m], layout.low, layout.high)[rows]
            observation[rows] = value if xp is NUMPY else value.to(observation.dtype)

    def _divergence(self) -> tuple[np.ndarray, dict[int, str]]:
        """``(N,)`` whether each world diverged in the last step, and what happened, by world."""
        counts = self.backend.warnings()[:, self._divergence_ids]
        warned = counts.any(axis=1)
        finite = self.xp.isfinite(self._qpos.sum(-1) + self._qvel.sum(-1))
        diverged = warned | ~finite
        if not diverged.any():
            return diverged, {}
        to_host = self.xp.to_numpy
        time, counts, warned = to_host(self.backend.time()), to_host(counts), to_host(warned)
        errors = {}
        for i in np.flatnonzero(to_host(diverged)).tolist():   # only the worlds that diverged, to name the cause
            if warned[i]:
                name = DIVERGENCE_WARNINGS[int(np.flatnonzero(counts[i])[0])].name
                errors[i] = f"MuJoCo warning {name} at t={time[i]:.3f}s"
            else:
                errors[i] = f"non-finite state at t={time[i]:.3f}s"
        return diverged, errors

    # ------------------------------------------------------------------ read-out
    def _jacobian(self) -> np.ndarray:
        """``(N, 6, 7)`` the gripper centre's Jacobian over the arm joints (translation rows first),
        from the last forward pass: ``mj_jacSite``'s arithmetic on the batch."""
        ix = self.index
        cdof = self._cdof[:, self._arm_dadr]                                        # (N, 7, 6)
        offset = self._site_xpos[:, ix.grip_site] - self._subtree_com[:, ix.grip_root]  # (N, 3)
        jacp = cdof[..., 3:] + cross(cdof[..., :3], offset[:, None, :])
        xp = self.xp
        return xp.ascontiguousarray(xp.swapaxes(xp.concatenate([jacp, cdof[..., :3]], axis=-1), -1, -2))

    def _velocity(self, body: int, root: int, point: np.ndarray) -> np.ndarray:
        """``(N, 6)`` ``[angular, linear]`` world-frame velocity of ``point`` on ``body``: the
        arithmetic of ``mj_objectVelocity`` (``flg_local = 0``) on the batch."""
        cvel = self._cvel[:, body]
        linear = cvel[:, 3:] - cross(point - self._subtree_com[:, root], cvel[:, :3])
        return self.xp.concatenate([cvel[:, :3], linear], axis=-1)

    def _read(self) -> Readings:
        ix = self.index
        obj = ix.obj_body
        points, point_cvel = self._site_xpos[:, self._contact_sites], self._cvel[:, self._contact_bodies]
        point_linvel = point_cvel[..., 3:] - cross(points - self._subtree_com[:, ix.grip_root][:, None],
                                                   point_cvel[..., :3])
        return Readings(
            tips=points[:, :3], grip_quat=self._site_xquat[:, ix.grip_site],
            obj_pos=self._xpos[:, obj], obj_quat=self._xquat[:, obj],
            obj_vel=self._velocity(obj, ix.obj_root, self._xipos[:, obj]),
            grip_vel=self._velocity(ix.grip_body, ix.grip_root, self._site_xpos[:, ix.grip_site]),
            contact_point_vel=point_linvel, gripper_forces=self._sensordata[:, self._gripper_force_idx],
            arm_qpos=self._qpos[:, self._arm_qadr], pad_forces=self._sensordata[:, self._pad_force_idx],
            cabin_force=self._sensordata[:, ix.cabin_sensor])

    def _measure(self) -> dict[str, Any]:
        """The frame of every world's current outputs (nothing is committed)."""
        return measure(self._read(), self.object_start, self.hold_origin, self.side, self._arm_low, self._qpos_scale,
                       self.settings.reward_config, self.layouts)

    def remeasure(self) -> dict[str, Any]:
        """Recompute :attr:`frame` from the simulator's current outputs, for a caller that changed the
        state itself (and ran ``mj_forward``); the episode state is not advanced."""
        self.frame = self._measure()
        return self.frame

    @property
    def object_mass(self) -> np.ndarray:
        """``(N,)`` kg, each world's object mass (its kind's, times the reset's mass scale)."""
        return self.xp.copy(self._body_mass[:, self.index.obj_body])

    def world_frame(self, world: int) -> dict[str, Any]:
        """World ``world``'s last frame: every entry of :attr:`frame` at that row, as copies."""
        return {key: self.xp.to_numpy(value[world]) for key, value in self.frame.items()}
