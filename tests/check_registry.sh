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
# the float families: files, and exactly their includes in chain.h
for f in $float; do
    for file in "include/qfilter/$f.h" "src/$f.c"; do
        [ -f "$file" ] || say "family $f: $file missing"
    done
    grep -q "^#include \"qfilter/$f.h\"" include/qfilter/chain.h ||
        say "family $f: no #include \"qfilter/$f.h\" in include/qfilter/chain.h"
done
for inc in $(sed -n 's/^#include "qfilter\/\([a-z0-9_]*\)\.h"$/\1/p' include/qfilter/chain.h); do
    case " $(echo $float) version predict " in
    *" $inc "*) ;;
    *) say "include/qfilter/chain.h includes qfilter/$inc.h, which is no family of families.def" ;;
    esac
done
# the fixed-point families: a float family each, in families.def's order
order=""
for f in $float; do
    case " $(echo $fixed) " in *" $f "*) order="$order $f" ;; esac
done
[ "$(echo $order)" = "$(echo $fixed)" ] ||
    say "fx_families.def lists ($(echo $fixed)), not the families.def subsequence ($(echo $order)) in its order"
for f in $fixed; do
    for file in "include/qfilter/fx_$f.h" "src/fx_$f.c"; do
        [ -f "$file" ] || say "fixed-point family $f: $file missing"
    done
    grep -q "^#include \"qfilter/fx_$f.h\"" include/qfilter/fx_chain.h ||
        say "fixed-point family $f: no #include \"qfilter/fx_$f.h\" in include/qfilter/fx_chain.h"
done
for inc in $(sed -n 's/^#include "qfilter\/fx_\([a-z0-9_]*\)\.h"$/\1/p' include/qfilter/fx_chain.h); do
    case " $(echo $fixed) predict " in
    *" $inc "*) ;;
    *) say "include/qfilter/fx_chain.h includes qfilter/fx_$inc.h, which is no family of fx_families.def" ;;
    esac
done
[ "$fail" = 0 ] || exit 1
echo "check-registry: float $(echo $float | wc -w) families ($(echo $float)), fixed point $(echo $fixed | wc -w) ($(echo $fixed)): files and includes match"
