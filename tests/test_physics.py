"""Microgravity physics: cabin air drag, momentum exchange in a push, the velcro mount per kind."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from gym_spacearm.diagnostics import CLEAR_OF_EVERYTHING, drag_time_constants, place_object, pull_off_force
from gym_spacearm.microgravity import MicrogravityConfig
from gym_spacearm.objects import OBJECT_KIND_NAMES, OBJECT_KINDS

NO_AIR = MicrogravityConfig(air_density=0.0, air_viscosity=0.0)


def _hold(env, steps):
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    for _ in range(steps):
        env.step(action)


def test_gravity_is_zero_and_the_cabin_air_acts_on_the_object_alone(make_env):
    env = make_env()
    m = env.unwrapped.model
    np.testing.assert_array_equal(m.opt.gravity, 0.0)
    assert (m.opt.density, m.opt.viscosity) == (0.0, 0.0)      # MuJoCo's model (every body) is off
    assert env.unwrapped.settings.microgravity_config.air_drag == "object"
    obj = env.unwrapped.index.obj_dadr
    np.testing.assert_array_equal(m.dof_damping[obj:obj + 6], 0.0)   # drag is the fluid model's alone
    everywhere = make_env(microgravity_config=MicrogravityConfig(air_drag="all")).unwrapped.model
    assert (everywhere.opt.density, everywhere.opt.viscosity) == (1.2, 1.8e-5)


@pytest.mark.parametrize("kind", OBJECT_KIND_NAMES)
def test_the_object_feels_the_wrench_of_mujocos_own_fluid_model(make_env, kind):
    """The engine's air on the object is MuJoCo's inertia-box model on that body: the generalized
    force its ``xfrc_applied`` makes equals ``qfrc_fluid`` of MuJoCo's model at the same state."""
    env = make_env(obs_mode="dict", variant="floating", object_kind=kind,
                   microgravity_config=MicrogravityConfig(air_density=120.0, air_viscosity=1e-3))
    env.reset(seed=1)
    base = env.unwrapped
    place_object(env, CLEAR_OF_EVERYTHING, np.array([0.3, -0.2, 0.1]), np.array([2.0, -1.0, 3.0]))
    m, d, body, v = base.model, base.data, base.index.obj_body, base.index.obj_dadr
    a = base.index.obj_qadr
    d.qpos[a + 3:a + 7] = (0.8, 0.2, -0.4, 0.4) / np.linalg.norm((0.8, 0.2, -0.4, 0.4))   # tilted
    mujoco.mj_forward(m, d)
    base.remeasure()
    d.xfrc_applied[body] = (0.0, 0.0, 0.5, 0.0, 0.0, 0.0)      # a user's push stays as it is
    base.engine.apply_cabin_air()
    base.engine.apply_cabin_air()                               # the air's share replaced, not added up
    ours = np.zeros(m.nv)
    d.xfrc_applied[body, 2] -= 0.5
    mujoco.mj_applyFT(m, d, d.xfrc_applied[body, :3].copy(), d.xfrc_applied[body, 3:].copy(), d.xipos[body].copy(),
                      body, ours)
    m.opt.density, m.opt.viscosity = 120.0, 1e-3
    mujoco.mj_forward(m, d)
    assert np.abs(d.qfrc_fluid[v:v + 6]).min() > 1e-8          # every component is felt
    np.testing.assert_allclose(ours[v:v + 6], d.qfrc_fluid[v:v + 6], rtol=1e-9, atol=1e-15)


def test_without_air_a_free_object_keeps_its_velocity_exactly(make_env):
    env = make_env(obs_mode="dict", variant="floating", microgravity_config=NO_AIR)
    env.reset(seed=0)
    linvel, angvel = np.array([0.05, 0.02, -0.01]), np.array([0.0, 0.3, 0.1])
    place_object(env, CLEAR_OF_EVERYTHING, linvel, angvel)
    base = env.unwrapped
    _hold(env, 25)                                        # 0.5 s
    d, v = base.data, base.index.obj_dadr
    assert base.data.ncon == 0
    np.testing.assert_allclose(d.qvel[v:v + 3], linvel, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(d.qvel[v + 3:v + 6]), np.linalg.norm(angvel), rtol=1e-6)
    a = base.index.obj_qadr
    np.testing.assert_allclose(d.qpos[a:a + 3], CLEAR_OF_EVERYTHING + linvel * 0.5, atol=1e-9)


@pytest.mark.parametrize("kind", OBJECT_KIND_NAMES)
def test_cabin_air_takes_minutes_to_stop_a_drift_and_a_tumble(make_env, kind):
    """0.05 m/s and 1 rad/s keep over 99 % over an 8 s episode: time constants of many minutes."""
    env = make_env(obs_mode="dict", variant="floating")
    tau_lin, tau_ang = drag_time_constants(env, kind)
    assert tau_lin > 1000.0 and tau_ang > 1000.0
    assert math.exp(-8.0 / tau_lin) > 0.99 and math.exp(-8.0 / tau_ang) > 0.99


def test_drag_comes_from_the_fluid_model(make_env):
    """Denser air slows the cube more, in proportion (quadratic drag, small losses): it is physics."""
    losses = []
    for density in (1.2, 120.0):
        cfg = MicrogravityConfig(air_density=density, air_viscosity=0.0)
        env = make_env(obs_mode="dict", variant="floating", microgravity_config=cfg)
        tau, _ = drag_time_constants(env, "tool_box", seconds=1.0)
        losses.append(1.0 - math.exp(-1.0 / tau))
    assert losses[0] > 0.0
    assert losses[1] / losses[0] == pytest.approx(100.0, rel=0.05)


def _contact_force_on(base, body: int) -> np.ndarray:
    """Sum of the world-frame contact forces (N) on ``body`` in the current step."""
    m, d = base.model, base.data
    total, f6 = np.zeros(3), np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
        if body not in (b1, b2):
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        world = c.frame.reshape(3, 3).T @ f6[:3]      # the force of geom1 on geom2
        total += world if b2 == body else -world
    return total


def test_a_push_gives_the_object_the_momentum_of_the_contact_impulse(make_env):
    """The closed gripper sweeps into a cube floating at rest: the cube's momentum change equals
    the impulse of the contact forces, and it leaves at about the gripper's speed (not faster than
    an elastic bounce would give, 2x)."""
    env = make_env(obs_mode="dict", variant="floating", object_kind="tool_box")
    env.reset(seed=0)
    base = env.unwrapped
    m, d = base.model, base.data
    closed = np.zeros(7, dtype=np.float32)
    closed[6] = -1.0
    for _ in range(15):
        env.step(closed)
    f = base.last_frame
    mass = base.object_mass
    # The cube 4 cm ahead of the closed fingertips along +x, at their height.
    place_object(env, f["p_mid"] + [0.045, 0.0, 0.0], np.zeros(3), np.zeros(3))
    push = closed.copy()
    push[0] = 0.4                                         # 0.1 m/s along +x
    impulse, v = np.zeros(3), base.index.obj_dadr
    v0 = d.qvel[v:v + 3].copy()
    speeds = []
    for _ in range(40):
        base.engine.apply_controls(push[None])
        for _ in range(base.frame_skip):
            mujoco.mj_step(m, d)
            impulse += _contact_force_on(base, base.index.obj_body) * m.opt.timestep
        speeds.append(float(np.linalg.norm(d.qvel[v:v + 3])))
    base.remeasure()
    gripper_speed = float(np.linalg.norm(base.last_frame["grip_linvel"]))
    assert np.linalg.norm(impulse) > 0.01, "the gripper touched the cube"
    np.testing.assert_allclose(mass * (d.qvel[v:v + 3] - v0), impulse, rtol=0.02, atol=2e-4)
    assert d.qvel[v] > 0.0                                # pushed along +x
    assert 0.8 * gripper_speed <= max(speeds) <= 2.0 * 0.1 * 1.05


@pytest.mark.parametrize("kind", OBJECT_KINDS, ids=OBJECT_KIND_NAMES)
def test_velcro_pull_off_force_scales_with_the_mass(make_env, kind):
    env = make_env(obs_mode="dict", variant="velcro")
    expected = kind.mass * MicrogravityConfig().velcro_hold_acceleration   # 2.25, 6 and 12 N
    assert pull_off_force(env, kind.name) == pytest.approx(expected, rel=0.03)


def test_velcro_follows_the_mass_scale(make_env):
    env = make_env(obs_mode="dict", variant="velcro")
    assert pull_off_force(env, "tool_box", mass_scale=2.0) == pytest.approx(2 * 0.4 * 15.0, rel=0.03)
    assert env.unwrapped.object_mass == pytest.approx(0.8)


def test_free_variants_have_no_attachment(make_env):
    for variant in ("floating", "drifting"):
        env = make_env(obs_mode="dict", variant=variant, object_kind="sample_vial_case")
        obs, _ = env.reset(seed=0)
        assert obs["semantic"][-1] == 0.0
        base = env.unwrapped
        base.data.xfrc_applied[base.index.obj_body, 2] = 0.5
        _hold(env, 25)
        assert base.last_frame["lift"] > 0.01


def test_velcro_object_is_at_rest_on_the_pad(make_env):
    env = make_env(obs_mode="dict", variant="velcro")
    obs, info = env.reset(seed=0)
    assert obs["semantic"][-1] == 1.0 and info["drift_speed"] == info["tumble_rate"] == 0.0
    _hold(env, 50)
    f = env.unwrapped.last_frame
    assert abs(f["lift"]) < 3e-3                             # it settles into the soft pad, no more
    assert np.linalg.norm(f["obj_linvel"]) < 1e-3


def test_the_physics_cost_benchmark_times_every_feature(capsys):
    """benchmarks/bench_physics_features.py (a tiny budget): a row per feature, each a ratio."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_physics_features.py"
    spec = importlib.util.spec_from_file_location("bench_physics_features", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    assert bench.main(["--steps", "200", "--steps-per-restore", "50", "--engine-steps", "5"]) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| ") and "---" not in line]
    assert rows[0].startswith("| feature") and len(rows) == 1 + 5 + 2      # the header, 5 features, 2 engine rows
    assert all(float(row.rstrip(" |").rsplit("|", 1)[1]) > 0 for row in rows[1:])
