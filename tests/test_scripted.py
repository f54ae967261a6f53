"""The task is solvable: a scripted IK controller approaches, grasps and lifts every object kind."""

from __future__ import annotations

import pytest

from gym_spacearm.objects import OBJECT_KIND_NAMES
from gym_spacearm.scripted import ScriptedGraspPolicy


def run_scripted(env, seed):
    """Roll the scripted policy out; return the step at which each flag first fired and the last info."""
    policy = ScriptedGraspPolicy(env)
    env.reset(seed=seed)
    first, info = {}, {}
    for step in range(env.spec.max_episode_steps):
        _, _, terminated, truncated, info = env.step(policy())
        for key in ("approached", "grasped", "lifted"):
            if info[key]:
                first.setdefault(key, step)
        if terminated or truncated:
            break
    return first, info


@pytest.mark.parametrize("kind", OBJECT_KIND_NAMES)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_scripted_controller_approaches_grasps_and_lifts(make_env, kind, seed):
    env = make_env(obs_mode="dict", object_kind=kind)
    first, info = run_scripted(env, seed)
    assert set(first) == {"approached", "grasped", "lifted"}, first
    assert first["approached"] < first["grasped"] < first["lifted"]
    # Held to the end of the episode: the grasp does not slip in microgravity.
    assert info["lifted"] and info["grasped"] and info["is_success"]
    assert info["lift"] >= env.unwrapped.reward_config.lift_height
    assert "physics_error" not in info


def test_scripted_controller_grasps_a_floating_object(make_env):
    env = make_env(obs_mode="dict", object_kind="tool_box", object_mount="free")
    first, info = run_scripted(env, seed=4)
    assert first["approached"] < first["grasped"] < first["lifted"]
    assert info["grasped"]


@pytest.mark.slow
def test_scripted_success_rate_over_many_starts(make_env):
    env = make_env(obs_mode="dict")
    lifted = sum(run_scripted(env, seed)[1]["lifted"] for seed in range(100, 150))
    assert lifted >= 48


def test_success_channel_follows_the_stage(make_env):
    """is_success is the current stage's criterion, latched over the episode."""
    for stage, key in ((1, "approached"), (2, "grasped")):
        env = make_env(obs_mode="dict", stage=stage, object_kind="tool_box")
        policy = ScriptedGraspPolicy(env)
        env.reset(seed=0)
        fired = False
        for _ in range(env.spec.max_episode_steps):
            _, _, _, truncated, info = env.step(policy())
            fired = fired or info[key]
            assert info["is_success"] == fired
            if truncated:
                break
        assert fired
