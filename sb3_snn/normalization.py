"""Observation normalisation with a floor under each feature's standard deviation.

SB3's ``VecNormalize`` divides each observation entry by its running standard deviation. An entry
that barely varies in training (the gripper's orientation held by the expert, an object property
with a few discrete values) gets a standard deviation near zero, and any change at evaluation
becomes a huge normalised value: clipped to ``clip_obs``, an extreme input the policy never met.
Here that deviation is floored at :data:`MIN_OBS_STD` (in the entry's own unit), so a change of
``d`` becomes at most ``d / MIN_OBS_STD``.

:class:`FlooredRunningMeanStd` is SB3's ``RunningMeanStd`` whose ``var`` reads at least
``min_std ** 2``; :func:`vec_normalize` makes a ``VecNormalize`` with it. Everything that reads
``obs_rms.var`` (the normalisation itself, saved statistics, :mod:`sb3_snn.export`) sees the
floored value, and the statistics pickle with it (``VecNormalize.load`` restores the floor).
:class:`sb3_snn.torch_ppo.TorchPPO`'s normaliser applies the same floor.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

#: The floor under an observation entry's standard deviation, in the entry's unit (m, m/s, N, ...).
#: Measured on the scripted expert's episodes of the training distribution, six of the 58 entries
#: of SpaceArmGrasp-v1's multimodal observation vary less (the gripper's approach-axis components
#: 0.0003-0.009, the object's side 0.007, one arm joint 0.0098); every other one varies more than twice as much.
MIN_OBS_STD = 0.01


class FlooredRunningMeanStd(RunningMeanStd):
    """SB3's running mean and variance, whose ``var`` is at least ``min_std ** 2`` when read.

    :param min_std: the floor under the standard deviation (the entries' unit).
    """

    def __init__(self, epsilon: float = 1e-4, shape: tuple[int, ...] = (), min_std: float = MIN_OBS_STD) -> None:
        if not (isinstance(min_std, (int, float)) and np.isfinite(min_std) and min_std >= 0):
            raise ValueError(f"min_std must be a finite number >= 0, got {min_std!r}")
        self.min_var = float(min_std) ** 2
        super().__init__(epsilon=epsilon, shape=shape)

    @property
    def var(self) -> np.ndarray:
        return np.maximum(self._var, self.min_var)

    @var.setter
    def var(self, value: Any) -> None:
        self._var = np.asarray(value, dtype=np.float64)

    @property
    def min_std(self) -> float:
        return float(np.sqrt(self.min_var))

    def copy(self) -> FlooredRunningMeanStd:
        new = FlooredRunningMeanStd(shape=self.mean.shape, min_std=self.min_std)
        new.mean, new.var, new.count = self.mean.copy(), self._var.copy(), float(self.count)
        return new

    @classmethod
    def of(cls, rms: RunningMeanStd, min_std: float = MIN_OBS_STD) -> FlooredRunningMeanStd:
        """``rms``'s statistics (a copy) with the floor ``min_std``."""
        new = cls(shape=np.shape(rms.mean), min_std=min_std)
        new.mean, new.var, new.count = np.array(rms.mean, dtype=np.float64), np.array(rms.var), float(rms.count)
        return new


def vec_normalize(venv: VecEnv, min_obs_std: float = MIN_OBS_STD, **kwargs: Any) -> VecNormalize:
    """``VecNormalize(venv, **kwargs)`` whose observation statistics floor the standard deviation of
    every entry at ``min_obs_std`` (Box observations)."""
    normalized = VecNormalize(venv, **kwargs)
    if isinstance(normalized.obs_rms, dict):
        raise ValueError("vec_normalize floors Box-observation statistics; this env's observations are a Dict")
    normalized.obs_rms = FlooredRunningMeanStd.of(normalized.obs_rms, min_obs_std)
    return normalized
