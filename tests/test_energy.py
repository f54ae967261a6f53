"""Energy model: the paper's table, a hand-computed configuration, the per-layer generalization."""

import pytest
import torch as th
from stable_baselines3 import PPO

import sb3_snn  # noqa: F401
from sb3_snn import ActivityRecorder
from sb3_snn.energy import (
    OpCounts,
    ann_energy,
    ann_estimate,
    ann_layer_ops,
    energy_saving,
    estimate_policy_energy,
    snn_energy,
    snn_estimate,
    snn_layer_ops,
)

PAPER = dict(batch_size=8192, steps=500, n0=29, n1=256, n2=7)
MICRO = 1e6  # joules -> microjoules


def test_paper_table():
    e_snn = snn_energy(**PAPER, spike_rate=0.34, out_active_rate=1.0)
    e_ann = ann_energy(**PAPER, in_active_rate=1.0, hidden_active_rate=0.44)
    # per (b, t): SNN 256*0.34*(29*4.6 + 28*0.9) + 7*1*256*0.9 = 13804.544 + 1612.8 = 15417.344 pJ
    #             ANN 256*1*158.6 + 7*0.44*(256*4.6 + 255*0.9) = 40601.6 + 4333.868 = 44935.468 pJ
    # times B T = 4,096,000
    assert e_snn == pytest.approx(15417.344e-12 * 4_096_000, rel=1e-12)
    assert e_ann == pytest.approx(44935.468e-12 * 4_096_000, rel=1e-12)
    # the paper prints "63,149.44 mJ" and "184,055.68 mJ": these are the values in microjoules
    assert round(e_snn * MICRO, 2) == 63149.44
    assert round(e_ann * MICRO, 2) == 184055.68
    assert round(100 * energy_saving(e_snn, e_ann), 2) == 65.69


def test_second_configuration_by_hand():
    config = dict(batch_size=2, steps=3, n0=4, n1=5, n2=2)
    # SNN per (b, t): 5*0.5*(4*4.6 + 3*0.9) + 2*0.5*5*0.9 = 2.5*21.1 + 4.5 = 57.25 pJ; x 6 = 343.5 pJ
    e_snn = snn_energy(**config, spike_rate=0.5, out_active_rate=0.5)
    assert e_snn == pytest.approx(343.5e-12, rel=1e-12)
    # ANN per (b, t): 5*0.75*21.1 + 2*0.6*(5*4.6 + 4*0.9) = 79.125 + 31.92 = 111.045 pJ; x 6 = 666.27 pJ
    e_ann = ann_energy(**config, in_active_rate=0.75, hidden_active_rate=0.6)
    assert e_ann == pytest.approx(666.27e-12, rel=1e-12)
    assert energy_saving(e_snn, e_ann) == pytest.approx(1 - 343.5 / 666.27)
    # unit costs count operations: SNN 6*(2.5*(4 + 3) + 2*0.5*5) = 135 operations
    assert snn_energy(**config, spike_rate=0.5, out_active_rate=0.5, mac_pj=1.0, ac_pj=1.0) == pytest.approx(135e-12)


def test_operation_counts_of_the_paper_case():
    layers = snn_layer_ops(8192, 500, (29, 256, 7), (0.34,), 1.0)
    samples = 8192 * 500
    assert layers[0] == OpCounts(macs=pytest.approx(samples * 256 * 0.34 * 29), acs=pytest.approx(samples * 256 * 0.34 * 28))
    assert layers[1].macs == 0.0 and layers[1].acs == pytest.approx(samples * 7 * 256)
    estimate = snn_estimate(8192, 500, (29, 256, 7), (0.34,), 1.0)
    assert estimate.energy_j == pytest.approx(sum(estimate.layer_energy_j))
    assert estimate.ops.macs == layers[0].macs and "memory access" in estimate.note


def test_per_layer_generalization_reduces_to_the_paper_formula():
    for r, r_mem, r_in, r_out in ((0.34, 1.0, 1.0, 0.44), (0.1, 0.5, 0.3, 0.9)):
        snn = snn_estimate(8, 5, (29, 256, 7), (r,), r_mem)
        assert snn.energy_j == pytest.approx(snn_energy(8, 5, 29, 256, 7, r, r_mem), rel=1e-12)
        ann = ann_estimate(8, 5, (29, 256, 7), r_in, (r_out,))
        assert ann.energy_j == pytest.approx(ann_energy(8, 5, 29, 256, 7, r_in, r_out), rel=1e-12)


def test_deeper_network_by_hand():
    # sizes (4, 5, 3, 2), B = 1, T = 2
    snn = snn_layer_ops(1, 2, (4, 5, 3, 2), (0.5, 0.2), 1.0)
    # L1: 2*5*0.5 = 5 dot products of 4 inputs; L2: 2*3*0.2*5 = 6 ACs; readout: 2*2*1*3 = 12 ACs
    assert snn == (OpCounts(20.0, 15.0), OpCounts(0.0, pytest.approx(6.0)), OpCounts(0.0, 12.0))
    assert snn_estimate(1, 2, (4, 5, 3, 2), (0.5, 0.2), 1.0).energy_j == pytest.approx((20 * 4.6 + 33 * 0.9) * 1e-12)
    ann = ann_layer_ops(1, 2, (4, 5, 3, 2), 1.0, (0.4, 0.5))
    # L1: 10 dots of 4; L2: 2*3*0.4 = 2.4 dots of 5; L3: 2*2*0.5 = 2 dots of 3
    assert ann == (OpCounts(40.0, 30.0), OpCounts(pytest.approx(12.0), pytest.approx(9.6)), OpCounts(6.0, 4.0))
    assert ann_estimate(1, 2, (4, 5, 3, 2), 1.0, (0.4, 0.5)).energy_j == pytest.approx(306.04e-12)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(spike_rate=1.2), "spike_rate"),
        (dict(spike_rate=-0.1), "spike_rate"),
        (dict(out_active_rate=2.0), "out_active_rate"),
        (dict(batch_size=0), "batch_size"),
        (dict(steps=-1), "steps"),
        (dict(n0=0), "layer_sizes[0]"),
        (dict(n1=-5), "layer_sizes[1]"),
        (dict(n2=0), "layer_sizes[2]"),
        (dict(mac_pj=-1.0), "mac_pj"),
    ],
)
def test_snn_energy_rejects_bad_arguments(kwargs, name):
    arguments = dict(PAPER, spike_rate=0.3, out_active_rate=1.0) | kwargs
    with pytest.raises(ValueError, match=name.replace("[", r"\[").replace("]", r"\]")):
        snn_energy(**arguments)


@pytest.mark.parametrize(
    "kwargs, name",
    [(dict(in_active_rate=1.5), "in_active_rate"), (dict(hidden_active_rate=-0.2), "hidden_active_rate")],
)
def test_ann_energy_rejects_bad_rates(kwargs, name):
    arguments = dict(PAPER, in_active_rate=1.0, hidden_active_rate=0.4) | kwargs
    with pytest.raises(ValueError, match=name):
        ann_energy(**arguments)


def test_energy_saving_rejects_non_positive_ann_energy():
    with pytest.raises(ValueError, match="e_ann"):
        energy_saving(1.0, 0.0)
    with pytest.raises(ValueError, match="e_snn"):
        energy_saving(-1.0, 1.0)


def _recorded_pendulum_policies(seed: int):
    """An SNNPolicy and an ANNPolicy for Pendulum-v1, each run on the same 64 random observations
    with a recorder attached: ``(obs, snn, snn_recorder, ann, ann_recorder)``."""
    obs = th.randn(64, 3, generator=th.Generator().manual_seed(seed))
    snn = PPO("SNNPolicy", "Pendulum-v1", seed=0).policy
    ann = PPO("ANNPolicy", "Pendulum-v1", seed=0).policy
    with ActivityRecorder().attach(snn) as snn_rec, ActivityRecorder().attach(ann) as ann_rec, th.no_grad():
        snn(obs)
        ann(obs)
    return obs, snn, snn_rec, ann, ann_rec


def test_estimates_from_recorded_policies():
    obs, snn, snn_rec, ann, ann_rec = _recorded_pendulum_policies(0)
    r = snn_rec["mlp_extractor.actor.layers.0"].rate
    r_mem = snn_rec["action_net"].rate
    estimate = estimate_policy_energy(snn_rec, snn)
    assert estimate.kind == "snn" and estimate.rates["spike_rates"] == (r,)
    assert estimate.energy_j == pytest.approx(snn_energy(64, snn.num_steps, 3, 256, 1, r, r_mem))
    r_out = ann_rec["mlp_extractor.actor.layers.0"].rate
    ann_estimate_ = estimate_policy_energy(ann_rec, ann)
    assert ann_estimate_.energy_j == pytest.approx(ann_energy(64, 1, 3, 256, 1, 1.0, r_out))
    # the paper's B and T can be given explicitly
    paper_like = estimate_policy_energy(snn_rec, snn, batch_size=8192, steps=500)
    assert paper_like.energy_j == pytest.approx(snn_energy(8192, 500, 3, 256, 1, r, r_mem))
    positive = estimate_policy_energy(ann_rec, ann, input_rate="positive")
    assert positive.rates["in_active_rate"] == pytest.approx((obs > 0).float().mean().item())
    with pytest.raises(ValueError, match="input_rate"):
        estimate_policy_energy(ann_rec, ann, input_rate="sometimes")


def test_one_inference_every_way():
    """"executed": the policy's own breakdown (SNN over its T steps, ANN one pass; fp32 and int8);
    "paper": both per time step (eqs. (7)-(8) with B = T = 1), r_in = inputs > 0. The figures carry
    the rates, the executed count first."""
    from sb3_snn.energy import FP32, INT8, EnergyCosts, inference_estimate, inference_figures

    obs, snn, snn_rec, ann, ann_rec = _recorded_pendulum_policies(1)
    r, r_mem = snn_rec["mlp_extractor.actor.layers.0"].rate, snn_rec["action_net"].rate
    r_out = ann_rec["mlp_extractor.actor.layers.0"].rate
    r_pos = (obs > 0).float().mean().item()
    T = snn.num_steps
    executed = inference_estimate(snn_rec, snn)
    assert executed.kind == "snn" and executed.precision == "fp32" and executed.rates["T"] == T
    assert executed.energy_j == snn.energy_breakdown(snn_rec, EnergyCosts(FP32)).energy_j
    assert inference_estimate(snn_rec, snn, "paper").energy_j == pytest.approx(snn_energy(1, 1, 3, 256, 1, r, r_mem))
    assert inference_estimate(ann_rec, ann).count("mac") == pytest.approx(3 * 256 + r_out * 256)   # dense inputs
    assert inference_estimate(ann_rec, ann, "paper").energy_j == pytest.approx(ann_energy(1, 1, 3, 256, 1, r_pos, r_out))
    snn_figures, ann_figures = inference_figures(snn_rec, snn), inference_figures(ann_rec, ann)
    assert list(snn_figures)[:4] == ["energy/executed_nJ", "energy/executed_memory_nJ", "energy/executed_macs",
                                     "energy/executed_acs"]
    assert snn_figures["energy/executed_nJ"] == pytest.approx(executed.energy_nj)
    assert snn_figures["energy/executed_int8_nJ"] == pytest.approx(snn.energy_breakdown(snn_rec, EnergyCosts(INT8)).energy_nj)
    assert snn_figures["energy/executed_acs"] == pytest.approx(r * 256 * T * 1)   # one accumulate per delivered spike
    assert snn_figures["energy/T"] == T and snn_figures["energy/r"] == r and snn_figures["energy/r_mem"] == r_mem
    assert ann_figures["energy/r_in_positive"] == pytest.approx(r_pos) and ann_figures["energy/r_out"] == r_out
    assert ann_figures["energy/paper_macs"] < ann_figures["energy/executed_macs"]   # fewer inputs count as active
    with pytest.raises(ValueError, match=r"convention must be one of \['executed', 'paper'\]"):
        inference_estimate(snn_rec, snn, "physical")


def test_paper_rates_both_ways():
    """The paper's rates: its convention (same B T) saves 65.69 %; charging the SNN its T = 5 time
    steps per decision with eq. (7)'s gating against one ANN pass, the SNN costs 71.6 % more
    (docs/energy.md)."""
    sizes = dict(n0=29, n1=256, n2=7)
    snn_step = snn_energy(1, 1, spike_rate=0.34, out_active_rate=1.0, **sizes)
    ann_pass = ann_energy(1, 1, in_active_rate=1.0, hidden_active_rate=0.44, **sizes)
    assert energy_saving(snn_step, ann_pass) == pytest.approx(0.656901, abs=1e-6)
    snn_decision = snn_energy(1, 5, spike_rate=0.34, out_active_rate=1.0, **sizes)
    assert snn_decision * 1e9 == pytest.approx(77.08672) and ann_pass * 1e9 == pytest.approx(44.935468)
    assert energy_saving(snn_decision, ann_pass) == pytest.approx(-0.7155, abs=1e-4)
