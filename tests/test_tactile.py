"""Tactile features (eq. 1) from known force vectors, and the contact sensors' sign in MuJoCo."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from gym_spacearm.tactile import TACTILE_FEATURE_NAMES, force_alignment, force_symmetry, tactile_features


def test_features_from_known_forces():
    p_lf, p_rf, com = np.array([0.0, -0.025, 0.0]), np.array([0.0, 0.025, 0.0]), np.zeros(3)
    f_lf = np.array([0.0, 3.0, 4.0])      # |f| = 5, cos = 3/5 towards the centre
    f_rf = np.array([0.0, -2.0, 0.0])     # |f| = 2, cos = 1
    feats = tactile_features(f_lf, f_rf, p_lf, p_rf, com, contact_threshold=2.5)
    named = dict(zip(TACTILE_FEATURE_NAMES, feats, strict=True))
    assert feats.shape == (13,)
    assert [named[f"f_lf_{a}"] for a in "xyz"] == [0.0, 3.0, 4.0]
    assert [named[f"f_rf_{a}"] for a in "xyz"] == [0.0, -2.0, 0.0]
    assert named["f_lf_norm"] == pytest.approx(5.0)
    assert named["f_rf_norm"] == pytest.approx(2.0)
    assert named["symmetry"] == pytest.approx(3.0)
    assert named["cos_theta_lf"] == pytest.approx(0.6)
    assert named["cos_theta_rf"] == pytest.approx(1.0)
    assert named["contact_lf"] == 1.0 and named["contact_rf"] == 0.0   # 2 N < 2.5 N threshold


def test_alignment_sign_and_zero_force():
    tip, com = np.array([1.0, 0.0, 0.0]), np.zeros(3)
    assert force_alignment(np.array([-2.0, 0.0, 0.0]), tip, com) == pytest.approx(1.0)
    assert force_alignment(np.array([2.0, 0.0, 0.0]), tip, com) == pytest.approx(-1.0)
    assert force_alignment(np.array([0.0, 1.0, 0.0]), tip, com) == pytest.approx(0.0)
    assert force_alignment(np.zeros(3), tip, com) == 0.0
    assert force_symmetry(np.array([3.0, 4.0, 0.0]), np.array([0.0, 0.0, 1.0])) == pytest.approx(4.0)


def test_features_broadcast_over_a_batch():
    rng = np.random.default_rng(1)
    args = [rng.normal(size=(4, 3)) for _ in range(5)]
    batched = tactile_features(*args, contact_threshold=0.5)
    assert batched.shape == (4, 13)
    for i in range(4):
        np.testing.assert_allclose(batched[i], tactile_features(*(a[i] for a in args), contact_threshold=0.5))


@pytest.mark.parametrize("side", ["left", "right"])
def test_contact_sensor_gives_the_pad_force_on_the_object(make_env, side):
    """Push a floating cube into one open pad with a known external force: the sensed pad force
    on the object must oppose the push (pointing from the pad into the object) and match it."""
    env = make_env(obs_mode="dict", variant="floating", object_kind="tool_box")
    env.reset(seed=0)
    base = env.unwrapped
    m, d = base.model, base.data
    f = base.last_frame
    tip = f["p_lf"] if side == "left" else f["p_rf"]
    outward = -f["closing_axis"] if side == "left" else f["closing_axis"]   # from the centre to this pad
    half = 0.025
    qadr = base.index.obj_qadr
    # Object face against the pad, its centre on the pad's inner side.
    d.qpos[qadr:qadr + 3] = tip - outward * (half + 0.0005)
    d.qpos[qadr + 3:qadr + 7] = (1.0, 0.0, 0.0, 0.0)
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    push = 4.0 * outward
    d.xfrc_applied[base.index.obj_body, :3] = push
    hold = np.zeros(7, dtype=np.float32)
    hold[6] = 1.0
    for _ in range(15):
        obs, *_ = env.step(hold)
    force = base.last_frame["f_lf" if side == "left" else "f_rf"]
    assert force @ outward < 0, "the pad pushes the object away from itself"
    assert np.linalg.norm(force) == pytest.approx(4.0, rel=0.25)
    cos = obs["tactile"][TACTILE_FEATURE_NAMES.index(f"cos_theta_{side[0]}f")]
    assert cos > 0.95
    other = base.last_frame["f_rf" if side == "left" else "f_lf"]
    assert np.linalg.norm(other) == 0.0
    assert math.isfinite(float(np.sum(obs["geometry"])))
