# SPDX-License-Identifier: MIT
# A project that uses qfilter as a user's would (tests/cmake/run.sh):
#   -DQF_HOW=subdirectory   add_subdirectory(<checkout>)
#   -DQF_HOW=fetchcontent   FetchContent from the local checkout (SOURCE_DIR)
#   -DQF_HOW=find_package   find_package(qfilter CONFIG) from an install prefix
# QF_SOURCE_DIR is the checkout. Like CMake's and the IDEs' templates it asks
# for gnu11: qfilter's usage requirements must keep its results unchanged.
# Cross-built (cmake/arm-none-eabi.cmake) it links port/cortex-m's startup
# and the linker script QF_LINKER_SCRIPT for QEMU with semihosting.
cmake_minimum_required(VERSION 3.16)
project(qfilter_consumer LANGUAGES C)
set(CMAKE_C_STANDARD 11)
set(CMAKE_C_EXTENSIONS ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(QF_HOW STREQUAL "subdirectory")
    add_subdirectory("${QF_SOURCE_DIR}" qfilter)
elseif(QF_HOW STREQUAL "fetchcontent")
    include(FetchContent)
    FetchContent_Declare(qfilter SOURCE_DIR "${QF_SOURCE_DIR}")
    FetchContent_MakeAvailable(qfilter)
elseif(QF_HOW STREQUAL "find_package")
    find_package(qfilter 0.1 REQUIRED CONFIG)
    message(STATUS "qfilter ${qfilter_VERSION} from ${qfilter_DIR}: QF_MAX_TAPS ${qfilter_MAX_TAPS}")
else()
    message(FATAL_ERROR "QF_HOW=${QF_HOW}: subdirectory, fetchcontent or find_package")
endif()

add_executable(consumer consumer.c)
target_link_libraries(consumer PRIVATE qfilter::qfilter qfilter::qfilter_fx)
if(CMAKE_CROSSCOMPILING)
    target_sources(consumer PRIVATE "${QF_SOURCE_DIR}/port/cortex-m/startup.c")
    target_link_options(consumer PRIVATE -nostartfiles --specs=rdimon.specs
                        "-L${QF_SOURCE_DIR}/port/cortex-m" "-T${QF_LINKER_SCRIPT}")
    set_target_properties(consumer PROPERTIES SUFFIX ".elf")
endif()
