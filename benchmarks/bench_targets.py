"""Speed where users step the task, as ratios measured in one run: the single env against its own
physics, the batch against its own physics, thread scaling, and PPO end to end.

    python benchmarks/bench_targets.py [--seconds 1.0] [--repeats 3] [--ppo-envs 64] [--ppo-rollouts 2]
        [--peer-python .venv-peers/bin/python]     # adds FetchPickAndPlace-v4 (benchmarks/peer_venv.sh)

Every figure is the best of ``--repeats`` interleaved repeats, and every ratio compares two things
measured in this run:

* **physics, replayed**: each measurement records the controls (``ctrl``, ``xfrc_applied``) the env
  wrote before every physics call, restores the simulator's integration state, and replays them
  through the bare ``mj_step`` loop (``mujoco.batch.Batch.step`` for the vector env) of the same
  model and threads. The replay steps exactly the states the env stepped (the script checks that its
  last state equals the env's, bit for bit), so ``step / physics`` is the cost of everything the
  env does around that physics: control law, read-out, rewards, observations, infos, wrappers.
  Pusher-v5's figure is measured the same way. Random actions; the single envs' resets are not
  timed (as Gymnasium's benchmarks do), the vector env's autoresets are.
* **real-time factor**: simulated seconds per wall second (env steps/s times the control period),
  against FetchPickAndPlace-v4's (25 Hz) when ``--peer-python`` names a Python that has it
  (``gymnasium-robotics`` needs ``mujoco`` 3.11, so it lives in its own virtual environment).
* **PPO**: ``PPO("SNNPolicy")`` and ``PPO("ANNPolicy")`` with the blocks of
  ``spacearm_lab/hyperparams.yml`` on ``VecNormalize(VecMonitor(VectorEnvAdapter(
  SpaceArmGraspVectorEnv(N))))`` (``examples/train.py``'s stack), env steps/s of ``learn`` over
  ``--ppo-rollouts`` rollouts after a warm-up one, the physics rate inside it and the epochs each
  update ran; once as the blocks are (``target_kl`` ends an update early where the policy moved
  far, which differs between the two policies), once with every update running all its epochs
  (the same work for both).
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

import gym_spacearm
from gym_spacearm.vector import SpaceArmGraspVectorEnv

#: The control period of SpaceArmGrasp-v1 (5 x 4 ms) and of FetchPickAndPlace-v4 (20 x 2 ms), s.
SPACEARM_DT, FETCH_DT = 0.02, 0.04
#: Integration-state fields of ``mujoco.batch.Batch`` saved and restored around a replay.
BATCH_STATE = ("time", "qpos", "qvel", "act", "qacc_warmstart", "ctrl", "qfrc_applied", "xfrc_applied")


@dataclass
class Pair:
    """One measurement: env steps, the env's wall seconds and the replayed physics' wall seconds."""

    steps: int
    env_s: float
    physics_s: float
    exact: bool

    @property
    def rate(self) -> float:
        return self.steps / self.env_s

    @property
    def physics_rate(self) -> float:
        return self.steps / self.physics_s

    @property
    def ratio(self) -> float:
        return self.env_s / self.physics_s


def single_pair(env: gym.Env, steps: int, segment: int, seed: int) -> Pair:
    """``steps`` random-action ``env.step`` calls in segments of at most ``segment``, each replayed
    through ``mj_step`` on the env's own model and data from the state the segment started in."""
    base = env.unwrapped
    m, d = base.model, base.data
    nstep = getattr(base, "frame_skip", 1)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    env_s = physics_s = 0.0
    done, exact = 0, True
    while done < steps:
        n = min(segment, steps - done)
        actions = rng.uniform(env.action_space.low, env.action_space.high, (n,) + env.action_space.shape)
        actions = actions.astype(env.action_space.dtype)
        start_state = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, start_state, spec)
        ctrl, xfrc = [], []
        start = time.perf_counter()
        for action in actions:
            _, _, terminated, truncated, _ = env.step(action)
            ctrl.append(d.ctrl.copy())
            xfrc.append(d.xfrc_applied.copy())
            if terminated or truncated:
                break
        env_s += time.perf_counter() - start
        taken = len(ctrl)
        end_state = np.empty_like(start_state)
        mujoco.mj_getState(m, d, end_state, spec)
        mujoco.mj_setState(m, d, start_state, spec)
        start = time.perf_counter()
        for c, x in zip(ctrl, xfrc, strict=True):
            d.ctrl[:] = c
            d.xfrc_applied[:] = x
            mujoco.mj_step(m, d, nstep=nstep)
        physics_s += time.perf_counter() - start
        replayed = np.empty_like(start_state)
        mujoco.mj_getState(m, d, replayed, spec)
        exact &= bool(np.array_equal(replayed, end_state))
        done += taken
        if taken < n:
            env.reset()
    return Pair(done, env_s, physics_s, exact)


def vector_pair(venv: SpaceArmGraspVectorEnv, batches: int, seed: int) -> Pair:
    """``batches`` random-action batched steps (autoresets included), replayed through
    ``Batch.step`` of the env's own batch from the state they started in."""
    batch = venv.engine.backend.batch
    frame_skip = venv.engine.settings.frame_skip
    venv.reset(seed=seed)
    actions = np.random.default_rng(seed).uniform(-1, 1, (batches,) + venv.action_space.shape).astype(np.float32)
    saved = {name: batch.bind(name).copy() for name in BATCH_STATE}
    ctrl, xfrc = [], []
    start = time.perf_counter()
    for action in actions:
        venv.step(action)
        ctrl.append(batch.bind("ctrl").copy())
        xfrc.append(batch.bind("xfrc_applied").copy())
    env_s = time.perf_counter() - start
    end_qpos = batch.bind("qpos").copy()
    for name, value in saved.items():
        batch.bind(name)[:] = value
    live_ctrl, live_xfrc = batch.bind("ctrl"), batch.bind("xfrc_applied")
    start = time.perf_counter()
    for c, x in zip(ctrl, xfrc, strict=True):
        live_ctrl[:] = c
        live_xfrc[:] = x
        batch.step(None, frame_skip)
    physics_s = time.perf_counter() - start
    # Autoresets write states the replay does not: only a run without one replays exactly.
    exact = bool(np.array_equal(batch.bind("qpos"), end_qpos))
    venv.reset(seed=seed)       # the env's own state again (the replay moved the batch)
    return Pair(batches * venv.num_envs, env_s, physics_s, exact)


def fetch_rate(python: str, seconds: float, seed: int) -> float:
    """FetchPickAndPlace-v4 random-action ``env.step()``/s, measured by ``python`` (resets not timed)."""
    code = (
        "import time, gymnasium as gym, gymnasium_robotics, numpy as np\n"
        "gym.register_envs(gymnasium_robotics)\n"
        f"env = gym.make('FetchPickAndPlace-v4'); env.reset(seed={seed}); env.action_space.seed({seed})\n"
        "for _ in range(20): env.step(env.action_space.sample())\n"
        "n, wall = 0, 0.0\n"
        f"while wall < {seconds}:\n"
        "    a = env.action_space.sample(); t = time.perf_counter(); _, _, te, tr, _ = env.step(a)\n"
        "    wall += time.perf_counter() - t; n += 1\n"
        "    if te or tr: env.reset()\n"
        "print(n / wall)\n")
    out = subprocess.run([python, "-c", code], check=True, capture_output=True, text=True)
    return float(out.stdout.strip().splitlines()[-1])


def ppo_rates(policy: str, n_envs: int, rollouts: int, threads: int, early_stop: bool = True) -> dict[str, float]:
    """``PPO(policy)`` with its block of ``spacearm_lab/hyperparams.yml`` on ``n_envs`` worlds:
    env steps/s of ``learn`` over ``rollouts`` rollouts after a warm-up one, the physics rate
    (env steps per second spent in ``Batch.step``) inside it, and the epochs each update ran.

    :param early_stop: keep the block's ``target_kl`` (else every update runs all its epochs: the
        same work for both policies)"""
    import torch as th
    import yaml
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    import sb3_snn  # noqa: F401
    from sb3_snn.vec_env import VectorEnvAdapter
    from spacearm_lab.recipe import HYPERPARAMS

    config = yaml.safe_load(HYPERPARAMS.read_text())["snn" if policy == "SNNPolicy" else "ann"]
    if not early_stop:
        config["target_kl"] = None
    th.set_num_threads(1)
    worlds = SpaceArmGraspVectorEnv(n_envs, stage=1, num_threads=threads)
    venv = VecNormalize(VecMonitor(VectorEnvAdapter(worlds)), gamma=config["gamma"])
    venv.seed(0)
    model = PPO(policy, venv, device="cpu", seed=0, **config)
    batch = worlds.engine.backend.batch
    per_rollout = n_envs * config["n_steps"]
    model.learn(per_rollout)                                  # warm-up rollout and update
    physics = [0.0]
    original = batch.step

    def timed(*args):
        start = time.perf_counter()
        original(*args)
        physics[0] += time.perf_counter() - start

    batch.step = timed
    epochs_before = model._n_updates
    start = time.perf_counter()
    model.learn(per_rollout * rollouts, reset_num_timesteps=False)
    wall = time.perf_counter() - start
    venv.close()
    steps = per_rollout * rollouts
    return {"rate": steps / wall, "physics_rate": steps / physics[0],
            "epochs": (model._n_updates - epochs_before) / rollouts}


def measure_envs(args: argparse.Namespace) -> tuple[dict, float | None, float]:
    """The single envs' and the vector env's pairs (best of the repeats), Fetch's rate (or None),
    and Pusher-v5's control period (s)."""
    single = gym.make("SpaceArmGrasp-v1")
    pusher = gym.make("Pusher-v5")
    vectors = {k: SpaceArmGraspVectorEnv(args.worlds, num_threads=k) for k in (1, 2)}
    single_steps = max(50, int(args.seconds * 1500))
    runs: dict = {"single": [], "pusher": [], 1: [], 2: []}
    fetch: list[float] = []
    for r in range(args.repeats):
        runs["single"].append(single_pair(single, single_steps, 200, seed=r))
        runs["pusher"].append(single_pair(pusher, single_steps * 8, 100, seed=r))
        for k, venv in vectors.items():
            batches = max(20, min(300, int(args.seconds * 8000 * k / args.worlds)))
            runs[k].append(vector_pair(venv, batches, seed=r))
        if args.peer_python:
            fetch.append(fetch_rate(args.peer_python, args.seconds, seed=r))
    res = {k: max(v, key=lambda p: p.rate) for k, v in runs.items()}
    return res, (max(fetch) if fetch else None), pusher.unwrapped.dt


def print_envs(res: dict, fetch: float | None, pusher_dt: float, worlds: int) -> None:
    print("\nSingle env (gymnasium.make, wrappers included) against its replayed mj_step loop\n")
    print("| env | env steps/s | physics env steps/s | step / physics | non-physics us per step | "
          "real-time factor | replay exact |\n|---|---|---|---|---|---|---|")
    for name, key, dt in (("SpaceArmGrasp-v1", "single", SPACEARM_DT), ("Pusher-v5", "pusher", pusher_dt)):
        p = res[key]
        print(f"| {name} | {p.rate:,.0f} | {p.physics_rate:,.0f} | {p.ratio:.2f}x | "
              f"{(p.env_s - p.physics_s) / p.steps * 1e6:.0f} | {p.rate * dt:.1f} | {'yes' if p.exact else 'no'} |")
    if fetch is not None:
        print(f"| FetchPickAndPlace-v4 | {fetch:,.0f} | - | - | - | {fetch * FETCH_DT:.1f} | - |")
        print(f"\nReal-time factor, SpaceArmGrasp-v1 / FetchPickAndPlace-v4: "
              f"{res['single'].rate * SPACEARM_DT / (fetch * FETCH_DT):.2f}x")
    print(f"\nBatched: SpaceArmGraspVectorEnv(N = {worlds}) against its replayed Batch.step loop\n")
    print("| threads | env steps/s | physics env steps/s | step / physics | replay exact |\n|---|---|---|---|---|")
    for k in (1, 2):
        p = res[k]
        print(f"| {k} | {p.rate:,.0f} | {p.physics_rate:,.0f} | {p.ratio:.2f}x | {'yes' if p.exact else 'no'} |")
    print(f"\n1 -> 2 threads, N = {worlds}: env {res[2].rate / res[1].rate:.2f}x, "
          f"physics {res[2].physics_rate / res[1].physics_rate:.2f}x")


def measure_and_print_ppo(args: argparse.Namespace) -> None:
    settings = {True: "hyperparams.yml's blocks (`target_kl` 0.05)", False: "every update all its epochs (`target_kl` off)"}
    ppo: dict[tuple[bool, str], list] = {(e, p): [] for e in settings for p in ("SNNPolicy", "ANNPolicy")}
    for _ in range(args.ppo_repeats):
        for early_stop, policy in ppo:
            ppo[early_stop, policy].append(ppo_rates(policy, args.ppo_envs, args.ppo_rollouts, threads=2,
                                                     early_stop=early_stop))
    top = {key: max(v, key=lambda x: x["rate"]) for key, v in ppo.items()}
    print(f"\nPPO end to end, N = {args.ppo_envs}, physics on 2 threads, torch on 1\n")
    print("| settings | policy | env steps/s | physics env steps/s inside | PPO / physics | epochs per update |\n"
          "|---|---|---|---|---|---|")
    for (early_stop, policy), t in top.items():
        print(f"| {settings[early_stop]} | {policy} | {t['rate']:,.0f} | {t['physics_rate']:,.0f} | "
              f"{t['rate'] / t['physics_rate']:.2f}x | {t['epochs']:.1f} |")
    for early_stop, name in settings.items():
        ratio = top[early_stop, "SNNPolicy"]["rate"] / top[early_stop, "ANNPolicy"]["rate"]
        print(f"\nSNN / ANN throughput, {name}: {ratio:.2f}x")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=1.0, help="about this long per env measurement")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved repeats; the best of each is kept")
    parser.add_argument("--worlds", type=int, default=16, help="N of the batched figures")
    parser.add_argument("--ppo-envs", type=int, default=64, help="N of the PPO figures")
    parser.add_argument("--ppo-rollouts", type=int, default=2, help="timed PPO rollouts (+ updates) per repeat")
    parser.add_argument("--ppo-repeats", type=int, default=1, help="interleaved PPO repeats (0: no PPO)")
    parser.add_argument("--peer-python", default=None, help="a Python with gymnasium-robotics for Fetch")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    import torch

    res, fetch, pusher_dt = measure_envs(args)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores; mujoco "
          f"{mujoco.__version__}, numpy {np.__version__}, torch {torch.__version__}, gym_spacearm "
          f"{gym_spacearm.__version__}; best of {args.repeats} interleaved repeats")
    print_envs(res, fetch, pusher_dt, args.worlds)
    if args.ppo_repeats > 0:
        measure_and_print_ppo(args)


if __name__ == "__main__":
    main()
