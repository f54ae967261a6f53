"""docs/bad-input.md's table, row by row: each piece of code raises the error it names, with the message."""

from __future__ import annotations

import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO

import gym_spacearm  # noqa: F401
import sb3_snn  # noqa: F401
from gym_spacearm import SpaceArmGraspEnv
from gym_spacearm import rewards as R
from gym_spacearm.control import ControlConfig
from gym_spacearm.microgravity import MicrogravityConfig
from gym_spacearm.start import ResetConfig
from gym_spacearm.vector import SpaceArmGraspVectorEnv

PAGE = Path(__file__).resolve().parents[1] / "docs" / "bad-input.md"
NAMESPACE = {"gym": gym, "np": np, "PPO": PPO, "SpaceArmGraspEnv": SpaceArmGraspEnv, "R": R,
             "SpaceArmGraspVectorEnv": SpaceArmGraspVectorEnv, "ControlConfig": ControlConfig,
             "ResetConfig": ResetConfig, "MicrogravityConfig": MicrogravityConfig}
ERRORS = {"ValueError": ValueError, "RuntimeError": RuntimeError, "AttributeError": AttributeError}


def _rows() -> list[tuple[str, str, str]]:
    rows = []
    for line in PAGE.read_text().splitlines():
        match = re.match(r"^\| `(.+)` \| `(\w+)` \| (.+) \|$", line)
        if match:
            rows.append(match.groups())
    return rows


def test_the_table_has_its_rows():
    assert len(_rows()) >= 20


@pytest.mark.parametrize("code,error,message", _rows(), ids=[r[0][:60] for r in _rows()])
def test_each_bad_input_gets_the_error_the_table_says(code, error, message):
    with pytest.raises(ERRORS[error]) as info:
        eval(code, dict(NAMESPACE))  # noqa: S307 (the documented snippets)
    assert message in str(info.value), str(info.value)
