"""Every tutorial script in ``docs/tutorials/`` runs to the end with a tiny budget.

Each runs as a user would run it, ``python docs/tutorials/<script>.py``, in a subprocess, with the
budget from ``SPACEARM_TUTORIAL_TIMESTEPS`` (the variable the scripts read when no ``--total-timesteps``
is given) and its output in a temporary folder. The docs image script runs the same way.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TUTORIALS = ROOT / "docs" / "tutorials"

#: script -> (tiny budget, extra flags, what its output must contain, files it must write)
CASES = {
    "01_train_first_snn.py": (128, ["--eval-episodes", "1"],
                              [r"evaluation over 1 episodes: mean return -?\d+\.\d"], ["model.zip", "vecnormalize.pkl"]),
    "02_unimodal_vs_multimodal.py": (128, ["--eval-episodes", "1"],
                                     [r"\| unimodal \| 39 \|", r"\| multimodal \| 58 \|.*\| \d+\.\d \| \d+\.\d \|"],
                                     ["snn_unimodal.zip", "snn_multimodal.zip"]),
    "03_spikes_and_energy_in_tensorboard.py": (512, [],  # an episode (400 steps) must end
                                               [r"\d+ scalars in", r"snn/spike_rate\s+\d\.\d+", r"energy/saving",
                                                r"reward/geo", r"SNN energy per inference: \d+\.\d+ nJ"], []),
    "04_custom_curriculum_stage_and_reward_term.py": (256, ["--fixed-schedule", "--episode-steps", "32"],
                                                      [r"\| 1 \| reach \| approached \|", r"stage 3 -> 4",
                                                       r"final stage: 4", r"reward/cube_speed: -?\d"],
                                                      ["model.zip", "progress.csv"]),
    "05_cleanrl_style_ppo.py": (256, ["--num-steps", "64"],
                                [r"iter 2/2 step 256 .*spike rate 0\.\d+"], ["agent.pt"]),
    "06_export_to_nir.py": (256, ["--observations", "200"],
                            [r"reset 'zero', exact True", r"spikes of the LIF layer that differ: 0 of 256000",
                             r"policy \(float64\) vs graph: max \|difference\| \d\.\d\de-(1[3-9]|[2-9]\d)"],
                            ["actor.nir"]),
}


def _env(**extra: str) -> dict[str, str]:
    env = {**os.environ, "MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": "osmesa", **extra}
    return env


def test_every_tutorial_has_a_case():
    assert sorted(p.name for p in TUTORIALS.glob("*.py")) == sorted(CASES)


@pytest.mark.parametrize("script", sorted(CASES))
def test_tutorial_runs(script, tmp_path):
    budget, flags, expected, files = CASES[script]
    result = subprocess.run(
        [sys.executable, str(TUTORIALS / script), "--out", str(tmp_path), *flags],
        cwd=ROOT, capture_output=True, text=True, timeout=180,
        env=_env(SPACEARM_TUTORIAL_TIMESTEPS=str(budget)),
    )
    assert result.returncode == 0, f"{script} failed:\n{result.stdout}\n{result.stderr}"
    for pattern in expected:
        assert re.search(pattern, result.stdout), f"{script}: no {pattern!r} in its output:\n{result.stdout}"
    for name in files:
        assert (tmp_path / name).is_file(), f"{script} did not write {name}"


@pytest.mark.slow   # half a minute on 2 cores: renders every docs image
def test_docs_images_script_makes_every_image(tmp_path):
    result = subprocess.run(
        [sys.executable, str(ROOT / "docs" / "scripts" / "make_images.py"), "--out", str(tmp_path),
         "--total-timesteps", "384"],
        cwd=ROOT, capture_output=True, text=True, timeout=180, env=_env(),
    )
    assert result.returncode == 0, result.stdout + result.stderr
    for name in ("scene.png", "scripted_grasp.png", "tensorboard_scalars.png"):
        assert (tmp_path / name).stat().st_size > 10_000, name
    assert not (tmp_path / "study").exists()   # the study's figures are served from results/ (one copy)
