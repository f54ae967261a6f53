"""Tutorial 5: PPO in plain PyTorch, CleanRL style, with a spiking actor; no Stable-Baselines3.

One file, top to bottom: vectorised environments (``gymnasium.vector.SyncVectorEnv``), an agent whose
actor is a layer of LIF neurons from ``sb3_snn.neurons`` read out by non-spiking integrators, a
rollout, generalized advantage estimation and the clipped surrogate objective. The neurons are
ordinary ``torch.nn.Module``s with surrogate gradients, so the loss backpropagates through the
spikes. Truncated episodes (the 400-step time limit) bootstrap from the value of their final
observation; terminated ones (the cube left the workspace) do not.

    python docs/tutorials/05_cleanrl_style_ppo.py                     # 50,000 env steps, stage 1
    python docs/tutorials/05_cleanrl_style_ppo.py --total-timesteps 500000 --stage 2
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from torch import nn
from torch.distributions import Normal

import gym_spacearm  # noqa: F401  (registers SpaceArmGrasp-v1)
from sb3_snn.neurons import LIF, NonSpikingLIF


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--total-timesteps", type=int,
                        default=int(os.environ.get("SPACEARM_TUTORIAL_TIMESTEPS", 50_000)),
                        help="env steps of training (default: $SPACEARM_TUTORIAL_TIMESTEPS or 50000)")
    parser.add_argument("--stage", type=int, default=1, choices=(1, 2, 3))
    parser.add_argument("--obs-mode", default="multimodal", choices=("multimodal", "unimodal"))
    parser.add_argument("--num-envs", type=int, default=2)
    parser.add_argument("--num-steps", type=int, default=512, help="rollout length per env")
    parser.add_argument("--num-minibatches", type=int, default=4)
    parser.add_argument("--update-epochs", type=int, default=5)
    parser.add_argument("--learning-rate", type=float, default=3e-4)
    parser.add_argument("--gamma", type=float, default=0.98)
    parser.add_argument("--gae-lambda", type=float, default=0.95)
    parser.add_argument("--clip-coef", type=float, default=0.2)
    parser.add_argument("--ent-coef", type=float, default=0.0)
    parser.add_argument("--vf-coef", type=float, default=0.5)
    parser.add_argument("--max-grad-norm", type=float, default=0.5)
    parser.add_argument("--snn-steps", type=int, default=5, help="LIF time steps per decision")
    parser.add_argument("--out", type=Path, default=Path("runs/tutorial_05"))
    parser.add_argument("--seed", type=int, default=0)
    return parser.parse_args()


def make_env(obs_mode: str, stage: int, gamma: float):
    def thunk() -> gym.Env:
        env = gym.make("SpaceArmGrasp-v1", obs_mode=obs_mode, stage=stage)
        env = gym.wrappers.RecordEpisodeStatistics(env)            # raw returns, before scaling
        env = gym.wrappers.NormalizeObservation(env)
        box = gym.spaces.Box(-10.0, 10.0, env.observation_space.shape, np.float32)
        env = gym.wrappers.TransformObservation(env, lambda o: np.clip(o, -10.0, 10.0).astype(np.float32), box)
        env = gym.wrappers.NormalizeReward(env, gamma=gamma)
        return gym.wrappers.TransformReward(env, lambda r: float(np.clip(r, -10.0, 10.0)))
    return thunk


def layer_init(layer: nn.Linear, std: float = np.sqrt(2), bias: float = 0.0) -> nn.Linear:
    nn.init.orthogonal_(layer.weight, std)
    nn.init.constant_(layer.bias, bias)
    return layer


class Agent(nn.Module):
    """Spiking actor (Linear -> LIF over T steps -> Linear -> N-LIF), MLP critic, Gaussian policy."""

    def __init__(self, n_obs: int, n_act: int, hidden: int = 256, snn_steps: int = 5) -> None:
        super().__init__()
        self.snn_steps = snn_steps
        # PyTorch's default init gives each LIF neuron an input current of std ~0.58 for
        # standardized observations: about 15 % of the neurons spike per step (see the policy docs).
        self.encoder = nn.Linear(n_obs, hidden)
        self.lif = LIF(beta=0.9, threshold=1.0, spike_grad="atan")
        self.readout = layer_init(nn.Linear(hidden, n_act), std=0.01)
        self.integrator = NonSpikingLIF(beta=0.9, readout="mean")
        self.actor_logstd = nn.Parameter(torch.full((n_act,), -0.5))
        self.critic = nn.Sequential(layer_init(nn.Linear(n_obs, 256)), nn.Tanh(),
                                    layer_init(nn.Linear(256, 256)), nn.Tanh(), layer_init(nn.Linear(256, 1), std=1.0))

    def spikes(self, obs: torch.Tensor) -> torch.Tensor:
        """``(T, B, hidden)`` spikes: the observation is a constant input current for T steps."""
        return self.lif.spike_train(self.encoder(obs), self.snn_steps)

    def get_value(self, obs: torch.Tensor) -> torch.Tensor:
        return self.critic(obs).squeeze(-1)

    def get_action_and_value(self, obs: torch.Tensor, action: torch.Tensor | None = None):
        mean, _ = self.integrator.forward_sequence(self.readout(self.spikes(obs)))
        dist = Normal(mean, self.actor_logstd.exp().expand_as(mean))
        if action is None:
            action = dist.sample()
        return action, dist.log_prob(action).sum(-1), dist.entropy().sum(-1), self.get_value(obs)


def main() -> None:
    args = parse_args()
    torch.set_num_threads(1)                              # small batches: one thread is fastest
    num_steps = max(16, min(args.num_steps, args.total_timesteps // args.num_envs))
    batch_size = args.num_envs * num_steps
    minibatch_size = max(1, batch_size // args.num_minibatches)
    iterations = max(1, args.total_timesteps // batch_size)
    torch.manual_seed(args.seed)
    np.random.seed(args.seed)

    envs = gym.vector.SyncVectorEnv([make_env(args.obs_mode, args.stage, args.gamma) for _ in range(args.num_envs)],
                                    autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    n_obs, n_act = envs.single_observation_space.shape[0], envs.single_action_space.shape[0]
    agent = Agent(n_obs, n_act, snn_steps=args.snn_steps)
    optimizer = torch.optim.Adam(agent.parameters(), lr=args.learning_rate, eps=1e-5)

    obs = torch.zeros((num_steps, args.num_envs, n_obs))
    actions = torch.zeros((num_steps, args.num_envs, n_act))
    logprobs = torch.zeros((num_steps, args.num_envs))
    rewards = torch.zeros((num_steps, args.num_envs))
    dones = torch.zeros((num_steps, args.num_envs))
    values = torch.zeros((num_steps, args.num_envs))

    next_obs = torch.as_tensor(envs.reset(seed=args.seed)[0])
    next_done = torch.zeros(args.num_envs)
    global_step, start = 0, time.time()
    returns_log: list[float] = []
    successes_log: list[bool] = []
    for iteration in range(1, iterations + 1):
        optimizer.param_groups[0]["lr"] = args.learning_rate * (1.0 - (iteration - 1) / iterations)

        # --- rollout
        for step in range(num_steps):
            global_step += args.num_envs
            obs[step], dones[step] = next_obs, next_done
            with torch.no_grad():
                action, logprob, _, value = agent.get_action_and_value(next_obs)
            actions[step], logprobs[step], values[step] = action, logprob, value
            next_obs_np, reward, terminated, truncated, infos = envs.step(action.numpy())
            reward = torch.as_tensor(reward, dtype=torch.float32)
            for i in np.flatnonzero(infos.get("_final_obs", [])):
                if truncated[i] and not terminated[i]:        # time limit: bootstrap from the final obs
                    with torch.no_grad():
                        final = torch.as_tensor(infos["final_obs"][i], dtype=torch.float32)
                        reward[i] += args.gamma * agent.get_value(final[None])[0]
                final_info = infos["final_info"]
                returns_log.append(float(final_info["episode"]["r"][i]))
                successes_log.append(bool(final_info["is_success"][i]))
            rewards[step] = reward
            next_obs = torch.as_tensor(next_obs_np)
            next_done = torch.as_tensor(np.logical_or(terminated, truncated), dtype=torch.float32)

        # --- generalized advantage estimation
        with torch.no_grad():
            next_value = agent.get_value(next_obs)
            advantages = torch.zeros_like(rewards)
            lastgaelam = torch.zeros(args.num_envs)
            for t in reversed(range(num_steps)):
                nextnonterminal = 1.0 - (next_done if t == num_steps - 1 else dones[t + 1])
                nextvalues = next_value if t == num_steps - 1 else values[t + 1]
                delta = rewards[t] + args.gamma * nextvalues * nextnonterminal - values[t]
                advantages[t] = lastgaelam = delta + args.gamma * args.gae_lambda * nextnonterminal * lastgaelam
            returns = advantages + values

        # --- the clipped surrogate objective, minibatch SGD over the flattened batch
        b_obs, b_actions = obs.reshape(-1, n_obs), actions.reshape(-1, n_act)
        b_logprobs, b_advantages = logprobs.reshape(-1), advantages.reshape(-1)
        b_returns = returns.reshape(-1)
        for _ in range(args.update_epochs):
            for mb in torch.randperm(batch_size).split(minibatch_size):
                _, newlogprob, entropy, newvalue = agent.get_action_and_value(b_obs[mb], b_actions[mb])
                ratio = (newlogprob - b_logprobs[mb]).exp()
                mb_adv = b_advantages[mb]
                mb_adv = (mb_adv - mb_adv.mean()) / (mb_adv.std() + 1e-8) if len(mb) > 1 else mb_adv
                pg_loss = torch.max(-mb_adv * ratio,
                                    -mb_adv * ratio.clamp(1 - args.clip_coef, 1 + args.clip_coef)).mean()
                v_loss = 0.5 * ((newvalue - b_returns[mb]) ** 2).mean()
                loss = pg_loss - args.ent_coef * entropy.mean() + args.vf_coef * v_loss
                optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), args.max_grad_norm)
                optimizer.step()
            with torch.no_grad():
                approx_kl = ((ratio - 1) - (ratio.log())).mean().item()

        with torch.no_grad():
            spike_rate = agent.spikes(b_obs).mean().item()
        recent = returns_log[-20:]
        print(f"iter {iteration}/{iterations} step {global_step} ({global_step / (time.time() - start):.0f} steps/s): "
              f"episodes {len(returns_log)}, return {np.mean(recent) if recent else float('nan'):.1f}, "
              f"success {np.mean(successes_log[-20:]) if successes_log else float('nan'):.2f}, "
              f"pg {pg_loss.item():.3f}, v {v_loss.item():.3f}, kl {approx_kl:.4f}, spike rate {spike_rate:.3f}")

    envs.close()
    args.out.mkdir(parents=True, exist_ok=True)
    torch.save(agent.state_dict(), args.out / "agent.pt")
    print(f"saved {args.out / 'agent.pt'} after {global_step} env steps")


if __name__ == "__main__":
    main()
