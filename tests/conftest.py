"""Shared test set-up: headless rendering and small helpers."""

from __future__ import annotations

import contextlib
import os

# Offscreen rendering without a display: OSMesa (software) works on GPU-less machines, EGL does not.
os.environ.setdefault("MUJOCO_GL", "osmesa")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])

import gymnasium as gym  # noqa: E402
import pytest  # noqa: E402

import gym_spacearm  # noqa: E402,F401  (registers SpaceArmGrasp-v1)


@pytest.fixture
def make_env():
    """``make_env(**kwargs)`` builds ``SpaceArmGrasp-v1`` and closes it after the test."""
    envs = []

    def _make(**kwargs):
        env = gym.make("SpaceArmGrasp-v1", **kwargs)
        envs.append(env)
        return env

    yield _make
    for env in envs:
        env.close()


def load_script(name: str):
    """The benchmark script ``benchmarks/<name>.py`` as a module (the benchmarks are scripts, not a
    package; a test that checks a benchmark's functions loads it from its file)."""
    import importlib.util
    import sys
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "benchmarks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"benchmarks_{name}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module          # dataclasses look their module up by name
    spec.loader.exec_module(module)
    return module


@contextlib.contextmanager
def held_by_another_process(folder):
    """A child process holds ``folder`` (:func:`sb3_snn.checkpoints.held`) while the block runs, then is
    killed (as a crashed holder would be); yields the process."""
    import subprocess
    import sys

    holder = subprocess.Popen([sys.executable, "-c", (
        "import time\n"
        "from sb3_snn import checkpoints\n"
        f"with checkpoints.held({str(folder)!r}) as mine:\n"
        "    print(mine, flush=True)\n"
        "    time.sleep(600)\n")], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "True"
        yield holder
    finally:
        holder.kill()
        holder.wait()
