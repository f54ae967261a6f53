"""Reward terms as records: a user's term is paid, reported and weighted per stage like the built-in ones."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest

from gym_spacearm import DEFAULT_REWARD_TERMS, DEFAULT_STAGES, REWARD_TERMS, RewardTerm


def cube_speed(context, scale=1.0):
    """Minus the cube's speed (m/s), per world."""
    return -scale * np.linalg.norm(context.frame["obj_linvel"], axis=-1)


def one_number(context):
    """A term of the wrong shape: one number for every world."""
    return np.float64(1.0)


TERMS = (*DEFAULT_REWARD_TERMS, RewardTerm("cube_speed", cube_speed, {"scale": 2.0}))
STAGES = tuple(stage.with_weights(cube_speed=w) for stage, w in zip(DEFAULT_STAGES, (0.0, 0.5, 1.0), strict=True))


def test_the_default_terms_are_the_documented_ones():
    assert tuple(t.name for t in DEFAULT_REWARD_TERMS) == REWARD_TERMS
    assert len(REWARD_TERMS) == 10 and all(t.description for t in DEFAULT_REWARD_TERMS)


@pytest.mark.parametrize("stage", [1, 2, 3])
def test_a_users_term_is_paid_reported_and_weighted_per_stage(stage):
    env = gym.make("SpaceArmGrasp-v1", reward_terms=TERMS, stages=STAGES, stage=stage, variant="drifting")
    env.reset(seed=4)
    weight = STAGES[stage - 1].weight("cube_speed")
    for _ in range(5):
        _, reward, _, _, info = env.step(env.action_space.sample())
        speed = float(np.linalg.norm(env.unwrapped.last_frame["obj_linvel"]))
        assert info["raw_cube_speed"] == pytest.approx(-2.0 * speed) and speed > 0   # the drifting cube moves
        assert info["reward_cube_speed"] == pytest.approx(weight * info["raw_cube_speed"])
        assert reward == pytest.approx(sum(info[f"reward_{t.name}"] for t in TERMS))
    env.close()


def test_a_users_term_in_the_vector_env_equals_the_single_env():
    single = gym.make("SpaceArmGrasp-v1", reward_terms=TERMS, stages=STAGES, variant="drifting")
    vector = gym.make_vec("SpaceArmGrasp-v1", num_envs=2, reward_terms=TERMS, stages=STAGES, variant="drifting")
    single.reset(seed=7)
    vector.reset(seed=7)
    actions = np.random.default_rng(0).uniform(-1, 1, (5, 2, 7)).astype(np.float32)
    for a in actions:
        _, reward, _, _, info = single.step(a[0])
        _, rewards, _, _, infos = vector.step(a)
        assert infos["raw_cube_speed"][0] == info["raw_cube_speed"] and rewards[0] == reward
    single.close()
    vector.close()


def test_an_env_with_a_users_term_pickles():
    env = gym.make("SpaceArmGrasp-v1", reward_terms=TERMS, stages=STAGES).unwrapped
    copy = pickle.loads(pickle.dumps(env))
    assert [t.name for t in copy.reward_terms] == [t.name for t in TERMS]
    assert copy.reward_terms[-1].params == {"scale": 2.0}
    env.close()
    copy.close()


@pytest.mark.parametrize("kwargs, message", [
    ({"stages": STAGES}, r"stages\[1\] \('skill_learning'\) weighs reward terms \['cube_speed'\] that are not among "
                         r"reward_terms"),
    ({"reward_terms": (*TERMS, TERMS[-1])}, r"distinct names, got \['cube_speed'\] more than once"),
    ({"reward_terms": ()}, "reward_terms must be a non-empty sequence of RewardTerm"),
    ({"reward_terms": "geo"}, "reward_terms must be a sequence of RewardTerm"),
])
def test_bad_reward_terms_are_refused_by_name(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gym.make("SpaceArmGrasp-v1", **kwargs)


def test_a_term_of_the_wrong_shape_is_named():
    env = gym.make("SpaceArmGrasp-v1", reward_terms=(*DEFAULT_REWARD_TERMS, RewardTerm("bonus", one_number)))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"reward term 'bonus' must return one value per world, shape \(1,\)"):
        env.step(env.action_space.sample())
    env.close()


@pytest.mark.parametrize("kwargs, message", [
    ({"name": "cube speed", "func": cube_speed}, "RewardTerm.name must be an identifier"),
    ({"name": "x", "func": 1.0}, "RewardTerm.func of 'x' must be callable"),
    ({"name": "x", "func": cube_speed, "params": [1.0]}, "RewardTerm.params of 'x' must be a mapping"),
])
def test_a_bad_term_record_is_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        RewardTerm(**kwargs)


def test_stage_weights_must_be_finite_numbers():
    with pytest.raises(ValueError, match="reward_weights must map term names to finite numbers"):
        DEFAULT_STAGES[0].with_weights(geo=float("nan"))
