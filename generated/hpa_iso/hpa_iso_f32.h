/* ========================================================================================== */
/* GENERATED FILE - DO NOT EDIT. C header of model 'hpa_iso' (float).
 * Made by pneupass 0.1.0 (sympy 1.14.0, casadi 3.8.2) from
 * models/hpa_iso.toml; edit that file or derive/ and run `make generate`.
 * model hash:     7123bd974fdadc2fc7fc44abc9899dd7d0e0be1beb0d5824ad87ce9c44d87cf0
 * generator hash: b9aee24a6174b49a2ab100089f191c322fa44002f47f3a203628a19830c9aa3f
 * Arithmetic operations per function:
 *   valve_flow                       39
 *   valve_flows                     132
 *   actuator_force                    4
 *   chamber_pressure_rate             4
 */
/* ========================================================================================== */
#ifndef PNEUPASS_HPA_ISO_F32_H
#define PNEUPASS_HPA_ISO_F32_H

#ifdef __cplusplus
extern "C" {
#endif

#define HPA_ISO_F32_MODEL_HASH "7123bd974fdadc2fc7fc44abc9899dd7d0e0be1beb0d5824ad87ce9c44d87cf0"

/* hpa_iso_f32_valve_flow: mass flow through one orifice, reversing for Pd > Pu, laminar near Pd = Pu. [S 3.26-3.28]; laminar region [R] tests/test_valve.py
 *   in:  Pu (Pa), Pd (Pa), Tu (K), u (m^2)
 *   out: mdot (kg/s)
 *   operations: 39 (add 6, mul 9, div 3, sqrt 2, transcendental 3, compare 10, select 6) */
#define HPA_ISO_F32_VALVE_FLOW_N_IN 4
#define HPA_ISO_F32_VALVE_FLOW_N_OUT 1
#define HPA_ISO_F32_VALVE_FLOW_N_WORK 11  /* scalar temporaries on the stack */
#define HPA_ISO_F32_VALVE_FLOW_IN_PU 0
#define HPA_ISO_F32_VALVE_FLOW_IN_PD 1
#define HPA_ISO_F32_VALVE_FLOW_IN_TU 2
#define HPA_ISO_F32_VALVE_FLOW_IN_U 3
#define HPA_ISO_F32_VALVE_FLOW_OUT_MDOT 0
int hpa_iso_f32_valve_flow(const float *in, float *out);

/* hpa_iso_f32_valve_flows: chamber inflows of the 5/3 valve with the model's supply and ambient. [S 3.83-3.84]
 *   in:  P1 (Pa), P2 (Pa), T1 (K), T2 (K), u (m^2)
 *   out: mdot1 (kg/s), mdot2 (kg/s)
 *   operations: 132 (add 26, mul 18, div 10, sqrt 4, transcendental 6, compare 36, select 32) */
#define HPA_ISO_F32_VALVE_FLOWS_N_IN 5
#define HPA_ISO_F32_VALVE_FLOWS_N_OUT 2
#define HPA_ISO_F32_VALVE_FLOWS_N_WORK 21  /* scalar temporaries on the stack */
#define HPA_ISO_F32_VALVE_FLOWS_IN_P1 0
#define HPA_ISO_F32_VALVE_FLOWS_IN_P2 1
#define HPA_ISO_F32_VALVE_FLOWS_IN_T1 2
#define HPA_ISO_F32_VALVE_FLOWS_IN_T2 3
#define HPA_ISO_F32_VALVE_FLOWS_IN_U 4
#define HPA_ISO_F32_VALVE_FLOWS_OUT_MDOT1 0
#define HPA_ISO_F32_VALVE_FLOWS_OUT_MDOT2 1
int hpa_iso_f32_valve_flows(const float *in, float *out);

/* hpa_iso_f32_actuator_force: piston force of the double-acting cylinder. [S 3.1, 3.85]
 *   in:  x (m), P1 (Pa), P2 (Pa)
 *   out: Fa (N)
 *   operations: 4 (add 2, mul 2) */
#define HPA_ISO_F32_ACTUATOR_FORCE_N_IN 3
#define HPA_ISO_F32_ACTUATOR_FORCE_N_OUT 1
#define HPA_ISO_F32_ACTUATOR_FORCE_N_WORK 3  /* scalar temporaries on the stack */
#define HPA_ISO_F32_ACTUATOR_FORCE_IN_X 0
#define HPA_ISO_F32_ACTUATOR_FORCE_IN_P1 1
#define HPA_ISO_F32_ACTUATOR_FORCE_IN_P2 2
#define HPA_ISO_F32_ACTUATOR_FORCE_OUT_FA 0
int hpa_iso_f32_actuator_force(const float *in, float *out);

/* hpa_iso_f32_chamber_pressure_rate: pressure rate of one chamber under the isothermal design model. [S 3.82]
 *   in:  P (Pa), V (m^3), mdot (kg/s), Vdot (m^3/s)
 *   out: Pdot (Pa/s)
 *   operations: 4 (add 1, mul 2, div 1) */
#define HPA_ISO_F32_CHAMBER_PRESSURE_RATE_N_IN 4
#define HPA_ISO_F32_CHAMBER_PRESSURE_RATE_N_OUT 1
#define HPA_ISO_F32_CHAMBER_PRESSURE_RATE_N_WORK 3  /* scalar temporaries on the stack */
#define HPA_ISO_F32_CHAMBER_PRESSURE_RATE_IN_P 0
#define HPA_ISO_F32_CHAMBER_PRESSURE_RATE_IN_V 1
#define HPA_ISO_F32_CHAMBER_PRESSURE_RATE_IN_MDOT 2
#define HPA_ISO_F32_CHAMBER_PRESSURE_RATE_IN_VDOT 3
#define HPA_ISO_F32_CHAMBER_PRESSURE_RATE_OUT_PDOT 0
int hpa_iso_f32_chamber_pressure_rate(const float *in, float *out);

#ifdef __cplusplus
}
#endif

#endif /* PNEUPASS_HPA_ISO_F32_H */
