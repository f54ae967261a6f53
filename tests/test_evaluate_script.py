"""examples/evaluate.py end to end on a small saved model: success CSV, energy table, figure, video."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import mujoco
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

import sb3_snn  # noqa: F401
from sb3_snn.provenance import machine
from spacearm_lab import evaluate

ROOT = Path(__file__).resolve().parents[1]


def _exit_of(argv: list, capsys) -> tuple[int, str]:
    """``evaluate.py argv`` run in this process: its exit status and stderr."""
    try:
        code = evaluate.main([str(a) for a in argv])
    except SystemExit as exit_:
        code = exit_.code
    return code, capsys.readouterr().err


@pytest.mark.slow   # 90 s on 2 cores: it renders the figure and the gif
def test_evaluate_writes_every_output(tmp_path):
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("SpaceArmGrasp-v1", obs_mode="unimodal")]))
    model = PPO("SNNPolicy", venv, n_steps=64, batch_size=32, policy_kwargs={"hidden_sizes": [32]}, seed=0,
                device="cpu")
    model.save(tmp_path / "final_model")
    venv.save(str(tmp_path / "final_vecnormalize.pkl"))
    out = tmp_path / "eval"
    result = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "evaluate.py"), str(tmp_path / "final_model.zip"),
         "--trials", "2", "--n-envs", "2", "--out", str(out), "--figure-episodes", "1",
         "--video-episodes", "1", "--video-size", "64", "--energy-episodes", "1", "--condition", "velcro",
         "--hold-feature", "geometry/gap=0.05"],
        capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    assert "unimodal, condition velcro, 2 trials x 2 envs, geometry/gap held at 0.05" in result.stdout
    with open(out / "success.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["trial"] for r in rows] == ["1", "2"] and all(r["episodes"] == "2" for r in rows)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["episodes"] == 4 and 0.0 <= summary["lifted_rate"] <= 1.0
    assert summary["condition"] == "velcro" and summary["held_features"] == {"geometry/gap": 0.05}
    assert not summary["held_out"]
    assert 0.0 < summary["max_peak_contact_speed"] <= 0.375 and summary["median_peak_pad_force"] >= 0.0
    assert summary["energy/executed_nJ"] > 0 and summary["energy/benchmark_episodes"] == 1
    assert summary["versions"]["mujoco"] == mujoco.__version__ and "torch" in summary["versions"]
    assert summary["machine"] == machine()
    assert "| N0 |" in (out / "energy.md").read_text() and "| 39 |" in (out / "energy.md").read_text()
    assert (out / "trajectory.png").stat().st_size > 10_000
    assert (out / "episode.gif").read_bytes()[:6] in (b"GIF89a", b"GIF87a")


def test_evaluate_rejects_a_missing_model(tmp_path):
    result = subprocess.run([sys.executable, str(ROOT / "examples" / "evaluate.py"), str(tmp_path / "nope.zip")],
                            capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert result.returncode == 2 and "no such file" in result.stderr


def test_evaluate_in_several_conditions_writes_each_and_their_table(tmp_path):
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("SpaceArmGrasp-v1")]))
    model = PPO("SNNPolicy", venv, n_steps=64, batch_size=32, policy_kwargs={"hidden_sizes": [16]}, seed=0,
                device="cpu")
    model.save(tmp_path / "final_model")
    venv.save(str(tmp_path / "final_vecnormalize.pkl"))
    args = evaluate.parse_args([str(tmp_path / "final_model.zip"), "--condition", "velcro,heavier", "--trials", "1",
                                "--n-envs", "2", "--figure-episodes", "0", "--video-episodes", "0",
                                "--energy-episodes", "0"])
    assert args.out == tmp_path / "eval_velcro+heavier"
    assert evaluate.evaluate(args) == 0
    table = (args.out / "conditions.md").read_text().splitlines()
    assert [row.split("|")[1].strip() for row in table[2:]] == ["velcro", "heavier"]
    assert [row.split("|")[2].strip() for row in table[2:]] == ["no", "yes"]
    for name in ("velcro", "heavier"):
        assert json.loads((args.out / name / "summary.json").read_text())["episodes"] == 2


def test_stochastic_actions_are_sampled_reproducibly_and_leave_the_callers_random_state(tmp_path):
    """--stochastic samples the policy's actions (the training-time behaviour) from each trial's own
    seed: the same command gives the same episodes, the mean's episodes differ, and the caller's torch
    random state is left as it was."""
    import torch as th

    venv = VecNormalize(DummyVecEnv([lambda: gym.make("SpaceArmGrasp-v1", obs_mode="unimodal")]))
    model = PPO("ANNPolicy", venv, n_steps=64, batch_size=32, policy_kwargs={"hidden_sizes": [16]}, seed=0,
                device="cpu")
    model.save(tmp_path / "final_model")
    venv.save(str(tmp_path / "final_vecnormalize.pkl"))
    common = [str(tmp_path / "final_model.zip"), "--trials", "2", "--n-envs", "1", "--figure-episodes", "0",
              "--video-episodes", "0", "--energy-episodes", "0", "--quiet"]
    returns = {}
    for name, extra in (("sampled", ["--stochastic"]), ("again", ["--stochastic"]), ("mean", [])):
        before = th.get_rng_state()
        assert evaluate.main([*common, *extra, "--out", str(tmp_path / name)]) == 0
        assert th.equal(th.get_rng_state(), before)
        summary = json.loads((tmp_path / name / "summary.json").read_text())
        assert summary["actions"] == ("stochastic" if extra else "deterministic")
        with open(tmp_path / name / "success.csv") as f:
            returns[name] = [float(r["mean_return"]) for r in csv.DictReader(f)]
    assert returns["sampled"] == returns["again"] and returns["sampled"] != returns["mean"]


def test_evaluate_rejects_an_unknown_condition(tmp_path, capsys):
    model = tmp_path / "m.zip"
    model.write_bytes(b"")
    code, stderr = _exit_of([model, "--condition", "glued"], capsys)
    assert code == 2 and "--condition must be one of ['default', 'velcro'" in stderr


def test_evaluate_rejects_a_held_feature_it_cannot_read_or_the_model_does_not_observe(tmp_path, capsys):
    model = tmp_path / "m.zip"
    model.write_bytes(b"")
    code, stderr = _exit_of([model, "--hold-feature", "semantic/attached"], capsys)
    assert code == 2 and "--hold-feature: a held feature is NAME=VALUE" in stderr
    with pytest.raises(ValueError, match=r"one or more of \['geometry/mid_rel_obj_0'.*got \['semantic/attached'\]"):
        evaluate.make_env("unimodal", {"semantic/attached": 0.0})      # geometry only: no semantic entries


def test_evaluate_given_a_run_folder_names_the_file_it_expected(tmp_path, capsys):
    (tmp_path / "final_model.zip").write_bytes(b"")
    code, stderr = _exit_of([tmp_path], capsys)
    assert code == 2
    assert f"{tmp_path} is a folder; give the model file in it, e.g. {tmp_path / 'final_model.zip'}" in stderr


def test_evaluate_writes_beside_the_model_by_default(tmp_path):
    """Without --out the evaluation lands in eval_<condition>/ next to the model: two evaluations of
    two models (or conditions) never overwrite each other."""

    (tmp_path / "final_model.zip").write_bytes(b"")
    args = evaluate.parse_args([str(tmp_path / "final_model.zip"), "--condition", "velcro,floating"])
    assert args.out == tmp_path / "eval_velcro+floating"
