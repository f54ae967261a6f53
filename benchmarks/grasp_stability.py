"""Grasp stability against the solver settings: scripted lifts that hold, per impratio / iterations.

    python benchmarks/grasp_stability.py [--seeds 30]

Runs the scripted approach-grasp-lift controller from ``--seeds`` random starts under each solver
setting and prints how many episodes ended with the cube still lifted (held) and how many ever
lifted. This is the measurement behind the MJCF's ``impratio="1"``.
"""

from __future__ import annotations

import argparse

import gymnasium as gym

import gym_spacearm  # noqa: F401
from gym_spacearm.scripted import ScriptedGraspPolicy

SETTINGS = {
    "impratio 1, 50 iterations (shipped)": {"impratio": 1.0, "iterations": 50},
    "impratio 10, 50 iterations": {"impratio": 10.0, "iterations": 50},
    "impratio 10, 100 iterations": {"impratio": 10.0, "iterations": 100},
}


def held_lifts(seeds: int, impratio: float, iterations: int) -> tuple[int, int]:
    env = gym.make("SpaceArmGrasp-v1", obs_mode="dict")
    env.unwrapped.model.opt.impratio = impratio
    env.unwrapped.model.opt.iterations = iterations
    policy = ScriptedGraspPolicy(env)
    held = ever = 0
    for seed in range(seeds):
        env.reset(seed=seed)
        policy.reset()
        done = False
        while not done:
            _, _, terminated, truncated, info = env.step(policy())
            done = terminated or truncated
        held += info["lifted"]
        ever += info["is_success"]
    env.close()
    return held, ever


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=30)
    args = parser.parse_args()
    print("| solver setting | lifted and held at the end | lifted at some point |\n|---|---|---|")
    for name, setting in SETTINGS.items():
        held, ever = held_lifts(args.seeds, **setting)
        print(f"| {name} | {held}/{args.seeds} | {ever}/{args.seeds} |", flush=True)


if __name__ == "__main__":
    main()
