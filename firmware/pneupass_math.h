/* pneupass_math.h - float math for pneupass's generated float32 C on a microcontroller.
 *
 * The generated <model>_f32.c calls only C99 float functions (sqrtf, expf, logf, expm1f, fminf,
 * fmaxf, ...). They work as they are with any C99 libm. This header, force-included when the
 * generated file is compiled,
 *
 *     arm-none-eabi-gcc ... -fno-math-errno -include pneupass_math.h -c hpa_iso_f32.c
 *
 * maps them onto the cheapest exact implementation:
 *   - fminf, fmaxf, fabsf: inline compare-and-select, C99 semantics (a NaN argument gives the
 *     other one), no library call (newlib's fminf calls __fpclassifyf twice);
 *   - expf, logf with newlib's float libm (__OBSOLETE_MATH, as on the Cortex-M4F multilib): the
 *     errno-free kernels __ieee754_expf/__ieee754_logf, skipping the wrappers that set errno;
 *   - sqrtf: with -fno-math-errno GCC already emits the single VSQRT.F32 instruction.
 * Results are bit-identical to the library functions' for every input (same kernels, same IEEE
 * rounding); only errno is no longer written.
 *
 * errno: newlib's libm still references errno on overflow (expm1f). Its errno lives in a 1 KB
 * reentrancy struct (_impure_data). Define PNEUPASS_MATH_DEFINE_ERRNO in exactly one C file of
 * the firmware before including this header: it defines newlib's __errno() on a plain static int,
 * so the linker never pulls newlib's errno.o and its reentrancy data.
 */
#ifndef PNEUPASS_MATH_H
#define PNEUPASS_MATH_H

#include <math.h>

/* Same choices as newlib's fminf/fmaxf, also for signed zeros: a NaN gives the other argument,
 * otherwise `x < y ? x : y` (resp. `x > y`). */
static inline float pneupass_fminf(float x, float y)
{
  return (x < y || y != y) ? x : y;
}

static inline float pneupass_fmaxf(float x, float y)
{
  return (x > y || y != y) ? x : y;
}

static inline float pneupass_fabsf(float x)
{
  return __builtin_fabsf(x);  /* VABS.F32; GCC and Clang */
}

#undef fminf
#undef fmaxf
#undef fabsf
#define fminf(x, y) pneupass_fminf((x), (y))
#define fmaxf(x, y) pneupass_fmaxf((x), (y))
#define fabsf(x) pneupass_fabsf((x))

#if defined(__NEWLIB__) && defined(__OBSOLETE_MATH) && __OBSOLETE_MATH
float __ieee754_expf(float);
float __ieee754_logf(float);
#undef expf
#undef logf
#define expf(x) __ieee754_expf((x))
#define logf(x) __ieee754_logf((x))
#endif

#ifdef PNEUPASS_MATH_DEFINE_ERRNO
int *__errno(void);
int *__errno(void)
{
  static int pneupass_errno;
  return &pneupass_errno;
}
#endif

#endif /* PNEUPASS_MATH_H */
