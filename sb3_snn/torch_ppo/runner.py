"""The runner of PPO on device tensors: rollouts, curriculum, statistics, logging, checkpoints, SB3 export.

:class:`TorchPPO` drives a :class:`~sb3_snn.torch_ppo.env.TorchVecEnv` with an SB3 actor-critic
policy; the update is :func:`~sb3_snn.torch_ppo.algorithm.ppo_update` on a
:class:`~sb3_snn.torch_ppo.storage.RolloutStorage`, the normalisation a
:class:`~sb3_snn.torch_ppo.normalization.Normalizer`, the curriculum a
:class:`sb3_snn.curriculum.CurriculumTracker` and the outcome curves an
:class:`sb3_snn.outcomes.OutcomeWindow`: the pieces the SB3 path uses too.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections import deque
from pathlib import Path
from typing import Any, Mapping

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.policies import ActorCriticPolicy

from sb3_snn.activity import ActivityRecorder
from sb3_snn.curriculum import CurriculumSchedule, CurriculumTracker
from sb3_snn.energy import rollout_figures
from sb3_snn.outcomes import OUTCOME_WINDOW, EpisodeFlagLatch, OutcomeWindow
from sb3_snn.policy import ANNPolicy, SNNPolicy
from sb3_snn.torch_ppo.algorithm import PPOConfig, ppo_update
from sb3_snn.torch_ppo.env import TorchVecEnv, TorchVectorAdapter
from sb3_snn.torch_ppo.normalization import Normalizer
from sb3_snn.torch_ppo.storage import RolloutStorage

#: Policies by the names SB3 knows them by (``"SNNPolicy"``, ``"ANNPolicy"``).
POLICY_CLASSES: dict[str, type[ActorCriticPolicy]] = {"SNNPolicy": SNNPolicy, "ANNPolicy": ANNPolicy}
#: Finished episodes the logged episode statistics average over (SB3's ``stats_window_size``).
STATS_WINDOW = OUTCOME_WINDOW
#: The final flags of finished episodes that the curriculum reads.
CURRICULUM_KEYS = ("is_success", "stage")


def _atomic_save(obj: Any, path: Path) -> None:
    tmp = path.with_name(path.name + ".tmp")
    th.save(obj, tmp)
    os.replace(tmp, path)


class TorchPPO:
    """PPO on a :class:`TorchVecEnv`, every tensor on the env's device.

    :param policy: ``"SNNPolicy"``, ``"ANNPolicy"`` or an ``ActorCriticPolicy`` subclass
    :param env: a :class:`~sb3_snn.torch_ppo.env.TorchVecEnv`, or a Gymnasium vector env with same-step
        autoreset (numpy or torch arrays), adapted by :class:`~sb3_snn.torch_ppo.env.TorchVectorAdapter`
    :param config: hyperparameters
    :param policy_kwargs: the policy's keyword arguments (``hidden_sizes``, ``num_steps``, ...)
    :param curriculum: a stage schedule (the env must have ``set_stage``); ``None``: no curriculum
    :param start_stage: the stage of a fresh run
    :param outcome_keys: info flags logged as ``outcome/<key>``: the rolling rate over 100 episodes of
        those in which the flag was true at any step (as ``sb3_snn.callbacks.EpisodeOutcomeCallback``
        and an evaluation count it)
    :param tensorboard_log: a folder for TensorBoard event files (``None``: no logging)
    :param seed: seeds torch (the policy's init, sampling, minibatch order) and the env's first reset
    """

    def __init__(self, policy: str | type[ActorCriticPolicy], env: TorchVecEnv, config: PPOConfig | None = None,
                 policy_kwargs: Mapping[str, Any] | None = None, curriculum: CurriculumSchedule | None = None,
                 start_stage: int = 1, outcome_keys: tuple[str, ...] = (), tensorboard_log: str | Path | None = None,
                 seed: int = 0) -> None:
        if isinstance(policy, str):
            if policy not in POLICY_CLASSES:
                raise ValueError(f"policy must be one of {sorted(POLICY_CLASSES)} or a policy class, got {policy!r}")
            policy = POLICY_CLASSES[policy]
        self.config = cfg = config or PPOConfig()
        if isinstance(env, gym.vector.VectorEnv):   # Gymnasium's contract: translated once, here
            env = TorchVectorAdapter(env)
        self.env, self.device, self.seed = env, th.device(env.device), seed
        self.policy_class, self.policy_kwargs = policy, dict(policy_kwargs or {})
        th.manual_seed(seed)
        lr = cfg.learning_rate
        self.policy: ActorCriticPolicy = policy(env.single_observation_space, env.single_action_space,
                                                lambda _: lr, **self.policy_kwargs).to(self.device)
        n_obs, n_act, n = env.single_observation_space.shape[0], env.single_action_space.shape[0], env.num_envs
        #: The rollout: what the policy saw and did, the rewards, the episode bookkeeping (on the device).
        self.storage = RolloutStorage(cfg.n_steps, n, n_obs, n_act, self.device)
        #: Observation and reward normalisation (SB3's ``VecNormalize``, on the device).
        self.normalizer = Normalizer(n_obs, n, self.device, cfg.norm_obs, cfg.norm_reward, cfg.clip_obs,
                                     cfg.clip_reward, cfg.gamma, cfg.min_obs_std)
        self.low = th.as_tensor(env.single_action_space.low, device=self.device)
        self.high = th.as_tensor(env.single_action_space.high, device=self.device)
        self.num_timesteps = 0
        self.curriculum, self.start_stage = curriculum, start_stage
        #: The curriculum's state (``None`` without a curriculum).
        self.tracker = CurriculumTracker(curriculum, start_stage) if curriculum is not None else None
        self.outcome_keys = tuple(outcome_keys)
        #: The rolling rate of each outcome key over the last finished episodes (``outcome/<key>``).
        self.outcomes = OutcomeWindow(self.outcome_keys, STATS_WINDOW) if self.outcome_keys else None
        self._latch = EpisodeFlagLatch(self.outcome_keys) if self.outcome_keys else None
        self.episode_returns: deque[float] = deque(maxlen=STATS_WINDOW)
        self.episode_lengths: deque[float] = deque(maxlen=STATS_WINDOW)
        self.tensorboard_log = Path(tensorboard_log) if tensorboard_log is not None else None
        self._writer = None
        self._obs: th.Tensor | None = None
        self._ep_return = th.zeros(n, device=self.device)
        self._ep_length = th.zeros(n, device=self.device)
        self._episode_starts = th.ones(n, device=self.device)
        self.last_figures: dict[str, float] = {}

    # ------------------------------------------------------------------ views
    @property
    def stage(self) -> int:
        """The curriculum's current stage (``start_stage`` without a curriculum)."""
        return self.tracker.stage if self.tracker is not None else self.start_stage

    @property
    def stage_history(self) -> list[tuple[int, int]]:
        """``(num_timesteps, stage)`` at the start and at every change."""
        return self.tracker.history if self.tracker is not None else [(0, self.start_stage)]

    @property
    def obs_norm(self):
        """The running statistics of the observations (:class:`~sb3_snn.torch_ppo.normalization.RunningNorm`)."""
        return self.normalizer.obs

    @property
    def ret_norm(self):
        """The running statistics of the discounted return."""
        return self.normalizer.ret

    def normalize_obs(self, obs: th.Tensor) -> th.Tensor:
        """Observations as the policy sees them (standardised by the running statistics, clipped)."""
        return self.normalizer.normalize_obs(obs)

    def predict(self, obs: th.Tensor, deterministic: bool = True) -> th.Tensor:
        """Actions for raw observations ``(N, n_obs)`` (normalised with the frozen statistics, clipped to the space)."""
        with th.no_grad():
            actions, _, _ = self.policy(self.normalize_obs(obs), deterministic=deterministic)
        return actions.clamp(self.low, self.high)


    # ------------------------------------------------------------------ one rollout
    def collect_rollout(self) -> dict[str, th.Tensor]:
        """``n_steps`` steps of every env into :attr:`storage`; returns the rollout's finished-episode events
        (``done``, each final flag the curriculum reads, and per outcome key ``outcome/<key>``, whether
        it fired at any step of the episode; ``(n_steps, N)``, meaningful where ``done``) for the
        curriculum and the outcome statistics."""
        cfg, buf, norm = self.config, self.storage, self.normalizer
        if self._obs is None:
            self._obs = self.env.reset(seed=self.seed)[0]
            norm.update_obs(self._obs)
        n = self.env.num_envs
        events = {"done": buf["done"]}   # the rollout's own done flags (read before the next rollout)
        self.policy.set_training_mode(False)
        for t in range(cfg.n_steps):
            obs = norm.normalize_obs(self._obs)
            with th.no_grad():
                actions, values, log_prob = self.policy(obs)
            next_obs, reward, terminated, truncated, info = self.env.step(actions.clamp(self.low, self.high))
            done = terminated | truncated
            self.num_timesteps += self.env.num_envs
            self._ep_return += reward
            self._ep_length += 1
            norm.update_obs(next_obs)
            buf["rewards"][t] = norm.scale_rewards(reward, done)
            buf["cut"][t] = truncated & ~terminated   # a time limit: bootstrapped after the rollout
            buf["final_obs"][t] = norm.normalize_obs(info["final_obs"])
            buf["obs"][t], buf["actions"][t], buf["log_prob"][t] = obs, actions, log_prob
            buf["values"][t], buf["starts"][t] = values.flatten(), self._episode_starts
            buf["done"][t] = done
            buf["ep_return"][t], buf["ep_length"][t] = self._ep_return, self._ep_length
            self._ep_return = self._ep_return.masked_fill(done, 0.0)
            self._ep_length = self._ep_length.masked_fill(done, 0.0)
            for key in set(CURRICULUM_KEYS) & set(info):   # final flags (read at the steps with a done)
                if key not in events:
                    events[key] = th.zeros((cfg.n_steps, n), device=self.device)
                events[key][t] = info[key].float()
            if self._latch is not None:                     # fired at any step of the episode so far
                outcomes = self._latch.step({k: info[k] for k in self.outcome_keys if k in info}, done)
                for key, fired in outcomes.items():
                    events.setdefault(f"outcome/{key}", th.zeros((cfg.n_steps, n), device=self.device))[t] = fired.float()
            self._episode_starts = done.float()
            self._obs = next_obs
        # Nothing above waits for the device; what needs the host happens once, here.
        cut = buf["cut"].flatten().nonzero().squeeze(1)
        with th.no_grad():
            if len(cut):   # r + gamma V(final obs), the policy as it was during the rollout (as SB3)
                final_values = self.policy.predict_values(buf["final_obs"].flatten(0, 1)[cut]).flatten()
                buf["rewards"].view(-1)[cut] += cfg.gamma * final_values
            last_values = self.policy.predict_values(norm.normalize_obs(self._obs)).flatten()
        self.episode_returns.extend(buf["ep_return"][buf["done"]].tolist())   # in step order, as SB3's
        self.episode_lengths.extend(buf["ep_length"][buf["done"]].tolist())
        buf.compute_returns_and_advantages(last_values, self._episode_starts, cfg.gamma, cfg.gae_lambda)
        return events

    # ------------------------------------------------------------------ one update
    def train(self) -> dict[str, float]:
        """One PPO update on :attr:`storage` (:func:`~sb3_snn.torch_ppo.algorithm.ppo_update`)."""
        return ppo_update(self.policy, self.storage, self.config)

    # ------------------------------------------------------------------ curriculum and statistics
    def _digest(self, events: dict[str, th.Tensor]) -> dict[str, float]:
        """Feed the rollout's finished episodes to the curriculum and the outcome windows (on the host)."""
        done = events["done"].cpu().numpy()
        host = {k: v.cpu().numpy() for k, v in events.items() if k != "done"}
        for t, i in zip(*np.nonzero(done), strict=True):
            for key in self.outcome_keys:
                if f"outcome/{key}" in host:
                    self.outcomes.add(key, host[f"outcome/{key}"][t, i])
            if self.tracker is not None and "is_success" in host:
                self.tracker.record(host["is_success"][t, i], host["stage"][t, i] if "stage" in host else None)
        figures: dict[str, float] = {}
        if self.tracker is not None:
            new = self.tracker.update(self.num_timesteps)
            if new is not None:
                self.env.set_stage(new)
            figures["curriculum/stage"] = float(self.stage)
            if self.tracker.successes:
                figures["curriculum/success_rate"] = self.tracker.success_rate
        if self.outcomes is not None:
            figures.update({f"outcome/{key}": rate for key, rate in self.outcomes.rates().items()})
        if self.episode_returns:
            figures["rollout/ep_rew_mean"] = float(np.mean(self.episode_returns))
            figures["rollout/ep_len_mean"] = float(np.mean(self.episode_lengths))
        return figures

    def _energy_figures(self, recorder: ActivityRecorder) -> dict[str, float]:
        policy = self.policy
        if not hasattr(policy, "energy_estimate") or recorder.activity_of(
                policy.mlp_extractor.actor.layers[0]).samples == 0:
            return {}
        return rollout_figures(recorder, policy)[0]

    def _log(self, figures: Mapping[str, float]) -> None:
        if self.tensorboard_log is None:
            return
        if self._writer is None:
            from torch.utils.tensorboard import SummaryWriter

            self._writer = SummaryWriter(str(self.tensorboard_log))
        for key, value in figures.items():
            if math.isfinite(value):
                self._writer.add_scalar(key, value, self.num_timesteps)
        self._writer.flush()

    # ------------------------------------------------------------------ the loop
    def learn(self, total_timesteps: int, checkpoint_dir: str | Path | None = None, checkpoint_every: int = 0,
              verbose: int = 0) -> TorchPPO:
        """Train until :attr:`num_timesteps` reaches ``total_timesteps`` (a loaded run continues to it).

        :param checkpoint_dir: where :meth:`save` writes ``checkpoint.pt`` every ``checkpoint_every``
            env steps and at the end (``None``: no checkpoints)
        :param verbose: 1 prints one line per rollout
        """
        if isinstance(total_timesteps, bool) or not isinstance(total_timesteps, int) or total_timesteps < 1:
            raise ValueError(f"total_timesteps must be an integer >= 1, got {total_timesteps!r}")
        if checkpoint_every < 0:
            raise ValueError(f"checkpoint_every must be >= 0, got {checkpoint_every!r}")
        if self.tracker is not None and self._obs is None:
            self.env.set_stage(self.stage)
        recorder = ActivityRecorder().attach(self.policy) if hasattr(self.policy, "energy_estimate") else None
        last_checkpoint = self.num_timesteps
        try:
            while self.num_timesteps < total_timesteps:
                start = time.perf_counter()
                if recorder is not None:
                    recorder.reset()
                events = self.collect_rollout()
                collected = time.perf_counter()
                figures = {**self._digest(events), **(self._energy_figures(recorder) if recorder else {})}
                figures.update(self.train())
                now = time.perf_counter()
                figures["time/fps"] = self.config.n_steps * self.env.num_envs / (now - start)
                figures["time/rollout_fraction"] = (collected - start) / (now - start)
                self.last_figures = figures
                self._log(figures)
                if verbose:
                    print(f"{self.num_timesteps} steps: " + ", ".join(
                        f"{k.split('/')[-1]} {v:.3g}" for k, v in figures.items() if k.split("/")[0] in
                        ("rollout", "curriculum", "outcome") or k == "train/approx_kl"), flush=True)
                if checkpoint_dir is not None and checkpoint_every and \
                        self.num_timesteps - last_checkpoint >= checkpoint_every:
                    self.save(Path(checkpoint_dir) / "checkpoint.pt")
                    last_checkpoint = self.num_timesteps
        finally:
            if recorder is not None:
                recorder.detach()
        if checkpoint_dir is not None:
            self.save(Path(checkpoint_dir) / "checkpoint.pt")
        return self

    # ------------------------------------------------------------------ to Stable-Baselines3
    def to_sb3(self, venv: Any) -> tuple[Any, Any]:
        """``(PPO, VecNormalize)`` on ``venv`` (an SB3 ``VecEnv`` with the same spaces): the same policy
        class, weights, optimizer state and hyperparameters, and the normalisation statistics, so
        ``model.save`` / ``stats.save`` give the files SB3's tools (and ``examples/evaluate.py``,
        ``sb3_snn.export``) read."""
        from stable_baselines3 import PPO

        from sb3_snn.normalization import vec_normalize

        cfg = self.config
        stats = vec_normalize(venv, cfg.min_obs_std, norm_obs=cfg.norm_obs, norm_reward=cfg.norm_reward,
                              clip_obs=cfg.clip_obs, clip_reward=cfg.clip_reward, gamma=cfg.gamma)
        for target, source in ((stats.obs_rms, self.obs_norm), (stats.ret_rms, self.ret_norm)):
            target.mean = source.mean.cpu().numpy().astype(np.float64)
            target.var = source.var.cpu().numpy().astype(np.float64)
            target.count = source.count
        model = PPO(self.policy_class, stats, learning_rate=cfg.learning_rate, n_steps=cfg.n_steps,
                    batch_size=cfg.batch_size, n_epochs=cfg.n_epochs, gamma=cfg.gamma, gae_lambda=cfg.gae_lambda,
                    clip_range=cfg.clip_range, ent_coef=cfg.ent_coef, vf_coef=cfg.vf_coef,
                    max_grad_norm=cfg.max_grad_norm, target_kl=cfg.target_kl,
                    normalize_advantage=cfg.normalize_advantage, policy_kwargs=self.policy_kwargs, device="cpu")
        model.policy.load_state_dict({k: v.cpu() for k, v in self.policy.state_dict().items()})
        model.policy.optimizer.load_state_dict(self.policy.optimizer.state_dict())
        model.num_timesteps = self.num_timesteps
        return model, stats

    # ------------------------------------------------------------------ saving
    def state_dict(self) -> dict[str, Any]:
        """Everything a run needs to continue exactly where it stopped."""
        return {
            "policy_class": self.policy_class.__name__, "policy_kwargs": self.policy_kwargs,
            "config": dataclasses.asdict(self.config), "seed": self.seed, "num_timesteps": self.num_timesteps,
            "policy": self.policy.state_dict(), "optimizer": self.policy.optimizer.state_dict(),
            "obs_norm": self.obs_norm.state_dict(), "ret_norm": self.ret_norm.state_dict(),
            "curriculum": None if self.tracker is None else {
                "schedule": dataclasses.asdict(self.curriculum), **self.tracker.state_dict()},
            "outcome_keys": self.outcome_keys,
            "outcomes": self.outcomes.state_dict() if self.outcomes is not None else {},
            "torch_rng": th.get_rng_state(),
        }

    def save(self, path: str | Path) -> Path:
        """Write :meth:`state_dict` to ``path`` atomically (a crash mid-write leaves the previous file)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        _atomic_save(self.state_dict(), path)
        return path

    @classmethod
    def load(cls, path: str | Path, env: TorchVecEnv, tensorboard_log: str | Path | None = None) -> TorchPPO:
        """A run saved by :meth:`save`, on ``env``: its next :meth:`learn` continues the run (the
        environments start new episodes; the normalisation, optimizer and curriculum state carry over)."""
        state = th.load(Path(path), map_location=env.device, weights_only=False)
        policy = POLICY_CLASSES.get(state["policy_class"])
        if policy is None:
            raise ValueError(f"{path}: policy class {state['policy_class']!r} is not one of {sorted(POLICY_CLASSES)}")
        saved = state["curriculum"]
        schedule = None
        if saved is not None:
            fields = {k: tuple(v) if isinstance(v, list) else v for k, v in saved["schedule"].items()}
            schedule = CurriculumSchedule(**fields)
        model = cls(policy, env, PPOConfig(**state["config"]), state["policy_kwargs"], schedule,
                    start_stage=saved["stage"] if saved else 1, outcome_keys=tuple(state["outcome_keys"]),
                    tensorboard_log=tensorboard_log, seed=state["seed"])
        model.policy.load_state_dict(state["policy"])
        model.policy.optimizer.load_state_dict(state["optimizer"])
        model.obs_norm.load_state_dict(state["obs_norm"])
        model.ret_norm.load_state_dict(state["ret_norm"])
        model.num_timesteps = int(state["num_timesteps"])
        if saved is not None:
            model.tracker.load_state_dict(saved)
        if model.outcomes is not None:
            model.outcomes.load_state_dict(state["outcomes"])
        th.set_rng_state(state["torch_rng"])
        return model
