"""Parameter records: baselines are valid and physically consistent; bad values are refused naming the field."""

from __future__ import annotations

import math
from dataclasses import fields, replace

import numpy as np
import pytest

from actuators.ema import (BallScrewParams, BldcMotorParams, BrakeParams, BrakeStackParams,
                           EmaControlParams, EmaParams, GearboxParams, InverterParams,
                           PadContactParams, check_rates)
from actuators.ema.ema import EMA_N_PARAMS

RECORDS = [BldcMotorParams, InverterParams, GearboxParams, BallScrewParams, PadContactParams,
           BrakeStackParams, EmaControlParams]
CASES = [(cls, f.name) for cls in RECORDS for f in fields(cls)]


@pytest.mark.parametrize("cls,name", CASES, ids=[f"{c.__name__}.{n}" for c, n in CASES])
@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf])
def test_bad_value_refused_naming_the_field(cls, name, bad):
    """Negative, NaN and inf values raise ValueError with '<Class>.<field>' in the message."""
    base = cls.baseline()
    if (cls, name, bad) == (BldcMotorParams, "open_phase", -1.0):
        bad = -2.0                      # -1 is the healthy motor; its choices are -1, 0, 1, 2
    with pytest.raises(ValueError, match=rf"{cls.__name__}\.{name}\b"):
        replace(base, **{name: bad})


def test_baselines_valid_and_arrays_float64():
    for cls in RECORDS:
        a = cls.baseline().as_array()
        assert a.dtype == np.float64 and np.all(np.isfinite(a))
    p = EmaParams.baseline().as_array()
    assert p.shape == (EMA_N_PARAMS,)
    assert BrakeParams.baseline().ema_array().shape == (4, EMA_N_PARAMS)


def test_other_refusals():
    """Non-numbers, f_eb* < f_eb, non-integer pole pairs, wrong EMA count, bad rates are refused."""
    with pytest.raises(ValueError, match=r"BldcMotorParams\.r_20"):
        replace(BldcMotorParams.baseline(), r_20="1.8")
    with pytest.raises(ValueError, match=r"BrakeStackParams\.f_eb_star"):
        replace(BrakeStackParams.baseline(), f_eb_star=0.3)
    with pytest.raises(ValueError, match=r"BldcMotorParams\.pole_pairs"):
        replace(BldcMotorParams.baseline(), pole_pairs=3.5)
    with pytest.raises(ValueError, match=r"InverterParams\.switching"):
        replace(InverterParams.baseline(), switching=0.5)
    with pytest.raises(ValueError, match=r"GearboxParams\.eta_gb"):
        replace(GearboxParams.baseline(), eta_gb=1.2)
    with pytest.raises(ValueError, match=r"BrakeParams\.emas"):
        BrakeParams(emas=(EmaParams.baseline(),) * 3)
    with pytest.raises(ValueError, match=r"EmaParams\.motor"):
        EmaParams(motor=3.0)
    p = EmaParams.baseline().as_array()
    assert check_rates(p, 1e-4, 10) == (5, 50)
    with pytest.raises(ValueError, match=r"f_current"):
        check_rates(p, 1e-4, 3)


def test_baseline_sizing_is_consistent():
    """Sizing sanity (rel 1 %): K_t = 0.21 N m/A; 10 kN needs ~3 A forward; full clamp 40 kN gives
    5.6 kN m; no-load speed at V_dc/2 above 800 rad/s; L/R ~ 1.4 ms at T_amb."""
    e = EmaParams.baseline()
    assert e.motor.torque_constant == pytest.approx(0.21, rel=1e-9)
    assert 10e3 / e.force_per_amp == pytest.approx(2.96, rel=0.01)
    s = BrakeStackParams.baseline()
    assert s.torque_per_newton * 40e3 == pytest.approx(5600.0, rel=1e-9)
    assert s.clamp_for_torque(5600.0) == pytest.approx(40e3, rel=1e-9)
    assert 0.5 * e.inverter.v_dc / (e.motor.pole_pairs * e.motor.lambda_m) > 800.0
    assert e.motor.l_eq / e.motor.resistance(e.motor.t_amb) == pytest.approx(1.39e-3, rel=0.01)
