"""Train a PPO policy (spiking or its ANN twin) on SpaceArmGrasp-v0, with the paper's curriculum.

The defaults are the README's main job: a multimodal SNN on the drifting, tumbling cube, warm-started
from 200 episodes of the scripted expert and trained with PPO, the three-stage curriculum and the
expert's demonstrations kept in the loss (:mod:`sb3_snn.demonstrations`), about 20 minutes on two CPU
cores; then its grasp and lift success and the SNN-versus-ANN energy estimate.
Checkpoints (model, VecNormalize statistics, curriculum stage) land in ``<out>/checkpoints`` every
``--checkpoint-every`` steps; ``--resume`` continues from the latest one; Ctrl-C saves before it exits.

    python examples/train.py                                    # the main job
    python examples/train.py --policy ann --obs-mode unimodal   # another of the four models
    python examples/train.py --demo-episodes 0                  # PPO and the curriculum alone
    tensorboard --logdir runs                                   # curves
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import sys
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import gymnasium
import torch as th
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import CallbackList
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.utils import get_latest_run_id
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecMonitor, VecNormalize

import gym_spacearm  # noqa: F401  (registers SpaceArmGrasp-v0)
import sb3_snn  # noqa: F401  (registers "SNNPolicy" and "ANNPolicy")
from gym_spacearm.evaluation import SUCCESS_FLAGS, evaluate_success
from gym_spacearm.microgravity import DEFAULT_VARIANT, VARIANTS
from gym_spacearm.scripted import ScriptedGraspPolicy
from gym_spacearm.vector import SpaceArmGraspVectorEnv
from gym_spacearm.wrappers import OBS_MODES
from sb3_snn import checkpoints, demonstrations
from sb3_snn.callbacks import CurriculumCallback, EnergyCallback, EpisodeOutcomeCallback
from sb3_snn.curriculum import CurriculumSchedule
from sb3_snn.neurons import RESET_MECHANISMS
from sb3_snn.provenance import machine, software_versions
from sb3_snn.vec_env import VectorEnvAdapter

POLICIES = {"snn": "SNNPolicy", "ann": "ANNPolicy"}
#: ``--vec-env`` choices: ``batched`` steps the N worlds together (one batched step,
#: :class:`gym_spacearm.vector.SpaceArmGraspVectorEnv`), ``dummy`` loops over N single envs in this
#: process, ``subproc`` runs one process per env. Measured figures in docs/performance.md.
VEC_ENVS = ("batched", "dummy", "subproc")
HYPERPARAMS = Path(__file__).with_name("hyperparams.yml")
#: What a run folder holds; ``--overwrite`` removes these (and nothing else).
RUN_FILES = ("run.json", "args.json", "summary.json", "final_model.zip", "final_vecnormalize.pkl",
             "checkpoints", "tb")
#: Arguments that do not change what is trained, so a resume may change them.
NOT_IDENTITY = ("total_timesteps", "out", "checkpoint_every", "resume", "overwrite", "eval_episodes",
                "hyperparams", "progress", "torch_threads")


@dataclass
class TrainArgs:
    """Arguments of a training run (each becomes a ``--flag``)."""

    policy: str = field(default="snn", metadata={"help": f"network: one of {list(POLICIES)}"})
    obs_mode: str = field(default="multimodal", metadata={"help": "observation: multimodal or unimodal"})
    variant: str = field(default=DEFAULT_VARIANT, metadata={"help": f"task variant, one of {list(VARIANTS)}, or "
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
                                                               "exactly; default: the hyperparameters' choice, "
                                                               "else 'subtract')"})
    hyperparams: Path = field(default=HYPERPARAMS, metadata={"help": "YAML file of PPO hyperparameters"})
    progress: bool = field(default=True, metadata={"help": "show a progress bar"})
    torch_threads: int = field(default=1, metadata={"help": "torch CPU threads (batch-1 inference is "
                                                            "fastest on one)"})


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
    for name in ("demo_episodes", "demo_epochs", "demo_weight"):
        if not getattr(args, name) >= 0:  # (also refuses nan)
            problems.append(f"--{name.replace('_', '-')} must be >= 0, got {getattr(args, name)}")
    for name in ("total_timesteps", "n_envs", "checkpoint_every", "eval_episodes", "torch_threads", "demo_half_life"):
        if getattr(args, name) < 1:
            problems.append(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    if not args.hyperparams.is_file():
        problems.append(f"--hyperparams: no such file {args.hyperparams}")
    if problems:
        parser.error("; ".join(problems))
    return args


def make_venv(args: TrainArgs, stage: int, seed: int) -> VecEnv:
    """``args.n_envs`` environments in ``stage``, seeded ``seed, seed + 1, ...``, with episode statistics."""
    env_kwargs = {"obs_mode": args.obs_mode, "stage": stage, "variant": tuple(args.variant.split(","))}
    if args.vec_env == "batched":
        venv = VecMonitor(VectorEnvAdapter(SpaceArmGraspVectorEnv(args.n_envs, **env_kwargs)))
        venv.seed(seed)
        return venv
    vec_env_cls = SubprocVecEnv if args.vec_env == "subproc" and args.n_envs > 1 else DummyVecEnv
    return make_vec_env("SpaceArmGrasp-v0", n_envs=args.n_envs, seed=seed, vec_env_cls=vec_env_cls,
                        env_kwargs=env_kwargs)


def run_identity(args: TrainArgs, config: dict) -> dict:
    """What a checkpoint must have been trained with to be resumed: every argument that changes
    what is trained (not the budget, the output folder or the logging), and the hyperparameters'
    content (not the file's path)."""
    identity = {k: v for k, v in dataclasses.asdict(args).items() if k not in NOT_IDENTITY}
    return json.loads(json.dumps({**identity, "hyperparams": config}, default=str))


def resume_command(args: TrainArgs, argv: list[str] | None) -> str:
    """The command line that continues this run."""
    given = list(sys.argv[1:] if argv is None else argv)
    given = [a for a in given if a not in ("--resume", "--overwrite")]
    return " ".join(["python examples/train.py", *given, "--resume"])


def prepare_out(args: TrainArgs, identity: dict) -> tuple[str, checkpoints.Checkpoint | None]:
    """The run id and the checkpoint to resume from (``None``: a fresh run), after the checks.

    :raises SystemExit: with a message, for a folder that holds another run without ``--overwrite``,
        a ``--resume`` without a checkpoint, or a checkpoint of another run or other arguments.
    """
    run_file = args.out / "run.json"
    if args.resume:
        found = None
        if run_file.is_file():
            run = json.loads(run_file.read_text())
            differ = checkpoints.identity_differences(run["identity"], identity)
            if differ:
                raise SystemExit(f"--resume: {args.out} holds a run with other arguments ({differ}); "
                                 "resume it with its own arguments, or start a new run in another --out")
            try:
                found = checkpoints.latest(args.out / "checkpoints", run["run_id"], identity)
            except checkpoints.CheckpointMismatch as error:
                raise SystemExit(f"--resume: {error}") from None
        if found is None:
            raise SystemExit(f"--resume: no checkpoint of a run in {args.out / 'checkpoints'}")
        return run["run_id"], found
    present = [name for name in RUN_FILES if (args.out / name).exists()]
    if present and not args.overwrite:
        raise SystemExit(f"--out {args.out} already holds a run ({', '.join(present)}): pass --resume to continue "
                         "it or --overwrite to replace it, or choose another --out")
    for name in present:
        path = args.out / name
        shutil.rmtree(path) if path.is_dir() else path.unlink()
    args.out.mkdir(parents=True, exist_ok=True)
    run_id = uuid.uuid4().hex
    checkpoints.save_json({"run_id": run_id, "identity": identity}, run_file)
    return run_id, None


def purge_tensorboard_after(tb_folder: Path, tb_log_name: str, step: int) -> None:
    """Mark the TensorBoard run that a resume continues so that TensorBoard drops what the lost
    part of the run logged at ``step`` and after (a ``purge_step`` session event, as PyTorch's
    ``SummaryWriter`` writes it); the continued run then logs each step once."""
    from torch.utils.tensorboard import SummaryWriter

    run_id = get_latest_run_id(str(tb_folder), tb_log_name)
    if run_id > 0:
        SummaryWriter(log_dir=str(tb_folder / f"{tb_log_name}_{run_id}"), purge_step=step).close()


def collect_demonstrations(args: TrainArgs, stage: int, gamma: float) -> demonstrations.Demonstrations:
    """``args.demo_episodes`` episodes of the scripted expert on the run's variants (seeded from ``args.seed``)."""
    variants = tuple(args.variant.split(","))
    start = time.perf_counter()
    kwargs = dict(obs_mode=args.obs_mode, stage=stage, variant=variants)
    batched = {}
    if args.vec_env == "batched":   # the same episodes, bit for bit, from one batched engine (world i = env i)
        worlds = SpaceArmGraspVectorEnv(args.n_envs, **kwargs)
        batched = dict(vec_env=VectorEnvAdapter(worlds), targets=worlds.worlds)
    demos = demonstrations.collect(
        lambda: gymnasium.make("SpaceArmGrasp-v0", **kwargs), ScriptedGraspPolicy, args.n_envs, args.demo_episodes,
        gamma, seed=args.seed + 20_000, success_key="lifted", **batched)
    print(f"demonstrations: {demos.episodes} expert episodes ({demos.successes} lifted, {len(demos.obs)} steps, "
          f"{time.perf_counter() - start:.0f} s)")
    return demos


def warm_start(model: PPO, venv: VecNormalize, demos: demonstrations.Demonstrations, args: TrainArgs) -> None:
    """Behaviour-clone the scripted expert into ``model`` (:mod:`sb3_snn.demonstrations`) and give
    ``venv`` the normalisation statistics of the expert's observations and returns."""
    start = time.perf_counter()
    venv.obs_rms, venv.ret_rms = demos.stats.obs_rms.copy(), demos.stats.ret_rms.copy()
    losses = demonstrations.pretrain(model.policy, demos, args.demo_epochs, seed=args.seed)
    with th.no_grad():
        model.policy.log_std.fill_(args.demo_log_std)
    print(f"warm start: {args.demo_epochs} epochs: actor MSE {losses['actor_mse']:.4f}, critic MSE "
          f"{losses['critic_mse']:.3f} ({time.perf_counter() - start:.0f} s)")


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    th.set_num_threads(args.torch_threads)
    config = yaml.safe_load(args.hyperparams.read_text())
    ppo_kwargs = dict(config[args.policy])
    if args.reset_mechanism:
        policy_kwargs = dict(ppo_kwargs.get("policy_kwargs", {}))
        policy_kwargs["neuron_kwargs"] = {**policy_kwargs.get("neuron_kwargs", {}), "reset_mechanism": args.reset_mechanism}
        ppo_kwargs["policy_kwargs"] = policy_kwargs
    schedule = CurriculumSchedule(**{k: tuple(v) if isinstance(v, list) else v
                                     for k, v in config.get("curriculum", {}).items()})
    identity = run_identity(args, config)
    try:
        run_id, resumed = prepare_out(args, identity)
    except SystemExit as error:
        print(error, file=sys.stderr)
        return 2
    checkpoint_dir = args.out / "checkpoints"
    tb_log_name = f"{args.policy}_{args.obs_mode}"

    # --- environments and model (fresh, or resumed from the newest complete checkpoint)
    venv = make_venv(args, stage=1 if args.curriculum else 3, seed=args.seed)
    if resumed:
        venv = VecNormalize.load(str(resumed.vecnormalize), venv)
        model = PPO.load(resumed.model, env=venv, device="cpu", tensorboard_log=str(args.out / "tb"))
        purge_tensorboard_after(args.out / "tb", tb_log_name, model.num_timesteps)
        print(f"resuming from {resumed.model.name} at {model.num_timesteps} steps")
    else:
        gamma = ppo_kwargs.get("gamma", 0.99)
        venv = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=gamma)
        model = PPO(POLICIES[args.policy], venv, seed=args.seed, device="cpu", verbose=0,
                    tensorboard_log=str(args.out / "tb"), **ppo_kwargs)
    demos = None
    if args.demo_episodes and (args.demo_weight or not resumed):
        demos = collect_demonstrations(args, stage=1 if args.curriculum else 3, gamma=model.gamma)
        if not resumed:
            warm_start(model, venv, demos, args)
    checkpoints.save_json(dataclasses.asdict(args), args.out / "args.json")

    # --- callbacks: curriculum first (its state is on the model before a checkpoint saves it)
    callbacks = []
    curriculum = CurriculumCallback(schedule, verbose=1) if args.curriculum else None
    if curriculum:
        callbacks.append(curriculum)
    if args.demo_weight and demos is not None:
        callbacks.append(demonstrations.DemonstrationRegularizer(
            demos, weight=args.demo_weight, half_life=args.demo_half_life, seed=args.seed))
    energy = EnergyCallback()
    callbacks.append(EpisodeOutcomeCallback(SUCCESS_FLAGS))  # outcome/<flag>: learning curves whatever the stage
    manifest_extra = lambda: {"curriculum": getattr(model, "curriculum_state", None)}  # noqa: E731
    callbacks += [energy, checkpoints.AtomicCheckpointCallback(args.checkpoint_every, checkpoint_dir, run_id,
                                                               identity, extra=manifest_extra)]

    # --- train; Ctrl-C saves what was learned
    remaining = args.total_timesteps - model.num_timesteps
    start = time.perf_counter()
    interrupted = False
    try:
        if remaining > 0:
            model.learn(remaining, callback=CallbackList(callbacks), progress_bar=args.progress,
                        reset_num_timesteps=not resumed, tb_log_name=tb_log_name)
    except KeyboardInterrupt:
        interrupted = True
        print("interrupted: saving", file=sys.stderr)
    wall = time.perf_counter() - start
    if interrupted:  # a checkpoint at this very step: --resume continues from here
        checkpoints.save(model, checkpoint_dir, run_id, identity, manifest_extra())
    checkpoints.save_model(model, args.out / "final_model.zip")
    checkpoints.atomic_write(args.out / "final_vecnormalize.pkl", venv.save)
    venv.close()
    if interrupted:
        print(f"saved {args.out / 'final_model.zip'} and a checkpoint at {model.num_timesteps} steps; "
              f"continue with:\n  {resume_command(args, argv)}")
        return 130

    # --- evaluate the full task (stage 3) with frozen normalisation statistics
    eval_venv = VecNormalize.load(str(args.out / "final_vecnormalize.pkl"),
                                  make_venv(args, stage=3, seed=args.seed + 10_000))
    eval_venv.training, eval_venv.norm_reward = False, False
    report = evaluate_success(lambda obs: model.predict(obs, deterministic=True)[0], eval_venv,
                              args.eval_episodes)
    eval_venv.close()

    summary = {
        "policy": args.policy, "obs_mode": args.obs_mode, "curriculum": args.curriculum,
        "env_steps": model.num_timesteps, "wall_s": round(wall, 1),
        "steps_per_s": round(max(remaining, 0) / wall, 1) if wall > 0 else None,
        "final_stage": curriculum.stage if curriculum else 3,
        **report.as_dict(), **energy.last,
        "versions": software_versions(modules=(gym_spacearm,)), "machine": machine(),
    }
    checkpoints.save_json(summary, args.out / "summary.json")
    print(f"\n{args.policy.upper()} {args.obs_mode}, {model.num_timesteps} env steps in {wall / 60:.1f} min"
          f" (curriculum stage reached: {summary['final_stage']})")
    print(f"success over {report.episodes} episodes: approach {report.rate('approached'):.0%}, "
          f"grasp {report.rate('grasped'):.0%}, lift {report.rate('lifted'):.0%}")
    if "energy/snn_nJ_per_inference" in energy.last:
        e = energy.last
        print(f"energy per inference: SNN {e['energy/snn_nJ_per_inference']:.1f} nJ "
              f"(spike rate {e['snn/spike_rate']:.2f}) vs ANN dense bound "
              f"{e['energy/ann_nJ_per_inference']:.1f} nJ: saving {e['energy/saving']:.1%}")
    elif "energy/ann_nJ_per_inference" in energy.last:
        print(f"energy per inference: ANN {energy.last['energy/ann_nJ_per_inference']:.1f} nJ")
    print(f"wrote {args.out}/final_model.zip, summary.json; TensorBoard logs in {args.out / 'tb'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
