#!/bin/sh
# SPDX-License-Identifier: MIT
# make test-abi: an application built with other capacities than the library
# gets QF_ERR_ABI from qf_chain_init (and the config calls), not memory
# corruption; valgrind watches its exactly-sized heap objects.
#   tests/abi_check.sh CC LIB OUTDIR    (LIB: a libqfilter.a of QF_MAX_TAPS 33)
set -eu
cc=${1:-cc}
lib=${2:-build/libqfilter.a}
out=${3:-build/abi}
mkdir -p "$out"
flags="-std=c99 -Wall -Wextra -Wpedantic -Werror -O1 -g -Iinclude"
vg="valgrind -q --error-exitcode=3 --leak-check=no"
# positive first: built like the library, the calls work under valgrind
$cc $flags tests/abi/abi_user.c -o "$out/abi_user_33" "$lib" -lm
$vg "$out/abi_user_33" expect-ok
# the negative control of the detector: the unchecked symbol with the small
# objects must make valgrind report an invalid write
# shellcheck disable=SC2086
$cc $flags -DQF_MAX_TAPS=9 tests/abi/abi_user.c -o "$out/abi_user_9" "$lib" -lm
if $vg "$out/abi_user_9" unchecked > "$out/unchecked.log" 2>&1; then
    cat "$out/unchecked.log"
    echo "abi check: valgrind saw no bad write from the unchecked call; the test would prove nothing" >&2
    exit 1
fi
grep -q "Invalid write" "$out/unchecked.log" ||
    { cat "$out/unchecked.log"; echo "abi check: no 'Invalid write' reported" >&2; exit 1; }
# the test: QF_MAX_TAPS=9 (and QF_MAX_TRACE=9) against 33/64: clear status, no bad access
$vg "$out/abi_user_9" expect-abi
$cc $flags -DQF_MAX_TRACE=9 tests/abi/abi_user.c -o "$out/abi_user_trace9" "$lib" -lm
$vg "$out/abi_user_trace9" expect-abi
echo "abi check passed: QF_MAX_TAPS 9 and QF_MAX_TRACE 9 against the library's get err_abi"
