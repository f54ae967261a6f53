"""The energy table for trained SpaceArmGrasp-v1 models, on scripted evaluation states.

    python examples/energy_report.py snn=runs/snn/final_model.zip:runs/snn/final_vecnormalize.pkl \\
        ann=runs/ann/final_model.zip:runs/ann/final_vecnormalize.pkl [--episodes 4] [--csv energy.csv]

Every model processes the observations of the same ``--episodes`` scripted approach-grasp-lift
episodes (:func:`gym_spacearm.scripted.scripted_observations`), flattened for its observation mode
(58 inputs multimodal, 39 unimodal) and normalised by its own ``VecNormalize`` statistics if given.
The table itself is :mod:`sb3_snn.energy_report`'s (``python -m sb3_snn.energy_report`` does the
same for any environment, from a saved array of observations); :func:`scripted_energy_table` is
what the study and the evaluation write their energy tables with.

    python -m spacearm_lab.energy_report --help                  # the same command line
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from typing import Any

import gym_spacearm  # noqa: F401  (registers SpaceArmGrasp-v1)
from gym_spacearm.scripted import scripted_observations
from gym_spacearm.wrappers import flatten_observations
from sb3_snn.energy_report import EnergyRow, add_table_arguments, energy_table, load_model_spec, print_and_write

#: Scripted episodes the study's and the evaluation's energy tables are measured on, by default.
ENERGY_EPISODES = 2


def scripted_energy_table(models: Sequence[tuple[str, Any, Callable[[Any], Any]]], episodes: int = ENERGY_EPISODES,
                          seed: int = 0) -> list[EnergyRow]:
    """The energy table of ``models`` (``(name, policy, normalize)``, as
    :func:`sb3_snn.energy_report.load_model_spec` gives them), every one on the observations of the
    same ``episodes`` scripted episodes (seeds ``seed, seed + 1, ...``), flattened for its
    observation mode and normalised by its own statistics.

    :raises ValueError: naming a model whose inputs match no observation mode
    """
    raw = scripted_observations(episodes, seed)
    policies, batches = {}, {}
    for name, policy, normalize in models:
        try:
            flat = flatten_observations(raw, policy.observation_space.shape[0])
        except ValueError as err:
            raise ValueError(f"model {name!r}: {err}") from None
        policies[name], batches[name] = policy, normalize(flat)
    return energy_table(policies, batches)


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
    try:
        table = scripted_energy_table(loaded, args.episodes, args.seed)
    except ValueError as err:
        parser.error(str(err))
    print_and_write(table, args.csv, args.markdown, args.breakdown)
    return 0


if __name__ == "__main__":
    sys.exit(main())
