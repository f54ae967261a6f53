"""The engine on torch tensors (CPU), checked against the numpy engine.

``backend.TorchViews`` shows the C engine's arrays as torch tensors, so the same physics drives both
engines; the compiled step runs on the tensors' own memory.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch

import gym_spacearm  # noqa: F401
from gym_spacearm.backend import TorchViews
from gym_spacearm.engine import GraspEngine
from gym_spacearm.vector import SpaceArmGraspVectorEnv

VARIANTS = ("velcro", "floating", "drifting")


def _engines(n: int = 6) -> tuple[GraspEngine, GraspEngine]:
    numpy_env = SpaceArmGraspVectorEnv(n, variant=VARIANTS, num_threads=1)
    torch_env = SpaceArmGraspVectorEnv(n, variant=VARIANTS, num_threads=1)
    torch_engine = GraspEngine(TorchViews(torch_env.engine.backend), torch_env.settings)
    for engine in (numpy_env.engine, torch_engine):
        engine.reset(np.arange(n), [np.random.default_rng(i) for i in range(n)])
    return numpy_env.engine, torch_engine


def test_the_torch_engine_computes_what_the_numpy_engine_does():
    """200 steps of random actions in every variant, two worlds reset midway: every info column
    (rewards, raw terms, flags, stage, lift, peaks) and every observation agree to float64 rounding."""
    numpy_engine, torch_engine = _engines()
    assert torch_engine.xp.name == "torch" and numpy_engine.xp.name == "numpy"
    rng = np.random.default_rng(0)
    for t in range(200):
        actions = np.clip(rng.normal(0, 0.5, (6, 7)), -1, 1)
        expected, got = numpy_engine.step(actions).info_columns(), torch_engine.step(torch.as_tensor(actions))
        for key, column in got.info_columns().items():
            np.testing.assert_allclose(column.double().numpy(), np.asarray(expected[key], float), atol=1e-12,
                                       err_msg=f"{key} at step {t}")
        for m, observation in torch_engine.observations.items():
            np.testing.assert_allclose(observation.numpy(), numpy_engine.observations[m], atol=1e-6, err_msg=m)
        if t == 100:
            ids = np.array([1, 5])
            for engine in (numpy_engine, torch_engine):
                engine.reset(ids, [np.random.default_rng(50 + i) for i in ids])


def test_a_torch_engine_steps_in_the_tensors_own_memory():
    """The compiled step reads and writes the tensors' memory: observations, frame and stage are the
    same tensors after steps and a reset (no per-step copies), and they change with the step."""
    _, engine = _engines(4)
    observation, frame_entry = engine.observations["geometry"], engine.frame["p_mid"]
    pointers = (observation.data_ptr(), frame_entry.data_ptr(), engine.stage.data_ptr())
    before = observation.clone()
    for _ in range(5):
        engine.step(torch.full((4, 7), 0.5, dtype=torch.float64))
    engine.reset(np.array([2]), [np.random.default_rng(9)])
    engine.step(torch.zeros(4, 7, dtype=torch.float64))
    assert engine.observations["geometry"] is observation and engine.frame["p_mid"] is frame_entry
    assert (observation.data_ptr(), frame_entry.data_ptr(), engine.stage.data_ptr()) == pointers
    assert not torch.equal(observation, before)


def test_arrays_the_host_cannot_address_are_refused_by_name():
    """A backend whose tensors live on a device the compiled CPU step cannot read gets a ValueError
    naming the device, not a crash inside the kernel."""
    from gym_spacearm.launch import launch_for

    with pytest.raises(ValueError, match="on meta"):
        launch_for(torch.empty(3, device="meta"))


def test_make_vec_with_a_device_gives_the_tensor_env_that_matches_the_numpy_env():
    """gymnasium.make_vec(..., device=...) gives the same class on tensors; with the C engine under both,
    observations, rewards, terminations, truncations, final observations and infos (the same contract:
    masks, final_info) agree through autoresets."""
    kwargs = dict(num_envs=6, variant=VARIANTS, max_episode_steps=60)
    tensor_env = gym.make_vec("SpaceArmGrasp-v1", device="cpu", backend="batch", **kwargs)
    numpy_env = gym.make_vec("SpaceArmGrasp-v1", **kwargs)
    assert type(tensor_env) is type(numpy_env) is SpaceArmGraspVectorEnv
    assert tensor_env.device == torch.device("cpu") and numpy_env.device is None
    obs_t, _ = tensor_env.reset(seed=3)
    obs_n, _ = numpy_env.reset(seed=3)
    assert obs_t.dtype == torch.float32 and tuple(obs_t.shape) == obs_n.shape
    np.testing.assert_array_equal(obs_t.numpy(), obs_n)
    rng, finished = np.random.default_rng(0), 0
    for _ in range(150):
        actions = rng.uniform(-1, 1, (6, 7)).astype(np.float32)
        obs_t, reward_t, term_t, trunc_t, info_t = tensor_env.step(torch.as_tensor(actions))
        obs_n, reward_n, term_n, trunc_n, info_n = numpy_env.step(actions)
        np.testing.assert_allclose(obs_t.numpy(), obs_n, atol=1e-6)
        np.testing.assert_allclose(reward_t.numpy(), reward_n, atol=1e-6)
        assert np.array_equal(term_t.numpy(), term_n) and np.array_equal(trunc_t.numpy(), trunc_n)
        assert set(info_t) == set(info_n)
        for key in ("is_success", "stage", "lifted", "_is_success"):
            assert np.array_equal(info_t[key].numpy(), info_n[key]), key
        for i in np.flatnonzero(term_n | trunc_n):
            finished += 1
            np.testing.assert_allclose(info_t["final_obs"][i].numpy(), info_n["final_obs"][i], atol=1e-6)
            assert bool(info_t["final_info"]["is_success"][i]) == bool(info_n["final_info"]["is_success"][i])
            assert int(info_t["final_info"]["stage"][i]) == int(info_n["final_info"]["stage"][i])
            assert info_t["object_kind"][i] == info_n["object_kind"][i] and bool(info_t["_final_obs"][i])
    assert finished >= 12   # two autoresets of every world


def test_torch_ppo_and_sb3_train_on_the_tensor_env(tmp_path):
    """TorchPPO trains on the tensor env as it is, and SB3's PPO through VectorEnvAdapter, both with the
    curriculum switching its worlds' stage."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    import sb3_snn  # noqa: F401
    from sb3_snn.callbacks import CurriculumCallback
    from sb3_snn.curriculum import CurriculumSchedule
    from sb3_snn.torch_ppo import PPOConfig, TorchPPO
    from sb3_snn.vec_env import VectorEnvAdapter

    schedule = CurriculumSchedule(timestep_schedule=(128, 256), min_steps=0)
    env = gym.make_vec("SpaceArmGrasp-v1", num_envs=4, device="cpu", backend="batch", max_episode_steps=40)
    model = TorchPPO("SNNPolicy", env, PPOConfig(n_steps=32, batch_size=128, n_epochs=1), {"hidden_sizes": [32]},
                     curriculum=schedule, outcome_keys=("approached",))
    model.learn(384)
    assert model.stage == 3 and model.episode_returns and model.outcomes.outcomes["approached"]

    env = gym.make_vec("SpaceArmGrasp-v1", num_envs=4, device="cpu", backend="batch", max_episode_steps=40)
    sb3 = PPO("SNNPolicy", VecNormalize(VecMonitor(VectorEnvAdapter(env))), n_steps=64, batch_size=128,
              n_epochs=1, policy_kwargs={"hidden_sizes": [32]}, device="cpu")
    sb3.learn(512, callback=CurriculumCallback(schedule))
    assert sb3.num_timesteps == 512 and env.stage.tolist() == [3, 3, 3, 3]


def test_tensor_env_bad_input_is_named():
    with pytest.raises(ValueError, match="device must be 'cpu' for backend='batch'"):
        SpaceArmGraspVectorEnv(2, backend="batch", device="cuda")
    with pytest.raises(ValueError, match="device must be a torch device"):
        SpaceArmGraspVectorEnv(2, backend="batch", device="gpu0")
    env = SpaceArmGraspVectorEnv(2, obs_mode="dict", backend="batch", device="cpu")
    obs, _ = env.reset(seed=0)
    assert set(obs) == {"geometry", "tactile", "semantic"} and all(torch.is_tensor(v) for v in obs.values())
    env = SpaceArmGraspVectorEnv(2, backend="batch", device="cpu")
    with pytest.raises(RuntimeError, match="step\\(\\) before reset\\(\\)"):
        env.step(torch.zeros(2, 7))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions must have shape \(2, 7\)"):
        env.step(torch.zeros(3, 7))
    with pytest.raises(ValueError, match="actions contain NaN or inf"):
        env.step(torch.full((2, 7), float("nan")))


def test_the_gpu_benchmark_runs_its_protocol_on_the_cpu(capsys):
    """benchmarks/bench_gpu.py on the CPU (tiny sizes): it names the device and prints every figure
    with its ratio to the numpy baseline measured in the same run."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import bench_gpu

    assert bench_gpu.main(["--device", "cpu", "--backend", "batch", "--envs", "4,8", "--steps", "3", "--warmup", "1",
                           "--ppo-rollouts", "1", "--ppo-steps", "8", "--cpu-envs", "4"]) == 0
    out = capsys.readouterr().out
    assert "device: CPU" in out and "baseline: numpy vector env" in out
    assert out.count("x the baseline") == 3 and "TorchPPO + SNNPolicy, N = 8" in out
