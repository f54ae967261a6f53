"""spacearm_lab.progress: plain lines on a clock, an ETA from the recent pace, nothing when quiet."""

from __future__ import annotations

import io

import pytest

from spacearm_lab.progress import LINE_EVERY_S, RATE_WINDOW_S, JobsProgress, PhaseProgress, mode_of


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_lines_come_every_half_minute_with_the_work_done_and_an_eta():
    clock, out = Clock(), io.StringIO()
    progress = PhaseProgress("demonstrations", 200, "episodes", "lines", stream=out, clock=clock)
    for episode in range(1, 201):
        clock.now = episode * 0.5          # 2 episodes per second
        progress(episode)
    lines = out.getvalue().splitlines()
    assert len(lines) == int(100 / LINE_EVERY_S)   # at 30, 60, 90 s; none at the end (the phase prints its own)
    assert lines[0] == "demonstrations: 60/200 episodes (30%), 0:30 elapsed, ETA 1:10"


def test_the_eta_follows_the_recent_pace_not_the_start():
    clock = Clock()
    progress = PhaseProgress("PPO", 1_000_000, "env steps", "off", clock=clock)
    for second in range(1, 301):            # 1,000 steps/s for 5 min, then 2,000 steps/s
        clock.now = float(second)
        progress(second * 1000)
    for second in range(301, 481):
        clock.now = float(second)
        progress(300_000 + (second - 300) * 2000)
    assert progress.rate() == pytest.approx(2000)   # the last RATE_WINDOW_S seconds only
    assert RATE_WINDOW_S < 180
    assert progress.eta_s() == pytest.approx((1_000_000 - 660_000) / 2000)


def test_a_resumed_phase_counts_its_earlier_work_but_not_in_its_rate():
    clock, out = Clock(), io.StringIO()
    progress = PhaseProgress("PPO", 1000, "env steps", "lines", initial=600, stream=out, clock=clock)
    clock.now = 40.0
    progress(640)
    assert progress.rate() == pytest.approx(1.0) and progress.eta_s() == pytest.approx(360)
    assert out.getvalue().startswith("PPO: 640/1,000 env steps (64%), 0:40 elapsed, ETA 6:00")


def test_off_prints_nothing_and_modes_are_checked(capsys):
    progress = PhaseProgress("warm start", 3, "epochs", "off")
    for epoch in (1, 2, 3):
        progress(epoch)
    progress.close()
    assert capsys.readouterr() == ("", "")
    with pytest.raises(ValueError, match=r"mode must be one of \['auto', 'bar', 'lines', 'off'\]"):
        PhaseProgress("x", 1, "y", "loud")
    assert (mode_of(True, False), mode_of(False, False), mode_of(True, True)) == ("auto", "lines", "off")


def test_a_bar_goes_to_stderr_and_is_closed(capsys):
    with PhaseProgress("evaluation", 4, "episodes", "bar") as progress:
        for done in range(1, 5):
            progress(done)
    err = capsys.readouterr().err
    assert "evaluation: 100%" in err and "4/4 episodes" in err


def test_loading_the_compiled_step_says_so_when_it_takes_long(capsys, monkeypatch):
    from spacearm_lab import recipe

    kwargs = recipe.env_kwargs("multimodal", ("floating",), 1)
    recipe.load_compiled_step(kwargs)                                # compiled or loaded: in this process now
    capsys.readouterr()
    assert 0 < recipe.load_compiled_step(kwargs) < recipe.COMPILE_NOTICE_S
    assert capsys.readouterr().out == ""                             # quick, and silent
    monkeypatch.setattr(recipe, "COMPILE_NOTICE_S", 0.0)             # as the first process after an install
    recipe.load_compiled_step(kwargs, progress="off")
    assert capsys.readouterr().out == ""
    recipe.load_compiled_step(kwargs)
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].startswith("compiling the environment's step for this machine (numba")
    assert printed[1].startswith("compiled the environment's step in ")


def _simulate_jobs(durations: list[float], workers: int):
    """Run jobs of ``durations`` (seconds) ``workers`` at once, in order, on a test clock; after each
    finish yield (the progress, the true seconds left)."""
    clock = Clock()
    progress = JobsProgress("study", len(durations), "runs", workers, clock=clock)
    running, queue, ends = {}, list(enumerate(durations)), []
    while queue and len(running) < workers:
        key, duration = queue.pop(0)
        running[key] = duration
        progress.started(key)
    history = []
    while running:
        key = min(running, key=running.get)
        clock.now = running.pop(key)
        progress.finished(key)
        ends.append(clock.now)
        history.append((progress.eta_s(), clock.now))
        if queue:
            next_key, duration = queue.pop(0)
            running[next_key] = clock.now + duration
            progress.started(next_key)
    return progress, [(eta, ends[-1] - now) for eta, now in history]


def test_the_eta_of_jobs_two_at_once_holds_when_they_finish_in_bunches():
    # runs of 7-9.5 minutes two at once: the finishes come in pairs a minute or two apart
    durations = [60 * m for m in (7.8, 9.5, 8.5, 6.8, 7.3, 8.3, 8.1, 8.8, 7.4, 8.9, 7.6, 8.2)]
    progress, estimates = _simulate_jobs(durations, workers=2)
    assert progress.done == 12 and progress.line().startswith("study: 12/12 runs (100%)")
    whole, run = estimates[0][1], sum(durations) / len(durations)
    for eta, left in estimates[:-1]:
        assert abs(eta - left) <= run / 2, (eta, left)                 # never half a run off
        if left >= whole / 4:
            assert eta == pytest.approx(left, rel=0.2), (eta, left)    # within 20 % until the last quarter
    assert "ETA" not in progress.line()


def test_one_worker_charges_each_queued_job_the_mean_duration():
    clock = Clock()
    progress = JobsProgress("study", 4, "runs", 1, clock=clock)
    assert progress.eta_s() is None and progress.line() == "study: 0/4 runs (0%), 0:00 elapsed"
    progress.started("a")
    clock.now = 100.0
    progress.finished("a")
    progress.started("b")
    clock.now = 130.0
    assert progress.eta_s() == pytest.approx(70 + 2 * 100)        # b has 70 s left, two queued at 100 s
    assert progress.line() == "study: 1/4 runs (25%), 2:10 elapsed, ETA 4:30"


def test_after_a_timeout_the_eta_is_the_running_jobs_and_a_failed_job_is_not_done():
    clock = Clock()
    progress = JobsProgress("sweep", 10, "trials", 2, initial=3, clock=clock)
    for key in ("a", "b"):
        progress.started(key)
    clock.now = 60.0
    progress.finished("a")
    progress.failed("b")
    assert progress.done == 4
    progress.started("held")
    progress.skipped("held")                                       # another process holds it: no duration
    assert progress.done == 5
    progress.started("c")
    progress.stop_starting()
    clock.now = 90.0
    assert progress.eta_s() == pytest.approx((60 - 30) / 2)       # only c, half its mean left, on 2 workers
    progress.finished("c", done=6)
    assert progress.eta_s() is None and progress.line() == "sweep: 6/10 trials (60%), 1:30 elapsed"
    with pytest.raises(ValueError, match="workers must be at least 1, got 0"):
        JobsProgress("study", 3, "runs", 0)
