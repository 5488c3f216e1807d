/* QEMU's mps2-an386 (Cortex-M4 with FPU): code in its SSRAM1 at 0, data in SSRAM2 at
   0x2000_0000. Both are laid out as the STM32F405's budget, 1 MiB of code and 128 KiB of RAM,
   so that what fits here fits that chip. The 16 MiB PSRAM at 0x2100_0000 is the mailbox the
   host shares (the harness maps it from a file); nothing is linked there. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 1024K
  RAM : ORIGIN = 0x20000000, LENGTH = 128K
}
