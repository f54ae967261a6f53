"""Warm-start a PPO policy from the scripted expert: behaviour cloning of the actor, Monte-Carlo
regression of the critic, and the normalisation statistics of the expert's observations.

``examples/train.py --demo-episodes N`` uses it before PPO starts. The expert
(:class:`gym_spacearm.scripted.ScriptedGraspPolicy`) runs ``N`` episodes through a ``VecNormalize``
in training mode, so the observation and return statistics are those of its states and rewards;
the actor's mean action is then fitted to the expert's actions (mean squared error) and the
critic to the discounted returns of the normalised rewards. PPO and the curriculum take it from
there. This is demonstration-initialised RL (as in DAPG, Rajeswaran et al. 2018, or the BC
warm-start of robot-learning pipelines); the PPO update is unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch as th
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from gym_spacearm.scripted import ScriptedGraspPolicy


@dataclass
class Demonstrations:
    """Expert transitions: ``obs`` ``(n, obs_dim)`` normalised, ``actions`` ``(n, act_dim)`` in
    [-1, 1], ``returns`` ``(n,)`` discounted returns of the normalised rewards, and the
    ``VecNormalize`` whose statistics normalised them."""

    obs: np.ndarray
    actions: np.ndarray
    returns: np.ndarray
    stats: VecNormalize
    episodes: int
    lifted: int


def collect(make_env, n_envs: int, episodes: int, gamma: float, seed: int) -> Demonstrations:
    """Run the scripted expert for ``episodes`` episodes in ``n_envs`` envs made by ``make_env()``.

    :param make_env: returns one SpaceArmGrasp-v0 env (made with ``gymnasium.make``).
    :param gamma: the discount of the returns (and of ``VecNormalize``'s reward scaling).
    """
    venv = VecNormalize(DummyVecEnv([make_env] * n_envs), norm_obs=True, norm_reward=True, gamma=gamma)
    venv.seed(seed)
    experts = [ScriptedGraspPolicy(env) for env in venv.venv.envs]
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
            lifted += bool(infos[i].get("lifted"))
            experts[i].reset()
            current[i], next_episode = next_episode, next_episode + 1
    obs_all = venv.normalize_obs(np.concatenate(raw_obs)).astype(np.float32)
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
    return Demonstrations(obs_all, np.concatenate(actions).astype(np.float32), returns.astype(np.float32),
                          venv, finished, lifted)


def pretrain(policy, demos: Demonstrations, epochs: int, batch_size: int = 256, lr: float = 1e-3,
             seed: int = 0) -> dict[str, float]:
    """Fit ``policy``'s (an SB3 ``ActorCriticPolicy``) mean action to the expert's and its value to
    the returns; the log-std is left as it is. Returns the last epoch's losses."""
    gen = th.Generator().manual_seed(seed)
    obs = th.as_tensor(demos.obs)
    actions = th.as_tensor(demos.actions)
    returns = th.as_tensor(demos.returns)
    params = [p for name, p in policy.named_parameters() if name != "log_std"]
    optimizer = th.optim.Adam(params, lr=lr)
    policy.set_training_mode(True)
    losses = {}
    for _ in range(epochs):
        order = th.randperm(len(obs), generator=gen)
        total_actor = total_critic = 0.0
        for start in range(0, len(obs), batch_size):
            idx = order[start:start + batch_size]
            distribution = policy.get_distribution(obs[idx])
            actor_loss = ((distribution.distribution.mean - actions[idx]) ** 2).mean()
            critic_loss = ((policy.predict_values(obs[idx]).flatten() - returns[idx]) ** 2).mean()
            loss = actor_loss + 0.5 * critic_loss
            optimizer.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(params, 0.5)
            optimizer.step()
            total_actor += actor_loss.item() * len(idx)
            total_critic += critic_loss.item() * len(idx)
        losses = {"actor_mse": total_actor / len(obs), "critic_mse": total_critic / len(obs)}
    policy.set_training_mode(False)
    return losses
