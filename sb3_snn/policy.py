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
from collections.abc import Sequence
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

from sb3_snn.activity import ActivityRecorder
from sb3_snn.energy import (
    AC_PJ,
    MAC_PJ,
    EnergyBreakdown,
    EnergyCosts,
    EnergyEstimate,
    ann_breakdown,
    ann_estimate,
    check_input_rate,
    snn_breakdown,
    snn_estimate,
)
from sb3_snn.initialization import (
    ACTOR_OUTPUT_GAIN,
    CRITIC_OUTPUT_GAIN,
    DEFAULT_INIT_FIRING_RATE,
    DEFAULT_INPUT_RMS,
    HIDDEN_GAIN,
    init_readout,
    init_spiking_encoder,
    orthogonal_init,
)
from sb3_snn.layers import ActorCriticEncoder, NLIFReadout, ReLUEncoder, SpikingEncoder
from sb3_snn.neurons import LIF, NonSpikingLIF, check_choice, check_num_steps
from sb3_snn.nonfinite import check_nonfinite_mode, guard_observations
from sb3_snn.regularization import add_to_loss, check_spike_penalty

#: Default hidden layer sizes (the paper's N1 = 256).
DEFAULT_HIDDEN_SIZES: tuple[int, ...] = (256,)
#: Default number of SNN time steps per forward pass.
DEFAULT_NUM_STEPS = 5
#: Allowed critics of :class:`SNNPolicy`.
CRITICS = ("snn", "ann")

_UNSUPPORTED_MLP_KWARGS = ("net_arch", "activation_fn")


def _recorded_actor_layers(recorder: ActivityRecorder, policy: ActorCriticPolicy) -> list:
    """The recorder's activity of each actor layer of ``policy``; a clear error if it recorded none."""
    layers = [recorder.activity_of(layer) for layer in policy.mlp_extractor.actor.layers]
    if layers[0].samples == 0:
        raise ValueError("the recorder holds no activity of this policy's actor; run the policy with it attached")
    return layers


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


def _default_optimizer(kwargs: dict[str, Any]) -> None:
    """SB3's default optimizer (Adam, ``eps=1e-5``) on torch's multi-tensor ("foreach") Adam, unless
    ``optimizer_kwargs`` or another ``optimizer_class`` is given: the same arithmetic, bit for bit
    (checked over PPO updates of both policies), in a few kernels per step instead of a few per
    parameter, which on a CPU is most of Adam's time for networks this small."""
    if kwargs.get("optimizer_kwargs") is None and kwargs.get("optimizer_class", th.optim.Adam) is th.optim.Adam:
        kwargs["optimizer_kwargs"] = {"eps": 1e-5, "foreach": True}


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


class _CheckedObservations(ActorCriticPolicy):
    """SB3's ``predict`` (the way a user, ``evaluate.py`` and SB3's evaluation helpers run the policy)
    passes :func:`sb3_snn.nonfinite.guard_observations` under the policy's ``nonfinite_obs`` first.
    Training's rollouts and updates are not checked (a check per step would make a GPU wait on every
    one); their observations come from the env, and SB3's ``VecCheckNan`` guards an env that may
    produce NaN."""

    nonfinite_obs = "raise"

    def _predict(self, observation: Any, deterministic: bool = False) -> th.Tensor:
        return super()._predict(guard_observations(observation, self.nonfinite_obs), deterministic)


class SNNPolicy(_CheckedObservations):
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
    :param nonfinite_obs: a NaN or inf observation ``"raise"``-s a ``ValueError`` (the default) or
        is ``"clamp"``-ed (:mod:`sb3_snn.nonfinite`)
    :param spike_penalty: lambda >= 0 of a spike-activity penalty: PPO minimises its loss plus
        ``lambda * r``, ``r`` the fraction of the actor's LIF neurons spiking per time step on each
        minibatch (:mod:`sb3_snn.regularization`); 0 (the default) adds nothing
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
        nonfinite_obs: str = "raise",
        spike_penalty: float = 0.0,
        **kwargs: Any,
    ):
        _check_policy_kwargs(observation_space, kwargs, "SNNPolicy", log_std_init)
        _default_optimizer(kwargs)
        self.nonfinite_obs = check_nonfinite_mode(nonfinite_obs)
        self.spike_penalty = check_spike_penalty(spike_penalty)
        #: sum and count of the penalised spike rates of the minibatches since :meth:`pop_penalized_rate`
        self._penalized_rates = [0.0, 0]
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
            orthogonal_init(self.mlp_extractor.critic, HIDDEN_GAIN)
            orthogonal_init(self.value_net, CRITIC_OUTPUT_GAIN)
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
                nonfinite_obs=self.nonfinite_obs,
                spike_penalty=self.spike_penalty,
            )
        )
        return data

    # ------------------------------------------------------------------ the spike-activity penalty
    def evaluate_actions(self, obs: Any, actions: th.Tensor) -> tuple[th.Tensor, th.Tensor, th.Tensor | None]:
        """SB3's ``evaluate_actions``; with ``spike_penalty > 0`` the returned log-probabilities also
        carry the gradient of ``spike_penalty * r`` (``r``: the actor's LIF spikes per neuron and
        step on this batch), so that PPO's loss is minimised with the penalty added."""
        if self.spike_penalty == 0.0:
            return super().evaluate_actions(obs, actions)
        spikes: list[th.Tensor] = []
        layers = list(self.mlp_extractor.actor.layers)
        keys = [layer.add_probe(lambda _module, tensors: spikes.append(tensors["spikes"])) for layer in layers]
        try:
            values, log_prob, entropy = super().evaluate_actions(obs, actions)
        finally:
            for layer, key in zip(layers, keys, strict=True):
                layer.remove_probe(key)
        rate = th.cat([s.reshape(-1) for s in spikes]).mean()
        self._penalized_rates[0] += float(rate.detach())
        self._penalized_rates[1] += 1
        return values, add_to_loss(log_prob, self.spike_penalty * rate), entropy

    def pop_penalized_rate(self) -> float | None:
        """The mean spike rate the penalty saw over the minibatches since the last call (``None``
        when it saw none: no penalty, or no update yet); resets the mean."""
        total, count = self._penalized_rates
        self._penalized_rates = [0.0, 0]
        return total / count if count else None


    # ------------------------------------------------------------------ energy (each policy counts its own)
    #: The key of this policy's figures (``snn/...``, ``energy/snn_...``).
    energy_kind = "snn"

    def energy_estimate(self, recorder: ActivityRecorder, batch_size: int | None = None, steps: int | None = None,
                        mac_pj: float = MAC_PJ, ac_pj: float = AC_PJ, input_rate: str = "nonzero") -> EnergyEstimate:
        """The actor path's operations and energy (eqs. (7)-(8)) from the rates ``recorder`` measured:
        ``r_l`` of each actor LIF layer and ``r_mem`` of ``action_net``.

        :param batch_size: B (default: the ``action_net`` calls recorded).
        :param steps: T (default: :attr:`num_steps`).
        :param input_rate: accepted for the ANN's signature; a spiking layer's input is its spikes.
        """
        check_input_rate(input_rate)
        layers = _recorded_actor_layers(recorder, self)
        readout = recorder.activity_of(self.action_net)
        return snn_estimate(readout.samples if batch_size is None else batch_size,
                            self.num_steps if steps is None else steps, self.actor_layer_sizes,
                            [layer.rate for layer in layers], readout.rate, mac_pj, ac_pj)

    def energy_breakdown(self, recorder: ActivityRecorder, costs: EnergyCosts | None = None,
                         delta_sent_rate: float | None = None) -> EnergyBreakdown:
        """What one inference of the actor path executes (:func:`~sb3_snn.energy.snn_breakdown`) at
        ``costs`` (default float32), from the rates ``recorder`` measured: the first layer's
        nonzero-input rate, each LIF layer's spike rate; the readout as configured.

        :param delta_sent_rate: the observation was delta-coded (:mod:`sb3_snn.delta`) and this
            fraction of its inputs sent per inference (``DeltaEncoder.sent_rate``); ``None``: dense
        """
        layers = _recorded_actor_layers(recorder, self)
        coding, r_in = ("dense", layers[0].input_nonzero_rate) if delta_sent_rate is None else ("delta", delta_sent_rate)
        return snn_breakdown(self.actor_layer_sizes, self.num_steps, [layer.rate for layer in layers],
                             r_in, costs, self.action_net.integrator.readout, coding)

    def activity_figures(self, recorder: ActivityRecorder) -> dict[str, float]:
        """What the recorder measured, as named figures: the mean and per-layer spike rates, dead and
        saturated fractions, and the readout's active rate."""
        layers = _recorded_actor_layers(recorder, self)
        rates = [layer.rate for layer in layers]
        figures = {"snn/spike_rate": float(np.mean(rates))}
        figures.update({f"snn/spike_rate/{layer.name}": rate for layer, rate in zip(layers, rates, strict=True)})
        figures["snn/dead_fraction"] = float(np.mean([layer.dead_fraction for layer in layers]))
        figures["snn/saturated_fraction"] = float(np.mean([layer.saturated_fraction for layer in layers]))
        figures["snn/out_active_rate"] = recorder.activity_of(self.action_net).rate
        return figures

    def table_rates(self, recorder: ActivityRecorder) -> tuple[int, float, float]:
        """The energy table's ``(T, r, r_mem)``: time steps, the mean hidden spike rate, the readout rate."""
        layers = _recorded_actor_layers(recorder, self)
        return self.num_steps, float(np.mean([layer.rate for layer in layers])), recorder.activity_of(self.action_net).rate

    def dense_ann_estimate(self) -> EnergyEstimate:
        """One inference of an ANN of the same sizes with every input and unit active: the bound an
        SNN's saving is quoted against when no measured twin is given."""
        sizes = self.actor_layer_sizes
        return ann_estimate(1, 1, sizes, 1.0, [1.0] * (len(sizes) - 2))

    def dense_ann_breakdown(self, costs: EnergyCosts | None = None) -> EnergyBreakdown:
        """What one pass of an ANN of the same sizes executes with every input and unit active
        (:func:`~sb3_snn.energy.ann_breakdown` at ``r_in = r_out = 1``): the executed count's bound
        when no measured twin is given."""
        sizes = self.actor_layer_sizes
        return ann_breakdown(sizes, 1.0, [1.0] * (len(sizes) - 2), costs)


class ANNPolicy(_CheckedObservations):
    """
    The ANN twin of :class:`SNNPolicy`: obs -> [Linear -> ReLU] x len(hidden_sizes) -> Linear,
    for the actor (action mean) and the critic (value), with SB3's orthogonal init.

    With ``share_encoder=False`` it computes the same function as
    ``MlpPolicy`` with ``net_arch=dict(pi=list(hidden_sizes), vf=list(hidden_sizes))`` and
    ``activation_fn=nn.ReLU``; unlike ``MlpPolicy`` its hidden layers can be recorded by
    :class:`sb3_snn.activity.ActivityRecorder`.

    :param hidden_sizes: hidden layer sizes
    :param share_encoder: one hidden stack for actor and critic (the default, like ``SNNPolicy``)
    :param nonfinite_obs: ``"raise"`` or ``"clamp"``, as :class:`SNNPolicy`'s
    :param kwargs: the remaining :class:`ActorCriticPolicy` arguments
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Schedule,
        hidden_sizes: Sequence[int] = DEFAULT_HIDDEN_SIZES,
        share_encoder: bool = True,
        nonfinite_obs: str = "raise",
        **kwargs: Any,
    ):
        _check_policy_kwargs(observation_space, kwargs, "ANNPolicy", kwargs.get("log_std_init", 0.0))
        _default_optimizer(kwargs)
        self.nonfinite_obs = check_nonfinite_mode(nonfinite_obs)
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
        data.update(dict(hidden_sizes=self.hidden_sizes, share_encoder=self.share_encoder,
                         nonfinite_obs=self.nonfinite_obs))
        return data


    # ------------------------------------------------------------------ energy (each policy counts its own)
    #: The key of this policy's figures (``ann/...``, ``energy/ann_...``).
    energy_kind = "ann"

    def energy_estimate(self, recorder: ActivityRecorder, batch_size: int | None = None, steps: int | None = None,
                        mac_pj: float = MAC_PJ, ac_pj: float = AC_PJ, input_rate: str = "nonzero") -> EnergyEstimate:
        """The actor path's operations and energy (eqs. (7)-(8)) from the rates ``recorder`` measured:
        ``r_in`` of the first layer's input and ``r_out`` of each hidden layer.

        :param batch_size: B (default: the first actor layer's recorded calls, which with a shared
            encoder also counts the critic-only value bootstraps).
        :param steps: T (default 1: energy per inference).
        :param input_rate: ``"nonzero"`` (x != 0, default) or ``"positive"`` (x > 0, the paper's
            literal definition; undercounts MACs for negative inputs).
        """
        check_input_rate(input_rate)
        layers = _recorded_actor_layers(recorder, self)
        first = layers[0]
        r_in = first.input_nonzero_rate if input_rate == "nonzero" else first.input_positive_rate
        return ann_estimate(first.samples if batch_size is None else batch_size, 1 if steps is None else steps,
                            self.actor_layer_sizes, r_in, [layer.rate for layer in layers], mac_pj, ac_pj)

    def energy_breakdown(self, recorder: ActivityRecorder, costs: EnergyCosts | None = None,
                         delta_sent_rate: float | None = None) -> EnergyBreakdown:
        """What one pass of the actor path executes (:func:`~sb3_snn.energy.ann_breakdown`) at ``costs``
        (default float32), from the rates ``recorder`` measured: the first layer's nonzero-input rate,
        each hidden layer's ReLU activity.

        :param delta_sent_rate: as :meth:`SNNPolicy.energy_breakdown`'s (``None``: dense input)
        """
        layers = _recorded_actor_layers(recorder, self)
        coding, r_in = ("dense", layers[0].input_nonzero_rate) if delta_sent_rate is None else ("delta", delta_sent_rate)
        return ann_breakdown(self.actor_layer_sizes, r_in, [layer.rate for layer in layers], costs, coding)

    def activity_figures(self, recorder: ActivityRecorder) -> dict[str, float]:
        """What the recorder measured, as named figures: the mean and per-layer active (ReLU > 0)
        rates and the dead fraction."""
        layers = _recorded_actor_layers(recorder, self)
        rates = [layer.rate for layer in layers]
        figures = {"ann/active_rate": float(np.mean(rates))}
        figures.update({f"ann/active_rate/{layer.name}": rate for layer, rate in zip(layers, rates, strict=True)})
        figures["ann/dead_fraction"] = float(np.mean([layer.dead_fraction for layer in layers]))
        return figures

    def table_rates(self, recorder: ActivityRecorder) -> tuple[int, float, float]:
        """The energy table's ``(T, r_in, r_out)``: 1, the input's nonzero rate, the mean hidden active rate."""
        layers = _recorded_actor_layers(recorder, self)
        return 1, layers[0].input_nonzero_rate, float(np.mean([layer.rate for layer in layers]))

    def dense_ann_estimate(self) -> None:
        """None: this is the ANN (an SNN's saving is quoted against it, not the other way round)."""
        return None

    def dense_ann_breakdown(self, costs: EnergyCosts | None = None) -> None:
        """None: this is the ANN (an SNN's saving is quoted against it, not the other way round)."""
        return None
