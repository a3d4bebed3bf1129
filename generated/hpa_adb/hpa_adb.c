/* ========================================================================================== */
/* GENERATED FILE - DO NOT EDIT. C source of model 'hpa_adb' (double).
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
#include "hpa_adb.h"

/* hpa_adb_valve_flow: mass flow through one orifice, reversing for Pd > Pu, laminar near Pd = Pu. [S 3.26-3.28]; laminar region [R] tests/test_valve.py
 *   in:  Pu (Pa), Pd (Pa), Tu (K), u (m^2)
 *   out: mdot (kg/s)
 *   operations: 39 (add 6, mul 9, div 3, sqrt 2, transcendental 3, compare 10, select 6) */
int hpa_adb_valve_flow(const double *in, double *out)
{
  double w0, w1, w2, w3, w4, w5, w6, w7, w8, w9, w10;
  (void)in;
  w0 = 0.05902299245835385;
  w1 = in[3];
  w0 = w0 * w1;
  w1 = in[1];
  w2 = in[0];
  w3 = fmax(w1, w2);
  w0 = w0 * w3;
  w4 = (w1 <= w2);
  w5 = 1.0;
  w5 = (w4 ? w5 : 0.0);
  w4 = (!w4);
  w6 = -1.0;
  w4 = (w4 ? w6 : 0.0);
  w5 = w5 + w4;
  w0 = w0 * w5;
  w5 = 0.4717182122828259;
  w1 = fmin(w1, w2);
  w1 = w3 - w1;
  w2 = w1 / w3;
  w4 = (w5 <= w2);
  w6 = 0.6847314563772704;
  w6 = (w4 ? w6 : 0.0);
  w4 = (!w4);
  w7 = 0.005;
  w8 = (w7 <= w2);
  w9 = 2.6457513110645907;
  w10 = 0.2857142857142857;
  w7 = fmax(w7, w2);
  w5 = fmin(w5, w7);
  w5 = -w5;
  w5 = log1p(w5);
  w10 = w10 * w5;
  w10 = expm1(w10);
  w10 = -w10;
  w10 = sqrt(w10);
  w9 = w9 * w10;
  w10 = 0.7142857142857143;
  w10 = w10 * w5;
  w10 = exp(w10);
  w9 = w9 * w10;
  w9 = (w8 ? w9 : 0.0);
  w8 = (!w8);
  w10 = 19.946356649494344;
  w10 = w10 * w1;
  w10 = w10 / w3;
  w8 = (w8 ? w10 : 0.0);
  w9 = w9 + w8;
  w4 = (w4 ? w9 : 0.0);
  w6 = w6 + w4;
  w0 = w0 * w6;
  w6 = in[2];
  w6 = sqrt(w6);
  w0 = w0 / w6;
  out[0] = w0;
  return 0;
}

/* hpa_adb_valve_flows: chamber inflows of the 5/3 valve with the model's supply and ambient. [S 3.83-3.84]
 *   in:  P1 (Pa), P2 (Pa), T1 (K), T2 (K), u (m^2)
 *   out: mdot1 (kg/s), mdot2 (kg/s)
 *   operations: 132 (add 26, mul 18, div 10, sqrt 4, transcendental 6, compare 36, select 32) */
int hpa_adb_valve_flows(const double *in, double *out)
{
  double w0, w1, w2, w3, w4, w5, w6, w7, w8, w9, w10, w11;
  double w12, w13, w14, w15, w16, w17, w18, w19, w20;
  (void)in;
  w0 = 0.05902299245835385;
  w1 = in[4];
  w0 = w0 * w1;
  w2 = 0.0;
  w2 = (w2 <= w1);
  w3 = 600000.0;
  w4 = (w2 ? w3 : 0.0);
  w5 = (!w2);
  w6 = in[0];
  w7 = (w5 ? w6 : 0.0);
  w4 = w4 + w7;
  w7 = (w2 ? w6 : 0.0);
  w8 = 101325.0;
  w9 = (w5 ? w8 : 0.0);
  w7 = w7 + w9;
  w9 = fmax(w4, w7);
  w0 = w0 * w9;
  w10 = (w6 <= w3);
  w10 = (w2 ? w10 : 0.0);
  w11 = (w8 <= w6);
  w11 = (w5 ? w11 : 0.0);
  w10 = w10 + w11;
  w11 = 1.0;
  w12 = (w10 ? w11 : 0.0);
  w10 = (!w10);
  w13 = -1.0;
  w10 = (w10 ? w13 : 0.0);
  w12 = w12 + w10;
  w0 = w0 * w12;
  w12 = 0.4717182122828259;
  w10 = fmax(w3, w6);
  w14 = fmin(w3, w6);
  w14 = w10 - w14;
  w14 = w14 / w10;
  w10 = (w12 <= w14);
  w10 = (w2 ? w10 : 0.0);
  w15 = fmax(w8, w6);
  w6 = fmin(w8, w6);
  w6 = w15 - w6;
  w6 = w6 / w15;
  w15 = (w12 <= w6);
  w15 = (w5 ? w15 : 0.0);
  w10 = w10 + w15;
  w15 = 0.6847314563772704;
  w16 = (w10 ? w15 : 0.0);
  w10 = (!w10);
  w17 = 0.005;
  w14 = (w17 <= w14);
  w14 = (w2 ? w14 : 0.0);
  w6 = (w17 <= w6);
  w6 = (w5 ? w6 : 0.0);
  w14 = w14 + w6;
  w6 = 2.6457513110645907;
  w18 = 0.2857142857142857;
  w4 = fmin(w4, w7);
  w4 = w9 - w4;
  w7 = w4 / w9;
  w7 = fmax(w17, w7);
  w7 = fmin(w12, w7);
  w7 = -w7;
  w7 = log1p(w7);
  w19 = w18 * w7;
  w19 = expm1(w19);
  w19 = -w19;
  w19 = sqrt(w19);
  w19 = w6 * w19;
  w20 = 0.7142857142857143;
  w7 = w20 * w7;
  w7 = exp(w7);
  w19 = w19 * w7;
  w19 = (w14 ? w19 : 0.0);
  w14 = (!w14);
  w7 = 19.946356649494344;
  w4 = w7 * w4;
  w4 = w4 / w9;
  w14 = (w14 ? w4 : 0.0);
  w19 = w19 + w14;
  w10 = (w10 ? w19 : 0.0);
  w16 = w16 + w10;
  w0 = w0 * w16;
  w16 = in[2];
  w16 = sqrt(w16);
  w0 = w0 / w16;
  out[0] = w0;
  w0 = -0.05902299245835385;
  w0 = w0 * w1;
  w1 = (w2 ? w8 : 0.0);
  w16 = in[1];
  w10 = (w5 ? w16 : 0.0);
  w1 = w1 + w10;
  w10 = (w2 ? w16 : 0.0);
  w19 = (w5 ? w3 : 0.0);
  w10 = w10 + w19;
  w19 = fmax(w1, w10);
  w0 = w0 * w19;
  w14 = (w8 <= w16);
  w14 = (w2 ? w14 : 0.0);
  w4 = (w16 <= w3);
  w4 = (w5 ? w4 : 0.0);
  w14 = w14 + w4;
  w11 = (w14 ? w11 : 0.0);
  w14 = (!w14);
  w14 = (w14 ? w13 : 0.0);
  w11 = w11 + w14;
  w0 = w0 * w11;
  w11 = fmax(w8, w16);
  w8 = fmin(w8, w16);
  w8 = w11 - w8;
  w8 = w8 / w11;
  w11 = (w12 <= w8);
  w11 = (w2 ? w11 : 0.0);
  w14 = fmax(w3, w16);
  w3 = fmin(w3, w16);
  w3 = w14 - w3;
  w3 = w3 / w14;
  w14 = (w12 <= w3);
  w14 = (w5 ? w14 : 0.0);
  w11 = w11 + w14;
  w15 = (w11 ? w15 : 0.0);
  w11 = (!w11);
  w8 = (w17 <= w8);
  w2 = (w2 ? w8 : 0.0);
  w3 = (w17 <= w3);
  w5 = (w5 ? w3 : 0.0);
  w2 = w2 + w5;
  w1 = fmin(w1, w10);
  w1 = w19 - w1;
  w10 = w1 / w19;
  w17 = fmax(w17, w10);
  w12 = fmin(w12, w17);
  w12 = -w12;
  w12 = log1p(w12);
  w18 = w18 * w12;
  w18 = expm1(w18);
  w18 = -w18;
  w18 = sqrt(w18);
  w6 = w6 * w18;
  w20 = w20 * w12;
  w20 = exp(w20);
  w6 = w6 * w20;
  w6 = (w2 ? w6 : 0.0);
  w2 = (!w2);
  w7 = w7 * w1;
  w7 = w7 / w19;
  w2 = (w2 ? w7 : 0.0);
  w6 = w6 + w2;
  w11 = (w11 ? w6 : 0.0);
  w15 = w15 + w11;
  w0 = w0 * w15;
  w15 = in[3];
  w15 = sqrt(w15);
  w0 = w0 / w15;
  out[1] = w0;
  return 0;
}

/* hpa_adb_actuator_force: piston force of the double-acting cylinder. [S 3.1, 3.85]
 *   in:  x (m), P1 (Pa), P2 (Pa)
 *   out: Fa (N)
 *   operations: 4 (add 2, mul 2) */
int hpa_adb_actuator_force(const double *in, double *out)
{
  double w0, w1, w2;
  (void)in;
  w0 = -11.459587522499488;
  w1 = -0.0006911503837897545;
  w2 = in[2];
  w1 = w1 * w2;
  w0 = w0 + w1;
  w1 = 0.000804247719318987;
  w2 = in[1];
  w1 = w1 * w2;
  w0 = w0 + w1;
  out[0] = w0;
  return 0;
}

/* hpa_adb_chamber_pressure_rate: pressure rate of one chamber under the adiabatic design model. [S 3.79]
 *   in:  P (Pa), V (m^3), mdot (kg/s), Vdot (m^3/s)
 *   out: Pdot (Pa/s)
 *   operations: 9 (add 1, mul 5, div 1, transcendental 2) */
int hpa_adb_chamber_pressure_rate(const double *in, double *out)
{
  double w0, w1, w2, w3;
  (void)in;
  w0 = -1.4;
  w1 = in[0];
  w0 = w0 * w1;
  w2 = in[3];
  w0 = w0 * w2;
  w2 = 4374.92627685901;
  w3 = in[2];
  w2 = w2 * w3;
  w3 = 0.2857142857142857;
  w1 = log(w1);
  w3 = w3 * w1;
  w3 = exp(w3);
  w2 = w2 * w3;
  w0 = w0 + w2;
  w2 = in[1];
  w0 = w0 / w2;
  out[0] = w0;
  return 0;
}
