"""E-brake of the E-LISA test article: four EMAs (BLDC motor, PWM inverter, gearbox, ball screw) in
parallel on one disk stack, with eq. 14 stick/slip brake torque. Paper eq. 11-14, §2.5.
numpy/numba only; see README.md in this folder for files, equations and parameter sources.
"""

from .ball_screw import BS_N_PARAMS, BallScrewParams
from .bldc_motor import (MOT_N_PARAMS, BldcMotorParams, back_emf, current_derivatives,
                         effective_inductance, electromagnetic_torque, flux_linkage, inductance_matrix,
                         inv_park, park, resistance, rotor_acceleration, torque_constant,
                         winding_temperature_rate)
from .brake import (BRK_N_OUT, BRK_N_STACK_STATE, BRK_O_F_MEAS, BRK_O_FN, BRK_O_FN_MEAN, BRK_O_FORCE,
                    BRK_O_IQ, BRK_O_SPEED, BRK_O_V_EB, BRK_O_X_EB, BRK_S_V_EB, BRK_S_X_EB, N_EMA,
                    BrakeParams, EBrake, brake_step)
from .brake_stack import (MODE_BREAKAWAY, MODE_SLIDING, MODE_STICK, PAD_N_PARAMS, STK_N_PARAMS,
                          BrakeStackParams, PadContactParams, adhering_capacity, brake_mode,
                          brake_torque, brake_torque_hold, pad_force, sliding_capacity,
                          stack_rest_position)
from .ema import (EMA_N_CONT, EMA_N_OUT, EMA_N_PARAMS, EMA_N_STATE, EMA_O_F_MEAS, EMA_O_FORCE,
                  EMA_O_FORCE_MEAN, EMA_O_ID, EMA_O_IQ, EMA_O_IQ_REF, EMA_O_P_ELEC, EMA_O_SPEED,
                  EMA_O_T_W, EMA_O_TORQUE, EMA_O_X_RS, EMA_S_DF_LC, EMA_S_DUTY_A, EMA_S_DUTY_B,
                  EMA_S_DUTY_C, EMA_S_F_LC, EMA_S_F_MEAS, EMA_S_IA, EMA_S_IB, EMA_S_IC, EMA_S_ID_MEAS,
                  EMA_S_INT_D, EMA_S_INT_F, EMA_S_INT_Q, EMA_S_IQ_MEAS, EMA_S_IQ_REF, EMA_S_TH_GB,
                  EMA_S_TH_HAT, EMA_S_TH_M, EMA_S_TH_RS, EMA_S_TICK, EMA_S_TW, EMA_S_V_RS,
                  EMA_S_W_GB, EMA_S_W_HAT, EMA_S_W_M, EMA_S_W_RS, EMA_S_X_RS, Ema, EmaControlParams,
                  EmaParams, check_rates, ema_initial_state, ema_step, ema_step_current,
                  ema_step_locked, quantize)
from .gearbox import GB_N_PARAMS, GearboxParams
from .inverter import INV_N_PARAMS, InverterParams, hall_sector, pole_voltages

__all__ = [
    # parameter records
    "BldcMotorParams", "InverterParams", "GearboxParams", "BallScrewParams", "PadContactParams",
    "BrakeStackParams", "EmaControlParams", "EmaParams", "BrakeParams",
    # objects and kernels
    "Ema", "EBrake", "ema_initial_state", "check_rates", "ema_step", "ema_step_current",
    "ema_step_locked", "brake_step", "brake_torque", "brake_torque_hold", "brake_mode",
    "sliding_capacity", "adhering_capacity", "pad_force", "stack_rest_position", "quantize",
    "park", "inv_park", "resistance", "effective_inductance", "torque_constant", "flux_linkage",
    "back_emf", "electromagnetic_torque", "current_derivatives", "winding_temperature_rate",
    "rotor_acceleration", "inductance_matrix", "pole_voltages", "hall_sector",
    # sizes
    "MOT_N_PARAMS", "INV_N_PARAMS", "GB_N_PARAMS", "BS_N_PARAMS", "PAD_N_PARAMS", "STK_N_PARAMS",
    "EMA_N_PARAMS", "EMA_N_STATE", "EMA_N_CONT", "EMA_N_OUT", "N_EMA", "BRK_N_OUT",
    "BRK_N_STACK_STATE",
    # EMA state indices
    "EMA_S_IA", "EMA_S_IB", "EMA_S_IC", "EMA_S_TW", "EMA_S_TH_M", "EMA_S_W_M", "EMA_S_TH_GB",
    "EMA_S_W_GB", "EMA_S_TH_RS", "EMA_S_W_RS", "EMA_S_X_RS", "EMA_S_V_RS", "EMA_S_TH_HAT",
    "EMA_S_W_HAT", "EMA_S_F_LC", "EMA_S_DF_LC", "EMA_S_INT_D", "EMA_S_INT_Q", "EMA_S_INT_F",
    "EMA_S_IQ_REF", "EMA_S_DUTY_A", "EMA_S_DUTY_B", "EMA_S_DUTY_C", "EMA_S_F_MEAS",
    "EMA_S_ID_MEAS", "EMA_S_IQ_MEAS", "EMA_S_TICK",
    # EMA outputs
    "EMA_O_FORCE", "EMA_O_FORCE_MEAN", "EMA_O_IQ", "EMA_O_ID", "EMA_O_SPEED", "EMA_O_IQ_REF",
    "EMA_O_F_MEAS", "EMA_O_X_RS", "EMA_O_TORQUE", "EMA_O_T_W", "EMA_O_P_ELEC",
    # brake state/outputs
    "BRK_S_X_EB", "BRK_S_V_EB", "BRK_O_FN", "BRK_O_FN_MEAN", "BRK_O_X_EB", "BRK_O_V_EB",
    "BRK_O_FORCE", "BRK_O_IQ", "BRK_O_SPEED", "BRK_O_F_MEAS",
    # brake modes
    "MODE_SLIDING", "MODE_STICK", "MODE_BREAKAWAY",
]
