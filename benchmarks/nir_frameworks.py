"""The committed policy's NIR graphs in other frameworks, each through its own NIR importer and simulator.

    bash benchmarks/nir_venvs.sh                                   # /work/nirvenvs/<framework>, one each
    /work/nirvenvs/snntorch/bin/python benchmarks/nir_frameworks.py --framework torch   # the torch policy
    for fw in snntorch norse sinabs spikingjelly spyx rockpool; do
      /work/nirvenvs/$fw/bin/python benchmarks/nir_frameworks.py --framework $fw           # the check
      /work/nirvenvs/$fw/bin/python benchmarks/nir_frameworks.py --framework $fw --forms   # every readout form
    done
    python benchmarks/nir_frameworks.py --summarize                # results/nir/frameworks/README.md

For one framework: the committed graphs (``results/nir/actor*.nir``) in the form that framework
imports (:data:`FRAMEWORKS`: the readout node, ``unit_r``), each in two kinds (:data:`INPUTS`:
raw observations with the normalisation folded in, or ``VecNormalize``'s output), go through the
framework's own importer; the framework runs each for ``num_steps`` steps from rest per
observation on 2,000 observations of the task (4 envs x 500 steps of the torch policy acting on
the drifting cube, seed 2024: the observations of ``tests/test_export.py``), and its actions are
compared with the torch policy's (``model.predict``, float32, both clipped to [-1, 1]). Then the
framework's network (normalised-input graph) drives ``examples/evaluate.py``'s 100 episodes
(10 trials x 10 envs, seeds 1,000,000 + 10 k ..., the same envs). ``--framework torch`` drives the
same episodes with the torch policy; ``--summarize`` checks that every record was made with the
same task software as that one.

What each framework needs beyond its importer (the "workarounds", also in ``docs/nir.md``):

* every framework: the states are reset to rest before each observation, the observation is
  presented at each of the ``num_steps`` steps, the raw-input graph's clamp to
  ``metadata["input_low"/"input_high"]`` (``VecNormalize``'s clip; NIR has no clip node) is
  applied before the network, and with a LIF / CubaLIF readout the action is that node's membrane,
  read from the framework's neuron state (its spikes are all zero: the threshold is unreachable).
* framework-specific ones are stated in each adapter's docstring.

Writes ``<out>/<framework>.json`` (errors, lift rate, versions, machine; or the framework's exact
error where it refuses the graph); ``--summarize`` adds the pip error of a framework that did not
install (from ``--venvs``) and this package's own ``NIRActor`` measured alike, and writes the table.
"""

from __future__ import annotations

import argparse
import json
import time
import traceback
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from importlib import metadata
from pathlib import Path

import gymnasium as gym
import nir
import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize

import gym_spacearm
from gym_spacearm.vector import SpaceArmGraspVectorEnv
from sb3_snn.checkpoints import load_vec_normalize
from sb3_snn.export import READOUT_NODES, policy_actions
from sb3_snn.provenance import machine, software_versions
from sb3_snn.vec_env import VectorEnvAdapter
from spacearm_lab.evaluation import evaluate_success

ROOT = Path(__file__).resolve().parents[1]
#: The graphs' inputs: raw observations (the normalisation folded in) or VecNormalize's output.
INPUTS = ("raw", "normalized")


def graph_file(readout_node: str, inputs: str, unit_r: bool = False) -> str:
    """The committed graph (``results/nir/``) of a readout node form, input kind and ``unit_r``:
    ``actor.nir``, ``actor_lif.nir``, ``actor_lif_unit_r_normalized.nir``, ... (``results/nir/README.md``)."""
    return ("actor" + ("" if readout_node == "li" else f"_{readout_node}") + ("_unit_r" if unit_r else "")
            + ("" if inputs == "raw" else "_normalized") + ".nir")


@dataclass
class Args:
    framework: str = field(default="", metadata={"help": "the framework to check (one of FRAMEWORKS, or torch: the "
                                                         "torch policy's episodes); empty with --summarize"})
    readout_node: str = field(default="", metadata={"help": "the graph form to import (li, lif, cubalif); default: "
                                                            "the framework's entry in FRAMEWORKS"})
    model_dir: Path = field(default=ROOT / "results" / "nir", metadata={
        "help": "the folder with final_model.zip, final_vecnormalize.pkl and the actor*.nir graphs"})
    observations: int = field(default=2000, metadata={
        "help": "task observations the actions are compared on (4 envs x observations/4 steps, seed 2024)"})
    trials: int = field(default=10, metadata={"help": "closed-loop trials of n_envs episodes (examples/evaluate.py: 10)"})
    n_envs: int = field(default=10, metadata={"help": "envs per trial (examples/evaluate.py: 10)"})
    seed: int = field(default=1_000_000, metadata={
        "help": "seed of the first env of the first trial (examples/evaluate.py: 1,000,000)"})
    variant: str = field(default="drifting", metadata={"help": "the task variant (examples/evaluate.py's default)"})
    out: Path = field(default=ROOT / "results" / "nir" / "frameworks", metadata={
        "help": "where <framework>.json and README.md go"})
    venvs: Path = field(default=Path("/work/nirvenvs"), metadata={
        "help": "where benchmarks/nir_venvs.sh made the venvs (--summarize reads install logs there)"})
    summarize: bool = field(default=False, metadata={
        "help": "write the table of every <framework>.json in --out into its README.md and stop"})
    forms: bool = field(default=False, metadata={
        "help": "instead of the check: try every readout form's normalised-input graph (li, lif, cubalif, as "
                "committed) on the first 400 task observations; writes <framework>_forms.json"})


def parse_args(argv: list[str] | None = None) -> Args:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for f in Args.__dataclass_fields__.values():
        default, flag = f.default, f"--{f.name.replace('_', '-')}"
        if isinstance(default, bool):
            parser.add_argument(flag, action="store_true", help=f.metadata["help"])
        else:
            parser.add_argument(flag, type=Path if isinstance(default, Path) else type(default), default=default,
                                help=f.metadata["help"] + " (default: %(default)s)")
    args = Args(**vars(parser.parse_args(argv)))
    if not args.summarize and args.framework not in (*FRAMEWORKS, "torch"):
        parser.error(f"--framework must be one of {[*FRAMEWORKS, 'torch']}, got {args.framework!r}")
    if args.readout_node and args.readout_node not in READOUT_NODES:
        parser.error(f"--readout-node must be one of {list(READOUT_NODES)}, got {args.readout_node!r}")
    if args.observations < 4 or args.observations % 4:
        parser.error(f"--observations must be a multiple of 4 (4 envs), >= 4, got {args.observations}")
    if args.trials < 1 or args.n_envs < 1:
        parser.error(f"--trials and --n-envs must be >= 1, got {args.trials}, {args.n_envs}")
    return args


# --- the frameworks: each adapter imports a graph and returns observations (B, n_in) -> actions (B, n_out)

#: float32 inputs ``(B, n_in)`` -> outputs ``(B, n_out)`` (float64 copies of the framework's float32 values).
Runner = Callable[[np.ndarray], np.ndarray]




def snntorch_runner(graph) -> Runner:
    """snnTorch (``snntorch.import_nir.import_from_nir``): ``LIF`` -> ``snn.Leaky(reset_mechanism="zero",
    reset_delay=False)``, ``CubaLIF`` -> ``snn.Synaptic``, float32; no ``LI`` (refused). It assumes
    ``dt = 1e-4`` s (the export's default) and one threshold per layer (the export's readout
    threshold is one value). snnTorch 1.0.0 imports ``nirtorch`` without declaring it: installed
    beside it. State lives in the neurons (``init_hidden=True``): ``snntorch.utils.reset`` before
    each observation, the readout membrane is the readout neuron's ``mem``."""
    import snntorch.utils
    from snntorch.import_nir import import_from_nir

    steps, readout = int(graph.metadata["num_steps"]), _readout_name(graph)
    net = import_from_nir(graph)
    neuron = net.get_submodule(readout)

    def run(x: np.ndarray) -> np.ndarray:
        x = th.as_tensor(x)
        snntorch.utils.reset(net)
        with th.no_grad():
            for _ in range(steps):
                net(x)
            return neuron.mem.detach().to(th.float64).numpy().copy()

    return run


def norse_runner(graph) -> Runner:
    """Norse (``norse.torch.from_nir``, through ``nirtorch``'s ``GraphExecutor``): ``LIF`` ->
    ``LIFBoxCell``, ``CubaLIF`` -> an ``LIBoxCell`` synapse and a ``LIFBoxCell``, float32. Norse 1.1.0
    maps no ``LI`` node: it drops it without an error (the graph's output becomes the ``Affine``
    before it), so the readout is imported as ``LIF``. Its ``LIF`` ignores ``r`` (it warns), so the
    graph is the ``unit_r`` export (``r = 1``, folded into the affine layers: same dynamics). Its
    ``dt`` argument (default 1e-3 s) is given the graph's ``metadata["dt"]``. State is explicit:
    the executor's state is fed back at each step; the readout membrane is the readout node's
    ``LIFBoxFeedForwardState.v``."""
    import norse.torch

    steps, readout = int(graph.metadata["num_steps"]), _readout_name(graph)
    net = norse.torch.from_nir(graph, dt=float(graph.metadata["dt"]))

    def run(x: np.ndarray) -> np.ndarray:
        x, state = th.as_tensor(x), None
        with th.no_grad():
            for _ in range(steps):
                _, state = net(x, state)
        if readout not in state.state:
            raise ValueError(f"Norse dropped the readout node {readout!r} (no module mapped to it; the graph's "
                             "output became the node before it)")
        return _last_membrane(state.state[readout]).to(th.float64).numpy().copy()

    return run


def read_for_nir_1_0_4(path: Path):
    """A ``.nir`` file read with ``h5py`` into the installed NIR's classes, for NIR releases whose
    ``LIF`` has no ``v_reset`` (<= 1.0.4, the one Sinabs 3.1.3 pins: its ``nir.read`` rejects the
    field). Those releases' ``LIF`` resets by subtraction, so ``v_reset`` is dropped only where the
    runner restores the reset to it (Sinabs's ``MembraneReset()``, to 0); a nonzero one is refused."""
    import h5py

    def value(item):
        data = item[()]
        return data.decode() if isinstance(data, bytes) else np.asarray(data)

    with h5py.File(path, "r") as f:
        root = f["node"]
        nodes = {}
        for name, group in root["nodes"].items():
            fields = {key: value(group[key]) for key in group if key != "type"}
            kind = value(group["type"])
            if kind in ("LIF", "CubaLIF") and "v_reset" not in getattr(nir, kind).__dataclass_fields__:
                reset = fields.pop("v_reset")
                if np.any(reset != 0):
                    raise ValueError(f"{name}: v_reset must be 0 to be restored by MembraneReset(), got {reset}")
            if kind in ("Input", "Output"):
                nodes[name] = getattr(nir, kind)({f"{kind.lower()}": fields["shape"]})
            else:
                nodes[name] = getattr(nir, kind)(**fields)
        edges = [tuple(e.decode() if isinstance(e, bytes) else str(e) for e in row) for row in root["edges"][()]]
        metadata = {key: value(item) for key, item in root["metadata"].items()}
    metadata = {k: v.item() if isinstance(v, np.ndarray) and v.ndim == 0 else v for k, v in metadata.items()}
    return nir.NIRGraph(nodes=nodes, edges=edges, metadata=metadata)


def _last_membrane(entry) -> th.Tensor:
    """The last ``.v`` in a (nested) state tuple: a ``LIF``'s state, or a ``CubaLIF``'s membrane part
    (Norse's ``CubaLIF`` state is ``(synapse state, LIF state)``)."""
    if isinstance(getattr(entry, "v", None), th.Tensor):  # a state record (a NamedTuple is a tuple too)
        return entry.v.detach()
    for item in reversed(entry) if isinstance(entry, (tuple, list)) else ():
        try:
            return _last_membrane(item)
        except ValueError:
            continue
    raise ValueError(f"no membrane v in the readout's state {type(entry).__name__}")


def sinabs_graph(graph):
    """The graph restated in Sinabs's time-step convention, the same dynamics: Sinabs's ``LIF`` and
    ``ExpLeak`` decay by ``alpha = exp(-1 / tau)`` per step (``tau`` in steps) and add their input
    unscaled (``norm_input=False``), and its ``LI`` import requires ``r = 1``. So each neuron node
    gets ``tau' = -1 / ln(beta)`` with ``beta = 1 - dt / tau`` and ``r' = 1``, valid where the graph's
    input scaling ``r dt / tau`` is 1 (the export's default, checked here)."""
    dt = float(graph.metadata["dt"])
    nodes = {}
    for name, node in graph.nodes.items():
        if isinstance(node, (nir.LIF, nir.LI)):
            tau, r = np.asarray(node.tau, np.float64), np.asarray(node.r, np.float64)
            if not np.allclose(r * dt / tau, 1.0, rtol=1e-12, atol=0):
                raise ValueError(f"{name}: r dt / tau must be 1 for Sinabs's unscaled input, got {r * dt / tau}")
            steps_tau, ones = -1.0 / np.log(1.0 - dt / tau), np.ones_like(tau)
            if isinstance(node, nir.LI):
                node = nir.LI(tau=steps_tau, r=ones, v_leak=node.v_leak)
            else:
                reset = {"v_reset": node.v_reset} if hasattr(node, "v_reset") else {}
                node = nir.LIF(tau=steps_tau, r=ones, v_leak=node.v_leak, v_threshold=node.v_threshold, **reset)
        nodes[name] = node
    return nir.NIRGraph(nodes=nodes, edges=list(graph.edges), metadata=dict(graph.metadata))


def sinabs_runner(graph) -> Runner:
    """Sinabs (``sinabs.from_nir``, through ``nirtorch``): ``LIF`` -> ``LIFSqueeze``, ``LI`` ->
    ``ExpLeakSqueeze`` (its output is its membrane), float32, ``num_timesteps`` = the graph's
    ``num_steps`` (a batch is ``(B * T, ...)``, each observation repeated T times). Workarounds: the
    graph is read for the NIR release Sinabs pins (:func:`read_for_nir_1_0_4`) and restated in
    Sinabs's step convention (:func:`sinabs_graph`), and the importer leaves
    Sinabs's ``LIF`` defaults, several spikes per step (``MultiSpike``) and reset by subtraction,
    where the graph says one spike and reset to ``v_reset = 0``: each imported ``LIFSqueeze`` gets
    Sinabs's own ``SingleSpike`` and ``MembraneReset()``. (Sinabs fires at ``v >= threshold``, the
    graph at ``v > threshold``: they differ only at equality.) States are reset before each batch."""
    import sinabs
    import sinabs.layers as sl
    from sinabs.activation import MembraneReset, SingleSpike

    steps, readout = int(graph.metadata["num_steps"]), _readout_name(graph)
    net = sinabs.from_nir(sinabs_graph(graph), num_timesteps=steps)
    for module in net.modules():
        if type(module) is sl.LIFSqueeze:
            module.spike_fn, module.reset_fn = SingleSpike, MembraneReset()
    membrane = net.get_submodule(readout) if isinstance(graph.nodes[readout], nir.LIF) else None

    def run(x: np.ndarray) -> np.ndarray:
        x = th.as_tensor(x)
        for module in net.modules():
            if isinstance(module, sl.StatefulLayer):
                module.reset_states()
        with th.no_grad():
            out = net(x.repeat_interleave(steps, dim=0))
        if membrane is not None:  # a LIF readout: its v_mem after the last step, not its (zero) spikes
            return membrane.v_mem.detach().to(th.float64).numpy().copy()
        out = out[0] if isinstance(out, tuple) else out
        return out.reshape(x.shape[0], steps, -1)[:, -1].to(th.float64).numpy().copy()

    return run


def spyx_runner(graph) -> Runner:
    """Spyx (``spyx.nir.from_nir``, JAX / Flax NNX): ``LIF`` -> ``spyx.nn.LIF`` with
    ``beta = 1 - dt / tau`` (``dt`` given: the graph's ``metadata["dt"]``), ``CubaLIF`` ->
    ``CuBaLIF``; no ``LI`` except before a ``Threshold`` (refused otherwise), float32. Its importer
    builds the model and runs it on the input it is given: called once to build it, then the
    model's own step ``model(x, state)`` is run ``num_steps`` times from ``model.initial_state``;
    the readout membrane is the last layer's state. Spyx's ``LIF`` is another neuron model than
    the graph's: it spikes from the previous step's membrane (``H(V[t-1] - threshold)``) and resets
    by subtraction; nothing in the importer maps NIR's ``v_reset`` (measured, not corrected)."""
    import os

    os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")
    import jax.numpy as jnp
    import spyx.nir

    steps = int(graph.metadata["num_steps"])
    n_in = int(np.asarray(graph.nodes["input"].input_type["input"])[0])
    model, _ = spyx.nir.from_nir(graph, jnp.zeros((steps, 1, n_in), jnp.float32), dt=float(graph.metadata["dt"]))
    cuba = isinstance(graph.nodes[_readout_name(graph)], nir.CubaLIF)

    def run(x: np.ndarray) -> np.ndarray:
        x = jnp.asarray(x)
        state = model.initial_state(x.shape[0])
        for _ in range(steps):
            _, state = model(x, state)
        readout_state = np.asarray(state[-1], dtype=np.float64)
        return np.split(readout_state, 2, -1)[0].copy() if cuba else readout_state.copy()  # CuBaLIF: [V, I]

    return run


def spikingjelly_runner(graph) -> Runner:
    """SpikingJelly (``spikingjelly.activation_based.nir_exchange.import_from_nir``, through
    ``nirtorch``): ``LIF`` -> ``LIFNode(tau=tau/dt, decay_input=False, v_reset)`` (hard reset,
    ``H = V - V/tau + X``: the graph's update where ``r = tau/dt``), ``CubaLIF`` -> ``CUBALIFNode``;
    no ``LI``; one ``tau`` and threshold per layer; ``dt`` given: the graph's ``metadata["dt"]``.
    Float32. The module's forward returns ``(output, state)``, a dict by node name: the state is
    fed back at each step, and the readout membrane is ``state[readout]``'s ``v`` (its memories in
    the module's order; the functional forward leaves the module's own ``v`` at its initial value)."""
    from spikingjelly.activation_based import functional
    from spikingjelly.activation_based.nir_exchange import import_from_nir

    steps, readout = int(graph.metadata["num_steps"]), _readout_name(graph)
    net = import_from_nir(graph, dt=float(graph.metadata["dt"]))
    memories = list(net.get_submodule(readout).module._memories)  # the state's order: ("v",) or ("v", "c")

    def run(x: np.ndarray) -> np.ndarray:
        x, state = th.as_tensor(x), None
        functional.reset_net(net)
        with th.no_grad():
            for _ in range(steps):
                _, state = net(x, state)
        v = state[readout][memories.index("v")]
        return v.detach().to(th.float64).numpy().copy()

    return run


def rockpool_runner(graph) -> Runner:
    """Rockpool (``rockpool.nn.modules.torch.nir.from_nir``, through ``nirtorch``): ``LI`` ->
    ``ExpSynTorch``, ``LIF`` -> ``LIFNeuronTorch``, ``CubaLIF`` -> ``LIFTorch``, each with
    ``dt = tau / (1 + r)``. A module evolves a whole ``(B, T, N)`` input: the observation is
    repeated T times and the readout's output at the last step is the action."""
    from rockpool.nn.modules.torch.nir import from_nir

    steps = int(graph.metadata["num_steps"])
    net = from_nir(graph)

    def run(x: np.ndarray) -> np.ndarray:
        x = th.as_tensor(x)[:, None, :].repeat(1, steps, 1)
        with th.no_grad():
            out = net(x)
        out = out[0] if isinstance(out, tuple) else out
        return out[:, -1].to(th.float64).numpy().copy()

    return run


def _readout_name(graph) -> str:
    return READOUT_NODES[graph.metadata["readout_node"]]


@dataclass(frozen=True)
class Framework:
    """One framework's check: its distribution, the graph form it imports, its adapter."""

    distribution: str
    readout_node: str
    runner: Callable[[object], Runner]
    extra_distributions: tuple[str, ...] = field(default=())
    unit_r: bool = False
    reader: Callable[[Path], object] = field(default=lambda path: nir.read(str(path)))


#: Every framework checked: the graph form each imports (NIR's table: LI only into Norse, Rockpool,
#: Sinabs and Nengo).
FRAMEWORKS: dict[str, Framework] = {
    "snntorch": Framework("snntorch", "lif", snntorch_runner, ("nirtorch",)),
    "norse": Framework("norse", "lif", norse_runner, unit_r=True),
    "sinabs": Framework("sinabs", "li", sinabs_runner, reader=read_for_nir_1_0_4),
    "spyx": Framework("spyx", "lif", spyx_runner, ("jax", "flax")),
    "spikingjelly": Framework("spikingjelly", "lif", spikingjelly_runner),
    "rockpool": Framework("rockpool", "li", rockpool_runner),
}


# --- the task: the comparison observations and the closed loop


def task_observations(model, stats_path: Path, n: int, seed: int = 2024) -> np.ndarray:
    """Raw observations ``(n, obs_dim)`` of the torch policy acting on the drifting cube (4 envs)."""
    venv = VecNormalize.load(str(stats_path), VecMonitor(VectorEnvAdapter(
        SpaceArmGraspVectorEnv(4, obs_mode="multimodal", stage=3, variant="drifting"))))
    venv.training, venv.norm_reward = False, False
    venv.seed(seed)
    obs = venv.reset()
    raw = []
    for _ in range(n // 4):
        raw.append(venv.get_original_obs())
        obs, *_ = venv.step(model.predict(obs, deterministic=True)[0])
    venv.close()
    return np.concatenate(raw)


def evaluation_venv(n_envs: int, seed: int, variant: str, stats_path: Path | None):
    """``examples/evaluate.py``'s trial: ``n_envs`` envs of the full task seeded ``seed, seed + 1, ...``
    (normalised like in training with ``stats_path``; raw observations without it)."""
    venv = DummyVecEnv([lambda: gym.make("SpaceArmGrasp-v1", obs_mode="multimodal", stage=3,
                                         variant=tuple(variant.split(",")))] * n_envs)
    venv.seed(seed)
    if stats_path is not None:
        venv = VecNormalize.load(str(stats_path), venv)
        venv.training, venv.norm_reward = False, False
    return venv


def closed_loop(predict: Runner, args: Args, stats_path: Path | None) -> dict:
    """Lift, grasp and approach rates of ``predict`` over ``args.trials`` x ``args.n_envs`` episodes."""
    counts = {"approached": 0, "grasped": 0, "lifted": 0}
    per_trial, episodes, start = [], 0, time.perf_counter()
    for k in range(args.trials):
        venv = evaluation_venv(args.n_envs, args.seed + k * args.n_envs, args.variant, stats_path)
        report = evaluate_success(predict, venv, args.n_envs)
        venv.close()
        episodes += report.episodes
        for key in counts:
            counts[key] += report.counts[key]
        per_trial.append(report.counts["lifted"])
    return {"episodes": episodes, **{f"{k}_rate": v / episodes for k, v in counts.items()},
            "lifted_per_trial": per_trial, "seconds": round(time.perf_counter() - start, 1)}


def versions(framework: Framework | None) -> dict[str, str]:
    """The framework's, NIR's and the task's distributions' installed versions."""
    names = (() if framework is None else (framework.distribution, *framework.extra_distributions)) + ("nir", "nirtorch")
    out = {}
    for name in dict.fromkeys(names):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return {**out, **software_versions(modules=(gym_spacearm,))}


def check(args: Args) -> dict:
    """Import, compare actions, drive the task; the record written to ``<out>/<framework>.json``.

    Two graphs of each form: ``raw`` (``actor*.nir``, the normalisation folded in, raw observations
    clamped to the metadata's box) and ``normalized`` (``actor*_normalized.nir``, exported without
    the ``VecNormalize`` statistics, taking ``VecNormalize``'s output, computed in float64 as SB3
    does, then cast to float32: the very input of the torch policy). Actions are compared for both;
    the closed loop runs the ``normalized`` one."""
    if args.framework == "torch":
        return torch_policy_record(args)
    framework = FRAMEWORKS[args.framework]
    form = args.readout_node or framework.readout_node
    record: dict = {"framework": args.framework, "readout_node": form,
                    "graphs": {kind: graph_file(form, kind, framework.unit_r) for kind in INPUTS},
                    "versions": versions(framework), "machine": machine(), "args": {
                        k: str(v) if isinstance(v, Path) else v for k, v in asdict(args).items()}}
    graphs = {kind: framework.reader(args.model_dir / record["graphs"][kind]) for kind in INPUTS}
    record["nodes"] = [type(graphs["raw"].nodes[name]).__name__ for name in _chain_names(graphs["raw"])]
    runs = {}
    try:
        for kind, graph in graphs.items():
            runs[kind] = framework.runner(graph)
    except Exception as error:  # the framework's own refusal, recorded verbatim
        record["import_error"] = f"{type(error).__name__}: {error}"
        record["traceback"] = traceback.format_exc(limit=-3)
        return record
    model = PPO.load(args.model_dir / "final_model.zip", device="cpu")
    stats_path = args.model_dir / "final_vecnormalize.pkl"
    stats = load_vec_normalize(stats_path, model.observation_space, model.action_space)
    low, high = (np.asarray(graphs["raw"].metadata[k], np.float64) for k in ("input_low", "input_high"))
    inputs = {"raw": lambda o: np.clip(np.asarray(o, np.float64), low, high).astype(np.float32),
              "normalized": lambda o: stats.normalize_obs(np.asarray(o, np.float64)).astype(np.float32)}
    obs = task_observations(model, stats_path, args.observations)
    deployed = model.predict(inputs["normalized"](obs), deterministic=True)[0]
    exact = policy_actions(model, obs, stats)  # float64, unclipped
    record["actions"] = {}
    for kind, run in runs.items():
        got = run(inputs[kind](obs))
        errors = np.abs(np.clip(got, -1, 1) - deployed).max(1)
        record["actions"][kind] = {
            "observations": len(obs),
            "max_abs_error_vs_policy": float(errors.max()),
            "observations_over_1e-5": int((errors > 1e-5).sum()),
            "max_abs_error_vs_policy_float64_unclipped": float(np.abs(got - exact).max()),
        }
    run = runs["normalized"]
    record["closed_loop"] = {
        "input": "normalized",
        "framework": closed_loop(lambda o: np.clip(run(o.astype(np.float32)), -1.0, 1.0), args, stats_path),
    }
    return record


#: Observations the readout forms are tried on (``--forms``).
FORMS_OBSERVATIONS = 400


def forms_record(args: Args) -> dict:
    """``--forms``: each readout form's committed normalised-input graph (``li``, ``lif``, ``cubalif``;
    ``r = tau/dt``) through the framework's importer, its largest action error on the first
    :data:`FORMS_OBSERVATIONS` task observations, or the framework's refusal verbatim."""
    framework = FRAMEWORKS[args.framework]
    model = PPO.load(args.model_dir / "final_model.zip", device="cpu")
    stats_path = args.model_dir / "final_vecnormalize.pkl"
    stats = load_vec_normalize(stats_path, model.observation_space, model.action_space)
    obs = task_observations(model, stats_path, FORMS_OBSERVATIONS)
    x = stats.normalize_obs(obs).astype(np.float32)
    deployed = model.predict(x, deterministic=True)[0]
    forms = {}
    for form in READOUT_NODES:
        name = graph_file(form, "normalized")
        try:
            got = framework.runner(framework.reader(args.model_dir / name))(x)
            forms[form] = {"graph": name, "max_abs_error_vs_policy": float(np.abs(np.clip(got, -1, 1) - deployed).max())}
        except Exception as error:  # the framework's own refusal, recorded verbatim
            forms[form] = {"graph": name, "error": f"{type(error).__name__}: {error}".splitlines()[0][:300]}
    return {"framework": args.framework, "observations": len(obs), "versions": versions(framework), "forms": forms}


def torch_policy_record(args: Args) -> dict:
    """``--framework torch``: the torch policy itself (``model.predict``, float32) on the same episodes."""
    model = PPO.load(args.model_dir / "final_model.zip", device="cpu")
    stats_path = args.model_dir / "final_vecnormalize.pkl"
    return {"framework": "torch", "versions": versions(None), "machine": machine(),
            "args": {k: str(v) if isinstance(v, Path) else v for k, v in asdict(args).items()},
            "closed_loop": {"input": "normalized", "framework": closed_loop(
                lambda o: model.predict(o, deterministic=True)[0], args, stats_path)}}


def _chain_names(graph) -> list[str]:
    nxt = dict(graph.edges)
    order = [(set(graph.nodes) - set(nxt.values())).pop()]
    while order[-1] in nxt:
        order.append(nxt[order[-1]])
    return order


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    th.set_num_threads(1)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.summarize:
        print(summarize(args))
        return 0
    if args.forms:
        record = forms_record(args)
        (args.out / f"{args.framework}_forms.json").write_text(json.dumps(record, indent=2) + "\n")
        print(json.dumps(record["forms"], indent=1))
        return 0
    record = check(args)
    path = args.out / f"{args.framework}.json"
    path.write_text(json.dumps(record, indent=2) + "\n")
    print(json.dumps({k: record.get(k) for k in ("framework", "nodes", "import_error", "actions", "closed_loop")},
                     indent=1))
    return 0


#: Frameworks benchmarks/nir_venvs.sh tries to install that have no adapter here (none installs).
INSTALL_ONLY = ("lava-nc",)
#: Within this of the torch policy's actions (max over 2,000 observations x 7) counts as float32 rounding.
FLOAT32_TOLERANCE = 1e-5
#: Within this of the torch policy's lift rate (fraction of the 100 episodes) counts as reproduced.
LIFT_TOLERANCE = 0.02


def install_record(name: str, venvs: Path) -> dict | None:
    """The exact pip error of a framework that did not install (``<venvs>/<name>.log``), or ``None``."""
    log = venvs / f"{name}.log"
    if not log.is_file():
        return None
    errors = [line for line in log.read_text().splitlines() if line.startswith("ERROR:")]
    if not errors:
        return None
    return {"framework": name, "install_error": "\n".join(errors),
            "command": f"pip install -c torch-pin.txt {name}  (benchmarks/nir_venvs.sh)"}


def nir_actor_record(args: Args) -> dict:
    """This package's own :class:`~sb3_snn.export.NIRActor` on the ``li`` graphs, in float32 and
    float64: the same action errors as a framework's, as the reference for the raw-input graph."""
    from sb3_snn.export import NIRActor

    model = PPO.load(args.model_dir / "final_model.zip", device="cpu")
    stats_path = args.model_dir / "final_vecnormalize.pkl"
    stats = load_vec_normalize(stats_path, model.observation_space, model.action_space)
    obs = task_observations(model, stats_path, args.observations)
    normalized = stats.normalize_obs(obs)
    deployed = model.predict(normalized.astype(np.float32), deterministic=True)[0]
    record: dict = {"framework": "sb3_snn.export.NIRActor", "versions": versions(None), "actions": {}}
    for kind in INPUTS:
        graph = nir.read(str(args.model_dir / graph_file("li", kind)))
        x = obs if kind == "raw" else normalized  # NIRActor clamps the raw graph's input itself
        for dtype in (th.float32, th.float64):
            got = NIRActor(graph).to(dtype)(th.as_tensor(x, dtype=dtype)).to(th.float64).numpy()
            errors = np.abs(np.clip(got, -1, 1) - deployed).max(1)
            record["actions"][f"{kind}_{str(dtype).split('.')[-1]}"] = {
                "max_abs_error_vs_policy": float(errors.max()), "observations_over_1e-5": int((errors > 1e-5).sum())}
    return record


def forms_table(forms: dict[str, dict]) -> list[str]:
    """The ``--forms`` records as a table: per framework, what each readout form's graph gives."""
    if not forms:
        return []

    def cell(entry: dict) -> str:
        if "error" in entry:
            return f"fails: `{entry['error']}`"
        error = entry["max_abs_error_vs_policy"]
        return f"{error:.2g}" + (" (runs, not the policy)" if error > FLOAT32_TOLERANCE else "")

    n = next(iter(forms.values()))["observations"]
    rows = [f"Readout forms (`--forms`): each form's normalised-input graph as committed (`r = tau/dt`), max action "
            f"error on {n} task observations, or the importer's refusal.", "",
            "| Framework | `li` | `lif` | `cubalif` |", "|---|---|---|---|"]
    for name, record in sorted(forms.items()):
        rows.append(f"| {name} | " + " | ".join(cell(record["forms"][form]) for form in READOUT_NODES) + " |")
    return [*rows, ""]


def summarize(args: Args) -> str:
    """The table of every ``<out>/*.json`` (and, for a framework that did not install, its pip error
    from ``--venvs``, written to ``<out>/<name>.json``), with this package's ``NIRActor`` measured
    alike (``<out>/nir_actor.json``), written to ``<out>/README.md`` and returned."""
    reference = nir_actor_record(args)
    (args.out / "nir_actor.json").write_text(json.dumps(reference, indent=2) + "\n")
    for name in (*FRAMEWORKS, *INSTALL_ONLY):
        path = args.out / f"{name}.json"
        record = None if path.is_file() else install_record(name, args.venvs)
        if record is not None:
            path.write_text(json.dumps(record, indent=2) + "\n")
    records = {p.stem: json.loads(p.read_text()) for p in sorted(args.out.glob("*.json"))}
    records.pop("nir_actor")
    forms = {name[: -len("_forms")]: records.pop(name) for name in list(records) if name.endswith("_forms")}
    torch_record = records.pop("torch", None)
    torch_lift = torch_record["closed_loop"]["framework"]["lifted_rate"] if torch_record else float("nan")
    task_versions = ("mujoco", "gymnasium", "numpy", "stable-baselines3", "torch")
    rows = ["| Framework | Version | Graph imported (nodes) | Max action error, normalised-input graph | "
            "Max action error, raw-input graph | Lift, framework | Lift, torch policy | Reproduced |",
            "|---|---|---|---|---|---|---|---|"]
    for name, rec in sorted(records.items(), key=lambda kv: ("install_error" in kv[1], "import_error" in kv[1], kv[0])):
        version = rec.get("versions", {}).get(FRAMEWORKS[name].distribution if name in FRAMEWORKS else name, "")
        if "install_error" in rec:
            rows.append(f"| {name} | not installed | | `{' '.join(rec['install_error'].splitlines())}` | | | | no |")
            continue
        nodes = " -> ".join(rec["nodes"][1:-1])
        graphs = ", ".join(f"`{g}`" for g in rec["graphs"].values())
        if rec.get("import_error"):
            rows.append(f"| {name} | {version} | {graphs}: {nodes} | import refused: `{rec['import_error']}` | | | | no |")
            continue
        errors = rec["actions"]
        lift = rec["closed_loop"]["framework"]["lifted_rate"]
        same_software = torch_record is not None and all(
            rec["versions"].get(k) == torch_record["versions"].get(k) for k in task_versions)
        ok = (errors["normalized"]["max_abs_error_vs_policy"] <= FLOAT32_TOLERANCE
              and abs(lift - torch_lift) <= LIFT_TOLERANCE and same_software)
        rows.append(f"| {name} | {version} | {graphs}: {nodes} | {errors['normalized']['max_abs_error_vs_policy']:.2g} | "
                    f"{errors['raw']['max_abs_error_vs_policy']:.2g} "
                    f"({errors['raw']['observations_over_1e-5']} obs. > 1e-5) | {lift:.0%} | {torch_lift:.0%} | "
                    f"{'yes' if ok else 'no'} |")
    episodes = torch_record["closed_loop"]["framework"]["episodes"] if torch_record else 0
    text = "\n".join([
        "# NIR graphs of the committed policy in other frameworks",
        "",
        "Made by `benchmarks/nir_frameworks.py` (its docstring has the commands; each framework in its own",
        "venv from `benchmarks/nir_venvs.sh`). Action errors: largest |framework - torch policy| over",
        f"{next(iter(r['actions']['normalized']['observations'] for r in records.values() if r.get('actions')), 0)} "
        "task observations x 7 actions, both clipped to [-1, 1], the torch policy being `model.predict`",
        f"(float32). Lift: {episodes} episodes, `examples/evaluate.py`'s seeds, driven by the framework's",
        "simulation of the normalised-input graph, and by the torch policy. Reproduced: action error",
        f"<= {FLOAT32_TOLERANCE:g}, lift within {LIFT_TOLERANCE * 100:g} percentage points of the torch policy's,",
        "same task software.",
        "",
        *rows,
        "",
        *forms_table(forms),
        "This package's own `NIRActor` measured alike (`nir_actor.json`): normalised-input graph "
        + ", ".join(f"{k.split('_')[1]} {v['max_abs_error_vs_policy']:.2g}" for k, v in reference["actions"].items()
                    if k.startswith("normalized")) + "; raw-input graph "
        + ", ".join(f"{k.split('_')[1]} {v['max_abs_error_vs_policy']:.2g} ({v['observations_over_1e-5']} obs. > 1e-5)"
                    for k, v in reference["actions"].items() if k.startswith("raw")) + ".",
        "",
        "Versions, machine and every figure: `<framework>.json` beside this file.",
        "",
    ])
    (args.out / "README.md").write_text(text)
    return text


if __name__ == "__main__":
    raise SystemExit(main())
