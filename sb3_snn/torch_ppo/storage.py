"""The rollout storage of :class:`sb3_snn.torch_ppo.TorchPPO`: one rollout of N envs on the device, and GAE."""

from __future__ import annotations

from collections.abc import Iterator, Mapping

import torch as th

#: The float entries, ``(n_steps, N, ...)``: what the policy saw and did, and the episode bookkeeping.
FLOAT_ENTRIES = ("obs", "actions", "log_prob", "rewards", "values", "starts", "final_obs", "ep_return", "ep_length")
#: The boolean entries, ``(n_steps, N)``: the episode ends, and those cut by a time limit (bootstrapped).
BOOL_ENTRIES = ("done", "cut")
#: What an update reads, flattened over steps and envs.
UPDATE_ENTRIES = ("obs", "actions", "log_prob", "advantages", "returns", "values")


class RolloutStorage(Mapping[str, th.Tensor]):
    """``n_steps`` steps of ``num_envs`` envs, every entry a tensor on ``device`` (a read-only mapping
    of entry name to tensor; the tensors themselves are written in place by the rollout).

    Entries ``(n_steps, N)`` unless noted: ``obs`` ``(.., n_obs)`` and ``final_obs`` ``(.., n_obs)``
    (normalised as the policy saw them), ``actions`` ``(.., n_act)``, ``log_prob``, ``rewards``
    (scaled, and bootstrapped at time limits after the rollout), ``values``, ``starts`` (1 where a
    step began an episode), ``done``, ``cut`` (ended by a time limit, not a termination),
    ``ep_return`` and ``ep_length`` (the episode's raw return and length so far); after
    :meth:`compute_returns_and_advantages`, ``advantages`` and ``returns``.
    """

    def __init__(self, n_steps: int, num_envs: int, n_obs: int, n_act: int, device: th.device) -> None:
        self.n_steps, self.num_envs = n_steps, num_envs
        shapes = {"obs": (n_obs,), "final_obs": (n_obs,), "actions": (n_act,)}
        self._data: dict[str, th.Tensor] = {
            name: th.zeros((n_steps, num_envs, *shapes.get(name, ())), device=device) for name in FLOAT_ENTRIES}
        self._data.update({name: th.zeros((n_steps, num_envs), dtype=th.bool, device=device) for name in BOOL_ENTRIES})

    def __getitem__(self, name: str) -> th.Tensor:
        return self._data[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def compute_returns_and_advantages(self, last_values: th.Tensor, episode_starts: th.Tensor, gamma: float,
                                       gae_lambda: float) -> None:
        """GAE(lambda) as SB3's ``RolloutBuffer.compute_returns_and_advantage``, on the device.

        :param last_values: ``(N,)`` the value of the observation after the rollout's last step
        :param episode_starts: ``(N,)`` 1 where that observation begins an episode
        """
        data = self._data
        advantages = th.zeros_like(data["rewards"])
        gae = th.zeros_like(last_values)
        for t in reversed(range(self.n_steps)):
            if t == self.n_steps - 1:
                next_non_terminal, next_values = 1.0 - episode_starts, last_values
            else:
                next_non_terminal, next_values = 1.0 - data["starts"][t + 1], data["values"][t + 1]
            delta = data["rewards"][t] + gamma * next_values * next_non_terminal - data["values"][t]
            gae = delta + gamma * gae_lambda * next_non_terminal * gae
            advantages[t] = gae
        data["advantages"], data["returns"] = advantages, advantages + data["values"]

    def flat(self) -> dict[str, th.Tensor]:
        """The entries an update reads (:data:`UPDATE_ENTRIES`), flattened to ``(n_steps * N, ...)``."""
        return {k: self._data[k].reshape(-1, *self._data[k].shape[2:]) for k in UPDATE_ENTRIES}
