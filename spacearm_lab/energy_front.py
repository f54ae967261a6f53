"""The energy-accuracy front: lift rate against the executed energy of one inference, per model and way of running it.

    python examples/energy_front.py snn/0=runs/front/snn_seed0/final_model.zip ann/0=runs/front/ann_seed0/final_model.zip \\
        --out results/energy_front
    python -m spacearm_lab.energy_front --help                              # the same command line

Each model (``group/label=path``; its ``final_vecnormalize.pkl`` beside it) runs the same episodes
of a named condition (``--trials`` x ``--n-envs`` on seeds ``--seed``, ``+1``, ..., deterministic
actions) once per way of running it: each precision of ``--precisions`` (``int8`` is the post-training
quantized copy of :func:`sb3_snn.quantization.quantize_policy`, calibrated as
:mod:`spacearm_lab.quantize` does), with the dense observation and with the send-on-delta coded one
at each ``--thresholds`` (:class:`sb3_snn.delta.DeltaEncoder`, in standard deviations of the
normalised observation); a spiking model also at each ``--steps`` T (float32, dense). An
:class:`~sb3_snn.activity.ActivityRecorder` on the evaluated policy measures the rates on those
episodes, and the policy's ``energy_breakdown`` (:mod:`sb3_snn.energy`, the executed count at the
precision's costs) turns them into nJ per inference.

Writes ``points.csv`` (one row per model and way), ``front.csv`` and ``front.md`` (the mean over the
models of a group, the Pareto-optimal rows marked), ``front.png``, and with spiking and ANN models
both, ``goal.md``: each spiking group's cheapest way within 2 points of the ANN's best lift rate,
against the ANN's cheapest way within the same (:func:`goal_rows`). ``--merge A B ...`` adds the
``points.csv`` of earlier runs (e.g. one process per model, run side by side) to the summary.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from collections import defaultdict
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch as th

from gym_spacearm.conditions import CONDITIONS, TRAINING_CONDITION
from sb3_snn.activity import ActivityRecorder
from sb3_snn.delta import DeltaEncoder
from sb3_snn.energy import PRECISIONS, EnergyCosts
from sb3_snn.quantization import quantize_policy
from spacearm_lab.evaluate import load_checked_model
from spacearm_lab.quantize import calibration_observations, success

#: Thresholds of the delta-coded runs, standard deviations of the normalised observation.
DEFAULT_THRESHOLDS = (0.0, 0.1, 0.3)


@dataclass(frozen=True)
class Way:
    """One way of running a model: number format, input coding (threshold ``None``: dense), T (``None``: as trained)."""

    precision: str = "fp32"
    threshold: float | None = None
    steps: int | None = None

    @property
    def coding(self) -> str:
        return "dense" if self.threshold is None else "delta"


@dataclass(frozen=True)
class Point:
    """One model run one way: its lift rate and the executed energy of one inference (nJ) on those episodes."""

    group: str
    label: str
    policy: str
    T: int
    precision: str
    coding: str
    threshold: float
    episodes: int
    lifted_rate: float
    energy_nJ: float
    compute_nJ: float
    memory_nJ: float
    first_layer_nJ: float
    input_rate: float
    hidden_rate: float


def parse_model(spec: str) -> tuple[str, str, Path]:
    """``group/label=path`` (or ``group=path``) -> (group, label, path), checked."""
    name, sep, path = spec.partition("=")
    if not sep or not name or not path:
        raise ValueError(f"a model is given as group/label=path/to/final_model.zip, got {spec!r}")
    group = name.split("/", 1)[0]
    if not Path(path).is_file():
        raise ValueError(f"model {name!r}: no file {path}")
    return group, name, Path(path)


def _set_steps(policy, steps: int) -> None:
    policy.num_steps = steps
    for encoder in policy.spiking_encoders():
        encoder.num_steps = steps


def run_way(policy, obs_mode: str, stats: Path | None, way: Way, args: argparse.Namespace) -> tuple[dict, object]:
    """Evaluate ``policy`` one ``way`` (already quantized if it is int8); returns the success figures
    and the energy breakdown of one inference measured on those episodes."""
    trained_steps = getattr(policy, "num_steps", None)
    if way.steps is not None:
        _set_steps(policy, way.steps)
    encoders: list[DeltaEncoder] = []

    def delta_coded(predict):
        encoders.append(DeltaEncoder(way.threshold))
        return encoders[-1].wrap(predict)

    try:
        with ActivityRecorder().attach(policy) as recorder:
            rates = success(policy, obs_mode, args, stats, None if way.threshold is None else delta_coded)
            sent_rate = (sum(e.sent for e in encoders) / sum(e.seen for e in encoders)) if encoders else None
            breakdown = policy.energy_breakdown(recorder, EnergyCosts(PRECISIONS[way.precision]), sent_rate)
    finally:
        if way.steps is not None:
            _set_steps(policy, trained_steps)
    return {"episodes": rates["episodes"], "lifted_rate": rates["lifted_rate"]}, breakdown


def _codings(args: argparse.Namespace) -> tuple[float | None, ...]:
    """The input codings a run measures: ``None`` (dense) unless ``--no-dense``, then each threshold."""
    return (*(() if args.no_dense else (None,)), *args.thresholds)


def model_points(group: str, label: str, path: Path, args: argparse.Namespace) -> list[Point]:
    """Every way of ``args`` for one model."""
    stats = path.parent / "final_vecnormalize.pkl"
    stats = stats if stats.is_file() else None
    model, obs_mode = load_checked_model(path, stats)
    kind = model.policy.energy_kind
    trained_steps = getattr(model.policy, "num_steps", 1)
    policies = {"fp32": model.policy}
    if "int8" in args.precisions:
        calibration = calibration_observations(model, obs_mode, args.calibration_episodes, args.calibration_seed,
                                               stats, args.condition)
        policies["int8"] = quantize_policy(model.policy, calibration, bits=8)[0]
    ways = [Way(precision, threshold) for precision in args.precisions for threshold in _codings(args)]
    if kind == "snn":
        ways += [Way("fp32", None, steps) for steps in args.steps if steps != trained_steps]
    points = []
    for way in ways:
        started = time.perf_counter()
        success, breakdown = run_way(policies[way.precision], obs_mode, stats, way, args)
        rates = breakdown.rates
        hidden = rates["spike_rates"] if kind == "snn" else rates["hidden_rates"]
        point = Point(group, label, kind, way.steps or trained_steps if kind == "snn" else 1, way.precision, way.coding,
                      float("nan") if way.threshold is None else way.threshold, success["episodes"],
                      success["lifted_rate"], breakdown.energy_nj, breakdown.compute_nj, breakdown.memory_nj,
                      breakdown.by_layer()["hidden1"], rates["r_in"], float(np.mean(hidden)))
        points.append(point)
        if not args.quiet:
            print(f"{label}: {way.precision} {way.coding}{'' if way.threshold is None else f' {way.threshold:g}'} "
                  f"T={point.T}: lift {point.lifted_rate:.0%}, {point.energy_nJ:.1f} nJ "
                  f"(input rate {point.input_rate:.2f}, hidden {point.hidden_rate:.2f}; "
                  f"{time.perf_counter() - started:.0f} s)", flush=True)
    return points


_KEY = ("group", "policy", "T", "precision", "coding", "threshold")


def _way_key(p: Point) -> tuple:
    """``p``'s values of :data:`_KEY` (a dense point's NaN threshold as ``""``, so that keys compare equal)."""
    return tuple("" if isinstance(v, float) and math.isnan(v) else v for v in (getattr(p, k) for k in _KEY))


def summarize(points: list[Point]) -> list[dict]:
    """The mean (and spread) over a group's models of each way, with ``pareto`` marking the rows no
    other row beats on both lift rate (higher) and energy (lower)."""
    rows: dict[tuple, list[Point]] = defaultdict(list)
    for p in points:
        rows[_way_key(p)].append(p)
    out = []
    for key, members in rows.items():
        lifts = [m.lifted_rate for m in members]
        out.append({**dict(zip(_KEY, key, strict=True)), "models": len(members),
                    "episodes": sum(m.episodes for m in members), "lifted_rate": float(np.mean(lifts)),
                    "lifted_min": float(np.min(lifts)), "lifted_max": float(np.max(lifts)),
                    "energy_nJ": float(np.mean([m.energy_nJ for m in members])),
                    "first_layer_nJ": float(np.mean([m.first_layer_nJ for m in members])),
                    "memory_nJ": float(np.mean([m.memory_nJ for m in members])),
                    "input_rate": float(np.mean([m.input_rate for m in members])),
                    "hidden_rate": float(np.mean([m.hidden_rate for m in members]))})
    for row in out:
        row["pareto"] = not any(o["lifted_rate"] >= row["lifted_rate"] and o["energy_nJ"] <= row["energy_nJ"]
                                and (o["lifted_rate"] > row["lifted_rate"] or o["energy_nJ"] < row["energy_nJ"])
                                for o in out)
    return sorted(out, key=lambda r: r["energy_nJ"])


#: The goal a spiking group is checked against: within this many points of the reference's lift rate ...
GOAL_LIFT_MARGIN = 0.02
#: ... with at least this much less energy per inference.
GOAL_SAVING = 0.5


def _way_text(row: dict) -> str:
    return (f"T={row['T']}, " if row["policy"] == "snn" else "") + (
        "dense" if row["coding"] == "dense" else f"delta {row['threshold']:g}")


def goal_rows(rows: list[dict]) -> list[dict]:
    """For each precision, each spiking group against the ANN reference: the ANN's highest lift rate at
    that precision sets the bar, and the reference is the ANN's cheapest row within
    :data:`GOAL_LIFT_MARGIN` of it (once among its dense rows, once among all its rows, delta-coded
    included). Then the spiking group's cheapest row within :data:`GOAL_LIFT_MARGIN` of the same bar,
    and its saving ``1 - E_SNN / E_ANN``."""
    out = []
    precisions = list(dict.fromkeys(r["precision"] for r in rows))
    snn_groups = list(dict.fromkeys(r["group"] for r in rows if r["policy"] == "snn"))
    for precision in precisions:
        for reference_coding in ("dense", "any"):
            anns = [r for r in rows if r["policy"] == "ann" and r["precision"] == precision
                    and reference_coding in ("any", r["coding"])]
            if not anns:
                continue
            bar = max(r["lifted_rate"] for r in anns) - GOAL_LIFT_MARGIN - 1e-9   # (rates are counts / episodes)
            ann = min((r for r in anns if r["lifted_rate"] >= bar), key=lambda r: r["energy_nJ"])
            for group in snn_groups:
                close = [r for r in rows if r["group"] == group and r["precision"] == precision
                         and r["lifted_rate"] >= bar]
                best = min(close, key=lambda r: r["energy_nJ"]) if close else None
                saving = 1 - best["energy_nJ"] / ann["energy_nJ"] if best else float("nan")
                out.append({"precision": precision, "reference": f"{ann['group']} ({_way_text(ann)})",
                            "reference_input": reference_coding, "bar": bar, "reference_lift": ann["lifted_rate"],
                            "reference_nJ": ann["energy_nJ"], "group": group,
                            "way": _way_text(best) if best else "none over the bar",
                            "lift": best["lifted_rate"] if best else float("nan"),
                            "nJ": best["energy_nJ"] if best else float("nan"), "saving": saving,
                            "met": bool(best) and saving >= GOAL_SAVING})
    return out


def goal_markdown(rows: list[dict]) -> str:
    lines = [f"| precision | ANN ways searched | lift bar (ANN best - {100 * GOAL_LIFT_MARGIN:.0f} points) | "
             "ANN reference: cheapest over the bar | its lift | its nJ | SNN group | SNN's cheapest way over the bar "
             f"| lift | nJ | saving | goal (>= {GOAL_SAVING:.0%}) |",
             "|---|---|---:|---|---:|---:|---|---|---:|---:|---:|---|"]
    for g in goal_rows(rows):
        found = not math.isnan(g["nJ"])
        lines.append(f"| {g['precision']} | {'dense only' if g['reference_input'] == 'dense' else 'all'} | "
                     f"{g['bar']:.1%} | {g['reference']} | "
                     f"{g['reference_lift']:.1%} | {g['reference_nJ']:.1f} | {g['group']} | {g['way']} | "
                     + (f"{g['lift']:.1%} | {g['nJ']:.1f} | {g['saving']:+.1%}" if found else "- | - | -")
                     + f" | {'met' if g['met'] else 'not met'} |")
    return "\n".join(lines) + "\n"


def front_markdown(rows: list[dict]) -> str:
    lines = ["| group | T | precision | input | threshold | models | lift (min-max) | nJ per inference | first layer nJ "
             "| memory nJ | input rate | hidden rate | Pareto |",
             "|---|---:|---|---|---:|---:|---|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        lines.append(f"| {r['group']} | {r['T']} | {r['precision']} | {r['coding']} | {r['threshold']} | {r['models']} | "
                     f"{r['lifted_rate']:.1%} ({r['lifted_min']:.0%}-{r['lifted_max']:.0%}) | {r['energy_nJ']:.1f} | "
                     f"{r['first_layer_nJ']:.1f} | {r['memory_nJ']:.1f} | {r['input_rate']:.3f} | "
                     f"{r['hidden_rate']:.3f} | {'yes' if r['pareto'] else ''} |")
    return "\n".join(lines) + "\n"


def plot_front(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9.0, 4.8))
    groups = sorted({r["group"] for r in rows})
    colors = dict(zip(groups, plt.rcParams["axes.prop_cycle"].by_key()["color"], strict=False))
    markers = {("fp32", "dense"): "o", ("fp32", "delta"): "^", ("int8", "dense"): "s", ("int8", "delta"): "v"}
    for r in rows:
        y, lo, hi = r["lifted_rate"], r["lifted_min"], r["lifted_max"]
        ax.errorbar(r["energy_nJ"], 100 * y, yerr=[[100 * (y - lo)], [100 * (hi - y)]],
                    fmt=markers[(r["precision"], r["coding"])], color=colors[r["group"]], capsize=2, alpha=0.85)
        note = [f"T={r['T']}"] if r["policy"] == "snn" else []
        note += [f"θ={r['threshold']:g}"] if r["coding"] == "delta" else []
        if note:
            ax.annotate(", ".join(note), (r["energy_nJ"], 100 * y), fontsize=6, xytext=(3, 3), textcoords="offset points")
    front = sorted((r for r in rows if r["pareto"]), key=lambda r: r["energy_nJ"])
    ax.step([r["energy_nJ"] for r in front], [100 * r["lifted_rate"] for r in front], where="post", color="0.4",
            lw=1, ls="--", label="Pareto front")
    for group in groups:
        ax.plot([], [], "o", color=colors[group], label=group)
    for (precision, coding), marker in markers.items():
        ax.plot([], [], marker, color="0.3", mfc="none", label=f"{precision}, {coding} input")
    ax.set_xscale("log")
    ax.set_xlabel("executed energy per inference (nJ, log scale)")
    ax.set_ylabel("lift rate (%), mean over seeds (bars: min-max)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))   # outside: no point hidden
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def read_points(folder: Path) -> list[Point]:
    """The points of an earlier run's ``points.csv`` in ``folder``."""
    types = {f: Point.__dataclass_fields__[f].type for f in Point.__dataclass_fields__}
    convert = {"str": str, "int": int, "float": float}
    with open(folder / "points.csv", newline="") as f:
        return [Point(**{k: convert[types[k]](v) for k, v in row.items()}) for row in csv.DictReader(f)]


def check_distinct(points: list[Point]) -> None:
    """Refuse a model measured twice the same way (two merged folders, or a folder merged with a new
    run): the group means would count it twice."""
    seen: set[tuple] = set()
    for p in points:
        key = (p.label, *_way_key(p))
        if key in seen:
            raise ValueError(f"model {p.label} is measured twice the same way ({p.precision} {p.coding}"
                             f"{'' if math.isnan(p.threshold) else f' {p.threshold:g}'} T={p.T}); merge each way once "
                             "(run further thresholds with --no-dense)")
        seen.add(key)


def already_measured(merged: list[Point], args: argparse.Namespace) -> str | None:
    """Why the run asked for would measure a way a merged folder holds (at the trained T), or None.
    Checked before any episode runs."""
    held = {(p.group, p.label, p.precision, p.coding, "" if math.isnan(p.threshold) else p.threshold) for p in merged}
    for group, label, _ in args.parsed_models:
        for precision in args.precisions:
            for threshold in _codings(args):
                coding, value = ("dense", "") if threshold is None else ("delta", threshold)
                if (group, label, precision, coding, value) in held:
                    return (f"model {label} is measured {precision} {coding}"
                            f"{'' if threshold is None else f' {threshold:g}'} in a merged folder already; "
                            "merge each way once (run further thresholds with --no-dense)")
    return None


def write_outputs(points: list[Point], out: Path, args: argparse.Namespace) -> list[dict]:
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "points.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(asdict(points[0])))
        writer.writeheader()
        writer.writerows(asdict(p) for p in points)
    rows = summarize(points)
    with open(out / "front.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (out / "front.md").write_text(front_markdown(rows))
    if any(r["policy"] == "ann" for r in rows) and any(r["policy"] == "snn" for r in rows):
        (out / "goal.md").write_text(goal_markdown(rows))
    protocol = {"command": "python examples/energy_front.py " + " ".join(sys.argv[1:]),
                "models": sorted({p.label for p in points})}
    if args.models:
        protocol.update({"condition": args.condition, "trials": args.trials, "n_envs": args.n_envs, "seed": args.seed,
                         "thresholds": list(args.thresholds), "precisions": list(args.precisions),
                         "steps": list(args.steps), "calibration_episodes": args.calibration_episodes,
                         "calibration_seed": args.calibration_seed})
    merged = {str(folder): folder / "protocol.json" for folder in args.merge}
    protocol["merged"] = {name: json.loads(path.read_text()) if path.is_file() else None for name, path in merged.items()}
    (out / "protocol.json").write_text(json.dumps(protocol, indent=2))
    plot_front(rows, out / "front.png")
    return rows


def _items(text: str) -> list[str]:
    """The comma-separated entries of ``text``, stripped, empty ones dropped."""
    return [v.strip() for v in text.split(",") if v.strip()]


def _floats(text: str) -> tuple[float, ...]:
    values = tuple(float(v) for v in _items(text))
    if any(not (math.isfinite(v) and v >= 0) for v in values):
        raise argparse.ArgumentTypeError(f"thresholds must be finite numbers >= 0, got {text!r}")
    return values


def _ints(text: str) -> tuple[int, ...]:
    try:
        values = tuple(int(v) for v in _items(text))
    except ValueError:
        values = (0,)
    if any(v < 1 for v in values):
        raise argparse.ArgumentTypeError(f"steps must be integers >= 1, got {text!r}")
    return values


def _precisions(text: str) -> tuple[str, ...]:
    values = tuple(_items(text))
    if not values or any(v not in PRECISIONS for v in values):
        raise argparse.ArgumentTypeError(f"precisions must be among {list(PRECISIONS)}, got {text!r}")
    return values


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="*", help="group/label=path/to/final_model.zip (statistics beside it)")
    parser.add_argument("--out", type=Path, required=True, help="folder for points.csv, front.csv, front.md, front.png")
    parser.add_argument("--condition", default=TRAINING_CONDITION, choices=list(CONDITIONS),
                        help="the named condition episodes are drawn from (default: %(default)s)")
    parser.add_argument("--trials", type=int, default=5, help="trials per way (default: %(default)s)")
    parser.add_argument("--n-envs", type=int, default=10, help="envs (episodes) per trial (default: %(default)s)")
    parser.add_argument("--seed", type=int, default=1_000_000, help="seed of the first env (default: %(default)s)")
    parser.add_argument("--thresholds", type=_floats, default=DEFAULT_THRESHOLDS,
                        help="delta-coding thresholds, comma-separated; empty: dense only (default: 0,0.1,0.3)")
    parser.add_argument("--precisions", type=_precisions, default=tuple(PRECISIONS),
                        help="number formats, comma-separated (default: fp32,int8)")
    parser.add_argument("--steps", type=_ints, default=(),
                        help="other T to run a spiking model at (float32, dense), comma-separated (default: none)")
    parser.add_argument("--calibration-episodes", type=int, default=4, help="episodes of int8 calibration observations")
    parser.add_argument("--calibration-seed", type=int, default=2_000_000, help="seed of the first calibration env")
    parser.add_argument("--no-dense", action="store_true",
                        help="skip the dense ways (e.g. a model's further thresholds, merged with its earlier run)")
    parser.add_argument("--merge", type=Path, nargs="+", default=[],
                        help="folders of earlier runs whose points.csv join the summary")
    parser.add_argument("--quiet", action="store_true", help="print nothing but errors")
    args = parser.parse_args(argv)
    if not args.models and not args.merge:
        parser.error("give models (group/label=path) or --merge folders")
    if args.models and args.no_dense and not args.thresholds and not args.steps:
        parser.error("--no-dense with no --thresholds and no --steps leaves no way to run")
    for folder in args.merge:
        if not (folder / "points.csv").is_file():
            parser.error(f"--merge {folder}: no points.csv there")
    for name, low in (("trials", 1), ("n_envs", 1), ("seed", 0), ("calibration_episodes", 1), ("calibration_seed", 0)):
        if getattr(args, name) < low:
            parser.error(f"--{name.replace('_', '-')} must be >= {low}, got {getattr(args, name)}")
    try:
        args.parsed_models = [parse_model(spec) for spec in args.models]
    except ValueError as error:
        parser.error(str(error))
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    th.set_num_threads(1)
    points = [p for folder in args.merge for p in read_points(folder)]
    try:
        check_distinct(points)
    except ValueError as error:
        print(f"energy_front.py: error: {error}", file=sys.stderr)
        return 2
    remeasured = already_measured(points, args)
    if remeasured:
        print(f"energy_front.py: error: {remeasured}", file=sys.stderr)
        return 2
    for group, label, path in args.parsed_models:
        points += model_points(group, label, path, args)
    check_distinct(points)
    rows = write_outputs(points, args.out, args)
    if not args.quiet:
        print(front_markdown(rows))
        goal = args.out / "goal.md"
        if goal.is_file():
            print(goal.read_text())
        print(f"wrote {args.out}/points.csv, front.csv, front.md, front.png{', goal.md' if goal.is_file() else ''}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
