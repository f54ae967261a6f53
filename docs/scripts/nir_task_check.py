"""Run an exported actor graph (.nir) as the policy on the task and report its success.

    python docs/scripts/nir_task_check.py runs/actor.nir                  # 100 episodes, drifting
    python docs/scripts/nir_task_check.py runs/approx.nir --episodes 100 --condition floating

The graph takes raw observations (the VecNormalize statistics are folded into it), so the envs are
not normalised; its output, the mean action, is clipped to [-1, 1] as SB3's ``predict`` does.
Same seeds as ``examples/evaluate.py`` (1,000,000 + i, 10 envs), deterministic.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch as th
from stable_baselines3.common.vec_env import VecMonitor

from gym_spacearm.conditions import CONDITIONS
from gym_spacearm.vector import SpaceArmGraspVectorEnv
from sb3_snn.export import load_actor
from sb3_snn.vec_env import VectorEnvAdapter
from spacearm_lab.evaluation import evaluate_success


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("graph", type=Path)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--condition", default="default", choices=list(CONDITIONS))
    parser.add_argument("--seed", type=int, default=1_000_000)
    args = parser.parse_args()
    th.set_num_threads(1)
    actor = load_actor(args.graph)
    venv = VecMonitor(VectorEnvAdapter(SpaceArmGraspVectorEnv(10, obs_mode="multimodal", stage=3,
                                                              **CONDITIONS[args.condition].env_kwargs())))
    venv.seed(args.seed)
    report = evaluate_success(lambda obs: np.clip(actor(th.as_tensor(obs, dtype=th.float64)).numpy(), -1, 1),
                              venv, args.episodes)
    s = report.as_dict()
    print(f"{args.graph.name} in {args.condition}, {report.episodes} episodes: approach {s['approached_rate']:.0%}, "
          f"grasp {s['grasped_rate']:.0%}, lift {s['lifted_rate']:.0%}; peak speed {s['max_peak_contact_speed']:.3f} m/s")


if __name__ == "__main__":
    main()
