"""Shared test set-up: headless rendering and small helpers."""

from __future__ import annotations

import contextlib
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


def load_script(folder: str, name: str):
    """The script ``<folder>/<name>.py`` (``examples`` or ``benchmarks``) as a module (the scripts are
    not a package; a test that checks a script's functions loads it from its file, as
    ``python <folder>/<name>.py`` would run it)."""
    import importlib.util
    import sys
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / folder
    if str(path) not in sys.path:
        sys.path.insert(0, str(path))        # its sibling scripts, as when it runs as a script
    spec = importlib.util.spec_from_file_location(f"{folder}_{name}", path / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module          # dataclasses look their module up by name
    spec.loader.exec_module(module)
    return module


def load_example(name: str):
    """The script ``examples/<name>.py`` as a module (``load_script``)."""
    return load_script("examples", name)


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
