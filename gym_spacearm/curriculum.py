"""The dual-channel, three-stage curriculum as data: per stage, a reward weight set and a success key.

Stage 1 (exploration-oriented) pays ``geo``, ``sym`` and ``hover``; stage 2 (skill learning) adds
``t_g``; stage 3 (task execution) adds ``p_l``. Each stage's success criterion is one of the flags the
environment computes every step: ``approached`` (geometric), ``grasped`` (tactile) and ``lifted``.

The weights multiply the raw terms (:class:`gym_spacearm.rewards.RewardTerm`, whose own parameters
live in :class:`~gym_spacearm.rewards.RewardConfig`), so ``info["reward_<term>"] = weight *
info["raw_<term>"]`` and the step reward is their sum. A stage may weigh terms a user adds
(``reward_terms=``): a weight is a term's name and a number.

*When* to advance is the trainer's business, not the environment's: the schedule (thresholds,
window, floor) is :class:`sb3_snn.curriculum.CurriculumSchedule`, given as data in
``spacearm_lab/hyperparams.yml``. The environment's side of the protocol is ``set_stage(k)`` (from the
next reset) and ``info["is_success"]`` (the current stage's criterion, latched over the episode).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from numbers import Real
from types import MappingProxyType
from typing import Mapping

from gym_spacearm.rewards import REWARD_TERMS

#: The success flags, by the stage (1-3) whose criterion each is.
SUCCESS_KEYS: tuple[str, ...] = ("approached", "grasped", "lifted")


def _frozen(weights: dict[str, float]) -> Mapping[str, float]:
    """Every default term's weight (0 where not given) and the other terms' as given, read-only."""
    bad = {k: v for k, v in weights.items() if not isinstance(k, str) or isinstance(v, bool)
           or not isinstance(v, Real) or not math.isfinite(v)}
    if bad:
        raise ValueError(f"reward_weights must map term names to finite numbers, got {bad}")
    full = {term: float(weights.get(term, 0.0)) for term in REWARD_TERMS}
    full.update({term: float(w) for term, w in weights.items() if term not in full})
    return MappingProxyType(full)


@dataclass(frozen=True)
class Stage:
    """One curriculum stage.

    :param name: a human-readable name.
    :param success_key: the flag (``approached``, ``grasped`` or ``lifted``) that is this stage's
        ``info["is_success"]``.
    :param reward_weights: weight per reward term, by the term's name (missing terms weigh 0). A name
        that is none of the environment's terms (:data:`gym_spacearm.rewards.DEFAULT_REWARD_TERMS`,
        or its ``reward_terms=``) is refused when the environment is made.
    """

    name: str
    success_key: str
    reward_weights: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.success_key not in SUCCESS_KEYS:
            raise ValueError(f"success_key must be one of {list(SUCCESS_KEYS)}, got {self.success_key!r}")
        object.__setattr__(self, "reward_weights", _frozen(dict(self.reward_weights)))

    def weight(self, term: str) -> float:
        """The weight of the term named ``term`` in this stage (0 where the stage does not name it)."""
        return self.reward_weights.get(term, 0.0)

    def with_weights(self, **weights: float) -> Stage:
        """This stage with the given terms' weights set (added or changed), e.g.
        ``stage.with_weights(cube_speed=0.2)``."""
        return Stage(self.name, self.success_key, {**self.reward_weights, **weights})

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


def check_stages(stages: object) -> tuple[Stage, ...]:
    """``stages`` as a tuple if it is a non-empty sequence of :class:`Stage`, else ``ValueError``."""
    checked = tuple(stages) if isinstance(stages, (list, tuple)) else ()
    if not checked or not all(isinstance(st, Stage) for st in checked):
        raise ValueError(f"stages must be a non-empty sequence of gym_spacearm.curriculum.Stage, got {stages!r}")
    return checked


def check_stage(stage: int, stages: tuple[Stage, ...] = DEFAULT_STAGES) -> int:
    """Return ``stage`` as an int if it numbers one of ``stages`` (1-based), else raise ``ValueError``."""
    allowed = list(range(1, len(stages) + 1))
    if isinstance(stage, bool) or not hasattr(stage, "__index__") or int(stage) not in allowed:
        raise ValueError(f"stage must be one of {allowed}, got {stage!r}")
    return int(stage)
