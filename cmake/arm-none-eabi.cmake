# SPDX-License-Identifier: MIT
# Toolchain file for GNU Arm Embedded (arm-none-eabi-gcc, newlib):
#   cmake -DCMAKE_TOOLCHAIN_FILE=<qfilter>/cmake/arm-none-eabi.cmake -DQF_ARM_CORE=m4f ...
# QF_ARM_CORE: m0plus, m3, m4f or m7; the core flags are QF_CPU_<core> of
# flags.mk (the same as the Makefile's firmware builds). Set
# ARM_NONE_EABI_PREFIX (e.g. /opt/gcc-arm/bin/arm-none-eabi-) for a compiler
# outside PATH. Executables link with newlib-nano; semihosting (rdimon) and
# the linker script are the application's choice (tests/cmake/firmware).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(ARM_NONE_EABI_PREFIX "arm-none-eabi-" CACHE STRING "prefix of the arm-none-eabi tools")
set(QF_ARM_CORE "m4f" CACHE STRING "Cortex-M core: m0plus, m3, m4f, m7")
set_property(CACHE QF_ARM_CORE PROPERTY STRINGS m0plus m3 m4f m7)

include("${CMAKE_CURRENT_LIST_DIR}/qfilter_read.cmake")
qf_read_mk("${CMAKE_CURRENT_LIST_DIR}/../flags.mk")
if(NOT DEFINED QF_CPU_${QF_ARM_CORE})
    message(FATAL_ERROR "QF_ARM_CORE=${QF_ARM_CORE}: not one of m0plus m3 m4f m7 (flags.mk)")
endif()
list(JOIN QF_CPU_${QF_ARM_CORE} " " _qf_cpu)

set(CMAKE_C_COMPILER "${ARM_NONE_EABI_PREFIX}gcc")
set(CMAKE_CXX_COMPILER "${ARM_NONE_EABI_PREFIX}g++")
set(CMAKE_ASM_COMPILER "${ARM_NONE_EABI_PREFIX}gcc")
set(CMAKE_AR "${ARM_NONE_EABI_PREFIX}ar" CACHE FILEPATH "")
set(CMAKE_RANLIB "${ARM_NONE_EABI_PREFIX}ranlib" CACHE FILEPATH "")
set(CMAKE_SIZE "${ARM_NONE_EABI_PREFIX}size" CACHE FILEPATH "")
# no OS: the compiler checks build a static library, not an executable
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(CMAKE_C_FLAGS_INIT "-mthumb ${_qf_cpu} -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT "-mthumb ${_qf_cpu} -ffunction-sections -fdata-sections")
set(CMAKE_ASM_FLAGS_INIT "-mthumb ${_qf_cpu}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "--specs=nano.specs -Wl,--gc-sections")

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
