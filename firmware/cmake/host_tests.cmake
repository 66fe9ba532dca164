# Host unit tests (CTest + cmocka), built with AddressSanitizer and UndefinedBehaviorSanitizer.
enable_testing()
find_library(CMOCKA_LIB cmocka REQUIRED)
find_library(CJSON_LIB cjson REQUIRED)

set(SAN -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
add_library(fw_portable STATIC ${PORTABLE_SOURCES})
target_include_directories(fw_portable PUBLIC src)
target_compile_definitions(fw_portable PUBLIC FW_HOST=1 FW_SIMULATED=1)
target_compile_options(fw_portable PUBLIC ${SAN} -g -O1 PRIVATE ${WARNINGS})
target_link_options(fw_portable PUBLIC ${SAN})
target_link_libraries(fw_portable PUBLIC m)

add_library(test_support STATIC tests/vector_json.c tests/message_json.c)
target_compile_options(test_support PRIVATE -Wall -Wextra -Werror)
target_link_libraries(test_support PUBLIC fw_portable ${CJSON_LIB} ${CMOCKA_LIB})
target_compile_definitions(test_support PUBLIC VECTORS_DIR="${VECTORS_DIR}")

function(fw_test name)
  add_executable(${name} tests/${name}.c ${ARGN})
  target_link_libraries(${name} PRIVATE test_support)
  target_compile_options(${name} PRIVATE ${WARNINGS} -Wno-double-promotion)
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(${name} PROPERTIES TIMEOUT 120 ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1")
endfunction()

fw_test(test_protocol)
fw_test(test_madgwick)
fw_test(test_calibration)
fw_test(test_flash_store src/hal/host/flash_model.c)
fw_test(test_fat32 src/hal/host/file_block_dev.c)
fw_test(test_lsm9ds0)
fw_test(test_sim)
fw_test(test_device src/hal/host/file_block_dev.c src/hal/host/flash_model.c)
fw_test(test_device_vectors src/hal/host/flash_model.c)
fw_test(test_sd_spi src/hal/host/file_block_dev.c src/hal/host/sd_card_model.c)
fw_test(test_rn41 src/hal/host/rn41_model.c)

# The hardware image (FW_SIMULATED=0: real LSM9DS0 driver, SD card, RN-41, internal flash) with its
# own HAL, built for the host against the STM32F405 register-file model and the board's parts
# (the simulated LSM9DS0 on SPI1, an SD card model on SPI2, an RN-41 model on USART1): the
# hardware image's start-up and main loop run here, register by register. A separate library
# from fw_portable (other compile definitions, the same function names).
add_library(fw_hw_regfile STATIC ${PORTABLE_SOURCES} ${HAL_SOURCES}
  src/hal/host/stm32f4_model.c src/hal/host/board_model.c src/hal/host/sd_card_model.c
  src/hal/host/rn41_model.c src/hal/host/file_block_dev.c)
target_include_directories(fw_hw_regfile PUBLIC src)
target_compile_definitions(fw_hw_regfile PUBLIC FW_HOST=1 FW_SIMULATED=0 FW_REGFILE=1)
# No sibling calls: the model tells code in SRAM from code in flash by its caller's address.
target_compile_options(fw_hw_regfile PUBLIC ${SAN} -g -O1 -fno-optimize-sibling-calls PRIVATE ${WARNINGS})
target_link_options(fw_hw_regfile PUBLIC ${SAN})
target_link_libraries(fw_hw_regfile PUBLIC m)
# The chip model runs at every poll of every wait loop: optimised and without the sanitizers
# (the firmware around it keeps them).
set_source_files_properties(src/hal/host/stm32f4_model.c PROPERTIES COMPILE_OPTIONS "-O2;-fno-sanitize=all")

function(fw_hw_test name)
  add_executable(${name} tests/${name}.c tests/hw_rig.c)
  target_link_libraries(${name} PRIVATE fw_hw_regfile ${CMOCKA_LIB})
  target_compile_options(${name} PRIVATE ${WARNINGS} -Wno-double-promotion)
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(${name} PROPERTIES TIMEOUT 300 ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1")
endfunction()

fw_hw_test(test_hw_registers)
fw_hw_test(test_hw_board)
