"""A curriculum schedule for any environment: when to move from one stage to the next, as data.

The protocol between an environment and :class:`sb3_snn.callbacks.CurriculumCallback`, in the
spirit of SB3's own ``info["is_success"]`` convention:

* the environment has a method ``set_stage(k)`` (``k = 1 .. n_stages``), reached through
  ``VecEnv.env_method`` (so through wrappers, ``DummyVecEnv``, ``SubprocVecEnv``, ``VecNormalize``),
  that takes effect at its next reset;
* each step's ``info["is_success"]`` says whether the episode has met the *current stage's*
  success criterion (the value at the episode's end is what counts).

:class:`CurriculumSchedule` is the rule, a pure function of the recent successes and step counts;
:class:`CurriculumTracker` is a run's state under it; the callback feeds it and switches the
environments. ``gym_spacearm`` (SpaceArmGrasp-v1) follows
the protocol with its three stages; any other environment that does can use the callback.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any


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


class CurriculumTracker:
    """The curriculum's state during a run: the stage, when it began, the recent successes in it and
    every change, advanced by a :class:`CurriculumSchedule`. One piece for every trainer (the SB3
    callback :class:`sb3_snn.callbacks.CurriculumCallback` and :class:`sb3_snn.torch_ppo.TorchPPO`).

    :param schedule: when to advance
    :param start_stage: the stage of a fresh run
    :param num_timesteps: the run's env steps at the start
    """

    def __init__(self, schedule: CurriculumSchedule, start_stage: int = 1, num_timesteps: int = 0) -> None:
        if not 1 <= start_stage <= schedule.n_stages:
            raise ValueError(f"start_stage must be one of {list(range(1, schedule.n_stages + 1))}, got {start_stage}")
        self.schedule = schedule
        self.stage = start_stage
        #: The run's env steps when the current stage began.
        self.stage_start = num_timesteps
        #: Success flags of the most recent finished episodes that ran in the current stage.
        self.successes: deque[bool] = deque(maxlen=schedule.window)
        #: ``(num_timesteps, stage)`` at the start of the run and at every change.
        self.history: list[tuple[int, int]] = [(num_timesteps, start_stage)]
        #: The success rate with which the last stage was left (``nan`` before any change).
        self.rate_at_change = float("nan")

    def record(self, success: bool, episode_stage: int | None = None) -> None:
        """One finished episode's success; it counts only if it ran in the current stage
        (``episode_stage``, when known: episodes begun before a change do not count for the new stage)."""
        if episode_stage is None or int(episode_stage) == self.stage:
            self.successes.append(bool(success))

    @property
    def success_rate(self) -> float:
        """The success rate over the window so far (``nan`` before any episode of this stage)."""
        return sum(self.successes) / len(self.successes) if self.successes else float("nan")

    def update(self, num_timesteps: int) -> int | None:
        """Apply the schedule at ``num_timesteps``; the new stage if it changed, else ``None``."""
        new = self.schedule.next_stage(self.stage, self.successes, num_timesteps - self.stage_start, num_timesteps)
        if new == self.stage:
            return None
        self.rate_at_change = self.success_rate
        self.stage, self.stage_start = new, num_timesteps
        self.successes.clear()
        self.history.append((num_timesteps, new))
        return new

    def state_dict(self) -> dict[str, Any]:
        """The state a resumed run continues from (plain values: JSON- and pickle-safe)."""
        return {"stage": self.stage, "stage_start_timestep": self.stage_start,
                "history": [list(h) for h in self.history], "successes": list(self.successes)}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Continue from :meth:`state_dict`'s output."""
        self.stage = int(state["stage"])
        self.stage_start = int(state["stage_start_timestep"])
        self.history = [(int(t), int(s)) for t, s in state["history"]]
        self.successes.clear()
        self.successes.extend(bool(s) for s in state["successes"])
