"""The energy table for trained models, measured on the same evaluation observations.

Function: :func:`energy_table` takes policies and a batch of observations, runs each policy on them
with an :class:`~sb3_snn.activity.ActivityRecorder` attached, and returns one :class:`EnergyRow` per
model: the measured rates, the sizes, the energy of one inference, every figure in nJ: first what it
executes (:func:`sb3_snn.energy.snn_breakdown` / :func:`~sb3_snn.energy.ann_breakdown`, float32 and
int8, memory included), then the paper's eqs. (7)-(8) (one SNN time step against one ANN pass);
and the savings against the ANN row. :func:`to_markdown` and :func:`to_csv` format it;
:func:`breakdown_markdown` gives each model's charges per layer and operation and the break-even
spike rate.

CLI, for any environment: the observations are a ``(B, N0)`` array saved with ``numpy.save``
(raw, as the environment gives them: each model's own ``VecNormalize`` statistics, if given,
normalise them), so every model sees the same states::

    python -m sb3_snn.energy_report snn=runs/snn/final_model.zip:runs/snn/final_vecnormalize.pkl \\
        ann=runs/ann/final_model.zip:runs/ann/final_vecnormalize.pkl --observations obs.npy --breakdown

For SpaceArmGrasp-v1, ``examples/energy_report.py`` takes the observations from scripted
approach-grasp-lift episodes instead (and flattens them for each model's observation mode).
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Mapping

import numpy as np
import torch as th

from sb3_snn.activity import ActivityRecorder
from sb3_snn.energy import (
    NJ_PER_J,
    PRECISIONS,
    EnergyBreakdown,
    EnergyCosts,
    ann_breakdown,
    break_even_spike_rate,
    energy_saving,
    inference_estimate,
    snn_breakdown,
)
from sb3_snn.policy import ANNPolicy, SNNPolicy

#: The comparisons of the saving columns: each executed precision, then the paper's.
SAVINGS = (*(f"executed {name}" for name in PRECISIONS), "paper")
#: The table's columns: the sizes and rates, the executed energy per precision (with its memory
#: part), the paper's, then the savings against the ANN row, which appear only when the table has one.
COLUMNS = ("model", "B", "T", "N0", "N1", "N2", "r_in", "r (r_out)", "r_mem",
           *(c for name in PRECISIONS for c in (f"executed {name} (nJ)", "of which memory (nJ)")),
           "paper eqs. (7)-(8) (nJ)", *(f"saving, {name}" for name in SAVINGS))


@dataclass(frozen=True)
class EnergyRow:
    """One line of the table: one inference of one model, in nJ.

    :param model: the model's name.
    :param kind: ``"snn"`` or ``"ann"``.
    :param batch: ``B``, observations the rates were measured on.
    :param steps: ``T``, time steps per inference (``num_steps`` for the SNN, 1 for the ANN).
    :param sizes: ``(N0, N1, ..., N2)`` of the actor path.
    :param input_rate: the fraction of nonzero observation inputs (``r_in`` of the executed count).
    :param rate: SNN: hidden spike rate ``r`` (mean over LIF layers); ANN: hidden ReLU rate ``r_out``.
    :param out_rate: SNN: the readout's ``r_mem``; ANN: ``nan``.
    :param executed_nj: the executed energy per precision name (:data:`~sb3_snn.energy.PRECISIONS`), nJ.
    :param executed_memory_nj: its memory part per precision name, nJ.
    :param paper_nj: eqs. (7)-(8) with ``B T = 1`` (one SNN time step, one ANN pass), nJ.
    :param paper_macs: the multiplies eq. (7) / (8) charges.
    :param paper_acs: the additions eq. (7) / (8) charges.
    :param savings: ``1 - E / E_ann`` per :data:`SAVINGS` name against the table's ANN row (``None``
        for the ANN, or without one).
    :param breakdowns: the executed :class:`~sb3_snn.energy.EnergyBreakdown` per precision name.
    """

    model: str
    kind: str
    batch: int
    steps: int
    sizes: tuple[int, ...]
    input_rate: float
    rate: float
    out_rate: float
    executed_nj: dict[str, float]
    executed_memory_nj: dict[str, float]
    paper_nj: float
    paper_macs: float
    paper_acs: float
    savings: dict[str, float] | None = None
    breakdowns: dict[str, EnergyBreakdown] = field(default_factory=dict, repr=False, compare=False)

    @property
    def energy_nj_per_inference(self) -> float:
        """The executed float32 energy of one inference, nJ (the table's first energy column)."""
        return self.executed_nj["fp32"]

    def energies(self) -> dict[str, float]:
        """The energies the savings compare, by :data:`SAVINGS` name, nJ."""
        return {**{f"executed {name}": nj for name, nj in self.executed_nj.items()}, "paper": self.paper_nj}

    def cells(self, with_saving: bool = True) -> list[str]:
        hidden = "-".join(str(n) for n in self.sizes[1:-1])
        cells = [self.model, str(self.batch), str(self.steps), str(self.sizes[0]), hidden, str(self.sizes[-1]),
                 f"{self.input_rate:.3f}", f"{self.rate:.3f}", "" if np.isnan(self.out_rate) else f"{self.out_rate:.3f}"]
        for name in PRECISIONS:
            cells += [f"{self.executed_nj[name]:.2f}", f"{self.executed_memory_nj[name]:.2f}"]
        cells.append(f"{self.paper_nj:.2f}")
        if with_saving:
            cells += ["" if self.savings is None else f"{self.savings[name]:.2%}" for name in SAVINGS]
        return cells


def measure_row(name: str, policy: SNNPolicy | ANNPolicy, observations: np.ndarray) -> EnergyRow:
    """Run ``policy``'s actor on ``observations`` ``(B, N0)`` and estimate one inference's energy every
    way (the policy counts its own operations and reports its own rates)."""
    if not all(hasattr(policy, a) for a in ("energy_breakdown", "energy_estimate", "table_rates", "energy_kind")):
        raise ValueError(f"model {name!r}: the energy table needs a policy that counts its own operations "
                         f"(SNNPolicy, ANNPolicy), got {type(policy).__name__}")
    obs = th.as_tensor(np.asarray(observations), dtype=th.float32, device=policy.device)
    with ActivityRecorder().attach(policy) as recorder, th.no_grad():
        policy.get_distribution(obs)
    breakdowns = {p: policy.energy_breakdown(recorder, EnergyCosts(precision)) for p, precision in PRECISIONS.items()}
    paper = inference_estimate(recorder, policy, "paper")
    steps, rate, out_rate = policy.table_rates(recorder)
    first = recorder.activity_of(policy.mlp_extractor.actor.layers[0])
    return EnergyRow(name, policy.energy_kind, len(obs), steps, tuple(policy.actor_layer_sizes),
                     first.input_nonzero_rate, rate if policy.energy_kind == "snn" else out_rate,
                     out_rate if policy.energy_kind == "snn" else float("nan"),
                     {p: b.energy_nj for p, b in breakdowns.items()}, {p: b.memory_nj for p, b in breakdowns.items()},
                     paper.energy_j * NJ_PER_J, paper.ops.macs, paper.ops.acs, breakdowns=breakdowns)


def energy_table(policies: Mapping[str, SNNPolicy | ANNPolicy],
                 observations: Mapping[str, np.ndarray] | np.ndarray) -> list[EnergyRow]:
    """One row per policy; the saving columns compare each SNN with the (first) ANN row.

    :param policies: name -> policy.
    :param observations: the batch each policy sees, ``(B, N0)``, one array for all or per name
        (the same states seen through different observation modes or normalisations).
    """
    rows = []
    for name, policy in policies.items():
        obs = observations[name] if isinstance(observations, Mapping) else observations
        rows.append(measure_row(name, policy, obs))
    ann = next((r for r in rows if r.kind == "ann"), None)
    if ann is None:
        return rows
    reference = ann.energies()
    return [r if r.kind == "ann" else
            replace(r, savings={k: energy_saving(e, reference[k]) for k, e in r.energies().items()}) for r in rows]


def _has_saving(rows: list[EnergyRow]) -> bool:
    return any(r.savings is not None for r in rows)


def to_markdown(rows: list[EnergyRow]) -> str:
    """The table as GitHub Markdown (without the saving columns when no row has an ANN to compare with)."""
    with_saving = _has_saving(rows)
    columns = COLUMNS if with_saving else COLUMNS[: -len(SAVINGS)]
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(row.cells(with_saving)) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def to_csv(rows: list[EnergyRow]) -> str:
    """The table as CSV (full precision, nJ)."""
    out = io.StringIO()
    writer = csv.writer(out)
    with_saving = _has_saving(rows)
    executed = [c for name in PRECISIONS for c in (f"executed_{name}_nJ", f"executed_{name}_memory_nJ")]
    savings = [f"saving_{name.replace(' ', '_')}" for name in SAVINGS]
    writer.writerow(["model", "kind", "B", "T", "sizes", "r_in", "rate", "out_rate", *executed, "paper_nJ",
                     "paper_macs", "paper_acs"] + (savings if with_saving else []))
    for r in rows:
        values = [v for name in PRECISIONS for v in (r.executed_nj[name], r.executed_memory_nj[name])]
        writer.writerow([r.model, r.kind, r.batch, r.steps, "-".join(map(str, r.sizes)), r.input_rate, r.rate,
                         r.out_rate, *values, r.paper_nj, r.paper_macs, r.paper_acs]
                        + ([("" if r.savings is None else r.savings[name]) for name in SAVINGS] if with_saving else []))
    return out.getvalue()


def comparison_markdown(rows: list[EnergyRow]) -> str:
    """Every row's executed charges side by side: one line per layer and operation, per model its
    count per inference and its energy per precision (nJ), then each layer's and the whole total."""
    keys = list(dict.fromkeys((c.layer, c.op, c.category) for row in rows for b in row.breakdowns.values()
                              for c in b.charges))
    header = ["layer", "operation", "kind"]
    for row in rows:
        header += [f"{row.model} count", *(f"{row.model} {name} (nJ)" for name in row.breakdowns)]
    lines = ["| " + " | ".join(header) + " |", "|---|---|---|" + "---:|" * (len(header) - 3)]

    def cells(select) -> list[str]:
        out = []
        for row in rows:
            charges = {name: [c for c in b.charges if select(c)] for name, b in row.breakdowns.items()}
            counts = [sum(c.count for c in found) for found in charges.values() if found]
            out.append(f"{max(counts):,.1f}" if counts and len({(c.layer, c.op) for f in charges.values() for c in f}) == 1
                       else "")
            out += [f"{sum(c.energy_pj for c in found) * 1e-3:.3f}" if found else "" for found in charges.values()]
        return out

    for layer in dict.fromkeys(k[0] for k in keys):
        for _, op, category in (k for k in keys if k[0] == layer):
            lines.append(f"| {layer} | {op} | {category} | "
                         + " | ".join(cells(lambda c, la=layer, o=op: c.layer == la and c.op == o)) + " |")
        lines.append(f"| **{layer}** | | | " + " | ".join(cells(lambda c, la=layer: c.layer == la)) + " |")
    for category in ("compute", "memory"):
        lines.append(f"| **all** | | **{category}** | " + " | ".join(cells(lambda c, k=category: c.category == k)) + " |")
    lines.append("| **all** | | | " + " | ".join(cells(lambda c: True)) + " |")
    return "\n".join(lines) + "\n"


def breakdown_markdown(rows: list[EnergyRow]) -> str:
    """The executed charges of every row side by side (:func:`comparison_markdown`); for each SNN row
    with one hidden layer beside an ANN row of the same sizes, the break-even spike rate
    (:func:`~sb3_snn.energy.break_even_spike_rate`) at its ``T`` and at ``T = 1``, the saving of a
    silent SNN and the most time steps at which its measured rate breaks even; then each row's
    charges per precision with their costs (:meth:`~sb3_snn.energy.EnergyBreakdown.to_markdown`)."""
    parts = ["### Executed energy per layer and operation, one inference\n\n" + comparison_markdown(rows)]
    ann = next((r for r in rows if r.kind == "ann"), None)
    lines = []
    for row in rows:
        if row.kind != "snn" or ann is None or ann.sizes != row.sizes or len(row.sizes) != 3:
            continue
        for name, precision in PRECISIONS.items():
            costs = EnergyCosts(precision)
            at_t = break_even_spike_rate(row.sizes, row.steps, row.input_rate, ann.rate, costs)
            at_1 = break_even_spike_rate(row.sizes, 1, row.input_rate, ann.rate, costs)
            e_ann = ann_breakdown(row.sizes, row.input_rate, (ann.rate,), costs).energy_pj
            silent = [1 - snn_breakdown(row.sizes, t, (0.0,), row.input_rate, costs).energy_pj / e_ann
                      for t in (row.steps, 1)]
            steps = max((t for t in range(1, 2 * row.steps + 1)
                         if snn_breakdown(row.sizes, t, (row.rate,), row.input_rate, costs).energy_pj <= e_ann), default=0)
            lines.append(f"| {row.model} | {name} | {row.rate:.3f} | {row.steps} | {at_t:.4f} | {silent[0]:.2%} | "
                         f"{at_1:.4f} | {silent[1]:.2%} | {steps} |")
    if lines:
        parts.append(f"### Break-even spike rate against {ann.model} (r_out {ann.rate:.3f})\n\n"
                     "r*: the spike rate at which the SNN costs what the ANN costs (cheaper below it); the saving "
                     "of a silent SNN (r = 0) bounds what any rate can save; the last column, the most time steps "
                     f"(up to 2 T) at which the SNN at its measured r costs no more than the ANN (0: none).\n\n"
                     "| model | precision | measured r | T | r* at T | saving at r = 0, T | r* at T = 1 | "
                     "saving at r = 0, T = 1 | most T at measured r |\n|---|---|---:|---:|---:|---:|---:|---:|---:|\n"
                     + "\n".join(lines) + "\n")
    for row in rows:
        for breakdown in row.breakdowns.values():
            parts.append(f"### {row.model}\n\n{breakdown.to_markdown()}")
    return "\n".join(parts)


# ---------------------------------------------------------------------------- observations and CLI


def load_model_spec(spec: str) -> tuple[str, SNNPolicy | ANNPolicy, Callable[[np.ndarray], np.ndarray]]:
    """``NAME=MODEL.zip[:VECNORMALIZE.pkl]`` as ``(name, policy, normalize)`` (:func:`load_model`)."""
    name, _, paths = spec.partition("=")
    if not paths:
        raise ValueError(f"model spec must be NAME=MODEL.zip[:VECNORMALIZE.pkl], got {spec!r}")
    model_path, _, stats_path = paths.partition(":")
    return load_model(name, model_path, stats_path or None)


def load_model(name: str, model_path: str | Path, stats_path: str | Path | None = None
               ) -> tuple[str, SNNPolicy | ANNPolicy, Callable[[np.ndarray], np.ndarray]]:
    """``(name, policy, normalize)``: the saved PPO model's policy and its observation normalisation
    (``stats_path``'s ``VecNormalize`` statistics; the identity without them)."""
    import sb3_snn  # noqa: F401  (policy aliases for loading)
    from sb3_snn.checkpoints import load_sb3_model, load_vec_normalize

    model = load_sb3_model(model_path)
    normalize = lambda x: x  # noqa: E731
    if stats_path:
        stats = load_vec_normalize(stats_path, model.observation_space, model.action_space)  # (a pickle)
        normalize = lambda x: stats.normalize_obs(x)  # noqa: E731
    return name, model.policy, normalize


def add_table_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments every energy-table CLI takes: the model specs, ``--csv`` and ``--markdown``."""
    parser.add_argument("models", nargs="+", help="NAME=MODEL.zip[:VECNORMALIZE.pkl], one per model")
    parser.add_argument("--csv", type=Path, help="also write the table as CSV here")
    parser.add_argument("--markdown", type=Path, help="also write the table as Markdown here")
    parser.add_argument("--breakdown", action="store_true",
                        help="also print each model's executed charges per layer and operation and the break-even spike rate")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="The energy table for trained models.")
    add_table_arguments(parser)
    parser.add_argument("--observations", type=Path, required=True,
                        help="a (B, N0) .npy array of raw observations that every model processes")
    args = parser.parse_args(argv)
    try:
        loaded = [load_model_spec(spec) for spec in args.models]
        raw = np.load(args.observations)
    except (ValueError, FileNotFoundError) as err:
        parser.error(str(err))
    policies, batches = {}, {}
    for name, policy, normalize in loaded:
        inputs = policy.observation_space.shape
        if raw.ndim != 2 or raw.shape[1:] != inputs:
            parser.error(f"--observations must be a (B, {inputs[0]}) array for model {name!r}, got {raw.shape}")
        policies[name] = policy
        batches[name] = normalize(raw)
    print_and_write(energy_table(policies, batches), args.csv, args.markdown, args.breakdown)
    return 0


def print_and_write(rows: list[EnergyRow], csv_path: Path | None = None, markdown_path: Path | None = None,
                    breakdown: bool = False) -> None:
    """Print the table as Markdown (and, with ``breakdown``, :func:`breakdown_markdown`); also write
    the table as CSV and Markdown where paths are given."""
    table = to_markdown(rows)
    print(table, end="")
    if breakdown:
        print("\n" + breakdown_markdown(rows), end="")
    if csv_path:
        csv_path.write_text(to_csv(rows))
    if markdown_path:
        markdown_path.write_text(table)


if __name__ == "__main__":
    sys.exit(main())
