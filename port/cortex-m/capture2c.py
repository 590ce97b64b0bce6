#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Convert an input sequence for the profiling firmware into a C array.

    capture2c.py [--csv FILE] [--max-samples N] -o input.c

Without --csv a deterministic synthetic sequence is generated that reaches
every branch of the guard and the filters: warm-up, slow and fast rotations
through every sign combination of the quaternion (so every atan2 quadrant
inside the library), antipodal sign flips, tiny and zero rotations,
orientations near pi (w ~ 0), resets by jump (> 90 deg) and by gap
(> 250 ms), and every kind of rejected sample (lost, NaN, Inf, zero,
non-unit, repeated or backward time, NaN position).

--csv reads `t_ns,w,x,y,z[,px,py,pz[,flags]]` lines (a capture converted by
the host tools; '#' starts a comment), at most --max-samples of them (default
1000: the firmware holds 40 bytes of input and 2 bytes of host step tags per
filter row a sample, 70 bytes with 15 rows, so 1000 samples make the M0+ -O2
image about 180 of the micro:bit's 256 KiB of flash, and the M0+ QEMU run
takes about a second). All values are rounded to float32 here and written
as exact hexadecimal literals, so the host reference and the firmware see
bit-identical input. Runs in the project's venv (the Hamilton product is
qfilter.quat's, the one every tool uses).
"""
import argparse
import math
import struct
import sys

from qfilter import quat as Q

SAMPLE_POSITION = 0x1
SAMPLE_LOST = 0x2
DT_NS = 10_000_000  # 100 Hz
T0_NS = 1_000_000_000


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def c_float(x):
    x = f32(x)
    if math.isnan(x):
        return "NAN"
    if math.isinf(x):
        return "INFINITY" if x > 0 else "-INFINITY"
    return x.hex() + "f"


def axis_angle(axis, angle):
    n = math.sqrt(sum(a * a for a in axis))
    s = math.sin(angle / 2) / n
    return (math.cos(angle / 2), axis[0] * s, axis[1] * s, axis[2] * s)


def qmul(a, b):
    """a·b as a tuple of Python floats (float64 either way: the same bits)."""
    return tuple(float(c) for c in Q.mul(a, b))


class Lcg:
    """Deterministic noise independent of Python's random module."""

    def __init__(self, seed):
        self.state = seed

    def uniform(self):  # [-1, 1)
        self.state = (self.state * 6364136223846793005 + 1442695040888963407) % 2**64
        return (self.state >> 11) / 2**52 - 1.0


def synthetic():
    rng = Lcg(20261214)
    out = []  # (t_ns, q, p, flags)
    t = T0_NS

    def emit(q, p=None, flags=0, dt=DT_NS):
        nonlocal t
        t += dt
        if p is not None:
            flags |= SAMPLE_POSITION
        out.append((t, q, p if p is not None else (0.0, 0.0, 0.0), flags))

    def noisy(q, deg):
        d = axis_angle((rng.uniform(), rng.uniform(), rng.uniform() + 1e-3), math.radians(deg) * rng.uniform())
        return qmul(q, d)

    # 1. start (warm-up) at rest, then slow rotations about several axes
    #    through two full turns: w, x, y, z take every sign combination
    axes = [(1, 2, 3), (-1, 0.5, -2), (0, -1, 0.2), (-3, -1, 1)]
    q = (1.0, 0.0, 0.0, 0.0)
    for k in range(140):
        axis = axes[(k // 35) % len(axes)]
        q = noisy(qmul(q, axis_angle(axis, math.radians(5.5))), 0.3)
        p = (0.3 * math.sin(k * 0.1), 1.6 + 0.01 * rng.uniform(), -0.2 * math.cos(k * 0.07))
        sign = -1.0 if k % 7 == 3 else 1.0  # antipodal representative
        emit(tuple(sign * c for c in q), p if k >= 20 else None)
    # 2. positions stop arriving: samples repeat the last position
    for k in range(10):
        q = noisy(qmul(q, axis_angle((0, 0, 1), math.radians(-2))), 0.1)
        emit(q)
    # 3. tiny rotations and exact repeats (log of an identity: s == 0)
    for k in range(24):
        if k % 3 != 2:
            q = qmul(q, axis_angle((1, -1, 1), 1e-7 * (k + 1)))
        emit(q)
    # 4. near pi: orientation pi - 1e-4 about an axis (w ~ 5e-5) with noise
    #    so that w changes sign
    q_pi = axis_angle((0.2, -0.9, 0.4), math.pi - 1e-4)
    # reach it in steps below the jump threshold
    for k in range(1, 5):
        emit(axis_angle((0.2, -0.9, 0.4), (math.pi - 1e-4) * (0.7 + 0.075 * k)))
    for k in range(16):
        emit(noisy(q_pi, 0.02))
    # 5. fast rotation: 80 degrees per sample (below max_jump = 90)
    q = q_pi
    for k in range(12):
        q = qmul(q, axis_angle((1, 1, 0) if k % 2 else (0, 1, -1), math.radians(80)))
        emit(q, (0.1 * k, -0.05 * k, 0.02 * k * k))
    # 6. reset by jump: 120 degrees at once, then settle
    q = qmul(q, axis_angle((0, 0, 1), math.radians(120)))
    for k in range(12):
        q = noisy(qmul(q, axis_angle((1, 0, 0), math.radians(3))), 0.2)
        emit(q)
    # 7. reset by gap: 400 ms without data
    emit(q, dt=400_000_000)
    for k in range(10):
        q = noisy(qmul(q, axis_angle((0, 1, 0), math.radians(-4))), 0.2)
        emit(q, (1.0, 1.0 + 0.01 * k, 1.0))
    # 8. rejected samples between accepted ones
    nan, inf = float("nan"), float("inf")
    bad = [
        dict(q=q, flags=SAMPLE_LOST),
        dict(q=(nan, 0.0, 0.0, 0.0)),
        dict(q=(1.0, inf, 0.0, 0.0)),
        dict(q=(0.0, 0.0, 0.0, 0.0)),
        dict(q=tuple(1.2 * c for c in q)),
        dict(q=tuple(0.8 * c for c in q)),
        dict(q=q, dt=0),                    # repeated timestamp
        dict(q=q, dt=-3 * DT_NS),           # time went backwards
        dict(q=q, p=(nan, 0.0, 0.0)),       # position not finite
    ]
    for b in bad:
        q = noisy(qmul(q, axis_angle((1, 0, 1), math.radians(2))), 0.1)
        emit(q, (1.0, 1.1, 1.0))
        emit(b["q"], b.get("p"), b.get("flags", 0), b.get("dt", DT_NS))
        if b.get("dt", DT_NS) <= 0:
            t += DT_NS * 4  # the next accepted sample is later than all so far
    # near-unit input is accepted and renormalised
    for k in range(6):
        q = noisy(qmul(q, axis_angle((0, 1, 1), math.radians(3))), 0.1)
        emit(tuple((1.0 + 0.04 * (-1) ** k) * c for c in q))
    # 9. a last slow stretch so every filter leaves its warm-up again
    for k in range(40):
        q = noisy(qmul(q, axis_angle((-1, 2, -1), math.radians(1.5))), 0.2)
        emit(q, (0.5 + 0.01 * k, 1.2, -0.3))
    return out


def read_csv(path):
    out = []
    with open(path) as fh:
        for line in fh:
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            v = [x.strip() for x in line.split(",")]
            t = int(v[0])
            q = tuple(float(x) for x in v[1:5])
            p = tuple(float(x) for x in v[5:8]) if len(v) >= 8 else (0.0, 0.0, 0.0)
            flags = int(v[8], 0) if len(v) >= 9 else (SAMPLE_POSITION if len(v) >= 8 else 0)
            out.append((t, q, p, flags))
    return out


def to_c(samples, source):
    lines = [f"/* generated by port/cortex-m/capture2c.py from {source} */",
             '#include <math.h>', "", '#include "profile_data.h"', "",
             "const qf_sample qfp_input[] = {"]
    for t, q, p, flags in samples:
        qs = ", ".join(c_float(c) for c in q)
        ps = ", ".join(c_float(c) for c in p)
        lines.append(f"    {{INT64_C({t}), {{{qs}}}, {{{ps}}}, {flags}u}},")
    lines += ["};", f"const unsigned qfp_input_count = {len(samples)}u;", ""]
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--csv", help="t_ns,w,x,y,z[,px,py,pz[,flags]] lines")
    ap.add_argument("--max-samples", type=int, default=1000)
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()
    samples = (read_csv(a.csv) if a.csv else synthetic())[:a.max_samples]
    source = a.csv if a.csv else "the built-in synthetic sequence"
    with open(a.output, "w") as fh:
        fh.write(to_c(samples, source))
    print(f"capture2c: {len(samples)} samples -> {a.output}", file=sys.stderr)


if __name__ == "__main__":
    main()
