/* ARM semihosting: console output and exit status through the debugger or QEMU.
 *
 * A `bkpt 0xAB` with an operation in r0 and its argument in r1 traps to the host (QEMU with
 * `-semihosting-config enable=on,target=native`). Without a debugger attached a real chip takes a
 * HardFault on it: in a product, replace these with a UART and a reset.
 */
#ifndef PNEUPASS_SEMIHOST_H
#define PNEUPASS_SEMIHOST_H

#include <stdint.h>

#define SEMIHOST_SYS_WRITE0 0x04u        /* r1: NUL-terminated string */
#define SEMIHOST_SYS_EXIT_EXTENDED 0x20u /* r1: {reason, exit code} */
#define SEMIHOST_ADP_APPLICATION_EXIT 0x20026u

static inline uint32_t semihost_call(uint32_t op, const void *arg)
{
  register uint32_t r0 __asm__("r0") = op;
  register const void *r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

static inline void semihost_write0(const char *text)
{
  (void)semihost_call(SEMIHOST_SYS_WRITE0, text);
}

/* Ends the QEMU process with `status` as its exit code. */
static inline void semihost_exit(uint32_t status)
{
  const uint32_t block[2] = {SEMIHOST_ADP_APPLICATION_EXIT, status};
  (void)semihost_call(SEMIHOST_SYS_EXIT_EXTENDED, block);
  for (;;) {
  }
}

#endif /* PNEUPASS_SEMIHOST_H */
