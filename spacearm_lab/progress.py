"""Progress of a run's phases (demonstrations, warm start, PPO, evaluation): a bar, lines, or nothing.

Every phase that takes longer than a few seconds reports through one :class:`PhaseProgress`:

* ``"bar"``: a ``tqdm`` bar on stderr, with this module's ETA;
* ``"lines"``: a plain line on stdout every :data:`LINE_EVERY_S` seconds and one at the end (for
  logs, pipes and CI, where a bar's carriage returns are noise);
* ``"off"``: nothing (``--quiet``).

``"auto"`` is ``"bar"`` when stderr is a terminal, else ``"lines"``.

The ETA is the work left over the rate of the last :data:`RATE_WINDOW_S` seconds (the whole
phase until that much time has passed): a phase whose pace changes (PPO's rollouts slow down as
episodes get longer) is estimated from its present pace, not its start's.

A study's runs or a sweep's trials, several at once and minutes each, report through
:class:`JobsProgress` instead: they finish in bunches, so a rate over recent finishes swings
with them; its ETA charges each job the mean duration of those finished.
"""

from __future__ import annotations

import sys
import time
from collections import deque
from collections.abc import Callable
from typing import TextIO

#: Allowed ``mode`` values.
MODES = ("auto", "bar", "lines", "off")
#: Seconds between two plain progress lines.
LINE_EVERY_S = 30.0
#: Seconds of recent progress the rate (and so the ETA) is measured over. Replayed through
#: ``benchmarks/eta_replay.py --windows 60,120,240``, the main job from a fresh clone on a quiet
#: machine: after the first minute the ETA was 17 % early to 5 % late over one minute, 15 % early to
#: 3 % late over two, 13 % early to 3 % late over four (docs/getting-started.md); two minutes
#: follows a pace that changes sooner than four.
RATE_WINDOW_S = 120.0


def mode_of(progress: bool, quiet: bool) -> str:
    """The mode of a script's ``--progress/--no-progress`` and ``--quiet``: ``"off"`` when quiet, else
    ``"auto"`` with progress, ``"lines"`` without."""
    return "off" if quiet else "auto" if progress else "lines"


def _clock_text(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}" if seconds >= 3600 \
        else f"{seconds // 60}:{seconds % 60:02d}"


def _line_head(phase: str, done: int, total: int, unit: str, elapsed: float, eta: float | None) -> str:
    """The start of a progress line: ``study: 4/12 runs (33%), 16:32 elapsed, ETA 30:10`` (no ETA once done)."""
    share = f" ({done / total:.0%})" if total else ""
    return (f"{phase}: {done:,}/{total:,} {unit}{share}, {_clock_text(elapsed)} elapsed"
            + (f", ETA {_clock_text(eta)}" if eta is not None and done < total else ""))


class PhaseProgress:
    """One phase's progress: call it with the work done so far (absolute, in ``unit``).

    :param phase: the phase's name, the start of each line (``"demonstrations"``).
    :param total: the work of the whole phase (episodes, epochs, env steps).
    :param unit: the unit's name in the lines (``"episodes"``).
    :param mode: one of :data:`MODES`.
    :param initial: work already done before this process (a resumed run), counted in the lines
        but not in the rate.
    :param clock: seconds (``time.perf_counter``; a test passes its own).
    :param rate_window_s: seconds of recent progress the rate is measured over
        (:data:`RATE_WINDOW_S`; ``benchmarks/eta_replay.py`` replays others).
    """

    def __init__(self, phase: str, total: int, unit: str, mode: str = "auto", initial: int = 0,
                 stream: TextIO | None = None, clock: Callable[[], float] = time.perf_counter,
                 rate_window_s: float = RATE_WINDOW_S) -> None:
        if mode not in MODES:
            raise ValueError(f"mode must be one of {list(MODES)}, got {mode!r}")
        if mode == "auto":
            mode = "bar" if sys.stderr.isatty() else "lines"
        self.phase, self.total, self.unit, self.mode = phase, int(total), unit, mode
        self.done = int(initial)
        self._clock = clock
        self._rate_window_s = rate_window_s
        self._start = clock()
        self._samples: deque[tuple[float, int]] = deque([(self._start, self.done)])
        self._last_line = self._start
        self._stream = stream if stream is not None else sys.stdout
        self._bar = None
        if mode == "bar":
            from tqdm import tqdm

            self._bar = tqdm(total=self.total, initial=self.done, desc=phase, unit=f" {unit}", dynamic_ncols=True,
                             bar_format="{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt}{unit} "
                                        "[{elapsed}{postfix}]", leave=True)

    # ------------------------------------------------------------------ estimates
    def rate(self) -> float | None:
        """Work per second over the last ``rate_window_s`` seconds (``None`` before any)."""
        (t0, d0), (t1, d1) = self._samples[0], self._samples[-1]
        return (d1 - d0) / (t1 - t0) if t1 > t0 and d1 > d0 else None

    def eta_s(self) -> float | None:
        """Seconds left at :meth:`rate` (``None`` before any progress)."""
        rate = self.rate()
        return None if rate is None else max(self.total - self.done, 0) / rate

    def line(self) -> str:
        """The plain progress line of now."""
        rate = self.rate()
        return (_line_head(self.phase, self.done, self.total, self.unit, self._clock() - self._start, self.eta_s())
                + (f", {rate:,.0f} {self.unit}/s" if rate is not None and rate >= 10 else ""))

    # ------------------------------------------------------------------ reporting
    def __call__(self, done: int) -> None:
        """Record that ``done`` (absolute) of the phase's work is done."""
        now = self._clock()
        previous, self.done = self.done, int(done)
        self._samples.append((now, self.done))
        while len(self._samples) > 2 and now - self._samples[1][0] >= self._rate_window_s:
            self._samples.popleft()
        if self._bar is not None:
            self._bar.update(self.done - previous)
            eta = self.eta_s()
            self._bar.set_postfix_str(f"ETA {_clock_text(eta)}" if eta is not None else "", refresh=False)
        elif self.mode == "lines" and now - self._last_line >= LINE_EVERY_S and self.done < self.total:
            self._last_line = now
            print(self.line(), file=self._stream, flush=True)

    def close(self) -> None:
        """End the phase (the bar closed; in ``"lines"`` mode no closing line: the phase prints its own)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> PhaseProgress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class JobsProgress:
    """Progress of ``total`` jobs run up to ``workers`` at once (a study's runs, a sweep's trials).

    The ETA charges every job the mean duration ``D`` of the jobs finished in this process: a
    running job has ``D`` minus its age left (none when older), a queued one ``D``, and the work
    left is shared by the workers. Durations are measured from :meth:`started` to :meth:`finished`,
    so a job that waited for a worker is not charged its wait.

    :param phase: the start of each line (``"study"``).
    :param total: the jobs of the whole phase, those done before this process included.
    :param unit: the jobs' name in the lines (``"runs"``).
    :param workers: jobs at once.
    :param initial: jobs done before this process.
    :param clock: seconds (``time.perf_counter``; a test passes its own).
    """

    def __init__(self, phase: str, total: int, unit: str, workers: int, initial: int = 0,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        if workers < 1:
            raise ValueError(f"workers must be at least 1, got {workers}")
        self.phase, self.total, self.unit, self.workers = phase, int(total), unit, int(workers)
        self.done = int(initial)
        self._clock = clock
        self._start = clock()
        self._running: dict[object, float] = {}
        self._durations: list[float] = []
        self._starting = True

    def started(self, key: object) -> None:
        """Job ``key`` started now."""
        self._running[key] = self._clock()

    def finished(self, key: object, done: int | None = None) -> None:
        """Job ``key`` finished now (a key never :meth:`started` counts as done, with no duration).

        :param done: the jobs done now, when the caller counts them (one more than before if ``None``)
        """
        began = self._running.pop(key, None)
        if began is not None:
            self._durations.append(self._clock() - began)
        self.done = self.done + 1 if done is None else int(done)

    def skipped(self, key: object) -> None:
        """Job ``key`` ended at once without its work (another process holds it): done, its
        duration not counted in the mean."""
        self._running.pop(key, None)
        self.done += 1

    def failed(self, key: object) -> None:
        """Job ``key`` ended without counting as done (it failed and is to be run again)."""
        self._running.pop(key, None)

    def stop_starting(self) -> None:
        """No queued job will start (a ``--timeout`` passed): the ETA is that of the running ones."""
        self._starting = False

    def eta_s(self) -> float | None:
        """Seconds until the jobs that will run are done (``None`` before a job has finished here)."""
        if not self._durations or not (self._starting or self._running):
            return None
        mean = sum(self._durations) / len(self._durations)
        now = self._clock()
        queued = max(self.total - self.done - len(self._running), 0) if self._starting else 0
        left = queued * mean + sum(max(mean - (now - began), 0.0) for began in self._running.values())
        return left / self.workers

    def line(self) -> str:
        """The progress line of now: ``study: 4/12 runs (33%), 16:32 elapsed, ETA 30:10``."""
        return _line_head(self.phase, self.done, self.total, self.unit, self._clock() - self._start, self.eta_s())


def sb3_progress_callback(total_timesteps: int, mode: str):
    """An SB3 callback that reports PPO's env steps (the run's count, a resumed run's earlier steps
    included) to a :class:`PhaseProgress` at every rollout's end, and closes it when training ends."""
    from stable_baselines3.common.callbacks import BaseCallback

    class PPOProgress(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.progress: PhaseProgress | None = None

        def _on_training_start(self) -> None:
            self.progress = PhaseProgress("PPO", total_timesteps, "env steps", mode, initial=self.model.num_timesteps)

        def _on_rollout_end(self) -> None:
            self.progress(self.model.num_timesteps)

        def _on_step(self) -> bool:
            return True

        def _on_training_end(self) -> None:
            self.progress.close()

    return PPOProgress()
