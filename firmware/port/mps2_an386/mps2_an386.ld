/* The node on QEMU's mps2-an386 (Cortex-M4F). QEMU's board has 4 MiB of
 * SSRAM at 0 and at 0x20000000; the regions below are an STM32G474's
 * (512 KiB flash, 128 KiB SRAM), so that what links here links there.
 * The budgets the tests hold it to are tighter still (docs/mcu.md). */
ENTRY(Reset_Handler)

MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 512K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}

/* The main stack, at the top of RAM; the tests check the control path's
 * worst case against it. */
_stack_size = 4K;

SECTIONS
{
    .isr_vector : { KEEP(*(.isr_vector)) } > FLASH

    .text :
    {
        *(.text .text.*)
        *(.rodata .rodata.*)
        KEEP(*(.init)) KEEP(*(.fini))
        . = ALIGN(4);
    } > FLASH

    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

    .data :
    {
        _data_start = .;
        *(.data .data.*)
        . = ALIGN(4);
        _data_end = .;
    } > RAM AT > FLASH
    _data_load = LOADADDR(.data);

    .bss (NOLOAD) :
    {
        _bss_start = .;
        *(.bss .bss.* COMMON)
        . = ALIGN(8);
        _bss_end = .;
    } > RAM

    /* newlib's sbrk grows from here; nothing on the control path allocates. */
    end = .;
    _heap_limit = ORIGIN(RAM) + LENGTH(RAM) - _stack_size;
    _stack_top = ORIGIN(RAM) + LENGTH(RAM);
    ASSERT(end <= _heap_limit, "the static data leave no room for the stack")
}
