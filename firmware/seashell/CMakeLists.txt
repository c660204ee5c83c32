# Seashell fingertip firmware (ATmega168). The firmware's logic is tested on the host with the
# host compiler; the ELF is built with avr-gcc through custom commands (not the host toolchain),
# its worst-case interrupt cycles are counted from the disassembly and its flash/RAM use printed
# at build time, and a simavr harness runs the ELF as the gripper would.
if(POLICY CMP0116)
  cmake_policy(SET CMP0116 NEW)  # depfiles of custom commands, as Ninja expects them
endif()
set(SEASHELL_FW_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(SEASHELL_PROTOCOL_INCLUDE ${PROJECT_SOURCE_DIR}/sensors/seashell/include)

# --- host tests of the logic: need no AVR tools -------------------------------------------------
if(PRETOUCH_BUILD_TESTS)
  add_executable(test_seashell_firmware_logic tests/test_logic.cpp)
  target_include_directories(test_seashell_firmware_logic PRIVATE src ${SEASHELL_PROTOCOL_INCLUDE})
  target_link_libraries(test_seashell_firmware_logic PRIVATE GTest::gtest_main)
  gtest_discover_tests(test_seashell_firmware_logic DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "firmware;unit")
endif()

# --- the AVR toolchain ------------------------------------------------------------------------------
find_program(SEASHELL_AVR_GCC avr-gcc)
find_program(SEASHELL_AVR_OBJDUMP avr-objdump)
find_program(SEASHELL_AVR_OBJCOPY avr-objcopy)
find_program(SEASHELL_AVR_SIZE avr-size)
set(_avr_missing "")
foreach(tool SEASHELL_AVR_GCC SEASHELL_AVR_OBJDUMP SEASHELL_AVR_OBJCOPY SEASHELL_AVR_SIZE)
  if(NOT ${tool} OR NOT EXISTS "${${tool}}")
    list(APPEND _avr_missing ${tool})
  endif()
endforeach()
if(_avr_missing)
  set(_why "the AVR toolchain was not found (${_avr_missing})")
  if(PRETOUCH_FIRMWARE STREQUAL "ON")
    message(FATAL_ERROR "PRETOUCH_FIRMWARE=ON but ${_why}. Install them with "
                        "`apt-get install -y --no-install-recommends gcc-avr binutils-avr avr-libc`, or configure "
                        "with -DPRETOUCH_FIRMWARE=AUTO (build the firmware only when found) or OFF.")
  endif()
  message(STATUS "seashell firmware: skipped, ${_why} (PRETOUCH_FIRMWARE=${PRETOUCH_FIRMWARE})")
  return()
endif()

# --- the ELF ----------------------------------------------------------------------------------------
set(SEASHELL_FW_MCU atmega168)
set(SEASHELL_FW_OUT ${CMAKE_CURRENT_BINARY_DIR})
set(SEASHELL_FW_ELF ${SEASHELL_FW_OUT}/seashell_fw.elf)
set(SEASHELL_FW_FLAGS -mmcu=${SEASHELL_FW_MCU} -DF_CPU=16000000UL -Os -std=gnu99 -Wall -Wextra -Werror
    -fno-jump-tables -ffunction-sections -fdata-sections
    -I${SEASHELL_FW_DIR}/src -I${SEASHELL_PROTOCOL_INCLUDE})
# simavr's header embeds the MCU name and clock in the ELF, so `simavr seashell_fw.elf` runs it
# as is; the section is not loaded into flash (the .hex leaves it out).
find_path(SEASHELL_SIMAVR_MCU_SECTION avr/avr_mcu_section.h PATHS /usr/include/simavr NO_DEFAULT_PATH)
if(SEASHELL_SIMAVR_MCU_SECTION)
  list(APPEND SEASHELL_FW_FLAGS -DSEASHELL_EMBED_MCU_SECTION -idirafter ${SEASHELL_SIMAVR_MCU_SECTION}
       -Wl,--undefined=_mmcu,--section-start=.mmcu=0x910000)  # keep it past --gc-sections
endif()

add_custom_command(
  OUTPUT ${SEASHELL_FW_ELF}
  COMMAND ${SEASHELL_AVR_GCC} ${SEASHELL_FW_FLAGS} -Wl,--gc-sections -MMD -MF ${SEASHELL_FW_ELF}.d
          -o ${SEASHELL_FW_ELF} ${SEASHELL_FW_DIR}/src/main.c
  DEPENDS ${SEASHELL_FW_DIR}/src/main.c ${SEASHELL_FW_DIR}/src/seashell_logic.h
          ${SEASHELL_PROTOCOL_INCLUDE}/pretouch/seashell/wire_protocol.h
  DEPFILE ${SEASHELL_FW_ELF}.d
  COMMENT "avr-gcc: seashell firmware for ${SEASHELL_FW_MCU}"
  VERBATIM)

# The cycle counter is a host program reading the disassembly.
add_executable(seashell_avr_cycles tools/avr_cycles.cpp)
target_include_directories(seashell_avr_cycles PRIVATE ${SEASHELL_PROTOCOL_INCLUDE})

set(SEASHELL_FW_LST ${SEASHELL_FW_OUT}/seashell_fw.lst)
set(SEASHELL_FW_HEX ${SEASHELL_FW_OUT}/seashell_fw.hex)
set(SEASHELL_FW_CYCLES ${SEASHELL_FW_OUT}/seashell_cycles.txt)
set(SEASHELL_FW_CYCLES_H ${SEASHELL_FW_OUT}/generated/seashell_cycles.h)
set(SEASHELL_FW_SIZE ${SEASHELL_FW_OUT}/seashell_size.txt)
add_custom_command(
  OUTPUT ${SEASHELL_FW_LST} ${SEASHELL_FW_HEX} ${SEASHELL_FW_CYCLES} ${SEASHELL_FW_CYCLES_H} ${SEASHELL_FW_SIZE}
  COMMAND ${SEASHELL_AVR_OBJDUMP} -d ${SEASHELL_FW_ELF} > ${SEASHELL_FW_LST}
  COMMAND ${SEASHELL_AVR_OBJCOPY} -O ihex -j .text -j .data ${SEASHELL_FW_ELF} ${SEASHELL_FW_HEX}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${SEASHELL_FW_OUT}/generated
  COMMAND $<TARGET_FILE:seashell_avr_cycles> ${SEASHELL_FW_LST} ${SEASHELL_FW_CYCLES} ${SEASHELL_FW_CYCLES_H}
  COMMAND ${SEASHELL_AVR_SIZE} -C --mcu=${SEASHELL_FW_MCU} ${SEASHELL_FW_ELF}
  COMMAND ${SEASHELL_AVR_SIZE} -C --mcu=${SEASHELL_FW_MCU} ${SEASHELL_FW_ELF} > ${SEASHELL_FW_SIZE}
  DEPENDS ${SEASHELL_FW_ELF} seashell_avr_cycles
  COMMENT "seashell firmware: worst-case interrupt cycles, flash and RAM use"
  VERBATIM)
add_custom_target(seashell_firmware ALL
  DEPENDS ${SEASHELL_FW_ELF} ${SEASHELL_FW_HEX} ${SEASHELL_FW_CYCLES} ${SEASHELL_FW_CYCLES_H})

# --- simavr -----------------------------------------------------------------------------------------
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(SIMAVR IMPORTED_TARGET simavr)
  find_library(SEASHELL_LIBELF elf)
endif()
if(NOT SIMAVR_FOUND OR NOT SEASHELL_LIBELF)
  if(PRETOUCH_FIRMWARE STREQUAL "ON")
    message(FATAL_ERROR "PRETOUCH_FIRMWARE=ON but libsimavr (pkg-config simavr) or libelf was not "
                        "found: `apt-get install -y simavr libsimavr-dev libelf-dev`, or configure "
                        "with -DPRETOUCH_FIRMWARE=AUTO.")
  endif()
  message(STATUS "seashell firmware: simavr test skipped (libsimavr-dev/libelf-dev not found)")
  return()
endif()

if(PRETOUCH_BUILD_TESTS)
  add_executable(test_seashell_firmware_simavr tests/test_simavr.cpp)
  target_include_directories(test_seashell_firmware_simavr PRIVATE ${SEASHELL_PROTOCOL_INCLUDE}
                             ${SEASHELL_FW_OUT}/generated)
  # pretouch_seashell_core: the forward model's synthesiser feeds the ADC, and the plugin's own
  # decoder reads the buffers captured from the simulated microcontroller.
  target_link_libraries(test_seashell_firmware_simavr PRIVATE pretouch_seashell_core PkgConfig::SIMAVR
                        ${SEASHELL_LIBELF} GTest::gtest_main)
  target_compile_definitions(test_seashell_firmware_simavr PRIVATE
                             SEASHELL_FW_ELF_PATH="${SEASHELL_FW_ELF}")
  add_dependencies(test_seashell_firmware_simavr seashell_firmware)
  gtest_discover_tests(test_seashell_firmware_simavr DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "firmware")
endif()
