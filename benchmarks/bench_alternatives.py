"""Two alternatives that were measured and not adopted, measured side by side with what is used.

    python benchmarks/bench_alternatives.py [--worlds 16] [--steps 300] [--calls 300]

1. Stepping the worlds: MuJoCo's own batch API (``mujoco.batch.Batch``, 1 and 2 threads) against a
   Python loop of ``mj_step`` over one ``MjData`` per world (what ``SpaceArmGraspVectorEnv`` does),
   ``--worlds`` copies of this env's model from its reset state, random joint targets, 5 substeps per
   control step.
2. The SNN forward: ``torch.compile`` (inductor, CPU) of ``SNNPolicy.forward`` against eager, at
   batch 8 (a rollout) and 256 (a minibatch), with its compile time.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import mujoco
import numpy as np
import torch as th
from mujoco.batch import Batch
from stable_baselines3 import PPO

import gym_spacearm  # noqa: F401
import sb3_snn  # noqa: F401


def physics_rates(worlds: int, steps: int, seed: int = 0) -> dict[str, float]:
    """Control steps/s (summed over worlds) of the batch API and of a loop of ``mj_step``."""
    env = gym.make("SpaceArmGrasp-v1").unwrapped
    env.reset(seed=seed)
    m, d0 = env.model, env.data
    rng = np.random.default_rng(seed)
    noise = rng.uniform(-0.01, 0.01, (steps, worlds, 7))
    rates = {}
    for nthread in (1, 2):
        batch = Batch(m, nsim=worlds, nthread=nthread)
        batch.bind("qpos")[:] = d0.qpos
        ctrl = batch.bind("ctrl")
        ctrl[:] = d0.ctrl
        batch.forward()
        start = time.perf_counter()
        for step_noise in noise:
            ctrl[:, :7] += step_noise
            batch.step(nstep=env.frame_skip)
        rates[f"mujoco.batch, {nthread} thread{'s' if nthread > 1 else ''}"] = worlds * steps / (
            time.perf_counter() - start)
    datas = [mujoco.MjData(m) for _ in range(worlds)]
    for d in datas:
        d.qpos[:], d.ctrl[:] = d0.qpos, d0.ctrl
    start = time.perf_counter()
    for step_noise in noise:
        for d, n in zip(datas, step_noise, strict=True):
            d.ctrl[:7] += n
            mujoco.mj_step(m, d, nstep=env.frame_skip)
    rates["Python loop of mj_step"] = worlds * steps / (time.perf_counter() - start)
    return rates


def forward_times(calls: int) -> dict[str, float]:
    """Microseconds per ``SNNPolicy`` forward, eager and compiled, and the compile seconds."""
    th.set_num_threads(1)
    policy = PPO("SNNPolicy", gym.make("SpaceArmGrasp-v1"), device="cpu",
                 policy_kwargs={"hidden_sizes": [256], "num_steps": 5}).policy
    out = {}
    for batch_size in (8, 256):
        x = th.randn(batch_size, 58)
        start = time.perf_counter()
        compiled = th.compile(policy.forward, dynamic=False)
        with th.no_grad():
            compiled(x)
        out[f"compile time, batch {batch_size} (s)"] = time.perf_counter() - start
        for name, fn in (("eager", policy.forward), ("torch.compile", compiled)):
            with th.no_grad():
                for _ in range(20):
                    fn(x)
                start = time.perf_counter()
                for _ in range(calls):
                    fn(x)
            out[f"{name}, batch {batch_size} (us)"] = (time.perf_counter() - start) / calls * 1e6
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=16, help="simulations stepped together")
    parser.add_argument("--steps", type=int, default=300, help="control steps per physics measurement")
    parser.add_argument("--calls", type=int, default=300, help="forward calls per timing")
    args = parser.parse_args(argv)

    rates = physics_rates(args.worlds, args.steps)
    print(f"1. {args.worlds} worlds of SpaceArmGrasp-v1, control steps/s (5 substeps each)\n")
    for name, rate in rates.items():
        print(f"| {name} | {rate:,.0f} |")
    loop = rates["Python loop of mj_step"]
    for name, rate in rates.items():
        if name.startswith("mujoco.batch"):
            print(f"{name} / loop: {rate / loop:.2f}x")
    times = forward_times(args.calls)
    print("\n2. SNNPolicy forward, 1 torch thread\n")
    for name, value in times.items():
        print(f"| {name} | {value:,.1f} |")
    for b in (8, 256):
        ratio = times[f"torch.compile, batch {b} (us)"] / times[f"eager, batch {b} (us)"]
        print(f"torch.compile / eager, batch {b}: {ratio:.2f}x")


if __name__ == "__main__":
    main()
