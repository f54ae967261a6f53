"""The study's statistics: interval estimates over seeds, probabilities of improvement, the paper's claims.

The methodology of Agarwal et al. (2021), "Deep Reinforcement Learning at the Edge of the
Statistical Precipice", through the ``rliable`` package (``pip install -e ".[study]"``): per
model the mean and the interquartile mean (IQM) of a per-run score with 95 % percentile-bootstrap
confidence intervals over runs, and the probability of improvement ``P(X > Y)`` (the Mann-Whitney
statistic over pairs of runs) with its bootstrap interval. The resampling is rliable's stratified
bootstrap; the IQM and ``P(X > Y)`` it bootstraps are rliable's formulas in numpy (:func:`iqm`,
:func:`pairwise_improvement`, tested equal to its own) without scipy's per-call overhead: with
rliable's own metrics the study's statistics took about 6 min on 2 cores (18 runs), with these about
a minute (30 runs; ``time python examples/study_stats.py <copy of the study folder>``). A per-run
score is one trained model's success rate over its evaluation episodes (100 unseen-seed episodes
per variant in the study).

On top of rliable's estimators, for the paper's claims (:data:`CLAIMS`):

* a claim "X beats Y" is **reproduced** when the 95 % interval of ``P(X > Y)`` lies above 0.5,
  **refuted** when it lies below 0.5 (Y beats X), and **cannot tell** otherwise;
* "the SNN's advantage grows with unimodal input" compares the mean differences
  ``(SNN - ANN)_unimodal - (SNN - ANN)_multimodal`` with a stratified bootstrap interval (each
  model's runs resampled on their own), and is judged the same way against 0;
* the energy saving ``1 - E_SNN / E_ANN`` of the model means, under each convention the rows
  record (an ``energy/<convention>_nJ`` column; :func:`sb3_snn.energy.inference_figures` names
  them), with a stratified bootstrap interval.

**The correction for multiple claims.** The study judges a family of ``m`` claims at once (the
rows of :func:`judge_claims` that were run and those of :func:`energy_claims`). Each verdict is
read from its interval at coverage ``1 - FAMILY_ERROR / m`` (Bonferroni): the chance that *any*
verdict of the family is wrong is then at most :data:`FAMILY_ERROR` (5 %), whatever the
dependence between the claims, where ``m`` intervals at 95 % each would let about ``m / 20`` of
them be wrong by chance. The 95 % interval of each claim is reported beside it, with the verdict it
alone would give.

Learning curves: each run's training-time success (``outcome/<flag>``, the rolling rate over the
last 100 finished training episodes, stochastic policy) on a common grid of env steps, the IQM
across runs with a 95 % bootstrap band per grid point; the time to 80 % is the first logged env
step at which a run's rolling lift rate reached 0.8 over a full window (``study.py`` counts from the
step by which at least 100 episodes have surely finished, 41,600 env steps at 8 envs of 400-step
episodes; before it the rate is over fewer episodes and a lucky start would count).

    python examples/study_stats.py runs/study          # recompute stats.json / stats.md / curves from runs.csv
                                                       # and curves.csv (spacearm_lab.study.stats_main)
"""

from __future__ import annotations

import contextlib
import json
import math
import warnings
from collections import Counter
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

#: Bootstrap replications of every interval (rliable's default is 50,000; 20,000 keeps the
#: percentile bounds stable to about 0.005 for these sample sizes and the analysis under a minute).
BOOTSTRAP_REPS = 20_000
#: Coverage of every interval of a single estimate (a model's mean or IQM, one claim taken alone).
CONFIDENCE = 0.95
#: The family-wise error rate of the claims' verdicts: the chance that any verdict of the family is
#: wrong is at most this (Bonferroni: each claim of ``m`` judged at coverage ``1 - FAMILY_ERROR / m``).
FAMILY_ERROR = 0.05
#: Seed of the bootstrap's random state (the figures are reproducible).
BOOTSTRAP_SEED = 0
#: Training-time success rate whose first crossing is the "time to" figure.
TIME_TO_THRESHOLD = 0.8
#: Grid points of the learning curves.
CURVE_POINTS = 50
#: The paper's claims, each a comparison of scores: (name, kind, arguments).
CLAIMS = (
    ("SNN beats ANN in grasp and lift (multimodal)", "improves", ("snn_multimodal", "ann_multimodal")),
    ("SNN beats ANN in grasp and lift (unimodal)", "improves", ("snn_unimodal", "ann_unimodal")),
    ("The SNN's advantage grows with unimodal input", "grows", ("snn_unimodal", "ann_unimodal",
                                                               "snn_multimodal", "ann_multimodal")),
    ("Multimodal beats unimodal (SNN)", "improves", ("snn_multimodal", "snn_unimodal")),
    ("Multimodal beats unimodal (ANN)", "improves", ("ann_multimodal", "ann_unimodal")),
)
#: The paper's printed energy saving (its Table 1).
PAPER_SAVING = 0.6569


def _rliable():
    try:
        from rliable import library
    except ImportError as error:  # pragma: no cover - the study extra is part of dev
        raise ImportError("the study's statistics need rliable: pip install -e \".[study]\"") from error
    return library


@contextlib.contextmanager
def _seeded_global_numpy(seed: int):
    """Seed numpy's global random state for the block and restore the caller's state afterwards."""
    state = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(state)


def family_confidence(claims: int) -> float:
    """The coverage of each claim's interval in a family of ``claims`` (Bonferroni: ``1 - FAMILY_ERROR / m``).

    :raises ValueError: for fewer than one claim
    """
    if claims < 1:
        raise ValueError(f"claims must be >= 1, got {claims}")
    return 1.0 - FAMILY_ERROR / claims


def _bootstrap(data: Mapping[str, object], func: Callable[..., np.ndarray], reps: int,
               confidence: float = CONFIDENCE):
    """
    rliable's stratified-bootstrap ``(point, interval)`` estimates with this module's seed, at
    ``confidence`` (:data:`CONFIDENCE` unless given).

    rliable 1.2's ``StratifiedBootstrap.update_indices`` draws its resamples with ``np.random.choice``,
    numpy's global state, whatever ``random_state`` it is given: the global state is seeded with
    ``BOOTSTRAP_SEED`` for the call (and restored after it), so an interval depends on its data alone,
    not on what the process drew before.
    """
    library = _rliable()
    with warnings.catch_warnings(), _seeded_global_numpy(BOOTSTRAP_SEED):
        # arch, under rliable, deprecates the RandomState rliable passes it
        warnings.filterwarnings("ignore", message="random_state is deprecated", category=FutureWarning)
        return library.get_interval_estimates(data, func, reps=reps, confidence_interval_size=confidence,
                                              random_state=np.random.RandomState(BOOTSTRAP_SEED))


def _as_runs(scores: Sequence[float], name: str) -> np.ndarray:
    values = np.asarray(scores, dtype=float).reshape(-1, 1)
    if len(values) < 2 or not np.all(np.isfinite(values)):
        raise ValueError(f"{name}: need at least 2 finite per-run scores, got {list(values.ravel())}")
    return values


def iqm(scores: np.ndarray, axis: int | None = None) -> np.ndarray:
    """
    The interquartile mean: the mean of the middle half of the scores (25 % cut from each end).

    rliable's ``metrics.aggregate_iqm`` (scipy's ``trim_mean(scores, 0.25)``) in plain numpy, so
    that the bootstrap, which calls it once per replication, does not pay scipy's per-call overhead.

    :param scores: any shape; ``axis=None`` takes all entries (runs x tasks), an int that axis only
    """
    values = np.sort(np.asarray(scores, dtype=float), axis=axis)
    if axis is None:
        values, axis = values.ravel(), 0
    cut = int(0.25 * values.shape[axis])
    return np.take(values, np.arange(cut, values.shape[axis] - cut), axis=axis).mean(axis=axis)


def pairwise_improvement(x: np.ndarray, y: np.ndarray) -> float:
    """``P(X > Y) + P(X = Y) / 2`` over all pairs of one run of X and one of Y (one task, ``(runs, 1)``
    arrays): the Mann-Whitney statistic over ``runs_x * runs_y``, rliable's ``probability_of_improvement``."""
    a, b = np.asarray(x, dtype=float).ravel()[:, None], np.asarray(y, dtype=float).ravel()[None, :]
    return float(np.mean((a > b) + 0.5 * (a == b)))


def interval_estimates(scores: Mapping[str, Sequence[float]], reps: int = BOOTSTRAP_REPS) -> dict[str, dict]:
    """
    Per model: ``mean`` and ``iqm`` of its per-run scores, each with a 95 % bootstrap interval.

    :param scores: model name -> one score per run (>= 2 runs)
    :return: model -> ``{"runs", "mean", "mean_ci", "iqm", "iqm_ci"}`` (intervals as ``[low, high]``)
    """
    data = {name: _as_runs(values, name) for name, values in scores.items()}
    aggregate = lambda x: np.array([x.mean(), iqm(x)])  # noqa: E731
    points, intervals = _bootstrap(data, aggregate, reps)
    return {name: {"runs": len(data[name]), "mean": float(points[name][0]), "mean_ci": intervals[name][:, 0].tolist(),
                   "iqm": float(points[name][1]), "iqm_ci": intervals[name][:, 1].tolist()} for name in data}


def probability_of_improvement(x: Sequence[float], y: Sequence[float], reps: int = BOOTSTRAP_REPS,
                               confidence: float | None = None) -> dict:
    """``P(X > Y)`` over pairs of runs (ties count half) with its 95 % bootstrap interval ``ci`` and,
    with a ``confidence`` (a claim's coverage in its family, :func:`family_confidence`), its interval
    at that coverage ``ci_family`` from the same replications."""
    data = {"x,y": (_as_runs(x, "x"), _as_runs(y, "y"))}
    point, interval = _bootstrap(data, pairwise_improvement, reps)
    out = {"p": float(point["x,y"]), "ci": np.asarray(interval["x,y"]).ravel().tolist()}
    if confidence is not None:
        out["ci_family"] = np.asarray(_bootstrap(data, pairwise_improvement, reps, confidence)[1]["x,y"]).ravel().tolist()
    return out


def stratified_bootstrap(groups: Sequence[Sequence[float]], statistic: Callable[..., float],
                         reps: int = BOOTSTRAP_REPS, confidence: float | None = None) -> dict:
    """
    A statistic of several groups of runs and its 95 % percentile interval ``ci``, each group
    resampled with replacement on its own (rliable's stratified bootstrap, for statistics it has no
    function for); with a ``confidence``, the interval at that coverage ``ci_family`` as well.
    """
    arrays = [_as_runs(g, f"group {k}").ravel() for k, g in enumerate(groups)]
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    draws = np.empty(reps)
    for r in range(reps):
        draws[r] = statistic(*(a[rng.integers(0, len(a), len(a))] for a in arrays))
    low, high = np.percentile(draws, [50 * (1 - CONFIDENCE), 50 * (1 + CONFIDENCE)])
    out = {"value": float(statistic(*arrays)), "ci": [float(low), float(high)]}
    if confidence is not None:
        out["ci_family"] = np.percentile(draws, [50 * (1 - confidence), 50 * (1 + confidence)]).tolist()
    return out


def verdict(ci: Sequence[float], null: float) -> str:
    """``"reproduced"`` if the interval lies above ``null``, ``"refuted"`` if below, else ``"cannot tell"``."""
    low, high = ci
    return "reproduced" if low > null else "refuted" if high < null else "cannot tell"


def advantage_growth(snn_uni, ann_uni, snn_multi, ann_multi, reps: int = BOOTSTRAP_REPS,
                     confidence: float | None = None) -> dict:
    """``(mean SNN - mean ANN)_unimodal - (mean SNN - mean ANN)_multimodal`` with its interval
    (:func:`stratified_bootstrap`)."""
    return stratified_bootstrap((snn_uni, ann_uni, snn_multi, ann_multi),
                                lambda a, b, c, d: (a.mean() - b.mean()) - (c.mean() - d.mean()), reps, confidence)


def energy_saving_interval(snn: Sequence[float], ann: Sequence[float], reps: int = BOOTSTRAP_REPS,
                           confidence: float | None = None) -> dict:
    """``1 - mean(E_SNN) / mean(E_ANN)`` over the trained models, with its interval (:func:`stratified_bootstrap`)."""
    return stratified_bootstrap((snn, ann), lambda s, a: 1.0 - s.mean() / a.mean(), reps, confidence)


def time_to_threshold(steps: np.ndarray, values: np.ndarray, threshold: float = TIME_TO_THRESHOLD,
                      from_step: float = 0.0) -> float:
    """The first logged env step ``>= from_step`` at which ``values`` reached ``threshold`` (``nan`` if never).

    :param from_step: the first env step whose value counts (a rolling rate's window is full from there)
    """
    hit = np.flatnonzero((np.asarray(values) >= threshold) & (np.asarray(steps) >= from_step))
    return float(np.asarray(steps)[hit[0]]) if len(hit) else math.nan


def curves_on_grid(curves: Sequence[tuple[np.ndarray, np.ndarray]], grid: np.ndarray) -> np.ndarray:
    """Runs' ``(steps, values)`` curves as a ``(runs, len(grid))`` array: each run's last logged value at
    or before a grid point (0 before its first value: no episode had finished)."""
    out = np.zeros((len(curves), len(grid)))
    for k, (steps, values) in enumerate(curves):
        if len(steps):
            index = np.searchsorted(steps, grid, side="right") - 1
            out[k] = np.where(index >= 0, np.asarray(values)[np.clip(index, 0, None)], 0.0)
    return out


def curve_bands(curves: Mapping[str, np.ndarray], reps: int = 2_000) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per model, the IQM across runs at each grid point and its 95 % bootstrap band ``(2, points)``."""
    data = {name: c[:, None, :] for name, c in curves.items() if len(c) >= 2}  # (runs, tasks=1, points)
    points, intervals = _bootstrap(data, lambda x: iqm(x[:, 0, :], axis=0), reps)
    return {name: (points[name], intervals[name]) for name in data}


def scores_by_model(rows: Sequence[Mapping[str, object]], key: str) -> dict[str, list[float]]:
    """model -> the runs' ``key`` values (rows in order; empty cells skipped)."""
    out: dict[str, list[float]] = {}
    for row in rows:
        value = row.get(key, "")
        if value not in ("", None):
            out.setdefault(str(row["model"]), []).append(float(value))
    return out


def _claims_run(rows: Sequence[Mapping[str, object]], variant: str) -> list[tuple[str, str, str, tuple[str, ...]]]:
    """The rows of :data:`CLAIMS` x (grasp, lift) with >= 2 runs of each model involved, as
    ``(claim, kind, metric, models)``."""
    run = []
    for name, kind, models in CLAIMS:
        for metric in ("grasped_rate", "lifted_rate"):
            scores = scores_by_model(rows, f"{variant}/{metric}")
            if all(len(scores.get(m, [])) >= 2 for m in models):
                run.append((name, kind, metric, models))
    return run


def _energy_pairs(rows: Sequence[Mapping[str, object]], conventions: Sequence[str]) -> list[tuple[str, str]]:
    """The ``(obs_mode, convention)`` pairs with >= 2 runs of the SNN and of its ANN twin."""
    pairs = []
    for mode in ("multimodal", "unimodal"):
        for convention in conventions:
            energies = scores_by_model(rows, f"energy/{convention}_nJ")
            if len(energies.get(f"snn_{mode}", [])) >= 2 and len(energies.get(f"ann_{mode}", [])) >= 2:
                pairs.append((mode, convention))
    return pairs


def family_size(rows: Sequence[Mapping[str, object]], variant: str, conventions: Sequence[str]) -> int:
    """``m``, the claims the study judges at once: the claim rows run on ``variant`` and the energy rows."""
    return len(_claims_run(rows, variant)) + len(_energy_pairs(rows, conventions))


def judge_claims(rows: Sequence[Mapping[str, object]], variant: str, reps: int = BOOTSTRAP_REPS,
                 family: int | None = None) -> list[dict]:
    """
    Each of :data:`CLAIMS` on ``variant``'s grasp and lift rates: the estimate, its 95 % interval
    ``ci`` with the verdict it alone gives (``verdict_95``), and the interval at the family's
    coverage ``ci_family`` (:func:`family_confidence`) with the ``verdict``.

    :param family: ``m``, the claims judged together (:func:`family_size`); ``None``: these rows alone
    """
    run = _claims_run(rows, variant)
    confidence = family_confidence(family if family is not None else max(len(run), 1))
    judged = []
    for name, kind, models in CLAIMS:
        for metric in ("grasped_rate", "lifted_rate"):
            if (name, kind, metric, models) not in run:
                judged.append({"claim": name, "metric": metric, "verdict": "not run", "models": list(models)})
                continue
            scores = scores_by_model(rows, f"{variant}/{metric}")
            if kind == "improves":
                result = probability_of_improvement(scores[models[0]], scores[models[1]], reps, confidence)
                row, null = {"statistic": "P(X > Y)", "value": result["p"]}, 0.5
            else:
                result = advantage_growth(*(scores[m] for m in models), reps=reps, confidence=confidence)
                row, null = {"statistic": "difference of SNN - ANN mean gaps", "value": result["value"]}, 0.0
            judged.append({"claim": name, "metric": metric, **row, "ci": result["ci"],
                           "verdict_95": verdict(result["ci"], null), "ci_family": result["ci_family"],
                           "confidence_family": confidence, "verdict": verdict(result["ci_family"], null),
                           "models": list(models)})
    return judged


def energy_claims(rows: Sequence[Mapping[str, object]], conventions: Sequence[str], reps: int = BOOTSTRAP_REPS,
                  family: int | None = None) -> list[dict]:
    """The saving of each SNN model against the ANN model of the same input, as trained, per
    convention: its 95 % interval ``ci`` and its interval at the family's coverage ``ci_family``,
    whose place against the paper's saving is ``vs_paper`` (``family``: as for :func:`judge_claims`).
    The two models share an architecture only where the study gave them one (the untuned recipe);
    :func:`twin_energy` compares each SNN with an ANN of its own size."""
    pairs = _energy_pairs(rows, conventions)
    confidence = family_confidence(family if family is not None else max(len(pairs), 1))
    out = []
    for mode, convention in pairs:
        energies = scores_by_model(rows, f"energy/{convention}_nJ")
        snn, ann = energies[f"snn_{mode}"], energies[f"ann_{mode}"]
        result = energy_saving_interval(snn, ann, reps, confidence)
        low, high = result["ci_family"]
        out.append({"obs_mode": mode, "convention": convention, "snn_nJ": float(np.mean(snn)),
                    "ann_nJ": float(np.mean(ann)), "saving": result["value"], "ci": result["ci"],
                    "ci_family": result["ci_family"], "confidence_family": confidence,
                    "vs_paper": verdict([low - PAPER_SAVING, high - PAPER_SAVING], 0.0)})
    return out


#: Per convention, the column of an SNN run's row that holds the energy of one inference of an ANN of
#: the SNN's own size on the same observations (:func:`sb3_snn.energy.comparison_figures`: the dense
#: bound, ``r_in = r_out = 1``, unless ``energy/ann_measured`` says a twin's activity was measured).
TWIN_COLUMNS = {"executed": "energy/ann_nJ_per_inference", "executed_int8": "energy/ann_int8_nJ_per_inference",
                "paper": "energy/paper_ann_nJ"}


def twin_energy(rows: Sequence[Mapping[str, object]], reps: int = BOOTSTRAP_REPS) -> list[dict]:
    """Each SNN model's energy against an ANN of its own size (the paper's comparison: one
    architecture, two neuron models), per convention of :data:`TWIN_COLUMNS` its runs record: the
    means, the saving ``1 - mean(E_SNN) / mean(E_ANN)`` and its 95 % interval from a bootstrap that
    resamples runs (each run's SNN and its ANN figure together). Not a claim of the family: where the
    study's ANN models have another size than its SNNs, :func:`energy_claims` compares the trained
    models and this the architectures.

    :return: ``[{"model", "convention", "runs", "snn_nJ", "ann_nJ", "saving", "ci", "ann_measured"}]``
    """
    out = []
    for model in dict.fromkeys(str(r["model"]) for r in rows if str(r["model"]).startswith("snn_")):
        runs = [r for r in rows if r["model"] == model]
        for convention, column in TWIN_COLUMNS.items():
            own = f"energy/{convention}_nJ"
            paired = [r for r in runs if r.get(own) not in ("", None) and r.get(column) not in ("", None)]
            if len(paired) < 2:
                continue
            snn = np.array([float(r[own]) for r in paired])
            ann = np.array([float(r[column]) for r in paired])
            picks = np.random.default_rng(BOOTSTRAP_SEED).integers(0, len(paired), (reps, len(paired)))
            draws = 1.0 - snn[picks].mean(axis=1) / ann[picks].mean(axis=1)
            low, high = np.percentile(draws, [50 * (1 - CONFIDENCE), 50 * (1 + CONFIDENCE)])
            out.append({"model": model, "convention": convention, "runs": len(paired), "snn_nJ": float(snn.mean()),
                        "ann_nJ": float(ann.mean()), "saving": float(1.0 - snn.mean() / ann.mean()),
                        "ci": [float(low), float(high)],
                        "ann_measured": all(float(r.get("energy/ann_measured") or 0.0) > 0 for r in paired)})
    return out


#: Per-run energy columns of runs.csv (``energy/<name>``) the per-model table averages, by network:
#: the SNN's time steps, input spike rate and readout rate; the ANN's input activity (``!= 0``, the
#: executed count, and ``> 0``, the paper's definition) and its measured ReLU activity.
ENERGY_RATES = {"snn": ("T", "r", "r_mem"), "ann": ("T", "r_in_nonzero", "r_in_positive", "r_out")}


def energy_by_model(rows: Sequence[Mapping[str, object]], conventions: Sequence[str]) -> list[dict]:
    """
    Per model and convention, the means over its runs of the energy per inference (nJ), its MAC and
    AC counts and the rates the counts come from (:data:`ENERGY_RATES`).

    :return: ``[{"model", "runs", "convention", "nJ", "macs", "acs", "rates": {name: mean}}]``
    """
    out = []
    for model in dict.fromkeys(r["model"] for r in rows):
        rates = {name: float(np.mean(v)) for name in ENERGY_RATES[model.split("_")[0]]
                 if (v := scores_by_model(rows, f"energy/{name}").get(model))}
        for convention in conventions:
            figures = {k: scores_by_model(rows, f"energy/{convention}_{k}").get(model, []) for k in ("nJ", "macs", "acs")}
            if figures["nJ"]:
                out.append({"model": model, "runs": len(figures["nJ"]), "convention": convention,
                            **{k: float(np.mean(v)) for k, v in figures.items()}, "rates": rates})
    return out


def _fmt_ci(ci: Sequence[float], percent: bool = True) -> str:
    return f"[{ci[0]:.0%}, {ci[1]:.0%}]" if percent else f"[{ci[0]:.2f}, {ci[1]:.2f}]"


def _section(kind: str, name: str) -> str:
    """A pymdownx.snippets section marker, as an HTML comment (invisible wherever the file is shown)."""
    return f"<!-- --8<-- [{kind}:{name}] -->"


def to_markdown(stats: Mapping[str, object]) -> str:
    """
    ``stats.md``: the per-model table per variant, the claims, the energy and the time to 80 %.

    Each table is a named snippet section (``<!-- --8<-- [start:claims] -->`` ... ``[end:claims]``,
    HTML comments that neither GitHub nor the site shows), so that a docs page includes the one it
    needs, ``--8<-- "results/<study>/stats.md:claims"``, and never quotes a stale copy:
    ``success-<variant>``, ``claims``, ``energy``, ``energy-by-model``, ``energy-twin``, ``time-to-80``,
    ``compute``.
    """
    lines = [f"# Study statistics ({stats['reps']} bootstrap replications, {CONFIDENCE:.0%} intervals)", ""]
    made = []
    for key, label, mixed in (("mujoco", "MuJoCo", "Mixed releases"), ("cpu", "CPU", "Mixed CPUs")):
        counts = stats.get(key, {})
        if counts:
            named = ", ".join(f"{value} ({n} run{'s' if n != 1 else ''})" for value, n in counts.items())
            made.append(f"{label}: {named}." + (f" **{mixed}**: another {label} changes every trajectory's bits, "
                                                "so the runs are not all samples of one installation."
                                                if len(counts) > 1 else ""))
    lines += [*made, ""] if made else []
    for variant, table in stats["success"].items():
        lines += [f"## Success on `{variant}` (per run: {stats['episodes']} evaluation episodes)", "",
                  _section("start", f"success-{variant}"),
                  "| model | runs | grasp mean [95 % CI] | grasp IQM [95 % CI] | lift mean [95 % CI] | lift IQM [95 % CI] |",
                  "|---|---|---|---|---|---|"]
        for model in table["lifted_rate"]:
            g, li = table["grasped_rate"][model], table["lifted_rate"][model]
            lines.append(f"| {model} | {li['runs']} | {g['mean']:.1%} {_fmt_ci(g['mean_ci'])} | {g['iqm']:.1%} "
                         f"{_fmt_ci(g['iqm_ci'])} | {li['mean']:.1%} {_fmt_ci(li['mean_ci'])} | {li['iqm']:.1%} "
                         f"{_fmt_ci(li['iqm_ci'])} |")
        lines += [_section("end", f"success-{variant}"), ""]
    family = stats.get("family", 0)
    coverage = f"{family_confidence(family):.2%}" if family else "-"
    lines += [f"## The paper's claims (on `{stats['claims_variant']}`)", "", _section("start", "claims"),
              f"The family: {family} claims judged at once (these rows and the energy rows). Each verdict is "
              f"read from the claim's interval at {coverage} (Bonferroni: at most a {FAMILY_ERROR:.0%} chance that "
              "any verdict of the family is wrong); the 95 % interval and the verdict it alone would give stand beside it.",
              "",
              f"| claim | metric | statistic | value [95 % CI] | [{coverage} CI] | verdict | alone at 95 % |",
              "|---|---|---|---|---|---|---|"]
    for c in stats["claims"]:
        if c["verdict"] == "not run":
            lines.append(f"| {c['claim']} | {c['metric']} | | | | not run | |")
        else:
            lines.append(f"| {c['claim']} | {c['metric']} | {c['statistic']} | {c['value']:.2f} "
                         f"{_fmt_ci(c['ci'], percent=False)} | {_fmt_ci(c['ci_family'], percent=False)} | "
                         f"{c['verdict']} | {c['verdict_95']} |")
    lines += [_section("end", "claims"), "", "## Energy per inference (mean over trained models) and the saving", "",
              _section("start", "energy"),
              f"| input | convention | SNN nJ | ANN nJ | saving [95 % CI] | [{coverage} CI] | vs the paper's 65.69 % |",
              "|---|---|---|---|---|---|---|"]
    for e in stats["energy"]:
        versus = {"reproduced": "above", "refuted": "below"}.get(e["vs_paper"], "consistent")
        lines.append(f"| {e['obs_mode']} | {e['convention']} | {e['snn_nJ']:.1f} | {e['ann_nJ']:.1f} | "
                     f"{e['saving']:.1%} {_fmt_ci(e['ci'])} | {_fmt_ci(e['ci_family'])} | {versus} |")
    lines += [_section("end", "energy"), "", "## Energy per inference per model (means over its runs)", "",
              _section("start", "energy-by-model"),
              "| model | runs | convention | nJ | MACs | ACs | rates |", "|---|---|---|---|---|---|---|"]
    for e in stats.get("energy_by_model", []):
        rates = ", ".join(f"{name} {value:.3g}" for name, value in e["rates"].items())
        lines.append(f"| {e['model']} | {e['runs']} | {e['convention']} | {e['nJ']:.1f} | {e['macs']:,.0f} | "
                     f"{e['acs']:,.0f} | {rates} |")
    lines += [_section("end", "energy-by-model"), *_twin_lines(stats.get("energy_twin")),
              "", f"## Time to {TIME_TO_THRESHOLD:.0%} training-time lift success",
              "", _section("start", "time-to-80"),
              "| model | runs that reached it | median env steps (those runs) |", "|---|---|---|"]
    for model, t in stats["time_to_threshold"].items():
        reached = [v for v in t if not math.isnan(v)]
        lines.append(f"| {model} | {len(reached)} of {len(t)} | "
                     f"{f'{np.median(reached):,.0f}' if reached else '-'} |")
    lines.append(_section("end", "time-to-80"))
    lines += _compute_lines(stats.get("compute"))
    return "\n".join(lines) + "\n"


def compute_summary(rows: Sequence[Mapping[str, object]]) -> dict:
    """The runs' cost: every run's PPO wall time (``wall_s``) and, of the runs that recorded it
    (``run_wall_s``, ``run_core_s``: demonstrations, warm start, PPO and evaluations over all their
    attempts), the whole runs' wall hours and core-hours."""
    timed = [r for r in rows if r.get("run_wall_s") not in ("", None)]
    return {"runs": len(rows), "runs_timed": len(timed),
            "run_wall_h": round(sum(float(r["run_wall_s"]) for r in timed) / 3600, 3),
            "core_hours": round(sum(float(r["run_core_s"]) for r in timed) / 3600, 3),
            "ppo_wall_h": round(sum(float(r["wall_s"]) for r in rows if r.get("wall_s") not in ("", None)) / 3600, 3)}


def _twin_lines(twin: Sequence[Mapping[str, object]] | None) -> list[str]:
    """The ``energy-twin`` section of ``stats.md`` (none for statistics written without it)."""
    if not twin:
        return []
    lines = ["", "## Energy per inference against an ANN of the SNN's own size (not a claim of the family)", "",
             _section("start", "energy-twin"),
             "| model | runs | convention | SNN nJ | ANN of its size nJ | saving [95 % CI] | the ANN's figure |",
             "|---|---|---|---|---|---|---|"]
    for e in twin:
        figure = "a twin's measured activity" if e["ann_measured"] else "dense bound (every input and unit active)"
        lines.append(f"| {e['model']} | {e['runs']} | {e['convention']} | {e['snn_nJ']:.1f} | {e['ann_nJ']:.1f} | "
                     f"{e['saving']:.1%} {_fmt_ci(e['ci'])} | {figure} |")
    return [*lines, _section("end", "energy-twin")]


def _compute_lines(compute: Mapping[str, float] | None) -> list[str]:
    """The ``compute`` section of ``stats.md`` (none for statistics written without it)."""
    if not compute:
        return []
    whole = (f"{compute['runs_timed']} of {compute['runs']} runs recorded their whole time: "
             f"{compute['core_hours']:.2f} core-hours, {compute['run_wall_h']:.2f} h of run wall time "
             "(demonstrations, warm start, PPO, evaluations in every condition)" if compute["runs_timed"] else
             "No run recorded its whole time (the runs were made before runs kept their run_time.json)")
    line = f"{whole}; PPO alone, over all {compute['runs']} runs: {compute['ppo_wall_h']:.2f} h."
    return ["", "## Compute", "", _section("start", "compute"), line, _section("end", "compute")]


def analyze(rows: Sequence[Mapping[str, object]], variants: Sequence[str], claims_variant: str,
            reps: int = BOOTSTRAP_REPS) -> dict:
    """Everything ``stats.json`` holds, from the study's rows (one per run, with its ``time_to_80``)."""
    # the conventions the rows record, in their order (an energy/<convention>_nJ column each, with its
    # operation count energy/<convention>_macs; the comparison figures such as energy/paper_ann_nJ have none)
    conventions = list(dict.fromkeys(k[len("energy/"):-len("_nJ")] for r in rows for k in r
                                     if k.startswith("energy/") and k.endswith("_nJ") and not k.endswith("memory_nJ")
                                     and f"{k[:-len('_nJ')]}_macs" in r))
    success = {}
    for variant in variants:
        success[variant] = {}
        for metric in ("grasped_rate", "lifted_rate"):
            scores = {m: v for m, v in scores_by_model(rows, f"{variant}/{metric}").items() if len(v) >= 2}
            success[variant][metric] = interval_estimates(scores, reps) if scores else {}
    episodes = sorted({int(r["episodes"]) for r in rows if r.get("episodes") not in ("", None)})
    made_with = {key: dict(sorted(Counter(str(r.get(key) or "not recorded") for r in rows).items()))
                 for key in ("mujoco", "cpu")}
    family = family_size(rows, claims_variant, conventions)
    return {
        "reps": reps, "episodes": episodes[0] if len(episodes) == 1 else episodes,
        **made_with, "success": success,
        "claims_variant": claims_variant, "family": family, "family_error": FAMILY_ERROR,
        "claims": judge_claims(rows, claims_variant, reps, family or None),
        "energy": energy_claims(rows, conventions, reps, family or None),
        "energy_by_model": energy_by_model(rows, conventions),
        "time_to_threshold": {m: [float(r["time_to_80"]) for r in rows if r["model"] == m]
                              for m in dict.fromkeys(r["model"] for r in rows)},
        "compute": compute_summary(rows),
        # a study whose rows predate the SNN runs' own-size figures has no such table
        **({"energy_twin": twin} if (twin := twin_energy(rows, reps)) else {}),
    }


def plot_learning_curves(curves: Mapping[str, Sequence[tuple[np.ndarray, np.ndarray]]], path: Path,
                         ylabel: str = "training-time lift rate (last 100 episodes)") -> None:
    """The IQM across runs of each model's curve with its 95 % bootstrap band; thin lines: the runs."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    end = max((s[-1] for runs in curves.values() for s, _ in runs if len(s)), default=1)
    grid = np.linspace(0, end, CURVE_POINTS)
    gridded = {m: curves_on_grid(runs, grid) for m, runs in curves.items()}
    bands = curve_bands(gridded)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for k, (model, values) in enumerate(gridded.items()):
        color = f"C{k}"
        for run in values:
            ax.plot(grid, run, color=color, alpha=0.15, lw=0.8)
        if model in bands:
            centre, band = bands[model]
            ax.plot(grid, centre, color=color, lw=2, label=f"{model} (IQM of {len(values)} runs)")
            ax.fill_between(grid, band[0], band[1], color=color, alpha=0.25)
    ax.axhline(TIME_TO_THRESHOLD, color="gray", ls="--", lw=0.8)
    ax.set(xlabel="env steps", ylabel=ylabel, ylim=(0, 1.02), title="learning curves, 95 % bootstrap bands")
    if bands:      # a model with one run has no band and no legend entry
        ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def write(out: Path, rows: Sequence[Mapping[str, object]], curves, variants: Sequence[str], claims_variant: str,
          reps: int = BOOTSTRAP_REPS) -> dict:
    """Write ``stats.json``, ``stats.md`` and ``learning_curves.png`` into ``out``; return the stats."""
    stats = analyze(rows, variants, claims_variant, reps)
    (out / "stats.json").write_text(json.dumps(stats, indent=2))
    (out / "stats.md").write_text(to_markdown(stats))
    plot_learning_curves(curves, out / "learning_curves.png")
    return stats

