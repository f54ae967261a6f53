"""Episode outcomes from per-step flags: one rule for training-time curves and evaluations alike.

An episode *achieved* a flag (``approached``, ``grasped``, ``lifted``, ...) when the flag was true
at some step of it, not only at its last step. :class:`EpisodeFlagLatch` applies that rule to N
environments stepped together, on numpy arrays or torch tensors (on any device: nothing leaves it),
and :class:`OutcomeWindow` keeps the rolling rate of each flag over the last finished episodes
(SB3's ``stats_window_size``). Used by :class:`sb3_snn.callbacks.EpisodeOutcomeCallback`,
:class:`sb3_snn.torch_ppo.TorchPPO` and the experiment layer's evaluation.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Mapping
from typing import Any

#: Finished episodes in an :class:`OutcomeWindow` by default (SB3's ``stats_window_size``).
OUTCOME_WINDOW = 100


def check_keys(keys: Iterable[str]) -> tuple[str, ...]:
    """``keys`` as a tuple, refusing a bare string, an empty sequence or a non-string key."""
    if isinstance(keys, str):
        raise ValueError(f"keys must be a non-empty sequence of info keys, got the string {keys!r}")
    keys = tuple(keys)
    if not keys or not all(isinstance(k, str) and k for k in keys):
        raise ValueError(f"keys must be a non-empty sequence of info keys, got {keys!r}")
    return keys


class EpisodeFlagLatch:
    """Per environment, whether each flag has been true at some step of its current episode.

    Works on ``(N,)`` numpy arrays or torch tensors alike (only ``!=``, ``|``, ``&`` and ``~``).

    :param keys: the flags to follow
    """

    def __init__(self, keys: Iterable[str]) -> None:
        self.keys = check_keys(keys)
        self._fired: dict[str, Any] = {}

    def step(self, flags: Mapping[str, Any], done: Any) -> dict[str, Any]:
        """Take one step's flags; the episodes' outcomes so far.

        :param flags: key -> ``(N,)`` this step's values (booleans or numbers; a finished env's of its
            final step); a key that is missing is skipped at this step
        :param done: ``(N,)`` bool, the envs whose episode ended at this step (their latch is cleared
            after this step)
        :return: key -> ``(N,)`` bool, whether the flag fired at some step of the episode up to and
            including this one: a finished env's entry is its episode's outcome
        """
        outcomes = {}
        for key in self.keys:
            if key not in flags:
                continue
            now = flags[key] != 0
            fired = self._fired.get(key)
            fired = now if fired is None else fired | now
            outcomes[key] = fired
            self._fired[key] = fired & ~done
        return outcomes

    def reset(self) -> None:
        """Forget every episode in progress (after the environments were reset)."""
        self._fired.clear()


class OutcomeWindow:
    """The rolling rate of each flag over the last ``window`` finished episodes.

    :param keys: the flags
    :param window: finished episodes per flag (SB3's ``stats_window_size`` is 100)
    """

    def __init__(self, keys: Iterable[str], window: int = OUTCOME_WINDOW) -> None:
        if isinstance(window, bool) or not isinstance(window, int) or window < 1:
            raise ValueError(f"window must be an integer >= 1, got {window!r}")
        self.keys = check_keys(keys)
        self.window = window
        self.outcomes: dict[str, deque[bool]] = {k: deque(maxlen=window) for k in self.keys}

    def add(self, key: str, achieved: bool) -> None:
        """One finished episode's outcome for ``key``."""
        self.outcomes[key].append(bool(achieved))

    def rates(self) -> dict[str, float]:
        """key -> the fraction of the window's episodes that achieved it (keys with no episode yet left out)."""
        return {key: sum(values) / len(values) for key, values in self.outcomes.items() if values}

    def state_dict(self) -> dict[str, list[bool]]:
        return {key: list(values) for key, values in self.outcomes.items()}

    def load_state_dict(self, state: Mapping[str, Iterable[bool]]) -> None:
        for key, values in state.items():
            self.outcomes[key].extend(bool(v) for v in values)
