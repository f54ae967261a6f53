"""Task success of a trained SpaceArmGrasp-v1 policy after int8 post-training quantization, against its float self.

    python examples/quantize_twin.py results/study_microgravity/ann_multimodal_seed0/final_model.zip
    python -m spacearm_lab.quantize --help                                  # the same command line

Calibration: the float policy's own observations (normalised by its ``VecNormalize`` statistics) over
``--calibration-episodes`` episodes on seeds ``--calibration-seed``, ``+1``, ... (apart from the
evaluation's). Then both the float policy and its quantized copy (:func:`sb3_snn.quantization.quantize_policy`)
run ``--trials`` x ``--n-envs`` episodes of the full task on seeds ``--seed``, ``+1``, ... (the
protocol and seeds of :mod:`spacearm_lab.evaluate`), deterministic actions; prints each one's approach,
grasp and lift rates (mean and std over trials) and writes them as JSON with ``--out``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch as th
from stable_baselines3 import PPO

from gym_spacearm.conditions import CONDITIONS, TRAINING_CONDITION
from sb3_snn.quantization import quantize_policy
from spacearm_lab.evaluate import load_checked_model
from spacearm_lab.evaluate import make_venv as make_eval_venv
from spacearm_lab.evaluation import evaluate_success

#: A batch of observations ``(n_envs, N0)`` to actions ``(n_envs, act_dim)``.
Predict = Callable[[np.ndarray], np.ndarray]


def make_venv(obs_mode: str, n_envs: int, seed: int, stats: Path | None, condition: str):
    """``n_envs`` envs of the full task in a named ``condition``, seeded ``seed, seed + 1, ...``,
    normalised like in training (:func:`spacearm_lab.evaluate.make_venv`)."""
    return make_eval_venv(obs_mode, n_envs, seed, stats, **CONDITIONS[condition].env_kwargs())


def calibration_observations(model: PPO, obs_mode: str, episodes: int, seed: int, stats: Path | None,
                             condition: str) -> np.ndarray:
    """The float policy's normalised observations over ``episodes`` episodes (one env each, run together)."""
    venv = make_venv(obs_mode, episodes, seed, stats, condition)
    obs, seen = venv.reset(), []
    finished = np.zeros(episodes, dtype=bool)
    while not finished.all():
        seen.append(obs[~finished])
        obs, _, dones, _ = venv.step(model.predict(obs, deterministic=True)[0])
        finished |= dones
    venv.close()
    return np.concatenate(seen)


def success(policy, obs_mode: str, args: argparse.Namespace, stats: Path | None,
            wrap: Callable[[Predict], Predict] | None = None) -> dict:
    """Approach, grasp and lift rates of ``policy`` over ``args.trials`` trials of ``args.n_envs`` envs.

    :param wrap: called once per trial with the policy's deterministic ``predict(obs)``; the trial
        runs the function it returns (e.g. :meth:`sb3_snn.delta.DeltaEncoder.wrap`)
    """
    rows = []
    for k in range(args.trials):
        venv = make_venv(obs_mode, args.n_envs, args.seed + k * args.n_envs, stats, args.condition)
        predict: Predict = lambda obs: policy.predict(obs, deterministic=True)[0]  # noqa: E731
        report = evaluate_success(predict if wrap is None else wrap(predict), venv, args.n_envs)
        venv.close()
        rows.append(report.as_dict())
    out = {"episodes": args.trials * args.n_envs}
    for key in ("approached_rate", "grasped_rate", "lifted_rate"):
        values = [r[key] for r in rows]
        out[key], out[key + "_std"] = float(np.mean(values)), float(np.std(values))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", type=Path, help="a saved model (.zip); its final_vecnormalize.pkl beside it is used")
    parser.add_argument("--trials", type=int, default=10, help="independent trials K (default: %(default)s)")
    parser.add_argument("--n-envs", type=int, default=10, help="envs (episodes) per trial N (default: %(default)s)")
    parser.add_argument("--seed", type=int, default=1_000_000, help="seed of the first evaluation env (default: %(default)s)")
    parser.add_argument("--condition", default=TRAINING_CONDITION, choices=list(CONDITIONS),
                        help="the named condition episodes are drawn from (default: %(default)s)")
    parser.add_argument("--calibration-episodes", type=int, default=4, help="episodes of calibration observations")
    parser.add_argument("--calibration-seed", type=int, default=2_000_000, help="seed of the first calibration env")
    parser.add_argument("--per-tensor", action="store_true", help="one weight scale per tensor (default: per channel)")
    parser.add_argument("--out", type=Path, help="write the rates as JSON here")
    args = parser.parse_args(argv)
    for name, low in (("trials", 1), ("n_envs", 1), ("calibration_episodes", 1), ("seed", 0),
                      ("calibration_seed", 0)):
        if getattr(args, name) < low:
            parser.error(f"--{name.replace('_', '-')} must be >= {low}, got {getattr(args, name)}")
    th.set_num_threads(1)
    stats = args.model.parent / "final_vecnormalize.pkl"
    stats = stats if stats.is_file() else None
    try:
        model, obs_mode = load_checked_model(args.model, stats)
    except ValueError as error:
        parser.error(str(error))
    calibration = calibration_observations(model, obs_mode, args.calibration_episodes, args.calibration_seed, stats,
                                           args.condition)
    quantized, layers = quantize_policy(model.policy, calibration, bits=8, per_channel=not args.per_tensor)
    result = {"model": str(args.model), "condition": args.condition, "calibration_observations": len(calibration),
              "weights": "per tensor" if args.per_tensor else "per channel",
              "input_scales": {q.name: q.input_scale for q in layers},
              "float32": success(model.policy, obs_mode, args, stats), "int8": success(quantized, obs_mode, args, stats)}
    print(f"{args.model}: {obs_mode}, condition {args.condition}, {args.trials} trials x {args.n_envs} envs "
          f"(seeds {args.seed}-{args.seed + args.trials * args.n_envs - 1}); int8 calibrated on "
          f"{len(calibration)} observations, weights {result['weights']}")
    for name in ("float32", "int8"):
        r = result[name]
        print(f"  {name:7s} approach {r['approached_rate']:6.1%}, grasp {r['grasped_rate']:6.1%}, "
              f"lift {r['lifted_rate']:6.1%} +- {r['lifted_rate_std']:.1%} (std over trials)")
    if args.out:
        args.out.write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
