# SPDX-License-Identifier: MIT
"""`make report` / `qf-report`: design, sweep and rank every filter family on every
data condition, and write report/ (Markdown + CSV tables, JSON, PNG plots).

Data conditions (each: signal+noise capture(s), noise-only capture(s), the
capture evaluated, ground truth if there is one):

* ``synth``: the bundled captures/synth_default.pss (qf-synth, thesis-like
  tracker): device 1 moved (signal+noise), device 0 held still (noise only),
  truth from synth_default.truth.csv.
* ``broad``: BROAD optical rest segments (noise only) and motion segments
  (signal+noise), 285.7 Hz; the slow-rotation motion onset is evaluated. No
  ground truth (the optical stream is the measurement).
* ``quest2``, ``quest_pro``: Quest headset tracking against the UR5e robot reference
  (datasets README §2b alignment); noise only = the headset while the robot is still.
* ``head30_0.3``, ``head30_1``, ``head60_0.3``, ``head60_1``: the OptiTrack head
  trajectory (120 Hz, VR gameplay) slerp-resampled to 30 or 60 Hz, plus seeded
  white tangent-space noise of 0.3° or 1° RMS rotation angle (σ = RMS/√3 per
  axis, flat spectrum); the clean resampled motion is the ground truth. The
  noise-only capture is a still orientation with independent noise of the same
  kind at the same times.

Ranking: by ground-truth RMS error where there is ground truth, else by the
deviation from the ideal filter (overshoot, §5.1.3); "at lag ≤ 0" keeps the settings whose lag (§5.1.2) is ≤ 0 samples.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np

from . import capture as qc
from . import fir_design as qd
from . import quat as Q
from . import streams as qst
from . import sweep as qs
from .synth import noisy

ROOT = Path(__file__).resolve().parents[2]
SEED = 20240614
HEAD_FILE = "vr_head_trajectory/optitrack_head_vr_gameplay_example0.csv"
BROAD_SIGNAL = ["broad/broad_02_slow_rotation_B_motion_onset.csv",
                "broad/broad_12_slow_translation_C_motion.csv"]
BROAD_NOISE = ["broad/broad_02_slow_rotation_B_rest.csv",
               "broad/broad_06_fast_rotation_A_rest_dropouts.csv"]
FAMILY_ORDER = ["PFIR-sym", "PFIR-asym", "EPFIR-sym", "PDES", "KF-A", "KF+A", "PKF-A", "1€",
                "P1€", "none"]
METRICS = ["noise_reduction_pct", "lag_samples", "overshoot_deg", "truth_rms_deg"]
ORACLE_METRICS = ["heldout_truth_rms_deg", "vs_linear_oracle", "vs_adaptive_oracle"]

CREDITS = """\
## Data credits

* **BROAD** – Berlin Robust Orientation Estimation Assessment Dataset, D. Laidig, M. Caruso,
  A. Cereatti, T. Seel, *BROAD—A Benchmark for Robust Inertial Orientation Estimation*,
  Data 6(7):72, 2021, https://doi.org/10.3390/data6070072, https://github.com/dlaidig/broad,
  licensed CC BY 4.0. Data recorded by Kai Brands and converted by Daniel Laidig. Changes:
  excerpts cut, converted from HDF5/MAT to CSV, values rounded to 10 significant digits,
  position column dropped (by the dataset collection in ../shared/datasets); here only read.
* **VR head trajectory** – A. Banaszczyk, M. Łysakowski, M. R. Nowicki, P. Skrzypczyński,
  S. K. Tadeja, *How Accurate is the Positioning in VR? Using Motion Capture and Robotics to
  Compare Positioning Capabilities of Popular VR Headsets*, IEEE ISMAR-Adjunct 2024,
  pp. 79–86, doi:10.1109/ISMAR-Adjunct64951.2024.00027 (arXiv:2412.06116),
  https://github.com/AdamBanaszczyk/head_trajectory, MIT license, Copyright (c) 2025 Adam
  Banaszczyk. Used here: the OptiTrack head trajectory (example 0), resampled to 30/60 Hz with
  synthetic noise added, and the Quest 2 / Quest Pro headset streams with the UR5e robot
  reference of trajectory 1 (the files are read, not copied).
"""


# ---- data conditions ----------------------------------------------------------------
def _stream(cap: qc.Capture, dev: int, name: str) -> qst.Stream:
    return qst.Stream(cap.t_ns.copy(), cap.q[:, dev].copy(), name)


def resample(t_ns: np.ndarray, q: np.ndarray, rate_hz: float):
    """Slerp onto a uniform grid at rate_hz: (t_ns, q (M,4) w-first)."""
    from scipy.spatial.transform import Slerp

    t = (t_ns - t_ns[0]) * 1e-9
    rot = Q.to_rotation(qst.sign_continuous(qst.hold_valid(q)))
    period_ns = int(round(1e9 / rate_hz))
    tn = np.arange(0, int((t[-1]) * 1e9) + 1, period_ns, dtype=np.int64)
    out = Q.from_rotation(Slerp(t, rot)(tn * 1e-9))
    return t_ns[0] + tn, qst.sign_continuous(out)


def conditions(shared: Path, names: Optional[List[str]] = None) -> Dict[str, dict]:
    """name -> {signals, noises, eval (Stream), truth (N,4) or None, description}."""
    out: Dict[str, dict] = {}
    cap = qc.read(ROOT / "captures" / "synth_default.pss")
    truth = qc.read(ROOT / "captures" / "synth_default.truth.csv", "csv")
    sig = _stream(cap, 1, "synth_default.pss:1")
    out["synth"] = dict(signals=[sig], noises=[_stream(cap, 0, "synth_default.pss:0")],
                        eval=sig, truth=truth.q[:, 0],
                        description="bundled qf-synth capture (0.2° white noise, 25–40 Hz), "
                                    "device 1 moved, device 0 still, simulator truth")
    ds = shared / "datasets"
    if all((ds / f).is_file() for f in BROAD_SIGNAL + BROAD_NOISE):
        sigs = [_stream(qc.read(ds / f), 0, Path(f).name) for f in BROAD_SIGNAL]
        out["broad"] = dict(signals=sigs, noises=[_stream(qc.read(ds / f), 0, Path(f).name)
                                                  for f in BROAD_NOISE],
                            eval=sigs[0], truth=None,
                            description="BROAD optical, 285.7 Hz: rest = noise only, motion "
                                        "= signal+noise; evaluated on the slow-rotation onset; "
                                        "no ground truth")
    if (ds / HEAD_FILE).is_file():
        head = qc.read(ds / HEAD_FILE)
        for rate in (30, 60):
            t_ns, clean = resample(head.t_ns, head.q[:, 0], rate)
            for k, deg in enumerate((0.3, 1.0)):
                rng = np.random.default_rng(SEED + 10 * rate + k)
                meas = noisy(clean, deg, rng)
                still = noisy(np.tile(clean[0], (len(clean), 1)), deg, rng)
                name = f"head{rate}_{deg:g}"
                s = qst.Stream(t_ns, meas, f"{name} motion")
                out[name] = dict(signals=[s], noises=[qst.Stream(t_ns, still, f"{name} still")],
                                 eval=s, truth=clean,
                                 description=f"OptiTrack VR head motion resampled to {rate} Hz "
                                             f"+ seeded white tangent noise {deg:g}° RMS; clean "
                                             f"motion = truth")
    for dev, (still_s, rx) in QUEST.items():
        if (ds / QUEST_DIR / f"{dev}_traj1_headset_unity_raw.csv").is_file():
            out[dev] = quest_condition(ds / QUEST_DIR, dev, still_s, rx)
    if names:
        out = {k: v for k, v in out.items() if k in names}
    return out


QUEST_DIR = "vr_head_trajectory"
QUEST_END_S = 123.0  # the robot brakes hard at ~124-125 s (datasets README): cut before
# still window after the first headset sample (the robot starts at 6.3 s / 4.9 s) and the
# authors' hand-eye rotation tcp2unity (datasets README, section 2b)
QUEST = {
    "quest2": (6.0, [[-0.999505, -0.0153348, 0.0274682], [0.0277369, -0.0175974, 0.99946],
                     [-0.0148431, 0.999728, 0.018014]]),
    "quest_pro": (4.5, [[-0.999487, 0.0211027, 0.0240903], [0.0228977, -0.0550391, 0.998222],
                        [0.0223911, 0.998261, 0.0545277]]),
}


def quest_condition(folder: Path, dev: str, still_s: float, rx) -> dict:
    """The Quest headset stream in the robot TCP frame against the robot reference, by the
    alignment recipe of ../shared/datasets/README.md §2b: mirror Unity's X axis, rotation
    relative to the first headset sample, conjugated by the hand-eye rotation; the robot
    pose relative to its value at that time, slerped to the headset times."""
    from scipy.spatial.transform import Rotation, Slerp

    head = qc.read(folder / f"{dev}_traj1_headset_unity_raw.csv")
    robot = qc.read(folder / f"{dev}_traj1_robot_tcp.csv")
    t_ns = head.t_ns
    keep = (t_ns - t_ns[0]) * 1e-9 <= QUEST_END_S
    keep &= (t_ns >= robot.t_ns[0]) & (t_ns <= robot.t_ns[-1])
    t_ns = t_ns[keep]
    u = Q.to_rotation(head.q[keep, 0] * np.array([1, 1, -1, -1]))
    r = Rotation.from_matrix(np.array(rx))
    du = r * (u[0].inv() * u) * r.inv()
    b = Q.to_rotation(qst.sign_continuous(robot.q[:, 0]))
    bh = Slerp((robot.t_ns - robot.t_ns[0]) * 1e-9, b)((t_ns - robot.t_ns[0]) * 1e-9)
    db = bh[0].inv() * bh
    meas = qst.sign_continuous(Q.from_rotation(du))
    truth = qst.sign_continuous(Q.from_rotation(db))
    rel_s = (t_ns - t_ns[0]) * 1e-9
    still = rel_s < still_s
    moving = rel_s > still_s + 0.8
    ev = qst.Stream(t_ns, meas, f"{dev} headset")
    return dict(signals=[qst.Stream(t_ns[moving], meas[moving], f"{dev} moving")],
                noises=[qst.Stream(t_ns[still], meas[still], f"{dev} still")],
                eval=ev, truth=truth,
                description=f"Meta {'Quest 2' if dev == 'quest2' else 'Quest Pro'} headset "
                            f"tracking (~72 Hz, jittering Unity frame times) while a UR5e robot "
                            f"replays a head trajectory; the robot TCP pose (30 Hz, slerped) is "
                            f"the truth after the authors' frame alignment, so the truth error "
                            f"includes their hand-eye and clock residual (median 0.27° / 0.43°); "
                            f"noise only = the first {still_s:g} s (robot still), first "
                            f"{QUEST_END_S:g} s evaluated (before the robot brakes)")


# ---- tables -------------------------------------------------------------------------
def _key(row: dict, has_truth: bool):
    """Ground-truth error where there is one; else the deviation from the ideal
    non-causal filter (§5.1.3), the nearest thing to a truth the capture has
    (noise reduction alone saturates and favours heavy prediction)."""
    if has_truth:
        return row["truth_rms_deg"]
    return row["overshoot_deg"]


LAG_EPS = 0.005  # "lag <= 0" up to the printed precision (the identity measures 1e-16)


def best_per_family(rows: List[dict], has_truth: bool, max_lag: Optional[float] = 0.0):
    best = {}
    for r in rows:
        if max_lag is not None and not r["lag_samples"] <= max_lag + LAG_EPS:
            continue
        f = r["family"]
        if f not in best or _key(r, has_truth) < _key(best[f], has_truth):
            best[f] = r
    return [best[f] for f in FAMILY_ORDER if f in best]


def table_51(rows: List[dict]):
    """Table 5.1's three row groups for the predictive families: best noise reduction
    at a lag just below zero (−0.5 < lag ≤ 0); closest to 84 % with ≈1° overshoot;
    best noise reduction with heavy prediction (lag ≤ −1)."""
    out = []
    fams = ["PFIR-sym", "PFIR-asym", "PDES", "PKF-A", "P1€"]
    groups = [
        ("lag just below 0", lambda r: -0.5 < r["lag_samples"] <= 0,
         lambda r: -r["noise_reduction_pct"]),
        ("≈84 % and ≈1°", lambda r: r["lag_samples"] <= 0,
         lambda r: abs(r["noise_reduction_pct"] - 84) / 5 + abs(r["overshoot_deg"] - 1.0)),
        ("heavy prediction (lag ≤ −1)", lambda r: r["lag_samples"] <= -1,
         lambda r: -r["noise_reduction_pct"]),
    ]
    for gname, sel, key in groups:
        for f in fams:
            cand = [r for r in rows if r["family"] == f and sel(r)]
            out.append((gname, f, min(cand, key=key) if cand else None))
    return out


def _fmt_row(r: dict, has_truth: bool, cost: Dict[str, float]) -> List[str]:
    vals = [r["family"], f"{r['lag_samples']:.2f}", f"{r['noise_reduction_pct']:.1f}",
            f"{r['overshoot_deg']:.3f}"]
    vals.append(f"{r['truth_rms_deg']:.3f}" if has_truth else "–")
    vals.append(f"{cost[r['family']]:.0f}" if r["family"] in cost else "–")
    for k in ("vs_linear_oracle", "vs_adaptive_oracle"):
        vals.append(f"{r[k]:.3f}" if has_truth and r.get(k) is not None else "–")
    vals.append(f"`{r['settings']}`")
    return vals


# the oracle columns: held-out (second-half) truth RMS ÷ the linear / speed-adaptive
# least-squares bounds at look-ahead 0 (oracle.py; fitted on the first half)
HEAD = ["filter", "lag (samples)", "noise reduction (%)", "overshoot (deg)", "truth RMS (deg)",
        "cost (ns/sample)", "÷ linear oracle", "÷ adaptive oracle", "settings"]


def markdown(header, body) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(b) + " |" for b in body]
    return "\n".join(lines) + "\n"


def write_csv(path: Path, header, body) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows([[c.strip("`") for c in b] for b in body])


# ---- plots --------------------------------------------------------------------------
def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


# names a reader knows for the thesis's codes (the tables keep the codes, fig. 5.10)
FAMILY_NAMES = {
    "PFIR-sym": "Lee–Shin FIR + predictor",
    "PFIR-asym": "Lee–Shin FIR, asymmetric kernel + predictor",
    "EPFIR-sym": "Euclidean FIR + predictor",
    "PDES": "predictive double exponential smoothing",
    "KF-A": "Kalman, constant velocity",
    "KF+A": "Kalman, constant acceleration",
    "PKF-A": "Kalman + predictor",
    "1€": "1€ filter",
    "P1€": "1€ filter + predictor",
    "none": "unfiltered",
}
METRIC_NAMES = {"noise_reduction_pct": "noise reduction (%)",
                "lag_samples": "lag (samples; < 0 = ahead)",
                "overshoot_deg": "deviation from the ideal (deg)",
                "truth_rms_deg": "error to the truth (deg RMS)"}
CLIP_PCT = (5, 95)
LOG_RATIO = 10.0


def family_name(code: str) -> str:
    return f"{FAMILY_NAMES.get(code, code)} ({code})" if code in FAMILY_NAMES else code


def _caption(fig, text: str, width: int = 0) -> float:
    """A caption under the panels, broken into lines of about `width` characters
    (default: from the figure's width); returns the height it takes (figure fraction)."""
    import textwrap

    width = width or int(fig.get_figwidth() * 17)
    lines = textwrap.wrap(text, width)
    fig.text(0.01, 0.01, "\n".join(lines), fontsize=7, ha="left", va="bottom", color="0.25")
    return (0.1 + 0.125 * len(lines)) / fig.get_figheight()


def _colour_norm(fin: np.ndarray):
    """(norm, extend, how) for one heatmap panel: a log scale for positive values spanning
    more than a factor LOG_RATIO (one bad corner of the grid would otherwise flatten the
    rest), else a linear scale clipped to the CLIP_PCT percentiles."""
    from matplotlib.colors import LogNorm, Normalize

    if not len(fin):
        return Normalize(0.0, 1.0), "neither", "linear"
    lo_v, hi_v = float(np.min(fin)), float(np.max(fin))
    if lo_v > 0 and hi_v / lo_v > LOG_RATIO:
        return LogNorm(lo_v, hi_v), "neither", "log"
    lo, hi = (float(v) for v in np.percentile(fin, CLIP_PCT))
    if hi <= lo:
        lo, hi = lo_v, max(hi_v, lo_v + 1e-9)
    extend = {(False, False): "neither", (True, False): "min", (False, True): "max",
              (True, True): "both"}[(bool(np.any(fin < lo)), bool(np.any(fin > hi)))]
    return Normalize(lo, hi, clip=True), extend, "clipped" if extend != "neither" else "linear"


def heatmap(rows: List[dict], family: str, has_truth: bool, path: Path) -> bool:
    """Figs 5.4–5.7: noise reduction, lag, overshoot (and truth error) over the grid,
    each panel on its own colour scale (_colour_norm, named in the panel's title and
    explained in the caption); the cells print the unclipped values."""
    rs = [r for r in rows if r["family"] == family]
    if not rs:
        return False
    plt = _plt()
    p1 = sorted({r["p1"] for r in rs})
    p2 = sorted({r["p2"] for r in rs})
    if len(p1) < 2 or len(p2) < 2:
        return False
    mets = METRICS if has_truth else METRICS[:3]
    fig, axes = plt.subplots(1, len(mets), figsize=(3.7 * len(mets), 4.0))
    used = set()
    for ax, m in zip(axes, mets):
        z = np.full((len(p2), len(p1)), np.nan)
        for r in rs:
            z[p2.index(r["p2"]), p1.index(r["p1"])] = r[m]
        norm, extend, how = _colour_norm(z[np.isfinite(z)])
        used.add(how)
        im = ax.imshow(z, origin="lower", aspect="auto", cmap="viridis", norm=norm)
        for (i, j), v in np.ndenumerate(z):
            if np.isfinite(v) and len(p1) * len(p2) <= 64:
                ax.text(j, i, f"{v:.0f}" if 99.5 <= abs(v) < 1e4 else f"{v:.2g}", ha="center",
                        va="center", fontsize=6,
                        color="k" if np.clip(norm(v), 0, 1) > 0.6 else "w")
        ax.set_xticks(range(len(p1)), [f"{v:.3g}" for v in p1], fontsize=6, rotation=45)
        ax.set_yticks(range(len(p2)), [f"{v:.3g}" for v in p2], fontsize=6)
        ax.set_xlabel(rs[0]["p1_name"], fontsize=8)
        ax.set_ylabel(rs[0]["p2_name"], fontsize=8)
        ax.set_title(METRIC_NAMES[m] + {"log": "\n(log colour scale)",
                                         "clipped": f"\n(colour clipped to {CLIP_PCT[0]}–"
                                                    f"{CLIP_PCT[1]} %)",
                                         "linear": "\n(linear colour scale)"}[how], fontsize=8)
        cb = fig.colorbar(im, ax=ax, fraction=0.046, extend=extend)
        if how == "log":
            _plain_log(cb.ax, scale=False)
    fig.suptitle(f"{family_name(family)}: {rs[0]['condition']} (lighter = higher)", fontsize=9)
    notes = []
    if "log" in used:
        notes.append(f"'log colour scale': the panel's values span more than a factor "
                     f"{LOG_RATIO:g}, so the colours are logarithmic")
    if "clipped" in used:
        notes.append(f"'colour clipped': the scale covers the {CLIP_PCT[0]}th–{CLIP_PCT[1]}th "
                     f"percentile of the panel's cells; cells beyond take the end colour "
                     f"(arrows on the colour bar)")
    cap = _caption(fig, "; ".join(notes + ["the numbers in the cells are the true values."]))
    # a fixed layout: tight_layout measured every text twice (half the figure's time)
    fig.subplots_adjust(left=0.045, right=0.95, bottom=cap + 0.72 / fig.get_figheight(),
                        top=0.84, wspace=0.42)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return True


def _robust_limits(v: np.ndarray, log: bool):
    """Axis limits holding the bulk of v: the 2-98 % range widened by 30 % of its span
    (all of v when nothing lies beyond that)."""
    v = np.asarray(v, dtype=float)
    v = v[np.isfinite(v) & ((v > 0) if log else True)]
    if not len(v):
        return None
    x = np.log10(v) if log else v
    a, b = np.percentile(x, [2, 98])
    span = max(b - a, 1e-9 if log else 1e-6)
    lo, hi = max(x.min(), a - 0.3 * span), min(x.max(), b + 0.3 * span)
    pad = 0.05 * max(hi - lo, span)
    lo, hi = lo - pad, hi + pad
    return (10 ** lo, 10 ** hi) if log else (lo, hi)


def _plain_log(ax, axis: str = "y", scale: bool = True) -> None:
    """A log axis labelled 0.5, 1, 2 rather than 5×10⁻¹, 10⁰, 2×10⁰ (1, 2, 5 per decade
    over more than a decade, finer within one)."""
    from matplotlib.ticker import FuncFormatter, LogLocator

    if scale:
        getattr(ax, f"set_{axis}scale")("log")
    lo, hi = getattr(ax, f"get_{axis}lim")()
    decades = np.log10(hi / lo) if lo > 0 and hi > lo else 2.0
    subs = (1.0, 2.0, 5.0) if decades > 1.2 else (1.0, 1.5, 2.0, 3.0, 5.0, 7.0)
    a = getattr(ax, f"{axis}axis")
    a.set_major_locator(LogLocator(subs=subs, numticks=12))
    a.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    a.set_minor_formatter(FuncFormatter(lambda v, _: ""))


def pareto(rows: List[dict], has_truth: bool, path: Path, region: bool = False) -> int:
    """Fig 5.10 (all results) or 5.11 (lag < 0, noise reduction ≥ 70 %, overshoot ≤ 1.5°).
    The axes hold the bulk of the points (_robust_limits); points beyond are drawn on the
    edge as triangles pointing outwards, and the caption counts them (returned: the
    number of points drawn on an edge, summed over the panels)."""
    plt = _plt()
    if region:
        rows = [r for r in rows if r["lag_samples"] < 0 and r["noise_reduction_pct"] >= 70
                and r["overshoot_deg"] <= 1.5]
    pairs = [("lag_samples", "noise_reduction_pct"), ("lag_samples", "overshoot_deg"),
             ("noise_reduction_pct", "overshoot_deg")]
    if has_truth:
        pairs.append(("lag_samples", "truth_rms_deg"))
    logs = {"overshoot_deg", "truth_rms_deg"}
    fig, axes = plt.subplots(1, len(pairs), figsize=(3.6 * len(pairs) + 2.8, 3.7))
    beyond = 0
    handles = {}
    for ax, (x, y) in zip(np.atleast_1d(axes), pairs):
        xl = _robust_limits([r[x] for r in rows], x in logs) if rows else None
        yl = _robust_limits([r[y] for r in rows], y in logs) if rows else None
        for k, f in enumerate(FAMILY_ORDER):
            rs = [r for r in rows if r["family"] == f]
            if not rs:
                continue
            xs = np.array([r[x] for r in rs], dtype=float)
            ys = np.array([r[y] for r in rs], dtype=float)
            xc = np.clip(xs, *xl) if xl else xs
            yc = np.clip(ys, *yl) if yl else ys
            inside = (xc == xs) & (yc == ys)
            mk = "x" if "€" in f else ("s" if f == "none" else "o")
            h = ax.scatter(xc[inside], yc[inside], s=12 if f != "none" else 30, color=f"C{k}",
                           marker=mk, label=family_name(f), zorder=3 if f == "none" else 2)
            handles.setdefault(f, h)
            for xi, yi, xo, yo in zip(xc[~inside], yc[~inside], xs[~inside], ys[~inside]):
                tri = (">" if xo > xi else "<") if xo != xi else ("^" if yo > yi else "v")
                ax.scatter([xi], [yi], s=22, color=f"C{k}", marker=tri, clip_on=False)
                beyond += 1
        if xl:
            ax.set_xlim(*xl)
        if yl:
            ax.set_ylim(*yl)
        if y in logs and rows:
            _plain_log(ax)
        ax.set_xlabel(METRIC_NAMES[x], fontsize=8)
        ax.set_ylabel(METRIC_NAMES[y], fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    if handles:
        fig.legend([handles[f] for f in FAMILY_ORDER if f in handles],
                   [family_name(f) for f in FAMILY_ORDER if f in handles],
                   loc="center right", fontsize=7, frameon=False)
    cond = rows[0]["condition"] if rows else ""
    fig.suptitle(("region lag < 0, noise reduction ≥ 70 %, deviation ≤ 1.5°: " if region
                  else "every setting of the sweep: ") + cond, fontsize=9)
    cap = _caption(fig, "One point per setting; 'ideal' = the non-causal order-32 least-squares "
             "filter (§5.1.3). "
             + (f"{beyond} point(s) lie beyond the axes (drawn on the edge as triangles "
                "pointing outwards) so that one outlying setting does not squeeze the rest."
                if beyond else "All points are inside the axes.")
             + ("" if rows else " No setting falls in this region."))
    width = 3.6 * len(pairs) + 2.8
    fig.subplots_adjust(left=0.75 / width, right=1 - 3.0 / width,
                        bottom=cap + 0.45 / fig.get_figheight(), top=0.9, wspace=0.32)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return beyond


def sph_vs_eucl(rows: List[dict], path: Path) -> bool:
    """Fig 5.9: RMS angle between Euclidean and spherical predictive FIR outputs, beside
    their deviations from the ideal signal (spherical: filled circles, solid; Euclidean:
    large hollow squares, dashed, drawn on top — where they coincide, the circles sit
    inside the squares)."""
    rs = [r for r in rows if r["family"] == "EPFIR-sym" and "sph_eucl_diff_deg" in r]
    if not rs:
        return False
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.9))
    rel = []
    for k, s in enumerate(sorted({r["p1"] for r in rs})):
        sel = sorted([r for r in rs if r["p1"] == s], key=lambda r: r["p2"])
        tr = [r["p2"] for r in sel]
        diff = [max(r["sph_eucl_diff_deg"], 1e-9) for r in sel]
        axes[0].plot(tr, diff, "o-", color=f"C{k}", label=f"predict {s:g}")
        sph = [r["sph_overshoot_deg"] for r in sel]
        euc = [r["overshoot_deg"] for r in sel]
        axes[1].plot(tr, sph, "o-", color=f"C{k}", ms=4, label=f"spherical, predict {s:g}")
        axes[1].plot(tr, euc, "s--", color=f"C{k}", ms=9, mfc="none", mew=1.3, zorder=3,
                     label=f"Euclidean, predict {s:g}")
        rel += [abs(e - p) / p for e, p in zip(euc, sph) if p > 0]
    axes[0].set_title("RMS angle between the spherical and the Euclidean output (deg)",
                      fontsize=8)
    axes[1].set_title("deviation from the ideal (deg): ● spherical, □ Euclidean", fontsize=8)
    for ax in axes:
        ax.set_xlabel("trace length (samples)")
        _plain_log(ax)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=6)
    axes[1].legend(fontsize=6, ncol=2)
    cap = _caption(fig, f"Predictive FIR with the designed symmetric kernel, tangent space (spfir) vs "
             f"quaternion components (epfir), same settings. Their deviations from the ideal "
             f"differ by at most {100 * max(rel, default=0):.2g} %, so the squares and circles "
             f"coincide.")
    fig.subplots_adjust(left=0.07, right=0.98, bottom=cap + 0.45 / fig.get_figheight(),
                        top=0.9, wspace=0.2)
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return True


def _say(msg: str) -> None:
    print(f"qf-report: {msg}", file=sys.stderr, flush=True)


# ---- the report ---------------------------------------------------------------------
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="qf-report", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("report"))
    ap.add_argument("--shared", type=Path, default=None,
                    help="directory holding datasets/ (default: ../shared beside the checkout)")
    ap.add_argument("--full", action="store_true", help="the thesis's sweep grids (slow)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--conditions", nargs="*", default=None, help="subset of conditions")
    ap.add_argument("--bench", type=Path, default=ROOT / "build" / "bench" / "bench.json")
    ap.add_argument("--beyond", action=argparse.BooleanOptionalAction, default=True,
                    help="the oracle bounds, qf-tune and the adaptive filter on the "
                         "head-motion conditions (beyond.md; about 40 s per condition and "
                         "look-ahead; --no-beyond skips it)")
    args = ap.parse_args(argv)
    t0 = time.time()
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    shared = args.shared or next((b / "shared" for b in (ROOT.parent, ROOT.parents[1])
                                  if (b / "shared" / "datasets").is_dir()), ROOT.parent / "shared")
    _say(f"reading the data conditions (bundled capture, {shared / 'datasets'}; resampling "
         f"and noise for the head-motion ones)")
    conds = conditions(shared, args.conditions)
    payload, jobs, designs = {}, [], {}
    for k, (name, c) in enumerate(conds.items()):
        _say(f"[{k + 1}/{len(conds)}] {name}: qf-design (spectra, gain, kernels; Welch "
             f"segments {', '.join(map(str, qd.SEGMENTS))}) and its plots")
        d = out / name
        d.mkdir(exist_ok=True)
        des = qd.design(c["signals"], c["noises"], order=4, segment=qd.DEFAULT_SEGMENT,
                        asymmetric=4)
        designs[name] = des
        qd.write_outputs(des, d / "design")
        qd.plot_spectra(des, c["signals"], c["noises"], d / "spectra.png")
        qd.plot_gains(des, d / "gains.png")
        qd.plot_kernels(des, d / "kernels.png")
        seg = [qd.design(c["signals"], c["noises"], 4, s, 4) for s in qd.SEGMENTS]
        qd.plot_segments(seg, d / "segments.png")
        c["segments"] = {s.segment: s.kernels["constrained"]["taps"] for s in seg}
        ev = c["eval"]
        payload[name] = dict(t_ns=ev.t_ns, q=ev.q, truth=c["truth"],
                             constraints=des.constraints.to_dict(), segment=des.segment)
        jobs += qs.grid(name, des.kernels, args.full)
    # identical settings on one condition run once
    unique = {}
    for j in jobs:
        unique.setdefault((j.condition, j.settings), j)
    print(f"{len(conds)} conditions, {len(jobs)} settings ({len(unique)} distinct), "
          f"{args.workers} workers", file=sys.stderr)
    done = {(r["condition"], r["settings"]): r
            for r in qs.run(list(unique.values()), payload, args.workers)}
    rows = []
    for j in jobs:
        r = dict(done[(j.condition, j.settings)])
        r.update(family=j.family, p1_name=j.p1_name, p1=float(j.p1), p2_name=j.p2_name,
                 p2=float(j.p2))
        rows.append(r)
    cost = qs.load_costs(args.bench)
    fields = ["condition", "family", "p1_name", "p1", "p2_name", "p2", "settings"] + METRICS + ORACLE_METRICS + [
        "sph_eucl_diff_deg", "sph_overshoot_deg", "cost_ns_per_sample"]
    for r in rows:
        r["cost_ns_per_sample"] = cost.get(r["family"])
    with open(out / "sweep.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    (out / "sweep.json").write_text(json.dumps(rows, indent=0) + "\n")

    md = ["# qfilter evaluation report\n",
          "Generated by `make report` (`qf-report`%s) with the C library through the binding: "
          "thesis §4.2 design and §5.1 metrics on every data condition. Noise reduction %% "
          "saturates (most order-4 FIRs score high), so where ground truth exists the tables "
          "rank by the RMS error to it and show the other metrics beside it; without ground "
          "truth they rank by the deviation from the ideal filter (overshoot). Lag in samples (negative = ahead), overshoot = "
          "RMS deviation from the ideal non-causal order-32 filter (degrees). Cost: ns/sample "
          "from build/bench/bench.json (`make bench`)%s.\n"
          % (" --full" if args.full else ", coarse grids; `--full` for the thesis grids",
             "" if cost else " — not present when this report was made")]
    summary = []
    for k, (name, c) in enumerate(conds.items()):
        _say(f"[{k + 1}/{len(conds)}] {name}: tables, heatmaps, Pareto overviews, "
             f"spherical vs Euclidean")
        has_truth = c["truth"] is not None
        rs = [r for r in rows if r["condition"] == name]
        d = out / name
        des = designs[name]
        best0 = best_per_family(rs, has_truth, 0.0)
        best_any = best_per_family(rs, has_truth, None)
        body0 = [_fmt_row(r, has_truth, cost) for r in best0]
        body_any = [_fmt_row(r, has_truth, cost) for r in best_any]
        write_csv(d / "best_lag_le_0.csv", HEAD, body0)
        write_csv(d / "best_any_lag.csv", HEAD, body_any)
        t51 = table_51(rs)
        body51 = [[g, f] + (["–"] * 5 if r is None else [
            f"{r['lag_samples']:.2f}", f"{r['noise_reduction_pct']:.1f}",
            f"{r['overshoot_deg']:.3f}", f"{r['p1']:g}", f"{r['p2']:g}"]) for g, f, r in t51]
        h51 = ["group", "filter", "lag (samples)", "noise reduction (%)", "deviation (deg)",
               "parameter 1", "parameter 2"]
        write_csv(d / "table_5_1.csv", h51, body51)
        figs = []
        for fam in FAMILY_ORDER:
            fn = f"heatmap_{fam.replace('€', 'euro').replace('+', 'p')}.png"
            if heatmap(rs, fam, has_truth, d / fn):
                figs.append(fn)
                _say(f"    {name}/{fn}")
        pareto(rs, has_truth, d / "pareto_all.png")
        pareto(rs, has_truth, d / "pareto_region.png", region=True)
        _say(f"    {name}/pareto_all.png, pareto_region.png")
        sve = sph_vs_eucl(rs, d / "sph_vs_eucl.png")
        cons = des.constraints
        sec = [f"\n## {name}\n", c["description"] + ".\n",
               f"Design (Welch segment {des.segment}): −3 dB at ω = {cons.omega_cut:.3f}, gain 1 "
               f"on [0, {cons.omega_slope:.3f}], gain 0 on [{cons.omega_zero:.3f}, π] rad/sample;"
               f" order-4 constrained kernel `{' '.join(f'{v:.4f}' for v in des.kernels['constrained']['taps'])}`"
               f" (settings: [{name}/design.settings]({name}/design.settings), header "
               f"[{name}/design.h]({name}/design.h)). The segment length matters: "
               + "; ".join(f"{s}: `{' '.join(f'{v:.3f}' for v in taps)}`"
                           for s, taps in c["segments"].items()) + ".\n",
               f"\nBest of each family at lag ≤ 0 (ranked by "
               f"{'truth RMS' if has_truth else 'deviation from the ideal (no ground truth)'}):\n\n", markdown(HEAD, body0),
               "\nBest of each family at any lag:\n\n", markdown(HEAD, body_any),
               "\nIn the form of table 5.1:\n\n", markdown(h51, body51),
               "\nPlots: " + ", ".join(f"[{p}]({name}/{p})" for p in
                                       ["spectra.png", "gains.png", "kernels.png", "segments.png"]
                                       + figs + ["pareto_all.png", "pareto_region.png"]
                                       + (["sph_vs_eucl.png"] if sve else [])) + "\n"]
        md += sec
        for label, best in (("lag ≤ 0", best0), ("any lag", best_any)):
            thesis = [r for r in best if r["family"] not in ("1€", "P1€", "none")]
            euro = [r for r in best if r["family"] in ("1€", "P1€")]
            raw = [r for r in best if r["family"] == "none"]
            if thesis and euro:
                bt = min(thesis, key=lambda r: _key(r, has_truth))
                be = min(euro, key=lambda r: _key(r, has_truth))
                summary.append((label, name, bt, be, raw[0] if raw else None, has_truth))
    hs = ["condition", "best thesis filter", "its truth RMS / NR / overshoot / lag",
          "best 1€ (± predictor)", "its truth RMS / NR / overshoot / lag", "winner",
          "unfiltered truth RMS"]

    def m(r, ht):
        return (f"{r['truth_rms_deg']:.3f}° / " if ht else "– / ") + \
            f"{r['noise_reduction_pct']:.1f} % / {r['overshoot_deg']:.3f}° / {r['lag_samples']:.2f}"

    notes = []
    for label in ("lag ≤ 0", "any lag"):
        md.append(f"\n## Where the thesis's filters beat the 1€ filter ({label})\n\n")
        bs = []
        for lab, name, bt, be, raw, ht in summary:
            if lab != label:
                continue
            win = bt["family"] if _key(bt, ht) < _key(be, ht) else be["family"]
            raw_s = f"{raw['truth_rms_deg']:.3f}°" if (raw and ht) else "–"
            bs.append([name, f"{bt['family']} `{bt['settings']}`", m(bt, ht),
                       f"{be['family']} `{be['settings']}`", m(be, ht), win, raw_s])
            crit = "truth RMS" if ht else "deviation from the ideal"
            notes.append(f"* {name} ({label}, by {crit}): "
                         + (f"the thesis's {bt['family']} beats the 1€ filter"
                            if win == bt["family"] else f"the 1€ filter ({be['family']}) beats "
                            f"the thesis's best, {bt['family']}")
                         + (f"; unfiltered {raw['truth_rms_deg']:.3f}° vs "
                            f"{min(bt['truth_rms_deg'], be['truth_rms_deg']):.3f}° filtered"
                            if raw and ht else "")
                         + (" — neither beats the unfiltered stream here"
                            if raw and ht and raw["truth_rms_deg"] < min(
                                bt["truth_rms_deg"], be["truth_rms_deg"]) else "")
                         + f" (margin {abs(_key(bt, ht) - _key(be, ht)):.3f}°).")
        md.append(markdown(hs, bs))
        write_csv(out / f"summary_{'lag_le_0' if label == 'lag ≤ 0' else 'any_lag'}.csv", hs, bs)
    md.append("\n### Closing note (generated)\n\n" + "\n".join(notes) + "\n\nMargins of a few "
              "hundredths of a degree are within the grid's resolution: the coarse and the "
              "`--full` grids can swap such winners.\n")
    if args.beyond:
        from . import tuning as qt

        heads = {k: v for k, v in conds.items() if k.startswith("head")}
        _say(f"beyond the thesis: oracles, qf-tune and the tuned families on {len(heads)} "
             f"head-motion conditions x 3 look-aheads (about 40 s each; --no-beyond skips it)")
        brows = qt.table(heads, say=_say)
        btab = qt.table_markdown(brows, args.bench, ROOT / "port" / "cortex-m" / "bounds.txt")
        (out / "beyond.md").write_text("# Oracle bounds, qf-tune and the adaptive filter\n\n"
                                       + btab)
        (out / "beyond.json").write_text(json.dumps(brows, indent=1) + "\n")
        md.append("\n## Distance to the best possible (head motion, held-out second half)\n\n"
                  "RMS error (deg) to the truth at look-ahead 0/1/2 samples on the second half "
                  "of each capture: the least-squares linear and speed-adaptive oracles "
                  "(fitted on the first half with the truth), the qf-tune recommendation (from "
                  "the still capture and the first half, no truth) and each family tuned with "
                  "the truth of the first half (docs/tuning.md §5).\n\n" + btab)
    md.append("\n" + CREDITS)
    md.append(f"\n(run time {time.time() - t0:.0f} s)\n")
    (out / "README.md").write_text("".join(md))
    print(f"wrote {out}/README.md ({time.time() - t0:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
