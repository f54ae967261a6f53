"""The committed study models reproduce their committed evaluation (docs/results.md)."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "results" / "study"


def test_every_study_row_has_its_model_and_evaluation():
    with open(STUDY / "runs.csv") as f:
        rows = list(csv.DictReader(f))
    assert {(r["model"], r["seed"]) for r in rows} == {
        (m, s) for m in ("snn_multimodal", "ann_multimodal", "snn_unimodal", "ann_unimodal") for s in ("0", "1", "2")}
    for row in rows:
        run = ROOT / row["run_dir"]
        assert (run / "final_model.zip").is_file() and (run / "final_vecnormalize.pkl").is_file()
        evaluated = json.loads((run / "eval" / "summary.json").read_text())
        assert evaluated["episodes"] == int(row["episodes"]) == 100
        assert evaluated["lifted_rate"] == pytest.approx(float(row["lifted_rate"]))


@pytest.mark.slow
def test_evaluate_reproduces_the_first_trial_of_the_snn_multimodal_model(tmp_path):
    """Deterministic policy, fixed seeds: trial 1 of 10 envs gives the committed row again.

    Marked slow (it takes seconds) because it is exact only on the kind of machine that made the
    table: a different CPU may round MuJoCo's or torch's sums differently and flip an episode.
    """
    run = STUDY / "snn_multimodal_seed0"
    result = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "evaluate.py"), str(run / "final_model.zip"), "--trials", "1",
         "--n-envs", "10", "--out", str(tmp_path), "--figure-episodes", "0", "--video-episodes", "0",
         "--energy-episodes", "0"], capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    with open(run / "eval" / "success.csv") as f:
        committed = next(csv.DictReader(f))
    with open(tmp_path / "success.csv") as f:
        again = next(csv.DictReader(f))
    for key in ("approached_rate", "grasped_rate", "lifted_rate", "held_at_end_rate"):
        assert float(again[key]) == pytest.approx(float(committed[key])), key
