"""What the recipe owes to what: its demonstrations and its curriculum, each on or off.

Four cells, each the study's run (:func:`spacearm_lab.study.run_one`: train, then evaluate in
every named condition and once with sampled actions) of one model over the same seeds:

* ``recipe``: the demonstrations (a warm start from the scripted expert's episodes and the
  regulariser that keeps them in the loss) and the three-stage curriculum;
* ``no_curriculum``: the demonstrations, the full task from the first step;
* ``no_demonstrations``: the curriculum, PPO from a random policy;
* ``ppo_alone``: neither.

The budget is the same for every cell and large enough to give PPO alone a chance: 3M env steps by
default, three times the main job's. The runs go seed by seed (every cell's seed 0, then seed 1,
...), so an ablation stopped early is balanced; the same command continues it (a finished run is
reported, not trained again; a run cut short continues from its newest checkpoint), on this machine
or, with ``--address``, as Ray tasks (:mod:`spacearm_lab.ray_engine`).

Written to ``--out`` (``runs/ablation``): one study folder per cell (``<cell>/<model>_seed<k>/``, its
``runs.csv``), and ``ablation.json`` / ``ablation.md`` (per cell the lift rate's mean and IQM with
95 % intervals, deterministic and sampled actions, the curriculum stage reached and the time to
80 %; and ``P(recipe > cell)`` for each other cell, judged as one family of claims at coverage
``1 - 0.05 / 3``, :mod:`spacearm_lab.stats`), ``learning_curves.png`` (the training-time lift
rate per cell) and ``eval_curves.png`` (the lift rate of the deterministic evaluations during training).

    python examples/ablation.py                                        # snn_multimodal, seeds 0-2, 3M steps
    python examples/ablation.py --tuned results/tuning/tuned.yml --address local   # the tuned recipe, on Ray
    python examples/ablation.py --seeds 0 --total-timesteps 20000 --trials 1 --out runs/ablation_look  # a quick look
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

from spacearm_lab import recipe, study
from spacearm_lab import stats as study_stats

#: The cells: name -> the study's switches that make it.
CELLS: dict[str, list[str]] = {
    "recipe": [],
    "no_curriculum": ["--no-curriculum"],
    "no_demonstrations": ["--demo-episodes", "0"],
    "ppo_alone": ["--demo-episodes", "0", "--no-curriculum"],
}
#: The cell every other is compared with.
BASELINE = "recipe"
#: Env steps per run: three times the main job's 1M, the same in every cell.
DEFAULT_BUDGET = 3_000_000
#: The rate the cells are compared on: the training condition, deterministic actions (the primary
#: protocol), and the same with sampled actions beside it.
LIFT = f"{study.TRAIN_CONDITION}/lifted_rate"
LIFT_SAMPLED = f"{study.STOCHASTIC_EVALUATION}/lifted_rate"


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="snn_multimodal",
                        help=f"the model of every cell, one of {[f'{p}_{o}' for p, o in recipe.MODELS]}")
    parser.add_argument("--cells", nargs="+", default=list(CELLS), help=f"which cells, among {list(CELLS)}")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="training seeds (default: 0 1 2)")
    parser.add_argument("--total-timesteps", type=int, default=DEFAULT_BUDGET,
                        help="env steps per run, every cell (default: %(default)s)")
    parser.add_argument("--out", type=Path, default=Path("runs/ablation"), help="output directory")
    parser.add_argument("--report-only", action="store_true", help="train nothing: the report of the runs finished")
    parser.add_argument("--export", type=Path, metavar="DIR",
                        help="copy the reported ablation (each cell's runs.csv and what it names, the report and "
                             "its figures) into DIR, without TensorBoard files or checkpoints; trains nothing")
    parser.add_argument("--reps", type=int, default=study_stats.BOOTSTRAP_REPS, help="bootstrap replications")
    for flag, default, text in (("--trials", 10, "evaluation trials K per condition"),
                                ("--eval-envs", 10, "evaluation envs per trial N"),
                                ("--workers", 0, "with --address: runs at once (0: the Ray cluster's CPUs)"),
                                ("--timeout", 0, "seconds after which no run starts; the runs in flight finish")):
        parser.add_argument(flag, type=int, default=default, help=f"{text} (default: %(default)s)")
    parser.add_argument("--hyperparams", type=Path, default=recipe.HYPERPARAMS, help="PPO hyperparameters YAML")
    parser.add_argument("--tuned", type=Path, metavar="TUNED_YML",
                        help="the model's tuned configuration (tuned.yml of examples/tune.py) instead of --hyperparams'")
    parser.add_argument("--address", help="run the runs as Ray tasks: 'local' starts a Ray on this machine, "
                                          "'auto' or an address joins a cluster (default: in this process)")
    args = parser.parse_args(argv)
    unknown = [c for c in args.cells if c not in CELLS]
    if unknown or not args.cells or len(set(args.cells)) != len(args.cells):
        parser.error(f"--cells must be distinct names among {list(CELLS)}, got {args.cells}")
    args.cell_args = {}
    for cell in args.cells:   # each cell's study arguments, checked by the study's own parser
        try:
            args.cell_args[cell] = study.parse_args(cell_argv(args, cell))
        except SystemExit:
            parser.error(f"the arguments of cell {cell!r} were refused (above)")
    return args


def cell_argv(args: argparse.Namespace, cell: str) -> list[str]:
    """The study command line of ``cell``: its model and seeds, the shared budget and evaluation, its switches."""
    seeds = [str(s) for s in args.seeds]
    return ["--models", args.model, "--seeds", *seeds, "--unimodal-seeds", *seeds,
            "--total-timesteps", str(args.total_timesteps), "--trials", str(args.trials),
            "--eval-envs", str(args.eval_envs), "--hyperparams", str(args.hyperparams),
            *(["--tuned", str(args.tuned)] if args.tuned else []),
            *(["--address", args.address] if args.address else []), "--workers", str(args.workers),
            "--timeout", str(args.timeout), "--reps", str(args.reps), "--out", str(args.out / cell), *CELLS[cell]]


def planned_jobs(args: argparse.Namespace) -> list[study.Job]:
    """Every cell's runs, seed by seed (every cell's seed 0 first)."""
    return [(args.cell_args[cell], run, f"{cell}: ") for seed in args.seeds for cell in args.cells
            for run in study.planned_runs(args.cell_args[cell]) if run[2] == seed]


def _finished(job: study.Job) -> bool:
    cell_args, (policy, obs_mode, seed), _ = job
    return study.finished(cell_args.out / f"{policy}_{obs_mode}_seed{seed}")


#: The ablation's own files beside its cells' folders.
ABLATION_FILES = ("ablation.json", "ablation.md", "learning_curves.png", "eval_curves.png")


def export(out: Path, target: Path) -> int:
    """Copy the reported ablation in ``out`` into ``target``: each cell as :func:`spacearm_lab.study.export`
    copies a study, and the report's files. The number of runs copied."""
    import shutil

    if not (out / "ablation.json").is_file():
        raise SystemExit(f"--export: no ablation.json in {out}: run the ablation (or --report-only) first")
    copied = sum(study.export(out / cell, target / cell) for cell in CELLS if (out / cell / "runs.csv").is_file())
    for name in ABLATION_FILES:
        if (out / name).is_file():
            shutil.copyfile(out / name, target / name)
    return copied


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.export is not None:
        print(f"exported {export(args.out, args.export)} runs of {args.out} to {args.export}")
        return 0
    jobs = planned_jobs(args)
    if not args.report_only:
        to_run = [job for job in jobs if not _finished(job)]
        first = args.cell_args[args.cells[0]]     # the shared settings: address, workers, timeout
        (study.train_on_ray if args.address else study.train_here)(first, to_run)
    rows = {cell: [study.run_one(args.cell_args[cell], *job[1]) for job in jobs if job[0] is args.cell_args[cell]
                   and _finished(job)] for cell in args.cells}
    if not any(rows.values()):
        print(f"no finished run in {args.out}: nothing to report")
        return 0
    for cell, cell_rows in rows.items():
        if cell_rows:
            _write_rows(cell_rows, args.out / cell / "runs.csv")
    report = analyze(rows, args.reps)
    markdown = to_markdown(report, args)
    (args.out / "ablation.json").write_text(json.dumps(report, indent=2))
    (args.out / "ablation.md").write_text(markdown)
    # every run's curves read once: the training-time lift rate and the evaluations' beside it
    run_curves = {cell: [study.run_curves(Path(r["run_dir"])) for r in cell_rows] for cell, cell_rows in rows.items()
                  if cell_rows}
    empty = (np.zeros(0, dtype=np.int64), np.zeros(0))
    study_stats.plot_learning_curves({cell: [c.get(study.CURVE_TAG, empty) for c in runs]
                                      for cell, runs in run_curves.items()}, args.out / "learning_curves.png")
    evaluated = {cell: [c.get(study.EVAL_CURVE_TAG, empty) for c in runs] for cell, runs in run_curves.items()
                 if any(study.EVAL_CURVE_TAG in c for c in runs)}
    if evaluated:
        study_stats.plot_learning_curves(evaluated, args.out / "eval_curves.png",
                                         ylabel="lift rate, deterministic evaluations during training")
    print(markdown)
    return 0


def _write_rows(rows: list[dict], path: Path) -> None:
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(dict.fromkeys(k for r in rows for k in r)), restval="")
        writer.writeheader()
        writer.writerows(rows)


def analyze(rows: dict[str, list[dict]], reps: int = study_stats.BOOTSTRAP_REPS) -> dict:
    """Per cell the lift rates with intervals, and ``P(recipe > cell)`` of each other cell as a family.

    :param rows: cell -> its finished runs' rows (:func:`spacearm_lab.study.run_one`)
    """
    cells = {}
    for cell, cell_rows in rows.items():
        entry = {"runs": len(cell_rows),
                 "final_stage": [int(r["final_stage"]) for r in cell_rows],
                 "time_to_80": [float(r["time_to_80"]) for r in cell_rows]}
        for key, label in ((LIFT, "lift"), (LIFT_SAMPLED, "lift_sampled")):
            scores = [float(r[key]) for r in cell_rows]
            entry[label] = scores
            if len(scores) >= 2:
                entry[f"{label}_estimates"] = study_stats.interval_estimates({cell: scores}, reps)[cell]
        cells[cell] = entry
    compared = [c for c in rows if c != BASELINE and len(rows[c]) >= 2 and len(rows.get(BASELINE, [])) >= 2]
    confidence = study_stats.family_confidence(max(len(compared), 1))
    comparisons = []
    for cell in compared:
        result = study_stats.probability_of_improvement(cells[BASELINE]["lift"], cells[cell]["lift"], reps, confidence)
        comparisons.append({"claim": f"{BASELINE} beats {cell}", "p": result["p"], "ci": result["ci"],
                            "ci_family": result["ci_family"], "confidence_family": confidence,
                            "verdict": study_stats.verdict(result["ci_family"], 0.5),
                            "verdict_95": study_stats.verdict(result["ci"], 0.5)})
    return {"reps": reps, "cells": cells, "comparisons": comparisons}


def _interval(entry: dict, label: str, key: str) -> str:
    estimates = entry.get(f"{label}_estimates")
    if not estimates:
        return ", ".join(f"{v:.0%}" for v in entry[label]) or "-"
    low, high = estimates[f"{key}_ci"]
    return f"{estimates[key]:.0%} [{low:.0%}, {high:.0%}]"


def to_markdown(report: dict, args: argparse.Namespace) -> str:
    """``ablation.md``: the per-cell table and the comparisons, as snippet sections ``cells``, ``comparisons``."""
    lines = [f"# Ablation of the recipe: {args.model}, {args.total_timesteps:,} env steps per run", "",
             "<!-- --8<-- [start:cells] -->",
             f"| cell | runs | lift mean [95 % CI] (`{study.TRAIN_CONDITION}`, deterministic) | lift IQM [95 % CI] | "
             "lift mean, sampled actions | curriculum stage reached | runs reaching 80 % (median env steps) |",
             "|---|---|---|---|---|---|---|"]
    for cell, entry in report["cells"].items():
        reached = [t for t in entry["time_to_80"] if not np.isnan(t)]
        when = f"{len(reached)} of {entry['runs']}" + (f" ({np.median(reached):,.0f})" if reached else "")
        lines.append(f"| {cell} | {entry['runs']} | {_interval(entry, 'lift', 'mean')} | {_interval(entry, 'lift', 'iqm')} "
                     f"| {_interval(entry, 'lift_sampled', 'mean')} | {', '.join(map(str, entry['final_stage']))} | {when} |")
    lines += ["<!-- --8<-- [end:cells] -->", "", "<!-- --8<-- [start:comparisons] -->"]
    if report["comparisons"]:
        coverage = f"{report['comparisons'][0]['confidence_family']:.2%}"
        lines += [f"The family: {len(report['comparisons'])} comparisons with the recipe, each judged from its "
                  f"interval at {coverage} (Bonferroni); the 95 % interval beside it.", "",
                  f"| claim | P(X > Y) [95 % CI] | [{coverage} CI] | verdict | alone at 95 % |", "|---|---|---|---|---|"]
        for c in report["comparisons"]:
            lines.append(f"| {c['claim']} | {c['p']:.2f} [{c['ci'][0]:.2f}, {c['ci'][1]:.2f}] | "
                         f"[{c['ci_family'][0]:.2f}, {c['ci_family'][1]:.2f}] | {c['verdict']} | {c['verdict_95']} |")
    else:
        lines.append("No comparison yet: each needs at least 2 finished runs of the recipe and of the cell.")
    lines.append("<!-- --8<-- [end:comparisons] -->")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
