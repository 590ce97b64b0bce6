#!/bin/sh
# SPDX-License-Identifier: MIT
# Compile and run the C example of README.md, so the documentation cannot rot.
set -eu
out=${1:-build/readme}
mkdir -p "$out"
awk '/^```c$/{on=1; next} /^```$/{on=0} on' README.md > "$out/example.c"
${CC:-cc} -std=c99 -Wall -Wextra -Wpedantic -Werror -Iinclude "$out/example.c" -o "$out/example" build/libqfilter.a -lm
"$out/example" > "$out/example.txt"
grep -q '^9 ok' "$out/example.txt"
echo "README example: ok"
