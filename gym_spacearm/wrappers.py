"""Observation wrappers that select modalities and flatten them into one float32 ``Box``."""

from __future__ import annotations

from typing import Mapping, Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces

#: Modalities per ``obs_mode``, in their fixed concatenation order. ``dict`` keeps the raw ``Dict``.
OBS_MODES: dict[str, tuple[str, ...] | None] = {
    "multimodal": ("geometry", "tactile", "semantic"),
    "unimodal": ("geometry",),
    "dict": None,
}


def check_obs_mode(obs_mode: str) -> str:
    """Return ``obs_mode`` if it is known, else raise ``ValueError`` listing the allowed values."""
    if obs_mode not in OBS_MODES:
        raise ValueError(f"obs_mode must be one of {list(OBS_MODES)}, got {obs_mode!r}")
    return obs_mode


def flat_space(space: spaces.Dict, modalities: Sequence[str],
               names: Mapping[str, Sequence[str]]) -> tuple[spaces.Box, tuple[str, ...]]:
    """The float32 ``Box`` of ``modalities`` of ``space`` concatenated in that order, and the name of
    each entry (``modality/name``, from ``names``): what :class:`FlattenModalities` and the vector
    env observe."""
    boxes = [space[m] for m in modalities]
    box = spaces.Box(np.concatenate([b.low for b in boxes]), np.concatenate([b.high for b in boxes]),
                     dtype=np.float32)
    return box, tuple(f"{m}/{n}" for m in modalities for n in names.get(m, ()))


class FlattenModalities(gym.ObservationWrapper):
    """Concatenate the chosen modalities of a ``Dict`` observation, in the order given.

    :param env: an environment whose observation space is a ``Dict`` of 1-D ``Box`` spaces.
    :param modalities: keys to keep, e.g. ``("geometry", "tactile", "semantic")``.

    ``feature_names`` lists the name of every entry of the flat vector, e.g. ``geometry/gap``.
    """

    def __init__(self, env: gym.Env, modalities: Sequence[str]) -> None:
        super().__init__(env)
        space = env.observation_space
        if not isinstance(space, spaces.Dict):
            raise TypeError(f"FlattenModalities needs a Dict observation space, got {space}")
        modalities = tuple(modalities)
        unknown = [m for m in modalities if m not in space.spaces]
        if unknown or not modalities:
            raise ValueError(f"modalities must be a non-empty subset of {list(space.spaces)}, got {list(modalities)}")
        self.modalities = modalities
        self.observation_space, self.feature_names = flat_space(space, modalities,
                                                                getattr(env.unwrapped, "feature_names", {}))

    def observation(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        return np.concatenate([observation[m] for m in self.modalities])


def apply_obs_mode(env: gym.Env, obs_mode: str) -> gym.Env:
    """Wrap ``env`` for ``obs_mode`` ("multimodal", "unimodal" or "dict")."""
    modalities = OBS_MODES[check_obs_mode(obs_mode)]
    return env if modalities is None else FlattenModalities(env, modalities)


def flatten_observations(observations: list[dict[str, np.ndarray]], n_inputs: int) -> np.ndarray:
    """``Dict`` observations as the ``(B, n_inputs)`` flat batch of the ``obs_mode`` with that many
    inputs (58 multimodal, 39 unimodal), in the wrappers' concatenation order."""
    for modalities in OBS_MODES.values():
        if modalities and sum(observations[0][m].size for m in modalities) == n_inputs:
            return np.stack([np.concatenate([o[m] for m in modalities]) for o in observations])
    sizes = {mode: sum(observations[0][m].size for m in mods) for mode, mods in OBS_MODES.items() if mods}
    raise ValueError(f"n_inputs must be the size of an obs_mode of SpaceArmGrasp-v1 {sizes}, got {n_inputs}")


class HoldFeatures(gym.ObservationWrapper):
    """Hold named entries of a flat observation at fixed values: an input ablation.

    Evaluating a trained policy with one input held at what it saw in training, or at a neutral
    value, measures how much its behaviour depends on that input (e.g. ``semantic/attached``, 1
    only on the velcro variant, held at 0 for a policy trained on free cubes).

    :param env: an environment with a flat ``Box`` observation and its ``feature_names`` (the
        ``multimodal`` or ``unimodal`` obs_mode of SpaceArmGrasp-v1, :class:`FlattenModalities`).
    :param values: ``feature name -> value`` in the observation's own units, e.g.
        ``{"semantic/attached": 0.0}``; a name is an entry of ``feature_names``.
    :raises ValueError: for a name not among the env's features (the message lists them), or a
        value outside that feature's bounds in the observation space
    """

    def __init__(self, env: gym.Env, values: Mapping[str, float]) -> None:
        super().__init__(env)
        try:
            names = env.get_wrapper_attr("feature_names")
        except AttributeError:
            names = None
        if not isinstance(env.observation_space, spaces.Box) or not isinstance(names, (tuple, list)):
            raise TypeError("HoldFeatures needs a flat observation with feature_names (obs_mode multimodal or "
                            f"unimodal), got {env.observation_space}")
        names = tuple(names)
        unknown = [name for name in values if name not in names]
        if unknown or not values:
            raise ValueError(f"values must name features of this observation, one or more of {list(names)}, "
                             f"got {list(values)}")
        self.values = {name: float(value) for name, value in values.items()}
        self._index = np.array([names.index(name) for name in self.values])
        low, high = self.observation_space.low[self._index], self.observation_space.high[self._index]
        for (name, value), lo, hi in zip(self.values.items(), low, high, strict=True):
            if not lo <= value <= hi:
                raise ValueError(f"values[{name!r}] must lie in the feature's bounds [{lo:g}, {hi:g}], got {value}")
        self._held = np.array(list(self.values.values()), dtype=self.observation_space.dtype)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        held = np.array(observation, copy=True)
        held[self._index] = self._held
        return held


def parse_held_features(specs: Sequence[str]) -> dict[str, float]:
    """``["semantic/attached=0", ...]`` -> ``{"semantic/attached": 0.0, ...}`` (the CLI's ``NAME=VALUE``)."""
    values: dict[str, float] = {}
    for spec in specs:
        name, sep, value = spec.partition("=")
        try:
            if not sep or not name:
                raise ValueError
            values[name] = float(value)
        except ValueError:
            raise ValueError(f"a held feature is NAME=VALUE with a number VALUE, e.g. semantic/attached=0; "
                             f"got {spec!r}") from None
    return values
