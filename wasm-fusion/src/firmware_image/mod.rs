//! Firmware images for the module's programmers: the DfuSe file that the STM32's ROM bootloader
//! tools (dfu-util, ST's DfuSe and STM32CubeProgrammer) and the page's updater read.

pub mod dfuse;
