/* Firmware harness: replays golden vectors through generated float32 functions on the target and
 * reports outputs, errors, instruction counts and stack depth over semihosting.
 *
 * Timing uses SysTick on the core clock. Under QEMU with `-icount shift=0` every guest instruction
 * advances virtual time by 1 ns, so SysTick ticks count instructions (40 per tick at the board's
 * 25 MHz); the `calibration` line lets the host turn ticks into instructions without assuming the
 * clock. On a real chip the same code counts clock cycles per tick instead.
 *
 * Output, one record per line (numbers decimal, floats as the hex of their IEEE-754 bits):
 *   pneupass-harness 1
 *   calibration loops=L ticks_single=T1 ticks_double=T2    (2L more instructions in T2 than T1)
 *   case NAME vectors=N outputs=M repeats=R
 *   y K HEX ... HEX                      (outputs of vector K)
 *   time NAME ticks=S noop_ticks=B calls=C ticks_max=X noop_ticks_max=Y repeats=R
 *        S: R calls on every vector in one measurement, B: the same loop calling a no-op function;
 *        X: the slowest vector's R calls, Y: R no-op calls
 *   stack NAME bytes=D                              (deepest stack use of one call, callees included)
 *   error NAME max=HEX vector=K output=J            (max |y - ref| / max(|ref|, floor))
 *   done failures=F
 * and exits with F, the number of cases whose error exceeds PNEUPASS_TOLERANCE (or is NaN).
 */
#include <stdint.h>

#include "harness.h"
#include "semihost.h"

/* errno on a static int instead of newlib's 1 KB reentrancy struct (see pneupass_math.h);
 * -DPNEUPASS_NEWLIB_ERRNO keeps newlib's. */
#ifndef PNEUPASS_NEWLIB_ERRNO
#define PNEUPASS_MATH_DEFINE_ERRNO
#include "pneupass_math.h"
#endif

#ifndef PNEUPASS_TOLERANCE
#define PNEUPASS_TOLERANCE 1.0e-4f
#endif
#ifndef PNEUPASS_REPEATS
#define PNEUPASS_REPEATS 40u       /* calls per vector: the slowest vector timed to 40/40 = 1 instruction */
#endif
#define CALIBRATION_LOOPS 1000000u
#define STACK_PAINT_WORDS 512u     /* 2 KB painted below the caller: twice the 1 KB budget */
#define STACK_PAINT 0xC0FFEE5Au

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define SYST_CSR_ENABLE_CORE_CLOCK 0x5u  /* ENABLE | CLKSOURCE (core clock), no interrupt */
#define SYST_MASK 0x00FFFFFFu            /* 24-bit down-counter */

extern uint32_t _sstack;

/* ---- console ---------------------------------------------------------------------------- */

static char line_buffer[256];
static unsigned line_length;

static void put_text(const char *text)
{
  while (*text != '\0') {
    if (line_length + 2u >= sizeof line_buffer) {
      line_buffer[line_length] = '\0';
      semihost_write0(line_buffer);
      line_length = 0u;
    }
    line_buffer[line_length++] = *text++;
  }
}

static void end_line(void)
{
  line_buffer[line_length++] = '\n';
  line_buffer[line_length] = '\0';
  semihost_write0(line_buffer);
  line_length = 0u;
}

static void put_decimal(uint32_t value)
{
  char digits[11];
  int n = 10;
  digits[n] = '\0';
  do {
    digits[--n] = (char)('0' + value % 10u);
    value /= 10u;
  } while (value != 0u);
  put_text(&digits[n]);
}

static void put_float_bits(float value)
{
  static const char hex[] = "0123456789abcdef";
  union {
    float f;
    uint32_t u;
  } bits;
  char text[9];
  int k;
  bits.f = value;
  for (k = 0; k < 8; ++k) {
    text[k] = hex[(bits.u >> (28 - 4 * k)) & 0xFu];
  }
  text[8] = '\0';
  put_text(text);
}

static void put_field(const char *name, uint32_t value)
{
  put_text(" ");
  put_text(name);
  put_text("=");
  put_decimal(value);
}

/* ---- timing ----------------------------------------------------------------------------- */

static void systick_start(void)
{
  SYST_RVR = SYST_MASK;
  SYST_CVR = 0u;
  SYST_CSR = SYST_CSR_ENABLE_CORE_CLOCK;
}

static uint32_t ticks_since(uint32_t start)
{
  return (start - SYST_CVR) & SYST_MASK;  /* the counter counts down */
}

/* Ticks for `loops` iterations of a two-instruction loop (subs + bne). */
__attribute__((noinline)) static uint32_t time_busy_loop(uint32_t loops)
{
  uint32_t start = SYST_CVR;
  __asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(loops) : : "cc");
  return ticks_since(start);
}

/* The timing baseline: a call that does nothing. The host counts its instructions in the ELF. */
__attribute__((noinline)) static int noop_function(const float *in, float *out)
{
  (void)in;
  (void)out;
  return 0;
}

/* Ticks for `repeats` calls of `function` on each of `n_vectors` vectors. The same loop runs the
 * no-op function, whose ticks are the loop overhead the host subtracts. One long measurement
 * makes the 40-instruction tick negligible for the mean (one tick over all calls). */
__attribute__((noinline, noclone)) static uint32_t time_calls(pneupass_function function, const float *in,
                                                     unsigned n_in, float *out, unsigned n_out,
                                                     unsigned n_vectors, unsigned repeats)
{
  uint32_t start = SYST_CVR;
  unsigned k, r;
  for (k = 0u; k < n_vectors; ++k) {
    for (r = 0u; r < repeats; ++r) {
      (void)function(in, out);
    }
    in += n_in;
    out += n_out;
  }
  return ticks_since(start);
}

/* ---- stack ------------------------------------------------------------------------------ */

/* Bytes of stack one call of `function` touches below this frame, its callees (libm) included:
 * paint the free stack below the current SP, call, find the lowest word that changed. Nothing
 * below SP belongs to this frame (ARM has no red zone), so painting it is safe. */
__attribute__((noinline, noclone)) static uint32_t stack_depth(pneupass_function function, const float *in,
                                                      float *out)
{
  uint32_t *sp;
  uint32_t *floor;
  uint32_t *p;
  __asm__ volatile("mov %0, sp" : "=r"(sp));
  floor = sp - STACK_PAINT_WORDS;
  if (floor < &_sstack) {
    floor = &_sstack;
  }
  for (p = floor; p < sp; ++p) {
    *(volatile uint32_t *)p = STACK_PAINT;
  }
  (void)function(in, out);
  for (p = floor; p < sp && *(volatile uint32_t *)p == STACK_PAINT; ++p) {
  }
  return (uint32_t)((uintptr_t)sp - (uintptr_t)p);
}

/* ---- checking --------------------------------------------------------------------------- */

static float magnitude(float x)
{
  return x < 0.0f ? -x : x;
}

/* Runs one case; returns 1 when an output is off by more than the tolerance or not a number. */
static int run_case(const struct pneupass_case *c)
{
  uint32_t ticks, noop_ticks, noop_max, ticks_max = 0u, stack_max = 0u;
  float worst = 0.0f;
  unsigned worst_vector = 0u, worst_output = 0u, k, j;

  put_text("case ");
  put_text(c->name);
  put_field("vectors", c->n_vectors);
  put_field("outputs", c->n_out);
  put_field("repeats", PNEUPASS_REPEATS);
  end_line();

  for (k = 0u; k < c->n_vectors; ++k) {
    const float *in = c->inputs + (uintptr_t)k * c->n_in;
    const float *ref = c->expected + (uintptr_t)k * c->n_out;
    float *out = c->outputs + (uintptr_t)k * c->n_out;
    uint32_t depth, t;

    depth = stack_depth(c->function, in, out);  /* also computes the outputs checked below */
    stack_max = depth > stack_max ? depth : stack_max;
    /* per vector, PNEUPASS_REPEATS calls: the slowest vector, to 40/REPEATS instructions */
    t = time_calls(c->function, in, 0u, out, 0u, 1u, PNEUPASS_REPEATS);
    ticks_max = t > ticks_max ? t : ticks_max;

    put_text("y ");
    put_decimal(k);
    for (j = 0u; j < c->n_out; ++j) {
      float floor_ = c->floor[(uintptr_t)k * c->n_out + j];
      float difference = magnitude(out[j] - ref[j]);
      float error;
      floor_ = magnitude(ref[j]) > floor_ ? magnitude(ref[j]) : floor_;
      error = difference == 0.0f ? 0.0f : difference / floor_;
      put_text(" ");
      put_float_bits(out[j]);
      if (!(error <= worst)) {  /* also takes a NaN */
        worst = error;
        worst_vector = k;
        worst_output = j;
      }
    }
    end_line();
  }
  /* every vector, PNEUPASS_REPEATS calls each, in one measurement: the mean */
  ticks = time_calls(c->function, c->inputs, c->n_in, c->outputs, c->n_out, c->n_vectors,
                     PNEUPASS_REPEATS);
  noop_ticks = time_calls(noop_function, c->inputs, c->n_in, c->outputs, c->n_out, c->n_vectors,
                          PNEUPASS_REPEATS);
  noop_max = time_calls(noop_function, c->inputs, 0u, c->outputs, 0u, 1u, PNEUPASS_REPEATS);

  put_text("time ");
  put_text(c->name);
  put_field("ticks", ticks);
  put_field("noop_ticks", noop_ticks);
  put_field("calls", c->n_vectors * PNEUPASS_REPEATS);
  put_field("ticks_max", ticks_max);
  put_field("noop_ticks_max", noop_max);
  put_field("repeats", PNEUPASS_REPEATS);
  end_line();
  put_text("stack ");
  put_text(c->name);
  put_field("bytes", stack_max);
  end_line();
  put_text("error ");
  put_text(c->name);
  put_text(" max=");
  put_float_bits(worst);
  put_field("vector", worst_vector);
  put_field("output", worst_output);
  end_line();
  return worst <= PNEUPASS_TOLERANCE ? 0 : 1;
}

int main(void)
{
  uint32_t failures = 0u;
  unsigned i;

  systick_start();
  put_text("pneupass-harness 1");
  end_line();
  put_text("calibration");
  put_field("loops", CALIBRATION_LOOPS);
  put_field("ticks_single", time_busy_loop(CALIBRATION_LOOPS));
  put_field("ticks_double", time_busy_loop(2u * CALIBRATION_LOOPS));
  end_line();
  for (i = 0u; i < pneupass_n_cases; ++i) {
    failures += (uint32_t)run_case(&pneupass_cases[i]);
  }
  put_text("done");
  put_field("failures", failures);
  end_line();
  return (int)failures;
}
