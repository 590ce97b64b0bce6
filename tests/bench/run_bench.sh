#!/bin/sh
# SPDX-License-Identifier: MIT
# make bench: instructions per step under callgrind (exact, repeatable) and
# ns/sample by clock_gettime (indicative on a shared machine), one table.
#   tests/bench/run_bench.sh BENCH_BINARY OUT_DIR
# Instruction counts: callgrind with --toggle-collect on the family's step
# function (and qf_predict_step when the chain predicts), LD_BIND_NOW=1 so
# lazy symbol binding is not counted; the total of the collected events
# divided by the number of steps is the mean per step.
set -eu
bench=$1
out=$2
count=${BENCH_COUNT:-10000}
samples=${BENCH_SAMPLES:-1000000}
mkdir -p "$out"
: > "$out/ir.txt"
"$bench" --list | while IFS="$(printf '\t')" read -r idx fns text; do
    toggles=""
    for fn in $(echo "$fns" | tr ',' ' '); do toggles="$toggles --toggle-collect=$fn"; done
    cg="$out/callgrind.$idx.out"
    # shellcheck disable=SC2086
    LD_BIND_NOW=1 valgrind --tool=callgrind --callgrind-out-file="$cg" $toggles \
        "$bench" --count "$count" --config "$idx" > "$out/callgrind.$idx.log" 2>&1 ||
        { echo "callgrind failed for '$text' (see $out/callgrind.$idx.log)" >&2; exit 1; }
    total=$(sed -n 's/^totals: *\([0-9]*\).*/\1/p' "$cg")
    [ -n "$total" ] || total=$(sed -n 's/^summary: *\([0-9]*\).*/\1/p' "$cg")
    awk -v i="$idx" -v t="$total" -v n="$count" 'BEGIN { printf "%d %.2f\n", i, t / n }' >> "$out/ir.txt"
done
"$bench" --time "$samples" --ir "$out/ir.txt" --json "$out/bench.json"
echo "wrote $out/bench.json"
