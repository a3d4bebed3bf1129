/* pneupass_math.h - float math for pneupass's generated float32 C on a microcontroller.
 *
 * The generated <model>_f32.c calls only C99 float functions of <math.h> (expf, logf, expm1f,
 * log1pf, sqrtf, fabsf; min/max are emitted as selects). They work as they are with any C99 libm.
 * Force-included when the generated file is compiled,
 *
 *     arm-none-eabi-gcc ... -fno-math-errno -include pneupass_math.h -c hpa_iso_f32.c
 *
 * this header maps expf and logf onto newlib's errno-free kernels __ieee754_expf/__ieee754_logf
 * when the libm is newlib's float code (__OBSOLETE_MATH, as in the Cortex-M4F multilib of Debian's
 * libnewlib-arm-none-eabi): the public expf/logf are wrappers that call the same kernel and then
 * test the argument to set errno. Results are bit-identical (tests/test_firmware.py::
 * test_math_header_changes_no_result); the adiabatic controller step needs 6 % fewer
 * instructions. With another libm the header changes nothing.
 *
 * sqrtf and fabsf need no mapping: with -fno-math-errno GCC emits the single VSQRT.F32 / VABS.F32
 * instruction (without it, VSQRT plus a branch to the errno-setting sqrtf for negative input).
 *
 * errno: expm1f and log1pf still reference errno on overflow and domain errors, and newlib keeps
 * errno in a 1 KB reentrancy struct (_impure_data, in .data). Define PNEUPASS_MATH_DEFINE_ERRNO
 * in exactly one C file of the firmware before including this header: it defines newlib's
 * __errno() on a plain static int, so the linker never pulls newlib's errno.o and its reentrancy
 * data (firmware/example_isr.c does this).
 */
#ifndef PNEUPASS_MATH_H
#define PNEUPASS_MATH_H

#include <math.h>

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
