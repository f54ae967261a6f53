"""The hyperparameter search space and the sweep's protocol, read from one YAML file.

:data:`SEARCH_SPACE` (``search_space.yml``) declares every tuned parameter (its distribution and
where its value goes), the sampler, the pruner and the protocol (trials per model, env steps per
trial, the objective's episodes, the tuning seeds). :func:`load_search_space` validates it and
:class:`SearchSpace` turns a trial's values into what a training run takes: the hyperparameters
file's block of the trial's network (:mod:`spacearm_lab.recipe`) and fields of
:class:`spacearm_lab.train.TrainArgs`.

.. code-block:: python

    space = load_search_space()
    values = space.suggest(optuna_trial, "snn")          # {"learning_rate": 2.1e-4, ...}
    config, train_fields = space.apply(values, recipe.load_hyperparams(), "snn")
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from spacearm_lab.recipe import POLICIES

#: The search space of ``examples/tune.py``.
SEARCH_SPACE = Path(__file__).with_name("search_space.yml")
#: A parameter's distribution kinds.
KINDS = ("float", "int", "categorical")
#: Where a value may go (the part of a target before its first dot).
TARGET_KINDS = ("ppo", "policy_kwargs", "train")
#: The sampler and pruner kinds the file may name.
SAMPLERS = ("tpe", "random")
PRUNERS = ("median", "threshold", "none")
#: The protocol's keys (the ``sweep`` block), each an integer >= its floor.
SWEEP_KEYS = {"trials": 1, "budget": 1, "eval_episodes": 1, "seed_base": 0, "top": 1, "prune_eval_every": 1,
              "prune_eval_episodes": 1}


@dataclass(frozen=True)
class Parameter:
    """One tuned parameter: its distribution and the targets its value is written to."""

    name: str
    kind: str
    targets: tuple[str, ...]
    low: float | None = None
    high: float | None = None
    log: bool = False
    choices: tuple[Any, ...] = ()
    policies: tuple[str, ...] = tuple(POLICIES)
    as_list: bool = False

    def suggest(self, trial: Any) -> Any:
        """The value ``trial`` (an ``optuna.Trial``) draws for this parameter."""
        if self.kind == "float":
            return trial.suggest_float(self.name, self.low, self.high, log=self.log)
        if self.kind == "int":
            return trial.suggest_int(self.name, int(self.low), int(self.high), log=self.log)
        return trial.suggest_categorical(self.name, list(self.choices))

    def distribution(self) -> Any:
        """The ``optuna.distributions`` object of this parameter (what ``study.enqueue_trial`` checks against)."""
        from optuna import distributions

        if self.kind == "float":
            return distributions.FloatDistribution(self.low, self.high, log=self.log)
        if self.kind == "int":
            return distributions.IntDistribution(int(self.low), int(self.high), log=self.log)
        return distributions.CategoricalDistribution(list(self.choices))


@dataclass(frozen=True)
class SearchSpace:
    """The parsed ``search_space.yml``: parameters, sampler, pruner and the sweep's protocol."""

    parameters: tuple[Parameter, ...]
    sampler: Mapping[str, Any]
    pruner: Mapping[str, Any]
    sweep: Mapping[str, int]
    path: Path = SEARCH_SPACE

    def of(self, policy: str) -> tuple[Parameter, ...]:
        """The parameters a network of ``policy`` (``"snn"`` or ``"ann"``) is tuned over."""
        if policy not in POLICIES:
            raise ValueError(f"policy must be one of {list(POLICIES)}, got {policy!r}")
        return tuple(p for p in self.parameters if policy in p.policies)

    def suggest(self, trial: Any, policy: str) -> dict[str, Any]:
        """Draw every parameter of ``policy`` from ``trial``: name -> value."""
        return {p.name: p.suggest(trial) for p in self.of(policy)}

    def apply(self, values: Mapping[str, Any], config: Mapping[str, Any], policy: str,
              ) -> tuple[dict[str, Any], dict[str, Any]]:
        """``values`` (name -> value, every parameter of ``policy``) written into a copy of the
        hyperparameters ``config`` (:func:`spacearm_lab.recipe.load_hyperparams`).

        :return: ``(config, train_fields)``: the hyperparameters with the network's block changed,
            and the :class:`~spacearm_lab.train.TrainArgs` fields the values set
        :raises ValueError: naming the missing or unknown parameters
        """
        expected = {p.name for p in self.of(policy)}
        if set(values) != expected:
            raise ValueError(f"values must name exactly the {policy} parameters {sorted(expected)}: missing "
                             f"{sorted(expected - set(values))}, unknown {sorted(set(values) - expected)}")
        config = copy.deepcopy(dict(config))
        block = config.setdefault(policy, {})
        policy_kwargs = block.setdefault("policy_kwargs", {})
        train_fields: dict[str, Any] = {}
        for parameter in self.of(policy):
            value = values[parameter.name]
            value = [value] if parameter.as_list else value
            for target in parameter.targets:
                kind, key = target.split(".", 1)
                {"ppo": block, "policy_kwargs": policy_kwargs, "train": train_fields}[kind][key] = value
        return config, train_fields


def load_search_space(path: str | Path = SEARCH_SPACE) -> SearchSpace:
    """Read and check a search-space file.

    :raises ValueError: naming the file and the entry at fault, with what is allowed
    """
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ValueError(f"{path}: not a readable YAML search space ({error})") from None
    if not isinstance(raw, dict) or not isinstance(raw.get("parameters"), dict) or not raw["parameters"]:
        raise ValueError(f"{path}: a search space is a mapping with a non-empty 'parameters' mapping")
    unknown = set(raw) - {"parameters", "sampler", "pruner", "sweep"}
    if unknown:
        raise ValueError(f"{path}: unknown blocks {sorted(unknown)}; allowed: parameters, sampler, pruner, sweep")
    parameters = tuple(_parameter(path, name, entry) for name, entry in raw["parameters"].items())
    sampler = dict(raw.get("sampler") or {"type": "tpe"})
    pruner = dict(raw.get("pruner") or {"type": "none"})
    if sampler.get("type") not in SAMPLERS:
        raise ValueError(f"{path}: sampler.type must be one of {list(SAMPLERS)}, got {sampler.get('type')!r}")
    if pruner.get("type") not in PRUNERS:
        raise ValueError(f"{path}: pruner.type must be one of {list(PRUNERS)}, got {pruner.get('type')!r}")
    sweep = dict(raw.get("sweep") or {})
    if set(sweep) != set(SWEEP_KEYS):
        raise ValueError(f"{path}: sweep must set exactly {sorted(SWEEP_KEYS)}, got {sorted(sweep)}")
    for key, floor in SWEEP_KEYS.items():
        if not isinstance(sweep[key], int) or isinstance(sweep[key], bool) or sweep[key] < floor:
            raise ValueError(f"{path}: sweep.{key} must be an integer >= {floor}, got {sweep[key]!r}")
    return SearchSpace(parameters, sampler, pruner, sweep, path)


def _parameter(path: Path, name: str, entry: Any) -> Parameter:
    """One ``parameters`` entry, checked; errors name the file and the parameter."""
    where = f"{path}: parameter {name!r}"
    if not isinstance(entry, dict):
        raise ValueError(f"{where} must be a mapping (type, targets, and low/high or choices)")
    allowed = {f.name for f in dataclasses.fields(Parameter)} - {"name", "kind"} | {"type"}
    if set(entry) - allowed:
        raise ValueError(f"{where}: unknown keys {sorted(set(entry) - allowed)}; allowed: {sorted(allowed)}")
    kind = entry.get("type")
    if kind not in KINDS:
        raise ValueError(f"{where}: type must be one of {list(KINDS)}, got {kind!r}")
    policies = tuple(entry.get("policies", POLICIES))
    if not policies or set(policies) - set(POLICIES):
        raise ValueError(f"{where}: policies must be a non-empty list among {list(POLICIES)}, got {list(policies)}")
    common = {"name": name, "kind": kind, "targets": _targets(where, entry.get("targets")), "policies": policies,
              "as_list": bool(entry.get("as_list", False))}
    if kind == "categorical":
        return Parameter(**common, choices=_choices(where, entry))
    return Parameter(**common, **_range(where, kind, entry))


def _targets(where: str, targets: Any) -> tuple[str, ...]:
    """A parameter's ``targets``, each ``<kind>.<key>`` (a ``train`` key a field of ``TrainArgs``)."""
    if not isinstance(targets, list) or not targets:
        raise ValueError(f"{where}: targets must be a non-empty list of '<kind>.<key>', kind one of {list(TARGET_KINDS)}")
    from spacearm_lab.train import TrainArgs

    fields = {f.name for f in dataclasses.fields(TrainArgs)}
    for target in targets:
        kind, _, key = str(target).partition(".")
        if kind not in TARGET_KINDS or not key:
            raise ValueError(f"{where}: target {target!r} must be '<kind>.<key>' with kind one of {list(TARGET_KINDS)}")
        if kind == "train" and key not in fields:
            raise ValueError(f"{where}: target {target!r}: TrainArgs has no field {key!r}")
    return tuple(str(t) for t in targets)


def _choices(where: str, entry: Mapping[str, Any]) -> tuple[Any, ...]:
    """A categorical parameter's ``choices``: scalars (Optuna's categorical distribution takes no lists)."""
    choices = entry.get("choices")
    if not isinstance(choices, list) or not choices or any(isinstance(c, (list, dict)) for c in choices):
        raise ValueError(f"{where}: choices must be a non-empty list of numbers, strings, booleans or null")
    if set(entry) & {"low", "high", "log"}:
        raise ValueError(f"{where}: a categorical parameter takes choices, not low/high/log")
    return tuple(choices)


def _range(where: str, kind: str, entry: Mapping[str, Any]) -> dict[str, Any]:
    """A numeric parameter's ``low``, ``high`` and ``log``."""
    low, high, log = entry.get("low"), entry.get("high"), entry.get("log", False)
    numbers = (int,) if kind == "int" else (int, float)
    if not all(isinstance(v, numbers) and not isinstance(v, bool) for v in (low, high)) or not low < high:
        raise ValueError(f"{where}: low < high must be {'integers' if kind == 'int' else 'numbers'}, got {low!r}, {high!r}")
    if log and low <= 0:
        raise ValueError(f"{where}: a log-uniform range needs low > 0, got {low!r}")
    if "choices" in entry:
        raise ValueError(f"{where}: a {kind} parameter takes low/high, not choices")
    return {"low": low, "high": high, "log": bool(log)}
