"""The compiled inner loop (elisa_twin/sim/compiled_loop.py) against the Python loop it replaces (loop.py,
`Twin(inner_loop="python")`, the reference): every recorded signal, pose, event and the step count
bit for bit, on the landing (aircraft model, E-brake, anti-skid), the sine characterization, the EMA
faults, a protection trip, the ideal HLA and brake, other record / pose periods and the live blocks;
the choice and its fallback; several twins in one process (interleaved, threads, an in-process sweep)."""

from __future__ import annotations

import threading

import numpy as np
import pyarrow.parquet as pq
import pytest

from elisa_twin.sim.loop import Twin
from elisa_twin.io.run import resolve_inputs
from elisa_twin.analysis.sweep import InProcessExecutor


def _run(scenario, duration, sets=None, inner_loop="auto", on_block=None):
    inputs = resolve_inputs(scenario, sets)
    twin = Twin(inputs.rig, inputs.scenario, inner_loop=inner_loop)
    result = twin.run(duration=duration, progress=False, on_block=on_block)
    return twin, result


def assert_same_run(a, b):
    assert list(a.signals) == list(b.signals)
    for name in a.signals:
        assert a.signals[name].tobytes() == b.signals[name].tobytes(), name      # bits, -0.0 included
    assert a.pose_times.tobytes() == b.pose_times.tobytes()
    for body in a.poses:
        assert a.poses[body][0].tobytes() == b.poses[body][0].tobytes(), body
        assert a.poses[body][1].tobytes() == b.poses[body][1].tobytes(), body
    assert a.events == b.events
    assert a.steps == b.steps and a.sim_time == b.sim_time
    assert a.extra == b.extra
    assert a.units == b.units


CASES = {
    # touchdown at 1.83 s, loading by the aircraft model
    "landing-slice": ("landing-dry-55", 2.5, None),
    "sine-5kN-2Hz": ("sine-5kN-2Hz", None, None),
    # braking from 4.8 s: the four EMAs shared, then EMA 1 jammed / unpowered (four integrations)
    "ema-jammed": ("fault-ema-jammed", 6.3, None),
    "ema-unpowered": ("fault-ema-unpowered", 5.6, None),
    # phase a of EMA 3 open from 0.5 s after touchdown: its row of the EMA parameters differs (four integrations)
    "ema-phase-open": ("fault-ema-phase-open", 6.0, None),
    # the plausibility monitor trips, the emergency phase lifts the platform
    "load-cell-stuck-trip": ("fault-load-cell-stuck", None, None),
    "ideal-hla-and-brake": ("landing-dry-55", 5.3, {"hla.model": "ideal", "brake.model": "ideal"}),
    "lagged-ideal-hla": ("landing-dry-55", 2.2, {"hla.model": "ideal", "hla.ideal_lag_time_constant": "5 ms"}),
    # rows every base step and every 3 ms (neither the controller period), poses every 6 ms
    "record-0.1ms": ("sine-5kN-2Hz", 0.25, {"scenario.record_period": "0.1 ms"}),
    "record-3ms": ("sine-5kN-2Hz", 0.5, {"scenario.record_period": "3 ms", "scenario.recording_pose_period": "6 ms"}),
}


@pytest.mark.parametrize("case", list(CASES))
def test_compiled_loop_is_bit_identical_to_the_python_loop(case):
    scenario, duration, sets = CASES[case]
    twin_c, compiled = _run(scenario, duration, sets, inner_loop="compiled")
    twin_p, python = _run(scenario, duration, sets, inner_loop="python")
    assert twin_c.last_inner_loop == "compiled" and twin_p.last_inner_loop == "python"
    assert_same_run(compiled, python)
    if case == "ema-jammed":                  # the fault still acts per EMA
        f = compiled.signals
        assert f["ema1_force"][-1] > 1e3 and np.all(f["ema1_speed"][-200:] == 0.0)
        assert f["ema1_force"][-1] != f["ema2_force"][-1]
    if case == "load-cell-stuck-trip":
        assert any(e.startswith("trip_") for e in compiled.events)


@pytest.mark.slow
def test_full_landing_to_done_is_bit_identical():
    """landing-dry-55 as shipped: it ends when the ascent is done (the run stops after that row)."""
    _, compiled = _run("landing-dry-55", None, inner_loop="compiled")
    _, python = _run("landing-dry-55", None, inner_loop="python")
    assert "done" in compiled.events or compiled.signals["phase"][-1] == 7
    assert compiled.steps < round(32 / 1e-4)
    assert_same_run(compiled, python)


def test_live_blocks_are_the_same():
    """on_block gets the same blocks (rows and poses) from both loops."""
    def collector():
        blocks = []
        return blocks, lambda sig, pt, poses: blocks.append((len(sig["time"]), {k: v.copy() for k, v in sig.items()},
                                                             pt.copy(), {b: (p.copy(), q.copy()) for b, (p, q) in poses.items()}))
    sets = {"scenario.recording_pose_period": "4 ms", "scenario.record_period": "2 ms"}
    got = {}
    for loop in ("compiled", "python"):
        blocks, cb = collector()
        inputs = resolve_inputs("sine-5kN-2Hz", sets)
        Twin(inputs.rig, inputs.scenario, inner_loop=loop).run(duration=0.5, progress=False, on_block=cb,
                                                                block_rows=37)
        got[loop] = blocks
    assert [b[0] for b in got["compiled"]] == [b[0] for b in got["python"]]
    assert len(got["python"]) > 3
    for bc, bp in zip(got["compiled"], got["python"]):
        for k in bp[1]:
            assert bc[1][k].tobytes() == bp[1][k].tobytes(), k
        assert bc[2].tobytes() == bp[2].tobytes()
        for b in bp[3]:
            assert bc[3][b][0].tobytes() == bp[3][b][0].tobytes()


def test_inner_loop_choice_and_fallback():
    inputs = resolve_inputs("sine-5kN-2Hz")
    with pytest.raises(ValueError, match="inner_loop"):
        Twin(inputs.rig, inputs.scenario, inner_loop="fast")
    twin = Twin(inputs.rig, inputs.scenario)
    assert twin.inner_loop == "auto" and twin.compiled_loop_unsupported() is None

    class KeptHla(type(twin.hla)):          # a subclass keeps its parent's kernel: compiled
        pass
    twin.hla.__class__ = KeptHla
    assert twin.compiled_loop_unsupported() is None

    class TracedHla(type(twin.hla)):        # a base step in Python the kernel does not know: Python loop
        calls = 0

        def step(self, dt, plant_out):
            TracedHla.calls += 1
            return super().step(dt, plant_out)
    twin.hla.__class__ = TracedHla
    assert "TracedHla" in twin.compiled_loop_unsupported()
    twin.run(duration=0.02, progress=False)
    assert twin.last_inner_loop == "python" and TracedHla.calls == 201
    strict = Twin(inputs.rig, inputs.scenario, inner_loop="compiled")
    strict.hla.__class__ = TracedHla
    with pytest.raises(ValueError, match="TracedHla"):
        strict.run(duration=0.02, progress=False)


def test_two_twins_in_one_process_interleaved_and_in_threads():
    """No global state: twin A, twin B (another scenario), A again, then both at once in two threads,
    each equal to its first run."""
    ia, ib = resolve_inputs("sine-5kN-2Hz"), resolve_inputs("landing-dry-55")
    a, b = Twin(ia.rig, ia.scenario), Twin(ib.rig, ib.scenario)
    first_a = a.run(duration=0.4, progress=False)
    first_b = b.run(duration=0.4, progress=False)
    assert_same_run(a.run(duration=0.4, progress=False), first_a)
    results = {}
    threads = [threading.Thread(target=lambda n=n, t=t: results.__setitem__(n, t.run(duration=0.4, progress=False)))
               for n, t in (("a", a), ("b", b))]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert_same_run(results["a"], first_a)
    assert_same_run(results["b"], first_b)


def test_a_reused_python_loop_twin_repeats_its_run():
    """The reference loop too resets the aircraft-model generator with the run (its signals before the
    next touchdown are this run's, not the last run's end state)."""
    inputs = resolve_inputs("landing-dry-55")
    twin = Twin(inputs.rig, inputs.scenario, inner_loop="python")
    first = twin.run(duration=2.0, progress=False)
    assert_same_run(twin.run(duration=2.0, progress=False), first)


def test_in_process_sweep_cases_equal_the_python_loop(tmp_path):
    from elisa_twin.analysis.sweep import sweep
    path = tmp_path / "sw.toml"
    path.write_text('scenario = "sine-5kN-2Hz"\nduration = "0.3 s"\n[grid]\n"tire.stiffness" = ["1.2 MN/m", "1.6 MN/m"]\n')
    sweep(path, tmp_path / "out", executor=InProcessExecutor(), progress=False)
    cases = sorted((tmp_path / "out" / "cases").iterdir())
    assert len(cases) == 2
    for case, k in zip(cases, ("1.2 MN/m", "1.6 MN/m")):
        table = pq.read_table(case / "signals.parquet")
        _, ref = _run("sine-5kN-2Hz", 0.3, {"tire.stiffness": k}, inner_loop="python")
        for name in ref.signals:
            assert table[name].to_numpy().tobytes() == ref.signals[name].tobytes(), (case.name, name)


def test_bench_reports_every_variant_and_writes_its_json(tmp_path, capsys):
    """elisa-twin bench on a 20 ms slice: the figures of every variant are there (no timing asserted)."""
    import json

    from elisa_twin.cli.main import main
    assert main(["bench", "--duration", "0.02", "--json", "--out", str(tmp_path / "bench.json")]) == 0
    figures = json.loads((tmp_path / "bench.json").read_text())
    assert json.loads(capsys.readouterr().out) == figures
    for name in ("compiled", "python", "ideal_brake", "ideal_hla"):
        for what in ("us_per_step", "realtime_factor", "step_cost_ratio"):
            assert figures[f"{name}_{what}"] > 0, (name, what)
    assert figures["bare_mj_step_us_per_step"] > 0 and figures["first_step_s"] > 0
    # the compiled run's split: its steps take part of its wall time, the tick the rest
    assert 0 < figures["compiled_steps_us_per_step"] < figures["compiled_us_per_step"]
    assert figures["compiled_tick_us_per_tick"] > 0
    assert figures["compiled_steps_realtime_factor"] > figures["compiled_realtime_factor"]
    assert main(["bench", "--duration", "0.02", "--repeat", "0"]) == 2
    assert main(["bench", "--duration", "0.02", "--out", str(tmp_path / "no" / "bench.json")]) == 2


def test_bench_sweep_reports_the_scaling(tmp_path, capsys):
    """elisa-twin bench --sweep on two 20 ms cases: both wall times and the efficiency T1 / (2 T2) (no
    timing asserted); the workers get one thread each."""
    import json
    import os

    from elisa_twin.cli.main import main
    assert main(["bench", "--sweep", "--cases", "2", "--duration", "0.02", "--json"]) == 0
    figures = json.loads(capsys.readouterr().out)
    assert figures["sweep_cases"] == 2 and figures["sweep_wall_1_worker_s"] > 0 and figures["sweep_wall_2_workers_s"] > 0
    assert figures["sweep_efficiency_per_worker"] == pytest.approx(
        figures["sweep_wall_1_worker_s"] / (2 * figures["sweep_wall_2_workers_s"]), rel=0.01)
    from elisa_twin.analysis.sweep import _SINGLE_THREAD
    assert all(os.environ.get(var) for var in _SINGLE_THREAD)        # inherited by the spawned workers
    assert main(["bench", "--sweep", "--cases", "1"]) == 2


@pytest.mark.parametrize("closed", [True, False])
def test_locked_fixture_with_an_injection_is_bit_identical(closed):
    """The analyses' set-up (analysis/margins.py): the locked fixture, a test signal injected at the valve
    every tick, closed loop or open loop (`hla.open_loop`), on a reused twin."""
    import math

    from elisa_twin.analysis.margins import operating_point_scenario
    from elisa_twin.model.params import load_rig
    rig = load_rig("baseline", {"platform.fixture": "locked"})
    sc = operating_point_scenario(0.0, 0.4, rig)
    got = {}
    for loop in ("compiled", "python"):
        twin = Twin(rig, sc, inner_loop=loop)
        twin.hla.open_loop = not closed
        twin.hla.injection = lambda t: 0.01 * math.sin(2 * math.pi * 7.0 * t)
        twin.run(duration=0.1, progress=False)
        got[loop] = twin.run(duration=0.3, progress=False)
        assert twin.last_inner_loop == loop
    assert_same_run(got["compiled"], got["python"])


def test_the_kernel_refuses_to_record_past_its_table(monkeypatch):
    """numba checks no bounds: a record row beyond the table is an IndexError, not a write past it."""
    import elisa_twin.sim.compiled_loop as C
    captured = {}
    original = C.array_table

    def capture(arrays):
        captured["arrays"] = arrays
        captured["table"] = original(arrays)
        return captured["table"]
    monkeypatch.setattr(C, "array_table", capture)
    inputs = resolve_inputs("sine-5kN-2Hz")
    twin = Twin(inputs.rig, inputs.scenario)           # alive: the table holds its MjData's addresses
    twin.run(duration=0.005, progress=False)
    arrays = captured["arrays"]
    rows, counters = arrays["rows"], arrays["counters"]
    assert rows.ndim == 2 and counters.shape == (C.CN_N,)
    counters[C.CN_ROW] = rows.shape[0]
    arrays["ints"][C.IN_N_STEPS] = 10 ** 6             # go on past the run's end
    with pytest.raises(IndexError, match="recorded rows"):
        C.run_block(False, 50, twin.dt, captured["table"])


def test_the_kernel_table_refuses_a_wrong_array():
    """array_table: every array of ARRAYS, in order, C-contiguous, writeable, of its dtype and ndim."""
    import numpy as np

    import elisa_twin.sim.compiled_loop as C
    good = {name: np.zeros((2,) * ndim, dtype=dtype) for name, dtype, ndim in C.ARRAYS}
    table = C.array_table(good)
    assert table.shape == (len(C.ARRAYS), 4) and table[C.AR_POS, 1:].tolist() == [2, 2, 2]
    assert table[C.AR_QPOS, 0] == good["qpos"].ctypes.data
    for name, bad in (("qpos", np.zeros(4)[::2]), ("ints", np.zeros(2)), ("rows", np.zeros(2)),
                      ("io", np.zeros(2).view())):
        if name == "io":
            bad.flags.writeable = False
        with pytest.raises(ValueError, match=name):
            C.array_table({**good, name: bad})
    with pytest.raises(ValueError, match="in that order"):
        C.array_table({k: good[k] for k in reversed(good)})


def test_the_cli_runs_either_loop_to_the_same_bytes(tmp_path):
    """`elisa-twin run --inner-loop python|compiled`: the same signals.parquet, byte for byte; the summary says
    which loop ran (and `compare` does not count it as a difference)."""
    import json

    from elisa_twin.cli.main import main
    for loop in ("python", "compiled"):
        assert main(["run", "sine-5kN-2Hz", "--duration", "0.3", "--no-rerun", "--quiet", "--inner-loop", loop,
                     "--out", str(tmp_path / loop)]) == 0
        assert json.loads((tmp_path / loop / "summary.json").read_text())["inner_loop"] == loop
    assert (tmp_path / "python" / "signals.parquet").read_bytes() == (tmp_path / "compiled" / "signals.parquet").read_bytes()
    assert main(["compare", str(tmp_path / "python"), str(tmp_path / "compiled")]) == 0
    assert main(["run", "sine-5kN-2Hz", "--inner-loop", "fast"]) == 2
