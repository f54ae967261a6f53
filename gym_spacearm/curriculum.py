"""The dual-channel, three-stage curriculum as data: per stage, a reward weight set and a success key.

Stage 1 (exploration-oriented) pays ``geo``, ``sym`` and ``hover``; stage 2 (skill learning) adds
``t_g``; stage 3 (task execution) adds ``p_l``. Each stage's success criterion is one of the flags the
environment computes every step: ``approached`` (geometric), ``grasped`` (tactile) and ``lifted``.

The weights multiply the raw terms of :mod:`gym_spacearm.rewards` (whose own alpha/lambda/gamma/delta
parameters live in :class:`~gym_spacearm.rewards.RewardConfig`), so ``info["reward_<term>"] =
weight * info["raw_<term>"]`` and the step reward is their sum.

*When* to advance is the trainer's business, not the environment's: the schedule (thresholds,
window, floor) is :class:`sb3_snn.curriculum.CurriculumSchedule`, given as data in
``spacearm_lab/hyperparams.yml``. The environment's side of the protocol is ``set_stage(k)`` (from the
next reset) and ``info["is_success"]`` (the current stage's criterion, latched over the episode).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

#: Every reward term the environment reports, in the order of ``info["reward_<term>"]``.
REWARD_TERMS: tuple[str, ...] = (
    "geo",          # eq. (2) geometric proximity
    "sym",          # eq. (3) pose and symmetry regularisation
    "hover",        # eq. (4) failure-aversion (hover) penalty
    "t_g",          # eq. (5) tactile-grasp consistency
    "p_l",          # eq. (6) pose-lift guidance
    "success",      # 1 on every step the current stage's success criterion holds
    "action_rate",  # -mean squared change of the action
    "collision",    # -1 on every step an arm link touches the cabin (wall, locker)
    "contact_force",  # -(F - F_safe) / F_safe, clipped to [-1, 0]: pad forces above safe_pad_force
    "workspace",    # -1 on the step the object leaves the workspace (the episode then ends)
)

#: The success flags, by the stage (1-3) whose criterion each is.
SUCCESS_KEYS: tuple[str, ...] = ("approached", "grasped", "lifted")


def _frozen(weights: dict[str, float]) -> Mapping[str, float]:
    unknown = set(weights) - set(REWARD_TERMS)
    if unknown:
        raise ValueError(f"unknown reward terms {sorted(unknown)}; allowed: {list(REWARD_TERMS)}")
    return MappingProxyType({term: float(weights.get(term, 0.0)) for term in REWARD_TERMS})


@dataclass(frozen=True)
class Stage:
    """One curriculum stage.

    :param name: a human-readable name.
    :param success_key: the flag (``approached``, ``grasped`` or ``lifted``) that is this stage's
        ``info["is_success"]``.
    :param reward_weights: weight per reward term (missing terms weigh 0).
    """

    name: str
    success_key: str
    reward_weights: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.success_key not in SUCCESS_KEYS:
            raise ValueError(f"success_key must be one of {list(SUCCESS_KEYS)}, got {self.success_key!r}")
        object.__setattr__(self, "reward_weights", _frozen(dict(self.reward_weights)))

    def __reduce__(self):
        # The read-only weight mapping cannot be pickled or deep-copied (gymnasium.make copies its
        # kwargs, SubprocVecEnv pickles them): rebuild the stage from a plain dict instead.
        return (Stage, (self.name, self.success_key, dict(self.reward_weights)))


# Penalties and the success bonus weigh the same in every stage.
_COMMON = {"success": 1.0, "action_rate": 0.05, "collision": 0.5, "contact_force": 1.0, "workspace": 10.0}
_EXPLORE = {"geo": 1.0, "sym": 1.0, "hover": 0.25}

#: The paper's three stages. Index ``k - 1`` holds stage ``k``.
DEFAULT_STAGES: tuple[Stage, ...] = (
    Stage("exploration", "approached", {**_EXPLORE, **_COMMON}),
    Stage("skill_learning", "grasped", {**_EXPLORE, "t_g": 1.0, **_COMMON}),
    Stage("task_execution", "lifted", {**_EXPLORE, "t_g": 1.0, "p_l": 1.0, **_COMMON}),
)

#: The stage an environment starts in when none is given: the full task.
DEFAULT_STAGE = 3


def check_stage(stage: int, stages: tuple[Stage, ...] = DEFAULT_STAGES) -> int:
    """Return ``stage`` as an int if it numbers one of ``stages`` (1-based), else raise ``ValueError``."""
    allowed = list(range(1, len(stages) + 1))
    if isinstance(stage, bool) or not hasattr(stage, "__index__") or int(stage) not in allowed:
        raise ValueError(f"stage must be one of {allowed}, got {stage!r}")
    return int(stage)
