"""The tensor env and TorchPPO on a device: env steps/s against the numpy CPU engine, in one run.

    python benchmarks/bench_gpu.py --device cuda --envs 1024,4096,8192,16384      # on a GPU (MuJoCo Warp)
    python benchmarks/bench_gpu.py --device cpu --backend batch --envs 16,64       # the same code on the CPU

For each N it builds ``gymnasium.make_vec("SpaceArmGrasp-v1", num_envs=N, backend=..., device=...)``,
takes ``--warmup`` random-action steps (Warp compiles its kernels and captures its CUDA graph
there), then times ``--steps`` steps with the device synchronised before and after: the env alone.
Then ``TorchPPO`` with ``SNNPolicy`` (the study's ``snn`` block, ``n_steps`` ``--ppo-steps``) on
the largest N for ``--ppo-rollouts`` timed rollouts after one warm-up rollout: env steps/s end to
end. The baseline, measured in the same run: the numpy vector env (``mujoco.batch``, all cores)
at ``--cpu-envs`` worlds. Prints the device's name, each figure and its ratio to the baseline.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
import yaml

import gym_spacearm  # noqa: F401
from sb3_snn.torch_ppo import PPOConfig, TorchPPO
from spacearm_lab.recipe import HYPERPARAMS

ROOT = Path(__file__).resolve().parents[1]


def synchronize(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def env_steps_per_s(env, steps: int, warmup: int, device: torch.device) -> float:
    """Random-action steps per second of every world together (env steps/s = N x steps/s)."""
    env.reset(seed=0)
    tensor = isinstance(env.single_action_space, gym.spaces.Box) and hasattr(env, "device")
    shape = (env.num_envs, env.single_action_space.shape[0])
    make = (lambda: torch.rand(shape, device=device) * 2 - 1) if tensor else \
        (lambda: np.random.default_rng(0).uniform(-1, 1, shape).astype(np.float32))
    for _ in range(warmup):
        env.step(make())
    synchronize(device)
    start = time.perf_counter()
    for _ in range(steps):
        env.step(make())
    synchronize(device)
    return env.num_envs * steps / (time.perf_counter() - start)


def ppo_steps_per_s(env, rollouts: int, n_steps: int, device: torch.device) -> float:
    config = yaml.safe_load(HYPERPARAMS.read_text())["snn"]
    ppo, policy_kwargs = PPOConfig.from_sb3({**config, "n_steps": n_steps,
                                             "batch_size": max(config["batch_size"], env.num_envs * n_steps // 8)})
    model = TorchPPO("SNNPolicy", env, ppo, policy_kwargs, seed=0)
    per_rollout = env.num_envs * n_steps
    model.learn(per_rollout)                       # warm-up: allocation, compilation, graph capture
    synchronize(device)
    start = time.perf_counter()
    model.learn(per_rollout * (1 + rollouts))
    synchronize(device)
    return per_rollout * rollouts / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cuda")
    parser.add_argument("--backend", default="warp", choices=("warp", "batch"))
    parser.add_argument("--envs", default="1024,4096,8192,16384", help="comma-separated world counts N")
    parser.add_argument("--steps", type=int, default=100, help="timed steps per N")
    parser.add_argument("--warmup", type=int, default=10)
    parser.add_argument("--ppo-rollouts", type=int, default=3, help="timed TorchPPO rollouts (0: the env alone)")
    parser.add_argument("--ppo-steps", type=int, default=32, help="n_steps per env of a rollout")
    parser.add_argument("--cpu-envs", type=int, default=64, help="worlds of the numpy CPU baseline")
    args = parser.parse_args(argv)
    device = torch.device(args.device)
    torch.set_num_threads(1)
    name = torch.cuda.get_device_name(device) if device.type == "cuda" else f"CPU ({platform.processor() or 'cpu'}, "\
        f"{os.cpu_count()} cores)"
    print(f"device: {name}; backend {args.backend}; torch {torch.__version__}")

    baseline = env_steps_per_s(gym.make_vec("SpaceArmGrasp-v1", num_envs=args.cpu_envs), args.steps, args.warmup,
                               torch.device("cpu"))
    print(f"baseline: numpy vector env (mujoco.batch, {os.cpu_count()} threads), N = {args.cpu_envs}: "
          f"{baseline:,.0f} env steps/s")
    sizes = [int(n) for n in args.envs.split(",")]
    env = None
    for n in sizes:
        env = gym.make_vec("SpaceArmGrasp-v1", num_envs=n, backend=args.backend, device=args.device)
        rate = env_steps_per_s(env, args.steps, args.warmup, device)
        print(f"tensor env, N = {n:>6}: {rate:>12,.0f} env steps/s  ({rate / baseline:.2f}x the baseline)")
    if args.ppo_rollouts > 0:   # (0: the env alone)
        ppo = ppo_steps_per_s(env, args.ppo_rollouts, args.ppo_steps, device)
        print(f"TorchPPO + SNNPolicy, N = {sizes[-1]}: {ppo:,.0f} env steps/s end to end ({ppo / baseline:.2f}x the "
              "baseline env alone)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
