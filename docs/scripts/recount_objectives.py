"""Count a sweep's finished trials' final evaluations both ways: the first episodes to finish, and
each env's own share (:func:`spacearm_lab.evaluation.episode_quotas`, the rule evaluations use).

    python docs/scripts/recount_objectives.py results/tuning --top 3     # the 3 best trials of each model

A trial's objective is the lift rate of train.py's final evaluation: ``eval_episodes`` deterministic
episodes on ``n_envs`` envs seeded from the trial's ``seed + EVAL_SEED_OFFSET``. Each listed trial's
saved model is run there again until every env has finished its share, and its lifted episodes are
counted both ways: as the first ``eval_episodes`` to finish (which must give the recorded objective:
the replay is checked by it), and as each env's first episodes. The two differ only where an env
finished more episodes than its share before another finished its own (an early termination).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
from pathlib import Path

import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize

from sb3_snn import checkpoints
from sb3_snn.outcomes import EpisodeFlagLatch
from spacearm_lab import recipe, train
from spacearm_lab.evaluation import SUCCESS_FLAGS, episode_quotas


def lifted_sequences(run: Path) -> tuple[list[bool], list[list[bool]], int, np.ndarray]:
    """Trial ``run``'s final evaluation replayed: whether each episode lifted, in the order they
    finished and per env, with the episodes to count and each env's share."""
    fields = {f.name for f in dataclasses.fields(train.TrainArgs)}
    saved = checkpoints.load_json(run / "args.json")
    args = train.TrainArgs(**{k: v for k, v in saved.items() if k in fields})
    args.physics_threads = 1
    model = PPO.load(run / "final_model.zip", device="cpu")
    venv = VecNormalize.load(str(run / "final_vecnormalize.pkl"),
                             train.make_venv(args, stage=recipe.FULL_TASK_STAGE, seed=args.seed + recipe.EVAL_SEED_OFFSET))
    venv.training, venv.norm_reward = False, False
    quotas = episode_quotas(args.eval_episodes, venv.num_envs)
    latch, per_env, in_order = EpisodeFlagLatch(SUCCESS_FLAGS), [[] for _ in range(venv.num_envs)], []
    obs = venv.reset()
    while len(in_order) < args.eval_episodes or any(len(e) < q for e, q in zip(per_env, quotas, strict=True)):
        obs, _, dones, infos = venv.step(model.predict(obs, deterministic=True)[0])
        achieved = latch.step({k: np.array([bool(info.get(k)) for info in infos]) for k in SUCCESS_FLAGS}, dones)
        for i in np.flatnonzero(dones).tolist():
            per_env[i].append(bool(achieved["lifted"][i]))
            in_order.append(bool(achieved["lifted"][i]))
    venv.close()
    return in_order, per_env, args.eval_episodes, quotas


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep", type=Path, help="a sweep's --out (with trials.csv)")
    parser.add_argument("--top", type=int, default=3, help="the best finished trials of each model (0: all)")
    args = parser.parse_args()
    th.set_num_threads(1)
    with open(args.sweep / "trials.csv") as f:
        finished = [r for r in csv.DictReader(f) if r["state"] == "complete"]
    finished.sort(key=lambda r: -float(r["objective"]))
    models = list(dict.fromkeys(r["model"] for r in finished))
    print("| model | trial | recorded objective | first to finish | each env's share |\n|---|---|---|---|---|")
    for model in models:
        trials = [r for r in finished if r["model"] == model]
        for row in trials[:args.top or len(trials)]:
            in_order, per_env, n, quotas = lifted_sequences(args.sweep / row["run_dir"])
            first = sum(in_order[:n]) / n
            if abs(first - float(row["objective"])) > 1e-9:
                raise SystemExit(f"{row['run_dir']}: the replay gives {first}, the sweep recorded {row['objective']}")
            share = sum(sum(lifted[:q]) for lifted, q in zip(per_env, quotas, strict=True)) / n
            print(f"| {model} | {row['trial']} | {float(row['objective']):.2f} | {first:.2f} | {share:.2f} |", flush=True)


if __name__ == "__main__":
    main()
