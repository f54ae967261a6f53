"""A spike-activity penalty in any loss that backpropagates through a policy's outputs.

SB3's PPO minimises ``policy_loss + ent_coef * entropy_loss + vf_coef * value_loss`` and offers no
hook for another term. :func:`add_to_loss` returns its first argument unchanged while the backward
pass adds the gradient of a second tensor, as if that tensor had been added to the loss: attached
to the log-probabilities that ``evaluate_actions`` returns, PPO (unmodified) then minimises
``loss + spike_penalty * rate``, where ``rate`` is the fraction of the actor's LIF neurons spiking
per time step on the minibatch (:class:`sb3_snn.policy.SNNPolicy`'s ``spike_penalty``). The
gradient reaches the spikes through the surrogate (:mod:`sb3_snn.surrogate`), as PPO's own does.

An L1 penalty on the firing rate is the usual way to trade accuracy for sparse activity in
surrogate-gradient training (Zenke and Vogels, Neural Computation 2021; Neftci et al., IEEE Signal
Processing Magazine 2019).
"""

from __future__ import annotations

import math
import numbers

import torch as th


class _AddToLoss(th.autograd.Function):
    """Identity on ``carrier``; the backward pass also sends ``d(term)/d(term) = 1`` into ``term``."""

    @staticmethod
    def forward(ctx, carrier: th.Tensor, term: th.Tensor) -> th.Tensor:  # noqa: D102
        ctx.term_shape, ctx.term_dtype, ctx.term_device = term.shape, term.dtype, term.device
        return carrier.clone()

    @staticmethod
    def backward(ctx, grad: th.Tensor) -> tuple[th.Tensor, th.Tensor]:  # noqa: D102
        return grad, th.ones(ctx.term_shape, dtype=ctx.term_dtype, device=ctx.term_device)


def add_to_loss(carrier: th.Tensor, term: th.Tensor) -> th.Tensor:
    """
    ``carrier``, unchanged in value; any loss computed from it is minimised as ``loss + term``.

    The added gradient does not depend on how the loss uses ``carrier`` (only on it being used:
    a loss that never reaches ``carrier`` never reaches ``term``).

    :param carrier: a tensor the loss is computed from (e.g. the log-probabilities of the actions)
    :param term: a scalar tensor with a graph (e.g. ``spike_penalty * rate``)
    :return: a copy of ``carrier`` that carries ``term``'s gradient
    """
    if term.dim() != 0:
        raise ValueError(f"term must be a scalar tensor, got shape {tuple(term.shape)}")
    return _AddToLoss.apply(carrier, term)


def check_spike_penalty(spike_penalty: object) -> float:
    """``spike_penalty`` as a float if it is a finite number >= 0, else a ``ValueError`` naming it."""
    if (isinstance(spike_penalty, bool) or not isinstance(spike_penalty, numbers.Real)
            or not (math.isfinite(spike_penalty) and spike_penalty >= 0)):
        raise ValueError(f"spike_penalty must be a finite number >= 0 (loss per unit spike rate), got {spike_penalty!r}")
    return float(spike_penalty)
