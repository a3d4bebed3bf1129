/* Linker script for the pneupass firmware harness on QEMU's mps2-an386 (Cortex-M4F).
 *
 * The board maps 4 MB of ZBT SSRAM at 0x00000000 (code, read at reset for the vector table) and
 * 4 MB at 0x20000000 (data). On a real microcontroller replace MEMORY with its flash and RAM
 * (e.g. STM32F4: FLASH 0x08000000, RAM 0x20000000) and keep SECTIONS: startup.c only needs the
 * symbols defined here (_sidata, _sdata, _edata, _sbss, _ebss, _sstack, _estack).
 */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

STACK_SIZE = 16K;   /* the generated functions need < 1 KB; the rest is headroom for the harness */

ENTRY(Reset_Handler)

SECTIONS
{
  .text :
  {
    KEEP(*(.isr_vector))            /* must sit at address 0: initial SP and reset vector */
    *(.text .text.*)
    *(.rodata .rodata.*)            /* float constants and golden vectors stay in flash */
    . = ALIGN(4);
  } > FLASH

  .ARM.exidx :                      /* unwind index that libgcc/newlib objects may carry */
  {
    *(.ARM.exidx .ARM.exidx.* .gnu.linkonce.armexidx.*)
  } > FLASH

  _sidata = LOADADDR(.data);        /* where the initial values of .data are stored */
  .data :
  {
    . = ALIGN(4);
    _sdata = .;
    *(.data .data.*)
    . = ALIGN(4);
    _edata = .;
  } > RAM AT > FLASH

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    _sbss = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(4);
    _ebss = .;
  } > RAM

  .stack (NOLOAD) :
  {
    . = ALIGN(8);                   /* AAPCS: 8-byte aligned stack at every public call */
    _sstack = .;
    . = . + STACK_SIZE;
    . = ALIGN(8);
    _estack = .;
  } > RAM
}
