"""A training run's folder: what it holds, whose run it is, and how a run continues in it.

A run folder (``--out``) holds ``run.json`` (the run's id and identity: every argument that
changes what is trained, with the hyperparameters' content), ``args.json``, the checkpoints
(:mod:`sb3_snn.checkpoints`), the TensorBoard logs in ``tb/``, and when finished the final model,
its statistics and ``summary.json``. :func:`prepare` decides, before any work, whether a run
starts fresh, continues (``resume``) or replaces the one there (``overwrite``).
"""

from __future__ import annotations

import dataclasses
import json
import shutil
import sys
import uuid
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from stable_baselines3.common.utils import get_latest_run_id

from sb3_snn import checkpoints

#: The run folder's copy of the scripted expert's demonstrations (read again by a resumed run).
DEMONSTRATIONS = "demonstrations.npz"
#: What a run folder holds; ``--overwrite`` removes these (and nothing else).
RUN_FILES = ("run.json", "args.json", "summary.json", "final_model.zip", "final_vecnormalize.pkl",
             "checkpoints", "tb", DEMONSTRATIONS)
#: The file that names the run and its identity.
RUN_FILE = "run.json"
#: The checkpoints' folder inside a run folder.
CHECKPOINTS = "checkpoints"
#: The TensorBoard logs' folder inside a run folder.
TENSORBOARD = "tb"


def add_times(path: Path, **seconds: float) -> dict[str, float]:
    """Add ``seconds`` (name -> seconds, e.g. ``wall_s=...``) to the totals kept in the JSON file at
    ``path`` (written atomically; a missing file or name starts at 0) and return the new totals: the
    time a run's or trial's attempts took, in all, over the sessions and retries that made it."""
    totals = {k: float(v) for k, v in checkpoints.load_json(path).items()} if path.is_file() else {}
    for name, value in seconds.items():
        totals[name] = totals.get(name, 0.0) + float(value)
    checkpoints.save_json(totals, path)
    return totals


def identity(args: Any, not_identity: Iterable[str], hyperparams: Mapping[str, Any]) -> dict:
    """What a checkpoint must have been trained with to be resumed: every field of the dataclass
    ``args`` that changes what is trained (not those in ``not_identity``: the budget, the output
    folder, the logging), and the hyperparameters' content (not the file's path), as JSON values."""
    excluded = set(not_identity)
    kept = {k: v for k, v in dataclasses.asdict(args).items() if k not in excluded}
    return json.loads(json.dumps({**kept, "hyperparams": dict(hyperparams)}, default=str))


def resume_command(script: str, argv: list[str] | None) -> str:
    """The command line that continues this run: ``script`` with the same arguments and ``--resume``."""
    given = list(sys.argv[1:] if argv is None else argv)
    given = [a for a in given if a not in ("--resume", "--overwrite")]
    return " ".join([f"python {script}", *given, "--resume"])


def prepare(out: Path, run_identity: dict, resume: bool, overwrite: bool) -> tuple[str, checkpoints.Checkpoint | None]:
    """The run id and the checkpoint to resume from (``None``: a fresh run), after the checks.

    A ``resume`` of a run stopped before its first checkpoint starts that run again, in its folder.

    :raises SystemExit: with a message, for a folder that holds another run without ``overwrite``,
        a ``resume`` where there is no run, or a checkpoint of another run or other arguments.
    """
    run_file = out / RUN_FILE
    if resume:
        if not run_file.is_file():
            raise SystemExit(f"--resume: no checkpoint of a run in {out / CHECKPOINTS} (no run in {out})")
        run = read_run(run_file)
        differ = checkpoints.identity_differences(run["identity"], run_identity)
        if differ:
            raise SystemExit(f"--resume: {out} holds a run with other arguments ({differ}); "
                             "resume it with its own arguments, or start a new run in another --out")
        try:
            found = checkpoints.latest(out / CHECKPOINTS, run["run_id"], run_identity)
        except checkpoints.CheckpointMismatch as error:
            raise SystemExit(f"--resume: {error}") from None
        if found is None:   # stopped before its first checkpoint: nothing to continue, the run starts again
            print(f"--resume: no checkpoint yet in {out / CHECKPOINTS}: the run starts again from step 0")
            _remove([name for name in RUN_FILES if name != RUN_FILE and (out / name).exists()], out)
        return run["run_id"], found
    present = [name for name in RUN_FILES if (out / name).exists()]
    if present and not overwrite:
        raise SystemExit(f"--out {out} already holds a run ({', '.join(present)}): pass --resume to continue "
                         "it or --overwrite to replace it, or choose another --out")
    _remove(present, out)
    out.mkdir(parents=True, exist_ok=True)
    run_id = uuid.uuid4().hex
    checkpoints.save_json({"run_id": run_id, "identity": run_identity}, run_file)
    return run_id, None


def read_run(run_file: Path) -> dict:
    """``run.json``'s content (``run_id``, ``identity``); a ``SystemExit`` names a damaged file."""
    try:
        run = json.loads(Path(run_file).read_text())
        if not isinstance(run.get("run_id"), str) or not isinstance(run.get("identity"), dict):
            raise ValueError("it lacks run_id or identity")
    except (OSError, ValueError) as error:
        raise SystemExit(f"{run_file} is not a run record ({error}): pass --overwrite to start the run again") from None
    return run


def _remove(names: Iterable[str], out: Path) -> None:
    for name in names:
        path = out / name
        shutil.rmtree(path) if path.is_dir() else path.unlink()


def purge_tensorboard_after(tb_folder: Path, tb_log_name: str, step: int) -> None:
    """Mark the TensorBoard run that a resume continues so that TensorBoard drops what the lost
    part of the run logged at ``step`` and after (a ``purge_step`` session event, as PyTorch's
    ``SummaryWriter`` writes it); the continued run then logs each step once."""
    from torch.utils.tensorboard import SummaryWriter

    run_id = get_latest_run_id(str(tb_folder), tb_log_name)
    if run_id > 0:
        SummaryWriter(log_dir=str(tb_folder / f"{tb_log_name}_{run_id}"), purge_step=step).close()
