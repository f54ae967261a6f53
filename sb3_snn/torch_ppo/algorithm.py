"""The PPO update of :class:`sb3_snn.torch_ppo.TorchPPO`: its hyperparameters and SB3's ``PPO.train`` in torch."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
import torch as th
from stable_baselines3.common.policies import ActorCriticPolicy

from sb3_snn.normalization import MIN_OBS_STD
from sb3_snn.torch_ppo.storage import RolloutStorage


@dataclass(frozen=True)
class PPOConfig:
    """PPO's hyperparameters, under SB3's names (``batch_size`` is the minibatch size) and defaults
    of this project's ``snn`` block; normalisation as SB3's ``VecNormalize(norm_obs, norm_reward)``."""

    learning_rate: float = 3e-4
    n_steps: int = 256
    batch_size: int = 256
    n_epochs: int = 5
    gamma: float = 0.98
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    target_kl: float | None = 0.05
    normalize_advantage: bool = True
    norm_obs: bool = True
    norm_reward: bool = True
    clip_obs: float = 10.0
    clip_reward: float = 10.0
    min_obs_std: float = MIN_OBS_STD   # the floor under each observation entry's std (sb3_snn.normalization)

    def __post_init__(self) -> None:
        for name in ("n_steps", "batch_size", "n_epochs"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        for name in ("learning_rate", "clip_range", "clip_obs", "clip_reward"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("gamma", "gae_lambda"):
            if not 0 <= getattr(self, name) <= 1:
                raise ValueError(f"{name} must lie in [0, 1], got {getattr(self, name)!r}")
        for name in ("ent_coef", "vf_coef", "max_grad_norm", "min_obs_std"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if self.target_kl is not None and not self.target_kl > 0:
            raise ValueError(f"target_kl must be > 0 or None, got {self.target_kl!r}")

    @classmethod
    def from_sb3(cls, block: Mapping[str, Any]) -> tuple[PPOConfig, dict[str, Any]]:
        """``(config, policy_kwargs)`` from an SB3 PPO keyword block (e.g. a hyperparams.yml entry).

        :raises ValueError: naming the keys this loop does not implement (``use_sde``, schedules, ...)
        """
        block = dict(block)
        policy_kwargs = dict(block.pop("policy_kwargs", None) or {})
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(block) - names)
        if unknown:
            raise ValueError(f"PPO keys {unknown} are not supported by TorchPPO; supported: {sorted(names)}")
        return cls(**block), policy_kwargs


def ppo_update(policy: ActorCriticPolicy, storage: RolloutStorage, config: PPOConfig) -> dict[str, float]:
    """SB3's ``PPO.train`` on ``storage``: ``n_epochs`` over shuffled minibatches, stopping at ``target_kl``.

    The clipped surrogate, the unclipped value loss and the entropy bonus, with per-minibatch
    advantage normalisation; minibatch order from torch's global generator on the storage's device.

    :return: the update's figures under SB3's names (``train/approx_kl``, ``train/clip_fraction``, ...)
    """
    cfg = config
    policy.set_training_mode(True)
    flat = storage.flat()
    device = flat["obs"].device
    size = flat["obs"].shape[0]
    pg_losses, value_losses, entropy_losses, clip_fractions = [], [], [], []
    approx_kl, epochs, stopped = 0.0, 0, False
    for _ in range(cfg.n_epochs):
        kls = []
        for index in th.randperm(size, device=device).split(cfg.batch_size):
            values, log_prob, entropy = policy.evaluate_actions(flat["obs"][index], flat["actions"][index])
            values = values.flatten()
            advantages = flat["advantages"][index]
            if cfg.normalize_advantage and len(index) > 1:
                advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
            log_ratio = log_prob - flat["log_prob"][index]
            ratio = th.exp(log_ratio)
            policy_loss = -th.min(advantages * ratio,
                                  advantages * th.clamp(ratio, 1 - cfg.clip_range, 1 + cfg.clip_range)).mean()
            value_loss = th.nn.functional.mse_loss(flat["returns"][index], values)
            entropy_loss = -th.mean(-log_prob) if entropy is None else -th.mean(entropy)
            loss = policy_loss + cfg.ent_coef * entropy_loss + cfg.vf_coef * value_loss
            with th.no_grad():
                kl = float(th.mean((ratio - 1) - log_ratio))
            kls.append(kl)
            pg_losses.append(policy_loss.item())
            value_losses.append(value_loss.item())
            entropy_losses.append(entropy_loss.item())
            clip_fractions.append(float(th.mean((th.abs(ratio - 1) > cfg.clip_range).float())))
            if cfg.target_kl is not None and kl > 1.5 * cfg.target_kl:
                stopped = True
                break
            policy.optimizer.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(policy.parameters(), cfg.max_grad_norm)
            policy.optimizer.step()
        epochs += 1
        approx_kl = float(np.mean(kls))
        if stopped:
            break
    return {"train/approx_kl": approx_kl, "train/clip_fraction": float(np.mean(clip_fractions)),
            "train/policy_gradient_loss": float(np.mean(pg_losses)), "train/value_loss": float(np.mean(value_losses)),
            "train/entropy_loss": float(np.mean(entropy_losses)), "train/epochs_run": float(epochs),
            "train/std": th.exp(policy.log_std).mean().item() if hasattr(policy, "log_std") else math.nan}
