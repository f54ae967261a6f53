"""Activity instruments: what the energy model needs, measured on a running policy.

:class:`ActivityRecorder` attaches probes to the layers of an :class:`~sb3_snn.policy.SNNPolicy`
or :class:`~sb3_snn.policy.ANNPolicy` and, by default only while gradients are off (SB3's
rollouts and ``predict`` run under ``th.no_grad()``; PPO's training passes are not counted),
accumulates per layer:

* LIF layers: spike counts per neuron, summed over samples and time steps (optionally per
  sample: ``s_i^(b)``), hence the firing rate ``r`` (fraction of neurons spiking per step);
* N-LIF readouts: the fraction ``r_mem`` of (sample, neuron) pairs whose membrane is nonzero
  at some step (``sum_t |V_i(t)| > 0``);
* ReLU layers: the fraction ``r_out`` of hidden activations ``h > 0``;
* the first layer of each encoder: the fractions of observation inputs that are nonzero and
  positive (``r_in``);
* every layer: the fractions of dead neurons (never active) and saturated neurons (active at
  every step of every sample; for ReLU and N-LIF layers: always nonzero).

The probes only read tensors the layers computed (the readout probe additionally computes the
readout's synaptic currents); they change no result of the forward pass.  To keep the overhead
on a rollout small, a probe only keeps a reference to the tensors; they are reduced in batches
of up to :data:`FLUSH_CALLS` calls, and whenever a statistic is read.

.. code-block:: python

    with ActivityRecorder().attach(model.policy) as recorder:
        model.learn(2048)
    print(recorder.summary())
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import torch as th
from torch import nn

from sb3_snn.layers import NLIFReadout, ProbedModule, ReLUEncoder, ReLULayer, SpikingEncoder, SpikingLayer

#: A neuron is "dead" when its activity rate over the recording is <= this.
DEAD_RATE = 0.0
#: A neuron is "saturated" when its activity rate over the recording is >= this.
SATURATED_RATE = 1.0
#: Layer kinds.
KINDS = {SpikingLayer: "lif", NLIFReadout: "nlif", ReLULayer: "relu"}
#: Pending forward calls of a layer reduced together.
FLUSH_CALLS = 256
#: Pending tensor elements of a layer above which they are reduced at once.
FLUSH_ELEMENTS = 1 << 22


@dataclass
class LayerActivity:
    """
    Accumulated activity of one layer.

    :param name: module name inside the policy
    :param kind: ``"lif"``, ``"nlif"`` or ``"relu"``
    :param n_neurons: number of neurons of the layer
    :param track_input: whether input rates are recorded (first layer of an encoder: the observation)
    :param keep_per_sample: LIF only: keep each sample's spike counts ``s_i^(b)``
    :param dead_rate: rate at or below which a neuron counts as dead
    :param saturated_rate: rate at or above which a neuron counts as saturated
    """

    name: str
    kind: str
    n_neurons: int
    track_input: bool = False
    keep_per_sample: bool = False
    dead_rate: float = DEAD_RATE
    saturated_rate: float = SATURATED_RATE
    _calls: int = field(default=0, repr=False)
    _samples: int = field(default=0, repr=False)
    _events: int = field(default=0, repr=False)
    _steps: int = field(default=1, repr=False)
    _active_count: th.Tensor | None = field(default=None, repr=False)
    _input_nonzero: int = field(default=0, repr=False)
    _input_positive: int = field(default=0, repr=False)
    _input_elements: int = field(default=0, repr=False)
    _per_sample_counts: list[th.Tensor] = field(default_factory=list, repr=False)
    _pending: list[Any] = field(default_factory=list, repr=False)
    _pending_inputs: list[th.Tensor] = field(default_factory=list, repr=False)
    _pending_elements: int = field(default=0, repr=False)

    # -- recording
    def add(self, activity: th.Tensor, synapse: tuple[th.Tensor, th.Tensor] | None = None) -> None:
        """
        Record one forward call (kept by reference until the next :meth:`flush`).

        :param activity: spikes ``(T, B..., N)`` (LIF), readout synaptic currents ``(T, B..., N)``
            (N-LIF), or the readout's input spikes ``(T, B..., N_in)`` together with ``synapse``,
            or activations ``(B..., N)`` (ReLU)
        :param synapse: N-LIF only: ``(weight, bias)`` (a snapshot) turning ``activity`` spikes into
            the currents ``I(t) = W spikes(t) + b`` at flush time
        """
        self._pending.append(activity if synapse is None else (activity, synapse))
        self._pending_elements += activity.numel()
        if len(self._pending) >= FLUSH_CALLS or self._pending_elements >= FLUSH_ELEMENTS:
            self.flush()

    def add_input(self, inputs: th.Tensor) -> None:
        """Record the layer input of one call (copied: the caller may reuse its buffer)."""
        self._pending_inputs.append(inputs.detach().clone())

    def _relu_counts(self, pending: list[th.Tensor]) -> th.Tensor:
        """Per neuron, how many of the pending calls' samples were active (``> 0``); counts the calls."""
        self._calls += len(pending)
        parts = pending if all(a.dim() == 2 for a in pending) else [a.reshape(-1, self.n_neurons) for a in pending]
        flat = th.cat(parts)
        self._samples += flat.shape[0]
        self._events += flat.shape[0]
        return flat.gt(0).sum(0)

    def _sequence_counts(self, pending: list[th.Tensor]) -> th.Tensor:
        """Per neuron, the spikes (``lif``) or active samples (a readout) of the pending ``(T, B, N)``
        sequences, grouped by consecutive calls with the same number of time steps."""
        counts = None
        groups: list[list[th.Tensor]] = []
        for a in pending:
            if groups and groups[-1][0].shape[0] == a.shape[0]:
                groups[-1].append(a)
            else:
                groups.append([a])
        for group in groups:
            if not all(a.dim() == 3 for a in group):
                group = [a.reshape(a.shape[0], -1, self.n_neurons) for a in group]
            seq = th.cat(group, dim=1)
            self._calls += len(group)
            self._samples += seq.shape[1]
            if self.kind == "lif":
                self._steps = seq.shape[0]
                self._events += seq.shape[0] * seq.shape[1]
                per_sample = seq.sum(0)  # s_i^(b): spikes per sample, (B, N)
                if self.keep_per_sample:
                    self._per_sample_counts.append(per_sample.cpu())
                group_counts = per_sample.sum(0)
            else:
                self._events += seq.shape[1]
                # V(t) = sum_k beta^(t-k) I(k) from rest is zero at every step iff every I(k) is
                group_counts = seq.ne(0).any(0).sum(0)
            counts = group_counts if counts is None else counts + group_counts
        return counts

    def flush(self) -> None:
        """Reduce the pending tensors into the counts."""
        if self._pending:
            pending, self._pending, self._pending_elements = self._pending, [], 0
            with th.no_grad():
                pending = _readout_currents(pending)
                counts = self._relu_counts(pending) if self.kind == "relu" else self._sequence_counts(pending)
                counts = counts.to(th.float64)
                self._active_count = counts if self._active_count is None else self._active_count.add_(counts)
        if self._pending_inputs:
            pending_inputs = self._pending_inputs
            if not all(x.dim() == 2 for x in pending_inputs):
                pending_inputs = [x.reshape(x.shape[0], -1) for x in pending_inputs]
            inputs = th.cat(pending_inputs)
            self._pending_inputs = []
            self._input_nonzero += int(th.count_nonzero(inputs))
            self._input_positive += int(th.count_nonzero(inputs > 0))
            self._input_elements += inputs.numel()

    # -- counters
    @property
    def calls(self) -> int:
        """Recorded forward calls."""
        self.flush()
        return self._calls

    @property
    def samples(self) -> int:
        """Recorded samples (observations), summed over calls."""
        self.flush()
        return self._samples

    @property
    def events(self) -> int:
        """Activity opportunities per neuron: ``samples * T`` (LIF) or ``samples``."""
        self.flush()
        return self._events

    @property
    def steps(self) -> int:
        """Time steps per sample of the last call (T for LIF layers, 1 otherwise)."""
        self.flush()
        return self._steps

    # -- statistics
    @property
    def active_count(self) -> th.Tensor | None:
        """Per neuron ``(n_neurons,)`` float64: spikes summed over samples and steps (LIF), samples
        with a nonzero membrane (N-LIF), samples with ``h > 0`` (ReLU); ``None`` before recording."""
        self.flush()
        return self._active_count

    @property
    def neuron_rates(self) -> th.Tensor:
        """Activity rate of each neuron in [0, 1], ``(n_neurons,)``."""
        counts = self.active_count
        if counts is None or self.events == 0:
            return th.zeros(self.n_neurons, dtype=th.float64)
        return counts.detach().cpu() / (self.events)

    @property
    def rate(self) -> float:
        """Layer activity rate: r (LIF, per neuron and step), r_mem (N-LIF) or r_out (ReLU)."""
        return float(self.neuron_rates.mean())

    @property
    def dead_fraction(self) -> float:
        """Fraction of neurons whose rate is <= ``dead_rate`` (never active by default)."""
        return float((self.neuron_rates <= self.dead_rate).double().mean()) if self.events else 0.0

    @property
    def saturated_fraction(self) -> float:
        """Fraction of neurons whose rate is >= ``saturated_rate`` (always active by default)."""
        return float((self.neuron_rates >= self.saturated_rate).double().mean()) if self.events else 0.0

    @property
    def input_nonzero_rate(self) -> float:
        """Fraction of inputs that are nonzero (r_in counted as skippable multiplies); NaN if not tracked."""
        self.flush()
        return self._input_nonzero / self._input_elements if self._input_elements else math.nan

    @property
    def input_positive_rate(self) -> float:
        """Fraction of inputs that are > 0 (the paper's literal r_in); NaN if not tracked."""
        self.flush()
        return self._input_positive / self._input_elements if self._input_elements else math.nan

    @property
    def spike_counts(self) -> th.Tensor:
        """Per-sample spike counts ``s_i^(b)``, ``(samples, n_neurons)`` (needs ``keep_per_sample``)."""
        self.flush()
        if not self._per_sample_counts:
            return th.zeros(0, self.n_neurons)
        return th.cat(self._per_sample_counts)

    def summary(self) -> dict[str, Any]:
        """The statistics as a plain dict."""
        return {
            "kind": self.kind,
            "neurons": self.n_neurons,
            "samples": self.samples,
            "steps": self.steps,
            "rate": self.rate,
            "dead_fraction": self.dead_fraction,
            "saturated_fraction": self.saturated_fraction,
            "input_nonzero_rate": self.input_nonzero_rate,
            "input_positive_rate": self.input_positive_rate,
        }


def _readout_currents(pending: list[Any]) -> list[th.Tensor]:
    """Replace ``(spikes, (weight, bias))`` entries by the currents, batching calls that share a snapshot."""
    out: list[th.Tensor] = []
    group: list[th.Tensor] = []
    synapse: tuple[th.Tensor, th.Tensor] | None = None

    def close() -> None:
        if group:
            parts = group if all(a.dim() == 3 for a in group) else [a.reshape(a.shape[0], -1, a.shape[-1]) for a in group]
            spikes = th.cat(parts, dim=1)
            out.append(nn.functional.linear(spikes, *synapse))  # type: ignore[misc]
            group.clear()

    for entry in pending:
        if isinstance(entry, tuple):
            spikes, snapshot = entry
            if snapshot is not synapse or (group and group[0].shape[0] != spikes.shape[0]):
                close()
                synapse = snapshot
            group.append(spikes)
        else:
            close()
            out.append(entry)
    close()
    return out


class ActivityRecorder:
    """
    Records layer activity of an :class:`~sb3_snn.policy.SNNPolicy` / :class:`~sb3_snn.policy.ANNPolicy`.

    :param only_no_grad: record only forward passes run with gradients disabled (rollouts,
        ``predict``), not PPO's training passes
    :param keep_per_sample: also keep each sample's spike counts (memory grows with the recording)
    :param dead_rate: rate at or below which a neuron counts as dead
    :param saturated_rate: rate at or above which a neuron counts as saturated
    :param include_critic: also record the critic's own layers (its encoder when not shared,
        and ``value_net``); the energy model needs only the actor path
    """

    def __init__(
        self,
        only_no_grad: bool = True,
        keep_per_sample: bool = False,
        dead_rate: float = DEAD_RATE,
        saturated_rate: float = SATURATED_RATE,
        include_critic: bool = False,
    ):
        self.include_critic = include_critic
        self.only_no_grad = only_no_grad
        self.keep_per_sample = keep_per_sample
        self.dead_rate = dead_rate
        self.saturated_rate = saturated_rate
        self.layers: dict[str, LayerActivity] = {}
        self._by_module: dict[int, LayerActivity] = {}
        self._attached: list[tuple[ProbedModule, int]] = []
        # per readout: (weight/bias versions, snapshot of (weight, bias)) for the deferred currents
        self._synapses: dict[int, tuple[tuple[int, ...], tuple[th.Tensor, th.Tensor]]] = {}

    # -- attaching
    def attach(self, policy: nn.Module) -> ActivityRecorder:
        """Attach to every instrumented layer of ``policy`` (keeps earlier recordings)."""
        first_layers = {
            id(module.layers[0]) for module in policy.modules() if isinstance(module, (SpikingEncoder, ReLUEncoder))
        }
        skipped: set[int] = set()
        if not self.include_critic:
            extractor = getattr(policy, "mlp_extractor", None)
            critic_parts = [getattr(policy, "value_net", None), getattr(extractor, "critic", None)]
            skipped = {id(sub) for part in critic_parts if part is not None for sub in part.modules()}
        found = False
        for name, module in policy.named_modules():
            kind = KINDS.get(type(module))
            if kind is None:
                continue
            found = True
            if id(module) in skipped:
                continue
            if id(module) not in self._by_module:
                activity = self._new_activity(name, kind, module.fc.out_features, id(module) in first_layers)
                self.layers[name] = activity
                self._by_module[id(module)] = activity
            probe = self._probe_for(module, self._by_module[id(module)])
            self._attached.append((module, module.add_probe(probe)))
        if not found:
            raise ValueError(f"{type(policy).__name__} has no instrumented layers (use SNNPolicy or ANNPolicy)")
        return self

    def _new_activity(self, name: str, kind: str, n_neurons: int, track_input: bool) -> LayerActivity:
        keep = self.keep_per_sample and kind == "lif"
        return LayerActivity(name, kind, n_neurons, track_input, keep, self.dead_rate, self.saturated_rate)

    def detach(self) -> None:
        """Remove the probes (the recorded activity is kept)."""
        for module, key in self._attached:
            module.remove_probe(key)
        self._attached.clear()

    def __enter__(self) -> ActivityRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.detach()

    def reset(self) -> None:
        """Forget the recorded activity (stays attached)."""
        for activity in self.layers.values():
            fresh = self._new_activity(activity.name, activity.kind, activity.n_neurons, activity.track_input)
            activity.__dict__.update(fresh.__dict__)

    # -- access
    def activity_of(self, module: nn.Module) -> LayerActivity:
        """The :class:`LayerActivity` of an attached layer module."""
        try:
            return self._by_module[id(module)]
        except KeyError:
            raise ValueError(f"{type(module).__name__} is not a layer this recorder is attached to") from None

    def __getitem__(self, name: str) -> LayerActivity:
        return self.layers[name]

    def summary(self) -> dict[str, dict[str, Any]]:
        """Per layer name: kind, sizes, rate, dead and saturated fractions, input rates."""
        return {name: activity.summary() for name, activity in self.layers.items()}

    def _synapse_snapshot(self, module: nn.Module) -> tuple[th.Tensor, th.Tensor]:
        """The readout's ``(weight, bias)``, copied again only after they changed (e.g. a training phase)."""
        weight, bias = module.fc.weight, module.fc.bias
        key = (weight._version, bias._version, weight.data_ptr(), bias.data_ptr())
        cached = self._synapses.get(id(module))
        if cached is None or cached[0] != key:
            cached = (key, (weight.detach().clone(), bias.detach().clone()))
            self._synapses[id(module)] = cached
        return cached[1]

    # -- the probes
    def _probe_for(self, module: nn.Module, activity: LayerActivity) -> Callable[[nn.Module, dict[str, Any]], None]:
        only_no_grad = self.only_no_grad
        track_input = activity.track_input
        if activity.kind == "lif":
            key = "spikes"
        elif activity.kind == "relu":
            key = "output"
        else:
            key = ""

        def probe(module: nn.Module, tensors: dict[str, Any]) -> None:
            if only_no_grad and th.is_grad_enabled():
                return
            if track_input:
                activity.add_input(tensors["input"])
            if key:
                activity.add(tensors[key].detach())
            elif tensors.get("current") is not None:
                activity.add(tensors["current"].detach())
            else:  # currents computed at flush time from the spikes, with the synapses of this call
                activity.add(tensors["input"].detach(), self._synapse_snapshot(module))

        return probe
