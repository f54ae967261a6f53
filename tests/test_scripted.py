"""The task is solvable: a scripted IK controller approaches, grasps and lifts every kind in every variant."""

from __future__ import annotations

import pytest

from gym_spacearm import diagnostics
from gym_spacearm.microgravity import VARIANTS
from gym_spacearm.objects import OBJECT_KIND_NAMES
from gym_spacearm.rewards import GRASP_GAP_OFFSET
from gym_spacearm.scripted import ScriptedGraspPolicy


def run_scripted(env, seed, options=None):
    """The step at which each flag first fired, and the last info."""
    out = diagnostics.run_scripted(env, seed, options)
    return out.first, out.info


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("kind", OBJECT_KIND_NAMES)
def test_scripted_controller_approaches_grasps_and_lifts(make_env, variant, kind):
    env = make_env(obs_mode="dict", object_kind=kind, variant=variant)
    first, info = run_scripted(env, seed=0)
    assert set(first) == {"approached", "grasped", "lifted"}, first
    assert first["approached"] <= first["grasped"] < first["lifted"]
    # Held to the end of the episode: the grasp does not slip in microgravity.
    assert info["lifted"] and info["grasped"] and info["approached"] and info["is_success"]
    assert info["carry"] >= env.unwrapped.reward_config.lift_height
    assert "physics_error" not in info
    # Cabin-safe: under the speed limit, the squeeze within the finger actuators' 20 N (+ impact).
    assert info["peak_contact_speed"] <= env.unwrapped.control_config.max_speed
    assert info["peak_pad_force"] < 40.0


def test_grasp_gap_offset_is_what_a_firm_grasp_measures(make_env):
    """The gap criterion's reference (side + GRASP_GAP_OFFSET) is the measured gap of a squeeze."""
    for kind in OBJECT_KIND_NAMES:
        env = make_env(obs_mode="dict", object_kind=kind, variant="velcro")
        run_scripted(env, seed=1)
        f = env.unwrapped.last_frame
        assert f["gap"] - f["side"] == pytest.approx(GRASP_GAP_OFFSET, abs=0.0005)


@pytest.mark.slow
@pytest.mark.parametrize("variant", VARIANTS)
def test_scripted_success_rate_over_many_starts(make_env, variant):
    """Every variant is solvable: the expert lifts (and holds at the end) in at least 48 of 50."""
    env = make_env(obs_mode="dict", variant=variant)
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
