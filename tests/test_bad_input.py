"""docs/bad-input.md's tables, row by row: each piece of code raises the error it names, and each
command line exits with the status it names, with the message."""

from __future__ import annotations

import re
import shlex
import shutil
from pathlib import Path

import gymnasium as gym
import nir
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

import gym_spacearm  # noqa: F401
import sb3_snn  # noqa: F401
from gym_spacearm import SpaceArmGraspEnv
from gym_spacearm import rewards as R
from gym_spacearm.control import ControlConfig
from gym_spacearm.microgravity import MicrogravityConfig
from gym_spacearm.start import ResetConfig
from gym_spacearm.vector import SpaceArmGraspVectorEnv
from sb3_snn import checkpoints
from sb3_snn.export import ObservationNormalization, export_actor, load_actor, save_graph
from sb3_snn.export import main as export_main
from spacearm_lab import evaluate, quantize, study, train

PAGE = Path(__file__).resolve().parents[1] / "docs" / "bad-input.md"
ERRORS = {"ValueError": ValueError, "RuntimeError": RuntimeError, "AttributeError": AttributeError,
          "TypeError": TypeError}
#: The command lines of the scripts table, run in this process through their ``main``.
SCRIPTS = {"evaluate.py": evaluate.main, "sb3-snn-export": export_main, "study.py": study.main,
           "train.py": train.main, "quantize_twin.py": quantize.main}


def _rows(pattern: str) -> list[tuple[str, ...]]:
    return [m.groups() for line in PAGE.read_text().splitlines() if (m := re.match(pattern, line))]


CODE_ROWS = _rows(r"^\| `(.+)` \| `(\w+)` \| (.+) \|$")
SCRIPT_ROWS = _rows(r"^\| `((?:evaluate\.py|sb3-snn-export|study\.py|train\.py|quantize_twin\.py) .+)` \| (\d+) \| (.+) \|$")


def _tiny_snn(env, **policy_kwargs) -> PPO:
    return PPO("SNNPolicy", env, n_steps=64, batch_size=32, seed=0, device="cpu",
               policy_kwargs={"hidden_sizes": [8], "neuron_kwargs": {"reset_mechanism": "zero"}, **policy_kwargs})


def _with_node_change(graph, kind, change) -> nir.NIRGraph:
    """A copy of ``graph`` whose first node of type ``kind`` is changed by ``change(node)``."""
    nodes = dict(graph.nodes)
    name = next(n for n, node in nodes.items() if isinstance(node, kind))
    nodes[name] = change(nodes[name])
    return nir.NIRGraph(nodes=nodes, edges=list(graph.edges), metadata=dict(graph.metadata))


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    """The files the tables name (``{name}`` in a command, ``files["name"]`` in code): models, statistics
    and graphs, good and damaged, and a study whose one run has a damaged summary."""
    folder = tmp_path_factory.mktemp("bad_input")
    out = {"out": folder}
    pendulum = _tiny_snn("Pendulum-v1")
    graph = export_actor(pendulum)
    out["actor.nir"] = save_graph(folder / "actor.nir", graph)
    nir.write(folder / "nan_weights.nir", _with_node_change(
        graph, nir.Affine, lambda n: nir.Affine(weight=np.full_like(n.weight, np.nan), bias=n.bias)))
    nir.write(folder / "negative_tau.nir", _with_node_change(
        graph, nir.LIF, lambda n: nir.LIF(tau=-n.tau, r=n.r, v_leak=n.v_leak, v_threshold=n.v_threshold,
                                          v_reset=n.v_reset)))
    data = out["actor.nir"].read_bytes()
    (folder / "truncated.nir").write_bytes(data[: len(data) // 2])
    (folder / "empty.nir").write_bytes(b"")
    for name in ("nan_weights.nir", "negative_tau.nir", "truncated.nir", "empty.nir"):
        out[name] = folder / name

    venvs = {mode: VecNormalize(DummyVecEnv([lambda m=mode: gym.make("SpaceArmGrasp-v1", obs_mode=m)]))
             for mode in ("multimodal", "unimodal")}
    model = _tiny_snn(venvs["multimodal"])
    out["model.zip"] = folder / "model.zip"
    model.save(out["model.zip"])
    for mode, venv in venvs.items():
        out[f"stats_{mode}.pkl"] = folder / f"stats_{mode}.pkl"
        venv.save(str(out[f"stats_{mode}.pkl"]))
    PPO("MlpPolicy", venvs["multimodal"], n_steps=64, batch_size=32, device="cpu").save(folder / "mlp.zip")
    out["mlp.zip"] = folder / "mlp.zip"
    data = out["model.zip"].read_bytes()
    out["truncated.zip"] = folder / "truncated.zip"
    out["truncated.zip"].write_bytes(data[: len(data) // 2])
    out["foreign.nir"] = folder / "foreign.nir"
    shutil.copy(out["model.zip"], out["foreign.nir"])

    run = folder / "study" / "snn_multimodal_seed0"
    for condition in study.EVAL_CONDITIONS:   # every evaluation finished: only the run's summary is damaged
        (run / f"eval_{condition}").mkdir(parents=True)
        (run / f"eval_{condition}" / "summary.json").write_text("{}")
    (run / "summary.json").write_text('{"env_steps": 10')   # a write cut short
    out["study"] = folder / "study"
    return out


@pytest.fixture(scope="module")
def namespace(files) -> dict:
    """What the code column may use (the page's introduction lists it)."""
    def reset_env(**kwargs):
        env = gym.make("SpaceArmGrasp-v1", **kwargs)
        env.reset(seed=0)
        return env

    pendulum = _tiny_snn("Pendulum-v1")
    statistics = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]))
    return {"gym": gym, "np": np, "torch": torch, "PPO": PPO, "SpaceArmGraspEnv": SpaceArmGraspEnv, "R": R,
            "SpaceArmGraspVectorEnv": SpaceArmGraspVectorEnv, "ControlConfig": ControlConfig,
            "ResetConfig": ResetConfig, "MicrogravityConfig": MicrogravityConfig, "reset_env": reset_env,
            "checkpoints": checkpoints, "export_actor": export_actor, "load_actor": load_actor,
            "ObservationNormalization": ObservationNormalization, "snn_model": pendulum,
            "statistics": statistics, "files": files, "tmp": files["out"]}


def test_every_test_the_runs_table_names_exists():
    named = re.findall(r"`(tests/test_\w+\.py)::(test_\w+)`", PAGE.read_text())
    assert len(named) >= 12
    for path, name in named:
        source = (PAGE.parents[1] / path).read_text()
        assert re.search(rf"^def {name}\(", source, re.M), f"{path}::{name} named in docs/bad-input.md does not exist"


def test_the_tables_have_their_rows():
    assert len(CODE_ROWS) >= 45
    assert len(SCRIPT_ROWS) >= 8


@pytest.mark.parametrize("code,error,message", CODE_ROWS, ids=[r[0][:60] for r in CODE_ROWS])
def test_each_bad_input_gets_the_error_the_table_says(code, error, message, namespace):
    with pytest.raises(ERRORS[error]) as info:
        exec(code, dict(namespace))  # noqa: S102 (the documented snippets)
    assert message in str(info.value), str(info.value)


@pytest.mark.parametrize("command,status,message", SCRIPT_ROWS, ids=[r[0][:60] for r in SCRIPT_ROWS])
def test_each_bad_command_line_exits_as_the_table_says(command, status, message, files, capsys):
    name, *argv = shlex.split(re.sub(r"\{([^}]+)\}", lambda m: str(files[m.group(1)]), command))
    try:
        code = SCRIPTS[name](argv)
    except SystemExit as exit_:
        code = exit_.code
    stderr = capsys.readouterr().err
    assert code == int(status), stderr
    assert message in stderr, stderr


def test_a_policy_told_to_clamp_acts_on_a_nan_observation_as_on_the_mean(namespace):
    """The opt-in clamp of sb3_snn.nonfinite: NaN is the (normalised) mean 0, the same in SB3 and the graph."""
    model = _tiny_snn("Pendulum-v1", nonfinite_obs="clamp")
    with_nan, at_mean = np.array([np.nan, 0.5, -0.2], np.float32), np.array([0.0, 0.5, -0.2], np.float32)
    assert np.array_equal(model.predict(with_nan, deterministic=True)[0], model.predict(at_mean, deterministic=True)[0])
    actor = load_actor(namespace["files"]["actor.nir"], nonfinite_obs="clamp")
    assert torch.equal(actor(torch.tensor([[np.nan, 0.5, -0.2]])), actor(torch.tensor([[0.0, 0.5, -0.2]])))


def test_a_clamping_graph_with_statistics_maps_nan_to_their_mean_and_inf_to_their_clip(tmp_path):
    model = _tiny_snn("Pendulum-v1")
    stats = ObservationNormalization(np.array([0.3, -0.1, 2.0]), np.array([4.0, 1.0, 0.25]), 1e-8, 5.0)
    actor = load_actor(save_graph(tmp_path / "a.nir", export_actor(model, stats)),
                       nonfinite_obs="clamp")
    low, high = stats.input_bounds()
    got = actor(torch.tensor([[np.nan, np.inf, -np.inf]]))
    assert torch.equal(got, actor(torch.tensor([[0.3, high[1], low[2]]])))
