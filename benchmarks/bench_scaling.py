"""Scaling: vectorised env throughput, PPO training throughput per vectorisation, and peak memory.

    python benchmarks/bench_scaling.py [--steps 4000] [--repeats 2] [--ppo-steps 8192]

From one run on one machine (interleaved repeats, best of each):

1. Env-step throughput with random actions (no learning), in env steps per second summed over the
   envs: ``SubprocVecEnv`` with 1 and 2 workers, ``gymnasium.make_vec(..., vectorization_mode=
   "async")`` with 1 and 2 workers, SB3's ``DummyVecEnv`` of 16 envs and the batched
   :class:`gym_spacearm.vector.SpaceArmGraspVectorEnv` of 16 worlds; the 2-worker / 1-worker ratios.
2. PPO training throughput of the SNN policy (``spacearm_lab/hyperparams.yml``'s ``snn`` block, rollout
   of 2,048 steps) on ``dummy`` x8, ``subproc`` x8, ``batched`` x8 (``train.py``'s default) and
   ``batched`` x16, built as ``train.py`` builds them.
3. Peak resident memory (RSS, summed over the process tree, sampled every 50 ms) of a short
   ``examples/train.py`` run with 8 envs, per ``--vec-env``.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

import gym_spacearm  # noqa: F401
import sb3_snn  # noqa: F401
from gym_spacearm.vector import SpaceArmGraspVectorEnv
from spacearm_lab import train  # the envs as the main job builds them

ROOT = Path(__file__).resolve().parents[1]
ENV_ID = "SpaceArmGrasp-v1"


def env_rate(venv, steps: int, seed: int = 0) -> float:
    """Env steps/s (summed over envs) under random actions, of an SB3 ``VecEnv`` or a Gymnasium ``VectorEnv``."""
    if isinstance(venv, gym.vector.VectorEnv):
        venv.reset(seed=seed)
    else:
        venv.seed(seed)
        venv.reset()
    rng = np.random.default_rng(seed)
    batches = max(steps // venv.num_envs, 1)
    actions = rng.uniform(-1, 1, (batches, venv.num_envs, 7)).astype(np.float32)
    start = time.perf_counter()
    for action in actions:
        venv.step(action)
    return batches * venv.num_envs / (time.perf_counter() - start)


def ppo_rate(kind: str, n_envs: int, timesteps: int) -> float:
    """Env steps/s of ``PPO("SNNPolicy").learn(timesteps)`` on ``n_envs`` envs built as ``kind``."""
    config = dict(yaml.safe_load(train.HYPERPARAMS.read_text())["snn"])
    config["n_steps"] = 2048 // n_envs
    venv = VecNormalize(train.make_venv(train.TrainArgs(n_envs=n_envs, vec_env=kind), stage=1, seed=0))
    model = PPO("SNNPolicy", venv, device="cpu", seed=0, **config)
    start = time.perf_counter()
    model.learn(timesteps)
    rate = timesteps / (time.perf_counter() - start)
    venv.close()
    return rate


def _tree_rss_kib(pid: int) -> int:
    """RSS (KiB) of ``pid`` and all its descendants, from ``/proc``."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                ppid = int(Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry))
    total, stack = 0, [pid]
    while stack:
        p = stack.pop()
        stack.extend(children.get(p, []))
        try:
            for line in Path(f"/proc/{p}/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    total += int(line.split()[1])
        except OSError:
            pass
    return total


def peak_training_rss_mib(vec_env: str, n_envs: int, timesteps: int) -> float:
    """Peak RSS (MiB) of the process tree of a short ``examples/train.py`` run."""
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, str(ROOT / "examples" / "train.py"), "--vec-env", vec_env, "--n-envs", str(n_envs),
               "--total-timesteps", str(timesteps), "--eval-episodes", "1", "--demo-episodes", "0",
               "--no-progress", "--out", out]   # PPO alone: the memory of the envs and the policy
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        peak = 0
        while proc.poll() is None:
            peak = max(peak, _tree_rss_kib(proc.pid))
            time.sleep(0.05)
        if proc.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} exited with {proc.returncode}")
    return peak / 1024


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=4000, help="env steps per throughput measurement")
    parser.add_argument("--repeats", type=int, default=2, help="interleaved repeats (best is kept)")
    parser.add_argument("--ppo-steps", type=int, default=8192, help="env steps per PPO measurement")
    parser.add_argument("--rss-steps", type=int, default=8192, help="env steps of the train.py runs for RSS")
    args = parser.parse_args(argv)
    th.set_num_threads(1)

    envs = {
        "SubprocVecEnv, 1 worker": lambda: make_vec_env(ENV_ID, 1, vec_env_cls=SubprocVecEnv),
        "SubprocVecEnv, 2 workers": lambda: make_vec_env(ENV_ID, 2, vec_env_cls=SubprocVecEnv),
        "make_vec async, 1 worker": lambda: gym.make_vec(ENV_ID, 1, vectorization_mode="async"),
        "make_vec async, 2 workers": lambda: gym.make_vec(ENV_ID, 2, vectorization_mode="async"),
        "DummyVecEnv x16": lambda: make_vec_env(ENV_ID, 16, vec_env_cls=DummyVecEnv),
        "SpaceArmGraspVectorEnv x16": lambda: SpaceArmGraspVectorEnv(16),
    }
    rates: dict[str, list[float]] = {name: [] for name in envs}
    for _ in range(args.repeats):
        for name, make in envs.items():
            venv = make()
            rates[name].append(env_rate(venv, args.steps))
            venv.close()
    best = {name: max(r) for name, r in rates.items()}

    ppo = {(kind, n): [] for kind, n in (("dummy", 8), ("subproc", 8), ("batched", 8), ("batched", 16))}
    for _ in range(args.repeats):
        for kind, n in ppo:
            ppo[(kind, n)].append(ppo_rate(kind, n, args.ppo_steps))
    rss = {kind: peak_training_rss_mib(kind, 8, args.rss_steps) for kind in ("batched", "dummy", "subproc")}

    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores; "
          f"best of {args.repeats}")
    print("\n1. env steps/s, random actions (summed over envs)\n\n| vectorisation | env steps/s |\n|---|---|")
    for name, rate in best.items():
        print(f"| {name} | {rate:,.0f} |")
    print(f"\nSubprocVecEnv 2 / 1 workers: {best['SubprocVecEnv, 2 workers'] / best['SubprocVecEnv, 1 worker']:.2f}x")
    print(f"make_vec async 2 / 1 workers: "
          f"{best['make_vec async, 2 workers'] / best['make_vec async, 1 worker']:.2f}x")
    print(f"batched x16 / DummyVecEnv x16: {best['SpaceArmGraspVectorEnv x16'] / best['DummyVecEnv x16']:.2f}x")
    print("\n2. PPO (SNNPolicy) training throughput\n\n| --vec-env | envs | env steps/s |\n|---|---|---|")
    for (kind, n), r in ppo.items():
        print(f"| {kind} | {n} | {max(r):,.0f} |")
    print(f"\nbatched x8 / dummy x8: {max(ppo[('batched', 8)]) / max(ppo[('dummy', 8)]):.2f}x; "
          f"batched x16 / dummy x8: {max(ppo[('batched', 16)]) / max(ppo[('dummy', 8)]):.2f}x; "
          f"subproc x8 / dummy x8: {max(ppo[('subproc', 8)]) / max(ppo[('dummy', 8)]):.2f}x")
    print("\n3. peak RSS of examples/train.py with 8 envs (process tree)\n\n| --vec-env | MiB |\n|---|---|")
    for kind, mib in rss.items():
        print(f"| {kind} | {mib:,.0f} |")


if __name__ == "__main__":
    main()
