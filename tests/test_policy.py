"""SNNPolicy / ANNPolicy: SB3 integration, gradients, init firing rate, save/load, options, bad kwargs."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3 import A2C, PPO
from stable_baselines3.common.policies import ActorCriticPolicy

import sb3_snn
from sb3_snn import ActivityRecorder
from sb3_snn.initialization import DEFAULT_INIT_FIRING_RATE
from sb3_snn.layers import NLIFReadout, SpikingEncoder
from sb3_snn.policy import ANNPolicy, SNNPolicy

REPO_ROOT = Path(__file__).resolve().parents[1]

# Environments of the PPO smoke test (extend the list for new envs); "ID/obs_mode" picks an obs_mode.
ENV_IDS = ["Pendulum-v1", "SpaceArmGrasp-v1", "SpaceArmGrasp-v1/unimodal"]
# Healthy range of the fraction of hidden neurons spiking per time step at init.
INIT_RATE_RANGE = (0.10, 0.30)
TINY_PPO = dict(n_steps=64, batch_size=32, n_epochs=2)


def make_env(env_id: str) -> gym.Env:
    if env_id.startswith("SpaceArm"):
        import gym_spacearm  # noqa: F401  (registers the env)

        env_id, _, obs_mode = env_id.partition("/")
        return gym.make(env_id, obs_mode=obs_mode or "multimodal")
    return gym.make(env_id)


def real_observations(env_id: str = "Pendulum-v1", n: int = 600, seed: int = 0) -> np.ndarray:
    """Observations of a random-action rollout."""
    env = make_env(env_id)
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    observations = [obs]
    while len(observations) < n:
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        observations.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
            observations.append(obs)
    return np.asarray(observations, dtype=np.float32)


def test_import_registers_aliases_and_keeps_sb3_ones():
    for algorithm in (PPO, A2C):
        assert algorithm.policy_aliases["SNNPolicy"] is SNNPolicy
        assert algorithm.policy_aliases["ANNPolicy"] is ANNPolicy
        assert {"MlpPolicy", "CnnPolicy", "MultiInputPolicy"} <= set(algorithm.policy_aliases)
    assert issubclass(SNNPolicy, ActorCriticPolicy) and issubclass(ANNPolicy, ActorCriticPolicy)
    sb3_snn.register_policies()  # idempotent
    assert PPO("MlpPolicy", "Pendulum-v1").policy.__class__.__name__ == "ActorCriticPolicy"


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("policy", ["SNNPolicy", "ANNPolicy"])
def test_ppo_learns_briefly_with_finite_losses(env_id, policy):
    model = PPO(policy, make_env(env_id), seed=0, **TINY_PPO)
    model.learn(128)
    logged = model.logger.name_to_value
    for key in ("train/loss", "train/value_loss", "train/policy_gradient_loss", "train/entropy_loss"):
        assert math.isfinite(logged[key]), key
    assert logged["train/n_updates"] == 4  # two rollouts x two epochs


@pytest.mark.parametrize("policy", ["SNNPolicy", "ANNPolicy"])
def test_default_optimizer_is_sb3_adam_bit_for_bit(policy):
    """The policies' default Adam runs multi-tensor; training equals SB3's own default, to the bit."""
    trained = {}
    for optimizer_kwargs in (None, {"eps": 1e-5}):   # the policies' default, SB3's default
        kwargs = {} if optimizer_kwargs is None else {"policy_kwargs": {"optimizer_kwargs": optimizer_kwargs}}
        model = PPO(policy, make_env(ENV_IDS[0]), seed=0, **TINY_PPO, **kwargs)
        model.learn(128)
        trained[optimizer_kwargs is None] = [p.detach().clone() for p in model.policy.parameters()]
    default_model = PPO(policy, make_env(ENV_IDS[0]), seed=0, **TINY_PPO)
    assert default_model.policy.optimizer.defaults["foreach"] is True
    assert default_model.policy.optimizer.defaults["eps"] == 1e-5
    assert all(th.equal(a, b) for a, b in zip(trained[True], trained[False], strict=True))


def test_ppo_with_vecnormalize_observations():
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    env = VecNormalize(DummyVecEnv([lambda: make_env(ENV_IDS[0])]))
    model = PPO("SNNPolicy", env, seed=0, **TINY_PPO)
    with ActivityRecorder().attach(model.policy) as recorder:
        model.learn(128)
    assert math.isfinite(model.logger.name_to_value["train/loss"])
    assert 0.02 < recorder["mlp_extractor.actor.layers.0"].rate < 0.5


def test_a2c_runs_snn_policy_on_discrete_actions():
    model = A2C("SNNPolicy", "CartPole-v1", n_steps=8, seed=0)
    model.learn(32)
    assert math.isfinite(model.logger.name_to_value["train/value_loss"])
    action, _ = model.predict(np.zeros(4, dtype=np.float32), deterministic=True)
    assert model.action_space.contains(action)
    assert model.policy.action_net.fc.out_features == 2  # logits


@pytest.mark.parametrize("hidden_sizes", [(64,), (32, 16)])
def test_gradients_reach_first_layer_through_spikes(hidden_sizes):
    model = PPO("SNNPolicy", "Pendulum-v1", seed=0, policy_kwargs=dict(hidden_sizes=hidden_sizes))
    policy = model.policy
    obs = th.as_tensor(real_observations(n=64))
    values, log_prob, entropy = policy.evaluate_actions(obs, th.zeros(64, 1))
    (values.mean() + log_prob.mean()).backward()
    for layer in policy.mlp_extractor.actor.layers:
        grad = layer.fc.weight.grad
        assert grad is not None and th.isfinite(grad).all() and grad.abs().sum() > 0


@pytest.mark.parametrize("normalized", [False, True])
def test_init_firing_rate_on_real_observations(normalized):
    obs = real_observations()
    if normalized:  # what VecNormalize feeds the policy: zero mean, unit variance
        obs = (obs - obs.mean(0)) / obs.std(0)
    for seed in (0, 1):
        policy = PPO("SNNPolicy", "Pendulum-v1", seed=seed, policy_kwargs=dict(hidden_sizes=(256, 128))).policy
        with ActivityRecorder().attach(policy) as recorder, th.no_grad():
            policy(th.as_tensor(obs))
        for name in ("mlp_extractor.actor.layers.0", "mlp_extractor.actor.layers.1"):
            layer = recorder[name]
            assert INIT_RATE_RANGE[0] <= layer.rate <= INIT_RATE_RANGE[1], (name, layer.rate)
            assert layer.dead_fraction < 0.05 and layer.saturated_fraction < 0.05
    if normalized:  # the target itself is met on standardized inputs
        assert recorder["mlp_extractor.actor.layers.0"].rate == pytest.approx(DEFAULT_INIT_FIRING_RATE, abs=0.03)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_calibrated_init_on_raw_observations(env_id):
    """calibrate_init centres and scales the first layer for raw (unnormalized) observations."""
    obs = real_observations(env_id)
    policy = PPO("SNNPolicy", make_env(env_id), seed=0, policy_kwargs=dict(hidden_sizes=(256, 128))).policy
    mean, std = policy.calibrate_init(obs)
    assert np.allclose(mean.numpy(), obs.mean(0), atol=1e-5) and np.allclose(std.numpy(), obs.std(0), atol=1e-4)
    with ActivityRecorder().attach(policy) as recorder, th.no_grad():
        policy(th.as_tensor(obs))
    for name in ("mlp_extractor.actor.layers.0", "mlp_extractor.actor.layers.1"):
        layer = recorder[name]
        assert layer.rate == pytest.approx(DEFAULT_INIT_FIRING_RATE, abs=0.03), (name, layer.rate)
        assert layer.dead_fraction < 0.05 and layer.saturated_fraction < 0.05


def test_untrained_outputs_are_small_actions_and_unit_scale_values():
    policy = PPO("SNNPolicy", "Pendulum-v1", seed=0).policy
    obs = th.as_tensor(real_observations())
    with th.no_grad():
        latent = policy.mlp_extractor.forward_actor(obs)
        mean_actions = policy.action_net(latent)
        values = policy.predict_values(obs)
    assert mean_actions.abs().max() < 0.1
    assert 0.2 < values.std() < 5.0


def test_state_is_reset_every_forward():
    policy = PPO("SNNPolicy", "Pendulum-v1", seed=0).policy
    obs = th.as_tensor(real_observations(n=8))
    with th.no_grad():
        together = policy.predict_values(obs)
        one_by_one = th.cat([policy.predict_values(obs[i : i + 1]) for i in range(8)])
        again = policy.predict_values(obs)
    assert th.allclose(together, one_by_one, atol=1e-6) and th.equal(together, again)


def test_readout_equals_explicit_nlif_membrane():
    for readout in ("last", "mean", "max"):
        head = NLIFReadout(32, 3, readout_kwargs=dict(beta=0.8, readout=readout)).double()
        spikes = (th.rand(5, 7, 32, dtype=th.float64) < 0.3).double().requires_grad_()
        explicit, _ = head.integrator.forward_sequence(head.fc(spikes))
        out = head(spikes)
        assert th.allclose(out, explicit)
        grads = th.autograd.grad(out.sum(), [spikes, head.fc.weight, head.fc.bias])
        expected = th.autograd.grad(explicit.sum(), [spikes, head.fc.weight, head.fc.bias])
        assert all(th.allclose(a, b) for a, b in zip(grads, expected, strict=True))


def test_options_shared_separate_and_ann_critic():
    shared = PPO("SNNPolicy", "Pendulum-v1", seed=0).policy
    assert shared.mlp_extractor.shared and len(shared.spiking_encoders()) == 1
    assert isinstance(shared.value_net, NLIFReadout)
    separate = PPO("SNNPolicy", "Pendulum-v1", seed=0, policy_kwargs=dict(share_encoder=False)).policy
    assert len(separate.spiking_encoders()) == 2
    assert separate.mlp_extractor.critic is not separate.mlp_extractor.actor
    ann_critic = PPO("SNNPolicy", "Pendulum-v1", seed=0, policy_kwargs=dict(critic="ann")).policy
    assert isinstance(ann_critic.value_net, th.nn.Linear) and not ann_critic.mlp_extractor.shared
    assert isinstance(ann_critic.mlp_extractor.actor, SpikingEncoder)
    obs = th.as_tensor(real_observations(n=4))
    for policy in (shared, separate, ann_critic):
        actions, values, log_prob = policy(obs)
        assert actions.shape == (4, 1) and values.shape == (4, 1) and th.isfinite(log_prob).all()
    ann = PPO("ANNPolicy", "Pendulum-v1", seed=0, policy_kwargs=dict(hidden_sizes=(256,), share_encoder=False)).policy
    assert ann.actor_layer_sizes == shared.actor_layer_sizes == (3, 256, 1)
    assert isinstance(ann.mlp_extractor.actor.layers[0].fc, th.nn.Linear)


def test_neuron_and_readout_kwargs_reach_the_layers():
    kwargs = dict(
        num_steps=3,
        neuron_kwargs=dict(beta=0.7, spike_grad="fast_sigmoid", reset_mechanism="zero", learn_threshold=True),
        readout_kwargs=dict(beta=0.6, readout="mean", learn_beta=True),
    )
    policy = PPO("SNNPolicy", "Pendulum-v1", seed=0, policy_kwargs=kwargs).policy
    neuron = policy.mlp_extractor.actor.layers[0].neuron
    assert neuron.reset_mechanism == "zero" and neuron.spike_grad == "fast_sigmoid"
    assert neuron.beta.item() == pytest.approx(0.7) and neuron.threshold.requires_grad
    assert policy.action_net.integrator.readout == "mean" and policy.action_net.integrator.beta.requires_grad
    with th.no_grad():
        spikes = policy.mlp_extractor.forward_actor(th.zeros(2, 3))
    assert spikes.shape == (3, 2, 256)


SAVE_KWARGS = dict(
    hidden_sizes=(32, 16),
    num_steps=3,
    neuron_kwargs=dict(beta=0.8, learn_beta=True),
    readout_kwargs=dict(readout="mean"),
    share_encoder=False,
)

LOAD_SCRIPT = """
import json, sys
import numpy as np
import sb3_snn
from stable_baselines3 import PPO
model = PPO.load(sys.argv[1], device="cpu")
obs = np.load(sys.argv[2])
actions, _ = model.predict(obs, deterministic=True)
np.save(sys.argv[3], actions)
kwargs = {k: (list(v) if isinstance(v, tuple) else v) for k, v in model.policy_kwargs.items()}
print(json.dumps({"policy_kwargs": kwargs, "class": type(model.policy).__name__}))
"""


@pytest.mark.parametrize("policy", ["SNNPolicy", "ANNPolicy"])
def test_save_load_in_fresh_process_gives_identical_actions(policy, tmp_path):
    kwargs = SAVE_KWARGS if policy == "SNNPolicy" else dict(hidden_sizes=(32, 16), share_encoder=False)
    model = PPO(policy, "Pendulum-v1", seed=0, policy_kwargs=kwargs, device="cpu", **TINY_PPO)
    model.learn(64)
    obs = real_observations(n=16)
    np.save(tmp_path / "obs.npy", obs)
    expected, _ = model.predict(obs, deterministic=True)
    model.save(tmp_path / "model.zip")
    script = tmp_path / "load.py"
    script.write_text(LOAD_SCRIPT)
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    result = subprocess.run(
        [sys.executable, str(script), str(tmp_path / "model.zip"), str(tmp_path / "obs.npy"), str(tmp_path / "a.npy")],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    loaded = json.loads(result.stdout.strip().splitlines()[-1])
    assert loaded["class"] == policy
    expected_kwargs = {k: (list(v) if isinstance(v, tuple) else v) for k, v in kwargs.items()}
    assert loaded["policy_kwargs"] == expected_kwargs
    assert np.array_equal(np.load(tmp_path / "a.npy"), expected)


def test_policy_save_load_rebuilds_from_constructor_parameters(tmp_path):
    policy = PPO("SNNPolicy", "Pendulum-v1", seed=0, policy_kwargs=SAVE_KWARGS).policy
    policy.save(str(tmp_path / "policy.pt"))
    loaded = SNNPolicy.load(str(tmp_path / "policy.pt"))
    for name in ("hidden_sizes", "num_steps", "share_encoder", "critic", "neuron_kwargs", "readout_kwargs"):
        assert getattr(loaded, name) == getattr(policy, name), name
    obs = th.as_tensor(real_observations(n=8))
    with th.no_grad():
        assert th.equal(loaded.predict_values(obs), policy.predict_values(obs))
        assert th.equal(loaded._predict(obs, deterministic=True), policy._predict(obs, deterministic=True))


@pytest.mark.parametrize(
    "kwargs, words",
    [
        (dict(num_steps=0), ["num_steps", ">= 1"]),
        (dict(neuron_kwargs=dict(beta=1.5)), ["beta", "[0, 1]"]),
        (dict(readout_kwargs=dict(beta=-0.5)), ["beta", "[0, 1]"]),
        (dict(neuron_kwargs=dict(spike_grad="sigmoid")), ["spike_grad", "'atan'", "'fast_sigmoid'"]),
        (dict(readout_kwargs=dict(readout="first")), ["readout", "'last'", "'mean'", "'max'"]),
        (dict(neuron_kwargs=dict(reset_mechanism="hard")), ["reset_mechanism", "'subtract'", "'zero'"]),
        (dict(critic="mlp"), ["critic", "'snn'", "'ann'"]),
        (dict(critic="ann", share_encoder=True), ["share_encoder", "critic='ann'"]),
        (dict(init_firing_rate=0.6), ["init_firing_rate", "(0, 0.5)"]),
        (dict(hidden_sizes=[]), ["hidden_sizes"]),
        (dict(input_rms=0.0), ["input_rms"]),
        (dict(net_arch=[64, 64]), ["net_arch", "hidden_sizes"]),
        (dict(log_std_init=float("nan")), ["log_std_init", "finite"]),
    ],
)
def test_bad_policy_kwargs_raise_value_error(kwargs, words):
    with pytest.raises(ValueError) as info:
        PPO("SNNPolicy", "Pendulum-v1", policy_kwargs=kwargs)
    for word in words:
        assert word in str(info.value)


@pytest.mark.parametrize("policy", ["SNNPolicy", "ANNPolicy"])
def test_dict_observations_are_combined_as_sb3s_multi_input_policy_does(policy):
    """A Dict observation gets SB3's CombinedExtractor (each key flattened, concatenated) and trains."""
    from stable_baselines3.common.torch_layers import CombinedExtractor

    import gym_spacearm  # noqa: F401

    env = gym.make("SpaceArmGrasp-v1", obs_mode="dict")
    model = PPO(policy, env, n_steps=64, batch_size=64, n_epochs=1, device="cpu", seed=0,
                policy_kwargs={"hidden_sizes": [32]})
    assert isinstance(model.policy.features_extractor, CombinedExtractor)
    assert model.policy.features_dim == 58
    model.learn(128)
    action, _ = model.predict(env.observation_space.sample(), deterministic=True)
    assert env.action_space.contains(action)


def test_gsde_is_rejected():
    with pytest.raises(ValueError, match="use_sde"):
        PPO("SNNPolicy", "Pendulum-v1", use_sde=True)


@pytest.mark.slow
def test_snn_policy_learns_cartpole():
    from stable_baselines3.common.evaluation import evaluate_policy

    model = PPO("SNNPolicy", "CartPole-v1", seed=0, n_steps=512, batch_size=64)
    untrained, _ = evaluate_policy(model, model.get_env(), n_eval_episodes=10, deterministic=True)
    model.learn(20_000)
    trained, _ = evaluate_policy(model, model.get_env(), n_eval_episodes=10, deterministic=True)
    assert untrained < 100 and trained > 200, (untrained, trained)
