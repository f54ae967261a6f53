"""Tutorial 1: train your first spiking policy on SpaceArmGrasp-v1, save it, load it, evaluate it.

A multimodal observation (geometry, tactile and semantic cues, 58 numbers), PPO from
Stable-Baselines3, and ``"SNNPolicy"``: a layer of 256 leaky integrate-and-fire neurons that runs
5 time steps per decision, read out by non-spiking integrators. Training runs in curriculum stage 1
(approach the cube), the stage a fresh policy can make progress in; tutorial 4 shows the curriculum.

    python docs/tutorials/01_train_first_snn.py                      # 50,000 env steps, ~3 min
    python docs/tutorials/01_train_first_snn.py --total-timesteps 200000   # a longer run
    SPACEARM_TUTORIAL_TIMESTEPS=2000 python docs/tutorials/01_train_first_snn.py   # a smoke test

Headless machines: ``MUJOCO_GL=osmesa`` (nothing is rendered here, but MuJoCo's viewer is set up).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecNormalize

import gym_spacearm  # noqa: F401  (registers SpaceArmGrasp-v1)
import sb3_snn  # noqa: F401  (registers "SNNPolicy" and "ANNPolicy" with PPO)
from spacearm_lab.evaluation import evaluate_success


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--total-timesteps", type=int,
                        default=int(os.environ.get("SPACEARM_TUTORIAL_TIMESTEPS", 50_000)),
                        help="env steps of training (default: $SPACEARM_TUTORIAL_TIMESTEPS or 50000)")
    parser.add_argument("--eval-episodes", type=int, default=10, help="deterministic episodes to evaluate")
    parser.add_argument("--out", type=Path, default=Path("runs/tutorial_01"), help="output folder")
    parser.add_argument("--seed", type=int, default=0)
    return parser.parse_args()


def main() -> None:
    args = parse_args()
    th.set_num_threads(1)                                 # small batches: one thread is fastest
    args.out.mkdir(parents=True, exist_ok=True)

    # 1. The environment: one SpaceArmGrasp-v1 in stage 1, observations standardized by VecNormalize
    #    (the spiking encoder's init assumes features of unit scale; so does PPO's value target).
    venv = make_vec_env("SpaceArmGrasp-v1", n_envs=1, seed=args.seed,
                        env_kwargs=dict(obs_mode="multimodal", stage=1))
    venv = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=0.98)
    print(f"observation: {venv.observation_space.shape}, action: {venv.action_space.shape}")

    # 2. The model: PPO with the spiking policy. Every policy_kwargs option is in the policy reference.
    n_steps = max(64, min(1024, args.total_timesteps))          # a rollout: at most the whole budget
    model = PPO(
        "SNNPolicy", venv, seed=args.seed, device="cpu", verbose=0,
        n_steps=n_steps, batch_size=min(256, n_steps), n_epochs=5, gamma=0.98, learning_rate=3e-4,
        policy_kwargs=dict(hidden_sizes=[256], num_steps=5, log_std_init=-0.5),
    )
    print(model.policy.mlp_extractor.actor)               # the spiking encoder: Linear -> LIF

    # 3. Train, then save the model and the normalisation statistics (both are needed to reload).
    start = time.perf_counter()
    model.learn(args.total_timesteps, progress_bar=True)   # SB3's bar (tqdm and rich)
    wall = time.perf_counter() - start
    print(f"trained {model.num_timesteps} env steps in {wall:.0f} s ({model.num_timesteps / wall:.0f} steps/s)")
    model.save(args.out / "model")
    venv.save(str(args.out / "vecnormalize.pkl"))
    venv.close()

    # 4. Reload in the way a fresh process would (`import sb3_snn` first, which this script did), and
    #    evaluate deterministically with frozen statistics. A flag counts when it held at any step.
    eval_venv = make_vec_env("SpaceArmGrasp-v1", n_envs=1, seed=args.seed + 1000,
                             env_kwargs=dict(obs_mode="multimodal", stage=1))
    eval_venv = VecNormalize.load(str(args.out / "vecnormalize.pkl"), eval_venv)
    eval_venv.training, eval_venv.norm_reward = False, False
    loaded = PPO.load(args.out / "model", device="cpu")
    report = evaluate_success(lambda obs: loaded.predict(obs, deterministic=True)[0], eval_venv,
                              args.eval_episodes)
    eval_venv.close()
    print(f"evaluation over {report.episodes} episodes: mean return {report.as_dict()['mean_return']:.1f}, "
          f"approached {report.rate('approached'):.0%}, grasped {report.rate('grasped'):.0%}, "
          f"lifted {report.rate('lifted'):.0%}")
    print(f"saved {args.out / 'model.zip'} and {args.out / 'vecnormalize.pkl'}")


if __name__ == "__main__":
    main()
