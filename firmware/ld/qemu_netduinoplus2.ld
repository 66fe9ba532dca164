/* QEMU netduinoplus2 (STM32F405 model): the same flash and SRAM, but no CCM (0x10000000
 * faults there), so everything CCM would hold goes to SRAM. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 768K
  SRAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 120K
  /* The calibration store (a NOR flash model, QEMU ignores flash programming): no section is
   * placed here, so neither QEMU's reset nor the start-up code touch it. */
  RAM_FLASH (rw) : ORIGIN = 0x2001E000, LENGTH = 8K
}
_ram_flash = ORIGIN(RAM_FLASH);
REGION_ALIAS("CODE", FLASH);
REGION_ALIAS("DATA", SRAM);
REGION_ALIAS("FAST", SRAM);
STACK_SIZE = 8K;
INCLUDE sections.ld
