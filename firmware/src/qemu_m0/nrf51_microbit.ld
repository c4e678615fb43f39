/* Memory map of the nRF51822 of the BBC micro:bit (Cortex-M0) as QEMU -M microbit models it:
   256 KiB of flash at 0 and 16 KiB of RAM at 0x20000000. The last 64 KiB of flash (HOSTIN) hold
   no section: tools/bench/ik_cost loads its targets there before reset (QEMU -device
   loader,file=...,addr=__host_input), as the MPS2 image takes them in RAM (qemu/mps2_an385.ld). */
ENTRY(Reset_Handler)

MEMORY
{
  CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 192K
  HOSTIN (r) : ORIGIN = 0x00030000, LENGTH = 64K
  RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 16K
}

__host_input = ORIGIN(HOSTIN);
__host_input_size = LENGTH(HOSTIN);

STACK_SIZE = 8K;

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

  .stack (NOLOAD) : ALIGN(8)
  {
    . += STACK_SIZE;
    __stack_top = .;
  } > RAM
}
