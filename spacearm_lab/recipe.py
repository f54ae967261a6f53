"""The training recipe of SpaceArmGrasp-v1, shared by every trainer (SB3's PPO, :class:`sb3_snn.torch_ppo.TorchPPO`).

One definition of each step of the main job, so that ``spacearm_lab.train`` (SB3) and
``spacearm_lab.train_torch`` (PPO on device tensors) train the same thing:

* the hyperparameters: :data:`HYPERPARAMS` (``hyperparams.yml``: one PPO block per network, and
  the curriculum's schedule), read by :func:`load_hyperparams`, :func:`ppo_kwargs` and
  :func:`curriculum_schedule`;
* the environments: :func:`env_kwargs` and :func:`make_venv` (SB3 ``VecEnv`` of the chosen kind),
  and :func:`load_compiled_step` (the engine's compiled step, loaded before a run's phases start);
* the warm start: :func:`collect_demonstrations` (the scripted expert's episodes, from one batched
  engine) and :func:`warm_start` (behaviour cloning, then the exploration noise);
* the seeds: training envs at ``seed``, evaluation envs at ``seed + EVAL_SEED_OFFSET``, the
  expert's episodes at ``seed + DEMO_SEED_OFFSET``, the evaluations during training at
  ``seed + PERIODIC_EVAL_SEED_OFFSET``, so no two share an episode.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import torch as th
import yaml
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecMonitor

import gym_spacearm  # noqa: F401  (registers SpaceArmGrasp-v1)
import sb3_snn  # noqa: F401  (registers "SNNPolicy" and "ANNPolicy")
from gym_spacearm.scripted import ScriptedGraspPolicy
from gym_spacearm.vector import SpaceArmGraspVectorEnv
from sb3_snn import demonstrations
from sb3_snn.curriculum import CurriculumSchedule
from sb3_snn.vec_env import VectorEnvAdapter
from spacearm_lab.progress import PhaseProgress

#: The networks by their short names, as SB3 knows their policies.
POLICIES = {"snn": "SNNPolicy", "ann": "ANNPolicy"}
#: The paper's four models, ``(policy, obs_mode)``: the study's and the tuning's.
MODELS = (("snn", "multimodal"), ("ann", "multimodal"), ("snn", "unimodal"), ("ann", "unimodal"))
#: The PPO hyperparameters of both networks and the curriculum's schedule.
HYPERPARAMS = Path(__file__).with_name("hyperparams.yml")
#: How SB3's envs run: ``batched`` steps the N worlds together (one batched step,
#: :class:`gym_spacearm.vector.SpaceArmGraspVectorEnv`), ``dummy`` loops over N single envs in this
#: process, ``subproc`` runs one process per env. Measured figures in docs/performance.md.
VEC_ENVS = ("batched", "dummy", "subproc")
#: The evaluation's envs are seeded from the run's seed plus this (episodes training never saw).
EVAL_SEED_OFFSET = 10_000
#: The scripted expert's demonstration episodes are seeded from the run's seed plus this.
DEMO_SEED_OFFSET = 20_000
#: The evaluations during training (``train.py --periodic-eval-every``) are seeded from the run's
#: seed plus this: the same episodes at every evaluation, none of them training's or the final evaluation's.
PERIODIC_EVAL_SEED_OFFSET = 30_000
#: The stage every run is evaluated in (the full task), and the one a run without curriculum trains in.
FULL_TASK_STAGE = 3
#: The info flag the warm start counts as the expert's success.
DEMO_SUCCESS_KEY = "lifted"
#: The lift rate the main job aims at over its final evaluation (the README's target).
LIFT_TARGET = 0.8
#: Seconds after which loading the compiled step says that it is compiling (a cached load takes 1-2 s).
COMPILE_NOTICE_S = 3.0


def load_hyperparams(path: str | Path = HYPERPARAMS) -> dict[str, Any]:
    """The hyperparameters file as a dict (blocks ``snn``, ``ann``, ``curriculum``).

    :raises ValueError: naming the file, when it is not a mapping
    """
    config = yaml.safe_load(Path(path).read_text())
    if not isinstance(config, dict):
        raise ValueError(f"{path}: a hyperparameters file is a mapping of blocks (snn, ann, curriculum), "
                         f"got {type(config).__name__}")
    return config


def save_hyperparams(config: Mapping[str, Any], path: str | Path) -> Path:
    """Write ``config`` as a hyperparameters file at ``path`` (atomically, and only when its text
    changes: a run continued with the same configuration finds its file as it was); ``path``."""
    from sb3_snn.checkpoints import atomic_write

    path, text = Path(path), yaml.safe_dump(dict(config), sort_keys=False)
    if not path.is_file() or path.read_text() != text:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, lambda tmp: Path(tmp).write_text(text))
    return path


def ppo_kwargs(config: Mapping[str, Any], policy: str, reset_mechanism: str = "") -> dict[str, Any]:
    """The SB3 ``PPO`` keyword arguments of ``policy`` (``"snn"`` or ``"ann"``) from ``config``.

    :param reset_mechanism: the SNN's LIF reset instead of the block's (``""``: the block's own)
    """
    if policy not in POLICIES:
        raise ValueError(f"policy must be one of {list(POLICIES)}, got {policy!r}")
    kwargs = dict(config[policy])
    if reset_mechanism:
        policy_kwargs = dict(kwargs.get("policy_kwargs", {}))
        policy_kwargs["neuron_kwargs"] = {**policy_kwargs.get("neuron_kwargs", {}), "reset_mechanism": reset_mechanism}
        kwargs["policy_kwargs"] = policy_kwargs
    return kwargs


def curriculum_schedule(config: Mapping[str, Any]) -> CurriculumSchedule:
    """The curriculum's schedule of ``config``'s ``curriculum`` block (YAML lists become tuples)."""
    return CurriculumSchedule(**{k: tuple(v) if isinstance(v, list) else v
                                 for k, v in config.get("curriculum", {}).items()})


def first_stage(curriculum: bool) -> int:
    """The stage a run starts in: 1 with the curriculum, else the full task."""
    return 1 if curriculum else FULL_TASK_STAGE


def env_kwargs(obs_mode: str, variants: Sequence[str], stage: int) -> dict[str, Any]:
    """The keyword arguments of ``SpaceArmGrasp-v1`` (single or vector) for a run."""
    return {"obs_mode": obs_mode, "stage": stage, "variant": tuple(variants)}


def make_venv(n_envs: int, vec_env: str, kwargs: Mapping[str, Any], seed: int,
              num_threads: int | None = None) -> VecEnv:
    """``n_envs`` environments of ``kwargs`` (:func:`env_kwargs`) as an SB3 ``VecEnv``, seeded
    ``seed, seed + 1, ...``, with episode statistics.

    :param vec_env: one of :data:`VEC_ENVS`
    :param num_threads: the batched env's physics threads (``None``: the machine's cores)
    """
    if vec_env not in VEC_ENVS:
        raise ValueError(f"vec_env must be one of {list(VEC_ENVS)}, got {vec_env!r}")
    if vec_env == "batched":
        venv = VecMonitor(VectorEnvAdapter(SpaceArmGraspVectorEnv(n_envs, num_threads=num_threads, **kwargs)))
        venv.seed(seed)
        return venv
    vec_env_cls = SubprocVecEnv if vec_env == "subproc" and n_envs > 1 else DummyVecEnv
    return make_vec_env("SpaceArmGrasp-v1", n_envs=n_envs, seed=seed, vec_env_cls=vec_env_cls, env_kwargs=dict(kwargs))


def load_compiled_step(kwargs: Mapping[str, Any], progress: str = "auto") -> float:
    """Step ``kwargs``'s batched env (two worlds) and single env once each, so that the engine's
    compiled step (:mod:`gym_spacearm.kernels`) is loaded before a run's phases start and time
    themselves. numba compiles it for this machine in the first process after an install (half a
    minute on two cores: the batched env's arrays and the single env's have types of their own) and
    loads it from its cache in every process after it (1-2 s); a load that takes longer than
    :data:`COMPILE_NOTICE_S` says so as it goes, and how long it took.

    :param progress: a mode of :mod:`spacearm_lab.progress`; ``"off"`` prints nothing
    :return: the seconds it took
    """
    quiet = progress == "off"
    notice = threading.Timer(COMPILE_NOTICE_S, print, args=(
        "compiling the environment's step for this machine (numba: once after an install, about half a "
        "minute; kept for the next runs)",), kwargs={"flush": True})
    notice.daemon = True
    start = time.perf_counter()
    if not quiet:
        notice.start()
    try:
        # Two worlds: with one, numpy calls the batch's strided per-world arrays contiguous, and
        # numba would compile for that layout, which no run of more worlds uses.
        for env in (SpaceArmGraspVectorEnv(2, **kwargs), gymnasium.make("SpaceArmGrasp-v1", **kwargs)):
            env.reset(seed=0)
            env.step(np.zeros(env.action_space.shape, dtype=env.action_space.dtype))
            env.close()
    finally:
        notice.cancel()
    seconds = time.perf_counter() - start
    if not quiet and seconds > COMPILE_NOTICE_S:
        print(f"compiled the environment's step in {seconds:.0f} s")
    return seconds


def collect_demonstrations(kwargs: Mapping[str, Any], n_envs: int, episodes: int, gamma: float, seed: int,
                           batched: bool = True, progress: str = "off",
                           num_threads: int | None = None) -> demonstrations.Demonstrations:
    """``episodes`` episodes of the scripted expert in envs of ``kwargs`` (:func:`env_kwargs`),
    seeded from ``seed + DEMO_SEED_OFFSET``; prints one line with their count and time.

    :param batched: run the ``n_envs`` envs as one batched engine (world ``i`` = env ``i``, the same
        episodes bit for bit as single envs), else as a loop over single envs
    :param progress: the mode of the phase's progress (:mod:`spacearm_lab.progress`)
    :param num_threads: the batched envs' physics threads (``None``: the machine's cores)
    """
    start = time.perf_counter()
    batch: dict[str, Any] = {}
    if batched:
        worlds = SpaceArmGraspVectorEnv(n_envs, num_threads=num_threads, **kwargs)
        batch = {"vec_env": VectorEnvAdapter(worlds), "targets": worlds.worlds}
    with PhaseProgress("demonstrations", episodes, "episodes", progress) as report:
        demos = demonstrations.collect(lambda: gymnasium.make("SpaceArmGrasp-v1", **kwargs), ScriptedGraspPolicy,
                                       n_envs, episodes, gamma, seed=seed + DEMO_SEED_OFFSET,
                                       success_key=DEMO_SUCCESS_KEY, progress=report, **batch)
    print(f"demonstrations: {demos.episodes} expert episodes ({demos.successes} lifted, {len(demos.obs)} steps, "
          f"{time.perf_counter() - start:.0f} s)")
    return demos


def warm_start(policy: ActorCriticPolicy, demos: demonstrations.Demonstrations, epochs: int, log_std: float,
               seed: int, progress: str = "off") -> dict[str, float]:
    """Behaviour-clone the expert's ``demos`` into ``policy`` (:func:`sb3_snn.demonstrations.pretrain`),
    then set its log-std to ``log_std`` (exploring near the expert); prints one line.

    The caller gives its normaliser the demonstrations' statistics (``demos.stats``): SB3's
    ``VecNormalize`` or :class:`sb3_snn.torch_ppo.TorchPPO`'s own.

    :param progress: the mode of the phase's progress (:mod:`spacearm_lab.progress`)
    :return: the final losses (``actor_mse``, ``critic_mse``)
    """
    start = time.perf_counter()
    with PhaseProgress("warm start", epochs, "epochs", progress) as report:
        losses = demonstrations.pretrain(policy, demos, epochs, seed=seed, progress=report)
    with th.no_grad():
        policy.log_std.fill_(log_std)
    print(f"warm start: {epochs} epochs: actor MSE {losses['actor_mse']:.4f}, critic MSE "
          f"{losses['critic_mse']:.3f} ({time.perf_counter() - start:.0f} s)")
    return losses
