"""`qf-tune`: recommend a filter and its settings from a rest and a motion capture
of the user's tracker, for a look-ahead target — without ground truth.

Nobody has the clean motion of their own tracker; they have captures. With
white measurement noise (tangent noise n_j, per-axis variance s², independent
between samples — the noise model of the head-motion conditions) the error to
the unknown truth g can still be estimated without bias from the measurements
m alone:

* **look-ahead H ≥ 1**: a causal filter's output at i depends on m_0..m_i only,
  so the noise of m_{i+H} is independent of it and
  E|out_i ⊖ g_{i+H}|² = E|out_i ⊖ m_{i+H}|² − 3 s².
* **look-ahead 0**: m_i is an input, and Stein's lemma gives the correction
  (SURE, Stein 1981): E|out_i ⊖ g_i|² = E|out_i ⊖ m_i|² − 3 s² + 2 s² E[div_i],
  div_i = Σ_axes ∂out_i/∂m_i. The divergence is estimated by Monte Carlo
  (Ramani, Blu & Unser 2008): one more run on m perturbed by ε b, b white
  standard tangent noise, div ≈ E[b_i · (out'_i ⊖ out_i)]/ε summed over axes.

The noise variance comes from the rest capture (the tracked object still):
3 s² = E|2 log(m_j⁻¹ m_{j+1})|²/2, the mean squared displacement of
consecutive samples halved (insensitive to slow drift).

The candidates are grids of the adaptive filter, the Kalman filter with model
prediction, and the 1€ filter with the velocity predictor (the same C library
through the binding); the lowest estimated error wins. Writes PREFIX.settings,
PREFIX.h (QF_TUNED_SETTINGS) and PREFIX.json (every candidate's estimate).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

from . import design as qd
from . import oracle as qo

SEED = 1234


def _binding():
    from . import binding

    return binding


def run_chain(settings: str, t_ns, q):
    st, qo_, _ = _binding().Chain(settings).run(t_ns, q)
    return st, qo_


def noise_variance(rest: qd.Stream) -> float:
    """3 s² (rad², full angle) of the white tangent noise, from a still capture."""
    v = qd.angular_velocity(rest.t_ns, rest.q, mean_interval=True) * rest.mean_dt
    return float(np.mean(np.sum(v ** 2, axis=1)) / 2.0)


def _tangent(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Full-angle tangent vector from a to b, 2 log(a⁻¹ b)."""
    return 2.0 * qd._qlog(qd._qmul(a * np.array([1.0, -1, -1, -1]), b))


def perturbed(q: np.ndarray, eps: float, rng) -> tuple:
    """q_j exp(ε b_j / 2) (full-angle perturbation ε b_j), and b."""
    b = rng.standard_normal((len(q), 3))
    return qd._qmul(q, qo._qexp(0.5 * eps * b)), b


@dataclass
class Estimate:
    settings: str
    family: str
    rms_deg: float  # estimated RMS error to the (unknown) truth at the look-ahead


def estimate_error(settings: str, t_ns, q, noise3: float, h: int, index: np.ndarray,
                   rng=None) -> float:
    """Estimated RMS error (deg) to the truth at look-ahead h over `index` (no truth)."""
    qh = qd.hold_valid(q)
    st, out = run_chain(settings, t_ns, q)
    idx = index[(index + h < len(q))]
    idx = idx[st[idx] == 0]
    if len(idx) == 0:
        return float("inf")
    r = _tangent(out[idx], qh[idx + h])
    mse = float(np.mean(np.sum(r ** 2, axis=1))) - noise3
    if h == 0:
        rng = rng or np.random.default_rng(SEED)
        eps = max(math.sqrt(noise3 / 3.0), 1e-4) * 0.5
        qp, b = perturbed(qh, eps, rng)
        _, outp = run_chain(settings, t_ns, qp)
        div = float(np.mean(np.sum(b[idx] * _tangent(out[idx], outp[idx]), axis=1))) / eps
        mse += 2.0 * (noise3 / 3.0) * div
    return math.degrees(math.sqrt(max(mse, 0.0)))


def _f(v) -> str:
    return f"{v:.6g}"


def candidates(h: int, noise_deg: float) -> List[tuple]:
    """(family label, settings) of the grid, look-ahead h samples."""
    out = []
    for so, fo, lo, hi, m in itertools.product((4, 6, 9, 12, 16, 22), (2, 3, 5, 8),
                                               (0.2, 0.5, 1.0, 2.0), (1.5, 3.0, 6.0), (3, 6)):
        if fo >= so or lo >= hi or m > so:
            continue
        out.append(("adaptive", f"adaptive slow_ramp={so} fast_ramp={fo} speed_lo={_f(lo)} "
                                f"speed_hi={_f(hi)} speed_window={m} ahead={h}"))
    for pr, me, extra in itertools.product(np.geomspace(1e-4, 3e-2, 6), np.geomspace(1e-3, 1, 6),
                                           (0.0, 0.5, 1.0)):
        out.append(("kalman", f"kalman model=cv process={_f(pr)} measure={_f(me)} "
                              f"tau={_f(h + extra)}"))
    for c, b, extra, n in itertools.product((0.3, 1, 3, 10), (0.3, 3, 30, 100), (0.0, 0.5, 1.0),
                                            (3, 5)):
        tau = h + extra
        pred = f" predict={_f(tau)} trace={n} trace_weights=uniform" if tau > 0 else ""
        out.append(("oneeuro", f"oneeuro min_cutoff={_f(c)} beta={_f(b)}" + pred))
    return out


def tune(rest: qd.Stream, motion: qd.Stream, h: int, families: Optional[Sequence[str]] = None
         ) -> List[Estimate]:
    """Every candidate's estimated error, best first. Never reads any truth."""
    noise3 = noise_variance(rest)
    noise_deg = math.degrees(math.sqrt(noise3))
    idx = np.arange(qd.MAX_TAPS, len(motion.q))
    valid = np.all(np.isfinite(motion.q), axis=1)
    idx = idx[valid[idx]]
    res = []
    for fam, s in candidates(h, noise_deg):
        if families and fam not in families:
            continue
        res.append(Estimate(s, fam, estimate_error(s, motion.t_ns, motion.q, noise3, h, idx)))
    res.sort(key=lambda e: e.rms_deg)
    return res


def c_header(settings: str, guard: str, note: str) -> str:
    return (f"/* Generated by qf-tune (no ground truth): {note}.\n"
            f" * Use: qf_config_parse(&config, QF_TUNED_SETTINGS, NULL). */\n"
            f"#ifndef {guard}\n#define {guard}\n\n"
            f"static const char QF_TUNED_SETTINGS[] = \"{settings}\";\n\n#endif\n")


def write_outputs(results: List[Estimate], prefix: Path, h: int, noise_deg: float) -> dict:
    prefix.parent.mkdir(parents=True, exist_ok=True)
    best = results[0]
    note = (f"look-ahead {h} samples, tracker noise {noise_deg:.3f} deg RMS, estimated error "
            f"{best.rms_deg:.3f} deg")
    paths = {"settings": prefix.with_suffix(".settings"), "header": prefix.with_suffix(".h"),
             "json": prefix.with_suffix(".json")}
    paths["settings"].write_text(f"# qf-tune: {note}\n{best.settings}\n")
    guard = "QF_" + "".join(ch if ch.isalnum() else "_" for ch in prefix.name.upper()) + "_H"
    paths["header"].write_text(c_header(best.settings, guard, note))
    paths["json"].write_text(json.dumps(
        {"lookahead": h, "noise_deg": noise_deg,
         "candidates": [e.__dict__ for e in results]}, indent=1) + "\n")
    return paths


def lookahead_samples(text: str, motion: qd.Stream) -> int:
    """'2' (samples) or '33ms' (rounded to the motion capture's mean interval)."""
    if text.endswith("ms"):
        return int(round(float(text[:-2]) * 1e-3 / motion.mean_dt))
    return int(text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="qf-tune", description=__doc__.splitlines()[0])
    ap.add_argument("--rest", required=True, help="still capture (PATH or PATH:DEVICE)")
    ap.add_argument("--motion", required=True, help="motion capture (PATH or PATH:DEVICE)")
    ap.add_argument("--lookahead", default="0", help="samples, or milliseconds as e.g. 33ms")
    ap.add_argument("--families", nargs="*", default=None,
                    help="restrict to some of: adaptive kalman oneeuro")
    ap.add_argument("--out", type=Path, default=Path("tuned"), help="output prefix")
    ap.add_argument("--top", type=int, default=5, help="candidates to print")
    args = ap.parse_args(argv)
    try:
        rest, motion = qd.load_stream(args.rest), qd.load_stream(args.motion)
        h = lookahead_samples(args.lookahead, motion)
        if h < 0:
            raise ValueError("the look-ahead must be >= 0")
        res = tune(rest, motion, h, args.families)
        if not res:
            raise ValueError("no candidate")
    except (ValueError, OSError) as e:
        print(f"qf-tune: {e}", file=sys.stderr)
        return 1
    noise_deg = math.degrees(math.sqrt(noise_variance(rest)))
    paths = write_outputs(res, args.out, h, noise_deg)
    print(f"noise {noise_deg:.3f} deg RMS, look-ahead {h} samples")
    for e in res[: args.top]:
        print(f"{e.rms_deg:8.4f} deg  {e.settings}")
    print("wrote " + ", ".join(str(p) for p in paths.values()))
    return 0




# ---- the measurement of docs/tuning.md ("beyond the thesis") --------------------
TABLE_FAMILIES = ("adaptive", "kalman", "oneeuro")
COST_ROWS = {"adaptive": "adaptive", "kalman": "kalman", "oneeuro": "oneeuro"}
FW_ROWS = {"adaptive": "adaptive16", "kalman": "kalman_cv", "oneeuro": "oneeuro"}


def table(conds: Dict[str, dict], lookaheads: Sequence[int] = (0, 1, 2),
          progress=None) -> List[dict]:
    """Per condition (with truth and a still capture) × look-ahead: both oracles
    (fit on the first half), the qf-tune recommendation (from the still capture
    and the first half of the motion capture, no truth), and each family tuned
    on its grid with the truth of the first half; all scored against the truth
    on the second half."""
    rows = []
    for name, c in conds.items():
        if c.get("truth") is None or not c.get("noises"):
            continue
        ev, truth = c["eval"], c["truth"]
        n = len(ev.q)
        half = n // 2
        first = qd.Stream(ev.t_ns[:half], ev.q[:half], ev.name + " first half")
        for h in lookaheads:
            orc = qo.fit(ev.q, truth, h)
            fit_idx = np.arange(qd.MAX_TAPS, half - h)
            auto = tune(c["noises"][0], first, h)
            best = {}
            for fam, s in candidates(h, 0.0):
                st, out = run_chain(s, ev.t_ns, ev.q)
                ok = st == 0
                e_fit = qo.score(out, truth, h, fit_idx, ok)
                if fam not in best or e_fit < best[fam][0]:
                    best[fam] = (e_fit, s, qo.score(out, truth, h, orc.test_index, ok))
            st, out = run_chain(auto[0].settings, ev.t_ns, ev.q)
            auto_err = qo.score(out, truth, h, orc.test_index, st == 0)
            row = {"condition": name, "lookahead": h, "linear_oracle_deg": orc.linear_deg,
                   "adaptive_oracle_deg": orc.adaptive_deg, "auto_deg": auto_err,
                   "auto_estimate_deg": auto[0].rms_deg, "auto_settings": auto[0].settings}
            for fam, (_, s, e) in best.items():
                row[f"{fam}_deg"] = e
                row[f"{fam}_settings"] = s
            rows.append(row)
            if progress:
                progress(row)
    return rows


def _costs(bench_json: Optional[Path], bounds: Optional[Path]) -> Dict[str, str]:
    out = {}
    ns = {}
    if bench_json and bench_json.is_file():
        ns = {r["filter"]: r["ns_per_sample"]
              for r in json.loads(bench_json.read_text()).get("filters", [])}
    fw = {}
    if bounds and bounds.is_file():
        for ln in bounds.read_text().splitlines():
            p = ln.split()
            if len(p) == 4 and not ln.startswith("#") and p[1] == "O2":
                fw[(p[0], p[2])] = int(p[3])
    for fam in TABLE_FAMILIES:
        parts = []
        if COST_ROWS[fam] in ns:
            parts.append(f"{ns[COST_ROWS[fam]]:.0f} ns (x86)")
        for target in ("m0plus", "m4f"):
            if (target, FW_ROWS[fam]) in fw:
                parts.append(f"≤ {fw[(target, FW_ROWS[fam])]} instr ({target})")
        out[fam] = ", ".join(parts) if parts else "–"
    return out


def table_markdown(rows: List[dict], bench_json: Optional[Path] = None,
                   bounds: Optional[Path] = None) -> str:
    head = ["condition", "look-ahead", "linear oracle", "adaptive oracle", "qf-tune (no truth)",
            "÷ linear", "÷ adaptive", "adaptive, tuned", "Kalman, tuned", "1€+pred., tuned"]
    md = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        md.append("| " + " | ".join([
            r["condition"], str(r["lookahead"]), f"{r['linear_oracle_deg']:.4f}",
            f"{r['adaptive_oracle_deg']:.4f}", f"{r['auto_deg']:.4f} ({r['auto_settings'].split()[0]})",
            f"{r['auto_deg'] / r['linear_oracle_deg']:.3f}",
            f"{r['auto_deg'] / r['adaptive_oracle_deg']:.3f}", f"{r['adaptive_deg']:.4f}",
            f"{r['kalman_deg']:.4f}", f"{r['oneeuro_deg']:.4f}"]) + " |")
    cost = _costs(bench_json, bounds)
    md += ["", "Cost per step (default settings of each family; the 1€ row without the "
           "predictor's share; Cortex-M: the bound of port/cortex-m/bounds.txt):", "",
           "| filter | cost per step |", "|---|---|"]
    md += [f"| {fam} | {cost[fam]} |" for fam in TABLE_FAMILIES]
    md += ["", "Settings picked (qf-tune / truth-tuned adaptive / Kalman / 1€):", ""]
    for r in rows:
        md.append(f"* {r['condition']} h={r['lookahead']}: `{r['auto_settings']}` (estimated "
                  f"{r['auto_estimate_deg']:.4f}°) / `{r['adaptive_settings']}` / "
                  f"`{r['kalman_settings']}` / `{r['oneeuro_settings']}`")
    return "\n".join(md) + "\n"


def table_main(argv=None) -> int:
    """python -m qfilter.tune --table: the table on the head-motion conditions."""
    from . import report as qr

    ap = argparse.ArgumentParser(prog="qf-tune-table")
    ap.add_argument("--out", type=Path, default=Path("report"))
    ap.add_argument("--shared", type=Path, default=next(
        (b / "shared" for b in (qr.ROOT.parent, qr.ROOT.parents[1])
         if (b / "shared" / "datasets").is_dir()), qr.ROOT.parent / "shared"))
    ap.add_argument("--conditions", nargs="*",
                    default=["head30_0.3", "head30_1", "head60_0.3", "head60_1"])
    ap.add_argument("--bench", type=Path, default=qr.ROOT / "build" / "bench" / "bench.json")
    args = ap.parse_args(argv)
    conds = qr.conditions(args.shared, args.conditions)
    rows = table(conds, progress=lambda r: print(json.dumps(
        {k: v for k, v in r.items() if not k.endswith("settings")}), file=sys.stderr))
    args.out.mkdir(parents=True, exist_ok=True)
    md = table_markdown(rows, args.bench, qr.ROOT / "port" / "cortex-m" / "bounds.txt")
    (args.out / "beyond.md").write_text("# Speed-adaptive filter, auto-tuning and the oracle "
                                        "bounds\n\nRMS error (deg) to the truth on the second "
                                        "half of each capture.\n\n" + md)
    (args.out / "beyond.json").write_text(json.dumps(rows, indent=1) + "\n")
    print(md)
    return 0


if __name__ == "__main__":
    if sys.argv[1:2] == ["--table"]:
        sys.exit(table_main(sys.argv[2:]))
    sys.exit(main())
