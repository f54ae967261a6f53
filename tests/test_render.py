"""Headless rendering shows the scene and follows the arm."""

from __future__ import annotations

import numpy as np


def test_rgb_array_shows_the_scene_and_changes_as_the_arm_moves(make_env):
    env = make_env(render_mode="rgb_array", object_kind="battery_pack", width=320, height=240)
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (240, 320, 3) and first.dtype == np.uint8
    assert first.std() > 20, "a blank frame"
    # The red battery pack is in view: some pixels are clearly red.
    r, g, b = (first[..., i].astype(int) for i in range(3))
    assert ((r > 120) & (r > g + 50) & (r > b + 50)).sum() > 30
    action = np.zeros(7, dtype=np.float32)
    action[[0, 2]] = 1.0
    for _ in range(15):
        env.step(action)
    moved = env.render()
    assert np.abs(moved.astype(int) - first.astype(int)).mean() > 1.0


def test_depth_array(make_env):
    env = make_env(render_mode="depth_array", width=160, height=120)
    env.reset(seed=0)
    depth = env.render()
    assert depth.shape == (120, 160) and np.isfinite(depth).all() and depth.max() > depth.min()


def test_an_env_left_open_exits_quietly():
    """A rendering env that is never closed frees its GL context before the interpreter's teardown,
    so the exit prints no OffScreenViewer / GLContext traceback."""
    import os
    import subprocess
    import sys

    code = ("import gymnasium, gym_spacearm\n"
            "env = gymnasium.make('SpaceArmGrasp-v1', render_mode='rgb_array')\n"
            "env.reset(seed=0)\nprint(env.render().shape)\n")
    env = {**os.environ, "MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": "osmesa"}
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
    assert result.returncode == 0 and "(480, 640, 3)" in result.stdout
    assert "Traceback" not in result.stderr and "Exception ignored" not in result.stderr, result.stderr
