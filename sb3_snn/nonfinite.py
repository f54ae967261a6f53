"""What a policy does with a NaN or infinite observation: refuse it (the default) or clamp it.

A NaN or an infinity reaching the network gives an action that looks like any other (a spiking
layer turns NaN currents into no spikes), so a broken sensor would go unnoticed. Both ways a trained
actor is run check their input with :func:`guard_observations`: SB3's ``predict`` of
:class:`sb3_snn.policy.SNNPolicy` and :class:`sb3_snn.policy.ANNPolicy` (so ``evaluate.py`` too),
and the exported graph's runner (:class:`sb3_snn.export.NIRActor`, so
:func:`sb3_snn.export.load_actor`). Training's rollouts and updates are not checked: a check costs a
GPU a wait per step, and their observations come from the env (SB3's ``VecCheckNan`` guards an
env that may produce NaN).

``"raise"`` (the default) raises a ``ValueError`` naming the entries. ``"clamp"`` maps NaN to 0 and
``+-inf`` to ``+-CLAMP_BOUND`` in the network's input units: for an input normalised by SB3's
``VecNormalize`` (default ``clip_obs`` 10) that is the training mean and the clip. The exported
graph's runner, which takes raw observations, clamps in the same normalised units (NaN to the
statistics' mean, infinities to the bounds of their clip) when the graph carries its input bounds.
"""

from __future__ import annotations

from typing import Any

import torch as th

#: The allowed values of ``nonfinite_obs``.
NONFINITE_MODES: tuple[str, ...] = ("raise", "clamp")
#: Where ``"clamp"`` puts an infinity, in the network's input units: VecNormalize's default clip.
CLAMP_BOUND = 10.0


def check_nonfinite_mode(mode: object) -> str:
    """``mode`` if it is one of :data:`NONFINITE_MODES`, else ``ValueError`` naming ``nonfinite_obs``."""
    if not isinstance(mode, str) or mode not in NONFINITE_MODES:
        raise ValueError(f"nonfinite_obs must be one of {list(NONFINITE_MODES)}, got {mode!r}")
    return mode


def _guard(obs: th.Tensor, mode: str, where: str, nan: Any, low: Any, high: Any) -> th.Tensor:
    if not obs.is_floating_point():
        return obs
    finite = th.isfinite(obs)
    if bool(finite.all()):
        return obs
    if mode == "clamp":
        nan, low, high = (th.as_tensor(v, dtype=obs.dtype, device=obs.device) for v in (nan, low, high))
        clamped = th.where(th.isnan(obs), nan, obs)
        clamped = th.where(clamped == float("inf"), high, clamped)
        return th.where(clamped == float("-inf"), low, clamped)
    bad = (~finite).reshape(obs.shape[0], -1) if obs.ndim > 1 else (~finite).reshape(1, -1)
    rows, cols = th.nonzero(bad, as_tuple=True)
    pairs = [(int(r), int(c)) for r, c in zip(rows[:5].tolist(), cols[:5].tolist(), strict=True)]
    raise ValueError(f"{where} holds NaN or inf ({int(bad.sum())} entries; (row, entry) {pairs}"
                     f"{' ...' if rows.numel() > 5 else ''}): a broken sensor or state? Pass nonfinite_obs='clamp' "
                     f"to map NaN to 0 and +-inf to +-{CLAMP_BOUND:g} (normalised units) instead")


def guard_observations(obs: Any, mode: str = "raise", where: str = "the observation") -> Any:
    """``obs`` (a tensor ``(B, ...)``, or a dict of them) checked for NaN and inf under ``mode``.

    :return: ``obs`` itself when finite (no copy), or clamped (``mode="clamp"``).
    :raises ValueError: under ``mode="raise"``, naming the first entries that are not finite
    """
    if isinstance(obs, dict):
        return {key: guard_observations(value, mode, f"{where}[{key!r}]") for key, value in obs.items()}
    return _guard(obs, mode, where, 0.0, -CLAMP_BOUND, CLAMP_BOUND)


def guard_raw_observations(obs: th.Tensor, mode: str, mean: th.Tensor, low: th.Tensor, high: th.Tensor,
                           where: str = "the observation") -> th.Tensor:
    """As :func:`guard_observations` for raw observations ``(B, n)`` with per-entry statistics:
    ``"clamp"`` maps NaN to ``mean`` and ``+-inf`` to ``high`` / ``low`` (each ``(n,)``)."""
    return _guard(obs, mode, where, mean, low, high)
