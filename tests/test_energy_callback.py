"""EnergyCallback: spike sparsity and energy logged from real rollouts, read back from TensorBoard."""

from __future__ import annotations

import gymnasium as gym
import pytest
from stable_baselines3 import PPO

import sb3_snn  # noqa: F401  (registers the policy aliases)
from sb3_snn.callbacks import EnergyCallback
from sb3_snn.energy import ann_breakdown, ann_energy

SMALL = {"hidden_sizes": [32]}


def _env():
    return gym.make("SpaceArmGrasp-v1", max_episode_steps=32)


def _ppo(policy, tmp_path):
    return PPO(policy, _env(), n_steps=64, batch_size=32, n_epochs=1, seed=0, policy_kwargs=SMALL,
               tensorboard_log=str(tmp_path / "tb"), device="cpu")


def _scalars(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    (run,) = (tmp_path / "tb").iterdir()
    events = EventAccumulator(str(run))
    events.Reload()
    return {tag: [e.value for e in events.Scalars(tag)] for tag in events.Tags()["scalars"]}


def test_snn_energy_keys_in_tensorboard_with_dense_ann_bound(tmp_path):
    model = _ppo("SNNPolicy", tmp_path)
    callback = EnergyCallback()
    model.learn(128, callback=callback, tb_log_name="snn")
    logged = _scalars(tmp_path)
    for key in ("snn/spike_rate", "snn/dead_fraction", "snn/out_active_rate", "energy/snn_nJ_per_inference",
                "energy/snn_memory_nJ_per_inference", "energy/snn_int8_nJ_per_inference",
                "energy/ann_nJ_per_inference", "energy/ann_int8_nJ_per_inference", "energy/saving",
                "energy/saving_int8", "energy/ann_measured", "energy/paper_snn_nJ", "energy/paper_ann_nJ",
                "energy/paper_saving"):
        assert key in logged and len(logged[key]) == 2, key
    assert any(k.startswith("snn/spike_rate/") for k in logged)
    rate = logged["snn/spike_rate"][-1]
    assert 0.0 < rate < 1.0
    # Without a twin, the ANN figures are the dense bound of the same sizes: r_in = r_out = 1.
    n0 = model.observation_space.shape[0]
    dense = ann_breakdown((n0, 32, 7), 1.0, (1.0,)).energy_nj
    assert logged["energy/ann_nJ_per_inference"][-1] == pytest.approx(dense, rel=1e-5)
    assert logged["energy/paper_ann_nJ"][-1] == pytest.approx(ann_energy(1, 1, n0, 32, 7, 1.0, 1.0) * 1e9, rel=1e-5)
    assert logged["energy/ann_measured"][-1] == 0.0
    last = callback.last
    assert last["energy/saving"] == pytest.approx(
        1 - last["energy/snn_nJ_per_inference"] / last["energy/ann_nJ_per_inference"])
    assert last["energy/saving_int8"] == pytest.approx(
        1 - last["energy/snn_int8_nJ_per_inference"] / last["energy/ann_int8_nJ_per_inference"])
    assert last["energy/paper_saving"] == pytest.approx(1 - last["energy/paper_snn_nJ"] / last["energy/paper_ann_nJ"])
    # the executed count is logged first, the paper's after it
    keys = [k for k in last if k.startswith("energy/")]
    assert keys.index("energy/snn_nJ_per_inference") < keys.index("energy/paper_snn_nJ")


def test_measured_ann_twin(tmp_path):
    twin = _ppo("ANNPolicy", tmp_path / "twin")
    model = _ppo("SNNPolicy", tmp_path)
    callback = EnergyCallback(ann_twin=twin)
    model.learn(64, callback=callback, tb_log_name="snn")
    assert callback.last["energy/ann_measured"] == 1.0
    n0 = model.observation_space.shape[0]
    dense = ann_breakdown((n0, 32, 7), 1.0, (1.0,)).energy_nj
    # ReLU sparsity makes the measured twin cheaper than its dense bound.
    assert 0 < callback.last["energy/ann_nJ_per_inference"] < dense


def test_energy_callback_on_ann_policy(tmp_path):
    model = _ppo("ANNPolicy", tmp_path)
    callback = EnergyCallback()
    model.learn(64, callback=callback, tb_log_name="ann")
    logged = _scalars(tmp_path)
    assert {"ann/active_rate", "ann/dead_fraction", "energy/ann_nJ_per_inference", "energy/ann_int8_nJ_per_inference",
            "energy/paper_ann_nJ"} <= set(logged)
    assert not any(k.startswith("snn/") for k in logged)


def test_energy_callback_leaves_training_unchanged(tmp_path):
    """The instruments only read tensors: the same seed gives the same parameters with and without."""
    import torch as th

    a = _ppo("SNNPolicy", tmp_path / "a")        # each model seeds the global RNGs: build, then learn
    a.learn(64)
    b = _ppo("SNNPolicy", tmp_path / "b")
    b.learn(64, callback=EnergyCallback())
    for pa, pb in zip(a.policy.parameters(), b.policy.parameters(), strict=True):
        assert th.equal(pa, pb)


def test_rejects_a_non_ann_twin():
    with pytest.raises(ValueError, match="ann_twin must be an ANNPolicy"):
        EnergyCallback(ann_twin="MlpPolicy")


def test_episode_outcomes_logged_whatever_the_stage(tmp_path):
    """EpisodeOutcomeCallback logs outcome/<flag>: the rate, over finished episodes, of a flag that held
    at any step; here a wrapper raises 'lifted' on step 3 of every other episode."""
    from sb3_snn.callbacks import EpisodeOutcomeCallback

    class Flagged(gym.Wrapper):
        episodes = 0

        def reset(self, **kwargs):
            self.t, Flagged.episodes = 0, Flagged.episodes + 1
            return self.env.reset(**kwargs)

        def step(self, action):
            obs, reward, terminated, truncated, info = self.env.step(action)
            self.t += 1
            info["lifted"] = self.t == 3 and Flagged.episodes % 2 == 0
            return obs, reward, terminated, truncated or self.t == 8, info

    model = PPO("MlpPolicy", Flagged(gym.make("Pendulum-v1")), n_steps=64, batch_size=32, n_epochs=1, seed=0,
                tensorboard_log=str(tmp_path / "tb"), device="cpu")
    callback = EpisodeOutcomeCallback(["lifted", "absent"])
    model.learn(128, callback=callback)
    scalars = _scalars(tmp_path)
    assert scalars["outcome/lifted"] == [0.5, 0.5]    # 8 and then 16 episodes of 8 steps, every other lifted
    assert callback.history == [(64, {"lifted": 0.5}), (128, {"lifted": 0.5})]   # what the run's figure draws
    assert "outcome/absent" not in scalars            # a key no info had is not logged
    with pytest.raises(ValueError, match="keys must be a non-empty sequence"):
        EpisodeOutcomeCallback("lifted")
