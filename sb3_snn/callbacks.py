"""SB3 callbacks: the dual-channel curriculum and the spike-activity / energy instruments.

``CurriculumCallback``: the rule of when to advance is
:class:`sb3_snn.curriculum.CurriculumSchedule` (pure data and a pure function); this callback
only feeds it the finished episodes' ``info["is_success"]`` and switches the environments with
``training_env.env_method("set_stage", k)``, which reaches through wrappers, ``DummyVecEnv``,
``SubprocVecEnv`` and ``VecNormalize``. A new stage takes effect at each env's next reset; episodes
still running in the old stage do not count towards the new one. The curriculum's state is kept on
the model (``model.curriculum_state``), so ``model.save()`` stores it and a run resumed from the
checkpoint continues in the stage it reached.

``EpisodeOutcomeCallback``: the rolling rate of chosen boolean ``info`` flags at episode ends
(SB3's ``rollout/success_rate`` for any keys, whatever the curriculum's stage), for learning curves.

``EnergyCallback``: at each rollout end, the activity measured on that rollout's real observations
and one inference's energy, the executed count (:func:`sb3_snn.energy.snn_breakdown`) first and the
paper's eqs. (7)-(8) beside it, logged to the SB3 logger (so to TensorBoard).
"""

from __future__ import annotations

from collections import defaultdict
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback

from sb3_snn.activity import ActivityRecorder
from sb3_snn.curriculum import CurriculumSchedule, CurriculumTracker
from sb3_snn.energy import FP32, INT8, EnergyCosts, comparison_figures
from sb3_snn.outcomes import OUTCOME_WINDOW, EpisodeFlagLatch, OutcomeWindow
from sb3_snn.policy import ANNPolicy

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
        self.start_stage = start_stage
        #: The run's curriculum state (stage, recent successes, history).
        self.tracker = CurriculumTracker(self.schedule, start_stage)
        self._episode_terms: list[dict[str, float]] = []
        self._finished_terms: dict[str, list[float]] = defaultdict(list)
        #: The ``(reward_<term> key, term)`` pairs of an info dict, by its keys (infos of one env
        #: keep their keys from step to step, so each step looks them up instead of scanning).
        self._reward_keys: dict[tuple[str, ...], list[tuple[str, str]]] = {}

    @property
    def stage(self) -> int:
        """The current stage."""
        return self.tracker.stage

    @property
    def history(self) -> list[tuple[int, int]]:
        """``(num_timesteps, stage)`` at the start of the run and at every change."""
        return self.tracker.history

    # ------------------------------------------------------------------ state
    def _save_state(self) -> None:
        setattr(self.model, STATE_ATTRIBUTE, self.tracker.state_dict())

    def _on_training_start(self) -> None:
        saved = getattr(self.model, STATE_ATTRIBUTE, None)
        self.tracker = CurriculumTracker(self.schedule, self.start_stage, self.num_timesteps)
        if saved:
            self.tracker.load_state_dict(saved)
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
        for i, (info, done) in enumerate(zip(infos, dones, strict=True)):
            terms = self._episode_terms[i]
            keys = tuple(info)
            pairs = self._reward_keys.get(keys)
            if pairs is None:
                pairs = self._reward_keys[keys] = [(k, k[len("reward_"):]) for k in keys if k.startswith("reward_")]
            for key, term in pairs:
                terms[term] += float(info[key])
            if done:
                if "is_success" in info:
                    self.tracker.record(info["is_success"], info.get("stage", -1))
                for term, total in terms.items():
                    self._finished_terms[term].append(total)
                self._episode_terms[i] = defaultdict(float)
        old = self.stage
        if self.tracker.update(self.num_timesteps) is not None:
            if self.verbose:
                print(f"curriculum: stage {old} -> {self.stage} at {self.num_timesteps} steps "
                      f"(success rate {self.tracker.rate_at_change:.2f})")
            self._switch_envs(self.stage)
            self._save_state()
        return True

    def _on_rollout_end(self) -> None:
        self.logger.record("curriculum/stage", self.stage)
        if self.tracker.successes:
            self.logger.record("curriculum/success_rate", self.tracker.success_rate)
        for term, totals in self._finished_terms.items():
            self.logger.record(f"reward/{term}", float(np.mean(totals)))
        self._finished_terms.clear()
        self._save_state()


class EpisodeOutcomeCallback(BaseCallback):
    """Log the rolling rate of boolean ``info`` flags at episode ends: ``<prefix><key>`` per key.

    SB3 logs ``rollout/success_rate`` from ``info["is_success"]``, which under a curriculum means
    the current stage's success; this logs fixed outcomes (for SpaceArmGrasp-v1 ``approached``,
    ``grasped``, ``lifted``) over the last ``window`` finished episodes, so learning curves of
    different runs compare whatever stage each is in. An episode achieved a key when the flag was
    true at any of its steps (:class:`sb3_snn.outcomes.EpisodeFlagLatch`, as an evaluation counts
    it); an episode whose final ``info`` lacks the key does not count for it. Logged at each rollout
    end once an episode has finished.

    :param keys: the ``info`` flags to follow
    :param window: finished episodes in the rolling window (SB3's ``stats_window_size`` is 100)
    :param prefix: logger key prefix
    """

    def __init__(self, keys: tuple[str, ...] | list[str], window: int = OUTCOME_WINDOW, prefix: str = "outcome/",
                 verbose: int = 0) -> None:
        super().__init__(verbose)
        self.window = OutcomeWindow(keys, window)
        self.keys = self.window.keys
        self.prefix = prefix
        self.latch = EpisodeFlagLatch(self.keys)
        #: ``(num_timesteps, {key: rate})`` at each rollout end of this process's training.
        self.history: list[tuple[int, dict[str, float]]] = []

    def _on_step(self) -> bool:
        infos, dones = self.locals["infos"], np.asarray(self.locals["dones"], dtype=bool)
        flags = {key: np.array([bool(info.get(key, False)) for info in infos]) for key in self.keys}
        outcomes = self.latch.step(flags, dones)
        for i in np.flatnonzero(dones):
            for key in self.keys:
                if key in infos[i]:
                    self.window.add(key, outcomes[key][i])
        return True

    def _on_rollout_end(self) -> None:
        rates = self.window.rates()
        for key, rate in rates.items():
            self.logger.record(self.prefix + key, rate)
        if rates:
            self.history.append((self.num_timesteps, rates))


class EnergyCallback(BaseCallback):
    """Log spike sparsity and the SNN-versus-ANN energy of one inference at each rollout end.

    The rates come from an :class:`~sb3_snn.activity.ActivityRecorder` attached to the trained
    policy, which counts only the rollout's forward passes (run under ``no_grad``) on the real
    observations. Energies are of one inference on one observation (``B = 1``), in nanojoules: the
    executed count (:func:`~sb3_snn.energy.snn_breakdown`, :func:`~sb3_snn.energy.ann_breakdown`:
    the SNN's ``num_steps`` time steps against the ANN's one pass, memory accesses included) in
    float32 and int8, then the paper's eqs. (7)-(8) (one SNN time step against one ANN pass).

    Logged keys, for an :class:`~sb3_snn.policy.SNNPolicy`: ``snn/spike_rate`` (mean over the
    actor's LIF layers) and ``snn/spike_rate/<layer>``, ``snn/dead_fraction``,
    ``snn/saturated_fraction``, ``snn/out_active_rate`` (``r_mem`` of the action readout); the
    executed count: ``energy/snn_nJ_per_inference``, ``energy/snn_memory_nJ_per_inference`` (its
    memory part), ``energy/snn_int8_nJ_per_inference``, ``energy/ann_nJ_per_inference``,
    ``energy/ann_int8_nJ_per_inference``, ``energy/saving`` and ``energy/saving_int8`` (``1 - E_SNN /
    E_ANN``), the operation counts ``energy/snn_macs_per_inference``, ``energy/snn_acs_per_inference``
    and ``energy/ann_macs_per_inference``; ``energy/ann_measured`` (1 when the ANN figures were
    measured on a twin, 0 when they are the twin's dense bound ``r_in = r_out = 1``); the paper's:
    ``energy/paper_snn_nJ``, ``energy/paper_ann_nJ`` and ``energy/paper_saving``. For an
    :class:`~sb3_snn.policy.ANNPolicy`: ``ann/active_rate`` (and per layer), ``ann/dead_fraction``,
    ``energy/ann_nJ_per_inference``, ``energy/ann_memory_nJ_per_inference``,
    ``energy/ann_int8_nJ_per_inference``, ``energy/ann_macs_per_inference`` (measured) and
    ``energy/paper_ann_nJ``. With an ``SNNPolicy``'s ``spike_penalty > 0``, also the last update's
    ``train/penalized_spike_rate`` (the mean rate the penalty saw over its minibatches) and
    ``train/spike_penalty_loss`` (``spike_penalty`` times that rate).

    :param ann_twin: an equal-sized :class:`~sb3_snn.policy.ANNPolicy` (or a model holding one) to
        run on the rollout's observations for a measured ANN figure; without it, the dense bound.
    :param max_twin_samples: at most this many rollout observations are fed to the twin.
    """

    def __init__(self, ann_twin: ANNPolicy | BaseAlgorithm | None = None, max_twin_samples: int = 4096,
                 verbose: int = 0) -> None:
        super().__init__(verbose)
        twin = ann_twin.policy if isinstance(ann_twin, BaseAlgorithm) else ann_twin
        if twin is not None and not isinstance(twin, ANNPolicy):
            raise ValueError(f"ann_twin must be an ANNPolicy or a model with one, got {type(twin).__name__}")
        self.ann_twin = twin
        self.max_twin_samples = max_twin_samples
        self.recorder: ActivityRecorder | None = None
        self.twin_recorder: ActivityRecorder | None = None
        #: The figures logged at the last rollout end.
        self.last: dict[str, float] = {}

    def _on_training_start(self) -> None:
        policy = self.model.policy
        needed = ("energy_breakdown", "energy_estimate", "activity_figures", "dense_ann_breakdown", "dense_ann_estimate")
        if not all(hasattr(policy, name) for name in needed):
            raise ValueError("EnergyCallback needs a policy that counts its own operations (SNNPolicy, ANNPolicy), "
                             f"got {type(policy).__name__}")
        if self.recorder is None:
            self.recorder = ActivityRecorder().attach(policy)
        if self.ann_twin is not None and self.twin_recorder is None:
            self.twin_recorder = ActivityRecorder().attach(self.ann_twin)

    def _on_training_end(self) -> None:
        for recorder in (self.recorder, self.twin_recorder):
            if recorder is not None:
                recorder.detach()
        self.recorder = self.twin_recorder = None

    def _on_rollout_start(self) -> None:
        self.recorder.reset()

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        policy = self.model.policy
        penalized = policy.pop_penalized_rate() if hasattr(policy, "pop_penalized_rate") else None
        if penalized is not None:   # the spike penalty of the last update (SNNPolicy's spike_penalty)
            self.logger.record("train/penalized_spike_rate", penalized)
            self.logger.record("train/spike_penalty_loss", policy.spike_penalty * penalized)
        if self.recorder.activity_of(policy.mlp_extractor.actor.layers[0]).samples == 0:
            return
        twin = self._twin_estimates() if self.ann_twin is not None and policy.dense_ann_breakdown() is not None else None
        figures = comparison_figures(self.recorder, policy, twin)
        for key, value in figures.items():
            self.logger.record(key, value)
        self.last = figures

    def _twin_estimates(self) -> dict:
        """The ANN twin measured on this rollout's observations, one inference, every way."""
        obs = self.model.rollout_buffer.observations
        obs = obs.reshape(-1, *obs.shape[2:])[: self.max_twin_samples]
        self.twin_recorder.reset()
        with th.no_grad():
            self.ann_twin.predict_values(th.as_tensor(obs, dtype=th.float32, device=self.ann_twin.device))
            self.ann_twin.get_distribution(th.as_tensor(obs, dtype=th.float32, device=self.ann_twin.device))
        twin, recorder = self.ann_twin, self.twin_recorder
        return {"fp32": twin.energy_breakdown(recorder, EnergyCosts(FP32)),
                "int8": twin.energy_breakdown(recorder, EnergyCosts(INT8)),
                "paper": twin.energy_estimate(recorder, batch_size=1, steps=1, input_rate="positive")}
