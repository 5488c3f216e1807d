/* STM32F405 (QEMU's netduinoplus2): 1 MiB of flash, 128 KiB of SRAM. The 64 KiB CCM RAM is
   left unused, so that the budget is the one a board without it has. */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM : ORIGIN = 0x20000000, LENGTH = 128K
}
