"""Post-training int8 quantization (sb3_snn.quantization): the integer grid, calibrated by hand."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_snn import ANNPolicy, SNNPolicy
from sb3_snn.quantization import fake_quantize, quantize_policy, symmetric_quantize

OBS = spaces.Box(-10, 10, (3,), np.float32)
ACT = spaces.Box(-1, 1, (2,), np.float32)


def test_symmetric_quantize_by_hand():
    w = th.tensor([[0.5, -1.27, 0.0], [0.03, 0.01, -0.04]])
    q, scale = symmetric_quantize(w, bits=8)
    assert scale.flatten().tolist() == pytest.approx([0.01, 0.04 / 127])        # max |w| / 127 per row
    assert q[0].tolist() == [50.0, -127.0, 0.0] and q[1].tolist() == [95.0, 32.0, -127.0]   # 0.03 / (0.04/127) = 95.25
    q_t, scale_t = symmetric_quantize(w, bits=8, per_channel=False)
    assert scale_t.item() == pytest.approx(0.01) and q_t[1].tolist() == [3.0, 1.0, -4.0]
    assert fake_quantize(th.tensor([0.26, -3.0, 0.74]), 0.5, -2, 2).tolist() == [0.5, -1.0, 0.5]
    with pytest.raises(ValueError, match="bits"):
        symmetric_quantize(w, bits=1)


def _calibration():
    return th.tensor([[0.5, 0.0, -1.27], [1.0, 0.3, 0.2], [-0.4, 1.1, 0.0]])


def test_quantized_ann_sits_on_the_integer_grid_and_stays_close():
    policy = ANNPolicy(OBS, ACT, lambda _: 1e-3, hidden_sizes=[8])
    quantized, layers = quantize_policy(policy, _calibration())
    assert [q.name for q in layers] == ["mlp_extractor.actor.layers.0.fc", "action_net"]
    first, head = layers
    assert first.input_signed and first.input_scale == pytest.approx(1.27 / 127)   # the observation: signed int8
    assert not head.input_signed                                                     # a ReLU output: unsigned 8-bit
    fc = quantized.mlp_extractor.actor.layers[0].fc
    steps = fc.weight / first.weight_scale[:, None]
    assert th.allclose(steps, steps.round(), atol=1e-4) and steps.abs().max() <= 127 + 1e-4
    bias_steps = fc.bias / (first.weight_scale * first.input_scale)
    assert th.allclose(bias_steps, bias_steps.round(), atol=1e-3)
    # the original is untouched; the copy's actions stay close to it
    assert not th.equal(fc.weight, policy.mlp_extractor.actor.layers[0].fc.weight)
    obs = _calibration()
    with th.no_grad():
        exact = policy.get_distribution(obs).distribution.mean
        approx = quantized.get_distribution(obs).distribution.mean
    assert th.allclose(exact, approx, atol=0.05) and not th.equal(exact, approx)
    # an input outside the calibrated range is clipped to its grid
    with th.no_grad():
        clipped = quantized.get_distribution(th.tensor([[100.0, 0.0, 0.0]])).distribution.mean
        edge = quantized.get_distribution(th.tensor([[1.27, 0.0, 0.0]])).distribution.mean
    assert th.allclose(clipped, edge)


def test_quantized_snn_keeps_spike_inputs_exact():
    policy = SNNPolicy(OBS, ACT, lambda _: 1e-3, hidden_sizes=[8, 4])
    quantized, layers = quantize_policy(policy, _calibration())
    assert [(q.name, q.input_quantized) for q in layers] == [
        ("mlp_extractor.actor.layers.0.fc", True), ("mlp_extractor.actor.layers.1.fc", False), ("action_net.fc", False)]
    head = quantized.action_net.fc
    steps = head.weight / layers[-1].weight_scale[:, None]
    assert th.allclose(steps, steps.round(), atol=1e-4)
    with th.no_grad():
        assert th.isfinite(quantized.get_distribution(_calibration()).distribution.mean).all()


def test_quantize_policy_rejects_bad_input():
    policy = ANNPolicy(OBS, ACT, lambda _: 1e-3, hidden_sizes=[8])
    with pytest.raises(ValueError, match="observations"):
        quantize_policy(policy, th.tensor([float("nan"), 0.0, 0.0]))
    with pytest.raises(ValueError, match="bits"):
        quantize_policy(policy, _calibration(), bits=32)
    with pytest.raises(ValueError, match="SNNPolicy or ANNPolicy"):
        quantize_policy(th.nn.Linear(3, 2), _calibration())
