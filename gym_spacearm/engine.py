"""The step engine: N worlds of the grasp task as ``(N, ...)`` arrays, the single env included (N = 1).

:class:`GraspEngine` owns the whole task over a :mod:`~gym_spacearm.backend` of N worlds: the
control law (IK on the Jacobian, :func:`gym_spacearm.kernels.world_control`), physics
(``backend.step``), the read-out of poses, velocities and contact sensors, the frame
(:func:`gym_spacearm.kernels.world_frame`), the reward terms of eqs. (2)-(6), success flags,
observations and resets. The task's arithmetic is compiled per world (:mod:`gym_spacearm.kernels`)
and runs for every world in one call; there is one episode state, kept here, and nothing else holds
a copy of it.

The per-world Python left runs for the worlds that reset (one step in 400 per world), not on every
step: the random draw (:func:`gym_spacearm.start.draw_start`; each world owns its generator, so that
world ``i`` reproduces a single env seeded alike) and the bookkeeping of what was drawn
(:attr:`GraspEngine.conditions`); and, for a world that diverged, the message naming the cause.

:class:`~gym_spacearm.env.SpaceArmGraspEnv` is this engine with N = 1 behind ``gymnasium.Env``;
:class:`~gym_spacearm.vector.SpaceArmGraspVectorEnv` is it with N worlds behind ``VectorEnv``.
"""

from __future__ import annotations

import functools
import math
import operator
from dataclasses import dataclass, fields
from typing import Any, Mapping, Sequence

import mujoco
import numpy as np

from gym_spacearm import kernels as K
from gym_spacearm import rewards as R
from gym_spacearm.backend import SimulationBackend
from gym_spacearm.cabin_air import inertia_box, wrench_coefficients
from gym_spacearm.control import CONTROL_MODES, HOME_ARM_QPOS, N_ARM_JOINTS, ControlConfig
from gym_spacearm.curriculum import DEFAULT_STAGE, DEFAULT_STAGES, SUCCESS_KEYS, Stage, check_stage, check_stages
from gym_spacearm.launch import CudaLaunch, HostLaunch, launch_for
from gym_spacearm.layout import LAYOUTS, MODALITIES, Layout
from gym_spacearm.microgravity import DEFAULT_VARIANTS, Conditions, MicrogravityConfig, check_variants
from gym_spacearm.objects import OBJECT_KINDS, object_kind_index
from gym_spacearm.ops import NUMPY, namespace
from gym_spacearm.start import PAD_TOP, ResetConfig, StartDraw, draw_start, half_height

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


class StepResult:
    """One engine step, every field ``(N, ...)``: views of the compiled step's two result blocks
    (:func:`gym_spacearm.kernels.settle_worlds`), made when read.

    :attr reward: the weighted sum of the stage's terms; 0 for a diverged world.
    :attr terminated: the object left the workspace.
    :attr diverged: the physics diverged in this step: the world is to be truncated and reset; its
        observation is its last good one.
    :attr errors: world -> what diverged (a MuJoCo warning or a non-finite state).
    :attr weighted: ``(N, n_terms)`` weighted terms, ``raw`` the unweighted ones (in the order of
        ``terms``).
    :attr flags: ``(N, 3)`` approached, grasped, lifted (order of ``SUCCESS_KEYS``).
    :attr is_success: the stage's success reached in this episode so far; ``stage`` each world's stage;
        ``lift`` and ``carry`` (m) the frame's; ``peak_contact_speed`` (m/s), ``peak_pad_force`` and
        ``peak_contact_force`` (N) the episode's peaks so far.
    """

    __slots__ = ("floats", "bits", "stage", "errors", "terms", "_public")

    def __init__(self, floats: np.ndarray, bits: np.ndarray, stage: np.ndarray, errors: dict[int, str],
                 terms: tuple[str, ...] = R.REWARD_TERMS, public: Any = None) -> None:
        #: ``(N, 2 n_terms + 6)``: raw terms, weighted terms, then :data:`gym_spacearm.kernels.STEP_FLOATS`.
        self.floats = floats
        #: ``(N, 6)``: :data:`gym_spacearm.kernels.STEP_BITS`.
        self.bits = bits
        self.errors, self.terms = errors, terms
        self._public = public
        self.stage = self._show(stage)

    def _show(self, values: np.ndarray):
        return values if self._public is None else self._public(values)

    def _float(self, column: int):
        return self._show(self.floats[:, 2 * len(self.terms) + column])

    @property
    def raw(self):
        return self._show(self.floats[:, :len(self.terms)])

    @property
    def weighted(self):
        return self._show(self.floats[:, len(self.terms):2 * len(self.terms)])

    @property
    def reward(self):
        return self._float(K.O_REWARD)

    @property
    def lift(self):
        return self._float(K.O_LIFT)

    @property
    def carry(self):
        return self._float(K.O_CARRY)

    @property
    def peak_contact_speed(self):
        return self._float(K.O_PEAKS)

    @property
    def peak_pad_force(self):
        return self._float(K.O_PEAKS + 1)

    @property
    def peak_contact_force(self):
        return self._float(K.O_PEAKS + 2)

    @property
    def flags(self):
        return self._show(self.bits[:, :len(SUCCESS_KEYS)])

    @property
    def terminated(self):
        return self._show(self.bits[:, K.B_TERMINATED])

    @property
    def is_success(self):
        return self._show(self.bits[:, K.B_SUCCESS])

    @property
    def diverged(self):
        return self._show(self.bits[:, K.B_DIVERGED])

    def info_columns(self) -> dict[str, np.ndarray]:
        """The step's info keys (``reward_<term>``, ``raw_<term>``, the success flags, ``is_success``,
        ``stage``, ``lift``, ``carry``, the episode's peaks of contact-point speed, pad force and
        contact force), each an ``(N,)`` array; ``physics_error`` is in
        :attr:`errors`. The single env takes row 0 (:meth:`world_info`), the vector env the columns."""
        positions, at_bits = _row_positions(self.terms), self.floats.shape[1]
        return {key: self.stage if key == "stage" else
                self._show(self.floats[:, at] if at < at_bits else self.bits[:, at - at_bits])
                for key, at in positions.items()}

    def world_info(self, world: int = 0) -> dict[str, Any]:
        """World ``world``'s info keys (those of :meth:`info_columns`) as Python numbers."""
        return self.world_step(world)[3]

    def world_step(self, world: int = 0) -> tuple[float, bool, bool, dict[str, Any]]:
        """World ``world``'s reward, terminated, diverged and info (:meth:`world_info`) as Python
        numbers, from one read of its row (what a single env returns each step)."""
        keys, columns, reward, terminated, diverged = _world_layout(self.terms)
        row = self.floats[world].tolist() + self.bits[world].tolist()
        row.append(int(self.stage[world]))
        return row[reward], row[terminated], row[diverged], dict(zip(keys, columns(row), strict=True))


@functools.lru_cache(maxsize=16)
def _row_positions(terms: tuple[str, ...]) -> dict[str, int]:
    """Each info key's position in one world's row (its floats, then its bits, then its stage), in
    :meth:`StepResult.info_columns`'s order (the weighted terms, the raw terms, the success flags,
    ``is_success``, ``stage``, ``lift``, ``carry``, the peaks)."""
    t = len(terms)
    base, bits = 2 * t, 2 * t + len(K.STEP_FLOATS)
    position = {name: (t + j if j < t else j - t) for j, name in enumerate(_info_names(terms))}
    position.update({key: bits + j for j, key in enumerate(SUCCESS_KEYS)})
    position.update(is_success=bits + K.B_SUCCESS, stage=bits + len(K.STEP_BITS), lift=base + K.O_LIFT,
                    carry=base + K.O_CARRY, peak_contact_speed=base + K.O_PEAKS,
                    peak_pad_force=base + K.O_PEAKS + 1, peak_contact_force=base + K.O_PEAKS + 2)
    return position


@functools.lru_cache(maxsize=16)
def _world_layout(terms: tuple[str, ...]) -> tuple[tuple[str, ...], Any, int, int, int]:
    """For :meth:`StepResult.world_step`: the info keys, a getter of their values from one world's
    row (:func:`_row_positions`), and the row's positions of the reward, the terminated and the
    diverged bit."""
    position = _row_positions(terms)
    base, bits = 2 * len(terms), 2 * len(terms) + len(K.STEP_FLOATS)
    return (tuple(position), operator.itemgetter(*position.values()), base + K.O_REWARD,
            bits + K.B_TERMINATED, bits + K.B_DIVERGED)


@functools.lru_cache(maxsize=16)
def _info_names(terms: tuple[str, ...]) -> tuple[str, ...]:
    """The info keys of the weighted then the raw terms."""
    return tuple(f"reward_{term}" for term in terms) + tuple(f"raw_{term}" for term in terms)


class GraspEngine:
    """N worlds of ``SpaceArmGrasp`` on ``backend``; state, observations and results as ``(N, ...)``.

    :param backend: the simulator of N worlds (:class:`~gym_spacearm.backend.BatchBackend` or
        :class:`~gym_spacearm.backend.DataBackend`), made from a model the settings were applied to.
    :param settings: the task.
    :param layouts: the modality layouts (default :data:`gym_spacearm.layout.LAYOUTS`).
    :param launch: where the compiled step runs (:mod:`gym_spacearm.launch`; default: where the
        backend's arrays are).

    After :meth:`reset`, :attr:`observations` holds each modality's ``(N, dim)`` float32 array and
    :attr:`frame` the last frame (:func:`gym_spacearm.kernels.world_frame`, ``(N, ...)`` arrays).

    The arrays are the backend's kind: numpy for the C backends, torch tensors for a backend whose
    arrays are tensors (:class:`~gym_spacearm.warp_backend.WarpBackend` with ``arrays="torch"``,
    :class:`~gym_spacearm.backend.TorchViews`). A step is three compiled calls of
    :mod:`gym_spacearm.kernels`' world functions around the physics: on the host for numpy arrays
    and CPU tensors (read in place), one CUDA thread per world for tensors on a GPU
    (:mod:`gym_spacearm.launch`); only a reset's random draws are made on the host and written in.
    """

    def __init__(self, backend: SimulationBackend, settings: TaskSettings,
                 layouts: Mapping[str, Layout] = LAYOUTS, launch: HostLaunch | CudaLaunch | None = None) -> None:
        self.backend, self.settings = backend, settings
        self.layouts = dict(layouts)
        self.index = ix = ModelIndex(backend.model)
        self.num_worlds = n = backend.num_worlds
        self.control_dt = backend.model.opt.timestep * settings.frame_skip
        self.qpos0 = backend.model.qpos0.copy()
        # Live arrays of the simulator, as the backend gives them (for a reset's writes) ...
        self._qpos, self._qvel, self._ctrl = (backend.state(k) for k in ("qpos", "qvel", "ctrl"))
        #: The arrays' namespace (numpy, or torch for a backend whose arrays are tensors).
        self.xp = namespace(self._qpos)
        self._xpos, self._xfrc_applied = backend.output("xpos"), backend.state("xfrc_applied")
        self._body_mass = backend.model_field("body_mass")
        self._body_inertia = backend.model_field("body_inertia")
        self._geom_size = backend.model_field("geom_size")
        self._geom_rbound = backend.model_field("geom_rbound")
        self._geom_aabb = backend.model_field("geom_aabb")
        self._geom_rgba = backend.model_field("geom_rgba")
        self._geom_friction = backend.model_field("geom_friction")
        self._gainprm = backend.model_field("actuator_gainprm")
        # ... and as the compiled step reads and writes them: numpy views of the same memory on the
        # host, the tensors themselves on a CUDA device.
        self._launch = L = launch if launch is not None else launch_for(self._qpos)
        sim = {name: L.view(backend.state(name)) for name in ("qpos", "qvel", "ctrl", "xfrc_applied")}
        sim.update({name: L.view(backend.output(name)) for name in (
            "site_xpos", "site_xquat", "xpos", "xquat", "xipos", "xiquat", "cvel", "cdof", "subtree_com", "sensordata")})
        self._sim = sim
        # Constants of the task, where the step runs.
        self._term_names = tuple(t.name for t in settings.reward_terms)
        self._weights_host = np.array([[s.weight(t) for t in self._term_names] for s in settings.stages])
        self._weights = L.array(self._weights_host)
        self._success_index_host = np.array([SUCCESS_KEYS.index(s.success_key) for s in settings.stages])
        self._success_index = L.array(self._success_index_host)
        # Each term's column among the built-in ones (-1: a user's term, computed on the frame).
        builtin = {t.name: k for k, t in enumerate(R.DEFAULT_REWARD_TERMS)}
        term_columns = np.array([builtin[t.name] if t in R.DEFAULT_REWARD_TERMS else -1 for t in settings.reward_terms])
        self._term_columns_host, self._term_columns = term_columns, L.array(term_columns)
        self._user_terms = bool((term_columns < 0).any())   # a user's term is among them: weighed on the host
        self._kind_side = np.array([k.side for k in OBJECT_KINDS])
        self._kind_mass = np.array([k.mass for k in OBJECT_KINDS])
        self._kind_rgba = np.array([k.rgba for k in OBJECT_KINDS])
        self._reward_vector = L.array(K.config_vector(settings.reward_config))
        self._control_vector = L.array(K.config_vector(settings.control_config))
        self._divergence_ids = L.array(_DIVERGENCE_IDS)
        self._bodies = L.array([ix.grip_body, ix.grip_root, ix.obj_body, ix.obj_root, ix.cabin_sensor])
        self._ix = {name: L.array(getattr(ix, name)) for name in (
            "arm_qadr", "arm_dadr", "arm_act", "arm_range", "arm_low", "qpos_scale", "finger_act", "finger_dadr",
            "finger_points", "contact_sites", "contact_bodies", "pad_force_idx", "gripper_force_idx")}
        observation_columns = []
        for m in ("geometry", "tactile"):
            layout = self.layouts[m]
            unknown = [name for name, *_ in layout.entries if name not in K.FRAME_COLUMNS]
            if unknown:
                raise ValueError(f"layouts[{m!r}] names {unknown}, which are not quantities of the frame; "
                                 f"the frame's are {sorted(K.FRAME_COLUMNS)}")
            columns = np.concatenate([K.FRAME_COLUMNS[name] + np.arange(size) for name, size, *_ in layout.entries])
            observation_columns.append((L.array(columns), L.array(layout.low, float), L.array(layout.high, float)))
        #: Each of the geometry and tactile observations' slots: its frame column and bounds.
        self._observation_columns = tuple(observation_columns)
        # The one episode state, where the step runs (a host tensor backend's users see it through
        # tensors over the same memory).
        self.pending_stage = np.full(n, settings.stage)   # read only at a reset, on the host
        self._stage = L.array(np.full(n, settings.stage))
        self.conditions: list[Conditions] = [Conditions(settings.variant[0], 0)] * n
        self._side = L.array(np.zeros(n))
        # The constants of the air's wrench on each world's object (cabin_air.wrench_coefficients).
        self._air_coefficients = tuple(L.array(c) for c in wrench_coefficients(np.ones((n, 3)), 0.0, 0.0))
        self._air_wrench = L.array(np.zeros((n, 6)))  # the air's [force N, torque N m] in xfrc_applied now
        self._object_start = L.array(np.zeros((n, 3)))
        self._hold_origin = L.array(np.full(n, np.nan))
        self._previous_action = L.array(np.zeros((n, settings.action_dim)))
        self._success_latched = L.array(np.zeros(n, dtype=bool))
        self._peaks = L.array(np.zeros((n, 3)))      # the episode's peak contact speed, pad force, contact force
        self._observations = {m: L.array(np.zeros((n, len(self.layouts[m])), dtype=np.float32)) for m in MODALITIES}
        # What each world's speed and separation monitor uses: the last frame's p_obj - p_mid (m) and
        # object velocity (m/s).
        self._target_offset = L.array(np.zeros((n, 3)))
        self._target_velocity = L.array(np.zeros((n, 3)))
        # The frame, and a step's results, in buffers the compiled step fills.
        self._frame = L.array(np.zeros((n, K.FRAME_WIDTH)))
        self._flags = L.array(np.zeros((n, len(K.FLAG_FIELDS)), dtype=bool))
        self._builtin = L.array(np.zeros((n, len(R.DEFAULT_REWARD_TERMS))))
        self._measured = False
        public = L.public
        self.observations = {m: public(v) for m, v in self._observations.items()}
        self.frame: dict[str, Any] = {}
        for name, width in K.FRAME_FIELDS:
            c = K.FRAME_COLUMNS[name]
            self.frame[name] = public(self._frame[:, c] if width == 1 else self._frame[:, c:c + width])
        for k, name in enumerate(K.FLAG_FIELDS):
            self.frame[name] = public(self._flags[:, k])
        (self.stage, self.side, self.hold_origin, self.object_start, self.previous_action, self.success_latched,
         self.air_wrench) = (public(a) for a in (self._stage, self._side, self._hold_origin, self._object_start,
                                                 self._previous_action, self._success_latched, self._air_wrench))
        self.air_coefficients = tuple(public(c) for c in self._air_coefficients)
        self._bind_kernels()

    def _bind_kernels(self) -> None:
        """This engine's launchers, and the arrays each call passes them (the same objects for the
        engine's life: every state array is written in place)."""
        sim, ix, c = self._sim, self.index, self._ix
        self._kernels = self._launch.kernels()
        (geo_cols, geo_low, geo_high), (tac_cols, tac_low, tac_high) = self._observation_columns
        self._control_args = (
            sim["qpos"], sim["qvel"], sim["ctrl"], sim["site_xpos"], sim["cdof"], sim["subtree_com"], sim["xiquat"],
            sim["xfrc_applied"], self._target_offset, self._target_velocity, self._frame, self._air_coefficients[0],
            self._air_coefficients[1], self._air_wrench, c["arm_qadr"], c["arm_dadr"], c["arm_act"], c["arm_range"],
            c["finger_act"], c["finger_dadr"], c["finger_points"], c["contact_sites"], ix.grip_root, ix.obj_body,
            self._control_vector, self.control_dt, self.settings.control_mode == "joint")
        readout = (c["contact_sites"], c["contact_bodies"], c["pad_force_idx"], c["gripper_force_idx"], c["arm_qadr"],
                   c["arm_low"], c["qpos_scale"], self._bodies, self._object_start, self._hold_origin, self._side,
                   self._reward_vector, self._frame, self._flags, self._target_offset, self._target_velocity,
                   self._peaks, self._observations["geometry"], geo_cols, geo_low, geo_high,
                   self._observations["tactile"], tac_cols, tac_low, tac_high)
        outputs = (sim["site_xpos"], sim["site_xquat"], sim["xpos"], sim["xquat"], sim["xipos"], sim["cvel"],
                   sim["subtree_com"], sim["sensordata"])
        self._observe_args = outputs + (sim["qpos"],) + readout
        self._settle_head = (self._divergence_ids, sim["qpos"], sim["qvel"])
        self._settle_tail = ((self._previous_action, self._stage, self._success_index, self._weights,
                              self._term_columns) + outputs + readout
                             + (self._builtin, self._success_latched, not self._user_terms))

    # ------------------------------------------------------------------ arrays
    def device_array(self, values: np.ndarray):
        """A host array as one of the backend's kind (itself for numpy; a tensor on its device)."""
        return values if self.xp is NUMPY else self.xp.asarray(values, self._qpos)

    def _put(self, target, index, values) -> None:
        """``target[index] = values`` for host ``values`` (converted to ``target``'s dtype and device)."""
        if type(target) is np.ndarray:
            target[index] = values
        else:
            import torch

            target[index] = torch.as_tensor(np.asarray(values), device=target.device).to(target.dtype)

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
        put(self._stage, ids, self.pending_stage[ids])
        for i, c in zip(ids.tolist(), conditions, strict=True):
            self.conditions[i] = c
        put(self._side, ids, side)
        air = s.microgravity_config
        box = inertia_box(mass, np.repeat(inertia[:, None], 3, axis=1))
        for target, values in zip(self._air_coefficients,
                                  wrench_coefficients(box, air.air_density, air.air_viscosity), strict=True):
            put(target, ids, values)
        put(self._object_start, ids, self.xp.to_numpy(self._xpos[ids, body]))
        for target, value in ((self._hold_origin, np.nan), (self._air_wrench, 0.0),   # the reset cleared xfrc_applied
                              (self._previous_action, 0.0), (self._success_latched, False), (self._peaks, 0.0)):
            put(target, ids, np.full((len(ids),) + tuple(target.shape[1:]), value))
        put(self._observations["semantic"], ids, self.layouts["semantic"].pack(
            {"kind_onehot": np.eye(len(OBJECT_KINDS))[kind], "side": side, "mass": mass, "attached": attached},
            (len(ids),)))
        # The new episodes' frames and observations (the other worlds' are unchanged by a forward of ids).
        worlds = np.zeros(self.num_worlds, dtype=bool)
        worlds[ids] = True
        self._observe(self._launch.array(worlds), commit=True)

    # ------------------------------------------------------------------ step
    def step(self, actions: np.ndarray) -> StepResult:
        """Advance every world by one control step with ``actions`` ``(N, action_dim)`` (checked, clipped)."""
        actions = self._step_actions(actions)
        self._control(actions, control=True, air=True)
        self.backend.step(self.settings.frame_skip)
        return self._settle(actions)

    def _step_actions(self, actions):
        """``actions`` as the compiled step reads them (float64, C-contiguous, where it runs)."""
        actions = self._launch.actions(actions)
        if tuple(actions.shape) != tuple(self._previous_action.shape):
            raise ValueError(f"actions must have shape {tuple(self._previous_action.shape)} (worlds, action_dim), "
                             f"got {tuple(actions.shape)}")
        return actions

    def _control(self, actions, control: bool, air: bool) -> None:
        """With ``control``, the control law into every world's controls; with ``air``, the cabin air's
        wrench (where ``air_drag="object"``, once a frame is measured)."""
        air = air and self._measured and self.settings.microgravity_config.air_drag == "object"
        if control or air:
            self._kernels.control(actions, *self._control_args, control, air)

    def apply_controls(self, actions: np.ndarray) -> None:
        """Write the servo targets of ``actions`` ``(N, action_dim)`` (clipped) into every world's
        controls: the control law on the last frame and the current Jacobian; physics is not stepped."""
        self._control(self._step_actions(actions), control=True, air=False)

    def apply_cabin_air(self) -> None:
        """Add the air's wrench on the object (at the last frame's velocity) to its ``xfrc_applied``, in
        place of the last step's, where ``air_drag="object"``; held over the control step's substeps
        (:mod:`gym_spacearm.cabin_air`). A force a user applies there is kept."""
        self._control(self._previous_action, control=False, air=True)

    def _observe(self, worlds, commit: bool) -> None:
        """The frames of ``worlds`` (a boolean mask where the step runs) from the simulator's outputs;
        with ``commit``, carried into their episode state and observations."""
        self._kernels.observe(worlds, commit, *self._observe_args)
        self._measured = True

    def _settle(self, actions) -> StepResult:
        """After physics: divergence, frames, rewards, success and the commit (:func:`kernels.world_settle`)."""
        n, L = self.num_worlds, self._launch
        floats = L.empty((n, 2 * len(self._term_names) + len(K.STEP_FLOATS)))
        bits = L.empty((n, len(K.STEP_BITS)), dtype=np.bool_)
        previous = L.copy(self._previous_action) if self._user_terms else None
        n_diverged = self._kernels.settle(L.view(self.backend.warnings()), *self._settle_head, actions,
                                          *self._settle_tail, floats, bits)
        if self._user_terms:
            floats = self._weigh_user_terms(actions, previous, bits, floats)
        errors = self._divergence_messages(L.to_host(bits[:, K.B_DIVERGED])) if n_diverged else {}
        public = L.public
        return StepResult(floats, bits, L.copy(self._stage), errors, self._term_names,
                          None if public(floats) is floats else public)

    def _weigh_user_terms(self, actions, previous, bits, floats):
        """The step's terms when a user's term is among them: the built-in ones from the compiled step,
        the user's on the frame, then the stage's weights and the sum; returns ``floats`` filled."""
        s, n_terms, L = self.settings, len(self._term_names), self._launch
        bits_host, stage = L.to_host(bits), L.to_host(self._stage)
        success = bits_host[np.arange(self.num_worlds), self._success_index_host[stage - 1]]
        context = R.RewardContext(self.frame, L.public(actions), L.public(previous),
                                  L.public(L.array(success)), s.reward_config)
        host = L.to_host(floats)
        raw, weighted = host[:, :n_terms], host[:, n_terms:2 * n_terms]
        builtin = L.to_host(self._builtin)
        with np.errstate(invalid="ignore", over="ignore"):
            for k, column in enumerate(self._term_columns_host):
                if column >= 0:
                    raw[:, k] = builtin[:, column]
                else:
                    raw[:, k] = np.asarray(L.to_host(self._term_column(s.reward_terms[k], context)))[:, 0]
        raw[bits_host[:, K.B_DIVERGED]] = 0.0
        weighted[:] = raw * self._weights_host[stage - 1]
        # sequential, in the terms' order (``sum`` over the terms, as a reader adds them up)
        host[:, 2 * n_terms + K.O_REWARD] = np.cumsum(weighted, axis=-1)[:, -1]
        if L.on_device:
            floats.copy_(L.array(host))
            return floats
        return host

    def _term_column(self, term: R.RewardTerm, context: R.RewardContext) -> Any:
        """One term's values as an ``(N, 1)`` column; a ``ValueError`` names a term of another shape."""
        values = term(context)
        if getattr(values, "shape", None) != (self.num_worlds,):
            raise ValueError(f"reward term {term.name!r} must return one value per world, shape "
                             f"({self.num_worlds},), got {getattr(values, 'shape', type(values).__name__)}")
        return values[:, None]

    def _divergence_messages(self, diverged: np.ndarray) -> dict[int, str]:
        """What diverged in each world of ``diverged`` (host booleans): the first MuJoCo warning, or a
        non-finite state."""
        to_host = self._launch.to_host
        time = to_host(self.backend.time())
        counts = to_host(self.backend.warnings())[:, _DIVERGENCE_IDS]
        errors = {}
        for i in np.flatnonzero(diverged).tolist():
            if counts[i].any():
                name = DIVERGENCE_WARNINGS[int(np.flatnonzero(counts[i])[0])].name
                errors[i] = f"MuJoCo warning {name} at t={time[i]:.3f}s"
            else:
                errors[i] = f"non-finite state at t={time[i]:.3f}s"
        return errors

    # ------------------------------------------------------------------ read-out
    def jacobian(self) -> np.ndarray:
        """``(N, 6, 7)`` the gripper centre's Jacobian over the arm joints (translation rows first),
        from the last forward pass: ``mj_jacSite``'s arithmetic (:func:`kernels.world_jacobian`)."""
        sim, ix, L = self._sim, self.index, self._launch
        out = L.empty((self.num_worlds, 6, len(ix.arm_dadr)))
        self._kernels.jacobian(sim["site_xpos"], sim["cdof"], sim["subtree_com"], self._ix["arm_dadr"],
                               int(ix.contact_sites[0]), ix.grip_root, out)
        return L.public(out)

    def remeasure(self) -> dict[str, Any]:
        """Recompute :attr:`frame` from the simulator's current outputs, for a caller that changed the
        state itself (and ran ``mj_forward``); the episode state is not advanced."""
        self._observe(self._launch.array(np.ones(self.num_worlds, dtype=bool)), commit=False)
        return self.frame

    @property
    def object_mass(self) -> np.ndarray:
        """``(N,)`` kg, each world's object mass (its kind's, times the reset's mass scale)."""
        return self.xp.copy(self._body_mass[:, self.index.obj_body])

    @property
    def peak_contact_speed(self):
        """``(N,)`` m/s, each episode's fastest contact-point speed so far."""
        return self._launch.public(self._peaks[:, 0])

    @property
    def peak_pad_force(self):
        """``(N,)`` N, each episode's largest pad force so far."""
        return self._launch.public(self._peaks[:, 1])

    @property
    def peak_contact_force(self):
        """``(N,)`` N, each episode's largest force of a gripper part on the object so far."""
        return self._launch.public(self._peaks[:, 2])

    def world_frame(self, world: int) -> dict[str, Any]:
        """World ``world``'s last frame: every entry of :attr:`frame` at that row, as copies."""
        return {key: self.xp.to_numpy(value[world]) for key, value in self.frame.items()}
