"""The step engine: world i of N is the single env, bit for bit; layouts by name; backends; views."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import gym_spacearm  # noqa: F401
from gym_spacearm.backend import BatchBackend, DataBackend
from gym_spacearm.engine import GraspEngine, TaskSettings
from gym_spacearm.env import MODEL_PATH
from gym_spacearm.layout import GEOMETRY, LAYOUTS
from gym_spacearm.objects import OBJECT_KINDS
from gym_spacearm.scripted import ScriptedGraspPolicy
from gym_spacearm.vector import SpaceArmGraspVectorEnv

VARIANTS = ("velcro", "floating", "drifting")


def _assert_same_info(vector_info: dict, i: int, single: dict) -> None:
    for key, value in single.items():
        assert key in vector_info and vector_info["_" + key][i], key
        got = vector_info[key][i]
        assert got == value and type(got.item() if isinstance(got, np.generic) else got) is type(value), \
            (key, got, value)


@pytest.mark.parametrize("num_threads", [1, 2])
def test_world_i_is_the_single_env_bit_for_bit_over_1000_steps(num_threads):
    """Same seeds and actions: observations, rewards, infos and autoresets are identical (==, not
    close) for every object kind and variant, at 1 and at 2 threads."""
    n, horizon = 4, 220
    venv = SpaceArmGraspVectorEnv(n, num_threads=num_threads, variant=VARIANTS, max_episode_steps=horizon)
    singles = [gym.make("SpaceArmGrasp-v1", variant=VARIANTS, max_episode_steps=horizon) for _ in range(n)]
    obs, info = venv.reset(seed=11)
    experts = []
    for i, env in enumerate(singles):
        s_obs, s_info = env.reset(seed=11 + i)
        assert np.array_equal(obs[i], s_obs)
        _assert_same_info(info, i, {k: s_info[k] for k in ("stage", "object_kind", "variant")})
        experts.append(ScriptedGraspPolicy(env))
    noise = np.random.default_rng(0)
    seen, lifted, resets = set(), 0, 0
    for _ in range(1000):
        actions = np.stack([e() for e in experts]) + noise.normal(0.0, 0.3, (n, 7)).astype(np.float32)
        obs, rewards, terminated, truncated, infos = venv.step(actions)
        for i, env in enumerate(singles):
            s_obs, s_reward, s_term, s_trunc, s_info = env.step(actions[i])
            assert (terminated[i], truncated[i], rewards[i]) == (s_term, s_trunc, s_reward)
            lifted += s_info["lifted"]
            if s_term or s_trunc:
                assert infos["_final_obs"][i] and np.array_equal(infos["final_obs"][i], s_obs)
                _assert_same_info(infos["final_info"], i, s_info)
                s_obs, s_reset = env.reset()
                experts[i].reset()
                resets += 1
                seen.add((s_reset["object_kind"], s_reset["variant"]))
                _assert_same_info(infos, i, {k: s_reset[k] for k in ("stage", "object_kind", "variant")})
            else:
                _assert_same_info(infos, i, s_info)
            assert np.array_equal(obs[i], s_obs)
    assert resets == n * (1000 // horizon)
    assert {kind for kind, _ in seen} == {k.name for k in OBJECT_KINDS}
    assert {variant for _, variant in seen} == set(VARIANTS)
    assert lifted > 0                                  # the comparison covered grasps and lifts


def test_reordering_a_layout_moves_the_quantity_and_leaves_the_rewards_alone():
    """Rewards and the read-out take slots by name: a reordered geometry layout permutes the
    observation, and every reward term is unchanged."""
    settings = TaskSettings.from_arguments(variant="drifting")
    reordered = GEOMETRY.reordered(tuple(reversed([name for name, *_ in GEOMETRY.entries])))
    engines = []
    for layouts in (LAYOUTS, dict(LAYOUTS, geometry=reordered)):
        model = mujoco.MjModel.from_xml_path(str(MODEL_PATH))
        settings.apply_to_model(model)
        engine = GraspEngine(BatchBackend(model, 2, 1), settings, layouts)
        engine.reset(np.arange(2), [np.random.default_rng(s) for s in (5, 6)])
        engines.append(engine)
    assert reordered.slices["carry"] != GEOMETRY.slices["carry"]
    actions = np.random.default_rng(1).uniform(-1, 1, (60, 2, 7))
    for a in actions:
        default, moved = (engine.step(a) for engine in engines)
        assert np.array_equal(default.raw, moved.raw) and np.array_equal(default.reward, moved.reward)
        for name, *_ in GEOMETRY.entries:
            assert np.array_equal(engines[0].observations["geometry"][:, GEOMETRY.slices[name]],
                                  engines[1].observations["geometry"][:, reordered.slices[name]]), name


def test_the_read_out_is_mujocos_own_jacobian_and_velocities():
    """The batched Jacobian and velocities repeat ``mj_jacSite`` and ``mj_objectVelocity`` exactly."""
    env = gym.make("SpaceArmGrasp-v1", variant="drifting")
    env.reset(seed=2)
    base = env.unwrapped
    m, d, ix = base.model, base.data, base.index
    for _ in range(30):
        env.step(env.action_space.sample())
        jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jacp, jacr, ix.grip_site)
        jacobian = base.engine.jacobian()[0]
        assert np.array_equal(jacobian[:3], jacp[:, ix.arm_dadr]) and np.array_equal(jacobian[3:], jacr[:, ix.arm_dadr])
        velocity = np.zeros(6)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, ix.obj_body, velocity, 0)
        frame = base.last_frame
        assert np.array_equal(frame["obj_linvel"], velocity[3:]) and np.array_equal(frame["obj_angvel"], velocity[:3])


def test_the_two_backends_give_the_same_worlds():
    """A DataBackend world and a BatchBackend world on the same draws are identical."""
    settings = TaskSettings.from_arguments(variant=VARIANTS)
    engines = []
    for make in (lambda m: DataBackend(m, mujoco.MjData(m)), lambda m: BatchBackend(m, 1, 1)):
        model = mujoco.MjModel.from_xml_path(str(MODEL_PATH))
        settings.apply_to_model(model)
        engine = GraspEngine(make(model), settings)
        engine.reset(np.zeros(1, dtype=int), [np.random.default_rng(9)])
        engines.append(engine)
    for a in np.random.default_rng(2).uniform(-1, 1, (100, 1, 7)):
        results = [engine.step(a) for engine in engines]
        assert np.array_equal(results[0].raw, results[1].raw)
        for m in LAYOUTS:
            assert np.array_equal(engines[0].observations[m], engines[1].observations[m])


def test_world_views_are_current():
    """What the vector env offers per world reads the engine now, not a copy from the last reset."""
    venv = SpaceArmGraspVectorEnv(3, num_threads=1)
    venv.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (3, 7)).astype(np.float32)
    for _ in range(5):
        venv.step(actions)
    for i, world in enumerate(venv.worlds):
        np.testing.assert_array_equal(world.previous_action, actions[i])
        np.testing.assert_array_equal(world.last_frame["p_obj"], venv.last_frame["p_obj"][i])
    assert venv.get_attr("object_mass") == tuple(float(m) for m in venv.engine.object_mass)
    with pytest.raises(AttributeError, match="a world offers"):
        venv.get_attr("data")
    with pytest.raises(AttributeError, match="set_stage"):
        venv.set_attr("stage", 2)
    model, data = venv.world_data(2)
    assert np.array_equal(data.qpos, venv.engine.backend.state("qpos")[2])
    assert model.body_mass[venv.engine.index.obj_body] == venv.engine.object_mass[2]
    with pytest.raises(ValueError, match=r"world must be a world number in \[0, 2\]"):
        venv.world_data(3)


@pytest.mark.parametrize("num_threads", [0, -1, 1.5, True])
def test_bad_num_threads_is_named(num_threads):
    with pytest.raises(ValueError, match="num_threads must be an int >= 1 or None"):
        SpaceArmGraspVectorEnv(2, num_threads=num_threads)


def test_an_unknown_backend_is_named():
    with pytest.raises(ValueError, match=r"backend must be one of \['batch', 'warp'\], got 'jax'"):
        SpaceArmGraspVectorEnv(2, backend="jax")


def test_an_unknown_keyword_is_named():
    with pytest.raises(ValueError, match=r"unknown arguments \['stge'\]"):
        SpaceArmGraspVectorEnv(2, stge=2)


def test_the_mjcf_loads_in_mujoco_warp():
    """The scene stays loadable by the GPU engine's ``put_model`` (the optional ``gpu`` extra)."""
    mjw = pytest.importorskip("mujoco_warp")
    model = mujoco.MjModel.from_xml_path(str(MODEL_PATH))
    TaskSettings().apply_to_model(model)
    warp_model = mjw.put_model(model)
    assert warp_model is not None


def test_the_environment_page_snippet_runs_as_shown():
    """docs/environment.md's step-engine example runs (make_vec passes num_threads to the engine)."""
    from pathlib import Path

    page = (Path(__file__).resolve().parents[1] / "docs" / "environment.md").read_text()
    section = page.split("## Many environments in one process")[1]
    code = section.split("```python\n")[1].split("```")[0]
    namespace: dict = {}
    exec(compile(code, "docs/environment.md", "exec"), namespace)
    envs = namespace["envs"]
    assert isinstance(envs, SpaceArmGraspVectorEnv) and envs.num_threads == 2 and envs.num_envs == 16
    assert np.array_equal(namespace["data"].qpos, envs.engine.backend.state("qpos")[3])
