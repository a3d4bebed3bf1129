/* Minimal Cortex-M4F startup: vector table, FPU enable, .data/.bss set-up, main, exit.
 *
 * This is all the start-up code a firmware running the generated float32 C needs. Vendor start-up
 * files (CMSIS SystemInit + startup_<chip>.s) do the same; the one step that matters for pneupass
 * is enabling the FPU before the first float instruction (the code is built with
 * -mfloat-abi=hard, so a disabled FPU turns the first call into a UsageFault).
 */
#include <stdint.h>

#include "semihost.h"

/* Symbols from link.ld */
extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;

int main(void);
void Reset_Handler(void);
void Fault_Handler(void);
/* A firmware defines SysTick_Handler to run the controller at a fixed rate (example_isr.c);
 * without one, a SysTick interrupt is a fault. */
void SysTick_Handler(void) __attribute__((weak, alias("Fault_Handler")));

#define SCB_CPACR (*(volatile uint32_t *)0xE000ED88u) /* coprocessor access control */
#define SCB_HFSR (*(volatile uint32_t *)0xE000ED2Cu)  /* hard fault status */
#define SCB_CFSR (*(volatile uint32_t *)0xE000ED28u)  /* configurable fault status */
#define CPACR_CP10_CP11_FULL (0xFu << 20)

/* Exceptions 1-15 of the ARMv7-M vector table; interrupts from 16 on are the chip's. The first
 * entry is the initial stack pointer. A timer interrupt handler (see docs/embedding.md) goes in
 * the SysTick slot or in the chip's timer slot. */
__attribute__((section(".isr_vector"), used))
const uintptr_t vector_table[16] = {
  (uintptr_t)&_estack,       /* initial SP */
  (uintptr_t)Reset_Handler,  /* reset */
  (uintptr_t)Fault_Handler,  /* NMI */
  (uintptr_t)Fault_Handler,  /* HardFault */
  (uintptr_t)Fault_Handler,  /* MemManage */
  (uintptr_t)Fault_Handler,  /* BusFault */
  (uintptr_t)Fault_Handler,  /* UsageFault */
  0, 0, 0, 0,                /* reserved */
  (uintptr_t)Fault_Handler,  /* SVCall */
  (uintptr_t)Fault_Handler,  /* DebugMonitor */
  0,                         /* reserved */
  (uintptr_t)Fault_Handler,  /* PendSV */
  (uintptr_t)SysTick_Handler, /* SysTick (the harness polls it and never enables its interrupt) */
};

void Reset_Handler(void)
{
  const uint32_t *src = &_sidata;
  volatile uint32_t *dst;  /* volatile: keeps GCC from turning the loops into memcpy/memset calls */

  /* Full access to the FPU (coprocessors 10 and 11), then barriers so that the next instruction
   * sees it. No float instruction may run before this. */
  SCB_CPACR |= CPACR_CP10_CP11_FULL;
  __asm__ volatile("dsb\n\tisb" ::: "memory");

  for (dst = &_sdata; dst < &_edata;) {
    *dst++ = *src++;
  }
  for (dst = &_sbss; dst < &_ebss;) {
    *dst++ = 0u;
  }
  semihost_exit((uint32_t)main());
}

/* Any fault ends the run with exit code 255 and the fault registers on the console, so a test
 * sees a crash as a failure instead of a hang. */
void Fault_Handler(void)
{
  static const char hex[] = "0123456789abcdef";
  char line[] = "fault hfsr=00000000 cfsr=00000000\n";
  uint32_t regs[2];
  int r, k;

  regs[0] = SCB_HFSR;
  regs[1] = SCB_CFSR;
  for (r = 0; r < 2; ++r) {
    for (k = 0; k < 8; ++k) {
      line[11 + r * 14 + k] = hex[(regs[r] >> (28 - 4 * k)) & 0xFu];
    }
  }
  semihost_write0(line);
  semihost_exit(255u);
}
