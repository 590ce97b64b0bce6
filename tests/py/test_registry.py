# SPDX-License-Identifier: MIT
"""tests/check_registry.sh (make check-registry): passes on the tree, and on
a copy of it fails, naming the cause, for each kind of drift it exists for."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def run(root: Path) -> subprocess.CompletedProcess:
    return subprocess.run(["sh", str(ROOT / "tests" / "check_registry.sh")], cwd=root,
                          capture_output=True, text=True, timeout=60)


@pytest.fixture
def tree(tmp_path):
    for d in ("include", "src"):
        shutil.copytree(ROOT / d, tmp_path / d)
    return tmp_path


def edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text, (path, old)
    path.write_text(text.replace(old, new, 1))


def test_registry_matches_the_tree():
    r = run(ROOT)
    assert r.returncode == 0, r.stderr
    assert "float 7 families" in r.stdout and "spfir" in r.stdout


CASES = [
    # a float family without its files
    ("include/qfilter/families.def", "QF_FAMILY(adaptive, ADAPTIVE)",
     "QF_FAMILY(adaptive, ADAPTIVE)\nQF_FAMILY(median, MEDIAN)", "family median: include/qfilter/median.h missing"),
    # a family header no longer included by the chain
    ("include/qfilter/chain.h", '#include "qfilter/kalman.h"\n', "",
     'family kalman: no #include "qfilter/kalman.h"'),
    # an include of something that is no family
    ("include/qfilter/chain.h", '#include "qfilter/predict.h"',
     '#include "qfilter/predict.h"\n#include "qfilter/quat.h"', "includes qfilter/quat.h, which is no family"),
    # a fixed-point family dropped from the registry but still included
    ("include/qfilter/fx_families.def", "QF_FX_FAMILY(none, NONE, )\n", "",
     "includes qfilter/fx_none.h, which is no family of fx_families.def"),
    # a fixed-point family out of families.def's order
    ("include/qfilter/fx_families.def", "QF_FX_FAMILY(none, NONE, )\nQF_FX_FAMILY(spfir, SPFIR, fir.)",
     "QF_FX_FAMILY(spfir, SPFIR, fir.)\nQF_FX_FAMILY(none, NONE, )", "not the families.def subsequence"),
    # a float family with its header but not its source
    ("src/oneeuro.c", "", "", "family oneeuro: src/oneeuro.c missing"),
]


@pytest.mark.parametrize("path,old,new,message", CASES)
def test_drift_is_named(tree, path, old, new, message):
    assert run(tree).returncode == 0  # the copy passes before the edit
    if old == new == "":
        (tree / path).unlink()
    else:
        edit(tree / path, old, new)
    r = run(tree)
    assert r.returncode == 1, r.stdout
    assert message in r.stderr, r.stderr
