"""ActivityRecorder: measures what the energy model needs and changes nothing."""

import pytest
import torch as th
from stable_baselines3 import PPO

import sb3_snn  # noqa: F401
from sb3_snn import ActivityRecorder

ACTOR_LIF = "mlp_extractor.actor.layers.0"


def snn_policy(**kwargs):
    return PPO("SNNPolicy", "Pendulum-v1", seed=0, policy_kwargs=kwargs).policy


def observations(n=32, seed=0):
    return th.randn(n, 3, generator=th.Generator().manual_seed(seed)) * 2.0


@pytest.mark.parametrize("policy_name", ["SNNPolicy", "ANNPolicy"])
def test_recorder_changes_no_result(policy_name):
    policy = PPO(policy_name, "Pendulum-v1", seed=0).policy
    obs = observations()
    with th.no_grad():
        th.manual_seed(1)
        plain = policy(obs)
        with ActivityRecorder().attach(policy) as recorder:
            th.manual_seed(1)
            recorded = policy(obs)
    assert all(th.equal(a, b) for a, b in zip(plain, recorded, strict=True))
    assert recorder[ACTOR_LIF].samples == 32  # the shared encoder ran once for actor and critic


def test_spike_rate_and_counts_match_a_direct_computation():
    policy = snn_policy(share_encoder=False)
    obs = observations(50)
    layer = policy.mlp_extractor.actor.layers[0]
    with th.no_grad():
        spikes = layer(obs, policy.num_steps)  # (T, B, N), not recorded
        with ActivityRecorder(keep_per_sample=True).attach(policy) as recorder:
            policy.mlp_extractor.forward_actor(obs)
    activity = recorder[ACTOR_LIF]
    assert activity.kind == "lif" and activity.samples == 50 and activity.steps == policy.num_steps
    assert activity.rate == pytest.approx(spikes.mean().item())
    assert th.equal(activity.spike_counts, spikes.sum(0))  # s_i^(b), summed over the T steps
    assert th.equal(activity.neuron_rates.float(), spikes.mean((0, 1)))
    assert activity.dead_fraction == pytest.approx((spikes.sum((0, 1)) == 0).float().mean().item())


def test_output_membrane_rate_dead_and_saturated_fractions():
    policy = snn_policy(hidden_sizes=(8,))
    layer = policy.mlp_extractor.actor.layers[0]
    with th.no_grad():
        # neurons 0-3 always fire (saturated), 4-5 never (dead), 6-7 follow the input
        layer.fc.weight.zero_()
        layer.fc.weight[6:, 0] = 1.0
        layer.fc.bias.copy_(th.tensor([5.0, 5, 5, 5, -5, -5, 0, 0]))
        policy.action_net.fc.weight.zero_()
        policy.action_net.fc.bias.zero_()  # zero membrane: r_mem = 0
        obs = th.tensor([[3.0, 0, 0], [-3.0, 0, 0]])
        with ActivityRecorder(include_critic=True).attach(policy) as recorder:
            policy(obs)
    lif = recorder[ACTOR_LIF]
    assert lif.saturated_fraction == 0.5 and lif.dead_fraction == 0.25
    # neurons 6-7 fire for the first observation: current 3 -> every step
    assert lif.rate == pytest.approx((4 * 2 + 2 * 1) / (8 * 2))
    assert recorder["action_net"].rate == 0.0 and recorder["action_net"].dead_fraction == 1.0
    assert recorder["value_net"].rate == 1.0  # nonzero membrane for every sample


def test_ann_input_and_hidden_activity():
    policy = PPO("ANNPolicy", "Pendulum-v1", seed=0).policy
    obs = th.tensor([[0.0, 1.0, -2.0], [0.5, 0.0, 0.0]])
    with th.no_grad():
        hidden = policy.mlp_extractor.actor(obs)
        with ActivityRecorder().attach(policy) as recorder:
            policy(obs)
    layer = recorder[ACTOR_LIF]
    assert layer.kind == "relu"
    assert layer.input_nonzero_rate == pytest.approx(3 / 6) and layer.input_positive_rate == pytest.approx(2 / 6)
    assert layer.rate == pytest.approx((hidden > 0).float().mean().item())
    assert layer.samples == 2


def test_only_no_grad_passes_are_recorded_by_default():
    policy = snn_policy()
    obs = observations(4)
    recorder = ActivityRecorder().attach(policy)
    policy.evaluate_actions(obs, th.zeros(4, 1))  # a training pass, with gradients
    assert recorder[ACTOR_LIF].samples == 0
    with th.no_grad():
        policy.predict_values(obs)
    assert recorder[ACTOR_LIF].samples == 4
    everything = ActivityRecorder(only_no_grad=False).attach(policy)
    policy.evaluate_actions(obs, th.zeros(4, 1))
    assert everything[ACTOR_LIF].samples == 4


def test_detach_and_reset():
    policy = snn_policy()
    recorder = ActivityRecorder().attach(policy)
    with th.no_grad():
        policy(observations(4))
        recorder.detach()
        policy(observations(4))
    assert recorder[ACTOR_LIF].samples == 4 and recorder[ACTOR_LIF].calls == 1
    recorder.reset()
    assert recorder[ACTOR_LIF].samples == 0 and recorder[ACTOR_LIF].active_count is None
    assert not any(layer.activity_probes for layer in policy.modules() if hasattr(layer, "activity_probes"))


def test_recording_a_ppo_rollout():
    model = PPO("SNNPolicy", "Pendulum-v1", seed=0, n_steps=64, batch_size=32, n_epochs=1)
    with ActivityRecorder(include_critic=True).attach(model.policy) as recorder:
        model.learn(128)
    # one actor readout per collected env step; training passes (with gradients) are not counted
    assert recorder["action_net"].samples == 128
    assert 0.0 < recorder[ACTOR_LIF].rate < 1.0
    assert recorder[ACTOR_LIF].input_nonzero_rate == 1.0
    summary = recorder.summary()
    assert set(summary) == {ACTOR_LIF, "action_net", "value_net"}
    assert summary["action_net"]["rate"] == 1.0


def test_critic_layers_are_recorded_only_on_request():
    policy = snn_policy(share_encoder=False)
    actor_only = ActivityRecorder().attach(policy)
    everything = ActivityRecorder(include_critic=True).attach(policy)
    assert set(actor_only.layers) == {ACTOR_LIF, "action_net"}
    assert set(everything.layers) == {ACTOR_LIF, "action_net", "mlp_extractor.critic.layers.0", "value_net"}
    with th.no_grad():
        policy.predict_values(observations(3))
    assert everything["value_net"].samples == 3 and actor_only[ACTOR_LIF].samples == 0


def test_readout_rate_follows_the_weights_of_each_call():
    """Currents are computed at flush time from a snapshot of the synapses of the call."""
    policy = snn_policy()
    recorder = ActivityRecorder().attach(policy)
    obs = observations(4)
    with th.no_grad():
        policy(obs)  # random synapses: nonzero membranes
        policy.action_net.fc.weight.zero_()
        policy.action_net.fc.bias.zero_()
        policy(obs)  # zero synapses: zero membranes
    assert recorder["action_net"].rate == 0.5 and recorder["action_net"].samples == 8


def test_attach_rejects_uninstrumented_policies():
    with pytest.raises(ValueError, match="no instrumented layers"):
        ActivityRecorder().attach(PPO("MlpPolicy", "Pendulum-v1").policy)
