"""The engine on MuJoCo Warp (CPU) against the C engine: the same worlds, to float32 tolerance.

Runs where the optional ``gpu`` extra (mujoco-warp) is installed; Warp compiles its kernels on first
use (about a minute, cached in ``~/.cache/warp`` or ``WARP_CACHE_PATH``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

pytest.importorskip("mujoco_warp")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from warp_parity import WORLDS, engines, scripted_grasp  # noqa: E402  (benchmarks/warp_parity.py: the scenario)

from gym_spacearm.env import MODEL_PATH  # noqa: E402
from gym_spacearm.warp_backend import WarpBackend  # noqa: E402


def test_free_motion_matches_the_c_engine_for_every_kind_and_variant():
    c, w = engines()
    np.testing.assert_allclose(w.object_mass, c.object_mass, rtol=1e-6)
    actions = np.random.default_rng(0).uniform(-1, 1, (30, len(WORLDS), 7))
    for a in actions:
        rc, rw = c.step(a), w.step(a)
        for key in ("p_obj", "p_mid", "p_lf", "p_rf"):
            np.testing.assert_allclose(w.frame[key], c.frame[key], atol=1e-4, err_msg=key)
        np.testing.assert_allclose(w.frame["obj_linvel"], c.frame["obj_linvel"], atol=1e-4)
        np.testing.assert_allclose(rw.reward, rc.reward, atol=1e-4)
        assert np.array_equal(rw.flags, rc.flags) and not rw.diverged.any()


@pytest.mark.slow   # a whole scripted episode on Warp's CPU device: 38 s on 2 cores
def test_the_scripted_grasp_and_lift_matches_the_c_engine():
    """Contact: the expert's grasp and lift (actions from the C engine's frames, applied to both).
    Up to the first touch the states agree to 1e-4 m; through the squeeze, float32 and float64
    contact solutions part by millimetres and a threshold flag can flicker for a step, so what
    must agree is that every world lifts in both, at nearly the same step, with the same pad forces
    once the hold is static."""
    figures = scripted_grasp()
    assert not figures["touched_before_free_steps"] and figures["free_position_m"] <= 1e-4
    assert (figures["lifted_at_c"] >= 0).all() and (figures["lifted_at_warp"] >= 0).all()   # every world lifted
    assert np.abs(figures["lifted_at_c"] - figures["lifted_at_warp"]).max() <= 5             # steps
    assert figures["flag_agreement"] >= 0.98
    assert figures["held_at_end"] and figures["hold_force_relative"] <= 1e-3


def test_the_vector_env_runs_on_warp():
    """SpaceArmGraspVectorEnv(backend="warp"): the same API, observations close to the C engine's."""
    import gymnasium as gym

    from gym_spacearm.vector import SpaceArmGraspVectorEnv

    envs = {b: gym.make_vec("SpaceArmGrasp-v1", num_envs=2, backend=b, variant="drifting") for b in ("batch", "warp")}
    obs = {b: e.reset(seed=3)[0] for b, e in envs.items()}
    actions = np.random.default_rng(0).uniform(-1, 1, (10, 2, 7)).astype(np.float32)
    for a in actions:
        obs = {b: e.step(a)[0] for b, e in envs.items()}
    assert isinstance(envs["warp"], SpaceArmGraspVectorEnv) and envs["warp"].observation_space.contains(obs["warp"])
    np.testing.assert_allclose(obs["warp"][:, :9], obs["batch"][:, :9], atol=1e-4)     # the relative positions
    with pytest.raises(NotImplementedError, match="world_data needs backend='batch'"):
        envs["warp"].world_data(0)


def test_torch_arrays_run_the_engine_like_the_numpy_views():
    """arrays="torch" (wp.to_torch tensors, here on Warp's CPU device): the engine's step agrees with
    the numpy-view engine on the same Warp physics to float32 rounding, over free motion of every
    kind and variant."""
    import torch

    _, w = engines()
    _, wt = engines(warp_arrays="torch")
    assert wt.xp.name == "torch" and torch.is_tensor(wt.observations["geometry"])
    actions = np.random.default_rng(0).uniform(-1, 1, (20, len(WORLDS), 7))
    for a in actions:
        rw, rt = w.step(a), wt.step(torch.as_tensor(a, dtype=torch.float32))
        for key in ("p_obj", "p_mid", "obj_linvel"):
            np.testing.assert_allclose(wt.frame[key].numpy(), w.frame[key], atol=2e-5, err_msg=key)
        for m in ("geometry", "tactile"):
            np.testing.assert_allclose(wt.observations[m].numpy(), w.observations[m], atol=2e-5, err_msg=m)
        np.testing.assert_allclose(rt.reward.numpy(), rw.reward, atol=2e-5)
        assert np.array_equal(rt.flags.numpy(), rw.flags)


def test_the_tensor_env_runs_on_warp():
    """gymnasium.make_vec(..., backend="warp", device="cpu"): torch tensors out, close to the numpy Warp env."""
    import gymnasium as gym
    import torch

    tensor_env = gym.make_vec("SpaceArmGrasp-v1", num_envs=2, backend="warp", device="cpu", variant="drifting")
    numpy_env = gym.make_vec("SpaceArmGrasp-v1", num_envs=2, backend="warp", variant="drifting")
    obs_t, obs_n = tensor_env.reset(seed=3)[0], numpy_env.reset(seed=3)[0]
    for a in np.random.default_rng(0).uniform(-1, 1, (10, 2, 7)).astype(np.float32):
        obs_t, reward_t, *_ = tensor_env.step(torch.as_tensor(a))
        obs_n, reward_n, *_ = numpy_env.step(a)
    assert torch.is_tensor(obs_t) and obs_t.dtype == torch.float32 and obs_t.device.type == "cpu"
    np.testing.assert_allclose(obs_t.numpy(), obs_n, atol=2e-5)
    np.testing.assert_allclose(reward_t.numpy(), reward_n, atol=2e-5)


def test_bad_arguments_are_named():
    model = mujoco.MjModel.from_xml_path(str(MODEL_PATH))
    with pytest.raises(ValueError, match="device must be 'cpu' for arrays='numpy'"):
        WarpBackend(model, 2, device="cuda:0")
    with pytest.raises(ValueError, match=r"arrays must be one of \['numpy', 'torch'\]"):
        WarpBackend(model, 2, arrays="jax")
    with pytest.raises(ValueError, match="device must be a Warp device"):
        WarpBackend(model, 2, device="tpu", arrays="torch")
    with pytest.raises(ValueError, match="num_worlds must be an int >= 1"):
        WarpBackend(model, 0)
