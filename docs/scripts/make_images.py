"""Regenerate every documentation image that the project's own code makes (``docs/images/``).

    MUJOCO_GL=osmesa python docs/scripts/make_images.py                 # all of them
    MUJOCO_GL=osmesa python docs/scripts/make_images.py --only tensorboard

* ``scene.png``, ``scripted_grasp.png``: the scene at reset and the scripted controller at the step
  each success flag first fires, rendered by ``examples/render_scene.py``.
* ``tensorboard_scalars.png``: the TensorBoard scalars of a tiny training run (a few hundred env
  steps of PPO with ``SNNPolicy``, ``CurriculumCallback`` on a fixed timestep schedule so that all
  three stages appear, and ``EnergyCallback``), read back from the event file with TensorBoard's
  ``EventAccumulator`` and drawn with matplotlib. It shows what the curves are, not a result.

The study's figures are not here: ``examples/study.py`` draws them into its study folder
(``results/study_microgravity/``) and the site shows them from there (``docs/scripts/results_figures.py``).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
IMAGES = ROOT / "docs" / "images"
TARGETS = ("scene", "tensorboard")


def make_scene_images(out: Path) -> list[Path]:
    """``scene.png`` and ``scripted_grasp.png``, by the project's own ``examples/render_scene.py``."""
    subprocess.run([sys.executable, str(ROOT / "examples" / "render_scene.py"), "--out", str(out)],
                   check=True, cwd=ROOT)
    return [out / "scene.png", out / "scripted_grasp.png"]


def tiny_training_run(logdir: Path, timesteps: int, seed: int = 0) -> Path:
    """Train PPO + SNNPolicy for ``timesteps`` env steps with TensorBoard logging; the run's folder."""
    import torch as th
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    import gym_spacearm  # noqa: F401  (registers SpaceArmGrasp-v1)
    import sb3_snn  # noqa: F401  (registers "SNNPolicy")
    from sb3_snn.callbacks import CurriculumCallback, EnergyCallback
    from sb3_snn.curriculum import CurriculumSchedule

    th.set_num_threads(1)
    # Short episodes (48 steps instead of 200), so that episodes finish in every rollout and the
    # reward/<term> curves have points; stages 2 and 3 start at 1/3 and 2/3 of the budget.
    venv = make_vec_env("SpaceArmGrasp-v1", n_envs=1, seed=seed,
                        env_kwargs=dict(obs_mode="multimodal", stage=1, max_episode_steps=48))
    venv = VecNormalize(venv, gamma=0.98)
    model = PPO("SNNPolicy", venv, n_steps=64, batch_size=64, n_epochs=2, gamma=0.98, seed=seed, device="cpu",
                tensorboard_log=str(logdir), policy_kwargs=dict(num_steps=5, log_std_init=-0.5))
    schedule = CurriculumSchedule(window=4, min_steps=0, timestep_schedule=(timesteps // 3, 2 * timesteps // 3))
    model.learn(timesteps, callback=CallbackList([CurriculumCallback(schedule), EnergyCallback()]), tb_log_name="snn")
    venv.close()
    return next(logdir.glob("snn_*"))


def read_scalars(run_dir: Path) -> dict[str, tuple[list[int], list[float]]]:
    """Every scalar of a TensorBoard run: ``tag -> (steps, values)``."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(run_dir))
    events.Reload()
    scalars = {}
    for tag in events.Tags()["scalars"]:
        points = events.Scalars(tag)
        scalars[tag] = ([p.step for p in points], [p.value for p in points])
    return scalars


def plot_scalars(scalars: dict[str, tuple[list[int], list[float]]], path: Path, timesteps: int) -> Path:
    """A 2 x 3 grid of the curriculum, spike, energy and reward-term curves."""
    panels = [
        ("curriculum/stage and success_rate", ["curriculum/stage", "curriculum/success_rate"], None),
        ("snn/*: spiking activity", ["snn/spike_rate", "snn/dead_fraction", "snn/saturated_fraction",
                                     "snn/out_active_rate"], None),
        ("energy/*_nJ_per_inference", ["energy/snn_nJ_per_inference", "energy/ann_nJ_per_inference"], None),
        ("energy/saving", ["energy/saving"], None),
        ("reward/<term>: stages 1-3 terms", ["reward/geo", "reward/sym", "reward/t_g", "reward/p_l",
                                             "reward/success"], None),
        ("reward/<term>: penalties", ["reward/hover", "reward/action_rate", "reward/collision",
                                      "reward/workspace"], None),
    ]
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.2))
    for ax, (title, tags, scale) in zip(axes.flat, panels, strict=True):
        for tag in tags:
            if tag in scalars:
                steps, values = scalars[tag]
                values = [v * scale for v in values] if scale else values
                ax.plot(steps, values, marker="o", markersize=3, label=tag.split("/", 1)[1])
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("env steps", fontsize=8)
        ax.tick_params(labelsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"TensorBoard scalars of a tiny run ({timesteps} env steps, 48-step episodes, stages "
                 "switched on a timestep schedule): what the curves are, not a result", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=72)
    plt.close(fig)
    return path


def make_tensorboard_image(out: Path, timesteps: int) -> list[Path]:
    with tempfile.TemporaryDirectory() as tmp:
        scalars = read_scalars(tiny_training_run(Path(tmp), timesteps))
    return [plot_scalars(scalars, out / "tensorboard_scalars.png", timesteps)]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=IMAGES, help="output folder (default: docs/images)")
    parser.add_argument("--only", choices=TARGETS, action="append", help="make only these images")
    parser.add_argument("--total-timesteps", type=int, default=768, help="env steps of the tiny training run")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    written = []
    for target in args.only or TARGETS:
        if target == "scene":
            written += make_scene_images(args.out)
        else:
            written += make_tensorboard_image(args.out, args.total_timesteps)
    for path in written:
        print(f"wrote {path} ({path.stat().st_size // 1024} KiB)")


if __name__ == "__main__":
    main()
