"""The layers of :mod:`sb3_snn`'s policies, each with a probe hook for the activity instruments.

Spiking: :class:`SpikingLayer` (Linear -> LIF, run for ``num_steps`` time steps),
:class:`SpikingEncoder` (a stack of them, the observation held as a constant input current),
:class:`NLIFReadout` (Linear -> non-spiking leaky integrator, read out over the steps). Dense:
:class:`ReLULayer` and :class:`ReLUEncoder`. :class:`ActorCriticEncoder` pairs an actor and a
critic encoder as SB3's ``mlp_extractor``. Every probed layer calls its probes with the tensors
it computed (:class:`ProbedModule`); :mod:`sb3_snn.activity` attaches them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import torch as th
from torch import nn

from sb3_snn.neurons import LIF, NonSpikingLIF

Probe = Callable[[nn.Module, dict[str, Any]], None]


class ProbedModule(nn.Module):
    """A module that hands its activity tensors to attached probes (see :mod:`sb3_snn.activity`)."""

    def __init__(self) -> None:
        super().__init__()
        self.activity_probes: dict[int, Probe] = {}

    def add_probe(self, probe: Probe) -> int:
        """Attach ``probe(module, tensors)``; returns a key for :meth:`remove_probe`."""
        key = max(self.activity_probes, default=-1) + 1
        self.activity_probes[key] = probe
        return key

    def remove_probe(self, key: int) -> None:
        self.activity_probes.pop(key, None)

    def _emit(self, **tensors: Any) -> None:
        for probe in self.activity_probes.values():
            probe(self, tensors)


class SpikingLayer(ProbedModule):
    """
    Linear synapses followed by LIF neurons.

    :param in_features: number of inputs
    :param out_features: number of LIF neurons
    :param neuron_class: spiking neuron class (interface of :class:`sb3_snn.neurons.LIF`)
    :param neuron_kwargs: keyword arguments of ``neuron_class``
    """

    def __init__(
        self,
        in_features: int,
        out_features: int,
        neuron_class: type[LIF] = LIF,
        neuron_kwargs: dict[str, Any] | None = None,
    ):
        super().__init__()
        self.fc = nn.Linear(in_features, out_features)
        self.neuron = neuron_class(**(neuron_kwargs or {}))

    def forward(self, x: th.Tensor, num_steps: int | None = None) -> th.Tensor:
        """
        :param x: with ``num_steps``: real-valued input ``(B, in)`` used as a constant current
            at every step; without: input spikes ``(T, B, in)``
        :param num_steps: number of time steps for a constant input
        :return: spikes ``(T, B, out)`` in {0, 1}
        """
        spikes = self.neuron.spike_train(self.fc(x), num_steps)
        if self.activity_probes:
            self._emit(input=x, spikes=spikes)
        return spikes


class SpikingEncoder(nn.Module):
    """
    Stack of :class:`SpikingLayer`; the observation is the constant input current of the first.

    :param in_features: observation (feature) size N0
    :param hidden_sizes: sizes of the LIF layers
    :param num_steps: time steps T per forward pass
    """

    def __init__(
        self,
        in_features: int,
        hidden_sizes: Sequence[int],
        num_steps: int,
        neuron_class: type[LIF] = LIF,
        neuron_kwargs: dict[str, Any] | None = None,
    ):
        super().__init__()
        self.num_steps = num_steps
        sizes = [in_features, *hidden_sizes]
        self.layers = nn.ModuleList(
            SpikingLayer(n_in, n_out, neuron_class, neuron_kwargs) for n_in, n_out in zip(sizes[:-1], sizes[1:], strict=True)
        )
        self.out_features = sizes[-1]

    def forward(self, x: th.Tensor) -> th.Tensor:
        """:param x: features ``(B, N0)``; :return: spikes of the last layer ``(T, B, N_last)``."""
        layers = iter(self.layers)  # (slicing a ModuleList would build a new module per call)
        spikes = next(layers)(x, self.num_steps)
        for layer in layers:
            spikes = layer(spikes)
        return spikes


class NLIFReadout(ProbedModule):
    """
    Linear synapses from spikes into non-spiking LIF neurons; output = membrane read out over time.

    :param in_features: number of presynaptic spiking neurons
    :param out_features: number of N-LIF neurons (action dim or 1 for the value)
    :param readout_class: integrator class (interface of :class:`sb3_snn.neurons.NonSpikingLIF`)
    :param readout_kwargs: keyword arguments of ``readout_class`` (``beta``, ``learn_beta``, ``readout``)
    """

    def __init__(
        self,
        in_features: int,
        out_features: int,
        readout_class: type[NonSpikingLIF] = NonSpikingLIF,
        readout_kwargs: dict[str, Any] | None = None,
    ):
        super().__init__()
        self.fc = nn.Linear(in_features, out_features)
        self.integrator = readout_class(**(readout_kwargs or {}))

    def forward(self, spikes: th.Tensor) -> th.Tensor:
        """
        :param spikes: ``(T, B, in)``
        :return: readout ``(B, out)`` of the membranes ``mem[t] = beta mem[t-1] + W spikes[t] + b``

        For the linear readouts ("last", "mean") the time weighting is applied to the spikes
        before the synapses, ``W (sum_t w_t spikes[t]) + b sum_t w_t``, which is the same sum
        computed with one T-th of the multiply-adds.  Attached probes receive the input spikes
        (and the synaptic currents ``I(t)`` when computed): the membrane from rest is zero at
        every step iff every ``I(t)`` is, which is what ``r_mem`` counts.
        """
        num_steps = spikes.shape[0]
        weights = self.integrator.readout_weights(num_steps, spikes.dtype)
        current: th.Tensor | None = None
        if weights is None:
            current = self.fc(spikes)
            out = self.integrator.forward_sequence(current)[0]
        else:
            time_weights, total = weights
            if num_steps == 1 and not total.requires_grad:  # one weight, beta^0 = 1: the product is the identity
                out = self.fc(spikes[0])
            else:
                trace = (time_weights @ spikes.reshape(num_steps, -1)).reshape(spikes.shape[1:])
                out = nn.functional.linear(trace, self.fc.weight, self.fc.bias * total)
        if self.activity_probes:
            # with the synaptic currents I(t) = W spikes(t) + b when they were computed
            self._emit(input=spikes, current=current, output=out)
        return out


class ReLULayer(ProbedModule):
    """Linear followed by ReLU (the ANN twin's hidden layer)."""

    def __init__(self, in_features: int, out_features: int):
        super().__init__()
        self.fc = nn.Linear(in_features, out_features)

    def forward(self, x: th.Tensor) -> th.Tensor:
        """:param x: ``(B, in)``; :return: ``(B, out)``, non-negative."""
        hidden = th.relu(self.fc(x))
        if self.activity_probes:
            self._emit(input=x, output=hidden)
        return hidden


class ReLUEncoder(nn.Module):
    """Stack of :class:`ReLULayer` of sizes ``hidden_sizes``."""

    def __init__(self, in_features: int, hidden_sizes: Sequence[int]):
        super().__init__()
        sizes = [in_features, *hidden_sizes]
        self.layers = nn.ModuleList(ReLULayer(n_in, n_out) for n_in, n_out in zip(sizes[:-1], sizes[1:], strict=True))
        self.out_features = sizes[-1]

    def forward(self, x: th.Tensor) -> th.Tensor:
        for layer in self.layers:
            x = layer(x)
        return x


class ActorCriticEncoder(nn.Module):
    """
    The policy's ``mlp_extractor``: an actor encoder and a critic encoder, or one shared encoder.

    :param actor: encoder of the actor (and of the critic when ``critic`` is ``None``)
    :param critic: separate encoder of the critic, ``None`` to share ``actor``
    """

    def __init__(self, actor: nn.Module, critic: nn.Module | None = None):
        super().__init__()
        self.actor = actor
        self.critic = critic
        self.latent_dim_pi = actor.out_features
        self.latent_dim_vf = (critic or actor).out_features

    @property
    def shared(self) -> bool:
        return self.critic is None

    def forward(self, features: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        latent_pi = self.actor(features)
        return latent_pi, latent_pi if self.critic is None else self.critic(features)

    def forward_actor(self, features: th.Tensor) -> th.Tensor:
        return self.actor(features)

    def forward_critic(self, features: th.Tensor) -> th.Tensor:
        return (self.actor if self.critic is None else self.critic)(features)
