#!/bin/sh
# SPDX-License-Identifier: MIT
# make test-firmware-guide: build the minimal firmware of docs/firmware.md
# from the page's own blocks (main.c, build.sh), with a header qf-tune writes
# from the bundled capture, run it in QEMU (M4F, mps2-an386) and check that
# its output checksum is the host build's of the same main.c and that no
# parser is linked. The same for the M0+ (CPU line swapped, micro:bit). With
# --sizes also prints arm-none-eabi-size of the typed firmware, of the same
# with the chain and parser, and the struct sizes at two capacities (the
# figures of the page).
#   tests/firmware_guide.sh OUTDIR VENV_PYTHON LIBQFILTER_SO LIBQFILTER_A [--sizes]
set -eu
out=$1; py=$(command -v "$2" || echo "$2"); so=$3; lib=$4; sizes=${5:-}
case $py in /*) ;; *) py=$(pwd)/$py ;; esac
case $so in /*) ;; *) so=$(pwd)/$so ;; esac
case $lib in /*) ;; *) lib=$(pwd)/$lib ;; esac
src=$(pwd)
rm -rf "$out"; mkdir -p "$out"; out=$(cd "$out" && pwd)
fail() { echo "test-firmware-guide: $*" >&2; exit 1; }
QEMU_TIMEOUT=${QEMU_TIMEOUT:-60}

# the page's blocks: the fenced block after <!-- guide: NAME -->
awk -v dir="$out" '/^<!-- guide: [^ ]+ -->$/ {name=$3; next}
    name && /^```/ { if (on) {on=0; name=""} else {on=1}; next }
    on {print > (dir "/" name)}' docs/firmware.md
for f in main.c build.sh tune.sh; do [ -s "$out/$f" ] || fail "docs/firmware.md has no '$f' block"; done

# the header, as the page says (tune.sh runs qf-tune on the bundled capture)
(cd "$out" && QF="$src" QFILTER_LIB="$so" PYTHON="$py" sh -e tune.sh) > "$out/tune.log" 2>&1 ||
    { cat "$out/tune.log"; fail "qf-tune failed"; }
grep -q 'qf_tuned_.*_settings = {' "$out/tuned.h" || fail "tuned.h has no typed settings constant"

# host reference: the same main.c against the Makefile's library
cc -std=c99 -O2 -ffp-contract=off -fno-math-errno -I"$src/include" -I"$out" "$out/main.c" "$lib" -lm \
    -o "$out/host"
"$out/host" > "$out/host.txt" || fail "host build of main.c failed"
grep -q '^output checksum ' "$out/host.txt" || fail "host build printed no checksum"

build_core() { # $1 core name, $2 CPU line, $3 linker script, $4 dir, $5 main
    d="$out/$4"; mkdir -p "$d"
    cp "$out/$5" "$d/main.c"; cp "$out/tuned.h" "$d/"
    sed "s|^CPU=.*|CPU=\"$2\"|" "$out/build.sh" > "$d/build.sh"
    (cd "$d" && QF="$src" STARTUP="$src/port/cortex-m/startup.c" LDSCRIPT="$src/port/cortex-m/$3" \
        sh -e build.sh) > "$d/build.log" 2>&1 || { cat "$d/build.log"; fail "$4: build failed"; }
    if grep -q 'warning' "$d/build.log"; then cat "$d/build.log"; fail "$4: warnings"; fi
}

for core in m4f m0plus; do
    case $core in
    m4f) cpu=$(sed -n 's/^CPU="\(.*\)".*/\1/p' "$out/build.sh"); ld=mps2-an386.ld; machine=mps2-an386 ;;
    m0plus) cpu="-mthumb -mcpu=cortex-m0plus -mfloat-abi=soft"; ld=microbit.ld; machine=microbit ;;
    esac
    build_core "$core" "$cpu" "$ld" "$core" main.c
    elf="$out/$core/firmware.elf"
    if arm-none-eabi-nm "$elf" | grep -qE ' (qf_config_parse|strtof|strtol)$'; then
        fail "$core: the parser is linked into the typed firmware"
    fi
    # bounded: the guest exits through semihosting within QEMU_TIMEOUT seconds
    timeout "$QEMU_TIMEOUT" qemu-system-arm -M "$machine" -nographic -semihosting -kernel "$elf" \
        > "$out/$core.txt" 2>&1 || { cat "$out/$core.txt"; fail "$core: QEMU run failed or timed out"; }
    cmp -s "$out/host.txt" "$out/$core.txt" ||
        { cat "$out/host.txt" "$out/$core.txt"; fail "$core: output differs from the host build's"; }
    echo "== $core firmware from docs/firmware.md: $(cat "$out/$core.txt") = the host build's, no parser linked"
done

if [ "$sizes" = --sizes ]; then
    # the same firmware through the chain and the settings parser
    sed -e 's|if (QF_TUNED_INIT(&filter) != QF_OK) return 1;|qf_config c; static qf_chain ch;\
    if (qf_config_parse(\&c, QF_TUNED_SETTINGS, NULL) \|\| qf_chain_init(\&ch, \&c)) return 1;|' \
        -e 's|QF_TUNED_STEP(&filter, |qf_chain_step(\&ch, |' \
        -e 's|#include "tuned.h".*|#include "qfilter/chain.h"\n#include "tuned.h"|' \
        -e 's|^static qf_tuned_filter filter;.*||' \
        -e 's|^#if QF_TUNED_PREDICT|#if 0|' "$out/main.c" > "$out/main_chain.c"
    # and with no filter at all (startup, newlib, printf): the floor
    sed -e 's|if (QF_TUNED_INIT(&filter) != QF_OK) return 1;|(void)filter;|' \
        -e 's|qf_status st = QF_TUNED_STEP(&filter, &in, &out);|qf_status st = QF_OK; out.q = in.q;|' \
        -e 's|^#if QF_TUNED_PREDICT|#if 0|' "$out/main.c" > "$out/main_none.c"
    for core in m4f m0plus; do
        case $core in
        m4f) cpu=$(sed -n 's/^CPU="\(.*\)".*/\1/p' "$out/build.sh"); ld=mps2-an386.ld ;;
        m0plus) cpu="-mthumb -mcpu=cortex-m0plus -mfloat-abi=soft"; ld=microbit.ld ;;
        esac
        build_core "$core" "$cpu" "$ld" "$core-chain" main_chain.c
        build_core "$core" "$cpu" "$ld" "$core-none" main_none.c
        for v in "$core-none" "$core" "$core-chain"; do
            echo "size $v $(arm-none-eabi-size "$out/$v/firmware.elf" | tail -1 | awk '{print "text", $1, "data", $2, "bss", $3}')"
        done
        echo "undefined $core: $(arm-none-eabi-nm -u "$out/$core-chain"/obj/*.o 2>/dev/null | awk 'NF==2 {print $2}' |
            grep -vE '^(qf|qfp|qfi|__aeabi|main|Reset_Handler|initialise_monitor_handles|__data|__bss|__stack|exit|printf)' | sort -u | tr '\n' ' ')"
    done
    for caps in "9 16" "33 16" "33 64"; do
        set -- $caps
        arm-none-eabi-gcc -mthumb -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -std=c99 -fno-common \
            -Iinclude -DQF_MAX_TAPS="$1" -DQF_MAX_TRACE="$2" -c tests/firmware_guide/struct_sizes.c -o "$out/sz.o"
        echo "structs QF_MAX_TAPS $1 QF_MAX_TRACE $2: $(arm-none-eabi-nm -S "$out/sz.o" |
            while read -r _ sz _ name; do printf '%s %d ' "${name#sz_}" "$((0x$sz))"; done)"
    done
fi
echo "test-firmware-guide passed"
