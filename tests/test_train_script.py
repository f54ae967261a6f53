"""examples/train.py end to end, as a subprocess with a tiny budget: outputs, --resume, bad arguments."""

from __future__ import annotations

import csv
import dataclasses
import io
import itertools
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
import pytest
import torch as th
import yaml
from conftest import held_by_another_process

import gym_spacearm
from sb3_snn.provenance import machine
from spacearm_lab.recipe import HYPERPARAMS

ROOT = Path(__file__).resolve().parents[1]
TRAIN = ROOT / "examples" / "train.py"


def _tiny_hyperparams(tmp_path: Path) -> Path:
    config = yaml.safe_load(HYPERPARAMS.read_text())
    for block in ("snn", "ann"):
        config[block].update(n_steps=64, batch_size=64, n_epochs=1)
        config[block]["policy_kwargs"]["hidden_sizes"] = [32]
    config["curriculum"].update(window=2, min_steps=0)
    path = tmp_path / "tiny.yml"
    path.write_text(yaml.safe_dump(config))
    return path


def _train(*args: str, timeout: int = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(TRAIN), "--no-progress", *args], capture_output=True,
                          text=True, timeout=timeout, cwd=ROOT)


def _one_energy_figure_everywhere(tmp_path: Path, out: Path, summary: dict, stdout: str) -> None:
    """The model's energy per inference, each convention, is one figure: train.py's summary and closing
    line, evaluate.py's summary and the energy report measure it on the same benchmark states."""
    from spacearm_lab import energy_report, evaluate

    model, stats = out / "final_model.zip", out / "final_vecnormalize.pkl"
    assert evaluate.main([str(model), "--trials", "1", "--n-envs", "1", "--figure-episodes", "0", "--video-episodes",
                          "0", "--quiet", "--out", str(tmp_path / "eval")]) == 0
    evaluated = json.loads((tmp_path / "eval" / "summary.json").read_text())
    assert energy_report.main([f"snn={model}:{stats}", "--csv", str(tmp_path / "report.csv")]) == 0
    with open(tmp_path / "report.csv") as f:
        (reported,) = list(csv.DictReader(f))
    for key, column in (("energy/executed_nJ", "executed_fp32_nJ"), ("energy/executed_int8_nJ", "executed_int8_nJ"),
                        ("energy/paper_nJ", "paper_nJ")):
        assert summary[key] == evaluated[key] == pytest.approx(float(reported[column]), rel=1e-9), key
    assert summary["energy/saving"] == evaluated["energy/saving"]
    assert f"SNN {summary['energy/executed_nJ']:.1f} nJ" in stdout


def test_train_then_resume(tmp_path):
    out, hp = tmp_path / "run", _tiny_hyperparams(tmp_path)
    common = ["--out", str(out), "--hyperparams", str(hp), "--n-envs", "2", "--checkpoint-every", "128",
              "--eval-episodes", "2", "--demo-episodes", "0"]
    first = _train("--total-timesteps", "256", *common)
    assert first.returncode == 0, first.stderr
    assert "success over 2 episodes" in first.stdout
    assert "energy per inference (2 scripted episodes' states): SNN" in first.stdout
    # the closing lines say what the numbers mean and what comes next
    assert "(target 80%: " in first.stdout and "than an ANN of its size" in first.stdout
    assert f"python examples/evaluate.py {out / 'final_model.zip'}" in first.stdout and "tensorboard --logdir" in first.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["env_steps"] == 256 and "energy/saving" in summary and "lifted_rate" in summary
    _one_energy_figure_everywhere(tmp_path, out, summary, first.stdout)
    # the software that made it, recorded beside its numbers
    assert summary["versions"]["mujoco"] == mujoco.__version__
    assert summary["versions"]["gym_spacearm"] == gym_spacearm.__version__
    assert summary["machine"] == machine()           # and the machine: another CPU is another sample
    assert (out / "final_model.zip").is_file() and (out / "final_vecnormalize.pkl").is_file()
    assert sorted(p.name for p in (out / "checkpoints").iterdir()) == [
        "model_128_steps.json", "model_128_steps.zip", "model_256_steps.json", "model_256_steps.zip",
        "model_vecnormalize_128_steps.pkl", "model_vecnormalize_256_steps.pkl"]
    assert list((out / "tb").rglob("events.out.tfevents.*"))

    second = _train("--total-timesteps", "512", "--resume", *common)
    assert second.returncode == 0, second.stderr
    assert "resuming from model_256_steps.zip at 256 steps" in second.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["env_steps"] == 512
    # The curriculum carried on: its history starts in the first run.
    from stable_baselines3 import PPO

    import sb3_snn  # noqa: F401

    model = PPO.load(out / "final_model.zip", device="cpu")
    assert model.curriculum_state["history"][0] == [0, 1]
    assert summary["final_stage"] == model.curriculum_state["stage"]


@pytest.mark.parametrize("args,message", [
    (["--policy", "rnn"], "--policy must be one of ['snn', 'ann']"),
    (["--obs-mode", "pixels"], "--obs-mode must be one of ['multimodal', 'unimodal']"),
    (["--total-timesteps", "0"], "--total-timesteps must be >= 1"),
    (["--n-envs", "two"], "invalid int value"),
    (["--vec-env", "threads"], "--vec-env must be one of ['batched', 'dummy', 'subproc']"),
    (["--variant", "velcro,glued"], "--variant must be one of ['velcro', 'floating', 'drifting']"),
    (["--demo-weight", "-1"], "--demo-weight must be >= 0"),
    (["--demo-half-life", "0"], "--demo-half-life must be >= 1"),
    (["--physics-threads", "-1"], "--physics-threads must be >= 0"),
])
def test_bad_arguments_exit_non_zero_with_a_message(args, message, capsys):
    from spacearm_lab import train

    with pytest.raises(SystemExit) as exit_:   # the command line, in this process: refused before any work
        train.main(["--no-progress", *args])
    assert exit_.value.code == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("physics_threads", [0, 1])
def test_physics_threads_reach_every_batched_env_of_a_run(physics_threads, monkeypatch):
    from spacearm_lab import recipe, train

    made = []

    class Recorded(recipe.SpaceArmGraspVectorEnv):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            made.append(self.num_threads)

    monkeypatch.setattr(recipe, "SpaceArmGraspVectorEnv", Recorded)
    args = train.TrainArgs(n_envs=2, physics_threads=physics_threads)
    train.make_venv(args, stage=1, seed=0).close()        # training's, and each evaluation's
    recipe.collect_demonstrations(train.run_env_kwargs(args, 1), 2, 1, 0.98, 0,
                                  num_threads=train.physics_threads(args))
    assert made == [physics_threads or os.cpu_count()] * 2


@pytest.mark.parametrize("vec_env", ["dummy", pytest.param("subproc", marks=pytest.mark.slow)])
def test_train_with_single_envs_per_process_or_subprocess(tmp_path, vec_env):
    out = tmp_path / vec_env
    result = _train("--vec-env", vec_env, "--n-envs", "2", "--total-timesteps", "128", "--eval-episodes", "1",
                    "--demo-episodes", "0", "--hyperparams", str(_tiny_hyperparams(tmp_path)), "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert json.loads((out / "summary.json").read_text())["env_steps"] == 128


def test_resume_without_checkpoint(tmp_path):
    result = _train("--resume", "--out", str(tmp_path / "empty"), timeout=60)
    assert result.returncode == 2 and "no checkpoint" in result.stderr


@pytest.mark.parametrize("command", ["sb3-snn-export"])
def test_console_entry_points(command):
    result = subprocess.run([str(Path(sys.executable).parent / command), "--help"], capture_output=True,
                            text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("usage: " + command)


def test_warm_start_from_the_scripted_expert(tmp_path):
    out = tmp_path / "warm"
    result = _train("--total-timesteps", "128", "--n-envs", "2", "--demo-episodes", "2", "--demo-epochs", "2",
                    "--eval-episodes", "1", "--hyperparams", str(_tiny_hyperparams(tmp_path)), "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert "demonstrations: 2 expert episodes (2 lifted" in result.stdout
    assert "warm start: 2 epochs" in result.stdout


def test_behaviour_cloning_fits_the_expert():
    """The warm start's actor moves towards the expert's actions, its critic towards the returns."""
    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    import sb3_snn  # noqa: F401
    from gym_spacearm.scripted import ScriptedGraspPolicy
    from sb3_snn import demonstrations

    demos = demonstrations.collect(lambda: gym.make("SpaceArmGrasp-v1", variant="velcro"), ScriptedGraspPolicy, 2, 2, 0.98,
                                   seed=0)
    assert demos.episodes == 2 and len(demos.obs) == len(demos.actions) == len(demos.returns) == 800
    assert np.isfinite(demos.obs).all() and np.abs(demos.actions).max() <= 1.0
    model = PPO("SNNPolicy", DummyVecEnv([lambda: gym.make("SpaceArmGrasp-v1")]), policy_kwargs={"hidden_sizes": [32]},
                seed=0, device="cpu")
    before = demonstrations.pretrain(model.policy, demos, epochs=1, lr=0.0)
    after = demonstrations.pretrain(model.policy, demos, epochs=20)
    assert after["actor_mse"] < 0.5 * before["actor_mse"]
    assert after["critic_mse"] < before["critic_mse"]


def test_demonstration_regularizer_pulls_the_actor_to_the_expert_with_a_halving_weight():
    """After each PPO update the regulariser's behaviour-cloning steps lower the actor's error on the
    expert's actions; its weight halves every ``half_life`` env steps; bad settings are refused."""
    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    import sb3_snn  # noqa: F401
    from gym_spacearm.scripted import ScriptedGraspPolicy
    from sb3_snn import demonstrations

    demos = demonstrations.collect(lambda: gym.make("SpaceArmGrasp-v1", variant="drifting"), ScriptedGraspPolicy, 2, 2, 0.98,
                                   seed=1)
    assert demos.raw_obs.shape == demos.obs.shape
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("SpaceArmGrasp-v1")]))
    venv.obs_rms = demos.stats.obs_rms.copy()
    model = PPO("SNNPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, learning_rate=0.0,
                policy_kwargs={"hidden_sizes": [32]}, seed=0, device="cpu")
    obs, actions = th.as_tensor(demos.obs), th.as_tensor(demos.actions)
    with th.no_grad():
        before = demonstrations.behaviour_cloning_loss(model.policy, obs, actions).item()
    regularizer = demonstrations.DemonstrationRegularizer(demos, weight=1.0, half_life=128, batches=20, lr=1e-3)
    model.learn(256, callback=regularizer)
    with th.no_grad():
        after = demonstrations.behaviour_cloning_loss(model.policy, obs, actions).item()
    assert after < 0.7 * before
    assert regularizer.current_weight() == pytest.approx(0.5 ** (model.num_timesteps / 128))
    with pytest.raises(ValueError, match="half_life must be > 0"):
        demonstrations.DemonstrationRegularizer(demos, half_life=0)


def _tiny_run(tmp_path: Path, out: Path, *extra: str, steps: int = 128, timeout: int = 300):
    return _train("--total-timesteps", str(steps), "--n-envs", "2", "--checkpoint-every", "64", "--eval-episodes", "1",
                  "--demo-episodes", "0", "--hyperparams", str(_tiny_hyperparams(tmp_path)), "--out", str(out),
                  *extra, timeout=timeout)


@pytest.mark.slow   # three tiny runs
def test_a_second_run_into_a_used_folder_is_refused_unless_overwrite(tmp_path):
    out = tmp_path / "run"
    assert _tiny_run(tmp_path, out).returncode == 0
    first_id = json.loads((out / "run.json").read_text())["run_id"]
    again = _tiny_run(tmp_path, out)
    assert again.returncode == 2 and "already holds a run" in again.stderr and "--overwrite" in again.stderr
    replaced = _tiny_run(tmp_path, out, "--overwrite")
    assert replaced.returncode == 0, replaced.stderr
    assert json.loads((out / "run.json").read_text())["run_id"] != first_id


@pytest.mark.slow   # a minute on 2 cores: four tiny runs
def test_resume_refuses_other_arguments_and_other_runs_checkpoints(tmp_path):
    out, other = tmp_path / "run", tmp_path / "other"
    assert _tiny_run(tmp_path, out).returncode == 0
    for flags, words in ((["--policy", "ann"], "policy: 'snn' -> 'ann'"),
                         (["--obs-mode", "unimodal"], "obs_mode: 'multimodal' -> 'unimodal'")):
        result = _tiny_run(tmp_path, out, "--resume", *flags, steps=256)
        assert result.returncode == 2 and words in result.stderr, result.stderr
    # another run's newer checkpoint dropped into this run's folder is refused, not resumed
    assert _tiny_run(tmp_path, other, steps=256).returncode == 0
    for name in ("model_256_steps.zip", "model_vecnormalize_256_steps.pkl", "model_256_steps.json"):
        (out / "checkpoints" / name).write_bytes((other / "checkpoints" / name).read_bytes())
    result = _tiny_run(tmp_path, out, "--resume", steps=384)
    assert result.returncode == 2 and "belongs to run" in result.stderr


@pytest.mark.slow  # two short trainings, ~35 s; test_train_then_resume keeps a resume in the default run
def test_resume_skips_a_partial_checkpoint(tmp_path):
    """A kill during a save leaves files without a manifest (or a temporary file): resume takes
    the newest complete checkpoint."""
    out = tmp_path / "run"
    assert _tiny_run(tmp_path, out).returncode == 0
    ckpt = out / "checkpoints"
    (ckpt / "model_192_steps.zip").write_bytes((ckpt / "model_128_steps.zip").read_bytes())
    (ckpt / "model_vecnormalize_192_steps.pkl").write_bytes(b"")
    (ckpt / ".model_256_steps.zip.x.tmp").write_bytes(b"partial")
    result = _tiny_run(tmp_path, out, "--resume", steps=256)
    assert result.returncode == 0, result.stderr
    assert "resuming from model_128_steps.zip at 128 steps" in result.stdout


def _tensorboard_steps(out: Path, tag: str = "time/fps") -> list[int]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    (run,) = (out / "tb").iterdir()
    events = EventAccumulator(str(run), size_guidance={"scalars": 0})
    events.Reload()
    return [e.step for e in events.Scalars(tag)]


@pytest.mark.slow
def test_training_survives_twenty_kills_without_losing_or_repeating_steps(tmp_path):
    """Fault injection: a run is killed (SIGINT or SIGKILL, at a random moment) 20 times and resumed
    each time. Each resume starts from the newest complete checkpoint; a SIGINT loses no trained step
    (its checkpoint is at its last update); complete checkpoints sit at rollout boundaries (the steps
    they count were trained on), never more than one rollout apart here (what a SIGKILL can cost);
    the curriculum stage and the normalisation statistics only move forward across resumes;
    TensorBoard holds each step once; the final model loads."""
    import random
    import re
    import signal
    import time as _time

    from stable_baselines3 import PPO

    from sb3_snn import checkpoints

    rng = random.Random(0)
    out, interval = tmp_path / "run", 64
    rollout = 64 * 2   # the tiny hyperparameters' n_steps x --n-envs: checkpoints are due every rollout
    base = [sys.executable, str(TRAIN), "--no-progress", "--total-timesteps", "1000000", "--n-envs", "2",
            "--checkpoint-every", str(interval), "--demo-episodes", "0", "--hyperparams", str(_tiny_hyperparams(tmp_path)),
            "--out", str(out)]
    signals = []
    for _ in range(20):
        before = checkpoints.complete(out / "checkpoints")
        proc = subprocess.Popen(base + (["--resume"] if before else []), stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, cwd=ROOT)
        _time.sleep(rng.uniform(8.0, 14.0))
        sig = rng.choice([signal.SIGINT, signal.SIGKILL])
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=180)
        signals.append(sig.name)
        if before:   # resumed from the newest checkpoint, or stopped in its start-up before it trained a step
            resumed = f"resuming from {before[-1].model.name} at {before[-1].steps} steps" in stdout
            assert resumed or checkpoints.complete(out / "checkpoints")[-1].steps == before[-1].steps, stdout + stderr
        saved = re.search(r"a checkpoint at (\d+) steps", stdout)
        if sig == signal.SIGINT and saved:   # interrupted in PPO: saved under its last update's steps
            assert checkpoints.complete(out / "checkpoints")[-1].steps == int(saved.group(1))   # nothing lost
            assert "--resume" in stdout.split("continue with:")[1]
        elif sig == signal.SIGINT and proc.returncode == 130:   # interrupted in its start-up: nothing to save
            assert "interrupted; kept in" in stderr and "--resume" in stderr.split("continue with:")[1], stderr
        else:
            assert proc.returncode in (-signal.SIGKILL, -signal.SIGINT, 1), (proc.returncode, stderr)
    final = checkpoints.complete(out / "checkpoints")
    assert len(final) > 20 and {"SIGINT", "SIGKILL"} <= set(signals)
    gaps = [b.steps - a.steps for a, b in itertools.pairwise(final)]
    assert all(gap % rollout == 0 for gap in gaps) and max(gaps) <= max(interval, rollout), gaps
    model = PPO.load(final[-1].model, device="cpu")
    assert model.num_timesteps == final[-1].steps
    stages = [c.manifest["curriculum"]["stage"] for c in final]
    assert stages == sorted(stages) and model.curriculum_state["stage"] == stages[-1]
    counts = [checkpoints.load_vec_normalize(c.vecnormalize, model.observation_space, model.action_space).obs_rms.count
              for c in final]
    assert counts == sorted(counts)
    steps = _tensorboard_steps(out)
    assert steps == sorted(set(steps)), "a step was logged twice"
    print(f"\nfault injection: {signals.count('SIGINT')} SIGINT and {signals.count('SIGKILL')} SIGKILL survived, "
          f"{len(final)} complete checkpoints up to {final[-1].steps} steps, largest gap {max(gaps)} steps "
          f"(interval {interval}), {len(steps)} TensorBoard points, none twice")


def test_demonstrations_from_one_batched_engine_are_the_dummy_vec_envs_bit_for_bit():
    """train.py collects its warm start in the batched engine (world i = env i seeded alike): the same
    observations, actions, returns and normalisation statistics as a DummyVecEnv of single envs."""
    import gymnasium as gym

    from gym_spacearm.scripted import ScriptedGraspPolicy
    from gym_spacearm.vector import SpaceArmGraspVectorEnv
    from sb3_snn import demonstrations
    from sb3_snn.vec_env import VectorEnvAdapter

    kwargs = dict(stage=1, variant=("drifting",))
    single = demonstrations.collect(lambda: gym.make("SpaceArmGrasp-v1", **kwargs), ScriptedGraspPolicy, 3, 4, 0.98,
                                    seed=7, success_key="lifted")
    worlds = SpaceArmGraspVectorEnv(3, **kwargs)
    batched = demonstrations.collect(None, ScriptedGraspPolicy, 3, 4, 0.98, seed=7, success_key="lifted",
                                     vec_env=VectorEnvAdapter(worlds), targets=worlds.worlds)
    for name in ("obs", "raw_obs", "actions", "returns"):
        assert np.array_equal(getattr(single, name), getattr(batched, name)), name
    assert (single.episodes, single.successes) == (batched.episodes, batched.successes)
    assert np.array_equal(single.stats.obs_rms.var, batched.stats.obs_rms.var)
    with pytest.raises(ValueError, match="vec_env needs n_envs"):
        demonstrations.collect(None, ScriptedGraspPolicy, 3, 1, 0.98, seed=0, vec_env=VectorEnvAdapter(worlds))


def test_a_run_interrupted_in_its_final_evaluation_is_finished_not_retrained(tmp_path):
    """Killed after training, before summary.json: --resume evaluates the final model (not an older
    checkpoint, not trained again) and writes a complete, true summary."""
    out = tmp_path / "run"
    assert _tiny_run(tmp_path, out, steps=256).returncode == 0
    first = json.loads((out / "summary.json").read_text())
    (out / "summary.json").unlink()                 # as if killed during the final evaluation
    model_before = (out / "final_model.zip").read_bytes()
    started = time.perf_counter()
    resumed = _tiny_run(tmp_path, out, "--resume", steps=256)
    resumed_wall = time.perf_counter() - started
    assert resumed.returncode == 0, resumed.stderr
    assert "resuming from model_256_steps.zip at 256 steps" in resumed.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["env_steps"] == 256 and summary["final_stage"] == first["final_stage"]
    trained_wall = json.loads((out / "checkpoints" / "model_256_steps.json").read_text())["wall_s"]
    assert trained_wall > 0   # the training time the checkpoint recorded is carried, not restarted from 0
    assert trained_wall - 0.05 <= summary["wall_s"] <= trained_wall + 0.05 + resumed_wall   # rounded to 0.1 s
    assert {k for k in first if k.startswith(("energy/", "snn/"))} == {k for k in summary if k.startswith(("energy/", "snn/"))}
    from stable_baselines3 import PPO

    import sb3_snn  # noqa: F401

    before = PPO.load(io.BytesIO(model_before), device="cpu").policy.state_dict()
    after = PPO.load(out / "final_model.zip", device="cpu").policy.state_dict()
    assert all(th.equal(before[k], after[k]) for k in before)


def test_a_second_training_into_a_folder_in_use_is_refused_naming_the_holder(tmp_path):
    out = tmp_path / "run"
    with held_by_another_process(out) as holder:
        result = _tiny_run(tmp_path, out)
        assert result.returncode == 2
        assert f"is in use by another training (pid {holder.pid} on host " in result.stderr, result.stderr
    assert _tiny_run(tmp_path, out).returncode == 0     # the dead holder's lock is taken over


@pytest.mark.slow  # two short trainings, ~35 s; test_train_then_resume keeps a resume in the default run
def test_a_resume_before_the_first_checkpoint_starts_the_run_again(tmp_path):
    out = tmp_path / "run"
    assert _tiny_run(tmp_path, out).returncode == 0
    run_id = json.loads((out / "run.json").read_text())["run_id"]
    shutil.rmtree(out / "checkpoints")              # as if stopped before the first checkpoint
    (out / "final_model.zip").unlink()
    (out / ".summary.json.x.tmp").write_bytes(b"")   # a killed write's leftover
    result = _tiny_run(tmp_path, out, "--resume")
    assert result.returncode == 0, result.stderr
    assert "no checkpoint yet" in result.stdout and "starts again from step 0" in result.stdout
    assert json.loads((out / "run.json").read_text())["run_id"] == run_id
    assert json.loads((out / "summary.json").read_text())["env_steps"] == 128
    assert not list(out.glob(".*.tmp"))


def test_the_demonstrations_are_kept_with_the_run_and_not_collected_again(tmp_path):
    out = tmp_path / "run"
    common = ["--demo-episodes", "2", "--demo-epochs", "1"]
    first = _train("--total-timesteps", "128", "--n-envs", "2", "--checkpoint-every", "64", "--eval-episodes", "1",
                   "--hyperparams", str(_tiny_hyperparams(tmp_path)), "--out", str(out), *common)
    assert first.returncode == 0, first.stderr
    assert "demonstrations: 2 expert episodes" in first.stdout and (out / "demonstrations.npz").is_file()
    resumed = _train("--total-timesteps", "256", "--n-envs", "2", "--checkpoint-every", "64", "--eval-episodes", "1",
                     "--hyperparams", str(_tiny_hyperparams(tmp_path)), "--out", str(out), "--resume", *common)
    assert resumed.returncode == 0, resumed.stderr
    assert "demonstrations:" not in resumed.stdout and "resuming from model_128_steps.zip" in resumed.stdout
    # A run folder kept without its copy (as results/tuning keeps its trials): the same episodes again
    kept = (out / "demonstrations.npz").read_bytes()
    (out / "demonstrations.npz").unlink()
    again = _train("--total-timesteps", "384", "--n-envs", "2", "--checkpoint-every", "64", "--eval-episodes", "1",
                   "--hyperparams", str(_tiny_hyperparams(tmp_path)), "--out", str(out), "--resume", *common)
    assert again.returncode == 0, again.stderr
    assert "demonstrations.npz is missing: collecting the run's demonstrations again" in again.stdout
    assert "warm start" not in again.stdout and "resuming from model_256_steps.zip" in again.stdout
    with np.load(io.BytesIO(kept)) as before, np.load(out / "demonstrations.npz") as after:
        for key in ("raw_obs", "actions", "returns"):
            np.testing.assert_array_equal(after[key], before[key])


def test_the_learning_curve_figure_is_drawn_from_the_outcome_history(tmp_path):
    """(A tiny run finishes no 400-step episode, so its history is empty and no figure is written.)"""
    from spacearm_lab.train import plot_learning_curve

    history = [(step, {"approached": min(1.0, step / 4e4), "grasped": step / 8e4, "lifted": step / 1e5})
               for step in range(2048, 80_000, 2048)]
    plot_learning_curve(history, tmp_path / "learning_curve.png")
    assert (tmp_path / "learning_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "learning_curve.png").stat().st_size > 10_000


def test_evaluations_during_training_report_deterministic_rates_and_change_nothing_trained(tmp_path):
    """--periodic-eval-every: the same unseen episodes at each multiple of the interval, their rates
    logged and handed to the hook (the tuner prunes on them), and the trained model bit for bit the
    one trained without them."""
    from stable_baselines3 import PPO

    from spacearm_lab import train

    common = dict(n_envs=2, total_timesteps=384, checkpoint_every=128, eval_episodes=1, demo_episodes=2,
                  demo_epochs=1, hyperparams=_tiny_hyperparams(tmp_path), progress=False, quiet=True)
    reports = []
    watched = train.TrainArgs(out=tmp_path / "watched", periodic_eval_every=128, periodic_eval_episodes=2, **common)
    assert train.continue_or_start(watched, on_evaluation=lambda steps, rates: reports.append((steps, rates))) == 0
    assert [steps for steps, _ in reports] == [128, 256, 384]
    assert all(set(rates) == {"approached", "grasped", "lifted"} and all(0 <= v <= 1 for v in rates.values())
               for _, rates in reports)
    plain = train.TrainArgs(out=tmp_path / "plain", **common)
    assert train.continue_or_start(plain) == 0
    a = PPO.load(tmp_path / "watched" / "final_model.zip", device="cpu").policy.state_dict()
    b = PPO.load(tmp_path / "plain" / "final_model.zip", device="cpu").policy.state_dict()
    assert a.keys() == b.keys() and all(th.equal(a[k], b[k]) for k in a)
    assert train.argument_problems(dataclasses.replace(plain, periodic_eval_episodes=0)) == [
        "--periodic-eval-episodes must be >= 1, got 0"]
