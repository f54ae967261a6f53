"""sb3_snn is a plugin for any SB3 user: it loads no environment, and its pieces work on other tasks."""

from __future__ import annotations

import json
import pkgutil
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import A2C, PPO
from stable_baselines3.common.env_util import make_vec_env

import sb3_snn
from sb3_snn.callbacks import CurriculumCallback, EnergyCallback
from sb3_snn.curriculum import CurriculumSchedule

SMALL = {"hidden_sizes": [16], "num_steps": 2}


def test_importing_sb3_snn_and_every_submodule_loads_neither_mujoco_nor_the_env():
    """One-way dependencies: sb3_snn needs torch, gymnasium and SB3 only."""
    modules = ["sb3_snn"] + [f"sb3_snn.{m.name}" for m in pkgutil.iter_modules(sb3_snn.__path__)]
    code = ("import importlib, json, sys\n"
            f"for name in {modules!r}: importlib.import_module(name)\n"
            "print(json.dumps(sorted(m for m in sys.modules\n"
            "                        if m.split('.')[0] in ('mujoco', 'gym_spacearm', 'spacearm_lab'))))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout.splitlines()[-1]) == []
    assert len(modules) >= 15


def test_importing_the_env_loads_neither_torch_nor_sb3():
    code = ("import json, sys, gym_spacearm, gym_spacearm.vector, gym_spacearm.engine, gym_spacearm.scripted\n"
            "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules}\n"
            "                        & {'torch', 'stable_baselines3', 'sb3_snn', 'spacearm_lab'})))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout.splitlines()[-1]) == []


@pytest.mark.parametrize("algorithm", [PPO, A2C])
def test_snn_policy_trains_on_a_standard_mujoco_task(algorithm):
    """PPO("SNNPolicy", ...) and A2C("SNNPolicy", ...) on Hopper-v5, with the energy instrument."""
    model = algorithm("SNNPolicy", "Hopper-v5", n_steps=64, policy_kwargs=SMALL, device="cpu", seed=0,
                      **({"batch_size": 64} if algorithm is PPO else {}))
    energy = EnergyCallback()
    model.learn(128, callback=energy)
    assert model.num_timesteps == 128
    assert 0.0 <= energy.last["snn/spike_rate"] <= 1.0 and energy.last["energy/snn_nJ_per_inference"] > 0


class StagedPendulum(gym.Wrapper):
    """A non-SpaceArm env that follows the curriculum protocol: ``set_stage(k)`` from the next reset,
    ``info["is_success"]`` true in stage 1 (so the schedule advances) and false afterwards."""

    def __init__(self) -> None:
        super().__init__(gym.make("Pendulum-v1", max_episode_steps=20))
        self.stage, self._next = 1, 1

    def set_stage(self, stage: int) -> None:
        self._next = stage

    def reset(self, **kwargs):
        self.stage = self._next
        return self.env.reset(**kwargs)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, {**info, "stage": self.stage, "is_success": self.stage == 1}


def test_the_curriculum_callback_drives_any_env_that_follows_the_protocol():
    venv = make_vec_env(StagedPendulum, n_envs=2, seed=0)
    model = PPO("SNNPolicy", venv, n_steps=40, batch_size=40, policy_kwargs=SMALL, device="cpu", seed=0)
    callback = CurriculumCallback(CurriculumSchedule(success_thresholds=(0.9, 0.9), window=4, min_steps=0))
    model.learn(400, callback=callback)
    assert callback.history[0] == (0, 1) and callback.history[1][1] == 2      # advanced on the successes
    assert callback.stage == 2                                                # stage 2 never succeeds
    assert venv.get_attr("stage") == [2, 2] and model.curriculum_state["stage"] == 2
    assert np.isfinite(model.policy.log_std.detach().numpy()).all()
