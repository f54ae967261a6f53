"""Environment speed: SpaceArmGrasp-v0 against its own raw physics and against Gymnasium's Pusher-v5.

    python benchmarks/bench_env.py [--steps 3000] [--repeats 3]

All figures come from one run, measured side by side (interleaved repeats, best of each), because
these machines are noisy:

* ``env.step()`` per second with random actions, for ``obs_mode`` multimodal and unimodal, and the
  real-time factor (simulated seconds per wall second);
* the raw ``mj_step`` rate of the same model and state distribution (``frame_skip`` physics steps per
  control step, the same random joint targets), hence the step's overhead over the physics it runs;
* the peer ``Pusher-v5`` (Gymnasium), and ``FetchPickAndPlace-v4`` when ``gymnasium_robotics`` imports
  (it needs ``mujoco<3.12``, so usually its own virtual environment).
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from collections.abc import Callable

import gymnasium as gym
import mujoco
import numpy as np

import gym_spacearm  # noqa: F401


def steps_per_second(env: gym.Env, n: int, seed: int = 0) -> float:
    """Random-action ``env.step`` calls per wall second (resets excluded from the timing)."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(n)]
    elapsed = 0.0
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            elapsed += time.perf_counter() - start
            env.reset()
            start = time.perf_counter()
    elapsed += time.perf_counter() - start
    return n / elapsed


def raw_physics_rate(env: gym.Env, n: int, seed: int = 0) -> float:
    """Control steps per second of bare ``mj_step`` (``frame_skip`` each) on the env's own model."""
    base = env.unwrapped
    env.reset(seed=seed)
    m, d = base.model, base.data
    rng = np.random.default_rng(seed)
    targets = d.qpos[:7] + rng.uniform(-0.05, 0.05, (n, 7))
    start = time.perf_counter()
    for target in targets:
        d.ctrl[:7] = target
        mujoco.mj_step(m, d, nstep=base.frame_skip)
    return n / (time.perf_counter() - start)


def best(fn: Callable[[], float], repeats: int) -> float:
    return max(fn() for _ in range(repeats))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000, help="env steps per measurement")
    parser.add_argument("--repeats", type=int, default=3, help="repeats (best is kept)")
    args = parser.parse_args()

    multimodal = gym.make("SpaceArmGrasp-v0", obs_mode="multimodal")
    unimodal = gym.make("SpaceArmGrasp-v0", obs_mode="unimodal")
    pusher = gym.make("Pusher-v5")
    dt = multimodal.unwrapped.dt
    results = {
        "SpaceArmGrasp-v0 multimodal": best(lambda: steps_per_second(multimodal, args.steps), args.repeats),
        "SpaceArmGrasp-v0 unimodal": best(lambda: steps_per_second(unimodal, args.steps), args.repeats),
        "SpaceArmGrasp-v0 raw mj_step": best(lambda: raw_physics_rate(multimodal, args.steps), args.repeats),
        "Pusher-v5": best(lambda: steps_per_second(pusher, args.steps), args.repeats),
    }
    rtf = {"Pusher-v5": pusher.unwrapped.dt}
    try:
        import gymnasium_robotics  # noqa: F401

        fetch = gym.make("FetchPickAndPlace-v4")
        results["FetchPickAndPlace-v4"] = best(lambda: steps_per_second(fetch, args.steps), args.repeats)
        rtf["FetchPickAndPlace-v4"] = fetch.unwrapped.dt
    except Exception as err:  # noqa: BLE001  (an optional peer: report why it is missing)
        print(f"FetchPickAndPlace-v4 not measured: {type(err).__name__}: {err}")

    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"mujoco {mujoco.__version__}, gymnasium {gym.__version__}")
    print("\n| what | env steps/s | real-time factor |\n|---|---|---|")
    for name, rate in results.items():
        step_dt = rtf.get(name, dt)
        print(f"| {name} | {rate:,.0f} | {rate * step_dt:,.0f} |")
    ours = results["SpaceArmGrasp-v0 multimodal"]
    raw = results["SpaceArmGrasp-v0 raw mj_step"]
    print(f"\nstep time / raw physics time (multimodal): {raw / ours:.2f}x")
    print(f"Python time per step outside physics: {(1 / ours - 1 / raw) * 1e6:.0f} us")
    if "FetchPickAndPlace-v4" in results:
        fetch_rtf = results["FetchPickAndPlace-v4"] * rtf["FetchPickAndPlace-v4"]
        print(f"real-time factor, ours / Fetch: {ours * dt / fetch_rtf:.2f}x")
    print(f"env steps/s, ours / Pusher-v5: {ours / results['Pusher-v5']:.2f}x")


if __name__ == "__main__":
    main()
