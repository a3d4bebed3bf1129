/* Benchmark harness for generated functions (bench/run.py builds and drives it).
 *
 * Built two ways:
 *  - as a shared library (no PNEUPASS_BENCH_MAIN): bench/run.py loads it next to the runtime's own
 *    build of the model and times `pneupass_bench_loop` on the runtime's function pointers, in the
 *    benchmark's Python process;
 *  - as an executable (-DPNEUPASS_BENCH_MAIN, linked with the model's C and a generated table of its
 *    functions) run under `valgrind --tool=callgrind --toggle-collect=<symbol>` (each function), so that only
 *    instructions inside the generated functions (and the libm calls they make) are counted; one
 *    callgrind dump per function, taken with client requests.
 */
#define _POSIX_C_SOURCE 199309L
#include <time.h>

typedef int (*pneupass_function)(const double *in, double *out);

/* Call `fn` n_calls times, cycling over n_points input vectors (and as many output slots); ns elapsed. */
double pneupass_bench_loop(pneupass_function fn, const double *in, int n_in, double *out, int n_out,
                           int n_points, long n_calls)
{
  struct timespec t0, t1;
  long k;
  int p = 0;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  for (k = 0; k < n_calls; ++k) {
    fn(in + (long)p * n_in, out + (long)p * n_out);
    if (++p == n_points) p = 0;
  }
  clock_gettime(CLOCK_MONOTONIC, &t1);
  return (double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec);
}

#ifdef PNEUPASS_BENCH_MAIN
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef PNEUPASS_HAVE_CALLGRIND
#include <valgrind/callgrind.h>
#else
#define CALLGRIND_ZERO_STATS
#define CALLGRIND_DUMP_STATS_AT(name) ((void)(name))
#endif

struct pneupass_bench_entry {
  const char *name;
  pneupass_function fn;
  int n_in;
  int n_out;
};
/* Generated per model by bench/run.py: every function of the manifest, then {0, 0, 0, 0}. */
extern const struct pneupass_bench_entry PNEUPASS_BENCH_TABLE[];

static double *read_points(const char *path, int n_in, int *n_points)
{
  FILE *f = fopen(path, "rb");
  long bytes;
  double *data;
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  bytes = ftell(f);
  fseek(f, 0, SEEK_SET);
  *n_points = (int)(bytes / (long)(sizeof(double) * (size_t)n_in));
  data = malloc((size_t)bytes);
  if (data && fread(data, 1, (size_t)bytes, f) != (size_t)bytes) {
    free(data);
    data = NULL;
  }
  fclose(f);
  return data;
}

/* usage: harness N_CALLS NAME POINTS_FILE [NAME POINTS_FILE ...]; prints "NAME N_CALLS ns_per_call" */
int main(int argc, char **argv)
{
  long n_calls;
  int a;
  if (argc < 4 || (argc - 2) % 2) {
    fprintf(stderr, "usage: %s N_CALLS NAME POINTS_FILE [NAME POINTS_FILE ...]\n", argv[0]);
    return 2;
  }
  n_calls = atol(argv[1]);
  for (a = 2; a + 1 < argc; a += 2) {
    const struct pneupass_bench_entry *e = PNEUPASS_BENCH_TABLE;
    double *in, *out, ns;
    int n_points = 0;
    while (e->name && strcmp(e->name, argv[a]) != 0) ++e;
    if (!e->name) {
      fprintf(stderr, "no function %s\n", argv[a]);
      return 2;
    }
    in = read_points(argv[a + 1], e->n_in, &n_points);
    if (!in || n_points < 1) {
      fprintf(stderr, "cannot read points for %s from %s\n", argv[a], argv[a + 1]);
      return 2;
    }
    out = calloc((size_t)n_points * (size_t)e->n_out, sizeof(double));
    if (!out) return 2;
    CALLGRIND_ZERO_STATS;
    ns = pneupass_bench_loop(e->fn, in, e->n_in, out, e->n_out, n_points, n_calls);
    CALLGRIND_DUMP_STATS_AT(e->name);
    printf("%s %ld %.3f\n", e->name, n_calls, ns / (double)n_calls);
    free(in);
    free(out);
  }
  return 0;
}
#endif
