"""NIR export (sb3_snn.export): exact on a committed trained model, checked against an independent
NumPy simulator (tests/nir_reference.py); round trips, energy, the subtract-reset flag, bad input."""

from __future__ import annotations

import re
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import nir
import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize

import sb3_snn  # noqa: F401
from gym_spacearm.vector import SpaceArmGraspVectorEnv
from sb3_snn import ActivityRecorder, estimate_policy_energy
from sb3_snn.checkpoints import load_vec_normalize
from sb3_snn.export import (
    READOUT_NODES,
    THRESHOLD_MARGIN,
    NIRActor,
    ObservationNormalization,
    action_error,
    export_actor,
    load_actor,
    main,
    membrane_bound,
    policy_actions,
    save_graph,
)
from sb3_snn.vec_env import VectorEnvAdapter

from nir_reference import simulate, simulate_states

ROOT = Path(__file__).resolve().parents[1]
NIR_MODEL = ROOT / "results" / "nir"                 # trained with reset_mechanism="zero"
SUBTRACT_MODEL = ROOT / "results" / "energy_front" / "snn_seed0"   # reset by subtraction, T = 5
MAIN_MODEL = ROOT / "results" / "microgravity"       # the main job's: reset by subtraction, T = 1


def _load(folder: Path):
    model = PPO.load(folder / "final_model.zip", device="cpu")
    stats = load_vec_normalize(folder / "final_vecnormalize.pkl", model.observation_space, model.action_space)
    return model, stats


def _task_observations(model, folder: Path, n_envs: int = 4, steps: int = 500, seed: int = 2024) -> np.ndarray:
    """Raw observations ``(n_envs * steps, 58)`` of the model acting on the drifting cube."""
    venv = VecNormalize.load(str(folder / "final_vecnormalize.pkl"), VecMonitor(VectorEnvAdapter(
        SpaceArmGraspVectorEnv(n_envs, obs_mode="multimodal", stage=3, variant="drifting"))))
    venv.training, venv.norm_reward = False, False
    venv.seed(seed)
    obs = venv.reset()
    raw = []
    for _ in range(steps):
        raw.append(venv.get_original_obs())
        obs, *_ = venv.step(model.predict(obs, deterministic=True)[0])
    venv.close()
    return np.concatenate(raw)


@pytest.fixture(scope="module")
def nir_model():
    model, stats = _load(NIR_MODEL)
    return model, stats, _task_observations(model, NIR_MODEL)


def _policy_spikes(policy, x: np.ndarray) -> list[np.ndarray]:
    """Each actor LIF layer's spikes ``(T, B, N)`` of the torch policy on normalised ``x``, float64."""
    policy.to(th.float64)
    try:
        spikes, out = [], th.as_tensor(x)
        with th.no_grad():
            layers = list(policy.mlp_extractor.actor.layers)
            out = layers[0](out, policy.num_steps)
            spikes.append(out.numpy())
            for layer in layers[1:]:
                out = layer(out)
                spikes.append(out.numpy())
        return spikes
    finally:
        policy.to(th.float32)


def test_the_committed_model_exports_exactly(nir_model):
    """On 2,000 observations of the task, the graph run by the independent reference fires the same
    spikes as the torch policy at every time step, and its actions agree within 1e-5 (float64)."""
    model, stats, obs = nir_model
    assert obs.shape == (2000, 58)
    graph = export_actor(model, stats)
    assert graph.metadata["exact"] and graph.metadata["reset_mechanism"] == "zero"
    outputs, ref_spikes = simulate(graph, obs, graph.metadata["dt"], graph.metadata["num_steps"])
    x = ObservationNormalization.from_vec_normalize(stats)(obs)
    torch_spikes = _policy_spikes(model.policy, x)
    assert len(ref_spikes) == len(torch_spikes) == len(model.policy.hidden_sizes)
    for name, expected in zip(sorted(ref_spikes), torch_spikes, strict=True):
        assert np.array_equal(ref_spikes[name], expected), name
    assert 0.01 < float(torch_spikes[0].mean()) < 0.5  # a live network, not a silent one
    expected_actions = policy_actions(model, obs, stats)
    assert np.abs(outputs[-1] - expected_actions).max() < 1e-5
    # ... and this package's own importer agrees with the reference
    assert np.abs(NIRActor(graph)(th.as_tensor(obs)).numpy() - outputs[-1]).max() < 1e-12


def test_float32_policy_and_graph_agree_on_the_actions(nir_model):
    """The deployed policy (float32, ``predict``) and the graph differ by float32 rounding only."""
    model, stats, obs = nir_model
    actor = NIRActor(export_actor(model, stats))
    deployed = model.predict(stats.normalize_obs(obs).astype(np.float32), deterministic=True)[0]
    graph_actions = np.clip(actor(th.as_tensor(obs)).numpy(), -1.0, 1.0)
    assert np.quantile(np.abs(deployed - graph_actions).max(1), 0.99) < 1e-5


def test_write_read_round_trip_is_bit_exact(nir_model, tmp_path):
    model, stats, _ = nir_model
    graph = export_actor(model, stats)
    path = save_graph(tmp_path / "actor.nir", graph)
    back = nir.read(str(path))
    assert sorted(back.nodes) == sorted(graph.nodes)        # (nir.read returns them sorted by name)
    assert sorted(map(tuple, back.edges)) == sorted(graph.edges)
    for name, node in graph.nodes.items():
        other = back.nodes[name]
        assert type(other) is type(node)
        for key, value in node.to_dict().items():
            if isinstance(value, np.ndarray):
                assert value.dtype == other.to_dict()[key].dtype and np.array_equal(value, other.to_dict()[key]), (name, key)
    assert sorted(back.metadata) == sorted(graph.metadata)
    for key, value in graph.metadata.items():
        assert np.array_equal(np.asarray(back.metadata[key]), np.asarray(value)), key


def test_the_graph_energy_equals_the_policy_estimate(nir_model):
    """ACs, MACs and spikes per inference of the exported graph equal the policy's own estimate."""
    model, stats, obs = nir_model
    obs = obs[:500]
    policy = model.policy
    x = th.as_tensor(ObservationNormalization.from_vec_normalize(stats)(obs))
    policy.to(th.float64)
    try:
        with ActivityRecorder().attach(policy) as recorder, th.no_grad():
            policy.action_net(policy.mlp_extractor.forward_actor(x))
        expected = estimate_policy_energy(recorder, policy)
    finally:
        policy.to(th.float32)
    got = NIRActor(export_actor(model, stats)).energy(th.as_tensor(obs))
    assert got.rates["spike_rates"] == pytest.approx(expected.rates["spike_rates"], rel=1e-12)
    assert got.rates["out_active_rate"] == pytest.approx(expected.rates["out_active_rate"], rel=1e-12)
    for a, b in zip(got.layers, expected.layers, strict=True):
        assert a.macs == pytest.approx(b.macs, rel=1e-12) and a.acs == pytest.approx(b.acs, rel=1e-12)
    assert got.energy_j == pytest.approx(expected.energy_j, rel=1e-12)


def test_a_subtract_reset_policy_exports_only_under_the_flag_with_a_warning():
    model, stats = _load(SUBTRACT_MODEL)
    with pytest.raises(ValueError, match="resets by 'subtract'.*reset_mechanism.*allow_subtract_reset"):
        export_actor(model, stats)
    with pytest.warns(UserWarning, match="approximates the policy"):
        graph = export_actor(model, stats, allow_subtract_reset=True)
    assert not graph.metadata["exact"]
    rng = np.random.default_rng(0)
    obs = stats.obs_rms.mean + rng.standard_normal((200, 58)) * np.sqrt(stats.obs_rms.var)
    assert action_error(model, graph, obs, stats) > 1e-3  # measurably not the policy


def test_at_one_time_step_a_subtract_reset_policy_exports_exactly_without_the_flag():
    """With T = 1 no reset acts, so the main job's model (reset by subtraction) is its graph exactly:
    the independent reference fires its spikes and gives its actions on the task's observations."""
    model, stats = _load(MAIN_MODEL)
    assert model.policy.num_steps == 1 and model.policy.mlp_extractor.actor.layers[0].neuron.reset_mechanism == "subtract"
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)    # no approximation warning
        graph = export_actor(model, stats)
    assert graph.metadata["exact"] and graph.metadata["reset_mechanism"] == "subtract"
    obs = _task_observations(model, MAIN_MODEL, n_envs=2, steps=200)
    outputs, ref_spikes = simulate(graph, obs, graph.metadata["dt"], graph.metadata["num_steps"])
    x = ObservationNormalization.from_vec_normalize(stats)(obs)
    assert np.array_equal(ref_spikes[sorted(ref_spikes)[0]], _policy_spikes(model.policy, x)[0])
    assert np.abs(outputs[-1] - policy_actions(model, obs, stats)).max() < 1e-5


def _small_policy(**policy_kwargs):
    venv = DummyVecEnv([lambda: gym.make("Pendulum-v1")])
    return PPO("SNNPolicy", venv, policy_kwargs={"hidden_sizes": [16], **policy_kwargs}, device="cpu", seed=0)


def test_per_neuron_learned_parameters_and_two_layers_export_exactly():
    model = _small_policy(hidden_sizes=[24, 12], neuron_kwargs={"reset_mechanism": "zero", "learn_beta": True,
                                                                "learn_threshold": True},
                          readout_kwargs={"readout": "mean", "beta": 0.8})
    with th.no_grad():
        for layer in model.policy.mlp_extractor.actor.layers:
            layer.neuron.beta.copy_(th.linspace(0.5, 0.95, layer.neuron.beta.numel()).reshape(layer.neuron.beta.shape))
            layer.neuron.threshold.mul_(0.7)
    graph = export_actor(model, None)
    obs = np.random.default_rng(1).standard_normal((300, 3)) * 2
    outputs, _ = simulate(graph, obs, graph.metadata["dt"], graph.metadata["num_steps"])
    assert np.abs(outputs.mean(0) - policy_actions(model, obs)).max() < 1e-12
    assert graph.metadata["readout"] == "mean"


class _Custom(BaseFeaturesExtractor):
    def __init__(self, observation_space):
        super().__init__(observation_space, features_dim=3)

    def forward(self, obs):
        return obs


@pytest.mark.parametrize("make,match", [
    (lambda: PPO("ANNPolicy", DummyVecEnv([lambda: gym.make("Pendulum-v1")]), device="cpu"),
     "export needs an SNNPolicy.*got ANNPolicy"),
    (lambda: _small_policy(features_extractor_class=_Custom), "unsupported features extractor _Custom"),
    (lambda: _small_policy(neuron_kwargs={"reset_mechanism": "zero", "beta": 1.0}), "beta must lie in \\[0, 1\\)"),
])
def test_unsupported_policies_get_an_error_naming_what(make, match):
    with pytest.raises(ValueError, match=match):
        export_actor(make())


def test_bad_paths_options_and_graphs_get_clear_errors(tmp_path):
    model = _small_policy(neuron_kwargs={"reset_mechanism": "zero"})
    with pytest.raises(ValueError, match="dt must be a finite number of seconds > 0"):
        export_actor(model, dt=0.0)
    graph = export_actor(model)
    with pytest.raises(ValueError, match="path: no such folder"):
        save_graph(tmp_path / "missing" / "actor.nir", graph)
    with pytest.raises(ValueError, match="path: no such file"):
        load_actor(tmp_path / "absent.nir")
    with pytest.raises(ValueError, match="it is a folder"):
        load_actor(tmp_path)
    # a graph NIR's own type check rejects is never written
    bad = nir.NIRGraph(nodes={"input": nir.Input(input_type={"input": np.array([3])}),
                              "affine": nir.Affine(weight=np.ones((2, 4)), bias=np.zeros(2)),
                              "output": nir.Output(output_type={"output": np.array([2])})},
                       edges=[("input", "affine"), ("affine", "output")], type_check=False)
    with pytest.raises(ValueError, match="NIR's type check rejects this graph"):
        save_graph(tmp_path / "bad.nir", bad)
    assert list(tmp_path.iterdir()) == []
    # graphs of another shape are refused by the importer, naming the node types
    cuba = nir.NIRGraph(nodes={"input": nir.Input(input_type={"input": np.array([2])}),
                               "affine": nir.Affine(weight=np.ones((2, 2)), bias=np.zeros(2)),
                               "cuba": nir.CubaLIF(tau_syn=np.ones(2), tau_mem=np.ones(2), r=np.ones(2),
                                                   v_leak=np.zeros(2), v_threshold=np.ones(2)),
                               "output": nir.Output(output_type={"output": np.array([2])})},
                        edges=[("input", "affine"), ("affine", "cuba"), ("cuba", "output")],
                        metadata={"dt": 1e-3, "num_steps": 5})
    with pytest.raises(ValueError, match="Input -> Affine -> CubaLIF -> Output"):
        NIRActor(cuba)
    with pytest.raises(ValueError, match="no dt / num_steps"):
        NIRActor(nir.NIRGraph(nodes=dict(graph.nodes), edges=list(graph.edges), metadata={}))


def test_the_console_script_exports_the_committed_model(tmp_path):
    out = tmp_path / "actor.nir"
    command = [sys.executable, "-m", "sb3_snn.export", str(NIR_MODEL / "final_model.zip"),
               "--vecnormalize", str(NIR_MODEL / "final_vecnormalize.pkl"), "--out", str(out)]
    result = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert "reset 'zero' (exact)" in result.stdout and out.is_file()
    actor = load_actor(out)
    assert actor.sizes == (58, 256, 7)
    # given a run folder instead of the model file, it says so
    result = subprocess.run([sys.executable, "-m", "sb3_snn.export", str(NIR_MODEL), "--out", str(out)],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 2 and "(it is a folder)" in result.stderr
    # a subtract-reset model without the flag: the error names the flag
    result = subprocess.run([sys.executable, "-m", "sb3_snn.export", str(SUBTRACT_MODEL / "final_model.zip"),
                             "--out", str(tmp_path / "x.nir")], capture_output=True, text=True, timeout=300)
    assert result.returncode == 2 and "--allow-subtract-reset" in result.stderr
    # ... and with the flag: written, with a warning and the measured action error
    result = subprocess.run([sys.executable, "-m", "sb3_snn.export", str(SUBTRACT_MODEL / "final_model.zip"),
                             "--vecnormalize", str(SUBTRACT_MODEL / "final_vecnormalize.pkl"), "--out",
                             str(tmp_path / "x.nir"), "--allow-subtract-reset", "--error-samples", "200"],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert "UserWarning" in result.stderr and "(approximate)" in result.stdout
    assert re.search(r"action error of the approximation on 200 observations .*: max \d", result.stdout)


def test_the_committed_graph_is_the_committed_models_export(nir_model):
    """results/nir/actor.nir is what sb3-snn-export makes of results/nir/final_model.zip, bit for bit."""
    model, stats, _ = nir_model
    fresh, committed = export_actor(model, stats), nir.read(str(NIR_MODEL / "actor.nir"))
    assert sorted(committed.nodes) == sorted(fresh.nodes)
    for name, node in fresh.nodes.items():
        for key, value in node.to_dict().items():
            if isinstance(value, np.ndarray):
                assert np.array_equal(committed.nodes[name].to_dict()[key], value), (name, key)


@pytest.mark.parametrize("readout_node", ["lif", "cubalif"])
def test_lif_and_cubalif_readouts_are_the_li_readout(nir_model, readout_node):
    """Run by the independent reference, the LIF / CubaLIF readout node never spikes and its membrane
    is the LI readout's at every step (float64), so its last-step membrane is the policy's action."""
    model, stats, obs = nir_model
    li, other = export_actor(model, stats), export_actor(model, stats, readout_node=readout_node)
    name = READOUT_NODES[readout_node]
    assert type(other.nodes[name]).__name__ == {"lif": "LIF", "cubalif": "CubaLIF"}[readout_node]
    assert "li_out" not in other.nodes and other.metadata["readout_node"] == readout_node
    steps = li.metadata["num_steps"]
    li_out, li_spikes = simulate(li, obs, li.metadata["dt"], steps)
    _, spikes, membranes = simulate_states(other, obs, other.metadata["dt"], steps)
    assert not spikes.pop(name).any()                      # the readout never fires ...
    for key, value in li_spikes.items():                   # ... the hidden layers fire as before
        assert np.array_equal(spikes[key], value), key
    assert np.abs(membranes[name] - li_out).max() < 1e-12  # CubaLIF's I + (x - I) may round at 1e-16
    if readout_node == "lif":                              # the same operations as LI: bit for bit
        assert np.array_equal(membranes[name], li_out)
    assert np.abs(membranes[name][-1] - policy_actions(model, obs, stats)).max() < 1e-5
    threshold = float(other.nodes[name].v_threshold[0])
    assert np.all(other.nodes[name].v_threshold == threshold)  # one value per layer (snnTorch's importer)
    assert np.abs(membranes[name]).max() < threshold / THRESHOLD_MARGIN
    # this package's importer runs it to the same actions, and save/load keeps them
    actor = NIRActor(other)
    assert actor.readout_kind == type(other.nodes[name]).__name__
    assert np.abs(actor(th.as_tensor(obs)).numpy() - li_out[-1]).max() < 1e-12


def test_the_unreachable_threshold_bounds_the_worst_case_input():
    """``membrane_bound``: |W z + b| <= M = sum |W| + |b| for every spike pattern z in {0, 1}, and the
    integrator from 0 driven by the worst pattern for 2,000 steps stays below M / (1 - beta)."""
    weight, bias, beta = np.array([[1.0, -2.0], [3.0, 0.5]]), np.array([-0.5, 1.0]), np.array([0.5, 0.9])
    bound = membrane_bound(weight, bias, beta)
    assert np.allclose(bound, [3.5 / 0.5, 4.5 / 0.1])
    patterns = np.array([[a, b] for a in (0, 1) for b in (0, 1)], dtype=np.float64)
    currents = patterns @ weight.T + bias                                  # (4 patterns, 2 neurons)
    assert np.all(np.abs(currents) <= bound * (1 - beta))
    worst = currents[np.abs(currents).argmax(0), [0, 1]]                   # -2.5 and 4.5 (= M_1: tight)
    v = np.zeros(2)
    for _ in range(2000):
        v = beta * v + worst
        assert np.all(np.abs(v) < bound)
    assert v == pytest.approx(worst / (1 - beta)) and abs(v[1]) == pytest.approx(bound[1])


@pytest.mark.parametrize("readout_node", ["lif", "cubalif"])
@pytest.mark.parametrize("readout", ["last", "mean", "max"])
def test_every_readout_node_and_reduction_round_trips_exactly(tmp_path, readout_node, readout):
    """A two-layer policy with per-neuron learned parameters: the graph, written and read back, runs in
    ``NIRActor`` to the policy's actions, and the reference's membrane reduced likewise agrees."""
    model = _small_policy(hidden_sizes=[24, 12], neuron_kwargs={"reset_mechanism": "zero", "learn_beta": True},
                          readout_kwargs={"readout": readout, "beta": 0.8})
    with th.no_grad():
        for layer in model.policy.mlp_extractor.actor.layers:
            layer.neuron.beta.copy_(th.linspace(0.5, 0.95, layer.neuron.beta.numel()).reshape(layer.neuron.beta.shape))
    graph = export_actor(model, None, readout_node=readout_node)
    obs = np.random.default_rng(2).standard_normal((300, 3)) * 3
    expected = policy_actions(model, obs)
    actor = load_actor(save_graph(tmp_path / "actor.nir", graph))
    assert np.abs(actor(th.as_tensor(obs)).numpy() - expected).max() < 1e-12
    _, spikes, membranes = simulate_states(graph, obs, graph.metadata["dt"], graph.metadata["num_steps"])
    mem = membranes[READOUT_NODES[readout_node]]
    reduced = {"last": mem[-1], "mean": mem.mean(0), "max": mem.max(0)}[readout]
    assert np.abs(reduced - expected).max() < 1e-12
    assert not spikes[READOUT_NODES[readout_node]].any()


def test_bad_readout_nodes_get_an_error_naming_the_allowed_values(capsys):
    model = _small_policy(neuron_kwargs={"reset_mechanism": "zero"})
    with pytest.raises(ValueError, match=r"readout_node must be one of \['li', 'lif', 'cubalif'\], got 'LI'"):
        export_actor(model, readout_node="LI")
    with pytest.raises(SystemExit):
        main([str(NIR_MODEL / "final_model.zip"), "--out", "x.nir", "--readout-node", "cuba"])
    assert "--readout-node: invalid choice: 'cuba' (choose from" in capsys.readouterr().err


@pytest.mark.parametrize("readout_node", ["li", "lif", "cubalif"])
def test_the_committed_graphs_are_the_committed_models_exports(nir_model, readout_node):
    """results/nir/actor*.nir are what ``sb3-snn-export --readout-node ...`` makes of the committed model."""
    model, stats, _ = nir_model
    name = {"li": "actor.nir", "lif": "actor_lif.nir", "cubalif": "actor_cubalif.nir"}[readout_node]
    fresh, committed = export_actor(model, stats, readout_node=readout_node), nir.read(str(NIR_MODEL / name))
    assert sorted(committed.nodes) == sorted(fresh.nodes)
    for node_name, node in fresh.nodes.items():
        assert type(committed.nodes[node_name]) is type(node)
        for key, value in node.to_dict().items():
            if isinstance(value, np.ndarray):
                assert np.array_equal(committed.nodes[node_name].to_dict()[key], value), (node_name, key)
    assert committed.metadata["readout_node"] == readout_node


@pytest.mark.parametrize("readout_node", ["li", "lif", "cubalif"])
def test_unit_r_graphs_write_r_1_and_keep_the_dynamics(nir_model, readout_node):
    """``unit_r``: every neuron node has r = 1, its r folded into the affine before it; the reference
    fires the same spikes and gives the same membranes as the default graph (float64)."""
    model, stats, obs = nir_model
    obs = obs[:500]
    base = export_actor(model, stats, readout_node=readout_node)
    unit = export_actor(model, stats, readout_node=readout_node, unit_r=True)
    assert unit.metadata["unit_r"] and not base.metadata["unit_r"]
    for name, node in unit.nodes.items():
        if hasattr(node, "r"):
            assert np.array_equal(node.r, np.ones_like(node.r)) and not np.allclose(base.nodes[name].r, 1), name
    steps = base.metadata["num_steps"]
    _, base_spikes, base_mem = simulate_states(base, obs, base.metadata["dt"], steps)
    _, unit_spikes, unit_mem = simulate_states(unit, obs, unit.metadata["dt"], steps)
    for name in base_spikes:
        assert np.array_equal(base_spikes[name], unit_spikes[name]), name
    readout = READOUT_NODES[readout_node]
    assert np.abs(unit_mem[readout] - base_mem[readout]).max() < 1e-12
    assert np.abs(NIRActor(unit)(th.as_tensor(obs)).numpy() - policy_actions(model, obs, stats)).max() < 1e-5
    with pytest.raises(ValueError, match="unit_r must be True or False, got 'yes'"):
        export_actor(model, stats, unit_r="yes")


NORMALIZED_GRAPHS = ["actor_normalized.nir", "actor_lif_normalized.nir", "actor_cubalif_normalized.nir",
                     "actor_lif_unit_r.nir", "actor_lif_unit_r_normalized.nir"]


@pytest.mark.parametrize("name", NORMALIZED_GRAPHS)
def test_the_committed_framework_graphs_are_exports_of_the_committed_model(nir_model, name):
    """The graphs benchmarks/nir_frameworks.py imports: ``*_normalized`` is the export without the
    VecNormalize statistics (it takes VecNormalize's output), ``unit_r`` the --unit-r export; each
    equals a fresh export array for array and gives the policy's actions."""
    model, stats, obs = nir_model
    readout_node = "lif" if "_lif" in name else "cubalif" if "cubalif" in name else "li"
    normalized = name.endswith("_normalized.nir")
    fresh = export_actor(model, None if normalized else stats, readout_node=readout_node, unit_r="unit_r" in name)
    committed = nir.read(str(NIR_MODEL / name))
    assert sorted(committed.nodes) == sorted(fresh.nodes)
    for node_name, node in fresh.nodes.items():
        for key, value in node.to_dict().items():
            if isinstance(value, np.ndarray):
                assert np.array_equal(committed.nodes[node_name].to_dict()[key], value), (node_name, key)
    x = ObservationNormalization.from_vec_normalize(stats)(obs) if normalized else obs
    assert np.abs(NIRActor(committed)(th.as_tensor(x)).numpy() - policy_actions(model, obs, stats)).max() < 1e-5
