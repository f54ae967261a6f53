"""``VectorEnvAdapter``: a Gymnasium ``VectorEnv`` (same-step autoreset) as an SB3 ``VecEnv``.

Stable-Baselines3 steps its own ``VecEnv`` API: ``step`` returns ``(obs, rewards, dones, infos)``
with one info dict per env, a finished env is reset within the step, and its last observation is
``infos[i]["terminal_observation"]``. A Gymnasium vector env with ``AutoresetMode.SAME_STEP`` (such
as :class:`gym_spacearm.vector.SpaceArmGraspVectorEnv`, whose N worlds share one batched step) does
the same, with the last observation and info in ``infos["final_obs"]`` / ``infos["final_info"]``;
this adapter translates one into the other, so PPO, ``VecNormalize``, ``VecMonitor`` and the
callbacks of :mod:`sb3_snn.callbacks` work unchanged::

    from gym_spacearm.vector import SpaceArmGraspVectorEnv
    from stable_baselines3.common.vec_env import VecMonitor
    venv = VecMonitor(VectorEnvAdapter(SpaceArmGraspVectorEnv(16)))
    model = PPO("SNNPolicy", venv)

``env_method``, ``get_attr`` and ``set_attr`` reach the per-world environments of
``vector_env.envs`` (as they reach the sub-environments of a ``DummyVecEnv``).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices


class VectorEnvAdapter(VecEnv):
    """Expose ``vector_env`` through SB3's ``VecEnv`` interface.

    :param vector_env: a Gymnasium ``VectorEnv`` whose ``metadata["autoreset_mode"]`` is
        ``AutoresetMode.SAME_STEP`` and which lists its per-env environments in ``envs``.
    """

    def __init__(self, vector_env: VectorEnv) -> None:
        mode = vector_env.metadata.get("autoreset_mode")
        if mode != AutoresetMode.SAME_STEP:
            raise ValueError(f"vector_env must autoreset in the same step (AutoresetMode.SAME_STEP), got {mode!r}")
        if not hasattr(vector_env, "envs"):
            raise ValueError("vector_env must list its per-env environments in `envs`")
        self.vector_env = vector_env
        super().__init__(vector_env.num_envs, vector_env.single_observation_space,
                         vector_env.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self):
        seeds = self._seeds if any(s is not None for s in self._seeds) else None
        options = self._options[0] if self._options and self._options[0] else None
        obs, infos = self.vector_env.reset(seed=seeds, options=options)
        self.reset_infos = self._per_env(infos)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        obs, rewards, terminated, truncated, infos = self.vector_env.step(self._actions)
        dones = terminated | truncated
        per_env = self._per_env(infos)
        if dones.any():
            final = self._per_env(infos["final_info"], rows=np.flatnonzero(dones))
            for i in np.flatnonzero(dones):
                reset_info = per_env[i]
                per_env[i] = final[i]
                per_env[i]["terminal_observation"] = infos["final_obs"][i]
                self.reset_infos[i] = {k: reset_info[k] for k in ("stage", "object_kind") if k in reset_info}
        for i in range(self.num_envs):
            per_env[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, rewards.astype(np.float32), dones, per_env

    def _per_env(self, infos: dict[str, Any], rows: Sequence[int] | None = None) -> list[dict[str, Any]]:
        """Gymnasium's dict of masked arrays as one dict per env (only ``rows`` filled if given)."""
        out: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        keys = [k for k in infos if not k.startswith("_") and k not in ("final_obs", "final_info")]
        for key in keys:
            values, mask = infos[key], infos.get("_" + key)
            column = values.tolist() if isinstance(values, np.ndarray) and values.dtype != object else values
            for i in (range(self.num_envs) if rows is None else rows):
                if mask is None or mask[i]:
                    out[i][key] = column[i]
        return out

    def close(self) -> None:
        self.vector_env.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        raise NotImplementedError(f"{type(self.vector_env).__name__} does not render; render a single env")

    def _targets(self, indices: VecEnvIndices) -> list[Any]:
        return [self.vector_env.envs[i] for i in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [env.get_wrapper_attr(attr_name) for env in self._targets(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for env in self._targets(indices):
            setattr(env, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        return [env.get_wrapper_attr(method_name)(*method_args, **method_kwargs) for env in self._targets(indices)]

    def env_is_wrapped(self, wrapper_class, indices: VecEnvIndices = None) -> list[bool]:
        from stable_baselines3.common import env_util

        return [env_util.is_wrapped(env, wrapper_class) for env in self._targets(indices)]
