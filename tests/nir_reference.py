"""An independent NumPy simulator of NIR graphs, written from NIR's node definitions (nir 1.0), for
the export's exactness tests. It shares no code with ``sb3_snn``: it reads the graph's nodes and
steps them under the discretisation ``sb3_snn.export`` states in the metadata (forward Euler with
step ``dt``, reset after the spike, states from zero, the input clamped to the metadata's
``input_low`` / ``input_high`` where given and held for ``num_steps`` steps).

NIR's definitions used (``nir.ir``):

* ``Affine``: ``y = W x + b``; ``Linear``: ``y = W x``.
* ``LIF``: ``tau dv/dt = (v_leak - v) + r I``; ``z = 1`` where ``v > v_threshold``, then ``v = v_reset``.
* ``LI``: ``tau dv/dt = (v_leak - v) + r I``; the output is ``v``.
* ``CubaLIF``: ``tau_syn dI/dt = -I + w_in x``, ``tau_mem dv/dt = (v_leak - v) + r I``; spikes and
  reset as ``LIF``. Discretised with the synaptic current updated first and the membrane driven
  by the new current (the order ``sb3_snn.export`` states in the metadata's convention).
"""

from __future__ import annotations

import numpy as np


def chain(graph) -> list[str]:
    """Node names from the input to the output of a graph without branches."""
    nxt = dict(graph.edges)
    start = (set(graph.nodes) - set(nxt.values())).pop()
    order = [start]
    while order[-1] in nxt:
        order.append(nxt[order[-1]])
    return order


def simulate(graph, obs: np.ndarray, dt: float, num_steps: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Run ``graph`` on ``obs`` ``(B, n_in)`` for ``num_steps`` steps of ``dt`` seconds, float64
    (clamped to ``graph.metadata["input_low"]`` / ``["input_high"]`` where given).

    :return: ``(outputs, spikes)``: the output node's value at each step ``(T, B, n_out)``, and
        each LIF / CubaLIF node's spikes ``(T, B, N)`` by node name.
    """
    outputs, spikes, _ = simulate_states(graph, obs, dt, num_steps)
    return outputs, spikes


def simulate_states(graph, obs: np.ndarray, dt: float,
                    num_steps: int) -> tuple[np.ndarray, dict[str, np.ndarray], dict[str, np.ndarray]]:
    """:func:`simulate`, also returning each neuron node's membrane ``v`` ``(T, B, N)`` by node name
    (after the step's integration, before its reset)."""
    order = chain(graph)
    x = np.asarray(obs, dtype=np.float64)
    if "input_low" in graph.metadata:
        x = np.clip(x, np.asarray(graph.metadata["input_low"]), np.asarray(graph.metadata["input_high"]))
    state = {}
    spikes = {name: [] for name in order if type(graph.nodes[name]).__name__ in ("LIF", "CubaLIF")}
    membranes = {name: [] for name in order if type(graph.nodes[name]).__name__ in ("LIF", "CubaLIF", "LI")}
    outputs = []
    for _ in range(num_steps):
        signal = x
        for name in order:
            node = graph.nodes[name]
            kind = type(node).__name__
            if kind in ("Input", "Output"):
                continue
            if kind == "Affine":
                signal = signal @ np.asarray(node.weight, np.float64).T + np.asarray(node.bias, np.float64)
            elif kind == "Linear":
                signal = signal @ np.asarray(node.weight, np.float64).T
            elif kind in ("LIF", "LI", "CubaLIF"):
                if kind == "CubaLIF":
                    current = state.get(name + ".I", np.zeros_like(signal))
                    current = current + dt / np.asarray(node.tau_syn, np.float64) * (
                        np.asarray(node.w_in, np.float64) * signal - current)
                    state[name + ".I"] = current
                    signal = current
                tau = np.asarray(node.tau_mem if kind == "CubaLIF" else node.tau, np.float64)
                r = np.asarray(node.r, np.float64)
                v_leak = np.asarray(node.v_leak, np.float64)
                v = state.get(name, np.zeros_like(signal))
                v = v + dt / tau * (v_leak - v + r * signal)
                membranes[name].append(v)
                if kind in ("LIF", "CubaLIF"):
                    z = v > np.asarray(node.v_threshold, np.float64)
                    v = np.where(z, np.asarray(node.v_reset, np.float64), v)
                    spikes[name].append(z.astype(np.float64))
                    signal = z.astype(np.float64)
                else:
                    signal = v
                state[name] = v
            else:
                raise ValueError(f"the reference does not simulate {kind} nodes")
        outputs.append(signal)
    return (np.stack(outputs), {name: np.stack(s) for name, s in spikes.items()},
            {name: np.stack(m) for name, m in membranes.items()})
