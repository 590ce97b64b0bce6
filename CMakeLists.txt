# SPDX-License-Identifier: MIT
# qfilter with CMake, beside the Makefile (which stays the entry point of the
# repository's own builds and tests). One list of sources and flags for both:
# the sources are every src/*.c (the Makefile's wildcard, the glob below);
# the flags, the version and the capacities are read from flags.mk,
# include/qfilter/version.h and include/qfilter/types.h.
#
#   add_subdirectory(qfilter)  or  FetchContent  or  find_package(qfilter)
#   target_link_libraries(app PRIVATE qfilter::qfilter)      # float API
#   target_link_libraries(app PRIVATE qfilter::qfilter_fx)   # fixed point
#
# Usage requirements of both targets: C99 (compile feature), -ffp-contract=off
# and -fno-math-errno (GCC, Clang), libm, and QF_MAX_TAPS / QF_MAX_TRACE (cache
# variables; every consumer is compiled with the library's values).
cmake_minimum_required(VERSION 3.16)

include("${CMAKE_CURRENT_LIST_DIR}/cmake/qfilter_read.cmake")
qf_read_define(QF_VERSION_STRING "${CMAKE_CURRENT_LIST_DIR}/include/qfilter/version.h" QF_VERSION_STRING)
qf_read_define(QF_ABI_VERSION "${CMAKE_CURRENT_LIST_DIR}/include/qfilter/version.h" QF_ABI_VERSION)
qf_read_define(_qf_taps_default "${CMAKE_CURRENT_LIST_DIR}/include/qfilter/types.h" QF_MAX_TAPS)
qf_read_define(_qf_trace_default "${CMAKE_CURRENT_LIST_DIR}/include/qfilter/types.h" QF_MAX_TRACE)
qf_read_mk("${CMAKE_CURRENT_LIST_DIR}/flags.mk")

project(qfilter VERSION ${QF_VERSION_STRING} DESCRIPTION "Smoothing and prediction of noisy orientation streams"
        LANGUAGES C)

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
    set(_qf_top ON)
else()
    set(_qf_top OFF)
endif()

set(QF_MAX_TAPS "${_qf_taps_default}" CACHE STRING
    "qfilter capacity: FIR taps L+R+1 per filter (5..255; docs/firmware.md gives the bytes per tap)")
set(QF_MAX_TRACE "${_qf_trace_default}" CACHE STRING
    "qfilter capacity: predictor trace length (5..255)")
foreach(_cap QF_MAX_TAPS QF_MAX_TRACE)
    if(NOT ${_cap} MATCHES "^[0-9]+$" OR ${_cap} LESS 5 OR ${_cap} GREATER 255)
        message(FATAL_ERROR "${_cap}=${${_cap}}: must be an integer in 5..255 (qfilter/types.h)")
    endif()
endforeach()
option(QFILTER_INSTALL "install qfilter (headers, library, CMake package, qfilter.pc)" ${_qf_top})
option(QFILTER_WARNINGS "build qfilter with the project's warnings (-Werror)" ${_qf_top})
if(_qf_top AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "build type" FORCE)
endif()

# C99 without extensions is C_STANDARD 99 + C_EXTENSIONS OFF below; make sure
# flags.mk still says so
if(NOT QF_STD STREQUAL "-std=c99")
    message(FATAL_ERROR "flags.mk QF_STD is '${QF_STD}': update C_STANDARD in CMakeLists.txt")
endif()

file(GLOB QF_LIB_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.c")
list(SORT QF_LIB_SOURCES)

add_library(qfilter ${QF_LIB_SOURCES})
add_library(qfilter::qfilter ALIAS qfilter)
set_target_properties(qfilter PROPERTIES
    C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
    VERSION ${PROJECT_VERSION} SOVERSION ${QF_ABI_VERSION}
    C_VISIBILITY_PRESET default EXPORT_NAME qfilter)
include(GNUInstallDirs)
target_include_directories(qfilter
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_features(qfilter PUBLIC c_std_99)
target_compile_definitions(qfilter PUBLIC QF_MAX_TAPS=${QF_MAX_TAPS} QF_MAX_TRACE=${QF_MAX_TRACE})
# what the results depend on, for the library and for every consumer (C and
# C++): no FP contraction whatever -std the consumer uses, libm without errno
set(_qf_gnu_like "$<OR:$<COMPILE_LANG_AND_ID:C,GNU,Clang,AppleClang>,$<COMPILE_LANG_AND_ID:CXX,GNU,Clang,AppleClang>>")
target_compile_options(qfilter PUBLIC "$<${_qf_gnu_like}:${QF_RESULT_FLAGS}>")
if(QFILTER_WARNINGS)
    target_compile_options(qfilter PRIVATE "$<$<C_COMPILER_ID:GNU,Clang,AppleClang>:${QF_WARN_FLAGS}>")
endif()
if(CMAKE_C_COMPILER_ID STREQUAL "GNU")
    foreach(_f IN LISTS QF_NO_SLP_SOURCES)
        set_source_files_properties("${CMAKE_CURRENT_SOURCE_DIR}/src/${_f}.c" PROPERTIES
                                    COMPILE_OPTIONS -fno-tree-slp-vectorize)
    endforeach()
endif()
if(NOT WIN32)
    target_link_libraries(qfilter PUBLIC m)
endif()

# The fixed-point API (qfilter/fx_*.h, src/fx_*.c) is in the same library:
# fx_chain takes the float qf_config (settings, parser, kernel design), so it
# cannot be split off without them, and a static link pulls only the objects
# used. qfilter::qfilter_fx names the intent (an INTERFACE target over
# qfilter, same usage requirements); consumers keep it if the library is ever
# split.
add_library(qfilter_fx INTERFACE)
add_library(qfilter::qfilter_fx ALIAS qfilter_fx)
target_link_libraries(qfilter_fx INTERFACE qfilter)
set_target_properties(qfilter_fx PROPERTIES EXPORT_NAME qfilter_fx)

if(QFILTER_INSTALL)
    include(CMakePackageConfigHelpers)
    set(QF_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/qfilter")
    install(TARGETS qfilter qfilter_fx EXPORT qfilterTargets
            ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
            LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
            RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
    install(DIRECTORY include/qfilter DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
            FILES_MATCHING PATTERN "*.h" PATTERN "*.def")
    install(EXPORT qfilterTargets NAMESPACE qfilter:: DESTINATION ${QF_CMAKE_DIR})
    configure_package_config_file(cmake/qfilterConfig.cmake.in
        "${CMAKE_CURRENT_BINARY_DIR}/qfilterConfig.cmake" INSTALL_DESTINATION ${QF_CMAKE_DIR})
    # 0.x: another minor version may change the ABI (QF_ABI_VERSION)
    write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/qfilterConfigVersion.cmake"
        COMPATIBILITY SameMinorVersion)
    install(FILES "${CMAKE_CURRENT_BINARY_DIR}/qfilterConfig.cmake"
                  "${CMAKE_CURRENT_BINARY_DIR}/qfilterConfigVersion.cmake" DESTINATION ${QF_CMAKE_DIR})
    # qfilter.pc: the template the Makefile fills in too
    set(PREFIX "${CMAKE_INSTALL_PREFIX}")
    set(VERSION "${PROJECT_VERSION}")
    if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}")
        set(LIBDIR "${CMAKE_INSTALL_LIBDIR}")
    else()
        set(LIBDIR "\${exec_prefix}/${CMAKE_INSTALL_LIBDIR}")
    endif()
    if(IS_ABSOLUTE "${CMAKE_INSTALL_INCLUDEDIR}")
        set(INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}")
    else()
        set(INCLUDEDIR "\${prefix}/${CMAKE_INSTALL_INCLUDEDIR}")
    endif()
    list(JOIN QF_RESULT_FLAGS " " _qf_pc_flags)
    set(PC_CFLAGS "${_qf_pc_flags} -DQF_MAX_TAPS=${QF_MAX_TAPS} -DQF_MAX_TRACE=${QF_MAX_TRACE}")
    configure_file(qfilter.pc.in "${CMAKE_CURRENT_BINARY_DIR}/qfilter.pc" @ONLY)
    install(FILES "${CMAKE_CURRENT_BINARY_DIR}/qfilter.pc" DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
    install(FILES LICENSE NOTICE DESTINATION ${CMAKE_INSTALL_DOCDIR})
endif()
