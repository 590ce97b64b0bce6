#!/bin/sh
# SPDX-License-Identifier: MIT
# make check-registry: the registry (include/qfilter/families.def, float;
# include/qfilter/fx_families.def, fixed point) against what C cannot
# generate from it: each family's files and its one #include line in the
# chain header (chain.h, fx_chain.h). Fails naming what is missing or extra;
# prints the families it checked. Run from the repository root.
set -eu
fail=0
say() { echo "check-registry: $*" >&2; fail=1; }
float=$(sed -n 's/^QF_FAMILY(\([a-z0-9_]*\), *[A-Z0-9_]*)$/\1/p' include/qfilter/families.def)
fixed=$(sed -n 's/^QF_FX_FAMILY(\([a-z0-9_]*\), *[A-Z0-9_]*, *[a-z0-9_.]*)$/\1/p' include/qfilter/fx_families.def)
[ -n "$float" ] || say "no QF_FAMILY line in families.def"
[ -n "$fixed" ] || say "no QF_FX_FAMILY line in fx_families.def"
# check KIND PREFIX NAMES CHAIN REGISTRY ALLOWED: each family's header and
# source and its include in CHAIN; CHAIN includes no other PREFIX header but
# those of ALLOWED
check() {
    for f in $3; do
        for file in "include/qfilter/$2$f.h" "src/$2$f.c"; do
            [ -f "$file" ] || say "$1 $f: $file missing"
        done
        grep -q "^#include \"qfilter/$2$f.h\"" "$4" || say "$1 $f: no #include \"qfilter/$2$f.h\" in $4"
    done
    for inc in $(sed -n "s/^#include \"qfilter\/$2\([a-z0-9_]*\)\.h\"\$/\1/p" "$4"); do
        case " $(echo $3) $6 " in
        *" $inc "*) ;;
        *) say "$4 includes qfilter/$2$inc.h, which is no family of $5" ;;
        esac
    done
}
check family "" "$float" include/qfilter/chain.h families.def "version predict"
# the fixed-point families: a float family each, in families.def's order
order=""
for f in $float; do
    case " $(echo $fixed) " in *" $f "*) order="$order $f" ;; esac
done
[ "$(echo $order)" = "$(echo $fixed)" ] ||
    say "fx_families.def lists ($(echo $fixed)), not the families.def subsequence ($(echo $order)) in its order"
check "fixed-point family" fx_ "$fixed" include/qfilter/fx_chain.h fx_families.def predict
[ "$fail" = 0 ] || exit 1
echo "check-registry: float $(echo $float | wc -w) families ($(echo $float)), fixed point $(echo $fixed | wc -w) ($(echo $fixed)): files and includes match"
