"""Spiking actor-critic policy for SB3 (:class:`SNNPolicy`) and its ANN twin (:class:`ANNPolicy`).

``SNNPolicy``:  obs -> Linear -> LIF (spiking encoder, ``num_steps`` time steps with the
observation as constant input current) -> [Linear -> LIF ...] -> Linear -> N-LIF, whose
membrane read out over the time steps is the action mean (actor, ``action_net``) and the
value (critic, ``value_net``).  Every forward starts from rest (no state across calls).

``ANNPolicy``: obs -> Linear -> ReLU -> [Linear -> ReLU ...] -> Linear, same sizes and the
same encoder sharing, so both are measured by :mod:`sb3_snn.activity` and :mod:`sb3_snn.energy`.

See ``docs/policy.md`` for the equations and every option.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.distributions import (
    BernoulliDistribution,
    CategoricalDistribution,
    DiagGaussianDistribution,
    MultiCategoricalDistribution,
)
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import CombinedExtractor
from stable_baselines3.common.type_aliases import Schedule
from torch import nn

from sb3_snn.neurons import LIF, NonSpikingLIF, check_choice, check_num_steps, lif_rate

#: Default hidden layer sizes (the paper's N1 = 256).
DEFAULT_HIDDEN_SIZES: tuple[int, ...] = (256,)
#: Default number of SNN time steps per forward pass.
DEFAULT_NUM_STEPS = 5
#: Default target fraction of hidden neurons spiking per time step at initialization.
DEFAULT_INIT_FIRING_RATE = 0.15
#: Default assumed root-mean-square of an observation feature (1 for VecNormalize-d inputs).
DEFAULT_INPUT_RMS = 1.0
#: Allowed critics of :class:`SNNPolicy`.
CRITICS = ("snn", "ann")
#: Output gains at init (SB3's orthogonal-init gains for ``action_net`` and ``value_net``).
ACTOR_OUTPUT_GAIN = 0.01
CRITIC_OUTPUT_GAIN = 1.0
#: SB3's orthogonal-init gain of ReLU/tanh hidden layers (used for ANN layers).
HIDDEN_GAIN = math.sqrt(2.0)
#: Quadrature points of the Gaussian-current model used to solve for the init current std.
RATE_MODEL_POINTS = 4001
#: Bisection iterations (on log sigma, or log gain) of the init solves.
RATE_MODEL_ITERATIONS = 40
#: Synthetic observations used to calibrate LIF layers beyond the first at init.
CALIBRATION_SAMPLES = 512
#: A feature whose std is below this fraction of the largest feature std counts as constant.
CONSTANT_FEATURE_STD = 1e-6

Probe = Callable[[nn.Module, dict[str, Any]], None]

# ---------------------------------------------------------------------------- layers


class ProbedModule(nn.Module):
    """A module that hands its activity tensors to attached probes (see :mod:`sb3_snn.activity`)."""

    def __init__(self) -> None:
        super().__init__()
        self.activity_probes: dict[int, Probe] = {}

    def add_probe(self, probe: Probe) -> int:
        """Attach ``probe(module, tensors)``; returns a key for :meth:`remove_probe`."""
        key = max(self.activity_probes, default=-1) + 1
        self.activity_probes[key] = probe
        return key

    def remove_probe(self, key: int) -> None:
        self.activity_probes.pop(key, None)

    def _emit(self, **tensors: Any) -> None:
        for probe in self.activity_probes.values():
            probe(self, tensors)


class SpikingLayer(ProbedModule):
    """
    Linear synapses followed by LIF neurons.

    :param in_features: number of inputs
    :param out_features: number of LIF neurons
    :param neuron_class: spiking neuron class (interface of :class:`sb3_snn.neurons.LIF`)
    :param neuron_kwargs: keyword arguments of ``neuron_class``
    """

    def __init__(
        self,
        in_features: int,
        out_features: int,
        neuron_class: type[LIF] = LIF,
        neuron_kwargs: dict[str, Any] | None = None,
    ):
        super().__init__()
        self.fc = nn.Linear(in_features, out_features)
        self.neuron = neuron_class(**(neuron_kwargs or {}))

    def forward(self, x: th.Tensor, num_steps: int | None = None) -> th.Tensor:
        """
        :param x: with ``num_steps``: real-valued input ``(B, in)`` used as a constant current
            at every step; without: input spikes ``(T, B, in)``
        :param num_steps: number of time steps for a constant input
        :return: spikes ``(T, B, out)`` in {0, 1}
        """
        spikes = self.neuron.spike_train(self.fc(x), num_steps)
        if self.activity_probes:
            self._emit(input=x, spikes=spikes)
        return spikes


class SpikingEncoder(nn.Module):
    """
    Stack of :class:`SpikingLayer`; the observation is the constant input current of the first.

    :param in_features: observation (feature) size N0
    :param hidden_sizes: sizes of the LIF layers
    :param num_steps: time steps T per forward pass
    """

    def __init__(
        self,
        in_features: int,
        hidden_sizes: Sequence[int],
        num_steps: int,
        neuron_class: type[LIF] = LIF,
        neuron_kwargs: dict[str, Any] | None = None,
    ):
        super().__init__()
        self.num_steps = num_steps
        sizes = [in_features, *hidden_sizes]
        self.layers = nn.ModuleList(
            SpikingLayer(n_in, n_out, neuron_class, neuron_kwargs) for n_in, n_out in zip(sizes[:-1], sizes[1:])
        )
        self.out_features = sizes[-1]

    def forward(self, x: th.Tensor) -> th.Tensor:
        """:param x: features ``(B, N0)``; :return: spikes of the last layer ``(T, B, N_last)``."""
        layers = iter(self.layers)  # (slicing a ModuleList would build a new module per call)
        spikes = next(layers)(x, self.num_steps)
        for layer in layers:
            spikes = layer(spikes)
        return spikes


class NLIFReadout(ProbedModule):
    """
    Linear synapses from spikes into non-spiking LIF neurons; output = membrane read out over time.

    :param in_features: number of presynaptic spiking neurons
    :param out_features: number of N-LIF neurons (action dim or 1 for the value)
    :param readout_class: integrator class (interface of :class:`sb3_snn.neurons.NonSpikingLIF`)
    :param readout_kwargs: keyword arguments of ``readout_class`` (``beta``, ``learn_beta``, ``readout``)
    """

    def __init__(
        self,
        in_features: int,
        out_features: int,
        readout_class: type[NonSpikingLIF] = NonSpikingLIF,
        readout_kwargs: dict[str, Any] | None = None,
    ):
        super().__init__()
        self.fc = nn.Linear(in_features, out_features)
        self.integrator = readout_class(**(readout_kwargs or {}))

    def forward(self, spikes: th.Tensor) -> th.Tensor:
        """
        :param spikes: ``(T, B, in)``
        :return: readout ``(B, out)`` of the membranes ``mem[t] = beta mem[t-1] + W spikes[t] + b``

        For the linear readouts ("last", "mean") the time weighting is applied to the spikes
        before the synapses, ``W (sum_t w_t spikes[t]) + b sum_t w_t``, which is the same sum
        computed with one T-th of the multiply-adds.  Attached probes receive the input spikes
        (and the synaptic currents ``I(t)`` when computed): the membrane from rest is zero at
        every step iff every ``I(t)`` is, which is what ``r_mem`` counts.
        """
        num_steps = spikes.shape[0]
        weights = self.integrator.readout_weights(num_steps, spikes.dtype)
        current: th.Tensor | None = None
        if weights is None:
            current = self.fc(spikes)
            out = self.integrator.forward_sequence(current)[0]
        else:
            time_weights, total = weights
            trace = (time_weights @ spikes.reshape(num_steps, -1)).reshape(spikes.shape[1:])
            out = nn.functional.linear(trace, self.fc.weight, self.fc.bias * total)
        if self.activity_probes:
            # with the synaptic currents I(t) = W spikes(t) + b when they were computed
            self._emit(input=spikes, current=current, output=out)
        return out


class ReLULayer(ProbedModule):
    """Linear followed by ReLU (the ANN twin's hidden layer)."""

    def __init__(self, in_features: int, out_features: int):
        super().__init__()
        self.fc = nn.Linear(in_features, out_features)

    def forward(self, x: th.Tensor) -> th.Tensor:
        """:param x: ``(B, in)``; :return: ``(B, out)``, non-negative."""
        hidden = th.relu(self.fc(x))
        if self.activity_probes:
            self._emit(input=x, output=hidden)
        return hidden


class ReLUEncoder(nn.Module):
    """Stack of :class:`ReLULayer` of sizes ``hidden_sizes``."""

    def __init__(self, in_features: int, hidden_sizes: Sequence[int]):
        super().__init__()
        sizes = [in_features, *hidden_sizes]
        self.layers = nn.ModuleList(ReLULayer(n_in, n_out) for n_in, n_out in zip(sizes[:-1], sizes[1:]))
        self.out_features = sizes[-1]

    def forward(self, x: th.Tensor) -> th.Tensor:
        for layer in self.layers:
            x = layer(x)
        return x


class ActorCriticEncoder(nn.Module):
    """
    The policy's ``mlp_extractor``: an actor encoder and a critic encoder, or one shared encoder.

    :param actor: encoder of the actor (and of the critic when ``critic`` is ``None``)
    :param critic: separate encoder of the critic, ``None`` to share ``actor``
    """

    def __init__(self, actor: nn.Module, critic: nn.Module | None = None):
        super().__init__()
        self.actor = actor
        self.critic = critic
        self.latent_dim_pi = actor.out_features
        self.latent_dim_vf = (critic or actor).out_features

    @property
    def shared(self) -> bool:
        return self.critic is None

    def forward(self, features: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        latent_pi = self.actor(features)
        return latent_pi, latent_pi if self.critic is None else self.critic(features)

    def forward_actor(self, features: th.Tensor) -> th.Tensor:
        return self.actor(features)

    def forward_critic(self, features: th.Tensor) -> th.Tensor:
        return (self.actor if self.critic is None else self.critic)(features)


# ---------------------------------------------------------------------------- init


def _normal_quantiles(num_points: int) -> th.Tensor:
    probs = (th.arange(num_points, dtype=th.float64) + 0.5) / num_points
    return math.sqrt(2.0) * th.erfinv(2.0 * probs - 1.0)


def gaussian_current_rate(sigma: float, neuron: LIF, num_steps: int, num_points: int = RATE_MODEL_POINTS) -> float:
    """
    Expected firing rate of ``neuron`` (spikes per step, averaged over ``num_steps``) for a constant
    input current drawn from ``N(0, sigma^2)``: the model behind the encoder initialization.
    """
    beta = float(neuron.effective_beta().detach().mean())
    threshold = float(neuron.threshold.detach().mean())
    current = sigma * _normal_quantiles(num_points)
    return float(lif_rate(current, num_steps, beta, threshold, neuron.reset_mechanism).mean())


def current_std_for_rate(target_rate: float, neuron: LIF, num_steps: int) -> float:
    """
    Standard deviation of a zero-mean Gaussian input current that makes ``neuron`` fire at
    ``target_rate`` (in (0, 0.5)) per time step on average, solved by bisection on log(sigma).
    """
    threshold = float(neuron.threshold.detach().mean())
    low, high = math.log(1e-3 * threshold), math.log(1e3 * threshold)
    for _ in range(RATE_MODEL_ITERATIONS):
        mid = 0.5 * (low + high)
        if gaussian_current_rate(math.exp(mid), neuron, num_steps) < target_rate:
            low = mid
        else:
            high = mid
    return math.exp(0.5 * (low + high))


def init_spiking_encoder(
    encoder: SpikingEncoder,
    target_rate: float,
    input_rms: float,
    observations: th.Tensor | None = None,
    input_mean: th.Tensor | None = None,
    input_std: th.Tensor | None = None,
) -> None:
    """
    Draw the encoder synapses so each LIF layer fires at about ``target_rate`` per step.

    Layer 1: ``W ~ N(0, sigma^2 / (N0 input_rms^2))``, ``b = 0``: for an observation whose
    features have second moment ``input_rms^2`` each neuron's current is ~ ``N(0, sigma^2)`` over
    neurons, and ``sigma`` solves :func:`current_std_for_rate`.  Deeper layers receive spike
    trains that vary over the steps, for which that model is off; their ``W ~ N(0, g^2 / fan_in)``
    (``b = 0``) gets the gain ``g`` found by bisection such that the layer fires at ``target_rate``
    on ``observations`` propagated through the layers below, by default
    :data:`CALIBRATION_SAMPLES` synthetic observations ``N(0, input_rms^2)`` (no environment data needed).
    With the per-feature ``input_mean`` and ``input_std`` of real observations, standardization
    is folded into the first layer instead: ``W_ij ~ N(0, sigma^2 / n) / input_std_j`` over the
    ``n`` non-constant features and ``b = -W input_mean``, as if the inputs were standardized.
    """
    first = encoder.layers[0]
    sigma = current_std_for_rate(target_rate, first.neuron, encoder.num_steps)
    with th.no_grad():
        weight = first.fc.weight
        if input_std is None:
            weight.normal_(0.0, sigma / (input_rms * math.sqrt(first.fc.in_features)))
        else:
            std = input_std.to(weight)
            varying = std > CONSTANT_FEATURE_STD * std.max().clamp(min=1e-30)
            weight.normal_(0.0, sigma / math.sqrt(max(int(varying.sum()), 1)))
            weight.div_(th.where(varying, std, th.ones_like(std)))
        first.fc.bias.zero_()
        if input_mean is not None:
            first.fc.bias.copy_(-(weight @ input_mean.to(weight)))
        if len(encoder.layers) == 1:
            return
        if observations is None:
            generator = th.Generator(device="cpu").manual_seed(int(th.randint(0, 2**31 - 1, ()).item()))
            observations = th.randn(CALIBRATION_SAMPLES, first.fc.in_features, generator=generator) * input_rms
        obs = observations.to(first.fc.weight.device, first.fc.weight.dtype)
        spikes = first(obs, encoder.num_steps)
        for layer in encoder.layers[1:]:
            layer.fc.weight.normal_(0.0, 1.0 / math.sqrt(layer.fc.in_features))
            layer.fc.bias.zero_()
            base = layer.fc.weight.clone()
            low, high = math.log(1e-3), math.log(1e3)
            for _ in range(RATE_MODEL_ITERATIONS):
                mid = 0.5 * (low + high)
                layer.fc.weight.copy_(base * math.exp(mid))
                if float(layer(spikes).mean()) < target_rate:
                    low = mid
                else:
                    high = mid
            layer.fc.weight.copy_(base * math.exp(0.5 * (low + high)))
            spikes = layer(spikes)


def init_readout(readout: NLIFReadout, gain: float, input_rate: float, num_steps: int) -> None:
    """
    Draw the N-LIF synapses so the readout has standard deviation ~ ``gain`` at init.

    With input spikes of rate ``input_rate`` the per-step current ``w . s`` has variance
    ``std^2 * fan_in * input_rate``; the integrator scales a constant current by
    ``G = readout.integrator.constant_input_gain(num_steps)``.
    """
    fan_in = readout.fc.in_features
    std = gain / (readout.integrator.constant_input_gain(num_steps) * math.sqrt(fan_in * input_rate))
    with th.no_grad():
        readout.fc.weight.normal_(0.0, std)
        readout.fc.bias.zero_()


def _orthogonal_init(module: nn.Module, gain: float) -> None:
    for sub in module.modules():
        if isinstance(sub, nn.Linear):
            nn.init.orthogonal_(sub.weight, gain=gain)
            nn.init.zeros_(sub.bias)


# ---------------------------------------------------------------------------- policies

_UNSUPPORTED_MLP_KWARGS = ("net_arch", "activation_fn")


def _check_hidden_sizes(hidden_sizes: object) -> tuple[int, ...]:
    try:
        sizes = tuple(hidden_sizes)  # type: ignore[arg-type]
    except TypeError:
        sizes = ()
    if not sizes or not all(isinstance(n, (int, np.integer)) and not isinstance(n, bool) and n >= 1 for n in sizes):
        raise ValueError(f"hidden_sizes must be a non-empty sequence of integers >= 1, got {hidden_sizes!r}")
    return tuple(int(n) for n in sizes)


def _check_policy_kwargs(observation_space: spaces.Space, kwargs: dict[str, Any], policy_name: str,
                         log_std_init: Any = 0.0) -> None:
    """Refuse ``MlpPolicy``'s layer arguments and a non-finite ``log_std_init``; give a ``Dict``
    observation space SB3's ``CombinedExtractor`` unless another features extractor is named (the
    ``MultiInputPolicy`` way: each key flattened, then concatenated)."""
    for name in _UNSUPPORTED_MLP_KWARGS:
        if name in kwargs:
            raise ValueError(f"{policy_name} does not take {name}; use hidden_sizes (and share_encoder) instead")
    if isinstance(log_std_init, bool) or not isinstance(log_std_init, (int, float)) or not math.isfinite(log_std_init):
        raise ValueError(f"log_std_init must be a finite number, got {log_std_init!r}")
    if isinstance(observation_space, spaces.Dict) and "features_extractor_class" not in kwargs:
        kwargs["features_extractor_class"] = CombinedExtractor


def action_output_dim(action_space: spaces.Space) -> int:
    """Number of output neurons N2 the action distribution needs (means or logits)."""
    if isinstance(action_space, spaces.Box):
        return int(np.prod(action_space.shape))
    if isinstance(action_space, spaces.Discrete):
        return int(action_space.n)
    if isinstance(action_space, spaces.MultiDiscrete):
        return int(np.sum(action_space.nvec))
    if isinstance(action_space, spaces.MultiBinary):
        return int(np.prod(action_space.shape))
    raise ValueError(f"action_space {action_space} is not supported")


class SNNPolicy(ActorCriticPolicy):
    """
    Spiking actor-critic policy: LIF encoder(s) and N-LIF readouts (see module doc and ``docs/policy.md``).

    :param observation_space: observation space
    :param action_space: action space (Box, Discrete, MultiDiscrete, MultiBinary)
    :param lr_schedule: learning rate schedule
    :param hidden_sizes: sizes of the LIF layers (the paper: ``(256,)``)
    :param num_steps: SNN time steps T per forward pass (>= 1)
    :param share_encoder: one encoder for actor and critic (``None``: ``True`` for an "snn"
        critic, ``False`` for an "ann" critic, which always has its own encoder)
    :param critic: ``"snn"`` (spiking encoder + N-LIF value readout) or ``"ann"`` (a ReLU MLP
        of ``hidden_sizes`` on the observation with a linear value head)
    :param neuron_class: spiking neuron class of the encoder
    :param neuron_kwargs: keyword arguments of ``neuron_class`` (``beta``, ``threshold``,
        ``spike_grad``, ``slope``, ``reset_mechanism``, ``learn_beta``, ``learn_threshold``)
    :param readout_class: N-LIF class of the readouts
    :param readout_kwargs: keyword arguments of ``readout_class`` (``beta``, ``learn_beta``, ``readout``)
    :param init_firing_rate: target fraction of hidden neurons spiking per step at init, in
        (0, 0.5); ``None`` keeps PyTorch's default ``nn.Linear`` init
    :param input_rms: assumed root-mean-square of one observation feature used by the init
        (1 for standardized, e.g. ``VecNormalize``-d, observations)
    :param log_std_init: initial log standard deviation of a Gaussian policy (as in SB3)
    :param use_sde: must be ``False`` (gSDE is not supported by the spiking readout)
    :param kwargs: the remaining :class:`ActorCriticPolicy` arguments (optimizer, features extractor ...)
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Schedule,
        hidden_sizes: Sequence[int] = DEFAULT_HIDDEN_SIZES,
        num_steps: int = DEFAULT_NUM_STEPS,
        share_encoder: bool | None = None,
        critic: str = "snn",
        neuron_class: type[LIF] = LIF,
        neuron_kwargs: dict[str, Any] | None = None,
        readout_class: type[NonSpikingLIF] = NonSpikingLIF,
        readout_kwargs: dict[str, Any] | None = None,
        init_firing_rate: float | None = DEFAULT_INIT_FIRING_RATE,
        input_rms: float = DEFAULT_INPUT_RMS,
        log_std_init: float = 0.0,
        use_sde: bool = False,
        **kwargs: Any,
    ):
        _check_policy_kwargs(observation_space, kwargs, "SNNPolicy", log_std_init)
        if kwargs.pop("ortho_init", False):
            raise ValueError("SNNPolicy does not take ortho_init=True; its init is set by init_firing_rate")
        if use_sde:
            raise ValueError("use_sde must be False: gSDE is not supported by SNNPolicy")
        self.hidden_sizes = _check_hidden_sizes(hidden_sizes)
        self.num_steps = check_num_steps(num_steps)
        self.critic = check_choice("critic", critic, CRITICS)
        if share_encoder is None:
            share_encoder = critic == "snn"
        if share_encoder and critic == "ann":
            raise ValueError("share_encoder must be False (or None) when critic='ann'; allowed with 'ann': [False, None]")
        self.share_encoder = bool(share_encoder)
        if init_firing_rate is not None and not (
            isinstance(init_firing_rate, (int, float)) and 0.0 < init_firing_rate < 0.5
        ):
            raise ValueError(
                f"init_firing_rate must lie in (0, 0.5) or be None, got {init_firing_rate!r} "
                "(with zero-mean input currents at most half of the neurons can fire)"
            )
        self.init_firing_rate = init_firing_rate
        if not (isinstance(input_rms, (int, float)) and input_rms > 0 and math.isfinite(input_rms)):
            raise ValueError(f"input_rms must be a finite number > 0, got {input_rms!r}")
        self.input_rms = float(input_rms)
        self.neuron_class = neuron_class
        self.neuron_kwargs = dict(neuron_kwargs or {})
        self.readout_class = readout_class
        self.readout_kwargs = dict(readout_kwargs or {})
        # fail early (ValueError naming the argument) on bad neuron/readout options
        neuron_class(**self.neuron_kwargs)
        readout_class(**self.readout_kwargs)
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch=[],
            activation_fn=nn.ReLU,
            ortho_init=False,
            use_sde=False,
            log_std_init=log_std_init,
            **kwargs,
        )

    # -- construction
    def _make_spiking_encoder(self) -> SpikingEncoder:
        return SpikingEncoder(self.features_dim, self.hidden_sizes, self.num_steps, self.neuron_class, self.neuron_kwargs)

    def _build_mlp_extractor(self) -> None:
        actor = self._make_spiking_encoder()
        if self.critic == "ann":
            critic: nn.Module | None = ReLUEncoder(self.features_dim, self.hidden_sizes)
        else:
            critic = None if self.share_encoder else self._make_spiking_encoder()
        self.mlp_extractor = ActorCriticEncoder(actor, critic)

    def _build(self, lr_schedule: Schedule) -> None:
        self._build_mlp_extractor()
        if isinstance(self.action_dist, DiagGaussianDistribution):
            n_out = self.action_dist.action_dim
            self.log_std = nn.Parameter(th.ones(n_out) * self.log_std_init, requires_grad=True)
        elif isinstance(self.action_dist, (CategoricalDistribution, MultiCategoricalDistribution, BernoulliDistribution)):
            n_out = action_output_dim(self.action_space)
        else:
            raise ValueError(f"action distribution {type(self.action_dist).__name__} is not supported by SNNPolicy")
        self.action_net = NLIFReadout(self.mlp_extractor.latent_dim_pi, n_out, self.readout_class, self.readout_kwargs)
        if self.critic == "snn":
            self.value_net: nn.Module = NLIFReadout(
                self.mlp_extractor.latent_dim_vf, 1, self.readout_class, self.readout_kwargs
            )
        else:
            self.value_net = nn.Linear(self.mlp_extractor.latent_dim_vf, 1)
        self._init_weights()
        self.optimizer = self.optimizer_class(self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs)  # type: ignore[call-arg]

    def _init_weights(
        self,
        observations: th.Tensor | None = None,
        input_mean: th.Tensor | None = None,
        input_std: th.Tensor | None = None,
    ) -> None:
        if self.critic == "ann":
            _orthogonal_init(self.mlp_extractor.critic, HIDDEN_GAIN)
            _orthogonal_init(self.value_net, CRITIC_OUTPUT_GAIN)
        if self.init_firing_rate is None:
            return
        rate = self.init_firing_rate
        for encoder in self.spiking_encoders():
            init_spiking_encoder(encoder, rate, self.input_rms, observations, input_mean, input_std)
        init_readout(self.action_net, ACTOR_OUTPUT_GAIN, rate, self.num_steps)  # type: ignore[arg-type]
        if self.critic == "snn":
            init_readout(self.value_net, CRITIC_OUTPUT_GAIN, rate, self.num_steps)  # type: ignore[arg-type]

    def calibrate_init(self, observations: np.ndarray | th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """
        Re-draw the initial synapses for the statistics of real observations (call before training).

        For raw, unnormalized observations: per-feature standardization is folded into the first
        layer (``W_ij / std_j`` and ``b = -W mean``), so each neuron's current has the same
        distribution as for standardized inputs and no neuron is silent for all observations;
        deeper LIF layers are calibrated on these observations.  The policy still sees the raw
        observations; only the initial weights change.

        :param observations: a batch ``(B, *observation_shape)``, e.g. from a random-action rollout
        :return: the per-feature ``(mean, std)`` used (after the features extractor)
        """
        if self.init_firing_rate is None:
            raise ValueError("calibrate_init needs init_firing_rate (it is None)")
        with th.no_grad():
            obs = th.as_tensor(np.asarray(observations), device=self.device)
            features = super().extract_features(obs, self.pi_features_extractor).float()
            mean, std = features.mean(0), features.std(0, correction=0)
        if features.shape[0] < 2 or not bool(th.isfinite(features).all()) or not bool((std > 0).any()):
            raise ValueError("observations must be a finite batch of at least 2 that is not constant")
        self._init_weights(features, mean, std)
        return mean, std

    def spiking_encoders(self) -> list[SpikingEncoder]:
        """The distinct spiking encoders (one when shared)."""
        encoders = [self.mlp_extractor.actor]
        if isinstance(self.mlp_extractor.critic, SpikingEncoder):
            encoders.append(self.mlp_extractor.critic)
        return encoders

    @property
    def actor_layer_sizes(self) -> tuple[int, ...]:
        """``(N0, *hidden_sizes, N2)`` of the actor path, as used by the energy model."""
        return (self.features_dim, *self.hidden_sizes, self.action_net.fc.out_features)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        for name in (*_UNSUPPORTED_MLP_KWARGS, "ortho_init"):
            data.pop(name, None)
        data.update(
            dict(
                hidden_sizes=self.hidden_sizes,
                num_steps=self.num_steps,
                share_encoder=self.share_encoder,
                critic=self.critic,
                neuron_class=self.neuron_class,
                neuron_kwargs=self.neuron_kwargs,
                readout_class=self.readout_class,
                readout_kwargs=self.readout_kwargs,
                init_firing_rate=self.init_firing_rate,
                input_rms=self.input_rms,
            )
        )
        return data


class ANNPolicy(ActorCriticPolicy):
    """
    The ANN twin of :class:`SNNPolicy`: obs -> [Linear -> ReLU] x len(hidden_sizes) -> Linear,
    for the actor (action mean) and the critic (value), with SB3's orthogonal init.

    With ``share_encoder=False`` it computes the same function as
    ``MlpPolicy`` with ``net_arch=dict(pi=list(hidden_sizes), vf=list(hidden_sizes))`` and
    ``activation_fn=nn.ReLU``; unlike ``MlpPolicy`` its hidden layers can be recorded by
    :class:`sb3_snn.activity.ActivityRecorder`.

    :param hidden_sizes: hidden layer sizes
    :param share_encoder: one hidden stack for actor and critic (the default, like ``SNNPolicy``)
    :param kwargs: the remaining :class:`ActorCriticPolicy` arguments
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Schedule,
        hidden_sizes: Sequence[int] = DEFAULT_HIDDEN_SIZES,
        share_encoder: bool = True,
        **kwargs: Any,
    ):
        _check_policy_kwargs(observation_space, kwargs, "ANNPolicy", kwargs.get("log_std_init", 0.0))
        self.hidden_sizes = _check_hidden_sizes(hidden_sizes)
        self.share_encoder = bool(share_encoder)
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch=dict(pi=list(self.hidden_sizes), vf=list(self.hidden_sizes)),
            activation_fn=nn.ReLU,
            **kwargs,
        )

    def _build_mlp_extractor(self) -> None:
        actor = ReLUEncoder(self.features_dim, self.hidden_sizes)
        critic = None if self.share_encoder else ReLUEncoder(self.features_dim, self.hidden_sizes)
        self.mlp_extractor = ActorCriticEncoder(actor, critic)

    @property
    def actor_layer_sizes(self) -> tuple[int, ...]:
        """``(N0, *hidden_sizes, N2)`` of the actor path, as used by the energy model."""
        return (self.features_dim, *self.hidden_sizes, action_output_dim(self.action_space))

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        for name in _UNSUPPORTED_MLP_KWARGS:
            data.pop(name, None)
        data.update(dict(hidden_sizes=self.hidden_sizes, share_encoder=self.share_encoder))
        return data
