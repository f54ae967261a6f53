"""Train a PPO policy (spiking or its ANN twin) on SpaceArmGrasp-v1, with the paper's curriculum.

The defaults are the README's main job: a multimodal SNN on the drifting, tumbling cube, warm-started
from 200 episodes of the scripted expert and trained with PPO, the three-stage curriculum and the
expert's demonstrations kept in the loss (:mod:`sb3_snn.demonstrations`), about 20 minutes on two CPU
cores; then its grasp and lift success and the SNN-versus-ANN energy estimate.
Checkpoints (model, VecNormalize statistics, curriculum stage) land in ``<out>/checkpoints`` every
``--checkpoint-every`` steps; ``--resume`` continues from the latest one; Ctrl-C saves before it exits.

    python examples/train.py                                    # the main job
    python examples/train.py --policy ann --obs-mode unimodal   # another of the four models
    python examples/train.py --demo-episodes 0                  # PPO and the curriculum alone
    python -m spacearm_lab.train --help                         # the same command line
    tensorboard --logdir runs                                   # curves
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.vec_env import VecNormalize

import gym_spacearm
from gym_spacearm.microgravity import DEFAULT_VARIANTS, VARIANTS
from gym_spacearm.wrappers import OBS_MODES
from sb3_snn import checkpoints, demonstrations
from sb3_snn.callbacks import CurriculumCallback, EnergyCallback, EpisodeOutcomeCallback
from sb3_snn.neurons import RESET_MECHANISMS
from sb3_snn.normalization import vec_normalize
from sb3_snn.provenance import machine, software_versions
from spacearm_lab import progress, recipe, run_folder
from spacearm_lab.energy_report import benchmark_figures, energy_sentence
from spacearm_lab.evaluation import SUCCESS_FLAGS, evaluate_success
from spacearm_lab.recipe import HYPERPARAMS, POLICIES, VEC_ENVS

#: The command line that runs :func:`main` from a checkout (what a resume command names).
SCRIPT = "examples/train.py"
#: Arguments that do not change what is trained, so a resume may change them.
NOT_IDENTITY = ("total_timesteps", "out", "checkpoint_every", "resume", "overwrite", "eval_episodes",
                "periodic_eval_every", "periodic_eval_episodes", "hyperparams", "progress", "quiet", "torch_threads",
                "physics_threads")


@dataclass
class TrainArgs:
    """Arguments of a training run (each becomes a ``--flag``)."""

    policy: str = field(default="snn", metadata={"help": f"network: one of {list(POLICIES)}"})
    obs_mode: str = field(default="multimodal", metadata={"help": "observation: multimodal or unimodal"})
    variant: str = field(default=",".join(DEFAULT_VARIANTS), metadata={"help": f"task variant, one of {list(VARIANTS)}, or "
                                                                   "several joined by commas (one drawn per reset)"})
    curriculum: bool = field(default=True, metadata={"help": "three-stage curriculum (else stage 3 only)"})
    total_timesteps: int = field(default=1_000_000, metadata={"help": "env steps in all"})
    n_envs: int = field(default=8, metadata={"help": "environments stepped together (the policy runs on "
                                                     "their batch)"})
    vec_env: str = field(default="batched", metadata={"help": f"how the envs run: one of {list(VEC_ENVS)} "
                                                               "(batched: one batched step for all, fastest; "
                                                               "dummy: a loop over single envs; "
                                                               "subproc: one process per env)"})
    seed: int = field(default=0, metadata={"help": "random seed"})
    out: Path = field(default=Path("runs/snn_multimodal"), metadata={"help": "output directory"})
    checkpoint_every: int = field(default=50_000, metadata={"help": "env steps between checkpoints"})
    resume: bool = field(default=False, metadata={"help": "continue the run in --out from its newest complete "
                                                          "checkpoint (the same arguments, except the budget)"})
    overwrite: bool = field(default=False, metadata={"help": "replace the run already in --out"})
    eval_episodes: int = field(default=100, metadata={"help": "episodes of the final evaluation"})
    periodic_eval_every: int = field(default=0, metadata={"help": "env steps between evaluations during training "
                                                                  "(deterministic, full task, the same unseen "
                                                                  "episodes each time; eval/<flag> in TensorBoard; "
                                                                  "0: none); they change nothing that is trained"})
    periodic_eval_episodes: int = field(default=24, metadata={"help": "episodes of each evaluation during training"})
    demo_episodes: int = field(default=200, metadata={"help": "scripted-expert episodes to warm-start the policy "
                                                            "from (behaviour cloning; 0: none)"})
    demo_epochs: int = field(default=40, metadata={"help": "epochs of the warm start over the demonstrations"})
    demo_log_std: float = field(default=-1.6, metadata={"help": "the policy's log-std after a warm start (-1.6: "
                                                                "std 0.2, exploring near the expert)"})
    demo_weight: float = field(default=1.0, metadata={"help": "keep the demonstrations in the loss: behaviour-"
                                                              "cloning steps after each PPO update at this "
                                                              "initial weight (0: warm start only; needs "
                                                              "--demo-episodes > 0)"})
    demo_half_life: int = field(default=1_000_000, metadata={"help": "env steps over which the demonstration "
                                                                     "weight halves"})
    reset_mechanism: str = field(default="", metadata={"help": "SNN only: the LIF reset, one of "
                                                               f"{list(RESET_MECHANISMS)} ('zero' exports to NIR "
                                                               "exactly at any T, 'subtract' at T = 1 only; "
                                                               "default: the hyperparameters' choice, else "
                                                               "'subtract')"})
    hyperparams: Path = field(default=HYPERPARAMS, metadata={"help": "YAML file of PPO hyperparameters"})
    progress: bool = field(default=True, metadata={
        "help": "progress of each phase as a bar on a terminal (--no-progress: plain lines every 30 s)"})
    quiet: bool = field(default=False, metadata={"help": "no progress output (the phases' closing lines stay)"})
    torch_threads: int = field(default=1, metadata={"help": "torch CPU threads (batch-1 inference is "
                                                            "fastest on one)"})
    physics_threads: int = field(default=0, metadata={"help": "threads of the batched envs' physics (0: the "
                                                              "machine's cores; the same steps at any count)"})


def parse_args(argv: list[str] | None = None) -> TrainArgs:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for f in dataclasses.fields(TrainArgs):
        flag = "--" + f.name.replace("_", "-")
        if f.type in ("bool", bool):
            parser.add_argument(flag, action=argparse.BooleanOptionalAction, default=f.default, help=f.metadata["help"])
        else:
            kind = {"int": int, "float": float, "Path": Path, "str": str}[str(f.type)]
            parser.add_argument(flag, type=kind, default=f.default, help=f.metadata["help"] + " (default: %(default)s)")
    args = TrainArgs(**vars(parser.parse_args(argv)))
    problems = argument_problems(args)
    if problems:
        parser.error("; ".join(problems))
    return args


def argument_problems(args: TrainArgs) -> list[str]:
    """What is wrong with ``args``, one sentence per argument (empty: nothing)."""
    problems = []
    if args.policy not in POLICIES:
        problems.append(f"--policy must be one of {list(POLICIES)}, got {args.policy!r}")
    if args.obs_mode not in OBS_MODES or args.obs_mode == "dict":
        problems.append(f"--obs-mode must be one of ['multimodal', 'unimodal'], got {args.obs_mode!r}")
    if not args.variant or any(v not in VARIANTS for v in args.variant.split(",")):
        problems.append(f"--variant must be one of {list(VARIANTS)} or several joined by commas, got {args.variant!r}")
    if args.resume and args.overwrite:
        problems.append("--resume and --overwrite exclude each other")
    if args.reset_mechanism and args.reset_mechanism not in RESET_MECHANISMS:
        problems.append(f"--reset-mechanism must be one of {list(RESET_MECHANISMS)}, got {args.reset_mechanism!r}")
    if args.reset_mechanism and args.policy != "snn":
        problems.append("--reset-mechanism applies to --policy snn only")
    if args.vec_env not in VEC_ENVS:
        problems.append(f"--vec-env must be one of {list(VEC_ENVS)}, got {args.vec_env!r}")
    problems += [f"--{name.replace('_', '-')} must be >= 0, got {getattr(args, name)}"
                 for name in ("seed", "demo_episodes", "demo_epochs", "demo_weight", "periodic_eval_every",
                              "physics_threads")
                 if not getattr(args, name) >= 0]  # (also refuses nan)
    problems += [f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}"
                 for name in ("total_timesteps", "n_envs", "checkpoint_every", "eval_episodes", "torch_threads",
                              "demo_half_life", "periodic_eval_episodes")
                 if getattr(args, name) < 1]
    if not args.hyperparams.is_file():
        problems.append(f"--hyperparams: no such file {args.hyperparams}")
    return problems


def make_venv(args: TrainArgs, stage: int, seed: int):
    """``args.n_envs`` environments of the run in ``stage``, seeded ``seed, seed + 1, ...`` (:func:`recipe.make_venv`)."""
    return recipe.make_venv(args.n_envs, args.vec_env, run_env_kwargs(args, stage), seed,
                            num_threads=physics_threads(args))


def physics_threads(args: TrainArgs) -> int | None:
    """The batched envs' ``num_threads`` of ``args.physics_threads`` (0: ``None``, the machine's cores)."""
    return args.physics_threads or None


def run_env_kwargs(args: TrainArgs, stage: int) -> dict:
    """The env keyword arguments of the run in ``stage``."""
    return recipe.env_kwargs(args.obs_mode, args.variant.split(","), stage)


def main(argv: list[str] | None = None) -> int:
    """Parse the command line and train (:func:`train`); the exit code."""
    return train(parse_args(argv), argv)


#: What :func:`train` calls with outcome rates: ``(env_steps, {flag: rate})``, at each rollout end
#: the training-time rolling rates of :class:`sb3_snn.callbacks.EpisodeOutcomeCallback`
#: (``on_outcomes``), or after each evaluation during training its rates (``on_evaluation``).
OutcomeHook = Callable[[int, dict[str, float]], None]


def train(args: TrainArgs, argv: list[str] | None = None, on_outcomes: OutcomeHook | None = None,
          on_evaluation: OutcomeHook | None = None) -> int:
    """Train, evaluate and summarise one run in ``args.out``; the exit code (0, 2 for refused
    arguments or a folder in use by another training, 130 when interrupted).

    The run holds its folder while it works (:func:`sb3_snn.checkpoints.held`): a second training
    into it is refused, naming the holder; a lock left by a dead process is taken over.

    :param argv: the command line the run was started with (for the resume command it prints)
    :param on_outcomes: called at each rollout end (once an episode has finished) with the env
        steps and the rolling outcome rates; an exception it raises stops the training there and
        propagates (the checkpoints written so far stay: a tuner's pruning)
    :param on_evaluation: called after each evaluation during training (``args.periodic_eval_every``)
        with the env steps and its success rates; an exception it raises acts as ``on_outcomes``'
    """
    problems = argument_problems(args)
    if problems:
        print("; ".join(problems), file=sys.stderr)
        return 2
    with checkpoints.held(args.out) as mine:
        if not mine:
            print(f"--out {args.out} is in use by another training ({checkpoints.holder(args.out)}): wait for it "
                  "to end, or choose another --out", file=sys.stderr)
            return 2
        for folder in (args.out, args.out / run_folder.CHECKPOINTS):   # what a killed write left
            checkpoints.remove_temporary_files(folder)
        try:
            return _train_in_held_folder(args, argv, on_outcomes, on_evaluation)
        except KeyboardInterrupt:   # before training started (demonstrations, warm start) or in the evaluation
            kept = [p.name for p in (args.out / "final_model.zip", args.out / run_folder.DEMONSTRATIONS) if p.is_file()]
            print(f"interrupted; kept in {args.out}: {', '.join(kept) or 'nothing yet'}; continue with:\n  "
                  f"{run_folder.resume_command(SCRIPT, argv)}", file=sys.stderr)
            return 130


def continue_or_start(args: TrainArgs, on_outcomes: OutcomeHook | None = None,
                      on_evaluation: OutcomeHook | None = None) -> int:
    """:func:`train` into ``args.out`` whatever it holds: a run cut short continues from its newest
    complete checkpoint; a folder with a run but no complete checkpoint (cut short before its first)
    starts over; an empty folder starts. What the study and the tuner run each of their runs with.

    ``args.resume`` and ``args.overwrite`` are set from the folder; the exit code is :func:`train`'s.
    """
    resume = bool(checkpoints.complete(args.out / run_folder.CHECKPOINTS))
    overwrite = not resume and (args.out / run_folder.RUN_FILE).is_file()
    return train(dataclasses.replace(args, resume=resume, overwrite=overwrite), on_outcomes=on_outcomes,
                 on_evaluation=on_evaluation)


class _OutcomeHookCallback(BaseCallback):
    """Hands each new rollout-end entry of ``outcomes.history`` to ``hook`` (placed after ``outcomes``)."""

    def __init__(self, outcomes: EpisodeOutcomeCallback, hook: OutcomeHook) -> None:
        super().__init__()
        self.outcomes, self.hook, self.seen = outcomes, hook, 0

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        for steps, rates in self.outcomes.history[self.seen:]:
            self.hook(steps, dict(rates))
        self.seen = len(self.outcomes.history)


class _PeriodicEvaluationCallback(BaseCallback):
    """Every ``args.periodic_eval_every`` env steps (at the first rollout end past each multiple), the
    current policy's deterministic success over ``args.periodic_eval_episodes`` episodes of the full
    task, always the same ones (seeded ``seed + PERIODIC_EVAL_SEED_OFFSET``), normalised with a copy
    of the training statistics; logged as ``eval/<flag>`` and handed to ``hook``. It touches neither
    the training envs, nor their statistics, nor any random state training draws from."""

    def __init__(self, args: TrainArgs, venv: VecNormalize, hook: OutcomeHook | None) -> None:
        super().__init__()
        self.args, self.train_venv, self.hook = args, venv, hook
        self.next_due = 0

    def _schedule_next(self) -> None:
        """The next evaluation at the first multiple of the interval after the current step."""
        every = self.args.periodic_eval_every
        self.next_due = (self.num_timesteps // every + 1) * every

    def _on_training_start(self) -> None:
        self._schedule_next()

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        if self.num_timesteps < self.next_due:
            return
        self._schedule_next()
        rates = evaluate_during_training(self.model, self.train_venv, self.args)
        for flag, rate in rates.items():
            self.logger.record(f"eval/{flag}", rate)
        if self.hook is not None:
            self.hook(self.num_timesteps, rates)


def evaluate_during_training(model: PPO, train_venv: VecNormalize, args: TrainArgs) -> dict[str, float]:
    """``{flag: rate}`` of ``args.periodic_eval_episodes`` deterministic full-task episodes of
    ``model`` on seeds from ``args.seed + PERIODIC_EVAL_SEED_OFFSET``, observations normalised with a
    frozen copy of ``train_venv``'s statistics (:class:`_PeriodicEvaluationCallback`)."""
    eval_venv = VecNormalize(make_venv(args, stage=recipe.FULL_TASK_STAGE, seed=args.seed + recipe.PERIODIC_EVAL_SEED_OFFSET),
                             training=False, norm_obs=True, norm_reward=False, clip_obs=train_venv.clip_obs,
                             epsilon=train_venv.epsilon)
    eval_venv.obs_rms = copy.deepcopy(train_venv.obs_rms)
    try:
        report = evaluate_success(lambda obs: model.predict(obs, deterministic=True)[0], eval_venv,
                                  args.periodic_eval_episodes)
    finally:
        eval_venv.close()
    return {flag: report.rate(flag) for flag in SUCCESS_FLAGS}


def _train_in_held_folder(args: TrainArgs, argv: list[str] | None, on_outcomes: OutcomeHook | None = None,
                          on_evaluation: OutcomeHook | None = None) -> int:
    th.set_num_threads(args.torch_threads)
    config = recipe.load_hyperparams(args.hyperparams)
    ppo_kwargs = recipe.ppo_kwargs(config, args.policy, args.reset_mechanism)
    schedule = recipe.curriculum_schedule(config)
    identity = run_folder.identity(args, NOT_IDENTITY, config)
    try:
        run_id, resumed = run_folder.prepare(args.out, identity, args.resume, args.overwrite)
    except SystemExit as error:
        print(error, file=sys.stderr)
        return 2
    checkpoint_dir = args.out / run_folder.CHECKPOINTS
    tb_folder = args.out / run_folder.TENSORBOARD
    tb_log_name = f"{args.policy}_{args.obs_mode}"
    stage = recipe.first_stage(args.curriculum)

    # --- environments and model (fresh, or resumed from the newest complete checkpoint)
    recipe.load_compiled_step(run_env_kwargs(args, stage), progress=progress.mode_of(args.progress, args.quiet))
    venv = make_venv(args, stage=stage, seed=args.seed)
    if resumed:
        venv = VecNormalize.load(str(resumed.vecnormalize), venv)
        model = PPO.load(resumed.model, env=venv, device="cpu", tensorboard_log=str(tb_folder))
        run_folder.purge_tensorboard_after(tb_folder, tb_log_name, model.num_timesteps)
        print(f"resuming from {resumed.model.name} at {model.num_timesteps} steps")
    else:
        gamma = ppo_kwargs.get("gamma", 0.99)
        venv = vec_normalize(venv, norm_obs=True, norm_reward=True, gamma=gamma)
        model = PPO(POLICIES[args.policy], venv, seed=args.seed, device="cpu", verbose=0,
                    tensorboard_log=str(tb_folder), **ppo_kwargs)
    demos = _demonstrations(args, model, venv, stage, resumed is not None)
    checkpoints.save_json(dataclasses.asdict(args), args.out / "args.json")

    # --- callbacks: the checkpoint first (it saves at a rollout's start, before the others act on it)
    curriculum = CurriculumCallback(schedule, verbose=1) if args.curriculum else None
    energy = EnergyCallback()
    outcomes = EpisodeOutcomeCallback(SUCCESS_FLAGS)  # outcome/<flag>: learning curves whatever the stage
    earlier = resumed.manifest if resumed else {}       # what the run's earlier sessions measured
    start = time.perf_counter()
    manifest_extra = lambda: {"curriculum": getattr(model, "curriculum_state", None),  # noqa: E731
                              "wall_s": earlier.get("wall_s", 0.0) + time.perf_counter() - start}
    saver = checkpoints.AtomicCheckpointCallback(args.checkpoint_every, checkpoint_dir, run_id, identity,
                                                 extra=manifest_extra)
    callbacks = [
        saver,
        *([curriculum] if curriculum else []),
        *([demonstrations.DemonstrationRegularizer(demos, weight=args.demo_weight, half_life=args.demo_half_life,
                                                   seed=args.seed)] if args.demo_weight and demos is not None else []),
        outcomes,
        *([_OutcomeHookCallback(outcomes, on_outcomes)] if on_outcomes else []),
        *([_PeriodicEvaluationCallback(args, venv, on_evaluation)] if args.periodic_eval_every else []),
        energy,
        progress.sb3_progress_callback(args.total_timesteps, progress.mode_of(args.progress, args.quiet)),
    ]

    # --- train; Ctrl-C saves what was learned, under the steps it was trained on
    remaining = args.total_timesteps - model.num_timesteps
    first_step = model.num_timesteps
    interrupted = False
    try:
        if remaining > 0:
            model.learn(remaining, callback=CallbackList(callbacks),
                        reset_num_timesteps=not resumed, tb_log_name=tb_log_name)
    except KeyboardInterrupt:
        interrupted = True
        print("interrupted: saving", file=sys.stderr)
    wall = time.perf_counter() - start
    if interrupted:  # the steps of a rollout cut short were never trained on: they are not counted
        model.num_timesteps = max(saver.trained_steps, first_step)
        checkpoints.save(model, checkpoint_dir, run_id, identity, manifest_extra())
    checkpoints.save_model(model, args.out / "final_model.zip")
    checkpoints.atomic_write(args.out / "final_vecnormalize.pkl", venv.save)
    venv.close()
    if interrupted:
        print(f"saved {args.out / 'final_model.zip'} and a checkpoint at {model.num_timesteps} steps; "
              f"continue with:\n  {run_folder.resume_command(SCRIPT, argv)}")
        return 130

    report = final_evaluation(model, args)
    figures = benchmark_energy(model, args)
    curriculum_state = getattr(model, "curriculum_state", None) or {}
    summary = {
        "policy": args.policy, "obs_mode": args.obs_mode, "curriculum": args.curriculum,
        "env_steps": model.num_timesteps, "wall_s": round(earlier.get("wall_s", 0.0) + wall, 1),
        "steps_per_s": round(remaining / wall, 1) if remaining > 0 and wall > 0 else earlier.get("steps_per_s"),
        "final_stage": int(curriculum_state.get("stage", recipe.FULL_TASK_STAGE)) if args.curriculum
        else recipe.FULL_TASK_STAGE,
        **report.as_dict(), **figures,
        "versions": software_versions(modules=(gym_spacearm,)), "machine": machine(),
    }
    checkpoints.save_json(summary, args.out / "summary.json")
    if outcomes.history:
        plot_learning_curve(outcomes.history, args.out / LEARNING_CURVE)
    print_summary(args, summary, report, figures, wall, tb_folder)
    return 0


#: The figure of the training-time success rates written beside the model.
LEARNING_CURVE = "learning_curve.png"


def plot_learning_curve(history: list[tuple[int, dict[str, float]]], path: Path) -> None:
    """Each success flag's rolling training-time rate (the last 100 episodes, stochastic policy)
    against env steps, from :attr:`sb3_snn.callbacks.EpisodeOutcomeCallback.history`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    steps = [step for step, _ in history]
    for key in SUCCESS_FLAGS:
        ax.plot(steps, [rates.get(key, float("nan")) for _, rates in history], label=key)
    ax.axhline(recipe.LIFT_TARGET, color="gray", ls="--", lw=0.8, label=f"lift target {recipe.LIFT_TARGET:.0%}")
    ax.set(xlabel="env steps", ylabel="rate over the last 100 training episodes", ylim=(0, 1.02),
           title="training-time success (this session of the run)")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    checkpoints.atomic_write(path, lambda tmp: fig.savefig(tmp, format="png", dpi=90))
    plt.close(fig)


def _demonstrations(args: TrainArgs, model: PPO, venv: VecNormalize, stage: int, resumed: bool):
    """The run's demonstrations: collected and the policy warm-started from them in a fresh run (and
    kept in the run folder), read back from there in a resumed one; ``None`` without any.

    A resumed run whose folder lost its copy (a run folder kept without it, as ``results/tuning``
    keeps its trials) collects the same episodes again (the expert and its seeds are deterministic)
    for the regularizer, without a second warm start."""
    if not args.demo_episodes:
        return None
    kept = args.out / run_folder.DEMONSTRATIONS
    if resumed and (not args.demo_weight or kept.is_file()):
        return demonstrations.Demonstrations.load(kept) if args.demo_weight else None
    mode = progress.mode_of(args.progress, args.quiet)
    if resumed:
        print(f"{kept} is missing: collecting the run's demonstrations again (the same episodes)")
    demos = recipe.collect_demonstrations(run_env_kwargs(args, stage), args.n_envs, args.demo_episodes,
                                          model.gamma, args.seed, batched=args.vec_env == "batched", progress=mode,
                                          num_threads=physics_threads(args))
    demos.save(kept)
    if resumed:   # as a resumed run reads them back (raw observations: the run's statistics normalise them)
        return dataclasses.replace(demos, obs=None, stats=None)
    venv.obs_rms, venv.ret_rms = demos.stats.obs_rms.copy(), demos.stats.ret_rms.copy()
    recipe.warm_start(model.policy, demos, args.demo_epochs, args.demo_log_std, args.seed, progress=mode)
    return demos


def final_evaluation(model: PPO, args: TrainArgs):
    """``args.eval_episodes`` deterministic episodes of the full task, on seeds training never saw,
    with the run's frozen normalisation statistics (:func:`spacearm_lab.evaluation.evaluate_success`)."""
    eval_venv = VecNormalize.load(str(args.out / "final_vecnormalize.pkl"),
                                  make_venv(args, stage=recipe.FULL_TASK_STAGE, seed=args.seed + recipe.EVAL_SEED_OFFSET))
    eval_venv.training, eval_venv.norm_reward = False, False
    with progress.PhaseProgress("final evaluation", args.eval_episodes, "episodes",
                                progress.mode_of(args.progress, args.quiet)) as report_progress:
        report = evaluate_success(lambda obs: model.predict(obs, deterministic=True)[0], eval_venv, args.eval_episodes,
                                  progress=report_progress)
    eval_venv.close()
    return report


def benchmark_energy(model: PPO, args: TrainArgs) -> dict[str, float]:
    """One inference's energy of the trained policy on the energy benchmark's states, normalised by
    the run's final statistics (:func:`spacearm_lab.energy_report.benchmark_figures`): the figures
    evaluate.py and the energy report give the same model. TensorBoard keeps the rollouts' own curve."""
    stats = checkpoints.load_vec_normalize(args.out / "final_vecnormalize.pkl", model.observation_space, model.action_space)
    return benchmark_figures(model.policy, stats.normalize_obs)


def print_summary(args: TrainArgs, summary: dict, report, figures: dict, wall: float, tb_folder: Path) -> None:
    """The run's closing lines: budget and time, success rates against the target, one inference's
    energy and what it means, the files written and the commands that come next."""
    print(f"\n{args.policy.upper()} {args.obs_mode}, {summary['env_steps']} env steps in {wall / 60:.1f} min"
          f" (curriculum stage reached: {summary['final_stage']})")
    lift = report.rate("lifted")
    verdict = "met" if lift >= recipe.LIFT_TARGET else "missed"
    print(f"success over {report.episodes} episodes: approach {report.rate('approached'):.0%}, "
          f"grasp {report.rate('grasped'):.0%}, lift {lift:.0%} (target {recipe.LIFT_TARGET:.0%}: {verdict})")
    if figures:
        print(energy_sentence(figures))
    written = [n for n in ("final_model.zip", "final_vecnormalize.pkl", "summary.json", LEARNING_CURVE)
               if (args.out / n).is_file()]
    print(f"wrote in {args.out}: {', '.join(written)}; TensorBoard logs in {tb_folder}")
    print("the policy is final_model.zip with the observation statistics final_vecnormalize.pkl (load both); next:\n"
          f"  python examples/evaluate.py {args.out / 'final_model.zip'}   # 100 unseen-seed episodes, figure, video\n"
          f"  tensorboard --logdir {tb_folder}")


if __name__ == "__main__":
    sys.exit(main())
