"""The by-pass sweep example and its sine scenario load and expand (task: by-pass vs bandwidth)."""

from __future__ import annotations

from elisa_twin.model.paths import DATA_DIR
from elisa_twin.io.run import resolve_inputs
from elisa_twin.analysis.sweep import expand_cases, load_sweep


def test_bypass_sweep_file():
    doc = load_sweep(DATA_DIR / "sweeps" / "bypass-bandwidth.toml")
    assert doc["scenario"] == "sine-5kN-8Hz"
    cases = expand_cases(doc)
    assert [c["hydraulics.bypass.diameter"] for c in cases][0] == "1.5 mm" and len(cases) == 6
    assert "force_tracking_rms_n" in doc["plot"]["figures"]


def test_sine_8hz_scenario():
    inputs = resolve_inputs("sine-5kN-8Hz")
    sc = inputs.scenario
    assert sc.initial.loaded_force == 30e3
    sine = [t for t in sc.force_command if t.kind == "sine"][0]
    assert sine.frequency == 8.9 and sine.amplitude in ("5 kN", 5e3)
