/* Linker script for QEMU's mps2-an386 (ARM MPS2 FPGA image AN386: Cortex-M4 with FPU).
 * Memory map (QEMU hw/arm/mps2.c, AN385/AN386):
 *   0x00000000 .. 0x003fffff  ZBT SSRAM1 (4 MiB)  - code and read-only data ("FLASH";
 *                                                   the vector table sits at 0, VTOR reset value)
 *   0x20000000 .. 0x203fffff  ZBT SSRAM2/3 (4 MiB) - data, bss, stack
 * QEMU loads the ELF's loadable segments at their load addresses (-kernel), and reads the
 * initial SP and the reset vector from address 0.
 *
 * No heap: there is deliberately no heap region and no `end`/`_end` symbol, and the image
 * is linked with --wrap=malloc,... (firmware/board/cortex_m4f/CMakeLists.txt) so any
 * allocation is a link error. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(Reset_Handler)

STACK_SIZE = 16K;

SECTIONS
{
  .isr_vector : ALIGN(128)
  {
    KEEP(*(.isr_vector))
  } > FLASH

  .text :
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    *(.glue_7) *(.glue_7t)
    . = ALIGN(4);
  } > FLASH

  /* Unwind tables: the firmware is built without them; libgcc may still carry entries. */
  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > FLASH

  /* Static constructors, run by the reset handler (there is no crt0/_init). */
  .preinit_array : ALIGN(4)
  {
    __preinit_array_start = .;
    KEEP(*(.preinit_array*))
    __preinit_array_end = .;
  } > FLASH
  .init_array : ALIGN(4)
  {
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array*))
    __init_array_end = .;
  } > FLASH
  /* Never run (main does not return), kept only so stray entries are visible in the map. */
  .fini_array : ALIGN(4)
  {
    KEEP(*(SORT(.fini_array.*)))
    KEEP(*(.fini_array*))
  } > FLASH

  .data : ALIGN(4)
  {
    __data_start__ = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end__ = .;
  } > RAM AT > FLASH
  __data_load__ = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(4)
  {
    __bss_start__ = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    __bss_end__ = .;
  } > RAM

  .stack (NOLOAD) : ALIGN(8)
  {
    __stack_limit__ = .;
    . += STACK_SIZE;
    . = ALIGN(8);
    __stack_top__ = .;
  } > RAM

  ASSERT(__stack_top__ <= ORIGIN(RAM) + LENGTH(RAM), "RAM overflow")
}
