"""``SpaceArmGraspVectorEnv``: N worlds of ``SpaceArmGrasp-v1`` in one batched step engine, on numpy
arrays or on torch tensors on a device.

The worlds live on one simulator of N worlds (:mod:`gym_spacearm.backend`): ``mujoco.batch``
(``backend="batch"``, stepped on ``num_threads`` threads) or MuJoCo Warp (``backend="warp"``, the
optional ``gpu`` extra). Everything else (the IK, the read-out, the frame, rewards, success flags,
observations, resets) runs once on ``(N, ...)`` arrays in :class:`gym_spacearm.engine.GraspEngine`,
the same engine the single env runs with N = 1. World ``i`` seeded ``s`` gives bit-identical
observations, rewards and infos to ``gymnasium.make("SpaceArmGrasp-v1")`` seeded ``s``
(``tests/test_engine.py``).

    envs = gymnasium.make_vec("SpaceArmGrasp-v1", num_envs=16)   # numpy arrays
    obs, infos = envs.reset(seed=0)                              # world i is seeded 0 + i
    obs, rewards, terminations, truncations, infos = envs.step(envs.action_space.sample())
    envs = gymnasium.make_vec("SpaceArmGrasp-v1", num_envs=4096, device="cuda")   # torch tensors (Warp)

The array kind is the only difference: with ``device`` the actions, observations, rewards, flags
and info columns are torch tensors on it, and the engine's compiled step runs where the physics'
state lives (nothing is copied per step; a reset draws each world's start on the host from
its own generator, as the numpy env does, and writes it in). The info contract is Gymnasium's for
both: each key an ``(N,)`` column with its ``_key`` mask (a column's mask is of its kind: tensors
for tensor columns; the names ``object_kind``, ``variant`` and ``physics_error`` are numpy object
arrays). Autoreset is ``SAME_STEP``: a world that ends is reset within the step; its last
observation and info are in ``infos["final_obs"]`` and ``infos["final_info"]`` (masked by
``infos["_final_obs"]`` and ``infos["_final_info"]``): ``final_obs`` is an object array of
observations for numpy, an ``(N, ...)`` tensor for torch (its rows of the worlds that did not end
hold their current observation).

Per world, :attr:`SpaceArmGraspVectorEnv.worlds` gives a :class:`World` view (stage, conditions,
last frame, ...) that reads the engine's state when asked: it is always current.
"""

from __future__ import annotations

from typing import Any, Sequence

import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from gym_spacearm.backend import BatchBackend, TorchViews
from gym_spacearm.engine import GraspEngine, StepResult, TaskSettings
from gym_spacearm.env import MAX_EPISODE_STEPS, MODEL_PATH
from gym_spacearm.layout import FEATURE_NAMES, LAYOUTS, modality_space
from gym_spacearm.microgravity import Conditions
from gym_spacearm.objects import OBJECT_KINDS
from gym_spacearm.ops import namespace
from gym_spacearm.vecmath import clip
from gym_spacearm.wrappers import OBS_MODES, check_obs_mode, flat_space

#: The simulators a vector env can run on.
BACKENDS: tuple[str, ...] = ("batch", "warp")


class World:
    """One world of a :class:`SpaceArmGraspVectorEnv`: a view that reads the engine when asked."""

    #: Worlds do not render (render one with the single env, or from :meth:`SpaceArmGraspVectorEnv.world_data`).
    render_mode = None

    def __init__(self, engine: GraspEngine, number: int) -> None:
        #: The world's row in the engine's arrays.
        self._engine, self.number = engine, number

    @property
    def unwrapped(self) -> "World":
        """The world itself (so that code written for ``env.unwrapped`` reads it)."""
        return self

    @property
    def control_config(self):
        """The control law's scales and limits (every world's)."""
        return self._engine.settings.control_config

    @property
    def control_dt(self) -> float:
        """s, the control period."""
        return self._engine.control_dt

    @property
    def stage(self) -> int:
        """The stage of the world's current episode."""
        return int(self._engine.stage[self.number])

    @property
    def conditions(self) -> Conditions:
        """What the world's last reset drew."""
        return self._engine.conditions[self.number]

    @property
    def object_mass(self) -> float:
        """kg, the world's object mass."""
        return float(self._engine.object_mass[self.number])

    @property
    def last_frame(self) -> dict[str, Any]:
        """The world's last frame (:func:`gym_spacearm.kernels.world_frame`, no batch axis), copied."""
        return self._engine.world_frame(self.number)

    @property
    def previous_action(self) -> np.ndarray:
        """The world's last action (clipped), copied."""
        return self._engine.previous_action[self.number].copy()

    def set_stage(self, stage: int) -> None:
        """Select the world's stage from its next reset."""
        self._engine.set_stage(stage, np.array([self.number]))


def checked_actions(actions, shape: tuple[int, ...]):
    """A vector env's ``actions`` (numpy or torch, ``(num_envs, action dim)``) clipped to [-1, 1].

    :raises ValueError: if their shape is not ``shape`` or they hold NaN or inf
    """
    if tuple(actions.shape) != tuple(shape):
        raise ValueError(f"actions must have shape {tuple(shape)} (num_envs, action dim), "
                         f"got shape {tuple(actions.shape)}")
    xp = namespace(actions)
    if not bool(xp.isfinite(actions).all()):
        raise ValueError("actions contain NaN or inf")
    return clip(actions, -1.0, 1.0)


def vector_task(owner: str, num_envs: object, max_episode_steps: object, backend: object,
                env_kwargs: dict[str, Any]) -> tuple[TaskSettings, mujoco.MjModel]:
    """The checked arguments of a vector env of ``SpaceArmGrasp-v1``: its task settings (from
    ``env_kwargs``, the single env's arguments; rendering ones dropped, a ``render_mode`` refused)
    and the model they were applied to.

    :raises ValueError: naming ``num_envs``, ``max_episode_steps``, ``backend``, ``render_mode`` or
        an unknown keyword
    """
    if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
        raise ValueError(f"num_envs must be an int >= 1, got {num_envs!r}")
    if isinstance(max_episode_steps, bool) or not isinstance(max_episode_steps, (int, np.integer)) \
            or max_episode_steps < 1:
        raise ValueError(f"max_episode_steps must be an int >= 1, got {max_episode_steps!r}")
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {list(BACKENDS)}, got {backend!r}")
    if env_kwargs.get("render_mode") is not None:
        raise ValueError(f"render_mode must be None for {owner}, got {env_kwargs['render_mode']!r}; "
                         "render one world with gymnasium.make")
    kwargs = {k: v for k, v in env_kwargs.items() if k not in ("render_mode", "width", "height", "camera_name")}
    settings = TaskSettings.from_arguments(**kwargs)
    model = mujoco.MjModel.from_xml_path(str(MODEL_PATH))
    settings.apply_to_model(model)
    return settings, model


class SpaceArmGraspVectorEnv(VectorEnv):
    """``num_envs`` worlds of ``SpaceArmGrasp-v1`` in one :class:`~gym_spacearm.engine.GraspEngine`.

    :param num_envs: number of worlds N (>= 1).
    :param obs_mode: "multimodal" (``(N, 58)``), "unimodal" (``(N, 39)``) or "dict" (a ``Dict`` of
        ``(N, ...)`` arrays per modality).
    :param max_episode_steps: steps after which a world is truncated (as ``TimeLimit`` does).
    :param num_threads: threads that step the worlds' physics (default: the machine's cores).
    :param backend: ``"batch"`` (``mujoco.batch``, the default without a device) or ``"warp"`` (MuJoCo
        Warp, float32 physics, the optional ``gpu`` extra; :class:`gym_spacearm.warp_backend.WarpBackend`;
        the default with a device). ``num_threads`` applies to ``"batch"``. On the CPU, Warp is about
        30 times slower than ``"batch"``: it is there to check the GPU path (docs/environment.md).
    :param device: ``None`` for numpy arrays, or a torch device (``"cuda"``, ``"cuda:1"``, ``"cpu"``)
        for torch tensors there (``backend="batch"`` needs ``"cpu"``).
    :param copy: return new observation arrays each step (True, as Gymnasium's ``SyncVectorEnv``);
        False returns the engine's buffers, overwritten by the next step (numpy).
    :param env_kwargs: arguments of :class:`~gym_spacearm.env.SpaceArmGraspEnv` (``stage``,
        ``object_kind``, ``variant``, ``reward_config``, ...), the same for every world. Rendering is
        not offered here: render one world with the single environment (or :meth:`world_data`).
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, num_envs: int, obs_mode: str = "multimodal", max_episode_steps: int = MAX_EPISODE_STEPS,
                 num_threads: int | None = None, copy: bool = True, backend: str | None = None,
                 device: str | None = None, **env_kwargs: Any) -> None:
        if not isinstance(copy, (bool, np.bool_)):
            raise ValueError(f"copy must be True or False, got {copy!r}")
        backend = backend if backend is not None else ("batch" if device is None else "warp")
        settings, model = vector_task(type(self).__name__, num_envs, max_episode_steps, backend, env_kwargs)
        self.obs_mode = check_obs_mode(obs_mode)
        self.num_envs = int(num_envs)
        self.max_episode_steps = int(max_episode_steps)
        self.copy = bool(copy)
        self.settings = settings
        self.stages, self.reward_config = settings.stages, settings.reward_config
        #: The torch device of the arrays (``None``: numpy arrays).
        self.device = _torch_device(device, backend)
        self.backend = backend
        #: The step engine of the N worlds.
        self.engine = GraspEngine(_simulator(model, self.num_envs, backend, self.device, num_threads), settings)
        self.xp = self.engine.xp
        self.num_threads = getattr(self.engine.backend, "num_threads", None)
        #: One view per world, reading the engine when asked.
        self.worlds = tuple(World(self.engine, i) for i in range(self.num_envs))
        self._modalities = OBS_MODES[self.obs_mode]
        if self._modalities is None:
            self.single_observation_space = modality_space()
        else:
            self.single_observation_space, self.feature_names = flat_space(modality_space(), self._modalities,
                                                                           FEATURE_NAMES)
        self.single_action_space = spaces.Box(-1.0, 1.0, (settings.action_dim,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        self.spec = None
        self._rngs: list[np.random.Generator] = [seeding.np_random()[0] for _ in range(self.num_envs)]
        self._every = np.arange(self.num_envs)
        self._elapsed = self.engine.device_array(np.zeros(self.num_envs, dtype=np.int64))
        self._all = self.engine.device_array(np.ones(self.num_envs, dtype=bool))
        self._all_host = np.ones(self.num_envs, dtype=bool)
        self._needs_reset = True
        flat = sum(len(LAYOUTS[m]) for m in self._modalities or ())
        self._flat = np.zeros((self.num_envs, flat), dtype=np.float32)
        #: The float dtype of the physics state the actions are given to the engine in.
        self._action_dtype = self.engine.backend.state("qpos").dtype

    # ------------------------------------------------------------------ curriculum
    def set_stage(self, stage: int, indices: Sequence[int] | None = None) -> None:
        """Select the curriculum stage of the worlds ``indices`` (all by default), from their next reset."""
        ids = None
        if indices is not None:
            ids = list(indices)
            bad = [i for i in ids if isinstance(i, bool) or not isinstance(i, (int, np.integer))
                   or not 0 <= i < self.num_envs]
            if bad:
                raise ValueError(f"indices must be world numbers in [0, {self.num_envs - 1}], got {bad}")
            ids = np.array(ids, dtype=int)
        self.engine.set_stage(stage, ids)

    @property
    def stage(self) -> np.ndarray:
        """``(N,)`` the stage of each world's current episode."""
        return self.xp.copy(self.engine.stage)

    @property
    def last_frame(self) -> dict[str, Any]:
        """The last frame of every world (:func:`gym_spacearm.kernels.world_frame`, ``(N, ...)`` arrays)."""
        return self.engine.frame

    # ------------------------------------------------------------------ reset
    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        """Reset every world; an int ``seed`` seeds world ``i`` with ``seed + i``."""
        seeds = self._world_seeds(seed)
        super().reset(seed=seed if isinstance(seed, (int, np.integer)) or seed is None else None)
        for i, s in enumerate(seeds):
            if s is not None:   # as Env.reset: a seed starts a new generator, None keeps the current one
                self._rngs[i] = seeding.np_random(s)[0]
        self.engine.reset(self._every, self._rngs, options)
        self._elapsed[:] = 0
        self._needs_reset = False
        return self._observations(), self._reset_info(self._all, self._all_host)

    def _world_seeds(self, seed: Any) -> list[int | None]:
        """Each world's seed: ``seed + i`` for an int, ``None`` for every world, or a list's own entries
        (each an int >= 0 or ``None``); else ``ValueError`` naming ``seed``."""
        def is_seed(s: Any) -> bool:
            return s is None or (isinstance(s, (int, np.integer)) and not isinstance(s, bool) and s >= 0)
        allowed = f"seed must be an int >= 0, None or a list of {self.num_envs} such seeds, got {seed!r}"
        if is_seed(seed):
            return [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        if isinstance(seed, (str, bytes)) or not isinstance(seed, Sequence | np.ndarray):
            raise ValueError(allowed)
        seeds = list(seed)
        if len(seeds) != self.num_envs or not all(is_seed(s) for s in seeds):
            raise ValueError(allowed)
        return [None if s is None else int(s) for s in seeds]

    def _reset_info(self, done: Any, done_host: np.ndarray) -> dict[str, Any]:
        """The reset info keys (as the single env's), for the worlds ``done`` (masked by ``_key``;
        ``done_host`` is ``done`` as a numpy array, the mask of the host's object columns)."""
        kinds = np.full(self.num_envs, None, dtype=object)
        variants = np.full(self.num_envs, None, dtype=object)
        for i in np.flatnonzero(done_host).tolist():
            c = self.engine.conditions[i]
            kinds[i], variants[i] = OBJECT_KINDS[c.kind].name, c.variant
        return {"stage": self.xp.copy(self.engine.stage), "_stage": done, "object_kind": kinds,
                "_object_kind": done_host, "variant": variants, "_variant": done_host}

    # ------------------------------------------------------------------ step
    def step(self, actions: np.ndarray):
        if self._needs_reset:
            raise RuntimeError("step() before reset(): call reset() first (as gymnasium.vector envs require)")
        result = self.engine.step(self._check_actions(actions))
        self._elapsed += 1
        terminated = result.terminated
        truncated = (self._elapsed >= self.max_episode_steps) | result.diverged
        infos = self._infos(result)
        done = terminated | truncated
        observations = self._observations()
        done_host = done if self.device is None else done.cpu().numpy()   # (one sync per step on a device)
        if done_host.any():
            ids = np.flatnonzero(done_host)
            final_obs = self._final_observations(observations, ids)
            final_info = {key: value for key, value in infos.items() if not key.startswith("_")}
            # each mask of its column's kind (a numpy column's, numpy)
            final_info.update({"_" + key: done_host if isinstance(value, np.ndarray) else done
                               for key, value in list(final_info.items())})
            self.engine.reset(ids, [self._rngs[i] for i in ids])
            self._elapsed[done] = 0
            reset_info = self._reset_info(done, done_host)
            infos.update(stage=self.xp.where(done, reset_info["stage"], infos["stage"]),
                         object_kind=reset_info["object_kind"], _object_kind=done_host,
                         variant=reset_info["variant"], _variant=done_host,
                         final_obs=final_obs, _final_obs=done, final_info=final_info, _final_info=done)
            observations = self._observations()
        reward = result.reward if self.device is None else result.reward.to(self.xp.torch.float32)
        return observations, reward, terminated, truncated, infos

    def _final_observations(self, observations: Any, ids: np.ndarray) -> Any:
        """The finished worlds' last observations: an object array of them (numpy), or the batch (torch)."""
        if self.device is not None:
            return ({m: v.clone() for m, v in observations.items()} if self._modalities is None
                    else observations.clone())
        final_obs = np.full(self.num_envs, None, dtype=object)
        for i in ids.tolist():
            final_obs[i] = (observations[i].copy() if self._modalities is not None
                            else {m: v[i].copy() for m, v in observations.items()})
        return final_obs

    def _infos(self, result: StepResult) -> dict[str, Any]:
        """The step's info, as the single env's keys, each an ``(N,)`` array with its ``_key`` mask."""
        infos: dict[str, Any] = result.info_columns()
        for key in list(infos):
            infos["_" + key] = self._all
        if result.errors:
            messages = np.full(self.num_envs, "", dtype=object)
            for i, message in result.errors.items():
                messages[i] = message
            infos.update(physics_error=messages, _physics_error=self.xp.to_numpy(result.diverged))
        return infos

    def _check_actions(self, actions) -> np.ndarray:
        if self.device is None:
            return checked_actions(np.asarray(actions, dtype=np.float64), self.action_space.shape)
        torch = self.xp.torch
        return checked_actions(torch.as_tensor(actions, device=self.device).to(self._action_dtype),
                               self.action_space.shape)

    # ------------------------------------------------------------------ observe
    def _observations(self) -> Any:
        """The observation batch in ``obs_mode``: new arrays when :attr:`copy`, else the buffers."""
        modality = self.engine.observations
        if self._modalities is None:
            return {m: self.xp.copy(v) for m, v in modality.items()} if self.copy else dict(modality)
        if self.device is not None:
            return self.xp.torch.cat([modality[m] for m in self._modalities], dim=1)
        np.concatenate([modality[m] for m in self._modalities], axis=1, out=self._flat)
        return self._flat.copy() if self.copy else self._flat

    def world_data(self, world: int) -> tuple[mujoco.MjModel, mujoco.MjData]:
        """World ``world``'s ``MjModel`` and ``MjData`` (copies, forward pass run), to render or inspect."""
        if isinstance(world, bool) or not isinstance(world, (int, np.integer)) or not 0 <= world < self.num_envs:
            raise ValueError(f"world must be a world number in [0, {self.num_envs - 1}], got {world!r}")
        if not hasattr(self.engine.backend, "world_data"):
            raise NotImplementedError(f"world_data needs backend='batch', this env runs on {self.backend!r}")
        return self.engine.backend.world_data(int(world))

    # ------------------------------------------------------------------ the VectorEnv attribute API
    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Call method ``name`` (or read attribute ``name``) of every :class:`World`."""
        results = []
        for world in self.worlds:
            attr = self._world_attr(world, name)
            results.append(attr(*args, **kwargs) if callable(attr) else attr)
        return tuple(results)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Attribute ``name`` of every :class:`World` (``stage``, ``conditions``, ``last_frame``, ...)."""
        return tuple(self._world_attr(world, name) for world in self.worlds)

    def set_attr(self, name: str, values: Any) -> None:
        """Not offered: a world's state lives in the engine; use :meth:`set_stage` for the stage."""
        raise AttributeError(f"{type(self).__name__} has no per-world attributes to set (got {name!r}); "
                             "use set_stage(stage, indices) for the curriculum stage")

    @staticmethod
    def _world_attr(world: World, name: str) -> Any:
        if name.startswith("_") or not hasattr(world, name):
            offered = [n for n in dir(World) if not n.startswith("_")]
            raise AttributeError(f"a world offers {offered}, not {name!r}")
        return getattr(world, name)


def _torch_device(device: Any, backend: str) -> Any:
    """``device`` as a ``torch.device`` (``None`` stays ``None``: numpy arrays), checked against ``backend``."""
    if device is None:
        return None
    import torch

    try:
        device = torch.device(device)
    except (RuntimeError, TypeError) as error:
        raise ValueError(f"device must be a torch device ('cuda', 'cpu', ...) or None, got {device!r}: {error}") from None
    if backend == "batch" and device.type != "cpu":
        raise ValueError(f"device must be 'cpu' for backend='batch' (the C engine runs on the CPU), got {str(device)!r}")
    return device


def _simulator(model: mujoco.MjModel, num_worlds: int, backend: str, device: Any, num_threads: int | None) -> Any:
    """The N-world simulator of ``backend``, its arrays numpy (``device`` ``None``) or torch tensors on ``device``."""
    if backend == "batch":
        simulator = BatchBackend(model, num_worlds, num_threads)
        return simulator if device is None else TorchViews(simulator)
    from gym_spacearm.warp_backend import WarpBackend

    if device is None:
        return WarpBackend(model, num_worlds)
    return WarpBackend(model, num_worlds, device=str(device), arrays="torch")
