/* ========================================================================================== */
/* GENERATED FILE - DO NOT EDIT. C header of model 'leg_iso' (float).
 * Made by pneupass 0.1.0 (sympy 1.14.0, casadi 3.8.2) from
 * models/leg_iso.toml; edit that file or derive/ and run `make generate`.
 * model hash:     832ea9e0c3e15815f8a35eafbc6c66db7c3766d3d448e380157301f57191754d
 * generator hash: a36b6be3e8c979b7172372c3b840328e899f22faddbff5907de264438265f6cd
 * Arithmetic operations per function:
 *   valve_flow_hip                   40
 *   valve_flows_hip                 134
 *   valve_command_hip                 0
 *   valve_area_hip                    0
 *   actuator_force_hip                4
 *   chamber_pressure_rate_hip         4
 *   chamber_energy_hip               47
 *   chamber_port_effort_hip           4
 *   chamber_exergy_hip               91
 *   chamber_flow_exergy_hip          41
 *   actuator_energy_hip             129
 *   force_error_energy_hip          133
 *   actuator_exergy_hip             207
 *   port_gains_hip                  235
 *   energy_rates_hip                111
 *   valve_flow_thigh                 40
 *   valve_flows_thigh               134
 *   valve_command_thigh               0
 *   valve_area_thigh                  0
 *   actuator_force_thigh              5
 *   chamber_pressure_rate_thigh       4
 *   chamber_energy_thigh             47
 *   chamber_port_effort_thigh         4
 *   chamber_exergy_thigh             91
 *   chamber_flow_exergy_thigh        41
 *   actuator_energy_thigh           133
 *   force_error_energy_thigh        137
 *   actuator_exergy_thigh           210
 *   port_gains_thigh                238
 *   energy_rates_thigh              114
 *   controller_init                 538
 *   controller_step                5845
 */
/* ========================================================================================== */
#ifndef PNEUPASS_LEG_ISO_F32_H
#define PNEUPASS_LEG_ISO_F32_H

#ifdef __cplusplus
extern "C" {
#endif

#define LEG_ISO_F32_MODEL_HASH "832ea9e0c3e15815f8a35eafbc6c66db7c3766d3d448e380157301f57191754d"

/* leg_iso_f32_valve_flow_hip: mass flow through one orifice, reversing for Pd > Pu, laminar near Pd = Pu. [S 3.26-3.28]; laminar region [R] tests/test_valve.py
 *   in:  Pu (Pa), Pd (Pa), Tu (K), u (m^2)
 *   out: mdot (kg/s)
 *   operations: 40 (add 8, mul 8, div 4, sqrt 2, transcendental 2, compare 10, select 6) */
#define LEG_ISO_F32_VALVE_FLOW_HIP_N_IN 4
#define LEG_ISO_F32_VALVE_FLOW_HIP_N_OUT 1
#define LEG_ISO_F32_VALVE_FLOW_HIP_N_WORK 12  /* scalar temporaries on the stack */
#define LEG_ISO_F32_VALVE_FLOW_HIP_IN_PU 0
#define LEG_ISO_F32_VALVE_FLOW_HIP_IN_PD 1
#define LEG_ISO_F32_VALVE_FLOW_HIP_IN_TU 2
#define LEG_ISO_F32_VALVE_FLOW_HIP_IN_U 3
#define LEG_ISO_F32_VALVE_FLOW_HIP_OUT_MDOT 0
int leg_iso_f32_valve_flow_hip(const float *in, float *out);

/* leg_iso_f32_valve_flows_hip: chamber inflows of the 5/3 valve with the model's supply and ambient. [S 3.83-3.84]
 *   in:  P1 (Pa), P2 (Pa), T1 (K), T2 (K), u (m^2)
 *   out: mdot1 (kg/s), mdot2 (kg/s)
 *   operations: 134 (add 30, mul 16, div 12, sqrt 4, transcendental 4, compare 36, select 32) */
#define LEG_ISO_F32_VALVE_FLOWS_HIP_N_IN 5
#define LEG_ISO_F32_VALVE_FLOWS_HIP_N_OUT 2
#define LEG_ISO_F32_VALVE_FLOWS_HIP_N_WORK 21  /* scalar temporaries on the stack */
#define LEG_ISO_F32_VALVE_FLOWS_HIP_IN_P1 0
#define LEG_ISO_F32_VALVE_FLOWS_HIP_IN_P2 1
#define LEG_ISO_F32_VALVE_FLOWS_HIP_IN_T1 2
#define LEG_ISO_F32_VALVE_FLOWS_HIP_IN_T2 3
#define LEG_ISO_F32_VALVE_FLOWS_HIP_IN_U 4
#define LEG_ISO_F32_VALVE_FLOWS_HIP_OUT_MDOT1 0
#define LEG_ISO_F32_VALVE_FLOWS_HIP_OUT_MDOT2 1
int leg_iso_f32_valve_flows_hip(const float *in, float *out);

/* leg_iso_f32_valve_command_hip: the valve signal that opens a signed effective area. [R] THEORY §2 valve map; tests/test_command.py
 *   in:  u (m^2)
 *   out: signal (m^2)
 *   operations: 0 () */
#define LEG_ISO_F32_VALVE_COMMAND_HIP_N_IN 1
#define LEG_ISO_F32_VALVE_COMMAND_HIP_N_OUT 1
#define LEG_ISO_F32_VALVE_COMMAND_HIP_N_WORK 1  /* scalar temporaries on the stack */
#define LEG_ISO_F32_VALVE_COMMAND_HIP_IN_U 0
#define LEG_ISO_F32_VALVE_COMMAND_HIP_OUT_SIGNAL 0
int leg_iso_f32_valve_command_hip(const float *in, float *out);

/* leg_iso_f32_valve_area_hip: the signed effective area a valve signal opens. [R] THEORY §2 valve map; tests/test_command.py
 *   in:  signal (m^2)
 *   out: u (m^2)
 *   operations: 0 () */
#define LEG_ISO_F32_VALVE_AREA_HIP_N_IN 1
#define LEG_ISO_F32_VALVE_AREA_HIP_N_OUT 1
#define LEG_ISO_F32_VALVE_AREA_HIP_N_WORK 1  /* scalar temporaries on the stack */
#define LEG_ISO_F32_VALVE_AREA_HIP_IN_SIGNAL 0
#define LEG_ISO_F32_VALVE_AREA_HIP_OUT_U 0
int leg_iso_f32_valve_area_hip(const float *in, float *out);

/* leg_iso_f32_actuator_force_hip: piston force of the double-acting cylinder. [S 3.1, 3.85]
 *   in:  x (m), P1 (Pa), P2 (Pa)
 *   out: Fa (N)
 *   operations: 4 (add 2, mul 2) */
#define LEG_ISO_F32_ACTUATOR_FORCE_HIP_N_IN 3
#define LEG_ISO_F32_ACTUATOR_FORCE_HIP_N_OUT 1
#define LEG_ISO_F32_ACTUATOR_FORCE_HIP_N_WORK 3  /* scalar temporaries on the stack */
#define LEG_ISO_F32_ACTUATOR_FORCE_HIP_IN_X 0
#define LEG_ISO_F32_ACTUATOR_FORCE_HIP_IN_P1 1
#define LEG_ISO_F32_ACTUATOR_FORCE_HIP_IN_P2 2
#define LEG_ISO_F32_ACTUATOR_FORCE_HIP_OUT_FA 0
int leg_iso_f32_actuator_force_hip(const float *in, float *out);

/* leg_iso_f32_chamber_pressure_rate_hip: pressure rate of one chamber under the isothermal design model. [S 3.82]
 *   in:  P (Pa), V (m^3), mdot (kg/s), Vdot (m^3/s)
 *   out: Pdot (Pa/s)
 *   operations: 4 (add 1, mul 2, div 1) */
#define LEG_ISO_F32_CHAMBER_PRESSURE_RATE_HIP_N_IN 4
#define LEG_ISO_F32_CHAMBER_PRESSURE_RATE_HIP_N_OUT 1
#define LEG_ISO_F32_CHAMBER_PRESSURE_RATE_HIP_N_WORK 3  /* scalar temporaries on the stack */
#define LEG_ISO_F32_CHAMBER_PRESSURE_RATE_HIP_IN_P 0
#define LEG_ISO_F32_CHAMBER_PRESSURE_RATE_HIP_IN_V 1
#define LEG_ISO_F32_CHAMBER_PRESSURE_RATE_HIP_IN_MDOT 2
#define LEG_ISO_F32_CHAMBER_PRESSURE_RATE_HIP_IN_VDOT 3
#define LEG_ISO_F32_CHAMBER_PRESSURE_RATE_HIP_OUT_PDOT 0
int leg_iso_f32_chamber_pressure_rate_hip(const float *in, float *out);

/* leg_iso_f32_chamber_energy_hip: stored work of one chamber against ambient, isothermal process. [R] satisfies S 3.51, 3.67, 3.72; tests/test_energy.py
 *   in:  P (Pa), V (m^3)
 *   out: W (J)
 *   operations: 47 (add 14, mul 13, div 11, transcendental 1, compare 4, select 4) */
#define LEG_ISO_F32_CHAMBER_ENERGY_HIP_N_IN 2
#define LEG_ISO_F32_CHAMBER_ENERGY_HIP_N_OUT 1
#define LEG_ISO_F32_CHAMBER_ENERGY_HIP_N_WORK 15  /* scalar temporaries on the stack */
#define LEG_ISO_F32_CHAMBER_ENERGY_HIP_IN_P 0
#define LEG_ISO_F32_CHAMBER_ENERGY_HIP_IN_V 1
#define LEG_ISO_F32_CHAMBER_ENERGY_HIP_OUT_W 0
int leg_iso_f32_chamber_energy_hip(const float *in, float *out);

/* leg_iso_f32_chamber_port_effort_hip: fluid-port effort of one chamber (R To ln(P/Po)). [S 3.58, 3.67, 3.71, 3.72]; identity proved in tests/test_energy.py
 *   in:  P (Pa)
 *   out: Phi (J/kg)
 *   operations: 4 (add 1, mul 1, div 1, transcendental 1) */
#define LEG_ISO_F32_CHAMBER_PORT_EFFORT_HIP_N_IN 1
#define LEG_ISO_F32_CHAMBER_PORT_EFFORT_HIP_N_OUT 1
#define LEG_ISO_F32_CHAMBER_PORT_EFFORT_HIP_N_WORK 3  /* scalar temporaries on the stack */
#define LEG_ISO_F32_CHAMBER_PORT_EFFORT_HIP_IN_P 0
#define LEG_ISO_F32_CHAMBER_PORT_EFFORT_HIP_OUT_PHI 0
int leg_iso_f32_chamber_port_effort_hip(const float *in, float *out);

/* leg_iso_f32_chamber_exergy_hip: maximum extractable work of one chamber against the ambient (closed-system exergy). [R] THEORY 4.3; tests/test_energy.py
 *   in:  P (Pa), T (K), V (m^3)
 *   out: X (J)
 *   operations: 91 (add 30, mul 29, div 14, transcendental 2, compare 8, select 8) */
#define LEG_ISO_F32_CHAMBER_EXERGY_HIP_N_IN 3
#define LEG_ISO_F32_CHAMBER_EXERGY_HIP_N_OUT 1
#define LEG_ISO_F32_CHAMBER_EXERGY_HIP_N_WORK 19  /* scalar temporaries on the stack */
#define LEG_ISO_F32_CHAMBER_EXERGY_HIP_IN_P 0
#define LEG_ISO_F32_CHAMBER_EXERGY_HIP_IN_T 1
#define LEG_ISO_F32_CHAMBER_EXERGY_HIP_IN_V 2
#define LEG_ISO_F32_CHAMBER_EXERGY_HIP_OUT_X 0
int leg_iso_f32_chamber_exergy_hip(const float *in, float *out);

/* leg_iso_f32_chamber_flow_exergy_hip: flow exergy: the fluid-port effort of the exergy. [R] THEORY 4.3; tests/test_energy.py
 *   in:  P (Pa), T (K)
 *   out: psi (J/kg)
 *   operations: 41 (add 15, mul 15, div 1, transcendental 2, compare 4, select 4) */
#define LEG_ISO_F32_CHAMBER_FLOW_EXERGY_HIP_N_IN 2
#define LEG_ISO_F32_CHAMBER_FLOW_EXERGY_HIP_N_OUT 1
#define LEG_ISO_F32_CHAMBER_FLOW_EXERGY_HIP_N_WORK 16  /* scalar temporaries on the stack */
#define LEG_ISO_F32_CHAMBER_FLOW_EXERGY_HIP_IN_P 0
#define LEG_ISO_F32_CHAMBER_FLOW_EXERGY_HIP_IN_T 1
#define LEG_ISO_F32_CHAMBER_FLOW_EXERGY_HIP_OUT_PSI 0
int leg_iso_f32_chamber_flow_exergy_hip(const float *in, float *out);

/* leg_iso_f32_actuator_energy_hip: stored work of both chambers against their equilibrium (closed-form root). [S 3.85, 3.90-3.93]; root and W [R] tests/test_equilibrium.py, tests/test_energy_two_chamber.py
 *   in:  x (m), P1 (Pa), P2 (Pa)
 *   out: W (J), xbar (m), Pbar1 (Pa), Pbar2 (Pa)
 *   operations: 129 (add 50, mul 46, div 8, sqrt 1, transcendental 2, compare 12, select 10) */
#define LEG_ISO_F32_ACTUATOR_ENERGY_HIP_N_IN 3
#define LEG_ISO_F32_ACTUATOR_ENERGY_HIP_N_OUT 4
#define LEG_ISO_F32_ACTUATOR_ENERGY_HIP_N_WORK 26  /* scalar temporaries on the stack */
#define LEG_ISO_F32_ACTUATOR_ENERGY_HIP_IN_X 0
#define LEG_ISO_F32_ACTUATOR_ENERGY_HIP_IN_P1 1
#define LEG_ISO_F32_ACTUATOR_ENERGY_HIP_IN_P2 2
#define LEG_ISO_F32_ACTUATOR_ENERGY_HIP_OUT_W 0
#define LEG_ISO_F32_ACTUATOR_ENERGY_HIP_OUT_XBAR 1
#define LEG_ISO_F32_ACTUATOR_ENERGY_HIP_OUT_PBAR1 2
#define LEG_ISO_F32_ACTUATOR_ENERGY_HIP_OUT_PBAR2 3
int leg_iso_f32_actuator_energy_hip(const float *in, float *out);

/* leg_iso_f32_force_error_energy_hip: force-error energy W_e and virtual position x_d (closed-form root). [R] THEORY 5; tests/test_energy_two_chamber.py
 *   in:  x (m), P1 (Pa), P2 (Pa), Fad (N)
 *   out: We (J), xd (m), P1d (Pa), P2d (Pa)
 *   operations: 133 (add 54, mul 46, div 8, sqrt 1, transcendental 2, compare 12, select 10) */
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_HIP_N_IN 4
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_HIP_N_OUT 4
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_HIP_N_WORK 26  /* scalar temporaries on the stack */
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_HIP_IN_X 0
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_HIP_IN_P1 1
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_HIP_IN_P2 2
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_HIP_IN_FAD 3
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_HIP_OUT_WE 0
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_HIP_OUT_XD 1
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_HIP_OUT_P1D 2
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_HIP_OUT_P2D 3
int leg_iso_f32_force_error_energy_hip(const float *in, float *out);

/* leg_iso_f32_actuator_exergy_hip: maximum extractable work of both chambers against one reservoir at To. [R] THEORY 4.3; tests/test_energy_two_chamber.py
 *   in:  x (m), P1 (Pa), T1 (K), P2 (Pa), T2 (K)
 *   out: X (J), xbar (m)
 *   operations: 207 (add 76, mul 80, div 8, sqrt 1, transcendental 4, compare 20, select 18) */
#define LEG_ISO_F32_ACTUATOR_EXERGY_HIP_N_IN 5
#define LEG_ISO_F32_ACTUATOR_EXERGY_HIP_N_OUT 2
#define LEG_ISO_F32_ACTUATOR_EXERGY_HIP_N_WORK 39  /* scalar temporaries on the stack */
#define LEG_ISO_F32_ACTUATOR_EXERGY_HIP_IN_X 0
#define LEG_ISO_F32_ACTUATOR_EXERGY_HIP_IN_P1 1
#define LEG_ISO_F32_ACTUATOR_EXERGY_HIP_IN_T1 2
#define LEG_ISO_F32_ACTUATOR_EXERGY_HIP_IN_P2 3
#define LEG_ISO_F32_ACTUATOR_EXERGY_HIP_IN_T2 4
#define LEG_ISO_F32_ACTUATOR_EXERGY_HIP_OUT_X 0
#define LEG_ISO_F32_ACTUATOR_EXERGY_HIP_OUT_XBAR 1
int leg_iso_f32_actuator_exergy_hip(const float *in, float *out);

/* leg_iso_f32_port_gains_hip: air power per unit valve opening into W_act (gamma1) and W_e (gamma3), 5/3 valve. [R] THEORY 4.2, 5; tests/test_energy_two_chamber.py
 *   in:  x (m), P1 (Pa), P2 (Pa), Fad (N), u (m^2)
 *   out: gamma1 (W/m^2), gamma3 (W/m^2)
 *   operations: 235 (add 69, mul 52, div 22, sqrt 4, transcendental 8, compare 44, select 36) */
#define LEG_ISO_F32_PORT_GAINS_HIP_N_IN 5
#define LEG_ISO_F32_PORT_GAINS_HIP_N_OUT 2
#define LEG_ISO_F32_PORT_GAINS_HIP_N_WORK 38  /* scalar temporaries on the stack */
#define LEG_ISO_F32_PORT_GAINS_HIP_IN_X 0
#define LEG_ISO_F32_PORT_GAINS_HIP_IN_P1 1
#define LEG_ISO_F32_PORT_GAINS_HIP_IN_P2 2
#define LEG_ISO_F32_PORT_GAINS_HIP_IN_FAD 3
#define LEG_ISO_F32_PORT_GAINS_HIP_IN_U 4
#define LEG_ISO_F32_PORT_GAINS_HIP_OUT_GAMMA1 0
#define LEG_ISO_F32_PORT_GAINS_HIP_OUT_GAMMA3 1
int leg_iso_f32_port_gains_hip(const float *in, float *out);

/* leg_iso_f32_energy_rates_hip: rates of W_act and W_e from the chamber inflows and the piston velocity. [R] THEORY 4.2, 5; tests/test_energy_two_chamber.py
 *   in:  x (m), xdot (m/s), P1 (Pa), P2 (Pa), Fad (N), Fad_dot (N/s), mdot1 (kg/s), mdot2 (kg/s)
 *   out: W_dot (W), We_dot (W)
 *   operations: 111 (add 42, mul 43, div 8, sqrt 2, transcendental 4, compare 8, select 4) */
#define LEG_ISO_F32_ENERGY_RATES_HIP_N_IN 8
#define LEG_ISO_F32_ENERGY_RATES_HIP_N_OUT 2
#define LEG_ISO_F32_ENERGY_RATES_HIP_N_WORK 26  /* scalar temporaries on the stack */
#define LEG_ISO_F32_ENERGY_RATES_HIP_IN_X 0
#define LEG_ISO_F32_ENERGY_RATES_HIP_IN_XDOT 1
#define LEG_ISO_F32_ENERGY_RATES_HIP_IN_P1 2
#define LEG_ISO_F32_ENERGY_RATES_HIP_IN_P2 3
#define LEG_ISO_F32_ENERGY_RATES_HIP_IN_FAD 4
#define LEG_ISO_F32_ENERGY_RATES_HIP_IN_FAD_DOT 5
#define LEG_ISO_F32_ENERGY_RATES_HIP_IN_MDOT1 6
#define LEG_ISO_F32_ENERGY_RATES_HIP_IN_MDOT2 7
#define LEG_ISO_F32_ENERGY_RATES_HIP_OUT_W_DOT 0
#define LEG_ISO_F32_ENERGY_RATES_HIP_OUT_WE_DOT 1
int leg_iso_f32_energy_rates_hip(const float *in, float *out);

/* leg_iso_f32_valve_flow_thigh: mass flow through one orifice, reversing for Pd > Pu, laminar near Pd = Pu. [S 3.26-3.28]; laminar region [R] tests/test_valve.py
 *   in:  Pu (Pa), Pd (Pa), Tu (K), u (m^2)
 *   out: mdot (kg/s)
 *   operations: 40 (add 8, mul 8, div 4, sqrt 2, transcendental 2, compare 10, select 6) */
#define LEG_ISO_F32_VALVE_FLOW_THIGH_N_IN 4
#define LEG_ISO_F32_VALVE_FLOW_THIGH_N_OUT 1
#define LEG_ISO_F32_VALVE_FLOW_THIGH_N_WORK 12  /* scalar temporaries on the stack */
#define LEG_ISO_F32_VALVE_FLOW_THIGH_IN_PU 0
#define LEG_ISO_F32_VALVE_FLOW_THIGH_IN_PD 1
#define LEG_ISO_F32_VALVE_FLOW_THIGH_IN_TU 2
#define LEG_ISO_F32_VALVE_FLOW_THIGH_IN_U 3
#define LEG_ISO_F32_VALVE_FLOW_THIGH_OUT_MDOT 0
int leg_iso_f32_valve_flow_thigh(const float *in, float *out);

/* leg_iso_f32_valve_flows_thigh: chamber inflows of the 5/3 valve with the model's supply and ambient. [S 3.83-3.84]
 *   in:  P1 (Pa), P2 (Pa), T1 (K), T2 (K), u (m^2)
 *   out: mdot1 (kg/s), mdot2 (kg/s)
 *   operations: 134 (add 30, mul 16, div 12, sqrt 4, transcendental 4, compare 36, select 32) */
#define LEG_ISO_F32_VALVE_FLOWS_THIGH_N_IN 5
#define LEG_ISO_F32_VALVE_FLOWS_THIGH_N_OUT 2
#define LEG_ISO_F32_VALVE_FLOWS_THIGH_N_WORK 21  /* scalar temporaries on the stack */
#define LEG_ISO_F32_VALVE_FLOWS_THIGH_IN_P1 0
#define LEG_ISO_F32_VALVE_FLOWS_THIGH_IN_P2 1
#define LEG_ISO_F32_VALVE_FLOWS_THIGH_IN_T1 2
#define LEG_ISO_F32_VALVE_FLOWS_THIGH_IN_T2 3
#define LEG_ISO_F32_VALVE_FLOWS_THIGH_IN_U 4
#define LEG_ISO_F32_VALVE_FLOWS_THIGH_OUT_MDOT1 0
#define LEG_ISO_F32_VALVE_FLOWS_THIGH_OUT_MDOT2 1
int leg_iso_f32_valve_flows_thigh(const float *in, float *out);

/* leg_iso_f32_valve_command_thigh: the valve signal that opens a signed effective area. [R] THEORY §2 valve map; tests/test_command.py
 *   in:  u (m^2)
 *   out: signal (m^2)
 *   operations: 0 () */
#define LEG_ISO_F32_VALVE_COMMAND_THIGH_N_IN 1
#define LEG_ISO_F32_VALVE_COMMAND_THIGH_N_OUT 1
#define LEG_ISO_F32_VALVE_COMMAND_THIGH_N_WORK 1  /* scalar temporaries on the stack */
#define LEG_ISO_F32_VALVE_COMMAND_THIGH_IN_U 0
#define LEG_ISO_F32_VALVE_COMMAND_THIGH_OUT_SIGNAL 0
int leg_iso_f32_valve_command_thigh(const float *in, float *out);

/* leg_iso_f32_valve_area_thigh: the signed effective area a valve signal opens. [R] THEORY §2 valve map; tests/test_command.py
 *   in:  signal (m^2)
 *   out: u (m^2)
 *   operations: 0 () */
#define LEG_ISO_F32_VALVE_AREA_THIGH_N_IN 1
#define LEG_ISO_F32_VALVE_AREA_THIGH_N_OUT 1
#define LEG_ISO_F32_VALVE_AREA_THIGH_N_WORK 1  /* scalar temporaries on the stack */
#define LEG_ISO_F32_VALVE_AREA_THIGH_IN_SIGNAL 0
#define LEG_ISO_F32_VALVE_AREA_THIGH_OUT_U 0
int leg_iso_f32_valve_area_thigh(const float *in, float *out);

/* leg_iso_f32_actuator_force_thigh: piston force of the double-acting cylinder. [S 3.1, 3.85]
 *   in:  x (m), P1 (Pa), P2 (Pa)
 *   out: Fa (N)
 *   operations: 5 (add 2, mul 2, div 1) */
#define LEG_ISO_F32_ACTUATOR_FORCE_THIGH_N_IN 3
#define LEG_ISO_F32_ACTUATOR_FORCE_THIGH_N_OUT 1
#define LEG_ISO_F32_ACTUATOR_FORCE_THIGH_N_WORK 3  /* scalar temporaries on the stack */
#define LEG_ISO_F32_ACTUATOR_FORCE_THIGH_IN_X 0
#define LEG_ISO_F32_ACTUATOR_FORCE_THIGH_IN_P1 1
#define LEG_ISO_F32_ACTUATOR_FORCE_THIGH_IN_P2 2
#define LEG_ISO_F32_ACTUATOR_FORCE_THIGH_OUT_FA 0
int leg_iso_f32_actuator_force_thigh(const float *in, float *out);

/* leg_iso_f32_chamber_pressure_rate_thigh: pressure rate of one chamber under the isothermal design model. [S 3.82]
 *   in:  P (Pa), V (m^3), mdot (kg/s), Vdot (m^3/s)
 *   out: Pdot (Pa/s)
 *   operations: 4 (add 1, mul 2, div 1) */
#define LEG_ISO_F32_CHAMBER_PRESSURE_RATE_THIGH_N_IN 4
#define LEG_ISO_F32_CHAMBER_PRESSURE_RATE_THIGH_N_OUT 1
#define LEG_ISO_F32_CHAMBER_PRESSURE_RATE_THIGH_N_WORK 3  /* scalar temporaries on the stack */
#define LEG_ISO_F32_CHAMBER_PRESSURE_RATE_THIGH_IN_P 0
#define LEG_ISO_F32_CHAMBER_PRESSURE_RATE_THIGH_IN_V 1
#define LEG_ISO_F32_CHAMBER_PRESSURE_RATE_THIGH_IN_MDOT 2
#define LEG_ISO_F32_CHAMBER_PRESSURE_RATE_THIGH_IN_VDOT 3
#define LEG_ISO_F32_CHAMBER_PRESSURE_RATE_THIGH_OUT_PDOT 0
int leg_iso_f32_chamber_pressure_rate_thigh(const float *in, float *out);

/* leg_iso_f32_chamber_energy_thigh: stored work of one chamber against ambient, isothermal process. [R] satisfies S 3.51, 3.67, 3.72; tests/test_energy.py
 *   in:  P (Pa), V (m^3)
 *   out: W (J)
 *   operations: 47 (add 14, mul 13, div 11, transcendental 1, compare 4, select 4) */
#define LEG_ISO_F32_CHAMBER_ENERGY_THIGH_N_IN 2
#define LEG_ISO_F32_CHAMBER_ENERGY_THIGH_N_OUT 1
#define LEG_ISO_F32_CHAMBER_ENERGY_THIGH_N_WORK 15  /* scalar temporaries on the stack */
#define LEG_ISO_F32_CHAMBER_ENERGY_THIGH_IN_P 0
#define LEG_ISO_F32_CHAMBER_ENERGY_THIGH_IN_V 1
#define LEG_ISO_F32_CHAMBER_ENERGY_THIGH_OUT_W 0
int leg_iso_f32_chamber_energy_thigh(const float *in, float *out);

/* leg_iso_f32_chamber_port_effort_thigh: fluid-port effort of one chamber (R To ln(P/Po)). [S 3.58, 3.67, 3.71, 3.72]; identity proved in tests/test_energy.py
 *   in:  P (Pa)
 *   out: Phi (J/kg)
 *   operations: 4 (add 1, mul 1, div 1, transcendental 1) */
#define LEG_ISO_F32_CHAMBER_PORT_EFFORT_THIGH_N_IN 1
#define LEG_ISO_F32_CHAMBER_PORT_EFFORT_THIGH_N_OUT 1
#define LEG_ISO_F32_CHAMBER_PORT_EFFORT_THIGH_N_WORK 3  /* scalar temporaries on the stack */
#define LEG_ISO_F32_CHAMBER_PORT_EFFORT_THIGH_IN_P 0
#define LEG_ISO_F32_CHAMBER_PORT_EFFORT_THIGH_OUT_PHI 0
int leg_iso_f32_chamber_port_effort_thigh(const float *in, float *out);

/* leg_iso_f32_chamber_exergy_thigh: maximum extractable work of one chamber against the ambient (closed-system exergy). [R] THEORY 4.3; tests/test_energy.py
 *   in:  P (Pa), T (K), V (m^3)
 *   out: X (J)
 *   operations: 91 (add 30, mul 29, div 14, transcendental 2, compare 8, select 8) */
#define LEG_ISO_F32_CHAMBER_EXERGY_THIGH_N_IN 3
#define LEG_ISO_F32_CHAMBER_EXERGY_THIGH_N_OUT 1
#define LEG_ISO_F32_CHAMBER_EXERGY_THIGH_N_WORK 19  /* scalar temporaries on the stack */
#define LEG_ISO_F32_CHAMBER_EXERGY_THIGH_IN_P 0
#define LEG_ISO_F32_CHAMBER_EXERGY_THIGH_IN_T 1
#define LEG_ISO_F32_CHAMBER_EXERGY_THIGH_IN_V 2
#define LEG_ISO_F32_CHAMBER_EXERGY_THIGH_OUT_X 0
int leg_iso_f32_chamber_exergy_thigh(const float *in, float *out);

/* leg_iso_f32_chamber_flow_exergy_thigh: flow exergy: the fluid-port effort of the exergy. [R] THEORY 4.3; tests/test_energy.py
 *   in:  P (Pa), T (K)
 *   out: psi (J/kg)
 *   operations: 41 (add 15, mul 15, div 1, transcendental 2, compare 4, select 4) */
#define LEG_ISO_F32_CHAMBER_FLOW_EXERGY_THIGH_N_IN 2
#define LEG_ISO_F32_CHAMBER_FLOW_EXERGY_THIGH_N_OUT 1
#define LEG_ISO_F32_CHAMBER_FLOW_EXERGY_THIGH_N_WORK 16  /* scalar temporaries on the stack */
#define LEG_ISO_F32_CHAMBER_FLOW_EXERGY_THIGH_IN_P 0
#define LEG_ISO_F32_CHAMBER_FLOW_EXERGY_THIGH_IN_T 1
#define LEG_ISO_F32_CHAMBER_FLOW_EXERGY_THIGH_OUT_PSI 0
int leg_iso_f32_chamber_flow_exergy_thigh(const float *in, float *out);

/* leg_iso_f32_actuator_energy_thigh: stored work of both chambers against their equilibrium (closed-form root). [S 3.85, 3.90-3.93]; root and W [R] tests/test_equilibrium.py, tests/test_energy_two_chamber.py
 *   in:  x (m), P1 (Pa), P2 (Pa)
 *   out: W (J), xbar (m), Pbar1 (Pa), Pbar2 (Pa)
 *   operations: 133 (add 50, mul 46, div 12, sqrt 1, transcendental 2, compare 12, select 10) */
#define LEG_ISO_F32_ACTUATOR_ENERGY_THIGH_N_IN 3
#define LEG_ISO_F32_ACTUATOR_ENERGY_THIGH_N_OUT 4
#define LEG_ISO_F32_ACTUATOR_ENERGY_THIGH_N_WORK 27  /* scalar temporaries on the stack */
#define LEG_ISO_F32_ACTUATOR_ENERGY_THIGH_IN_X 0
#define LEG_ISO_F32_ACTUATOR_ENERGY_THIGH_IN_P1 1
#define LEG_ISO_F32_ACTUATOR_ENERGY_THIGH_IN_P2 2
#define LEG_ISO_F32_ACTUATOR_ENERGY_THIGH_OUT_W 0
#define LEG_ISO_F32_ACTUATOR_ENERGY_THIGH_OUT_XBAR 1
#define LEG_ISO_F32_ACTUATOR_ENERGY_THIGH_OUT_PBAR1 2
#define LEG_ISO_F32_ACTUATOR_ENERGY_THIGH_OUT_PBAR2 3
int leg_iso_f32_actuator_energy_thigh(const float *in, float *out);

/* leg_iso_f32_force_error_energy_thigh: force-error energy W_e and virtual position x_d (closed-form root). [R] THEORY 5; tests/test_energy_two_chamber.py
 *   in:  x (m), P1 (Pa), P2 (Pa), Fad (N)
 *   out: We (J), xd (m), P1d (Pa), P2d (Pa)
 *   operations: 137 (add 54, mul 46, div 12, sqrt 1, transcendental 2, compare 12, select 10) */
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_THIGH_N_IN 4
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_THIGH_N_OUT 4
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_THIGH_N_WORK 27  /* scalar temporaries on the stack */
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_THIGH_IN_X 0
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_THIGH_IN_P1 1
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_THIGH_IN_P2 2
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_THIGH_IN_FAD 3
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_THIGH_OUT_WE 0
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_THIGH_OUT_XD 1
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_THIGH_OUT_P1D 2
#define LEG_ISO_F32_FORCE_ERROR_ENERGY_THIGH_OUT_P2D 3
int leg_iso_f32_force_error_energy_thigh(const float *in, float *out);

/* leg_iso_f32_actuator_exergy_thigh: maximum extractable work of both chambers against one reservoir at To. [R] THEORY 4.3; tests/test_energy_two_chamber.py
 *   in:  x (m), P1 (Pa), T1 (K), P2 (Pa), T2 (K)
 *   out: X (J), xbar (m)
 *   operations: 210 (add 76, mul 78, div 13, sqrt 1, transcendental 4, compare 20, select 18) */
#define LEG_ISO_F32_ACTUATOR_EXERGY_THIGH_N_IN 5
#define LEG_ISO_F32_ACTUATOR_EXERGY_THIGH_N_OUT 2
#define LEG_ISO_F32_ACTUATOR_EXERGY_THIGH_N_WORK 40  /* scalar temporaries on the stack */
#define LEG_ISO_F32_ACTUATOR_EXERGY_THIGH_IN_X 0
#define LEG_ISO_F32_ACTUATOR_EXERGY_THIGH_IN_P1 1
#define LEG_ISO_F32_ACTUATOR_EXERGY_THIGH_IN_T1 2
#define LEG_ISO_F32_ACTUATOR_EXERGY_THIGH_IN_P2 3
#define LEG_ISO_F32_ACTUATOR_EXERGY_THIGH_IN_T2 4
#define LEG_ISO_F32_ACTUATOR_EXERGY_THIGH_OUT_X 0
#define LEG_ISO_F32_ACTUATOR_EXERGY_THIGH_OUT_XBAR 1
int leg_iso_f32_actuator_exergy_thigh(const float *in, float *out);

/* leg_iso_f32_port_gains_thigh: air power per unit valve opening into W_act (gamma1) and W_e (gamma3), 5/3 valve. [R] THEORY 4.2, 5; tests/test_energy_two_chamber.py
 *   in:  x (m), P1 (Pa), P2 (Pa), Fad (N), u (m^2)
 *   out: gamma1 (W/m^2), gamma3 (W/m^2)
 *   operations: 238 (add 69, mul 52, div 25, sqrt 4, transcendental 8, compare 44, select 36) */
#define LEG_ISO_F32_PORT_GAINS_THIGH_N_IN 5
#define LEG_ISO_F32_PORT_GAINS_THIGH_N_OUT 2
#define LEG_ISO_F32_PORT_GAINS_THIGH_N_WORK 37  /* scalar temporaries on the stack */
#define LEG_ISO_F32_PORT_GAINS_THIGH_IN_X 0
#define LEG_ISO_F32_PORT_GAINS_THIGH_IN_P1 1
#define LEG_ISO_F32_PORT_GAINS_THIGH_IN_P2 2
#define LEG_ISO_F32_PORT_GAINS_THIGH_IN_FAD 3
#define LEG_ISO_F32_PORT_GAINS_THIGH_IN_U 4
#define LEG_ISO_F32_PORT_GAINS_THIGH_OUT_GAMMA1 0
#define LEG_ISO_F32_PORT_GAINS_THIGH_OUT_GAMMA3 1
int leg_iso_f32_port_gains_thigh(const float *in, float *out);

/* leg_iso_f32_energy_rates_thigh: rates of W_act and W_e from the chamber inflows and the piston velocity. [R] THEORY 4.2, 5; tests/test_energy_two_chamber.py
 *   in:  x (m), xdot (m/s), P1 (Pa), P2 (Pa), Fad (N), Fad_dot (N/s), mdot1 (kg/s), mdot2 (kg/s)
 *   out: W_dot (W), We_dot (W)
 *   operations: 114 (add 42, mul 43, div 11, sqrt 2, transcendental 4, compare 8, select 4) */
#define LEG_ISO_F32_ENERGY_RATES_THIGH_N_IN 8
#define LEG_ISO_F32_ENERGY_RATES_THIGH_N_OUT 2
#define LEG_ISO_F32_ENERGY_RATES_THIGH_N_WORK 26  /* scalar temporaries on the stack */
#define LEG_ISO_F32_ENERGY_RATES_THIGH_IN_X 0
#define LEG_ISO_F32_ENERGY_RATES_THIGH_IN_XDOT 1
#define LEG_ISO_F32_ENERGY_RATES_THIGH_IN_P1 2
#define LEG_ISO_F32_ENERGY_RATES_THIGH_IN_P2 3
#define LEG_ISO_F32_ENERGY_RATES_THIGH_IN_FAD 4
#define LEG_ISO_F32_ENERGY_RATES_THIGH_IN_FAD_DOT 5
#define LEG_ISO_F32_ENERGY_RATES_THIGH_IN_MDOT1 6
#define LEG_ISO_F32_ENERGY_RATES_THIGH_IN_MDOT2 7
#define LEG_ISO_F32_ENERGY_RATES_THIGH_OUT_W_DOT 0
#define LEG_ISO_F32_ENERGY_RATES_THIGH_OUT_WE_DOT 1
int leg_iso_f32_energy_rates_thigh(const float *in, float *out);

/* leg_iso_f32_controller_init: initial leg controller state from the first measurement. [R] THEORY §8; tests/test_leg.py
 *   in:  meas[21] (mixed), params[40] (mixed)
 *   out: state[45] (mixed)
 *   operations: 538 (add 156, mul 122, div 30, sqrt 9, transcendental 15, compare 133, select 73) */
#define LEG_ISO_F32_CONTROLLER_INIT_N_IN 61
#define LEG_ISO_F32_CONTROLLER_INIT_N_OUT 45
#define LEG_ISO_F32_CONTROLLER_INIT_N_WORK 51  /* scalar temporaries on the stack */
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS 0
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_Q1 0
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_Q2 1
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_Q3 2
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_QD1 3
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_QD2 4
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_QD3 5
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_P1_HIP 6
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_P1_THIGH 7
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_P1_KNEE 8
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_P2_HIP 9
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_P2_THIGH 10
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_P2_KNEE 11
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_TAU_H1 12
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_TAU_H2 13
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_TAU_H3 14
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_QM1 15
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_QM2 16
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_QM3 17
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_QMD1 18
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_QMD2 19
#define LEG_ISO_F32_CONTROLLER_INIT_IN_MEAS_QMD3 20
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS 21
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_RHO 21
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_RHO_M 22
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_MV1 23
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_MV2 24
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_MV3 25
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_KP1 26
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_KP2 27
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_KP3 28
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_KD1 29
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_KD2 30
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_KD3 31
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_KPM1 32
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_KPM2 33
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_KPM3 34
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_KDM1 35
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_KDM2 36
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_KDM3 37
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_LAM 38
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_F_CUTOFF 39
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_V_TAU 40
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_TAU_V 41
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_TAU_AW 42
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_DT 43
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_AW_GAP 44
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_AW_SPEED 45
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_TAU_MAX 46
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_FRICTION_FF 47
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_MASTER_LOCKED 48
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_E_MIN_HIP 49
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_E_MAX_HIP 50
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_E_F0_HIP 51
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_E_MIN_THIGH 52
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_E_MAX_THIGH 53
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_E_F0_THIGH 54
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_E_MIN_KNEE 55
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_E_MAX_KNEE 56
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_E_F0_KNEE 57
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_E_MIN_MASTER 58
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_E_MAX_MASTER 59
#define LEG_ISO_F32_CONTROLLER_INIT_IN_PARAMS_E_F0_MASTER 60
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE 0
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_QV1 0
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_QV2 1
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_QV3 2
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_QVD1 3
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_QVD2 4
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_QVD3 5
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_F1 6
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_F2 7
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_F3 8
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_FD1 9
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_FD2 10
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_FD3 11
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_QD_F1 12
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_QD_F2 13
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_QD_F3 14
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_QMD_F1 15
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_QMD_F2 16
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_QMD_F3 17
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_S_VIRTUAL 18
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_E_F_HIP 19
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_W_PREV_HIP 20
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_FA_PREV_HIP 21
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_X_PREV_HIP 22
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_VIRTUAL_PENDING_HIP 23
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_U_VALVE_HIP 24
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_E_F_THIGH 25
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_W_PREV_THIGH 26
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_FA_PREV_THIGH 27
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_X_PREV_THIGH 28
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_VIRTUAL_PENDING_THIGH 29
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_U_VALVE_THIGH 30
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_E_F_KNEE 31
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_W_PREV_KNEE 32
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_FA_PREV_KNEE 33
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_X_PREV_KNEE 34
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_VIRTUAL_PENDING_KNEE 35
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_U_VALVE_KNEE 36
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_E_F_MASTER 37
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_TAU_PREV1 38
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_TAU_PREV2 39
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_TAU_PREV3 40
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_QM_PREV1 41
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_QM_PREV2 42
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_QM_PREV3 43
#define LEG_ISO_F32_CONTROLLER_INIT_OUT_STATE_VIRTUAL_PENDING_MASTER 44
int leg_iso_f32_controller_init(const float *in, float *out);

/* leg_iso_f32_controller_step: one fixed-step update of the passive crawler-leg controller. [R] THEORY §8, §6.2-6.3, §7; tests/test_leg.py
 *   in:  state[45] (mixed), meas[21] (mixed), params[40] (mixed)
 *   out: u[6] (mixed), next_state[45] (mixed), diag[55] (mixed), command[6] (mixed)
 *   operations: 5845 (add 1818, mul 1299, div 325, sqrt 34, transcendental 67, compare 1329, select 973) */
#define LEG_ISO_F32_CONTROLLER_STEP_N_IN 106
#define LEG_ISO_F32_CONTROLLER_STEP_N_OUT 112
#define LEG_ISO_F32_CONTROLLER_STEP_N_WORK 327  /* scalar temporaries on the stack */
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE 0
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_QV1 0
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_QV2 1
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_QV3 2
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_QVD1 3
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_QVD2 4
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_QVD3 5
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_F1 6
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_F2 7
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_F3 8
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_FD1 9
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_FD2 10
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_FD3 11
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_QD_F1 12
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_QD_F2 13
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_QD_F3 14
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_QMD_F1 15
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_QMD_F2 16
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_QMD_F3 17
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_S_VIRTUAL 18
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_E_F_HIP 19
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_W_PREV_HIP 20
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_FA_PREV_HIP 21
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_X_PREV_HIP 22
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_VIRTUAL_PENDING_HIP 23
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_U_VALVE_HIP 24
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_E_F_THIGH 25
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_W_PREV_THIGH 26
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_FA_PREV_THIGH 27
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_X_PREV_THIGH 28
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_VIRTUAL_PENDING_THIGH 29
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_U_VALVE_THIGH 30
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_E_F_KNEE 31
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_W_PREV_KNEE 32
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_FA_PREV_KNEE 33
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_X_PREV_KNEE 34
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_VIRTUAL_PENDING_KNEE 35
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_U_VALVE_KNEE 36
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_E_F_MASTER 37
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_TAU_PREV1 38
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_TAU_PREV2 39
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_TAU_PREV3 40
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_QM_PREV1 41
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_QM_PREV2 42
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_QM_PREV3 43
#define LEG_ISO_F32_CONTROLLER_STEP_IN_STATE_VIRTUAL_PENDING_MASTER 44
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS 45
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_Q1 45
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_Q2 46
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_Q3 47
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_QD1 48
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_QD2 49
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_QD3 50
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_P1_HIP 51
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_P1_THIGH 52
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_P1_KNEE 53
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_P2_HIP 54
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_P2_THIGH 55
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_P2_KNEE 56
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_TAU_H1 57
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_TAU_H2 58
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_TAU_H3 59
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_QM1 60
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_QM2 61
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_QM3 62
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_QMD1 63
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_QMD2 64
#define LEG_ISO_F32_CONTROLLER_STEP_IN_MEAS_QMD3 65
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS 66
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_RHO 66
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_RHO_M 67
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_MV1 68
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_MV2 69
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_MV3 70
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_KP1 71
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_KP2 72
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_KP3 73
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_KD1 74
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_KD2 75
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_KD3 76
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_KPM1 77
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_KPM2 78
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_KPM3 79
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_KDM1 80
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_KDM2 81
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_KDM3 82
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_LAM 83
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_F_CUTOFF 84
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_V_TAU 85
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_TAU_V 86
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_TAU_AW 87
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_DT 88
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_AW_GAP 89
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_AW_SPEED 90
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_TAU_MAX 91
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_FRICTION_FF 92
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_MASTER_LOCKED 93
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_E_MIN_HIP 94
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_E_MAX_HIP 95
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_E_F0_HIP 96
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_E_MIN_THIGH 97
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_E_MAX_THIGH 98
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_E_F0_THIGH 99
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_E_MIN_KNEE 100
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_E_MAX_KNEE 101
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_E_F0_KNEE 102
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_E_MIN_MASTER 103
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_E_MAX_MASTER 104
#define LEG_ISO_F32_CONTROLLER_STEP_IN_PARAMS_E_F0_MASTER 105
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_U 0
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_U_U_HIP 0
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_U_U_THIGH 1
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_U_U_KNEE 2
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_U_TAU_M1 3
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_U_TAU_M2 4
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_U_TAU_M3 5
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE 6
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_QV1 6
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_QV2 7
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_QV3 8
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_QVD1 9
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_QVD2 10
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_QVD3 11
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_F1 12
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_F2 13
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_F3 14
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_FD1 15
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_FD2 16
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_FD3 17
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_QD_F1 18
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_QD_F2 19
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_QD_F3 20
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_QMD_F1 21
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_QMD_F2 22
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_QMD_F3 23
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_S_VIRTUAL 24
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_E_F_HIP 25
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_W_PREV_HIP 26
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_FA_PREV_HIP 27
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_X_PREV_HIP 28
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_VIRTUAL_PENDING_HIP 29
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_U_VALVE_HIP 30
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_E_F_THIGH 31
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_W_PREV_THIGH 32
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_FA_PREV_THIGH 33
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_X_PREV_THIGH 34
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_VIRTUAL_PENDING_THIGH 35
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_U_VALVE_THIGH 36
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_E_F_KNEE 37
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_W_PREV_KNEE 38
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_FA_PREV_KNEE 39
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_X_PREV_KNEE 40
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_VIRTUAL_PENDING_KNEE 41
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_U_VALVE_KNEE 42
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_E_F_MASTER 43
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_TAU_PREV1 44
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_TAU_PREV2 45
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_TAU_PREV3 46
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_QM_PREV1 47
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_QM_PREV2 48
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_QM_PREV3 49
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_NEXT_STATE_VIRTUAL_PENDING_MASTER 50
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG 51
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_STATUS 51
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_QV1 52
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_QV2 53
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_QV3 54
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_QVD1 55
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_QVD2 56
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_QVD3 57
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_F1 58
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_F2 59
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_F3 60
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_TAU_1_1 61
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_TAU_1_2 62
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_TAU_1_3 63
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_TAU_0_1 64
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_TAU_0_2 65
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_TAU_0_3 66
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_DISCARDED 67
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_VIRTUAL_WORK 68
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_S_VIRTUAL 69
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_E_F_WEIGHTED 70
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_FAD_HIP 71
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_FAD_DOT_HIP 72
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_FA_HIP 73
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_TAU_A_HIP 74
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_W_ACT_HIP 75
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_W_E_HIP 76
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_E_F_HIP 77
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_BETA_HIP 78
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_U_DES_HIP 79
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_DELTA_HIP 80
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_FAD_THIGH 81
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_FAD_DOT_THIGH 82
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_FA_THIGH 83
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_TAU_A_THIGH 84
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_W_ACT_THIGH 85
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_W_E_THIGH 86
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_E_F_THIGH 87
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_BETA_THIGH 88
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_U_DES_THIGH 89
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_DELTA_THIGH 90
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_FAD_KNEE 91
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_FAD_DOT_KNEE 92
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_FA_KNEE 93
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_TAU_A_KNEE 94
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_W_ACT_KNEE 95
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_W_E_KNEE 96
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_E_F_KNEE 97
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_BETA_KNEE 98
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_U_DES_KNEE 99
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_DELTA_KNEE 100
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_TAU_MD1 101
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_TAU_MD2 102
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_TAU_MD3 103
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_E_F_MASTER 104
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_DIAG_BETA_MASTER 105
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_COMMAND 106
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_COMMAND_CMD_U_HIP 106
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_COMMAND_CMD_U_THIGH 107
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_COMMAND_CMD_U_KNEE 108
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_COMMAND_CMD_TAU_M1 109
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_COMMAND_CMD_TAU_M2 110
#define LEG_ISO_F32_CONTROLLER_STEP_OUT_COMMAND_CMD_TAU_M3 111
int leg_iso_f32_controller_step(const float *in, float *out);

#ifdef __cplusplus
}
#endif

#endif /* PNEUPASS_LEG_ISO_F32_H */
