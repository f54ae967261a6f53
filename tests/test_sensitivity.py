"""spacearm_lab.sensitivity: each run's rank is read from the run itself, every combination of ranks
is judged at the study's family coverage, and a run of another configuration is refused."""

import csv
import json

import pytest
import yaml

from spacearm_lab import sensitivity, stats

MODELS = ("snn_multimodal", "ann_multimodal", "snn_unimodal", "ann_unimodal")
REPS = 2_000


def configuration(trial: int, learning_rate: float) -> dict:
    return {"trial": trial, "objective": 0.9,
            "hyperparams": {"learning_rate": learning_rate, "n_steps": 256, "policy_kwargs": {"hidden_sizes": [64]}},
            "train": {"demo_weight": 1.0 + trial / 10}}


def write_tuned(path, ranks=2):
    tuned = {}
    for k, model in enumerate(MODELS):
        top = [configuration(10 * k + r, 1e-4 * (r + 1)) for r in range(ranks)]
        tuned[model] = {**top[0], "top": top}
    path.write_text(yaml.safe_dump(tuned, sort_keys=False))
    return tuned


def write_run(folder, model, seed, chosen):
    policy, obs_mode = model.split("_")
    folder.mkdir(parents=True)
    identity = {"policy": policy, "obs_mode": obs_mode, "seed": seed, **chosen["train"],
                "hyperparams": {policy: chosen["hyperparams"], "curriculum": {"window": 100}}}
    (folder / "run.json").write_text(json.dumps({"run_id": f"{model}{seed}", "identity": identity}))


def write_study(folder, tuned, rank, lifted, family=12):
    """A study folder of every model at ``rank``: lifted[model] is its runs' lift rates (one per seed)."""
    rows = []
    for model, rates in lifted.items():
        chosen = tuned[model]["top"][rank - 1]
        for seed, rate in enumerate(rates):
            run_dir = folder / f"{model}_seed{seed}"
            write_run(run_dir, model, seed, chosen)
            rows.append({"model": model, "seed": seed, "default/grasped_rate": min(1.0, rate + 0.02),
                         "default/lifted_rate": rate, "run_dir": str(run_dir)})
    with open(folder / "runs.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (folder / "stats.json").write_text(json.dumps({"family": family}))


STRONG = {"snn_multimodal": [0.95, 0.97, 0.96, 0.98, 0.94, 0.97], "ann_multimodal": [0.60, 0.55, 0.62, 0.58, 0.61, 0.57],
          "snn_unimodal": [0.90, 0.92, 0.91, 0.93, 0.89, 0.92], "ann_unimodal": [0.80, 0.82, 0.79, 0.81, 0.83, 0.80]}
MIXED = {"snn_multimodal": [0.70, 0.90, 0.60, 0.95, 0.80], "ann_multimodal": [0.85, 0.65, 0.90, 0.70, 0.75],
         "snn_unimodal": [0.88, 0.90, 0.86], "ann_unimodal": [0.87, 0.91, 0.85]}


@pytest.fixture()
def studies(tmp_path):
    tuned = write_tuned(tmp_path / "tuned.yml")
    write_study(tmp_path / "rank1", tuned, 1, STRONG)
    write_study(tmp_path / "rank2", tuned, 2, MIXED)
    return tmp_path, tuned


def test_each_run_is_matched_to_the_rank_it_trained_with(studies):
    root, tuned = studies
    groups = sensitivity.group_by_rank([root / "rank2", root / "rank1"], tuned)
    assert {m: sorted(by_rank) for m, by_rank in groups.items()} == {m: [1, 2] for m in MODELS}
    assert len(groups["snn_multimodal"][1]) == 6 and len(groups["snn_multimodal"][2]) == 5


def test_a_run_of_another_configuration_is_refused(studies, tmp_path):
    root, tuned = studies
    stray = {**tuned["ann_unimodal"]["top"][0], "hyperparams": {"learning_rate": 3e-4}}
    write_run(tmp_path / "stray", "ann_unimodal", 0, stray)
    with pytest.raises(ValueError, match=r"stray: its hyperparameters are none of ann_unimodal's tuned configurations"):
        sensitivity.configuration_rank(tmp_path / "stray", "ann_unimodal", tuned)
    # the training fields count too: the same block with another demonstration weight is no rank
    other_weight = {**tuned["ann_unimodal"]["top"][1], "train": {"demo_weight": 9.0}}
    write_run(tmp_path / "weight", "ann_unimodal", 0, other_weight)
    with pytest.raises(ValueError, match="none of ann_unimodal's"):
        sensitivity.configuration_rank(tmp_path / "weight", "ann_unimodal", tuned)


def test_a_run_in_two_folders_is_refused(studies):
    root, tuned = studies
    with pytest.raises(ValueError, match="snn_multimodal seed 0 of rank 1 is in both"):
        sensitivity.group_by_rank([root / "rank1", root / "rank1"], tuned)


def test_every_combination_of_ranks_is_judged_at_the_family_coverage(studies):
    root, tuned = studies
    groups = sensitivity.group_by_rank([root / "rank1", root / "rank2"], tuned)
    cells = sensitivity.judge(groups, family=12, reps=REPS)
    lift = [c for c in cells if c["claim"] == stats.CLAIMS[0][0] and c["metric"] == "lifted_rate"]
    assert [tuple(c["ranks"].values()) for c in lift] == [(1, 1), (1, 2), (2, 1), (2, 2)]
    for cell in lift:
        x, y = (groups[m][r] for m, r in cell["ranks"].items())
        expected = stats.probability_of_improvement([float(r["default/lifted_rate"]) for r in x],
                                                    [float(r["default/lifted_rate"]) for r in y], REPS,
                                                    stats.family_confidence(12))
        assert cell["value"] == expected["p"] and cell["ci_family"] == expected["ci_family"]
        assert cell["confidence_family"] == pytest.approx(1 - 0.05 / 12)
    verdicts = {tuple(c["ranks"].values()): c["verdict"] for c in lift}
    assert verdicts[(1, 1)] == "reproduced"            # every SNN run above every ANN run
    assert verdicts[(2, 2)] == "cannot tell"           # the runs interleave
    growth = [c for c in cells if c["claim"] == stats.CLAIMS[2][0] and c["metric"] == "lifted_rate"]
    assert [set(c["ranks"].values()) for c in growth] == [{1}, {2}]   # all four models at one rank


def test_the_command_line_writes_the_tables_and_names_a_bad_folder(studies, capsys):
    root, _ = studies
    out = root / "out"
    assert sensitivity.main([str(root / "rank1"), str(root / "rank2"), "--tuned", str(root / "tuned.yml"),
                             "--out", str(out), "--reps", "500"]) == 0
    markdown = (out / "sensitivity.md").read_text()
    assert "The study's verdict (rank 1 of every model): **reproduced**; " in markdown
    assert "of 4 combinations give it" in markdown
    assert json.loads((out / "sensitivity.json").read_text())["family"] == 12
    with pytest.raises(SystemExit) as error:
        sensitivity.main([str(root / "nowhere"), "--tuned", str(root / "tuned.yml"), "--out", str(out)])
    assert error.value.code == 2
    assert "nowhere/stats.json: no study statistics" in capsys.readouterr().err
