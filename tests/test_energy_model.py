"""The executed energy count (sb3_snn.energy.snn_breakdown / ann_breakdown), counted by hand.

The tiny network: N0 = 3 inputs, N1 = 2 hidden neurons, N2 = 1 output, T = 2 time steps; the
observation x = (0.5, 0, -1) has two nonzero inputs (r_in = 2/3); the first hidden neuron's current
is 1.5 (it spikes at both steps), the second's 0 (silent): two spikes, r = 2 / (N1 T) = 0.5. The
ANN twin's first hidden unit is active, the second not: r_out = 0.5.

Memory: every memory of the tiny net holds less than 8 kB, so an access costs 10 pJ per 64 bits
(Horowitz's 8 kB figure): 5 pJ for 32 bits, 2.5 for 16, 1.25 for 8, 0.15625 for 1 bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_snn import ActivityRecorder, ANNPolicy, SNNPolicy
from sb3_snn.energy import (
    FP32,
    INT8,
    EnergyCosts,
    MemoryCosts,
    Precision,
    ann_breakdown,
    break_even_spike_rate,
    snn_breakdown,
)

SIZES, T, R_IN, R, R_OUT = (3, 2, 1), 2, 2 / 3, 0.5, 0.5
X = [0.5, 0.0, -1.0]
#: pJ per access of the tiny net's memories, by bits (10 pJ per 64 bits)
MEM = {32: 5.0, 16: 2.5, 8: 1.25, 1: 0.15625}


def _charges(breakdown):
    return [(c.layer, c.op, pytest.approx(c.count), pytest.approx(c.pj_each)) for c in breakdown.charges]


def _total(lines):
    return math.fsum(count * pj for _, _, count, pj in lines)


def _snn_by_hand(p: Precision, requant: bool):
    """(layer, op, count, pJ each) of one inference of the tiny SNN."""
    w, a, acc, st, out = (MEM[p.weight_bits], MEM[p.activation_bits], MEM[p.accumulator_bits], MEM[p.state_bits],
                          MEM[p.output_bits])
    mac = p.mult_pj + p.acc_add_pj
    lines = [
        ("hidden1", "mac", 4, mac),                    # 2 nonzero inputs x 2 neurons, current computed once
        ("hidden1", "bias", 2, p.acc_add_pj),
        ("hidden1", "input read", 3, a),               # every input is read (to find the zero)
        ("hidden1", "weight read", 4, w),              # one weight per MAC
        ("hidden1", "bias read", 2, acc),
        ("hidden1", "current write", 2, st),           # the held current, stored once
        ("hidden1", "current read", 4, st),            # read at each of T = 2 steps by 2 neurons
        ("hidden1", "leak", 4, p.state_mult_pj),       # 2 neurons x 2 steps
        ("hidden1", "integrate", 4, p.state_add_pj),
        ("hidden1", "threshold", 4, p.state_add_pj),
        ("hidden1", "reset", 2, p.state_add_pj),       # one per spike: 2 spikes
        ("hidden1", "state read", 4, st),
        ("hidden1", "state write", 4, st),
        ("hidden1", "spike write", 4, MEM[1]),
        ("output", "ac", 2, p.acc_add_pj),             # 2 delivered spikes x 1 target
        ("output", "bias", 2, p.acc_add_pj),           # once per step
        ("output", "leak", 2, p.state_mult_pj),
        ("output", "integrate", 2, p.state_add_pj),
    ]
    if requant:
        lines.append(("output", "requant", 1, p.requant_pj))
    lines += [
        ("output", "spike read", 4, MEM[1]),           # N1 spike bits per step
        ("output", "weight read", 2, w),               # one weight per delivered spike
        ("output", "bias read", 2, acc),
        ("output", "state read", 2, st),
        ("output", "state write", 2, st),
        ("output", "output write", 1, out),
    ]
    return lines


def _ann_by_hand(p: Precision, requant: bool):
    """(layer, op, count, pJ each) of one pass of the tiny ANN."""
    w, a, acc, out = MEM[p.weight_bits], MEM[p.activation_bits], MEM[p.accumulator_bits], MEM[p.output_bits]
    mac = p.mult_pj + p.acc_add_pj
    lines = [("hidden1", "mac", 4, mac), ("hidden1", "bias", 2, p.acc_add_pj), ("hidden1", "relu", 2, p.acc_add_pj)]
    if requant:
        lines.append(("hidden1", "requant", 2, p.requant_pj))
    lines += [("hidden1", "input read", 3, a), ("hidden1", "weight read", 4, w), ("hidden1", "bias read", 2, acc),
              ("hidden1", "activation write", 2, a),
              ("output", "mac", 1, mac),                # 1 active hidden unit x 1 output
              ("output", "bias", 1, p.acc_add_pj)]
    if requant:
        lines.append(("output", "requant", 1, p.requant_pj))
    lines += [("output", "input read", 2, a), ("output", "weight read", 1, w), ("output", "bias read", 1, acc),
              ("output", "output write", 1, out)]
    return lines


@pytest.mark.parametrize("precision, requant", [(FP32, False), (INT8, True)])
def test_tiny_snn_counted_by_hand(precision, requant):
    breakdown = snn_breakdown(SIZES, T, (R,), R_IN, EnergyCosts(precision))
    hand = _snn_by_hand(precision, requant)
    assert _charges(breakdown) == hand
    assert breakdown.energy_pj == pytest.approx(_total(hand))
    assert breakdown.precision == precision.name and breakdown.kind == "snn"


@pytest.mark.parametrize("precision, requant", [(FP32, False), (INT8, True)])
def test_tiny_ann_counted_by_hand(precision, requant):
    breakdown = ann_breakdown(SIZES, R_IN, (R_OUT,), EnergyCosts(precision))
    hand = _ann_by_hand(precision, requant)
    assert _charges(breakdown) == hand
    assert breakdown.energy_pj == pytest.approx(_total(hand))


def _delta_input_by_hand(p: Precision, sum_bits: int, sum_name: str):
    """The tiny first layer's synapses under delta coding: 1 of the 3 inputs sent (rate 1/3)."""
    a = MEM[p.activation_bits]
    return [
        ("hidden1", "delta compare", 6, p.acc_add_pj),     # a subtract and a compare per input
        ("hidden1", "mac", 2, p.mult_pj + p.acc_add_pj),   # 1 sent input x 2 targets
        ("hidden1", "input read", 3, a),
        ("hidden1", "sent input read", 3, a),              # the last sent value of each input
        ("hidden1", "sent input write", 1, a),             # the sent input's new value
        ("hidden1", "weight read", 2, MEM[p.weight_bits]),
        ("hidden1", f"{sum_name} read", 2, MEM[sum_bits]),  # the kept sum, updated in place
        ("hidden1", f"{sum_name} write", 2, MEM[sum_bits]),
    ]


@pytest.mark.parametrize("precision, requant", [(FP32, False), (INT8, True)])
def test_tiny_delta_coded_nets_counted_by_hand(precision, requant):
    """Delta coding changes only the first layer's synapses; the bias sits in the kept sum."""
    snn = snn_breakdown(SIZES, T, (R,), 1 / 3, EnergyCosts(precision), input_coding="delta")
    dense = _snn_by_hand(precision, requant)
    hand = (_delta_input_by_hand(precision, precision.state_bits, "current")
            + [line for line in dense if line[0] == "hidden1" and line[1] not in
               ("mac", "bias", "input read", "weight read", "bias read", "current write")]
            + [line for line in dense if line[0] == "output"])
    assert _charges(snn) == hand and snn.energy_pj == pytest.approx(_total(hand))
    assert snn.rates["input_coding"] == "delta"
    ann = ann_breakdown(SIZES, 1 / 3, (R_OUT,), EnergyCosts(precision), input_coding="delta")
    hand = (_delta_input_by_hand(precision, precision.accumulator_bits, "sum")
            + [("hidden1", "relu", 2, precision.acc_add_pj)]
            + ([("hidden1", "requant", 2, precision.requant_pj)] if requant else [])
            + [("hidden1", "activation write", 2, MEM[precision.activation_bits])]
            + [line for line in _ann_by_hand(precision, requant) if line[0] == "output"])
    assert _charges(ann) == hand and ann.energy_pj == pytest.approx(_total(hand))


def test_delta_coding_saves_in_both_nets_alike_and_rejects_unknown_codings():
    sizes = (58, 256, 7)
    for rate in (0.1, 0.5):
        snn_saved = (snn_breakdown(sizes, 5, (0.15,), 1.0).energy_nj
                     - snn_breakdown(sizes, 5, (0.15,), rate, input_coding="delta").energy_nj)
        ann_saved = (ann_breakdown(sizes, 1.0, (0.5,)).energy_nj
                     - ann_breakdown(sizes, rate, (0.5,), input_coding="delta").energy_nj)
        assert snn_saved > 0 and snn_saved == pytest.approx(ann_saved, rel=0.02)
    with pytest.raises(ValueError, match=r"input_coding must be one of \['dense', 'delta'\]"):
        snn_breakdown(sizes, 5, (0.15,), 1.0, input_coding="event")
    with pytest.raises(ValueError, match="input_coding"):
        ann_breakdown(sizes, 1.0, (0.5,), input_coding=None)


def test_tiny_totals_written_out():
    """The fp32 totals, summed by hand from the lines above (pJ)."""
    snn = snn_breakdown(SIZES, T, (R,), R_IN)
    compute = 4 * 4.6 + 2 * 0.9 + 4 * 3.7 + 4 * 0.9 + 4 * 0.9 + 2 * 0.9 + 2 * 0.9 + 2 * 0.9 + 2 * 3.7 + 2 * 0.9
    memory = (3 + 4 + 2 + 2 + 4 + 4 + 4) * 5 + 4 * 0.15625 + 4 * 0.15625 + (2 + 2 + 2 + 2 + 1) * 5
    assert snn.compute_nj == pytest.approx(compute * 1e-3) and snn.memory_nj == pytest.approx(memory * 1e-3)
    assert snn.energy_j == pytest.approx((compute + memory) * 1e-12)
    ann = ann_breakdown(SIZES, R_IN, (R_OUT,))
    assert ann.compute_nj == pytest.approx((4 * 4.6 + 2 * 0.9 + 2 * 0.9 + 4.6 + 0.9) * 1e-3)
    assert ann.memory_nj == pytest.approx((3 + 4 + 2 + 2 + 2 + 1 + 1 + 1) * 5 * 1e-3)
    assert set(snn.by_layer()) == set(ann.by_layer()) == {"hidden1", "output"}
    assert sum(snn.by_layer().values()) == pytest.approx(snn.energy_nj)
    assert sum(ann.by_op().values()) == pytest.approx(ann.energy_nj)
    assert snn.count("ac") == 2 and ann.count("mac") == 5 and ann.count("mac", "output") == 1
    table = snn.to_markdown()
    assert "| hidden1 | leak | compute | 4.0 |  | 3.7 | 0.015 |" in table and "**total**" in table


def _tiny_policies():
    """An SNNPolicy and an ANNPolicy of the tiny sizes with the weights of the module docstring."""
    obs_space = spaces.Box(-10, 10, (3,), np.float32)
    act_space = spaces.Box(-1, 1, (1,), np.float32)
    snn = SNNPolicy(obs_space, act_space, lambda _: 1e-3, hidden_sizes=[2], num_steps=T)
    ann = ANNPolicy(obs_space, act_space, lambda _: 1e-3, hidden_sizes=[2])
    with th.no_grad():
        for policy in (snn, ann):
            fc = policy.mlp_extractor.actor.layers[0].fc
            fc.weight.copy_(th.tensor([[1.0, 5.0, -1.0], [2.0, 3.0, 1.0]]))   # currents 1.5 and 0
            fc.bias.zero_()
    return snn, ann


@pytest.mark.parametrize("precision", [FP32, INT8])
def test_policies_count_the_known_spike_pattern(precision):
    snn, ann = _tiny_policies()
    obs = th.tensor([X])
    with ActivityRecorder().attach(snn) as snn_rec, ActivityRecorder().attach(ann) as ann_rec, th.no_grad():
        snn.get_distribution(obs)
        ann.get_distribution(obs)
    lif = snn_rec.activity_of(snn.mlp_extractor.actor.layers[0])
    assert lif.active_count.tolist() == [2.0, 0.0]        # the first neuron spikes at both steps
    costs = EnergyCosts(precision)
    assert _charges(snn.energy_breakdown(snn_rec, costs)) == _snn_by_hand(precision, precision is INT8)
    assert _charges(ann.energy_breakdown(ann_rec, costs)) == _ann_by_hand(precision, precision is INT8)
    dense = snn.dense_ann_breakdown(costs)
    assert dense.count("mac") == 3 * 2 + 2 * 1 and ann.dense_ann_breakdown() is None


def test_memory_can_be_left_out_and_mean_readout_costs_a_step_add():
    arithmetic = snn_breakdown(SIZES, T, (R,), R_IN, EnergyCosts(count_memory=False))
    assert {c.category for c in arithmetic.charges} == {"compute"} and arithmetic.memory_nj == 0
    mean = snn_breakdown(SIZES, T, (R,), R_IN, readout="mean")
    assert mean.energy_pj - snn_breakdown(SIZES, T, (R,), R_IN).energy_pj == pytest.approx(T * 1 * 0.9)


def test_sram_energy_interpolates_horowitz_points():
    memory = MemoryCosts()
    assert memory.word_pj(1024) == 10.0 and memory.word_pj(8 * 1024) == 10.0
    assert memory.word_pj(16 * 1024) == pytest.approx(10.0 * 2 ** 0.5)          # log-log between 8 kB and 32 kB
    assert memory.word_pj(32 * 1024) == pytest.approx(20.0)
    assert memory.word_pj(1024 * 1024) == pytest.approx(100.0) and memory.word_pj(1 << 30) == 100.0
    assert memory.access_pj(8, 1024) == pytest.approx(1.25)
    assert MemoryCosts(write_factor=2.0).access_pj(32, 1024, write=True) == pytest.approx(10.0)


def test_break_even_spike_rate_balances_the_two_counts():
    sizes, costs = (58, 256, 7), EnergyCosts(INT8)
    r_star = break_even_spike_rate(sizes, 1, 0.98, 0.48, costs)
    assert 0 < r_star < 1
    snn = snn_breakdown(sizes, 1, (r_star,), 0.98, costs).energy_pj
    assert snn == pytest.approx(ann_breakdown(sizes, 0.98, (0.48,), costs).energy_pj)
    # the first layers are charged alike: the input rate does not move the break-even
    assert break_even_spike_rate(sizes, 1, 0.3, 0.48, costs) == pytest.approx(r_star)
    with pytest.raises(ValueError, match="one hidden layer"):
        break_even_spike_rate((3, 4, 4, 1), 1, 1.0, 0.5)


@pytest.mark.parametrize("kwargs, name", [
    (dict(mult_pj=-1.0), "mult_pj"), (dict(acc_add_pj=float("nan")), "acc_add_pj"),
    (dict(state_mult_pj="1"), "state_mult_pj"), (dict(requant_pj=float("inf")), "requant_pj"),
    (dict(weight_bits=0), "weight_bits"), (dict(state_bits=16.5), "state_bits"), (dict(output_bits=True), "output_bits"),
    (dict(name=""), "name"),
])
def test_precision_rejects_bad_constants(kwargs, name):
    fields = dict(name="x", weight_bits=8, activation_bits=8, accumulator_bits=32, state_bits=16, output_bits=32,
                  mult_pj=0.2, acc_add_pj=0.1, state_mult_pj=0.4, state_add_pj=0.05)
    with pytest.raises(ValueError, match=name):
        Precision(**{**fields, **kwargs})


@pytest.mark.parametrize("kwargs, name", [
    (dict(sram_pj=()), "sram_pj"), (dict(sram_pj=((32768, 20.0), (8192, 10.0))), "sram_pj"),
    (dict(sram_pj=((8192, 0.0),)), "sram_pj"), (dict(sram_pj=(8192, 10.0)), "sram_pj"),
    (dict(word_bits=0), "word_bits"), (dict(write_factor=-1.0), "write_factor"),
])
def test_memory_costs_reject_bad_constants(kwargs, name):
    with pytest.raises(ValueError, match=name):
        MemoryCosts(**kwargs)


def test_costs_and_counts_reject_bad_arguments():
    with pytest.raises(ValueError, match="precision must be a Precision"):
        EnergyCosts(precision="fp32")
    with pytest.raises(ValueError, match="memory"):
        EnergyCosts(memory={})
    with pytest.raises(ValueError, match=r"precision must be one of \['fp32', 'int8'\]"):
        EnergyCosts.named("fp16")
    assert EnergyCosts.named("int8").precision is INT8
    with pytest.raises(ValueError, match="steps"):
        snn_breakdown(SIZES, 0, (R,), R_IN)
    with pytest.raises(ValueError, match=r"spike_rates\[0\]"):
        snn_breakdown(SIZES, T, (1.5,), R_IN)
    with pytest.raises(ValueError, match="input_rate"):
        ann_breakdown(SIZES, -0.1, (R_OUT,))
    with pytest.raises(ValueError, match="hidden_rates"):
        ann_breakdown(SIZES, R_IN, (R_OUT, R_OUT))
    with pytest.raises(ValueError, match="readout"):
        snn_breakdown(SIZES, T, (R,), R_IN, readout="sum")
    with pytest.raises(ValueError, match="costs"):
        ann_breakdown(SIZES, R_IN, (R_OUT,), costs=FP32)
