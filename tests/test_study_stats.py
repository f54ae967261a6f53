"""spacearm_lab.stats: the interval estimates, the verdicts on the paper's claims, the curves."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spacearm_lab import stats

REPS = 2_000


def test_interval_estimates_bracket_the_mean_and_iqm_of_the_runs():
    runs = [0.2, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 1.0, 1.0, 0.4]
    out = stats.interval_estimates({"m": runs}, reps=REPS)["m"]
    assert out["runs"] == 10 and out["mean"] == pytest.approx(np.mean(runs))
    assert out["iqm"] == pytest.approx(np.mean(sorted(runs)[2:8]))   # 25 % trimmed from each end
    for key in ("mean", "iqm"):
        low, high = out[f"{key}_ci"]
        assert low < out[key] < high and low >= 0.2 and high <= 1.0


def test_intervals_depend_on_the_scores_alone_and_leave_the_callers_random_state_alone():
    """rliable draws from numpy's global state: an interval must not depend on what was drawn before."""
    runs = {"snn": [0.86, 0.78, 0.80, 0.77, 0.95], "ann": [0.45, 0.39, 0.60, 0.52, 0.44]}
    np.random.seed(1)
    first = stats.interval_estimates(runs, reps=500)
    np.random.seed(2)
    np.random.random(1_000)                                    # another history of global draws
    after = np.random.get_state()[1].copy()
    second = stats.interval_estimates(runs, reps=500)
    assert second == first
    assert np.array_equal(np.random.get_state()[1], after)     # the caller's stream goes on untouched
    assert stats.probability_of_improvement(runs["snn"], runs["ann"], reps=500) == \
        stats.probability_of_improvement(runs["snn"], runs["ann"], reps=500)


def test_the_iqm_and_probability_of_improvement_are_rliables():
    from rliable import metrics
    rng = np.random.default_rng(3)
    for runs_x, runs_y in [(10, 5), (7, 7), (4, 9)]:
        x, y = rng.random((runs_x, 1)).round(2), rng.random((runs_y, 1)).round(2)   # rounded: ties occur
        assert stats.iqm(x) == pytest.approx(metrics.aggregate_iqm(x))
        assert stats.pairwise_improvement(x, y) == pytest.approx(metrics.probability_of_improvement(x, y))
    assert stats.pairwise_improvement(x, x) == 0.5
    curves = rng.random((6, 40))
    assert stats.iqm(curves, axis=0) == pytest.approx([metrics.aggregate_iqm(curves[:, j]) for j in range(40)])


def test_a_single_run_is_refused_with_the_models_name():
    with pytest.raises(ValueError, match="snn: need at least 2"):
        stats.interval_estimates({"snn": [0.9]}, reps=REPS)


@pytest.mark.parametrize(("x", "y", "expected"), [
    ([0.9, 0.95, 0.92, 0.97, 0.91], [0.5, 0.6, 0.55, 0.4, 0.58], "reproduced"),   # X beats Y in every pair
    ([0.5, 0.6, 0.55, 0.4, 0.58], [0.9, 0.95, 0.92, 0.97, 0.91], "refuted"),
    ([0.6, 0.9, 0.7, 0.8, 0.75], [0.65, 0.85, 0.72, 0.78, 0.8], "cannot tell"),
])
def test_probability_of_improvement_and_its_verdict(x, y, expected):
    result = stats.probability_of_improvement(x, y, reps=REPS)
    pairs = [(a > b) + 0.5 * (a == b) for a in x for b in y]
    assert result["p"] == pytest.approx(np.mean(pairs))
    assert result["ci"][0] <= result["p"] <= result["ci"][1]
    assert stats.verdict(result["ci"], 0.5) == expected


def test_advantage_growth_is_the_difference_of_the_mean_gaps():
    uni_snn, uni_ann = [0.8, 0.85, 0.9], [0.3, 0.35, 0.4]       # gap 0.5
    multi_snn, multi_ann = [0.9, 0.92, 0.94], [0.88, 0.9, 0.92]  # gap 0.02
    result = stats.advantage_growth(uni_snn, uni_ann, multi_snn, multi_ann, reps=REPS)
    assert result["value"] == pytest.approx(0.48)
    assert 0 < result["ci"][0] < 0.48 < result["ci"][1]


def test_energy_saving_interval_is_one_minus_the_ratio_of_means():
    result = stats.energy_saving_interval([80.0, 85.0, 82.0], [90.0, 92.0, 91.0], reps=REPS)
    assert result["value"] == pytest.approx(1 - 82.333333 / 91.0)
    assert result["ci"][0] < result["value"] < result["ci"][1]


def test_time_to_threshold_and_curves_on_a_grid():
    steps, values = np.array([2048, 4096, 6144, 8192]), np.array([0.1, 0.79, 0.8, 0.95])
    assert stats.time_to_threshold(steps, values) == 6144
    assert math.isnan(stats.time_to_threshold(steps, values, threshold=0.99))
    # a lucky start before the rolling window is full does not count
    early = np.array([0.9, 0.5, 0.7, 0.85])
    assert stats.time_to_threshold(steps, early) == 2048
    assert stats.time_to_threshold(steps, early, from_step=4096) == 8192
    grid = np.array([0, 2048, 5000, 9000])
    gridded = stats.curves_on_grid([(steps, values), (np.array([]), np.array([]))], grid)
    np.testing.assert_array_equal(gridded, [[0.0, 0.1, 0.79, 0.95], [0, 0, 0, 0]])


def test_claims_are_judged_on_the_variant_and_unrun_models_say_so():
    rows = []
    for seed in range(5):
        rows.append({"model": "snn_multimodal", "episodes": 100, "drifting/grasped_rate": 0.9 + seed / 100,
                     "drifting/lifted_rate": 0.9 + seed / 100, "time_to_80": 40_000 + 1_000 * seed})
        rows.append({"model": "ann_multimodal", "episodes": 100, "drifting/grasped_rate": 0.5 + seed / 100,
                     "drifting/lifted_rate": 0.5 + seed / 100, "time_to_80": "nan"})   # as runs.csv holds it
    judged = {(c["claim"], c["metric"]): c for c in stats.judge_claims(rows, "drifting", reps=REPS)}
    multi = judged[("SNN beats ANN in grasp and lift (multimodal)", "lifted_rate")]
    assert multi["verdict"] == "reproduced" and multi["value"] == 1.0
    assert judged[("The SNN's advantage grows with unimodal input", "grasped_rate")]["verdict"] == "not run"
    markdown = stats.to_markdown(stats.analyze(rows, ["drifting"], "drifting", reps=REPS))
    assert "| snn_multimodal | 5 |" in markdown and "| not run |" in markdown
    assert "| snn_multimodal | 5 of 5 | 42,000 |" in markdown and "| ann_multimodal | 0 of 5 | - |" in markdown
    for section in ("success-drifting", "claims", "energy", "energy-by-model", "time-to-80"):  # docs include these
        start, end = markdown.index(f"<!-- --8<-- [start:{section}] -->"), markdown.index(f"<!-- --8<-- [end:{section}] -->")
        assert markdown[start:end].count("\n|") >= 2, section       # the table's header and rule at least


def test_the_statistics_name_the_simulator_and_flag_mixed_releases():
    """A study spread over sessions may meet a new MuJoCo release: stats.md says which made each run."""
    rows = [{"model": m, "episodes": 100, "drifting/grasped_rate": 0.5, "drifting/lifted_rate": 0.5,
             "time_to_80": "nan", "mujoco": version}
            for m in ("snn_multimodal", "ann_multimodal") for version in ("4.1.0", "4.1.0")]
    one = stats.analyze(rows, ["drifting"], "drifting", reps=REPS)
    assert one["mujoco"] == {"4.1.0": 4}
    assert "MuJoCo: 4.1.0 (4 runs)." in stats.to_markdown(one) and "Mixed" not in stats.to_markdown(one)
    rows[0]["mujoco"] = "4.0.1"
    mixed = stats.to_markdown(stats.analyze(rows, ["drifting"], "drifting", reps=REPS))
    assert "MuJoCo: 4.0.1 (1 run), 4.1.0 (3 runs). **Mixed releases**" in mixed
    assert "CPU: not recorded (4 runs)." in mixed and "Mixed CPUs" not in mixed   # runs made before it was
    rows[1]["cpu"] = "AMD EPYC"
    cpus = stats.analyze(rows, ["drifting"], "drifting", reps=REPS)
    assert cpus["cpu"] == {"AMD EPYC": 1, "not recorded": 3} and "**Mixed CPUs**" in stats.to_markdown(cpus)


def test_the_statistics_say_what_the_runs_cost_and_how_many_recorded_it():
    rows = [{"model": m, "episodes": 100, "drifting/grasped_rate": 0.5, "drifting/lifted_rate": 0.5,
             "time_to_80": "nan", "wall_s": 1800.0, "run_wall_s": 2700.0, "run_core_s": 5400.0}
            for m in ("snn_multimodal", "ann_multimodal") for _ in range(2)]
    rows[0]["run_wall_s"] = rows[0]["run_core_s"] = ""        # a run made before its time was recorded
    analyzed = stats.analyze(rows, ["drifting"], "drifting", reps=REPS)
    assert analyzed["compute"] == {"runs": 4, "runs_timed": 3, "run_wall_h": 2.25, "core_hours": 4.5, "ppo_wall_h": 2.0}
    assert ("3 of 4 runs recorded their whole time: 4.50 core-hours, 2.25 h of run wall time"
            in stats.to_markdown(analyzed))
    assert "PPO alone, over all 4 runs: 2.00 h." in stats.to_markdown(analyzed)


def test_each_snn_is_compared_with_an_ann_of_its_own_size_outside_the_family():
    """The tuned models differ in size: beside the trained models' comparison, each SNN run's own-size
    ANN figure gives the paper's comparison, a table that adds no claim to the family."""
    rows = [{"model": m, "episodes": 100, "drifting/grasped_rate": 0.5, "drifting/lifted_rate": 0.5, "time_to_80": "nan",
             "energy/executed_nJ": e, "energy/executed_macs": 1.0, "energy/executed_acs": 0.0} for m, e in
            (("snn_multimodal", 700.0), ("snn_multimodal", 760.0), ("ann_multimodal", 47.0), ("ann_multimodal", 49.0))]
    without = stats.analyze(rows, ["drifting"], "drifting", reps=REPS)
    assert "energy_twin" not in without and "energy-twin" not in stats.to_markdown(without)
    for row, twin in zip(rows[:2], (800.0, 810.0), strict=True):
        row.update({"energy/ann_nJ_per_inference": twin, "energy/ann_measured": 0.0})
    analyzed = stats.analyze(rows, ["drifting"], "drifting", reps=REPS)
    assert analyzed["family"] == without["family"] and analyzed["energy"] == without["energy"]
    (twin,) = analyzed["energy_twin"]
    assert (twin["model"], twin["convention"], twin["runs"]) == ("snn_multimodal", "executed", 2)
    assert twin["saving"] == pytest.approx(1 - 730.0 / 805.0) and twin["ci"][0] <= twin["saving"] <= twin["ci"][1]
    assert without["energy"][0]["saving"] == pytest.approx(1 - 730.0 / 48.0)   # the trained models: 14x the ANN's
    markdown = stats.to_markdown(analyzed)
    assert "| snn_multimodal | 2 | executed | 730.0 | 805.0 | 9.3% " in markdown and "dense bound" in markdown


def test_energy_per_model_averages_joules_counts_and_rates_of_its_runs_both_ways():
    """Per trained model: nJ, MACs, ACs and the rates they come from, under each convention."""
    rows = [{"model": "snn_multimodal", "energy/executed_nJ": nj, "energy/executed_macs": 100, "energy/executed_acs": ac,
             "energy/paper_nJ": nj / 5, "energy/paper_macs": 20, "energy/paper_acs": ac / 5, "energy/T": 5,
             "energy/r": r, "energy/r_mem": 1.0, "energy/r_out": ""} for nj, ac, r in ((70, 2000, 0.1), (80, 3000, 0.2))]
    rows.append({"model": "ann_multimodal", "energy/executed_nJ": 85, "energy/executed_macs": 150,
                 "energy/executed_acs": 150, "energy/T": 1, "energy/r_in_nonzero": 1.0, "energy/r_in_positive": 0.5,
                 "energy/r_out": 0.48, "energy/r": ""})       # no paper figures recorded: left out, not zero
    table = stats.energy_by_model(rows, ("executed", "paper"))
    assert [(e["model"], e["convention"]) for e in table] == [
        ("snn_multimodal", "executed"), ("snn_multimodal", "paper"), ("ann_multimodal", "executed")]
    snn = table[0]
    assert (snn["runs"], snn["nJ"], snn["macs"], snn["acs"]) == (2, 75.0, 100.0, 2500.0)
    assert snn["rates"] == pytest.approx({"T": 5.0, "r": 0.15, "r_mem": 1.0})
    assert table[1]["nJ"] == 15.0 and table[2]["rates"] == {"T": 1.0, "r_in_nonzero": 1.0, "r_in_positive": 0.5,
                                                             "r_out": 0.48}
    markdown = stats.to_markdown({"reps": 1, "episodes": 100, "success": {}, "claims_variant": "drifting",
                                  "claims": [], "energy": [], "energy_by_model": table, "time_to_threshold": {}})
    assert "| snn_multimodal | 2 | executed | 75.0 | 100 | 2,500 | T 5, r 0.15, r_mem 1 |" in markdown


def test_the_verdicts_hold_for_the_family_of_claims_not_each_claim_alone():
    """Bonferroni over the claims judged together: a gap that one 95 % interval calls reproduced is
    'cannot tell' among ten claims, and the family counts the claim rows run and the energy rows."""
    assert stats.family_confidence(10) == pytest.approx(0.995) and stats.family_confidence(1) == 0.95
    with pytest.raises(ValueError, match="claims must be >= 1"):
        stats.family_confidence(0)
    rows = []
    for k in range(-5, 5):
        rows.append({"model": "snn_multimodal", "episodes": 100, "drifting/grasped_rate": 0.635 + k / 100,
                     "drifting/lifted_rate": 0.635 + k / 100, "energy/paper_nJ": 40 + k,
                     "energy/paper_macs": 1, "energy/paper_acs": 1, "time_to_80": "nan"})
        rows.append({"model": "ann_multimodal", "episodes": 100, "drifting/grasped_rate": 0.605 + k / 100,
                     "drifting/lifted_rate": 0.605 + k / 100, "energy/paper_nJ": 100 + k,
                     "energy/paper_macs": 1, "energy/paper_acs": 1, "time_to_80": "nan"})
    assert stats.family_size(rows, "drifting", ["paper"]) == 3      # grasp, lift and the energy saving
    (alone,) = [c for c in stats.judge_claims(rows, "drifting", reps=REPS, family=1)
                if c["metric"] == "lifted_rate" and c["verdict"] != "not run"]
    (among_ten,) = [c for c in stats.judge_claims(rows, "drifting", reps=REPS, family=10)
                    if c["metric"] == "lifted_rate" and c["verdict"] != "not run"]
    assert alone["verdict"] == alone["verdict_95"] == "reproduced" and alone["ci_family"] == pytest.approx(alone["ci"])
    assert among_ten["verdict_95"] == "reproduced" and among_ten["verdict"] == "cannot tell"
    low, high = among_ten["ci_family"]
    assert low < among_ten["ci"][0] < 0.5 + 0.1 and high >= among_ten["ci"][1]
    analyzed = stats.analyze(rows, ["drifting"], "drifting", reps=REPS)
    assert analyzed["family"] == 3 and analyzed["energy"][0]["confidence_family"] == pytest.approx(1 - 0.05 / 3)
    markdown = stats.to_markdown(analyzed)
    assert "The family: 3 claims judged at once" in markdown and "[98.33% CI]" in markdown
