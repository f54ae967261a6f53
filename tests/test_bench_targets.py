"""benchmarks/bench_targets.py measures each env against the replay of its own physics: the replay
must step exactly the states the env stepped, or its ratios would compare different work."""

import importlib.util
import sys
from pathlib import Path

import gymnasium as gym

from gym_spacearm.vector import SpaceArmGraspVectorEnv

PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_targets.py"


def _bench():
    spec = importlib.util.spec_from_file_location("bench_targets", PATH)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module        # its dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def test_the_single_envs_replay_ends_in_the_envs_own_state():
    pair = _bench().single_pair(gym.make("SpaceArmGrasp-v1"), steps=40, segment=15, seed=0)
    assert pair.steps == 40 and pair.exact
    assert pair.env_s > 0 and pair.physics_s > 0


def test_the_vector_envs_replay_steps_the_same_states():
    pair = _bench().vector_pair(SpaceArmGraspVectorEnv(3, num_threads=1), batches=12, seed=0)
    assert pair.steps == 36 and pair.exact


def test_a_replay_through_other_controls_is_not_called_exact():
    env = gym.make("SpaceArmGrasp-v1")
    step = env.step

    def step_then_change_the_control(action):
        out = step(action)
        env.unwrapped.data.ctrl[0] += 0.05      # what the replay records is not what the physics ran
        return out

    env.step = step_then_change_the_control
    assert not _bench().single_pair(env, steps=10, segment=10, seed=0).exact
