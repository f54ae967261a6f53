"""Shared test set-up: headless rendering and small helpers."""

from __future__ import annotations

import os

# Offscreen rendering without a display: OSMesa (software) works on GPU-less machines, EGL does not.
os.environ.setdefault("MUJOCO_GL", "osmesa")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])

import gymnasium as gym  # noqa: E402
import pytest  # noqa: E402

import gym_spacearm  # noqa: E402,F401  (registers SpaceArmGrasp-v0)


@pytest.fixture
def make_env():
    """``make_env(**kwargs)`` builds ``SpaceArmGrasp-v0`` and closes it after the test."""
    envs = []

    def _make(**kwargs):
        env = gym.make("SpaceArmGrasp-v0", **kwargs)
        envs.append(env)
        return env

    yield _make
    for env in envs:
        env.close()
