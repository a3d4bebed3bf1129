/* ========================================================================================== */
/* GENERATED FILE - DO NOT EDIT. C header of model 'hpa_rs_adb' (double).
 * Made by pneupass 0.1.0 (sympy 1.14.0, casadi 3.8.2) from
 * models/hpa_rs_adb.toml; edit that file or derive/ and run `make generate`.
 * model hash:     4fc43b991c9f86a269da7292f90abe5ea5f61129127654cf7b69a50a96780c25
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
 *   controller_init                 603
 *   controller_step                2574
 */
/* ========================================================================================== */
#ifndef PNEUPASS_HPA_RS_ADB_H
#define PNEUPASS_HPA_RS_ADB_H

#ifdef __cplusplus
extern "C" {
#endif

#define HPA_RS_ADB_MODEL_HASH "4fc43b991c9f86a269da7292f90abe5ea5f61129127654cf7b69a50a96780c25"

/* hpa_rs_adb_valve_flow: mass flow through one orifice, reversing for Pd > Pu, laminar near Pd = Pu. [S 3.26-3.28]; laminar region [R] tests/test_valve.py
 *   in:  Pu (Pa), Pd (Pa), Tu (K), u (m^2)
 *   out: mdot (kg/s)
 *   operations: 40 (add 8, mul 8, div 4, sqrt 2, transcendental 2, compare 10, select 6) */
#define HPA_RS_ADB_VALVE_FLOW_N_IN 4
#define HPA_RS_ADB_VALVE_FLOW_N_OUT 1
#define HPA_RS_ADB_VALVE_FLOW_N_WORK 12  /* scalar temporaries on the stack */
#define HPA_RS_ADB_VALVE_FLOW_IN_PU 0
#define HPA_RS_ADB_VALVE_FLOW_IN_PD 1
#define HPA_RS_ADB_VALVE_FLOW_IN_TU 2
#define HPA_RS_ADB_VALVE_FLOW_IN_U 3
#define HPA_RS_ADB_VALVE_FLOW_OUT_MDOT 0
int hpa_rs_adb_valve_flow(const double *in, double *out);

/* hpa_rs_adb_valve_flows: chamber inflows of the 5/3 valve with the model's supply and ambient. [S 3.83-3.84]
 *   in:  P1 (Pa), P2 (Pa), T1 (K), T2 (K), u (m^2)
 *   out: mdot1 (kg/s), mdot2 (kg/s)
 *   operations: 134 (add 30, mul 16, div 12, sqrt 4, transcendental 4, compare 36, select 32) */
#define HPA_RS_ADB_VALVE_FLOWS_N_IN 5
#define HPA_RS_ADB_VALVE_FLOWS_N_OUT 2
#define HPA_RS_ADB_VALVE_FLOWS_N_WORK 21  /* scalar temporaries on the stack */
#define HPA_RS_ADB_VALVE_FLOWS_IN_P1 0
#define HPA_RS_ADB_VALVE_FLOWS_IN_P2 1
#define HPA_RS_ADB_VALVE_FLOWS_IN_T1 2
#define HPA_RS_ADB_VALVE_FLOWS_IN_T2 3
#define HPA_RS_ADB_VALVE_FLOWS_IN_U 4
#define HPA_RS_ADB_VALVE_FLOWS_OUT_MDOT1 0
#define HPA_RS_ADB_VALVE_FLOWS_OUT_MDOT2 1
int hpa_rs_adb_valve_flows(const double *in, double *out);

/* hpa_rs_adb_valve_command: the valve signal that opens a signed effective area. [R] THEORY §2 valve map; tests/test_command.py
 *   in:  u (m^2)
 *   out: signal (m^2)
 *   operations: 0 () */
#define HPA_RS_ADB_VALVE_COMMAND_N_IN 1
#define HPA_RS_ADB_VALVE_COMMAND_N_OUT 1
#define HPA_RS_ADB_VALVE_COMMAND_N_WORK 1  /* scalar temporaries on the stack */
#define HPA_RS_ADB_VALVE_COMMAND_IN_U 0
#define HPA_RS_ADB_VALVE_COMMAND_OUT_SIGNAL 0
int hpa_rs_adb_valve_command(const double *in, double *out);

/* hpa_rs_adb_valve_area: the signed effective area a valve signal opens. [R] THEORY §2 valve map; tests/test_command.py
 *   in:  signal (m^2)
 *   out: u (m^2)
 *   operations: 0 () */
#define HPA_RS_ADB_VALVE_AREA_N_IN 1
#define HPA_RS_ADB_VALVE_AREA_N_OUT 1
#define HPA_RS_ADB_VALVE_AREA_N_WORK 1  /* scalar temporaries on the stack */
#define HPA_RS_ADB_VALVE_AREA_IN_SIGNAL 0
#define HPA_RS_ADB_VALVE_AREA_OUT_U 0
int hpa_rs_adb_valve_area(const double *in, double *out);

/* hpa_rs_adb_actuator_force: piston force of the double-acting cylinder. [S 3.1, 3.85]
 *   in:  x (m), P1 (Pa), P2 (Pa)
 *   out: Fa (N)
 *   operations: 4 (add 2, mul 2) */
#define HPA_RS_ADB_ACTUATOR_FORCE_N_IN 3
#define HPA_RS_ADB_ACTUATOR_FORCE_N_OUT 1
#define HPA_RS_ADB_ACTUATOR_FORCE_N_WORK 3  /* scalar temporaries on the stack */
#define HPA_RS_ADB_ACTUATOR_FORCE_IN_X 0
#define HPA_RS_ADB_ACTUATOR_FORCE_IN_P1 1
#define HPA_RS_ADB_ACTUATOR_FORCE_IN_P2 2
#define HPA_RS_ADB_ACTUATOR_FORCE_OUT_FA 0
int hpa_rs_adb_actuator_force(const double *in, double *out);

/* hpa_rs_adb_chamber_pressure_rate: pressure rate of one chamber under the adiabatic design model. [S 3.79]
 *   in:  P (Pa), V (m^3), mdot (kg/s), Vdot (m^3/s)
 *   out: Pdot (Pa/s)
 *   operations: 9 (add 1, mul 5, div 1, transcendental 2) */
#define HPA_RS_ADB_CHAMBER_PRESSURE_RATE_N_IN 4
#define HPA_RS_ADB_CHAMBER_PRESSURE_RATE_N_OUT 1
#define HPA_RS_ADB_CHAMBER_PRESSURE_RATE_N_WORK 4  /* scalar temporaries on the stack */
#define HPA_RS_ADB_CHAMBER_PRESSURE_RATE_IN_P 0
#define HPA_RS_ADB_CHAMBER_PRESSURE_RATE_IN_V 1
#define HPA_RS_ADB_CHAMBER_PRESSURE_RATE_IN_MDOT 2
#define HPA_RS_ADB_CHAMBER_PRESSURE_RATE_IN_VDOT 3
#define HPA_RS_ADB_CHAMBER_PRESSURE_RATE_OUT_PDOT 0
int hpa_rs_adb_chamber_pressure_rate(const double *in, double *out);

/* hpa_rs_adb_chamber_energy: stored work of one chamber against ambient, adiabatic process. [S 3.39]; tests/test_energy.py
 *   in:  P (Pa), V (m^3)
 *   out: W (J)
 *   operations: 45 (add 13, mul 18, div 1, transcendental 5, compare 4, select 4) */
#define HPA_RS_ADB_CHAMBER_ENERGY_N_IN 2
#define HPA_RS_ADB_CHAMBER_ENERGY_N_OUT 1
#define HPA_RS_ADB_CHAMBER_ENERGY_N_WORK 15  /* scalar temporaries on the stack */
#define HPA_RS_ADB_CHAMBER_ENERGY_IN_P 0
#define HPA_RS_ADB_CHAMBER_ENERGY_IN_V 1
#define HPA_RS_ADB_CHAMBER_ENERGY_OUT_W 0
int hpa_rs_adb_chamber_energy(const double *in, double *out);

/* hpa_rs_adb_chamber_port_effort: fluid-port effort of one chamber (Cp (T - To)). [S 3.58, 3.67, 3.71, 3.72]; identity proved in tests/test_energy.py
 *   in:  P (Pa)
 *   out: Phi (J/kg)
 *   operations: 6 (add 1, mul 2, div 1, transcendental 2) */
#define HPA_RS_ADB_CHAMBER_PORT_EFFORT_N_IN 1
#define HPA_RS_ADB_CHAMBER_PORT_EFFORT_N_OUT 1
#define HPA_RS_ADB_CHAMBER_PORT_EFFORT_N_WORK 4  /* scalar temporaries on the stack */
#define HPA_RS_ADB_CHAMBER_PORT_EFFORT_IN_P 0
#define HPA_RS_ADB_CHAMBER_PORT_EFFORT_OUT_PHI 0
int hpa_rs_adb_chamber_port_effort(const double *in, double *out);

/* hpa_rs_adb_chamber_exergy: maximum extractable work of one chamber against the ambient (closed-system exergy). [R] THEORY 4.3; tests/test_energy.py
 *   in:  P (Pa), T (K), V (m^3)
 *   out: X (J)
 *   operations: 91 (add 30, mul 29, div 14, transcendental 2, compare 8, select 8) */
#define HPA_RS_ADB_CHAMBER_EXERGY_N_IN 3
#define HPA_RS_ADB_CHAMBER_EXERGY_N_OUT 1
#define HPA_RS_ADB_CHAMBER_EXERGY_N_WORK 19  /* scalar temporaries on the stack */
#define HPA_RS_ADB_CHAMBER_EXERGY_IN_P 0
#define HPA_RS_ADB_CHAMBER_EXERGY_IN_T 1
#define HPA_RS_ADB_CHAMBER_EXERGY_IN_V 2
#define HPA_RS_ADB_CHAMBER_EXERGY_OUT_X 0
int hpa_rs_adb_chamber_exergy(const double *in, double *out);

/* hpa_rs_adb_chamber_flow_exergy: flow exergy: the fluid-port effort of the exergy. [R] THEORY 4.3; tests/test_energy.py
 *   in:  P (Pa), T (K)
 *   out: psi (J/kg)
 *   operations: 41 (add 15, mul 15, div 1, transcendental 2, compare 4, select 4) */
#define HPA_RS_ADB_CHAMBER_FLOW_EXERGY_N_IN 2
#define HPA_RS_ADB_CHAMBER_FLOW_EXERGY_N_OUT 1
#define HPA_RS_ADB_CHAMBER_FLOW_EXERGY_N_WORK 16  /* scalar temporaries on the stack */
#define HPA_RS_ADB_CHAMBER_FLOW_EXERGY_IN_P 0
#define HPA_RS_ADB_CHAMBER_FLOW_EXERGY_IN_T 1
#define HPA_RS_ADB_CHAMBER_FLOW_EXERGY_OUT_PSI 0
int hpa_rs_adb_chamber_flow_exergy(const double *in, double *out);

/* hpa_rs_adb_actuator_energy: stored work of both chambers against their equilibrium (bracketed Halley root). [S 3.85, 3.90-3.93]; root and W [R] tests/test_equilibrium.py, tests/test_energy_two_chamber.py
 *   in:  x (m), P1 (Pa), P2 (Pa)
 *   out: W (J), xbar (m), Pbar1 (Pa), Pbar2 (Pa)
 *   operations: 768 (add 230, mul 323, div 22, sqrt 1, transcendental 30, compare 102, select 60) */
#define HPA_RS_ADB_ACTUATOR_ENERGY_N_IN 3
#define HPA_RS_ADB_ACTUATOR_ENERGY_N_OUT 4
#define HPA_RS_ADB_ACTUATOR_ENERGY_N_WORK 31  /* scalar temporaries on the stack */
#define HPA_RS_ADB_ACTUATOR_ENERGY_IN_X 0
#define HPA_RS_ADB_ACTUATOR_ENERGY_IN_P1 1
#define HPA_RS_ADB_ACTUATOR_ENERGY_IN_P2 2
#define HPA_RS_ADB_ACTUATOR_ENERGY_OUT_W 0
#define HPA_RS_ADB_ACTUATOR_ENERGY_OUT_XBAR 1
#define HPA_RS_ADB_ACTUATOR_ENERGY_OUT_PBAR1 2
#define HPA_RS_ADB_ACTUATOR_ENERGY_OUT_PBAR2 3
int hpa_rs_adb_actuator_energy(const double *in, double *out);

/* hpa_rs_adb_force_error_energy: force-error energy W_e and virtual position x_d (bracketed Halley root). [R] THEORY 5; tests/test_energy_two_chamber.py
 *   in:  x (m), P1 (Pa), P2 (Pa), Fad (N)
 *   out: We (J), xd (m), P1d (Pa), P2d (Pa)
 *   operations: 771 (add 231, mul 325, div 22, sqrt 1, transcendental 30, compare 102, select 60) */
#define HPA_RS_ADB_FORCE_ERROR_ENERGY_N_IN 4
#define HPA_RS_ADB_FORCE_ERROR_ENERGY_N_OUT 4
#define HPA_RS_ADB_FORCE_ERROR_ENERGY_N_WORK 31  /* scalar temporaries on the stack */
#define HPA_RS_ADB_FORCE_ERROR_ENERGY_IN_X 0
#define HPA_RS_ADB_FORCE_ERROR_ENERGY_IN_P1 1
#define HPA_RS_ADB_FORCE_ERROR_ENERGY_IN_P2 2
#define HPA_RS_ADB_FORCE_ERROR_ENERGY_IN_FAD 3
#define HPA_RS_ADB_FORCE_ERROR_ENERGY_OUT_WE 0
#define HPA_RS_ADB_FORCE_ERROR_ENERGY_OUT_XD 1
#define HPA_RS_ADB_FORCE_ERROR_ENERGY_OUT_P1D 2
#define HPA_RS_ADB_FORCE_ERROR_ENERGY_OUT_P2D 3
int hpa_rs_adb_force_error_energy(const double *in, double *out);

/* hpa_rs_adb_actuator_exergy: maximum extractable work of both chambers against one reservoir at To. [R] THEORY 4.3; tests/test_energy_two_chamber.py
 *   in:  x (m), P1 (Pa), T1 (K), P2 (Pa), T2 (K)
 *   out: X (J), xbar (m)
 *   operations: 207 (add 76, mul 80, div 8, sqrt 1, transcendental 4, compare 20, select 18) */
#define HPA_RS_ADB_ACTUATOR_EXERGY_N_IN 5
#define HPA_RS_ADB_ACTUATOR_EXERGY_N_OUT 2
#define HPA_RS_ADB_ACTUATOR_EXERGY_N_WORK 39  /* scalar temporaries on the stack */
#define HPA_RS_ADB_ACTUATOR_EXERGY_IN_X 0
#define HPA_RS_ADB_ACTUATOR_EXERGY_IN_P1 1
#define HPA_RS_ADB_ACTUATOR_EXERGY_IN_T1 2
#define HPA_RS_ADB_ACTUATOR_EXERGY_IN_P2 3
#define HPA_RS_ADB_ACTUATOR_EXERGY_IN_T2 4
#define HPA_RS_ADB_ACTUATOR_EXERGY_OUT_X 0
#define HPA_RS_ADB_ACTUATOR_EXERGY_OUT_XBAR 1
int hpa_rs_adb_actuator_exergy(const double *in, double *out);

/* hpa_rs_adb_port_gains: air power per unit valve opening into W_act (gamma1) and W_e (gamma3), 5/3 valve. [R] THEORY 4.2, 5; tests/test_energy_two_chamber.py
 *   in:  x (m), P1 (Pa), P2 (Pa), Fad (N), u (m^2)
 *   out: gamma1 (W/m^2), gamma3 (W/m^2)
 *   operations: 1506 (add 436, mul 594, div 56, sqrt 4, transcendental 56, compare 224, select 136) */
#define HPA_RS_ADB_PORT_GAINS_N_IN 5
#define HPA_RS_ADB_PORT_GAINS_N_OUT 2
#define HPA_RS_ADB_PORT_GAINS_N_WORK 46  /* scalar temporaries on the stack */
#define HPA_RS_ADB_PORT_GAINS_IN_X 0
#define HPA_RS_ADB_PORT_GAINS_IN_P1 1
#define HPA_RS_ADB_PORT_GAINS_IN_P2 2
#define HPA_RS_ADB_PORT_GAINS_IN_FAD 3
#define HPA_RS_ADB_PORT_GAINS_IN_U 4
#define HPA_RS_ADB_PORT_GAINS_OUT_GAMMA1 0
#define HPA_RS_ADB_PORT_GAINS_OUT_GAMMA3 1
int hpa_rs_adb_port_gains(const double *in, double *out);

/* hpa_rs_adb_energy_rates: rates of W_act and W_e from the chamber inflows and the piston velocity. [R] THEORY 4.2, 5; tests/test_energy_two_chamber.py
 *   in:  x (m), xdot (m/s), P1 (Pa), P2 (Pa), Fad (N), Fad_dot (N/s), mdot1 (kg/s), mdot2 (kg/s)
 *   out: W_dot (W), We_dot (W)
 *   operations: 1389 (add 414, mul 587, div 42, sqrt 2, transcendental 52, compare 188, select 104) */
#define HPA_RS_ADB_ENERGY_RATES_N_IN 8
#define HPA_RS_ADB_ENERGY_RATES_N_OUT 2
#define HPA_RS_ADB_ENERGY_RATES_N_WORK 32  /* scalar temporaries on the stack */
#define HPA_RS_ADB_ENERGY_RATES_IN_X 0
#define HPA_RS_ADB_ENERGY_RATES_IN_XDOT 1
#define HPA_RS_ADB_ENERGY_RATES_IN_P1 2
#define HPA_RS_ADB_ENERGY_RATES_IN_P2 3
#define HPA_RS_ADB_ENERGY_RATES_IN_FAD 4
#define HPA_RS_ADB_ENERGY_RATES_IN_FAD_DOT 5
#define HPA_RS_ADB_ENERGY_RATES_IN_MDOT1 6
#define HPA_RS_ADB_ENERGY_RATES_IN_MDOT2 7
#define HPA_RS_ADB_ENERGY_RATES_OUT_W_DOT 0
#define HPA_RS_ADB_ENERGY_RATES_OUT_WE_DOT 1
int hpa_rs_adb_energy_rates(const double *in, double *out);

/* hpa_rs_adb_controller_init: initial controller state from the first measurement. [R] THEORY §6.3, §9; tests/test_metering.py
 *   in:  meas[6] (mixed), params[16] (mixed)
 *   out: state[11] (mixed)
 *   operations: 603 (add 173, mul 229, div 23, sqrt 1, transcendental 18, compare 102, select 57) */
#define HPA_RS_ADB_CONTROLLER_INIT_N_IN 22
#define HPA_RS_ADB_CONTROLLER_INIT_N_OUT 11
#define HPA_RS_ADB_CONTROLLER_INIT_N_WORK 32  /* scalar temporaries on the stack */
#define HPA_RS_ADB_CONTROLLER_INIT_IN_MEAS 0
#define HPA_RS_ADB_CONTROLLER_INIT_IN_MEAS_X 0
#define HPA_RS_ADB_CONTROLLER_INIT_IN_MEAS_XDOT 1
#define HPA_RS_ADB_CONTROLLER_INIT_IN_MEAS_P1 2
#define HPA_RS_ADB_CONTROLLER_INIT_IN_MEAS_P2 3
#define HPA_RS_ADB_CONTROLLER_INIT_IN_MEAS_FH 4
#define HPA_RS_ADB_CONTROLLER_INIT_IN_MEAS_PS 5
#define HPA_RS_ADB_CONTROLLER_INIT_IN_PARAMS 6
#define HPA_RS_ADB_CONTROLLER_INIT_IN_PARAMS_RHO 6
#define HPA_RS_ADB_CONTROLLER_INIT_IN_PARAMS_MV 7
#define HPA_RS_ADB_CONTROLLER_INIT_IN_PARAMS_KE 8
#define HPA_RS_ADB_CONTROLLER_INIT_IN_PARAMS_KP 9
#define HPA_RS_ADB_CONTROLLER_INIT_IN_PARAMS_LAM 10
#define HPA_RS_ADB_CONTROLLER_INIT_IN_PARAMS_E_MIN 11
#define HPA_RS_ADB_CONTROLLER_INIT_IN_PARAMS_E_MAX 12
#define HPA_RS_ADB_CONTROLLER_INIT_IN_PARAMS_E_F0 13
#define HPA_RS_ADB_CONTROLLER_INIT_IN_PARAMS_F_CUTOFF 14
#define HPA_RS_ADB_CONTROLLER_INIT_IN_PARAMS_V_TAU 15
#define HPA_RS_ADB_CONTROLLER_INIT_IN_PARAMS_TAU_V 16
#define HPA_RS_ADB_CONTROLLER_INIT_IN_PARAMS_TAU_AW 17
#define HPA_RS_ADB_CONTROLLER_INIT_IN_PARAMS_DT 18
#define HPA_RS_ADB_CONTROLLER_INIT_IN_PARAMS_AW_GAP 19
#define HPA_RS_ADB_CONTROLLER_INIT_IN_PARAMS_AW_SPEED 20
#define HPA_RS_ADB_CONTROLLER_INIT_IN_PARAMS_FLOW_MARGIN 21
#define HPA_RS_ADB_CONTROLLER_INIT_OUT_STATE 0
#define HPA_RS_ADB_CONTROLLER_INIT_OUT_STATE_XV 0
#define HPA_RS_ADB_CONTROLLER_INIT_OUT_STATE_XV_DOT 1
#define HPA_RS_ADB_CONTROLLER_INIT_OUT_STATE_F 2
#define HPA_RS_ADB_CONTROLLER_INIT_OUT_STATE_F_DOT 3
#define HPA_RS_ADB_CONTROLLER_INIT_OUT_STATE_E_F 4
#define HPA_RS_ADB_CONTROLLER_INIT_OUT_STATE_W_PREV 5
#define HPA_RS_ADB_CONTROLLER_INIT_OUT_STATE_FA_PREV 6
#define HPA_RS_ADB_CONTROLLER_INIT_OUT_STATE_X_PREV 7
#define HPA_RS_ADB_CONTROLLER_INIT_OUT_STATE_VIRTUAL_PENDING 8
#define HPA_RS_ADB_CONTROLLER_INIT_OUT_STATE_U_VALVE 9
#define HPA_RS_ADB_CONTROLLER_INIT_OUT_STATE_XDOT_F 10
int hpa_rs_adb_controller_init(const double *in, double *out);

/* hpa_rs_adb_controller_step: one fixed-step update of the passive amplifier on a 5/3 valve, measured supply. [R] THEORY §6.1-6.3, §9; tests/test_metering.py
 *   in:  state[11] (mixed), meas[6] (mixed), params[16] (mixed)
 *   out: u (m^2), next_state[11] (mixed), diag[22] (mixed), command (m^2)
 *   operations: 2574 (add 759, mul 777, div 90, sqrt 8, transcendental 45, compare 509, select 386) */
#define HPA_RS_ADB_CONTROLLER_STEP_N_IN 33
#define HPA_RS_ADB_CONTROLLER_STEP_N_OUT 35
#define HPA_RS_ADB_CONTROLLER_STEP_N_WORK 161  /* scalar temporaries on the stack */
#define HPA_RS_ADB_CONTROLLER_STEP_IN_STATE 0
#define HPA_RS_ADB_CONTROLLER_STEP_IN_STATE_XV 0
#define HPA_RS_ADB_CONTROLLER_STEP_IN_STATE_XV_DOT 1
#define HPA_RS_ADB_CONTROLLER_STEP_IN_STATE_F 2
#define HPA_RS_ADB_CONTROLLER_STEP_IN_STATE_F_DOT 3
#define HPA_RS_ADB_CONTROLLER_STEP_IN_STATE_E_F 4
#define HPA_RS_ADB_CONTROLLER_STEP_IN_STATE_W_PREV 5
#define HPA_RS_ADB_CONTROLLER_STEP_IN_STATE_FA_PREV 6
#define HPA_RS_ADB_CONTROLLER_STEP_IN_STATE_X_PREV 7
#define HPA_RS_ADB_CONTROLLER_STEP_IN_STATE_VIRTUAL_PENDING 8
#define HPA_RS_ADB_CONTROLLER_STEP_IN_STATE_U_VALVE 9
#define HPA_RS_ADB_CONTROLLER_STEP_IN_STATE_XDOT_F 10
#define HPA_RS_ADB_CONTROLLER_STEP_IN_MEAS 11
#define HPA_RS_ADB_CONTROLLER_STEP_IN_MEAS_X 11
#define HPA_RS_ADB_CONTROLLER_STEP_IN_MEAS_XDOT 12
#define HPA_RS_ADB_CONTROLLER_STEP_IN_MEAS_P1 13
#define HPA_RS_ADB_CONTROLLER_STEP_IN_MEAS_P2 14
#define HPA_RS_ADB_CONTROLLER_STEP_IN_MEAS_FH 15
#define HPA_RS_ADB_CONTROLLER_STEP_IN_MEAS_PS 16
#define HPA_RS_ADB_CONTROLLER_STEP_IN_PARAMS 17
#define HPA_RS_ADB_CONTROLLER_STEP_IN_PARAMS_RHO 17
#define HPA_RS_ADB_CONTROLLER_STEP_IN_PARAMS_MV 18
#define HPA_RS_ADB_CONTROLLER_STEP_IN_PARAMS_KE 19
#define HPA_RS_ADB_CONTROLLER_STEP_IN_PARAMS_KP 20
#define HPA_RS_ADB_CONTROLLER_STEP_IN_PARAMS_LAM 21
#define HPA_RS_ADB_CONTROLLER_STEP_IN_PARAMS_E_MIN 22
#define HPA_RS_ADB_CONTROLLER_STEP_IN_PARAMS_E_MAX 23
#define HPA_RS_ADB_CONTROLLER_STEP_IN_PARAMS_E_F0 24
#define HPA_RS_ADB_CONTROLLER_STEP_IN_PARAMS_F_CUTOFF 25
#define HPA_RS_ADB_CONTROLLER_STEP_IN_PARAMS_V_TAU 26
#define HPA_RS_ADB_CONTROLLER_STEP_IN_PARAMS_TAU_V 27
#define HPA_RS_ADB_CONTROLLER_STEP_IN_PARAMS_TAU_AW 28
#define HPA_RS_ADB_CONTROLLER_STEP_IN_PARAMS_DT 29
#define HPA_RS_ADB_CONTROLLER_STEP_IN_PARAMS_AW_GAP 30
#define HPA_RS_ADB_CONTROLLER_STEP_IN_PARAMS_AW_SPEED 31
#define HPA_RS_ADB_CONTROLLER_STEP_IN_PARAMS_FLOW_MARGIN 32
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_U 0
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_NEXT_STATE 1
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_NEXT_STATE_XV 1
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_NEXT_STATE_XV_DOT 2
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_NEXT_STATE_F 3
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_NEXT_STATE_F_DOT 4
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_NEXT_STATE_E_F 5
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_NEXT_STATE_W_PREV 6
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_NEXT_STATE_FA_PREV 7
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_NEXT_STATE_X_PREV 8
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_NEXT_STATE_VIRTUAL_PENDING 9
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_NEXT_STATE_U_VALVE 10
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_NEXT_STATE_XDOT_F 11
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG 12
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_FAD 12
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_FAD_DOT 13
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_FA 14
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_W_ACT 15
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_W_E 16
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_E_F 17
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_P_X 18
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_STATUS 19
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_BETA 20
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_XV 21
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_XV_DOT 22
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_F 23
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_F_DOT 24
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_DISCARDED 25
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_VIRTUAL_WORK 26
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_U_DES 27
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_DELTA 28
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_XE 29
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_XE_DOT 30
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_XDOT_F 31
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_N 32
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_DIAG_GAM 33
#define HPA_RS_ADB_CONTROLLER_STEP_OUT_COMMAND 34
int hpa_rs_adb_controller_step(const double *in, double *out);

#ifdef __cplusplus
}
#endif

#endif /* PNEUPASS_HPA_RS_ADB_H */
