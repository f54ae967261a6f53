"""The paper's experiment: SNN and ANN, multimodal and unimodal input, many seeds, with statistics.

For every (policy, obs_mode, seed) it trains with :func:`spacearm_lab.train.train` (the curriculum on, the
training distribution: every variant, every range), evaluates the final model with
:func:`spacearm_lab.evaluate.evaluate` in every named condition of :mod:`gym_spacearm.conditions`
(``--trials`` x ``--eval-envs`` episodes each, seeds from 1,000,000: never seen in training) with
deterministic actions, the primary protocol fixed before the runs, and once more in the training
condition with sampled actions (``default_stochastic``, the secondary: the behaviour training saw),
then writes, in ``--out``:

* ``runs.csv``: one row per run (env steps, PPO wall time and the whole run's wall and core seconds
  over its attempts, from its ``run_time.json``, per condition approach / grasp / lift / held
  rates, one inference's energy both ways with its operation counts and rates, time to 80 %, the
  final policy's action noise ``action_std``);
* ``curves.csv``: every run's training-time curves (approach / grasp / lift rates over the last 100
  episodes and the mean return, at each rollout end), what the learning curves are drawn from;
* ``stats.json`` / ``stats.md`` (:mod:`spacearm_lab.stats`): per model mean and IQM with 95 % bootstrap
  intervals, the probability of improvement for each of the paper's claims and the verdict, the
  energy saving both ways with its interval, the time to 80 % training-time lift success, the
  runs' compute (core-hours);
* ``learning_curves.png``: training-time lift rate per model, IQM across runs with 95 % bands;
* ``eval_curves.png``: the same of the deterministic evaluations during training (every
  ``--periodic-eval-every`` env steps, the same unseen episodes each time; the primary protocol's curve);
* ``success.png``: grasp and lift success per model in the training condition (mean, 95 % interval, runs);
* ``reward_curves.png``: the mean episode return during training, per run;
* ``reward_terms.png``: each reward term's per-episode mean across the three curriculum stages
  (the first SNN multimodal run), with the stage changes marked;
* ``energy_multimodal.md`` / ``.csv`` and ``energy_unimodal.md`` / ``.csv``: the paper's energy table
  (SNN against ANN) of the first seed's models, on the same scripted observations.

Runs go seed by seed (every model's seed 0, then seed 1, ...), so a study stopped early is
balanced; after each run a line gives the study's own progress (``study: 3/30 runs (10%), ...``,
its ETA from the pace of the last runs). A run whose ``summary.json`` exists is not trained again, an evaluation whose
``summary.json`` exists is not run again, and a run cut short continues from its newest complete
checkpoint: the same command continues a study. Several processes may share one ``--out`` (one
per core): each run's folder is held by the process training it (:func:`sb3_snn.checkpoints.held`)
and the others go on to the next run; the process that finishes last reports every run.
With ``--address`` the runs are Ray tasks instead (:mod:`spacearm_lab.ray_engine`; ``local``
starts a Ray on this machine, ``auto`` or an address joins a cluster whose nodes share ``--out``):
``--workers`` at once, a run whose worker or node died run again from its newest checkpoint.
``--tuned`` trains each model with the configuration the tuner chose for it
(``runs/tuning/tuned.yml`` of :mod:`spacearm_lab.tuning`), written into each run's folder as
its ``hyperparams.yml``; the study's seeds lie below the tuning seeds (``seed_base`` of the search
space), so no study run repeats a tuning run.
``--report-only`` writes the report of the runs finished so far and trains nothing; ``--export DIR``
copies the report with every run's final model, evaluations and training-time curves (each finished
run keeps its curves in ``training_curves.csv``, so it needs no TensorBoard files): what
a committed study holds. An export is itself a study folder: copied to ``--out`` (``cp -r
<export> runs/study``), the same command reports its runs without training them again and
trains the ones it lacks, so a study may be spread over machines or sessions that keep only what
was committed.

    python examples/study.py                                       # 4 models x 10 seeds, runs of 1M steps
    python examples/study.py --seeds 0 1 --unimodal-seeds 0 1 --total-timesteps 20000 --trials 2 --n-envs 4  # a quick look
    python examples/study.py --tuned runs/tuning/tuned.yml --address local   # tuned models, runs as Ray tasks
    python -m spacearm_lab.study --help                            # the same command line
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import os
import sys
import time
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from gym_spacearm import MAX_EPISODE_STEPS  # noqa: E402
from gym_spacearm.conditions import CONDITIONS, TRAINING_CONDITION  # noqa: E402
from sb3_snn import checkpoints  # noqa: E402
from sb3_snn.energy_report import load_model, to_csv, to_markdown  # noqa: E402
from sb3_snn.outcomes import OUTCOME_WINDOW  # noqa: E402
from spacearm_lab import evaluate, progress, ray_engine, recipe, run_folder, train  # noqa: E402
from spacearm_lab import stats as study_stats  # noqa: E402
from spacearm_lab.energy_report import ENERGY_EPISODES, scripted_energy_table  # noqa: E402
from spacearm_lab.evaluation import SUCCESS_FLAGS  # noqa: E402
from spacearm_lab.search_space import load_search_space  # noqa: E402
from spacearm_lab.tuning import load_tuned, tuned_configuration  # noqa: E402

MODELS = recipe.MODELS
TERMS = ("geo", "sym", "hover", "t_g", "p_l", "success")
#: The condition every run trains in, and the one the paper's claims are judged on.
TRAIN_CONDITION = TRAINING_CONDITION
#: The evaluation of the training condition with sampled actions (``evaluate.py --stochastic``): the
#: secondary mode. The primary, fixed before any run, is the deterministic mean of every condition.
STOCHASTIC_EVALUATION = f"{TRAIN_CONDITION}_stochastic"
#: Every run's evaluations by name (each its ``eval_<name>/`` folder and its ``<name>/...`` columns):
#: every named condition with deterministic actions, then :data:`STOCHASTIC_EVALUATION`.
EVAL_CONDITIONS = (*CONDITIONS, STOCHASTIC_EVALUATION)
#: The training-time outcome of the learning curves (``EpisodeOutcomeCallback`` in :mod:`spacearm_lab.train`).
CURVE_TAG = "outcome/lifted"
#: The deterministic lift rate of the evaluations during training (``train.py --periodic-eval-every``).
EVAL_CURVE_TAG = "eval/lifted"
#: The training-time curves ``curves.csv`` keeps of every run, and the evaluations' curve beside them.
CURVES_TAGS = ("outcome/approached", "outcome/grasped", "outcome/lifted", "rollout/ep_rew_mean", EVAL_CURVE_TAG)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=list(range(10)),
                        help="training seeds of the multimodal models (default: 0-9)")
    parser.add_argument("--unimodal-seeds", type=int, nargs="+", default=list(range(10)),
                        help="training seeds of the unimodal models (default: 0-9)")
    parser.add_argument("--total-timesteps", type=int, default=1_000_000,
                        help="env steps per run (default: %(default)s, the main job's budget)")
    parser.add_argument("--n-envs", type=int, default=train.TrainArgs.n_envs, help="training envs per run "
                        "(default: %(default)s, train.py's)")
    parser.add_argument("--trials", type=int, default=10, help="evaluation trials K per condition")
    parser.add_argument("--eval-envs", type=int, default=10, help="evaluation envs per trial N")
    parser.add_argument("--demo-episodes", type=int, default=train.TrainArgs.demo_episodes,
                        help="scripted-expert episodes each run starts from (default: %(default)s, train.py's; "
                             "0: PPO and the curriculum alone)")
    parser.add_argument("--hyperparams", type=Path, default=recipe.HYPERPARAMS, help="PPO hyperparameters YAML")
    parser.add_argument("--periodic-eval-every", type=int, default=100_000,
                        help="env steps between each run's deterministic evaluations during training (their "
                             "curve: eval_curves.png; 0: none; default: %(default)s)")
    parser.add_argument("--periodic-eval-episodes", type=int, default=24,
                        help="episodes of each of those evaluations (default: %(default)s)")
    parser.add_argument("--checkpoint-every", type=int, default=train.TrainArgs.checkpoint_every,
                        help="env steps between each run's checkpoints (a run cut short continues from its last)")
    parser.add_argument("--reps", type=int, default=study_stats.BOOTSTRAP_REPS, help="bootstrap replications")
    parser.add_argument("--out", type=Path, default=Path("runs/study"), help="output directory")
    parser.add_argument("--report-only", action="store_true",
                        help="train and evaluate nothing: runs.csv, the statistics and the figures of the runs "
                             "finished so far (a study in progress, looked at)")
    parser.add_argument("--export", type=Path, metavar="DIR",
                        help="copy the reported study (runs.csv and what it names: each run's final model, "
                             "statistics, arguments and evaluations; the statistics and figures) into DIR, "
                             "without TensorBoard files or checkpoints; trains nothing")
    parser.add_argument("--tuned", type=Path, metavar="TUNED_YML",
                        help="train each model with its tuned configuration (tuned.yml of examples/tune.py) "
                             "instead of --hyperparams' block")
    parser.add_argument("--tuned-rank", type=int, default=1,
                        help="with --tuned: train each model's configuration of this rank among its top ones "
                             "(1: the chosen; 2, 3: the sensitivity of each verdict to the choice)")
    parser.add_argument("--curriculum", action=argparse.BooleanOptionalAction, default=True,
                        help="the three-stage curriculum (--no-curriculum: the full task from the start, an ablation)")
    parser.add_argument("--address", help="run the runs as Ray tasks: 'local' starts a Ray on this machine, "
                                          "'auto' or an address joins a cluster (default: in this process, one by one)")
    parser.add_argument("--workers", type=int, default=0,
                        help="with --address: runs at once (0: the Ray cluster's CPUs / --cpus-per-run)")
    parser.add_argument("--cpus-per-run", type=int, default=1, help="with --address: CPUs Ray gives each run")
    parser.add_argument("--max-retries", type=int, default=3,
                        help="with --address: times a run whose worker or node died is run again (from its checkpoint)")
    parser.add_argument("--timeout", type=int, default=0,
                        help="seconds after which this process starts no more runs; the runs in flight finish and "
                             "the same command continues the study (0: none)")
    parser.add_argument("--models", nargs="+", default=[f"{p}_{o}" for p, o in MODELS],
                        help="which of snn_multimodal, ann_multimodal, snn_unimodal, ann_unimodal")
    args = parser.parse_args(argv)
    known = {f"{p}_{o}" for p, o in MODELS}
    unknown = [m for m in args.models if m not in known]
    if unknown:
        parser.error(f"--models must be among {sorted(known)}, got {unknown}")
    if args.total_timesteps < 1 or args.trials < 1 or args.eval_envs < 1 or args.n_envs < 1 \
            or args.periodic_eval_episodes < 1:
        parser.error("--total-timesteps, --n-envs, --trials, --eval-envs and --periodic-eval-episodes must be >= 1")
    if args.periodic_eval_every < 0:
        parser.error("--periodic-eval-every must be >= 0")
    tuning_seeds = load_search_space().sweep["seed_base"]
    for name in ("seeds", "unimodal_seeds"):
        seeds = getattr(args, name)
        if len(set(seeds)) != len(seeds) or min(seeds) < 0 or max(seeds) >= tuning_seeds:
            parser.error(f"--{name.replace('_', '-')} must be distinct seeds in [0, {tuning_seeds}) (from "
                         f"{tuning_seeds} on, the tuner's), got {seeds}")
    if args.workers < 0 or args.cpus_per_run < 1 or args.max_retries < 0 or args.timeout < 0:
        parser.error("--workers, --max-retries and --timeout must be >= 0, --cpus-per-run >= 1")
    problem = _tuned_problem(args)
    if problem:
        parser.error(problem)
    return args


def _tuned_problem(args: argparse.Namespace) -> str | None:
    """What is wrong with ``--tuned`` and ``--tuned-rank`` (a file, a model it lacks, a rank), or ``None``."""
    if args.tuned is None:
        return "--tuned-rank needs --tuned" if args.tuned_rank != 1 else None
    try:
        tuned = load_tuned(args.tuned)
    except ValueError as error:
        return f"--tuned: {error}"
    missing = [m for m in args.models if m not in tuned]
    if missing:
        return (f"--tuned {args.tuned} has no configuration of {missing} (tuned: {sorted(tuned)}): "
                "tune them first (examples/tune.py --models ...)")
    for model in args.models:
        try:
            tuned_configuration(tuned, model, args.tuned_rank)
        except ValueError as error:
            return f"--tuned-rank: {error}"
    return None


def planned_runs(args: argparse.Namespace) -> list[tuple[str, str, int]]:
    """``(policy, obs_mode, seed)`` in the order they run: seed by seed, each model's in ``--models`` order."""
    seeds_of = {"multimodal": args.seeds, "unimodal": args.unimodal_seeds}
    order = sorted(set(args.seeds) | set(args.unimodal_seeds))
    return [(name.split("_")[0], name.split("_")[1], seed) for seed in order for name in args.models
            if seed in seeds_of[name.split("_")[1]]]


#: The per-run file that keeps a finished run's training-time curves (every tag of ``RUN_CURVES_TAGS``),
#: so a run needs no TensorBoard files once it is finished: what ``--export`` commits and what a study
#: continued from an export reads.
RUN_CURVES = "training_curves.csv"
#: A run's own file of the time its attempts took, in all: ``wall_s`` and ``core_s`` (wall seconds
#: times the CPUs the run occupied), the demonstrations, warm start, PPO and evaluations included.
RUN_TIME = "run_time.json"
#: The TensorBoard scalars of a run that the report reads: the curves, the reward terms, the stage.
RUN_CURVES_TAGS = (*CURVES_TAGS, *(f"reward/{term}" for term in TERMS), "curriculum/stage")


def scalars(run_dir: Path, tag: str) -> tuple[np.ndarray, np.ndarray]:
    """``(steps, values)`` of a training-time scalar of a run (empty if absent), sorted by step.

    Read from the run's ``RUN_CURVES`` file where it has one; otherwise from its TensorBoard files,
    and a finished run (``summary.json`` written) then gets the file, for every tag at once.
    """
    if tag not in RUN_CURVES_TAGS:
        raise ValueError(f"tag must be among {RUN_CURVES_TAGS} (the curves {RUN_CURVES} keeps), got {tag!r}")
    return run_curves(run_dir).get(tag, (np.zeros(0, dtype=np.int64), np.zeros(0)))


def run_curves(run_dir: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """tag -> ``(steps, values)`` of every tag of ``RUN_CURVES_TAGS`` the run logged, read once
    (what :func:`scalars` returns one tag of; a caller that needs several tags calls this)."""
    path = run_dir / RUN_CURVES
    if path.is_file():
        return read_run_curves(path)
    curves = tensorboard_curves(run_dir)
    if (run_dir / "summary.json").is_file():
        write_run_curves(curves, path)
    return curves


def tensorboard_curves(run_dir: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """tag -> ``(steps, values)`` of every tag of ``RUN_CURVES_TAGS`` that the run's TensorBoard files hold."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    points: dict[str, list[tuple[int, float]]] = {}
    for events_dir in sorted({p.parent for p in (run_dir / "tb").rglob("events.out.tfevents.*")}):
        acc = EventAccumulator(str(events_dir), size_guidance={"scalars": 0})  # every point, not a sample
        acc.Reload()
        for tag in set(RUN_CURVES_TAGS) & set(acc.Tags()["scalars"]):
            points.setdefault(tag, []).extend((e.step, e.value) for e in acc.Scalars(tag))
    curves = {}
    for tag, pairs in points.items():
        steps, values = np.asarray([s for s, _ in pairs]), np.asarray([v for _, v in pairs])
        order = np.argsort(steps, kind="stable")
        curves[tag] = steps[order], values[order]
    return curves


def write_run_curves(curves: dict[str, tuple[np.ndarray, np.ndarray]], path: Path) -> None:
    """One run's curves as CSV rows ``tag, env_steps, value`` (atomically: a reader sees all or nothing)."""
    lines = ["tag,env_steps,value"] + [f"{tag},{int(step)},{float(value)!r}" for tag, (steps, values) in curves.items()
                                       for step, value in zip(steps, values, strict=True)]
    checkpoints.atomic_write(path, lambda tmp: Path(tmp).write_text("\n".join(lines) + "\n"))


def read_run_curves(path: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """What :func:`write_run_curves` wrote."""
    points: dict[str, list[tuple[int, float]]] = {}
    with open(path) as f:
        for row in csv.DictReader(f):
            points.setdefault(row["tag"], []).append((int(row["env_steps"]), float(row["value"])))
    return {tag: (np.asarray([s for s, _ in pairs]), np.asarray([v for _, v in pairs])) for tag, pairs in points.items()}


def full_window_step(run_args: dict) -> float:
    """The env step (summed over the run's envs, as SB3 counts) from which its ``outcome/`` rate is
    over a full window of finished episodes.

    Every episode lasts at most ``MAX_EPISODE_STEPS``, so once each of the ``n_envs`` envs has run
    ``ceil(OUTCOME_WINDOW / n_envs)`` times that many steps, the window is full (a lower bound:
    episodes ended early only add to it). 41,600 env steps at 8 envs.
    """
    n_envs = int(run_args["n_envs"])
    return float(-(-OUTCOME_WINDOW // n_envs) * MAX_EPISODE_STEPS * n_envs)


def finished(run_dir: Path) -> bool:
    """Whether a run is trained and evaluated in every condition (``--report-only`` reports only those)."""
    return (run_dir / "summary.json").is_file() and all(
        (run_dir / f"eval_{condition}" / "summary.json").is_file() for condition in EVAL_CONDITIONS)


def model_recipe(args: argparse.Namespace, policy: str, obs_mode: str, run_dir: Path) -> tuple[Path, dict]:
    """The hyperparameters file and the ``TrainArgs`` fields a run of ``policy``/``obs_mode`` trains with:
    ``--hyperparams`` as it is, or with ``--tuned``'s block of the model written into the run's folder."""
    if args.tuned is None:
        return args.hyperparams, {}
    chosen = tuned_configuration(load_tuned(args.tuned), f"{policy}_{obs_mode}", args.tuned_rank)
    config = recipe.load_hyperparams(args.hyperparams)
    config[policy] = chosen["hyperparams"]
    return recipe.save_hyperparams(config, run_dir / "hyperparams.yml"), dict(chosen["train"])


def run_cpus(args: argparse.Namespace) -> int:
    """The CPUs one run of this study occupies: ``--cpus-per-run`` on Ray, else the machine's (its
    physics' threads)."""
    return args.cpus_per_run if args.address else (os.cpu_count() or 1)


def run_one(args: argparse.Namespace, policy: str, obs_mode: str, seed: int) -> dict:
    """Train (or continue, or reuse) one run, evaluate it in every condition (or reuse), return its
    row. The time of an attempt that trained or evaluated anything is added to the run's
    :data:`RUN_TIME` (wall seconds, and core-seconds at :func:`run_cpus`)."""
    run_dir = args.out / f"{policy}_{obs_mode}_seed{seed}"
    to_do = not finished(run_dir)
    start = time.perf_counter()
    try:
        if to_do:
            _train_and_evaluate(args, policy, obs_mode, seed, run_dir)
    finally:   # an attempt that raised took its time too; a killed one's is lost
        if to_do and run_dir.is_dir():
            spent = time.perf_counter() - start
            run_folder.add_times(run_dir / RUN_TIME, wall_s=spent, core_s=spent * run_cpus(args))
    return run_row(run_dir, policy, obs_mode, seed)


def _train_and_evaluate(args: argparse.Namespace, policy: str, obs_mode: str, seed: int, run_dir: Path) -> None:
    """Train the run, unless it is trained, and evaluate it in every condition it is not evaluated in."""
    if not (run_dir / "summary.json").is_file():
        (run_dir / RUN_CURVES).unlink(missing_ok=True)  # the curves of an earlier finish, if any: stale now
        # A run cut short continues from its newest complete checkpoint; one cut short before its
        # first checkpoint has nothing to continue from and starts over in its folder.
        hyperparams, fields = model_recipe(args, policy, obs_mode, run_dir)
        code = train.continue_or_start(train.TrainArgs(
            policy=policy, obs_mode=obs_mode, seed=seed, total_timesteps=args.total_timesteps,
            n_envs=args.n_envs, checkpoint_every=args.checkpoint_every, out=run_dir, hyperparams=hyperparams,
            demo_episodes=args.demo_episodes, eval_episodes=1, progress=False,
            curriculum=args.curriculum, periodic_eval_every=args.periodic_eval_every,
            periodic_eval_episodes=args.periodic_eval_episodes,
            torch_threads=args.cpus_per_run if args.address else 1,
            physics_threads=args.cpus_per_run if args.address else 0, **fields))
        if code != 0:
            raise SystemExit(code)
    for name in EVAL_CONDITIONS:
        if not (run_dir / f"eval_{name}" / "summary.json").is_file():
            stochastic = name == STOCHASTIC_EVALUATION
            code = evaluate.evaluate(evaluate.EvalArgs(
                model=run_dir / "final_model.zip", vecnormalize=run_dir / "final_vecnormalize.pkl",
                condition=TRAIN_CONDITION if stochastic else name, stochastic=stochastic,
                trials=args.trials, n_envs=args.eval_envs, out=run_dir / f"eval_{name}",
                figure_episodes=0, video_episodes=0,
                # one inference's energy on the energy benchmark (train.py's and the report's), measured once
                energy_episodes=ENERGY_EPISODES if name == TRAIN_CONDITION else 0))
            if code != 0:
                raise SystemExit(code)


def final_action_std(run_dir: Path) -> float:
    """The mean standard deviation of the final policy's Gaussian actions, ``exp(log_std)`` averaged
    over the action's entries (in normalised action units): the noise that sampled actions add to
    the deterministic ones (the secondary protocol's evaluation)."""
    import io
    import zipfile

    import torch as th

    with zipfile.ZipFile(run_dir / "final_model.zip") as saved:
        state = th.load(io.BytesIO(saved.read("policy.pth")), map_location="cpu", weights_only=True)
    return float(state["log_std"].exp().mean())


def run_row(run_dir: Path, policy: str, obs_mode: str, seed: int) -> dict:
    """A finished, evaluated run's row of ``runs.csv``, from its files."""
    trained = checkpoints.load_json(run_dir / "summary.json")
    trained_args = checkpoints.load_json(run_dir / "args.json")
    evaluated = {v: checkpoints.load_json(run_dir / f"eval_{v}" / "summary.json") for v in EVAL_CONDITIONS}
    own = evaluated[TRAIN_CONDITION]
    steps, lifted = scalars(run_dir, CURVE_TAG)
    timed = checkpoints.load_json(run_dir / RUN_TIME) if (run_dir / RUN_TIME).is_file() else {}
    row = {
        "model": f"{policy}_{obs_mode}", "policy": policy, "obs_mode": obs_mode, "seed": seed,
        "env_steps": trained["env_steps"], "wall_s": trained["wall_s"], "final_stage": trained["final_stage"],
        # the whole run (demonstrations, warm start, PPO, evaluations) over its attempts; empty if not recorded
        **{f"run_{k}": round(timed[k], 1) if k in timed else "" for k in ("wall_s", "core_s")},
        # the simulator's release: another one changes every trajectory's bits (sb3_snn.provenance)
        "mujoco": trained.get("versions", {}).get("mujoco", "not recorded"),
        # and the CPU it trained on: the same release on two machines gave two outcomes
        "cpu": trained.get("machine", {}).get("cpu", "not recorded"),
        "episodes": own["episodes"],
        **{f"{v}/{flag}_rate": evaluated[v][f"{flag}_rate"]
           for v in EVAL_CONDITIONS for flag in (*SUCCESS_FLAGS, "held_at_end")},
        "time_to_80": study_stats.time_to_threshold(steps, lifted, from_step=full_window_step(trained_args)),
        "action_std": final_action_std(run_dir),
        # one inference both ways, with its rates (energy/r is the SNN's spike rate, energy/r_out the ANN's active rate)
        **{k: v for k, v in own.items() if k.startswith("energy/")},
        "run_dir": str(run_dir),
    }
    return row


def lift_curves(rows: list[dict]) -> dict[str, list[tuple[np.ndarray, np.ndarray]]]:
    """model -> each run's training-time lift rate ``(steps, values)`` (``outcome/lifted`` in TensorBoard)."""
    curves: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    for r in rows:
        curves.setdefault(r["model"], []).append(scalars(Path(r["run_dir"]), CURVE_TAG))
    return curves


def curve_column(tag: str) -> str:
    """The column of ``tag`` in ``curves.csv``: its last part (``lifted``), ``eval_lifted`` for an evaluation's."""
    return f"eval_{tag.split('/')[-1]}" if tag.startswith("eval/") else tag.split("/")[-1]


def write_curves(rows: list[dict], path: Path) -> None:
    """Every run's training-time curves (``CURVES_TAGS``, as logged at each rollout end) as one CSV:
    ``model, seed, env_steps`` and a column per tag (:func:`curve_column`), so a committed study needs
    no TensorBoard files."""
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["model", "seed", "env_steps", *(curve_column(tag) for tag in CURVES_TAGS)])
        for r in rows:
            by_step: dict[int, dict[str, float]] = {}
            curves = run_curves(Path(r["run_dir"]))
            for tag in CURVES_TAGS:
                for step, value in zip(*curves.get(tag, ((), ())), strict=True):
                    by_step.setdefault(int(step), {})[tag] = float(value)
            for step, values in sorted(by_step.items()):
                writer.writerow([r["model"], r["seed"], step, *(f"{values[t]:.6g}" if t in values else ""
                                                                 for t in CURVES_TAGS)])


def read_lift_curves(path: Path, tag: str = CURVE_TAG) -> dict[str, list[tuple[np.ndarray, np.ndarray]]]:
    """:func:`lift_curves` from the CSV :func:`write_curves` wrote (runs in the file's order); with
    ``tag`` :data:`EVAL_CURVE_TAG`, the evaluations' curves (none from a file without that column)."""
    runs: dict[tuple[str, str], list[tuple[int, float]]] = {}
    column = curve_column(tag)
    with open(path) as f:
        for row in csv.DictReader(f):
            if row.get(column, "") not in ("", None):
                runs.setdefault((row["model"], row["seed"]), []).append((int(row["env_steps"]), float(row[column])))
    curves: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    for (model, _), points in runs.items():
        steps, values = zip(*points, strict=True)
        curves.setdefault(model, []).append((np.asarray(steps), np.asarray(values)))
    return curves


def plot_success(rows: list[dict], stats: dict, path: Path) -> None:
    """Grasp and lift on the training condition: mean over runs with its 95 % bootstrap interval, dots: runs."""
    models = list(dict.fromkeys(r["model"] for r in rows))
    table = stats["success"][TRAIN_CONDITION]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, key, title in zip(axes, ("grasped_rate", "lifted_rate"), ("grasp", "lift"), strict=True):
        values = [[float(r[f"{TRAIN_CONDITION}/{key}"]) for r in rows if r["model"] == m] for m in models]
        means = [np.mean(v) for v in values]
        ci = [table[key].get(m, {}).get("mean_ci", [mu, mu]) for m, mu in zip(models, means, strict=True)]
        yerr = np.array([[mu - c[0] for mu, c in zip(means, ci, strict=True)],
                         [c[1] - mu for mu, c in zip(means, ci, strict=True)]])
        ax.bar(models, means, yerr=yerr, capsize=4,
               color=["tab:blue" if m.startswith("snn") else "tab:orange" for m in models])
        for i, v in enumerate(values):
            ax.plot([i] * len(v), v, "k.", alpha=0.6)
        ax.set(title=f"{title} on {TRAIN_CONDITION} (mean, 95 % CI; dots: runs)", ylim=(0, 1.05))
        ax.tick_params(axis="x", rotation=20)
    axes[0].set_ylabel("success rate")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_reward_curves(rows: list[dict], path: Path) -> None:
    fig, ax = plt.subplots(figsize=(7, 4))
    for r in rows:
        steps, values = scalars(Path(r["run_dir"]), "rollout/ep_rew_mean")
        if len(steps):
            ax.plot(steps, values, label=f"{r['model']} seed {r['seed']}")
    ax.set(xlabel="env steps", ylabel="mean episode return", title="training reward")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_reward_terms(run_dir: Path, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(8, 4.2))
    curves = run_curves(run_dir)
    for term in TERMS:
        steps, values = curves.get(f"reward/{term}", ((), ()))
        if len(steps):
            ax.plot(steps, values, label=term)
    steps, stages = curves.get("curriculum/stage", ((), ()))
    for i in range(1, len(stages)):
        if stages[i] != stages[i - 1]:
            ax.axvline(steps[i], color="gray", ls="--")
            ax.text(steps[i], ax.get_ylim()[1], f" stage {int(stages[i])}", va="top", fontsize=8)
    ax.set(xlabel="env steps", ylabel="per-episode sum (weighted)",
           title=f"reward terms across the curriculum: {run_dir.name}")
    ax.legend(fontsize=8, ncol=3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def write_energy_table(rows: list[dict], out: Path) -> None:
    """``energy_<mode>.md`` / ``.csv``: the energy table of the first seed's models, per observation
    mode, on the same scripted observations (:func:`spacearm_lab.energy_report.scripted_energy_table`)."""
    first_seed = rows[0]["seed"]
    for mode in ("multimodal", "unimodal"):
        models = [load_model(r["model"], Path(r["run_dir"]) / "final_model.zip",
                             Path(r["run_dir"]) / "final_vecnormalize.pkl")
                  for r in rows if r["seed"] == first_seed and r["obs_mode"] == mode]
        if not models:
            continue
        table = scripted_energy_table(models)
        (out / f"energy_{mode}.md").write_text(to_markdown(table))
        (out / f"energy_{mode}.csv").write_text(to_csv(table))


#: What ``--export`` copies as it is of the study's folder (``runs.csv`` is rewritten to name the
#: copies) and of each run's.
STUDY_FILES = ("curves.csv", "stats.json", "stats.md", "learning_curves.png", "eval_curves.png", "success.png",
               "reward_curves.png", "reward_terms.png", "energy_multimodal.md", "energy_multimodal.csv",
               "energy_unimodal.md", "energy_unimodal.csv")
EXPORTED_RUN_FILES = ("args.json", "run.json", "summary.json", "final_model.zip", "final_vecnormalize.pkl",
                      RUN_CURVES)
#: A run's files the export copies where the run has them: a ``--tuned`` run's own recipe, which its
#: ``args.json`` names (an untuned run trains from ``--hyperparams``, outside its folder), and its
#: :data:`RUN_TIME` (a run made before runs kept it has none).
EXPORTED_RUN_FILES_IF_PRESENT = ("hyperparams.yml", RUN_TIME)


def _copy_run(source: Path, copy: Path) -> None:
    """One run's committed files (:data:`EXPORTED_RUN_FILES`, its evaluations) from ``source`` into ``copy``."""
    import shutil

    copy.mkdir(parents=True, exist_ok=True)
    for name in EXPORTED_RUN_FILES:
        shutil.copyfile(source / name, copy / name)
    for name in EXPORTED_RUN_FILES_IF_PRESENT:
        if (source / name).is_file():
            shutil.copyfile(source / name, copy / name)
    for condition in EVAL_CONDITIONS:
        (copy / f"eval_{condition}").mkdir(parents=True, exist_ok=True)
        for path in (source / f"eval_{condition}").glob("*.*"):
            if path.is_file():
                shutil.copyfile(path, copy / f"eval_{condition}" / path.name)


def export(out: Path, target: Path) -> int:
    """Copy the reported study in ``out`` into ``target`` (the committed form: no TensorBoard files, no
    checkpoints); ``runs.csv``'s ``run_dir`` column names the copies. The number of runs copied."""
    import shutil

    if not (out / "runs.csv").is_file():
        raise SystemExit(f"--export: no runs.csv in {out}: run the study (or --report-only) first")
    with open(out / "runs.csv") as f:
        reader = csv.DictReader(f)
        fields, rows = reader.fieldnames, list(reader)
    target.mkdir(parents=True, exist_ok=True)
    for row in rows:
        source, copy = Path(row["run_dir"]), target / Path(row["run_dir"]).name
        _copy_run(source, copy)
        row["run_dir"] = str(copy)
    for name in STUDY_FILES:
        if (out / name).is_file():
            shutil.copyfile(out / name, target / name)
    with open(target / "runs.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    return len(rows)


def run_held(args: argparse.Namespace, policy: str, obs_mode: str, seed: int, log: bool = False) -> dict | None:
    """:func:`run_one` while holding the run's folder; ``None`` when another process holds it.

    :param log: write the run's output to its ``train.log`` (a Ray task's) instead of this process's
    """
    run_dir = args.out / f"{policy}_{obs_mode}_seed{seed}"
    with checkpoints.held(run_dir) as mine:
        if not mine:
            return None
        if not log:
            return run_one(args, policy, obs_mode, seed)
        with open(run_dir / "train.log", "a", buffering=1) as out, contextlib.redirect_stdout(out), \
                contextlib.redirect_stderr(out):
            return run_one(args, policy, obs_mode, seed)


#: One run to train: the arguments it runs with (its study's or its ablation cell's), the run
#: ``(policy, obs_mode, seed)``, and the label its line starts with ("" in a study).
Job = tuple[argparse.Namespace, tuple[str, str, int], str]


def _report_run(job: Job, row: dict | None, overall: progress.JobsProgress, key: object) -> None:
    """Print how job ``key`` ended (``row``: its result, ``None`` when another process holds it),
    count it in ``overall`` and print the study's progress line."""
    _, (policy, obs_mode, seed), label = job
    if row is None:
        print(f"{label}{policy}_{obs_mode} seed {seed}: being trained by another process, skipped", flush=True)
        overall.skipped(key)
    else:
        print(f"{label}{policy}_{obs_mode} seed {seed}: grasp {row[f'{TRAIN_CONDITION}/grasped_rate']:.0%}, "
              f"lift {row[f'{TRAIN_CONDITION}/lifted_rate']:.0%} on {TRAIN_CONDITION}", flush=True)
        overall.finished(key)
    print(overall.line(), flush=True)


def study_progress(runs: int, workers: int) -> progress.JobsProgress:
    """The study's own progress over its ``runs``, ``workers`` at once: its
    :meth:`~spacearm_lab.progress.JobsProgress.line` printed after each run."""
    return progress.JobsProgress("study", runs, "runs", workers)


#: The study's clock (seconds) for ``--timeout`` (a test gives its own).
_clock = time.perf_counter


def _timed_out(args: argparse.Namespace, start: float) -> bool:
    """Whether ``--timeout`` has passed since ``start`` (no run starts after it)."""
    return bool(args.timeout) and _clock() - start >= args.timeout


def _say_timed_out(args: argparse.Namespace, left: int) -> None:
    print(f"--timeout {args.timeout} s passed: no more runs started in this process; {left} still to run; "
          f"the same command continues the study", flush=True)


def train_here(args: argparse.Namespace, jobs: list[Job]) -> int:
    """Train and evaluate ``jobs`` one by one in this process (none started after ``args.timeout``);
    how many another process holds."""
    skipped, overall, start = 0, study_progress(len(jobs), 1), _clock()
    for done, job in enumerate(jobs, 1):
        if _timed_out(args, start):
            _say_timed_out(args, len(jobs) - done + 1)
            break
        overall.started(done)
        row = run_held(job[0], *job[1])
        _report_run(job, row, overall, done)
        skipped += row is None
    return skipped


def train_on_ray(args: argparse.Namespace, jobs: list[Job]) -> int:
    """Train and evaluate ``jobs`` as Ray tasks, ``args.workers`` at once, in their order (seed by seed);
    a run whose worker or node died is run again by Ray from its newest checkpoint. How many another
    process holds. A run that raises stops the study, as in this process. No run starts after
    ``--timeout``; those in flight finish."""
    start = _clock()
    ray = ray_engine.connect(args.address)
    remote = ray.remote(run_held).options(num_cpus=args.cpus_per_run, max_retries=args.max_retries,
                                          retry_exceptions=False)
    workers = args.workers or max(1, ray_engine.cluster_cpus() // args.cpus_per_run)
    print(f"{len(jobs)} runs on Ray ({args.address}), {workers} at once; each run's output in its train.log", flush=True)
    queue, pending, skipped, overall = list(jobs), {}, 0, study_progress(len(jobs), workers)
    while queue or pending:
        if queue and _timed_out(args, start):
            _say_timed_out(args, len(queue))
            overall.stop_starting()
            queue = []
        while queue and len(pending) < workers:
            job = queue.pop(0)
            ref = remote.remote(job[0], *job[1], log=True)
            pending[ref] = job
            overall.started(ref)
        if not pending:
            break
        done = ray_engine.wait_one(list(pending))
        job = pending.pop(done)
        row = ray.get(done)
        _report_run(job, row, overall, done)   # counts the runs done (a --timeout drops the queue, not the runs in flight)
        skipped += row is None
    return skipped


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.export is not None:
        print(f"exported {export(args.out, args.export)} runs of {args.out} to {args.export}")
        return 0
    args.out.mkdir(parents=True, exist_ok=True)
    planned = planned_runs(args)
    to_run = [run for run in planned if not finished(args.out / f"{run[0]}_{run[1]}_seed{run[2]}")] \
        if not args.report_only else []
    held_elsewhere = (train_on_ray if args.address else train_here)(args, [(args, run, "") for run in to_run])
    # The report: every finished run, whichever process trained it.
    try:
        rows = [run_one(args, *run) for run in planned if finished(args.out / f"{run[0]}_{run[1]}_seed{run[2]}")]
    except ValueError as error:   # a run's own files damaged: name the file, say how to redo that run
        print(f"study.py: error: {error}; delete that run's file (or its folder) to have it run again",
              file=sys.stderr)
        return 2
    if held_elsewhere:
        print(f"{held_elsewhere} runs are in other processes: the statistics are of the {len(rows)} finished runs "
              "(the last process to finish reports them all)", flush=True)
    if not rows:
        print(f"no finished run in {args.out}: nothing to report")
        return 0
    with open(args.out / "runs.csv", "w", newline="") as f:
        # the SNN's and the ANN's rows name different rates: every column, empty where a row has none
        writer = csv.DictWriter(f, fieldnames=list(dict.fromkeys(k for r in rows for k in r)), restval="")
        writer.writeheader()
        writer.writerows(rows)
    write_curves(rows, args.out / "curves.csv")
    stats = study_stats.write(args.out, rows, read_lift_curves(args.out / "curves.csv"), EVAL_CONDITIONS,
                              TRAIN_CONDITION, args.reps)
    plot_success(rows, stats, args.out / "success.png")
    evaluated = read_lift_curves(args.out / "curves.csv", EVAL_CURVE_TAG)
    if evaluated:
        study_stats.plot_learning_curves(evaluated, args.out / "eval_curves.png",
                                         ylabel="lift rate, deterministic evaluations during training")
    plot_reward_curves(rows, args.out / "reward_curves.png")
    terms_run = next((r for r in rows if r["model"] == "snn_multimodal"), rows[0])
    plot_reward_terms(Path(terms_run["run_dir"]), args.out / "reward_terms.png")
    write_energy_table(rows, args.out)
    print(f"wrote {args.out}/runs.csv, stats.md and figures")
    return 0


def stats_main(argv: list[str] | None = None) -> int:
    """The command line that recomputes a study's statistics and learning curves from its ``runs.csv``
    and ``curves.csv`` (``python examples/study_stats.py runs/study``), printing ``stats.md``."""
    parser = argparse.ArgumentParser(description="Recompute a study's statistics from its runs.csv and curves.csv.")
    parser.add_argument("study", type=Path, help="a study folder (with runs.csv), e.g. runs/study")
    parser.add_argument("--reps", type=int, default=study_stats.BOOTSTRAP_REPS, help="bootstrap replications")
    parser.add_argument("--conditions", default=",".join(EVAL_CONDITIONS),
                        help="the evaluations (column prefixes of runs.csv), joined by commas (default: the named "
                             f"conditions of gym_spacearm.conditions and {STOCHASTIC_EVALUATION})")
    parser.add_argument("--claims-condition", default=TRAIN_CONDITION,
                        help="the condition the paper's claims are judged in (default: %(default)s; "
                             f"{STOCHASTIC_EVALUATION}: the claims under the secondary protocol, sampled actions)")
    parser.add_argument("--out", type=Path, default=None,
                        help="where stats.json, stats.md and learning_curves.png go (default: the study folder)")
    args = parser.parse_args(argv)
    if not (args.study / "runs.csv").is_file():
        parser.error(f"study: no runs.csv in {args.study}")
    with open(args.study / "runs.csv") as f:
        rows = list(csv.DictReader(f))
    conditions = args.conditions.split(",")
    missing = [c for c in {*conditions, args.claims_condition} if f"{c}/lifted_rate" not in (rows[0] if rows else {})]
    if missing:
        parser.error(f"--conditions / --claims-condition: runs.csv has no columns for {sorted(missing)}")
    curves = (read_lift_curves(args.study / "curves.csv") if (args.study / "curves.csv").is_file()
              else lift_curves(rows))    # a study written before curves.csv: its TensorBoard files
    out = args.out if args.out is not None else args.study
    out.mkdir(parents=True, exist_ok=True)
    stats = study_stats.write(out, rows, curves, conditions, args.claims_condition, args.reps)
    print(study_stats.to_markdown(stats))
    return 0


if __name__ == "__main__":
    sys.exit(main())
