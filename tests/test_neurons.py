"""LIF / N-LIF dynamics against hand-computed sequences, surrogate gradients, fused time loop."""

import itertools
import math

import pytest
import torch as th

from sb3_snn.neurons import LIF, NonSpikingLIF, lif_rate
from sb3_snn.surrogate import ATan, FastSigmoid, heaviside

# beta = 0.5, threshold = 1 and inputs that are binary fractions, so every value below is exact.
INPUTS = [1.25, 1.25, 1.25, 0.0, 0.5]
# subtract: mem[t] = 0.5 mem[t-1] + x[t] - spk[t-1]
#   t0: 0 + 1.25 = 1.25 -> spike | t1: 0.625 + 1.25 - 1 = 0.875 | t2: 0.4375 + 1.25 = 1.6875 -> spike
#   t3: 0.84375 + 0 - 1 = -0.15625 | t4: -0.078125 + 0.5 = 0.421875
SUBTRACT_MEM = [1.25, 0.875, 1.6875, -0.15625, 0.421875]
SUBTRACT_SPK = [1.0, 0.0, 1.0, 0.0, 0.0]
# zero: mem[t] = 0.5 (1 - spk[t-1]) mem[t-1] + x[t]
#   t0: 1.25 -> spike | t1: 0 + 1.25 -> spike | t2: 1.25 -> spike | t3: 0 + 0 = 0 | t4: 0 + 0.5
ZERO_MEM = [1.25, 1.25, 1.25, 0.0, 0.5]
ZERO_SPK = [1.0, 1.0, 1.0, 0.0, 0.0]


def run_steps(lif: LIF, inputs: th.Tensor, mem: th.Tensor | None = None) -> tuple[th.Tensor, th.Tensor]:
    spikes, mems = [], []
    for x in inputs:
        spk, mem = lif(x, mem)
        spikes.append(spk)
        mems.append(mem)
    return th.stack(spikes), th.stack(mems)


@pytest.mark.parametrize(
    "reset_mechanism, expected_mem, expected_spk",
    [("subtract", SUBTRACT_MEM, SUBTRACT_SPK), ("zero", ZERO_MEM, ZERO_SPK)],
)
def test_lif_matches_hand_computed_sequence(reset_mechanism, expected_mem, expected_spk):
    lif = LIF(beta=0.5, threshold=1.0, reset_mechanism=reset_mechanism)
    inputs = th.tensor(INPUTS).reshape(5, 1)
    spk, mem = run_steps(lif, inputs)
    assert mem.flatten().tolist() == expected_mem
    assert spk.flatten().tolist() == expected_spk
    # the fused time loop gives exactly the same sequence
    spk_seq, mem_seq = lif.forward_sequence(inputs)
    assert mem_seq.flatten().tolist() == expected_mem
    assert spk_seq.flatten().tolist() == expected_spk


def test_lif_constant_current_and_threshold_is_strict():
    lif = LIF(beta=0.5, threshold=1.0)
    # a membrane exactly at threshold does not spike (H(0) = 0, as snnTorch)
    spk, mem = lif(th.tensor([1.0]))
    assert spk.item() == 0.0 and mem.item() == 1.0
    # constant current 1.25 for 3 steps == the first three steps of the sequence above
    spikes = lif.spike_train(th.tensor([1.25]), num_steps=3)
    assert spikes.flatten().tolist() == SUBTRACT_SPK[:3]


def test_lif_state_is_explicit_and_not_shared():
    a, b = LIF(), LIF()
    x = th.randn(4, 8)
    first = a(x)
    b(th.randn(4, 8))  # another instance, other input
    a(th.randn(4, 8))  # the same instance, other input
    again = a(x)
    assert all(th.equal(u, v) for u, v in zip(first, again, strict=True))
    # continuing from a given state equals running the longer sequence
    seq = th.randn(6, 4, 8)
    spk_all, mem_all = a.forward_sequence(seq)
    _, mem_half = a.forward_sequence(seq[:3])
    spk_rest, mem_rest = a.forward_sequence(seq[3:], mem=mem_half[-1])
    assert th.equal(spk_all[3:], spk_rest) and th.allclose(mem_all[3:], mem_rest)


def test_non_spiking_lif_and_readouts():
    inputs = th.tensor([1.0, 2.0, -1.0, 0.5]).reshape(4, 1)
    # mem = [1, 0.5 + 2, 1.25 - 1, 0.125 + 0.5]
    expected = [1.0, 2.5, 0.25, 0.625]
    nlif = NonSpikingLIF(beta=0.5)
    mem, mems = None, []
    for x in inputs:
        mem = nlif(x, mem)
        mems.append(mem)
    assert th.stack(mems).flatten().tolist() == expected
    assert nlif.integrate(inputs).flatten().tolist() == expected
    for readout, value in (("last", 0.625), ("mean", (1.0 + 2.5 + 0.25 + 0.625) / 4), ("max", 2.5)):
        out, mem_seq = NonSpikingLIF(beta=0.5, readout=readout).forward_sequence(inputs)
        assert out.item() == pytest.approx(value)
        assert mem_seq.flatten().tolist() == expected
    # linear readouts as time weights: "last" -> beta^(T-1-t), sum = 1 + .5 + .25 + .125
    weights, total = NonSpikingLIF(beta=0.5, readout="last").readout_weights(4)
    assert weights.tolist() == [0.125, 0.25, 0.5, 1.0] and total.item() == 1.875
    assert NonSpikingLIF(readout="max").readout_weights(4) is None


def test_surrogate_forward_is_heaviside():
    x = th.tensor([-2.0, -1e-6, 0.0, 1e-6, 3.0])
    expected = [0.0, 0.0, 0.0, 1.0, 1.0]
    assert heaviside(x).tolist() == expected
    assert ATan.apply(x, 2.0).tolist() == expected
    assert FastSigmoid.apply(x, 25.0).tolist() == expected


@pytest.mark.parametrize("slope", [2.0, 5.0])
def test_atan_gradient_formula(slope):
    x = th.linspace(-2, 2, 41, dtype=th.float64, requires_grad=True)
    ATan.apply(x, slope).sum().backward()
    expected = (slope / 2) / (1 + (math.pi / 2 * slope * x.detach()) ** 2)
    assert th.allclose(x.grad, expected)
    assert x.grad[20].item() == pytest.approx(slope / 2)  # peak at x = 0


@pytest.mark.parametrize("slope", [25.0, 4.0])
def test_fast_sigmoid_gradient_formula(slope):
    x = th.linspace(-2, 2, 41, dtype=th.float64, requires_grad=True)
    FastSigmoid.apply(x, slope).sum().backward()
    expected = 1 / (slope * x.detach().abs() + 1) ** 2
    assert th.allclose(x.grad, expected)


def test_lif_uses_the_chosen_surrogate_and_slope():
    cur = th.tensor([0.9, 1.1], dtype=th.float64, requires_grad=True)
    lif = LIF(threshold=1.0, spike_grad="fast_sigmoid", slope=10.0).double()
    spk, _ = lif(cur)
    spk.sum().backward()
    assert th.allclose(cur.grad, 1 / (10 * th.tensor([0.1, 0.1], dtype=th.float64) + 1) ** 2)


CASES = list(itertools.product(("subtract", "zero"), ("atan", "fast_sigmoid"), (False, True), (True, False), (False, True)))


@pytest.mark.parametrize("reset_mechanism, spike_grad, learn, constant, with_mem", CASES)
def test_fused_time_loop_matches_step_by_step(reset_mechanism, spike_grad, learn, constant, with_mem):
    """Values and gradients (input, initial state, beta, threshold) of the hand-written BPTT."""
    gen = th.Generator().manual_seed(7)
    steps = 6
    lif = LIF(
        beta=[0.8, 0.6, 0.95, 0.5],
        threshold=[0.7, 1.0, 0.5, 0.9] if learn else 0.7,
        spike_grad=spike_grad,
        reset_mechanism=reset_mechanism,
        learn_beta=learn,
        learn_threshold=learn,
    ).double()
    shape = (3, 4) if constant else (steps, 3, 4)
    cur = (0.8 * th.randn(shape, generator=gen, dtype=th.float64) + 0.3).requires_grad_()
    mem0 = (0.8 * th.randn(3, 4, generator=gen, dtype=th.float64)).requires_grad_() if with_mem else None
    w_spk, w_mem = th.randn(2, steps, 3, 4, generator=gen, dtype=th.float64)

    results = []
    for fused in (False, True):
        leaves = [cur, *([mem0] if with_mem else []), *lif.parameters()]
        for leaf in leaves:
            leaf.grad = None
        if fused:
            spk, mem = lif.forward_sequence(cur, steps if constant else None, mem0)
        else:
            spk, mem = run_steps(lif, cur.expand(steps, 3, 4) if constant else cur, mem0)
        ((spk * w_spk).sum() + (mem * w_mem).sum()).backward()
        results.append((spk.detach(), mem.detach(), [leaf.grad.clone() for leaf in leaves]))
    (spk_a, mem_a, grads_a), (spk_b, mem_b, grads_b) = results
    assert th.equal(spk_a, spk_b)
    assert th.allclose(mem_a, mem_b)
    assert 0 < spk_a.mean() < 1
    assert len(grads_a) == len(grads_b) == 1 + with_mem + 2 * learn
    for grad_a, grad_b in zip(grads_a, grads_b, strict=True):
        assert th.allclose(grad_a, grad_b, atol=1e-12)


def test_spike_train_without_grad_equals_forward_sequence():
    lif = LIF()
    cur = th.randn(16, 32)
    spk, _ = lif.forward_sequence(cur, 5)
    with th.no_grad():
        assert th.equal(lif.spike_train(cur, 5), spk)


def test_learnable_parameters_and_buffers():
    fixed = LIF()
    assert list(fixed.parameters()) == [] and set(fixed.state_dict()) == {"beta", "threshold"}
    learn = LIF(learn_beta=True, learn_threshold=True)
    assert {name for name, _ in learn.named_parameters()} == {"beta", "threshold"}
    cur = th.randn(8, 4, requires_grad=True)
    learn.spike_train(cur, 5).sum().backward()
    assert learn.beta.grad is not None and learn.threshold.grad is not None
    assert NonSpikingLIF(learn_beta=True).beta.requires_grad


def test_lif_rate_of_constant_current():
    # beta 0.5, thr 1: current 0.25 never reaches the threshold (fixed point 0.5);
    # 1.25: mem = 1.25 (spike), 0.875, 1.6875 (spike), 1.09375 (spike), 0.796875 -> 3 of 5
    rates = lif_rate(th.tensor([0.25, 1.25, 5.0]), num_steps=5, beta=0.5, threshold=1.0)
    assert rates.tolist() == pytest.approx([0.0, 0.6, 1.0])


@pytest.mark.parametrize(
    "factory, kwargs, words",
    [
        (LIF, {"beta": 1.5}, ["beta", "[0, 1]"]),
        (LIF, {"beta": -0.1}, ["beta", "[0, 1]"]),
        (LIF, {"beta": [0.5, 2.0]}, ["beta", "[0, 1]"]),
        (LIF, {"threshold": 0.0}, ["threshold", "> 0"]),
        (LIF, {"spike_grad": "relu"}, ["spike_grad", "'atan'", "'fast_sigmoid'"]),
        (LIF, {"slope": -1.0}, ["slope", "> 0"]),
        (LIF, {"reset_mechanism": "none"}, ["reset_mechanism", "'subtract'", "'zero'"]),
        (NonSpikingLIF, {"readout": "min"}, ["readout", "'last'", "'mean'", "'max'"]),
        (NonSpikingLIF, {"beta": 1.01}, ["beta", "[0, 1]"]),
    ],
)
def test_bad_arguments_raise_value_error(factory, kwargs, words):
    with pytest.raises(ValueError) as info:
        factory(**kwargs)
    for word in words:
        assert word in str(info.value)


@pytest.mark.parametrize("num_steps", [0, -3, 2.5, True])
def test_bad_num_steps(num_steps):
    with pytest.raises(ValueError, match="num_steps must be an integer >= 1"):
        LIF().spike_train(th.zeros(2, 3), num_steps)


@pytest.mark.parametrize("beta", [0.0, 1.0, [1.0, 0.5, 0.0, 0.9]])
def test_fused_input_gradient_at_extreme_betas(beta):
    lif = LIF(beta=beta).double()
    cur = th.randn(3, 4, dtype=th.float64, generator=th.Generator().manual_seed(3), requires_grad=True)
    weights = th.randn(6, 3, 4, dtype=th.float64, generator=th.Generator().manual_seed(4))
    (fused,) = th.autograd.grad((lif.spike_train(cur, 6) * weights).sum(), cur)
    (stepped,) = th.autograd.grad((run_steps(lif, cur.expand(6, 3, 4))[0] * weights).sum(), cur)
    assert th.allclose(fused, stepped, atol=1e-12) and fused.abs().sum() > 0
