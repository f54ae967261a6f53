"""The curriculum: the pure schedule, and the SB3 callback in real (small) training runs."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

from gym_spacearm.rewards import RewardConfig
from sb3_snn.callbacks import CurriculumCallback
from sb3_snn.curriculum import CurriculumSchedule

# ---------------------------------------------------------------- the pure rule


def test_schedule_advances_on_success_rate_after_min_steps():
    s = CurriculumSchedule(success_thresholds=(0.75, 0.5), window=4, min_steps=100)
    assert s.next_stage(1, [True] * 4, steps_in_stage=99, num_timesteps=1000) == 1      # too early
    assert s.next_stage(1, [True] * 3, steps_in_stage=500, num_timesteps=1000) == 1     # window not full
    assert s.next_stage(1, [True, True, False, True], 100, 1000) == 2                    # 0.75 >= 0.75
    assert s.next_stage(1, [True, False, False, True], 100, 1000) == 1                   # 0.5 < 0.75
    assert s.next_stage(2, [True, False, False, True], 100, 1000) == 3                   # 0.5 >= 0.5
    assert s.next_stage(3, [True] * 4, 10**6, 10**6) == 3                                # last stage
    # Only the last `window` episodes count.
    assert s.next_stage(1, [False] * 10 + [True] * 4, 100, 1000) == 2


def test_timestep_schedule_overrides_success():
    s = CurriculumSchedule(timestep_schedule=(1000, 5000))
    assert s.next_stage(1, [], 0, 999) == 1
    assert s.next_stage(1, [], 0, 1000) == 2
    assert s.next_stage(1, [], 0, 6000) == 3
    assert s.next_stage(2, [False] * 200, 0, 4000) == 2


@pytest.mark.parametrize("kwargs,argument", [
    ({"success_thresholds": (0.5,)}, "success_thresholds"),
    ({"success_thresholds": (1.5, 0.5)}, "success_thresholds"),
    ({"window": 0}, "window"),
    ({"min_steps": -1}, "min_steps"),
    ({"timestep_schedule": (5000, 1000)}, "timestep_schedule"),
])
def test_schedule_rejects_bad_arguments(kwargs, argument):
    with pytest.raises(ValueError, match=argument):
        CurriculumSchedule(**kwargs)


def test_callback_rejects_bad_start_stage():
    with pytest.raises(ValueError, match=r"start_stage must be one of \[1, 2, 3\]"):
        CurriculumCallback(start_stage=4)


# ---------------------------------------------------------------- real SB3 runs

EPISODE = 16
# An approach radius that every start satisfies: stage-1 success fires in every episode.
EASY_APPROACH = RewardConfig(approach_distance=5.0)


def _make_env():
    return gym.make("SpaceArmGrasp-v1", stage=3, reward_config=EASY_APPROACH, max_episode_steps=EPISODE)


def _ppo(venv, tmp_path: Path) -> PPO:
    return PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0,
               policy_kwargs={"net_arch": [16]}, tensorboard_log=str(tmp_path / "tb"), device="cpu")


def test_curriculum_advances_in_a_real_run_not_before_min_steps(tmp_path):
    venv = DummyVecEnv([_make_env, _make_env])
    model = _ppo(venv, tmp_path)
    callback = CurriculumCallback(CurriculumSchedule(window=4, min_steps=384))
    model.learn(1024, callback=callback)
    assert callback.history[0] == (0, 1)
    assert [stage for _, stage in callback.history] == [1, 2]          # grasped never fires
    assert callback.history[1][0] >= 384
    assert callback.stage == 2 and venv.get_attr("stage") == [2, 2]
    assert model.curriculum_state["stage"] == 2


def test_curriculum_through_subproc_and_vecnormalize(tmp_path):
    venv = VecNormalize(SubprocVecEnv([_make_env, _make_env]))
    try:
        model = _ppo(venv, tmp_path)
        callback = CurriculumCallback(CurriculumSchedule(window=2, min_steps=0))
        model.learn(256, callback=callback)
        assert callback.stage == 2
        venv.reset()
        assert venv.get_attr("stage") == [2, 2]
    finally:
        venv.close()


def test_stage_survives_save_and_load(tmp_path):
    venv = DummyVecEnv([_make_env, _make_env])
    model = _ppo(venv, tmp_path)
    first = CurriculumCallback(CurriculumSchedule(window=2, min_steps=0))
    model.learn(256, callback=first)
    assert first.stage == 2
    model.save(tmp_path / "checkpoint")

    fresh = DummyVecEnv([_make_env, _make_env])
    resumed = PPO.load(tmp_path / "checkpoint", env=fresh, device="cpu")
    second = CurriculumCallback(CurriculumSchedule(window=2, min_steps=0))
    resumed.learn(128, callback=second, reset_num_timesteps=False)
    assert second.history[0] == (0, 1) and second.history[1][1] == 2     # the saved history
    assert second.stage == 2 and fresh.get_attr("stage") == [2, 2]
    assert resumed.num_timesteps > model.num_timesteps


def test_logged_keys_read_back_from_tensorboard(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    venv = DummyVecEnv([_make_env, _make_env])
    model = _ppo(venv, tmp_path)
    model.learn(256, callback=CurriculumCallback(CurriculumSchedule(window=2, min_steps=10**6)),
                tb_log_name="curriculum")
    (run,) = (tmp_path / "tb").iterdir()
    events = EventAccumulator(str(run))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    assert {"curriculum/stage", "curriculum/success_rate", "reward/geo", "reward/sym",
            "reward/hover", "reward/t_g", "reward/p_l"} <= tags
    assert [e.value for e in events.Scalars("curriculum/stage")] == [1.0, 1.0]
    assert events.Scalars("curriculum/success_rate")[-1].value == pytest.approx(1.0)
    # Stage 1 pays no t_g: its logged episode mean is exactly zero.
    assert all(e.value == 0.0 for e in events.Scalars("reward/t_g"))


def test_custom_stages_pass_through_make_and_subprocesses():
    """gymnasium.make deep-copies its kwargs and SubprocVecEnv pickles them: a Stage survives both."""
    import copy
    import pickle

    from gym_spacearm.curriculum import Stage

    stages = (Stage("reach", "approached", {"geo": 2.0}), Stage("hold", "grasped", {"t_g": 1.0, "success": 3.0}))
    assert pickle.loads(pickle.dumps(stages)) == stages and copy.deepcopy(stages) == stages
    env = gym.make("SpaceArmGrasp-v1", stages=stages, stage=2)
    env.reset(seed=0)
    _, reward, *_, info = env.step(env.action_space.sample())
    assert reward == pytest.approx(info["raw_t_g"] + 3.0 * info["raw_success"])
    venv = SubprocVecEnv([lambda: gym.make("SpaceArmGrasp-v1", stages=stages, stage=1)] * 2)
    venv.reset()
    assert venv.get_attr("stages")[0] == stages
    venv.close()
