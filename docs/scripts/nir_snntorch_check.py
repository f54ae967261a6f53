"""Read an exported actor (``.nir``) with snnTorch's importer and compare its spikes with NIR's semantics.

snnTorch is not a dependency of this project; run this in an environment that has it:

    python -m sb3_snn.export results/nir/final_model.zip --vecnormalize results/nir/final_vecnormalize.pkl \\
        --out runs/actor.nir
    python -m venv /tmp/snn && /tmp/snn/bin/pip install torch snntorch nir nirtorch
    /tmp/snn/bin/python docs/scripts/nir_snntorch_check.py runs/actor.nir

It tries the whole graph first (snnTorch 1.0 has no LI node: it refuses the readout), then the
spiking encoder alone (``Input -> Affine -> LIF -> Output``), runs it for the graph's ``num_steps``
on observations drawn inside the graph's stated input box, and counts the spikes that differ from
the independent NumPy simulator of ``tests/nir_reference.py``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import nir
import numpy as np
import torch
from snntorch import utils
from snntorch.import_nir import import_from_nir

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))
from nir_reference import simulate  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("graph", type=Path, help="an actor written by sb3_snn.export")
    parser.add_argument("--observations", type=int, default=2000)
    args = parser.parse_args()
    graph = nir.read(str(args.graph))
    try:
        import_from_nir(graph)
        print("whole graph: imported")
    except Exception as error:  # noqa: BLE001 (reporting what snnTorch does with it)
        print(f"whole graph: snnTorch refuses it: {type(error).__name__}: {error}")

    nodes = {name: graph.nodes[name] for name in ("input", "affine_1", "lif_1")}
    nodes["output"] = nir.Output(output_type={"output": np.array(graph.nodes["lif_1"].output_type["output"])})
    encoder = nir.NIRGraph(nodes=nodes, edges=[("input", "affine_1"), ("affine_1", "lif_1"), ("lif_1", "output")],
                           metadata=dict(graph.metadata))
    net = import_from_nir(encoder)
    low, high = np.asarray(graph.metadata["input_low"]), np.asarray(graph.metadata["input_high"])
    rng = np.random.default_rng(0)
    obs = (low + high) / 2 + (high - low) / 20 * rng.standard_normal((args.observations, low.size))
    _, expected = simulate(encoder, obs, float(graph.metadata["dt"]), int(graph.metadata["num_steps"]))
    utils.reset(net)
    x, state, spikes = torch.as_tensor(np.clip(obs, low, high), dtype=torch.float32), None, []
    for _ in range(int(graph.metadata["num_steps"])):
        out, state = net(x, state)
        spikes.append(out.detach().numpy())
    spikes = np.stack(spikes)
    differ = int((spikes != expected["lif_1"]).sum())
    print(f"encoder (Input -> Affine -> LIF): snnTorch Leaky beta {float(net.lif_1.beta.flatten()[0]):.6f}, "
          f"threshold {float(net.lif_1.threshold):g}, reset {net.lif_1.reset_mechanism!r}")
    print(f"spikes that differ from NIR's semantics: {differ} of {spikes.size} "
          f"(spike rate {spikes.mean():.3f}; snnTorch runs float32, the reference float64)")


if __name__ == "__main__":
    main()
