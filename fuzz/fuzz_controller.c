/* Fuzz harness of a generated controller_step (fuzz/run.py builds and runs it; docs/campaigns.md).
 *
 *   fuzz_controller POINTS CALLS SEED
 *
 * config.h (written by fuzz/run.py from the model's manifest) includes the generated header and
 * defines the layout: FZ_STEP, `real` (double or float), the offsets and sizes of state, meas and
 * params, the output offsets of u, next_state and the status diagnostic, the status bits and the
 * magnitudes beyond every accepted measurement / state / parameter value of the family.
 *
 * POINTS holds valid closed-loop inputs (state, meas, params) recorded from runtime.simulate, in
 * segments of SEG consecutive control steps. Each fuzz sequence starts at a segment and makes SEG
 * calls, feeding next_state back as the state; in each call, by the sequence's mode, measurements,
 * parameters and state elements may be replaced by NaN, +-Inf, denormals, the largest finite values,
 * huge, out-of-range, zero, -0, bit-flipped or slightly perturbed values. Checked on every call:
 *
 *   - every output is finite;
 *   - a measurement that is non-finite or beyond FZ_MEAS_BAD_ABOVE sets status bit FZ_BIT_BAD_MEAS;
 *     with that bit set, u == 0 (the valve closed);
 *   - a state element that is non-finite or beyond FZ_STATE_BAD_ABOVE sets FZ_BIT_CORRUPT; with that
 *     bit set, u == 0;
 *   - a parameter that is non-finite or beyond FZ_PARAM_BAD_ABOVE sets FZ_BIT_CLAMPED (when the
 *     model has that bit);
 *   - a call with untouched inputs (the state fed back, measurements and parameters of the recorded
 *     run) never sets FZ_BIT_BAD_MEAS;
 *   - no latch: FZ_BIT_CORRUPT is never set on two untouched calls in a row (a corrupted state is
 *     re-initialised from the next good measurement; one more flagged call is allowed, for a state
 *     that passed the guard with an implausible value and left its range a step later, or for a
 *     re-initialisation that had to wait for a good measurement).
 *
 * Prints one JSON object of counts on stdout; the first failures, with their inputs, on stderr.
 * Exit status 1 if any check failed.
 */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"

#ifdef FZ_STEP_WRAPPED /* a test's broken controller around the generated one */
#define FZ_CALL FZ_STEP_WRAPPED
#else
#define FZ_CALL FZ_STEP
#endif
#define MAX_REPORTS 8

static uint64_t rng_state;

static uint64_t next_u64(void) /* splitmix64 */
{
  uint64_t z = (rng_state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

static double uniform(void) { return (double)(next_u64() >> 11) * (1.0 / 9007199254740992.0); }
static long below(long n) { return (long)(next_u64() % (uint64_t)n); }

static real flip_bit(real v)
{
  if (sizeof(real) == sizeof(uint64_t)) {
    uint64_t b;
    memcpy(&b, &v, sizeof b);
    b ^= (uint64_t)1 << below(64);
    memcpy(&v, &b, sizeof b);
  } else {
    uint32_t b;
    memcpy(&b, &v, sizeof b);
    b ^= (uint32_t)1 << below(32);
    memcpy(&v, &b, sizeof b);
  }
  return v;
}

/* a hostile replacement for `typical` */
static real hostile(real typical)
{
  const real sign = (next_u64() & 1) ? (real)1 : (real)-1;
  switch (below(16)) {
  case 0: return (real)NAN;
  case 1: return (real)INFINITY;
  case 2: return -(real)INFINITY;
  case 3: return sign * REAL_TRUE_MIN;            /* smallest denormal */
  case 4: return sign * (REAL_MIN / (real)1024);  /* a denormal */
  case 5: return sign * REAL_MAX;
  case 6: return sign * (real)1e30;
  case 7: return sign * (real)1e13;
  case 8: return typical * (real)pow(10.0, 3.0 + 9.0 * uniform()); /* out of range, same sign */
  case 9: return sign * (real)pow(10.0, 12.0 * uniform() - 6.0);   /* any magnitude 1e-6..1e6 */
  case 10: return (real)0;
  case 11: return -(real)0;
  case 12: return flip_bit(typical);
  case 13: return -typical;
  case 14: return typical * (real)(1.0 + 1e-3 * (uniform() - 0.5));
  default: return typical + sign * (real)(uniform() * 1e3);
  }
}

static int is_bad(real v, double above) { return !isfinite(v) || fabs((double)v) > above; }

struct counts {
  long calls, sequences, valid_calls, bad_measurement_calls, corrupted_state_calls, bad_parameter_calls;
  long nonfinite_outputs, open_valve_on_bad_measurement, missed_bad_measurement;
  long open_valve_on_corrupted_state, missed_corrupted_state, missed_parameter_clamp, latched;
  long spurious_bad_measurement;
};

static long reports;

static void report(const char *what, long call, const real *in, const real *out, long index)
{
  long i;
  if (reports++ >= MAX_REPORTS) return;
  fprintf(stderr, "fuzz %s: %s at call %ld (output %ld)\n  in  =", FZ_NAME, what, call, index);
  for (i = 0; i < FZ_N_IN; ++i) fprintf(stderr, " %.9g", (double)in[i]);
  fprintf(stderr, "\n  out =");
  for (i = 0; i < FZ_N_OUT; ++i) fprintf(stderr, " %.9g", (double)out[i]);
  fprintf(stderr, "\n");
}

int main(int argc, char **argv)
{
  FILE *fh;
  long n_points, n_in, seg, i, j, e;
  real *points, in[FZ_N_IN], out[FZ_N_OUT];
  long calls, seed;
  struct counts c;
  memset(&c, 0, sizeof c);
  if (argc != 4) {
    fprintf(stderr, "usage: %s POINTS CALLS SEED\n", argv[0]);
    return 2;
  }
  calls = atol(argv[2]);
  seed = atol(argv[3]);
  rng_state = (uint64_t)seed * 0x2545F4914F6CDD1DULL + 1;
  fh = fopen(argv[1], "r");
  if (!fh || fscanf(fh, "%ld %ld %ld", &n_points, &n_in, &seg) != 3 || n_in != FZ_N_IN || seg < 1 ||
      n_points < seg) {
    fprintf(stderr, "%s: cannot read points (want %d inputs per point)\n", argv[1], FZ_N_IN);
    return 2;
  }
  points = malloc(sizeof(real) * (size_t)(n_points * n_in));
  for (i = 0; i < n_points * n_in; ++i) {
    double v;
    if (fscanf(fh, "%lf", &v) != 1) {
      fprintf(stderr, "%s: short file\n", argv[1]);
      return 2;
    }
    points[i] = (real)v;
  }
  fclose(fh);

  while (c.calls < calls) {
    const long start = below(n_points / seg) * seg;
    const long mode = below(6); /* 0 valid, 1 meas, 2 state once, 3 params, 4 all, 5 state each call */
    int flagged_before = 0;     /* the previous call was untouched and set FZ_BIT_CORRUPT */
    c.sequences++;
    memcpy(in, points + start * n_in, sizeof in);
    for (j = 0; j < seg && c.calls < calls; ++j, ++c.calls) {
      const real *p = points + (start + j) * n_in;
      int bad_meas = 0, bad_state = 0, bad_param = 0, touched = 0;
      long status;
      /* measurements and parameters of the recorded run; the state fed back (first call: recorded) */
      memcpy(in + FZ_MEAS, p + FZ_MEAS, sizeof(real) * FZ_N_MEAS);
      memcpy(in + FZ_PARAMS, p + FZ_PARAMS, sizeof(real) * FZ_N_PARAMS);
      if ((mode == 1 || mode == 4) && below(4) != 0) {
        for (e = 1 + below(2); e > 0; --e) {
          const long k = FZ_MEAS + below(FZ_N_MEAS);
          in[k] = hostile(in[k]);
        }
        touched = 1;
      }
      if ((mode == 3 || mode == 4) && below(4) != 0) {
        for (e = 1 + below(2); e > 0; --e) {
          const long k = FZ_PARAMS + below(FZ_N_PARAMS);
          in[k] = hostile(in[k]);
        }
        touched = 1;
      }
      if ((mode == 2 && j == 0) || mode == 5 || (mode == 4 && below(3) == 0)) {
        for (e = 1 + below(3); e > 0; --e) {
          const long k = FZ_STATE + below(FZ_N_STATE);
          in[k] = hostile(in[k]);
        }
        touched = 1;
      }
      for (i = 0; i < FZ_N_MEAS; ++i) bad_meas |= is_bad(in[FZ_MEAS + i], FZ_MEAS_BAD_ABOVE);
      for (i = 0; i < FZ_N_STATE; ++i) bad_state |= is_bad(in[FZ_STATE + i], FZ_STATE_BAD_ABOVE);
      for (i = 0; i < FZ_N_PARAMS; ++i) bad_param |= is_bad(in[FZ_PARAMS + i], FZ_PARAM_BAD_ABOVE);
      c.valid_calls += !touched;
      c.bad_measurement_calls += bad_meas;
      c.corrupted_state_calls += bad_state;
      c.bad_parameter_calls += bad_param;

      for (i = 0; i < FZ_N_OUT; ++i) out[i] = (real)-12345.0;
      FZ_CALL(in, out);

      for (i = 0; i < FZ_N_OUT; ++i)
        if (!isfinite(out[i])) {
          c.nonfinite_outputs++;
          report("non-finite output", c.calls, in, out, i);
          break;
        }
      status = isfinite(out[FZ_OUT_STATUS]) ? (long)out[FZ_OUT_STATUS] : 0;
      if (bad_meas && !(status & FZ_BIT_BAD_MEAS)) {
        c.missed_bad_measurement++;
        report("bad measurement without status bit", c.calls, in, out, FZ_OUT_STATUS);
      }
      for (int v = 0; v < FZ_N_U; ++v)
        if ((status & FZ_BIT_BAD_MEAS) && out[FZ_OUT_U + v] != 0) {
          c.open_valve_on_bad_measurement++;
          report("valve open on a bad measurement", c.calls, in, out, FZ_OUT_U + v);
        }
      if (bad_state && !(status & FZ_BIT_CORRUPT)) {
        c.missed_corrupted_state++;
        report("corrupted state without status bit", c.calls, in, out, FZ_OUT_STATUS);
      }
      for (int v = 0; v < FZ_N_U; ++v)
        if ((status & FZ_BIT_CORRUPT) && out[FZ_OUT_U + v] != 0) {
          c.open_valve_on_corrupted_state++;
          report("valve open on a corrupted state", c.calls, in, out, FZ_OUT_U + v);
        }
      if (FZ_BIT_CLAMPED && bad_param && !(status & FZ_BIT_CLAMPED)) {
        c.missed_parameter_clamp++;
        report("parameter out of range without status bit", c.calls, in, out, FZ_OUT_STATUS);
      }
      if (!touched && (status & FZ_BIT_BAD_MEAS)) {
        c.spurious_bad_measurement++;
        report("bad-measurement bit on untouched inputs", c.calls, in, out, FZ_OUT_STATUS);
      }
      if (!touched && (status & FZ_BIT_CORRUPT) && flagged_before) {
        c.latched++;
        report("corrupted-state bit on two untouched calls in a row", c.calls, in, out, FZ_OUT_STATUS);
      }
      flagged_before = !touched && (status & FZ_BIT_CORRUPT);
      /* feed the state back (non-finite included: the next call must cope) */
      memcpy(in + FZ_STATE, out + FZ_OUT_NEXT, sizeof(real) * FZ_N_STATE);
    }
  }
  printf("{\"model\": \"%s\", \"flavour\": \"%s\", \"calls\": %ld, \"sequences\": %ld, \"valid_calls\": %ld, "
         "\"bad_measurement_calls\": %ld, \"corrupted_state_calls\": %ld, \"bad_parameter_calls\": %ld, "
         "\"nonfinite_outputs\": %ld, \"open_valve_on_bad_measurement\": %ld, \"missed_bad_measurement\": %ld, "
         "\"open_valve_on_corrupted_state\": %ld, \"missed_corrupted_state\": %ld, "
         "\"missed_parameter_clamp\": %ld, \"spurious_bad_measurement\": %ld, \"latched\": %ld}\n",
         FZ_MODEL, FZ_FLAVOUR, c.calls, c.sequences, c.valid_calls, c.bad_measurement_calls,
         c.corrupted_state_calls, c.bad_parameter_calls, c.nonfinite_outputs, c.open_valve_on_bad_measurement,
         c.missed_bad_measurement, c.open_valve_on_corrupted_state, c.missed_corrupted_state,
         c.missed_parameter_clamp, c.spurious_bad_measurement, c.latched);
  free(points);
  return (c.nonfinite_outputs || c.open_valve_on_bad_measurement || c.missed_bad_measurement ||
          c.open_valve_on_corrupted_state || c.missed_corrupted_state || c.missed_parameter_clamp ||
          c.spurious_bad_measurement || c.latched)
             ? 1 : 0;
}
