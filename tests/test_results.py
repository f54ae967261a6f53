"""The committed results are complete, and the microgravity model reproduces its evaluation (docs/results.md)."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import mujoco
import pytest
from conftest import load_script

from gym_spacearm.conditions import CONDITIONS
from gym_spacearm.microgravity import DEFAULT_VARIANTS
from spacearm_lab import recipe, study

ROOT = Path(__file__).resolve().parents[1]

def test_every_results_folder_says_what_it_holds_and_a_docs_page_reads_it():
    """results/ is evidence, not a scratch space: each folder has a README and is quoted by the docs."""
    docs = "".join(p.read_text() for p in (ROOT / "docs").rglob("*.md"))
    folders = sorted(p for p in (ROOT / "results").iterdir() if p.is_dir())
    assert folders
    for folder in folders:
        assert (folder / "README.md").is_file(), f"{folder.name} has no README.md"
        assert f"results/{folder.name}/" in docs, f"no docs page reads results/{folder.name}/"
    assert not [p.name for p in (ROOT / "results").iterdir() if p.is_file()], "stray files at the top of results/"


MICROGRAVITY = ROOT / "results" / "microgravity"


def test_the_microgravity_model_is_committed_with_its_evidence():
    """Model, normalisation statistics, the command that made it and its evaluation in every condition."""
    assert (MICROGRAVITY / "final_model.zip").is_file() and (MICROGRAVITY / "final_vecnormalize.pkl").is_file()
    args = json.loads((MICROGRAVITY / "args.json").read_text())
    assert args["variant"] == ",".join(DEFAULT_VARIANTS) and args["policy"] == "snn" and args["obs_mode"] == "multimodal"
    assert "python examples/train.py" in (MICROGRAVITY / "README.md").read_text()
    for condition in CONDITIONS:
        summary = json.loads((MICROGRAVITY / "eval" / condition / "summary.json").read_text())
        assert summary["condition"] == condition and summary["episodes"] == 100
        assert summary["versions"]["mujoco"] == mujoco.__version__


def test_the_conditions_table_is_the_committed_evaluations_and_the_pages_show_it():
    """eval/conditions.md (which docs/results.md includes and the README copies) is the summaries'
    rates, not numbers typed by hand."""
    table = (MICROGRAVITY / "eval" / "conditions.md").read_text()
    for condition in CONDITIONS:
        summary = json.loads((MICROGRAVITY / "eval" / condition / "summary.json").read_text())
        row = next(line for line in table.splitlines() if line.startswith(f"| {condition} |"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[2:5] == [f"{summary[k]:.0%}" for k in ("approached_rate", "grasped_rate", "lifted_rate")], row
    assert '--8<-- "results/microgravity/eval/conditions.md"' in (ROOT / "docs" / "results.md").read_text()
    assert table in (MICROGRAVITY / "README.md").read_text()


def test_the_main_jobs_quoted_energy_is_the_committed_models_on_the_energy_benchmark():
    """The energy line getting-started quotes, the README's figures and the committed evaluation's
    energy are the committed model's one figure, recomputed here (the energy benchmark's states)."""
    from sb3_snn.checkpoints import load_sb3_model, load_vec_normalize
    from spacearm_lab.energy_report import benchmark_figures, energy_sentence

    model = load_sb3_model(MICROGRAVITY / "final_model.zip")
    stats = load_vec_normalize(MICROGRAVITY / "final_vecnormalize.pkl", model.observation_space, model.action_space)
    figures = benchmark_figures(model.policy, stats.normalize_obs)
    assert energy_sentence(figures) in (ROOT / "docs" / "getting-started.md").read_text()
    readme = " ".join((ROOT / "README.md").read_text().split())
    assert (f"SNN {figures['energy/executed_nJ']:.1f} nJ per inference against the ANN's dense bound of "
            f"{figures['energy/ann_nJ_per_inference']:.1f} nJ") in readme
    saving = figures["energy/saving"]
    assert f"the SNN spends {100 * abs(saving):.1f} % {'less' if saving > 0 else 'more'}" in readme
    evaluated = json.loads((MICROGRAVITY / "eval" / "default" / "summary.json").read_text())
    assert evaluated["energy/executed_nJ"] == pytest.approx(figures["energy/executed_nJ"], rel=1e-9)


def test_the_main_jobs_output_on_the_getting_started_page_is_the_committed_runs():
    """getting-started's block of the main job's output is what the committed run printed
    (train_log.txt, its folder named as the default's), but the energy line, which the test above
    recomputes; the README's rates are the run's summary."""
    import re

    page = (ROOT / "docs" / "getting-started.md").read_text()
    block = re.search(r"```text\n(demonstrations: 200 expert episodes.*?)```", page, re.S).group(1).splitlines()
    printed = (MICROGRAVITY / "train_log.txt").read_text().replace("/work/runs/main_v1", "runs/snn_multimodal")
    quoted = [line for line in block if not line.startswith("energy per inference")]
    assert len(quoted) >= 10 and all(line in printed.splitlines() for line in quoted)
    summary = json.loads((MICROGRAVITY / "summary.json").read_text())
    percent = {key: f"{summary[key]:.0%}".replace("%", " %") for key in ("approached_rate", "grasped_rate", "lifted_rate")}
    readme = " ".join((ROOT / "README.md").read_text().split())
    assert (f"approach {percent['approached_rate']}, grasp {percent['grasped_rate']}, **lift "
            f"{percent['lifted_rate']}** of 100 episodes") in readme


@pytest.mark.slow
def test_evaluate_reproduces_the_first_trial_of_the_microgravity_model(tmp_path):
    """Deterministic policy, fixed seeds: trial 1 of 10 envs in the training distribution gives the committed row.

    Marked slow because it is exact only on the kind of machine that made the table: a different
    CPU may round MuJoCo's or torch's sums differently and flip an episode.
    """
    result = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "evaluate.py"), str(MICROGRAVITY / "final_model.zip"),
         "--condition", "default", "--trials", "1", "--n-envs", "10", "--out", str(tmp_path),
         "--figure-episodes", "0", "--video-episodes", "0", "--energy-episodes", "0"],
        capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    with open(MICROGRAVITY / "eval" / "default" / "success.csv") as f:
        committed = next(csv.DictReader(f))
    with open(tmp_path / "success.csv") as f:
        again = next(csv.DictReader(f))
    for key in ("approached_rate", "grasped_rate", "lifted_rate", "held_at_end_rate"):
        assert float(again[key]) == pytest.approx(float(committed[key])), key


NIR = ROOT / "results" / "nir"


def test_the_nir_model_is_committed_with_its_evidence_and_quoted():
    """The zero-reset model: its files, the argument that made it, and docs/nir.md quoting its evaluation."""
    for name in ("final_model.zip", "final_vecnormalize.pkl", "actor.nir", "args.json", "train_log.txt"):
        assert (NIR / name).is_file(), name
    assert json.loads((NIR / "args.json").read_text())["reset_mechanism"] == "zero"
    text = (ROOT / "docs" / "nir.md").read_text()
    lifted = json.loads((NIR / "eval_drifting" / "summary.json").read_text())["lifted_rate"]
    row = next(line for line in text.splitlines() if "(`results/nir/`)" in line)
    assert f"**{lifted:.0%}**".replace("%", " %") in row, row


@pytest.mark.parametrize("name", ["mujoco_tasks", "mujoco_tasks_ablations/shared_encoder",
                                  "mujoco_tasks_ablations/separate_spiking_critic"])
def test_the_mujoco_task_table_is_the_committed_runs(name):
    """results/<name>/summary.md (which docs/mujoco-tasks.md includes) is what the benchmark's
    summary makes of the committed result.json files, and every committed run has its model."""
    folder = ROOT / "results" / name
    bench = load_script("bench_mujoco_tasks")
    assert (folder / "summary.md").read_text() == bench.summary(folder) + "\n"
    runs = sorted(folder.glob("*/*_seed*/result.json"))
    assert runs
    for result_path in runs:
        result = json.loads(result_path.read_text())
        assert result["env_steps"] >= 1_000_000 and len(result["returns"]) == len(result["episode_lengths"]) == 10
        assert (result_path.parent / "model.zip").is_file() and (result_path.parent / "vecnormalize.pkl").is_file()
    assert f'--8<-- "results/{name}/summary.md"' in (ROOT / "docs" / "mujoco-tasks.md").read_text()


STUDY_MICROGRAVITY = ROOT / "results" / "study_microgravity"
#: The committed study was made on SpaceArmGrasp-v0 (retired; results/study_microgravity/README.md
#: says so): its evaluation variants and the one it trained on.
V0_VARIANTS = ("velcro", "floating", "drifting")
V0_TRAIN_VARIANT = "drifting"


def _study_rows() -> list[dict]:
    with open(STUDY_MICROGRAVITY / "runs.csv") as f:
        return list(csv.DictReader(f))


def test_the_microgravity_study_commits_every_reported_run_with_its_evidence():
    """runs.csv names runs of the study's plan, in its order, each with the files a continued study
    reads (``study.EXPORTED_RUN_FILES``), its arguments and a 100-episode evaluation per variant that
    is the row's figure; the README says how many of the plan's runs are in."""
    planned = study.planned_runs(study.parse_args(["--unimodal-seeds", *map(str, range(5))]))   # that study's plan
    rows = _study_rows()
    keys = [(r["model"].split("_")[0], r["model"].split("_")[1], int(r["seed"])) for r in rows]
    assert keys == [run for run in planned if run in keys], "rows out of the plan's order or not in it"
    assert f"{len(rows)} of the {len(planned)} planned runs" in (STUDY_MICROGRAVITY / "README.md").read_text()
    for row, (policy, obs_mode, seed) in zip(rows, keys, strict=True):
        run = ROOT / row["run_dir"]
        assert run.parent == STUDY_MICROGRAVITY, row["run_dir"]
        for name in study.EXPORTED_RUN_FILES:
            assert (run / name).is_file(), (run.name, name)
        args = json.loads((run / "args.json").read_text())
        assert (args["policy"], args["obs_mode"], args["seed"]) == (policy, obs_mode, seed)
        assert args["variant"] == V0_TRAIN_VARIANT and args["total_timesteps"] == 1_000_000
        for variant in V0_VARIANTS:
            evaluated = json.loads((run / f"eval_{variant}" / "summary.json").read_text())
            assert evaluated["variant"] == variant and evaluated["episodes"] == 100, (run.name, variant)
            assert evaluated["lifted_rate"] == pytest.approx(float(row[f"{variant}/lifted_rate"]))



@pytest.mark.slow
def test_the_microgravity_studys_statistics_are_recomputed_from_its_committed_csvs(tmp_path):
    """``python examples/study_stats.py`` on a copy of runs.csv and curves.csv gives the committed
    stats.json and stats.md to the last bootstrap draw (the bootstrap is seeded; nothing else counts)."""
    for name in ("runs.csv", "curves.csv"):
        (tmp_path / name).write_bytes((STUDY_MICROGRAVITY / name).read_bytes())
    committed = json.loads((STUDY_MICROGRAVITY / "stats.json").read_text())
    assert study.stats_main([str(tmp_path), "--reps", str(committed["reps"]), "--conditions", ",".join(V0_VARIANTS),
                             "--claims-condition", V0_TRAIN_VARIANT]) == 0
    assert json.loads((tmp_path / "stats.json").read_text()) == committed
    assert (tmp_path / "stats.md").read_text() == (STUDY_MICROGRAVITY / "stats.md").read_text()


STUDY_TUNED = ROOT / "results" / "study_tuned"
TUNED = ROOT / "results" / "tuning" / "tuned.yml"


def _tuned_rows() -> list[dict]:
    with open(STUDY_TUNED / "runs.csv") as f:
        return list(csv.DictReader(f))


def test_the_tuned_study_commits_every_reported_run_with_its_chosen_configuration():
    """Every run of the study on the tuned configurations is a run of its plan, in its order, trained
    with its model's chosen configuration (rank 1 of the sweep's tuned.yml, read from the run's own
    identity) on the training distribution, and evaluated in every named condition and with sampled
    actions, 100 episodes each, each the row's figure; the README says how many of the plan are in."""
    from spacearm_lab import sensitivity, tuning

    planned = study.planned_runs(study.parse_args(["--tuned", str(TUNED)]))
    rows = _tuned_rows()
    keys = [(r["policy"], r["obs_mode"], int(r["seed"])) for r in rows]
    assert keys == [run for run in planned if run in keys], "rows out of the plan's order or not in it"
    assert f"{len(rows)} of the {len(planned)} planned runs" in (STUDY_TUNED / "README.md").read_text()
    tuned = tuning.load_tuned(TUNED)
    for row, (policy, obs_mode, seed) in zip(rows, keys, strict=True):
        run = ROOT / row["run_dir"]
        assert run.parent == STUDY_TUNED, row["run_dir"]
        for name in (*study.EXPORTED_RUN_FILES, "hyperparams.yml"):
            assert (run / name).is_file(), (run.name, name)
        assert sensitivity.configuration_rank(run, row["model"], tuned) == 1, run.name
        args = json.loads((run / "args.json").read_text())
        assert (args["policy"], args["obs_mode"], args["seed"]) == (policy, obs_mode, seed)
        assert args["variant"] == ",".join(DEFAULT_VARIANTS) and args["total_timesteps"] == 1_000_000
        assert args["curriculum"] is True and args["demo_episodes"] == 200
        for name in study.EVAL_CONDITIONS:
            evaluated = json.loads((run / f"eval_{name}" / "summary.json").read_text())
            stochastic = name == study.STOCHASTIC_EVALUATION
            assert evaluated["condition"] == (study.TRAIN_CONDITION if stochastic else name), (run.name, name)
            assert evaluated["actions"] == ("stochastic" if stochastic else "deterministic")
            assert evaluated["episodes"] == 100
            assert evaluated["lifted_rate"] == pytest.approx(float(row[f"{name}/lifted_rate"]))


@pytest.mark.slow
def test_the_tuned_studys_statistics_are_recomputed_from_its_committed_csvs(tmp_path):
    """``python examples/study_stats.py`` on a copy of the tuned study's runs.csv and curves.csv gives
    its committed stats.json and stats.md to the last bootstrap draw."""
    for name in ("runs.csv", "curves.csv"):
        (tmp_path / name).write_bytes((STUDY_TUNED / name).read_bytes())
    committed = json.loads((STUDY_TUNED / "stats.json").read_text())
    assert study.stats_main([str(tmp_path), "--reps", str(committed["reps"])]) == 0
    assert json.loads((tmp_path / "stats.json").read_text()) == committed
    assert (tmp_path / "stats.md").read_text() == (STUDY_TUNED / "stats.md").read_text()


def test_the_velcro_ablation_is_committed_for_every_multimodal_run_and_quoted():
    """The multimodal models' velcro lift with ``semantic/attached`` held at 0 (what training on the
    drifting cube saw): one 100-episode evaluation per multimodal run, its means quoted in results.md."""
    page = (ROOT / "docs" / "results.md").read_text()
    for model in ("snn_multimodal", "ann_multimodal"):
        rows = [r for r in _study_rows() if r["model"] == model]
        assert len(rows) >= 10
        held = []
        for row in rows:
            evaluated = json.loads((ROOT / row["run_dir"] / "eval_velcro_attached0" / "summary.json").read_text())
            assert evaluated["variant"] == "velcro" and evaluated["episodes"] == 100
            assert evaluated["held_features"] == {"semantic/attached": 0.0}
            held.append(evaluated["lifted_rate"])
        observed = sum(float(r["velcro/lifted_rate"]) for r in rows) / len(rows)
        quoted = f"| {model} | {len(rows)} | {observed:.1%} | {sum(held) / len(held):.1%} |"
        assert quoted in page, quoted


ENERGY_FRONT = ROOT / "results" / "energy_front"
#: The hyperparameter file of each group of the front (results/energy_front/README.md).
FRONT_HYPERPARAMS = {"snn_T1": ENERGY_FRONT / "hyperparams_T1.yml", "snn_T1_pen30": ENERGY_FRONT / "hyperparams_T1_pen30.yml",
                     "snn": ENERGY_FRONT / "hyperparams_T5.yml", "ann": ROOT / "spacearm_lab" / "hyperparams.yml"}


def test_the_energy_front_is_its_committed_models_evaluations_and_the_pages_quote_it(tmp_path):
    """front.md and goal.md are the summary of the committed per-model points, each model is committed
    with its statistics, and the figures the pages quote are goal.md's."""
    from spacearm_lab.energy_front import main as front_main

    evals = sorted((ENERGY_FRONT / "eval").iterdir())
    models = set()
    for folder in evals:                              # each command names a committed model by its path
        command = json.loads((folder / "protocol.json").read_text())["command"].split()
        assert command[:2] == ["python", "examples/energy_front.py"] and command[command.index("--out") + 1] == (
            f"results/energy_front/eval/{folder.name}"), command
        model = ROOT / command[2].partition("=")[2]
        assert (model.parent / "final_vecnormalize.pkl").is_file() and (model.parent / "summary.json").is_file()
        models.add(model.parent)
        group = command[2].partition("/")[0]           # trained with the hyperparameters its README names
        policy = "ann" if group == "ann" else "snn"
        trained = json.loads((model.parent / "run.json").read_text())["identity"]["hyperparams"][policy]
        assert trained == recipe.load_hyperparams(FRONT_HYPERPARAMS[group])[policy], folder.name
    assert len(models) == 12 and all(m.parent == ENERGY_FRONT for m in models)
    # the T = 1 group is the main job's SNN
    assert recipe.load_hyperparams(FRONT_HYPERPARAMS["snn_T1"]) == recipe.load_hyperparams(recipe.HYPERPARAMS)
    assert front_main(["--merge", *map(str, evals), "--out", str(tmp_path), "--quiet"]) == 0
    for name in ("front.md", "goal.md"):
        assert (tmp_path / name).read_text() == (ENERGY_FRONT / name).read_text()
    goal = (ENERGY_FRONT / "goal.md").read_text()
    pages = (ROOT / "docs" / "energy.md").read_text() + (ROOT / "docs" / "results.md").read_text()
    for quoted in ("90.0%", "21.2", "+52.7%", "+92.9%", "+40.4%", "44.7", "299.1"):
        assert quoted in goal
        assert quoted.strip("+%") in pages


TUNING = ROOT / "results" / "tuning"


def test_the_committed_sweep_continues_with_the_shipped_protocol_and_each_trial_is_its_folder():
    """results/tuning is a sweep in progress that the next session continues (``--out results/tuning``):
    its protocol is the shipped search space and recipe (an edit to either would be refused by the
    continued sweep), every finished trial's row is its folder's files, and the README's count is the table's."""
    import hashlib

    from spacearm_lab import tuning
    from spacearm_lab.search_space import SEARCH_SPACE

    protocol = json.loads((TUNING / "sweep.json").read_text())
    assert protocol["space_sha256"] == hashlib.sha256(SEARCH_SPACE.read_bytes()).hexdigest(), "search_space.yml changed"
    assert protocol["hyperparams_sha256"] == hashlib.sha256(recipe.HYPERPARAMS.read_bytes()).hexdigest(), \
        "hyperparams.yml changed"
    with open(TUNING / "trials.csv") as f:
        rows = list(csv.DictReader(f))
    finished = [r for r in rows if r["state"] in ("complete", "pruned")]
    for row in finished:
        folder = TUNING / row["run_dir"]
        assert folder == tuning.trial_dir(TUNING, row["model"], int(row["trial"]))
        args = json.loads((folder / "args.json").read_text())
        assert args["seed"] == int(row["seed"]) == protocol["seed_base"] + int(row["trial"])
        assert (args["policy"], args["obs_mode"]) == tuple(row["model"].split("_"))
        assert (folder / "hyperparams.yml").is_file() and (folder / "train.log").is_file()
        if row["state"] == "complete":
            summary = json.loads((folder / "summary.json").read_text())
            assert summary["lifted_rate"] == pytest.approx(float(row["objective"]))
            assert summary["env_steps"] >= protocol["budget"]
        else:
            assert json.loads((folder / tuning.PRUNED_MARK).read_text())["pruned_at_step"] == int(row["last_report_step"])
    counts = json.loads((TUNING / "compute.json").read_text())["trials"]
    assert counts == {m: sum(r["model"] == m for r in finished) for m in protocol["models"]}
    assert max(counts.values()) - min(counts.values()) <= 1          # the models take turns
    total = protocol["trials"] * len(protocol["models"])
    assert f"{len(finished)} of the {total} planned trials" in (TUNING / "README.md").read_text()


ABLATION = ROOT / "results" / "ablation"


def _ablation_rows() -> dict[str, list[dict]]:
    from spacearm_lab import ablation

    rows = {}
    for cell in ablation.CELLS:
        if (ABLATION / cell / "runs.csv").is_file():
            with open(ABLATION / cell / "runs.csv") as f:
                rows[cell] = list(csv.DictReader(f))
    return rows


def test_the_ablation_commits_its_runs_in_plan_order_with_the_tuned_recipe_and_its_cells_switches():
    """Every committed ablation run is the next of its seed-by-seed plan, trained with the multimodal
    SNN's chosen configuration (rank 1) for 3M env steps with its cell's demonstrations and
    curriculum, and evaluated like a study run; the README says how many of the plan are in."""
    from spacearm_lab import ablation, sensitivity, tuning

    args = ablation.parse_args(["--tuned", str(TUNED), "--out", str(ABLATION)])
    planned = [(label.removesuffix(": "), run[2]) for _, run, label in ablation.planned_jobs(args)]
    rows = _ablation_rows()
    done = sorted(((cell, int(r["seed"])) for cell, cell_rows in rows.items() for r in cell_rows), key=planned.index)
    assert done == planned[:len(done)], "the committed runs are not the first of the plan"
    assert f"{len(done)} of the {len(planned)} planned runs" in (ABLATION / "README.md").read_text()
    tuned = tuning.load_tuned(TUNED)
    for cell, cell_rows in rows.items():
        for row in cell_rows:
            run = ROOT / row["run_dir"]
            assert run.parent == ABLATION / cell, row["run_dir"]
            for name in (*study.EXPORTED_RUN_FILES, "hyperparams.yml"):
                assert (run / name).is_file(), (cell, run.name, name)
            assert sensitivity.configuration_rank(run, "snn_multimodal", tuned) == 1, (cell, run.name)
            trained = json.loads((run / "args.json").read_text())
            assert trained["total_timesteps"] == ablation.DEFAULT_BUDGET
            assert trained["curriculum"] == args.cell_args[cell].curriculum
            assert trained["demo_episodes"] == args.cell_args[cell].demo_episodes
            for name in study.EVAL_CONDITIONS:
                evaluated = json.loads((run / f"eval_{name}" / "summary.json").read_text())
                assert evaluated["episodes"] == 100
                assert evaluated["lifted_rate"] == pytest.approx(float(row[f"{name}/lifted_rate"]))


def test_the_ablations_report_is_recomputed_from_its_committed_rows():
    """``ablation.json`` is what :func:`spacearm_lab.ablation.analyze` makes of the committed rows,
    to the last bootstrap draw, and ``ablation.md`` is its table."""
    from spacearm_lab import ablation

    committed = (ABLATION / "ablation.json").read_text()
    report = ablation.analyze(_ablation_rows(), json.loads(committed)["reps"])
    assert json.dumps(report, indent=2) == committed
    args = ablation.parse_args(["--tuned", str(TUNED)])
    assert ablation.to_markdown(report, args) == (ABLATION / "ablation.md").read_text()
