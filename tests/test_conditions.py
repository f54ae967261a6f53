"""SpaceArmGrasp-v1's named conditions and its training distribution: in range, beyond it, no input traps."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import VecNormalize

import gym_spacearm
from gym_spacearm.conditions import CONDITION_GROUPS, CONDITIONS, TRAINING_CONDITION, select_conditions
from gym_spacearm.microgravity import VARIANTS, MicrogravityConfig
from gym_spacearm.scripted import ScriptedGraspPolicy
from gym_spacearm.vector import SpaceArmGraspVectorEnv
from sb3_snn.normalization import MIN_OBS_STD, FlooredRunningMeanStd, vec_normalize
from sb3_snn.vec_env import VectorEnvAdapter


def test_v0_is_retired_with_a_message_that_points_at_v1():
    assert gym_spacearm.ENV_ID == "SpaceArmGrasp-v1"
    with pytest.warns(DeprecationWarning), pytest.raises(gym.error.DeprecatedEnv, match="SpaceArmGrasp-v1"):
        gym.make("SpaceArmGrasp-v0")


def test_the_training_distribution_mixes_every_variant_over_wide_ranges():
    env = gym.make("SpaceArmGrasp-v1", obs_mode="dict")
    drawn = set()
    for seed in range(30):
        obs, _ = env.reset(seed=seed)
        drawn.add(env.unwrapped.conditions.variant)
    assert drawn == set(VARIANTS)
    mg = MicrogravityConfig()
    for name in ("drift_speed", "tumble_rate", "mass_scale", "friction_scale"):
        low, high = getattr(mg, name)
        assert high - low > 0.4 * high, name          # a range, not a point


def test_held_out_conditions_lie_beyond_every_training_range_they_set_and_the_others_inside():
    training = MicrogravityConfig()
    assert CONDITIONS[TRAINING_CONDITION].ranges == {}
    for name, condition in CONDITIONS.items():
        beyond = condition.beyond_training(training)
        if condition.held_out:
            assert beyond and all(beyond.values()), name
        else:
            for field, (low, high) in condition.ranges.items():
                t_low, t_high = getattr(training, field)
                assert t_low <= low <= high <= t_high, (name, field)
    assert set(CONDITION_GROUPS["in_range"]) >= {"default", "velcro", "fast_drift", "fast_tumble", "light", "heavy",
                                                 "everything"}
    assert len(CONDITION_GROUPS["held_out"]) >= 5


def test_a_condition_is_chosen_by_name_group_or_list_and_a_wrong_one_is_named():
    assert select_conditions("velcro") == ("velcro",)
    assert select_conditions("velcro,held_out")[0] == "velcro"
    assert select_conditions("all") == tuple(CONDITIONS)
    with pytest.raises(ValueError, match="condition must be one of .*'default'"):
        select_conditions("windy")
    env = gym.make("SpaceArmGrasp-v1", **CONDITIONS["heavier"].env_kwargs())
    env.reset(seed=0)
    assert 2.5 <= env.unwrapped.conditions.mass_scale <= 3.0


def test_the_normalisation_floor_bounds_what_a_constant_input_becomes():
    """An input constant in training: SB3's own statistics turn a change of 1 into the clip value;
    the floored ones into at most 1 / MIN_OBS_STD (here within the clip for a change of 0.05)."""
    rms = FlooredRunningMeanStd(shape=(2,))
    rms.update(np.array([[0.0, 0.0], [0.0, 1.0]] * 50))
    assert rms.var[0] == pytest.approx(MIN_OBS_STD ** 2) and rms.var[1] == pytest.approx(0.25, rel=1e-3)
    copy = rms.copy()
    assert isinstance(copy, FlooredRunningMeanStd) and copy.min_std == pytest.approx(MIN_OBS_STD)
    with pytest.raises(ValueError, match="min_std"):
        FlooredRunningMeanStd(shape=(1,), min_std=-1.0)

    def normaliser(floor: bool):
        venv = VectorEnvAdapter(SpaceArmGraspVectorEnv(2, variant="floating"))
        return vec_normalize(venv) if floor else VecNormalize(venv)

    for floor in (False, True):
        stats = normaliser(floor)
        stats.obs_rms.update(np.zeros((100, 58)))       # every input constant
        z = stats.normalize_obs(np.full((1, 58), 0.05, dtype=np.float32))
        assert z.max() == pytest.approx(10.0 if not floor else 0.05 / np.sqrt(MIN_OBS_STD ** 2 + 1e-8), rel=1e-6)


def _expert_observations(condition: str, worlds: int, seed: int) -> np.ndarray:
    """Every multimodal observation of one scripted episode per world in ``condition``."""
    env = SpaceArmGraspVectorEnv(worlds, **CONDITIONS[condition].env_kwargs())
    experts = [ScriptedGraspPolicy(world) for world in env.worlds]
    obs, _ = env.reset(seed=seed)
    seen = [obs]
    for _ in range(gym_spacearm.MAX_EPISODE_STEPS - 1):
        obs, *_ = env.step(np.stack([expert() for expert in experts]))
        seen.append(obs)
    return np.concatenate(seen)


def test_no_input_of_the_training_distribution_turns_into_a_clipped_extreme_in_a_condition():
    """Statistics of the expert's episodes in training, applied to the velcro mount and to the
    conditions beyond training: no input sits at the clip (as semantic/attached did when training
    saw only free objects)."""
    training = _expert_observations(TRAINING_CONDITION, 12, seed=0)
    rms = FlooredRunningMeanStd(shape=(training.shape[1],))
    rms.update(training)
    for condition in ("velcro", "beyond_everything"):
        z = (_expert_observations(condition, 4, seed=500) - rms.mean) / np.sqrt(rms.var + 1e-8)
        clipped = (np.abs(z) >= 10.0).mean(axis=0)
        assert clipped.max() < 0.01, (condition, np.flatnonzero(clipped >= 0.01))
