"""The batched step engine: step time over its own physics, thread scaling, and a curve over N.

    python benchmarks/bench_engine.py [--seconds 1.0] [--repeats 3] [--worlds 1,4,16,64,256]

Every figure comes from this one run, measured side by side (interleaved repeats, best of each):

* **step / in-situ physics**: the wall time of ``step()`` over the time spent inside the physics
  call it made (``Batch.step`` for the vector env, ``mj_step`` for the single env and for
  ``Pusher-v5``), so the ratio is the cost of everything around the exact physics it ran: control,
  read-out, rewards, observations, infos, autoresets. Random actions; the vector env's autoresets
  are included (as in training), the single env's resets are not (as Gymnasium's benchmarks do).
* **the package before the engine**: run with ``PYTHONPATH=<a checkout of 0.2.0>`` (commit a1b9887),
  the same script measures the old single env and vector env (``mj_step`` timed; 1 thread only) for
  a side-by-side comparison in one session.
* **threads**: env steps/s of ``SpaceArmGraspVectorEnv(N, num_threads=k)`` for k = 1 and 2 and
  N = 1, 4, 16, 64, 256 (``--worlds``), and the 2-thread / 1-thread ratio.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from dataclasses import dataclass
from typing import Callable

import gymnasium as gym
import mujoco
import numpy as np

import gym_spacearm  # noqa: F401
from gym_spacearm.vector import SpaceArmGraspVectorEnv


@dataclass
class Measurement:
    """One timed run: env steps (world steps for a vector env), wall and in-situ physics seconds."""

    steps: int
    wall_s: float
    physics_s: float

    @property
    def rate(self) -> float:
        return self.steps / self.wall_s

    @property
    def overhead(self) -> float:
        """Step time over the physics time it contains."""
        return self.wall_s / self.physics_s


class Clock:
    """Time every call of ``owner.name`` while the context is open."""

    def __init__(self, owner, name: str) -> None:
        self.owner, self.name, self.seconds = owner, name, 0.0
        self._original = getattr(owner, name)

    def _timed(self, *args, **kwargs):
        start = time.perf_counter()
        self._original(*args, **kwargs)
        self.seconds += time.perf_counter() - start

    def __enter__(self) -> "Clock":
        setattr(self.owner, self.name, self._timed)
        return self

    def __exit__(self, *exc) -> None:
        setattr(self.owner, self.name, self._original)


def measure_single(env: gym.Env, steps: int, clock_owner, clock_name: str, seed: int = 0) -> Measurement:
    """Random-action ``env.step`` calls, resets excluded from the timing."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    wall = 0.0
    with Clock(clock_owner, clock_name) as clock:
        start = time.perf_counter()
        for action in actions:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                wall += time.perf_counter() - start
                env.reset()
                start = time.perf_counter()
        wall += time.perf_counter() - start
    return Measurement(steps, wall, clock.seconds)


def measure_vector(venv: SpaceArmGraspVectorEnv, batches: int, seed: int = 0) -> Measurement:
    """Random-action batched steps, ``batches`` of them (autoresets included)."""
    venv.reset(seed=seed)
    actions = np.random.default_rng(seed).uniform(-1, 1, (batches,) + venv.action_space.shape).astype(np.float32)
    engine = getattr(venv, "engine", None)     # None: the 0.2.0 vector env, a loop of mj_step
    with Clock(*((engine.backend.batch, "step") if engine is not None else (mujoco, "mj_step"))) as clock:
        start = time.perf_counter()
        for action in actions:
            venv.step(action)
        wall = time.perf_counter() - start
    return Measurement(batches * venv.num_envs, wall, clock.seconds)


def interleaved(fns: dict[str, Callable[[], Measurement]], repeats: int) -> dict[str, Measurement]:
    """Each repeat measures every entry once; the best (fastest) of each is kept."""
    runs: dict[str, list[Measurement]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            runs[name].append(fn())
    return {name: max(ms, key=lambda m: m.rate) for name, ms in runs.items()}


def main(argv: list[str] | None = None) -> dict[str, Measurement]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=1.0, help="about this long per measurement")
    parser.add_argument("--repeats", type=int, default=3, help="repeats (best is kept)")
    parser.add_argument("--worlds", default="1,4,16,64,256", help="N of the thread-scaling curve")
    parser.add_argument("--ratio-worlds", type=int, default=16, help="N of the step/physics ratio")
    args = parser.parse_args(argv)
    worlds = [int(n) for n in args.worlds.split(",")]
    physics_us = 120.0          # about one world's control step of physics here: sizes the runs
    single_steps = int(args.seconds * 1e6 / (2.0 * physics_us))

    single = gym.make("SpaceArmGrasp-v1")
    pusher = gym.make("Pusher-v5")
    engine = getattr(single.unwrapped, "engine", None)
    single_clock = (engine.backend, "step") if engine is not None else (mujoco, "mj_step")
    fns: dict[str, Callable[[], Measurement]] = {
        "SpaceArmGrasp-v1 (single env)": lambda: measure_single(single, single_steps, *single_clock),
        "Pusher-v5": lambda: measure_single(pusher, single_steps * 4, mujoco, "mj_step"),
    }
    vectors = {}
    for n in sorted(set(worlds) | {args.ratio_worlds}):
        for threads in (1, 2):
            try:
                venv = vectors[(n, threads)] = SpaceArmGraspVectorEnv(n, num_threads=threads)
            except (TypeError, ValueError):   # the 0.2.0 vector env: no num_threads, one thread
                if threads == 2:
                    continue
                venv = vectors[(n, threads)] = SpaceArmGraspVectorEnv(n)
            batches = max(10, int(args.seconds * 1e6 / (physics_us * n / threads * 1.3)))
            fns[f"SpaceArmGraspVectorEnv N={n}, {threads} thread(s)"] = (
                lambda venv=venv, batches=batches: measure_vector(venv, batches))
    results = interleaved(fns, args.repeats)

    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"mujoco {mujoco.__version__}, numpy {np.__version__}, gym_spacearm {gym_spacearm.__version__} "
          f"({gym_spacearm.__file__}); best of {args.repeats} interleaved repeats")
    print("\n1. Step time over its own in-situ physics\n")
    print("| what | env steps/s | step / in-situ physics | non-physics us per env step |\n|---|---|---|---|")
    rows = [name for name in ["SpaceArmGrasp-v1 (single env)", "Pusher-v5"] + [
        f"SpaceArmGraspVectorEnv N={args.ratio_worlds}, {t} thread(s)" for t in (1, 2)] if name in results]
    for name in rows:
        m = results[name]
        print(f"| {name} | {m.rate:,.0f} | {m.overhead:.2f}x | {(m.wall_s - m.physics_s) / m.steps * 1e6:.1f} |")
    print("\n2. Threads: env steps/s of the vector env\n")
    print("| N | 1 thread | 2 threads | 2 / 1 | step / physics, 1 thread | step / physics, 2 threads |")
    print("|---|---|---|---|---|---|")
    for n in worlds:
        one = results[f"SpaceArmGraspVectorEnv N={n}, 1 thread(s)"]
        two = results.get(f"SpaceArmGraspVectorEnv N={n}, 2 thread(s)")
        if two is None:
            print(f"| {n} | {one.rate:,.0f} | - | - | {one.overhead:.2f}x | - |")
            continue
        print(f"| {n} | {one.rate:,.0f} | {two.rate:,.0f} | {two.rate / one.rate:.2f}x | {one.overhead:.2f}x | "
              f"{two.overhead:.2f}x |")
    return results


if __name__ == "__main__":
    main()
