"""Export a trained :class:`~sb3_snn.policy.SNNPolicy` actor to NIR, and run a NIR actor back in torch.

NIR (the Neuromorphic Intermediate Representation, ``pip install nir``; Pedersen et al., Nat.
Commun. 2024) describes neurons in continuous time; this package's neurons are discrete. The
export states the discretisation it assumes in the graph's metadata (:data:`CONVENTION`):

.. code-block:: text

    forward Euler with step dt:   v[t] = v[t-1] + dt/tau (v_leak - v[t-1] + r I[t])
    with v_leak = 0, r = tau/dt:  v[t] = beta v[t-1] + I[t],   beta = 1 - dt/tau,  tau = dt/(1 - beta)
    LIF:  z[t] = 1 if v[t] > v_threshold;  then v[t] = v_reset (= 0)
    LI:   the same integrator without spikes; its membrane is the output
    CubaLIF: I[t] = I[t-1] + dt/tau_syn (w_in x[t] - I[t-1]), then the LIF update driven by I[t]

The actor's deterministic action path becomes ``Input -> Affine -> LIF [-> Affine -> LIF ...] ->
Affine -> <readout node> -> Output``. The readout node is chosen with ``readout_node``
(:data:`READOUT_NODES`), because importers differ in the nodes they accept (NIR's table of
supported primitives: ``LI`` imports into Norse, Rockpool, Sinabs and Nengo but not snnTorch,
Lava, SpiNNaker2 or Spyx; ``LIF`` and ``CubaLIF`` import almost everywhere):

* ``"li"`` (default): an ``LI`` node, the readout as it is;
* ``"lif"``: a ``LIF`` node with the LI's ``tau``, ``r`` and ``v_leak``, ``v_reset = 0`` and a
  threshold it cannot reach (:func:`unreachable_threshold`): it never spikes, so no reset ever
  happens and its membrane is the LI's at every step;
* ``"cubalif"``: a ``CubaLIF`` node with ``tau_syn = dt`` (``dt/tau_syn = 1``: ``I[t] = w_in x[t]``,
  the synapse passes its input on within the step), ``w_in = 1``, the LI's membrane parameters
  and the same unreachable threshold: again exactly the LI.

With ``"lif"`` / ``"cubalif"`` the output is the readout node's membrane ``v`` (its spikes are
all zero), which an importer exposes as that node's state. ``unit_r`` writes ``r = 1``, folded
into the affine layers, for importers that ignore ``r``.

The observation is presented unchanged at each of the ``num_steps`` time steps, every state
starting from zero (one inference per observation, no state across observations); the output is
the readout membrane reduced over the steps by the policy's readout (``"last"``: the last step's
membrane). For a Gaussian policy it is the mean action (clip it to
the action bounds, as SB3's ``predict`` does); for a discrete one, the logits.

Exactness. The policy's LIF with ``reset_mechanism="zero"`` is NIR's LIF with ``v_reset = 0``
(the delayed reset of snnTorch's convention zeroes the membrane before the next step's
integration, which is when NIR's reset takes effect). NIR 1.0 has no reset by subtraction, this
package's default: such a policy is exported only with ``allow_subtract_reset=True``, which warns,
and :func:`action_error` measures what the approximation costs. At ``num_steps = 1`` no reset ever
acts (the membrane starts from zero for each observation and the one step's spikes come before any
reset), so a policy of either reset exports exactly, without the flag. ``VecNormalize`` statistics are
folded into the first affine layer (``W' = W / sigma``, ``b' = b - W mu / sigma``). NIR has no
clip node for ``VecNormalize``'s ``clip_obs``; clipping the normalised value is clamping the raw
one to ``mu -/+ clip_obs sigma``, so the graph's metadata states that input domain
(``input_low``, ``input_high``) and the importer clamps to it: exact for every observation.
Derived parameters are computed in float64.

    graph = export_actor(model, vec_normalize)        # a PPO/A2C model or its SNNPolicy
    save_graph("actor.nir", graph)
    actor = load_actor("actor.nir")                   # an nn.Module: raw observations -> actions
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.distributions import DiagGaussianDistribution
from stable_baselines3.common.torch_layers import FlattenExtractor
from torch import nn

from sb3_snn.checkpoints import atomic_write, load_sb3_model, load_vec_normalize
from sb3_snn.energy import AC_PJ, MAC_PJ, EnergyEstimate, snn_estimate
from sb3_snn.neurons import LIF, READOUTS, NonSpikingLIF
from sb3_snn.nonfinite import check_nonfinite_mode, guard_observations, guard_raw_observations
from sb3_snn.policy import SNNPolicy

#: s: the time step the continuous-time NIR parameters are stated for. Any value > 0 gives the same
#: discrete dynamics (only dt/tau and r = tau/dt enter them); 1e-4 s because snnTorch's importer
#: (1.0) ignores the metadata and assumes it, so LIF nodes reach snnTorch with the right beta.
DEFAULT_DT = 1e-4
#: The discretisation the graph assumes, written into its metadata.
CONVENTION = (
    "forward Euler with step dt: v[t] = v[t-1] + dt/tau * (v_leak - v[t-1] + r * I[t]); "
    "LIF: z[t] = (v[t] > v_threshold), then v[t] = v_reset where z[t]; LI: no spikes; "
    "CubaLIF: I[t] = I[t-1] + dt/tau_syn * (w_in * x[t] - I[t-1]) first, then the LIF update with tau_mem "
    "driven by I[t]; "
    "all states start at 0 for each observation, which is clamped to [input_low, input_high] "
    "(where given) and presented unchanged at each of the num_steps steps; the output is the LI "
    "membrane reduced over the steps by 'readout' (for a LIF or CubaLIF readout node, whose threshold is "
    "unreachable, its membrane v)"
)
#: Node names of the exported chain (``affine_1``, ``lif_1``, ... then ``affine_out`` and the readout node).
READOUT_AFFINE, READOUT_LI = "affine_out", "li_out"
#: The node types the readout can be exported as (``readout_node``), and each one's node name.
READOUT_NODES = {"li": READOUT_LI, "lif": "lif_out", "cubalif": "cubalif_out"}
#: Factor between the unreachable readout threshold and the bound on the readout membrane.
THRESHOLD_MARGIN = 2.0


@dataclass(frozen=True)
class ObservationNormalization:
    """``VecNormalize``'s observation transform ``clip((x - mean) / sqrt(var + epsilon), -clip_obs, clip_obs)``.

    :param mean: ``(obs_dim,)`` running mean.
    :param var: ``(obs_dim,)`` running variance.
    :param epsilon: added to ``var`` before the square root.
    :param clip_obs: bound of the normalised observation.
    """

    mean: np.ndarray
    var: np.ndarray
    epsilon: float
    clip_obs: float

    def __post_init__(self) -> None:
        mean, var = np.asarray(self.mean, dtype=np.float64), np.asarray(self.var, dtype=np.float64)
        if mean.ndim != 1 or var.shape != mean.shape:
            raise ValueError(f"the statistics' mean and var must be vectors of one shape, got {mean.shape} and {var.shape}")
        bad = np.flatnonzero(~np.isfinite(mean) | ~np.isfinite(var) | (var < 0))
        if bad.size:
            raise ValueError(f"the normalisation statistics hold NaN, inf or a negative variance at entries "
                             f"{bad[:10].tolist()}{' ...' if bad.size > 10 else ''} (mean {mean[bad[:3]].tolist()}, var "
                             f"{var[bad[:3]].tolist()}): not statistics of a training run")
        for name in ("epsilon", "clip_obs"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"the normalisation's {name} must be a finite number > 0, got {value!r}")

    @classmethod
    def from_vec_normalize(cls, vec_normalize: Any) -> ObservationNormalization:
        """The statistics of an SB3 ``VecNormalize`` (with ``norm_obs=True`` and a Box observation)."""
        if not getattr(vec_normalize, "norm_obs", False):
            raise ValueError("vec_normalize does not normalise observations (norm_obs=False): pass None instead")
        rms = vec_normalize.obs_rms
        if isinstance(rms, dict):
            raise ValueError("vec_normalize holds Dict-observation statistics; the export supports Box observations")
        return cls(np.asarray(rms.mean, dtype=np.float64), np.asarray(rms.var, dtype=np.float64),
                   float(vec_normalize.epsilon), float(vec_normalize.clip_obs))

    @classmethod
    def of(cls, vec_normalize: Any) -> ObservationNormalization | None:
        """``vec_normalize`` as statistics: ``None`` stays ``None``, an instance of this class is
        returned as it is, an SB3 ``VecNormalize`` is read by :meth:`from_vec_normalize`."""
        if vec_normalize is None or isinstance(vec_normalize, cls):
            return vec_normalize
        return cls.from_vec_normalize(vec_normalize)

    @property
    def scale(self) -> np.ndarray:
        """``1 / sqrt(var + epsilon)``, float64 ``(obs_dim,)``."""
        return 1.0 / np.sqrt(self.var + self.epsilon)

    def input_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The raw-observation box ``mean -/+ clip_obs / scale`` whose clamp is the normalised clip, float64."""
        half = self.clip_obs / self.scale
        return self.mean - half, self.mean + half

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Normalise raw observations ``(..., obs_dim)`` as ``VecNormalize`` does (float64)."""
        return np.clip((np.asarray(obs, dtype=np.float64) - self.mean) * self.scale, -self.clip_obs, self.clip_obs)


def _policy_of(model_or_policy: Any) -> SNNPolicy:
    policy = getattr(model_or_policy, "policy", model_or_policy)
    if not isinstance(policy, SNNPolicy):
        raise ValueError(
            f"export needs an SNNPolicy (or a PPO/A2C model with one), got {type(policy).__name__}: only a spiking "
            "actor maps onto NIR's LIF and LI nodes (an ANNPolicy has ReLU layers, which NIR 1.0 has no neuron for)")
    return policy


def check_exportable(policy: SNNPolicy, allow_subtract_reset: bool = False) -> None:
    """Raise ``ValueError`` naming the first part of ``policy`` the export does not support.

    Supported: flattened Box observations (SB3's ``FlattenExtractor``), :class:`~sb3_snn.neurons.LIF`
    neurons with ``reset_mechanism="zero"`` (``"subtract"`` only with ``allow_subtract_reset``, or at
    ``num_steps = 1``, where no reset acts),
    any beta / threshold (scalar, per neuron, learned), :class:`~sb3_snn.neurons.NonSpikingLIF`
    readouts with any of :data:`~sb3_snn.neurons.READOUTS`.
    """
    extractor = policy.pi_features_extractor
    if type(extractor) is not FlattenExtractor:
        raise ValueError(f"unsupported features extractor {type(extractor).__name__}: the export supports "
                         "FlattenExtractor (Box observations) only")
    if len(policy.observation_space.shape) != 1:
        raise ValueError(f"unsupported observation shape {policy.observation_space.shape}: the export supports "
                         "1-D Box observations")
    for i, layer in enumerate(policy.mlp_extractor.actor.layers, start=1):
        if type(layer.neuron) is not LIF:
            raise ValueError(f"unsupported neuron class {type(layer.neuron).__name__} in actor layer {i}: the "
                             "export supports sb3_snn.neurons.LIF")
        if layer.neuron.reset_mechanism != "zero" and not allow_subtract_reset and policy.num_steps > 1:
            raise ValueError(
                f"actor layer {i} resets by {layer.neuron.reset_mechanism!r}; NIR 1.0's LIF resets to v_reset only. "
                "Train with neuron_kwargs={'reset_mechanism': 'zero'} for an exact export, or pass "
                "allow_subtract_reset=True (--allow-subtract-reset) to export an approximation and measure its "
                "action error")
    integrator = policy.action_net.integrator
    if type(integrator) is not NonSpikingLIF:
        raise ValueError(f"unsupported readout class {type(integrator).__name__}: the export supports "
                         "sb3_snn.neurons.NonSpikingLIF")


def _per_neuron(value: th.Tensor, n: int) -> np.ndarray:
    array = value.detach().cpu().to(th.float64).numpy()
    return np.broadcast_to(array, (n,)).copy() if array.size in (1, n) else array.reshape(n)


def _time_constants(beta: np.ndarray, dt: float, where: str) -> tuple[np.ndarray, np.ndarray]:
    """``tau = dt / (1 - beta)`` and ``r = tau / dt``, float64; ``beta`` must lie in [0, 1)."""
    if not np.all((beta >= 0.0) & (beta < 1.0)):
        raise ValueError(f"{where}: beta must lie in [0, 1) for a finite NIR time constant tau = dt / (1 - beta), "
                         f"got values in [{beta.min()}, {beta.max()}] (beta = 1, no leak, is not supported)")
    tau = dt / (1.0 - beta)
    return tau, tau / dt


def membrane_bound(weight: np.ndarray, bias: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """A bound on the readout membrane ``|v_j[t]|`` over every step ``t`` of every input, float64 ``(n_out,)``.

    The readout's input is ``I[t] = W z[t] + b`` with spikes ``z[t]`` in {0, 1}, so
    ``|I_j[t]| <= M_j = sum_i |W_ji| + |b_j|``; from ``v[0] = 0`` the integrator
    ``v[t] = beta v[t-1] + I[t]`` keeps ``|v_j[t]| <= M_j (1 + beta_j + ... + beta_j^(t-1)) < M_j / (1 - beta_j)``.

    :param weight: ``(n_out, n_in)`` readout weights (into spikes).
    :param bias: ``(n_out,)``.
    :param beta: ``(n_out,)`` membrane decay per step, in [0, 1).
    """
    drive = np.abs(np.asarray(weight, np.float64)).sum(1) + np.abs(np.asarray(bias, np.float64))
    return drive / (1.0 - np.asarray(beta, np.float64))


def unreachable_threshold(weight: np.ndarray, bias: np.ndarray, beta: np.ndarray) -> float:
    """A firing threshold the readout membrane cannot reach: ``THRESHOLD_MARGIN`` times the largest
    :func:`membrane_bound`, plus 1 (one value for every neuron: snnTorch's importer takes one
    threshold per layer). Same arguments as :func:`membrane_bound`; a membrane potential (the
    policy's units: that of the input current per step)."""
    return float(THRESHOLD_MARGIN * membrane_bound(weight, bias, beta).max() + 1.0)


def _readout_node(kind: str, tau: np.ndarray, r: np.ndarray, threshold: float, dt: float) -> Any:
    """The readout integrator as the NIR node ``kind`` (one of :data:`READOUT_NODES`)."""
    import nir

    n = tau.shape[0]
    if kind == "li":
        return nir.LI(tau=tau, r=r, v_leak=np.zeros(n))
    if kind == "lif":
        return nir.LIF(tau=tau, r=r, v_leak=np.zeros(n), v_threshold=np.full(n, threshold), v_reset=np.zeros(n))
    return nir.CubaLIF(tau_syn=np.full(n, float(dt)), tau_mem=tau, r=r, v_leak=np.zeros(n),
                       v_threshold=np.full(n, threshold), v_reset=np.zeros(n), w_in=np.ones(n))


def _export_arguments(model_or_policy: Any, vec_normalize: Any, dt: Any, allow_subtract_reset: bool,
                      readout_node: Any, unit_r: Any) -> tuple[Any, ObservationNormalization | None]:
    """:func:`export_actor`'s arguments checked: the policy and the normalisation; a ``ValueError`` names a bad one."""
    if not isinstance(readout_node, str) or readout_node not in READOUT_NODES:
        raise ValueError(f"readout_node must be one of {list(READOUT_NODES)}, got {readout_node!r}")
    if not isinstance(unit_r, bool):
        raise ValueError(f"unit_r must be True or False, got {unit_r!r}")
    policy = _policy_of(model_or_policy)
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a finite number of seconds > 0, got {dt!r}")
    check_exportable(policy, allow_subtract_reset)
    norm = ObservationNormalization.of(vec_normalize)
    obs_dim = policy.observation_space.shape[0]
    if norm is not None and norm.mean.shape != (obs_dim,):
        raise ValueError(f"vec_normalize has statistics of shape {norm.mean.shape}, the policy takes ({obs_dim},)")
    return policy, norm


def export_actor(model_or_policy: Any, vec_normalize: Any = None, dt: float = DEFAULT_DT,
                 allow_subtract_reset: bool = False, readout_node: str = "li", unit_r: bool = False) -> Any:
    """The actor's deterministic action path as a ``nir.NIRGraph`` (module doc for the convention).

    :param model_or_policy: a PPO/A2C model with an :class:`~sb3_snn.policy.SNNPolicy`, or the policy.
    :param vec_normalize: the ``VecNormalize`` the policy was trained behind (its observation
        statistics are folded into the first affine layer), an :class:`ObservationNormalization`,
        or ``None`` (the graph then takes the observations the policy takes).
    :param dt: s, the time step the NIR parameters are stated for (> 0).
    :param allow_subtract_reset: export a reset-by-subtraction policy as NIR's reset to 0 (warns).
    :param readout_node: the node type of the readout, one of :data:`READOUT_NODES` (``"li"``,
        ``"lif"``, ``"cubalif"``; module doc): all three give the same outputs.
    :param unit_r: write every neuron node's ``r`` as 1 and multiply the ``Affine`` before it by
        the ``r`` it replaces (``W' = r W``, ``b' = r b``, per neuron): the same dynamics
        (``v += dt/tau (v_leak - v + 1 * (r W z + r b))``), for importers that ignore ``r``
        (Norse's ``LIF``).
    :raises ValueError: for a policy or option the export does not support (named in the message).
    """
    import nir

    policy, norm = _export_arguments(model_or_policy, vec_normalize, dt, allow_subtract_reset, readout_node, unit_r)
    obs_dim = policy.observation_space.shape[0]
    layers = list(policy.mlp_extractor.actor.layers)
    resets = sorted({layer.neuron.reset_mechanism for layer in layers})
    exact = "subtract" not in resets or policy.num_steps == 1    # one step: no reset acts
    if not exact:
        warnings.warn("exporting reset-by-subtraction LIF neurons as NIR's reset to v_reset = 0: the graph "
                      "approximates the policy; measure the difference with sb3_snn.export.action_error",
                      UserWarning, stacklevel=2)
    nodes: dict[str, Any] = {"input": nir.Input(input_type={"input": np.array([obs_dim])})}
    chain = ["input"]
    for i, layer in enumerate(layers, start=1):
        weight = layer.fc.weight.detach().cpu().to(th.float64).numpy()
        bias = layer.fc.bias.detach().cpu().to(th.float64).numpy()
        if i == 1 and norm is not None:  # fold the normalisation: W (x - mu) s + b = (W s) x + (b - W s mu)
            bias = bias - weight @ (norm.mean * norm.scale)
            weight = weight * norm.scale[None, :]
        n = weight.shape[0]
        tau, r = _time_constants(_per_neuron(layer.neuron.effective_beta(), n), dt, f"actor layer {i}")
        if unit_r:
            weight, bias, r = weight * r[:, None], bias * r, np.ones(n)
        nodes[f"affine_{i}"] = nir.Affine(weight=weight, bias=bias)
        nodes[f"lif_{i}"] = nir.LIF(tau=tau, r=r, v_leak=np.zeros(n), v_threshold=_per_neuron(layer.neuron.threshold, n),
                                    v_reset=np.zeros(n))
        chain += [f"affine_{i}", f"lif_{i}"]
    readout = policy.action_net
    n_out = readout.fc.out_features
    beta_out = _per_neuron(readout.integrator.effective_beta(), n_out)
    tau, r = _time_constants(beta_out, dt, "readout")
    weight_out = readout.fc.weight.detach().cpu().to(th.float64).numpy()
    bias_out = readout.fc.bias.detach().cpu().to(th.float64).numpy()
    threshold = unreachable_threshold(weight_out, bias_out, beta_out)  # of the membrane, which unit_r keeps
    if unit_r:
        weight_out, bias_out, r = weight_out * r[:, None], bias_out * r, np.ones(n_out)
    nodes[READOUT_AFFINE] = nir.Affine(weight=weight_out, bias=bias_out)
    nodes[READOUT_NODES[readout_node]] = _readout_node(readout_node, tau, r, threshold, dt)
    nodes["output"] = nir.Output(output_type={"output": np.array([n_out])})
    chain += [READOUT_AFFINE, READOUT_NODES[readout_node], "output"]
    metadata = {
        "producer": "sb3_snn",
        "dt": float(dt),
        "num_steps": int(policy.num_steps),
        "readout": readout.integrator.readout,
        "readout_node": readout_node,
        "unit_r": unit_r,
        "output_is": ("the readout node's output" if readout_node == "li" else
                      "the readout node's membrane v (its threshold is unreachable: it never spikes)"),
        "reset_mechanism": ",".join(resets),
        "exact": exact,
        "convention": CONVENTION,
        "output_meaning": ("mean action of the Gaussian policy (clip to the action bounds)"
                           if isinstance(policy.action_dist, DiagGaussianDistribution) else "action logits"),
        "normalization_folded": norm is not None,
    }
    if norm is not None:
        metadata["input_low"], metadata["input_high"] = norm.input_bounds()
    graph = nir.NIRGraph(nodes=nodes, edges=list(zip(chain[:-1], chain[1:], strict=True)), metadata=metadata)
    try:
        graph.check_types()
    except (ValueError, NotImplementedError) as error:  # pragma: no cover (the chain above is well typed)
        raise ValueError(f"NIR's type check rejected the exported graph: {error}") from error
    return graph


def save_graph(path: str | os.PathLike, graph: Any) -> Path:
    """Write ``graph`` with ``nir.write`` after NIR's own type check, atomically (a temporary file
    beside ``path``, then ``os.replace``): a graph NIR rejects, or a failed write, leaves no file."""
    import nir

    path = Path(path)
    if not path.parent.is_dir():
        raise ValueError(f"path: no such folder {path.parent}")
    try:
        graph.check_types()
    except (ValueError, NotImplementedError) as error:
        raise ValueError(f"NIR's type check rejects this graph, not written: {error}") from error
    return atomic_write(path, lambda tmp: nir.write(tmp, graph))


def _run_settings(meta: dict[str, Any], dt: Any, num_steps: Any, readout: Any) -> tuple[float, int, str]:
    """``(dt, num_steps, readout)`` of a graph's run: the arguments, else its metadata's; checked."""
    dt = meta.get("dt") if dt is None else dt
    num_steps = meta.get("num_steps") if num_steps is None else num_steps
    readout = meta.get("readout", "last") if readout is None else readout
    dt, num_steps = (v.item() if isinstance(v, np.ndarray) and v.ndim == 0 else v for v in (dt, num_steps))
    if dt is None or num_steps is None:
        raise ValueError("the graph's metadata has no dt / num_steps: pass dt= and num_steps=")
    if isinstance(dt, bool) or not isinstance(dt, (int, float, np.integer, np.floating)) \
            or not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a finite number of seconds > 0, got {dt!r}")
    if isinstance(num_steps, bool) or not isinstance(num_steps, (int, np.integer)) or num_steps < 1:
        raise ValueError(f"num_steps must be an int >= 1, got {num_steps!r}")
    if readout not in READOUTS:
        raise ValueError(f"readout must be one of {list(READOUTS)}, got {readout!r}")
    return float(dt), int(num_steps), str(readout)


class NIRActor(nn.Module):
    """Runs an exported actor graph (``Input -> Affine -> LIF ... -> Affine -> LI | LIF | CubaLIF -> Output``)
    in torch.

    It implements NIR's node semantics under :data:`CONVENTION` directly (it does not use the
    training neurons), so it also runs graphs from other tools of that shape. The output is the
    readout node's membrane (for a ``LIF`` or ``CubaLIF`` readout too, spiking and resetting as
    its threshold says; an export's threshold is unreachable).

    :param graph: a ``nir.NIRGraph``.
    :param dt: s; default: the graph's ``metadata["dt"]``.
    :param num_steps: time steps per observation; default: ``metadata["num_steps"]``.
    :param readout: ``"last"``, ``"mean"`` or ``"max"``; default: ``metadata["readout"]``, else ``"last"``.
    :param nonfinite_obs: a NaN or inf observation ``"raise"``-s a ``ValueError`` (the default) or is
        ``"clamp"``-ed (:mod:`sb3_snn.nonfinite`: with the graph's input bounds, NaN to their
        midpoint, the statistics' mean, and infinities to the bounds)
    """

    def __init__(self, graph: Any, dt: float | None = None, num_steps: int | None = None,
                 readout: str | None = None, nonfinite_obs: str = "raise"):
        super().__init__()
        import nir

        self.nonfinite_obs = check_nonfinite_mode(nonfinite_obs)

        meta = dict(getattr(graph, "metadata", {}) or {})
        self.dt, self.num_steps, self.readout = _run_settings(meta, dt, num_steps, readout)
        self.metadata = meta
        order = _chain(graph)
        kinds = [type(graph.nodes[name]) for name in order]
        pattern_ok = (len(kinds) >= 5 and kinds[0] is nir.Input and kinds[-1] is nir.Output
                      and kinds[-2] in (nir.LI, nir.LIF, nir.CubaLIF)
                      and all(k in (nir.Affine, nir.Linear) for k in kinds[1:-1:2])
                      and all(k is nir.LIF for k in kinds[2:-2:2]))
        if not pattern_ok:
            raise ValueError("unsupported graph: NIRActor runs Input -> Affine -> LIF [-> Affine -> LIF ...] -> "
                             f"Affine -> LI | LIF | CubaLIF -> Output, got {' -> '.join(k.__name__ for k in kinds)}")
        self.readout_kind = kinds[-2].__name__
        self.synapses = nn.ModuleList()
        for i, name in enumerate(order[1:-1:2]):
            node = graph.nodes[name]
            weight = th.as_tensor(np.asarray(node.weight, dtype=np.float64))
            bias = getattr(node, "bias", None)
            for key, value in (("weight", weight.numpy()), ("bias", bias)):
                if value is not None and not np.isfinite(np.asarray(value, dtype=np.float64)).all():
                    raise ValueError(f"node {name!r}: its {key} holds NaN or inf; a graph to run needs finite parameters")
            fc = nn.Linear(weight.shape[1], weight.shape[0], bias=True, dtype=th.float64)
            with th.no_grad():
                fc.weight.copy_(weight)
                fc.bias.copy_(th.zeros(weight.shape[0]) if bias is None else th.as_tensor(np.asarray(bias, np.float64)))
            fc.requires_grad_(False)
            self.synapses.append(fc)
            neuron = graph.nodes[order[2 + 2 * i]]
            params = {"tau": getattr(neuron, "tau", getattr(neuron, "tau_mem", None)), "r": neuron.r,
                      "v_leak": neuron.v_leak}
            if isinstance(neuron, (nir.LIF, nir.CubaLIF)):
                params.update(v_threshold=neuron.v_threshold, v_reset=neuron.v_reset)
            if isinstance(neuron, nir.CubaLIF):
                params.update(tau_syn=neuron.tau_syn, w_in=neuron.w_in)
            for key, value in params.items():
                array = np.asarray(value, dtype=np.float64).reshape(-1)
                if not np.isfinite(array).all() or (key in ("tau", "tau_syn") and not (array > 0).all()):
                    raise ValueError(f"node {order[2 + 2 * i]!r}: {key} must be " +
                                     ("> 0 and finite" if key.startswith("tau") else "finite") +
                                     f" in every neuron, got {array[:5].tolist()}{' ...' if array.size > 5 else ''}")
                buffer = th.as_tensor(array)
                self.register_buffer(f"n{i}_{key}", buffer)
        self.sizes = tuple([self.synapses[0].in_features] + [fc.out_features for fc in self.synapses])
        bounds = [meta.get(key) for key in ("input_low", "input_high")]
        self.clamps_input = all(b is not None for b in bounds)
        if self.clamps_input:
            self.register_buffer("input_low", th.as_tensor(np.asarray(bounds[0], dtype=np.float64)))
            self.register_buffer("input_high", th.as_tensor(np.asarray(bounds[1], dtype=np.float64)))

    def _param(self, i: int, key: str) -> th.Tensor:
        return getattr(self, f"n{i}_{key}")

    def run(self, obs: th.Tensor) -> tuple[th.Tensor, list[th.Tensor], th.Tensor]:
        """Simulate ``num_steps`` steps from rest for observations ``(B, n_in)``.

        :return: ``(output, spikes, readout_current)``: the reduced LI membrane ``(B, n_out)``,
            each LIF layer's spikes ``(T, B, N_l)``, and the LI input current ``(T, B, n_out)``.
        """
        dtype = self.synapses[0].weight.dtype
        x = th.as_tensor(obs, dtype=dtype)
        if self.clamps_input:
            x = guard_raw_observations(x, self.nonfinite_obs, (self.input_low + self.input_high) / 2,
                                       self.input_low, self.input_high)
            x = th.minimum(th.maximum(x, self.input_low.to(dtype)), self.input_high.to(dtype))
        else:
            x = guard_observations(x, self.nonfinite_obs)
        n_layers = len(self.synapses)
        v = [th.zeros(x.shape[0], fc.out_features, dtype=dtype) for fc in self.synapses]
        spikes: list[list[th.Tensor]] = [[] for _ in range(n_layers - 1)]
        membranes, currents = [], []
        synaptic = th.zeros_like(v[-1])  # the CubaLIF readout's synaptic current
        first_current = self.synapses[0](x)
        for _ in range(self.num_steps):
            current = first_current
            for i in range(n_layers):
                if i > 0:
                    current = self.synapses[i](spikes[i - 1][-1])
                last = i == n_layers - 1
                drive = current
                if last and self.readout_kind == "CubaLIF":
                    synaptic = synaptic + self.dt / self._param(i, "tau_syn") * (
                        self._param(i, "w_in") * current - synaptic)
                    drive = synaptic
                tau, r, v_leak = self._param(i, "tau"), self._param(i, "r"), self._param(i, "v_leak")
                v[i] = v[i] + self.dt / tau * (v_leak - v[i] + r * drive)
                if last:
                    membranes.append(v[i])
                    currents.append(current)
                if not last or self.readout_kind != "LI":
                    z = (v[i] > self._param(i, "v_threshold")).to(dtype)
                    v[i] = th.where(z > 0, self._param(i, "v_reset").expand_as(v[i]), v[i])
                    if not last:
                        spikes[i].append(z)
        mem = th.stack(membranes)
        out = mem[-1] if self.readout == "last" else mem.mean(0) if self.readout == "mean" else mem.amax(0)
        return out, [th.stack(s) for s in spikes], th.stack(currents)

    def forward(self, obs: th.Tensor) -> th.Tensor:
        """Actions (or logits) ``(B, n_out)`` for raw observations ``(B, n_in)``."""
        with th.no_grad():
            return self.run(obs)[0]

    def energy(self, obs: th.Tensor, mac_pj: float = MAC_PJ, ac_pj: float = AC_PJ) -> EnergyEstimate:
        """The analytical energy estimate (:func:`sb3_snn.energy.snn_estimate`) of this graph on
        ``obs`` ``(B, n_in)``: per inference the LIF layers' spike rates and the readout's
        fraction of neurons with a nonzero input current at some step (``r_mem``)."""
        with th.no_grad():
            _, spikes, current = self.run(obs)
        rates = [float(s.mean()) for s in spikes]
        r_mem = float(current.ne(0).any(0).to(th.float64).mean())
        return snn_estimate(int(current.shape[1]), self.num_steps, self.sizes, rates, r_mem, mac_pj, ac_pj)


def _chain(graph: Any) -> list[str]:
    """The node names of a graph that is a single chain from its input to its output."""
    successors: dict[str, list[str]] = {}
    for pre, post in graph.edges:
        successors.setdefault(pre, []).append(post)
    starts = [name for name in graph.nodes if name not in {post for _, post in graph.edges}]
    if len(starts) != 1:
        raise ValueError(f"unsupported graph: NIRActor needs a single chain, found entry nodes {starts}")
    order = [starts[0]]
    while order[-1] in successors:
        nxt = successors[order[-1]]
        if len(nxt) != 1 or nxt[0] in order:
            raise ValueError(f"unsupported graph: node {order[-1]!r} branches or loops ({nxt})")
        order.append(nxt[0])
    if len(order) != len(graph.nodes):
        raise ValueError("unsupported graph: some nodes are not on the input-to-output chain")
    return order


def load_actor(path: str | os.PathLike, **kwargs: Any) -> NIRActor:
    """Read a ``.nir`` file (``nir.read``) into a :class:`NIRActor` (``kwargs`` go to it)."""
    import nir

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"path: no such file {path}" + (" (it is a folder)" if path.is_dir() else ""))
    try:
        graph = nir.read(str(path))
    except Exception as error:  # h5py's OSError for a truncated or foreign file, KeyError for another HDF5
        raise ValueError(f"{path}: not a readable NIR graph ({type(error).__name__}: {error})") from None
    try:
        return NIRActor(graph, **kwargs)
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None


def policy_actions(model_or_policy: Any, obs: np.ndarray, vec_normalize: Any = None,
                   dtype: th.dtype = th.float64) -> np.ndarray:
    """The policy's deterministic action-net output (mean action or logits, unclipped) for raw
    observations ``(B, obs_dim)``, normalised like ``vec_normalize`` does, computed in ``dtype``."""
    policy = _policy_of(model_or_policy)
    norm = ObservationNormalization.of(vec_normalize)
    x = np.asarray(obs, dtype=np.float64) if norm is None else norm(obs)
    original = next(policy.parameters()).dtype
    try:
        policy.to(dtype)
        with th.no_grad():
            latent = policy.mlp_extractor.forward_actor(th.as_tensor(x, dtype=dtype))
            return policy.action_net(latent).cpu().numpy()
    finally:
        policy.to(original)


def action_errors(model_or_policy: Any, graph_or_actor: Any, obs: np.ndarray, vec_normalize: Any = None) -> np.ndarray:
    """``|policy - graph|`` of the outputs on raw ``obs`` ``(B, obs_dim)``, ``(B, n_out)`` (float64 on both sides)."""
    actor = graph_or_actor if isinstance(graph_or_actor, NIRActor) else NIRActor(graph_or_actor)
    expected = policy_actions(model_or_policy, obs, vec_normalize)
    got = actor(th.as_tensor(np.asarray(obs, dtype=np.float64))).numpy()
    return np.abs(expected - got)


def action_error(model_or_policy: Any, graph_or_actor: Any, obs: np.ndarray, vec_normalize: Any = None) -> float:
    """Largest absolute difference between the policy's and the graph's outputs on raw ``obs``
    ``(B, obs_dim)`` (float64 on both sides)."""
    return float(action_errors(model_or_policy, graph_or_actor, obs, vec_normalize).max())


def sample_observations(observation_space: Any, vec_normalize: Any, n: int, seed: int = 0) -> np.ndarray:
    """``n`` raw observations ``(n, obs_dim)``: Gaussian with ``vec_normalize``'s running mean and
    variance, or uniform in a bounded Box (standard normal where it is unbounded) without it."""
    rng = np.random.default_rng(seed)
    shape = (n, *observation_space.shape)
    norm = ObservationNormalization.of(vec_normalize)
    if norm is not None:
        return norm.mean + rng.standard_normal(shape) * np.sqrt(norm.var)
    low, high = np.asarray(observation_space.low, np.float64), np.asarray(observation_space.high, np.float64)
    bounded = np.isfinite(low) & np.isfinite(high)
    return np.where(bounded, rng.uniform(np.where(bounded, low, 0), np.where(bounded, high, 1), shape),
                    rng.standard_normal(shape))


def main(argv: Sequence[str] | None = None) -> int:
    """``sb3-snn-export MODEL.zip [--vecnormalize STATS.pkl] [--readout-node li|lif|cubalif] [--unit-r] --out actor.nir``."""
    parser = argparse.ArgumentParser(prog="sb3-snn-export", description="Export a trained SNNPolicy's actor to NIR.")
    parser.add_argument("model", type=Path, help="a PPO (or A2C) .zip saved by SB3 with an SNNPolicy")
    parser.add_argument("--vecnormalize", type=Path, default=None,
                        help="the VecNormalize statistics (.pkl) the model was trained with (folded into the first layer)")
    parser.add_argument("--out", type=Path, required=True, help="the .nir file to write")
    parser.add_argument("--algo", choices=("ppo", "a2c"), default="ppo", help="the algorithm that saved the model")
    parser.add_argument("--dt", type=float, default=DEFAULT_DT, help="s, the time step of the NIR parameters "
                                                                      "(default: %(default)s)")
    parser.add_argument("--readout-node", choices=tuple(READOUT_NODES), default="li",
                        help="the readout's NIR node: li (NIR's leaky integrator, the default), or lif / cubalif "
                             "(the same integrator as a LIF / CubaLIF node with an unreachable threshold, for "
                             "importers without LI, such as snnTorch and Spyx); the output is its membrane")
    parser.add_argument("--unit-r", action="store_true",
                        help="write r = 1 in every neuron node, its r folded into the Affine before it (the same "
                             "dynamics; for importers that ignore r, such as Norse's LIF)")
    parser.add_argument("--allow-subtract-reset", action="store_true",
                        help="export reset-by-subtraction neurons as NIR's reset to 0 (an approximation; warns "
                             "and prints its measured action error)")
    parser.add_argument("--error-samples", type=int, default=2000,
                        help="observations the approximation's action error is measured on (default: %(default)s)")
    args = parser.parse_args(argv)
    if args.error_samples < 1:
        parser.error(f"--error-samples must be >= 1, got {args.error_samples}")
    from stable_baselines3 import A2C, PPO

    for name, path in (("model", args.model), ("--vecnormalize", args.vecnormalize)):
        if path is not None and not path.is_file():
            parser.error(f"{name}: no such file {path}" + (" (it is a folder)" if path.is_dir() else ""))
    try:
        model = load_sb3_model(args.model, PPO if args.algo == "ppo" else A2C)  # executes code from the file (pickle)
    except ValueError as error:
        parser.error(f"model: {error}")
    vec_normalize = None
    try:
        if args.vecnormalize is not None:
            vec_normalize = load_vec_normalize(args.vecnormalize, model.observation_space, model.action_space)
        graph = export_actor(model, vec_normalize, dt=args.dt, allow_subtract_reset=args.allow_subtract_reset,
                             readout_node=args.readout_node, unit_r=args.unit_r)
        save_graph(args.out, graph)
    except ValueError as error:
        parser.error(str(error))
    meta = graph.metadata
    print(f"wrote {args.out}: {' -> '.join(_chain(graph))}; dt {meta['dt']} s, {meta['num_steps']} steps, "
          f"readout {meta['readout']!r}, reset {meta['reset_mechanism']!r} ({'exact' if meta['exact'] else 'approximate'})")
    if not meta["exact"]:
        obs = sample_observations(model.observation_space, vec_normalize, args.error_samples, seed=0)
        error = action_errors(model, graph, obs, vec_normalize)
        print(f"action error of the approximation on {len(obs)} observations drawn from the "
              f"{'VecNormalize statistics' if vec_normalize is not None else 'observation space'}: "
              f"max {error.max():.3g}, mean {error.mean():.3g} (measure it on your task's observations with "
              "sb3_snn.export.action_error)")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
