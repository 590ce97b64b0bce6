# SPDX-License-Identifier: MIT
"""qf-golden: golden results of the float64 reference (qfilter.reference)
for every bundled capture and every settings line of the golden list.

    qf-golden [--captures captures] [--out captures/golden]
              [--settings captures/golden/settings.txt] [--budget-kb N]

For each capture captures/*.pss (its last device, golden_device()) and each line "NAME SETTINGS..."
of settings.txt it writes <out>/<capture>__<NAME>.csv in qf-replay's output
layout: header t,qw,qx,qy,qz,status (+px,py,pz when the capture has
positions), t in seconds with exactly 9 decimals, components with %.9g,
status as qf_status_str(). The first line is a '#' comment recording the
capture (name and content hash), the device and the settings text the file
was made with.

To keep captures/ under 1 MB, a golden file may keep only every k-th row
(k is the same for all files and chosen from --budget-kb), plus every row
whose status is not ok and the row before it (so resets, rejections and
repeated times are always checked). The rows kept are in input order;
qf-check runs the whole capture and compares at the kept rows.
"""
from __future__ import annotations

import argparse
import hashlib
import math
import sys
from dataclasses import dataclass
from decimal import ROUND_HALF_UP, Decimal
from pathlib import Path
from typing import Optional

import numpy as np

from qfilter import reference as ref

ROOT = Path(__file__).resolve().parents[2]
CAPTURES = ROOT / "captures"
GOLDEN = CAPTURES / "golden"
SETTINGS = GOLDEN / "settings.txt"
SIZE_LIMIT = 1_000_000  # bytes of captures/ in all

# the reference's names (golden files are made without the C library;
# tests/py/test_reference.py checks them against the binding's)
STATUS_NAMES = ref.STATUS_NAMES
STATUS_CODES = {v: k for k, v in STATUS_NAMES.items()}


# ---- settings list -----------------------------------------------------------
def read_settings(path=SETTINGS):
    """[(name, settings_text)] from lines "NAME SETTINGS..."; '#' comments."""
    out = []
    for line in Path(path).read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        name, _, text = line.partition(" ")
        if not text.strip():
            raise ValueError(f"{path}: line {line!r} has no settings")
        if "__" in name or "/" in name:
            raise ValueError(f"{path}: bad name {name!r}")
        out.append((name, text.strip()))
    names = [n for n, _ in out]
    if len(set(names)) != len(names):
        raise ValueError(f"{path}: duplicate names")
    return out


# ---- captures ---------------------------------------------------------------
def parse_seconds(s: str) -> int:
    """Decimal seconds to int64 ns exactly (half away from zero below 1 ns),
    like the C capture reader; never through a float."""
    d = Decimal(s.strip()) * 1_000_000_000
    if not d.is_finite():
        raise ValueError(f"time {s!r}")
    sign = -1 if d < 0 else 1
    return sign * int(abs(d).quantize(Decimal(1), rounding=ROUND_HALF_UP))


@dataclass
class Capture:
    name: str
    t_ns: np.ndarray
    q: np.ndarray  # (N, 4) float32 values as recorded (NaN dropouts)
    p: Optional[np.ndarray]  # (N, 3) or None
    device: int = 0
    digest: str = ""  # first 16 hex digits of the file's SHA-256


def golden_device(ndev: int) -> int:
    """The device a golden file follows: the last one of a multi-device
    capture (the bundled synthetic captures hold a still device 0 and the
    moving device 1, like the thesis's sessions)."""
    return max(ndev - 1, 0)


def read_capture(path, device: Optional[int] = None) -> Capture:
    """A PSS text capture (thesis table 4.2) or a CSV t,qw,qx,qy,qz[,px,py,pz]
    (t in seconds), read by qfilter.capture with the C reader's rules;
    values rounded to float32 as the C reader stores them. device None:
    golden_device()."""
    from qfilter import capture as qc

    path = Path(path)
    c = qc.read(path)
    dev = golden_device(c.ndev) if device is None else device
    if not 0 <= dev < c.ndev:
        raise ValueError(f"{path}: no device {dev} (has {c.ndev})")
    q = c.q[:, dev, :].astype(np.float32).astype(np.float64)
    p = None if c.p is None else c.p[:, dev, :].astype(np.float32).astype(np.float64)
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    return Capture(path.stem, np.asarray(c.t_ns, dtype=np.int64), q, p, dev, digest)


def write_pss(path, t_ns, q, p):
    """A one-device PSS capture at the thesis precision (t 0.1 ms, positions
    1 mm, quaternion 1e-6), for tests and synthetic captures."""
    with open(path, "w") as f:
        for ti, qi, pi in zip(t_ns, q, p):
            f.write(
                f"{ti / 1e9:.4f} : {pi[0]:.3f} {pi[1]:.3f} {pi[2]:.3f} "
                f"(({qi[0]:.6f}] {qi[1]:.6f} {qi[2]:.6f} {qi[3]:.6f})\n"
            )


# ---- output CSV (qf-replay's layout) ------------------------------------------
def format_time(t_ns: int) -> str:
    mag = abs(int(t_ns))
    return f"{'-' if t_ns < 0 else ''}{mag // 1_000_000_000}.{mag % 1_000_000_000:09d}"


def _g9(x: float) -> str:
    s = f"{x:.9g}"
    return "0" if s == "-0" else s


def format_rows(t_ns, status, q, p, keep=None):
    rows = []
    idx = range(len(t_ns)) if keep is None else np.flatnonzero(keep)
    for i in idx:
        cells = [format_time(t_ns[i])] + [_g9(v) for v in q[i]] + [STATUS_NAMES[int(status[i])]]
        if p is not None:
            cells += [_g9(v) for v in p[i]]
        rows.append(",".join(cells))
    return rows


def header(has_p: bool) -> str:
    return "t,qw,qx,qy,qz,status" + (",px,py,pz" if has_p else "")


@dataclass
class Output:
    t_ns: np.ndarray
    status: np.ndarray
    q: np.ndarray
    p: Optional[np.ndarray]
    comment: str = ""


def read_output(path) -> Output:
    """A golden file or qf-replay's output (status by name or code)."""
    comment = ""
    rows = []
    for ln in Path(path).read_text().splitlines():
        if ln.startswith("#"):
            comment += ln[1:].strip()
            continue
        if ln.startswith("t,"):
            head = ln.split(",")
            continue
        if ln.strip():
            rows.append(ln.split(","))
    col = {h: i for i, h in enumerate(head)}
    has_p = "px" in col
    t = np.array([parse_seconds(r[col["t"]]) for r in rows], dtype=np.int64)
    st = np.array(
        [STATUS_CODES[r[col["status"]]] if r[col["status"]] in STATUS_CODES else int(r[col["status"]]) for r in rows],
        dtype=np.int32,
    )
    q = np.array([[float(r[col[k]]) for k in ("qw", "qx", "qy", "qz")] for r in rows]).reshape(-1, 4)
    p = np.array([[float(r[col[k]]) for k in ("px", "py", "pz")] for r in rows]).reshape(-1, 3) if has_p else None
    return Output(t, st, q, p, comment)


def keep_mask(status, stride: int):
    """Every stride-th row, the last one, every row not ok and its predecessor."""
    n = len(status)
    keep = np.arange(n) % stride == 0
    special = status != ref.OK
    keep |= special
    keep[:-1] |= special[1:]
    if n:
        keep[-1] = True
    return keep


def comment_line(cap: Capture, settings: str) -> str:
    """Provenance of a golden file: capture (and its content hash), device,
    settings. qf-check calls a golden file stale when this differs."""
    return (f"# qf-golden reference: capture={cap.name} sha256={cap.digest} device={cap.device} "
            f"settings={settings}")


def golden_path(out_dir, capture: str, name: str) -> Path:
    return Path(out_dir) / f"{capture}__{name}.csv"


def make_golden(captures, settings, out_dir, budget_bytes):
    """Write every golden file; returns {path: bytes}."""
    from . import usable

    out_dir = usable.make_output_dir(out_dir)  # its own folder, never missing parents
    results = []
    for cap in captures:
        for name, text in settings:
            st, q, p = ref.run(text, cap.t_ns, cap.q, cap.p)
            results.append((cap, name, text, st, q, p if cap.p is not None else None))
    stride = 1
    while True:
        texts = {}
        for cap, name, text, st, q, p in results:
            rows = format_rows(cap.t_ns, st, q, p, keep_mask(st, stride))
            texts[golden_path(out_dir, cap.name, name)] = (
                "\n".join([comment_line(cap, text), header(p is not None)] + rows) + "\n"
            )
        total = sum(len(s) for s in texts.values())
        if total <= budget_bytes or stride > 10_000:
            break
        stride = max(stride + 1, math.ceil(stride * total / budget_bytes))
    for old in out_dir.glob("*__*.csv"):
        if old not in texts:
            old.unlink()
    for path, s in texts.items():
        path.write_text(s)
    return {path: len(s) for path, s in texts.items()}, stride


def find_captures(directory=CAPTURES):
    return [read_capture(path) for path in sorted(Path(directory).glob("*.pss"))]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="qf-golden", description=__doc__.split("\n\n")[0])
    ap.add_argument("--captures", default=str(CAPTURES), help="directory of *.pss captures")
    ap.add_argument("--out", default=None, help="output directory (default CAPTURES/golden)")
    ap.add_argument("--settings", default=None, help="settings list (default OUT/settings.txt)")
    ap.add_argument("--budget-kb", type=float, default=None,
                    help="size budget of the golden files (default: 1 MB minus the captures, minus 5%%)")
    a = ap.parse_args(argv)
    if a.budget_kb is not None and not 1 <= a.budget_kb <= 1e9:  # NaN fails too
        ap.error("--budget-kb must be 1..1e9")
    out = Path(a.out) if a.out else Path(a.captures) / "golden"
    from . import usable

    problem = usable.output_dir_problem(out)
    if problem:
        ap.error(f"--out: {problem}")
    try:
        settings = read_settings(a.settings or out / "settings.txt")
        captures = find_captures(a.captures)
        empty = [c.name for c in captures if len(c.t_ns) == 0]
        if empty:
            raise usable.Unusable(f"{a.captures}: no records in {', '.join(empty)}")
    except (ValueError, OSError) as e:  # CaptureError is a ValueError
        print(f"qf-golden: {e}", file=sys.stderr)
        return 1
    if not captures:
        print(f"qf-golden: no *.pss capture in {a.captures}", file=sys.stderr)
        return 1
    if a.budget_kb is not None:
        budget = int(a.budget_kb * 1000)
    else:
        cap_bytes = sum(f.stat().st_size for f in Path(a.captures).rglob("*") if f.is_file()
                        and not (f.parent == out and f.name.endswith(".csv") and "__" in f.name))
        budget = int(0.95 * SIZE_LIMIT) - cap_bytes
        if budget < 50_000:
            print(f"qf-golden: captures already take {cap_bytes} bytes; no room under 1 MB", file=sys.stderr)
            return 1
    sizes, stride = make_golden(captures, settings, out, budget)
    print(f"qf-golden: {len(sizes)} files, {sum(sizes.values())} bytes, row stride {stride} "
          f"(plus all non-ok rows), {len(captures)} captures x {len(settings)} settings -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
