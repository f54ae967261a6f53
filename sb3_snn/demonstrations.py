"""Demonstrations for an SB3 actor-critic: warm start and a behaviour-cloning term kept in the loss.

Any expert works: a callable per env that returns the next action (a scripted controller, a
trained policy). :func:`collect` runs ``N`` of its episodes through a ``VecNormalize`` in training
mode, so the observation and return statistics are those of its states and rewards; :func:`pretrain`
fits the actor's mean action to the expert's actions (mean squared error) and the critic to the
discounted returns of the normalised rewards. ``examples/train.py --demo-episodes N`` does this
with SpaceArmGrasp's scripted expert (:class:`gym_spacearm.scripted.ScriptedGraspPolicy`) before
PPO starts;
the actor's mean action is then fitted to the expert's actions (mean squared error) and the
critic to the discounted returns of the normalised rewards. PPO and the curriculum take it from
there, and with ``--demo-weight`` :class:`DemonstrationRegularizer` keeps the expert in the loss:
after every PPO update a few behaviour-cloning steps pull the actor's mean back toward the expert's
actions, with a weight that halves every ``--demo-half-life`` env steps. This is demonstration-
augmented policy gradient in the way of DAPG (Rajeswaran et al., RSS 2018), with a behaviour-cloning
term in place of DAPG's advantage-weighted likelihood; the PPO update itself is unchanged.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecNormalize

from sb3_snn.checkpoints import atomic_write
from sb3_snn.normalization import vec_normalize


@dataclass
class Demonstrations:
    """Expert transitions: ``obs`` ``(n, obs_dim)`` normalised (``raw_obs`` as observed),
    ``actions`` ``(n, act_dim)`` in [-1, 1], ``returns`` ``(n,)`` discounted returns of the
    normalised rewards, the ``VecNormalize`` whose statistics normalised them, the episodes run and
    how many of them ended with ``info[success_key]`` true. Read back with :meth:`load`, ``obs`` and
    ``stats`` are ``None`` (what a resumed run's regularizer reads is ``raw_obs`` and ``actions``; it
    normalises with the run's own statistics)."""

    obs: np.ndarray | None
    raw_obs: np.ndarray
    actions: np.ndarray
    returns: np.ndarray
    stats: VecNormalize | None
    episodes: int
    successes: int

    def save(self, path: str | Path) -> Path:
        """The raw observations, actions, returns and counts as a compressed ``.npz`` (no pickles: reading
        it runs no code), atomically."""

        def write(tmp: str) -> None:
            with open(tmp, "wb") as f:
                np.savez_compressed(f, raw_obs=self.raw_obs, actions=self.actions, returns=self.returns,
                                    episodes=self.episodes, successes=self.successes)

        return atomic_write(Path(path), write)

    @classmethod
    def load(cls, path: str | Path) -> Demonstrations:
        """Demonstrations written by :meth:`save` (``obs`` and ``stats`` ``None``).

        :raises ValueError: naming ``path`` when it is not such a file
        """
        try:
            with np.load(Path(path), allow_pickle=False) as data:
                return cls(None, data["raw_obs"], data["actions"], data["returns"], None,
                           int(data["episodes"]), int(data["successes"]))
        except (OSError, KeyError, ValueError) as error:
            raise ValueError(f"{path}: not demonstrations written by Demonstrations.save ({error})") from None


def collect(make_env: Callable[[], gym.Env] | None, make_expert: Callable[[Any], Callable[[], np.ndarray]],
            n_envs: int, episodes: int, gamma: float, seed: int, success_key: str = "is_success",
            vec_env: VecEnv | None = None, targets: Sequence[Any] | None = None,
            progress: Callable[[int], None] | None = None) -> Demonstrations:
    """Run the expert for ``episodes`` episodes in ``n_envs`` envs made by ``make_env()``.

    :param make_env: returns one env (as for SB3's ``DummyVecEnv``); ``None`` with ``vec_env``.
    :param make_expert: ``make_expert(env)`` returns the env's expert: a callable with no argument
        that returns the next action (it reads the env's state itself) and has a ``reset()`` that
        starts a new episode.
    :param gamma: the discount of the returns (and of ``VecNormalize``'s reward scaling).
    :param success_key: the info key counted at each episode's end (:attr:`Demonstrations.successes`).
    :param vec_env: instead of a ``DummyVecEnv`` of ``make_env``, these ``n_envs`` envs (e.g. one
        batched engine behind :class:`sb3_snn.vec_env.VectorEnvAdapter`), seeded ``seed + i`` alike;
        ``targets`` are then the per-env objects its experts read (e.g. the vector env's ``worlds``).
    :param progress: called with the number of finished episodes whenever one finishes.
    """
    if vec_env is None:
        vec_env = DummyVecEnv([make_env] * n_envs)
        targets = vec_env.envs
    elif targets is None or len(targets) != vec_env.num_envs or vec_env.num_envs != n_envs:
        raise ValueError(f"vec_env needs n_envs ({n_envs}) per-env targets for its experts, got "
                         f"{None if targets is None else len(targets)} for {vec_env.num_envs} envs")
    venv = vec_normalize(vec_env, norm_obs=True, norm_reward=True, gamma=gamma)
    venv.seed(seed)
    experts = [make_expert(target) for target in targets]
    raw_obs, actions, rewards, episode_of = [], [], [], []
    current = list(range(n_envs))
    next_episode, finished, lifted = n_envs, 0, 0
    venv.reset()
    obs = venv.get_original_obs()
    while finished < episodes:
        action = np.stack([expert() for expert in experts])
        raw_obs.append(obs)
        actions.append(action)
        obs, reward, dones, infos = venv.step(action)
        rewards.append(reward)
        episode_of.append(list(current))
        obs = venv.get_original_obs()
        for i in np.flatnonzero(dones):
            finished += 1
            lifted += bool(infos[i].get(success_key))
            experts[i].reset()
            current[i], next_episode = next_episode, next_episode + 1
        if progress is not None and dones.any():
            progress(min(finished, episodes))
    raw_all = np.concatenate(raw_obs).astype(np.float32)
    obs_all = venv.normalize_obs(raw_all).astype(np.float32)
    rewards_all = np.concatenate(rewards)
    episodes_all = np.concatenate(episode_of)
    returns = np.zeros_like(rewards_all)
    # Discounted returns per episode, from its last step backwards (an episode still running at
    # the end is cut there: its last returns are slightly short).
    steps = np.arange(len(rewards_all))
    for episode in np.unique(episodes_all):
        idx = steps[episodes_all == episode]
        running = 0.0
        for j in idx[::-1]:
            running = rewards_all[j] + gamma * running
            returns[j] = running
    return Demonstrations(obs_all, raw_all, np.concatenate(actions).astype(np.float32), returns.astype(np.float32),
                          venv, finished, lifted)


def pretrain(policy, demos: Demonstrations, epochs: int, batch_size: int = 256, lr: float = 1e-3,
             seed: int = 0, progress: Callable[[int], None] | None = None) -> dict[str, float]:
    """Fit ``policy``'s (an SB3 ``ActorCriticPolicy``) mean action to the expert's and its value to
    the returns; the log-std is left as it is. Returns the last epoch's losses. ``progress`` is
    called with the number of finished epochs after each."""
    gen = th.Generator().manual_seed(seed)
    obs = th.as_tensor(demos.obs, device=policy.device)
    actions = th.as_tensor(demos.actions, device=policy.device)
    returns = th.as_tensor(demos.returns, device=policy.device)
    params = [p for name, p in policy.named_parameters() if name != "log_std"]
    optimizer = th.optim.Adam(params, lr=lr, foreach=True)   # multi-tensor: the same steps, fewer kernels
    policy.set_training_mode(True)
    losses = {}
    for epoch in range(epochs):
        order = th.randperm(len(obs), generator=gen)
        total_actor = total_critic = 0.0
        for start in range(0, len(obs), batch_size):
            idx = order[start:start + batch_size]
            actor_loss = behaviour_cloning_loss(policy, obs[idx], actions[idx])
            critic_loss = ((policy.predict_values(obs[idx]).flatten() - returns[idx]) ** 2).mean()
            loss = actor_loss + 0.5 * critic_loss
            optimizer.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(params, 0.5)
            optimizer.step()
            total_actor += actor_loss.item() * len(idx)
            total_critic += critic_loss.item() * len(idx)
        losses = {"actor_mse": total_actor / len(obs), "critic_mse": total_critic / len(obs)}
        if progress is not None:
            progress(epoch + 1)
    policy.set_training_mode(False)
    return losses


def behaviour_cloning_loss(policy, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
    """Mean squared error between ``policy``'s mean action on ``obs`` ``(B, obs_dim)`` and the
    expert's ``actions`` ``(B, act_dim)``."""
    return ((policy.get_distribution(obs).distribution.mean - actions) ** 2).mean()


class DemonstrationRegularizer(BaseCallback):
    """Behaviour-cloning steps on the expert's transitions after every PPO update.

    Each time a rollout starts (so after each ``train()``, and once before the first), it takes
    ``batches`` minibatches of ``batch_size`` demonstration transitions, normalises their raw
    observations with the training ``VecNormalize``'s current statistics, and steps a separate Adam
    optimizer (learning rate ``lr``) on ``weight * 0.5 ** (num_timesteps / half_life)`` times
    :func:`behaviour_cloning_loss`. The log-std and the critic are left to PPO. Logs
    ``demo/weight`` and ``demo/bc_mse`` to TensorBoard.

    :param demos: the expert's transitions (:func:`collect`).
    :param weight: the loss weight at step 0 (> 0).
    :param half_life: env steps over which the weight halves (> 0).
    """

    def __init__(self, demos: Demonstrations, weight: float = 1.0, half_life: float = 1_000_000,
                 batches: int = 8, batch_size: int = 256, lr: float = 3e-4, seed: int = 0, verbose: int = 0):
        super().__init__(verbose)
        problems = [f"{name} must be > 0, got {value!r}" for name, value in
                    (("weight", weight), ("half_life", half_life), ("batches", batches),
                     ("batch_size", batch_size), ("lr", lr)) if not (np.isfinite(value) and value > 0)]
        if problems:
            raise ValueError("; ".join(problems))
        self.demos, self.weight, self.half_life = demos, float(weight), float(half_life)
        self.batches, self.batch_size, self.lr = int(batches), int(batch_size), float(lr)
        self._rng = np.random.default_rng(seed)
        self._optimizer = None
        self._actions = th.as_tensor(demos.actions)

    def current_weight(self) -> float:
        """The loss weight at the model's current step count."""
        return self.weight * 0.5 ** (self.num_timesteps / self.half_life)

    def _on_training_start(self) -> None:
        params = [p for name, p in self.model.policy.named_parameters() if name != "log_std"]
        self._optimizer = th.optim.Adam(params, lr=self.lr, foreach=True)

    def _on_rollout_start(self) -> None:
        weight = self.current_weight()
        normalizer = self.model.get_vec_normalize_env()
        policy = self.model.policy
        policy.set_training_mode(True)
        total = 0.0
        for _ in range(self.batches):
            idx = self._rng.integers(len(self.demos.raw_obs), size=self.batch_size)
            raw = self.demos.raw_obs[idx]
            obs = normalizer.normalize_obs(raw) if normalizer is not None else raw
            loss = behaviour_cloning_loss(policy, th.as_tensor(obs, dtype=th.float32), self._actions[idx])
            self._optimizer.zero_grad()
            (weight * loss).backward()
            th.nn.utils.clip_grad_norm_(policy.parameters(), self.model.max_grad_norm)
            self._optimizer.step()
            total += loss.item()
        policy.set_training_mode(False)
        self.logger.record("demo/weight", weight)
        self.logger.record("demo/bc_mse", total / self.batches)

    def _on_step(self) -> bool:
        return True
