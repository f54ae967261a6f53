"""The energy table for trained SpaceArmGrasp-v0 models, on scripted evaluation states.

    python examples/energy_report.py snn=runs/snn/final_model.zip:runs/snn/final_vecnormalize.pkl \\
        ann=runs/ann/final_model.zip:runs/ann/final_vecnormalize.pkl [--episodes 4] [--csv energy.csv]

Every model processes the observations of the same ``--episodes`` scripted approach-grasp-lift
episodes (:func:`gym_spacearm.scripted.scripted_observations`), flattened for its observation mode
(58 inputs multimodal, 39 unimodal) and normalised by its own ``VecNormalize`` statistics if given.
The table itself is :mod:`sb3_snn.energy_report`'s (``python -m sb3_snn.energy_report`` does the
same for any environment, from a saved array of observations).
"""

from __future__ import annotations

import argparse
import sys

import gym_spacearm  # noqa: F401  (registers SpaceArmGrasp-v0)
from gym_spacearm.scripted import scripted_observations
from gym_spacearm.wrappers import flatten_observations
from sb3_snn.energy_report import add_table_arguments, energy_table, load_model_spec, print_and_write


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_table_arguments(parser)
    parser.add_argument("--episodes", type=int, default=4, help="scripted episodes of evaluation observations")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    try:
        loaded = [load_model_spec(spec) for spec in args.models]
    except (ValueError, FileNotFoundError) as err:
        parser.error(str(err))
    raw = scripted_observations(args.episodes, args.seed)
    policies, batches = {}, {}
    for name, policy, normalize in loaded:
        try:
            flat = flatten_observations(raw, policy.observation_space.shape[0])
        except ValueError as err:
            parser.error(f"model {name!r}: {err}")
        policies[name], batches[name] = policy, normalize(flat)
    print_and_write(energy_table(policies, batches), args.csv, args.markdown, args.breakdown)
    return 0


if __name__ == "__main__":
    sys.exit(main())
