"""Tutorial 4: a curriculum with an extra stage, a new reward term and retuned reward parameters.

The curriculum is data: a tuple of ``Stage`` (a name, the success flag that ends it, a weight per
reward term), passed to the environment as ``stages=``. Here an extra stage comes first, "reach",
which pays only the proximity term ``geo`` (the symmetry and hover shaping start with the paper's
stage 1, now stage 2), so the curriculum has four. A new reward term, ``cube_speed`` (minus the
cube's speed: do not knock it away), is a ``RewardTerm`` record given to the environment as
``reward_terms=``, weighted per stage like the others: the environment reports it in ``info`` as
it reports its own terms, so ``CurriculumCallback`` logs it as ``reward/cube_speed``. The reward
parameters are a ``RewardConfig``: here a wider proximity kernel for the gripper centre.

    python docs/tutorials/04_custom_curriculum_stage_and_reward_term.py               # 40,000 env steps
    python docs/tutorials/04_custom_curriculum_stage_and_reward_term.py --fixed-schedule  # stages at 1/4, 1/2, 3/4

By default a stage ends when the rolling success rate of its flag reaches its threshold;
``--fixed-schedule`` switches stages at fixed fractions of the budget instead, to see every stage
in a short run.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import os
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import configure
from stable_baselines3.common.vec_env import VecNormalize

import gym_spacearm  # noqa: F401  (registers SpaceArmGrasp-v1)
import sb3_snn  # noqa: F401  (registers "SNNPolicy")
from gym_spacearm.curriculum import DEFAULT_STAGES, Stage
from gym_spacearm.rewards import DEFAULT_REWARD_TERMS, RewardConfig, RewardContext, RewardTerm
from sb3_snn.callbacks import CurriculumCallback
from sb3_snn.curriculum import CurriculumSchedule


# --- 1. A new reward term: a function of the step's context (arrays with the worlds in front) and a record.
def cube_speed(context: RewardContext, scale: float = 1.0) -> np.ndarray:
    """``-scale * ||v_cube||`` (v in m/s): do not knock the cube away; ``(N,)``."""
    return -scale * np.linalg.norm(context.frame["obj_linvel"], axis=-1)


CUBE_SPEED = RewardTerm("cube_speed", cube_speed, params={"scale": 1.0}, description="minus the cube's speed (m/s)")
REWARD_TERMS = (*DEFAULT_REWARD_TERMS, CUBE_SPEED)

# --- 2. The stages: "reach" first, then the paper's three (every term a stage leaves out weighs 0);
#     cube_speed is paid once grasping starts.
PENALTIES = {term: DEFAULT_STAGES[0].weight(term) for term in ("success", "action_rate", "collision", "workspace")}
REACH = Stage("reach", success_key="approached", reward_weights={"geo": 1.0, **PENALTIES})
CUBE_SPEED_WEIGHTS = (0.0, 0.0, 0.5, 1.0)                 # per stage, 1-4
STAGES: tuple[Stage, ...] = tuple(stage.with_weights(cube_speed=w)
                                  for stage, w in zip((REACH, *DEFAULT_STAGES), CUBE_SPEED_WEIGHTS, strict=True))

# --- 3. The reward parameters: the gripper-centre proximity kernel of geo half as steep as the default.
DEFAULTS = RewardConfig()
REWARD_CONFIG = dataclasses.replace(DEFAULTS, geo_centre_width=DEFAULTS.geo_centre_width / 2)


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--total-timesteps", type=int,
                        default=int(os.environ.get("SPACEARM_TUTORIAL_TIMESTEPS", 40_000)),
                        help="env steps of training (default: $SPACEARM_TUTORIAL_TIMESTEPS or 40000)")
    parser.add_argument("--fixed-schedule", action="store_true",
                        help="start stages 2, 3, 4 at 1/4, 1/2, 3/4 of the budget instead of on success")
    parser.add_argument("--episode-steps", type=int, default=200,
                        help="episode length (the environment's own is 400; shorter here, for a short run)")
    parser.add_argument("--out", type=Path, default=Path("runs/tutorial_04"))
    parser.add_argument("--seed", type=int, default=0)
    return parser.parse_args()


def main() -> None:
    args = parse_args()
    th.set_num_threads(1)                                 # small batches: one thread is fastest
    args.out.mkdir(parents=True, exist_ok=True)
    names = [term.name for term in REWARD_TERMS]
    print("| stage | name | success | " + " | ".join(names) + " |")
    print("|---" * (len(names) + 3) + "|")
    for k, stage in enumerate(STAGES, start=1):
        weights = " | ".join(f"{stage.weight(t):g}" for t in names)
        print(f"| {k} | {stage.name} | {stage.success_key} | {weights} |")

    def make_env() -> gym.Env:
        return gym.make("SpaceArmGrasp-v1", obs_mode="multimodal", stages=STAGES, stage=1, reward_terms=REWARD_TERMS,
                        reward_config=REWARD_CONFIG, max_episode_steps=args.episode_steps)

    venv = VecNormalize(make_vec_env(make_env, n_envs=1, seed=args.seed), gamma=0.98)

    if args.fixed_schedule:
        starts = tuple(args.total_timesteps * k // 4 for k in (1, 2, 3))
        schedule = CurriculumSchedule(n_stages=4, success_thresholds=(1.0, 1.0, 1.0), timestep_schedule=starts)
    else:
        schedule = CurriculumSchedule(n_stages=4, success_thresholds=(0.6, 0.6, 0.6), window=50, min_steps=10_000)
    curriculum = CurriculumCallback(schedule, verbose=1)   # prints each stage change

    n_steps = max(64, min(1024, args.total_timesteps // 4))
    model = PPO("SNNPolicy", venv, seed=args.seed, device="cpu", n_steps=n_steps, batch_size=min(256, n_steps),
                n_epochs=5, gamma=0.98, policy_kwargs=dict(num_steps=5, log_std_init=-0.5))
    model.set_logger(configure(str(args.out), ["csv"]))  # what TensorBoard would show, as progress.csv
    model.learn(args.total_timesteps, callback=curriculum, progress_bar=True)
    model.save(args.out / "model")                        # model.curriculum_state goes with it
    venv.close()
    print(f"stage changes (env steps, stage): {curriculum.history}")
    print(f"final stage: {curriculum.stage} ({STAGES[curriculum.stage - 1].name}); saved {args.out / 'model.zip'}")

    # The logged curves: reward/<term> is the mean per-episode sum of each weighted term, new one included.
    with open(args.out / "progress.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    for key in ("curriculum/stage", "reward/geo", "reward/hover", "reward/cube_speed"):
        values = [float(row[key]) for row in rows if row.get(key)]
        print(f"{key:>18}: " + " ".join(f"{v:.2f}" for v in values))


if __name__ == "__main__":
    main()
