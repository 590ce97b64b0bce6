# SPDX-License-Identifier: MIT
"""The adaptive filter's incremental form (form=incremental) against the direct
form, by their truth error (include/qfilter/adaptive.h; issue 18).

Per cell, each form gets the weights fitted for it (tuning.fit_knot_weights with
its own features) and both run in the C filter (binding) and are scored against
the truth on the second half:
* the head-motion cells of the docs/tuning.md table (4 conditions x h = 0, 1, 2)
  and the Quest rows, with qf-tune's truth-free fit (still capture + first half)
  and with the truth fit of the first half (speed lags 0 and 1);
* every motion file of ../shared/datasets, its recorded stream taken as the truth
  plus seeded white tangent noise of 0.3 deg, truth fit on the first half.
Run with -s to see the figures."""
import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

from qfilter import capture as qc
from qfilter import fir_design as qd
from qfilter import streams as qst
from qfilter import oracle as qo
from qfilter import report as qr
from qfilter import tuning

pytestmark = pytest.mark.skipif(not os.environ.get("QFILTER_LIB"), reason="needs the C binding")

SHARED = qr.ROOT.parent / "shared"
DATASETS = SHARED / "datasets"
LIMIT = 0.005  # the 0.5 %
CELLS = ["head30_0.3", "head30_1", "head60_0.3", "head60_1", "quest2", "quest_pro"]


def _score(settings, ev, truth, h, test_idx):
    st, out = tuning.run_chain(settings, ev.t_ns, ev.q)
    return qo.score(out, truth, h, test_idx, st == 0)


def _pair(ev, truth, h, test_idx, fit):
    """(direct error, incremental error) of the two forms, each with its own fit."""
    return tuple(_score(fit(form).settings(), ev, truth, h, test_idx)
                 for form in ("direct", "incremental"))


def _report(rows):
    for name, d, i in rows:
        print(f"{name:42s} direct {d:.5f}  incremental {i:.5f}  ratio {i / d:.5f}")


@pytest.mark.skipif(not (DATASETS / qr.HEAD_FILE).is_file(), reason="needs ../shared/datasets")
def test_forms_on_the_tuning_table_cells():
    conds = qr.conditions(SHARED, CELLS)
    rows = []
    for name, c in conds.items():
        ev, truth = c["eval"], c["truth"]
        n = len(ev.q)
        half = n // 2
        test_idx = np.arange(half, n)
        fit_idx = np.arange(qd.MAX_TAPS, half)
        noise3 = tuning.noise_variance(c["noises"][0])
        valid = np.all(np.isfinite(ev.q), axis=1)
        auto_idx = fit_idx[valid[fit_idx]]
        for h in (0, 1, 2):
            rows.append((f"{name} h={h} qf-tune fit",) + _pair(
                ev, truth, h, test_idx,
                lambda form: tuning.fit_knot_weights(ev.q[:half], h, auto_idx, noise3, form=form)))
            for lag in (0, 1):
                rows.append((f"{name} h={h} truth fit lag {lag}",) + _pair(
                    ev, truth, h, test_idx,
                    lambda form: tuning.fit_knot_weights(ev.q, h, fit_idx[fit_idx + h < half],
                                                       target=truth, speed_lag=lag, form=form)))
    _report(rows)
    assert len(rows) == 3 * 3 * len(conds) and len(conds) >= 4
    worst = max(abs(i / d - 1.0) for _, d, i in rows)
    print(f"worst |incremental/direct - 1| = {worst:.5f}")
    assert all(math.isfinite(d) and math.isfinite(i) for _, d, i in rows)
    assert worst <= LIMIT


def _dataset_files():
    """Every orientation stream but the still captures and the robot reference."""
    return sorted(f for f in DATASETS.rglob("*.csv")
                  if not re.search(r"_rest(_|\.)", f.name) and "robot_tcp" not in f.name)


@pytest.mark.skipif(not DATASETS.is_dir(), reason="needs ../shared/datasets")
def test_forms_on_every_dataset_file():
    rows = []
    files = _dataset_files()
    assert files
    for path in files:
        cap = qc.read(path)
        for dev in range(cap.q.shape[1]):
            q_rec = cap.q[:, dev]
            if not np.any(np.all(np.isfinite(q_rec), axis=1)):
                continue
            truth = qst.hold_valid(q_rec)
            rng = np.random.default_rng(18)
            meas = qr.noisy(truth, 0.3, rng)
            meas[~np.all(np.isfinite(q_rec), axis=1)] = np.nan  # the dropouts stay dropouts
            ev = qst.Stream(cap.t_ns, meas, path.name)
            n = len(meas)
            half = n // 2
            test_idx = np.arange(half, n)
            for h in (0, 1):
                fit_idx = np.arange(qd.MAX_TAPS, half - h)
                rows.append((f"{path.name[:34]}:{dev} h={h}",) + _pair(
                    ev, truth, h, test_idx,
                    lambda form: tuning.fit_knot_weights(meas, h, fit_idx, target=truth, form=form)))
    _report(rows)
    worst = max(abs(i / d - 1.0) for _, d, i in rows)
    print(f"worst |incremental/direct - 1| = {worst:.5f} over {len(rows)} streams")
    assert all(math.isfinite(d) and math.isfinite(i) for _, d, i in rows)
    assert worst <= LIMIT
