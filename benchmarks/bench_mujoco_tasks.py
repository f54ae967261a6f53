"""SNNPolicy, its ANN twin and SB3's MlpPolicy on standard MuJoCo tasks, with the RL Zoo's PPO settings.

    python benchmarks/bench_mujoco_tasks.py [--tasks Hopper-v5,HalfCheetah-v5] [--policies MlpPolicy,SNNPolicy,ANNPolicy]
        [--seeds 0 1 2] [--total-timesteps 1000000] [--out results/mujoco_tasks] [--summary]

One run per (task, policy, seed): PPO with the Zoo's hyperparameters (``benchmarks/mujoco_ppo.yml``,
sourced there) on ``VecNormalize(DummyVecEnv([gym.make(task)]))``, then a deterministic evaluation of
``--eval-episodes`` episodes on seeds 1,000,000+ (never used in training) with the statistics frozen:
each episode's return, length (steps, 1,000 at most) and the torso's final x (m), which tell a gait
from a policy that stands still (Hopper's 1 per healthy step pays ~1,000 for standing).
A spiking policy's spike rate and energy per inference are measured on those evaluation observations.

Runs lose nothing: each run writes an atomic checkpoint (model and normalisation statistics,
:mod:`sb3_snn.checkpoints`, the newest kept) every ``--checkpoint-every`` steps into
``<out>/<task>/<policy>_seed<k>/checkpoints/``, and a rerun of the same command continues every
unfinished run from its checkpoint (refusing one trained with other hyperparameters) and skips the
finished ones (their ``result.json``). ``--reevaluate`` evaluates the finished runs again on their final
checkpoints (a change to the evaluation applied to runs already trained).
Several processes may share one ``--out`` (one per core): each run is held by an advisory lock
(``<run>/.lock``, :func:`sb3_snn.checkpoints.held`, released when its process ends, even killed), and a process
skips the runs another one is training, so ``N`` copies of the same command share the queue.
``--export DIR`` copies each finished run's final model (``model.zip``), normalisation statistics
(``vecnormalize.pkl``) and ``result.json`` into ``DIR/<task>/<policy>_seed<k>/`` with the table as
``DIR/summary.md`` (what ``results/mujoco_tasks`` holds); the table covers every run ``DIR`` holds, so
runs trained in different sessions or on different machines are exported into one folder.
``--summary`` prints the table of mean and spread over seeds from the ``result.json`` files found
(every call also writes it to ``<out>/summary.md``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

import sb3_snn  # noqa: F401  (registers "SNNPolicy" and "ANNPolicy")
from sb3_snn import checkpoints
from sb3_snn.activity import ActivityRecorder
from sb3_snn.energy import NJ_PER_J
from sb3_snn.provenance import machine, software_versions

HYPERPARAMS = Path(__file__).with_name("mujoco_ppo.yml")
POLICIES = ("MlpPolicy", "SNNPolicy", "ANNPolicy")
EVAL_SEED = 1_000_000


def policy_kwargs(policy: str, log_std_init: float) -> dict:
    """The Zoo's network (two hidden layers of 256, separate actor and critic, PyTorch's default init)
    in each policy's terms, so that the three differ in the actor's neurons only.

    The ANN twin: its own critic encoder (``share_encoder=False``; it shares one by default) and no
    orthogonal init: it then is ``MlpPolicy``, seeded alike. The SNN: a spiking actor (LIF layers,
    its own init) and a ReLU critic of the same sizes (``critic="ann"``), the spiking-RL literature's
    hybrid (PopSAN and its successors train a spiking actor with a deep critic); the energy that
    matters, one inference, is the actor's. Its fully spiking variants (a shared encoder, a spiking
    critic of its own) are in ``results/mujoco_tasks_ablations``."""
    if policy == "MlpPolicy":
        return {"log_std_init": log_std_init, "ortho_init": False, "activation_fn": th.nn.ReLU,
                "net_arch": {"pi": [256, 256], "vf": [256, 256]}}
    if policy == "ANNPolicy":
        return {"log_std_init": log_std_init, "hidden_sizes": [256, 256], "share_encoder": False, "ortho_init": False}
    return {"log_std_init": log_std_init, "hidden_sizes": [256, 256], "critic": "ann"}


def described(kwargs: dict) -> dict:
    """``kwargs`` as JSON (a class by its name): what a checkpoint records of the network."""
    return {k: v.__name__ if isinstance(v, type) else v for k, v in kwargs.items()}


def evaluate(model: PPO, task: str, stats_path: Path, episodes: int) -> dict:
    """Deterministic returns on unseen seeds, frozen statistics; a spiking policy's activity on them."""
    venv = VecNormalize.load(str(stats_path), DummyVecEnv([lambda: gym.make(task)]))
    venv.training, venv.norm_reward = False, False
    returns, lengths, travelled, observations = [], [], [], []
    for episode in range(episodes):
        venv.seed(EVAL_SEED + episode)
        obs, done, total, steps = venv.reset(), False, 0.0, 0
        while not done:
            observations.append(obs[0])
            action = model.predict(obs, deterministic=True)[0]
            obs, _, dones, infos = venv.step(action)
            done, steps = bool(dones[0]), steps + 1
            total += float(venv.get_original_reward()[0])
        returns.append(total)
        lengths.append(steps)
        travelled.append(float(infos[0]["x_position"]))    # the torso's x at the end (it starts within 0.1 of 0)
    venv.close()
    result = {"returns": returns, "mean_return": float(np.mean(returns)), "std_return": float(np.std(returns)),
              "episode_lengths": lengths, "x_travelled_m": travelled}
    policy = model.policy
    if getattr(policy, "energy_estimate", None) is not None:     # SNNPolicy / ANNPolicy count their own operations
        batch = th.as_tensor(np.stack(observations), dtype=th.float32)
        with ActivityRecorder().attach(policy) as recorder, th.no_grad():
            policy.get_distribution(batch)
        estimate = policy.energy_estimate(recorder, batch_size=len(batch))
        steps, rate, out_rate = policy.table_rates(recorder)
        figures = policy.activity_figures(recorder)
        activity = figures.get("snn/spike_rate", figures.get("ann/active_rate"))
        result.update(kind=policy.energy_kind, activity=activity, figures=figures, rate=rate, out_rate=out_rate,
                      time_steps=steps,
                      nJ_per_inference=estimate.energy_j * NJ_PER_J / len(batch), macs=estimate.ops.macs / len(batch),
                      acs=estimate.ops.acs / len(batch))
    return result


def run(task: str, policy: str, seed: int, total: int, out: Path, every: int, episodes: int) -> dict | None:
    """Train (or continue) and evaluate one run; its ``result.json``, or None when another process holds it."""
    folder = out / task / f"{policy}_seed{seed}"
    folder.mkdir(parents=True, exist_ok=True)
    if (folder / "result.json").is_file():
        return json.loads((folder / "result.json").read_text())
    with checkpoints.held(folder) as mine:
        if not mine:
            print(f"{task} {policy} seed {seed}: being trained by another process, skipped", flush=True)
            return None
        if (folder / "result.json").is_file():      # finished by another process since the check above
            return json.loads((folder / "result.json").read_text())
        return _train_and_evaluate(task, policy, seed, total, folder, every, episodes)


def reevaluate(folder: Path, episodes: int) -> dict:
    """A finished run's ``result.json`` with its evaluation redone on its final checkpoint (training kept)."""
    result = json.loads((folder / "result.json").read_text())
    task, policy, seed = result["task"], result["policy"], result["seed"]
    final = checkpoints.latest(folder / "checkpoints", f"{task}/{policy}_seed{seed}")
    model = PPO.load(final.model, device="cpu")
    kept = {k: result[k] for k in ("task", "policy", "seed", "env_steps", "train_wall_s_this_session", "versions",
                                          "machine")
            if k in result}   # the training's record, with the software that trained it
    result = {**kept, **evaluate(model, task, final.vecnormalize, episodes), "evaluated_with": software_versions(),
              "evaluated_on": machine()}
    checkpoints.save_json(result, folder / "result.json")
    print(f"{task} {policy} seed {seed}: evaluated again, return {result['mean_return']:.1f} "
          f"+/- {result['std_return']:.1f}", flush=True)
    return result


def _train_and_evaluate(task: str, policy: str, seed: int, total: int, folder: Path, every: int,
                        episodes: int) -> dict:
    """The run in ``folder`` (held by this process): trained or continued to ``total`` steps, evaluated."""
    config = dict(yaml.safe_load(HYPERPARAMS.read_text())[task])
    n_envs, log_std_init = config["n_envs"], config["log_std_init"]
    network = policy_kwargs(policy, log_std_init)
    run_id = f"{task}/{policy}_seed{seed}"
    identity = {"task": task, "policy": policy, "seed": seed, **config, "policy_kwargs": described(network)}
    config.pop("n_envs"), config.pop("log_std_init")
    config.pop("n_timesteps")
    venv = DummyVecEnv([lambda: gym.make(task)] * n_envs)
    resumed = checkpoints.latest(folder / "checkpoints", run_id, identity)
    if resumed is not None:
        venv = VecNormalize.load(str(resumed.vecnormalize), venv)
        model = PPO.load(resumed.model, env=venv, device="cpu")
        print(f"{task} {policy} seed {seed}: resuming at {model.num_timesteps} steps", flush=True)
    else:
        venv = VecNormalize(venv, gamma=config["gamma"])
        venv.seed(seed)
        model = PPO(policy, venv, seed=seed, device="cpu", policy_kwargs=network, **config)
    start = time.perf_counter()
    remaining = total - model.num_timesteps
    if remaining > 0:
        model.learn(remaining, reset_num_timesteps=False,
                    callback=checkpoints.AtomicCheckpointCallback(every, folder / "checkpoints", run_id, identity, keep=1))
    wall = time.perf_counter() - start
    final = checkpoints.save(model, folder / "checkpoints", run_id, identity)
    checkpoints.prune(folder / "checkpoints", keep=1)
    result = {"task": task, "policy": policy, "seed": seed, "env_steps": model.num_timesteps,
              "train_wall_s_this_session": wall, **evaluate(model, task, final.vecnormalize, episodes),
              "versions": software_versions(), "machine": machine()}
    checkpoints.save_json(result, folder / "result.json")
    print(f"{task} {policy} seed {seed}: return {result['mean_return']:.1f} +/- {result['std_return']:.1f} "
          f"({wall / 60:.1f} min)", flush=True)
    return result


def summary(out: Path) -> str:
    """The table over seeds of every (task, policy) with results: each seed's mean evaluation return,
    their mean and spread, the ratio to MlpPolicy's mean on the task, and the policy's activity and
    energy per inference (spike rate for the SNN, ReLU active rate for the ANN twin)."""
    rows = ["| task | policy | seeds | return per seed | mean return | std over seeds | / MlpPolicy "
            "| episode length | final x (m) | spike rate (SNN) / active rate (ANN) | nJ per inference |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    for task_dir in sorted(p for p in out.iterdir() if p.is_dir()):
        means_by_policy = {}
        for policy in POLICIES:
            results = [json.loads(p.read_text()) for p in sorted(task_dir.glob(f"{policy}_seed*/result.json"))]
            if results:
                means_by_policy[policy] = results
        reference = np.mean([r["mean_return"] for r in means_by_policy.get("MlpPolicy", [])] or [np.nan])
        ratio = lambda mean, ref=reference: "-" if np.isnan(ref) else f"{mean / ref:.2f}"  # noqa: E731
        for policy, results in means_by_policy.items():
            means = [r["mean_return"] for r in results]
            rate = f"{np.mean([r['activity'] for r in results]):.3f}" if "activity" in results[0] else "-"
            energy = (f"{np.mean([r['nJ_per_inference'] for r in results]):.1f}" if "nJ_per_inference" in results[0]
                      else "-")  # MlpPolicy has no instrument
            per_seed = ", ".join(f"{m:.1f}" for m in means)
            length = np.mean([np.mean(r.get("episode_lengths", np.nan)) for r in results])
            travelled = np.mean([np.mean(r.get("x_travelled_m", np.nan)) for r in results])
            rows.append(f"| {task_dir.name} | {policy} | {len(results)} | {per_seed} | {np.mean(means):.1f} | "
                        f"{np.std(means):.1f} | {ratio(np.mean(means))} | {length:.0f} | {travelled:.1f} | "
                        f"{rate} | {energy} |")
    return "\n".join(rows)


def export(out: Path, target: Path) -> list[Path]:
    """Copy every finished run of ``out`` (final model, its VecNormalize statistics, ``result.json``)
    into ``target``, with the summary table of every run ``target`` then holds (runs exported before,
    from another machine or session, stay in it); the run folders written."""
    import shutil

    written = []
    for result_path in sorted(out.glob("*/*_seed*/result.json")):
        result = json.loads(result_path.read_text())
        run_id = f"{result['task']}/{result['policy']}_seed{result['seed']}"
        final = checkpoints.latest(result_path.parent / "checkpoints", run_id)
        folder = target / run_id
        folder.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(final.model, folder / "model.zip")
        shutil.copyfile(final.vecnormalize, folder / "vecnormalize.pkl")
        shutil.copyfile(result_path, folder / "result.json")
        written.append(folder)
    (target / "summary.md").write_text(summary(target) + "\n")
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", default="Hopper-v5,HalfCheetah-v5")
    parser.add_argument("--policies", default=",".join(POLICIES))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--total-timesteps", type=int, default=1_000_000)
    parser.add_argument("--checkpoint-every", type=int, default=50_000)
    parser.add_argument("--eval-episodes", type=int, default=10)
    parser.add_argument("--out", type=Path, default=Path("results/mujoco_tasks"))
    parser.add_argument("--torch-threads", type=int, default=1)
    parser.add_argument("--summary", action="store_true", help="only print the table of the finished runs")
    parser.add_argument("--export", type=Path, metavar="DIR",
                        help="copy the finished runs' final models, statistics and results into DIR (nothing trained)")
    parser.add_argument("--reevaluate", action="store_true",
                        help="evaluate the finished runs again on their final checkpoints (training untouched); "
                             "unfinished runs are not trained")
    args = parser.parse_args(argv)
    tasks, policies = args.tasks.split(","), args.policies.split(",")
    problem = _argument_problem(args, tasks, policies)
    if problem:
        parser.error(problem)
    if args.export is not None:
        written = export(args.out, args.export)
        print(f"exported {len(written)} finished runs to {args.export}")
        return 0
    if not args.summary:
        th.set_num_threads(args.torch_threads)
        _run_all(args, tasks, policies)
    if args.out.is_dir():
        table = summary(args.out)
        (args.out / "summary.md").write_text(table + "\n")
        print(table)
    return 0


def _argument_problem(args: argparse.Namespace, tasks: list[str], policies: list[str]) -> str | None:
    """The first thing wrong with the command line, or ``None``."""
    known = set(yaml.safe_load(HYPERPARAMS.read_text()))
    for task in tasks:
        if task not in known:
            return f"--tasks must be among {sorted(known)} (the tasks of {HYPERPARAMS.name}), got {task!r}"
    for policy in policies:
        if policy not in POLICIES:
            return f"--policies must be among {list(POLICIES)}, got {policy!r}"
    for name in ("total_timesteps", "checkpoint_every", "eval_episodes", "torch_threads"):
        if getattr(args, name) < 1:
            return f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}"
    return None


def _run_all(args: argparse.Namespace, tasks: list[str], policies: list[str]) -> None:
    """Train (or with ``--reevaluate``, evaluate again) every run of the queue, task by task, seed by seed."""
    for task in tasks:
        for seed in args.seeds:
            for policy in policies:
                folder = args.out / task / f"{policy}_seed{seed}"
                if not args.reevaluate:
                    run(task, policy, seed, args.total_timesteps, args.out, args.checkpoint_every, args.eval_episodes)
                elif (folder / "result.json").is_file():      # an unfinished run is left as it is
                    reevaluate(folder, args.eval_episodes)


if __name__ == "__main__":
    sys.exit(main())
