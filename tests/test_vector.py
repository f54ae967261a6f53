"""SpaceArmGraspVectorEnv: per world, the same episodes as the single env; Gymnasium and SB3 APIs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

import gym_spacearm  # noqa: F401
import sb3_snn  # noqa: F401
from gym_spacearm import kernels as K
from gym_spacearm.control import HOME_ARM_QPOS, ControlConfig
from gym_spacearm.env import MAX_EPISODE_STEPS
from gym_spacearm.rewards import REWARD_TERMS
from gym_spacearm.vector import SpaceArmGraspVectorEnv
from sb3_snn.vec_env import VectorEnvAdapter

TOL = 1e-9


def _step_both(venv, singles, actions):
    obs, rewards, terminated, truncated, infos = venv.step(actions)
    for i, env in enumerate(singles):
        s_obs, s_rew, s_term, s_trunc, s_info = env.step(actions[i])
        assert (terminated[i], truncated[i]) == (s_term, s_trunc)
        assert rewards[i] == pytest.approx(s_rew, abs=TOL)
        source = infos
        if s_term or s_trunc:
            assert infos["_final_obs"][i]
            np.testing.assert_allclose(infos["final_obs"][i], s_obs, atol=TOL)
            source = infos["final_info"]
            s_obs, _ = env.reset()
        for key in ("is_success", "approached", "grasped", "lifted", "stage"):
            assert source[key][i] == s_info[key], key
        for term in REWARD_TERMS:
            assert source[f"reward_{term}"][i] == pytest.approx(s_info[f"reward_{term}"], abs=TOL)
        np.testing.assert_allclose(obs[i], s_obs, atol=TOL)
    return infos


@pytest.mark.parametrize("obs_mode", ["multimodal", "unimodal"])
def test_each_world_matches_a_single_env_across_autoresets(obs_mode):
    n = 3
    venv = SpaceArmGraspVectorEnv(n, obs_mode=obs_mode, stage=2, max_episode_steps=60)
    singles = [gym.make("SpaceArmGrasp-v1", obs_mode=obs_mode, stage=2, max_episode_steps=60) for _ in range(n)]
    obs, info = venv.reset(seed=7)
    for i, env in enumerate(singles):
        s_obs, s_info = env.reset(seed=7 + i)
        np.testing.assert_array_equal(obs[i], s_obs)
        assert info["object_kind"][i] == s_info["object_kind"]
    rng = np.random.default_rng(0)
    resets = 0
    for _ in range(130):  # two autoresets per world
        infos = _step_both(venv, singles, rng.uniform(-1, 1, (n, 7)).astype(np.float32))
        resets += int(infos.get("_final_obs", np.zeros(n, bool)).sum())
    assert resets == 2 * n


def test_scripted_grasp_lifts_in_every_world():
    """The batched step carries real contact physics: a scripted grasp run on each world's view lifts."""
    from gym_spacearm.scripted import ScriptedGraspPolicy

    n = 3
    venv = SpaceArmGraspVectorEnv(n, stage=3)
    venv.reset(seed=1)
    controllers = [ScriptedGraspPolicy(world) for world in venv.worlds]
    lifted = np.zeros(n, dtype=bool)
    for _ in range(MAX_EPISODE_STEPS - 1):
        _, _, _, truncated, infos = venv.step(np.stack([c() for c in controllers]))
        lifted |= infos["lifted"]
        assert not truncated.any()
    assert lifted.all()


def test_the_compiled_ik_is_the_damped_least_squares_solution():
    """:func:`kernels.ik_step` solves ``dq = J^T (J J^T + l^2 I)^-1 e + k (p - J^T (J J^T + l^2 I)^-1 J p)``
    (``p = q_home - q``) for the twist its action asks for, as numpy's dense solve does."""
    rng = np.random.default_rng(3)
    cc = ControlConfig()
    kc = K.config_vector(cc)
    dt = 0.02
    for _ in range(5):
        jac, q = rng.normal(size=(6, 7)), rng.normal(size=7)
        action = np.concatenate([rng.uniform(-0.5, 0.5, 6), [0.0]])[None]
        dq = np.empty(7)
        K.ik_step(0, action, q[None], np.arange(7), jac, (1.0, 1.0, 1.0), (0.0, 0.0, 0.0), kc, dt, np.empty((6, 8)), dq)
        velocity = action[0, :3] * cc.max_speed              # inside the speed limits: not scaled
        twist = np.concatenate([velocity * dt, action[0, 3:6] * cc.max_angular_speed * dt])
        posture = HOME_ARM_QPOS - q
        system = jac @ jac.T + cc.ik_damping ** 2 * np.eye(6)
        expected = (jac.T @ np.linalg.solve(system, twist)
                    + cc.posture_gain * (posture - jac.T @ np.linalg.solve(system, jac @ posture)))
        np.testing.assert_allclose(dq, expected, atol=1e-10)


def test_make_vec_gives_the_batched_env_and_set_stage_applies_at_reset():
    venv = gym.make_vec("SpaceArmGrasp-v1", num_envs=2, stage=1)
    assert isinstance(venv, SpaceArmGraspVectorEnv)
    assert venv.observation_space.shape == (2, 58) and venv.action_space.shape == (2, 7)
    venv.reset(seed=0)
    venv.set_stage(3)
    assert list(venv.stage) == [1, 1]
    venv.reset()
    assert list(venv.stage) == [3, 3]
    dict_env = SpaceArmGraspVectorEnv(2, obs_mode="dict")
    obs, _ = dict_env.reset(seed=0)
    assert obs["tactile"].shape == (2, 13) and dict_env.observation_space.contains(obs)


@pytest.mark.parametrize("kwargs, match", [
    ({"num_envs": 0}, "num_envs must be an int >= 1"),
    ({"num_envs": 2, "obs_mode": "stereo"}, "obs_mode must be one of"),
    ({"num_envs": 2, "render_mode": "rgb_array"}, "render_mode must be None"),
    ({"num_envs": 2, "max_episode_steps": 0}, "max_episode_steps must be an int >= 1"),
    ({"num_envs": 2, "stage": 4}, r"stage must be one of \[1, 2, 3\]"),
])
def test_bad_arguments_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SpaceArmGraspVectorEnv(**kwargs)


def test_bad_actions_are_named():
    venv = SpaceArmGraspVectorEnv(2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions must have shape \(2, 7\)"):
        venv.step(np.zeros(7))
    with pytest.raises(ValueError, match="NaN or inf"):
        venv.step(np.full((2, 7), np.nan))


def test_sb3_adapter_trains_ppo_and_reaches_the_worlds():
    venv = VecNormalize(VecMonitor(VectorEnvAdapter(SpaceArmGraspVectorEnv(4, stage=1, max_episode_steps=40))))
    venv.seed(0)
    model = PPO("SNNPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, device="cpu",
                policy_kwargs={"hidden_sizes": [32], "num_steps": 2})
    model.learn(256)
    assert model.num_timesteps == 256
    # VecMonitor saw every finished episode: 64 steps per world, one 40-step episode each
    assert [int(e["l"]) for e in model.ep_info_buffer] == [40] * 4
    assert venv.get_attr("stage") == [1, 1, 1, 1]
    venv.env_method("set_stage", 2, indices=[1])
    assert venv.get_attr("stage") == [1, 1, 1, 1]        # from the next reset
    venv.reset()
    assert venv.get_attr("stage") == [1, 2, 1, 1]


def test_sb3_adapter_reports_terminal_observation_and_truncation():
    venv = VectorEnvAdapter(SpaceArmGraspVectorEnv(2, max_episode_steps=3))
    venv.seed(0)
    venv.reset()
    for _ in range(3):
        obs, rewards, dones, infos = venv.step(np.zeros((2, 7), np.float32))
    assert dones.all() and rewards.dtype == np.float32
    for info in infos:
        assert info["TimeLimit.truncated"] is True
        assert info["terminal_observation"].shape == (58,)
        assert set(info) >= {"is_success", "lifted", "reward_geo", "stage"}
    assert venv.reset_infos[0]["object_kind"] in {"sample_vial_case", "tool_box", "battery_pack"}


def test_a_diverged_world_is_truncated_alone_and_reset(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                     # MuJoCo writes MUJOCO_LOG.TXT into the cwd
    venv = SpaceArmGraspVectorEnv(3)
    obs, _ = venv.reset(seed=0)
    qvel = venv.engine.backend.state("qvel")
    qvel[1, venv.engine.index.obj_dadr] = 1e12      # a state MuJoCo flags as unstable
    new_obs, rewards, terminated, truncated, infos = venv.step(np.zeros((3, 7), np.float32))
    assert list(truncated) == [False, True, False] and not terminated.any()
    assert infos["_physics_error"][1] and "BADQVEL" in infos["physics_error"][1]
    assert rewards[1] == 0.0 and not infos["final_info"]["is_success"][1]
    np.testing.assert_array_equal(infos["final_obs"][1], obs[1])   # the last good observation
    assert np.isfinite(new_obs).all() and venv.observation_space.contains(new_obs)
    _, _, _, truncated, infos = venv.step(np.zeros((3, 7), np.float32))
    assert not truncated.any() and "physics_error" not in infos


def test_step_before_reset_and_bad_stage_indices_are_refused():
    venv = SpaceArmGraspVectorEnv(2)
    with pytest.raises(RuntimeError, match=r"step\(\) before reset\(\)"):
        venv.step(np.zeros((2, 7), dtype=np.float32))
    with pytest.raises(ValueError, match=r"indices must be world numbers in \[0, 1\], got \[9\]"):
        venv.set_stage(2, indices=[9])
    venv.reset(seed=0)
    venv.step(np.zeros((2, 7), dtype=np.float32))
    venv.set_stage(2, indices=[1])
    venv.close()
