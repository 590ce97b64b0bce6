# SPDX-License-Identifier: MIT
# Read the values the Makefile uses from the files that define them, so the
# two builds share one list:
#   qf_read_define(OUT FILE NAME)  the value of "#define NAME value" in FILE
#   qf_read_mk(FILE)               every "NAME := value" line of FILE as a CMake
#                                  list variable NAME (flags.mk)

function(qf_read_define out file name)
    file(STRINGS "${file}" lines REGEX "^#define[ \t]+${name}[ \t]+")
    list(LENGTH lines n)
    if(NOT n EQUAL 1)
        message(FATAL_ERROR "qfilter: expected one '#define ${name}' in ${file}, found ${n}")
    endif()
    string(REGEX REPLACE "^#define[ \t]+${name}[ \t]+([^ \t/]+).*$" "\\1" value "${lines}")
    string(REGEX REPLACE "^\"(.*)\"$" "\\1" value "${value}")
    set(${out} "${value}" PARENT_SCOPE)
endfunction()

function(qf_read_mk file)
    file(STRINGS "${file}" lines REGEX "^[A-Za-z_][A-Za-z0-9_]*[ \t]*:=")
    foreach(line IN LISTS lines)
        string(REGEX REPLACE "^([A-Za-z_][A-Za-z0-9_]*)[ \t]*:=.*$" "\\1" name "${line}")
        string(REGEX REPLACE "^[A-Za-z_][A-Za-z0-9_]*[ \t]*:=[ \t]*(.*)$" "\\1" value "${line}")
        string(STRIP "${value}" value)
        separate_arguments(value UNIX_COMMAND "${value}")
        set(${name} "${value}" PARENT_SCOPE)
    endforeach()
endfunction()
