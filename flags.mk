# SPDX-License-Identifier: MIT
# The library's compiler flags, defined once: the Makefile includes this file
# and CMakeLists.txt reads it (cmake/qfilter_read.cmake takes every
# "NAME := value" line). The sources are every src/*.c for both (the
# Makefile's wildcard, CMake's glob of the same pattern).

# C99 without extensions (CMake: C_STANDARD 99, C_EXTENSIONS OFF; it checks
# that this says -std=c99).
QF_STD := -std=c99

# What the results depend on. No fused multiply-adds: -std=gnu11 (CMake's
# and the IDEs' default) lets gcc contract the M4F code into FMAs and the
# output differs from the host's; libm without errno. The CMake targets carry
# these to every consumer (usage requirements) and qfilter.pc to pkg-config.
QF_RESULT_FLAGS := -ffp-contract=off -fno-math-errno

# Warnings of the project's own builds (not imposed on consumers).
QF_WARN_FLAGS := -Wall -Wextra -Wpedantic -Werror -Wshadow -Wstrict-prototypes

# Sources whose SLP vectorisation gcc makes slower (make bench, Makefile
# notes); speed only, the results are the same either way.
QF_NO_SLP_SOURCES := oneeuro spfir predict

# Cortex-M cores (port/cortex-m/firmware.mk, cmake/arm-none-eabi.cmake).
QF_CPU_m0plus := -mcpu=cortex-m0plus -mfloat-abi=soft
QF_CPU_m3     := -mcpu=cortex-m3 -mfloat-abi=soft
QF_CPU_m4f    := -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard
QF_CPU_m7     := -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard
