"""Digests of recorded trajectories of the single, vector and tensor envs: a change to the code around the
physics must leave every bit of them as it was.

Each env kind is driven by the scripted expert (with seeded noise, so episodes grasp, lift, slip and
end early as well as time out) over full episodes including autoresets, in each variant and both
observation modes; every observation, reward, termination and truncation goes into one SHA-256
per case (``trajectory``), every numeric info entry into another (``infos``).
``python tests/trajectory_digest.py`` prints them (for ``tests/data/trajectory_digests.json``,
under the MuJoCo release that made them);
``tests/test_trajectory_digests.py`` compares. A release of MuJoCo changes the bits (its kernels
round differently): the digests are then recorded for it, in a commit of their own.
"""

from __future__ import annotations

import hashlib
import json
import sys
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np

import gym_spacearm  # noqa: F401  (registers SpaceArmGrasp-v1)
from gym_spacearm.scripted import ScriptedGraspPolicy

#: ``(case name, obs_mode, variant, seed)`` recorded for every env kind.
CASES = (("multimodal_drifting", "multimodal", "drifting", 3), ("unimodal_floating", "unimodal", "floating", 11),
         ("multimodal_velcro", "multimodal", "velcro", 5))
#: Steps per case: a full episode and part of the next (the expert ends some episodes early).
STEPS = 450
#: Worlds of the vector and tensor envs.
NUM_ENVS = 3
#: Standard deviation of the noise added to the expert's actions (in action units).
NOISE = 0.3


class Digest:
    """A running SHA-256 of arrays and info dicts (keys sorted, numeric values only)."""

    def __init__(self) -> None:
        self._hash = hashlib.sha256()

    def add(self, value: Any) -> None:
        array = np.asarray(value)
        self._hash.update(str(array.dtype).encode() + str(array.shape).encode())
        self._hash.update(np.ascontiguousarray(array).tobytes())

    def add_info(self, info: Mapping[str, Any]) -> None:
        for key in sorted(info):
            value = info[key]
            if isinstance(value, Mapping):
                self._hash.update(key.encode())
                self.add_info(value)
                continue
            array = np.asarray(value)
            if array.dtype != object and (array.dtype == bool or np.issubdtype(array.dtype, np.number)):
                self._hash.update(key.encode())
                self.add(array)

    def hexdigest(self) -> str:
        return self._hash.hexdigest()


def _noisy(actions: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    return np.clip(actions + NOISE * rng.standard_normal(actions.shape), -1.0, 1.0).astype(np.float32)


def single(obs_mode: str, variant: str, seed: int) -> dict[str, str]:
    """The single env (``gymnasium.make``), reset by hand at each episode end."""
    env = gym.make("SpaceArmGrasp-v1", obs_mode=obs_mode, variant=variant)
    expert, rng, trajectory, infos = ScriptedGraspPolicy(env), np.random.default_rng(seed), Digest(), Digest()
    obs, info = env.reset(seed=seed)
    trajectory.add(obs)
    infos.add_info(info)
    for _ in range(STEPS):
        obs, reward, terminated, truncated, info = env.step(_noisy(expert(), rng))
        for value in (obs, reward, terminated, truncated):
            trajectory.add(value)
        infos.add_info(info)
        if terminated or truncated:
            obs, info = env.reset()
            expert.reset()
            trajectory.add(obs)
            infos.add_info(info)
    env.close()
    return {"trajectory": trajectory.hexdigest(), "infos": infos.hexdigest()}


def _host(value: Any) -> Any:
    """Tensors (and mappings of them) as numpy arrays."""
    if isinstance(value, Mapping):
        return {k: _host(v) for k, v in value.items()}
    return value.cpu().numpy() if hasattr(value, "cpu") else np.asarray(value)


def _batched(env: Any, seed: int, next_actions: Any) -> dict[str, str]:
    trajectory, infos = Digest(), Digest()
    obs, info = env.reset(seed=seed)
    trajectory.add(_host(obs))
    for _ in range(STEPS):
        obs, reward, terminated, truncated, info = env.step(next_actions())
        for value in (obs, reward, terminated, truncated):
            trajectory.add(_host(value))
        infos.add_info(_host(info))
        next_actions.episodes_ended(np.logical_or(_host(terminated), _host(truncated)))
    env.close()
    return {"trajectory": trajectory.hexdigest(), "infos": infos.hexdigest()}


class _ExpertActions:
    """The scripted expert of each world, with seeded noise; the actions it gave, kept in order."""

    def __init__(self, worlds: Any, seed: int) -> None:
        self.experts, self.rng, self.given = [ScriptedGraspPolicy(w) for w in worlds], np.random.default_rng(seed), []

    def __call__(self) -> np.ndarray:
        self.given.append(_noisy(np.stack([expert() for expert in self.experts]), self.rng))
        return self.given[-1]

    def episodes_ended(self, done: np.ndarray) -> None:
        for i in np.flatnonzero(done):
            self.experts[i].reset()


class _Replay:
    """Actions given before, in the same order."""

    def __init__(self, actions: list[np.ndarray]) -> None:
        self._actions = iter(actions)

    def __call__(self) -> Any:
        import torch

        return torch.as_tensor(next(self._actions))

    def episodes_ended(self, done: np.ndarray) -> None:
        pass


def vector(obs_mode: str, variant: str, seed: int) -> tuple[dict[str, str], list[np.ndarray]]:
    """The vector env (``gymnasium.make_vec``), same-step autoreset; and the actions it was given."""
    env = gym.make_vec("SpaceArmGrasp-v1", num_envs=NUM_ENVS, obs_mode=obs_mode, variant=variant)
    actions = _ExpertActions(env.worlds, seed)
    return _batched(env, seed, actions), actions.given


def tensor(obs_mode: str, variant: str, seed: int, actions: list[np.ndarray]) -> dict[str, str]:
    """The tensor env on the CPU (torch tensors over the C engine), given the vector env's actions."""
    env = gym.make_vec("SpaceArmGrasp-v1", num_envs=NUM_ENVS, obs_mode=obs_mode, variant=variant, backend="batch",
                       device="cpu")
    return _batched(env, seed, _Replay(actions))


def record() -> dict[str, dict[str, dict[str, str]]]:
    """kind (``single``, ``vector``, ``tensor``) -> case -> ``trajectory`` and ``infos`` digests."""
    digests: dict[str, dict[str, dict[str, str]]] = {"single": {}, "vector": {}, "tensor": {}}
    for name, obs_mode, variant, seed in CASES:
        digests["single"][name] = single(obs_mode, variant, seed)
        digests["vector"][name], actions = vector(obs_mode, variant, seed)
        digests["tensor"][name] = tensor(obs_mode, variant, seed, actions)
    return digests


if __name__ == "__main__":
    json.dump(record(), sys.stdout, indent=2)
    print()
