/* The firmware harness's view of the functions it checks (filled in by the generated golden file).
 *
 * Every generated float32 function has the signature `int fn(const float *in, float *out)`; a case
 * pairs one of them with golden inputs and the host double build's outputs for them.
 */
#ifndef PNEUPASS_HARNESS_H
#define PNEUPASS_HARNESS_H

typedef int (*pneupass_function)(const float *in, float *out);

struct pneupass_case {
  const char *name;
  pneupass_function function;
  unsigned n_in;           /* floats per input vector */
  unsigned n_out;          /* floats per output vector */
  unsigned n_vectors;
  const float *inputs;     /* n_vectors x n_in, row by row */
  const float *expected;   /* n_vectors x n_out: host double outputs rounded to float */
  const float *floor;      /* n_vectors x n_out: error floor (float32 resolution / tolerance) */
  float *outputs;          /* n_vectors x n_out: written by the harness */
};

extern const struct pneupass_case pneupass_cases[];
extern const unsigned pneupass_n_cases;

#endif /* PNEUPASS_HARNESS_H */
