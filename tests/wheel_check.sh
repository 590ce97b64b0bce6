#!/bin/sh
# SPDX-License-Identifier: MIT
# make test-wheel: build the qfilter-tracking wheel from this checkout
# (pyproject.toml + setup.py, the C compiled by the Makefile's rules), install
# it into a fresh venv in a temporary directory outside the tree, and run
# there, with no QFILTER_LIB and the working directory outside the tree:
# the binding tests (tests/py/test_wheel.py, test_binding_smoke.py,
# test_cli_syntax.py, copied without the checkout's conftest, which would
# put host_tools/ on the path) and two installed CLIs (qf-eval, qf-replay).
#   tests/wheel_check.sh PYTHON BUILD_DIR
set -eu
py=$1
build=$2
root=$(pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/qf-wheel.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
"$py" -m venv "$tmp/venv"
vpy="$tmp/venv/bin/python"
"$vpy" -m pip install -q --upgrade pip
"$vpy" -m pip wheel -q --no-deps -w "$tmp/dist" "$root"
ls "$tmp"/dist/qfilter_tracking-*-py3-none-*.whl
"$vpy" -m pip install -q "$tmp"/dist/qfilter_tracking-*.whl pytest
mkdir "$tmp/tests"
for t in test_wheel.py test_binding_smoke.py test_cli_syntax.py; do
    [ ! -f "tests/py/$t" ] || cp "tests/py/$t" "$tmp/tests/"
done
cd "$tmp"
# the package imported is the installed one, with its own library
env -u QFILTER_LIB "$vpy" -c 'import qfilter.binding as b, sys; print("qfilter from", b.__file__); print("library", b.lib._name)'
env -u QFILTER_LIB QF_WHEEL_TEST=1 QF_ROOT="$root" QF_BUILD="$build" \
    "$vpy" -m pytest -q -p no:cacheprovider tests
# two CLIs from the venv: qf-eval (through the binding) and qf-replay (bundled binary)
env -u QFILTER_LIB "$tmp/venv/bin/qf-eval" --json "$root/captures/synth_default.pss" \
    truth="$root/captures/synth_default.truth.csv" filter=spfir predict=2 > eval.json
"$vpy" -c 'import json, sys; r = json.load(open("eval.json")); print("qf-eval:", r); sys.exit(0 if 0 < r["truth_rms_deg"] < 5 else 1)'
env -u QFILTER_LIB "$tmp/venv/bin/qf-replay" --version
echo "wheel check passed"
