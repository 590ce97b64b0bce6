#!/bin/sh
# SPDX-License-Identifier: MIT
# make check-spdx: fail when a tracked source file has no SPDX line
# ("SPDX-License-Identifier: MIT") in its first 5 lines. Source files: C,
# headers, X-macro lists, Python, JavaScript, CSS, HTML, shell, make, CMake,
# linker scripts, templates (*.in), TOML, and any tracked file starting "#!".
# Data (captures, CSV, fuzz corpora, images) and prose (*.md, *.txt) are not
# source. Run from the repository root (git ls-files lists the tracked files).
set -eu
missing=0
checked=0
list=$(mktemp)
trap 'rm -f "$list"' EXIT
git ls-files > "$list"
while IFS= read -r f; do
    [ -f "$f" ] || continue
    case "$f" in
    tests/fuzz/corpus/*) continue ;;
    *.c | *.h | *.def | *.py | *.js | *.css | *.html | *.sh | *.mk | Makefile | */Makefile | \
        CMakeLists.txt | */CMakeLists.txt | *.cmake | *.ld | *.in | *.toml) ;;
    *) head -c 2 "$f" | grep -q '^#!' || continue ;;
    esac
    checked=$((checked + 1))
    if ! head -n 5 "$f" | grep -q 'SPDX-License-Identifier: MIT'; then
        echo "no SPDX line: $f"
        missing=$((missing + 1))
    fi
done < "$list"
if [ "$checked" -eq 0 ]; then
    echo "check-spdx: no source files found (not a git checkout?)" >&2
    exit 2
fi
if [ "$missing" -ne 0 ]; then
    echo "check-spdx: $missing of $checked source files lack an SPDX line" >&2
    exit 1
fi
echo "check-spdx: all $checked source files carry an SPDX line"
