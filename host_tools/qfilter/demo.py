# SPDX-License-Identifier: MIT
"""`make demo`: which filter, and what does it buy me? — on a capture that looks like a
head tracker, with ground truth.

``qf-demo`` (no capture argument; what ``make demo`` runs):

1. simulates the capture with ``qf-synth --preset head`` into ``build/demo/``:
   **synthetic** head motion (turns and sway of a VR user, held still about a third
   of the time; calibrated against the OptiTrack head recording of
   ../shared/datasets), 60 Hz, 0.5° RMS white tracker noise, a few occlusions;
   device 0 is an object lying still beside it (the rest capture qf-tune needs);
   the truth is the simulator's clean motion (``synth_head.truth.csv``);
2. sweeps every filter family over a small grid (``demo_grid``; the C library
   through the binding) and runs ``qf-tune`` (rest = device 0, motion = device 1,
   look-ahead 0; it never sees the truth) — the two side by side on 2 processes;
3. prints one short table, the unfiltered stream first and then the best setting of
   each family at lag ≤ 0 and qf-tune's recommendation, sorted by the error to the
   truth, with the settings that produced them, then one sentence of verdict;
4. checks every row against the independent float64 reference
   (``qfilter.reference``, the producer of the golden files) on the same capture,
   and the C library against the golden files of the bundled capture
   (``captures/golden/synth_default__*.csv``) as before; a deviation above 0.001°
   fails the demo;
5. draws one picture (``build/demo/demo.png``): truth, raw, smoothed and the verdict's
   filter over a second of fast motion and a second at rest.

Columns (angles in degrees, over the samples whose status is ``ok``):

* **error**: RMS rotation angle between output and truth (the sort key);
* **at rest**: the same over the samples where the head is held still (the truth
  file's ``rest`` column): the jitter a user sees while holding still;
* **in motion**: the same over the other samples;
* **lag**: the shift s minimising the RMS angle between output[i] and truth[i − s]
  (parabola-refined, ``lag_samples``), in ms at the capture's mean interval;
  negative = ahead. "lag ≤ 0" keeps the settings with lag ≤ 0.

``qf-demo --all`` also prints every setting of the sweep. ``qf-demo CAPTURE``
(``make demo-all`` runs it on captures/synth_default.pss) prints the former full
table: every entry of captures/golden/settings.txt (a family of ``qf-replay
--list-filters`` missing there at its defaults) replayed with build/qf-replay on
device 1 and compared with ``PREFIX.truth.csv`` beside the capture:

* **RMS error**: root mean square of the rotation angle between output and
  truth (degrees), over the samples whose status is ``ok`` (warm-up, resets
  and rejected samples excluded).
* **lag**: as above, in samples and ms.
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
import itertools
import math
import multiprocessing as mp
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np

from . import capture as qc
from . import metrics as qm
from . import quat as Q
from .metrics import rms_deg

ROOT = Path(__file__).resolve().parents[2]
GOLDEN_TOLERANCE_DEG = 1e-3  # make check's bound (C float32 vs the float64 reference)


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


# the lag over shifts of -3..12 samples: the demo's captures lag at most ~10
DEMO_LAG_SHIFTS = range(-3, 13)


def lag_samples(out_q, truth_q, mask, shifts=DEMO_LAG_SHIFTS) -> float:
    """§5.1.2's lag (qfilter.metrics.lag_samples) over the demo's shifts."""
    return qm.lag_samples(out_q, truth_q, mask, shifts)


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
    return float(np.max(Q.angle_deg(q[idx], gold.q[:, 0])))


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


def _say(msg: str) -> None:
    print(f"qf-demo: {msg}", file=sys.stderr, flush=True)


# ---- the short demo: metrics ---------------------------------------------------------
def read_truth(path: Path):
    """(truth Capture, rest mask or None): the ``rest`` column of a qf-synth head
    truth file (1 = held still), None when the file has none."""
    truth = qc.read(path, "csv")
    lines = [ln for ln in path.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    cols = lines[0].split(",")
    rest = None
    if "rest" in cols:
        k = cols.index("rest")
        rest = np.array([ln.split(",")[k].strip() == "1" for ln in lines[1:]])
        if len(rest) != len(truth):
            raise ValueError(f"{path}: rest column has {len(rest)} rows, not {len(truth)}")
    return truth, rest


def plateau_mask(t_ns, truth_q, slow_rad_s: float = 0.1, half: int = 15):
    """Samples where the truth turns slower than slow_rad_s for `half` samples either side."""
    speed = np.radians(Q.angle_deg(truth_q[1:], truth_q[:-1])) / (np.diff(t_ns) * 1e-9)
    speed = np.r_[speed[0], speed]
    pad = np.pad(speed, half, mode="edge")
    return np.max([pad[k:k + len(speed)] for k in range(2 * half + 1)], axis=0) < slow_rad_s


def row_metrics(status, q_out, truth_q, rest, dt_ms: float) -> dict:
    """error / at rest / in motion (deg RMS to the truth over ok samples) and lag."""
    ok = np.asarray(status) == 0
    lag = lag_samples(q_out, truth_q, ok)
    if abs(lag) < 0.005:
        lag = 0.0
    return {"error_deg": rms_deg(q_out, truth_q, ok),
            "rest_deg": rms_deg(q_out, truth_q, ok & rest),
            "motion_deg": rms_deg(q_out, truth_q, ok & ~rest),
            "lag_samples": lag, "lag_ms": lag * dt_ms}


# ---- the short demo: candidates -------------------------------------------------------
FAMILY_LABEL = {
    "none": "unfiltered",
    "spfir": "Lee–Shin FIR",
    "epfir": "Euclidean FIR (components)",
    "des": "predictive DES (LaViola)",
    "kalman": "Kalman filter",
    "oneeuro": "1€ filter",
    "adaptive": "speed-adaptive FIR",
}


def label(settings: str) -> str:
    """A name a reader knows for a settings text."""
    fam = settings.split()[0]
    name = FAMILY_LABEL.get(fam, fam)
    if fam == "adaptive" and " knots=" in settings:
        name += ", fitted weights"
    if fam == "kalman":
        name += " (constant acceleration)" if "model=ca" in settings else ""
        if "tau=" in settings and " tau=0 " not in settings + " ":
            name += " + model prediction"
    if " predict=" in settings:
        name += " + predictor"
    return name


def short_settings(settings: str) -> str:
    """Weight lists elided (qf-tune's fitted weights are 60 numbers)."""
    return " ".join(p.split("=")[0] + "=…" if p.startswith("weights") else p
                    for p in settings.split())


def _g(v) -> str:
    return f"{v:.6g}"


def demo_grid() -> List[str]:
    """Settings of every family: smoothing × prediction, enough to reach lag ≤ 0."""
    out = ["none"]
    for fam, ker, s, n in itertools.product(("spfir", "epfir"),
                                            ("binomial=2", "binomial=4", "asymmetric=4"),
                                            (1, 1.5, 2, 3), (3, 5, 10)):
        out.append(f"{fam} {ker} predict={_g(s)} trace={n} trace_weights=uniform")
    for a, tau in itertools.product((0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8), (0, 0.5, 1, 2)):
        out.append(f"des alpha={_g(a)} tau={_g(tau)} interp=slerp")
    for pr, me, tau in itertools.product((1e-4, 1e-3, 1e-2), (0.01, 0.03, 0.1, 0.3),
                                         (0, 0.5, 1, 1.5)):
        out.append(f"kalman model=cv process={_g(pr)} measure={_g(me)} tau={_g(tau)}")
    for pr, me, tau in itertools.product((1e-4, 1e-3), (0.01, 0.1), (0, 1)):
        out.append(f"kalman model=ca process={_g(pr)} measure={_g(me)} tau={_g(tau)}")
    for c, b, s in itertools.product((0.3, 1, 3), (3, 30, 100), (0, 0.5, 1, 1.5)):
        out.append(f"oneeuro min_cutoff={_g(c)} beta={_g(b)}"
                   + (f" predict={_g(s)} trace=5 trace_weights=uniform" if s else ""))
    for so, lo, hi, ahead in itertools.product((6, 9, 12, 16), (0.3, 1.0), (2.0, 5.0), (0, 0.5)):
        out.append(f"adaptive slow_ramp={so} fast_ramp=2 speed_lo={_g(lo)} speed_hi={_g(hi)} "
                   f"speed_window=3 ahead={_g(ahead)}")
    return out


# workers (fork): the capture, the truth and the masks, set before the pool starts
_DATA: Dict[str, object] = {}


def _sweep_job(settings: str):
    from . import binding as qb

    d = _DATA
    st, q, _ = qb.Chain(settings).run(d["t_ns"], d["q"])
    return settings, row_metrics(st, q, d["truth"], d["rest"], d["dt_ms"])


TUNE_PARTS = (("adaptive",), ("kalman",), ("oneeuro",))  # qf-tune's families, one task each


def _tune_job(part: int):
    """qf-tune's estimates for the families TUNE_PARTS[part] (each candidate's estimate
    is independent of the others, so the parts together are qf-tune's full list)."""
    from . import streams as qst
    from . import tuning as qt

    rest, motion = qst.load_stream(_DATA["capture"] + ":0"), qst.load_stream(_DATA["capture"] + ":1")
    done, total = _DATA["tune_done"], _DATA["tune_total"]

    def progress(k, n, what):
        total[part] = n
        done[part] = k

    return qt.tune(rest, motion, 0, families=TUNE_PARTS[part], progress=progress)


def best_rows(results: Dict[str, dict], tuned: str) -> List[dict]:
    """Unfiltered first, then the best of each family at lag ≤ 0 and qf-tune's pick,
    sorted by the error to the truth (qf-tune's pick kept whatever its lag)."""
    best: Dict[str, dict] = {}
    for s, m in results.items():
        fam = s.split()[0]
        if fam == "none" or m["lag_samples"] > 0:
            continue
        if fam not in best or m["error_deg"] < best[fam]["error_deg"]:
            best[fam] = dict(m, settings=s, name=label(s), how="best at lag ≤ 0")
    rows = list(best.values())
    same = [r for r in rows if r["settings"] == tuned]
    if same:  # one row, both reasons
        same[0]["how"] = "qf-tune's pick, best at lag ≤ 0"
    else:
        rows.append(dict(results[tuned], settings=tuned, name=label(tuned), how="qf-tune's pick"))
    rows.sort(key=lambda r: r["error_deg"])
    return [dict(results["none"], settings="none", name="unfiltered", how="")] + rows


def print_table(rows: List[dict], out=sys.stdout) -> None:
    base = rows[0]["error_deg"]
    w = max(len(r["name"]) for r in rows)
    h = max(len(r["how"]) for r in rows)
    print(f"{'':>2}  {'filter':<{w}}  {'chosen as':<{h}}  {'error':>6}  {'vs raw':>6}  "
          f"{'at rest':>7}  {'in motion':>9}  {'lag':>6}  {'C vs float64':>12}", file=out)
    print(f"{'':>2}  {'':<{w}}  {'':<{h}}  {'(deg)':>6}  {'':>6}  {'(deg)':>7}  {'(deg)':>9}  "
          f"{'(ms)':>6}  {'ref. (deg)':>12}", file=out)
    for k, r in enumerate(rows):
        gain = "" if k == 0 else f"{100 * (r['error_deg'] / base - 1):+.0f} %"
        dev = r.get("ref_dev_deg")
        print(f"{k:>2}  {r['name']:<{w}}  {r['how']:<{h}}  {r['error_deg']:>6.3f}  {gain:>6}  "
              f"{r['rest_deg']:>7.3f}  {r['motion_deg']:>9.3f}  {r['lag_ms']:>6.1f}  "
              f"{'n/a' if dev is None else f'{dev:.1e}':>12}", file=out)
    print("\nsettings that produced them (qf-replay --config / qf_config_parse text):", file=out)
    for k, r in enumerate(rows):
        print(f"{k:>2}  {short_settings(r['settings'])}", file=out)


def _pct(a: float, b: float) -> float:
    return 100.0 * (1.0 - a / b)


def verdict(rows: List[dict], tuned_path: Optional[str] = None) -> str:
    """One sentence: the filter of row 1 and what it buys over row 0 (unfiltered)."""
    raw, win = rows[0], rows[1]
    if win["error_deg"] >= raw["error_deg"]:
        return ("Verdict: no filter beats the unfiltered stream on this capture "
                f"({raw['error_deg']:.3f}° RMS to the truth): do not filter.")
    motion = _pct(win["motion_deg"], raw["motion_deg"])
    motion_s = (f"{motion:.0f} % in motion" if motion >= 0
                else f"{-motion:.0f} % more error in motion")
    lag = win["lag_ms"]
    lag_s = ("no lag" if abs(lag) < 0.05 else f"{lag:.1f} ms of lag" if lag > 0
             else f"{-lag:.1f} ms ahead")
    where = (f"{win['how']}, {tuned_path}" if win["how"].startswith("qf-tune") and tuned_path
             else f"{win['how']}, settings of row 1")
    alt = ""
    if (len(rows) > 2 and win["lag_samples"] > 0 >= rows[2]["lag_samples"]
            and rows[2]["error_deg"] <= 1.02 * win["error_deg"]):
        alt = (f" (or, {100 * (rows[2]['error_deg'] / win['error_deg'] - 1):.1f} % behind it "
               f"and without its lag, the {rows[2]['name']} of row 2)")
    return (f"Verdict: use the {win['name']} ({where}): it cuts the error to the truth by "
            f"{_pct(win['error_deg'], raw['error_deg']):.0f} % ({raw['error_deg']:.3f}° → "
            f"{win['error_deg']:.3f}° RMS; {_pct(win['rest_deg'], raw['rest_deg']):.0f} % at "
            f"rest, {motion_s}) with {lag_s}{alt}.")


def reference_deviation(settings: str, t_ns, q) -> float:
    """Largest angle (deg) between the C chain (binding) and the float64 reference."""
    from . import binding as qb
    from . import reference as ref

    q32 = q.astype(np.float32).astype(np.float64)
    st_c, q_c, _ = qb.Chain(settings).run(t_ns, q)
    st_r, q_r, _ = ref.run(settings, t_ns, q32)
    if not np.array_equal(st_c, st_r):
        return float("inf")
    ok = st_c == 0
    return float(np.max(Q.angle_deg(q_c[ok], q_r[ok])))


def golden_check(replay: Path, capture: Path) -> Tuple[int, float]:
    """qf-replay vs the golden files of a bundled capture: (settings checked, max deg)."""
    stem = capture.name.rsplit(".", 1)[0]
    golden_dir = capture.parent / "golden"
    worst, count = 0.0, 0
    for name, text in read_settings(golden_dir / "settings.txt"):
        t_ns, q, _ = run_replay_text(replay, capture, text)
        dev = golden_deviation(golden_dir, stem, name, t_ns, q)
        if dev is None:
            raise RuntimeError(f"{golden_dir}/{stem}__{name}.csv missing or stale")
        worst = max(worst, dev)
        count += 1
    return count, worst


def run_replay_text(replay: Path, capture: Path, settings: str, device: int = 1):
    with tempfile.NamedTemporaryFile("w", suffix=".cfg", delete=False) as cfg:
        cfg.write(settings + "\n")
    try:
        return run_replay(replay, capture, ["--config", cfg.name, "--device", str(device)])
    finally:
        os.unlink(cfg.name)


def picture(path: Path, t_ns, raw_q, truth_q, rest, ok, lines: List[Tuple[str, np.ndarray]],
            title_text: str = ""):
    """Angle about the main axis of motion over 1 s of the fastest motion and 1 s at rest."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rot = Q.to_rotation

    dt = float(np.mean(np.diff(t_ns))) * 1e-9
    n = int(round(1.0 / dt))
    speed = np.r_[0, Q.angle_deg(truth_q[1:], truth_q[:-1])] / dt
    good = np.array([np.all(ok[i:i + n]) for i in range(len(t_ns) - n)])
    # the fastest sample a third into the window: the turn's approach, peak and settling
    peak = np.where(np.r_[good, np.zeros(n, bool)][np.maximum(np.arange(len(speed)) - n // 3, 0)]
                    & ~rest, speed, -1)
    fast_i = max(int(np.argmax(peak)) - n // 3, 0)
    still = good & np.array([np.all(rest[i:i + n]) for i in range(len(good))])
    cand = np.flatnonzero(still)
    rest_i = int(cand[len(cand) // 2]) if len(cand) else 0
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.8))
    for ax, i0, title in ((axes[0], fast_i, "1 s of the fastest head turn"),
                          (axes[1], rest_i, "1 s with the head held still")):
        sl = slice(i0, i0 + n)
        r0 = rot(truth_q[i0:i0 + 1])
        tv = (r0.inv() * rot(truth_q[sl])).as_rotvec()
        rv = (r0.inv() * rot(raw_q[sl])).as_rotvec()
        ref = tv if np.ptp(np.linalg.norm(tv, axis=1)) > 1e-3 else rv - rv.mean(axis=0)
        axis = np.linalg.svd(ref - ref.mean(axis=0), full_matrices=False)[2][0]
        tt = (t_ns[sl] - t_ns[i0]) * 1e-6
        ax.plot(tt, np.degrees(rv @ axis), ".", color="0.55", ms=5, label="raw (tracker)")
        ax.plot(tt, np.degrees(tv @ axis), "k-", lw=2.2, label="truth")
        for k, (name, q) in enumerate(lines):
            v = (r0.inv() * rot(q[sl])).as_rotvec()
            ax.plot(tt, np.degrees(v @ axis), "-", lw=1.5, color=f"C{k}", label=name)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("time in the window (ms)")
        ax.set_ylabel("angle about the main axis of motion (deg)")
        ax.grid(alpha=0.3)
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="lower center", ncol=2, fontsize=8, frameon=False)
    fig.suptitle(title_text, fontsize=10)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.savefig(path, dpi=90)
    plt.close(fig)


def run_demo(args) -> int:
    from . import synth

    t_start = time.time()
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    if args.capture_file:
        capture = args.capture_file
        described = f"{capture} (truth: {capture.with_suffix('').name}.truth.csv beside it)"
    else:
        cfg = synth.PRESETS["head"]
        _say(f"[1/5] simulating the capture: qf-synth --preset head --out {out}/synth_head")
        capture, _ = synth.write(cfg, out / "synth_head")
        described = (f"{capture}: SYNTHETIC (qf-synth --preset head, seed {cfg.seed}): "
                     f"head-like motion of a VR user (turns + sway, held still about a third "
                     f"of the time; speeds calibrated against a real OptiTrack head "
                     f"recording), {1000 / cfg.interval_mean_ms:.0f} Hz, {cfg.noise_deg:g}° RMS "
                     f"white tracker noise, {cfg.dropouts} short occlusions; device 0 lies "
                     f"still beside it; the truth is the simulator's clean motion")
    stem = capture.name.rsplit(".", 1)[0]
    truth, rest = read_truth(capture.with_name(stem + ".truth.csv"))
    cap = qc.read(capture)
    if not np.array_equal(cap.t_ns, truth.t_ns):
        raise RuntimeError(f"{capture}: sample times differ from its truth file")
    truth_q = truth.q[:, 0]
    if rest is None:
        rest = plateau_mask(truth.t_ns, truth_q)
    dt_ms = float(np.mean(np.diff(truth.t_ns))) * 1e-6
    _DATA.update(t_ns=cap.t_ns, q=cap.q[:, 1], truth=truth_q, rest=rest, dt_ms=dt_ms,
                 capture=str(capture))
    grid = demo_grid()
    ctx = mp.get_context("fork")
    _DATA["tune_done"] = ctx.Array("i", len(TUNE_PARTS))
    _DATA["tune_total"] = ctx.Array("i", len(TUNE_PARTS))
    from tqdm import tqdm

    from . import streams as qst
    from . import tuning as qt

    results: Dict[str, dict] = {}
    with ctx.Pool(max(1, args.workers)) as pool:
        _say(f"[2/5] qf-tune --rest {capture}:0 --motion {capture}:1 --lookahead 0 "
             f"(it never sees the truth), in the background")
        # the largest qf-tune part first, then the sweep, then the other parts: the sweep
        # starts at once on the second worker (tasks are taken in submission order)
        parts = [pool.apply_async(_tune_job, (0,))]
        _say(f"[3/5] sweeping {len(grid)} settings of {len(FAMILY_LABEL) - 1} families on "
             f"device 1 (the C library through the binding)")
        sweep = pool.imap_unordered(_sweep_job, grid, chunksize=4)
        parts += [pool.apply_async(_tune_job, (k,)) for k in range(1, len(TUNE_PARTS))]
        for s, m in tqdm(sweep, total=len(grid), desc="sweep", unit="run", file=sys.stderr,
                         disable=args.quiet):
            results[s] = m
        _say("[4/5] waiting for qf-tune's candidates (one run each, two at look-ahead 0)")
        bar = tqdm(desc="qf-tune", unit="cand", file=sys.stderr, disable=args.quiet)
        while not all(p.ready() for p in parts):
            total = sum(_DATA["tune_total"][:])
            bar.total = total or None
            bar.update(sum(_DATA["tune_done"][:]) - bar.n)
            parts[0].wait(0.5)
        bar.total = sum(_DATA["tune_total"][:])
        bar.update(bar.total - bar.n)
        bar.close()
        estimates = sorted((e for p in parts for e in p.get()), key=lambda e: e.rms_deg)
    rest_stream = qst.load_stream(f"{capture}:0")
    noise_deg = math.degrees(math.sqrt(qt.noise_variance(rest_stream)))
    tuned_path = str(qt.write_outputs(estimates, out / "tuned", 0, noise_deg)["settings"])
    tuned, tuned_est = estimates[0].settings, estimates[0].rms_deg
    if tuned not in results:
        results[tuned] = _sweep_job(tuned)[1]
    _say("[5/5] checking every row against the float64 reference and the C library "
         "against the golden files; drawing the picture")
    rows = best_rows(results, tuned)
    worst = 0.0
    for r in rows:
        r["ref_dev_deg"] = reference_deviation(r["settings"], cap.t_ns, cap.q[:, 1])
        worst = max(worst, r["ref_dev_deg"])
    golden_n, golden_dev = golden_check(args.build / "qf-replay",
                                        ROOT / "captures" / "synth_default.pss")
    # the picture: a smoothing-only FIR (lags), and the verdict's filter
    from . import binding as qb

    smooth = "spfir binomial=4"
    st_smooth, q_smooth, _ = qb.Chain(smooth).run(cap.t_ns, cap.q[:, 1])
    st_win, q_win, _ = qb.Chain(rows[1]["settings"]).run(cap.t_ns, cap.q[:, 1])
    lag_smooth = row_metrics(st_smooth, q_smooth, truth_q, rest, dt_ms)
    png = out / "demo.png"
    picture(png, cap.t_ns, qc_hold(cap.q[:, 1]), truth_q, rest, st_win == 0,
            [(f"smoothed only: {label(smooth)}, binomial 4 (lag {lag_smooth['lag_ms']:.0f} ms)",
              q_smooth), (f"row 1: {rows[1]['name']} ({rows[1]['how']})", q_win)],
            f"qf-demo on {capture.name}: truth, raw tracker samples and two filters")

    print(f"capture {described}.")
    print(f"{len(truth)} samples, mean interval {dt_ms:.1f} ms; {100 * rest.mean():.0f} % held "
          f"still; qf-tune measured the noise as {noise_deg:.3f}° RMS from device 0 and "
          f"estimated its pick's error as {tuned_est:.3f}° (without truth).\n")
    print_table(rows)
    print(f"\n{verdict(rows, tuned_path)}")
    print(f"\nerror = RMS angle to the truth; at rest / in motion = the same while the head is "
          f"held still / moving; lag > 0 = behind; 'best at lag ≤ 0' = lowest error among the "
          f"{len(grid)} swept settings of that family whose lag is ≤ 0 (qf-demo --all lists them "
          f"all). C vs float64 ref. = largest angle between the C library's output and "
          f"qfilter.reference's on this capture; golden files "
          f"(captures/golden/synth_default__*.csv, {golden_n} settings) vs build/qf-replay: "
          f"{golden_dev:.2e}°.")
    print(f"picture: {png}")
    print(f"qf-tune's settings: {tuned_path}")
    if args.all:
        print(f"\nall {len(results)} settings, sorted by error:")
        w = max(len(s) for s in results)
        print(f"{'settings':<{w}}  {'error':>7}  {'at rest':>7}  {'in motion':>9}  {'lag ms':>7}")
        for s, m in sorted(results.items(), key=lambda kv: kv[1]["error_deg"]):
            print(f"{s:<{w}}  {m['error_deg']:>7.3f}  {m['rest_deg']:>7.3f}  "
                  f"{m['motion_deg']:>9.3f}  {m['lag_ms']:>7.1f}")
    _say(f"done in {time.time() - t_start:.0f} s")
    if worst > GOLDEN_TOLERANCE_DEG or golden_dev > GOLDEN_TOLERANCE_DEG:
        print(f"qf-demo: the C library deviates from the float64 reference by "
              f"{max(worst, golden_dev):.2e}° (> {GOLDEN_TOLERANCE_DEG}°)", file=sys.stderr)
        return 1
    return 0


def qc_hold(q: np.ndarray) -> np.ndarray:
    """Raw samples for plotting: dropouts held, signs continuous."""
    from . import streams as qst

    return qst.hold_valid(q)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="qf-demo", description=__doc__.splitlines()[0])
    ap.add_argument("capture", type=Path, nargs="?", default=None,
                    help="the former full table: every golden setting on this bundled capture")
    ap.add_argument("--build", type=Path, default=Path("build"))
    ap.add_argument("--device", type=int, default=1)
    ap.add_argument("--golden", type=Path, default=None,
                    help="golden directory (default: golden/ beside the capture)")
    ap.add_argument("--out", type=Path, default=None,
                    help="where the demo writes its capture, picture and qf-tune's settings "
                         "(default BUILD/demo)")
    ap.add_argument("--capture-file", type=Path, default=None,
                    help="run the short demo on this capture (2 devices: 0 still, 1 moving; "
                         "PREFIX.truth.csv beside it) instead of simulating one")
    ap.add_argument("--all", action="store_true", help="also print every swept setting")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--quiet", action="store_true", help="no progress bars")
    args = ap.parse_args(argv)
    if args.capture is None:
        args.out = args.out or args.build / "demo"
        return run_demo(args)
    return golden_table(args)


def golden_table(args) -> int:
    """The former `make demo`: every golden setting on one capture, with the golden
    deviation of each."""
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
    slow = plateau_mask(truth.t_ns, truth.q[:, 0])
    entries = read_settings(golden_dir / "settings.txt")
    names = {name for name, _ in entries}
    entries += [(fam, fam) for fam in families if fam not in names]
    width = max(16, max(len(name) for name, _ in entries))
    print(f"{'filter':<{width}} {'rms err (deg)':>13} {'rms slow (deg)':>14} {'lag (samples)':>13} "
          f"{'lag (ms)':>9} {'max dev. golden (deg)':>22}")
    for fam, settings in entries:
        t_ns, q, status = run_replay_text(replay, args.capture, settings, args.device)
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
