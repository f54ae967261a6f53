"""The tuner: the search space file, and sweeps on a local Ray with a tiny budget (trials trained,
pruned, continued after the driver or a worker died, none counted twice)."""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml

from sb3_snn import checkpoints
from spacearm_lab import recipe, tuning
from spacearm_lab.search_space import SEARCH_SPACE, load_search_space

ROOT = Path(__file__).resolve().parents[1]
#: The tiny protocol of these tests: 512 env steps (one rollout) per trial over 2 envs, 2 demonstration episodes.
TINY = ["--n-envs", "2", "--demo-episodes", "2", "--checkpoint-every", "256"]


def tiny_space(tmp_path: Path, pruner: dict | None = None, trials: int = 2, budget: int = 512, name="space.yml") -> Path:
    """The shipped search space with a tiny protocol (and ``pruner`` instead of the median rule)."""
    space = yaml.safe_load(SEARCH_SPACE.read_text())
    space["pruner"] = pruner or {"type": "none"}
    space["sampler"] = {"type": "tpe", "n_startup_trials": 2, "seed": 0}
    space["sweep"] = {"trials": trials, "budget": budget, "eval_episodes": 1, "seed_base": 1000, "top": 2,
                      "prune_eval_every": 512, "prune_eval_episodes": 1}
    path = tmp_path / name
    path.write_text(yaml.safe_dump(space, sort_keys=False))   # the shipped order: shared values first
    return path


@pytest.fixture(scope="module")
def local_ray():
    from spacearm_lab import ray_engine

    ray = ray_engine.connect(ray_engine.LOCAL, num_cpus=2)
    yield ray
    ray.shutdown()


# --- the search space --------------------------------------------------------------------------

def test_the_shipped_space_tunes_both_networks_alike_but_their_own_knobs():
    space = load_search_space()
    snn, ann = {p.name for p in space.of("snn")}, {p.name for p in space.of("ann")}
    assert snn - ann == {"num_steps"} and ann <= snn
    assert {"learning_rate", "target_kl", "n_epochs", "batch_size", "log_std", "gamma", "ent_coef", "demo_weight",
            "demo_half_life", "hidden_width"} <= ann
    assert space.sweep["seed_base"] > 9   # the study's seeds 0-9 are never a tuning seed


def test_a_trials_values_land_where_the_space_says():
    space = load_search_space()
    values = {"learning_rate": 1e-4, "target_kl": None, "n_epochs": 7, "batch_size": 128, "gamma": 0.99,
              "ent_coef": 1e-3, "log_std": -1.0, "demo_weight": 0.5, "demo_half_life": 300_000,
              "hidden_width": 64, "num_steps": 2}
    base = recipe.load_hyperparams()
    config, fields = space.apply(values, base, "snn")
    block = config["snn"]
    assert (block["learning_rate"], block["target_kl"], block["n_epochs"], block["batch_size"]) == (1e-4, None, 7, 128)
    assert block["policy_kwargs"]["hidden_sizes"] == [64] and block["policy_kwargs"]["num_steps"] == 2
    assert block["policy_kwargs"]["log_std_init"] == -1.0
    assert fields == {"demo_log_std": -1.0, "demo_weight": 0.5, "demo_half_life": 300_000}
    assert config["ann"] == base["ann"] and base["snn"]["learning_rate"] == 3e-4    # the others and the input untouched
    with pytest.raises(ValueError, match=r"missing \['num_steps'\]"):
        space.apply({k: v for k, v in values.items() if k != "num_steps"}, base, "snn")
    with pytest.raises(ValueError, match=r"unknown \['num_steps'\]"):
        space.apply(values, base, "ann")


@pytest.mark.parametrize("change, message", [
    ({"parameters": {"lr": {"type": "float", "low": 0.0, "high": 1.0, "log": True, "targets": ["ppo.learning_rate"]}}},
     "log-uniform range needs low > 0"),
    ({"parameters": {"lr": {"type": "normal", "low": 0, "high": 1, "targets": ["ppo.learning_rate"]}}},
     r"type must be one of \['float', 'int', 'categorical'\]"),
    ({"parameters": {"w": {"type": "float", "low": 0, "high": 1, "targets": ["train.demo_wieght"]}}},
     "TrainArgs has no field 'demo_wieght'"),
    ({"parameters": {"w": {"type": "float", "low": 0, "high": 1, "targets": ["env.mass"]}}},
     r"kind one of \['ppo', 'policy_kwargs', 'train'\]"),
    ({"parameters": {"w": {"type": "categorical", "choices": [[64, 64]], "targets": ["policy_kwargs.hidden_sizes"]}}},
     "choices must be a non-empty list of numbers"),
    ({"parameters": {"T": {"type": "int", "low": 1, "high": 5, "targets": ["policy_kwargs.num_steps"],
                           "policies": ["lstm"]}}}, r"policies must be a non-empty list among \['snn', 'ann'\]"),
    ({"sweep": {"trials": 0, "budget": 1, "eval_episodes": 1, "seed_base": 0, "top": 1, "prune_eval_every": 1,
                "prune_eval_episodes": 1}},
     "sweep.trials must be an integer >= 1"),
    ({"sweep": {"trials": 1}}, "sweep must set exactly"),
    ({"pruner": {"type": "hyperband"}}, r"pruner.type must be one of \['median', 'threshold', 'none'\]"),
])
def test_a_bad_search_space_is_refused_naming_the_entry(tmp_path, change, message):
    space = yaml.safe_load(SEARCH_SPACE.read_text())
    space.update(change)
    path = tmp_path / "space.yml"
    path.write_text(yaml.safe_dump(space))
    with pytest.raises(ValueError, match=message) as error:
        load_search_space(path)
    assert str(path) in str(error.value)


def test_a_bad_sweep_command_line_exits_2_before_any_work(tmp_path, capsys):
    with pytest.raises(SystemExit) as code:
        tuning.parse_args(["--models", "snn_multimodal", "lstm_multimodal", "--out", str(tmp_path)])
    assert code.value.code == 2 and "--models must be distinct names among" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        tuning.parse_args(["--cpus-per-trial", "0"])
    assert "--cpus-per-trial must be an integer >= 1" in capsys.readouterr().err
    space = tiny_space(tmp_path)
    space.write_text(space.read_text().replace("type: tpe", "type: tpe\n  n_startup_trails: 3"))
    args = tuning.parse_args(["--space", str(space), "--out", str(tmp_path / "sweep")])
    assert tuning.sweep(args) == 2 and "n_startup_trails" in capsys.readouterr().err
    assert not (tmp_path / "sweep").exists()


def test_a_restarted_driver_proposes_what_one_driver_would_have_not_the_first_trials_again(tmp_path):
    """Each trial's sampler is seeded by its number: the configurations of a sweep do not depend on
    how many drivers it took, and a restarted driver does not replay the first driver's draws."""
    space = tiny_space(tmp_path)
    space.write_text(space.read_text().replace("n_startup_trials: 2", "n_startup_trials: 10"))
    one = tuning.StudyBroker(str(tmp_path / "one.journal"), str(space), ["snn_multimodal", "ann_multimodal"])
    straight = [one.ask("snn_multimodal")[1] for _ in range(3)]
    first = tuning.StudyBroker(str(tmp_path / "two.journal"), str(space), ["snn_multimodal", "ann_multimodal"])
    drawn = [first.ask("snn_multimodal")[1] for _ in range(2)]
    restarted = tuning.StudyBroker(str(tmp_path / "two.journal"), str(space), ["snn_multimodal", "ann_multimodal"])
    number, third = restarted.ask("snn_multimodal")
    assert number == 2 and [*drawn, third] == straight
    assert straight[0] != straight[1] != straight[2] != straight[0]
    # trial k of the ANN draws the values it shares with the SNN alike (the random phase)
    ann = one.ask("ann_multimodal")[1]
    assert ann == {k: v for k, v in straight[0].items() if k in ann} and "num_steps" not in ann


# --- sweeps on a local Ray -----------------------------------------------------------------------

def _trials(out: Path) -> list[dict]:
    import csv

    with open(out / "trials.csv") as f:
        return list(csv.DictReader(f))


def test_a_sweep_tunes_every_model_with_the_same_trials_and_continues_without_retraining(tmp_path, local_ray, capsys,
                                                                                           monkeypatch):
    out = tmp_path / "sweep"
    space = tiny_space(tmp_path)
    argv = ["--space", str(space), "--models", "snn_multimodal", "ann_multimodal", "--out", str(out), *TINY]
    assert tuning.main(argv) == 0
    printed = capsys.readouterr().out       # the sweep's own progress after each trial
    assert "sweep: 1/4 trials (25%)" in printed and "sweep: 4/4 trials (100%)" in printed
    rows = _trials(out)
    assert sorted((r["model"], r["trial"], r["state"]) for r in rows) == [
        ("ann_multimodal", "0", "complete"), ("ann_multimodal", "1", "complete"),
        ("snn_multimodal", "0", "complete"), ("snn_multimodal", "1", "complete")]
    for r in rows:   # the trial's run: its seed, its values in its hyperparameters and arguments, its objective
        folder = out / r["run_dir"]               # relative to the sweep's folder, which may move
        assert folder == tuning.trial_dir(out, r["model"], int(r["trial"])) and not Path(r["run_dir"]).is_absolute()
        trained = checkpoints.load_json(folder / "args.json")
        summary = checkpoints.load_json(folder / "summary.json")
        block = recipe.load_hyperparams(folder / "hyperparams.yml")[r["model"].split("_")[0]]
        assert int(r["seed"]) == trained["seed"] == 1000 + int(r["trial"])
        assert float(r["objective"]) == summary["lifted_rate"] and summary["env_steps"] == 512
        assert block["learning_rate"] == float(r["param/learning_rate"])
        assert block["policy_kwargs"]["hidden_sizes"] == [int(r["param/hidden_width"])]
        assert trained["demo_weight"] == float(r["param/demo_weight"]) and trained["eval_episodes"] == 1
        assert trained["torch_threads"] == trained["physics_threads"] == 1   # the one CPU Ray gave the trial
        assert ("num_steps" in block["policy_kwargs"]) == r["model"].startswith("snn")
    tuned = yaml.safe_load((out / "tuned.yml").read_text())
    assert set(tuned) == {"snn_multimodal", "ann_multimodal"}
    for model, chosen in tuned.items():
        mine = [r for r in rows if r["model"] == model]
        best = max(mine, key=lambda r: (float(r["objective"]), -int(r["trial"])))
        assert chosen["trial"] == int(best["trial"]) and len(chosen["top"]) == 2
        assert chosen["hyperparams"] == recipe.load_hyperparams(out / best["run_dir"] / "hyperparams.yml")[model[:3]]
        second = tuning.tuned_configuration(tuned, model, 2)     # the runner-up, for the verdicts' sensitivity
        other = next(r for r in mine if int(r["trial"]) == second["trial"])
        assert second["trial"] != chosen["trial"] and second == chosen["top"][1]
        assert second["hyperparams"] == recipe.load_hyperparams(out / other["run_dir"] / "hyperparams.yml")[model[:3]]
        assert second["train"]["demo_weight"] == float(other["param/demo_weight"])
    assert (out / "trials.png").stat().st_size > 5_000 and (out / "parameters.png").stat().st_size > 5_000
    summary = (out / "tuned.md").read_text()
    assert "| snn_multimodal | 2 | 2 | 0 | 0 |" in summary and "| value | snn_multimodal | ann_multimodal |" in summary
    assert "<!-- --8<-- [start:trials] -->" in summary and "<!-- --8<-- [end:chosen] -->" in summary
    # The report again from the journal alone, without Ray or training: the same table and choice
    table, chosen_file = (out / "trials.csv").read_text(), (out / "tuned.yml").read_text()
    (out / "trials.csv").unlink()
    assert tuning.main(["--out", str(out), "--space", str(space), "--report-only"]) == 0
    assert (out / "trials.csv").read_text() == table and (out / "tuned.yml").read_text() == chosen_file
    assert tuning.main(["--out", str(tmp_path / "none"), "--report-only"]) == 2
    assert "--report-only: no sweep in" in capsys.readouterr().err
    compute = json.loads((out / "compute.json").read_text())
    assert compute["trials"] == {"snn_multimodal": 2, "ann_multimodal": 2}
    assert compute["trials_wall_s"] > compute["ppo_wall_s"] > 0 and compute["trials_core_hours"] > 0
    assert compute["sweep_wall_s"] >= max(float(r["trial_wall_s"]) for r in rows)
    capsys.readouterr()

    # The same command again: every model has its trials, nothing is trained.
    before = {p: p.stat().st_mtime_ns for p in out.rglob("summary.json")}
    assert tuning.main(argv) == 0
    assert "finished so far: snn_multimodal 2, ann_multimodal 2" in capsys.readouterr().out
    assert {p: p.stat().st_mtime_ns for p in out.rglob("summary.json")} == before and len(_trials(out)) == 4
    # Another protocol in the same folder is refused, naming what differs.
    assert tuning.main([*argv, "--budget", "2048"]) == 2
    assert "budget differ" in capsys.readouterr().err

    # A third trial each, with a timeout that has passed when the driver would start them (Optuna's
    # meaning: no trial starts after it, those in flight finish); the same command without it goes on.
    late = iter([0.0, *[100.0] * 1000])
    monkeypatch.setattr(tuning._Driver, "clock", staticmethod(lambda: next(late)))
    assert tuning.main([*argv, "--trials", "3", "--timeout", "1"]) == 0
    stopped = capsys.readouterr().out
    assert len(_trials(out)) == 4
    assert ("--timeout 1 s passed: no more trials started in this run; still to run: snn_multimodal 1, "
            "ann_multimodal 1; continue with the same command") in stopped
    monkeypatch.undo()
    assert tuning.main([*argv, "--trials", "3"]) == 0
    assert sorted(int(r["trial"]) for r in _trials(out) if r["model"] == "snn_multimodal") == [0, 1, 2]
    assert {p: p.stat().st_mtime_ns for p in before} == before      # the first trials were not trained again


def test_a_pruned_trial_stops_early_and_counts_as_finished(tmp_path, local_ray):
    out = tmp_path / "sweep"
    # A floor no tiny run reaches: every trial is pruned at its first report after 512 steps.
    space = tiny_space(tmp_path, pruner={"type": "threshold", "lower": 0.99, "n_warmup_steps": 512}, trials=1,
                       budget=4096)
    assert tuning.main(["--space", str(space), "--models", "ann_unimodal", "--out", str(out), *TINY]) == 0
    (row,) = _trials(out)
    folder = out / row["run_dir"]
    assert row["state"] == "pruned" and row["objective"] == ""
    assert not (folder / "summary.json").exists()
    stopped = checkpoints.load_json(folder / tuning.PRUNED_MARK)["pruned_at_step"]
    assert 512 <= stopped < 4096 and int(row["last_report_step"]) == stopped
    assert yaml.safe_load((out / "tuned.yml").read_text()) in (None, {})   # nothing completed: nothing chosen


def _lock_pid(folder: Path) -> int | None:
    try:
        return json.loads((folder / checkpoints.LOCK_NAME).read_text() or "{}").get("pid")
    except (OSError, json.JSONDecodeError):
        return None


def _first_trial_with_a_checkpoint(out: Path, deadline: float) -> Path:
    while time.monotonic() < deadline:
        for folder in sorted(out.glob("*/trial_*")):
            if checkpoints.complete(folder / "checkpoints") and not (folder / "summary.json").exists() \
                    and _lock_pid(folder):
                return folder
        time.sleep(0.2)
    raise AssertionError(f"no trial in {out} reached a checkpoint in time")


@pytest.mark.slow
def test_a_trial_whose_worker_dies_is_run_again_from_its_checkpoint(tmp_path, local_ray):
    out = tmp_path / "sweep"
    space = tiny_space(tmp_path, trials=1, budget=6144)
    killed: dict[str, object] = {}

    def kill_a_worker() -> None:
        folder = _first_trial_with_a_checkpoint(out, time.monotonic() + 300)
        killed["folder"], killed["pid"] = folder, _lock_pid(folder)
        os.kill(killed["pid"], signal.SIGKILL)

    killer = threading.Thread(target=kill_a_worker, daemon=True)
    killer.start()
    assert tuning.main(["--space", str(space), "--models", "snn_unimodal", "--out", str(out), *TINY]) == 0
    killer.join(5)
    (row,) = _trials(out)
    assert row["state"] == "complete" and out / row["run_dir"] == killed["folder"]
    log = (killed["folder"] / "train.log").read_text()
    assert "resuming from model_" in log
    assert checkpoints.load_json(killed["folder"] / "summary.json")["env_steps"] == 6144


@pytest.mark.slow
@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGINT], ids=["killed", "ctrl-c"])
def test_a_sweep_whose_driver_dies_continues_its_trials_and_counts_each_once(tmp_path, how):
    out = tmp_path / "sweep"
    space = tiny_space(tmp_path, trials=2, budget=6144)
    command = [sys.executable, str(ROOT / "examples" / "tune.py"), "--space", str(space), "--models", "ann_multimodal",
               "--workers", "1", "--out", str(out), *TINY]
    driver = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                              start_new_session=True)
    try:
        orphan = _first_trial_with_a_checkpoint(out, time.monotonic() + 300)
    finally:
        if how == signal.SIGINT:          # Ctrl-C: the driver alone, as a terminal delivers it to the foreground job
            os.kill(driver.pid, signal.SIGINT)
            stderr = driver.communicate(timeout=120)[1]
        with contextlib.suppress(ProcessLookupError):   # after Ctrl-C the driver took its Ray down itself
            os.killpg(driver.pid, signal.SIGKILL)    # the driver and the local Ray it started
        driver.wait()
    if how == signal.SIGINT:
        assert driver.returncode == 130 and "continue with the same command" in stderr, stderr
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "continuing 1 left running" in done.stdout
    rows = _trials(out)
    assert sorted((r["trial"], r["state"]) for r in rows) == [("0", "complete"), ("1", "complete")]
    assert "resuming from model_" in (orphan / "train.log").read_text()
    assert all(checkpoints.load_json(out / r["run_dir"] / "summary.json")["env_steps"] == 6144 for r in rows)


# --- the study on the tuned configurations, its runs as Ray tasks --------------------------------

def _tuned_file(tmp_path: Path) -> Path:
    """A tuned.yml of one model, as examples/tune.py writes it."""
    block = {**recipe.load_hyperparams()["ann"], "learning_rate": 1.0e-4, "n_steps": 64, "batch_size": 64}
    block["policy_kwargs"] = {**block["policy_kwargs"], "hidden_sizes": [32]}
    tuned = {"ann_multimodal": {"trial": 0, "objective": 0.5, "hyperparams": block,
                                "train": {"demo_weight": 0.25, "demo_half_life": 200_000, "demo_log_std": -1.0}}}
    path = tmp_path / "tuned.yml"
    path.write_text(yaml.safe_dump(tuned))
    return path


def test_the_study_refuses_tuning_seeds_and_models_not_tuned(tmp_path, capsys):
    from spacearm_lab import study

    with pytest.raises(SystemExit):
        study.parse_args(["--seeds", "0", "1000"])
    assert "must be distinct seeds in [0, 1000) (from 1000 on, the tuner's)" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        study.parse_args(["--tuned", str(_tuned_file(tmp_path)), "--models", "ann_multimodal", "snn_multimodal"])
    assert "has no configuration of ['snn_multimodal']" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        study.parse_args(["--tuned", str(_tuned_file(tmp_path)), "--models", "ann_multimodal", "--tuned-rank", "2"])
    assert "--tuned-rank: rank must be 1-1 for ann_multimodal" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        study.parse_args(["--tuned-rank", "2"])
    assert "--tuned-rank needs --tuned" in capsys.readouterr().err
    (tmp_path / "bad.yml").write_text("snn_multimodal: 3\n")
    with pytest.raises(SystemExit):
        study.parse_args(["--tuned", str(tmp_path / "bad.yml")])
    assert "maps each model to its 'hyperparams' and 'train'" in capsys.readouterr().err


@pytest.mark.slow   # a minute on 2 cores: two tiny runs, each evaluated in every named condition
def test_the_study_trains_the_tuned_configuration_as_ray_tasks(tmp_path, local_ray, capsys):
    from spacearm_lab import study

    out, tuned = tmp_path / "study", _tuned_file(tmp_path)
    argv = ["--models", "ann_multimodal", "--seeds", "0", "1", "--tuned", str(tuned), "--address", "local", "--no-curriculum",
            "--total-timesteps", "128", "--n-envs", "1", "--trials", "1", "--eval-envs", "1", "--demo-episodes", "1",
            "--checkpoint-every", "64", "--reps", "100", "--out", str(out)]
    assert study.main(argv) == 0
    printed = capsys.readouterr().out
    assert "study: 1/2 runs (50%)" in printed and "study: 2/2 runs (100%)" in printed   # the study's own progress
    chosen = yaml.safe_load(tuned.read_text())["ann_multimodal"]
    for seed in (0, 1):
        run_dir = out / f"ann_multimodal_seed{seed}"
        assert recipe.load_hyperparams(run_dir / "hyperparams.yml")["ann"] == chosen["hyperparams"]
        trained = checkpoints.load_json(run_dir / "args.json")
        assert {k: trained[k] for k in chosen["train"]} == chosen["train"] and trained["seed"] == seed
        assert trained["curriculum"] is False
        assert "demonstrations: 1 expert episodes" in (run_dir / "train.log").read_text()
        spent = checkpoints.load_json(run_dir / study.RUN_TIME)   # the whole run, on the CPU Ray gave it
        assert spent["core_s"] == spent["wall_s"] > checkpoints.load_json(run_dir / "summary.json")["wall_s"]
    import csv

    with open(out / "runs.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["seed"] for r in rows] == ["0", "1"] and all(float(r["run_wall_s"]) > 0 for r in rows)
    # the final policy's action noise: the warm start's log-std, moved by at most what 128 steps of PPO move it
    assert all(float(r["action_std"]) == pytest.approx(math.exp(chosen["train"]["demo_log_std"]), rel=0.05)
               for r in rows)
    assert "2 of 2 runs recorded their whole time" in (out / "stats.md").read_text()
    # the committed form keeps each run's own recipe, and each run says which configuration it trained
    from spacearm_lab import sensitivity

    assert study.main(["--out", str(out), "--export", str(tmp_path / "exported")]) == 0
    for seed in (0, 1):
        copy = tmp_path / "exported" / f"ann_multimodal_seed{seed}"
        assert (copy / "hyperparams.yml").read_text() == (out / copy.name / "hyperparams.yml").read_text()
        assert sensitivity.configuration_rank(copy, "ann_multimodal", tuning.load_tuned(tuned)) == 1
        assert (copy / study.RUN_TIME).read_text() == (out / copy.name / study.RUN_TIME).read_text()


@pytest.mark.slow   # half a minute: two tiny runs on a local Ray
def test_the_study_counts_only_finished_runs_after_its_timeout(tmp_path, local_ray, monkeypatch, capsys):
    """The timeout passes while two runs train: the progress lines count the runs that finished, not
    the one the timeout dropped from the queue."""
    from spacearm_lab import study

    late = iter([0.0, 0.0, *[100.0] * 100])
    monkeypatch.setattr(study, "_clock", lambda: next(late))
    argv = ["--models", "ann_multimodal", "--seeds", "0", "1", "2", "--timeout", "1", "--address", "local", "--workers", "2",
            "--no-curriculum", "--total-timesteps", "128", "--n-envs", "1", "--trials", "1", "--eval-envs", "1",
            "--demo-episodes", "1", "--checkpoint-every", "64", "--reps", "100", "--out", str(tmp_path / "study")]
    assert study.main(argv) == 0
    printed = capsys.readouterr().out
    assert "1 still to run" in printed and "study: 1/3 runs (33%)" in printed and "study: 2/3 runs (67%)" in printed
    assert "3/3" not in printed


@pytest.mark.parametrize("on_ray", [False, True])
def test_the_study_starts_no_run_after_its_timeout(tmp_path, request, monkeypatch, capsys, on_ray):
    """A study in a session of limited length: no run starts once ``--timeout`` has passed (here at
    the first run), it says how many are left, and the same command continues."""
    from spacearm_lab import study

    late = iter([0.0, *[100.0] * 100])
    monkeypatch.setattr(study, "_clock", lambda: next(late))
    if on_ray:
        request.getfixturevalue("local_ray")
    out = tmp_path / "study"
    argv = ["--models", "ann_multimodal", "--seeds", "0", "1", "--timeout", "1", "--out", str(out),
            *(["--address", "local"] if on_ray else [])]
    assert study.main(argv) == 0
    printed = capsys.readouterr().out
    assert "--timeout 1 s passed: no more runs started in this process; 2 still to run" in printed
    assert "no finished run" in printed and not list(out.glob("*_seed*"))
    with pytest.raises(SystemExit):
        study.parse_args(["--timeout", "-1"])
    assert "--timeout must be >= 0" in capsys.readouterr().err


def test_the_parameter_figure_draws_an_off_choice_and_log_ranges(tmp_path):
    rows = [{"model": m, "trial": k, "state": state, "objective": 0.1 * k if state == "complete" else None,
             "last_report": 0.2, "param/target_kl": kl, "param/learning_rate": lr}
            for m in ("snn_multimodal", "ann_multimodal")
            for k, (state, kl, lr) in enumerate([("complete", None, 1e-5), ("complete", 0.05, 3e-4),
                                                 ("pruned", 0.01, 1e-3), ("running", 0.2, 1e-4)])]
    tuning.plot_parameters(rows, tmp_path / "parameters.png")
    assert (tmp_path / "parameters.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "| target_kl | off |" in tuning.tuned_markdown(rows, {"snn_multimodal": {
        "trial": 0, "objective": 0.0, "values": {"target_kl": None, "learning_rate": 1e-5}, "top": []}})
