"""`make demo`: replay a bundled capture through every registered filter family.

For each entry of captures/golden/settings.txt (every family at its
defaults, then symmetric/asymmetric/predictive variants; a family of
``qf-replay --list-filters`` missing there runs at its defaults), device 1
(the moving one) of the capture is replayed with build/qf-replay and
compared with the simulator's ground truth (``PREFIX.truth.csv`` beside the
capture):

* **RMS error**: root mean square of the rotation angle between output and
  truth (degrees), over the samples whose status is ``ok`` (warm-up, resets
  and rejected samples excluded).
* **lag**: the shift s (samples) minimising the RMS angle between output[i]
  and truth[i − s] over a fixed set of samples, refined to sub-sample by a
  parabola through the mean squares at the minimum and its two neighbours;
  also in ms using the capture's mean sample interval.
* **rms slow**: the same over the ``ok`` samples on plateaus, where the truth
  turns slower than 0.1 rad/s for 15 samples either side (where the thesis
  wants a stable signal, §4.1).
* **max dev. golden**: the largest angle (degrees) between the output and
  the golden result ``captures/golden/<capture stem>__<family>.csv`` (CSV
  t,qw,qx,qy,qz,... from the float64 reference, written by qf-golden for
  the family's default settings; it may hold a subset of the rows, matched
  by time), or ``n/a`` when there is no such file or its times do not match.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import subprocess
import sys
from pathlib import Path

import numpy as np

from . import capture as qc


def run_replay(replay: Path, capture: Path, args=()):
    """Runs qf-replay; returns (t_ns, q (N,4), statuses)."""
    res = subprocess.run([str(replay), *args, str(capture)], capture_output=True, text=True)
    if res.returncode != 0:
        raise RuntimeError(f"qf-replay {' '.join(args)}: {res.stderr.strip()}")
    return parse_replay_output(res.stdout)


def parse_replay_output(text: str):
    lines = text.splitlines()
    header = lines[0].split(",")
    if header[:6] != ["t", "qw", "qx", "qy", "qz", "status"]:
        raise ValueError(f"unexpected qf-replay header {lines[0]!r}")
    rows = [ln.split(",") for ln in lines[1:]]
    t_ns = np.array([qc.parse_seconds(r[0]) for r in rows], dtype=np.int64)
    q = np.array([[float(v) for v in r[1:5]] for r in rows]).reshape(-1, 4)
    status = [r[5] for r in rows]
    return t_ns, q, status


def angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation angle between quaternion rows (q ~ -q), degrees."""
    na = np.linalg.norm(a, axis=-1)
    nb = np.linalg.norm(b, axis=-1)
    d = np.abs(np.sum(a * b, axis=-1)) / (na * nb)
    return np.degrees(2.0 * np.arccos(np.clip(d, 0.0, 1.0)))


def rms_deg(out_q, truth_q, mask) -> float:
    return float(np.sqrt(np.mean(angle_deg(out_q[mask], truth_q[mask]) ** 2)))


def lag_samples(out_q, truth_q, mask, shifts=range(-3, 13)) -> float:
    """argmin over integer s of RMS(angle(out[i], truth[i-s])), refined by the
    vertex of the parabola through the mean squares at the minimum and its
    neighbours (a lag s0 over noise of variance v gives MS(s) = v + c (s - s0)^2
    for small shifts: a parabola, where the RMS is not)."""
    shifts = list(shifts)
    n = len(out_q)
    idx = np.arange(max(shifts), n + min(shifts))
    idx = idx[mask[idx]]
    errs = np.array([rms_deg(out_q[idx], truth_q[idx - s], slice(None)) ** 2 for s in shifts])
    k = int(np.argmin(errs))
    lag = float(shifts[k])
    if 0 < k < len(errs) - 1:
        denom = errs[k - 1] - 2 * errs[k] + errs[k + 1]
        if denom > 0:
            lag += 0.5 * (errs[k - 1] - errs[k + 1]) / denom
    return lag


def golden_deviation(golden_dir: Path, stem: str, family: str, t_ns, q):
    """Largest angle (deg) to the golden rows; the golden file may hold a
    subset of the rows (matched by their exact times). None if unusable."""
    path = golden_dir / f"{stem}__{family}.csv"
    if not path.is_file():
        return None
    try:
        gold = qc.read(path, "csv")
    except qc.CaptureError:
        return None
    idx = np.searchsorted(t_ns, gold.t_ns)
    if len(gold) == 0 or np.any(idx >= len(t_ns)) or not np.array_equal(t_ns[idx], gold.t_ns):
        return None
    return float(np.max(angle_deg(q[idx], gold.q[:, 0])))


def read_settings(path: Path):
    """(name, settings text) pairs of a golden settings file; [] if absent."""
    if not path.exists():
        return []
    entries = []
    for line in path.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, _, text = line.partition(" ")
            entries.append((name, text.strip()))
    return entries


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="qf-demo", description=__doc__.splitlines()[0])
    ap.add_argument("capture", type=Path)
    ap.add_argument("--build", type=Path, default=Path("build"))
    ap.add_argument("--device", type=int, default=1)
    ap.add_argument("--golden", type=Path, default=None,
                    help="golden directory (default: golden/ beside the capture)")
    args = ap.parse_args(argv)
    replay = args.build / "qf-replay"
    stem = args.capture.name.rsplit(".", 1)[0]
    truth_path = args.capture.with_name(stem + ".truth.csv")
    golden_dir = args.golden or args.capture.parent / "golden"
    truth = qc.read(truth_path, "csv")
    families = subprocess.run([str(replay), "--list-filters"], capture_output=True, text=True,
                              check=True).stdout.split()
    mean_dt_ms = float(np.mean(np.diff(truth.t_ns))) * 1e-6
    print(f"capture {args.capture} device {args.device}: {len(truth)} samples, "
          f"mean interval {mean_dt_ms:.1f} ms; truth {truth_path}")
    r = truth.q[:, 0]
    speed = np.radians(angle_deg(r[1:], r[:-1])) / (np.diff(truth.t_ns) * 1e-9)  # rad/s
    speed = np.r_[speed[0], speed]
    # plateau: slower than 0.1 rad/s for 15 samples (~0.5 s) either side, so
    # the settling after a turn does not count as "held still"
    pad = np.pad(speed, 15, mode="edge")
    slow = np.max([pad[k:k + len(speed)] for k in range(31)], axis=0) < 0.1
    entries = read_settings(golden_dir / "settings.txt")
    names = {name for name, _ in entries}
    entries += [(fam, fam) for fam in families if fam not in names]
    width = max(16, max(len(name) for name, _ in entries))
    print(f"{'filter':<{width}} {'rms err (deg)':>13} {'rms slow (deg)':>14} {'lag (samples)':>13} "
          f"{'lag (ms)':>9} {'max dev. golden (deg)':>22}")
    for fam, settings in entries:
        with tempfile.NamedTemporaryFile("w", suffix=".cfg", delete=False) as cfg:
            cfg.write(settings + "\n")
        try:
            t_ns, q, status = run_replay(replay, args.capture, ["--config", cfg.name,
                                                                "--device", str(args.device)])
        finally:
            os.unlink(cfg.name)
        if not np.array_equal(t_ns, truth.t_ns):
            raise RuntimeError(f"{fam}: output rows do not match the truth file")
        ok = np.array([s == "ok" for s in status])
        err = rms_deg(q, truth.q[:, 0], ok)
        err_slow = rms_deg(q, truth.q[:, 0], ok & slow)
        lag = lag_samples(q, truth.q[:, 0], ok)
        dev = golden_deviation(golden_dir, stem, fam, t_ns, q)
        dev_s = "n/a" if dev is None else f"{dev:.2e}"
        if abs(lag) < 0.005:
            lag = 0.0  # print 0.00, not -0.00
        print(f"{fam:<{width}} {err:>13.3f} {err_slow:>14.3f} {lag:>13.2f} {lag * mean_dt_ms:>9.1f} "
              f"{dev_s:>22}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
