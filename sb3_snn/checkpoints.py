"""Checkpoints that a kill cannot corrupt, and that know which run they belong to.

SB3's ``CheckpointCallback`` writes ``model_<n>_steps.zip`` and the ``VecNormalize`` pickle in
place, so a kill during a save leaves a truncated file that a resume then loads. Here each file is
written beside its destination and moved into place with ``os.replace`` (atomic on POSIX and
Windows), and a checkpoint is complete only when its manifest, written last, exists:

.. code-block:: text

    <folder>/model_<n>_steps.zip                 the model (SB3 zip)
    <folder>/model_vecnormalize_<n>_steps.pkl    the VecNormalize statistics, if any
    <folder>/model_<n>_steps.json                the manifest: run id, steps, the run's identity

:func:`latest` returns the newest complete checkpoint, ignoring partial ones and leftover
temporary files, and refuses (``CheckpointMismatch``) one that belongs to another run.
:func:`held` lets several processes share a queue of runs: each takes a run's folder or leaves it.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import pickle
import re
import socket
import tempfile
import time
import warnings
import zipfile
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

try:
    import fcntl
except ImportError:   # Windows: no advisory locks, one process per output folder there
    fcntl = None

from stable_baselines3.common.callbacks import BaseCallback

#: File-name prefix of the checkpoints.
PREFIX = "model"
_MANIFEST = re.compile(rf"^{PREFIX}_(\d+)_steps\.json$")


class CheckpointMismatch(ValueError):
    """A checkpoint (or run folder) belongs to another run, or to other arguments."""


def atomic_write(path: Path, write: Callable[[str], None]) -> Path:
    """Call ``write(tmp_path)`` for a temporary file beside ``path``, then move it onto ``path``.

    A failure or a kill before the move leaves ``path`` as it was (and at worst a ``.tmp`` file, which
    :func:`remove_temporary_files` removes). An ``OSError`` (a full disk, say) names ``path``.
    """
    path = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=TEMPORARY_SUFFIX, dir=path.parent)
    except OSError as error:
        raise OSError(error.errno, f"{error.strerror} (writing {path})") from error
    os.close(fd)
    try:
        write(tmp)
        with open(tmp, "rb+") as f:  # flushed to disk before it takes the name
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it private (0600); a saved file is not
        os.replace(tmp, path)
    except OSError as error:
        if error.errno is None or str(path) in str(error):
            raise
        raise OSError(error.errno, f"{error.strerror or error} (writing {path})") from error
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


#: The suffix of :func:`atomic_write`'s temporary files.
TEMPORARY_SUFFIX = ".tmp"


def remove_temporary_files(folder: Path) -> list[Path]:
    """Remove the temporary files that a killed :func:`atomic_write` left in ``folder``; the ones removed.

    Call it only while holding the folder (:func:`held`): another writer's file in progress would go too.
    """
    folder = Path(folder)
    stale = sorted(folder.glob(f".*{TEMPORARY_SUFFIX}")) if folder.is_dir() else []
    for path in stale:
        path.unlink(missing_ok=True)
    return stale


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def save_model(model: Any, path: Path) -> Path:
    """``model.save`` to ``path`` (a ``.zip``), atomically (SB3 keeps the temporary file's ``.tmp`` suffix)."""
    return atomic_write(Path(path), model.save)


def to_json_value(value: Any, where: str = "data") -> Any:
    """``value`` as plain JSON data: mappings (string keys), lists, strings, finite numbers, bools and
    ``None``. Tuples become lists, sets sorted lists, paths strings, numpy scalars and arrays Python
    numbers and lists; NaN and infinities (which JSON cannot hold) become ``None``.

    :raises TypeError: naming the entry (``where``, e.g. ``data['energy']``) of any other type
    """
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, Mapping):
        return {str(k): to_json_value(v, f"{where}[{k!r}]") for k, v in value.items()}
    if isinstance(value, (set, frozenset)):
        value = sorted(value, key=repr)
    if isinstance(value, (list, tuple)):
        return [to_json_value(v, f"{where}[{i}]") for i, v in enumerate(value)]
    raise TypeError(f"{where} is a {type(value).__name__}, which JSON cannot hold: {value!r}")


def save_json(data: Mapping[str, Any], path: Path) -> Path:
    """``data`` as indented JSON at ``path``, atomically (converted by :func:`to_json_value`; NaN and
    infinities are written as ``null``)."""
    text = json.dumps(to_json_value(data), indent=2, allow_nan=False)
    return atomic_write(Path(path), lambda tmp: Path(tmp).write_text(text))


def load_json(path: str | os.PathLike) -> Any:
    """The JSON data in ``path``.

    :raises ValueError: naming the file, when it is missing or not valid JSON (a write cut short)
    """
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise ValueError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{path}: not readable as JSON ({type(error).__name__}: {error})") from None


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@dataclass(frozen=True)
class Checkpoint:
    """One complete checkpoint: its step count, files and manifest."""

    steps: int
    model: Path
    vecnormalize: Path | None
    manifest: dict[str, Any]


def save(model: Any, folder: Path, run_id: str, identity: Mapping[str, Any],
         extra: Mapping[str, Any] | None = None) -> Checkpoint:
    """Write a checkpoint of ``model`` (and its ``VecNormalize``, if it has one) at its step count.

    :param run_id: the run this checkpoint belongs to.
    :param identity: what must match for a resume (the run's arguments that change what is trained).
    :param extra: anything else to record in the manifest (e.g. the curriculum state).
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    steps = int(model.num_timesteps)
    model_path = save_model(model, folder / f"{PREFIX}_{steps}_steps.zip")
    stats_path = None
    vec_normalize = model.get_vec_normalize_env()
    if vec_normalize is not None:
        stats_path = atomic_write(folder / f"{PREFIX}_vecnormalize_{steps}_steps.pkl", vec_normalize.save)
    files = [model_path] + ([stats_path] if stats_path else [])
    manifest = {"run_id": run_id, "steps": steps, "identity": dict(identity), **(extra or {}),
                "files": [f.name for f in files], "sha256": {f.name: _sha256(f) for f in files}}
    save_json(manifest, folder / f"{PREFIX}_{steps}_steps.json")
    return Checkpoint(steps, model_path, stats_path, manifest)


def complete(folder: Path) -> list[Checkpoint]:
    """The complete checkpoints in ``folder``, oldest first (partial ones are skipped)."""
    found = []
    for path in Path(folder).glob(f"{PREFIX}_*_steps.json"):
        match = _MANIFEST.match(path.name)
        if not match:
            continue
        try:
            manifest = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError):
            continue
        names = manifest.get("files", [])
        if not isinstance(names, list) or not all(isinstance(n, str) and n == Path(n).name and n not in ("", ".", "..")
                                                  for n in names):
            continue   # a manifest may name only files beside it
        files = [Path(folder) / name for name in names]
        if not files or not all(f.is_file() and f.stat().st_size > 0 for f in files):
            continue
        stats = next((f for f in files if f.suffix == ".pkl"), None)
        found.append(Checkpoint(int(match.group(1)), files[0], stats, manifest))
    return sorted(found, key=lambda c: c.steps)


def corruption(checkpoint: Checkpoint) -> str | None:
    """What is wrong with a complete checkpoint's files (a digest that differs from its manifest's, a
    zip that does not read), or ``None``."""
    digests = checkpoint.manifest.get("sha256", {})
    for path in (checkpoint.model, checkpoint.vecnormalize):
        if path is None:
            continue
        if path.name in digests:
            if _sha256(path) != digests[path.name]:
                return f"{path} is not the file its manifest was written for (truncated or changed)"
        elif path.suffix == ".zip":
            try:
                with zipfile.ZipFile(path) as archive:
                    if archive.testzip() is not None:
                        return f"{path} is a damaged zip"
            except (zipfile.BadZipFile, OSError) as error:
                return f"{path} does not read as a zip ({error})"
    return None


def latest(folder: Path, run_id: str | None = None, identity: Mapping[str, Any] | None = None) -> Checkpoint | None:
    """The newest complete and intact checkpoint in ``folder`` (``None`` if there is none). A damaged
    one (:func:`corruption`) is reported by path in a warning and skipped for the one before.

    :raises CheckpointMismatch: if it belongs to another ``run_id`` or its identity differs from
        ``identity`` (the message lists the arguments that differ).
    """
    checkpoints = complete(folder)
    while checkpoints and (problem := corruption(checkpoints[-1])) is not None:
        warnings.warn(f"skipping a damaged checkpoint: {problem}", stacklevel=2)
        checkpoints.pop()
    if not checkpoints:
        return None
    newest = checkpoints[-1]
    if run_id is not None and newest.manifest.get("run_id") != run_id:
        raise CheckpointMismatch(f"{newest.model.name} belongs to run {newest.manifest.get('run_id')!r}, "
                                 f"not to this run ({run_id!r})")
    if identity is not None:
        differ = identity_differences(newest.manifest.get("identity", {}), identity)
        if differ:
            raise CheckpointMismatch(f"{newest.model.name} was trained with other arguments: {differ}")
    return newest


def prune(folder: Path, keep: int) -> None:
    """Delete all but the newest ``keep`` complete checkpoints in ``folder`` (manifest first, so a
    kill midway leaves a partial checkpoint that :func:`complete` skips, never a broken one it lists).

    :param keep: an int >= 1
    """
    if isinstance(keep, bool) or not isinstance(keep, int) or keep < 1:
        raise ValueError(f"keep must be an int >= 1, got {keep!r}")
    for old in complete(folder)[:-keep]:
        manifest = Path(folder) / f"{PREFIX}_{old.steps}_steps.json"
        manifest.unlink()
        for path in (old.model, old.vecnormalize):
            if path is not None and path.exists():
                path.unlink()


#: The lock file of a held folder; while held it names its holder (JSON: pid, host, started).
LOCK_NAME = ".lock"
#: The folders this process holds: :func:`held` is re-entrant within a process.
_HELD: set[Path] = set()


@contextmanager
def held(folder: Path) -> Iterator[bool]:
    """Hold a run's folder for this process while the ``with`` block runs; yields whether it got it.

    An advisory lock on ``<folder>/.lock`` (``flock``): another process that asks for the same folder
    gets ``False`` and should leave the run to the holder (:func:`holder` names it); the operating
    system releases the lock when its process ends, however it ends, so a killed run's folder is
    taken over by the next one that asks. A process that holds the folder already gets ``True``
    again (the study holds a run's folder, then trains in it). Where ``fcntl`` does not exist
    (Windows) every call gets ``True``: run one process per folder there.

    .. code-block:: python

        with checkpoints.held(run_dir) as mine:
            if mine:
                train(run_dir)
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    key = folder.resolve()
    if key in _HELD or fcntl is None:
        yield True
        return
    with open(folder / LOCK_NAME, "a+") as lock:   # (not "w": that would erase the holder's name)
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            yield False
            return
        _HELD.add(key)
        lock.seek(0)
        lock.truncate()
        lock.write(json.dumps({"pid": os.getpid(), "host": socket.gethostname(),
                               "started": time.strftime("%Y-%m-%d %H:%M:%S %Z")}))
        lock.flush()
        try:
            yield True
        finally:
            _HELD.discard(key)
            lock.seek(0)
            lock.truncate()
            lock.flush()
            fcntl.flock(lock, fcntl.LOCK_UN)


def holder(folder: Path) -> str:
    """Who holds ``folder`` (``"pid 123 on host h since 2026-12-20 15:00:00 UTC"``), from its lock file."""
    try:
        info = json.loads((Path(folder) / LOCK_NAME).read_text() or "{}")
    except (OSError, json.JSONDecodeError):
        info = {}
    if not info:
        return "another process"
    return f"pid {info.get('pid')} on host {info.get('host')} since {info.get('started')}"


def identity_differences(saved: Mapping[str, Any], wanted: Mapping[str, Any]) -> str:
    """``"name: saved -> wanted, ..."`` for the keys whose values differ (JSON-normalised), or ``""``."""
    norm = json.loads(json.dumps(dict(saved), default=str)), json.loads(json.dumps(dict(wanted), default=str))
    keys = sorted(set(norm[0]) | set(norm[1]))
    return ", ".join(f"{k}: {norm[0].get(k)!r} -> {norm[1].get(k)!r}" for k in keys if norm[0].get(k) != norm[1].get(k))


class AtomicCheckpointCallback(BaseCallback):
    """Every ``every`` env steps (summed over envs), :func:`save` a checkpoint, and one at the end.

    A checkpoint is written at a rollout's start, so the steps it counts are the steps the policy was
    trained on (a checkpoint in the middle of a rollout would count steps whose update never ran); put
    this callback first in a ``CallbackList``, so that it saves before the others act on the new
    rollout. :attr:`trained_steps` is the step count of the last completed update (what an interrupted
    run should save under).

    :param extra: called at each save; returns more manifest entries (e.g. the curriculum state).
    :param keep: keep only the newest ``keep`` complete checkpoints (None: keep all).
    """

    def __init__(self, every: int, folder: Path, run_id: str, identity: Mapping[str, Any],
                 extra: Callable[[], Mapping[str, Any]] | None = None, verbose: int = 0, keep: int | None = None):
        super().__init__(verbose)
        if isinstance(every, bool) or not isinstance(every, int) or every < 1:
            raise ValueError(f"every must be an int >= 1 (env steps), got {every!r}")
        if keep is not None and (isinstance(keep, bool) or not isinstance(keep, int) or keep < 1):
            raise ValueError(f"keep must be an int >= 1 or None, got {keep!r}")
        self.every, self.folder, self.run_id, self.identity = every, Path(folder), run_id, dict(identity)
        self.extra, self.keep = extra, keep
        self._next = 0
        self._saved = -1
        #: The step count of the last completed update (the start of the rollout in progress).
        self.trained_steps = 0

    def _on_training_start(self) -> None:
        self._next = (self.num_timesteps // self.every + 1) * self.every
        self.trained_steps = self._saved = self.num_timesteps

    def _on_rollout_start(self) -> None:
        self.trained_steps = self.num_timesteps
        if self.num_timesteps >= self._next:
            self._save()

    def _on_training_end(self) -> None:
        self.trained_steps = self.num_timesteps
        if self.num_timesteps > self._saved:
            self._save()

    def _save(self) -> None:
        saved = save(self.model, self.folder, self.run_id, self.identity, self.extra() if self.extra else None)
        self._saved = self.num_timesteps
        if self.keep is not None:
            prune(self.folder, self.keep)
        self._next = (self.num_timesteps // self.every + 1) * self.every
        if self.verbose:
            print(f"checkpoint {saved.model.name}")

    def _on_step(self) -> bool:
        return True


def load_sb3_model(path: str | os.PathLike, algorithm: Any = None, device: str = "cpu") -> Any:
    """``algorithm.load(path)`` (SB3's ``PPO`` by default), with an error that names the file.

    :raises ValueError: naming ``path``, when it is missing, a folder, or not a model ``algorithm``
        reads (truncated, empty, another format). Like every SB3 ``.zip``, the file executes code.
    """
    if algorithm is None:
        from stable_baselines3 import PPO as algorithm
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such file" + (" (it is a folder)" if path.is_dir() else ""))
    try:
        return algorithm.load(path, device=device)
    except Exception as error:  # a truncated or foreign zip fails in zipfile, pickle or torch
        raise ValueError(f"{path} is not a readable Stable-Baselines3 {algorithm.__name__} model "
                         f"({type(error).__name__}: {error})") from None


def load_vec_normalize(path: str | os.PathLike, observation_space: Any, action_space: Any) -> Any:
    """``VecNormalize.load`` for statistics alone: attached to a placeholder env of the model's spaces
    (it is never stepped). Like every SB3 ``.pkl``, the file executes code when loaded."""
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    class _Spaces(gym.Env):
        def __init__(self) -> None:
            self.observation_space, self.action_space = observation_space, action_space

        def reset(self, *, seed=None, options=None):  # pragma: no cover (never stepped)
            raise RuntimeError("placeholder env for VecNormalize statistics: not to be stepped")

        def step(self, action):  # pragma: no cover
            raise RuntimeError("placeholder env for VecNormalize statistics: not to be stepped")

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such file" + (" (it is a folder)" if path.is_dir() else ""))
    try:
        with open(path, "rb") as f:
            statistics = pickle.load(f)  # noqa: S301 (SB3's format; the docstring warns)
    except Exception as error:  # a truncated, empty or foreign file fails in many ways inside pickle
        raise ValueError(f"{path}: not readable as VecNormalize statistics ({type(error).__name__}: {error})") from None
    if not isinstance(statistics, VecNormalize):
        raise ValueError(f"{path}: holds a {type(statistics).__name__}, not VecNormalize statistics")
    theirs = getattr(statistics.observation_space, "shape", None)
    if theirs != getattr(observation_space, "shape", None):
        raise ValueError(f"{path}: statistics of observations of shape {theirs}, the model takes "
                         f"{getattr(observation_space, 'shape', None)} (statistics of another observation mode or task?)")
    statistics.set_venv(DummyVecEnv([_Spaces]))
    return statistics
