"""Post-training integer quantization of a policy's actor path, simulated in float32 (plain torch).

:func:`quantize_policy` returns a copy of an :class:`~sb3_snn.policy.ANNPolicy` or
:class:`~sb3_snn.policy.SNNPolicy` whose actor synapses compute on the integer grid:

* weights: symmetric, ``q_w = clamp(round(w / s_w), -Q, Q)`` with ``Q = 2^(bits-1) - 1`` and
  ``s_w = max|w| / Q`` per output channel (``per_channel=True``) or per tensor;
* each layer's input: ``q_x = clamp(round(x / s_x), q_min, q_max)`` with one scale per tensor
  calibrated on task observations (``s_x = max|x| / Q`` for a signed input such as the observation,
  ``max x / (2^bits - 1)`` for a non-negative one such as a ReLU output); spike inputs (0 or 1, the
  SNN's deeper layers and readout) are exact and keep ``s_x = 1``;
* biases: ``round(b / (s_x s_w))`` at the accumulator's scale (int32).

A layer then computes ``s_x s_w (q_w . q_x + q_b)``: the integer result of an integer pipeline,
rescaled. The values sit on the integer grid; their float32 products and sums round at about 1e-7
relative, far below one quantization step. Neuron state (the LIF and LI membranes) stays float32:
the SNN's int16 membrane is not simulated. Only forward passes change (the copy is for evaluation;
saving it keeps the grid-valued weights, not the input quantizers, which are forward pre-hooks).
"""

from __future__ import annotations

import copy
import numbers
from dataclasses import dataclass

import numpy as np
import torch as th
from torch import nn

from sb3_snn.layers import NLIFReadout, SpikingLayer


@dataclass(frozen=True)
class LayerQuantization:
    """How one synaptic layer was quantized.

    :param name: the module's name inside the policy
    :param input_scale: ``s_x`` (1 for spike inputs)
    :param input_signed: whether the input grid is signed (``[-Q, Q]``) or not (``[0, 2^bits - 1]``)
    :param input_quantized: ``False`` for spike inputs, which are exact (and for an input that was
        0 throughout the calibration)
    :param weight_scale: ``s_w``, ``(out_features,)`` per channel or ``(1,)`` per tensor
    """

    name: str
    input_scale: float
    input_signed: bool
    input_quantized: bool
    weight_scale: th.Tensor


def _check_bits(bits: object) -> int:
    if isinstance(bits, bool) or not isinstance(bits, numbers.Integral) or not 2 <= bits <= 16:
        raise ValueError(f"bits must be an integer in [2, 16], got {bits!r}")
    return int(bits)


def symmetric_quantize(x: th.Tensor, bits: int = 8, per_channel: bool = True) -> tuple[th.Tensor, th.Tensor]:
    """
    Symmetric quantization of a weight matrix.

    :param x: ``(out, in)`` weights
    :param bits: bits per value
    :param per_channel: one scale per row (output channel) instead of one for the tensor
    :return: ``(q, scale)``: integers ``(out, in)`` (as float32) in ``[-Q, Q]``, and the scale,
        ``(out, 1)`` or ``(1, 1)``, so that ``q * scale`` approximates ``x``
    """
    q_max = 2 ** (_check_bits(bits) - 1) - 1
    peak = x.abs().amax(dim=1, keepdim=True) if per_channel else x.abs().amax().reshape(1, 1)
    scale = th.where(peak > 0, peak / q_max, th.ones_like(peak))
    return th.clamp(th.round(x / scale), -q_max, q_max), scale


def fake_quantize(x: th.Tensor, scale: float, q_min: int, q_max: int) -> th.Tensor:
    """``clamp(round(x / scale), q_min, q_max) * scale``: ``x`` on the integer grid of ``scale``."""
    return th.clamp(th.round(x / scale), q_min, q_max) * scale


def actor_synapses(policy: nn.Module) -> list[tuple[str, nn.Linear, bool]]:
    """The ``nn.Linear`` synapses of a policy's actor path, input layer first (the encoder's layers'
    ``fc``, then ``action_net`` or its ``fc``), each with whether its input is spikes."""
    extractor = getattr(policy, "mlp_extractor", None)
    layers = getattr(getattr(extractor, "actor", None), "layers", None)
    head = getattr(policy, "action_net", None)
    if layers is None or head is None:
        raise ValueError(f"policy must be an SNNPolicy or ANNPolicy, got {type(policy).__name__}")
    synapses = [(f"mlp_extractor.actor.layers.{i}.fc", layer.fc, i > 0 and isinstance(layer, SpikingLayer))
                for i, layer in enumerate(layers)]
    if isinstance(head, NLIFReadout):
        synapses.append(("action_net.fc", head.fc, True))
    else:
        synapses.append(("action_net", head, False))
    return synapses


def quantize_policy(policy: nn.Module, observations: np.ndarray | th.Tensor, bits: int = 8,
                    per_channel: bool = True) -> tuple[nn.Module, list[LayerQuantization]]:
    """
    A copy of ``policy`` whose actor synapses compute on the integer grid (module docstring).

    :param policy: an :class:`~sb3_snn.policy.ANNPolicy` or :class:`~sb3_snn.policy.SNNPolicy`
    :param observations: calibration batch ``(B, *observation_shape)``, as the policy sees them
        (normalised, if the policy was trained on normalised observations)
    :param bits: bits per weight and activation
    :param per_channel: one weight scale per output channel (``False``: one per tensor)
    :return: the quantized copy and each layer's :class:`LayerQuantization`, input layer first
    """
    bits = _check_bits(bits)
    obs = th.as_tensor(np.asarray(observations) if not isinstance(observations, th.Tensor) else observations,
                       dtype=th.float32)
    if obs.dim() < 2 or obs.shape[0] < 1 or not bool(th.isfinite(obs).all()):
        raise ValueError(f"observations must be a finite batch (B, ...) with B >= 1, got shape {tuple(obs.shape)}")
    quantized = copy.deepcopy(policy)
    synapses = actor_synapses(quantized)
    seen: dict[str, list[th.Tensor]] = {name: [] for name, _, spiking in synapses if not spiking}
    handles = [linear.register_forward_pre_hook(lambda m, args, name=name: seen[name].append(args[0].detach()))
               for name, linear, spiking in synapses if not spiking]
    try:
        with th.no_grad():
            quantized.get_distribution(obs.to(quantized.device))
    finally:
        for handle in handles:
            handle.remove()
    q_signed, q_unsigned = 2 ** (bits - 1) - 1, 2 ** bits - 1
    report = []
    for name, linear, spiking in synapses:
        inputs = th.cat([x.reshape(-1) for x in seen[name]]) if not spiking else th.zeros(1)
        signed = bool((inputs < 0).any())
        peak = float(inputs.abs().max())
        if spiking or peak == 0.0:
            scale = 1.0
        elif signed:
            scale, q_min, q_max = peak / q_signed, -q_signed, q_signed
        else:
            scale, q_min, q_max = peak / q_unsigned, 0, q_unsigned
        with th.no_grad():
            q_w, s_w = symmetric_quantize(linear.weight, bits, per_channel)
            linear.weight.copy_(q_w * s_w)
            if linear.bias is not None:
                bias_scale = s_w.reshape(-1) * scale
                linear.bias.copy_(th.round(linear.bias / bias_scale) * bias_scale)
        quantize_input = not spiking and peak > 0.0
        if quantize_input:
            linear.register_forward_pre_hook(
                lambda m, args, s=scale, lo=q_min, hi=q_max: (fake_quantize(args[0], s, lo, hi), *args[1:]))
        report.append(LayerQuantization(name, scale, signed, quantize_input, s_w.reshape(-1).clone()))
    return quantized, report
