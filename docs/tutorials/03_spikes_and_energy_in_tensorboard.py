"""Tutorial 3: watch spikes and the energy estimate in TensorBoard, and measure them offline.

Two callbacks log to TensorBoard at every rollout end: ``CurriculumCallback`` (``curriculum/*`` and
``reward/<term>``) and ``EnergyCallback`` (``snn/*`` spike statistics and ``energy/*``: what one
inference of the SNN and of the ANN executes, memory included, and the paper's model beside it).
Given an equal-sized ``ANNPolicy`` twin, ``EnergyCallback`` measures the twin on the same
observations instead of using its dense upper bound. This script trains with both callbacks, reads
the TensorBoard event file back, prints the last value of every scalar, and then measures a
deterministic rollout with an ``ActivityRecorder`` and the policy's executed energy breakdown,
layer by layer.

    python docs/tutorials/03_spikes_and_energy_in_tensorboard.py          # 20,000 env steps
    tensorboard --logdir runs/tutorial_03/tb                               # the curves
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import CallbackList
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecNormalize
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

import gym_spacearm  # noqa: F401  (registers SpaceArmGrasp-v1)
import sb3_snn  # noqa: F401  (registers "SNNPolicy" and "ANNPolicy")
from sb3_snn import INT8, ActivityRecorder, EnergyCosts, estimate_policy_energy
from sb3_snn.callbacks import CurriculumCallback, EnergyCallback
from sb3_snn.curriculum import CurriculumSchedule

PREFIXES = ("curriculum/", "snn/", "energy/", "reward/")


def parse_args() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--total-timesteps", type=int,
                        default=int(os.environ.get("SPACEARM_TUTORIAL_TIMESTEPS", 20_000)),
                        help="env steps of training (default: $SPACEARM_TUTORIAL_TIMESTEPS or 20000)")
    parser.add_argument("--out", type=Path, default=Path("runs/tutorial_03"))
    parser.add_argument("--seed", type=int, default=0)
    return parser.parse_args()


def main() -> None:
    args = parse_args()
    th.set_num_threads(1)                                 # small batches: one thread is fastest
    venv = VecNormalize(make_vec_env("SpaceArmGrasp-v1", n_envs=1, seed=args.seed,
                                     env_kwargs=dict(obs_mode="multimodal", stage=1)), gamma=0.98)
    n_steps = max(64, min(512, args.total_timesteps // 4))       # several rollouts: several points per curve
    common = dict(n_steps=n_steps, batch_size=min(256, n_steps), n_epochs=5, gamma=0.98, seed=args.seed,
                  device="cpu")
    model = PPO("SNNPolicy", venv, tensorboard_log=str(args.out / "tb"),
                policy_kwargs=dict(hidden_sizes=[256], num_steps=5, log_std_init=-0.5), **common)
    # The ANN twin: same sizes. Here it is untrained (its activity at init); for the paper's
    # comparison, train it as well (examples/study.py) and pass the trained model.
    twin = PPO("ANNPolicy", venv, policy_kwargs=dict(hidden_sizes=[256]), **common)

    curriculum = CurriculumCallback(CurriculumSchedule(window=20, min_steps=0))
    energy = EnergyCallback(ann_twin=twin)
    model.learn(args.total_timesteps, callback=CallbackList([curriculum, energy]), tb_log_name="snn", progress_bar=True)
    venv.training = False                                  # freeze the statistics from here on

    # 1. Read the event file back (what TensorBoard shows) and print each scalar's last value.
    run_dir = next((args.out / "tb").glob("snn_*"))        # SB3 numbers the runs: snn_1, snn_2, ...
    events = EventAccumulator(str(run_dir))
    events.Reload()
    tags = sorted(tag for tag in events.Tags()["scalars"] if tag.startswith(PREFIXES))
    print(f"{len(tags)} scalars in {run_dir}:")
    for tag in tags:
        points = events.Scalars(tag)
        print(f"  {tag:<34} {points[-1].value:12.6g}   ({len(points)} points, last at step {points[-1].step})")

    # 2. Offline: record one deterministic episode and apply the energy model to what it measured.
    obs = venv.reset()
    with ActivityRecorder().attach(model.policy) as recorder:
        for _ in range(venv.get_attr("spec")[0].max_episode_steps):
            obs, _, dones, _ = venv.step(model.predict(obs, deterministic=True)[0])
            if dones[0]:
                break
        executed = model.policy.energy_breakdown(recorder)                  # one inference, float32, memory included
        executed_int8 = model.policy.energy_breakdown(recorder, EnergyCosts(INT8))
        paper = estimate_policy_energy(recorder, model.policy, batch_size=1, steps=1)   # eqs. (7)-(8), one time step
        rates = {name: activity.rate for name, activity in recorder.layers.items()}
        inferences = recorder.activity_of(model.policy.action_net).samples
    venv.close()
    print(f"\none episode, {inferences} inferences:")
    print(f"  rates per layer: { {name: round(rate, 3) for name, rate in rates.items()} }")
    print(f"  SNN energy per inference: {executed.energy_nj:.2f} nJ executed in float32 (memory "
          f"{executed.memory_nj:.2f} nJ), {executed_int8.energy_nj:.2f} nJ in int8; per layer (nJ): "
          f"{ {layer: round(nj, 2) for layer, nj in executed.by_layer().items()} }")
    print(f"  the paper's eqs. (7)-(8), one time step: {paper.energy_j * 1e9:.2f} nJ ({paper.ops.macs:.0f} MACs, "
          f"{paper.ops.acs:.0f} ACs); {paper.note}")
    print(f"\ntensorboard --logdir {args.out / 'tb'}")


if __name__ == "__main__":
    main()
