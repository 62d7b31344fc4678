/* Memory map of QEMU's mps2-an386 (ARM MPS2 board, Cortex-M4 image AN386): 4 MiB SSRAM1 at 0
 * holds the code and read-only data (the role flash has on a flight computer), 4 MiB SSRAM2/3 at
 * 0x20000000 the data, the heap semihosting's printf needs, and the stack at its top. */
MEMORY {
  FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 4M
  RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 4M
}
ENTRY(reset_handler)
SECTIONS {
  .text : {
    KEEP(*(.vectors))
    *(.text*)
    *(.rodata*)
    . = ALIGN(4);
  } > FLASH
  .ARM.exidx : { *(.ARM.exidx*) } > FLASH
  _data_load = LOADADDR(.data);
  .data : {
    _data_start = .;
    *(.data*)
    . = ALIGN(4);
    _data_end = .;
  } > RAM AT > FLASH
  .bss (NOLOAD) : {
    _bss_start = .;
    *(.bss*)
    *(COMMON)
    . = ALIGN(8);
    _bss_end = .;
  } > RAM
  end = .;
  _end = .;
  _stack_top = ORIGIN(RAM) + LENGTH(RAM);
}
