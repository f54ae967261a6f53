"""Render pictures of SpaceArmGrasp-v1 for the README and docs (``docs/images/``).

Run: ``MUJOCO_GL=osmesa python examples/render_scene.py``. It renders the start of an episode and a
scripted grasp-and-lift at its key moments, from the default camera.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])

import gymnasium as gym  # noqa: E402
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import gym_spacearm  # noqa: E402,F401
from gym_spacearm.scripted import ScriptedGraspPolicy  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/images"), help="output folder")
    parser.add_argument("--seed", type=int, default=3, help="episode seed")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    env = gym.make("SpaceArmGrasp-v1", obs_mode="dict", render_mode="rgb_array", width=640, height=480)
    policy = ScriptedGraspPolicy(env)
    env.reset(seed=args.seed)
    frames = {"start": env.render()}
    for _ in range(env.spec.max_episode_steps):
        *_, truncated, info = env.step(policy())
        for key in ("approached", "grasped", "lifted"):
            if info[key] and key not in frames:
                frames[key] = env.render()
        if truncated:
            break
    plt.imsave(args.out / "scene.png", frames["start"])
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.4))
    for ax, (name, frame) in zip(axes, frames.items(), strict=True):
        ax.imshow(frame)
        ax.set_title(name)
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(args.out / "scripted_grasp.png", dpi=80)
    print(f"wrote {args.out / 'scene.png'} and {args.out / 'scripted_grasp.png'}")


if __name__ == "__main__":
    main()
