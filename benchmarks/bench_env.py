"""Environment speed: SpaceArmGrasp-v1 (single and batched) against its own physics and the peers.

    python benchmarks/bench_env.py [--steps 3000] [--repeats 3] [--num-envs 16]

All figures come from one run, measured side by side (interleaved repeats, best of each), because
these machines are noisy:

* ``env.step()`` per second with random actions, for ``obs_mode`` multimodal and unimodal, and for
  :class:`gym_spacearm.vector.SpaceArmGraspVectorEnv` (``--num-envs`` worlds per batched step;
  its rate counts world steps), with the real-time factor (simulated seconds per wall second);
* the physics time *in situ*: every physics call of the run is timed (``mj_step`` for the single
  env and the peers, ``Batch.step`` for the vector env: ``benchmarks/bench_engine.py``'s clocks), so
  ``step time / physics time`` is the overhead of the Python step over the exact physics it ran
  (the same model, states and controls);
* the peers ``Pusher-v5`` (Gymnasium) and ``FetchPickAndPlace-v4`` when ``gymnasium_robotics``
  runs, measured the same way. gymnasium-robotics 1.4.2 needs ``mujoco<3.12``:
  ``benchmarks/peer_venv.sh`` makes a virtual environment with mujoco 3.11, gymnasium-robotics and
  this package, in which this script measures ours and Fetch side by side.
"""

from __future__ import annotations

import argparse
import os
import platform
from collections.abc import Callable

import gymnasium as gym
import mujoco
from bench_engine import Measurement, measure_single, measure_vector  # benchmarks/, beside this script

import gym_spacearm  # noqa: F401
from gym_spacearm.vector import SpaceArmGraspVectorEnv


def measure_env(env: gym.Env, n: int, seed: int = 0) -> Measurement:
    """Random-action ``env.step`` calls, resets excluded; the physics is the engine's backend step
    for SpaceArmGrasp-v1 and ``mj_step`` for a peer."""
    engine = getattr(env.unwrapped, "engine", None)
    owner, name = (engine.backend, "step") if engine is not None else (mujoco, "mj_step")
    return measure_single(env, n, owner, name, seed)


def measure_vector_env(venv: SpaceArmGraspVectorEnv, n: int, seed: int = 0) -> Measurement:
    """Random-action batched steps, ``n`` world steps in all (autoresets included, as in training)."""
    return measure_vector(venv, max(n // venv.num_envs, 1), seed)


def best(fn: Callable[[], Measurement], repeats: int) -> Measurement:
    return max((fn() for _ in range(repeats)), key=lambda m: m.rate)


def main(argv: list[str] | None = None) -> dict[str, Measurement]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000, help="env steps per measurement")
    parser.add_argument("--repeats", type=int, default=3, help="repeats (best is kept)")
    parser.add_argument("--num-envs", type=int, default=16, help="worlds of the batched env")
    args = parser.parse_args(argv)

    envs: dict[str, tuple[Callable[[], Measurement], float]] = {}
    multimodal = gym.make("SpaceArmGrasp-v1", obs_mode="multimodal")
    unimodal = gym.make("SpaceArmGrasp-v1", obs_mode="unimodal")
    batched = SpaceArmGraspVectorEnv(args.num_envs, obs_mode="multimodal")
    dt = multimodal.unwrapped.dt
    pusher = gym.make("Pusher-v5")
    envs["SpaceArmGrasp-v1 multimodal"] = (lambda: measure_env(multimodal, args.steps), dt)
    envs["SpaceArmGrasp-v1 unimodal"] = (lambda: measure_env(unimodal, args.steps), dt)
    envs[f"SpaceArmGraspVectorEnv x{args.num_envs} multimodal"] = (
        lambda: measure_vector_env(batched, args.steps), dt)
    envs["Pusher-v5"] = (lambda: measure_env(pusher, args.steps), pusher.unwrapped.dt)
    try:
        import gymnasium_robotics  # noqa: F401

        fetch = gym.make("FetchPickAndPlace-v4")
        fetch.reset(seed=0)  # gymnasium-robotics 1.4.2 fails here on mujoco >= 3.12
        fetch.step(fetch.action_space.sample())
        envs["FetchPickAndPlace-v4"] = (lambda: measure_env(fetch, args.steps), fetch.unwrapped.dt)
    except Exception as err:  # noqa: BLE001  (an optional peer: report why it is missing)
        print(f"FetchPickAndPlace-v4 not measured: {type(err).__name__}: {err}")

    # Interleaved repeats: each repeat measures every env once.
    runs: dict[str, list[Measurement]] = {name: [] for name in envs}
    for _ in range(args.repeats):
        for name, (fn, _) in envs.items():
            runs[name].append(fn())
    results = {name: max(ms, key=lambda m: m.rate) for name, ms in runs.items()}

    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"mujoco {mujoco.__version__}, gymnasium {gym.__version__}; best of {args.repeats}, "
          f"{args.steps} steps each")
    print("\n| what | env steps/s | real-time factor | step / in-situ physics time | "
          "Python us per step |\n|---|---|---|---|---|")
    for name, m in results.items():
        python_us = (m.wall_s - m.physics_s) / m.steps * 1e6
        print(f"| {name} | {m.rate:,.0f} | {m.rate * envs[name][1]:,.0f} | {m.overhead:.2f}x | {python_us:.0f} |")
    single = results["SpaceArmGrasp-v1 multimodal"]
    vector = results[f"SpaceArmGraspVectorEnv x{args.num_envs} multimodal"]
    print(f"\nbatched / single env steps/s: {vector.rate / single.rate:.2f}x")
    if "FetchPickAndPlace-v4" in results:
        fetch_rtf = results["FetchPickAndPlace-v4"].rate * envs["FetchPickAndPlace-v4"][1]
        print(f"real-time factor, ours / Fetch: single {single.rate * dt / fetch_rtf:.2f}x, "
              f"batched {vector.rate * dt / fetch_rtf:.2f}x")
    print(f"env steps/s, ours / Pusher-v5: single {single.rate / results['Pusher-v5'].rate:.2f}x, "
          f"batched {vector.rate / results['Pusher-v5'].rate:.2f}x")
    return results


if __name__ == "__main__":
    main()
