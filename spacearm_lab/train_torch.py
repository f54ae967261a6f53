"""Train on SpaceArmGrasp-v1 with PPO on device tensors (``sb3_snn.torch_ppo``): the path for GPU engines.

The same recipe (:mod:`spacearm_lab.recipe`) as :mod:`spacearm_lab.train` (the hyperparameters'
``snn`` / ``ann`` blocks, the curriculum,
the scripted-expert warm start) with the rollout buffer, advantages and updates in torch on
``--device``. The environments (:class:`gym_spacearm.vector.SpaceArmGraspVectorEnv`): on the CPU
with ``--backend batch``, MuJoCo's C engine on numpy arrays, made tensors by
:class:`sb3_snn.torch_ppo.TorchVectorAdapter`; otherwise on tensors (``--backend warp`` is MuJoCo
Warp, the engine's step on ``--device``, e.g. ``--backend warp --device cuda``). What
differs from ``train.py``: the curriculum is checked once per rollout (not per step), and the
demonstrations warm-start the policy but are not kept in the loss (``train.py``'s
``--demo-weight``; no regularizer here). The result is saved as SB3 files as well, so
``evaluate.py`` and ``sb3_snn.export`` read it:

    python examples/train_torch.py --total-timesteps 1000000 --out runs/torch_snn
    python examples/evaluate.py runs/torch_snn/final_model.zip
    python -m spacearm_lab.train_torch --help                  # the same command line

Writes to ``--out``: ``checkpoints/checkpoint.pt`` (every ``--checkpoint-every`` steps; ``--resume``
continues from it), ``final_model.zip`` + ``final_vecnormalize.pkl`` (SB3), ``summary.json`` and
TensorBoard logs in ``tb/``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import gymnasium
import torch as th
from stable_baselines3.common.vec_env import DummyVecEnv

from gym_spacearm.microgravity import DEFAULT_VARIANTS, VARIANTS
from gym_spacearm.vector import BACKENDS, SpaceArmGraspVectorEnv
from gym_spacearm.wrappers import OBS_MODES
from sb3_snn.torch_ppo import PPOConfig, TorchPPO, TorchVectorAdapter
from spacearm_lab import recipe
from spacearm_lab.evaluation import SUCCESS_FLAGS
from spacearm_lab.recipe import HYPERPARAMS, POLICIES


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", choices=sorted(POLICIES), default="snn")
    parser.add_argument("--obs-mode", choices=list(OBS_MODES), default="multimodal")
    parser.add_argument("--variant", default=",".join(DEFAULT_VARIANTS),
                        help=f"task variants, from {list(VARIANTS)}, joined by commas (default: %(default)s)")
    parser.add_argument("--n-envs", type=int, default=8, help="parallel worlds (default: %(default)s)")
    parser.add_argument("--backend", choices=BACKENDS, default="batch", help="the engine's physics")
    parser.add_argument("--device", default="cpu", help="torch device of the rollouts and updates (cpu, cuda)")
    parser.add_argument("--total-timesteps", type=int, default=1_000_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--hyperparams", type=Path, default=HYPERPARAMS, help="PPO hyperparameters YAML")
    parser.add_argument("--no-curriculum", dest="curriculum", action="store_false")
    parser.add_argument("--demo-episodes", type=int, default=200, help="scripted-expert episodes of the warm start "
                        "(0: none)")
    parser.add_argument("--demo-epochs", type=int, default=40)
    parser.add_argument("--demo-log-std", type=float, default=-1.6)
    parser.add_argument("--checkpoint-every", type=int, default=50_000)
    parser.add_argument("--resume", action="store_true", help="continue from <out>/checkpoints/checkpoint.pt")
    parser.add_argument("--out", type=Path, default=Path("runs/torch_snn"))
    args = parser.parse_args(argv)
    if not args.variant or any(v not in VARIANTS for v in args.variant.split(",")):
        parser.error(f"--variant must be one of {list(VARIANTS)} or several joined by commas, got {args.variant!r}")
    for name in ("n_envs", "total_timesteps"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    if args.resume and not (args.out / "checkpoints" / "checkpoint.pt").is_file():
        parser.error(f"--resume: no checkpoint in {args.out / 'checkpoints'}")
    try:
        th.device(args.device)
    except RuntimeError as error:
        parser.error(f"--device: {error}")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    th.set_num_threads(1)
    config_file = recipe.load_hyperparams(args.hyperparams)
    config, policy_kwargs = PPOConfig.from_sb3(recipe.ppo_kwargs(config_file, args.policy))
    schedule = recipe.curriculum_schedule(config_file) if args.curriculum else None
    stage = recipe.first_stage(args.curriculum)
    env_kwargs = recipe.env_kwargs(args.obs_mode, args.variant.split(","), stage)
    if args.backend == "batch" and args.device == "cpu":
        # the C engine on numpy arrays is the faster one on the CPU: its arrays become tensors at the step
        env = TorchVectorAdapter(SpaceArmGraspVectorEnv(args.n_envs, backend="batch", **env_kwargs), device="cpu")
    else:   # the engine's step where the tensors are
        env = TorchVectorAdapter(SpaceArmGraspVectorEnv(args.n_envs, backend=args.backend, device=args.device,
                                                        **env_kwargs))
    tb = args.out / "tb"
    if args.resume:
        model = TorchPPO.load(args.out / "checkpoints" / "checkpoint.pt", env, tensorboard_log=tb)
        print(f"resuming at {model.num_timesteps} steps, stage {model.stage}")
    else:
        model = TorchPPO(POLICIES[args.policy], env, config, policy_kwargs, curriculum=schedule,
                         outcome_keys=SUCCESS_FLAGS, tensorboard_log=tb, seed=args.seed)
        if args.demo_episodes:
            demos = recipe.collect_demonstrations(env_kwargs, args.n_envs, args.demo_episodes, config.gamma, args.seed)
            for target, source in ((model.obs_norm, demos.stats.obs_rms), (model.ret_norm, demos.stats.ret_rms)):
                target.load_state_dict({"mean": th.as_tensor(source.mean), "var": th.as_tensor(source.var),
                                        "count": source.count})
            recipe.warm_start(model.policy, demos, args.demo_epochs, args.demo_log_std, args.seed)
    start = time.perf_counter()
    steps_before = model.num_timesteps
    model.learn(args.total_timesteps, checkpoint_dir=args.out / "checkpoints", checkpoint_every=args.checkpoint_every)
    wall = time.perf_counter() - start
    env.close()

    sb3_env = DummyVecEnv([lambda: gymnasium.make("SpaceArmGrasp-v1", obs_mode=args.obs_mode,
                                                    variant=tuple(args.variant.split(",")))])
    sb3_model, stats = model.to_sb3(sb3_env)
    sb3_model.save(args.out / "final_model.zip")
    stats.save(str(args.out / "final_vecnormalize.pkl"))
    summary = {"policy": args.policy, "obs_mode": args.obs_mode, "variant": args.variant, "backend": args.backend,
               "device": args.device, "n_envs": args.n_envs, "env_steps": model.num_timesteps,
               "wall_s": round(wall, 1), "steps_per_s": round((model.num_timesteps - steps_before) / wall, 1),
               "final_stage": model.stage, "stage_history": model.stage_history, **model.last_figures}
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(f"{args.policy.upper()} {args.obs_mode}, {model.num_timesteps} env steps in {wall / 60:.1f} min "
          f"({summary['steps_per_s']:.0f} steps/s on {args.device}, {args.backend}); stage {model.stage}; "
          f"training-time lift rate {model.last_figures.get('outcome/lifted', float('nan')):.2f}")
    print(f"wrote {args.out / 'final_model.zip'}; evaluate with: python examples/evaluate.py {args.out / 'final_model.zip'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
