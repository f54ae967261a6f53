"""How each of the paper's claims depends on the configuration each model was tuned to.

The study trains every model with its chosen configuration (rank 1 of the tuner's ``tuned.yml``);
the same study run on each model's second or third best configuration (``study.py --tuned-rank 2``,
``3``, each into its own folder) says whether a verdict belongs to the models or to the one
configuration that won each sweep. This module reads those study folders together:

* each run's configuration is read from the run itself (the hyperparameters and training fields its
  ``run.json`` identity records) and matched to its rank in ``tuned.yml``; a run that matches no
  rank is refused, so a folder of the wrong sweep or of the untuned recipe cannot slip in;
* a claim "X beats Y" is judged with X's runs of rank ``i`` against Y's runs of rank ``j`` for
  every pair of ranks with at least 2 runs each (``i = j = 1``: the study's own verdict), and "the
  SNN's advantage grows" with all four models at one rank;
* every verdict is read at the coverage the study judges its claims at (its family of ``m`` claims,
  Bonferroni: :func:`spacearm_lab.stats.family_confidence`, ``m`` from the rank-1 study's
  ``stats.json``), so a verdict here is as strict as the study's own. These cells check the
  study's verdicts; they are not further claims.

    python examples/sensitivity.py runs/study_tuned runs/study_tuned_rank2 runs/study_tuned_rank3 \\
        --tuned results/tuning/tuned.yml --out runs/sensitivity
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path
from typing import Any, Mapping, Sequence

from gym_spacearm.conditions import TRAINING_CONDITION
from spacearm_lab import stats
from spacearm_lab.tuning import load_tuned

#: The score columns of ``runs.csv`` each claim is judged on.
METRICS = ("grasped_rate", "lifted_rate")


def _same(a: Any, b: Any) -> bool:
    """Equal mappings, sequences and values, floats to 1e-12 relative (a YAML or JSON round trip)."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) or isinstance(b, float):
        return isinstance(a, (int, float)) and isinstance(b, (int, float)) and math.isclose(a, b, rel_tol=1e-12)
    return a == b


def configuration_rank(run_dir: Path, model: str, tuned: Mapping[str, Any]) -> int:
    """The rank (1: the chosen) of the ``tuned.yml`` configuration of ``model`` that the run in
    ``run_dir`` trained with, read from its ``run.json`` identity.

    :raises ValueError: naming the run, when it has no ``run.json`` or matches none of ``model``'s ranks
    """
    path = Path(run_dir) / "run.json"
    try:
        identity = json.loads(path.read_text())["identity"]
    except (OSError, ValueError, KeyError) as error:
        raise ValueError(f"{path}: not a run's run.json ({error})") from None
    if model not in tuned:
        raise ValueError(f"{run_dir}: tuned.yml has no configuration of {model} (it has {sorted(tuned)})")
    ranked = tuned[model].get("top") or [tuned[model]]
    block = identity.get("hyperparams", {}).get(identity.get("policy"), {})
    for rank, configuration in enumerate(ranked, start=1):
        if _same(block, configuration["hyperparams"]) and all(
                _same(identity.get(field), value) for field, value in configuration["train"].items()):
            return rank
    trials = ", ".join(f"rank {k} (trial {c.get('trial', '?')})" for k, c in enumerate(ranked, start=1))
    raise ValueError(f"{run_dir}: its hyperparameters are none of {model}'s tuned configurations ({trials}): "
                     "a run of another sweep, or of the untuned recipe")


def read_study(folder: Path) -> list[dict[str, str]]:
    """A study folder's ``runs.csv`` rows.

    :raises ValueError: naming the folder, when it has no ``runs.csv``
    """
    path = Path(folder) / "runs.csv"
    if not path.is_file():
        raise ValueError(f"{folder}: no runs.csv (run study.py, or study.py --report-only, into it first)")
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def group_by_rank(studies: Sequence[Path], tuned: Mapping[str, Any]) -> dict[str, dict[int, list[dict]]]:
    """model -> rank -> the runs' rows, from every study folder, each run's rank read from the run.

    :raises ValueError: when a (model, rank, seed) is in two folders
    """
    groups: dict[str, dict[int, list[dict]]] = {}
    seen: dict[tuple[str, int, str], Path] = {}
    for folder in studies:
        for row in read_study(folder):
            model = row["model"]
            rank = configuration_rank(Path(row["run_dir"]), model, tuned)
            key = (model, rank, row["seed"])
            if key in seen:
                raise ValueError(f"{model} seed {row['seed']} of rank {rank} is in both {seen[key]} and {folder}")
            seen[key] = Path(folder)
            groups.setdefault(model, {}).setdefault(rank, []).append(row)
    return groups


def judge(groups: Mapping[str, Mapping[int, Sequence[Mapping[str, str]]]], family: int,
          condition: str = TRAINING_CONDITION, reps: int = stats.BOOTSTRAP_REPS) -> list[dict]:
    """Every claim of :data:`spacearm_lab.stats.CLAIMS` on each metric, under every combination of
    ranks studied: one dict per cell with the ``ranks`` (model -> rank), its statistic, its 95 %
    interval ``ci``, its interval at the family's coverage ``ci_family`` and the ``verdict`` read from it.

    :param family: ``m``, the claims the study judges together (the rank-1 study's ``stats.json``)
    """
    confidence = stats.family_confidence(family)
    cells = []
    for name, kind, models in stats.CLAIMS:
        for metric in METRICS:
            column = f"{condition}/{metric}"
            scores = {m: {r: stats.scores_by_model(rows, column).get(m, []) for r, rows in groups.get(m, {}).items()}
                      for m in models}
            scores = {m: {r: s for r, s in by_rank.items() if len(s) >= 2} for m, by_rank in scores.items()}
            if kind == "improves":
                x, y = models
                combos = [{x: i, y: j} for i in sorted(scores[x]) for j in sorted(scores[y])]
            else:
                combos = [{m: r for m in models} for r in sorted(set.intersection(*(set(scores[m]) for m in models)))]
            for ranks in combos:
                runs = [scores[m][ranks[m]] for m in models]
                if kind == "improves":
                    result = stats.probability_of_improvement(*runs, reps=reps, confidence=confidence)
                    value, null, statistic = result["p"], 0.5, "P(X > Y)"
                else:
                    result = stats.advantage_growth(*runs, reps=reps, confidence=confidence)
                    value, null, statistic = result["value"], 0.0, "difference of SNN - ANN mean gaps"
                counts = {m: len(s) for m, s in zip(models, runs, strict=True)}
                cells.append({"claim": name, "metric": metric, "ranks": ranks, "runs": counts,
                              "statistic": statistic, "value": value, "ci": result["ci"],
                              "ci_family": result["ci_family"], "confidence_family": confidence,
                              "verdict": stats.verdict(result["ci_family"], null)})
    return cells


def _cell_ranks(cell: Mapping[str, Any]) -> str:
    return " vs ".join(f"{m} {r}" for m, r in cell["ranks"].items())


def to_markdown(cells: Sequence[Mapping[str, Any]], family: int) -> str:
    """The cells as one table per claim and metric, with how many of its cells agree with rank 1's verdict."""
    lines = ["# The claims' verdicts under each model's top configurations", "",
             f"Every verdict at the study's family coverage ({family} claims, Bonferroni: "
             f"{stats.family_confidence(family):.2%} intervals); ranks are each model's configurations in tuned.yml "
             "(1: the chosen).", ""]
    keys = list(dict.fromkeys((c["claim"], c["metric"]) for c in cells))
    for claim, metric in keys:
        own = [c for c in cells if (c["claim"], c["metric"]) == (claim, metric)]
        primary = next((c for c in own if set(c["ranks"].values()) == {1}), None)
        agree = sum(c["verdict"] == primary["verdict"] for c in own) if primary else None
        lines += [f"## {claim}: {metric.removesuffix('_rate')}", ""]
        if primary is not None:
            lines += [f"The study's verdict (rank 1 of every model): **{primary['verdict']}**; "
                      f"{agree} of {len(own)} combinations give it.", ""]
        lines += ["| ranks | runs | estimate | 95 % interval | family interval | verdict |", "|---|---|---|---|---|---|"]
        for c in own:
            lines.append(f"| {_cell_ranks(c)} | {', '.join(str(n) for n in c['runs'].values())} | {c['value']:.3f} | "
                         f"[{c['ci'][0]:.3f}, {c['ci'][1]:.3f}] | [{c['ci_family'][0]:.3f}, {c['ci_family'][1]:.3f}] | "
                         f"{c['verdict']} |")
        lines.append("")
    return "\n".join(lines)


def study_family(folder: Path) -> int:
    """``m`` of the study in ``folder`` (its ``stats.json``'s ``family``).

    :raises ValueError: naming the folder, when it has no such statistics
    """
    path = Path(folder) / "stats.json"
    try:
        family = int(json.loads(path.read_text())["family"])
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise ValueError(f"{path}: no study statistics with its family size ({error})") from None
    if family < 1:
        raise ValueError(f"{path}: family must be >= 1, got {family}")
    return family


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description="The paper's claims judged under each model's top tuned configurations (study folders of "
                    "study.py --tuned, --tuned-rank 1, 2, 3).")
    parser.add_argument("studies", type=Path, nargs="+",
                        help="study folders (each with runs.csv); the first is the study of rank 1, whose "
                             "stats.json gives the family of claims")
    parser.add_argument("--tuned", type=Path, required=True, help="the sweep's tuned.yml the studies trained from")
    parser.add_argument("--out", type=Path, default=Path("runs/sensitivity"), help="where sensitivity.md / .json go")
    parser.add_argument("--reps", type=int, default=stats.BOOTSTRAP_REPS, help="bootstrap replications")
    args = parser.parse_args(argv)
    if args.reps < 1:
        parser.error(f"--reps must be >= 1, got {args.reps}")
    try:
        tuned = load_tuned(args.tuned)
        family = study_family(args.studies[0])
        groups = group_by_rank(args.studies, tuned)
    except ValueError as error:
        parser.error(str(error))
    cells = judge(groups, family, reps=args.reps)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "sensitivity.json").write_text(json.dumps({"family": family, "cells": cells}, indent=2))
    markdown = to_markdown(cells, family)
    (args.out / "sensitivity.md").write_text(markdown)
    print(markdown)
    return 0


if __name__ == "__main__":
    sys.exit(main())
