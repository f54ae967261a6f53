"""The task is solvable: a scripted IK controller approaches, grasps and lifts every kind in every variant."""

from __future__ import annotations

import numpy as np
import pytest

from gym_spacearm import diagnostics
from gym_spacearm.conditions import CONDITIONS
from gym_spacearm.microgravity import VARIANTS
from gym_spacearm.objects import OBJECT_KIND_NAMES
from gym_spacearm.rewards import GRASP_GAP_OFFSET
from gym_spacearm.scripted import ScriptedGraspPolicy
from gym_spacearm.vecmath import cross3


def test_the_experts_cross_product_is_numpys_bit_for_bit():
    rng = np.random.default_rng(0)
    vectors = [rng.normal(size=3) * scale for scale in (1e-12, 1e-3, 1.0, 1e3, 1e12) for _ in range(200)]
    vectors += [np.zeros(3), -np.zeros(3), np.array([1.0, -0.0, 0.0]), np.array([0.0, 0.0, -1.0])]
    for a, b in zip(vectors, vectors[1:] + vectors[:1], strict=True):
        assert cross3(a, b).tobytes() == np.cross(a, b).tobytes()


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
    # Cabin-safe: every point's commanded motion is under the speed limit; measured, a squeezed cube
    # that turns into line with the pads moves a finger faster for a step or two (by its finger's
    # slide, at most ~0.1 m/s of its own): bounded here by half the limit again. The squeeze within
    # the finger actuators' 20 N (+ impact).
    assert info["peak_contact_speed"] <= 1.5 * env.unwrapped.control_config.max_speed
    assert info["peak_pad_force"] < 40.0


def test_grasp_gap_offset_is_what_a_firm_grasp_measures(make_env):
    """The gap criterion's reference (side + GRASP_GAP_OFFSET) is the measured gap of a squeeze."""
    for kind in OBJECT_KIND_NAMES:
        env = make_env(obs_mode="dict", object_kind=kind, variant="velcro")
        run_scripted(env, seed=1)
        f = env.unwrapped.last_frame
        assert f["gap"] - f["side"] == pytest.approx(GRASP_GAP_OFFSET, abs=0.0005)


#: The scripted expert's lift rate the slow test requires per condition, over 100 episodes:
#: inside the training ranges, and beyond them (measured: docs/environment.md's table).
EXPERT_LIFT_IN_RANGE, EXPERT_LIFT_HELD_OUT = 0.85, 0.65


@pytest.mark.parametrize("condition", ["default", "velcro", "beyond_everything"])
def test_the_expert_lifts_in_and_beyond_the_training_distribution(condition):
    """16 episodes: at least 14 lifted in the training distribution and on velcro, 10 beyond
    everything (the slow test below measures every condition over 100)."""
    rates = diagnostics.expert_rates(condition, 16, seed=2000)
    assert rates.lifted >= (10 if CONDITIONS[condition].held_out else 14), rates


@pytest.mark.slow
@pytest.mark.parametrize("condition", list(CONDITIONS))
def test_the_expert_lift_rate_over_100_episodes_per_condition(condition):
    """Every named condition is solvable with the task's physics, speed limit and criteria."""
    rates = diagnostics.expert_rates(condition, 100, seed=1000)
    held_out = CONDITIONS[condition].held_out
    assert rates.lift_rate >= (EXPERT_LIFT_HELD_OUT if held_out else EXPERT_LIFT_IN_RANGE), rates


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
