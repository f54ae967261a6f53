"""The environment side of :class:`sb3_snn.torch_ppo.TorchPPO`: a vector env on tensors, and an adapter
that gives any Gymnasium vector env with same-step autoreset that interface."""

from __future__ import annotations

from typing import Any, Protocol

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium.vector import AutoresetMode


class TorchVecEnv(Protocol):
    """A vector environment on tensors (Gymnasium's vector API, same-step autoreset)."""

    num_envs: int
    device: th.device
    single_observation_space: gym.spaces.Box
    single_action_space: gym.spaces.Box

    def reset(self, *, seed: int | None = None) -> tuple[th.Tensor, dict[str, Any]]:
        """:return: observations ``(N, n_obs)`` float32 on :attr:`device`, and an info dict."""

    def step(self, actions: th.Tensor) -> tuple[th.Tensor, th.Tensor, th.Tensor, th.Tensor, dict[str, th.Tensor]]:
        """:param actions: ``(N, n_act)``; :return: ``obs (N, n_obs)``, ``reward (N,)``, ``terminated (N,)``,
        ``truncated (N,)`` (bool), and ``info`` with ``final_obs (N, n_obs)`` (rows of finished envs) and
        each flag as an ``(N,)`` tensor: every env's value at this step, a finished env's that of its
        final step (before the reset)."""

    def set_stage(self, stage: int) -> None:
        """Curriculum stage for every env, from its next reset (only needed with a curriculum)."""


class TorchVectorAdapter:
    """A Gymnasium vector env with same-step autoreset, on numpy arrays or torch tensors, as a
    :class:`TorchVecEnv` on ``device``: the one translation of Gymnasium's info contract (each key an
    ``(N,)`` column with its ``_key`` mask, a finished env's last step in ``final_obs`` /
    ``final_info``) into TorchPPO's (each flag the step's value, a finished env's of its final step).

    :param vector_env: e.g. ``gym_spacearm.vector.SpaceArmGraspVectorEnv(16)``, or the same with
        ``device="cuda"`` (its tensors stay on the device)
    :param device: where the tensors live (default: the vector env's ``device``, else the CPU)
    :param info_keys: info entries to pass on (default: every one that is a boolean or a number per env)
    """

    def __init__(self, vector_env: gym.vector.VectorEnv, device: str | th.device | None = None,
                 info_keys: tuple[str, ...] | None = None) -> None:
        mode = vector_env.metadata.get("autoreset_mode")
        if mode != AutoresetMode.SAME_STEP:
            raise ValueError(f"vector_env must autoreset in the same step (AutoresetMode.SAME_STEP), got {mode!r}")
        for name, space in (("observation", vector_env.single_observation_space),
                            ("action", vector_env.single_action_space)):
            if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
                raise ValueError(f"vector_env's single {name} space must be a flat Box, got {space}")
        self.vector_env = vector_env
        self._env_device = getattr(vector_env, "device", None)
        self.device = th.device(device if device is not None else self._env_device or "cpu")
        self.num_envs = vector_env.num_envs
        self.single_observation_space = vector_env.single_observation_space
        self.single_action_space = vector_env.single_action_space
        self.info_keys = info_keys

    def _tensor(self, array: Any, dtype: th.dtype = th.float32) -> th.Tensor:
        if not th.is_tensor(array):
            array = np.asarray(array)
        return th.as_tensor(array, dtype=dtype, device=self.device)

    def _column(self, infos: dict[str, Any], key: str) -> th.Tensor | None:
        """``infos[key]`` as a tensor if it is one boolean or number per env, else ``None``."""
        if key not in infos:
            return None
        values = infos[key]
        if th.is_tensor(values):
            return values.to(self.device) if tuple(values.shape) == (self.num_envs,) else None
        values = np.asarray(values)
        if values.shape == (self.num_envs,) and (values.dtype == bool or np.issubdtype(values.dtype, np.number)):
            return th.as_tensor(values, device=self.device)
        return None

    def reset(self, *, seed: int | None = None) -> tuple[th.Tensor, dict[str, Any]]:
        obs, info = self.vector_env.reset(seed=seed)
        return self._tensor(obs), info

    def _final_obs(self, infos: dict[str, Any], done: th.Tensor) -> th.Tensor:
        """``(N, n_obs)``: each finished env's last observation (zeros for the others)."""
        final = infos.get("final_obs")
        if th.is_tensor(final):
            return th.where(done[:, None], final.to(self.device, th.float32), th.zeros((), device=self.device))
        rows = np.zeros((self.num_envs, *self.single_observation_space.shape), dtype=np.float32)
        for i in np.flatnonzero(done.cpu().numpy()):
            rows[i] = final[i]
        return self._tensor(rows)

    def step(self, actions: th.Tensor):
        actions = actions.detach()
        actions = actions.to(self._env_device) if self._env_device is not None else actions.cpu().numpy()
        obs, reward, terminated, truncated, infos = self.vector_env.step(actions)
        terminated, truncated = self._tensor(terminated, th.bool), self._tensor(truncated, th.bool)
        done = terminated | truncated
        info: dict[str, th.Tensor] = {"final_obs": self._final_obs(infos, done)}
        final_info = infos.get("final_info", {})
        for key in dict.fromkeys([*infos, *final_info]):
            if key.startswith("_") or key in ("final_obs", "final_info") or (
                    self.info_keys is not None and key not in self.info_keys):
                continue
            values = self._column(infos, key)          # this step's value (a finished env's is its reset's)
            final = self._column(final_info, key)      # a finished env's final step
            if values is None and final is None:
                continue
            if values is None:
                values = th.zeros_like(final)
            if final is not None:
                mask = final_info.get(f"_{key}")
                finished = done if mask is None else done & self._tensor(mask, th.bool)
                values = th.where(finished, final, values)
            info[key] = values if values.dtype == th.bool else values.to(th.float32)
        return self._tensor(obs), self._tensor(reward), terminated, truncated, info

    def set_stage(self, stage: int) -> None:
        if hasattr(self.vector_env, "set_stage"):
            self.vector_env.set_stage(stage)
        else:
            self.vector_env.call("set_stage", stage)

    def close(self) -> None:
        self.vector_env.close()
