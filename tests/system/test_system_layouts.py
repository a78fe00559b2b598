"""Parameter layouts (actuators/layout.py): each index constant the kernels read picks its own field from
the record's as_array(), a composite's offsets point at its nested records' arrays, and a Layout refuses
a missing or unknown name. The tables below name each constant's field once more, on purpose: a constant
bound to the wrong name, or typed by hand, fails here."""

from __future__ import annotations

import numpy as np
import pytest

from actuators.ema import ball_screw as bs
from actuators.ema import bldc_motor as bm
from actuators.ema import brake as br
from actuators.ema import brake_stack as st
from actuators.ema import ema as em
from actuators.ema import gearbox as gb
from actuators.ema import inverter as inv
from actuators.hydraulics import actuator as A
from actuators.hydraulics import cylinder as cyl
from actuators.hydraulics import fluid as fl
from actuators.hydraulics import orifice as ori
from actuators.hydraulics import seal_friction as sf
from actuators.hydraulics import servovalve as sv
from actuators.layout import Layout
from elisa_twin.command import landing_gear as lg
from elisa_twin.command.aircraft import load_aircraft
from elisa_twin.sim.loop import shock_absorber_params, tire_params
from elisa_twin.test_article import shock_absorber as sa
from elisa_twin.test_article import tire

# (id, module, its layout, size constant, record from the baseline rig, "CONSTANT entry ...")
RECORDS = [
    ("servovalve", sv, sv.SV, "N_VALVE", lambda rig: sv.baseline(),
     "Q_N rated_flow DP_N rated_pressure_drop X_MAX spool_stroke V_MAX max_spool_velocity K_E position_loop_gain "
     "W_P pilot_frequency ZETA_P pilot_damping G_LEAK land_leakage LAMBDA_C critical_flow_number"),
    ("cylinder", cyl, cyl.CYL, "N_CYLINDER", lambda rig: cyl.baseline(),
     "A1 piston_area A2 annulus_area STROKE stroke V_D1 dead_volume_1 V_D2 dead_volume_2 C_LI leakage_coefficient"),
    ("fluid", fl, fl.FL, "N_FLUID", lambda rig: fl.baseline(),
     "RHO_REF density_ref T_RHO_REF temperature_density_ref ALPHA_T thermal_expansion BETA_0 bulk_modulus_ref "
     "T_BETA_REF temperature_bulk_ref K_T bulk_modulus_temp_coeff K_P bulk_modulus_pressure_gain "
     "T_NU_1 temperature_visc_1 NU_1 viscosity_1 T_NU_2 temperature_visc_2 NU_2 viscosity_2 AIR air_fraction "
     "N_POLY polytropic_index P_ATM atmospheric_pressure P_CAV cavitation_pressure"),
    ("orifice", ori, ori.ORI, "N_ORIFICE", lambda rig: ori.baseline_bypass(),
     "AREA area D_H hydraulic_diameter CD_INF discharge_coefficient LAMBDA_CRIT critical_flow_number"),
    ("seal_friction", sf, sf.SF, "N_FRICTION", lambda rig: sf.baseline(),
     "F_C coulomb_force F_S static_force V_S stribeck_velocity SIGMA_0 bristle_stiffness SIGMA_1 bristle_damping "
     "GAMMA viscous_coefficient"),
    ("hla", A, A.HLA, "N_PARAMS", lambda rig: A.HlaParams.baseline(),
     "H_RHO rho H_NU nu H_BETA_L beta_l H_KP kp H_AIR air H_NPOLY n_poly H_PATM p_atm H_PCAV p_cav "
     "H_PFLOOR p_floor H_PS p_s H_PR p_r OFF_VALVE servovalve OFF_CYL cylinder OFF_BP bypass OFF_FR friction"),
    ("ball_screw", bs, bs.BS, "BS_N_PARAMS", lambda rig: bs.BallScrewParams.baseline(),
     "BS_LEAD lead BS_I_RS i_rs BS_M_RS m_rs BS_K_S k_s BS_C_S c_s BS_ETA eta_s BS_C_VR c_vr BS_C_VX c_vx "
     "BS_OMEGA_S omega_s"),
    ("gearbox", gb, gb.GB, "GB_N_PARAMS", lambda rig: gb.GearboxParams.baseline(),
     "GB_RATIO ratio GB_I_GB i_gb GB_K_GB k_gb GB_C_GB c_gb GB_ETA eta_gb GB_C_V c_v GB_T_DRAG t_drag "
     "GB_OMEGA_S omega_s"),
    ("bldc_motor", bm, bm.MOT, "MOT_N_PARAMS", lambda rig: bm.BldcMotorParams.baseline(),
     "MOT_POLE_PAIRS pole_pairs MOT_LAMBDA_M lambda_m MOT_R_20 r_20 MOT_T_REF t_ref MOT_ALPHA_CU alpha_cu "
     "MOT_L_S l_s MOT_M m_mutual MOT_L_LEAK l_leak MOT_I_M i_m MOT_C_VISC c_visc MOT_K_M k_m MOT_C_M c_m "
     "MOT_C_TH c_th MOT_R_TH r_th MOT_T_AMB t_amb MOT_OPEN_PHASE open_phase"),
    ("inverter", inv, inv.INV, "INV_N_PARAMS", lambda rig: inv.InverterParams.baseline(switching=True),
     "INV_V_DC v_dc INV_F_CARRIER f_carrier INV_SWITCHING switching INV_M_MAX m_max INV_HALL_WN hall_wn "
     "INV_HALL_ZETA hall_zeta"),
    ("pad", st, st.PAD, "PAD_N_PARAMS", lambda rig: st.PadContactParams.baseline(),
     "PAD_GAP gap PAD_K k_pad PAD_C c_pad"),
    ("brake_stack", st, st.STK, "STK_N_PARAMS", lambda rig: st.BrakeStackParams.baseline(),
     "STK_M_EB m_eb STK_K_EB k_eb STK_F_PRELOAD f_preload STK_C_EB c_eb STK_K_STOP k_stop STK_C_STOP c_stop "
     "STK_F_EB f_eb STK_F_EB_STAR f_eb_star STK_R_EFF r_eff STK_N_FACES n_faces STK_OMEGA_STICK omega_stick"),
    ("ema_control", em, em.CTL, "CTL_N_PARAMS", lambda rig: em.EmaControlParams.baseline(),
     "CTL_F_CURRENT f_current CTL_KP_I kp_i CTL_KI_I ki_i CTL_I_MAX i_max CTL_F_FORCE f_force CTL_KP_F kp_f "
     "CTL_KI_F ki_f CTL_KV kv CTL_F_CONTACT f_contact CTL_LC_WN lc_wn CTL_LC_ZETA lc_zeta CTL_LC_BITS lc_bits "
     "CTL_LC_RANGE lc_range CTL_I_BITS i_bits CTL_I_RANGE i_range"),
    ("ema", em, em.EMA, "EMA_N_PARAMS", lambda rig: em.EmaParams.baseline(switching=True),
     "EMA_OFF_MOT motor EMA_OFF_INV inverter EMA_OFF_GB gearbox EMA_OFF_BS screw EMA_OFF_PAD pad "
     "EMA_OFF_CTL control"),
    ("shock_absorber", sa, sa.SA, "SA_N_PARAMS", shock_absorber_params,
     "SA_P0 p0 SA_AREA_GAS area_gas SA_VOLUME_GAS_EXTENDED volume_gas_extended SA_POLYTROPIC_INDEX polytropic_index "
     "SA_P_ATM p_atm SA_AREA_HYDRAULIC area_hydraulic SA_ORIFICE_AREA_COMPRESSION orifice_area_compression "
     "SA_ORIFICE_AREA_REBOUND orifice_area_rebound SA_CD_COMPRESSION cd_compression SA_CD_REBOUND cd_rebound "
     "SA_OIL_DENSITY oil_density SA_SEAL_FRICTION_COEFFICIENT seal_friction_coefficient "
     "SA_BEARING_FRICTION_COEFFICIENT bearing_friction_coefficient SA_BEARING_OVERLAP_EXTENDED "
     "bearing_overlap_extended SA_AXLE_TO_LOWER_BEARING_EXTENDED axle_to_lower_bearing_extended "
     "SA_FRICTION_VELOCITY friction_velocity SA_STROKE_MAX stroke_max"),
    ("tire", tire, tire.TIRE, "TIRE_N_PARAMS", lambda rig: tire_params(rig, "wet_asphalt"),
     "TIRE_K_T k_t TIRE_C_T c_t TIRE_D_W wheel_diameter TIRE_D_DRUM drum_diameter TIRE_U_ROLL u_roll "
     "TIRE_OMEGA_REF omega_ref TIRE_V_EPS v_eps TIRE_C1 c1 TIRE_C2 c2 TIRE_C3 c3 TIRE_C4 c4 "
     "TIRE_SIGMA relaxation_length TIRE_TREAD_DAMPING tread_damping TIRE_V_LOW low_speed TIRE_TRANSIENT transient"),
    ("gear", lg, lg.GR, "GR_N_PARAMS", lambda rig: lg.main_gear(rig, load_aircraft(), brake_share=1.0),
     "GR_K_T tire_stiffness GR_C_T tire_damping GR_MASS unsprung_mass GR_K_STOP stop_stiffness "
     "GR_C_STOP stop_damping GR_DRAG_RATIO drag_ratio GR_X attach_x GR_COUNT count GR_BRAKE_SHARE brake_share"),
]
IDS = [r[0] for r in RECORDS]


def _table(text: str) -> dict[str, str]:
    words = text.split()
    return dict(zip(words[::2], words[1::2]))


def _hla_head(p: A.HlaParams) -> dict[str, float]:
    """The HLA's computed head, from the fluid's own wrappers."""
    f, t = p.fluid, p.oil_temperature
    return dict(rho=f.density(t), nu=f.kinematic_viscosity(t), beta_l=f.liquid_bulk_modulus(t),
                kp=f.bulk_modulus_pressure_gain, air=f.air_fraction, n_poly=f.polytropic_index,
                p_atm=f.atmospheric_pressure, p_cav=f.cavitation_pressure, p_floor=f.pressure_floor(),
                p_s=p.supply_pressure, p_r=p.return_pressure)


@pytest.mark.parametrize("name,module,layout,size,make,table", RECORDS, ids=IDS)
def test_each_name_picks_its_field_from_as_array(name, module, layout, size, make, table, baseline):
    """Round trip by name on the record's own as_array(); a nested entry is the sub-record's as_array()."""
    record = make(baseline)
    packed = record.as_array()
    assert packed.dtype == np.float64 and packed.shape == (layout.n,) == (getattr(module, size),)
    head = _hla_head(record) if isinstance(record, A.HlaParams) else {}
    for entry in layout.names:
        i = layout[entry]
        value = head[entry] if entry in head else getattr(record, entry)
        if entry in layout.subs:
            np.testing.assert_array_equal(packed[i:i + layout.subs[entry].n], value.as_array(), err_msg=entry)
        else:
            assert packed[i] == float(value), entry


@pytest.mark.parametrize("name,module,layout,size,make,table", RECORDS, ids=IDS)
def test_index_constants_are_the_layouts(name, module, layout, size, make, table):
    """Every constant the kernels read indexes its entry (distinct values: a swap shows), and the constants
    cover every entry; each is a plain int (numba freezes it into the compiled kernels)."""
    constants = _table(table)
    assert sorted(constants.values()) == sorted(layout.names)
    values = {e: (np.arange(layout.subs[e].n) + 100.0 * (k + 1) if e in layout.subs else k + 0.5)
              for k, e in enumerate(layout.names)}
    packed = layout.pack(values)
    for const, entry in constants.items():
        i = getattr(module, const)
        assert type(i) is int and i == layout[entry], const
        if entry in layout.subs:
            np.testing.assert_array_equal(packed[i:i + layout.subs[entry].n], values[entry], err_msg=const)
        else:
            assert packed[i] == values[entry], const
    assert getattr(module, size) == layout.n


def test_composite_offsets_point_at_the_nested_arrays():
    """HLA and EMA: the blocks tile the array after the head, each offset where its sub-record's array sits."""
    for layout, head in ((A.HLA, A.N_HEAD), (em.EMA, 0)):
        end = head
        for entry, sub in layout.subs.items():
            assert layout[entry] == end, entry
            end += sub.n
        assert end == layout.n
    assert (A.OFF_VALVE, A.OFF_CYL, A.OFF_BP, A.OFF_FR) == tuple(A.HLA[e] for e in A.HLA.subs)
    assert A.HLA.subs == {"servovalve": sv.SV, "cylinder": cyl.CYL, "bypass": ori.ORI, "friction": sf.SF}
    assert em.EMA.subs == {"motor": bm.MOT, "inverter": inv.INV, "gearbox": gb.GB, "screw": bs.BS, "pad": st.PAD,
                           "control": em.CTL}
    p = em.EmaParams.baseline()
    a = p.as_array()
    np.testing.assert_array_equal(a[em.EMA_OFF_CTL:em.EMA_N_PARAMS], p.control.as_array())
    np.testing.assert_array_equal(a[em.EMA_OFF_MOT:em.EMA_OFF_INV], p.motor.as_array())
    brake = br.BrakeParams.baseline(gap=0.7e-3)
    rows = brake.ema_array()
    assert rows.shape == (br.N_EMA, em.EMA_N_PARAMS)
    for e, row in zip(brake.emas, rows):
        np.testing.assert_array_equal(row, e.as_array())
    np.testing.assert_array_equal(brake.stack_array(), brake.stack.as_array())


def test_a_layout_refuses_a_wrong_set_of_names():
    inner = Layout("x", "y")
    outer = Layout("a", ("inner", inner), "b")
    assert (outer["a"], outer["inner"], outer["b"], outer.n) == (0, 1, 3, 4)
    np.testing.assert_array_equal(outer.pack(dict(a=1.0, inner=dict(x=2.0, y=3.0), b=4.0)), [1.0, 2.0, 3.0, 4.0])
    with pytest.raises(ValueError, match=r"missing \['b'\]"):
        outer.pack(dict(a=1.0, inner=np.zeros(2)))
    with pytest.raises(ValueError, match=r"unknown \['c'\]"):
        outer.pack(dict(a=1.0, inner=np.zeros(2), b=2.0, c=3.0))
    with pytest.raises(ValueError, match="'inner' needs 2 values"):
        outer.pack(dict(a=1.0, inner=np.zeros(3), b=2.0))
    with pytest.raises(ValueError, match="'a' must be a number"):
        outer.pack(dict(a="one", inner=np.zeros(2), b=2.0))
    with pytest.raises(ValueError, match="distinct"):
        Layout("a", "a")
    with pytest.raises(KeyError, match="no entry 'c'"):
        outer["c"]
    names = list(sv.SV.names)
    with pytest.raises(ValueError, match="missing \\['land_leakage'\\]"):      # a record's layout, too
        sv.SV.pack({n: 1.0 for n in names if n != "land_leakage"})
    with pytest.raises(ValueError, match="missing"):                           # an object lacking a field
        sv.SV.pack(cyl.baseline())
