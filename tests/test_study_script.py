"""examples/study.py end to end with a tiny budget: every run, every variant's evaluation, the CSV,
the statistics and the paper's figures; continuing a study redoes nothing."""

from __future__ import annotations

import csv
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml

from gym_spacearm.conditions import CONDITIONS
from sb3_snn import checkpoints
from sb3_snn.provenance import machine
from spacearm_lab import study
from spacearm_lab.recipe import HYPERPARAMS

from test_train_script import _tiny_hyperparams

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow   # minutes on 2 cores: four tiny runs, each evaluated in every named condition, the statistics, an export
def test_study_writes_csv_statistics_figures_and_energy_tables(tmp_path):
    out = tmp_path / "study"
    command = [sys.executable, str(ROOT / "examples" / "study.py"), "--models", "snn_multimodal", "ann_multimodal",
               "--seeds", "0", "1", "--reps", "200", "--total-timesteps", "128", "--n-envs", "1", "--trials", "1",
               "--eval-envs", "1",
               "--demo-episodes", "1", "--checkpoint-every", "64", "--hyperparams", str(_tiny_hyperparams(tmp_path)),
               "--periodic-eval-every", "64", "--periodic-eval-episodes", "1", "--out", str(out)]
    result = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    with open(out / "runs.csv") as f:
        rows = list(csv.DictReader(f))
    # seed by seed, so a study stopped early is balanced
    assert [(r["model"], r["seed"]) for r in rows] == [("snn_multimodal", "0"), ("ann_multimodal", "0"),
                                                       ("snn_multimodal", "1"), ("ann_multimodal", "1")]
    assert all(int(r["env_steps"]) == 128 for r in rows)
    assert all(r["mujoco"] == mujoco.__version__ for r in rows)   # which simulator made each run
    assert all(r["cpu"] == machine()["cpu"] for r in rows)           # and on which CPU
    # 128 steps of one env finish no 100 episodes: no run's rolling rate is over a full window yet
    assert all(math.isnan(float(r["time_to_80"])) for r in rows)
    stochastic = json.loads((out / "snn_multimodal_seed1" / "eval_default_stochastic" / "summary.json").read_text())
    assert stochastic["condition"] == "default" and stochastic["actions"] == "stochastic"
    assert all(0 <= float(r["default_stochastic/lifted_rate"]) <= 1 for r in rows)
    for condition in CONDITIONS:  # every model in every named condition, unseen seeds
        assert all(0 <= float(r[f"{condition}/lifted_rate"]) <= 1 for r in rows)
        evaluated = json.loads((out / "snn_multimodal_seed1" / f"eval_{condition}" / "summary.json").read_text())
        assert evaluated["condition"] == condition and evaluated["episodes"] == 1
    # one inference's energy both ways on each model's own evaluation states
    snn, ann = rows[0], rows[1]
    recipe_t = yaml.safe_load(HYPERPARAMS.read_text())["snn"]["policy_kwargs"]["num_steps"]
    assert float(snn["energy/T"]) == recipe_t and float(ann["energy/T"]) == 1
    assert 0 < float(snn["energy/paper_nJ"]) < float(snn["energy/executed_nJ"])
    assert 0 < float(ann["energy/paper_nJ"]) < float(ann["energy/executed_nJ"])
    for name in ("success.png", "reward_curves.png", "reward_terms.png", "learning_curves.png", "eval_curves.png"):
        assert (out / name).stat().st_size > 5_000, name
    stats = json.loads((out / "stats.json").read_text())
    assert stats["mujoco"] == {mujoco.__version__: 4} and f"MuJoCo: {mujoco.__version__} (4 runs)." in (
        out / "stats.md").read_text()
    lift = stats["success"]["drifting"]["lifted_rate"]
    assert set(lift) == {"snn_multimodal", "ann_multimodal"} and lift["snn_multimodal"]["runs"] == 2
    assert lift["snn_multimodal"]["mean_ci"][0] <= lift["snn_multimodal"]["mean"] <= lift["snn_multimodal"]["mean_ci"][1]
    verdicts = {(c["claim"], c["metric"]): c["verdict"] for c in stats["claims"]}
    assert verdicts[("SNN beats ANN in grasp and lift (unimodal)", "lifted_rate")] == "not run"
    assert verdicts[("SNN beats ANN in grasp and lift (multimodal)", "lifted_rate")] in (
        "reproduced", "refuted", "cannot tell")
    assert [e["convention"] for e in stats["energy"]] == ["executed", "executed_int8", "paper"]
    assert {e["obs_mode"] for e in stats["energy"]} == {"multimodal"}
    assert "## The paper's claims" in (out / "stats.md").read_text()
    # curves.csv keeps the learning curves: the statistics recompute from the CSVs alone (a committed study)
    with open(out / "curves.csv") as f:
        curve_rows = list(csv.DictReader(f))
    assert {(r["model"], r["seed"]) for r in curve_rows} <= {(r["model"], r["seed"]) for r in rows}
    # (128 steps finish no 400-step episode, so these runs have no points yet: test_curves_csv_... has some)
    assert (out / "curves.csv").read_text().startswith("model,seed,env_steps,approached,grasped,lifted,ep_rew_mean,"
                                                       "eval_lifted")
    # the deterministic evaluations during training, every 64 steps: their curve of every run
    evaluated = study.read_lift_curves(out / "curves.csv", study.EVAL_CURVE_TAG)
    assert {m: [list(steps) for steps, _ in runs] for m, runs in evaluated.items()} == {
        m: [[64, 128], [64, 128]] for m in ("snn_multimodal", "ann_multimodal")}
    alone = tmp_path / "committed"
    alone.mkdir()
    (alone / "curves.csv").write_text((out / "curves.csv").read_text())
    (alone / "runs.csv").write_text((out / "runs.csv").read_text().replace(str(out), str(tmp_path / "gone")))
    recomputed = subprocess.run([sys.executable, str(ROOT / "examples" / "study_stats.py"), str(alone), "--reps", "200"],
                                capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert recomputed.returncode == 0, recomputed.stderr
    assert json.loads((alone / "stats.json").read_text())["success"] == stats["success"]
    assert (alone / "learning_curves.png").stat().st_size > 5_000
    # the claims under the secondary protocol (sampled actions), beside the primary's, which stay
    secondary = subprocess.run([sys.executable, str(ROOT / "examples" / "study_stats.py"), str(alone), "--reps", "200",
                                "--claims-condition", study.STOCHASTIC_EVALUATION, "--out", str(alone / "secondary")],
                               capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert secondary.returncode == 0, secondary.stderr
    assert json.loads((alone / "secondary" / "stats.json").read_text())["claims_variant"] == study.STOCHASTIC_EVALUATION
    assert json.loads((alone / "stats.json").read_text())["claims_variant"] == study.TRAIN_CONDITION
    # --export: the committed form (no TensorBoard files, no checkpoints), runs.csv naming the copies
    exported = subprocess.run([*command, "--export", str(tmp_path / "exported")], capture_output=True, text=True,
                              timeout=300, cwd=ROOT)
    assert exported.returncode == 0 and "exported 4 runs" in exported.stdout, exported.stderr
    with open(tmp_path / "exported" / "runs.csv") as f:
        copies = list(csv.DictReader(f))
    for row in copies:
        run = Path(row["run_dir"])
        assert run.parent == tmp_path / "exported" and (run / "final_model.zip").is_file()
        assert not (run / "tb").exists() and not (run / "checkpoints").exists()
        assert json.loads((run / "eval_drifting" / "summary.json").read_text())["lifted_rate"] == float(
            row["drifting/lifted_rate"])
    assert (tmp_path / "exported" / "stats.md").read_text() == (out / "stats.md").read_text()
    # An export is a study folder: continued from it (a session that keeps only what was committed),
    # the study trains and evaluates nothing again and reports the same statistics.
    continued = tmp_path / "continued"
    shutil.copytree(tmp_path / "exported", continued)
    assert all((continued / Path(row["run_dir"]).name / "training_curves.csv").is_file() for row in copies)
    report_again = subprocess.run([*command, "--out", str(continued)], capture_output=True, text=True, timeout=300,
                                  cwd=ROOT)
    assert report_again.returncode == 0, report_again.stderr
    assert "env steps in" not in report_again.stdout and "trials x" not in report_again.stdout
    assert json.loads((continued / "stats.json").read_text())["success"] == stats["success"]
    assert (continued / "curves.csv").read_text() == (out / "curves.csv").read_text()
    table = (out / "energy_multimodal.md").read_text()
    assert "| snn_multimodal |" in table and "| ann_multimodal |" in table and "%" in table
    # Continuing a finished study trains and evaluates nothing again: no run prints its training
    # lines, no model or evaluation is rewritten.
    done = {p: p.stat().st_mtime_ns for pattern in ("*/final_model.zip", "*/eval_*/summary.json")
            for p in out.glob(pattern)}
    assert len(done) == 4 + 4 * len(study.EVAL_CONDITIONS)
    again = subprocess.run(command, capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert again.returncode == 0, again.stderr
    assert "env steps in" not in again.stdout and "demonstrations:" not in again.stdout
    assert {p: p.stat().st_mtime_ns for p in done} == done
    # A study in progress, looked at: --report-only reports the finished runs, trains and evaluates nothing.
    (out / "ann_multimodal_seed1" / "eval_drifting" / "summary.json").unlink()
    report = subprocess.run([*command, "--report-only"], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert report.returncode == 0, report.stderr
    assert "env steps in" not in report.stdout and not (out / "ann_multimodal_seed1" / "eval_drifting"
                                                        / "summary.json").exists()
    with open(out / "runs.csv") as f:
        assert [(r["model"], r["seed"]) for r in csv.DictReader(f)] == [
            ("snn_multimodal", "0"), ("ann_multimodal", "0"), ("snn_multimodal", "1")]
    # Several processes share a study: a run another process holds is left to it, the report has the rest.
    with checkpoints.held(out / "ann_multimodal_seed1") as mine:
        assert mine
        shared = subprocess.run(command, capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert shared.returncode == 0, shared.stderr
    assert "ann_multimodal seed 1: being trained by another process, skipped" in shared.stdout
    assert "1 runs are in other processes" in shared.stdout
    assert not (out / "ann_multimodal_seed1" / "eval_drifting" / "summary.json").exists()
    # A run cut short after a checkpoint (no summary yet) continues from its newest checkpoint ...
    cut = out / "snn_multimodal_seed0"
    (cut / "summary.json").unlink()
    resumed = subprocess.run(command, capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert resumed.returncode == 0, resumed.stderr
    assert "resuming from model_128_steps.zip at 128 steps" in resumed.stdout, resumed.stdout
    assert resumed.stdout.count("env steps in") == 1 and (cut / "summary.json").is_file()
    # ... and one cut short before its first checkpoint starts over in its folder.
    (cut / "summary.json").unlink()
    for path in (cut / "checkpoints").iterdir():
        path.unlink()
    restarted = subprocess.run(command, capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert restarted.returncode == 0, restarted.stderr
    assert "resuming" not in restarted.stdout and "demonstrations: 1 expert episodes" in restarted.stdout
    assert (cut / "summary.json").is_file()


def test_study_rejects_unknown_models():
    result = subprocess.run([sys.executable, str(ROOT / "examples" / "study.py"), "--models", "rnn_multimodal"],
                            capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert result.returncode == 2 and "--models must be among" in result.stderr


def test_curves_csv_holds_each_runs_tensorboard_curves(tmp_path):
    """write_curves / read_lift_curves: the lift curves read back from the CSV are TensorBoard's."""
    from torch.utils.tensorboard import SummaryWriter

    rows = []
    for model, seed, values in (("snn_multimodal", 0, [0.2, 0.5, 0.9]), ("snn_multimodal", 1, [0.1, 0.3, 0.6]),
                                ("ann_multimodal", 0, [0.0, 0.25, 0.5])):
        run_dir = tmp_path / f"{model}_seed{seed}"
        with SummaryWriter(str(run_dir / "tb" / "PPO_1")) as writer:
            for k, value in enumerate(values):
                writer.add_scalar("outcome/lifted", value, 2048 * (k + 1))
                writer.add_scalar("rollout/ep_rew_mean", 10.0 * k, 2048 * (k + 1))
        rows.append({"model": model, "seed": seed, "run_dir": str(run_dir)})
    study.write_curves(rows, tmp_path / "curves.csv")
    from_csv, from_tb = study.read_lift_curves(tmp_path / "curves.csv"), study.lift_curves(rows)
    assert list(from_csv) == list(from_tb) == ["snn_multimodal", "ann_multimodal"]
    for model in from_tb:
        for (steps_csv, values_csv), (steps_tb, values_tb) in zip(from_csv[model], from_tb[model], strict=True):
            np.testing.assert_array_equal(steps_csv, steps_tb)
            np.testing.assert_allclose(values_csv, values_tb, rtol=1e-6)


def test_a_finished_run_keeps_its_curves_without_tensorboard(tmp_path):
    """A finished run's first read writes training_curves.csv with every tag the report uses; from then
    on its curves need no TensorBoard files (an exported run has none), and a run trained again
    (summary.json gone) reads TensorBoard's newer curves, not the stale file."""
    from torch.utils.tensorboard import SummaryWriter

    run_dir = tmp_path / "snn_multimodal_seed0"
    with SummaryWriter(str(run_dir / "tb" / "PPO_1")) as writer:
        for k in range(4):
            writer.add_scalar("outcome/lifted", 0.25 * k, 1024 * (k + 1))
            writer.add_scalar("reward/geo", -1.5 * k, 1024 * (k + 1))
            writer.add_scalar("curriculum/stage", min(k, 2), 1024 * (k + 1))
    steps, lifted = study.scalars(run_dir, "outcome/lifted")
    assert not (run_dir / study.RUN_CURVES).exists()      # not finished: nothing kept yet
    (run_dir / "summary.json").write_text("{}")
    assert np.array_equal(study.scalars(run_dir, "outcome/lifted")[0], steps)
    assert (run_dir / study.RUN_CURVES).is_file()
    shutil.rmtree(run_dir / "tb")
    np.testing.assert_array_equal(study.scalars(run_dir, "outcome/lifted")[1], lifted)
    np.testing.assert_array_equal(study.scalars(run_dir, "reward/geo")[1], [0.0, -1.5, -3.0, -4.5])
    np.testing.assert_array_equal(study.scalars(run_dir, "curriculum/stage")[1], [0, 1, 2, 2])
    assert len(study.scalars(run_dir, "outcome/grasped")[0]) == 0   # a tag the run never logged: empty
    with pytest.raises(ValueError, match="tag must be among"):
        study.scalars(run_dir, "train/approx_kl")
