# SPDX-License-Identifier: MIT
"""qf-check: the C library against the float64 reference.

    qf-check                      golden mode: every bundled capture
                                  (captures/*.pss) through the C chain (the
                                  binding, and build/qf-replay when it
                                  exists), compared with captures/golden/
    qf-check --datasets [DIR]     the reference computed on the fly over
                                  every CSV of DIR (default /work/shared/
                                  datasets), compared with the C chain

Per filter (settings line of captures/golden/settings.txt) it reports the
largest angular deviation in degrees (q ~ -q), the number of samples whose
status differs and the largest position difference. It fails (exit 1) if
any deviation exceeds 0.001 deg, any status differs, a position differs by
more than 1e-4, or a golden file is missing or stale. Families that the C
build does not register yet are reported as skipped (exit 1 with --strict).
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from qfilter import golden as gd
from qfilter import reference as ref

MAX_DEG = 1e-3
MAX_POS = 1e-4


def _default_datasets() -> Path:
    """$QFILTER_DATASETS, else ../shared/datasets from the repository root
    (also from a worktree one level further down, /work/wt/<name>)."""
    if os.environ.get("QFILTER_DATASETS"):
        return Path(os.environ["QFILTER_DATASETS"])
    for base in (gd.ROOT.parent, gd.ROOT.parent.parent):
        if (base / "shared" / "datasets").is_dir():
            return base / "shared" / "datasets"
    return gd.ROOT.parent / "shared" / "datasets"


DATASETS = _default_datasets()
REPLAY = gd.ROOT / "build" / "qf-replay"


@dataclass
class Result:
    name: str  # settings name
    engine: str  # "binding" or "qf-replay"
    source: str  # capture / dataset file
    samples: int = 0
    max_deg: float = 0.0
    status_mismatches: int = 0
    max_pos: float = 0.0
    skipped: str = ""  # reason, when not compared
    error: str = ""
    where: list = field(default_factory=list)  # first mismatching rows

    @property
    def failed(self) -> bool:
        return bool(self.error) or (
            not self.skipped
            and (self.max_deg > MAX_DEG or self.status_mismatches > 0 or self.max_pos > MAX_POS)
        )


def _binding():
    from qfilter import binding as qb

    return qb


def family_registered(settings: str) -> bool:
    qb = _binding()
    try:
        qb.Chain(settings.split()[0])
        return True
    except qb.QfError:
        return False


_REPLAY_FAMILIES = {}


def replay_registered(binary, settings: str) -> bool:
    """The family is in `qf-replay --list-filters` (the tool may be built
    from another tree than the binding's library)."""
    key = str(binary)
    if key not in _REPLAY_FAMILIES:
        out = subprocess.run([key, "--list-filters"], capture_output=True, text=True, timeout=30)
        _REPLAY_FAMILIES[key] = set(out.stdout.split()) if out.returncode == 0 else set()
    return settings.split()[0] in _REPLAY_FAMILIES[key]


def run_binding(settings, t_ns, q, p):
    return _binding().Chain(settings).run(t_ns, q, p)


def run_replay(binary, settings, capture_path, device=0):
    """build/qf-replay --config SETTINGS --device N CAPTURE, parsed."""
    with tempfile.NamedTemporaryFile("w", suffix=".txt", delete=False) as f:
        f.write(settings + "\n")
        cfg = f.name
    try:
        out = subprocess.run([str(binary), "--config", cfg, "--device", str(device), str(capture_path)],
                             capture_output=True, text=True, timeout=120)
    finally:
        os.unlink(cfg)
    if out.returncode != 0:
        raise RuntimeError(f"qf-replay failed ({out.returncode}): {out.stderr.strip()}")
    with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
        f.write(out.stdout)
        path = f.name
    try:
        o = gd.read_output(path)
    finally:
        os.unlink(path)
    return o.status, o.q, o.p, o.t_ns


def match_rows(full_t, kept_t):
    """Indices of the kept rows (in input order) among all rows."""
    idx = np.empty(len(kept_t), dtype=np.int64)
    j = 0
    for k, t in enumerate(kept_t):
        while j < len(full_t) and full_t[j] != t:
            j += 1
        if j == len(full_t):
            raise ValueError(f"golden row t={gd.format_time(t)} not found in the capture")
        idx[k] = j
        j += 1
    return idx


def compare(res: Result, st_a, q_a, p_a, st_b, q_b, p_b) -> Result:
    res.samples = len(st_a)
    dev = ref.angle_deg(q_a, q_b) if len(st_a) else np.zeros(0)
    res.max_deg = float(np.max(dev)) if len(dev) else 0.0
    bad = st_a != st_b
    res.status_mismatches = int(np.sum(bad))
    if p_a is not None and p_b is not None and len(st_a):
        res.max_pos = float(np.max(np.abs(p_a - p_b)))
    worst = list(np.flatnonzero(bad)[:5])
    if len(dev) and res.max_deg > MAX_DEG:
        worst.append(int(np.argmax(dev)))
    res.where = [(int(i), int(st_a[i]), int(st_b[i]), float(dev[i])) for i in worst]
    return res


def check_golden(captures_dir=gd.CAPTURES, golden_dir=None, settings_file=None, replay=None):
    golden_dir = Path(golden_dir) if golden_dir else Path(captures_dir) / "golden"
    settings = gd.read_settings(settings_file or golden_dir / "settings.txt")
    captures = sorted(Path(captures_dir).glob("*.pss"))
    results = []
    for cap_path in captures:
        cap = gd.read_capture(cap_path)
        for name, text in settings:
            path = gd.golden_path(golden_dir, cap.name, name)
            engines = ["binding"] + (["qf-replay"] if replay else [])
            for engine in engines:
                res = Result(name, engine, cap.name)
                results.append(res)
                if not path.exists():
                    res.error = f"missing {path.name}: run `make golden`"
                    continue
                gold = gd.read_output(path)
                if gold.comment != gd.comment_line(cap, text)[1:].strip():
                    res.error = (f"stale {path.name} (made from another capture, device or settings): "
                                 "run `make golden`")
                    continue
                registered = family_registered(text) if engine == "binding" else replay_registered(replay, text)
                if not registered:
                    res.skipped = f"family {text.split()[0]!r} not registered in this C build ({engine})"
                    continue
                try:
                    if engine == "binding":
                        st, q, p = run_binding(text, cap.t_ns, cap.q, cap.p)
                        t_full = cap.t_ns
                    else:
                        st, q, p, t_full = run_replay(replay, text, cap_path, cap.device)
                    idx = match_rows(t_full, gold.t_ns)
                except (ValueError, RuntimeError) as e:
                    res.error = str(e)
                    continue
                compare(res, gold.status, gold.q, gold.p, st[idx], q[idx],
                        None if p is None or gold.p is None else p[idx])
    return results


def dataset_files(directory=DATASETS):
    return sorted(Path(directory).rglob("*.csv"))


def window(cap: gd.Capture, max_rows: Optional[int]) -> gd.Capture:
    """At most max_rows contiguous rows from the middle of the recording."""
    n = len(cap.t_ns)
    if not max_rows or n <= max_rows:
        return cap
    a = (n - max_rows) // 2
    sl = slice(a, a + max_rows)
    return gd.Capture(cap.name, cap.t_ns[sl], cap.q[sl], None if cap.p is None else cap.p[sl], cap.device)


def check_datasets(directory=DATASETS, settings_file=gd.SETTINGS, max_rows=None, files=None):
    settings = gd.read_settings(settings_file)
    registered = {text.split()[0]: family_registered(text) for _, text in settings}
    results = []
    for path in files if files is not None else dataset_files(directory):
        cap = window(gd.read_capture(path), max_rows)
        if len(cap.t_ns) == 0:
            raise ValueError(f"{path}: no records")
        for name, text in settings:
            res = Result(name, "binding", f"{Path(path).parent.name}/{Path(path).name}")
            results.append(res)
            if not registered[text.split()[0]]:
                res.skipped = f"family {text.split()[0]!r} not registered in this C build"
                continue
            st_r, q_r, p_r = ref.run(text, cap.t_ns, cap.q, cap.p)
            st_c, q_c, p_c = run_binding(text, cap.t_ns, cap.q, cap.p)
            has_p = cap.p is not None
            compare(res, st_r, q_r, p_r if has_p else None, st_c, q_c, p_c if has_p else None)
    return results


def summarise(results, out=sys.stdout) -> bool:
    """Per filter and engine: the maxima over all sources. True if all passed."""
    by = {}
    for r in results:
        by.setdefault((r.name, r.engine), []).append(r)
    print(f"{'filter':<18} {'engine':<9} {'n':>3} {'max dev deg':>12} {'worst source':<58} "
          f"{'status diff':>11} {'max |dp|':>9}", file=out)
    ok = True
    for (name, engine), rs in by.items():
        compared = [r for r in rs if not r.skipped and not r.error]
        errors = [r for r in rs if r.error]
        if not compared and not errors:
            print(f"{name:<18} {engine:<9} skipped: {rs[0].skipped}", file=out)
            continue
        worst = max(compared, key=lambda r: r.max_deg) if compared else None
        mism = sum(r.status_mismatches for r in compared)
        mpos = max((r.max_pos for r in compared), default=0.0)
        flag = "" if not any(r.failed for r in rs) else "  FAIL"
        ok &= not flag
        if worst is not None:
            print(f"{name:<18} {engine:<9} {len(compared):>3} {worst.max_deg:>12.3g} {worst.source:<58} "
                  f"{mism:>11d} {mpos:>9.2g}{flag}", file=out)
        for r in rs:
            if r.error:
                print(f"    {name} {engine} {r.source}: ERROR {r.error}", file=out)
            elif r.failed:
                print(f"    {name} {engine} {r.source}: first bad rows (row, golden/ref status, C status, deg) "
                      f"{r.where}", file=out)
    return ok


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="qf-check", description=__doc__.split("\n\n")[0])
    ap.add_argument("--datasets", nargs="?", const=str(DATASETS), default=None, metavar="DIR",
                    help="compare with the reference on the fly over every CSV of DIR")
    ap.add_argument("--max-rows", type=int, default=None,
                    help="datasets: at most this many contiguous rows per file (from the middle)")
    ap.add_argument("--captures", default=str(gd.CAPTURES))
    ap.add_argument("--golden", default=None, help="golden directory (default CAPTURES/golden)")
    ap.add_argument("--settings", default=None, help="settings list (default GOLDEN/settings.txt)")
    ap.add_argument("--replay", default=None,
                    help="qf-replay binary (default build/qf-replay if it exists; 'none' to skip)")
    ap.add_argument("--strict", action="store_true", help="fail on skipped (unregistered) families")
    a = ap.parse_args(argv)
    if a.max_rows is not None and a.max_rows < 1:
        ap.error("--max-rows must be >= 1")
    try:
        return _run(a)
    except (ValueError, OSError) as e:  # CaptureError is a ValueError
        print(f"qf-check: {e}", file=sys.stderr)
        return 1


def _run(a) -> int:
    golden_dir = Path(a.golden) if a.golden else Path(a.captures) / "golden"
    settings_file = a.settings or golden_dir / "settings.txt"
    if a.datasets:
        if not dataset_files(a.datasets):
            print(f"qf-check: no *.csv dataset in {a.datasets}", file=sys.stderr)
            return 1
        results = check_datasets(a.datasets, settings_file, a.max_rows)
    else:
        replay = a.replay if a.replay not in (None, "none") else None
        if a.replay is None and REPLAY.exists():
            replay = REPLAY
        if not list(Path(a.captures).glob("*.pss")):
            print(f"qf-check: no *.pss capture in {a.captures}", file=sys.stderr)
            return 1
        results = check_golden(a.captures, golden_dir, settings_file, replay)
    ok = summarise(results)
    if a.strict and any(r.skipped for r in results):
        ok = False
        print("qf-check: some families are not registered (--strict)")
    print("qf-check: " + ("PASS" if ok else "FAIL") + f" (limits {MAX_DEG} deg, no status difference, |dp| <= {MAX_POS})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
