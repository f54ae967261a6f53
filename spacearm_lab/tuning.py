"""Tune every model with the same budget: one Optuna study per model, its trials run as Ray tasks.

For each model of ``--models`` (the paper's four by default) an Optuna study (TPE, median pruning
on the lift rate of deterministic evaluations during training; :mod:`spacearm_lab.search_space`
reads both and the search space from ``search_space.yml``) proposes configurations; each trial is one training run of
:func:`spacearm_lab.train.train` (the main recipe with the trial's values, seed ``seed_base +
trial number``, the protocol's budget) and its objective is that run's final deterministic
evaluation's lift rate. Trials run as Ray tasks (:mod:`spacearm_lab.ray_engine`): on a local Ray by
default, on a cluster with ``--address``. The models take turns, so a sweep stopped early has as
many finished trials of each model as it can.

Why Ray core driving Optuna (and not Ray Tune): the pruning is Optuna's own (every trial's curve
in one Optuna storage, the same rule RL Baselines3 Zoo tunes with), the studies are plain Optuna
studies anyone can load (``optuna.load_study(study_name="snn_multimodal",
storage=JournalStorage(JournalFileBackend("runs/tuning/optuna.journal")))``), and Ray's base install
is all it needs.

Nothing is lost and nothing counted twice:

* a trial's run checkpoints as every training run does; a trial whose worker or node dies is run
  again by Ray (``--max-retries``) and continues from its newest complete checkpoint; the
  evaluation rates it reports again for steps already reported are ignored (Optuna keeps the
  first value of a step);
* one process owns the studies (an actor on the driver's node), so two trials never write the
  storage at once from different machines;
* the driver holds ``--out`` (:func:`sb3_snn.checkpoints.held`); started again after it died, it
  first continues the trials it left running (from their checkpoints, under their own trial
  numbers), then proposes new ones until every model has ``trials`` finished (complete or pruned)
  trials; a trial whose training raised is marked failed, not counted, and replaced.

Written to ``--out``: ``optuna.journal`` (the studies), ``sweep.json`` (the protocol, fixed when the
sweep starts), ``<model>/trial_<k>/`` (each trial's run folder, with its ``hyperparams.yml`` and
``train.log``), ``trials.csv`` (every trial of every model: state, objective, values, env steps,
wall time), ``trials.png`` (each model's objectives by trial), ``parameters.png`` (each objective
against each value), ``tuned.md`` (the trials and the chosen values per model, as tables),
``tuned.yml`` (per model the chosen
configuration by the selection rule, its hyperparameters block, train.py's fields and command, and
the ``top`` best) and ``compute.json`` (the trials' wall time and core-hours, every attempt's
demonstrations, training and evaluation included, and the sweep's wall time).

    python examples/tune.py                                   # the sweep of docs/tuning.md, on this machine
    python examples/tune.py --address auto                    # the same on the Ray cluster of this node
    python examples/tune.py --models snn_multimodal --trials 4 --budget 20000 --out runs/tune_look  # a quick look
    python examples/tune.py --out runs/tuning --report-only   # the report of a sweep so far, nothing trained
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import dataclasses
import hashlib
import json
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from sb3_snn import checkpoints
from spacearm_lab import progress, ray_engine, recipe, run_folder, train
from spacearm_lab.recipe import HYPERPARAMS
from spacearm_lab.search_space import SEARCH_SPACE, SearchSpace, load_search_space

#: The models by the names the sweep and the study use.
MODEL_NAMES = tuple(f"{policy}_{obs_mode}" for policy, obs_mode in recipe.MODELS)
#: The sweep's Optuna storage, one file of every model's study (Optuna's journal format).
JOURNAL = "optuna.journal"
#: The rate a trial reports for pruning: its deterministic lift rate in the evaluations during
#: training (``eval/lifted`` in TensorBoard), the objective's measure on fewer episodes.
PRUNING_FLAG = "lifted"
#: The final evaluation's rate a trial is ranked by (``summary.json``).
OBJECTIVE = "lifted_rate"
#: A trial's marker that it was pruned (so a trial run again after its tell was lost is not retrained).
PRUNED_MARK = "pruned.json"
#: The protocol keys a continued sweep must keep (``trials`` may grow).
FIXED_PROTOCOL = ("space_sha256", "hyperparams_sha256", "budget", "eval_episodes", "seed_base", "n_envs",
                  "demo_episodes", "checkpoint_every", "prune_eval_every", "prune_eval_episodes")


@dataclass
class SweepArgs:
    """Arguments of a sweep (each becomes a ``--flag``)."""

    out: Path = field(default=Path("runs/tuning"), metadata={"help": "sweep folder"})
    space: Path = field(default=SEARCH_SPACE, metadata={"help": "search-space YAML (parameters, sampler, "
                                                                "pruner, protocol)"})
    hyperparams: Path = field(default=HYPERPARAMS, metadata={"help": "the recipe whose values the trials replace"})
    models: tuple[str, ...] = field(default=MODEL_NAMES, metadata={"help": f"models to tune, among {list(MODEL_NAMES)}"})
    trials: int = field(default=0, metadata={"help": "finished trials per model (0: the space's sweep.trials)"})
    budget: int = field(default=0, metadata={"help": "env steps per trial (0: the space's sweep.budget)"})
    eval_episodes: int = field(default=0, metadata={"help": "episodes of the objective (0: the space's sweep.eval_episodes)"})
    n_envs: int = field(default=train.TrainArgs.n_envs, metadata={"help": "training envs per trial"})
    demo_episodes: int = field(default=train.TrainArgs.demo_episodes,
                               metadata={"help": "scripted-expert episodes each trial starts from"})
    checkpoint_every: int = field(default=train.TrainArgs.checkpoint_every,
                                  metadata={"help": "env steps between a trial's checkpoints"})
    workers: int = field(default=0, metadata={"help": "trials at once (0: the Ray cluster's CPUs / --cpus-per-trial)"})
    cpus_per_trial: int = field(default=1, metadata={"help": "CPUs Ray gives each trial (its torch threads)"})
    address: str = field(default=ray_engine.LOCAL, metadata={"help": "Ray: 'local' starts one on this machine; "
                                                                     "'auto' or an address joins a cluster"})
    max_retries: int = field(default=3, metadata={"help": "times a trial whose worker or node died is run again "
                                                          "(from its checkpoint)"})
    max_failures: int = field(default=3, metadata={"help": "trials whose training raised, in all, before the sweep stops"})
    timeout: int = field(default=0, metadata={"help": "seconds after which this run of the sweep starts no more trials; "
                                                      "the trials in flight finish, and the same command continues "
                                                      "the sweep (Optuna's timeout; 0: none)"})
    report_only: bool = field(default=False, metadata={"help": "write the report of the sweep in --out (its table, "
                                                               "tuned.yml, figures) from its journal and train "
                                                               "nothing; no Ray needed, a running sweep may go on"})


def parse_args(argv: list[str] | None = None) -> SweepArgs:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for f in dataclasses.fields(SweepArgs):
        flag = "--" + f.name.replace("_", "-")
        if f.name == "models":
            parser.add_argument(flag, nargs="+", default=list(f.default), help=f.metadata["help"])
            continue
        if str(f.type) == "bool":
            parser.add_argument(flag, action="store_true", help=f.metadata["help"])
            continue
        kind = {"int": int, "Path": Path, "str": str}[str(f.type)]
        parser.add_argument(flag, type=kind, default=f.default, help=f.metadata["help"] + " (default: %(default)s)")
    values = vars(parser.parse_args(argv))
    args = SweepArgs(**{**values, "models": tuple(values["models"])})
    problems = argument_problems(args)
    if problems:
        parser.error("; ".join(problems))
    return args


def argument_problems(args: SweepArgs) -> list[str]:
    """What is wrong with ``args``, each naming the flag and what it allows (empty: nothing)."""
    problems = []
    unknown = [m for m in args.models if m not in MODEL_NAMES]
    if unknown or not args.models or len(set(args.models)) != len(args.models):
        problems.append(f"--models must be distinct names among {list(MODEL_NAMES)}, got {list(args.models)}")
    for name, floor in (("trials", 0), ("budget", 0), ("eval_episodes", 0), ("workers", 0), ("max_retries", 0),
                        ("max_failures", 0), ("n_envs", 1), ("cpus_per_trial", 1), ("checkpoint_every", 1),
                        ("demo_episodes", 0), ("timeout", 0)):
        value = getattr(args, name)
        if not isinstance(value, int) or isinstance(value, bool) or value < floor:
            problems.append(f"--{name.replace('_', '-')} must be an integer >= {floor}, got {value!r}")
    for name in ("space", "hyperparams"):
        if not Path(getattr(args, name)).is_file():
            problems.append(f"--{name} {getattr(args, name)}: no such file")
    return problems


@dataclass(frozen=True)
class Protocol:
    """What every trial of a sweep shares: fixed when the sweep starts (``sweep.json``)."""

    models: tuple[str, ...]
    trials: int
    budget: int
    eval_episodes: int
    seed_base: int
    top: int
    n_envs: int
    demo_episodes: int
    checkpoint_every: int
    prune_eval_every: int
    prune_eval_episodes: int
    space_sha256: str
    hyperparams_sha256: str

    @classmethod
    def of(cls, args: SweepArgs, space: SearchSpace) -> Protocol:
        sweep = space.sweep
        return cls(models=tuple(args.models), trials=args.trials or sweep["trials"], budget=args.budget or sweep["budget"],
                   eval_episodes=args.eval_episodes or sweep["eval_episodes"], seed_base=sweep["seed_base"],
                   top=sweep["top"], n_envs=args.n_envs, demo_episodes=args.demo_episodes,
                   checkpoint_every=args.checkpoint_every, prune_eval_every=sweep["prune_eval_every"],
                   prune_eval_episodes=sweep["prune_eval_episodes"], space_sha256=_sha256(args.space),
                   hyperparams_sha256=_sha256(args.hyperparams))


def _sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def check_protocol(out: Path, protocol: Protocol) -> None:
    """Record the protocol in ``out/sweep.json``, or check a continued sweep keeps it.

    :raises SystemExit: naming what differs from the sweep already in ``out``
    """
    path = out / "sweep.json"
    mine = dataclasses.asdict(protocol)
    if path.is_file():
        earlier = checkpoints.load_json(path)
        changed = [k for k in FIXED_PROTOCOL if earlier.get(k) != mine[k]]
        if changed:
            raise SystemExit(f"--out {out} holds a sweep with another protocol ({', '.join(changed)} differ): "
                             "continue it with its own settings, or choose another --out")
        mine["models"] = list(dict.fromkeys([*earlier.get("models", []), *protocol.models]))
    checkpoints.save_json(mine, path)


# --- the studies' owner (a Ray actor on the driver's node) -------------------------------------

class StudyBroker:
    """Owns every model's Optuna study (one journal file): proposes trials, records their reports
    and results, decides pruning. Run as a Ray actor, so one process writes the storage."""

    def __init__(self, journal: str, space_path: str, models: Sequence[str]) -> None:
        import optuna
        from optuna.storages import JournalStorage
        from optuna.storages.journal import JournalFileBackend

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        self.space = load_search_space(space_path)
        storage = JournalStorage(JournalFileBackend(journal))
        self.studies = {model: optuna.create_study(study_name=model, storage=storage, direction="maximize",
                                                   sampler=_sampler(self.space), pruner=_pruner(self.space),
                                                   load_if_exists=True) for model in models}

    def _trial(self, model: str, number: int) -> Any:
        import optuna

        study = self.studies[model]
        frozen = study._storage.get_trial(study._storage.get_trial_id_from_study_id_trial_number(
            study._study_id, number))
        return optuna.trial.Trial(study, frozen._trial_id)

    def counts(self, model: str) -> dict[str, list[int]]:
        """Trial numbers by state: ``finished`` (complete or pruned), ``running``, ``failed``."""
        from optuna.trial import TrialState

        trials = self.studies[model].get_trials(deepcopy=False)
        return {"finished": [t.number for t in trials if t.state in (TrialState.COMPLETE, TrialState.PRUNED)],
                "running": [t.number for t in trials if t.state == TrialState.RUNNING],
                "failed": [t.number for t in trials if t.state == TrialState.FAIL]}

    def ask(self, model: str) -> tuple[int, dict[str, Any]]:
        """A new trial of ``model``: its number and values (drawn by the sampler of that number, :func:`_sampler`)."""
        study = self.studies[model]
        study.sampler = _sampler(self.space, len(study.get_trials(deepcopy=False)))
        trial = study.ask()
        return trial.number, self.space.suggest(trial, model.split("_")[0])

    def values(self, model: str, number: int) -> dict[str, Any]:
        """The values of trial ``number`` (one left running by an earlier driver)."""
        return dict(self._trial(model, number).params)

    def report(self, model: str, number: int, step: int, value: float) -> bool:
        """Record trial ``number``'s evaluation rate at ``step`` env steps; whether to prune it.
        A step reported before (a trial run again from a checkpoint) keeps its first value."""
        import warnings

        trial = self._trial(model, number)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")   # Optuna's warning for a step already reported
            trial.report(float(value), int(step))
        return bool(trial.should_prune())

    def tell(self, model: str, number: int, result: Mapping[str, Any]) -> None:
        """Finish trial ``number`` with ``result`` (``state`` complete | pruned | failed, and attributes)."""
        from optuna.trial import TrialState

        trial = self._trial(model, number)
        for key, value in result.items():
            if key not in ("state", "value"):
                trial.set_user_attr(key, value)
        state = {"complete": TrialState.COMPLETE, "pruned": TrialState.PRUNED, "failed": TrialState.FAIL}[result["state"]]
        self.studies[model].tell(number, result.get("value") if state == TrialState.COMPLETE else None, state=state,
                                 skip_if_finished=True)

    def table(self, model: str) -> list[dict[str, Any]]:
        """Every trial of ``model``: number, state, objective, values, attributes, last report."""
        from optuna.trial import TrialState

        rows = []
        for t in self.studies[model].get_trials(deepcopy=False):   # (Optuna gives a pruned trial its last report as value)
            last = max(t.intermediate_values) if t.intermediate_values else None
            rows.append({"model": model, "trial": t.number, "state": t.state.name.lower(),
                         "objective": t.value if t.state == TrialState.COMPLETE else None,
                         "last_report_step": last, "last_report": t.intermediate_values.get(last) if last is not None
                         else None, "reports": len(t.intermediate_values),
                         **{f"param/{k}": v for k, v in t.params.items()}, **dict(t.user_attrs)})
        return rows


def _sampler(space: SearchSpace, trial: int = 0) -> Any:
    """The space's Optuna sampler for trial number ``trial``: its ``seed`` (if any) plus ``trial``.

    A sampler's draws depend on its random state, which a restarted driver would otherwise start
    again from the seed, proposing the configurations the first driver already proposed. Seeded
    per trial number, trial ``k``'s draw depends only on the seed, ``k`` and the trials before it,
    however many drivers the sweep took (and trial ``k`` of two models draws their shared values
    alike while the sampler is random). A ``ValueError`` names the file and the setting Optuna refused.
    """
    import optuna

    kinds = {"tpe": optuna.samplers.TPESampler, "random": optuna.samplers.RandomSampler}
    settings = dict(space.sampler)
    if settings.get("seed") is not None:
        settings["seed"] = int(settings["seed"]) + trial
    return _built(space, "sampler", kinds[space.sampler["type"]], settings)


def _pruner(space: SearchSpace) -> Any:
    """The space's Optuna pruner (``threshold``: a floor, a trial whose rate is below ``lower``
    after its warm-up steps stops); a ``ValueError`` names the file and the setting Optuna refused."""
    import optuna

    kinds = {"none": optuna.pruners.NopPruner, "threshold": optuna.pruners.ThresholdPruner,
             "median": optuna.pruners.MedianPruner}
    return _built(space, "pruner", kinds[space.pruner["type"]], space.pruner)


def _built(space: SearchSpace, block: str, kind: Any, settings: Mapping[str, Any]) -> Any:
    try:
        return kind(**{k: v for k, v in settings.items() if k != "type"})
    except (TypeError, ValueError) as error:
        raise ValueError(f"{space.path}: {block} {dict(settings)}: {error}") from None


# --- one trial (a Ray task) --------------------------------------------------------------------

def trial_dir(out: Path, model: str, number: int) -> Path:
    """The run folder of trial ``number`` of ``model``."""
    return Path(out) / model / f"trial_{number:03d}"


class _Pruned(Exception):
    """Raised from a trial's outcome hook to stop its training (the pruner said so)."""


def run_trial(spec: Mapping[str, Any], broker: Any) -> dict[str, Any]:
    """Train and evaluate one trial in its folder (continuing it from a checkpoint if it has one).

    :param spec: ``out``, ``model``, ``number``, ``values`` (the trial's), ``protocol`` (a
        :class:`Protocol` as a dict), ``space`` and ``hyperparams`` (paths), ``cpus``
    :param broker: the :class:`StudyBroker` actor the evaluation rates are reported to
    :return: ``state`` (complete | pruned), ``value`` (the objective, complete only) and attributes
    """
    folder = trial_dir(Path(spec["out"]), spec["model"], int(spec["number"]))
    folder.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    try:
        result = _run_trial(spec, broker, folder)
    finally:   # every attempt's time, the demonstrations and evaluations included (a killed attempt's is lost)
        spent = run_folder.add_times(folder / TRIAL_TIME, wall_s=time.perf_counter() - start)["wall_s"]
    return {**result, "trial_wall_s": round(spent, 1)}


#: A trial's own file of the wall time its attempts took, in all.
TRIAL_TIME = "trial_time.json"


def _run_trial(spec: Mapping[str, Any], broker: Any, folder: Path) -> dict[str, Any]:
    import ray

    model, number, protocol = spec["model"], int(spec["number"]), spec["protocol"]
    policy, obs_mode = model.split("_")
    attributes = {"seed": protocol["seed_base"] + number, "run_dir": str(folder)}
    if (folder / "summary.json").is_file():     # trained and evaluated; the driver never heard
        return _complete(folder, attributes)
    if (folder / PRUNED_MARK).is_file():
        return {"state": "pruned", **attributes, **checkpoints.load_json(folder / PRUNED_MARK)}
    space = load_search_space(spec["space"])
    config, train_fields = space.apply(spec["values"], recipe.load_hyperparams(spec["hyperparams"]), policy)
    hyperparams = recipe.save_hyperparams(config, folder / "hyperparams.yml")
    args = train.TrainArgs(policy=policy, obs_mode=obs_mode, seed=attributes["seed"], out=folder,
                           total_timesteps=protocol["budget"], n_envs=protocol["n_envs"],
                           eval_episodes=protocol["eval_episodes"], demo_episodes=protocol["demo_episodes"],
                           checkpoint_every=protocol["checkpoint_every"], hyperparams=hyperparams,
                           periodic_eval_every=protocol["prune_eval_every"],
                           periodic_eval_episodes=protocol["prune_eval_episodes"],
                           progress=False, quiet=True, torch_threads=int(spec.get("cpus", 1)),
                           physics_threads=int(spec.get("cpus", 1)), **train_fields)
    last: dict[str, int] = {}

    def report(steps: int, rates: dict[str, float]) -> None:
        if PRUNING_FLAG in rates:
            last["step"] = steps
            if ray.get(broker.report.remote(model, number, steps, rates[PRUNING_FLAG])):
                raise _Pruned

    with open(folder / "train.log", "a", buffering=1) as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
        try:
            code = train.continue_or_start(args, on_evaluation=report)
        except _Pruned:
            mark = {"pruned_at_step": last["step"]}
            checkpoints.save_json(mark, folder / PRUNED_MARK)
            return {"state": "pruned", **attributes, **mark}
    if code != 0:
        raise RuntimeError(f"trial {number} of {model}: training exited with {code} (see {folder / 'train.log'})")
    return _complete(folder, attributes)


def _complete(folder: Path, attributes: dict[str, Any]) -> dict[str, Any]:
    summary = checkpoints.load_json(folder / "summary.json")
    return {"state": "complete", "value": float(summary[OBJECTIVE]), **attributes, "env_steps": summary["env_steps"],
            "wall_s": summary["wall_s"], "final_stage": summary["final_stage"]}


# --- the driver ----------------------------------------------------------------------------------

def main(argv: list[str] | None = None) -> int:
    """Parse the command line and run the sweep (:func:`sweep`); the exit code."""
    return sweep(parse_args(argv))


def sweep(args: SweepArgs) -> int:
    """Run (or continue) the sweep of ``args`` until every model has its trials, or until
    ``args.timeout`` has passed and the trials in flight have finished; the exit code (0; 2 when
    ``--out`` is in use or holds another protocol; 1 after ``--max-failures`` failed trials; 130
    when interrupted, the trials in flight left to continue from their checkpoints)."""
    problems = argument_problems(args)
    if problems:
        print("; ".join(problems), file=sys.stderr)
        return 2
    if args.report_only:
        return report_only(args)
    ray_engine.require_ray()
    _require_optuna("tuning")
    try:
        space = load_search_space(args.space)
        _sampler(space), _pruner(space)
    except ValueError as error:
        print(error, file=sys.stderr)
        return 2
    protocol = Protocol.of(args, space)
    with checkpoints.held(args.out) as mine:
        if not mine:
            print(f"--out {args.out} is in use by another sweep ({checkpoints.holder(args.out)})", file=sys.stderr)
            return 2
        try:
            check_protocol(args.out, protocol)
        except SystemExit as error:
            print(error, file=sys.stderr)
            return 2
        try:
            return _drive(args, space, protocol)
        except KeyboardInterrupt:   # the trials in flight keep their checkpoints; the next run resumes them
            print(f"interrupted: the finished trials are in {args.out / JOURNAL}, the ones in flight continue from "
                  f"their checkpoints; continue with the same command:\n  python examples/tune.py "
                  f"{' '.join(sys.argv[1:]) if sys.argv[1:] else ''}".rstrip(), file=sys.stderr)
            return 130


def report_only(args: SweepArgs) -> int:
    """The report of the sweep in ``args.out`` from its journal, in this process (no Ray, nothing
    trained; the sweep's wall time is the one its drivers recorded); the exit code (2: no sweep there)."""
    _require_optuna("the report")
    if not (args.out / "sweep.json").is_file() or not (args.out / JOURNAL).is_file():
        print(f"--report-only: no sweep in {args.out} (no sweep.json and {JOURNAL})", file=sys.stderr)
        return 2
    space = load_search_space(args.space)
    broker = StudyBroker(str(args.out / JOURNAL), str(args.space), every_model(args.out))
    compute = args.out / "compute.json"
    wall = float(checkpoints.load_json(compute)["sweep_wall_s"]) if compute.is_file() else 0.0
    write_report(args.out, broker.table, checkpoints.load_json(args.out / "sweep.json")["top"], wall,
                 args.cpus_per_trial, _train_fields(space))
    print(f"wrote {args.out / 'trials.csv'}, {args.out / 'tuned.yml'}, {args.out / 'tuned.md'}, "
          f"{args.out / 'compute.json'} and the figures")
    return 0


def _require_optuna(what: str) -> None:
    """:raises SystemExit: naming ``what`` needs Optuna and the extra that installs it, without Optuna."""
    try:
        import optuna  # noqa: F401
    except ImportError:
        raise SystemExit(f"{what} needs Optuna, in the 'ray' optional extra: {ray_engine.INSTALL_HINT}") from None


def _train_fields(space: SearchSpace) -> list[str]:
    """The ``TrainArgs`` fields the search space sets (its ``train.`` targets)."""
    return sorted({t.split(".", 1)[1] for p in space.parameters for t in p.targets if t.startswith("train.")})


def _drive(args: SweepArgs, space: SearchSpace, protocol: Protocol) -> int:
    driver = _Driver(args, space, protocol)
    while True:
        driver.fill()
        if not driver.pending:
            break
        if not driver.collect_one():
            return 1
    driver.report()
    print(f"wrote {args.out / 'trials.csv'}, {args.out / 'tuned.yml'}, {args.out / 'compute.json'}")
    left = {m: protocol.trials - driver.finished[m] for m in protocol.models if driver.finished[m] < protocol.trials}
    if left:
        print(f"--timeout {args.timeout} s passed: no more trials started in this run; still to run: "
              + ", ".join(f"{m} {n}" for m, n in left.items())
              + f"; continue with the same command:\n  python examples/tune.py {' '.join(sys.argv[1:])}".rstrip())
    return 0


class _Driver:
    """The sweep's loop state: the broker, the trials in flight, the finished counts per model."""

    #: The driver's clock (seconds): its wall time and ``--timeout`` (a test gives its own).
    clock = staticmethod(time.perf_counter)

    def __init__(self, args: SweepArgs, space: SearchSpace, protocol: Protocol) -> None:
        self.args, self.protocol = args, protocol
        self.train_fields = _train_fields(space)
        self.ray = ray = ray_engine.connect(args.address, num_cpus=None)
        self.start = self.clock()
        compute = args.out / "compute.json"
        self.earlier_wall = float(checkpoints.load_json(compute)["sweep_wall_s"]) if compute.is_file() else 0.0
        self.broker = ray.remote(StudyBroker).options(
            num_cpus=0, max_restarts=-1, max_task_retries=-1, scheduling_strategy=ray_engine.pinned_here(),
        ).remote(str((args.out / JOURNAL).resolve()), str(Path(args.space).resolve()), every_model(args.out))
        self.remote_trial = ray.remote(run_trial).options(num_cpus=args.cpus_per_trial, max_retries=args.max_retries,
                                                          retry_exceptions=False)
        self.workers = args.workers or max(1, ray_engine.cluster_cpus() // args.cpus_per_trial)
        counts = {m: ray.get(self.broker.counts.remote(m)) for m in protocol.models}
        # Trials an earlier driver left running continue first, from their folders, under their numbers.
        self.orphans = {m: list(counts[m]["running"]) for m in protocol.models}
        self.finished = {m: len(counts[m]["finished"]) for m in protocol.models}
        self.pending: dict[Any, tuple[str, int]] = {}
        self.failures = 0
        # the sweep's own progress over every model's trials (its ETA from the trials' mean duration)
        self.overall = progress.JobsProgress("sweep", protocol.trials * len(protocol.models), "trials", self.workers,
                                             initial=self._finished_in_all(), clock=self.clock)
        left = sum(map(len, self.orphans.values()))
        print(f"tuning {', '.join(protocol.models)}: {protocol.trials} trials each of {protocol.budget} env steps, "
              f"{self.workers} at once on Ray ({args.address}); finished so far: "
              + ", ".join(f"{m} {self.finished[m]}" for m in protocol.models)
              + (f"; continuing {left} left running" if left else ""), flush=True)

    def _finished_in_all(self) -> int:
        """The finished trials of every model, each model's counted up to its ``trials``."""
        return sum(min(n, self.protocol.trials) for n in self.finished.values())

    def _in_flight(self, model: str) -> int:
        return sum(1 for m, _ in self.pending.values() if m == model)

    def fill(self) -> None:
        """Start trials until ``workers`` are in flight or every model has its trials (the model with
        the fewest finished and running trials first; trials left running by a dead driver before new ones),
        none once ``--timeout`` has passed."""
        protocol = self.protocol
        if self.args.timeout and self.clock() - self.start >= self.args.timeout:
            self.overall.stop_starting()
            return
        while len(self.pending) < self.workers:
            wanting = [m for m in protocol.models
                       if self.finished[m] + self._in_flight(m) < protocol.trials or self.orphans[m]]
            if not wanting:
                return
            model = min(wanting, key=lambda m: (self.finished[m] + self._in_flight(m), protocol.models.index(m)))
            if self.orphans[model]:
                number = self.orphans[model].pop(0)
                values = self.ray.get(self.broker.values.remote(model, number))
            else:
                number, values = self.ray.get(self.broker.ask.remote(model))
            spec = {"out": str(self.args.out.resolve()), "model": model, "number": number, "values": values,
                    "protocol": dataclasses.asdict(protocol), "space": str(Path(self.args.space).resolve()),
                    "hyperparams": str(Path(self.args.hyperparams).resolve()), "cpus": self.args.cpus_per_trial}
            ref = self.remote_trial.remote(spec, self.broker)
            self.pending[ref] = (model, number)
            self.overall.started(ref)

    def collect_one(self) -> bool:
        """Wait for a trial, tell the study, write the report; ``False`` once ``--max-failures`` is passed."""
        done = ray_engine.wait_one(list(self.pending))
        model, number = self.pending.pop(done)
        try:
            result = self.ray.get(done)
        except Exception as error:   # the trial raised, or its worker died more than --max-retries times
            self.failures += 1
            self.overall.failed(done)
            self.ray.get(self.broker.tell.remote(model, number, {"state": "failed", "error": str(error)[-2000:]}))
            last_line = str(error).strip().splitlines()[-1] if str(error).strip() else ""
            print(f"{model} trial {number}: failed ({type(error).__name__}; {self.failures} of --max-failures "
                  f"{self.args.max_failures}): {last_line}", file=sys.stderr)
            if self.failures > self.args.max_failures:
                for ref in self.pending:
                    self.ray.cancel(ref, force=True)
                self.report()
                return False
            return True
        self.ray.get(self.broker.tell.remote(model, number, result))
        self.finished[model] += 1
        outcome = (f"objective {result['value']:.2f}" if result["state"] == "complete"
                   else f"pruned at {result['pruned_at_step']} steps")
        print(f"{model} trial {number}: {outcome} ({self.finished[model]}/{self.protocol.trials})", flush=True)
        self.overall.finished(done, self._finished_in_all())
        print(self.overall.line(), flush=True)
        self.report()   # after every finished trial, so a driver killed later loses no figure
        return True

    def report(self) -> None:
        write_report(self.args.out, lambda model: self.ray.get(self.broker.table.remote(model)), self.protocol.top,
                     self.earlier_wall + self.clock() - self.start, self.args.cpus_per_trial, self.train_fields)


# --- the report ----------------------------------------------------------------------------------

def every_model(out: Path) -> list[str]:
    """The models of the sweep in ``out`` (``sweep.json``), this session's and earlier ones'."""
    return list(checkpoints.load_json(Path(out) / "sweep.json")["models"])


def write_report(out: Path, table: Any, top: int, wall_s: float, cpus_per_trial: int,
                 train_fields: Sequence[str]) -> None:
    """``trials.csv``, ``tuned.yml``, ``tuned.md``, ``compute.json`` and the figures of every model
    the sweep folder holds.

    :param table: ``table(model)``, the model's trials (:meth:`StudyBroker.table`)
    :param wall_s: the sweep's wall time over all its sessions
    """
    models = every_model(out)
    # each trial's folder relative to the sweep's (the folder is the sweep's to move: a commit, a copy)
    rows = [{**row, "run_dir": trial_dir(Path(), row["model"], row["trial"]).as_posix()}
            for m in models for row in table(m)]
    write_trials(rows, out / "trials.csv")
    plot_trials(rows, out / "trials.png")
    plot_parameters(rows, out / "parameters.png")
    tuned = choose(rows, top, train_fields, out)
    checkpoints.atomic_write(out / "tuned.yml", lambda tmp: Path(tmp).write_text(yaml.safe_dump(tuned, sort_keys=False)))
    checkpoints.atomic_write(out / "tuned.md", lambda tmp: Path(tmp).write_text(tuned_markdown(rows, tuned)))
    trial_s = sum(float(r.get("trial_wall_s") or 0.0) for r in rows)
    checkpoints.save_json({"sweep_wall_s": round(wall_s, 1),
                           "trials_wall_s": round(trial_s, 1),
                           "trials_core_hours": round(trial_s * cpus_per_trial / 3600, 3),
                           "ppo_wall_s": round(sum(float(r.get("wall_s") or 0.0) for r in rows), 1),
                           "trials": {m: sum(1 for r in rows if r["model"] == m and r["state"] in ("complete", "pruned"))
                                      for m in models}}, out / "compute.json")


def write_trials(rows: list[dict[str, Any]], path: Path) -> None:
    """Every trial as one CSV row (the union of the rows' columns; a missing value is empty)."""
    columns = list(dict.fromkeys(k for r in rows for k in r))
    def write(tmp: str) -> None:
        with open(tmp, "w", newline="") as f:
            writer = csv.DictWriter(f, columns, restval="")
            writer.writeheader()
            writer.writerows({k: json.dumps(v) if isinstance(v, (list, dict)) else v for k, v in r.items()} for r in rows)
    checkpoints.atomic_write(path, write)


def plot_trials(rows: list[dict[str, Any]], path: Path) -> None:
    """``trials.png``: per model, each completed trial's objective by trial number (the chosen one
    ringed) and each pruned trial's last reported rate at the bottom; the spread a sweep found."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    models = list(dict.fromkeys(r["model"] for r in rows))
    if not models:
        return
    fig, axes = plt.subplots(1, len(models), figsize=(3.2 * len(models), 3.2), sharey=True, squeeze=False)
    for ax, model in zip(axes[0], models, strict=True):
        mine = [r for r in rows if r["model"] == model]
        done = [r for r in mine if r["state"] == "complete"]
        pruned = [r for r in mine if r["state"] == "pruned"]
        ax.plot([r["trial"] for r in done], [r["objective"] for r in done], "o", color="tab:blue", label="complete")
        ax.plot([r["trial"] for r in pruned], [r["last_report"] or 0.0 for r in pruned], "x", color="tab:gray",
                label="pruned (last rate)")
        if done:
            best = max(done, key=lambda r: (r["objective"], -r["trial"]))
            ax.plot([best["trial"]], [best["objective"]], "o", mfc="none", mec="tab:red", ms=12, label="chosen")
        ax.set(title=model, xlabel="trial", ylim=(-0.05, 1.05))
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))   # trials are numbered
    axes[0][0].set_ylabel("lift rate (objective)")
    axes[0][0].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    checkpoints.atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=80, format="png"))
    plt.close(fig)


def plot_parameters(rows: list[dict[str, Any]], path: Path) -> None:
    """``parameters.png``: for each parameter, every completed trial's objective against its value,
    one colour per model (a pruned trial as a cross at its last reported rate); where the search
    found its good configurations, and how flat the objective is around them."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(dict.fromkeys(k[len("param/"):] for r in rows for k in r if k.startswith("param/")))
    models = list(dict.fromkeys(r["model"] for r in rows))
    if not names:
        return
    columns = 4
    fig, axes = plt.subplots(-(-len(names) // columns), columns, figsize=(3.0 * columns, 2.5 * -(-len(names) // columns)),
                             sharey=True, squeeze=False)
    for ax, name in zip(axes.ravel()[:len(names)], names, strict=True):
        key = f"param/{name}"
        drawn = [r for r in rows if key in r and r["state"] in ("complete", "pruned")]
        values = [r[key] for r in drawn]
        # a categorical with an "off" choice (None) on a categorical axis, every value as its label
        as_text = any(v is None or isinstance(v, str) for v in values)
        order = sorted({v for v in values if v is not None}, key=str) + ([None] if None in values else [])
        for value in order if as_text else []:   # the categories in a fixed order, whoever drew them first
            ax.plot([_fmt_value(value)], [np.nan])
        for k, model in enumerate(models):
            done = [r for r in drawn if r["model"] == model and r["state"] == "complete"]
            pruned = [r for r in drawn if r["model"] == model and r["state"] == "pruned"]
            ax.plot([_fmt_value(r[key]) if as_text else r[key] for r in done], [r["objective"] for r in done], "o",
                    ms=4, color=f"C{k}", alpha=0.8, label=model)
            ax.plot([_fmt_value(r[key]) if as_text else r[key] for r in pruned],
                    [r["last_report"] or 0.0 for r in pruned], "x", ms=4, color=f"C{k}", alpha=0.6)
        numbers = [v for v in values if not as_text]
        if numbers and min(numbers) > 0 and max(numbers) / min(numbers) > 50:
            ax.set_xscale("log")
        ax.set(title=name, ylim=(-0.05, 1.05))
        ax.tick_params(labelsize=7)
    for ax in axes.ravel()[len(names):]:
        ax.axis("off")
    for ax in axes[:, 0]:
        ax.set_ylabel("lift rate")
    axes[0][0].legend(fontsize=6, loc="lower left")
    fig.suptitle("objective by value (dots: completed trials; crosses: pruned, at their last rate)", fontsize=9)
    fig.tight_layout()
    checkpoints.atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=80, format="png"))
    plt.close(fig)


def tuned_markdown(rows: list[dict[str, Any]], tuned: Mapping[str, Any]) -> str:
    """``tuned.md``: per model its trials (finished, complete, pruned, failed; the best and median
    objective) and the chosen configuration's values side by side, as snippet sections
    (``trials``, ``chosen``) a docs page includes."""
    models = list(dict.fromkeys(r["model"] for r in rows))
    lines = ["# The sweep's trials and the chosen configurations", "",
             "<!-- --8<-- [start:trials] -->",
             "| model | finished | complete | pruned | failed | best objective (trial) | median objective | top objectives |",
             "|---|---|---|---|---|---|---|---|"]
    for model in models:
        mine = [r for r in rows if r["model"] == model]
        states = {state: sum(r["state"] == state for r in mine) for state in ("complete", "pruned", "fail")}
        objectives = [r["objective"] for r in mine if r["state"] == "complete"]
        chosen = tuned.get(model)
        best = f"{chosen['objective']:.2f} ({chosen['trial']})" if chosen else "-"
        top = ", ".join(f"{c['objective']:.2f}" for c in chosen["top"]) if chosen else "-"
        median = f"{float(np.median(objectives)):.2f}" if objectives else "-"
        lines.append(f"| {model} | {states['complete'] + states['pruned']} | {states['complete']} | {states['pruned']} | "
                     f"{states['fail']} | {best} | {median} | {top} |")
    lines += ["<!-- --8<-- [end:trials] -->", "", "<!-- --8<-- [start:chosen] -->",
              "| value | " + " | ".join(m for m in models if m in tuned) + " |",
              "|---|" + "---|" * sum(m in tuned for m in models)]
    names = list(dict.fromkeys(k for m in models if m in tuned for k in tuned[m]["values"]))
    for name in names:
        cells = [_fmt_value(tuned[m]["values"].get(name, "-")) for m in models if m in tuned]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines.append("<!-- --8<-- [end:chosen] -->")
    return "\n".join(lines) + "\n"


def _fmt_value(value: Any) -> str:
    if value is None:
        return "off"
    if isinstance(value, float):
        return f"{value:.3g}"
    return str(value)


def load_tuned(path: str | Path) -> dict[str, dict[str, Any]]:
    """``tuned.yml`` (what :func:`choose` wrote): model -> its chosen configuration.

    :raises ValueError: naming the file, when it is not such a file
    """
    path = Path(path)
    try:
        tuned = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ValueError(f"{path}: not a readable tuned.yml ({error})") from None
    tuned = {} if tuned is None else tuned
    if not isinstance(tuned, dict) or not all(isinstance(c, dict) and isinstance(c.get("hyperparams"), dict)
                                              and isinstance(c.get("train"), dict) for c in tuned.values()):
        raise ValueError(f"{path}: a tuned.yml maps each model to its 'hyperparams' and 'train' mappings "
                         "(written by examples/tune.py)")
    unknown = sorted(set(tuned) - set(MODEL_NAMES))
    if unknown:
        raise ValueError(f"{path}: unknown models {unknown}; models are among {list(MODEL_NAMES)}")
    return tuned


def tuned_configuration(tuned: Mapping[str, Any], model: str, rank: int = 1) -> dict[str, Any]:
    """The ``rank``-th best configuration of ``model`` in ``tuned`` (:func:`load_tuned`; 1: the chosen one).

    :raises ValueError: naming the model and the ranks ``tuned`` holds for it
    """
    if model not in tuned:
        raise ValueError(f"no tuned configuration of {model} (tuned: {sorted(tuned)})")
    ranked = tuned[model].get("top") or [tuned[model]]
    if not isinstance(rank, int) or not 1 <= rank <= len(ranked):
        raise ValueError(f"rank must be 1-{len(ranked)} for {model} (its top configurations), got {rank!r}")
    chosen = ranked[rank - 1]
    if not isinstance(chosen.get("hyperparams"), dict) or not isinstance(chosen.get("train"), dict):
        raise ValueError(f"{model}'s configuration of rank {rank} lacks its 'hyperparams' and 'train' mappings")
    return chosen


def choose(rows: list[dict[str, Any]], top: int, train_fields: Sequence[str], out: Path) -> dict[str, Any]:
    """Per model, the selection rule applied to its completed trials: the highest objective, ties to
    the earlier trial. Each model's entry is its chosen trial (:func:`_configuration`) with ``top``, the
    ``top`` best in order (the chosen first), each a configuration of the same form.

    :param train_fields: the ``TrainArgs`` fields the search space sets (its ``train.`` targets)
    :param out: the sweep folder the rows' ``run_dir`` are relative to
    """
    tuned: dict[str, Any] = {}
    for model in dict.fromkeys(r["model"] for r in rows):
        completed = sorted((r for r in rows if r["model"] == model and r["state"] == "complete"),
                           key=lambda r: (-r["objective"], r["trial"]))
        if completed:
            ranked = [_configuration(model, r, train_fields, out) for r in completed[:top]]
            tuned[model] = {**ranked[0], "top": ranked}
    return tuned


def _configuration(model: str, row: Mapping[str, Any], train_fields: Sequence[str], out: Path) -> dict[str, Any]:
    """One trial as a configuration: trial, objective, values, its hyperparameters block, the
    ``TrainArgs`` fields it set and the ``train.py`` command that trains it again (from where the
    sweep was started)."""
    policy, obs_mode = model.split("_")
    folder = Path(out) / row["run_dir"]
    trained = checkpoints.load_json(folder / "args.json")
    fields = {k: trained[k] for k in train_fields}
    flags = [f"--policy {policy}", f"--obs-mode {obs_mode}", f"--hyperparams {folder / 'hyperparams.yml'}",
             *(f"--{k.replace('_', '-')} {v}" for k, v in fields.items())]
    return {"trial": row["trial"], "objective": row["objective"],
            "values": {k.split("/", 1)[1]: v for k, v in row.items() if k.startswith("param/")},
            "hyperparams": recipe.load_hyperparams(folder / "hyperparams.yml")[policy], "train": fields,
            "command": "python examples/train.py " + " ".join(flags)}


if __name__ == "__main__":
    sys.exit(main())
