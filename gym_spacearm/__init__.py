"""gym_spacearm: ``SpaceArmGrasp-v1``, a microgravity approach-grasp-lift task on MuJoCo.

``import gym_spacearm`` registers the environment; ``gymnasium.make("gym_spacearm:SpaceArmGrasp-v1")``
works without the import. ``gymnasium.make_vec("SpaceArmGrasp-v1", num_envs=N)`` gives
:class:`gym_spacearm.vector.SpaceArmGraspVectorEnv` (N worlds, one batched step, numpy); with
``device="cuda"`` (and ``backend="warp"``, the default there) the same class on torch tensors on
the device; pass ``vectorization_mode="sync"`` or ``"async"`` for Gymnasium's own vector envs of
the single env.
"""

from __future__ import annotations

import gymnasium

from gym_spacearm.curriculum import DEFAULT_STAGES, Stage
from gym_spacearm.env import MAX_EPISODE_STEPS, SpaceArmGraspEnv
from gym_spacearm.objects import OBJECT_KINDS, ObjectKind
from gym_spacearm.rewards import DEFAULT_REWARD_TERMS, REWARD_TERMS, RewardConfig, RewardContext, RewardTerm
from gym_spacearm.wrappers import OBS_MODES, FlattenModalities, HoldFeatures, apply_obs_mode

__version__ = "0.7.2"

ENV_ID = "SpaceArmGrasp-v1"


def make_spacearm_env(obs_mode: str = "multimodal", **kwargs) -> gymnasium.Env:
    """Entry point of ``SpaceArmGrasp-v1``: the base env wrapped for ``obs_mode``.

    :param obs_mode: "multimodal" (flat geometry+tactile+semantic), "unimodal" (flat geometry) or
        "dict" (the raw three modalities).
    :param kwargs: passed to :class:`SpaceArmGraspEnv`.
    """
    from gym_spacearm.wrappers import check_obs_mode

    check_obs_mode(obs_mode)
    return apply_obs_mode(SpaceArmGraspEnv(**kwargs), obs_mode)


def make_spacearm_vector_env(num_envs: int, **kwargs) -> gymnasium.vector.VectorEnv:
    """Vector entry point of ``SpaceArmGrasp-v1`` (``gymnasium.make_vec``):
    :class:`~gym_spacearm.vector.SpaceArmGraspVectorEnv`.

    :param kwargs: the vector env's arguments (``obs_mode``, ``backend``, ``device``, ``variant``, ...;
        ``device=None``, the default, for numpy arrays, a torch device for tensors there).
    """
    from gym_spacearm.vector import SpaceArmGraspVectorEnv

    return SpaceArmGraspVectorEnv(num_envs, **kwargs)


if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="gym_spacearm:make_spacearm_env",
                       vector_entry_point="gym_spacearm:make_spacearm_vector_env",
                       max_episode_steps=MAX_EPISODE_STEPS)

__all__ = [
    "DEFAULT_REWARD_TERMS", "DEFAULT_STAGES", "ENV_ID", "FlattenModalities", "HoldFeatures", "MAX_EPISODE_STEPS",
    "OBJECT_KINDS", "OBS_MODES", "ObjectKind", "REWARD_TERMS", "RewardConfig", "RewardContext", "RewardTerm",
    "SpaceArmGraspEnv", "Stage", "apply_obs_mode",
    "make_spacearm_env", "make_spacearm_vector_env",
]
