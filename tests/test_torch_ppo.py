"""sb3_snn.torch_ppo: PPO on device tensors, checked against SB3's own PPO on the same data."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.logger import configure
from stable_baselines3.common.vec_env import DummyVecEnv

import sb3_snn  # noqa: F401
from sb3_snn.curriculum import CurriculumSchedule
from sb3_snn.torch_ppo import PPOConfig, TorchPPO, TorchVectorAdapter

from test_train_script import _tiny_hyperparams

SMALL = {"hidden_sizes": [32]}


def _pendulum(n: int = 4) -> TorchVectorAdapter:
    return TorchVectorAdapter(gym.make_vec("Pendulum-v1", num_envs=n, vectorization_mode="sync",
                                           vector_kwargs={"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP}))


def _sb3_twin(model: TorchPPO, n_envs: int) -> PPO:
    """An SB3 PPO with the same hyperparameters and the same policy weights and optimizer state."""
    cfg = model.config
    sb3 = PPO("SNNPolicy", DummyVecEnv([lambda: gym.make("Pendulum-v1")] * n_envs), n_steps=cfg.n_steps,
              batch_size=cfg.batch_size, n_epochs=cfg.n_epochs, learning_rate=cfg.learning_rate, gamma=cfg.gamma,
              gae_lambda=cfg.gae_lambda, clip_range=cfg.clip_range, ent_coef=cfg.ent_coef, vf_coef=cfg.vf_coef,
              max_grad_norm=cfg.max_grad_norm, target_kl=cfg.target_kl, policy_kwargs=model.policy_kwargs,
              device="cpu", seed=0)
    sb3.policy.load_state_dict(model.policy.state_dict())
    sb3.policy.optimizer.load_state_dict(model.policy.optimizer.state_dict())
    sb3.set_logger(configure(None, []))      # train() records its figures; none are written
    return sb3


def _fill_sb3_buffer(sb3: PPO, model: TorchPPO) -> None:
    """SB3's rollout buffer holding the torch rollout's transitions, advantages computed by SB3."""
    buf, rb = model.storage, sb3.rollout_buffer
    rb.reset()
    for t in range(model.config.n_steps):
        rb.add(buf["obs"][t].numpy(), buf["actions"][t].numpy(), buf["rewards"][t].numpy(),
               buf["starts"][t].numpy(), buf["values"][t], buf["log_prob"][t])
    with th.no_grad():
        last_values = model.policy.predict_values(model.normalize_obs(model._obs))
    rb.compute_returns_and_advantage(last_values, model._episode_starts.numpy())


def test_advantages_match_sb3_rollout_buffer():
    """GAE with episode starts and the final step, and the returns, as SB3 computes them (Pendulum's
    200-step limit falls inside the 3 rollouts of 96 steps: truncations and their bootstrap included)."""
    model = TorchPPO("SNNPolicy", _pendulum(), PPOConfig(n_steps=96, batch_size=64), SMALL)
    sb3 = _sb3_twin(model, 4)
    for _ in range(3):
        model.collect_rollout()
        _fill_sb3_buffer(sb3, model)
        rb = sb3.rollout_buffer
        np.testing.assert_allclose(model.storage["advantages"].numpy(), rb.advantages, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(model.storage["returns"].numpy(), rb.returns, rtol=1e-5, atol=1e-6)
    assert model.storage["done"].any()       # the rollouts did cross episode ends


@pytest.mark.parametrize("target_kl", [None, 1e-7])
def test_one_update_moves_the_policy_as_sb3_ppo_train(target_kl):
    """One rollout, one update with the whole batch as the minibatch (so the order of samples cannot
    matter): the policy's parameters after TorchPPO.train and after SB3's PPO.train agree, with and
    without a target_kl small enough to stop the epochs early."""
    config = PPOConfig(n_steps=64, batch_size=256, n_epochs=3, target_kl=target_kl, ent_coef=0.01)
    model = TorchPPO("SNNPolicy", _pendulum(), config, SMALL)
    model.collect_rollout()
    sb3 = _sb3_twin(model, 4)
    _fill_sb3_buffer(sb3, model)
    figures = model.train()
    sb3.train()
    for (name, ours), theirs in zip(model.policy.state_dict().items(), sb3.policy.state_dict().values(), strict=True):
        np.testing.assert_allclose(ours.numpy(), theirs.numpy(), rtol=1e-4, atol=1e-6, err_msg=name)
    assert figures["train/epochs_run"] == (2 if target_kl else 3)   # the 2nd epoch stops at its first minibatch
    assert figures["train/epochs_run"] == sb3._n_updates
    assert figures["train/approx_kl"] == pytest.approx(sb3.logger.name_to_value["train/approx_kl"], rel=1e-3, abs=1e-7)


def test_spacearm_curriculum_outcomes_energy_and_a_resumed_run(tmp_path):
    """On the batched engine: the curriculum advances (checked per rollout), outcomes and energy are
    logged to TensorBoard, a checkpoint restores the run exactly, and learn continues it to the total."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from gym_spacearm.vector import SpaceArmGraspVectorEnv

    env = TorchVectorAdapter(SpaceArmGraspVectorEnv(4, max_episode_steps=48))
    schedule = CurriculumSchedule(timestep_schedule=(300, 600), min_steps=0)
    model = TorchPPO("SNNPolicy", env, PPOConfig(n_steps=64, batch_size=128, n_epochs=2), SMALL, curriculum=schedule,
                     outcome_keys=("approached", "lifted"), tensorboard_log=tmp_path / "tb")
    model.learn(768, checkpoint_dir=tmp_path / "ck", checkpoint_every=256)
    assert model.num_timesteps == 768 and model.stage_history == [(0, 1), (512, 2), (768, 3)]
    events = EventAccumulator(str(tmp_path / "tb"))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    assert {"outcome/approached", "outcome/lifted", "curriculum/stage", "rollout/ep_rew_mean", "train/approx_kl",
            "snn/spike_rate", "energy/snn_nJ_per_inference"} <= tags
    assert [e.value for e in events.Scalars("curriculum/stage")] == [1.0, 2.0, 3.0]

    restored = TorchPPO.load(tmp_path / "ck" / "checkpoint.pt", env)
    assert restored.num_timesteps == 768 and restored.stage == 3 and restored.stage_history == model.stage_history
    for a, b in zip(model.policy.state_dict().values(), restored.policy.state_dict().values(), strict=True):
        assert th.equal(a, b)
    assert th.equal(restored.obs_norm.mean, model.obs_norm.mean) and restored.ret_norm.count == model.ret_norm.count
    assert list(restored.outcomes.outcomes["lifted"]) == list(model.outcomes.outcomes["lifted"])
    restored.learn(1024)
    assert restored.num_timesteps == 1024
    assert [int(s) for s in env.vector_env.engine.stage] == [3, 3, 3, 3]   # every world has reset into stage 3
    actions = restored.predict(th.zeros(3, env.single_observation_space.shape[0]))
    assert actions.shape == (3, env.single_action_space.shape[0]) and bool((actions.abs() <= 1).all())

    # as SB3 files: the same deterministic actions through PPO.load + VecNormalize.load
    from stable_baselines3.common.vec_env import VecNormalize

    import gym_spacearm  # noqa: F401
    venv = DummyVecEnv([lambda: gym.make("SpaceArmGrasp-v1")] * 2)   # its rollout (2 x 64) = one minibatch
    sb3, stats = restored.to_sb3(venv)
    sb3.save(tmp_path / "model.zip")
    stats.save(str(tmp_path / "vecnormalize.pkl"))
    loaded = PPO.load(tmp_path / "model.zip", device="cpu")
    loaded_stats = VecNormalize.load(str(tmp_path / "vecnormalize.pkl"), venv)
    raw = np.random.default_rng(0).normal(size=(5, env.single_observation_space.shape[0])).astype(np.float32)
    ours = restored.predict(th.as_tensor(raw)).numpy()
    theirs = loaded.predict(loaded_stats.normalize_obs(raw), deterministic=True)[0]
    np.testing.assert_allclose(ours, theirs, atol=1e-5)


class _FourStepEpisodes(gym.Env):
    """Reward 0, observation [t / 4]; each episode ends at step 4, by a time limit (``truncate``) or a
    termination; its ``mid`` flag is true at step 2 only and ``last`` at step 4 only."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def __init__(self, truncate: bool = False) -> None:
        self.truncate = truncate

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(1, np.float32), {}

    def step(self, action):
        self.t += 1
        info = {"mid": self.t == 2, "last": self.t == 4, "never": False}
        end = self.t == 4
        return np.full(1, self.t / 4, np.float32), 0.0, end and not self.truncate, end and self.truncate, info


def _four_step_vector(truncate: bool = False) -> TorchVectorAdapter:
    return TorchVectorAdapter(gym.vector.SyncVectorEnv([lambda: _FourStepEpisodes(truncate)] * 2,
                                                       autoreset_mode=gym.vector.AutoresetMode.SAME_STEP))


def test_an_outcome_counts_if_its_flag_fired_at_any_step_of_the_episode():
    """As EpisodeOutcomeCallback and an evaluation count it: a grasp that happened counts though the
    episode ended without it; the adapter passes every step's flags, a finished env's final ones."""
    model = TorchPPO("SNNPolicy", _four_step_vector(), PPOConfig(n_steps=8, batch_size=16, n_epochs=1), SMALL,
                     outcome_keys=("mid", "last", "never"))
    model.learn(32)
    assert list(model.outcomes.outcomes["mid"]) == [True] * 8 and list(model.outcomes.outcomes["last"]) == [True] * 8
    assert list(model.outcomes.outcomes["never"]) == [False] * 8


def test_a_time_limit_is_bootstrapped_from_the_final_observations_value():
    """r + gamma V(final obs) at each truncation, as SB3 does, and only there."""
    model = TorchPPO("SNNPolicy", _four_step_vector(truncate=True), PPOConfig(n_steps=10, batch_size=20, norm_obs=False),
                     SMALL)
    model.collect_rollout()
    with th.no_grad():
        bootstrap = model.config.gamma * model.policy.predict_values(th.ones(1, 1)).item()
    expected = np.zeros((10, 2), np.float32)
    expected[[3, 7]] = bootstrap                     # steps 4 and 8 of each env end by the time limit
    np.testing.assert_allclose(model.storage["rewards"].numpy(), expected, rtol=1e-5, atol=1e-7)
    assert bootstrap != 0.0
    assert list(model.episode_lengths) == [4.0] * 4 and list(model.episode_returns) == [0.0] * 4


class _TensorTimeLimit:
    """A TorchVecEnv native on tensors: reward 1, every env truncated each 4th step (no numpy inside)."""

    def __init__(self, n: int) -> None:
        self.num_envs, self.device = n, th.device("cpu")
        self.single_observation_space = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.t = th.zeros(n)

    def reset(self, *, seed=None):
        self.t = th.zeros(self.num_envs)
        return th.zeros(self.num_envs, 3), {}

    def step(self, actions):
        self.t = self.t + 1
        obs = (self.t / 4).unsqueeze(1).expand(-1, 3).clone()
        truncated = self.t >= 4
        self.t = self.t.masked_fill(truncated, 0.0)
        info = {"final_obs": obs, "is_success": truncated.clone()}
        return obs.masked_fill(truncated.unsqueeze(1), 0.0), th.ones(self.num_envs), th.zeros_like(truncated), truncated, info


def test_a_rollout_waits_for_the_device_a_fixed_number_of_times_not_once_per_step(monkeypatch):
    """What leaves the device leaves once per rollout (on a GPU each read of a tensor's value waits for
    the device): 8 and 64 steps read the same number of values. torch's own argument checks of the
    action distribution are off here (``Distribution.set_default_validate_args(False)``, docs/torch-ppo.md)."""
    monkeypatch.setattr(th.distributions.Distribution, "_validate_args", False)
    counts = {}
    for name in ("__bool__", "item", "tolist", "__int__", "__float__", "numpy", "cpu", "__len__"):
        original = getattr(th.Tensor, name)

        def counted(self, *args, _name=name, _original=original, **kwargs):
            counts[_name] = counts.get(_name, 0) + 1
            return _original(self, *args, **kwargs)
        monkeypatch.setattr(th.Tensor, name, counted)
    reads = []
    for n_steps in (8, 64):
        model = TorchPPO("SNNPolicy", _TensorTimeLimit(3), PPOConfig(n_steps=n_steps, batch_size=24), SMALL,
                         outcome_keys=("is_success",))
        model.collect_rollout()
        counts.clear()
        model.collect_rollout()
        reads.append(dict(counts))
        assert len(model.episode_returns) == 3 * 2 * n_steps // 4
    assert reads[0] == reads[1]


def test_bad_input_is_named():
    env = _pendulum(2)
    with pytest.raises(ValueError, match="policy must be one of"):
        TorchPPO("LSTMPolicy", env)
    with pytest.raises(ValueError, match="n_steps must be an integer >= 1"):
        PPOConfig(n_steps=0)
    with pytest.raises(ValueError, match="gamma must lie in"):
        PPOConfig(gamma=1.5)
    with pytest.raises(ValueError, match=r"PPO keys \['use_sde'\] are not supported"):
        PPOConfig.from_sb3({"use_sde": True, "n_steps": 8})
    config, policy_kwargs = PPOConfig.from_sb3({"n_steps": 8, "policy_kwargs": {"hidden_sizes": [16]}})
    assert config.n_steps == 8 and policy_kwargs == {"hidden_sizes": [16]}
    with pytest.raises(ValueError, match="autoreset in the same step"):
        TorchVectorAdapter(gym.make_vec("Pendulum-v1", num_envs=2, vectorization_mode="sync"))
    with pytest.raises(ValueError, match="total_timesteps must be an integer >= 1"):
        TorchPPO("SNNPolicy", env, PPOConfig(n_steps=8, batch_size=8), SMALL).learn(0)


@pytest.mark.slow   # 25 s on 2 cores: two runs of the script in subprocesses (TorchPPO itself is tested above)
def test_train_torch_script_trains_saves_sb3_files_and_resumes(tmp_path):
    """examples/train_torch.py: a tiny run writes SB3 files evaluate.py reads, and --resume continues it."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    out = tmp_path / "run"
    base = [sys.executable, str(root / "examples" / "train_torch.py"), "--n-envs", "2", "--demo-episodes", "1",
            "--demo-epochs", "1", "--checkpoint-every", "256", "--hyperparams", str(_tiny_hyperparams(tmp_path)),
            "--out", str(out)]
    first = subprocess.run([*base, "--total-timesteps", "256"], capture_output=True, text=True, timeout=600, cwd=root)
    assert first.returncode == 0, first.stderr
    assert json.loads((out / "summary.json").read_text())["env_steps"] == 256
    resumed = subprocess.run([*base, "--total-timesteps", "512", "--resume"], capture_output=True, text=True,
                             timeout=600, cwd=root)
    assert resumed.returncode == 0, resumed.stderr
    assert "resuming at 256 steps, stage 1" in resumed.stdout
    assert json.loads((out / "summary.json").read_text())["env_steps"] == 512
    model = PPO.load(out / "final_model.zip", device="cpu")
    assert model.num_timesteps == 512 and type(model.policy).__name__ == "SNNPolicy"
    bad = subprocess.run([*base[:2], "--resume", "--out", str(tmp_path / "none")], capture_output=True, text=True,
                         timeout=120, cwd=root)
    assert bad.returncode == 2 and "--resume: no checkpoint in" in bad.stderr
