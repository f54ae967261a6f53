"""Evaluate a trained SpaceArmGrasp-v1 policy: grasp and lift success, energy, figures and a video.

The paper's protocol: K independent trials, each a batch of N environments with randomised object
positions; a trial's success rate is the fraction of its envs whose episode grasped (lifted) the cube.
Each env counts its first episode, the one its seed starts (trial ``k``'s envs are seeded
``--seed + k * N`` on). With deterministic actions all K trials' envs step at once in one vector env
(K x N worlds): a world steps exactly as alone, and the policy's batch holds every trial's rows, so
the evaluation costs one batch of episodes instead of K.
Episodes are drawn from a named condition of :mod:`gym_spacearm.conditions` (``--condition``: the
training distribution ``default``, one end of a training range, or beyond training).

    python examples/evaluate.py runs/snn_multimodal/final_model.zip            # 10 trials x 10 envs
    python examples/evaluate.py MODEL.zip --trials 10 --n-envs 10 --out runs/eval
    (without --out: eval_<condition>/ beside the model)
    python examples/evaluate.py MODEL.zip --condition all                      # every named condition
    (each in <out>/<condition>/, and the table of all in <out>/conditions.md)
    python examples/evaluate.py MODEL.zip --condition velcro --hold-feature semantic/attached=0 --out runs/ablation
    (an input ablation: that observation entry held at 0, before normalisation, in every episode)
    python -m spacearm_lab.evaluate --help                                   # the same command line

Writes to ``--out``: ``success.csv`` (one row per trial), ``summary.json`` (with one inference's
energy every way on the energy benchmark's states, :func:`spacearm_lab.energy_report.benchmark_figures`:
the figures train.py's summary and the energy report give the same model), ``energy.md`` /
``energy.csv`` (the energy table on the same states), ``trajectory.png``  (the gripper approaching the cube, and
the cube's lift over time) and ``episode.gif`` (rendered from the env; headless: ``MUJOCO_GL=osmesa``).
With several conditions, those of the first condition only, and ``conditions.md`` / ``conditions.json``.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])

import gymnasium as gym  # noqa: E402
import matplotlib  # noqa: E402
import numpy as np  # noqa: E402
import torch as th  # noqa: E402
from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import gym_spacearm  # noqa: E402
import sb3_snn  # noqa: E402,F401
from gym_spacearm.conditions import CONDITION_GROUPS, CONDITIONS, TRAINING_CONDITION, select_conditions  # noqa: E402
from gym_spacearm.vector import SpaceArmGraspVectorEnv  # noqa: E402
from gym_spacearm.wrappers import HoldFeatures, parse_held_features  # noqa: E402
from sb3_snn.checkpoints import load_sb3_model, load_vec_normalize  # noqa: E402
from sb3_snn.energy_report import to_csv, to_markdown  # noqa: E402
from sb3_snn.provenance import machine, software_versions  # noqa: E402
from sb3_snn.vec_env import VectorEnvAdapter  # noqa: E402
from spacearm_lab.energy_report import ENERGY_EPISODES, benchmark_figures, energy_sentence, scripted_energy_table  # noqa: E402
from spacearm_lab.evaluation import evaluate_success  # noqa: E402
from spacearm_lab.progress import PhaseProgress  # noqa: E402
from spacearm_lab.recipe import load_compiled_step  # noqa: E402

OBS_MODE_BY_SIZE = {58: "multimodal", 39: "unimodal"}
#: Video frame widths (pixels) the scene renders: its offscreen buffer is 640 x 480 (the MJCF's ``offwidth``).
VIDEO_SIZES = (16, 640)
#: The policies an evaluation measures (its energy figures need their activity probes).
EVALUATED_POLICIES = ("SNNPolicy", "ANNPolicy")


@dataclass
class EvalArgs:
    """Arguments of an evaluation (each becomes a ``--flag``; ``model`` is positional)."""

    model: Path = field(metadata={"help": "a saved model (.zip)"})
    vecnormalize: Path | None = field(default=None, metadata={
        "help": "its VecNormalize statistics (default: final_vecnormalize.pkl beside the model, if any)"})
    trials: int = field(default=10, metadata={"help": "independent trials K"})
    n_envs: int = field(default=10, metadata={"help": "environments (episodes) per trial N"})
    seed: int = field(default=1_000_000, metadata={"help": "seed of the first env of the first trial"})
    condition: str = field(default=TRAINING_CONDITION, metadata={
        "help": f"the named condition episodes are drawn from: one of {list(CONDITIONS)}, a group "
                f"{list(CONDITION_GROUPS)}, or several joined by commas (gym_spacearm.conditions)"})
    out: Path | None = field(default=None, metadata={"help": "output directory (default: eval_<condition> beside "
                                                             "the model, so evaluations of two models or "
                                                             "conditions do not overwrite each other)"})
    figure_episodes: int = field(default=3, metadata={"help": "episodes drawn in trajectory.png"})
    video_episodes: int = field(default=1, metadata={"help": "episodes in episode.gif (0: no video)"})
    video_size: int = field(default=320, metadata={"help": "video frame width in pixels"})
    energy_episodes: int = field(default=ENERGY_EPISODES, metadata={
        "help": "scripted episodes of the energy benchmark, the states one inference's energy is measured on "
                "(the same as train.py's summary and the energy report by default; 0: no energy)"})
    stochastic: bool = field(default=False, metadata={
        "help": "sample each action from the policy's distribution (torch seeded per trial from --seed) instead "
                "of taking its mean; the mean is the primary protocol, sampling the training-time behaviour"})
    quiet: bool = field(default=False, metadata={"help": "no progress output (a bar on a terminal, else a line "
                                                         "every 30 s)"})
    hold_feature: list[str] = field(default_factory=list, metadata={
        "help": "NAME=VALUE: hold an observation entry (a feature name such as semantic/attached) at VALUE "
                "in every episode, an input ablation; repeatable"})


def parse_args(argv: list[str] | None = None) -> EvalArgs:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", type=Path, help=EvalArgs.__dataclass_fields__["model"].metadata["help"])
    for f in dataclasses.fields(EvalArgs)[1:]:
        if f.name == "hold_feature":
            parser.add_argument("--hold-feature", action="append", default=[], metavar="NAME=VALUE",
                                help=f.metadata["help"])
            continue
        kind = Path if f.name in ("vecnormalize", "out") else str if f.name == "condition" else int
        if f.type in (bool, "bool"):
            parser.add_argument("--" + f.name.replace("_", "-"), action="store_true", help=f.metadata["help"])
            continue
        text = f.metadata["help"]
        parser.add_argument("--" + f.name.replace("_", "-"), type=kind, default=f.default,
                            help=text if "(default:" in text else text + " (default: %(default)s)")
    args = EvalArgs(**vars(parser.parse_args(argv)))
    problem = _argument_problem(args)
    if problem:
        parser.error(problem)
    return args


def _argument_problem(args: EvalArgs) -> str | None:
    """The first thing wrong with ``args`` (resolving the defaults of ``out`` and ``vecnormalize``), or ``None``."""
    if args.model.is_dir():
        inside = args.model / "final_model.zip"
        return (f"model: {args.model} is a folder; give the model file in it, e.g. {inside}"
                + ("" if inside.is_file() else " (a training run's final model; a checkpoint is "
                                               "checkpoints/model_<n>_steps.zip)"))
    if not args.model.is_file():
        return f"model: no such file {args.model}"
    try:
        select_conditions(args.condition)
    except ValueError as error:
        return f"--{error}"
    if args.out is None:
        args.out = args.model.parent / f"eval_{args.condition.replace(',', '+')}"
    if args.vecnormalize is None and (args.model.parent / "final_vecnormalize.pkl").is_file():
        args.vecnormalize = args.model.parent / "final_vecnormalize.pkl"
    if args.vecnormalize is not None and not args.vecnormalize.is_file():
        return f"--vecnormalize: no such file {args.vecnormalize}"
    bad = [f"--{name.replace('_', '-')} must be >= {low}, got {getattr(args, name)}"
           for names, low in ((("trials", "n_envs"), 1), (("seed", "figure_episodes", "video_episodes",
                                                          "energy_episodes"), 0))
           for name in names if getattr(args, name) < low]
    if bad:
        return bad[0]
    if args.video_episodes and not VIDEO_SIZES[0] <= args.video_size <= VIDEO_SIZES[1]:
        return f"--video-size must be in [{VIDEO_SIZES[0]}, {VIDEO_SIZES[1]}] pixels (the scene's offscreen buffer), " \
               f"got {args.video_size}"
    try:
        parse_held_features(args.hold_feature)
    except ValueError as error:
        return f"--hold-feature: {error}"
    return None


def make_env(obs_mode: str, held: dict[str, float] | None = None, **env_kwargs) -> gym.Env:
    """One env of the full task (stage 3); ``held``: feature name -> value, held by :class:`HoldFeatures`."""
    env = gym.make("SpaceArmGrasp-v1", obs_mode=obs_mode, stage=3, **env_kwargs)
    return HoldFeatures(env, held) if held else env


def make_venv(obs_mode: str, n_envs: int, seed: int, stats: Path | None, held: dict[str, float] | None = None,
              batched: bool = True, **env_kwargs):
    """N envs of the full task (stage 3), seeded ``seed, seed + 1, ...``, normalised like in training;
    ``held``: observation entries held at a value (:class:`gym_spacearm.wrappers.HoldFeatures`).

    :param batched: one batched vector env (world ``i`` steps exactly as a single env seeded alike),
        else a ``DummyVecEnv`` of single envs (for rendering, and for held features)
    """
    if batched and not held and "render_mode" not in env_kwargs:
        venv = VectorEnvAdapter(SpaceArmGraspVectorEnv(n_envs, obs_mode=obs_mode, stage=3, **env_kwargs))
    else:
        venv = DummyVecEnv([lambda: make_env(obs_mode, held, **env_kwargs)] * n_envs)
    venv.seed(seed)
    if stats is not None:
        venv = VecNormalize.load(str(stats), venv)
        venv.training, venv.norm_reward = False, False
    return venv


def record_episodes(model, obs_mode: str, args: EvalArgs, episodes: int, render: bool,
                    held: dict[str, float] | None = None):
    """Roll ``episodes`` out in one env: per step the gripper-centre and cube positions, the lift, frames
    (``held``: the observation entries held, as in the evaluation)."""
    kwargs = {"render_mode": "rgb_array", "width": args.video_size, "height": args.video_size * 3 // 4} if render else {}
    venv = make_venv(obs_mode, 1, args.seed - 1, args.vecnormalize, held, batched=False,
                     **CONDITIONS[args.condition].env_kwargs(), **kwargs)
    base = venv.venv.envs[0].unwrapped if isinstance(venv, VecNormalize) else venv.envs[0].unwrapped
    traces, frames = [], []
    obs = venv.reset()
    for _ in range(episodes):
        trace = {"p_mid": [], "p_obj": [], "lift": [], "flags": []}
        done = False
        while not done:
            f = base.last_frame
            trace["p_mid"].append(f["p_mid"].copy())
            trace["p_obj"].append(f["p_obj"].copy())
            trace["lift"].append(f["lift"])
            if render:
                frames.append(base.render())
            obs, _, dones, infos = venv.step(model.predict(obs, deterministic=True)[0])
            done = bool(dones[0])
            trace["flags"].append({k: bool(infos[0].get(k)) for k in ("approached", "grasped", "lifted")})
        traces.append({k: np.asarray(v) if k != "flags" else v for k, v in trace.items()})
    venv.close()
    return traces, frames


def write_energy_table(model, obs_mode: str, args: EvalArgs) -> tuple[list, dict[str, float]]:
    """The energy table (``energy.md``, ``energy.csv``) and the figures of one inference
    (:func:`spacearm_lab.energy_report.benchmark_figures`) of the model on the energy benchmark's
    ``args.energy_episodes`` scripted episodes, normalised as the model saw them in training."""
    normalize = lambda x: x  # noqa: E731
    if args.vecnormalize is not None:
        stats = VecNormalize.load(str(args.vecnormalize), make_venv(obs_mode, 1, 0, None))
        normalize = stats.normalize_obs
    table = scripted_energy_table([(args.model.parent.name or "model", model.policy, normalize)], args.energy_episodes)
    (args.out / "energy.md").write_text(to_markdown(table))
    (args.out / "energy.csv").write_text(to_csv(table))
    return table, benchmark_figures(model.policy, normalize, args.energy_episodes)


def write_figure_and_video(model, obs_mode: str, args: EvalArgs, held: dict[str, float]) -> None:
    """``trajectory.png`` (``args.figure_episodes``) and ``episode.gif`` (``args.video_episodes``)."""
    episodes = max(args.figure_episodes, args.video_episodes)
    traces, frames = record_episodes(model, obs_mode, args, episodes, render=args.video_episodes > 0, held=held)
    env = gym.make("SpaceArmGrasp-v1")
    dt, lift_height = env.unwrapped.dt, env.unwrapped.reward_config.lift_height
    env.close()
    if args.figure_episodes:
        plot_trajectories(traces[: args.figure_episodes], dt, lift_height, args.out / "trajectory.png")
    if args.video_episodes:
        import imageio

        steps = sum(len(tr["lift"]) for tr in traces[: args.video_episodes])
        imageio.mimsave(args.out / "episode.gif", frames[:steps][::2], duration=2 * dt * 1000, loop=0)


def plot_trajectories(traces, dt: float, lift_height: float, path: Path) -> None:
    fig, (ax_xy, ax_z, ax_lift) = plt.subplots(1, 3, figsize=(15, 4.2))
    for i, tr in enumerate(traces):
        rel = tr["p_mid"] - tr["p_obj"]
        t = np.arange(len(rel)) * dt
        ax_xy.plot(rel[:, 0] * 100, rel[:, 1] * 100, label=f"episode {i + 1}")
        ax_xy.plot(rel[-1, 0] * 100, rel[-1, 1] * 100, "o", color=ax_xy.lines[-1].get_color())
        ax_z.plot(t, np.linalg.norm(rel, axis=1) * 100)
        ax_lift.plot(t, tr["lift"] * 100)
    ax_xy.plot(0, 0, "k*", markersize=12, label="cube centre")
    ax_xy.set(xlabel="x (cm, world)", ylabel="y (cm, world)", title="gripper centre relative to the cube (X-Z plane)")
    ax_xy.axis("equal")
    ax_xy.legend(fontsize=8)
    ax_z.axhline(2.0, color="gray", ls="--", label="approach radius")
    ax_z.set(xlabel="time (s)", ylabel="distance (cm)", title="gripper centre to cube centre")
    ax_z.legend(fontsize=8)
    ax_lift.axhline(lift_height * 100, color="gray", ls="--", label="lift target h")
    ax_lift.set(xlabel="time (s)", ylabel="lift (cm, along the paper's Y)", title="cube height over time")
    ax_lift.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Parse the command line and evaluate (:func:`evaluate`); the exit code."""
    return evaluate(parse_args(argv))


def run_trials(model, obs_mode: str, args: EvalArgs, held: dict[str, float]) -> tuple[list, list, list]:
    """``args.trials`` trials of ``args.n_envs`` episodes in ``args.condition``: one row per trial
    (:meth:`~spacearm_lab.evaluation.SuccessReport.as_dict`), every episode's peak pad force and
    peak contact force (N).

    Trial ``k``'s envs are seeded ``args.seed + k * args.n_envs`` on, each counted for its first
    episode. Deterministic actions: every trial's envs step at once in one vector env (world ``i``
    of a batch steps exactly as alone, and the policy acts on each row of its batch as on that row
    alone), so the trials cost one batch of episodes. Sampled actions: trial by trial, each from
    its own seed."""
    phase = PhaseProgress(f"evaluation, {args.condition}", args.trials * args.n_envs, "episodes",
                          "off" if args.quiet else "auto")
    if args.stochastic:
        reports = [_sampled_trial(model, obs_mode, args, held, k, lambda done, k=k: phase(k * args.n_envs + done))
                   for k in range(args.trials)]
    else:
        venv = make_venv(obs_mode, args.trials * args.n_envs, args.seed, args.vecnormalize, held,
                         **CONDITIONS[args.condition].env_kwargs())
        every = evaluate_success(lambda obs: model.predict(obs, deterministic=True)[0], venv,
                                 args.trials * args.n_envs, progress=phase)
        venv.close()
        reports = [every.of_envs(range(k * args.n_envs, (k + 1) * args.n_envs)) for k in range(args.trials)]
    phase.close()
    rows = [{"trial": k + 1, **report.as_dict()} for k, report in enumerate(reports)]
    return (rows, [f for report in reports for f in report.peak_forces],
            [f for report in reports for f in report.peak_contact_forces])


def _sampled_trial(model, obs_mode: str, args: EvalArgs, held: dict[str, float], k: int, progress):
    """Trial ``k`` with sampled actions, from its own seed (it repeats alone, in any order), the
    caller's torch random state left as it was."""
    venv = make_venv(obs_mode, args.n_envs, args.seed + k * args.n_envs, args.vecnormalize, held,
                     **CONDITIONS[args.condition].env_kwargs())
    with th.random.fork_rng(devices=[]):
        th.manual_seed(args.seed + k * args.n_envs)
        report = evaluate_success(lambda obs: model.predict(obs, deterministic=False)[0], venv, args.n_envs,
                                  progress=progress)
    venv.close()
    return report


def load_checked_model(model_path: Path, vecnormalize: Path | None) -> tuple[PPO, str]:
    """The model of ``model_path`` and its observation mode, once it is known to fit the task and
    its statistics (``vecnormalize``, if any).

    :raises ValueError: naming the file: not a readable SB3 model, a policy other than
        :data:`EVALUATED_POLICIES`, inputs of no observation mode, or statistics of other observations
    """
    try:
        model = load_sb3_model(model_path)
    except ValueError as error:
        raise ValueError(f"model: {error}") from None
    policy = type(model.policy).__name__
    if policy not in EVALUATED_POLICIES:
        raise ValueError(f"model: {model_path}: its policy is {policy}; the evaluation measures the policies of "
                         f"sb3_snn {list(EVALUATED_POLICIES)} (their energy needs the activity probes)")
    shape = model.observation_space.shape
    if shape is None or len(shape) != 1 or shape[0] not in OBS_MODE_BY_SIZE:
        raise ValueError(f"model: {model_path} takes observations of shape {shape}, which match no obs_mode "
                         f"of SpaceArmGrasp-v1 ({OBS_MODE_BY_SIZE})")
    if vecnormalize is not None:
        try:
            load_vec_normalize(vecnormalize, model.observation_space, model.action_space)
        except ValueError as error:
            raise ValueError(f"--vecnormalize: {error}") from None
    return model, OBS_MODE_BY_SIZE[shape[0]]


def evaluate(args: EvalArgs) -> int:
    """Evaluate ``args.model`` in ``args.condition`` and write the results to ``args.out``; the exit
    code (0, or 2 for a model or a held feature that does not fit the task). Several conditions:
    each in ``args.out / <condition>`` and their table (:func:`evaluate_conditions`)."""
    names = select_conditions(args.condition)
    if len(names) > 1:
        return evaluate_conditions(args, names)
    th.set_num_threads(1)
    try:
        model, obs_mode = load_checked_model(args.model, args.vecnormalize)
    except ValueError as error:
        print(f"evaluate.py: error: {error}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    held = parse_held_features(args.hold_feature)
    if held:
        try:
            make_env(obs_mode, held).close()
        except ValueError as error:
            print(f"--hold-feature: {error}", file=sys.stderr)
            return 2

    # --- K trials of N envs
    load_compiled_step({"obs_mode": obs_mode, "stage": 3}, progress="off" if args.quiet else "auto")
    rows, peak_forces, contact_forces = run_trials(model, obs_mode, args, held)
    with open(args.out / "success.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    summary = {"model": str(args.model), "obs_mode": obs_mode, "condition": args.condition,
               "held_out": CONDITIONS[args.condition].held_out, "trials": args.trials,
               "actions": "stochastic" if args.stochastic else "deterministic",
               "n_envs": args.n_envs, "episodes": args.trials * args.n_envs, "held_features": held}
    summary["max_peak_contact_speed"] = max(r["max_peak_contact_speed"] for r in rows)
    summary["median_peak_pad_force"] = float(np.median(peak_forces))
    summary["median_peak_contact_force"] = float(np.median(contact_forces))
    for key in ("approached_rate", "grasped_rate", "lifted_rate", "held_at_end_rate", "mean_return"):
        values = [r[key] for r in rows]
        summary[key] = float(np.mean(values))
        summary[key + "_std"] = float(np.std(values))
    summary["versions"], summary["machine"] = software_versions(modules=(gym_spacearm,)), machine()

    # --- one inference's energy, every way, on the energy benchmark's states (train.py's and the report's)
    table, figures = write_energy_table(model, obs_mode, args) if args.energy_episodes else ([], {})
    summary.update(figures)
    if args.figure_episodes or args.video_episodes:
        write_figure_and_video(model, obs_mode, args, held)
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2))

    print(f"{args.model}: {obs_mode}, condition {args.condition}, {args.trials} trials x {args.n_envs} envs"
          + (", stochastic actions" if args.stochastic else "")
          + "".join(f", {name} held at {value:g}" for name, value in held.items()))
    for key, name in (("approached_rate", "approach"), ("grasped_rate", "grasp"), ("lifted_rate", "lift")):
        print(f"  {name:8s} success {summary[key]:6.1%} +- {summary[key + '_std']:.1%} (std over trials)")
    print(f"  peak contact-point speed {summary['max_peak_contact_speed']:.3f} m/s (max over episodes), median peak "
          f"pad force {summary['median_peak_pad_force']:.1f} N")
    if figures:
        print("  " + energy_sentence(figures))
        print(to_markdown(table), end="")
    print(f"wrote {args.out}")
    return 0


#: The columns of ``conditions.md``: (summary key, header).
CONDITION_COLUMNS = (("approached_rate", "approach"), ("grasped_rate", "grasp"), ("lifted_rate", "lift"),
                     ("max_peak_contact_speed", "peak contact-point speed, max (m/s)"),
                     ("median_peak_pad_force", "peak pad force, median (N)"),
                     ("median_peak_contact_force", "peak contact force, median (N)"))


def evaluate_conditions(args: EvalArgs, names: tuple[str, ...]) -> int:
    """:func:`evaluate` in each condition of ``names`` (into ``args.out / name``; the figures, video and
    energy table for the first only), then ``conditions.json`` and ``conditions.md`` in ``args.out``."""
    summaries = {}
    for i, name in enumerate(names):
        one = dataclasses.replace(args, condition=name, out=args.out / name)
        if i:
            one.figure_episodes = one.video_episodes = one.energy_episodes = 0
        code = evaluate(one)
        if code:
            return code
        summaries[name] = json.loads((one.out / "summary.json").read_text())
    (args.out / "conditions.json").write_text(json.dumps(summaries, indent=2))
    lines = ["| condition | held out | " + " | ".join(header for _, header in CONDITION_COLUMNS) + " |",
             "|---" * (len(CONDITION_COLUMNS) + 2) + "|"]
    for name, summary in summaries.items():
        cells = [f"{summary[key]:.0%}" if key.endswith("_rate") else f"{summary[key]:.3g}" for key, _ in CONDITION_COLUMNS]
        lines.append(f"| {name} | {'yes' if CONDITIONS[name].held_out else 'no'} | " + " | ".join(cells) + " |")
    table = "\n".join(lines) + "\n"
    (args.out / "conditions.md").write_text(table)
    print(f"{args.model}: {len(names)} conditions, {args.trials} trials x {args.n_envs} envs each")
    print(table, end="")
    print(f"wrote {args.out / 'conditions.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
