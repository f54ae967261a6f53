"""Reward terms and success criteria against hand-computed values of the paper's equations (2)-(6)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gym_spacearm import rewards as R
from gym_spacearm.rewards import RewardConfig

CFG = RewardConfig()


def test_lift_axis_is_mujoco_z():
    assert R.LIFT_AXIS == 2 and R.PLANE_AXES == (0, 1)


def test_r_geo_matches_equation_2():
    p_obj = np.array([0.5, 0.0, 0.14])
    p_mid = p_obj + [0.03, 0.04, 0.12]        # |d| = 0.13, in-plane 0.05
    p_lf = p_obj + [0.0, 0.0, 0.1]            # 0.1
    p_rf = p_obj + [0.0, 0.2, 0.0]            # 0.2
    d1 = (0.13 + 0.1 + 0.2) / 3
    expected = (CFG.geo_mean_weight * (1 - math.tanh(CFG.geo_mean_width * d1))
                + CFG.geo_centre_weight * (1 - math.tanh(CFG.geo_centre_width * 0.13))
                + CFG.geo_plane_weight * (1 - math.tanh(CFG.geo_plane_width * 0.05)))
    assert R.r_geo(p_mid, p_lf, p_rf, p_obj, CFG) == pytest.approx(expected, rel=1e-12)


def test_r_geo_is_maximal_at_the_object():
    p = np.array([0.5, 0.0, 0.14])
    assert R.r_geo(p, p, p, p, CFG) == pytest.approx(CFG.geo_mean_weight + CFG.geo_centre_weight + CFG.geo_plane_weight)


def test_r_sym_matches_equation_3():
    p_obj = np.array([0.5, 0.0, 0.14])
    p_lf = np.array([0.5, -0.03, 0.16])
    p_rf = np.array([0.5, 0.03, 0.17])         # |y_lf - y_rf| = 0.01 (paper Y = world z)
    p_mid = np.array([0.5, 0.0, 0.165])        # |y_mid - y_obj| = 0.025 < sym_band_half_width
    expected = (CFG.sym_level_weight * (1 - math.tanh(CFG.sym_level_width * 0.01))
                + CFG.sym_band_slope * (CFG.sym_band_half_width - 0.025))
    assert R.r_sym(p_mid, p_lf, p_rf, p_obj, CFG) == pytest.approx(expected, rel=1e-9)
    far = p_mid + [0, 0, 0.5]
    assert R.r_sym(far, p_lf, p_rf, p_obj, CFG) == pytest.approx(
        CFG.sym_level_weight * (1 - math.tanh(CFG.sym_level_width * 0.01)), rel=1e-9)


def test_r_hover_matches_equation_4_and_is_clipped():
    p_obj = np.array([0.5, 0.0, 0.14])
    above = p_obj + [0.1, 0.0, 0.2]
    assert R.r_hover(above, p_obj, CFG) == pytest.approx(-math.exp(CFG.hover_rate * (0.2 - CFG.hover_offset)))
    way_above = p_obj + [0.0, 0.0, 5.0]
    assert R.r_hover(way_above, p_obj, CFG) == pytest.approx(-math.exp(CFG.hover_max_exponent))


def test_r_tactile_grasp_matches_equation_5():
    side, gap = 0.05, 0.052
    f_lf, f_rf = np.array([0.0, 8.0, 0.0]), np.array([0.0, -6.0, 0.0])
    d_lf, d_rf = np.array([0.0, 1.0, 0.0]), np.array([0.0, -1.0, 0.0])
    expected = (CFG.tactile_gap_weight * math.exp(-CFG.tactile_gap_width * abs(gap - (side + CFG.tactile_gap_margin)))
                + 0.5 * ((1 - math.tanh(CFG.tactile_balance_width * 2.0))
                         + (8.0 / CFG.tactile_force_scale + 6.0 / CFG.tactile_force_scale) + (1 + 1)))
    got = R.r_tactile_grasp(gap, side, f_lf, f_rf, d_lf, d_rf, 1.0, 1.0, CFG)
    assert got == pytest.approx(expected, rel=1e-12)


def test_r_tactile_grasp_clips_force_products_and_gates_balance():
    f = np.array([0.0, 100.0, 0.0])
    d = np.array([0.0, 1.0, 0.0])
    gap_term = CFG.tactile_gap_weight * math.exp(-CFG.tactile_gap_width * CFG.tactile_gap_margin)
    # Huge aligned forces: each product saturates at 1.
    assert R.r_tactile_grasp(0.05, 0.05, f, -f, d, -d, 1.0, 1.0, CFG) == pytest.approx(
        gap_term + 0.5 * (1.0 + 2.0 + 2.0))
    # No contact: the balance kernel (1 for two zero forces) is gated off.
    zero = np.zeros(3)
    assert R.r_tactile_grasp(0.05, 0.05, zero, zero, d, -d, 0.0, 0.0, CFG) == pytest.approx(gap_term)
    ungated = RewardConfig(gate_symmetry_on_contact=False)
    assert R.r_tactile_grasp(0.05, 0.05, zero, zero, d, -d, 0.0, 0.0, ungated) == pytest.approx(
        gap_term + 0.5)


def test_r_pose_lift_matches_equation_6():
    down = np.array([0.0, 0.0, -1.0])
    lift = 0.04
    h = lift / CFG.lift_height
    cap = CFG.lift_progress_cap
    expected = CFG.pose_weight * 1.0 + CFG.lift_progress_weight * min(cap * (h + CFG.lift_progress_offset), cap)
    assert R.r_pose_lift(down, lift, 1.0, CFG) == pytest.approx(expected)
    # Capped at lift_progress_cap beyond the lift target; no lift reward without a grasp.
    assert R.r_pose_lift(down, 0.5, 1.0, CFG) == pytest.approx(CFG.pose_weight + CFG.lift_progress_weight * cap)
    assert R.r_pose_lift(down, 0.5, 0.0, CFG) == pytest.approx(CFG.pose_weight)
    sideways = np.array([1.0, 0.0, 0.0])
    assert R.r_pose_lift(sideways, 0.0, 0.0, CFG) == pytest.approx(0.0)


def test_action_rate_penalty():
    a, b = np.array([1.0, 0.0, -1.0, 0.5]), np.array([0.0, 0.0, 1.0, 0.5])
    assert R.action_rate_penalty(a, b) == pytest.approx(-(1 + 0 + 4 + 0) / 4)


def test_reward_terms_broadcast_over_a_batch():
    rng = np.random.default_rng(0)
    p = rng.normal(size=(5, 4, 3))
    batched = R.r_geo(p[:, 0], p[:, 1], p[:, 2], p[:, 3], CFG)
    assert batched.shape == (5,)
    singles = [R.r_geo(p[i, 0], p[i, 1], p[i, 2], p[i, 3], CFG) for i in range(5)]
    np.testing.assert_allclose(batched, singles)
    assert R.r_hover(p[:, 0], p[:, 3], CFG).shape == (5,)
    assert R.is_approached(p[:, 0], p[:, 3], CFG).shape == (5,)


def test_success_criteria():
    p = np.array([0.5, 0.0, 0.14])
    assert R.is_approached(p + [0.0, 0.0, 0.019], p, CFG)
    assert not R.is_approached(p + [0.0, 0.0, 0.021], p, CFG)
    side = 0.05
    gap = side + CFG.grasp_gap_offset
    lf, rf = p - [0.0, gap / 2, 0.0], p + [0.0, gap / 2, 0.0]   # the pads on two opposite faces

    def grasped(f_lf=10.0, f_rf=9.0, lf=lf, rf=rf, gap=gap, obj=p):
        return bool(R.is_grasped(lf, rf, obj, gap, side, f_lf, f_rf, CFG))

    assert grasped()
    assert not grasped(f_rf=0.0)                                   # one pad only
    assert not grasped(f_lf=20.0, f_rf=5.0)                        # unbalanced (15/25 > 0.35)
    assert not grasped(gap=side + CFG.grasp_gap_offset + 0.005)    # gap wider than the object
    assert not grasped(gap=side - 0.0093)                          # the 40.7 mm "grasp" of a 50 mm cube
    assert not grasped(obj=p + [0.0, 0.0, 0.03])                   # pads past the cube's edge
    assert not grasped(obj=p + [0.0, 0.02, 0.0])                   # centre beside one pad, not between
    assert R.is_lifted(True, CFG.lift_height, CFG)
    assert not R.is_lifted(False, 1.0, CFG)
    assert not R.is_lifted(True, CFG.lift_height - 1e-3, CFG)


def test_contact_force_penalty():
    f = CFG.safe_contact_force
    np.testing.assert_allclose(R.contact_force_penalty(np.array([0.0, f, 1.5 * f, 2 * f, 10 * f]), CFG),
                               [0.0, 0.0, -0.5, -1.0, -1.0])


def test_the_contact_force_term_counts_every_part_of_the_gripper_not_only_the_pads():
    """A finger's side or the palm pressing the object past the safe force is penalised although
    the pads feel nothing."""
    term = {t.name: t for t in R.DEFAULT_REWARD_TERMS}["contact_force"]
    frame = {"pad_force_max": np.array([0.0, 0.0]), "contact_force_max": np.array([10.0, 2.0 * CFG.safe_contact_force])}
    context = R.RewardContext(frame, np.zeros((2, 7)), np.zeros((2, 7)), np.zeros(2, dtype=bool), CFG)
    np.testing.assert_allclose(term(context), [0.0, -1.0])


def test_the_gripper_parts_forces_include_the_pads(make_env):
    """The scripted grasp squeezes with the pads: the largest part's force is at least the pad's."""
    from gym_spacearm.scripted import ScriptedGraspPolicy

    env = make_env(variant="floating", object_kind="tool_box")
    policy = ScriptedGraspPolicy(env)
    env.reset(seed=0)
    squeezed = 0
    for _ in range(300):
        env.step(policy())
        frame = env.unwrapped.last_frame
        assert frame["contact_force_max"] >= frame["pad_force_max"] - 1e-9
        squeezed += frame["pad_force_max"] > 1.0
    assert squeezed > 10
