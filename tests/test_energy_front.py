"""examples/energy_front.py: lift rate and executed energy of a committed model, dense and delta-coded."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from spacearm_lab.energy_front import Point, goal_markdown, goal_rows, main, summarize

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "results" / "microgravity" / "final_model.zip"


def test_delta_coding_at_threshold_zero_keeps_every_action_and_costs_less(tmp_path, capsys):
    """Threshold 0 hands the policy the exact observation, so its episodes (and lift rate) are the
    dense run's; it sends only the inputs that changed, so its first layer costs less."""
    out = tmp_path / "front"
    assert main([f"snn/0={MODEL}", "--out", str(out), "--trials", "1", "--n-envs", "2", "--thresholds", "0,0.5",
                 "--precisions", "fp32"]) == 0
    with open(out / "points.csv") as f:
        rows = list(csv.DictReader(f))
    ways = {(r["coding"], r["threshold"]): r for r in rows}
    assert set(ways) == {("dense", "nan"), ("delta", "0.0"), ("delta", "0.5")}
    dense, exact, coarse = ways["dense", "nan"], ways["delta", "0.0"], ways["delta", "0.5"]
    assert dense["lifted_rate"] == exact["lifted_rate"]
    assert float(dense["input_rate"]) > float(exact["input_rate"]) > float(coarse["input_rate"]) > 0
    assert float(dense["energy_nJ"]) > float(exact["energy_nJ"]) > float(coarse["energy_nJ"])
    assert float(dense["first_layer_nJ"]) - float(exact["first_layer_nJ"]) == pytest.approx(
        float(dense["energy_nJ"]) - float(exact["energy_nJ"]), rel=0.05)   # the saving is the first layer's
    for name in ("front.csv", "front.md", "front.png", "protocol.json"):
        assert (out / name).is_file()
    assert "| snn | 1 | fp32 | delta | 0.5 |" in (out / "front.md").read_text()
    assert "snn/0: fp32 delta 0.5 T=1: lift" in capsys.readouterr().out
    merged = tmp_path / "merged"                         # a summary of earlier runs' points, read back
    assert main(["--merge", str(out), "--out", str(merged), "--quiet"]) == 0
    assert (merged / "front.md").read_text() == (out / "front.md").read_text()

    more = tmp_path / "more"                             # a further threshold of the same model, merged
    assert main([f"snn/0={MODEL}", "--out", str(more), "--trials", "1", "--n-envs", "2", "--thresholds", "1",
                 "--precisions", "fp32", "--no-dense", "--merge", str(out), "--quiet"]) == 0
    with open(more / "points.csv") as f:
        assert sorted((r["coding"], r["threshold"]) for r in csv.DictReader(f)) == [
            ("delta", "0.0"), ("delta", "0.5"), ("delta", "1.0"), ("dense", "nan")]
    assert "| snn | 1 | fp32 | dense |  | 1 |" in (more / "front.md").read_text()     # counted once
    capsys.readouterr()
    assert main([f"snn/0={MODEL}", "--out", str(tmp_path / "again"), "--thresholds", "1", "--precisions", "fp32",
                 "--merge", str(out)]) == 2                    # its dense way is in the merged folder
    assert "model snn/0 is measured fp32 dense in a merged folder already" in capsys.readouterr().err
    assert main(["--merge", str(out), str(merged), "--out", str(tmp_path / "twice")]) == 2
    assert "model snn/0 is measured twice the same way (fp32 dense T=1)" in capsys.readouterr().err
    assert not (tmp_path / "again").exists() and not (tmp_path / "twice").exists()


def _point(group, lift, energy, policy="ann", coding="dense", threshold=float("nan")):
    return Point(group, group + "/0", policy, 1, "fp32", coding, threshold, 10, lift, energy, energy, 0.0, energy,
                 1.0, 0.5)


def test_the_goal_is_judged_against_the_cheapest_ann_way_within_two_points_of_its_best():
    rows = summarize([_point("ann", 0.90, 300.0), _point("ann", 0.89, 40.0, coding="delta", threshold=0.1),
                      _point("ann", 0.70, 20.0, coding="delta", threshold=1.0),
                      _point("snn", 0.88, 100.0, policy="snn", coding="delta", threshold=0.1),
                      _point("snn", 0.95, 250.0, policy="snn")])
    dense, every = goal_rows(rows)
    assert dense["reference"] == "ann (dense)" and dense["way"] == "T=1, delta 0.1" and dense["nJ"] == 100.0
    assert dense["saving"] == pytest.approx(1 - 100 / 300) and dense["met"]
    assert every["reference"] == "ann (delta 0.1)" and every["saving"] == pytest.approx(1 - 100 / 40)
    assert not every["met"]
    weak = [_point("ann", 0.90, 300.0), _point("weak", 0.70, 10.0, policy="snn")]   # nothing over the bar
    assert "| weak | none over the bar | - | - | - | not met |" in goal_markdown(summarize(weak))


def test_the_front_keeps_only_rows_nothing_beats_on_both_axes():
    rows = summarize([_point("a", 0.9, 100.0), _point("b", 0.8, 50.0), _point("c", 0.7, 80.0),
                      _point("d", 0.9, 120.0)])
    assert {r["group"]: r["pareto"] for r in rows} == {"a": True, "b": True, "c": False, "d": False}
    assert [r["group"] for r in rows] == ["b", "c", "a", "d"]           # by energy


@pytest.mark.parametrize("argv, message", [
    (["snn/0", "--out", "x"], "group/label=path/to/final_model.zip"),
    (["--out", "x"], "give models (group/label=path) or --merge folders"),
    (["--merge", "nowhere", "--out", "x"], "--merge nowhere: no points.csv there"),
    (["snn/0=missing.zip", "--out", "x"], "no file missing.zip"),
    ([f"snn/0={MODEL}", "--out", "x", "--no-dense", "--thresholds", ""], "--no-dense with no --thresholds"),
    ([f"snn/0={MODEL}", "--out", "x", "--thresholds", "-1"], "thresholds must be finite numbers >= 0"),
    ([f"snn/0={MODEL}", "--out", "x", "--precisions", "fp16"], "precisions must be among"),
    ([f"snn/0={MODEL}", "--out", "x", "--steps", "0"], "steps must be integers >= 1"),
    ([f"snn/0={MODEL}", "--out", "x", "--trials", "0"], "--trials must be >= 1"),
])
def test_bad_arguments_exit_2_naming_them(argv, message, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2 and message in capsys.readouterr().err
