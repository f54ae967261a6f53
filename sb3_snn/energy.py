"""Energy of one inference of the SNN policy and its ANN twin: what it executes, and the paper's model.

Two conventions (:data:`ENERGY_CONVENTIONS`):

* ``"executed"`` (this package's default): every operation and memory access one inference
  executes, counted by the same rules for both networks (:func:`snn_breakdown`,
  :func:`ann_breakdown`), at the costs of an :class:`EnergyCosts` (Horowitz, ISSCC 2014, 45 nm) in
  float32 (:data:`FP32`) or int8 (:data:`INT8`). The result, an :class:`EnergyBreakdown`, holds one
  :class:`Charge` per layer and kind of operation or access and prints as a table.
* ``"paper"``: the paper's eqs. (7)-(8) as printed (:func:`snn_energy`, :func:`ann_energy`):
  arithmetic only, the first layer's multiplies gated by the hidden layer's output spike rate, the
  same ``B T`` on both sides, ``alpha_m`` = 4.6 pJ (``mac_pj``) and ``alpha_a`` = 0.9 pJ (``ac_pj``):

.. code-block:: text

    E_SNN = B T [ N1 r (N0 a_m + (N0 - 1) a_a)  +  N2 r_mem N1 a_a ]
    E_ANN = B T [ N1 r_in (N0 a_m + (N0 - 1) a_a)  +  N2 r_out (N1 a_m + (N1 - 1) a_a) ]

Energies are returned in joules (1 pJ = 1e-12 J); every figure per inference the package prints or
logs is in nJ. ``docs/energy.md`` gives the counting rules, the constants' sources and the
measured breakdowns.
"""

from __future__ import annotations

import itertools
import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from sb3_snn.activity import ActivityRecorder

#: Energy of one multiply (the paper's alpha_m), pJ: the paper's value (it cites 45 nm figures).
MAC_PJ = 4.6
#: Energy of one addition / accumulate (the paper's alpha_a), pJ: the paper's value.
AC_PJ = 0.9
#: Joules per picojoule.
JOULES_PER_PJ = 1e-12
#: Nanojoules per joule: every energy per inference this package prints or logs is in nJ.
NJ_PER_J = 1e9
#: Nanojoules per picojoule.
NJ_PER_PJ = 1e-3
#: Millijoules per joule: the unit of the paper's table (the energy of B inferences).
MJ_PER_J = 1e3
#: What the paper's estimates leave out.
MEMORY_CAVEAT = "arithmetic only: memory access (weights, activations, membrane state) is not counted"
#: How the ANN's input activity is measured: "nonzero" (x != 0, a skippable MAC) or "positive" (x > 0).
INPUT_RATE_KINDS = ("nonzero", "positive")
#: How one inference is charged (:func:`inference_figures`, ``docs/energy.md``), the default first:
#:
#: * ``"executed"``: what one inference executes, the same rules for both networks
#:   (:func:`snn_breakdown`, :func:`ann_breakdown`): a multiply-accumulate per nonzero real-valued
#:   input, an accumulate per delivered spike, every neuron state update per time step, every
#:   memory access; float32 and int8 (:data:`PRECISIONS`).
#: * ``"paper"``: eqs. (7)-(8) as printed. Both networks are charged the same ``B T`` (so per time
#:   step of the SNN against one pass of the ANN), with the paper's definitions: ``r`` the hidden
#:   spike rate, ``r_mem`` the readout's active rate, ``r_in`` the fraction of inputs ``> 0``,
#:   ``r_out`` the fraction of hidden ReLU units ``> 0``; arithmetic only.
ENERGY_CONVENTIONS = ("executed", "paper")


# ---------------------------------------------------------------------------- the executed count: costs


def _check_pj(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not (value >= 0.0 and math.isfinite(value)):
        raise ValueError(f"{name} must be a finite number >= 0 (pJ), got {value!r}")
    return float(value)


def _check_bits(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
        raise ValueError(f"{name} must be an integer >= 1 (bits), got {value!r}")
    return int(value)


@dataclass(frozen=True)
class Precision:
    """
    The number format of one inference: bit widths of what is stored and the energy of each arithmetic
    operation on it (45 nm figures; :data:`FP32` and :data:`INT8` name their sources).

    :param name: a label, e.g. ``"fp32"``, ``"int8"``
    :param weight_bits: bits per stored weight
    :param activation_bits: bits per real-valued input of a layer (observation, ReLU activation)
    :param accumulator_bits: bits per bias and per multiply-accumulate sum
    :param state_bits: bits per stored neuron state (LIF / LI membrane, the SNN's held input current)
    :param output_bits: bits per action output written for the action distribution
    :param mult_pj: one weight x activation multiply, pJ
    :param acc_add_pj: one add into an accumulator (a MAC's add, a spike's accumulate, a bias, a
        ReLU's compare), pJ
    :param state_mult_pj: one multiply on a neuron state (the leak ``beta * v``), pJ
    :param state_add_pj: one add or compare on a neuron state (integrate, threshold, reset), pJ
    :param requant_pj: one rescale of an integer layer's output to the next format (int8 only; 0 for
        a float format, which has none), pJ
    """

    name: str
    weight_bits: int
    activation_bits: int
    accumulator_bits: int
    state_bits: int
    output_bits: int
    mult_pj: float
    acc_add_pj: float
    state_mult_pj: float
    state_add_pj: float
    requant_pj: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"name must be a non-empty string, got {self.name!r}")
        for name in ("weight_bits", "activation_bits", "accumulator_bits", "state_bits", "output_bits"):
            _check_bits(name, getattr(self, name))
        for name in ("mult_pj", "acc_add_pj", "state_mult_pj", "state_add_pj", "requant_pj"):
            object.__setattr__(self, name, _check_pj(name, getattr(self, name)))


#: float32 throughout (Horowitz, ISSCC 2014, 45 nm): fp32 multiply 3.7 pJ, fp32 add 0.9 pJ.
FP32 = Precision("fp32", weight_bits=32, activation_bits=32, accumulator_bits=32, state_bits=32, output_bits=32,
                 mult_pj=3.7, acc_add_pj=0.9, state_mult_pj=3.7, state_add_pj=0.9)
#: int8 weights and activations, 32-bit accumulators and biases, 16-bit neuron state, a float32
#: action output. Horowitz (ISSCC 2014, 45 nm): int8 multiply 0.2 pJ; int32 add 0.1 pJ (the
#: accumulator's width, not the int8 add's 0.03 pJ); int16 add 0.05 pJ; int32 multiply 3.1 pJ (the
#: rescale of an int32 sum, as in integer-only inference). The leak multiplies the 16-bit membrane by
#: an 8-bit ``beta``: 0.4 pJ, the int8 multiply scaled by the operand widths' product (16 x 8 / 8 x 8;
#: Horowitz's 32-bit / 8-bit multiply ratio, 3.1 / 0.2 = 15.5, is close to that rule's 16).
INT8 = Precision("int8", weight_bits=8, activation_bits=8, accumulator_bits=32, state_bits=16, output_bits=32,
                 mult_pj=0.2, acc_add_pj=0.1, state_mult_pj=0.4, state_add_pj=0.05, requant_pj=3.1)
#: The precisions the package reports, by name.
PRECISIONS = {"fp32": FP32, "int8": INT8}

#: SRAM energy per 64-bit access by capacity (Horowitz, ISSCC 2014, 45 nm): 8 kB 10 pJ, 32 kB 20 pJ,
#: 1 MB 100 pJ, as ``(capacity in bytes, pJ)``.
SRAM_PJ_PER_64_BITS = ((8 * 1024, 10.0), (32 * 1024, 20.0), (1024 * 1024, 100.0))


@dataclass(frozen=True)
class MemoryCosts:
    """
    Energy of on-chip SRAM accesses.

    An access of ``bits`` bits to a memory of ``capacity`` bytes costs ``bits / word_bits`` times the
    energy of one ``word_bits`` access, which is interpolated log-log between the ``sram_pj`` points
    (held at the first point below it and at the last above it). A write costs ``write_factor``
    times a read (Horowitz gives reads; 1.0 assumes equal).

    :param sram_pj: ``((capacity_bytes, pJ per word access), ...)``, capacities increasing
    :param word_bits: bits per access of the ``sram_pj`` figures
    :param write_factor: energy of a write over a read of the same size
    """

    sram_pj: tuple[tuple[int, float], ...] = SRAM_PJ_PER_64_BITS
    word_bits: int = 64
    write_factor: float = 1.0

    def __post_init__(self) -> None:
        try:
            points = tuple((p[0], p[1]) for p in self.sram_pj if len(p) == 2)
            ok = bool(points) and len(points) == len(self.sram_pj)
            capacities = [_check_bits("capacity", c) for c, _ in points]
            energies = [_check_pj("energy", e) for _, e in points]
        except (TypeError, ValueError):
            ok = False
        else:
            ok = ok and all(a < b for a, b in itertools.pairwise(capacities)) and all(e > 0 for e in energies)
        if not ok:
            raise ValueError("sram_pj must be a non-empty sequence of (capacity in bytes >= 1, pJ > 0) pairs with "
                             f"increasing capacities, got {self.sram_pj!r}")
        object.__setattr__(self, "sram_pj", tuple((int(c), float(e)) for c, e in points))
        _check_bits("word_bits", self.word_bits)
        object.__setattr__(self, "write_factor", _check_pj("write_factor", self.write_factor))

    def word_pj(self, capacity_bytes: float) -> float:
        """Energy of one ``word_bits`` read from a memory of ``capacity_bytes``, pJ."""
        points = self.sram_pj
        if capacity_bytes <= points[0][0]:
            return points[0][1]
        for (c0, e0), (c1, e1) in itertools.pairwise(points):
            if capacity_bytes <= c1:
                slope = math.log(e1 / e0) / math.log(c1 / c0)
                return e0 * (capacity_bytes / c0) ** slope
        return points[-1][1]

    def access_pj(self, bits: int, capacity_bytes: float, write: bool = False) -> float:
        """Energy of one access of ``bits`` bits to a memory of ``capacity_bytes``, pJ."""
        return bits / self.word_bits * self.word_pj(capacity_bytes) * (self.write_factor if write else 1.0)


@dataclass(frozen=True)
class EnergyCosts:
    """
    Every constant of the executed count, in one place.

    :param precision: the number format (:data:`FP32`, :data:`INT8` or your own :class:`Precision`)
    :param memory: SRAM access energies
    :param count_memory: charge memory accesses (``False``: arithmetic only, for comparison)
    """

    precision: Precision = FP32
    memory: MemoryCosts = field(default_factory=MemoryCosts)
    count_memory: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.precision, Precision):
            raise ValueError(f"precision must be a Precision (e.g. FP32, INT8), got {self.precision!r}")
        if not isinstance(self.memory, MemoryCosts):
            raise ValueError(f"memory must be a MemoryCosts, got {self.memory!r}")
        if not isinstance(self.count_memory, bool):
            raise ValueError(f"count_memory must be True or False, got {self.count_memory!r}")

    @classmethod
    def named(cls, precision: str, **kwargs: Any) -> EnergyCosts:
        """The costs at one of :data:`PRECISIONS` by name (``"fp32"``, ``"int8"``)."""
        if precision not in PRECISIONS:
            raise ValueError(f"precision must be one of {list(PRECISIONS)}, got {precision!r}")
        return cls(PRECISIONS[precision], **kwargs)


# ---------------------------------------------------------------------------- the executed count: breakdown

#: The categories of a :class:`Charge`.
CATEGORIES = ("compute", "memory")


@dataclass(frozen=True)
class Charge:
    """
    One kind of operation or memory access of one layer, per inference.

    :param layer: the layer (``"hidden1"`` ... , ``"output"``)
    :param op: what is executed (``"mac"``, ``"ac"``, ``"leak"``, ``"weight read"`` ...)
    :param category: ``"compute"`` or ``"memory"``
    :param count: how many per inference (an expected value where it depends on activity)
    :param pj_each: energy of one, pJ
    :param bits: bits per access (memory charges; ``None`` for arithmetic)
    """

    layer: str
    op: str
    category: str
    count: float
    pj_each: float
    bits: int | None = None

    @property
    def energy_pj(self) -> float:
        """``count * pj_each``, pJ."""
        return self.count * self.pj_each


@dataclass(frozen=True)
class EnergyBreakdown:
    """
    The executed energy of one inference, per layer and kind of operation.

    :param kind: ``"snn"`` or ``"ann"``
    :param precision: the :class:`Precision`'s name
    :param charges: every charge, layer by layer (input layer first)
    :param rates: the activity rates the counts come from
    """

    kind: str
    precision: str
    charges: tuple[Charge, ...]
    rates: dict[str, Any] = field(default_factory=dict)

    @property
    def energy_pj(self) -> float:
        """Total, pJ."""
        return math.fsum(c.energy_pj for c in self.charges)

    @property
    def energy_j(self) -> float:
        """Total, J."""
        return self.energy_pj * JOULES_PER_PJ

    @property
    def energy_nj(self) -> float:
        """Total, nJ."""
        return self.energy_pj * NJ_PER_PJ

    def category_nj(self, category: str) -> float:
        """The total of one of :data:`CATEGORIES`, nJ."""
        if category not in CATEGORIES:
            raise ValueError(f"category must be one of {list(CATEGORIES)}, got {category!r}")
        return math.fsum(c.energy_pj for c in self.charges if c.category == category) * NJ_PER_PJ

    @property
    def compute_nj(self) -> float:
        """Arithmetic, nJ."""
        return self.category_nj("compute")

    @property
    def memory_nj(self) -> float:
        """Memory accesses, nJ."""
        return self.category_nj("memory")

    @property
    def layers(self) -> tuple[str, ...]:
        """The layer names, in order."""
        return tuple(dict.fromkeys(c.layer for c in self.charges))

    def by_layer(self) -> dict[str, float]:
        """Energy per layer, nJ."""
        return {name: math.fsum(c.energy_pj for c in self.charges if c.layer == name) * NJ_PER_PJ
                for name in self.layers}

    def by_op(self) -> dict[str, float]:
        """Energy per kind of operation or access over all layers, nJ."""
        ops = dict.fromkeys(c.op for c in self.charges)
        return {op: math.fsum(c.energy_pj for c in self.charges if c.op == op) * NJ_PER_PJ for op in ops}

    def count(self, op: str, layer: str | None = None) -> float:
        """How many ``op`` one inference executes (in ``layer``, or in all)."""
        return math.fsum(c.count for c in self.charges if c.op == op and layer in (None, c.layer))

    def to_markdown(self) -> str:
        """One line per charge (layer, op, count, bits, pJ each, nJ), a subtotal per layer, the totals."""
        lines = [f"{self.kind.upper()}, {self.precision}: {self.energy_nj:.2f} nJ per inference "
                 f"(compute {self.compute_nj:.2f} nJ, memory {self.memory_nj:.2f} nJ)", "",
                 "| layer | operation | kind | count | bits | pJ each | nJ |", "|---|---|---|---:|---:|---:|---:|"]
        totals = self.by_layer()
        for name in self.layers:
            for c in self.charges:
                if c.layer == name:
                    lines.append(f"| {name} | {c.op} | {c.category} | {c.count:,.1f} | "
                                 f"{'' if c.bits is None else c.bits} | {c.pj_each:.4g} | {c.energy_pj * NJ_PER_PJ:.3f} |")
            lines.append(f"| **{name}** | | | | | | **{totals[name]:.3f}** |")
        lines.append(f"| **total** | | | | | | **{self.energy_nj:.3f}** |")
        return "\n".join(lines) + "\n"


def _check_count_inputs(layer_sizes: Sequence[int], rates: Sequence[float], rates_name: str,
                        input_rate: float, costs: object) -> None:
    _check_layers(layer_sizes, rates, rates_name)
    _check_rate("input_rate", input_rate)
    if not isinstance(costs, EnergyCosts):
        raise ValueError(f"costs must be an EnergyCosts, got {costs!r}")


class _Ledger:
    """Collects the charges of one count (memory charges only when ``costs.count_memory``)."""

    def __init__(self, layer_sizes: Sequence[int], costs: EnergyCosts, buffer_bits: float):
        self.p, self.costs, self.charges = costs.precision, costs, []
        p = self.p
        weight_bits = sum(n_in * n_out * p.weight_bits + n_out * p.accumulator_bits
                          for n_in, n_out in itertools.pairwise(layer_sizes))
        #: bytes of the weight memory (every weight and bias of the path) and of the data buffer
        self.weight_bytes, self.buffer_bytes = weight_bits / 8, buffer_bits / 8

    def op(self, layer: str, op: str, count: float, pj_each: float) -> None:
        self.charges.append(Charge(layer, op, "compute", float(count), pj_each))

    def read(self, layer: str, op: str, count: float, bits: int, weights: bool = False, write: bool = False) -> None:
        if self.costs.count_memory:
            capacity = self.weight_bytes if weights else self.buffer_bytes
            self.charges.append(Charge(layer, op, "memory", float(count),
                                       self.costs.memory.access_pj(bits, capacity, write), bits))

    def write(self, layer: str, op: str, count: float, bits: int) -> None:
        self.read(layer, op, count, bits, write=True)

    def requant(self, layer: str, count: float) -> None:
        if self.p.requant_pj > 0:
            self.op(layer, "requant", count, self.p.requant_pj)


#: The readouts of the SNN's LI output layer that :func:`snn_breakdown` counts.
LI_READOUTS = ("last", "mean", "max")
#: How the first layer receives the observation (:func:`snn_breakdown`, :func:`ann_breakdown`):
#:
#: * ``"dense"``: every inference computes its weighted sum ``W x + b`` afresh, a MAC per nonzero
#:   input (``input_rate`` the nonzero fraction);
#: * ``"delta"``: send-on-delta coding across control steps (:mod:`sb3_snn.delta`): the layer keeps
#:   its sum ``W x_hat + b`` and the last sent value ``x_hat`` of each input; an inference compares
#:   every input with its ``x_hat`` and sends those that moved by more than a threshold, each a MAC
#:   per target into the kept sum (``input_rate`` the sent fraction).
INPUT_CODINGS = ("dense", "delta")


def _check_input_coding(input_coding: object) -> str:
    if input_coding not in INPUT_CODINGS:
        raise ValueError(f"input_coding must be one of {list(INPUT_CODINGS)}, got {input_coding!r}")
    return str(input_coding)


def _charge_delta_input(ledger: _Ledger, layer: str, n_in: int, n: int, sent_rate: float, sum_bits: int,
                        sum_name: str) -> None:
    """The first layer's synapses under ``"delta"`` coding (:data:`INPUT_CODINGS`): per input a read
    of it and of its last sent value, a subtract and a compare; per sent input its new value written
    and a MAC per target into the kept sum; the kept sum (``n`` values of ``sum_bits``, the bias in
    it) read and written once."""
    p = ledger.p
    macs = sent_rate * n_in * n
    ledger.op(layer, "delta compare", 2 * n_in, p.acc_add_pj)
    ledger.op(layer, "mac", macs, p.mult_pj + p.acc_add_pj)
    ledger.read(layer, "input read", n_in, p.activation_bits)
    ledger.read(layer, "sent input read", n_in, p.activation_bits)
    ledger.write(layer, "sent input write", sent_rate * n_in, p.activation_bits)
    ledger.read(layer, "weight read", macs, p.weight_bits, weights=True)
    ledger.read(layer, f"{sum_name} read", n, sum_bits)
    ledger.write(layer, f"{sum_name} write", n, sum_bits)


def snn_breakdown(layer_sizes: Sequence[int], steps: int, spike_rates: Sequence[float], input_rate: float = 1.0,
                  costs: EnergyCosts | None = None, readout: str = "last", input_coding: str = "dense"
                  ) -> EnergyBreakdown:
    """
    What one inference of the SNN executes (observation held for ``steps`` time steps), per layer.

    ``hidden1`` (real-valued input): its input current ``I = W x + b``, once per inference:
    ``r_in N0 N1`` MACs (one per nonzero input and target), ``N1`` bias adds; then per step and
    neuron a leak (``beta v``, a state multiply), an integrate (``+ I``), a threshold compare, and a
    reset (a state add) per emitted spike. ``hidden<l>`` (l >= 2, spike input): an accumulate per
    delivered spike and target, a bias add, a leak, an integrate and a compare per step and
    neuron, a reset per spike. ``output`` (LI readout): an accumulate per delivered spike and
    target, a bias add, a leak and an integrate per step and neuron (``"mean"`` / ``"max"`` one
    more state add per step and neuron), one rescale per output (int formats).

    Memory (an access per value; each weight is read where its MAC or accumulate runs):
    ``hidden1`` reads its ``N0`` inputs, ``r_in N0 N1`` weights and ``N1`` biases and writes its
    current once, then per step reads the current and the membrane, writes the membrane and a
    1-bit spike per neuron; a spiking layer reads the ``N_{l-1}`` input spike bits per step, a
    weight per delivered spike and target, its biases per step; the readout likewise, then writes
    ``N2`` outputs. Weights and biases live in one SRAM of their total size, the rest in a data
    buffer of what it holds (:class:`MemoryCosts`).

    With ``input_coding="delta"`` the held input current is kept across inferences and ``hidden1``'s
    synapses are charged as :data:`INPUT_CODINGS` says (its per-step current reads and LIF updates
    are unchanged).

    :param layer_sizes: ``(N0, N1, ..., N_L, N2)``
    :param steps: T, time steps per inference
    :param spike_rates: ``(r_1, ..., r_L)``, fraction of each hidden layer's neurons spiking per step
    :param input_rate: r_in, fraction of nonzero observation inputs (``"dense"``) or of inputs sent
        (``"delta"``)
    :param costs: the constants (default :class:`EnergyCosts`, float32)
    :param readout: the LI readout (:data:`LI_READOUTS`)
    :param input_coding: how the first layer receives the observation (:data:`INPUT_CODINGS`)
    :return: the breakdown of one inference
    """
    costs = EnergyCosts() if costs is None else costs
    steps = _check_size("steps", steps)
    _check_count_inputs(layer_sizes, spike_rates, "spike_rates", input_rate, costs)
    if readout not in LI_READOUTS:
        raise ValueError(f"readout must be one of {list(LI_READOUTS)}, got {readout!r}")
    delta = _check_input_coding(input_coding) == "delta"
    sizes, p, T = [int(n) for n in layer_sizes], costs.precision, steps
    hidden = sizes[1:-1]
    buffer_bits = (sizes[0] * p.activation_bits * (2 if delta else 1) + hidden[0] * p.state_bits
                   + sum(n * (p.state_bits + 1) for n in hidden) + sizes[-1] * (p.state_bits + p.output_bits))
    ledger = _Ledger(sizes, costs, buffer_bits)
    spikes_in = 0.0
    for index, (n_in, n) in enumerate(zip(sizes[:-2], hidden, strict=True)):
        name, rate = f"hidden{index + 1}", float(spike_rates[index])
        if index == 0 and delta:
            _charge_delta_input(ledger, name, n_in, n, input_rate, p.state_bits, "current")
            ledger.read(name, "current read", T * n, p.state_bits)
        elif index == 0:
            macs = input_rate * n_in * n
            ledger.op(name, "mac", macs, p.mult_pj + p.acc_add_pj)
            ledger.op(name, "bias", n, p.acc_add_pj)
            ledger.read(name, "input read", n_in, p.activation_bits)
            ledger.read(name, "weight read", macs, p.weight_bits, weights=True)
            ledger.read(name, "bias read", n, p.accumulator_bits, weights=True)
            ledger.write(name, "current write", n, p.state_bits)
            ledger.read(name, "current read", T * n, p.state_bits)
        else:
            acs = spikes_in * n
            ledger.op(name, "ac", acs, p.acc_add_pj)
            ledger.op(name, "bias", T * n, p.acc_add_pj)
            ledger.read(name, "spike read", T * n_in, 1)
            ledger.read(name, "weight read", acs, p.weight_bits, weights=True)
            ledger.read(name, "bias read", T * n, p.accumulator_bits, weights=True)
        spikes = rate * n * T
        ledger.op(name, "leak", T * n, p.state_mult_pj)
        ledger.op(name, "integrate", T * n, p.state_add_pj)
        ledger.op(name, "threshold", T * n, p.state_add_pj)
        ledger.op(name, "reset", spikes, p.state_add_pj)
        ledger.read(name, "state read", T * n, p.state_bits)
        ledger.write(name, "state write", T * n, p.state_bits)
        ledger.write(name, "spike write", T * n, 1)
        spikes_in = spikes
    n_in, n = sizes[-2], sizes[-1]
    acs = spikes_in * n
    ledger.op("output", "ac", acs, p.acc_add_pj)
    ledger.op("output", "bias", T * n, p.acc_add_pj)
    ledger.op("output", "leak", T * n, p.state_mult_pj)
    ledger.op("output", "integrate", T * n, p.state_add_pj)
    if readout != "last":
        ledger.op("output", f"readout ({readout})", T * n, p.state_add_pj)
    ledger.requant("output", n)
    ledger.read("output", "spike read", T * n_in, 1)
    ledger.read("output", "weight read", acs, p.weight_bits, weights=True)
    ledger.read("output", "bias read", T * n, p.accumulator_bits, weights=True)
    ledger.read("output", "state read", T * n, p.state_bits)
    ledger.write("output", "state write", T * n, p.state_bits)
    ledger.write("output", "output write", n, p.output_bits)
    rates = {"T": T, "r_in": float(input_rate), "spike_rates": tuple(float(r) for r in spike_rates),
             "input_coding": input_coding}
    return EnergyBreakdown("snn", p.name, tuple(ledger.charges), rates)


def ann_breakdown(layer_sizes: Sequence[int], input_rate: float, hidden_rates: Sequence[float],
                  costs: EnergyCosts | None = None, input_coding: str = "dense") -> EnergyBreakdown:
    """
    What one inference (one pass) of the ANN twin executes, by the rules of :func:`snn_breakdown`.

    Layer ``l`` (``hidden<l>``, then ``output``): ``rho N_{l-1} N_l`` MACs, one per nonzero input
    and target (``rho = r_in`` for the observation, the previous layer's ReLU activity ``r_out``
    after), ``N_l`` bias adds; a hidden layer adds a ReLU compare per unit; in an int format each
    layer rescales its ``N_l`` sums once. Memory: the layer reads its ``N_{l-1}`` inputs, a weight
    per MAC and its ``N_l`` biases and writes its ``N_l`` outputs (activations; the action outputs
    at ``output_bits``).

    With ``input_coding="delta"`` the first layer keeps its pre-activation sum (``N1`` values at
    ``accumulator_bits``) across inferences and its synapses are charged as :data:`INPUT_CODINGS`
    says; its ReLU, rescale and activation write are unchanged.

    :param layer_sizes: ``(N0, N1, ..., N_L, N2)``
    :param input_rate: r_in, fraction of nonzero observation inputs (``"dense"``) or of inputs sent
        (``"delta"``)
    :param hidden_rates: ``(r_out_1, ..., r_out_L)``, fraction of each hidden layer's units ``> 0``
    :param costs: the constants (default :class:`EnergyCosts`, float32)
    :param input_coding: how the first layer receives the observation (:data:`INPUT_CODINGS`)
    :return: the breakdown of one inference
    """
    costs = EnergyCosts() if costs is None else costs
    _check_count_inputs(layer_sizes, hidden_rates, "hidden_rates", input_rate, costs)
    delta = _check_input_coding(input_coding) == "delta"
    sizes, p = [int(n) for n in layer_sizes], costs.precision
    buffer_bits = sizes[0] * p.activation_bits + sum(sizes[1:-1]) * p.activation_bits + sizes[-1] * p.output_bits
    if delta:
        buffer_bits += sizes[0] * p.activation_bits + sizes[1] * p.accumulator_bits
    ledger = _Ledger(sizes, costs, buffer_bits)
    gates = [float(input_rate), *(float(r) for r in hidden_rates)]
    for index, (n_in, n) in enumerate(itertools.pairwise(sizes)):
        last = index == len(sizes) - 2
        name = "output" if last else f"hidden{index + 1}"
        if index == 0 and delta:
            _charge_delta_input(ledger, name, n_in, n, gates[0], p.accumulator_bits, "sum")
            ledger.op(name, "relu", n, p.acc_add_pj)
            ledger.requant(name, n)
            ledger.write(name, "activation write", n, p.activation_bits)
            continue
        macs = gates[index] * n_in * n
        ledger.op(name, "mac", macs, p.mult_pj + p.acc_add_pj)
        ledger.op(name, "bias", n, p.acc_add_pj)
        if not last:
            ledger.op(name, "relu", n, p.acc_add_pj)
        ledger.requant(name, n)
        ledger.read(name, "input read", n_in, p.activation_bits)
        ledger.read(name, "weight read", macs, p.weight_bits, weights=True)
        ledger.read(name, "bias read", n, p.accumulator_bits, weights=True)
        if last:
            ledger.write(name, "output write", n, p.output_bits)
        else:
            ledger.write(name, "activation write", n, p.activation_bits)
    rates = {"r_in": float(input_rate), "hidden_rates": tuple(gates[1:]), "input_coding": input_coding}
    return EnergyBreakdown("ann", p.name, tuple(ledger.charges), rates)


def break_even_spike_rate(layer_sizes: Sequence[int], steps: int, input_rate: float, ann_hidden_rate: float,
                          costs: EnergyCosts | None = None, readout: str = "last") -> float:
    """
    The hidden spike rate ``r*`` at which one SNN inference (:func:`snn_breakdown`, one hidden
    layer) costs what one pass of its ANN twin costs (:func:`ann_breakdown`, ReLU activity
    ``ann_hidden_rate``), both at the same ``input_rate`` and ``costs``.

    The SNN's energy is affine in its rate, ``E(r) = E(0) + r (E(1) - E(0))``, so
    ``r* = (E_ANN - E(0)) / (E(1) - E(0))``. The SNN is cheaper below ``r*``; ``r* < 0`` means no
    rate makes it cheaper. The first layers of both nets are charged alike, so ``r*`` does not
    depend on ``input_rate``.

    :param layer_sizes: ``(N0, N1, N2)``
    :return: ``r*`` (a fraction; may lie outside [0, 1])
    """
    if len(layer_sizes) != 3:
        raise ValueError(f"layer_sizes must be (N0, N1, N2) (one hidden layer), got {layer_sizes!r}")
    e0 = snn_breakdown(layer_sizes, steps, (0.0,), input_rate, costs, readout).energy_pj
    e1 = snn_breakdown(layer_sizes, steps, (1.0,), input_rate, costs, readout).energy_pj
    ann = ann_breakdown(layer_sizes, input_rate, (ann_hidden_rate,), costs).energy_pj
    return (ann - e0) / (e1 - e0)


# ---------------------------------------------------------------------------- the paper's model (eqs. (7)-(8))


@dataclass(frozen=True)
class OpCounts:
    """
    The paper's operation counts of one layer (or a sum of layers), expected values given the rates.

    :param macs: operations charged ``mac_pj`` each (multiplies of real-valued inputs)
    :param acs: operations charged ``ac_pj`` each (additions; for spike inputs these are the
        synaptic operations, one per delivered spike)
    """

    macs: float = 0.0
    acs: float = 0.0

    def energy(self, mac_pj: float = MAC_PJ, ac_pj: float = AC_PJ) -> float:
        """:return: energy in joules."""
        return (self.macs * mac_pj + self.acs * ac_pj) * JOULES_PER_PJ

    def __add__(self, other: OpCounts) -> OpCounts:
        return OpCounts(self.macs + other.macs, self.acs + other.acs)

    def scaled(self, factor: float) -> OpCounts:
        return OpCounts(self.macs * factor, self.acs * factor)


@dataclass(frozen=True)
class EnergyEstimate:
    """
    The paper's energy estimate of a network (eqs. (7)-(8)): per-layer operation counts and the total.

    :param kind: ``"snn"`` or ``"ann"``
    :param layers: operation counts per synaptic layer (input layer first, readout last)
    :param mac_pj: energy per multiply used, pJ
    :param ac_pj: energy per addition used, pJ
    :param rates: the activity rates the estimate was computed from
    :param note: what is not counted
    """

    kind: str
    layers: tuple[OpCounts, ...]
    mac_pj: float = MAC_PJ
    ac_pj: float = AC_PJ
    rates: dict[str, Any] = field(default_factory=dict)
    note: str = MEMORY_CAVEAT

    @property
    def ops(self) -> OpCounts:
        """Total operation counts."""
        total = OpCounts()
        for layer in self.layers:
            total = total + layer
        return total

    @property
    def layer_energy_j(self) -> tuple[float, ...]:
        """Energy per layer, J."""
        return tuple(layer.energy(self.mac_pj, self.ac_pj) for layer in self.layers)

    @property
    def energy_j(self) -> float:
        """Total energy, J."""
        return self.ops.energy(self.mac_pj, self.ac_pj)


# ---------------------------------------------------------------------------- validation


def _check_size(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    return int(value)


def _check_rate(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not (0.0 <= value <= 1.0):
        raise ValueError(f"{name} must be a number in [0, 1], got {value!r}")
    return float(value)


def _check_energy_per_op(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not (value >= 0.0 and math.isfinite(value)):
        raise ValueError(f"{name} must be a finite number >= 0 (pJ), got {value!r}")
    return float(value)


def _check_layers(layer_sizes: Sequence[int], rates: Sequence[float], rates_name: str) -> None:
    if len(layer_sizes) < 3:
        raise ValueError(f"layer_sizes must be (N0, N1, ..., N_out) with at least one hidden layer, got {layer_sizes!r}")
    for i, size in enumerate(layer_sizes):
        _check_size(f"layer_sizes[{i}]", size)
    if len(rates) != len(layer_sizes) - 2:
        raise ValueError(f"{rates_name} needs one rate per hidden layer ({len(layer_sizes) - 2}), got {len(rates)}")
    for i, rate in enumerate(rates):
        _check_rate(f"{rates_name}[{i}]", rate)


def _dense_dot(n_in: int) -> OpCounts:
    """One dot product over ``n_in`` real inputs: ``n_in`` multiplies and ``n_in - 1`` additions."""
    return OpCounts(macs=float(n_in), acs=float(n_in - 1))


# ---------------------------------------------------------------------------- per-layer counts


def snn_layer_ops(
    batch_size: int,
    steps: int,
    layer_sizes: Sequence[int],
    spike_rates: Sequence[float],
    out_active_rate: float,
) -> tuple[OpCounts, ...]:
    """
    Per-layer operation counts of the SNN, the paper's formula generalized to several LIF layers.

    Layer 1 (real-valued input): ``B T N1 r_1 (N0 MACs + (N0 - 1) ACs)``; spiking layer ``l >= 2``:
    ``B T N_l r_l N_{l-1} ACs``; N-LIF readout: ``B T N_out r_mem N_L ACs``.  As in the paper,
    each layer is gated by its own activity (``r_l`` / ``r_mem``).  With one hidden layer this is
    exactly :func:`snn_energy`'s formula.

    :param batch_size: B, number of samples (inferences)
    :param steps: T, time steps per sample
    :param layer_sizes: ``(N0, N1, ..., N_L, N_out)``
    :param spike_rates: ``(r_1, ..., r_L)``, fraction of each hidden layer's neurons spiking per step
    :param out_active_rate: r_mem, fraction of readout neurons with nonzero membrane over the T steps
    """
    _check_size("batch_size", batch_size)
    _check_size("steps", steps)
    _check_layers(layer_sizes, spike_rates, "spike_rates")
    _check_rate("out_active_rate", out_active_rate)
    samples = float(batch_size) * float(steps)
    n0, n1 = layer_sizes[0], layer_sizes[1]
    layers = [_dense_dot(n0).scaled(samples * n1 * spike_rates[0])]
    for k in range(2, len(layer_sizes) - 1):
        layers.append(OpCounts(acs=samples * layer_sizes[k] * spike_rates[k - 1] * layer_sizes[k - 1]))
    layers.append(OpCounts(acs=samples * layer_sizes[-1] * out_active_rate * layer_sizes[-2]))
    return tuple(layers)


def ann_layer_ops(
    batch_size: int,
    steps: int,
    layer_sizes: Sequence[int],
    in_active_rate: float,
    hidden_active_rates: Sequence[float],
) -> tuple[OpCounts, ...]:
    """
    Per-layer operation counts of the ANN twin, the paper's formula generalized to several ReLU layers.

    Layer ``l`` (``l = 1 .. L+1``): ``B T N_l rho_{l-1} (N_{l-1} MACs + (N_{l-1} - 1) ACs)`` where
    ``rho_0 = r_in`` and ``rho_l`` is hidden layer ``l``'s fraction of nonzero activations (as in
    the paper, a layer's work is gated by the activity of its input).

    :param batch_size: B, number of samples (inferences)
    :param steps: T, passes per sample (1 for one inference)
    :param layer_sizes: ``(N0, N1, ..., N_L, N_out)``
    :param in_active_rate: r_in, fraction of active (nonzero) inputs
    :param hidden_active_rates: ``(r_out_1, ..., r_out_L)``, fraction of nonzero hidden activations
    """
    _check_size("batch_size", batch_size)
    _check_size("steps", steps)
    _check_layers(layer_sizes, hidden_active_rates, "hidden_active_rates")
    _check_rate("in_active_rate", in_active_rate)
    samples = float(batch_size) * float(steps)
    gates = [in_active_rate, *hidden_active_rates]
    return tuple(
        _dense_dot(layer_sizes[k - 1]).scaled(samples * layer_sizes[k] * gates[k - 1]) for k in range(1, len(layer_sizes))
    )


def snn_estimate(
    batch_size: int,
    steps: int,
    layer_sizes: Sequence[int],
    spike_rates: Sequence[float],
    out_active_rate: float,
    mac_pj: float = MAC_PJ,
    ac_pj: float = AC_PJ,
) -> EnergyEstimate:
    """:func:`snn_layer_ops` with energies, as an :class:`EnergyEstimate`."""
    layers = snn_layer_ops(batch_size, steps, layer_sizes, spike_rates, out_active_rate)
    rates = {"spike_rates": tuple(spike_rates), "out_active_rate": out_active_rate}
    return EnergyEstimate("snn", layers, _check_energy_per_op("mac_pj", mac_pj), _check_energy_per_op("ac_pj", ac_pj), rates)


def ann_estimate(
    batch_size: int,
    steps: int,
    layer_sizes: Sequence[int],
    in_active_rate: float,
    hidden_active_rates: Sequence[float],
    mac_pj: float = MAC_PJ,
    ac_pj: float = AC_PJ,
) -> EnergyEstimate:
    """:func:`ann_layer_ops` with energies, as an :class:`EnergyEstimate`."""
    layers = ann_layer_ops(batch_size, steps, layer_sizes, in_active_rate, hidden_active_rates)
    rates = {"in_active_rate": in_active_rate, "hidden_active_rates": tuple(hidden_active_rates)}
    return EnergyEstimate("ann", layers, _check_energy_per_op("mac_pj", mac_pj), _check_energy_per_op("ac_pj", ac_pj), rates)


# ---------------------------------------------------------------------------- the paper's formulas


def snn_energy(
    batch_size: int,
    steps: int,
    n0: int,
    n1: int,
    n2: int,
    spike_rate: float,
    out_active_rate: float,
    mac_pj: float = MAC_PJ,
    ac_pj: float = AC_PJ,
) -> float:
    """
    ``E_SNN = B T [ N1 r (N0 a_m + (N0 - 1) a_a) + N2 r_mem N1 a_a ]``.

    :param batch_size: B
    :param steps: T
    :param n0: N0, inputs
    :param n1: N1, LIF neurons
    :param n2: N2, N-LIF readout neurons
    :param spike_rate: r in [0, 1], fraction of hidden neurons spiking per step
    :param out_active_rate: r_mem in [0, 1], fraction of readout neurons with nonzero membrane
    :param mac_pj: a_m, pJ per multiply
    :param ac_pj: a_a, pJ per addition
    :return: energy in joules
    """
    return snn_estimate(batch_size, steps, (n0, n1, n2), (spike_rate,), out_active_rate, mac_pj, ac_pj).energy_j


def ann_energy(
    batch_size: int,
    steps: int,
    n0: int,
    n1: int,
    n2: int,
    in_active_rate: float,
    hidden_active_rate: float,
    mac_pj: float = MAC_PJ,
    ac_pj: float = AC_PJ,
) -> float:
    """
    ``E_ANN = B T [ N1 r_in (N0 a_m + (N0 - 1) a_a) + N2 r_out (N1 a_m + (N1 - 1) a_a) ]``.

    :param in_active_rate: r_in in [0, 1], fraction of active inputs
    :param hidden_active_rate: r_out in [0, 1], fraction of hidden activations > 0
    :return: energy in joules (other parameters as in :func:`snn_energy`)
    """
    return ann_estimate(batch_size, steps, (n0, n1, n2), in_active_rate, (hidden_active_rate,), mac_pj, ac_pj).energy_j


def energy_saving(e_snn: float, e_ann: float) -> float:
    """
    Fraction of the ANN's energy saved by the SNN: ``1 - e_snn / e_ann`` (0.6569 for the paper's table).

    :raises ValueError: unless ``e_ann > 0`` and ``e_snn >= 0``
    """
    if isinstance(e_ann, bool) or not isinstance(e_ann, numbers.Real) or not e_ann > 0:
        raise ValueError(f"e_ann must be a number > 0, got {e_ann!r}")
    if isinstance(e_snn, bool) or not isinstance(e_snn, numbers.Real) or not e_snn >= 0:
        raise ValueError(f"e_snn must be a number >= 0, got {e_snn!r}")
    return 1.0 - e_snn / e_ann


# ---------------------------------------------------------------------------- from measured activity


def check_input_rate(input_rate: str) -> str:
    """``input_rate`` if it is one of :data:`INPUT_RATE_KINDS`, else a ``ValueError`` naming them."""
    if input_rate not in INPUT_RATE_KINDS:
        raise ValueError(f"input_rate must be one of {list(INPUT_RATE_KINDS)}, got {input_rate!r}")
    return input_rate


def check_convention(convention: str) -> str:
    """``convention`` if it is one of :data:`ENERGY_CONVENTIONS`, else a ``ValueError`` naming them."""
    if convention not in ENERGY_CONVENTIONS:
        raise ValueError(f"convention must be one of {list(ENERGY_CONVENTIONS)}, got {convention!r}")
    return convention


def policy_breakdown(recorder: ActivityRecorder, policy: Any, costs: EnergyCosts | None = None) -> EnergyBreakdown:
    """
    The executed energy of one inference of ``policy`` (its ``energy_breakdown``: an
    :class:`~sb3_snn.policy.SNNPolicy` from each actor LIF layer's spike rate and its first layer's
    nonzero-input rate, an :class:`~sb3_snn.policy.ANNPolicy` from its nonzero-input and ReLU rates),
    from the rates ``recorder`` measured.

    :param costs: the constants (default: float32, :class:`EnergyCosts`)
    """
    breakdown = getattr(policy, "energy_breakdown", None)
    if breakdown is None:
        raise ValueError(f"policy must count its own operations (an SNNPolicy or ANNPolicy), got {type(policy).__name__}")
    return breakdown(recorder, costs)


def inference_estimate(
    recorder: ActivityRecorder,
    policy: Any,
    convention: str = "executed",
    mac_pj: float = MAC_PJ,
    ac_pj: float = AC_PJ,
    costs: EnergyCosts | None = None,
) -> EnergyBreakdown | EnergyEstimate:
    """
    The energy of one inference (``B = 1``) of ``policy`` under ``convention``, from the rates
    ``recorder`` measured (see :data:`ENERGY_CONVENTIONS`).

    ``"executed"``: :func:`policy_breakdown` at ``costs`` (an :class:`EnergyBreakdown`). ``"paper"``:
    eqs. (7)-(8) at ``mac_pj`` and ``ac_pj`` with both nets over one time step (the common factor ``B
    T`` set to 1), the ANN's ``r_in`` the inputs ``> 0`` (an :class:`EnergyEstimate`). Both have
    ``energy_j``.
    """
    check_convention(convention)
    if convention == "executed":
        return policy_breakdown(recorder, policy, costs)
    return estimate_policy_energy(recorder, policy, batch_size=1, steps=1, mac_pj=mac_pj, ac_pj=ac_pj,
                                  input_rate="positive")


def _executed_key(precision: str) -> str:
    """``executed`` for float32, ``executed_<precision>`` for the others (figure names)."""
    return "executed" if precision == "fp32" else f"executed_{precision}"


def inference_figures(recorder: ActivityRecorder, policy: Any, mac_pj: float = MAC_PJ, ac_pj: float = AC_PJ
                      ) -> dict[str, float]:
    """
    One inference of ``policy``, every way, as flat named figures (for a summary or a CSV row), the
    executed count first: ``energy/executed_nJ``, ``energy/executed_memory_nJ``,
    ``energy/executed_macs`` and ``energy/executed_acs`` (float32), the same with ``executed_int8``
    (int8, :data:`PRECISIONS`), then ``energy/paper_nJ``, ``energy/paper_macs`` and
    ``energy/paper_acs`` (eqs. (7)-(8)); the rates they come from (``energy/T``, ``energy/r`` and
    ``energy/r_mem`` for the SNN, ``energy/r_in_nonzero``, ``energy/r_in_positive`` and
    ``energy/r_out`` for the ANN), and the policy's own activity figures.
    """
    figures: dict[str, float] = {}
    for name, precision in PRECISIONS.items():
        breakdown = policy_breakdown(recorder, policy, EnergyCosts(precision))
        key = _executed_key(name)
        figures[f"energy/{key}_nJ"] = breakdown.energy_nj
        figures[f"energy/{key}_memory_nJ"] = breakdown.memory_nj
        figures[f"energy/{key}_macs"] = breakdown.count("mac")
        figures[f"energy/{key}_acs"] = breakdown.count("ac")
    paper = inference_estimate(recorder, policy, "paper", mac_pj, ac_pj)
    figures["energy/paper_nJ"] = paper.energy_j * NJ_PER_J
    figures["energy/paper_macs"] = paper.ops.macs
    figures["energy/paper_acs"] = paper.ops.acs
    steps, rate, out_rate = policy.table_rates(recorder)
    figures["energy/T"] = float(steps)
    if policy.energy_kind == "snn":
        figures["energy/r"], figures["energy/r_mem"] = rate, out_rate
    else:
        first = recorder.activity_of(policy.mlp_extractor.actor.layers[0])
        figures["energy/r_in_nonzero"], figures["energy/r_in_positive"] = first.input_nonzero_rate, first.input_positive_rate
        figures["energy/r_out"] = out_rate
    figures.update(policy.activity_figures(recorder))
    return figures


def rollout_figures(recorder: ActivityRecorder, policy: Any
                    ) -> tuple[dict[str, float], dict[str, EnergyBreakdown | EnergyEstimate]]:
    """
    What a training loop logs per rollout: the policy's activity figures and one inference's energy
    (``kind`` the policy's :attr:`energy_kind`), the executed count first:
    ``energy/<kind>_nJ_per_inference``, ``energy/<kind>_memory_nJ_per_inference``,
    ``energy/<kind>_macs_per_inference`` and ``energy/<kind>_acs_per_inference`` (float32),
    ``energy/<kind>_int8_nJ_per_inference``, then the paper's ``energy/paper_<kind>_nJ`` (one time
    step of the SNN, one pass of the ANN).

    :return: the figures, and the estimates by name: ``"fp32"`` and ``"int8"`` (:class:`EnergyBreakdown`),
        ``"paper"`` (:class:`EnergyEstimate`)
    """
    figures = policy.activity_figures(recorder)
    kind = policy.energy_kind
    estimates: dict[str, EnergyBreakdown | EnergyEstimate] = {
        name: policy_breakdown(recorder, policy, EnergyCosts(precision)) for name, precision in PRECISIONS.items()}
    fp32 = estimates["fp32"]
    figures[f"energy/{kind}_nJ_per_inference"] = fp32.energy_nj
    figures[f"energy/{kind}_memory_nJ_per_inference"] = fp32.memory_nj
    figures[f"energy/{kind}_macs_per_inference"] = fp32.count("mac")
    figures[f"energy/{kind}_acs_per_inference"] = fp32.count("ac")
    figures[f"energy/{kind}_int8_nJ_per_inference"] = estimates["int8"].energy_nj
    estimates["paper"] = inference_estimate(recorder, policy, "paper")
    figures[f"energy/paper_{kind}_nJ"] = estimates["paper"].energy_j * NJ_PER_J
    return figures, estimates


def dense_ann_estimates(policy: Any) -> dict[str, EnergyBreakdown | EnergyEstimate]:
    """The dense bound of the ANN of an SNN policy's size (``r_in = r_out = 1``), every way:
    ``"fp32"``, ``"int8"`` (:class:`EnergyBreakdown`) and ``"paper"`` (:class:`EnergyEstimate`)."""
    return {"fp32": policy.dense_ann_breakdown(EnergyCosts(FP32)), "int8": policy.dense_ann_breakdown(EnergyCosts(INT8)),
            "paper": policy.dense_ann_estimate()}


def comparison_figures(recorder: ActivityRecorder, policy: Any,
                       ann: dict[str, EnergyBreakdown | EnergyEstimate] | None = None) -> dict[str, float]:
    """:func:`rollout_figures` and, for an SNN policy, the comparison with an ANN of its size:
    ``energy/ann_nJ_per_inference``, ``energy/ann_int8_nJ_per_inference``,
    ``energy/ann_macs_per_inference``, ``energy/ann_measured``, ``energy/saving`` and
    ``energy/saving_int8`` (``1 - E_SNN / E_ANN``, executed count), ``energy/paper_ann_nJ`` and
    ``energy/paper_saving`` (the paper's). What :class:`sb3_snn.callbacks.EnergyCallback` logs.

    :param ann: the ANN's estimates (as :func:`dense_ann_estimates` gives them) measured on a twin;
        ``None``: the dense bound of :func:`dense_ann_estimates` (``energy/ann_measured`` 0)
    """
    figures, own = rollout_figures(recorder, policy)
    if policy.dense_ann_breakdown() is None:   # the policy is the ANN
        return figures
    measured = ann is not None
    ann = ann if measured else dense_ann_estimates(policy)
    figures["energy/ann_nJ_per_inference"] = ann["fp32"].energy_nj
    figures["energy/ann_int8_nJ_per_inference"] = ann["int8"].energy_nj
    figures["energy/ann_macs_per_inference"] = ann["fp32"].count("mac")
    figures["energy/ann_measured"] = float(measured)
    figures["energy/saving"] = energy_saving(own["fp32"].energy_j, ann["fp32"].energy_j)
    figures["energy/saving_int8"] = energy_saving(own["int8"].energy_j, ann["int8"].energy_j)
    figures["energy/paper_ann_nJ"] = ann["paper"].energy_j * NJ_PER_J
    figures["energy/paper_saving"] = energy_saving(own["paper"].energy_j, ann["paper"].energy_j)
    return figures


def estimate_policy_energy(
    recorder: ActivityRecorder,
    policy: Any,
    batch_size: int | None = None,
    steps: int | None = None,
    mac_pj: float = MAC_PJ,
    ac_pj: float = AC_PJ,
    input_rate: str = "nonzero",
) -> EnergyEstimate:
    """
    Energy of a policy's actor path from the rates an :class:`~sb3_snn.activity.ActivityRecorder` measured.

    The policy counts its own operations (``policy.energy_estimate``): an
    :class:`~sb3_snn.policy.SNNPolicy` from ``r_l`` of each actor LIF layer and ``r_mem`` of
    ``action_net``, an :class:`~sb3_snn.policy.ANNPolicy` from ``r_in`` of the first layer's input
    and ``r_out`` of each hidden layer.  Layer sizes come from ``policy.actor_layer_sizes``.

    :param recorder: a recorder that was attached to ``policy`` while it ran
    :param policy: a policy with ``energy_estimate`` (``SNNPolicy``, ``ANNPolicy``)
    :param batch_size: B (default: the observations the actor processed while recorded: the
        ``action_net`` calls for the SNN, the first actor layer's for the ANN, which with a shared
        encoder also counts the critic-only value bootstraps)
    :param steps: T (default: ``policy.num_steps`` for the SNN, 1 for the ANN: energy per inference)
    :param input_rate: ANN only, ``"nonzero"`` (x != 0, default) or ``"positive"`` (x > 0, the
        paper's literal definition; undercounts MACs for negative inputs)
    """
    estimate = getattr(policy, "energy_estimate", None)
    if estimate is None:
        raise ValueError(f"policy must count its own operations (an SNNPolicy or ANNPolicy), got {type(policy).__name__}")
    return estimate(recorder, batch_size=batch_size, steps=steps, mac_pj=mac_pj, ac_pj=ac_pj, input_rate=input_rate)
