"""examples/ablation.py: the recipe's demonstrations x curriculum cells, their plan and their report."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from spacearm_lab import ablation


def test_each_cell_is_the_study_with_its_switches_and_the_runs_go_seed_by_seed(tmp_path):
    args = ablation.parse_args(["--seeds", "0", "1", "--out", str(tmp_path)])
    assert args.total_timesteps == 3_000_000 and list(args.cell_args) == list(ablation.CELLS)
    cells = args.cell_args
    assert cells["recipe"].curriculum and cells["recipe"].demo_episodes == 200
    assert not cells["no_curriculum"].curriculum and cells["no_curriculum"].demo_episodes == 200
    assert cells["no_demonstrations"].curriculum and cells["no_demonstrations"].demo_episodes == 0
    assert not cells["ppo_alone"].curriculum and cells["ppo_alone"].demo_episodes == 0
    assert all(c.total_timesteps == 3_000_000 and c.models == ["snn_multimodal"] for c in cells.values())
    assert {c.out for c in cells.values()} == {tmp_path / cell for cell in ablation.CELLS}
    jobs = ablation.planned_jobs(args)
    assert [(label, run[2]) for _, run, label in jobs] == [(f"{cell}: ", seed) for seed in (0, 1) for cell in ablation.CELLS]


@pytest.mark.parametrize("argv,message", [(["--cells", "recipe", "glue"], "--cells must be distinct names among"),
                                          (["--seeds", "1000"], "the arguments of cell 'recipe' were refused")])
def test_bad_arguments_are_refused_naming_them(argv, message, capsys):
    with pytest.raises(SystemExit):
        ablation.parse_args(argv)
    assert message in capsys.readouterr().err


def test_the_report_compares_every_cell_with_the_recipe_as_one_family():
    def rows(lifts):
        return [{ablation.LIFT: v, ablation.LIFT_SAMPLED: v / 2, "final_stage": 3,
                 "time_to_80": 50_000.0 if v >= 0.8 else math.nan} for v in lifts]

    report = ablation.analyze({"recipe": rows([0.9, 0.95, 0.92, 0.88]), "ppo_alone": rows([0.0, 0.0, 0.01, 0.0]),
                               "no_curriculum": rows([0.9, 0.85, 0.93, 0.91])}, reps=2_000)
    judged = {c["claim"]: c for c in report["comparisons"]}
    assert judged["recipe beats ppo_alone"]["verdict"] == "reproduced" and judged["recipe beats ppo_alone"]["p"] == 1.0
    assert judged["recipe beats no_curriculum"]["verdict"] == "cannot tell"
    assert judged["recipe beats ppo_alone"]["confidence_family"] == pytest.approx(1 - 0.05 / 2)
    args = ablation.parse_args([])
    markdown = ablation.to_markdown(report, args)
    assert "| ppo_alone | 4 | 0% [0%, 1%]" in markdown and "| recipe | 4 | 91%" in markdown
    assert "The family: 2 comparisons with the recipe" in markdown and "4 of 4 (50,000)" in markdown


@pytest.mark.slow   # minutes on 2 cores: four tiny runs, each evaluated in every named condition
def test_an_ablation_trains_its_cells_and_continues_without_retraining(tmp_path, capsys):
    out = tmp_path / "ablation"
    argv = ["--cells", "recipe", "ppo_alone", "--seeds", "0", "1", "--total-timesteps", "128", "--trials", "1",
            "--eval-envs", "1", "--reps", "100", "--out", str(out)]
    # the cells' runs with a tiny recipe: 2 envs, one short rollout
    from test_train_script import _tiny_hyperparams

    argv += ["--hyperparams", str(_tiny_hyperparams(tmp_path))]
    assert ablation.main(argv) == 0
    printed = capsys.readouterr().out
    assert "recipe: snn_multimodal seed 0" in printed and "ppo_alone: snn_multimodal seed 1" in printed
    report = json.loads((out / "ablation.json").read_text())
    assert {c: e["runs"] for c, e in report["cells"].items()} == {"recipe": 2, "ppo_alone": 2}
    assert [c["claim"] for c in report["comparisons"]] == ["recipe beats ppo_alone"]
    for cell, demos, curriculum in (("recipe", True, True), ("ppo_alone", False, False)):
        trained = json.loads((out / cell / "snn_multimodal_seed0" / "args.json").read_text())
        assert (trained["demo_episodes"] > 0, trained["curriculum"]) == (demos, curriculum)
        assert trained["total_timesteps"] == 128
    assert (out / "learning_curves.png").stat().st_size > 5_000 and (out / "recipe" / "runs.csv").is_file()
    before = {p: p.stat().st_mtime_ns for p in out.rglob("summary.json")}
    assert ablation.main(argv) == 0                       # the same command: everything reported, nothing trained
    assert {p: p.stat().st_mtime_ns for p in out.rglob("summary.json")} == before
    committed = tmp_path / "committed"
    assert ablation.main(["--out", str(out), "--export", str(committed)]) == 0
    assert "exported 4 runs" in capsys.readouterr().out
    assert (committed / "ablation.md").read_text() == (out / "ablation.md").read_text()
    for cell in ("recipe", "ppo_alone"):
        with open(committed / cell / "runs.csv") as f:
            assert [Path(r["run_dir"]).parent for r in csv.DictReader(f)] == [committed / cell] * 2
        assert (committed / cell / "snn_multimodal_seed1" / "final_model.zip").is_file()
        assert not list((committed / cell).rglob("checkpoints")) and not list((committed / cell).rglob("tb"))
