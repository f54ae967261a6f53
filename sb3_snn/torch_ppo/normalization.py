"""Running normalisation of observations and rewards on the device: SB3's ``VecNormalize`` in torch."""

from __future__ import annotations

from typing import Any, Mapping

import torch as th

from sb3_snn.normalization import MIN_OBS_STD


class RunningNorm:
    """SB3's ``RunningMeanStd`` in torch (float64, on the device): the running mean and variance of a
    stream of batches (Chan et al.'s parallel update), starting from ``count = epsilon``."""

    def __init__(self, shape: tuple[int, ...], device: th.device, epsilon: float = 1e-4) -> None:
        self.mean = th.zeros(shape, dtype=th.float64, device=device)
        self.var = th.ones(shape, dtype=th.float64, device=device)
        self.count = epsilon

    def update(self, batch: th.Tensor) -> None:
        batch = batch.to(th.float64)
        mean, var, n = batch.mean(0), batch.var(0, correction=0), batch.shape[0]
        delta, total = mean - self.mean, self.count + n
        self.mean = self.mean + delta * n / total
        self.var = (self.var * self.count + var * n + delta.square() * self.count * n / total) / total
        self.count = total

    def state_dict(self) -> dict[str, Any]:
        return {"mean": self.mean, "var": self.var, "count": self.count}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        self.mean = state["mean"].to(self.mean.device)
        self.var = state["var"].to(self.var.device)
        self.count = float(state["count"])


class Normalizer:
    """Observations standardised and rewards scaled by running statistics, as SB3's
    ``VecNormalize(norm_obs, norm_reward, clip_obs, clip_reward, gamma)`` does, on ``device``.

    :param n_obs: observation size
    :param num_envs: environments stepped together (one discounted return per env)
    :param norm_obs: standardise observations
    :param norm_reward: scale rewards by the running standard deviation of the discounted return
    :param clip_obs: bound of the standardised observations
    :param clip_reward: bound of the scaled rewards
    :param gamma: the discount of the return whose variance scales the rewards
    :param min_obs_std: the floor under each observation entry's standard deviation
        (:data:`sb3_snn.normalization.MIN_OBS_STD`)
    """

    def __init__(self, n_obs: int, num_envs: int, device: th.device, norm_obs: bool = True, norm_reward: bool = True,
                 clip_obs: float = 10.0, clip_reward: float = 10.0, gamma: float = 0.99,
                 min_obs_std: float = MIN_OBS_STD) -> None:
        self.norm_obs, self.norm_reward, self.min_obs_var = norm_obs, norm_reward, float(min_obs_std) ** 2
        self.clip_obs, self.clip_reward, self.gamma = clip_obs, clip_reward, gamma
        #: Running statistics of the raw observations, ``(n_obs,)``.
        self.obs = RunningNorm((n_obs,), device)
        #: Running statistics of the discounted return, a scalar.
        self.ret = RunningNorm((), device)
        self._ret = th.zeros(num_envs, dtype=th.float64, device=device)

    def update_obs(self, obs: th.Tensor) -> None:
        """Add a batch ``(N, n_obs)`` of raw observations to the statistics (when normalising them)."""
        if self.norm_obs:
            self.obs.update(obs)

    def normalize_obs(self, obs: th.Tensor) -> th.Tensor:
        """Observations as the policy sees them (standardised by the running statistics, clipped)."""
        if not self.norm_obs:
            return obs
        z = (obs.to(th.float64) - self.obs.mean) / th.sqrt(self.obs.var.clamp(min=self.min_obs_var) + 1e-8)
        return z.clamp(-self.clip_obs, self.clip_obs).to(th.float32)

    def scale_rewards(self, reward: th.Tensor, done: th.Tensor) -> th.Tensor:
        """This step's rewards ``(N,)`` scaled (the return statistics updated first, as SB3 does)."""
        if not self.norm_reward:
            return reward
        self._ret = self._ret * self.gamma + reward.to(th.float64)
        self.ret.update(self._ret)
        self._ret[done] = 0.0
        scaled = reward.to(th.float64) / th.sqrt(self.ret.var + 1e-8)
        return scaled.clamp(-self.clip_reward, self.clip_reward).to(th.float32)
