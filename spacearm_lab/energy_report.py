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
import functools
import sys
from collections.abc import Callable, Sequence
from typing import Any

import gym_spacearm  # noqa: F401  (registers SpaceArmGrasp-v1)
from gym_spacearm.scripted import scripted_observations
from gym_spacearm.wrappers import flatten_observations
from sb3_snn.energy_report import EnergyRow, add_table_arguments, energy_table, load_model_spec, print_and_write

#: The energy benchmark: the scripted episodes (seeds ``ENERGY_SEED, ENERGY_SEED + 1, ...``) whose
#: observations every model's energy is measured on, by train.py's summary, evaluate.py, the study
#: and the energy report alike: one figure per model per convention.
ENERGY_EPISODES = 2
ENERGY_SEED = 0


def benchmark_observations(policy: Any, normalize: Callable[[Any], Any], episodes: int = ENERGY_EPISODES,
                           seed: int = ENERGY_SEED) -> Any:
    """The energy benchmark's observations as ``policy`` sees them: ``episodes`` scripted episodes
    (seeds from ``seed``), flattened for its observation mode and normalised by ``normalize``; ``(B, N0)``.

    :raises ValueError: when the policy's inputs match no observation mode
    """
    return normalize(flatten_observations(list(_scripted_states(episodes, seed)), policy.observation_space.shape[0]))


@functools.lru_cache(maxsize=4)
def _scripted_states(episodes: int, seed: int) -> tuple[dict[str, Any], ...]:
    """The benchmark's raw observations, simulated once per process (the same states every time)."""
    return tuple(scripted_observations(episodes, seed))


def benchmark_figures(policy: Any, normalize: Callable[[Any], Any], episodes: int = ENERGY_EPISODES,
                      seed: int = ENERGY_SEED) -> dict[str, float]:
    """One inference's energy of ``policy`` on the energy benchmark, every convention, as flat figures:
    :func:`sb3_snn.energy.inference_figures` (``energy/executed_nJ``, ``energy/executed_int8_nJ``,
    ``energy/paper_nJ``, the rates) and :func:`sb3_snn.energy.comparison_figures` (for an SNN, against
    the dense bound of an ANN of its size: ``energy/saving``, ...); ``energy/benchmark_episodes`` and
    ``energy/benchmark_seed`` name the states. The figures :func:`energy_sentence` quotes.

    :param normalize: the model's observation normalisation (``VecNormalize.normalize_obs``)
    """
    import torch as th

    from sb3_snn.activity import ActivityRecorder
    from sb3_snn.energy import comparison_figures, inference_figures

    obs = th.as_tensor(benchmark_observations(policy, normalize, episodes, seed), dtype=th.float32, device=policy.device)
    with ActivityRecorder().attach(policy) as recorder, th.no_grad():
        policy.get_distribution(obs)
    return {**inference_figures(recorder, policy), **comparison_figures(recorder, policy),
            "energy/benchmark_episodes": float(episodes), "energy/benchmark_seed": float(seed)}


def energy_sentence(figures: dict[str, float]) -> str:
    """What :func:`benchmark_figures` means, in one sentence: the executed energy in float32 (and
    int8), for an SNN against an ANN of its size, and the paper's convention beside it."""
    states = f"{int(figures['energy/benchmark_episodes'])} scripted episodes' states"
    if "energy/saving" in figures:
        saving = figures["energy/saving"]
        more = "less" if saving > 0 else "more"
        return (f"energy per inference ({states}): SNN {figures['energy/executed_nJ']:.1f} nJ (spike rate "
                f"{figures['energy/r']:.2f}, T = {int(figures['energy/T'])}) vs ANN dense bound "
                f"{figures['energy/ann_nJ_per_inference']:.1f} nJ: the SNN spends {abs(saving):.1%} {more} than an "
                f"ANN of its size, counting every operation and memory access one inference executes (float32; int8: "
                f"{figures['energy/executed_int8_nJ']:.1f} vs {figures['energy/ann_int8_nJ_per_inference']:.1f} nJ); "
                f"the paper's convention: saving {figures['energy/paper_saving']:.1%} (docs/energy.md)")
    return (f"energy per inference ({states}): ANN {figures['energy/executed_nJ']:.1f} nJ float32, "
            f"{figures['energy/executed_int8_nJ']:.1f} nJ int8, every operation and memory access one inference "
            f"executes; the paper's convention: {figures['energy/paper_nJ']:.1f} nJ (docs/energy.md)")


def scripted_energy_table(models: Sequence[tuple[str, Any, Callable[[Any], Any]]], episodes: int = ENERGY_EPISODES,
                          seed: int = 0) -> list[EnergyRow]:
    """The energy table of ``models`` (``(name, policy, normalize)``, as
    :func:`sb3_snn.energy_report.load_model_spec` gives them), every one on the observations of the
    same ``episodes`` scripted episodes (seeds ``seed, seed + 1, ...``), flattened for its
    observation mode and normalised by its own statistics.

    :raises ValueError: naming a model whose inputs match no observation mode
    """
    raw = list(_scripted_states(episodes, seed))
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
    parser.add_argument("--episodes", type=int, default=ENERGY_EPISODES,
                        help="scripted episodes of evaluation observations (default: %(default)s, the energy benchmark)")
    parser.add_argument("--seed", type=int, default=ENERGY_SEED, help="seed of the first episode (default: %(default)s)")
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
