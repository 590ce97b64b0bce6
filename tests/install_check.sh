#!/bin/sh
# SPDX-License-Identifier: MIT
# make test-install: install into a temporary PREFIX, build a small program
# against it with pkg-config (shared and static), run both, uninstall and
# check that nothing is left behind.
#   tests/install_check.sh MAKE CC
set -eu
make_cmd=${1:-make}
cc=${2:-cc}
prefix=$(mktemp -d)
trap 'rm -rf "$prefix"' EXIT
$make_cmd --no-print-directory install PREFIX="$prefix" > "$prefix.log" 2>&1 ||
    { cat "$prefix.log"; rm -f "$prefix.log"; exit 1; }
rm -f "$prefix.log"
export PKG_CONFIG_PATH="$prefix/lib/pkgconfig"
pkg-config --exists qfilter
cat > "$prefix/use_qfilter.c" <<'PROG'
#include <stdio.h>
#include <qfilter/qfilter.h>

int main(void)
{
    qf_config c;
    static qf_chain ch;
    if (qf_config_defaults(&c, QF_FILTER_NONE) != QF_OK) return 1;
    if (qf_chain_init(&ch, &c) != QF_OK) return 2;
    qf_sample s = {1000, {0.0f, 1.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}, 0};
    qf_pose out;
    if (qf_chain_step(&ch, &s, &out) != QF_OK) return 3;
    if (out.q.x != 1.0f) return 4;
    printf("installed qfilter works: %s\n", qf_status_str(QF_OK));
    return 0;
}
PROG
# shellcheck disable=SC2046
$cc -std=c99 -Wall -Werror "$prefix/use_qfilter.c" -o "$prefix/use_shared" $(pkg-config --cflags --libs qfilter)
LD_LIBRARY_PATH="$prefix/lib" "$prefix/use_shared"
# the SONAME and its links, and the program records the SONAME
readelf -d "$prefix/lib/libqfilter.so" | grep -q 'Library soname: \[libqfilter.so.0\]'
[ -L "$prefix/lib/libqfilter.so" ] && [ -L "$prefix/lib/libqfilter.so.0" ]
readelf -d "$prefix/use_shared" | grep -q 'Shared library: \[libqfilter.so.0\]'
# the tools are installed and run
for t in qf-replay qfc-dump qf-bridge qf-tracker-sim; do
    [ -x "$prefix/bin/$t" ] || { echo "not installed: bin/$t" >&2; exit 1; }
done
"$prefix/bin/qf-replay" --help > /dev/null
# shellcheck disable=SC2046
$cc -std=c99 -Wall -Werror "$prefix/use_qfilter.c" -o "$prefix/use_static" $(pkg-config --cflags qfilter) \
    "$prefix/lib/libqfilter.a" $(pkg-config --static --libs-only-l qfilter | sed 's/-lqfilter//')
"$prefix/use_static"
$make_cmd --no-print-directory uninstall PREFIX="$prefix" > /dev/null
left=$(find "$prefix" ! -type d ! -name 'use_*' | head -5)
if [ -n "$left" ]; then
    echo "uninstall left files behind: $left" >&2
    exit 1
fi
echo "install check passed"
