/* Memory map of the MPS2 AN385 FPGA image (Cortex-M3) as QEMU models it: 4 MiB of SSRAM1 at 0,
   where the vector table and code sit, and 4 MiB of SSRAM2/3 at 0x20000000 for data and stack.
   The last 512 KiB of SSRAM2/3 (HOSTIN) hold no section at all: the host loads data there before
   reset (QEMU -device loader,file=...,addr=__host_input), which is how benches get their inputs
   without a rebuild. No section may go there, or QEMU's ELF loader would zero-fill it and refuse
   the overlapping blob. */
ENTRY(Reset_Handler)

MEMORY
{
  CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 3584K
  HOSTIN (r) : ORIGIN = 0x20380000, LENGTH = 512K
}

__host_input = ORIGIN(HOSTIN);
__host_input_size = LENGTH(HOSTIN);

STACK_SIZE = 16K;

SECTIONS
{
  .text :
  {
    KEEP(*(.isr_vector))
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
    . = ALIGN(4);
  } > CODE

  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > CODE

  __data_load = LOADADDR(.data);
  .data : ALIGN(4)
  {
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end = .;
  } > RAM AT > CODE

  .bss (NOLOAD) : ALIGN(4)
  {
    __bss_start = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    __bss_end = .;
    end = .;   /* newlib's _sbrk wants it; nothing here allocates */
  } > RAM

  /* Kept across a reset: start-up neither copies nor zeroes it (the watchdog's cause record). */
  .noinit (NOLOAD) : ALIGN(4)
  {
    *(.noinit .noinit.*)
  } > RAM

  .stack (NOLOAD) : ALIGN(8)
  {
    . += STACK_SIZE;
    __stack_top = .;
  } > RAM
}
