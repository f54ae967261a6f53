"""sb3_snn.checkpoints: atomic writes, complete checkpoints only, and the run they belong to."""

from __future__ import annotations

import errno
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from conftest import held_by_another_process
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

import sb3_snn  # noqa: F401
from sb3_snn import checkpoints


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "model.zip"
    target.write_bytes(b"complete")

    def crash(tmp):
        with open(tmp, "wb") as f:
            f.write(b"half")
        raise KeyboardInterrupt  # a Ctrl-C in the middle of a save

    with pytest.raises(KeyboardInterrupt):
        checkpoints.atomic_write(target, crash)
    assert target.read_bytes() == b"complete"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.zip"]


def test_an_atomic_write_has_the_permissions_of_a_plain_one(tmp_path):
    import os

    plain = tmp_path / "plain"
    plain.write_bytes(b"x")
    written = checkpoints.atomic_write(tmp_path / "atomic", lambda tmp: Path(tmp).write_bytes(b"x"))
    assert os.stat(written).st_mode == os.stat(plain).st_mode


@pytest.fixture
def model():
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]))
    return PPO("SNNPolicy", venv, n_steps=32, batch_size=32, n_epochs=1, policy_kwargs={"hidden_sizes": [8]},
               device="cpu", seed=0)


def test_checkpoints_are_complete_only_with_their_manifest_and_files(model, tmp_path):
    saved = checkpoints.save(model, tmp_path, "run-a", {"seed": 0}, {"curriculum": {"stage": 2}})
    assert saved.steps == 0 and saved.manifest["curriculum"] == {"stage": 2}
    assert [c.steps for c in checkpoints.complete(tmp_path)] == [0]
    model.learn(64)
    newer = checkpoints.save(model, tmp_path, "run-a", {"seed": 0})
    newer.vecnormalize.write_bytes(b"")          # as a kill in the middle of its write would leave it
    assert checkpoints.latest(tmp_path, "run-a", {"seed": 0}).steps == 0
    loaded = checkpoints.load_vec_normalize(saved.vecnormalize, model.observation_space, model.action_space)
    assert loaded.obs_rms.mean.shape == (3,)


def test_latest_refuses_another_runs_or_other_arguments_checkpoint(model, tmp_path):
    checkpoints.save(model, tmp_path, "run-a", {"seed": 0, "policy": "snn"})
    with pytest.raises(checkpoints.CheckpointMismatch, match="belongs to run 'run-a'"):
        checkpoints.latest(tmp_path, "run-b")
    with pytest.raises(checkpoints.CheckpointMismatch, match="policy: 'snn' -> 'ann'"):
        checkpoints.latest(tmp_path, "run-a", {"seed": 0, "policy": "ann"})
    assert checkpoints.latest(tmp_path / "empty") is None


def test_the_callback_saves_every_interval(model, tmp_path):
    callback = checkpoints.AtomicCheckpointCallback(32, tmp_path, "run-a", {})
    model.learn(96, callback=callback)
    assert [c.steps for c in checkpoints.complete(tmp_path)] == [32, 64, 96]
    with pytest.raises(ValueError, match="every must be an int >= 1"):
        checkpoints.AtomicCheckpointCallback(0, tmp_path, "run-a", {})


def test_the_callback_can_keep_only_the_newest_checkpoints(model, tmp_path):
    model.learn(96, callback=checkpoints.AtomicCheckpointCallback(32, tmp_path, "run-a", {}, keep=1))
    assert [c.steps for c in checkpoints.complete(tmp_path)] == [96]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model_96_steps.json", "model_96_steps.zip",
                                                          "model_vecnormalize_96_steps.pkl"]
    with pytest.raises(ValueError, match="keep must be an int >= 1 or None"):
        checkpoints.AtomicCheckpointCallback(32, tmp_path, "run-a", {}, keep=0)


def test_a_held_folder_is_refused_to_others_and_freed_when_its_process_dies(tmp_path):
    """checkpoints.held: several processes share a queue of runs; a killed holder frees its run; the
    holder is named; a process that holds a folder may ask for it again (the study, then training)."""
    import os
    import time

    with checkpoints.held(tmp_path / "run") as first, checkpoints.held(tmp_path / "run") as second:
        assert first and second
        assert checkpoints.holder(tmp_path / "run").startswith(f"pid {os.getpid()} on host ")
    with checkpoints.held(tmp_path / "run") as again:
        assert again
    with held_by_another_process(tmp_path / "run") as holder:
        with checkpoints.held(tmp_path / "run") as mine:
            assert not mine
        assert checkpoints.holder(tmp_path / "run").startswith(f"pid {holder.pid} on host ")
    time.sleep(0.1)
    with checkpoints.held(tmp_path / "run") as mine:
        assert mine


def test_a_damaged_newest_checkpoint_is_reported_and_skipped(model, tmp_path):
    model.learn(64, callback=checkpoints.AtomicCheckpointCallback(32, tmp_path, "run-a", {}))
    newest = checkpoints.complete(tmp_path)[-1]
    newest.model.write_bytes(newest.model.read_bytes()[:-100])     # truncated, as by a full disk
    with pytest.warns(UserWarning, match=f"skipping a damaged checkpoint: {newest.model}"):
        assert checkpoints.latest(tmp_path, "run-a").steps == 32
    stats = checkpoints.complete(tmp_path)[0].vecnormalize
    stats.write_bytes(stats.read_bytes()[:10])
    with pytest.warns(UserWarning) as warned:
        assert checkpoints.latest(tmp_path, "run-a") is None
    assert [str(w.message).split(": ", 1)[1].split(" ")[0] for w in warned] == [str(newest.model), str(stats)]


def test_a_manifest_names_only_files_beside_it(model, tmp_path):
    folder = tmp_path / "checkpoints"
    saved = checkpoints.save(model, folder, "run-a", {})
    (tmp_path / "final_model.zip").write_bytes(saved.model.read_bytes())
    manifest = json.loads((folder / f"model_{saved.steps}_steps.json").read_text())
    manifest["files"] = ["../final_model.zip"]
    (folder / f"model_{saved.steps}_steps.json").write_text(json.dumps(manifest))
    assert checkpoints.complete(folder) == [] and checkpoints.latest(folder) is None


def test_temporary_files_of_a_killed_write_are_removed(tmp_path):
    (tmp_path / ".model_64_steps.zip.abc.tmp").write_bytes(b"")
    (tmp_path / "model_64_steps.zip").write_bytes(b"kept")
    assert [p.name for p in checkpoints.remove_temporary_files(tmp_path)] == [".model_64_steps.zip.abc.tmp"]
    assert [p.name for p in tmp_path.iterdir()] == ["model_64_steps.zip"]


def test_a_failed_write_names_the_file(tmp_path):
    def full_disk(tmp):
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(OSError, match=rf"No space left on device \(writing {tmp_path / 'model.zip'}\)"):
        checkpoints.atomic_write(tmp_path / "model.zip", full_disk)
    assert list(tmp_path.iterdir()) == []


def test_prune_keeps_at_least_one(tmp_path):
    for keep in (0, -1, 1.5):
        with pytest.raises(ValueError, match="keep must be an int >= 1"):
            checkpoints.prune(tmp_path, keep)


def test_json_files_hold_only_json(tmp_path):
    """What JSON cannot hold is converted as documented, or refused naming the entry; never a string of it."""
    data = {"tags": {"b", "a"}, "pair": (1, 2), "out": tmp_path, "n": np.int64(3), "x": np.float32(0.5),
            "rates": np.array([0.25, np.nan]), "loss": float("nan"), "gain": float("inf"), "ok": np.bool_(True)}
    checkpoints.save_json(data, tmp_path / "a.json")
    assert checkpoints.load_json(tmp_path / "a.json") == {
        "tags": ["a", "b"], "pair": [1, 2], "out": str(tmp_path), "n": 3, "x": 0.5, "rates": [0.25, None],
        "loss": None, "gain": None, "ok": True}
    with pytest.raises(TypeError, match=r"data\['nested'\]\['f'\] is a function"):
        checkpoints.save_json({"nested": {"f": lambda: 0}}, tmp_path / "b.json")
    assert not (tmp_path / "b.json").exists()
    (tmp_path / "cut.json").write_text('{"a": ')
    with pytest.raises(ValueError, match="cut.json: not readable as JSON"):
        checkpoints.load_json(tmp_path / "cut.json")
