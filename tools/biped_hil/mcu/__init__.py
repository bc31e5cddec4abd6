"""The emulated MCU: the Cortex-M4F node on QEMU's mps2-an386 and its stack and
flash budget."""
