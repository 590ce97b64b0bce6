#!/bin/sh
# SPDX-License-Identifier: MIT
# make test-cmake: tests/cmake/consumer built through add_subdirectory,
# FetchContent and find_package (from a CMake install prefix), on the host
# and cross-built for Cortex-M4F and M0+ (cmake/arm-none-eabi.cmake), every
# one run (Cortex-M in QEMU, semihosting) and its checksums compared with the
# same program built by plain cc against the Makefile's build/libqfilter.a.
# Then: the capacities' extremes build and work (QF_MAX_TAPS 5 and 255), and
# the negative control of the flags: the library built for M4F with gnu11 and
# no -ffp-contract=off must give another checksum (else this test could not
# see a lost flag).
#   tests/cmake/run.sh BUILD_DIR CC LIBQFILTER_A
set -eu
out=$1
cc=${2:-cc}
lib=${3:-build/libqfilter.a}
src=$(pwd)
rm -rf "$out"
mkdir -p "$out"
out=$(cd "$out" && pwd)
gen=""
command -v ninja > /dev/null && gen="-G Ninja"
QEMU_TIMEOUT=${QEMU_TIMEOUT:-60}

fail() { echo "test-cmake: $*" >&2; exit 1; }

# what the consumer prints, checksums only (the first line names the build)
sums() { grep -E '^(chain|adaptive|total)' "$1"; }

# reference: the Makefile's library, the consumer compiled by hand
$cc -std=c99 -O2 -ffp-contract=off -fno-math-errno -Iinclude tests/cmake/consumer/consumer.c \
    "$lib" -lm -o "$out/ref"
"$out/ref" > "$out/ref.txt" || { cat "$out/ref.txt"; fail "reference consumer failed"; }
sums "$out/ref.txt" > "$out/ref.sums"
[ -s "$out/ref.sums" ] || fail "reference printed no checksums"

# configure + build one consumer; $1 name, $2 how, rest: cmake -D options
build_consumer() {
    name=$1; how=$2; shift 2
    # shellcheck disable=SC2086
    cmake -S tests/cmake/consumer -B "$out/$name" $gen -DQF_HOW="$how" -DQF_SOURCE_DIR="$src" \
        -DCMAKE_BUILD_TYPE=Release "$@" > "$out/$name.log" 2>&1 ||
        { tail -30 "$out/$name.log"; fail "$name: configure failed"; }
    cmake --build "$out/$name" -j 2 >> "$out/$name.log" 2>&1 ||
        { tail -30 "$out/$name.log"; fail "$name: build failed"; }
}

# the usage requirements reached the consumer's own compile line, and the
# library was compiled as C99 without extensions despite the gnu11 project
check_flags() {
    name=$1
    cc_json="$out/$name/compile_commands.json"
    grep '"command"' "$cc_json" | grep 'consumer\.c' | grep -q -- '-ffp-contract=off' ||
        fail "$name: consumer.c compiled without -ffp-contract=off"
    grep '"command"' "$cc_json" | grep 'consumer\.c' | grep -q -- '-DQF_MAX_TAPS=' ||
        fail "$name: consumer.c compiled without QF_MAX_TAPS"
    if grep -q 'src/chain\.c' "$cc_json"; then
        grep '"command"' "$cc_json" | grep 'src/chain\.c' | grep -q -- '-std=c99' ||
            fail "$name: the library was not compiled with -std=c99"
    fi
}

# run a consumer, host or QEMU; $1 name, $2 machine (or "host")
run_consumer() {
    name=$1; machine=$2
    if [ "$machine" = host ]; then
        "$out/$name/consumer" > "$out/$name.txt" || { cat "$out/$name.txt"; fail "$name: run failed"; }
    else
        # bounded: QEMU_TIMEOUT seconds for the guest to exit through semihosting
        timeout "$QEMU_TIMEOUT" qemu-system-arm -M "$machine" -nographic -semihosting \
            -kernel "$out/$name/consumer.elf" > "$out/$name.txt" 2>&1 ||
            { cat "$out/$name.txt"; fail "$name: QEMU $machine run failed or timed out (${QEMU_TIMEOUT}s)"; }
    fi
    grep -q '^consumer ok' "$out/$name.txt" || { cat "$out/$name.txt"; fail "$name: not ok"; }
    sums "$out/$name.txt" > "$out/$name.sums"
    cmp -s "$out/ref.sums" "$out/$name.sums" ||
        { diff "$out/ref.sums" "$out/$name.sums"; fail "$name: checksums differ from the Makefile build's"; }
    echo "== $name: $(grep '^total' "$out/$name.txt") = the Makefile build's"
}

# fused multiply-add instructions in the objects (archives) given
count_fma() {
    arm-none-eabi-objdump -d "$@" | grep -cE '\svf[mn]?m[as]\.f32' || true
}

tc="-DCMAKE_TOOLCHAIN_FILE=$src/cmake/arm-none-eabi.cmake"
for plat in host m4f m0plus; do
    case $plat in
    host) opts=""; machine=host ;;
    m4f) opts="$tc -DQF_ARM_CORE=m4f -DQF_LINKER_SCRIPT=mps2-an386.ld"; machine=mps2-an386 ;;
    m0plus) opts="$tc -DQF_ARM_CORE=m0plus -DQF_LINKER_SCRIPT=microbit.ld"; machine=microbit ;;
    esac
    # the library installed into a prefix, for find_package
    # shellcheck disable=SC2086
    cmake -S . -B "$out/lib-$plat" $gen -DCMAKE_BUILD_TYPE=Release \
        -DCMAKE_INSTALL_PREFIX="$out/prefix-$plat" $opts > "$out/lib-$plat.log" 2>&1 ||
        { tail -30 "$out/lib-$plat.log"; fail "lib-$plat: configure failed"; }
    cmake --build "$out/lib-$plat" -j 2 >> "$out/lib-$plat.log" 2>&1 ||
        { tail -30 "$out/lib-$plat.log"; fail "lib-$plat: build failed"; }
    cmake --install "$out/lib-$plat" >> "$out/lib-$plat.log" 2>&1 || fail "lib-$plat: install failed"
    for f in lib/cmake/qfilter/qfilterConfig.cmake lib/cmake/qfilter/qfilterConfigVersion.cmake \
        lib/pkgconfig/qfilter.pc include/qfilter/qfilter.h include/qfilter/families.def; do
        [ -f "$out/prefix-$plat/$f" ] || fail "lib-$plat: $f not installed"
    done
    for how in subdirectory fetchcontent find_package; do
        # shellcheck disable=SC2086
        build_consumer "$plat-$how" "$how" -DCMAKE_PREFIX_PATH="$out/prefix-$plat" $opts
        check_flags "$plat-$how"
        if [ "$plat" = m4f ]; then
            # the library's and the consumer's code (newlib's libm has FMAs of its own)
            n=$(count_fma $(find "$out/$plat-$how" -name '*.o') "$out/prefix-$plat/lib/libqfilter.a")
            [ "$n" -eq 0 ] || fail "$plat-$how: $n fused multiply-adds in the library or the consumer"
        fi
        run_consumer "$plat-$how" "$machine"
    done
done

# the shared library: SONAME libqfilter.so.<QF_ABI_VERSION> and its links,
# and a find_package consumer linked against it runs (build-tree rpath)
cmake -S . -B "$out/lib-shared" $gen -DCMAKE_BUILD_TYPE=Release -DBUILD_SHARED_LIBS=ON \
    -DCMAKE_INSTALL_PREFIX="$out/prefix-shared" > "$out/lib-shared.log" 2>&1 &&
    cmake --build "$out/lib-shared" -j 2 >> "$out/lib-shared.log" 2>&1 &&
    cmake --install "$out/lib-shared" >> "$out/lib-shared.log" 2>&1 ||
    { tail -30 "$out/lib-shared.log"; fail "lib-shared: build or install failed"; }
abi=$(sed -n 's/^#define QF_ABI_VERSION *\([0-9]*\).*/\1/p' include/qfilter/version.h)
readelf -d "$out/prefix-shared/lib/libqfilter.so" | grep -q "Library soname: \[libqfilter.so.$abi\]" ||
    fail "CMake shared library: no SONAME libqfilter.so.$abi"
[ -L "$out/prefix-shared/lib/libqfilter.so" ] && [ -L "$out/prefix-shared/lib/libqfilter.so.$abi" ] ||
    fail "CMake shared library: symlinks missing"
build_consumer shared-find_package find_package -DCMAKE_PREFIX_PATH="$out/prefix-shared"
readelf -d "$out/shared-find_package/consumer" | grep -q "Shared library: \[libqfilter.so.$abi\]" ||
    fail "shared consumer does not record libqfilter.so.$abi"
run_consumer shared-find_package host

# pkg-config of the CMake install: the capacities and the result flags
PKG_CONFIG_PATH="$out/prefix-host/lib/pkgconfig" pkg-config --cflags qfilter | grep -q -- '-DQF_MAX_TAPS=33' ||
    fail "qfilter.pc of the CMake install lacks -DQF_MAX_TAPS=33"
# shellcheck disable=SC2046
$cc tests/cmake/consumer/consumer.c -o "$out/pc-consumer" \
    $(PKG_CONFIG_PATH="$out/prefix-host/lib/pkgconfig" pkg-config --cflags qfilter) \
    "$out/prefix-host/lib/libqfilter.a" -lm
"$out/pc-consumer" > "$out/pc-consumer.txt"
sums "$out/pc-consumer.txt" | cmp -s "$out/ref.sums" - || fail "pkg-config consumer: checksums differ"
echo "== pkg-config consumer of the CMake install: same checksums"

# capacities: the extremes the headers accept build and work (the families'
# default settings need at most 5 taps and a trace of 5, so every chain gives
# the same output; adaptive needs 17 taps and reports err_param below)
for caps in "5 5" "255 255"; do
    set -- $caps
    build_consumer "caps-$1-$2" subdirectory -DQF_MAX_TAPS="$1" -DQF_MAX_TRACE="$2"
    "$out/caps-$1-$2/consumer" > "$out/caps-$1-$2.txt" || { cat "$out/caps-$1-$2.txt"; fail "caps $1 $2: run failed"; }
    grep -q "QF_MAX_TAPS $1, QF_MAX_TRACE $2" "$out/caps-$1-$2.txt" || fail "caps $1 $2: not built with them"
    grep -E '^(chain|total)' "$out/caps-$1-$2.txt" | grep -v 'chain adaptive' > "$out/caps.sums"
    grep -E '^(chain|total)' "$out/ref.txt" | grep -v 'chain adaptive' | cmp -s - "$out/caps.sums" ||
        { diff "$out/ref.sums" "$out/caps.sums"; fail "caps $1 $2: other outputs"; }
    echo "== QF_MAX_TAPS $1, QF_MAX_TRACE $2: builds, same outputs ($(grep '^adaptive' "$out/caps-$1-$2.txt"))"
done
if cmake -S tests/cmake/consumer -B "$out/caps-bad" -DQF_HOW=subdirectory -DQF_SOURCE_DIR="$src" \
    -DQF_MAX_TAPS=4 > "$out/caps-bad.log" 2>&1; then
    fail "QF_MAX_TAPS=4 was accepted"
fi
grep -q 'QF_MAX_TAPS=4: must be an integer in 5..255' "$out/caps-bad.log" || fail "QF_MAX_TAPS=4: no clear message"

# negative control: without the usage requirements (gnu11, no
# -ffp-contract=off) the M4F build contracts into FMAs and the output changes
neg="$out/neg-m4f"
mkdir -p "$neg"
ccm4="arm-none-eabi-gcc -mthumb -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2 -std=gnu11"
for f in src/*.c tests/cmake/consumer/consumer.c port/cortex-m/startup.c; do
    # shellcheck disable=SC2086
    $ccm4 -Iinclude -Isrc -fno-math-errno -c "$f" -o "$neg/$(basename "$f" .c).o"
done
# shellcheck disable=SC2086
$ccm4 "$neg"/*.o -nostartfiles --specs=nano.specs --specs=rdimon.specs -Lport/cortex-m -Tmps2-an386.ld \
    -Wl,--gc-sections -lm -o "$neg/consumer.elf"
fmas=$(count_fma "$neg"/*.o)
timeout "$QEMU_TIMEOUT" qemu-system-arm -M mps2-an386 -nographic -semihosting -kernel "$neg/consumer.elf" \
    > "$neg/out.txt" 2>&1 || true
grep -q '^total' "$neg/out.txt" || { cat "$neg/out.txt"; fail "negative control: no output"; }
if sums "$neg/out.txt" | cmp -s "$out/ref.sums" -; then
    fail "negative control: gnu11 without -ffp-contract=off gave the same checksums ($fmas FMA instructions): this test cannot see the flag"
fi
echo "== negative control: M4F with -std=gnu11 and no -ffp-contract=off: $fmas fused multiply-adds, $(sums "$neg/out.txt" | cmp "$out/ref.sums" - | head -1 | sed 's/.*line/first differing line/') -> other checksums, as it must"
echo "test-cmake passed"
