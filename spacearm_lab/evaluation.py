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


def evaluate_success(predict: Callable[[np.ndarray], np.ndarray], venv, n_episodes: int,
                     progress: Callable[[int], None] | None = None) -> SuccessReport:
    """Run ``n_episodes`` on a vectorised env (SB3 ``VecEnv`` API) and count the success flags.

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
    latch = EpisodeFlagLatch(SUCCESS_FLAGS)
    returns = np.zeros(n_envs)
    obs = venv.reset()
    while report.episodes < n_episodes:
        obs, rewards, dones, infos = venv.step(predict(obs))
        returns += venv.get_original_reward() if hasattr(venv, "get_original_reward") else rewards
        dones = np.asarray(dones, dtype=bool)
        achieved = latch.step({k: np.array([bool(info.get(k)) for info in infos]) for k in SUCCESS_FLAGS}, dones)
        for i, (done, info) in enumerate(zip(dones, infos, strict=True)):
            if done and report.episodes < n_episodes:
                report.episodes += 1
                for k in SUCCESS_FLAGS:
                    report.counts[k] += bool(achieved[k][i])
                report.held_at_end += bool(info.get("lifted"))
                report.returns.append(float(returns[i]))
                if "peak_contact_speed" in info:
                    report.peak_speeds.append(float(info["peak_contact_speed"]))
                    report.peak_forces.append(float(info["peak_pad_force"]))
                    report.peak_contact_forces.append(float(info["peak_contact_force"]))
            if done:
                returns[i] = 0.0
        if progress is not None and dones.any():
            progress(report.episodes)
    return report
