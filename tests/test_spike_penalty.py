"""The spike-activity penalty of SNNPolicy (sb3_snn.regularization): PPO minimises loss + lambda * rate."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3 import PPO

import sb3_snn  # noqa: F401  (registers "SNNPolicy")
from sb3_snn.regularization import add_to_loss


def _model(spike_penalty, **kwargs):
    return PPO("SNNPolicy", gym.make("Pendulum-v1"), n_steps=256, batch_size=64, n_epochs=2, seed=0,
               policy_kwargs=dict(hidden_sizes=[16], spike_penalty=spike_penalty), **kwargs)


def _grads(policy, loss):
    policy.optimizer.zero_grad()
    loss.backward()
    return {name: p.grad.clone() for name, p in policy.named_parameters() if p.grad is not None}


def test_add_to_loss_adds_the_terms_gradient_and_leaves_the_value():
    x = th.tensor([1.0, 2.0], requires_grad=True)
    w = th.tensor(3.0, requires_grad=True)
    carried = add_to_loss(x * 2.0, w ** 2)
    assert th.equal(carried, x * 2.0)
    carried.sum().backward()
    assert th.equal(x.grad, th.tensor([2.0, 2.0])) and w.grad.item() == pytest.approx(6.0)   # d(w^2)/dw
    with pytest.raises(ValueError, match="term must be a scalar tensor"):
        add_to_loss(x, x)


def test_the_penalty_gradient_is_lambda_times_the_spike_rate_gradient():
    """The same weights, the same batch: grad(loss) with lambda = grad(loss) without + lambda grad(rate)."""
    lam = 0.7
    with_penalty, without = _model(lam), _model(0.0)
    without.policy.load_state_dict(with_penalty.policy.state_dict())
    obs = th.as_tensor(np.random.default_rng(0).normal(size=(32, 3)), dtype=th.float32)
    actions = th.zeros(32, 1)
    loss = lambda policy: sum(t.sum() for t in policy.evaluate_actions(obs, actions)[:2])  # noqa: E731
    penalised, plain = _grads(with_penalty.policy, loss(with_penalty.policy)), _grads(without.policy, loss(without.policy))
    spikes = without.policy.mlp_extractor.actor(obs)            # (T, B, N1): the one LIF layer's spikes
    rate_grad = _grads(without.policy, spikes.mean())
    name = "mlp_extractor.actor.layers.0.fc.weight"
    assert th.allclose(penalised[name], plain[name] + lam * rate_grad[name], atol=1e-6)
    assert not th.allclose(penalised[name], plain[name])
    assert th.equal(penalised["action_net.fc.weight"], plain["action_net.fc.weight"])   # no spikes after it
    assert with_penalty.policy.pop_penalized_rate() == pytest.approx(float(spikes.mean().detach()))
    assert with_penalty.policy.pop_penalized_rate() is None and without.policy.pop_penalized_rate() is None


def test_a_strong_penalty_lowers_the_firing_rate_under_ppo():
    """Without the value loss (whose unnormalised Pendulum returns would drown it), lambda = 1 lowers
    the spike rate on the rollout's observations against the same run without the penalty."""
    rates = {}
    for lam in (0.0, 1.0):
        model = _model(lam, vf_coef=0.0)
        model.learn(2048)
        obs = th.as_tensor(model.rollout_buffer.observations.reshape(-1, 3))
        with th.no_grad():
            rates[lam] = float(model.policy.mlp_extractor.actor(obs).mean())
    assert rates[1.0] < rates[0.0] - 0.01


def test_spike_penalty_is_saved_with_the_model_and_bad_values_are_refused(tmp_path):
    model = _model(0.25)
    model.save(tmp_path / "m.zip")
    assert PPO.load(tmp_path / "m.zip").policy.spike_penalty == 0.25
    for bad in (-1.0, float("nan"), "0.1", True):
        with pytest.raises(ValueError, match="spike_penalty must be a finite number >= 0"):
            _model(bad)
