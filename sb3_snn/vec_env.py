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

``env_method``, ``get_attr`` and ``set_attr`` reach the per-env objects of the vector env: its
``worlds`` (:class:`gym_spacearm.vector.World` views) or, for Gymnasium's own vector envs, its
``envs`` (as they reach the sub-environments of a ``DummyVecEnv``).

A vector env whose arrays are torch tensors (``gymnasium.make_vec("SpaceArmGrasp-v1", num_envs=N,
device="cuda")``: its ``device`` attribute is a torch device) is adapted the same way, its arrays
crossing to the host at this boundary each step (SB3's buffers are numpy): the compatible path, not
the fast one (:class:`sb3_snn.torch_ppo.TorchPPO` keeps them on the device).
"""

from __future__ import annotations

from typing import Any, Sequence

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices


def to_host(value: Any) -> Any:
    """A torch tensor (or a dict of them) as numpy; anything else as it is."""
    if type(value) is np.ndarray:     # the common case, first: this runs for every info key of every step
        return value
    if isinstance(value, dict):
        return {k: to_host(v) for k, v in value.items()}
    return value.detach().cpu().numpy() if hasattr(value, "detach") and hasattr(value, "cpu") else value


class VectorEnvAdapter(VecEnv):
    """Expose ``vector_env`` through SB3's ``VecEnv`` interface.

    :param vector_env: a Gymnasium ``VectorEnv`` whose ``metadata["autoreset_mode"]`` is
        ``AutoresetMode.SAME_STEP``, on numpy arrays or on torch tensors (on its ``device``). ``step``
        writes the rewards and dones into preallocated arrays (overwritten by the next step, as SB3's
        own ``VecEnv`` buffers are).
    """

    def __init__(self, vector_env: VectorEnv) -> None:
        mode = vector_env.metadata.get("autoreset_mode")
        if mode != AutoresetMode.SAME_STEP:
            raise ValueError(f"vector_env must autoreset in the same step (AutoresetMode.SAME_STEP), got {mode!r}")
        self.vector_env = vector_env
        #: The torch device of the vector env's arrays (``None``: numpy arrays).
        self.device = getattr(vector_env, "device", None)
        super().__init__(vector_env.num_envs, vector_env.single_observation_space,
                         vector_env.single_action_space)
        self._actions: np.ndarray | None = None
        self._rewards = np.zeros(self.num_envs, dtype=np.float32)
        self._dones = np.zeros(self.num_envs, dtype=bool)

    def reset(self):
        seeds = self._seeds if any(s is not None for s in self._seeds) else None
        options = self._options[0] if self._options and self._options[0] else None
        obs, infos = self.vector_env.reset(seed=seeds, options=options)
        self.reset_infos = self._per_env(infos)
        self._reset_seeds()
        self._reset_options()
        return to_host(obs)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)
        if self.device is not None:
            import torch

            self._actions = torch.as_tensor(self._actions, device=self.device)

    def step_wait(self):
        obs, rewards, terminated, truncated, infos = self.vector_env.step(self._actions)
        obs, rewards, terminated, truncated = (to_host(x) for x in (obs, rewards, terminated, truncated))
        np.logical_or(terminated, truncated, out=self._dones)
        np.copyto(self._rewards, rewards, casting="same_kind")
        per_env = self._per_env(infos)
        if self._dones.any():
            done = np.flatnonzero(self._dones)
            final = self._per_env(infos["final_info"], rows=done)
            for i in done.tolist():
                # The step's info is the final one; what only the reset wrote (its draws) is the reset info.
                self.reset_infos[i] = {k: v for k, v in per_env[i].items() if k not in final[i]}
                per_env[i] = final[i]
                per_env[i]["terminal_observation"] = to_host(_row(infos["final_obs"], i))
        for i, value in enumerate((truncated & ~terminated).tolist()):
            per_env[i]["TimeLimit.truncated"] = value
        return obs, self._rewards, self._dones, per_env

    def _per_env(self, infos: dict[str, Any], rows: Sequence[int] | None = None) -> list[dict[str, Any]]:
        """Gymnasium's dict of masked arrays as one dict per env (only ``rows`` filled if given).

        Keys present in every env are converted one column at a time (``tolist``) and zipped into
        the dicts; masked keys are filled where their mask is set.
        """
        wanted = range(self.num_envs) if rows is None else [int(r) for r in rows]
        infos = {k: to_host(v) if k != "final_info" else v for k, v in infos.items() if k != "final_obs"}
        full, partial = [], []
        whole: dict[int, bool] = {}   # whether a mask is all true, by mask (keys often share one)
        for key in infos:
            if key.startswith("_") or key == "final_info":
                continue
            mask = infos.get("_" + key)
            if mask is not None and id(mask) not in whole:
                whole[id(mask)] = bool(mask.all())
            (full if mask is None or whole[id(mask)] else partial).append(key)
        columns = [infos[k].tolist() if isinstance(infos[k], np.ndarray) else list(infos[k]) for k in full]
        if rows is None:   # every env: one row of the columns per env, transposed by zip
            out: list[dict[str, Any]] = [dict(zip(full, row, strict=True))
                                         for row in zip(*columns, strict=True)] if full else [{} for _ in wanted]
        else:
            out = [{} for _ in range(self.num_envs)]
            for i in wanted:
                out[i] = dict(zip(full, (column[i] for column in columns), strict=True))
        chosen = set(wanted)
        for key in partial:
            values, mask = infos[key], infos["_" + key]
            for i in np.flatnonzero(mask).tolist():
                if i in chosen:
                    value = values[i]
                    out[i][key] = value.item() if isinstance(value, np.generic) else value
        return out

    def close(self) -> None:
        self.vector_env.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        raise NotImplementedError(f"{type(self.vector_env).__name__} does not render; render a single env")

    def _targets(self, indices: VecEnvIndices) -> list[Any]:
        """The per-env objects: the vector env's ``worlds`` (views of one engine) or its ``envs``."""
        targets = getattr(self.vector_env, "worlds", None)
        if targets is None:
            targets = getattr(self.vector_env, "envs", None)
        if targets is None:
            raise AttributeError(f"{type(self.vector_env).__name__} lists no per-env objects in `worlds` or "
                                 "`envs`: get_attr, set_attr and env_method need one of them")
        return [targets[i] for i in self._get_indices(indices)]

    @staticmethod
    def _attr(target: Any, name: str) -> Any:
        getter = getattr(target, "get_wrapper_attr", None)
        return getter(name) if getter is not None else getattr(target, name)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [self._attr(target, attr_name) for target in self._targets(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for target in self._targets(indices):
            setattr(target, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        return [self._attr(target, method_name)(*method_args, **method_kwargs) for target in self._targets(indices)]

    def env_is_wrapped(self, wrapper_class, indices: VecEnvIndices = None) -> list[bool]:
        from stable_baselines3.common import env_util

        return [isinstance(target, gym.Env) and env_util.is_wrapped(target, wrapper_class)
                for target in self._targets(indices)]


def _row(batch: Any, i: int) -> Any:
    """Row ``i`` of a batch of observations (an array, an object array, or a dict of arrays)."""
    return {k: v[i] for k, v in batch.items()} if isinstance(batch, dict) else batch[i]
