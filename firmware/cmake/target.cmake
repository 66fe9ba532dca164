# Target images (arm-none-eabi): marg-hw.elf for the STM32F405 module, marg-qemu.elf for QEMU
# netduinoplus2 with the simulated sensor. Both print their size; the hardware image is
# checked against the budget (≤ 128 KB flash, ≤ 64 KB RAM).
function(fw_image name ldscript simulated)
  add_executable(${name}.elf ${PORTABLE_SOURCES} ${HAL_SOURCES})
  target_include_directories(${name}.elf PRIVATE src)
  target_compile_definitions(${name}.elf PRIVATE FW_SIMULATED=${simulated})
  target_compile_options(${name}.elf PRIVATE -Os -g ${WARNINGS})
  target_link_options(${name}.elf PRIVATE -T${CMAKE_CURRENT_SOURCE_DIR}/ld/${ldscript} -L${CMAKE_CURRENT_SOURCE_DIR}/ld
                      -Wl,-Map=${name}.map -Wl,--print-memory-usage -Wl,--no-warn-rwx-segments)
  target_link_libraries(${name}.elf PRIVATE m)
  add_custom_command(TARGET ${name}.elf POST_BUILD
    COMMAND ${CMAKE_OBJCOPY} -O binary ${name}.elf ${name}.bin
    COMMAND ${CMAKE_OBJCOPY} -O ihex ${name}.elf ${name}.hex
    COMMAND ${CMAKE_SIZE} ${name}.elf)
endfunction()

fw_image(marg-hw stm32f405.ld 0)
fw_image(marg-qemu qemu_netduinoplus2.ld 1)
# The QEMU image keeps its calibration store in RAM, in the host tests' flash model.
target_sources(marg-qemu.elf PRIVATE src/hal/host/flash_model.c)
