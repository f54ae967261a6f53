"""``SpaceArmGraspVectorEnv``: N worlds of ``SpaceArmGrasp-v0`` stepped together in one process.

The per-world work that must touch MuJoCo (the IK's Jacobian and joint targets, ``mj_step``, the
sensor read-out, resets) runs per world, through the same methods the single environment uses. The
rest of the step (the geometry and tactile features, the reward terms of eqs. 2-6, the success
flags, the observation) runs once on ``(N, ...)`` arrays, through the same broadcasting functions
(:func:`gym_spacearm.measure.measure`, :func:`gym_spacearm.rewards.raw_reward_terms`). Per world,
the results equal those of a single environment wrapped in ``TimeLimit`` with the same seed and
actions (``tests/test_vector.py``); only the numpy overhead is paid once per batch instead of once
per world.

    envs = gymnasium.make_vec("SpaceArmGrasp-v0", num_envs=16)   # this class (vector entry point)
    obs, infos = envs.reset(seed=0)                              # world i is seeded 0 + i
    obs, rewards, terminations, truncations, infos = envs.step(envs.action_space.sample())

Autoreset is ``SAME_STEP``: a world that ends is reset within the step; its last observation and
info are in ``infos["final_obs"]`` and ``infos["final_info"]`` (masked by ``infos["_final_obs"]``).
"""

from __future__ import annotations

from typing import Any, Sequence

import mujoco
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from gym_spacearm import rewards as R
from gym_spacearm.curriculum import REWARD_TERMS, SUCCESS_KEYS, check_stage
from gym_spacearm.env import MAX_EPISODE_STEPS, N_ARM_JOINTS, SpaceArmGraspEnv, joint_targets, modality_observations
from gym_spacearm.measure import Readings, measure
from gym_spacearm.objects import OBJECT_KINDS
from gym_spacearm.wrappers import OBS_MODES, FlattenModalities, check_obs_mode


class SpaceArmGraspVectorEnv(VectorEnv):
    """``num_envs`` worlds of :class:`~gym_spacearm.env.SpaceArmGraspEnv` with batched step math.

    :param num_envs: number of worlds N (>= 1).
    :param obs_mode: "multimodal" (``(N, 58)``), "unimodal" (``(N, 39)``) or "dict" (a ``Dict`` of
        ``(N, ...)`` arrays per modality).
    :param max_episode_steps: steps after which a world is truncated (as ``TimeLimit`` does).
    :param env_kwargs: arguments of :class:`~gym_spacearm.env.SpaceArmGraspEnv` (``stage``,
        ``object_kind``, ``reward_config``, ...), the same for every world. Rendering is not
        offered here: render one world with the single environment.
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, num_envs: int, obs_mode: str = "multimodal",
                 max_episode_steps: int = MAX_EPISODE_STEPS, **env_kwargs: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be an int >= 1, got {num_envs!r}")
        if isinstance(max_episode_steps, bool) or not isinstance(max_episode_steps, (int, np.integer)) \
                or max_episode_steps < 1:
            raise ValueError(f"max_episode_steps must be an int >= 1, got {max_episode_steps!r}")
        if env_kwargs.get("render_mode") is not None:
            raise ValueError(f"render_mode must be None for {type(self).__name__}, got "
                             f"{env_kwargs['render_mode']!r}; render one world with gymnasium.make")
        self.obs_mode = check_obs_mode(obs_mode)
        self.num_envs = int(num_envs)
        self.max_episode_steps = int(max_episode_steps)
        #: The worlds: each owns its model (object kinds change it), data, RNG and reset logic.
        self.envs = [SpaceArmGraspEnv(**env_kwargs) for _ in range(self.num_envs)]
        base = self.envs[0]
        self.stages, self.reward_config = base.stages, base.reward_config
        self._modalities = OBS_MODES[self.obs_mode]
        if self._modalities is None:
            self.single_observation_space = base.observation_space
        else:
            flat = FlattenModalities(base, self._modalities)
            self.single_observation_space = flat.observation_space
            self.feature_names = flat.feature_names
        self.single_action_space = base.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        self.spec = None

        n, n_act = self.num_envs, self.single_action_space.shape[0]
        #: ``(n_stages, n_terms)`` reward weights and, per stage, the index of its success flag.
        self._weights = np.array([[s.reward_weights[t] for t in REWARD_TERMS] for s in self.stages])
        self._success_index = np.array([SUCCESS_KEYS.index(s.success_key) for s in self.stages])
        self._arm_low, self._arm_scale = base._arm_range[:, 0], base._qpos_scale
        self._stage = np.zeros(n, dtype=int)
        self._object_start = np.zeros((n, 3))
        self._side = np.zeros(n)
        self._semantic = np.zeros((n, base._semantic_cues().shape[0]), dtype=np.float32)
        self._previous_action = np.zeros((n, n_act))
        self._success_latched = np.zeros(n, dtype=bool)
        self._hold_origin = np.full(n, np.nan)
        #: ``(N, 3)`` the last frame's ``p_obj - p_mid`` (m) and object velocity (m/s): the inputs of
        #: the next step's speed and separation monitoring.
        self._target_offset = np.zeros((n, 3))
        self._target_velocity = np.zeros((n, 3))
        self._peak_speed = np.zeros(n)
        self._peak_force = np.zeros(n)
        self._elapsed = np.zeros(n, dtype=int)
        self._all = np.ones(n, dtype=bool)
        self._needs_reset = True
        self._modality_obs: dict[str, np.ndarray] = {}
        #: The last step's frame (:func:`gym_spacearm.measure.measure`), ``(N, ...)`` arrays.
        self.last_frame: dict[str, Any] = {}

    # ------------------------------------------------------------------ curriculum
    def set_stage(self, stage: int, indices: Sequence[int] | None = None) -> None:
        """Select the curriculum stage of the worlds ``indices`` (all by default), from their next reset."""
        stage = check_stage(stage, self.stages)
        chosen = range(self.num_envs) if indices is None else list(indices)
        bad = [i for i in chosen if isinstance(i, bool) or not isinstance(i, (int, np.integer))
               or not 0 <= i < self.num_envs]
        if bad:
            raise ValueError(f"indices must be world numbers in [0, {self.num_envs - 1}], got {bad}")
        for i in chosen:
            self.envs[i].set_stage(stage)

    @property
    def stage(self) -> np.ndarray:
        """``(N,)`` the stage of each world's current episode."""
        return self._stage.copy()

    # ------------------------------------------------------------------ reset
    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        """Reset every world; an int ``seed`` seeds world ``i`` with ``seed + i``."""
        super().reset(seed=seed if isinstance(seed, (int, np.integer)) or seed is None else None)
        if seed is None or isinstance(seed, (int, np.integer)):
            seeds = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be an int, None or a list of {self.num_envs} seeds, got {seed!r}")
        kinds = np.empty(self.num_envs, dtype=object)
        variants = np.empty(self.num_envs, dtype=object)
        obs = {m: np.zeros((self.num_envs,) + s.shape, s.dtype)
               for m, s in self.envs[0].observation_space.spaces.items()}
        for i in range(self.num_envs):
            world_obs, kinds[i], variants[i] = self._reset_world(i, seed=seeds[i], options=options)
            for m in obs:
                obs[m][i] = world_obs[m]
        self._modality_obs = obs
        self._needs_reset = False
        return self._join(obs), {"stage": self._stage.copy(), "_stage": self._all,
                                 "object_kind": kinds, "_object_kind": self._all,
                                 "variant": variants, "_variant": self._all}

    def _reset_world(self, i: int, seed: int | None = None,
                     options: dict[str, Any] | None = None) -> tuple[dict[str, np.ndarray], str, str]:
        env = self.envs[i]
        obs, info = env.reset(seed=seed, options=options)
        state = env._state
        self._stage[i] = state.stage
        self._object_start[i] = state.object_start
        self._side[i] = OBJECT_KINDS[state.kind].side
        self._semantic[i] = env._semantic
        self._previous_action[i] = 0.0
        self._success_latched[i] = False
        self._hold_origin[i] = np.nan
        self._target_offset[i] = env.last_frame["p_obj"] - env.last_frame["p_mid"]
        self._target_velocity[i] = env.last_frame["obj_linvel"]
        self._peak_speed[i] = self._peak_force[i] = 0.0
        self._elapsed[i] = 0
        return obs, info["object_kind"], info["variant"]

    # ------------------------------------------------------------------ step
    def step(self, actions: np.ndarray):
        if self._needs_reset:
            raise RuntimeError("step() before reset(): call reset() first (as gymnasium.vector envs require)")
        actions = self._check_actions(actions)
        n = self.num_envs
        r, errors = self._simulate(actions)
        diverged = np.zeros(n, dtype=bool)
        diverged[list(errors)] = True
        with np.errstate(invalid="ignore", over="ignore"):  # a diverged world may hold NaN: it is masked
            f = measure(r, self._object_start, self._hold_origin, self._side, self._arm_low, self._arm_scale,
                        self.reward_config)
            flags = np.stack([f[k] for k in SUCCESS_KEYS], axis=-1)           # (N, 3)
            success = flags[np.arange(n), self._success_index[self._stage - 1]]
            raw = R.raw_reward_terms(f, actions, self._previous_action, success, self.reward_config)
            raw_terms = np.stack([raw[t] for t in REWARD_TERMS], axis=-1)   # (N, n_terms)
        weighted = raw_terms * self._weights[self._stage - 1]
        # A diverged world scores nothing and keeps its last observation, as the single env does.
        weighted[diverged] = raw_terms[diverged] = 0.0
        flags[diverged] = success[diverged] = False
        rewards = weighted.sum(-1)
        self._success_latched |= success
        live = ~diverged
        self._hold_origin[live] = f["hold_origin"][live]
        self._target_offset[live] = (f["p_obj"] - f["p_mid"])[live]
        self._target_velocity[live] = f["obj_linvel"][live]
        self._peak_speed[live] = np.maximum(self._peak_speed[live], f["grip_speed"][live])
        self._peak_force[live] = np.maximum(self._peak_force[live], f["pad_force_max"][live])
        self._previous_action[:] = actions
        self._elapsed += 1
        self.last_frame = f
        terminated = f["out_of_workspace"] & ~diverged
        truncated = (self._elapsed >= self.max_episode_steps) | diverged

        modality_obs = modality_observations(f, self._semantic)
        for i in errors:
            for m in modality_obs:
                modality_obs[m][i] = self._modality_obs[m][i]
        self._modality_obs = modality_obs
        infos = self._infos(weighted, raw_terms, flags, f, diverged, errors)
        observations = self._join(modality_obs)
        done = terminated | truncated
        if done.any():
            infos = self._autoreset(done, observations, infos)
            observations = self._join(self._modality_obs)
        return observations, rewards, terminated, truncated, infos

    def _simulate(self, actions: np.ndarray) -> tuple[Readings, dict[int, str]]:
        """Apply the actions, step every world's physics; the ``(N, ...)`` readings and the errors by world."""
        n, base = self.num_envs, self.envs[0]
        q, ctrl = np.empty((n, N_ARM_JOINTS)), np.empty((n, N_ARM_JOINTS))
        jac = np.empty((n, 6, N_ARM_JOINTS))
        for i, env in enumerate(self.envs):
            env._control_inputs_into(q, ctrl, jac, i)
        arm_target, finger_target = joint_targets(actions, q, ctrl, jac, base.control_config, base._arm_range,
                                                  base.control_dt, base.control_mode,
                                                  self._target_offset, self._target_velocity)
        r, errors = Readings.empty((n,)), {}
        for i, env in enumerate(self.envs):
            env._write_controls(arm_target[i], finger_target[i])
            mujoco.mj_step(env.model, env.data, nstep=env.frame_skip)
            error = env._physics_error(check_state=False)  # the readings are checked below, batched
            if error:
                errors[i] = error
            env._read_into(r, i)
        finite = np.isfinite(r.tips.reshape(n, -1).sum(-1) + r.obj_vel.sum(-1) + r.arm_qpos.sum(-1))
        for i in np.flatnonzero(~finite):
            errors.setdefault(int(i), f"non-finite state at t={self.envs[i].data.time:.3f}s")
        return r, errors

    def _infos(self, weighted: np.ndarray, raw_terms: np.ndarray, flags: np.ndarray, f: dict[str, Any],
               diverged: np.ndarray, errors: dict[int, str]) -> dict[str, Any]:
        """The step's info, as the single env's keys, each an ``(N,)`` array with its ``_key`` mask."""
        infos: dict[str, Any] = {}
        for j, term in enumerate(REWARD_TERMS):
            infos[f"reward_{term}"] = weighted[:, j]
            infos[f"raw_{term}"] = raw_terms[:, j]
        for j, key in enumerate(SUCCESS_KEYS):
            infos[key] = flags[:, j]
        infos.update(is_success=self._success_latched & ~diverged, stage=self._stage.copy(),
                     lift=np.where(diverged, 0.0, f["lift"]), carry=np.where(diverged, 0.0, f["carry"]),
                     peak_gripper_speed=self._peak_speed.copy(), peak_pad_force=self._peak_force.copy())
        for key in list(infos):
            infos["_" + key] = self._all
        if errors:
            messages = np.full(self.num_envs, "", dtype=object)
            messages[diverged] = [errors[i] for i in sorted(errors)]
            infos.update(physics_error=messages, _physics_error=diverged)
        return infos

    def _check_actions(self, actions) -> np.ndarray:
        actions = np.asarray(actions, dtype=np.float64)
        if actions.shape != self.action_space.shape:
            raise ValueError(f"actions must have shape {self.action_space.shape} (num_envs, action dim), "
                             f"got shape {actions.shape}")
        if not np.isfinite(actions).all():
            raise ValueError("actions contain NaN or inf")
        return np.clip(actions, -1.0, 1.0)

    def _autoreset(self, done: np.ndarray, observations: Any, infos: dict[str, Any]) -> dict[str, Any]:
        """Reset the ``done`` worlds; keep their last observation and info under ``final_*``."""
        final_obs = np.full(self.num_envs, None, dtype=object)
        final_info = {key: value for key, value in infos.items() if not key.startswith("_")}
        final_info.update({"_" + key: done for key in list(final_info)})
        kinds = np.full(self.num_envs, None, dtype=object)
        variants = np.full(self.num_envs, None, dtype=object)
        for i in np.flatnonzero(done):
            final_obs[i] = (observations[i] if self._modalities is not None
                            else {m: v[i] for m, v in observations.items()})
            world_obs, kinds[i], variants[i] = self._reset_world(int(i))
            for m in self._modality_obs:
                self._modality_obs[m][i] = world_obs[m]
        infos = dict(infos, stage=np.where(done, self._stage, infos["stage"]))
        infos.update(object_kind=kinds, _object_kind=done, variant=variants, _variant=done,
                     final_obs=final_obs, _final_obs=done,
                     final_info=final_info, _final_info=done)
        return infos

    # ------------------------------------------------------------------ observe
    def _join(self, modality_obs: dict[str, np.ndarray]) -> Any:
        if self._modalities is None:
            return {m: v.copy() for m, v in modality_obs.items()}
        return np.concatenate([modality_obs[m] for m in self._modalities], axis=-1)

    # ------------------------------------------------------------------ the VectorEnv attribute API
    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Call method ``name`` (or read attribute ``name``) of every world's base environment."""
        results = []
        for env in self.envs:
            attr = getattr(env, name)
            results.append(attr(*args, **kwargs) if callable(attr) else attr)
        return tuple(results)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Attribute ``name`` of every world's base environment."""
        return tuple(getattr(env, name) for env in self.envs)

    def set_attr(self, name: str, values: Any) -> None:
        """Set attribute ``name`` of every world (one value for all, or a list of ``num_envs``)."""
        if not isinstance(values, (list, tuple)):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise ValueError(f"values must be one value or a list of {self.num_envs}, got {len(values)}")
        for env, value in zip(self.envs, values):
            setattr(env, name, value)

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()

