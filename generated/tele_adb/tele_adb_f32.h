/* ========================================================================================== */
/* GENERATED FILE - DO NOT EDIT. C header of model 'tele_adb' (float).
 * Made by pneupass 0.1.0 (sympy 1.14.0, casadi 3.8.2) from
 * models/tele_adb.toml; edit that file or derive/ and run `make generate`.
 * model hash:     2815a39b43f7b123370c4bfebfc7fd96549b7dd33fbb9840a73821e38b44358f
 * generator hash: a36b6be3e8c979b7172372c3b840328e899f22faddbff5907de264438265f6cd
 * Arithmetic operations per function:
 *   valve_flow                       40
 *   valve_flows                     134
 *   valve_command                     0
 *   valve_area                        0
 *   actuator_force                    4
 *   chamber_pressure_rate             9
 *   chamber_energy                   45
 *   chamber_port_effort               6
 *   chamber_exergy                   91
 *   chamber_flow_exergy              41
 *   actuator_energy                 768
 *   force_error_energy              771
 *   actuator_exergy                 207
 *   port_gains                     1506
 *   energy_rates                   1389
 *   controller_init                1423
 *   controller_step                5256
 */
/* ========================================================================================== */
#ifndef PNEUPASS_TELE_ADB_F32_H
#define PNEUPASS_TELE_ADB_F32_H

#ifdef __cplusplus
extern "C" {
#endif

#define TELE_ADB_F32_MODEL_HASH "2815a39b43f7b123370c4bfebfc7fd96549b7dd33fbb9840a73821e38b44358f"

/* tele_adb_f32_valve_flow: mass flow through one orifice, reversing for Pd > Pu, laminar near Pd = Pu. [S 3.26-3.28]; laminar region [R] tests/test_valve.py
 *   in:  Pu (Pa), Pd (Pa), Tu (K), u (m^2)
 *   out: mdot (kg/s)
 *   operations: 40 (add 8, mul 8, div 4, sqrt 2, transcendental 2, compare 10, select 6) */
#define TELE_ADB_F32_VALVE_FLOW_N_IN 4
#define TELE_ADB_F32_VALVE_FLOW_N_OUT 1
#define TELE_ADB_F32_VALVE_FLOW_N_WORK 12  /* scalar temporaries on the stack */
#define TELE_ADB_F32_VALVE_FLOW_IN_PU 0
#define TELE_ADB_F32_VALVE_FLOW_IN_PD 1
#define TELE_ADB_F32_VALVE_FLOW_IN_TU 2
#define TELE_ADB_F32_VALVE_FLOW_IN_U 3
#define TELE_ADB_F32_VALVE_FLOW_OUT_MDOT 0
int tele_adb_f32_valve_flow(const float *in, float *out);

/* tele_adb_f32_valve_flows: chamber inflows of the 5/3 valve with the model's supply and ambient. [S 3.83-3.84]
 *   in:  P1 (Pa), P2 (Pa), T1 (K), T2 (K), u (m^2)
 *   out: mdot1 (kg/s), mdot2 (kg/s)
 *   operations: 134 (add 30, mul 16, div 12, sqrt 4, transcendental 4, compare 36, select 32) */
#define TELE_ADB_F32_VALVE_FLOWS_N_IN 5
#define TELE_ADB_F32_VALVE_FLOWS_N_OUT 2
#define TELE_ADB_F32_VALVE_FLOWS_N_WORK 21  /* scalar temporaries on the stack */
#define TELE_ADB_F32_VALVE_FLOWS_IN_P1 0
#define TELE_ADB_F32_VALVE_FLOWS_IN_P2 1
#define TELE_ADB_F32_VALVE_FLOWS_IN_T1 2
#define TELE_ADB_F32_VALVE_FLOWS_IN_T2 3
#define TELE_ADB_F32_VALVE_FLOWS_IN_U 4
#define TELE_ADB_F32_VALVE_FLOWS_OUT_MDOT1 0
#define TELE_ADB_F32_VALVE_FLOWS_OUT_MDOT2 1
int tele_adb_f32_valve_flows(const float *in, float *out);

/* tele_adb_f32_valve_command: the valve signal that opens a signed effective area. [R] THEORY §2 valve map; tests/test_command.py
 *   in:  u (m^2)
 *   out: signal (m^2)
 *   operations: 0 () */
#define TELE_ADB_F32_VALVE_COMMAND_N_IN 1
#define TELE_ADB_F32_VALVE_COMMAND_N_OUT 1
#define TELE_ADB_F32_VALVE_COMMAND_N_WORK 1  /* scalar temporaries on the stack */
#define TELE_ADB_F32_VALVE_COMMAND_IN_U 0
#define TELE_ADB_F32_VALVE_COMMAND_OUT_SIGNAL 0
int tele_adb_f32_valve_command(const float *in, float *out);

/* tele_adb_f32_valve_area: the signed effective area a valve signal opens. [R] THEORY §2 valve map; tests/test_command.py
 *   in:  signal (m^2)
 *   out: u (m^2)
 *   operations: 0 () */
#define TELE_ADB_F32_VALVE_AREA_N_IN 1
#define TELE_ADB_F32_VALVE_AREA_N_OUT 1
#define TELE_ADB_F32_VALVE_AREA_N_WORK 1  /* scalar temporaries on the stack */
#define TELE_ADB_F32_VALVE_AREA_IN_SIGNAL 0
#define TELE_ADB_F32_VALVE_AREA_OUT_U 0
int tele_adb_f32_valve_area(const float *in, float *out);

/* tele_adb_f32_actuator_force: piston force of the double-acting cylinder. [S 3.1, 3.85]
 *   in:  x (m), P1 (Pa), P2 (Pa)
 *   out: Fa (N)
 *   operations: 4 (add 2, mul 2) */
#define TELE_ADB_F32_ACTUATOR_FORCE_N_IN 3
#define TELE_ADB_F32_ACTUATOR_FORCE_N_OUT 1
#define TELE_ADB_F32_ACTUATOR_FORCE_N_WORK 3  /* scalar temporaries on the stack */
#define TELE_ADB_F32_ACTUATOR_FORCE_IN_X 0
#define TELE_ADB_F32_ACTUATOR_FORCE_IN_P1 1
#define TELE_ADB_F32_ACTUATOR_FORCE_IN_P2 2
#define TELE_ADB_F32_ACTUATOR_FORCE_OUT_FA 0
int tele_adb_f32_actuator_force(const float *in, float *out);

/* tele_adb_f32_chamber_pressure_rate: pressure rate of one chamber under the adiabatic design model. [S 3.79]
 *   in:  P (Pa), V (m^3), mdot (kg/s), Vdot (m^3/s)
 *   out: Pdot (Pa/s)
 *   operations: 9 (add 1, mul 5, div 1, transcendental 2) */
#define TELE_ADB_F32_CHAMBER_PRESSURE_RATE_N_IN 4
#define TELE_ADB_F32_CHAMBER_PRESSURE_RATE_N_OUT 1
#define TELE_ADB_F32_CHAMBER_PRESSURE_RATE_N_WORK 4  /* scalar temporaries on the stack */
#define TELE_ADB_F32_CHAMBER_PRESSURE_RATE_IN_P 0
#define TELE_ADB_F32_CHAMBER_PRESSURE_RATE_IN_V 1
#define TELE_ADB_F32_CHAMBER_PRESSURE_RATE_IN_MDOT 2
#define TELE_ADB_F32_CHAMBER_PRESSURE_RATE_IN_VDOT 3
#define TELE_ADB_F32_CHAMBER_PRESSURE_RATE_OUT_PDOT 0
int tele_adb_f32_chamber_pressure_rate(const float *in, float *out);

/* tele_adb_f32_chamber_energy: stored work of one chamber against ambient, adiabatic process. [S 3.39]; tests/test_energy.py
 *   in:  P (Pa), V (m^3)
 *   out: W (J)
 *   operations: 45 (add 13, mul 18, div 1, transcendental 5, compare 4, select 4) */
#define TELE_ADB_F32_CHAMBER_ENERGY_N_IN 2
#define TELE_ADB_F32_CHAMBER_ENERGY_N_OUT 1
#define TELE_ADB_F32_CHAMBER_ENERGY_N_WORK 15  /* scalar temporaries on the stack */
#define TELE_ADB_F32_CHAMBER_ENERGY_IN_P 0
#define TELE_ADB_F32_CHAMBER_ENERGY_IN_V 1
#define TELE_ADB_F32_CHAMBER_ENERGY_OUT_W 0
int tele_adb_f32_chamber_energy(const float *in, float *out);

/* tele_adb_f32_chamber_port_effort: fluid-port effort of one chamber (Cp (T - To)). [S 3.58, 3.67, 3.71, 3.72]; identity proved in tests/test_energy.py
 *   in:  P (Pa)
 *   out: Phi (J/kg)
 *   operations: 6 (add 1, mul 2, div 1, transcendental 2) */
#define TELE_ADB_F32_CHAMBER_PORT_EFFORT_N_IN 1
#define TELE_ADB_F32_CHAMBER_PORT_EFFORT_N_OUT 1
#define TELE_ADB_F32_CHAMBER_PORT_EFFORT_N_WORK 4  /* scalar temporaries on the stack */
#define TELE_ADB_F32_CHAMBER_PORT_EFFORT_IN_P 0
#define TELE_ADB_F32_CHAMBER_PORT_EFFORT_OUT_PHI 0
int tele_adb_f32_chamber_port_effort(const float *in, float *out);

/* tele_adb_f32_chamber_exergy: maximum extractable work of one chamber against the ambient (closed-system exergy). [R] THEORY 4.3; tests/test_energy.py
 *   in:  P (Pa), T (K), V (m^3)
 *   out: X (J)
 *   operations: 91 (add 30, mul 29, div 14, transcendental 2, compare 8, select 8) */
#define TELE_ADB_F32_CHAMBER_EXERGY_N_IN 3
#define TELE_ADB_F32_CHAMBER_EXERGY_N_OUT 1
#define TELE_ADB_F32_CHAMBER_EXERGY_N_WORK 19  /* scalar temporaries on the stack */
#define TELE_ADB_F32_CHAMBER_EXERGY_IN_P 0
#define TELE_ADB_F32_CHAMBER_EXERGY_IN_T 1
#define TELE_ADB_F32_CHAMBER_EXERGY_IN_V 2
#define TELE_ADB_F32_CHAMBER_EXERGY_OUT_X 0
int tele_adb_f32_chamber_exergy(const float *in, float *out);

/* tele_adb_f32_chamber_flow_exergy: flow exergy: the fluid-port effort of the exergy. [R] THEORY 4.3; tests/test_energy.py
 *   in:  P (Pa), T (K)
 *   out: psi (J/kg)
 *   operations: 41 (add 15, mul 15, div 1, transcendental 2, compare 4, select 4) */
#define TELE_ADB_F32_CHAMBER_FLOW_EXERGY_N_IN 2
#define TELE_ADB_F32_CHAMBER_FLOW_EXERGY_N_OUT 1
#define TELE_ADB_F32_CHAMBER_FLOW_EXERGY_N_WORK 16  /* scalar temporaries on the stack */
#define TELE_ADB_F32_CHAMBER_FLOW_EXERGY_IN_P 0
#define TELE_ADB_F32_CHAMBER_FLOW_EXERGY_IN_T 1
#define TELE_ADB_F32_CHAMBER_FLOW_EXERGY_OUT_PSI 0
int tele_adb_f32_chamber_flow_exergy(const float *in, float *out);

/* tele_adb_f32_actuator_energy: stored work of both chambers against their equilibrium (bracketed Halley root). [S 3.85, 3.90-3.93]; root and W [R] tests/test_equilibrium.py, tests/test_energy_two_chamber.py
 *   in:  x (m), P1 (Pa), P2 (Pa)
 *   out: W (J), xbar (m), Pbar1 (Pa), Pbar2 (Pa)
 *   operations: 768 (add 230, mul 323, div 22, sqrt 1, transcendental 30, compare 102, select 60) */
#define TELE_ADB_F32_ACTUATOR_ENERGY_N_IN 3
#define TELE_ADB_F32_ACTUATOR_ENERGY_N_OUT 4
#define TELE_ADB_F32_ACTUATOR_ENERGY_N_WORK 31  /* scalar temporaries on the stack */
#define TELE_ADB_F32_ACTUATOR_ENERGY_IN_X 0
#define TELE_ADB_F32_ACTUATOR_ENERGY_IN_P1 1
#define TELE_ADB_F32_ACTUATOR_ENERGY_IN_P2 2
#define TELE_ADB_F32_ACTUATOR_ENERGY_OUT_W 0
#define TELE_ADB_F32_ACTUATOR_ENERGY_OUT_XBAR 1
#define TELE_ADB_F32_ACTUATOR_ENERGY_OUT_PBAR1 2
#define TELE_ADB_F32_ACTUATOR_ENERGY_OUT_PBAR2 3
int tele_adb_f32_actuator_energy(const float *in, float *out);

/* tele_adb_f32_force_error_energy: force-error energy W_e and virtual position x_d (bracketed Halley root). [R] THEORY 5; tests/test_energy_two_chamber.py
 *   in:  x (m), P1 (Pa), P2 (Pa), Fad (N)
 *   out: We (J), xd (m), P1d (Pa), P2d (Pa)
 *   operations: 771 (add 231, mul 325, div 22, sqrt 1, transcendental 30, compare 102, select 60) */
#define TELE_ADB_F32_FORCE_ERROR_ENERGY_N_IN 4
#define TELE_ADB_F32_FORCE_ERROR_ENERGY_N_OUT 4
#define TELE_ADB_F32_FORCE_ERROR_ENERGY_N_WORK 31  /* scalar temporaries on the stack */
#define TELE_ADB_F32_FORCE_ERROR_ENERGY_IN_X 0
#define TELE_ADB_F32_FORCE_ERROR_ENERGY_IN_P1 1
#define TELE_ADB_F32_FORCE_ERROR_ENERGY_IN_P2 2
#define TELE_ADB_F32_FORCE_ERROR_ENERGY_IN_FAD 3
#define TELE_ADB_F32_FORCE_ERROR_ENERGY_OUT_WE 0
#define TELE_ADB_F32_FORCE_ERROR_ENERGY_OUT_XD 1
#define TELE_ADB_F32_FORCE_ERROR_ENERGY_OUT_P1D 2
#define TELE_ADB_F32_FORCE_ERROR_ENERGY_OUT_P2D 3
int tele_adb_f32_force_error_energy(const float *in, float *out);

/* tele_adb_f32_actuator_exergy: maximum extractable work of both chambers against one reservoir at To. [R] THEORY 4.3; tests/test_energy_two_chamber.py
 *   in:  x (m), P1 (Pa), T1 (K), P2 (Pa), T2 (K)
 *   out: X (J), xbar (m)
 *   operations: 207 (add 76, mul 80, div 8, sqrt 1, transcendental 4, compare 20, select 18) */
#define TELE_ADB_F32_ACTUATOR_EXERGY_N_IN 5
#define TELE_ADB_F32_ACTUATOR_EXERGY_N_OUT 2
#define TELE_ADB_F32_ACTUATOR_EXERGY_N_WORK 39  /* scalar temporaries on the stack */
#define TELE_ADB_F32_ACTUATOR_EXERGY_IN_X 0
#define TELE_ADB_F32_ACTUATOR_EXERGY_IN_P1 1
#define TELE_ADB_F32_ACTUATOR_EXERGY_IN_T1 2
#define TELE_ADB_F32_ACTUATOR_EXERGY_IN_P2 3
#define TELE_ADB_F32_ACTUATOR_EXERGY_IN_T2 4
#define TELE_ADB_F32_ACTUATOR_EXERGY_OUT_X 0
#define TELE_ADB_F32_ACTUATOR_EXERGY_OUT_XBAR 1
int tele_adb_f32_actuator_exergy(const float *in, float *out);

/* tele_adb_f32_port_gains: air power per unit valve opening into W_act (gamma1) and W_e (gamma3), 5/3 valve. [R] THEORY 4.2, 5; tests/test_energy_two_chamber.py
 *   in:  x (m), P1 (Pa), P2 (Pa), Fad (N), u (m^2)
 *   out: gamma1 (W/m^2), gamma3 (W/m^2)
 *   operations: 1506 (add 436, mul 594, div 56, sqrt 4, transcendental 56, compare 224, select 136) */
#define TELE_ADB_F32_PORT_GAINS_N_IN 5
#define TELE_ADB_F32_PORT_GAINS_N_OUT 2
#define TELE_ADB_F32_PORT_GAINS_N_WORK 46  /* scalar temporaries on the stack */
#define TELE_ADB_F32_PORT_GAINS_IN_X 0
#define TELE_ADB_F32_PORT_GAINS_IN_P1 1
#define TELE_ADB_F32_PORT_GAINS_IN_P2 2
#define TELE_ADB_F32_PORT_GAINS_IN_FAD 3
#define TELE_ADB_F32_PORT_GAINS_IN_U 4
#define TELE_ADB_F32_PORT_GAINS_OUT_GAMMA1 0
#define TELE_ADB_F32_PORT_GAINS_OUT_GAMMA3 1
int tele_adb_f32_port_gains(const float *in, float *out);

/* tele_adb_f32_energy_rates: rates of W_act and W_e from the chamber inflows and the piston velocity. [R] THEORY 4.2, 5; tests/test_energy_two_chamber.py
 *   in:  x (m), xdot (m/s), P1 (Pa), P2 (Pa), Fad (N), Fad_dot (N/s), mdot1 (kg/s), mdot2 (kg/s)
 *   out: W_dot (W), We_dot (W)
 *   operations: 1389 (add 414, mul 587, div 42, sqrt 2, transcendental 52, compare 188, select 104) */
#define TELE_ADB_F32_ENERGY_RATES_N_IN 8
#define TELE_ADB_F32_ENERGY_RATES_N_OUT 2
#define TELE_ADB_F32_ENERGY_RATES_N_WORK 32  /* scalar temporaries on the stack */
#define TELE_ADB_F32_ENERGY_RATES_IN_X 0
#define TELE_ADB_F32_ENERGY_RATES_IN_XDOT 1
#define TELE_ADB_F32_ENERGY_RATES_IN_P1 2
#define TELE_ADB_F32_ENERGY_RATES_IN_P2 3
#define TELE_ADB_F32_ENERGY_RATES_IN_FAD 4
#define TELE_ADB_F32_ENERGY_RATES_IN_FAD_DOT 5
#define TELE_ADB_F32_ENERGY_RATES_IN_MDOT1 6
#define TELE_ADB_F32_ENERGY_RATES_IN_MDOT2 7
#define TELE_ADB_F32_ENERGY_RATES_OUT_W_DOT 0
#define TELE_ADB_F32_ENERGY_RATES_OUT_WE_DOT 1
int tele_adb_f32_energy_rates(const float *in, float *out);

/* tele_adb_f32_controller_init: initial teleoperator state from the first measurement. [R] THEORY §7; tests/test_teleoperator.py
 *   in:  meas[9] (mixed), params[21] (mixed)
 *   out: state[18] (mixed)
 *   operations: 1423 (add 404, mul 544, div 50, sqrt 2, transcendental 52, compare 236, select 135) */
#define TELE_ADB_F32_CONTROLLER_INIT_N_IN 30
#define TELE_ADB_F32_CONTROLLER_INIT_N_OUT 18
#define TELE_ADB_F32_CONTROLLER_INIT_N_WORK 18  /* scalar temporaries on the stack */
#define TELE_ADB_F32_CONTROLLER_INIT_IN_MEAS 0
#define TELE_ADB_F32_CONTROLLER_INIT_IN_MEAS_X_MASTER 0
#define TELE_ADB_F32_CONTROLLER_INIT_IN_MEAS_XDOT_MASTER 1
#define TELE_ADB_F32_CONTROLLER_INIT_IN_MEAS_P1_MASTER 2
#define TELE_ADB_F32_CONTROLLER_INIT_IN_MEAS_P2_MASTER 3
#define TELE_ADB_F32_CONTROLLER_INIT_IN_MEAS_FH 4
#define TELE_ADB_F32_CONTROLLER_INIT_IN_MEAS_X_SLAVE 5
#define TELE_ADB_F32_CONTROLLER_INIT_IN_MEAS_XDOT_SLAVE 6
#define TELE_ADB_F32_CONTROLLER_INIT_IN_MEAS_P1_SLAVE 7
#define TELE_ADB_F32_CONTROLLER_INIT_IN_MEAS_P2_SLAVE 8
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS 9
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_RHO 9
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_ETA 10
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_MV 11
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_KP_SLAVE 12
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_KD_SLAVE 13
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_KP0 14
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_KD0 15
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_LAM 16
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_F_CUTOFF 17
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_V_TAU 18
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_TAU_V 19
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_TAU_AW 20
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_DT 21
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_AW_GAP 22
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_AW_SPEED 23
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_E_MIN_MASTER 24
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_E_MAX_MASTER 25
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_E_F0_MASTER 26
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_E_MIN_SLAVE 27
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_E_MAX_SLAVE 28
#define TELE_ADB_F32_CONTROLLER_INIT_IN_PARAMS_E_F0_SLAVE 29
#define TELE_ADB_F32_CONTROLLER_INIT_OUT_STATE 0
#define TELE_ADB_F32_CONTROLLER_INIT_OUT_STATE_XV 0
#define TELE_ADB_F32_CONTROLLER_INIT_OUT_STATE_XV_DOT 1
#define TELE_ADB_F32_CONTROLLER_INIT_OUT_STATE_F 2
#define TELE_ADB_F32_CONTROLLER_INIT_OUT_STATE_F_DOT 3
#define TELE_ADB_F32_CONTROLLER_INIT_OUT_STATE_E_F_MASTER 4
#define TELE_ADB_F32_CONTROLLER_INIT_OUT_STATE_W_PREV_MASTER 5
#define TELE_ADB_F32_CONTROLLER_INIT_OUT_STATE_FA_PREV_MASTER 6
#define TELE_ADB_F32_CONTROLLER_INIT_OUT_STATE_X_PREV_MASTER 7
#define TELE_ADB_F32_CONTROLLER_INIT_OUT_STATE_VIRTUAL_PENDING_MASTER 8
#define TELE_ADB_F32_CONTROLLER_INIT_OUT_STATE_U_VALVE_MASTER 9
#define TELE_ADB_F32_CONTROLLER_INIT_OUT_STATE_XDOT_F_MASTER 10
#define TELE_ADB_F32_CONTROLLER_INIT_OUT_STATE_E_F_SLAVE 11
#define TELE_ADB_F32_CONTROLLER_INIT_OUT_STATE_W_PREV_SLAVE 12
#define TELE_ADB_F32_CONTROLLER_INIT_OUT_STATE_FA_PREV_SLAVE 13
#define TELE_ADB_F32_CONTROLLER_INIT_OUT_STATE_X_PREV_SLAVE 14
#define TELE_ADB_F32_CONTROLLER_INIT_OUT_STATE_VIRTUAL_PENDING_SLAVE 15
#define TELE_ADB_F32_CONTROLLER_INIT_OUT_STATE_U_VALVE_SLAVE 16
#define TELE_ADB_F32_CONTROLLER_INIT_OUT_STATE_XDOT_F_SLAVE 17
int tele_adb_f32_controller_init(const float *in, float *out);

/* tele_adb_f32_controller_step: one fixed-step update of the passive teleoperator, 1 slave(s). [R] THEORY §7, §6.2-6.3; tests/test_teleoperator.py
 *   in:  state[18] (mixed), meas[9] (mixed), params[21] (mixed)
 *   out: u[2] (mixed), next_state[18] (mixed), diag[31] (mixed), command[2] (mixed)
 *   operations: 5256 (add 1510, mul 1562, div 189, sqrt 16, transcendental 115, compare 1121, select 743) */
#define TELE_ADB_F32_CONTROLLER_STEP_N_IN 48
#define TELE_ADB_F32_CONTROLLER_STEP_N_OUT 53
#define TELE_ADB_F32_CONTROLLER_STEP_N_WORK 135  /* scalar temporaries on the stack */
#define TELE_ADB_F32_CONTROLLER_STEP_IN_STATE 0
#define TELE_ADB_F32_CONTROLLER_STEP_IN_STATE_XV 0
#define TELE_ADB_F32_CONTROLLER_STEP_IN_STATE_XV_DOT 1
#define TELE_ADB_F32_CONTROLLER_STEP_IN_STATE_F 2
#define TELE_ADB_F32_CONTROLLER_STEP_IN_STATE_F_DOT 3
#define TELE_ADB_F32_CONTROLLER_STEP_IN_STATE_E_F_MASTER 4
#define TELE_ADB_F32_CONTROLLER_STEP_IN_STATE_W_PREV_MASTER 5
#define TELE_ADB_F32_CONTROLLER_STEP_IN_STATE_FA_PREV_MASTER 6
#define TELE_ADB_F32_CONTROLLER_STEP_IN_STATE_X_PREV_MASTER 7
#define TELE_ADB_F32_CONTROLLER_STEP_IN_STATE_VIRTUAL_PENDING_MASTER 8
#define TELE_ADB_F32_CONTROLLER_STEP_IN_STATE_U_VALVE_MASTER 9
#define TELE_ADB_F32_CONTROLLER_STEP_IN_STATE_XDOT_F_MASTER 10
#define TELE_ADB_F32_CONTROLLER_STEP_IN_STATE_E_F_SLAVE 11
#define TELE_ADB_F32_CONTROLLER_STEP_IN_STATE_W_PREV_SLAVE 12
#define TELE_ADB_F32_CONTROLLER_STEP_IN_STATE_FA_PREV_SLAVE 13
#define TELE_ADB_F32_CONTROLLER_STEP_IN_STATE_X_PREV_SLAVE 14
#define TELE_ADB_F32_CONTROLLER_STEP_IN_STATE_VIRTUAL_PENDING_SLAVE 15
#define TELE_ADB_F32_CONTROLLER_STEP_IN_STATE_U_VALVE_SLAVE 16
#define TELE_ADB_F32_CONTROLLER_STEP_IN_STATE_XDOT_F_SLAVE 17
#define TELE_ADB_F32_CONTROLLER_STEP_IN_MEAS 18
#define TELE_ADB_F32_CONTROLLER_STEP_IN_MEAS_X_MASTER 18
#define TELE_ADB_F32_CONTROLLER_STEP_IN_MEAS_XDOT_MASTER 19
#define TELE_ADB_F32_CONTROLLER_STEP_IN_MEAS_P1_MASTER 20
#define TELE_ADB_F32_CONTROLLER_STEP_IN_MEAS_P2_MASTER 21
#define TELE_ADB_F32_CONTROLLER_STEP_IN_MEAS_FH 22
#define TELE_ADB_F32_CONTROLLER_STEP_IN_MEAS_X_SLAVE 23
#define TELE_ADB_F32_CONTROLLER_STEP_IN_MEAS_XDOT_SLAVE 24
#define TELE_ADB_F32_CONTROLLER_STEP_IN_MEAS_P1_SLAVE 25
#define TELE_ADB_F32_CONTROLLER_STEP_IN_MEAS_P2_SLAVE 26
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS 27
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_RHO 27
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_ETA 28
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_MV 29
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_KP_SLAVE 30
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_KD_SLAVE 31
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_KP0 32
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_KD0 33
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_LAM 34
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_F_CUTOFF 35
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_V_TAU 36
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_TAU_V 37
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_TAU_AW 38
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_DT 39
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_AW_GAP 40
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_AW_SPEED 41
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_E_MIN_MASTER 42
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_E_MAX_MASTER 43
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_E_F0_MASTER 44
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_E_MIN_SLAVE 45
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_E_MAX_SLAVE 46
#define TELE_ADB_F32_CONTROLLER_STEP_IN_PARAMS_E_F0_SLAVE 47
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_U 0
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_U_U_MASTER 0
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_U_U_SLAVE 1
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_NEXT_STATE 2
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_NEXT_STATE_XV 2
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_NEXT_STATE_XV_DOT 3
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_NEXT_STATE_F 4
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_NEXT_STATE_F_DOT 5
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_NEXT_STATE_E_F_MASTER 6
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_NEXT_STATE_W_PREV_MASTER 7
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_NEXT_STATE_FA_PREV_MASTER 8
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_NEXT_STATE_X_PREV_MASTER 9
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_NEXT_STATE_VIRTUAL_PENDING_MASTER 10
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_NEXT_STATE_U_VALVE_MASTER 11
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_NEXT_STATE_XDOT_F_MASTER 12
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_NEXT_STATE_E_F_SLAVE 13
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_NEXT_STATE_W_PREV_SLAVE 14
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_NEXT_STATE_FA_PREV_SLAVE 15
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_NEXT_STATE_X_PREV_SLAVE 16
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_NEXT_STATE_VIRTUAL_PENDING_SLAVE 17
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_NEXT_STATE_U_VALVE_SLAVE 18
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_NEXT_STATE_XDOT_F_SLAVE 19
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG 20
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_STATUS 20
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_XV 21
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_XV_DOT 22
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_F 23
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_F_DOT 24
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_DISCARDED 25
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_VIRTUAL_WORK 26
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_E_F_WEIGHTED 27
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_F_SCALED 28
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_FAD_MASTER 29
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_FAD_DOT_MASTER 30
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_FA_MASTER 31
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_W_ACT_MASTER 32
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_W_E_MASTER 33
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_E_F_MASTER 34
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_P_X_MASTER 35
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_BETA_MASTER 36
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_U_DES_MASTER 37
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_DELTA_MASTER 38
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_XDOT_F_MASTER 39
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_FAD_SLAVE 40
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_FAD_DOT_SLAVE 41
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_FA_SLAVE 42
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_W_ACT_SLAVE 43
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_W_E_SLAVE 44
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_E_F_SLAVE 45
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_P_X_SLAVE 46
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_BETA_SLAVE 47
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_U_DES_SLAVE 48
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_DELTA_SLAVE 49
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_DIAG_XDOT_F_SLAVE 50
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_COMMAND 51
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_COMMAND_CMD_U_MASTER 51
#define TELE_ADB_F32_CONTROLLER_STEP_OUT_COMMAND_CMD_U_SLAVE 52
int tele_adb_f32_controller_step(const float *in, float *out);

#ifdef __cplusplus
}
#endif

#endif /* PNEUPASS_TELE_ADB_F32_H */
