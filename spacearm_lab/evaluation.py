"""Grasp and lift success of any policy on SpaceArmGrasp-v1, from the environment's own flags.

An episode achieved a flag when it was true at some step of it (:class:`sb3_snn.outcomes.EpisodeFlagLatch`,
the rule of the training-time curves too).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from gym_spacearm.curriculum import SUCCESS_KEYS
from sb3_snn.outcomes import EpisodeFlagLatch

#: The flags an evaluation counts: the curriculum's stage criteria (approach, grasp, lift).
SUCCESS_FLAGS: tuple[str, ...] = SUCCESS_KEYS


@dataclass(frozen=True)
class EpisodeOutcome:
    """One finished episode: the env it ran in, the flags it achieved, whether it ended lifted, its
    undiscounted return and its peaks (contact-point speed m/s, pad force N, contact force N; ``None``
    where the env reports none)."""

    env: int
    flags: dict[str, bool]
    held_at_end: bool
    episode_return: float
    peaks: tuple[float, float, float] | None


@dataclass
class SuccessReport:
    """Per-episode outcomes: a flag counts when it held at any step of the episode.

    :param episodes: number of finished episodes.
    :param counts: episodes in which each of ``approached``, ``grasped``, ``lifted`` fired.
    :param held_at_end: episodes whose last step was still ``lifted`` (a lift that did not slip).
    :param returns: the episodes' undiscounted returns.
    :param peak_speeds: each episode's peak speed of a gripper point that can touch the object (m/s,
        ``info["peak_contact_speed"]``).
    :param peak_forces: each episode's peak pad force (N, ``info["peak_pad_force"]``).
    :param peak_contact_forces: each episode's peak force of a gripper part on the object (N,
        ``info["peak_contact_force"]``).
    """

    episodes: int = 0
    counts: dict[str, int] = field(default_factory=lambda: {k: 0 for k in SUCCESS_FLAGS})
    held_at_end: int = 0
    returns: list[float] = field(default_factory=list)
    peak_speeds: list[float] = field(default_factory=list)
    peak_forces: list[float] = field(default_factory=list)
    peak_contact_forces: list[float] = field(default_factory=list)
    #: each counted episode's outcome, in the order the episodes finished (:meth:`of_envs` regroups them)
    outcomes: list[EpisodeOutcome] = field(default_factory=list, repr=False)

    def add(self, outcome: EpisodeOutcome) -> None:
        """Count one finished episode."""
        self.episodes += 1
        for k in SUCCESS_FLAGS:
            self.counts[k] += outcome.flags[k]
        self.held_at_end += outcome.held_at_end
        self.returns.append(outcome.episode_return)
        if outcome.peaks is not None:
            for values, peak in zip((self.peak_speeds, self.peak_forces, self.peak_contact_forces), outcome.peaks,
                                    strict=True):
                values.append(peak)
        self.outcomes.append(outcome)

    def of_envs(self, envs: range) -> SuccessReport:
        """The report of the episodes that ran in ``envs`` (env indices of the evaluated ``VecEnv``),
        in the order they finished: one trial's of an evaluation that ran several trials' envs at once."""
        part = SuccessReport()
        for outcome in self.outcomes:
            if outcome.env in envs:
                part.add(outcome)
        return part

    def rate(self, flag: str) -> float:
        """Fraction of episodes in which ``flag`` fired."""
        return self.counts[flag] / self.episodes if self.episodes else float("nan")

    def as_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"episodes": self.episodes}
        out.update({f"{k}_rate": self.rate(k) for k in SUCCESS_FLAGS})
        out["held_at_end_rate"] = self.held_at_end / self.episodes if self.episodes else float("nan")
        out["mean_return"] = float(np.mean(self.returns)) if self.returns else float("nan")
        out["max_peak_contact_speed"] = max(self.peak_speeds) if self.peak_speeds else float("nan")
        out["median_peak_pad_force"] = float(np.median(self.peak_forces)) if self.peak_forces else float("nan")
        out["median_peak_contact_force"] = (float(np.median(self.peak_contact_forces)) if self.peak_contact_forces
                                            else float("nan"))
        return out


def episode_quotas(n_episodes: int, n_envs: int) -> np.ndarray:
    """``(n_envs,)`` the episodes each env contributes to ``n_episodes``: as equal as they can be,
    the first envs one more where they do not divide (8 envs, 100 episodes: 13 from envs 0-3, 12 from
    envs 4-7), so that envs whose episodes all last alike give the first ``n_episodes`` to finish."""
    return (n_episodes + n_envs - 1 - np.arange(n_envs)) // n_envs


def evaluate_success(predict: Callable[[np.ndarray], np.ndarray], venv, n_episodes: int,
                     progress: Callable[[int], None] | None = None) -> SuccessReport:
    """Run ``n_episodes`` on a vectorised env (SB3 ``VecEnv`` API) and count the success flags.

    Each env contributes its first :func:`episode_quotas` episodes, so the episodes counted are the
    ones its seeds start, whatever their lengths: counting the first ``n_episodes`` to finish instead
    would replace a long episode by an env's next one after a short one (an early termination) and
    lean the rates towards short episodes (Stable-Baselines3's ``evaluate_policy`` keeps such quotas
    too).

    :param predict: maps a batch of observations ``(n_envs, ...)`` to actions ``(n_envs, act_dim)``,
        e.g. ``lambda obs: model.predict(obs, deterministic=True)[0]``.
    :param venv: the vectorised environment (a ``VecNormalize`` with ``training=False`` for models
        trained with normalisation). Its envs should be in the stage to evaluate (3: the full task).
    :param n_episodes: episodes to finish, counted over all envs.
    :param progress: called with the number of finished episodes whenever one finishes.
    """
    if n_episodes < 1:
        raise ValueError(f"n_episodes must be >= 1, got {n_episodes}")
    report = SuccessReport()
    n_envs = venv.num_envs
    quotas, finished = episode_quotas(n_episodes, n_envs), np.zeros(n_envs, dtype=int)
    latch = EpisodeFlagLatch(SUCCESS_FLAGS)
    returns = np.zeros(n_envs)
    obs = venv.reset()
    while report.episodes < n_episodes:
        obs, rewards, dones, infos = venv.step(predict(obs))
        returns += venv.get_original_reward() if hasattr(venv, "get_original_reward") else rewards
        dones = np.asarray(dones, dtype=bool)
        achieved = latch.step({k: np.array([bool(info.get(k)) for info in infos]) for k in SUCCESS_FLAGS}, dones)
        for i in np.flatnonzero(dones).tolist():
            if finished[i] < quotas[i]:
                info = infos[i]
                peaks = ((float(info["peak_contact_speed"]), float(info["peak_pad_force"]),
                          float(info["peak_contact_force"])) if "peak_contact_speed" in info else None)
                report.add(EpisodeOutcome(i, {k: bool(achieved[k][i]) for k in SUCCESS_FLAGS}, bool(info.get("lifted")),
                                          float(returns[i]), peaks))
                finished[i] += 1
            returns[i] = 0.0
        if progress is not None and dones.any():
            progress(report.episodes)
    return report
