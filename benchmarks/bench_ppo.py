"""PPO with ``SNNPolicy`` end to end on the batched engine: env steps/s and where the time goes.

    python benchmarks/bench_ppo.py [--envs 8,16,32,64] [--rollouts 3] [--torch-threads 1]

Trains ``PPO("SNNPolicy")`` with the study's hyperparameters (the ``snn`` block of
``spacearm_lab/hyperparams.yml``: 256 steps per env per rollout, batch 256, 5 epochs, ``target_kl``
0.05) on ``VecNormalize(VecMonitor(VectorEnvAdapter(SpaceArmGraspVectorEnv(N))))``, as
``examples/train.py`` builds it, for ``--rollouts`` rollouts per N, and splits the wall time into

* **simulation**: inside ``VecEnv.step`` (the engine, the SB3 adapter, ``VecMonitor``, ``VecNormalize``);
* **policy**: the rest of the rollout collection (the policy's forward pass, the rollout buffer);
* **update**: ``PPO.train`` (the epochs of minibatch gradient steps).

The first rollout of each N (warm-up: allocations, first curriculum stage) is not counted.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import mujoco
import torch as th
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnvWrapper, VecMonitor, VecNormalize

import gym_spacearm  # noqa: F401
import sb3_snn  # noqa: F401
from gym_spacearm.vector import SpaceArmGraspVectorEnv
from sb3_snn.vec_env import VectorEnvAdapter
from spacearm_lab.recipe import HYPERPARAMS

ROOT = Path(__file__).resolve().parents[1]


class TimedVecEnv(VecEnvWrapper):
    """Time every ``step`` of the wrapped ``VecEnv`` (everything beneath PPO's call)."""

    def __init__(self, venv) -> None:
        super().__init__(venv)
        self.seconds = 0.0

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        start = time.perf_counter()
        out = self.venv.step_wait()
        self.seconds += time.perf_counter() - start
        return out

    def step_async(self, actions) -> None:
        start = time.perf_counter()
        self.venv.step_async(actions)
        self.seconds += time.perf_counter() - start


class RolloutClock(BaseCallback):
    """Wall time of each rollout collection (``on_rollout_start`` -> ``on_rollout_end``)."""

    def __init__(self) -> None:
        super().__init__()
        self.rollouts: list[float] = []
        self._start = 0.0

    def _on_rollout_start(self) -> None:
        self._start = time.perf_counter()

    def _on_rollout_end(self) -> None:
        self.rollouts.append(time.perf_counter() - self._start)

    def _on_step(self) -> bool:
        return True


def measure(n_envs: int, rollouts: int, config: dict) -> dict[str, float]:
    """Train ``rollouts + 1`` rollouts on ``n_envs`` worlds; the per-env-step split of the last ``rollouts``."""
    timed = TimedVecEnv(VecMonitor(VectorEnvAdapter(SpaceArmGraspVectorEnv(n_envs, stage=1))))
    venv = VecNormalize(timed, gamma=config["gamma"])
    venv.seed(0)
    model = PPO("SNNPolicy", venv, device="cpu", seed=0, **config)
    clock = RolloutClock()
    updates: list[float] = []
    original_train = model.train

    def timed_train() -> None:
        start = time.perf_counter()
        original_train()
        updates.append(time.perf_counter() - start)

    model.train = timed_train
    per_rollout = n_envs * config["n_steps"]
    model.learn(per_rollout, callback=clock)                 # warm-up rollout, not counted
    env_before, rollouts_before, updates_before = timed.seconds, len(clock.rollouts), len(updates)
    start = time.perf_counter()
    model.learn(per_rollout * rollouts, callback=clock, reset_num_timesteps=False)
    wall = time.perf_counter() - start
    steps = per_rollout * rollouts
    simulation = timed.seconds - env_before
    collection = sum(clock.rollouts[rollouts_before:])
    update = sum(updates[updates_before:])
    venv.close()
    return {"steps/s": steps / wall, "simulation": simulation / wall, "policy": (collection - simulation) / wall,
            "update": update / wall, "other": (wall - collection - update) / wall,
            "sim us/step": simulation / steps * 1e6, "policy us/step": (collection - simulation) / steps * 1e6,
            "update us/step": update / steps * 1e6}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", default="8,16,32,64", help="numbers of worlds to measure")
    parser.add_argument("--rollouts", type=int, default=3, help="timed rollouts (+ updates) per N")
    parser.add_argument("--torch-threads", type=int, default=1, help="torch threads (train.py's default: 1)")
    args = parser.parse_args(argv)
    th.set_num_threads(args.torch_threads)
    config = dict(yaml.safe_load(HYPERPARAMS.read_text())["snn"])
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, mujoco "
          f"{mujoco.__version__}, torch {th.__version__} ({args.torch_threads} thread(s)), physics threads: "
          f"{os.cpu_count()}; snn hyperparameters, {args.rollouts} timed rollouts of n_steps={config['n_steps']} "
          "per env")
    print("\n| N | PPO env steps/s | simulation | policy (rollout) | update | other | sim / policy / update "
          "us per env step |\n|---|---|---|---|---|---|---|")
    for n in [int(x) for x in args.envs.split(",")]:
        r = measure(n, args.rollouts, config)
        print(f"| {n} | {r['steps/s']:,.0f} | {r['simulation']:.0%} | {r['policy']:.0%} | {r['update']:.0%} | "
              f"{r['other']:.0%} | {r['sim us/step']:.0f} / {r['policy us/step']:.0f} / {r['update us/step']:.0f} |",
              flush=True)


if __name__ == "__main__":
    main()
