"""``CurriculumCallback``: the dual-channel three-stage curriculum, driven from an SB3 run.

The rule of when to advance is :class:`gym_spacearm.curriculum.CurriculumSchedule` (pure data and a
pure function); this callback only feeds it the finished episodes' ``info["is_success"]`` and switches
the environments with ``training_env.env_method("set_stage", k)``, which reaches through wrappers,
``DummyVecEnv``, ``SubprocVecEnv`` and ``VecNormalize``. A new stage takes effect at each env's next
reset; episodes still running in the old stage do not count towards the new one.

The curriculum's state is kept on the model (``model.curriculum_state``), so ``model.save()`` stores
it and a run resumed from the checkpoint continues in the stage it reached.
"""

from __future__ import annotations

from collections import defaultdict, deque
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from gym_spacearm.curriculum import CurriculumSchedule

#: Name of the model attribute that carries the curriculum's state through save and load.
STATE_ATTRIBUTE = "curriculum_state"


class CurriculumCallback(BaseCallback):
    """Advance the curriculum stage from the rolling success rate, or on a timestep schedule.

    Logs at each rollout end: ``curriculum/stage``, ``curriculum/success_rate`` (over the window, in
    the current stage) and ``reward/<term>``, the mean per-episode sum of each weighted reward term
    of the episodes finished during the rollout (from ``info["reward_<term>"]``).

    :param schedule: when to advance; the default advances at success rates 0.8 and 0.6.
    :param start_stage: the stage of a fresh run (a resumed run uses the saved one).
    :param verbose: 1 prints each stage change.
    """

    def __init__(self, schedule: CurriculumSchedule | None = None, start_stage: int = 1,
                 verbose: int = 0) -> None:
        super().__init__(verbose)
        self.schedule = schedule or CurriculumSchedule()
        if not 1 <= start_stage <= self.schedule.n_stages:
            raise ValueError(f"start_stage must be one of {list(range(1, self.schedule.n_stages + 1))}, "
                             f"got {start_stage}")
        self.start_stage = start_stage
        self.stage = start_stage
        self.stage_start_timestep = 0
        self.successes: deque[bool] = deque(maxlen=self.schedule.window)
        #: ``(num_timesteps, stage)`` at the start of the run and at every change.
        self.history: list[tuple[int, int]] = []
        self._episode_terms: list[dict[str, float]] = []
        self._finished_terms: dict[str, list[float]] = defaultdict(list)

    # ------------------------------------------------------------------ state
    def _save_state(self) -> None:
        setattr(self.model, STATE_ATTRIBUTE, {
            "stage": self.stage, "stage_start_timestep": self.stage_start_timestep,
            "history": list(self.history), "successes": list(self.successes),
        })

    def _on_training_start(self) -> None:
        saved = getattr(self.model, STATE_ATTRIBUTE, None)
        if saved:
            self.stage = int(saved["stage"])
            self.stage_start_timestep = int(saved["stage_start_timestep"])
            self.history = [tuple(h) for h in saved["history"]]
            self.successes.extend(bool(s) for s in saved["successes"])
        else:
            self.stage, self.stage_start_timestep = self.start_stage, self.num_timesteps
            self.history = [(self.num_timesteps, self.stage)]
        self._episode_terms = [defaultdict(float) for _ in range(self.training_env.num_envs)]
        self._switch_envs(self.stage)
        # The envs were reset by learn() before this callback ran: restart their episodes so the
        # first rollout already runs in this stage.
        current = self.training_env.get_attr("stage")
        if any(int(s) != self.stage for s in current):
            self.model._last_obs = self.training_env.reset()
            self.model._last_episode_starts = np.ones(self.training_env.num_envs, dtype=bool)
        self._save_state()

    def _switch_envs(self, stage: int) -> None:
        self.training_env.env_method("set_stage", stage)

    # ------------------------------------------------------------------ per step
    def _on_step(self) -> bool:
        infos: list[dict[str, Any]] = self.locals["infos"]
        dones = self.locals["dones"]
        for i, (info, done) in enumerate(zip(infos, dones)):
            terms = self._episode_terms[i]
            for key, value in info.items():
                if key.startswith("reward_"):
                    terms[key[len("reward_"):]] += float(value)
            if done:
                if int(info.get("stage", -1)) == self.stage and "is_success" in info:
                    self.successes.append(bool(info["is_success"]))
                for term, total in terms.items():
                    self._finished_terms[term].append(total)
                self._episode_terms[i] = defaultdict(float)
        new = self.schedule.next_stage(self.stage, self.successes,
                                       self.num_timesteps - self.stage_start_timestep, self.num_timesteps)
        if new != self.stage:
            self._advance(new)
        return True

    def _advance(self, stage: int) -> None:
        if self.verbose:
            rate = float(np.mean(self.successes)) if self.successes else float("nan")
            print(f"curriculum: stage {self.stage} -> {stage} at {self.num_timesteps} steps "
                  f"(success rate {rate:.2f})")
        self.stage = stage
        self.stage_start_timestep = self.num_timesteps
        self.successes.clear()
        self.history.append((self.num_timesteps, stage))
        self._switch_envs(stage)
        self._save_state()

    def _on_rollout_end(self) -> None:
        self.logger.record("curriculum/stage", self.stage)
        if self.successes:
            self.logger.record("curriculum/success_rate", float(np.mean(self.successes)))
        for term, totals in self._finished_terms.items():
            self.logger.record(f"reward/{term}", float(np.mean(totals)))
        self._finished_terms.clear()
        self._save_state()
