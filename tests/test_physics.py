"""Microgravity, cabin air drag and the velcro attachment behave as documented."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from gym_spacearm.env import ResetConfig

#: A point out of the arm's way, in mid-air above the locker's far corner (m).
CLEAR_OF_EVERYTHING = np.array([0.85, -0.5, 0.6])


def _float_object(env, pos, linvel, angvel):
    base = env.unwrapped
    d, a, v = base.data, base._obj_qadr, base._obj_dadr
    d.qpos[a:a + 3] = pos
    d.qpos[a + 3:a + 7] = (1.0, 0.0, 0.0, 0.0)
    d.qvel[v:v + 3] = linvel
    d.qvel[v + 3:v + 6] = angvel
    mujoco.mj_forward(base.model, d)
    return base


def _hold(env, steps):
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    action[-1] = 1.0
    for _ in range(steps):
        env.step(action)


def test_gravity_is_zero(make_env):
    env = make_env()
    np.testing.assert_array_equal(env.unwrapped.model.opt.gravity, 0.0)


def test_free_object_without_contact_keeps_its_velocity(make_env):
    env = make_env(obs_mode="dict", object_mount="free", reset_config=ResetConfig(air_drag=0.0))
    env.reset(seed=0)
    linvel, angvel = np.array([0.05, 0.02, -0.01]), np.array([0.0, 0.3, 0.1])
    base = _float_object(env, CLEAR_OF_EVERYTHING, linvel, angvel)
    _hold(env, 25)                                        # 0.5 s
    d, v = base.data, base._obj_dadr
    assert base.data.ncon == 0
    np.testing.assert_allclose(d.qvel[v:v + 3], linvel, atol=1e-9)
    np.testing.assert_allclose(d.qvel[v + 3:v + 6], angvel, atol=1e-6)
    a = base._obj_qadr
    np.testing.assert_allclose(d.qpos[a:a + 3], CLEAR_OF_EVERYTHING + linvel * 0.5, atol=1e-9)


def test_free_object_at_rest_stays_at_rest(make_env):
    env = make_env(obs_mode="dict", object_mount="free")
    env.reset(seed=0)
    base = _float_object(env, CLEAR_OF_EVERYTHING, np.zeros(3), np.zeros(3))
    _hold(env, 50)
    a = base._obj_qadr
    np.testing.assert_allclose(base.data.qpos[a:a + 3], CLEAR_OF_EVERYTHING, atol=1e-12)


def test_air_drag_decays_the_drift_exponentially(make_env):
    drag = 0.05
    env = make_env(obs_mode="dict", object_mount="free", object_kind="tool_box",
                   reset_config=ResetConfig(air_drag=drag))
    env.reset(seed=0)
    base = _float_object(env, CLEAR_OF_EVERYTHING, np.array([0.04, 0.0, 0.0]), np.zeros(3))
    _hold(env, 50)                                        # 1 s
    mass = base.model.body_mass[base._obj_body]
    expected = 0.04 * math.exp(-drag * 1.0 / mass)
    assert base.data.qvel[base._obj_dadr] == pytest.approx(expected, rel=0.01)


def _pull(env, force, steps=25):
    base = env.unwrapped
    base.data.xfrc_applied[base._obj_body, 2] = force
    _hold(env, steps)
    return base.last_frame["lift"]


def test_velcro_holds_against_a_weak_pull_and_yields_to_a_firm_one(make_env):
    env = make_env(obs_mode="dict", object_kind="sample_vial_case")
    env.reset(seed=0)
    adhesion = env.unwrapped.reset_config.adhesion
    assert _pull(env, 0.5 * adhesion) < 0.002            # held: moved less than 2 mm in 0.5 s
    assert _pull(env, 2.0 * adhesion) > 0.02             # pulled clear


def test_free_mount_has_no_attachment(make_env):
    env = make_env(obs_mode="dict", object_mount="free", object_kind="sample_vial_case")
    obs, _ = env.reset(seed=0)
    assert obs["semantic"][-1] == 0.0
    assert _pull(env, 0.5) > 0.01


def test_initial_drift_in_free_mount(make_env):
    env = make_env(obs_mode="dict", object_mount="free", initial_drift=0.05)
    speeds = []
    for seed in range(5):
        obs, _ = env.reset(seed=seed)
        speeds.append(np.linalg.norm(obs["geometry"][16:19]))
    assert max(speeds) > 0.0 and max(speeds) <= 0.05 + 1e-6
