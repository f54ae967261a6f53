"""The dual-channel, three-stage curriculum as data: per stage, a reward weight set and a success key.

Stage 1 (exploration-oriented) pays ``geo``, ``sym`` and ``hover``; stage 2 (skill learning) adds
``t_g``; stage 3 (task execution) adds ``p_l``. Each stage's success criterion is one of the flags the
environment computes every step: ``approached`` (geometric), ``grasped`` (tactile) and ``lifted``.

The weights multiply the raw terms of :mod:`gym_spacearm.rewards` (whose own alpha/lambda/gamma/delta
parameters live in :class:`~gym_spacearm.rewards.RewardConfig`), so ``info["reward_<term>"] =
weight * info["raw_<term>"]`` and the step reward is their sum.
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


@dataclass(frozen=True)
class CurriculumSchedule:
    """When to advance from one stage to the next: a pure rule, adapted to SB3 by a callback.

    A stage is left when the success rate of its criterion over the last ``window`` finished
    episodes (that ran in that stage) reaches its threshold, and at least ``min_steps`` env steps
    were spent in it. With ``timestep_schedule`` the stages instead start at fixed total timesteps.

    :param success_thresholds: success rate needed to leave stage ``k`` (``k = 1 .. n_stages - 1``).
    :param window: number of finished episodes the success rate is computed over.
    :param min_steps: minimum env steps (summed over envs) spent in a stage before it may end.
    :param timestep_schedule: total timesteps at which stages 2, 3, ... start; overrides the rule.
    :param n_stages: number of stages.
    """

    success_thresholds: tuple[float, ...] = (0.8, 0.6)
    window: int = 100
    min_steps: int = 50_000
    timestep_schedule: tuple[int, ...] | None = None
    n_stages: int = 3

    def __post_init__(self) -> None:
        if self.n_stages < 1:
            raise ValueError(f"n_stages must be >= 1, got {self.n_stages}")
        if len(self.success_thresholds) != self.n_stages - 1:
            raise ValueError(f"success_thresholds needs {self.n_stages - 1} values (one per stage "
                             f"transition), got {self.success_thresholds}")
        if any(not 0.0 <= t <= 1.0 for t in self.success_thresholds):
            raise ValueError(f"success_thresholds must lie in [0, 1], got {self.success_thresholds}")
        if self.window < 1:
            raise ValueError(f"window must be >= 1 episode, got {self.window}")
        if self.min_steps < 0:
            raise ValueError(f"min_steps must be >= 0, got {self.min_steps}")
        if self.timestep_schedule is not None:
            sched = tuple(self.timestep_schedule)
            if len(sched) != self.n_stages - 1 or list(sched) != sorted(sched) or min(sched, default=0) < 0:
                raise ValueError(f"timestep_schedule must be {self.n_stages - 1} increasing timesteps "
                                 f">= 0, got {self.timestep_schedule}")

    def next_stage(self, stage: int, successes: list[bool] | tuple[bool, ...], steps_in_stage: int,
                   num_timesteps: int) -> int:
        """The stage to be in now.

        :param stage: the current stage (1-based).
        :param successes: success flags of the most recent finished episodes of this stage.
        :param steps_in_stage: env steps since the stage started.
        :param num_timesteps: total env steps of the run.
        """
        if stage >= self.n_stages:
            return stage
        if self.timestep_schedule is not None:
            reached = sum(num_timesteps >= t for t in self.timestep_schedule)
            return max(stage, min(1 + reached, self.n_stages))
        recent = list(successes)[-self.window:]
        if steps_in_stage < self.min_steps or len(recent) < self.window:
            return stage
        rate = sum(recent) / len(recent)
        return stage + 1 if rate >= self.success_thresholds[stage - 1] else stage
