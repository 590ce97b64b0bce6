#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Accuracy model of an all-16-bit fixed-point design (the M0+ floor of
docs/fixed-point.md): the float64 reference (qfilter.reference) with every
quaternion product, log and exp taking and returning values on 16-bit grids
(quaternion components 2^-15, half-angle vectors 2^-14, i.e. Q1.14 for
|v| <= pi/2) and, unless --full-input, the input quaternions on the 2^-15
grid too. Prints the largest angle to the exact reference per file and over
all (statuses compared too). Needs the venv (numpy):

    .venv/bin/python port/cortex-m/fx16_model.py ["spfir kernel=1,4,6,4,1 predict=2 trace=5"]
"""
import argparse
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host_tools"))
from qfilter import golden as gd  # noqa: E402
from qfilter import quat as Q  # noqa: E402
from qfilter import reference as ref  # noqa: E402

Q_ULP, V_ULP = 2.0**-15, 2.0**-14
EXACT = {k: getattr(ref, k) for k in ("qmul", "qlog", "qexp")}


def on_grid(x, ulp):
    return np.round(np.asarray(x, dtype=np.float64) / ulp) * ulp


def use_16_bit(enable):
    if enable:
        ref.qmul = lambda a, b: on_grid(EXACT["qmul"](on_grid(a, Q_ULP), on_grid(b, Q_ULP)), Q_ULP)
        ref.qlog = lambda q: on_grid(EXACT["qlog"](on_grid(q, Q_ULP)), V_ULP)
        ref.qexp = lambda v: on_grid(EXACT["qexp"](on_grid(v, V_ULP)), Q_ULP)
    else:
        for k, f in EXACT.items():
            setattr(ref, k, f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("settings", nargs="?", default="spfir kernel=1,4,6,4,1 predict=2 trace=5")
    ap.add_argument("--full-input", action="store_true", help="keep the input at full precision")
    a = ap.parse_args()
    shared = Path(os.environ.get("QF_SHARED", ROOT.parent / "shared"))
    files = sorted((shared / "datasets").rglob("*.csv")) + sorted((ROOT / "captures").glob("*.pss"))
    worst = 0.0
    for f in files:
        cap = gd.read_capture(f)
        use_16_bit(False)
        s0, q0, _ = ref.run(a.settings, cap.t_ns, cap.q, cap.p)
        use_16_bit(True)
        q_in = cap.q if a.full_input else on_grid(cap.q, Q_ULP)
        s1, q1, _ = ref.run(a.settings, cap.t_ns, q_in, cap.p)
        use_16_bit(False)
        ok = (s0 >= 0) & (s0 <= 3) & (s1 >= 0) & (s1 <= 3)  # accepted samples of both
        d = float(np.nanmax(Q.angle_deg(q0[ok], q1[ok]))) if ok.any() else 0.0
        worst = max(worst, d)
        print(f"{f.name:50s} {d:.2e} deg  status mismatches {int(np.sum(s0 != s1))}")
    print(f"worst {worst:.4f} deg")


if __name__ == "__main__":
    main()
