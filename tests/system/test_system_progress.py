"""The progress line tells the truth: a run that ends when its test is done shows no percentage that
would stop short, and every shown progress ends with where the run stopped."""

from __future__ import annotations

from elisa_twin.sim import loop


def _progress(monkeypatch, open_end):
    clock = iter([0.0, 3.0, 6.0])                          # built at 0 s, one update at 3 s, closed at 6 s
    monkeypatch.setattr(loop.time, "perf_counter", lambda: next(clock))
    return loop.Progress(20.0, True, open_end=open_end)


def test_open_ended_run_shows_at_most_and_ends_with_done(monkeypatch, capsys):
    bar = _progress(monkeypatch, open_end=True)
    bar.update(4.5, "loading")
    bar.close(13.2, "done")
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith("sim    4.50 s of at most 20.00 s") and "%" not in lines[0]
    assert "phase loading (4/8)" in lines[0] and "1.50x real time" in lines[0]
    assert lines[-1] == "done: 13.20 s simulated in 6.0 s (2.20x real time), phase done"


def test_fixed_duration_run_shows_its_fraction(monkeypatch, capsys):
    bar = _progress(monkeypatch, open_end=False)
    bar.update(5.0, "braking")
    bar.close(20.0, "braking")
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith("[#######") and " 25.0%" in lines[0]
    assert lines[-1].startswith("done: 20.00 s simulated")
