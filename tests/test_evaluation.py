"""Which episodes an evaluation counts, and the deterministic trials run at once."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecNormalize

import sb3_snn  # noqa: F401
from spacearm_lab import evaluate
from spacearm_lab.evaluation import episode_quotas, evaluate_success


class ScheduledEpisodes(VecEnv):
    """Envs whose episodes last a fixed number of steps each and end lifted or not: env ``i``'s
    episodes take ``lengths[i]`` steps and lift when ``lifts[i]``."""

    def __init__(self, lengths: list[int], lifts: list[bool]) -> None:
        space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        super().__init__(len(lengths), space, space)
        self.lengths, self.lifts = np.array(lengths), lifts
        self.t = np.zeros(len(lengths), dtype=int)

    def reset(self):
        self.t[:] = 0
        return np.zeros((self.num_envs, 1), np.float32)

    def step_async(self, actions) -> None:
        pass

    def step_wait(self):
        self.t += 1
        dones = self.t >= self.lengths
        infos = [{"lifted": bool(self.lifts[i] and dones[i]), "approached": True, "grasped": self.lifts[i]}
                 for i in range(self.num_envs)]
        self.t[dones] = 0
        return np.zeros((self.num_envs, 1), np.float32), np.ones(self.num_envs), dones, infos

    def close(self) -> None:
        pass

    def get_attr(self, attr_name, indices=None):
        raise AttributeError(attr_name)

    def set_attr(self, attr_name, value, indices=None) -> None:
        raise AttributeError(attr_name)

    def env_method(self, method_name, *args, indices=None, **kwargs):
        raise AttributeError(method_name)

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * self.num_envs


def test_episode_quotas_share_the_episodes_as_equally_as_they_can():
    assert episode_quotas(100, 8).tolist() == [13, 13, 13, 13, 12, 12, 12, 12]
    assert episode_quotas(10, 10).tolist() == [1] * 10
    assert episode_quotas(3, 5).tolist() == [1, 1, 1, 0, 0]


def test_each_env_counts_its_own_first_episodes_however_short_another_envs_are():
    """Env 0's episodes end early without a lift; envs 1 and 2 lift after 5 steps. Counting the first
    three to finish would take env 0's first two and miss a lift (1 of 3); each env's first episode
    is 2 of 3."""
    report = evaluate_success(lambda obs: np.zeros((3, 1)), ScheduledEpisodes([2, 5, 5], [False, True, True]), 3)
    assert report.episodes == 3 and report.counts["lifted"] == 2 and report.counts["approached"] == 3
    assert sorted(o.env for o in report.outcomes) == [0, 1, 2] and report.returns == [2.0, 5.0, 5.0]
    assert report.of_envs(range(1, 3)).counts["lifted"] == 2 and report.of_envs(range(1)).episodes == 1


def test_deterministic_trials_at_once_give_each_trials_own_episodes(tmp_path):
    """evaluate.py steps every trial's envs in one vector env: trial k's rows are those of its envs
    run alone (seeded from args.seed + k * n_envs). The policy acts on a batch of all the trials'
    observations, so its actions may differ from a trial's own batch in the last bits where the
    matrix library blocks a batch by its size: the flags agree, the returns to 1e-6."""
    import pytest

    venv = VecNormalize(DummyVecEnv([lambda: gym.make("SpaceArmGrasp-v1", obs_mode="unimodal")]))
    model = PPO("ANNPolicy", venv, n_steps=64, batch_size=32, policy_kwargs={"hidden_sizes": [16]}, seed=0,
                device="cpu")
    venv.save(str(tmp_path / "stats.pkl"))
    args = evaluate.EvalArgs(model=tmp_path / "model.zip", vecnormalize=tmp_path / "stats.pkl", trials=2, n_envs=2,
                             condition="fast_drift", quiet=True)
    rows, forces, _ = evaluate.run_trials(model, "unimodal", args, {})
    alone = []
    for k in range(args.trials):
        trial_venv = evaluate.make_venv("unimodal", args.n_envs, args.seed + k * args.n_envs, args.vecnormalize,
                                        **evaluate.CONDITIONS["fast_drift"].env_kwargs())
        report = evaluate_success(lambda obs: model.predict(obs, deterministic=True)[0], trial_venv, args.n_envs)
        alone.append({"trial": k + 1, **report.as_dict()})
    assert len(rows) == len(alone) == 2 and len(forces) == 4
    for row, own in zip(rows, alone, strict=True):
        assert row == pytest.approx(own, rel=1e-6, abs=1e-9)
        assert {k: v for k, v in row.items() if k.endswith("_rate") or k in ("trial", "episodes")} == \
            {k: v for k, v in own.items() if k.endswith("_rate") or k in ("trial", "episodes")}
