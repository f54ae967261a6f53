"""How right PPO's ETA was: finished runs' progress replayed through ``spacearm_lab.progress.PhaseProgress``.

    python benchmarks/eta_replay.py runs/snn_multimodal [more run folders ...]

A run's TensorBoard log holds each rollout's end as (wall time, env steps): the moments at which
``train.py``'s PPO progress was updated. Replaying them through :class:`PhaseProgress` with that
clock gives the ETA each progress line showed; the run's real end gives the time that was left.
Prints, per run, the relative error of the ETA (``ETA / time left - 1``) after the first minute and
before the last 30 s, as its range and the share of moments off by more than 20 %, and the pace
(env steps/s) of each minute, whose changes are what no estimate from the past can foresee.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from spacearm_lab.progress import RATE_WINDOW_S, PhaseProgress


def rollout_ends(run: Path) -> tuple[np.ndarray, np.ndarray]:
    """(seconds since the first rollout's end, env steps) of each rollout of ``run``'s TensorBoard log.

    A resumed run writes one events file per attempt: the attempt that wrote the last rollout is
    the one replayed (an earlier attempt's pace belongs to another process)."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    attempts = []
    for path in sorted((run / "tb").rglob("events.out.tfevents.*")):
        accumulator = EventAccumulator(str(path), size_guidance={"scalars": 0})
        accumulator.Reload()
        if "time/fps" in accumulator.Tags()["scalars"]:
            attempts.append(accumulator.Scalars("time/fps"))
    if not attempts:
        raise SystemExit(f"{run}: no PPO rollout in the TensorBoard log under {run / 'tb'}")
    events = max(attempts, key=lambda e: e[-1].step)
    wall = np.array([e.wall_time for e in events])
    return wall - wall[0], np.array([e.step for e in events])


def replay(times: np.ndarray, steps: np.ndarray, window_s: float = RATE_WINDOW_S) -> np.ndarray:
    """Relative ETA errors after the first minute and before the last 30 s, the rate measured over
    ``window_s`` seconds."""
    clock = [0.0]
    progress = PhaseProgress("PPO", int(steps[-1]), "env steps", mode="off", initial=int(steps[0]),
                             clock=lambda: clock[0], rate_window_s=window_s)
    errors = []
    for t, done in zip(times[1:], steps[1:], strict=True):
        clock[0] = float(t)
        progress(int(done))
        left = times[-1] - t
        eta = progress.eta_s()
        if t >= 60 and left >= 30 and eta is not None:
            errors.append(eta / left - 1)
    return np.array(errors)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="finished run folders (train.py --out)")
    parser.add_argument("--windows", default=str(int(RATE_WINDOW_S)),
                        help="rate windows (s) to replay, comma-separated (default: the progress lines' own, "
                             "%(default)s)")
    args = parser.parse_args(argv)
    windows = [float(w) for w in args.windows.split(",")]
    for run in args.runs:
        times, steps = rollout_ends(run)
        for window in windows:
            errors = replay(times, steps, window)
            if not errors.size:
                print(f"{run}: {steps[-1]:,} env steps in {times[-1]:.0f} s: too short to judge an ETA (it is "
                      f"judged after the first minute and before the last 30 s)")
                break
            print(f"{run} (rate over {window:.0f} s): {steps[-1]:,} env steps in {times[-1] / 60:.1f} min; "
                  f"ETA error after the first minute {errors.min():+.0%} to {errors.max():+.0%}, "
                  f"off by more than 20 % at {np.mean(np.abs(errors) > 0.2):.0%} of {len(errors)} updates")
        else:
            minutes = [float(np.ptp(steps[(times >= m) & (times < m + 60)]) / 60)
                       for m in range(0, int(times[-1]) - 59, 60)]
            print("  pace per minute (env steps/s): " + ", ".join(f"{m:,.0f}" for m in minutes))
    return 0


if __name__ == "__main__":
    sys.exit(main())
