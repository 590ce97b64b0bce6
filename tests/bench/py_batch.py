# SPDX-License-Identifier: MIT
"""make bench: the Python batch call (binding.Chain.run -> qf_chain_run_f64, one C
call per capture, the numpy conversions included) against the C step
(build/bench/bench.json, written just before by tests/bench/run_bench.sh).

    python tests/bench/py_batch.py BENCH_JSON [--samples N]

Same motion as tests/bench/bench.c (hand-like, 120 Hz, 0.2 deg noise; not
the same noise draws: the step's cost does not depend on them). ns/sample is
the median of 5 runs; indicative on a shared machine, like the C column.
Prints, per filter, the C step, the Python batch, their ratio, and the
per-sample Python call (Chain.step) for scale.
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from qfilter import binding as qb

RUNS = 7


def motion(n: int):
    rng = np.random.default_rng(12345)
    t = np.arange(n) / 120.0
    r = np.stack([
        0.6 * np.sin(1.3 * t) + 0.25 * np.sin(4.1 * t + 0.5) + 0.05 * np.sin(14.3 * t),
        0.5 * np.sin(0.9 * t + 1.0) + 0.2 * np.sin(5.3 * t + 2.0) + 0.04 * np.sin(11.0 * t),
        0.4 * np.sin(1.7 * t + 2.0) + 0.15 * np.sin(3.1 * t + 0.3) + 0.03 * np.sin(9.7 * t),
    ], axis=1) + np.radians(0.2) * rng.standard_normal((n, 3))
    a = np.linalg.norm(r, axis=1)
    k = np.where(a > 1e-12, np.sin(0.5 * a) / np.maximum(a, 1e-300), 0.5)
    q = np.column_stack([np.cos(0.5 * a), k[:, None] * r])
    t_ns = (t * 1e9).astype(np.int64) + ((rng.random(n) - 0.5) * 1e6).astype(np.int64)
    return t_ns, q


def median_ns(fn, n: int) -> float:
    # one untimed call first: the first calls of a process page-fault the
    # fresh output arrays in (a few ns a sample) until the allocator reuses
    # memory, which a steady state (qf-tune's sweeps, a replay loop) does not pay
    fn()
    times = []
    for _ in range(RUNS):
        t0 = time.perf_counter_ns()
        fn()
        times.append((time.perf_counter_ns() - t0) / n)
    return float(np.median(times))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="py_batch.py")
    ap.add_argument("bench_json")
    ap.add_argument("--samples", type=int, default=200000)
    ap.add_argument("--step-samples", type=int, default=5000)
    args = ap.parse_args(argv)
    with open(args.bench_json) as f:
        rows = json.load(f)["filters"]
    t_ns, q = motion(args.samples)
    print(f"{'filter':<28} {'C ns/step':>10} {'py batch ns':>12} {'ratio':>6} "
          f"{'py step ns':>11}")
    worst = 0.0
    for row in rows:
        text = row["filter"]
        # the long adaptive configurations (qf-tune's shape) get a short label
        label = text if len(text) <= 28 else (
            "adaptive fitted, incremental" if "form=incremental" in text else "adaptive fitted shape")
        ch = qb.Chain(text)
        c_ns = float(row["ns_per_sample"])

        def batch():
            ch.reset()
            ch.run(t_ns, q)

        py_ns = median_ns(batch, args.samples)
        m = args.step_samples

        def steps():
            ch.reset()
            for i in range(m):
                ch.step(int(t_ns[i]), q[i])

        step_ns = median_ns(steps, m)
        worst = max(worst, py_ns / c_ns)
        print(f"{label:<28} {c_ns:>10.1f} {py_ns:>12.1f} {py_ns / c_ns:>6.2f} {step_ns:>11.0f}")
    print(f"(Python batch: binding.Chain.run over {args.samples} samples in one qf_chain_run_f64 "
          f"call, numpy conversions included, median of {RUNS}; worst ratio {worst:.2f}x "
          "the C step)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
