"""Tutorial 2: unimodal versus multimodal observations, with the same spiking policy and budget.

``obs_mode="unimodal"`` gives the agent the 39 geometric features only; ``"multimodal"`` adds the 13
tactile features (fingertip forces, their balance and alignment, contact flags) and the 6 semantic
cues (object class, size, mass, velcro) for 58 in all. This script prints what each mode contains,
trains one SNN per mode with the same seed, hyperparameters and budget, and prints their success
rates and their energy per inference: the first layer's cost grows with the input size N0.

    python docs/tutorials/02_unimodal_vs_multimodal.py                     # 2 x 30,000 env steps
    python docs/tutorials/02_unimodal_vs_multimodal.py --stage 2 --total-timesteps 300000

The tactile cues matter from stage 2 on (grasping); the paper's four-model study, with the
curriculum and several seeds, is ``python examples/study.py``.
"""

from __future__ import annotations

import argparse
import os
from collections import Counter
from pathlib import Path

import gymnasium as gym
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecNormalize

import gym_spacearm  # noqa: F401  (registers SpaceArmGrasp-v1)
import sb3_snn  # noqa: F401  (registers "SNNPolicy")
from sb3_snn.callbacks import EnergyCallback
from spacearm_lab.evaluation import evaluate_success

OBS_MODES = ("unimodal", "multimodal")


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--total-timesteps", type=int,
                        default=int(os.environ.get("SPACEARM_TUTORIAL_TIMESTEPS", 30_000)),
                        help="env steps of training per model (default: $SPACEARM_TUTORIAL_TIMESTEPS or 30000)")
    parser.add_argument("--stage", type=int, default=1, choices=(1, 2, 3), help="curriculum stage to train and evaluate in")
    parser.add_argument("--eval-episodes", type=int, default=10)
    parser.add_argument("--out", type=Path, default=Path("runs/tutorial_02"))
    parser.add_argument("--seed", type=int, default=0)
    return parser.parse_args()


def describe(obs_mode: str) -> None:
    """Print the observation's size and how many entries each modality contributes."""
    env = gym.make("SpaceArmGrasp-v1", obs_mode=obs_mode)
    names = env.get_wrapper_attr("feature_names")          # e.g. "tactile/f_lf_norm"
    per_modality = Counter(name.split("/")[0] for name in names)
    print(f"{obs_mode:>10}: {env.observation_space.shape[0]} features {dict(per_modality)}")
    env.close()


def train_and_evaluate(obs_mode: str, args: argparse.Namespace) -> dict[str, float]:
    env_kwargs = dict(obs_mode=obs_mode, stage=args.stage)
    venv = VecNormalize(make_vec_env("SpaceArmGrasp-v1", n_envs=1, seed=args.seed, env_kwargs=env_kwargs),
                        gamma=0.98)
    n_steps = max(64, min(1024, args.total_timesteps))
    model = PPO("SNNPolicy", venv, seed=args.seed, device="cpu", n_steps=n_steps,
                batch_size=min(256, n_steps), n_epochs=5, gamma=0.98,
                policy_kwargs=dict(hidden_sizes=[256], num_steps=5, log_std_init=-0.5))
    energy = EnergyCallback()                              # spike rate and energy of each rollout
    model.learn(args.total_timesteps, callback=energy, progress_bar=True)
    model.save(args.out / f"snn_{obs_mode}")

    eval_venv = make_vec_env("SpaceArmGrasp-v1", n_envs=1, seed=args.seed + 1000, env_kwargs=env_kwargs)
    eval_venv = VecNormalize(eval_venv, training=False, norm_reward=False)
    eval_venv.obs_rms = venv.obs_rms                       # the training statistics, frozen
    report = evaluate_success(lambda obs: model.predict(obs, deterministic=True)[0], eval_venv,
                              args.eval_episodes)
    venv.close()
    eval_venv.close()
    return {
        "N0": model.policy.actor_layer_sizes[0],
        "approached": report.rate("approached"),
        "grasped": report.rate("grasped"),
        "lifted": report.rate("lifted"),
        "spike_rate": energy.last["snn/spike_rate"],
        "snn_nJ": energy.last["energy/snn_nJ_per_inference"],
        "ann_nJ": energy.last["energy/ann_nJ_per_inference"],   # the equal-sized ANN, dense bound
    }


def main() -> None:
    args = parse_args()
    th.set_num_threads(1)                                 # small batches: one thread is fastest
    args.out.mkdir(parents=True, exist_ok=True)
    for obs_mode in OBS_MODES:
        describe(obs_mode)

    results = {obs_mode: train_and_evaluate(obs_mode, args) for obs_mode in OBS_MODES}

    print(f"\nSNN, stage {args.stage}, {args.total_timesteps} env steps each, {args.eval_episodes} evaluation episodes")
    print("| obs_mode | N0 | approached | grasped | lifted | spike rate | SNN nJ/inference | ANN dense bound nJ |")
    print("|---|---|---|---|---|---|---|---|")
    for obs_mode, r in results.items():
        print(f"| {obs_mode} | {r['N0']} | {r['approached']:.0%} | {r['grasped']:.0%} | {r['lifted']:.0%} "
              f"| {r['spike_rate']:.3f} | {r['snn_nJ']:.1f} | {r['ann_nJ']:.1f} |")


if __name__ == "__main__":
    main()
