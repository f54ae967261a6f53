"""benchmarks/bench_mujoco_tasks.py: a run trains, evaluates, and continues from its checkpoint."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
from conftest import load_script
from stable_baselines3 import PPO

import sb3_snn  # noqa: F401  (a committed model loads with the plugin imported)
from sb3_snn.provenance import machine

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "benchmarks" / "bench_mujoco_tasks.py"


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=600, cwd=ROOT)


@pytest.mark.slow   # a benchmark's own run: 36 s on 2 cores
def test_a_run_trains_evaluates_and_resumes_from_its_checkpoint(tmp_path):
    common = ["--tasks", "Hopper-v5", "--policies", "SNNPolicy", "--seeds", "0", "--checkpoint-every", "512",
              "--eval-episodes", "1", "--out", str(tmp_path)]
    first = _run(*common, "--total-timesteps", "1024")
    assert first.returncode == 0, first.stderr
    folder = tmp_path / "Hopper-v5" / "SNNPolicy_seed0"
    result = json.loads((folder / "result.json").read_text())
    assert result["env_steps"] == 1024 and result["kind"] == "snn" and 0.0 <= result["activity"] <= 1.0
    assert result["nJ_per_inference"] > 0 and len(result["returns"]) == 1
    assert 1 <= result["episode_lengths"][0] <= 1000 and np.isfinite(result["x_travelled_m"][0])
    assert result["versions"]["mujoco"] == mujoco.__version__    # the simulator that made it
    assert result["machine"] == machine()                          # and the machine
    assert "| Hopper-v5 | SNNPolicy | 1 |" in first.stdout
    assert "| Hopper-v5 | SNNPolicy | 1 |" in (tmp_path / "summary.md").read_text()   # the table, also as a file
    # A finished run is not trained again; an interrupted one (no result yet) continues from its checkpoint.
    again = _run(*common, "--total-timesteps", "1024")
    assert "resuming" not in again.stdout and json.loads((folder / "result.json").read_text()) == result
    (folder / "result.json").unlink()
    resumed = _run(*common, "--total-timesteps", "1536")
    assert resumed.returncode == 0, resumed.stderr
    assert "resuming at 1024 steps" in resumed.stdout
    assert json.loads((folder / "result.json").read_text())["env_steps"] == 1536
    # --reevaluate redoes a finished run's evaluation on its final checkpoint and trains nothing
    again = _run(*common, "--total-timesteps", "1536", "--reevaluate", "--eval-episodes", "2")
    assert again.returncode == 0, again.stderr
    reevaluated = json.loads((folder / "result.json").read_text())
    assert "evaluated again" in again.stdout and "resuming" not in again.stdout
    assert reevaluated["env_steps"] == 1536 and len(reevaluated["returns"]) == 2
    assert reevaluated["versions"] == result["versions"] and reevaluated["evaluated_with"]["mujoco"] == mujoco.__version__
    assert reevaluated["machine"] == result["machine"] and reevaluated["evaluated_on"] == machine()
    # --export: the final model with its statistics, loadable and evaluated as committed
    # (into a folder that holds a run exported before, from another session: it stays, and in the table)
    earlier = tmp_path / "export" / "Hopper-v5" / "MlpPolicy_seed0"
    earlier.mkdir(parents=True)
    (earlier / "result.json").write_text(json.dumps({**reevaluated, "policy": "MlpPolicy", "mean_return": 1000.0}))
    exported = _run("--out", str(tmp_path), "--export", str(tmp_path / "export"))
    assert exported.returncode == 0 and "exported 1 finished runs" in exported.stdout, exported.stderr
    copy = tmp_path / "export" / "Hopper-v5" / "SNNPolicy_seed0"
    assert json.loads((copy / "result.json").read_text()) == reevaluated
    table = (tmp_path / "export" / "summary.md").read_text()
    assert "| Hopper-v5 | SNNPolicy | 1 |" in table and "| Hopper-v5 | MlpPolicy | 1 | 1000.0 |" in table
    assert PPO.load(copy / "model.zip", device="cpu").num_timesteps == 1536
    assert (copy / "vecnormalize.pkl").stat().st_size > 0


def test_bad_arguments_are_named():
    result = _run("--tasks", "Walker2d-v5")
    assert result.returncode == 2 and "--tasks must be among ['HalfCheetah-v5', 'Hopper-v5']" in result.stderr
    result = _run("--policies", "CnnPolicy")
    assert result.returncode == 2 and "--policies must be among" in result.stderr


def test_a_run_held_by_another_process_is_skipped(tmp_path):
    """Several copies of the command share one --out: a run another process trains is left to it."""
    import fcntl

    folder = tmp_path / "Hopper-v5" / "MlpPolicy_seed0"
    folder.mkdir(parents=True)
    with open(folder / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        held = _run("--tasks", "Hopper-v5", "--policies", "MlpPolicy", "--seeds", "0", "--total-timesteps", "512",
                    "--eval-episodes", "1", "--out", str(tmp_path))
    assert held.returncode == 0, held.stderr
    assert "Hopper-v5 MlpPolicy seed 0: being trained by another process, skipped" in held.stdout
    assert not (folder / "result.json").exists() and not (folder / "checkpoints").exists()


def test_the_summary_compares_each_policy_with_mlppolicy(tmp_path):
    """Mean and population spread over seeds, the ratio to MlpPolicy's mean; MlpPolicy has no activity."""
    runs = {("Hopper-v5", "MlpPolicy", 0): 6000.0, ("Hopper-v5", "MlpPolicy", 1): 5000.0,
            ("Hopper-v5", "SNNPolicy", 0): 4950.0, ("Walker2d-v5", "SNNPolicy", 0): 3000.0}
    for (task, policy, seed), mean in runs.items():
        result = {"mean_return": mean, "episode_lengths": [1000, 500], "x_travelled_m": [300.0, 100.0]}
        if policy == "SNNPolicy":
            result.update(activity=0.25, nJ_per_inference=120.0)
        (tmp_path / task / f"{policy}_seed{seed}").mkdir(parents=True)
        (tmp_path / task / f"{policy}_seed{seed}" / "result.json").write_text(json.dumps(result))
    rows = load_script("bench_mujoco_tasks").summary(tmp_path).splitlines()[2:]
    assert rows == ["| Hopper-v5 | MlpPolicy | 2 | 6000.0, 5000.0 | 5500.0 | 500.0 | 1.00 | 750 | 200.0 | - | - |",
                    "| Hopper-v5 | SNNPolicy | 1 | 4950.0 | 4950.0 | 0.0 | 0.90 | 750 | 200.0 | 0.250 | 120.0 |",
                    "| Walker2d-v5 | SNNPolicy | 1 | 3000.0 | 3000.0 | 0.0 | - | 750 | 200.0 | 0.250 | 120.0 |"]


def test_every_policy_gets_the_zoos_network_separate_actor_and_critic():
    """The comparison is of the actor's neurons, not of architectures: the SNN and its twin have the
    Zoo's separate [256, 256] actor and critic, and the twin is MlpPolicy's network parameter for parameter."""
    import gymnasium as gym

    bench = load_script("bench_mujoco_tasks")
    env = gym.make("Hopper-v5")
    models = {p: PPO(p, env, policy_kwargs=bench.policy_kwargs(p, -2.0), device="cpu", seed=0) for p in bench.POLICIES}
    for name in ("SNNPolicy", "ANNPolicy"):
        assert models[name].policy.share_encoder is False
    assert models["SNNPolicy"].policy.critic == "ann"    # the spiking actor with a ReLU critic of the same sizes
    shapes = {name: sorted(tuple(p.shape) for p in m.policy.parameters()) for name, m in models.items()}
    assert shapes["ANNPolicy"] == shapes["MlpPolicy"] == shapes["SNNPolicy"]
    # the twin is MlpPolicy plus instruments: seeded alike, the same initial weights, the same actions
    twin, mlp = (list(models[name].policy.parameters()) for name in ("ANNPolicy", "MlpPolicy"))
    assert sorted(p.shape for p in twin) == sorted(p.shape for p in mlp)
    assert sorted(float(p.detach().sum()) for p in twin) == sorted(float(p.detach().sum()) for p in mlp)
    obs = np.random.default_rng(0).normal(size=(4, 11)).astype(np.float32)
    np.testing.assert_array_equal(models["ANNPolicy"].predict(obs, deterministic=True)[0],
                                  models["MlpPolicy"].predict(obs, deterministic=True)[0])
    assert bench.described(bench.policy_kwargs("MlpPolicy", -2.0))["activation_fn"] == "ReLU"
