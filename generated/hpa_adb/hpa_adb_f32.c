/* ========================================================================================== */
/* GENERATED FILE - DO NOT EDIT. C source of model 'hpa_adb' (float).
 * Made by pneupass 0.1.0 (sympy 1.14.0, casadi 3.8.2) from
 * models/hpa_adb.toml; edit that file or derive/ and run `make generate`.
 * model hash:     3f1047fa48513a4c155343702a32ebe72350045052360dc0ac594bae32928daf
 * generator hash: b9aee24a6174b49a2ab100089f191c322fa44002f47f3a203628a19830c9aa3f
 * Arithmetic operations per function:
 *   valve_flow                       39
 *   valve_flows                     132
 *   actuator_force                    4
 *   chamber_pressure_rate             9
 */
/* ========================================================================================== */
#include <math.h>
#include "hpa_adb_f32.h"

/* hpa_adb_f32_valve_flow: mass flow through one orifice, reversing for Pd > Pu, laminar near Pd = Pu. [S 3.26-3.28]; laminar region [R] tests/test_valve.py
 *   in:  Pu (Pa), Pd (Pa), Tu (K), u (m^2)
 *   out: mdot (kg/s)
 *   operations: 39 (add 6, mul 9, div 3, sqrt 2, transcendental 3, compare 10, select 6) */
int hpa_adb_f32_valve_flow(const float *in, float *out)
{
  float w0, w1, w2, w3, w4, w5, w6, w7, w8, w9, w10;
  (void)in;
  w0 = 5.9022993e-02f;
  w1 = in[3];
  w0 = w0 * w1;
  w1 = in[1];
  w2 = in[0];
  w3 = fmaxf(w1, w2);
  w0 = w0 * w3;
  w4 = (w1 <= w2);
  w5 = 1.0e+00f;
  w5 = (w4 ? w5 : 0.0e+00f);
  w4 = (!w4);
  w6 = -1.0e+00f;
  w4 = (w4 ? w6 : 0.0e+00f);
  w5 = w5 + w4;
  w0 = w0 * w5;
  w5 = 4.7171822e-01f;
  w1 = fminf(w1, w2);
  w1 = w3 - w1;
  w2 = w1 / w3;
  w4 = (w5 <= w2);
  w6 = 6.847315e-01f;
  w6 = (w4 ? w6 : 0.0e+00f);
  w4 = (!w4);
  w7 = 5.0e-03f;
  w8 = (w7 <= w2);
  w9 = 2.6457512e+00f;
  w10 = 2.857143e-01f;
  w7 = fmaxf(w7, w2);
  w5 = fminf(w5, w7);
  w5 = -w5;
  w5 = log1pf(w5);
  w10 = w10 * w5;
  w10 = expm1f(w10);
  w10 = -w10;
  w10 = sqrtf(w10);
  w9 = w9 * w10;
  w10 = 7.1428573e-01f;
  w10 = w10 * w5;
  w10 = expf(w10);
  w9 = w9 * w10;
  w9 = (w8 ? w9 : 0.0e+00f);
  w8 = (!w8);
  w10 = 1.9946356e+01f;
  w10 = w10 * w1;
  w10 = w10 / w3;
  w8 = (w8 ? w10 : 0.0e+00f);
  w9 = w9 + w8;
  w4 = (w4 ? w9 : 0.0e+00f);
  w6 = w6 + w4;
  w0 = w0 * w6;
  w6 = in[2];
  w6 = sqrtf(w6);
  w0 = w0 / w6;
  out[0] = w0;
  return 0;
}

/* hpa_adb_f32_valve_flows: chamber inflows of the 5/3 valve with the model's supply and ambient. [S 3.83-3.84]
 *   in:  P1 (Pa), P2 (Pa), T1 (K), T2 (K), u (m^2)
 *   out: mdot1 (kg/s), mdot2 (kg/s)
 *   operations: 132 (add 26, mul 18, div 10, sqrt 4, transcendental 6, compare 36, select 32) */
int hpa_adb_f32_valve_flows(const float *in, float *out)
{
  float w0, w1, w2, w3, w4, w5, w6, w7, w8, w9, w10, w11;
  float w12, w13, w14, w15, w16, w17, w18, w19, w20;
  (void)in;
  w0 = 5.9022993e-02f;
  w1 = in[4];
  w0 = w0 * w1;
  w2 = 0.0e+00f;
  w2 = (w2 <= w1);
  w3 = 6.0e+05f;
  w4 = (w2 ? w3 : 0.0e+00f);
  w5 = (!w2);
  w6 = in[0];
  w7 = (w5 ? w6 : 0.0e+00f);
  w4 = w4 + w7;
  w7 = (w2 ? w6 : 0.0e+00f);
  w8 = 1.01325e+05f;
  w9 = (w5 ? w8 : 0.0e+00f);
  w7 = w7 + w9;
  w9 = fmaxf(w4, w7);
  w0 = w0 * w9;
  w10 = (w6 <= w3);
  w10 = (w2 ? w10 : 0.0e+00f);
  w11 = (w8 <= w6);
  w11 = (w5 ? w11 : 0.0e+00f);
  w10 = w10 + w11;
  w11 = 1.0e+00f;
  w12 = (w10 ? w11 : 0.0e+00f);
  w10 = (!w10);
  w13 = -1.0e+00f;
  w10 = (w10 ? w13 : 0.0e+00f);
  w12 = w12 + w10;
  w0 = w0 * w12;
  w12 = 4.7171822e-01f;
  w10 = fmaxf(w3, w6);
  w14 = fminf(w3, w6);
  w14 = w10 - w14;
  w14 = w14 / w10;
  w10 = (w12 <= w14);
  w10 = (w2 ? w10 : 0.0e+00f);
  w15 = fmaxf(w8, w6);
  w6 = fminf(w8, w6);
  w6 = w15 - w6;
  w6 = w6 / w15;
  w15 = (w12 <= w6);
  w15 = (w5 ? w15 : 0.0e+00f);
  w10 = w10 + w15;
  w15 = 6.847315e-01f;
  w16 = (w10 ? w15 : 0.0e+00f);
  w10 = (!w10);
  w17 = 5.0e-03f;
  w14 = (w17 <= w14);
  w14 = (w2 ? w14 : 0.0e+00f);
  w6 = (w17 <= w6);
  w6 = (w5 ? w6 : 0.0e+00f);
  w14 = w14 + w6;
  w6 = 2.6457512e+00f;
  w18 = 2.857143e-01f;
  w4 = fminf(w4, w7);
  w4 = w9 - w4;
  w7 = w4 / w9;
  w7 = fmaxf(w17, w7);
  w7 = fminf(w12, w7);
  w7 = -w7;
  w7 = log1pf(w7);
  w19 = w18 * w7;
  w19 = expm1f(w19);
  w19 = -w19;
  w19 = sqrtf(w19);
  w19 = w6 * w19;
  w20 = 7.1428573e-01f;
  w7 = w20 * w7;
  w7 = expf(w7);
  w19 = w19 * w7;
  w19 = (w14 ? w19 : 0.0e+00f);
  w14 = (!w14);
  w7 = 1.9946356e+01f;
  w4 = w7 * w4;
  w4 = w4 / w9;
  w14 = (w14 ? w4 : 0.0e+00f);
  w19 = w19 + w14;
  w10 = (w10 ? w19 : 0.0e+00f);
  w16 = w16 + w10;
  w0 = w0 * w16;
  w16 = in[2];
  w16 = sqrtf(w16);
  w0 = w0 / w16;
  out[0] = w0;
  w0 = -5.9022993e-02f;
  w0 = w0 * w1;
  w1 = (w2 ? w8 : 0.0e+00f);
  w16 = in[1];
  w10 = (w5 ? w16 : 0.0e+00f);
  w1 = w1 + w10;
  w10 = (w2 ? w16 : 0.0e+00f);
  w19 = (w5 ? w3 : 0.0e+00f);
  w10 = w10 + w19;
  w19 = fmaxf(w1, w10);
  w0 = w0 * w19;
  w14 = (w8 <= w16);
  w14 = (w2 ? w14 : 0.0e+00f);
  w4 = (w16 <= w3);
  w4 = (w5 ? w4 : 0.0e+00f);
  w14 = w14 + w4;
  w11 = (w14 ? w11 : 0.0e+00f);
  w14 = (!w14);
  w14 = (w14 ? w13 : 0.0e+00f);
  w11 = w11 + w14;
  w0 = w0 * w11;
  w11 = fmaxf(w8, w16);
  w8 = fminf(w8, w16);
  w8 = w11 - w8;
  w8 = w8 / w11;
  w11 = (w12 <= w8);
  w11 = (w2 ? w11 : 0.0e+00f);
  w14 = fmaxf(w3, w16);
  w3 = fminf(w3, w16);
  w3 = w14 - w3;
  w3 = w3 / w14;
  w14 = (w12 <= w3);
  w14 = (w5 ? w14 : 0.0e+00f);
  w11 = w11 + w14;
  w15 = (w11 ? w15 : 0.0e+00f);
  w11 = (!w11);
  w8 = (w17 <= w8);
  w2 = (w2 ? w8 : 0.0e+00f);
  w3 = (w17 <= w3);
  w5 = (w5 ? w3 : 0.0e+00f);
  w2 = w2 + w5;
  w1 = fminf(w1, w10);
  w1 = w19 - w1;
  w10 = w1 / w19;
  w17 = fmaxf(w17, w10);
  w12 = fminf(w12, w17);
  w12 = -w12;
  w12 = log1pf(w12);
  w18 = w18 * w12;
  w18 = expm1f(w18);
  w18 = -w18;
  w18 = sqrtf(w18);
  w6 = w6 * w18;
  w20 = w20 * w12;
  w20 = expf(w20);
  w6 = w6 * w20;
  w6 = (w2 ? w6 : 0.0e+00f);
  w2 = (!w2);
  w7 = w7 * w1;
  w7 = w7 / w19;
  w2 = (w2 ? w7 : 0.0e+00f);
  w6 = w6 + w2;
  w11 = (w11 ? w6 : 0.0e+00f);
  w15 = w15 + w11;
  w0 = w0 * w15;
  w15 = in[3];
  w15 = sqrtf(w15);
  w0 = w0 / w15;
  out[1] = w0;
  return 0;
}

/* hpa_adb_f32_actuator_force: piston force of the double-acting cylinder. [S 3.1, 3.85]
 *   in:  x (m), P1 (Pa), P2 (Pa)
 *   out: Fa (N)
 *   operations: 4 (add 2, mul 2) */
int hpa_adb_f32_actuator_force(const float *in, float *out)
{
  float w0, w1, w2;
  (void)in;
  w0 = -1.1459587e+01f;
  w1 = -6.911504e-04f;
  w2 = in[2];
  w1 = w1 * w2;
  w0 = w0 + w1;
  w1 = 8.0424774e-04f;
  w2 = in[1];
  w1 = w1 * w2;
  w0 = w0 + w1;
  out[0] = w0;
  return 0;
}

/* hpa_adb_f32_chamber_pressure_rate: pressure rate of one chamber under the adiabatic design model. [S 3.79]
 *   in:  P (Pa), V (m^3), mdot (kg/s), Vdot (m^3/s)
 *   out: Pdot (Pa/s)
 *   operations: 9 (add 1, mul 5, div 1, transcendental 2) */
int hpa_adb_f32_chamber_pressure_rate(const float *in, float *out)
{
  float w0, w1, w2, w3;
  (void)in;
  w0 = -1.4e+00f;
  w1 = in[0];
  w0 = w0 * w1;
  w2 = in[3];
  w0 = w0 * w2;
  w2 = 4.3749263e+03f;
  w3 = in[2];
  w2 = w2 * w3;
  w3 = 2.857143e-01f;
  w1 = logf(w1);
  w3 = w3 * w1;
  w3 = expf(w3);
  w2 = w2 * w3;
  w0 = w0 + w2;
  w2 = in[1];
  w0 = w0 / w2;
  out[0] = w0;
  return 0;
}
