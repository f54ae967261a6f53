"""Where a batched step's time goes: py-spy samples ``SpaceArmGraspVectorEnv.step`` and this script
sums the samples by phase (physics, control, read-out, rewards, ...).

    pip install py-spy    # a sampling profiler (not a dependency of the package)
    python benchmarks/profile_step.py [--worlds 16] [--threads 1] [--steps 1500]

py-spy samples the running process from outside, so the profile is not slowed down the way
``cProfile`` slows down code made of many small calls. The engine's compiled calls show as the
Python frame that makes them (``_control``, ``_settle``).
"""

from __future__ import annotations

import argparse
import collections
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

#: Phase -> frames (py-spy's ``function (file`` text) whose presence on a stack puts a sample in it,
#: tried in this order.
PHASES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("physics (Batch.step)", ("step (mujoco/batch.py",)),
    ("autoreset (draws, writes, forward)", ("_write_start", "reset (gym_spacearm/engine.py")),
    ("control law and cabin air (compiled)", ("_control (gym_spacearm/engine.py",)),
    ("read-out, frame, rewards, observations (compiled)", ("_settle (gym_spacearm/engine.py",)),
    ("infos", ("_infos",)),
)


def workload(worlds: int, threads: int, steps: int) -> None:
    import numpy as np

    from gym_spacearm.vector import SpaceArmGraspVectorEnv

    env = SpaceArmGraspVectorEnv(worlds, num_threads=threads)
    env.reset(seed=0)
    for action in np.random.default_rng(0).uniform(-1, 1, (steps, worlds, 7)).astype(np.float32):
        env.step(action)


def summarise(raw: Path) -> dict[str, float]:
    """Share of the samples taken inside ``SpaceArmGraspVectorEnv.step``, by phase."""
    total, counts = 0, collections.Counter()
    for line in raw.read_text().splitlines():
        stack, n = line.rsplit(" ", 1)
        if "step (gym_spacearm/vector.py" not in stack:
            continue
        total += int(n)
        phase = next((name for name, frames in PHASES if any(f in stack for f in frames)), "rest of the step")
        counts[phase] += int(n)
    return {"samples": total, **{k: v / total for k, v in counts.most_common()}}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=16)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--steps", type=int, default=1500)
    parser.add_argument("--run", action="store_true", help="run the workload only (what py-spy samples)")
    args = parser.parse_args(argv)
    if args.run:
        workload(args.worlds, args.threads, args.steps)
        return
    if shutil.which("py-spy") is None:
        sys.exit("py-spy is not installed: pip install py-spy")
    with tempfile.TemporaryDirectory() as tmp:
        raw = Path(tmp) / "stacks.txt"
        subprocess.run(["py-spy", "record", "--rate", "200", "--format", "raw", "--output", str(raw), "--",
                        sys.executable, __file__, "--run", "--worlds", str(args.worlds), "--threads",
                        str(args.threads), "--steps", str(args.steps)], check=True, capture_output=True)
        shares = summarise(raw)
    print(f"py-spy, {shares.pop('samples')} samples in SpaceArmGraspVectorEnv.step, N={args.worlds}, "
          f"{args.threads} thread(s)\n\n| phase | share of the step |\n|---|---|")
    for phase, share in shares.items():
        print(f"| {phase} | {share:.1%} |")


if __name__ == "__main__":
    main()
