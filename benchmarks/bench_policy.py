"""Benchmark SNNPolicy against its ANN twin: forward latency, PPO training throughput, recorder overhead.

Usage (from the repository root)::

    PYTHONPATH=. python benchmarks/bench_policy.py [--env-id Pendulum-v1] [--total-timesteps 4096]

Reports, from one run on one machine (single torch thread by default):

* policy forward latency (``policy(obs)`` under ``no_grad``, as in a rollout) at batch 1 and 256;
* PPO training throughput (env steps per second of ``model.learn``) with SB3's default
  hyper-parameters except ``n_steps``;
* the overhead of an attached :class:`sb3_snn.ActivityRecorder` on a rollout (``collect_rollouts``);

and the SNN/ANN ratios.  Timings are the best of ``--repeats`` interleaved trials, to damp
the noise of a shared machine.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable

import gymnasium as gym
import torch as th
from stable_baselines3 import PPO

import sb3_snn  # noqa: F401  (registers "SNNPolicy" and "ANNPolicy")
from sb3_snn import ActivityRecorder

POLICIES = ("SNNPolicy", "ANNPolicy")


def best_time(fn: Callable[[], object], number: int, repeats: int) -> float:
    """Best mean seconds per call of ``fn`` over ``repeats`` trials of ``number`` calls."""
    fn()
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - start) / number)
    return best


def forward_latency(model: PPO, batch_size: int, number: int, repeats: int) -> float:
    """Seconds per ``policy(obs)`` (actions, values, log-probs) under ``no_grad``."""
    policy = model.policy
    obs = th.as_tensor(gym.vector.utils.batch_space(model.observation_space, batch_size).sample())
    obs = obs.to(policy.device).float()

    def call() -> None:
        with th.no_grad():
            policy(obs)

    return best_time(call, number, repeats)


def rollout_seconds(model: PPO, recorder: ActivityRecorder | None) -> float:
    """Seconds for one ``collect_rollouts`` of ``model.n_steps`` env steps."""
    _, callback = model._setup_learn(model.n_steps, callback=None, reset_num_timesteps=True, progress_bar=False)
    callback.on_training_start(locals(), globals())
    if recorder is not None:
        recorder.attach(model.policy)
    try:
        start = time.perf_counter()
        model.collect_rollouts(model.env, callback, model.rollout_buffer, n_rollout_steps=model.n_steps)
        return time.perf_counter() - start
    finally:
        if recorder is not None:
            recorder.detach()


def make_model(policy: str, env_id: str, n_steps: int, seed: int, num_steps: int | None) -> PPO:
    kwargs = {"num_steps": num_steps} if policy == "SNNPolicy" and num_steps is not None else {}
    return PPO(policy, env_id, n_steps=n_steps, seed=seed, policy_kwargs=kwargs, device="cpu")


def main(argv: list[str] | None = None) -> dict[str, float]:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env-id", default="Pendulum-v1", help="gymnasium env id (e.g. SpaceArmGrasp-v1)")
    parser.add_argument("--total-timesteps", type=int, default=4096, help="env steps per PPO learn() trial")
    parser.add_argument("--n-steps", type=int, default=1024, help="PPO rollout length")
    parser.add_argument("--num-steps", type=int, default=None, help="SNN time steps (default: SNNPolicy's)")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved trials per measurement")
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", default=None, help="also write the results to this file")
    args = parser.parse_args(argv)
    th.set_num_threads(args.threads)
    if args.env_id.startswith("SpaceArm"):
        import gym_spacearm  # noqa: F401  (registers the robot env)

    models = {name: make_model(name, args.env_id, args.n_steps, args.seed, args.num_steps) for name in POLICIES}
    results: dict[str, float] = {}

    for batch_size, number in ((1, 300), (256, 50)):
        for name, model in models.items():
            results[f"{name}/forward_b{batch_size}_us"] = 1e6 * forward_latency(model, batch_size, number, args.repeats)

    # PPO training throughput, interleaved trials, best of repeats
    best = {name: 0.0 for name in POLICIES}
    for _ in range(args.repeats):
        for name in POLICIES:
            model = make_model(name, args.env_id, args.n_steps, args.seed, args.num_steps)
            start = time.perf_counter()
            model.learn(args.total_timesteps)
            best[name] = max(best[name], args.total_timesteps / (time.perf_counter() - start))
    for name in POLICIES:
        results[f"{name}/ppo_steps_per_s"] = best[name]

    # recorder overhead on a rollout, interleaved, best of repeats
    for name, model in models.items():
        plain = min(rollout_seconds(model, None) for _ in range(args.repeats))
        recorded = min(rollout_seconds(model, ActivityRecorder()) for _ in range(args.repeats))
        results[f"{name}/rollout_s"] = plain
        results[f"{name}/rollout_recorded_s"] = recorded
        results[f"{name}/recorder_overhead"] = recorded / plain - 1.0

    snn, ann = "SNNPolicy", "ANNPolicy"
    results["ratio/forward_b1_snn_over_ann"] = results[f"{snn}/forward_b1_us"] / results[f"{ann}/forward_b1_us"]
    results["ratio/forward_b256_snn_over_ann"] = results[f"{snn}/forward_b256_us"] / results[f"{ann}/forward_b256_us"]
    results["ratio/ppo_throughput_snn_over_ann"] = results[f"{snn}/ppo_steps_per_s"] / results[f"{ann}/ppo_steps_per_s"]

    print(f"env {args.env_id}, torch threads {args.threads}, SNN num_steps {models[snn].policy.num_steps}")
    print(f"{'':28s}{'SNNPolicy':>12s}{'ANNPolicy':>12s}{'SNN/ANN':>10s}")
    rows = (
        ("forward batch 1 (us)", "forward_b1_us", "ratio/forward_b1_snn_over_ann"),
        ("forward batch 256 (us)", "forward_b256_us", "ratio/forward_b256_snn_over_ann"),
        ("PPO env steps / s", "ppo_steps_per_s", "ratio/ppo_throughput_snn_over_ann"),
    )
    for label, key, ratio in rows:
        print(f"{label:28s}{results[f'{snn}/{key}']:12.1f}{results[f'{ann}/{key}']:12.1f}{results[ratio]:10.2f}")
    print(
        f"{'recorder overhead (rollout)':28s}{100 * results[f'{snn}/recorder_overhead']:11.1f}%"
        f"{100 * results[f'{ann}/recorder_overhead']:11.1f}%"
    )
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(results, handle, indent=2)
    return results


if __name__ == "__main__":
    main()
