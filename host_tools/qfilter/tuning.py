# SPDX-License-Identifier: MIT
"""Recommend a filter and its settings from a rest and a motion capture of the user's
tracker, for a look-ahead target — without ground truth: the library of `qf-tune`
(qfilter.tune is its command line).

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
through the binding), plus the adaptive filter with 4 speed knots whose weights
are fitted by least squares on the motion capture without truth
(fit_knot_weights: the measured sample h ahead as target for h >= 1, the known
noise cross-moment for h = 0); the lowest estimated error wins (the fitted
candidate's estimate is 2-fold cross-fitted). Writes PREFIX.settings,
PREFIX.h (QF_TUNED_SETTINGS) and PREFIX.json (every candidate's estimate).
"""

from __future__ import annotations

import itertools
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

from . import fir_design as qd
from . import oracle as qo
from . import quat as Q
from . import streams as qst
from . import usable
from .metrics import run_chain

SEED = 1234


def _binding():
    from . import binding

    return binding


def noise_variance(rest: qst.Stream) -> float:
    """3 s² (rad², full angle) of the white tangent noise, from a still capture."""
    v = qd.angular_velocity(rest.t_ns, rest.q, mean_interval=True) * rest.mean_dt
    return float(np.mean(np.sum(v ** 2, axis=1)) / 2.0)


NOISE_LAGS = 32  # lags of the noise autocovariance (>= FIT_TAPS + the largest look-ahead)
NOISE_CORRELATION_MIN = 0.1  # |C(1)/C(0)| below this: the noise is taken as white


def noise_autocovariance(rest: qst.Stream, lags: int = NOISE_LAGS) -> np.ndarray:
    """C(τ), τ = 0..lags (rad², full angle, summed over the axes) of the tracker noise, from
    a still capture, by the variogram D(τ) = E|r_{i+τ} − r_i|²/2 of its tangent vectors
    (robust to a slow drift): C(0) = the plateau of D (its mean over τ = lags/2..lags),
    C(τ) = C(0) − D(τ). For white noise (|C(1)/C(0)| < NOISE_CORRELATION_MIN, or a
    capture too short for the lags) it returns (noise_variance, 0, …, 0): the white-noise
    estimates unchanged."""
    white = np.zeros(lags + 1)
    white[0] = noise_variance(rest)
    q = qst.hold_valid(rest.q)
    if len(q) < 4 * lags:
        return white
    r = _tangent(np.repeat(q[:1], len(q), axis=0), q)
    d = np.array([np.mean(np.sum((r[tau:] - r[:-tau]) ** 2, axis=1)) / 2.0
                  for tau in range(1, lags + 1)])
    c0 = float(np.mean(d[lags // 2 - 1:]))
    if not c0 > 0.0:
        return white
    cov = np.concatenate([[c0], c0 - d])
    cov[lags // 2:] = 0.0  # the plateau: no correlation left by construction
    if abs(cov[1] / c0) < NOISE_CORRELATION_MIN:
        return white
    return cov


def noise_correlation(cov: np.ndarray) -> float:
    """The lag-1 correlation C(1)/C(0) of an autocovariance (noise_autocovariance)."""
    return float(cov[1] / cov[0]) if cov[0] > 0 else 0.0


def _tangent(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Full-angle tangent vector from a to b, 2 log(a⁻¹ b)."""
    return Q.to_rotvec(Q.between(a, b))


def perturbed(q: np.ndarray, eps: float, rng) -> tuple:
    """q_j exp(ε b_j / 2) (full-angle perturbation ε b_j), and b."""
    b = rng.standard_normal((len(q), 3))
    return Q.mul(q, Q.exp(0.5 * eps * b)), b


@dataclass
class Estimate:
    settings: str
    family: str
    rms_deg: float  # estimated RMS error to the (unknown) truth at the look-ahead


def estimate_error(settings: str, t_ns, q, noise3: float, h: int, index: np.ndarray,
                   rng=None, cov: Optional[np.ndarray] = None) -> float:
    """Estimated RMS error (deg) to the truth at look-ahead h over `index` (no truth).
    With a noise autocovariance `cov` (noise_autocovariance, correlated noise): the
    measured sample h ahead is no longer independent of the output, and
    E|out_i ⊖ g_{i+h}|² = E|out_i ⊖ m_{i+h}|² − C(0) + 2 Σ_j tr(J_ij Cov(n_j, n_{i+h}))
    (Stein's lemma, J_ij = ∂out_i/∂m_j, causal); the sum is estimated by one run on a
    capture perturbed by white ε b, as (Δout_i · u_{i+h})/ε with
    u_l = Σ_{τ ≥ h} C(τ)/3 · b_{l−τ} (for white noise and h = 0 the divergence term)."""
    correlated = cov is not None and np.any(cov[1:] != 0.0)
    c0 = float(cov[0]) if correlated else noise3
    qh = qst.hold_valid(q)
    st, out = run_chain(settings, t_ns, q)
    idx = index[(index + h < len(q))]
    idx = idx[st[idx] == 0]
    if len(idx) == 0:
        return float("inf")
    r = _tangent(out[idx], qh[idx + h])
    mse = float(np.mean(np.sum(r ** 2, axis=1))) - c0
    if correlated or h == 0:  # (white noise h > 0 ahead is independent of the output)
        # the output's response to a white perturbation eps b of the input
        rng = rng or np.random.default_rng(SEED)
        eps = max(math.sqrt(c0 / 3.0), 1e-4) * 0.5
        qp, b = perturbed(qh, eps, rng)
        _, outp = run_chain(settings, t_ns, qp)
        d = _tangent(out[idx], outp[idx])
        if correlated:
            u = np.zeros_like(b)
            for tau in range(h, len(cov)):
                if cov[tau] != 0.0:
                    u[tau:] += (cov[tau] / 3.0) * b[: len(b) - tau]
            mse += 2.0 * (float(np.mean(np.sum(d * u[idx + h], axis=1))) / eps)
        else:  # h = 0: the divergence term
            div = float(np.mean(np.sum(b[idx] * d, axis=1))) / eps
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


# ---- the fitted adaptive filter: knot weights by least squares, no truth ------
FIT_TAPS = 16  # offsets x_1..x_15, the oracle's support
FIT_KNOTS = 4
FIT_KNOT_QUANTILES = (0.1, 0.4, 0.7, 0.95)
FIT_SPEED_WINDOW = 4
# speed_lag: 1 for the truth-free h = 0 fit (its moment needs a speed blind to the
# newest sample's noise), else 0 (the newest sample sharpens the speed: 1.2-2.4 % lower
# error at h >= 1, docs/tuning.md §5)
FIT_RIDGE = 1e-4
# the adaptive form qf-tune fits and writes (form=, include/qfilter/adaptive.h)
FIT_FORM = "incremental"  # within 0.5 % of direct in truth error (tests/py/test_adaptive_forms.py)
FIT_MIN_SAMPLES = 10 * FIT_KNOTS * (FIT_TAPS - 1)  # 3 rows (axes) per sample: 30 per weight


@dataclass
class KnotFit:
    knots_deg: np.ndarray  # (K,) degrees per sample
    weights: np.ndarray  # (K, taps − 1): A^(j)_1..A^(j)_n
    speed_window: int
    speed_lag: int
    form: str = "direct"  # the adaptive form the weights were fitted for

    def settings(self) -> str:
        parts = ["adaptive", "knots=" + ",".join(f"{v:.9g}" for v in self.knots_deg)]
        parts += [f"weights{j}=" + ",".join(f"{v:.9g}" for v in np.float32(w))
                  for j, w in enumerate(self.weights)]
        parts += [f"speed_window={self.speed_window}", f"speed_lag={self.speed_lag}"]
        if self.form != "direct":
            parts.append(f"form={self.form}")
        return " ".join(parts)


def default_speed_lag(h: int, with_truth: bool) -> int:
    return 1 if h == 0 and not with_truth else 0


def knot_features(q: np.ndarray, taps: int = FIT_TAPS, speed_window: int = FIT_SPEED_WINDOW,
                  speed_lag: int = 0, form: str = "direct"):
    """Offsets x (n, taps−1, 3) and speeds (deg/sample) as the C filter computes them:
    form="direct" x_k = log(q_i⁻¹ q_{i−k}); form="incremental" x_k = −(ω_i + … + ω_{i−k+1})
    with ω_j = log(q_{j−1}⁻¹ q_j) (zero before the first sample), the speed likewise."""
    if form == "direct":
        x = qo.offsets(q, taps)
        return x, np.degrees(qo.lagged_speeds(q, speed_window, speed_lag))
    n = len(q)
    om = np.zeros((n, 3))
    om[1:] = Q.log(Q.between(q[:-1], q[1:]))
    lagged = np.zeros((n, taps - 1, 3))  # lagged[i, j] = ω_{i−j}
    for j in range(taps - 1):
        lagged[j:, j] = om[: n - j]
    x = -np.cumsum(lagged, axis=1)
    xm = lagged[:, speed_lag:speed_lag + speed_window].sum(axis=1)
    return x, np.degrees(2.0 * np.linalg.norm(xm, axis=1) / speed_window)


def fit_knot_weights(q_meas: np.ndarray, h: int, index: np.ndarray, noise3: Optional[float] = None,
                     target: Optional[np.ndarray] = None, knots_deg: Optional[np.ndarray] = None,
                     taps: int = FIT_TAPS, speed_window: int = FIT_SPEED_WINDOW,
                     speed_lag: Optional[int] = None, ridge: float = FIT_RIDGE,
                     form: str = FIT_FORM, noise_cov: Optional[np.ndarray] = None) -> KnotFit:
    """Least squares of the knot weights on the samples `index` (one weight per (knot,
    lag), shared by the axes, like oracle._fit), from the measurements alone unless a
    `target` orientation stream (the truth) is given (then: log(q_i⁻¹ g_{i+h})).

    Without truth:
    * h ≥ 1: the target is the measured sample h ahead, log(q_i⁻¹ m_{i+h}); its noise is
      independent of every (causal) feature, so the normal equations are unbiased for
      the truth-fitted ones (E[m_{i+h} | past] = E[g_{i+h} | past]).
    * h = 0: the target log(q_i⁻¹ g_i) ≈ −n_i/2 (half-angle) is unobservable, but its
      cross-moment with every offset is: x_{i,k} ≈ d_{i,k} + (n_{i−k} − n_i)/2, so
      E[x_{i,k} · y_i] = E|n_i|²/4 = noise3/4 for every k (noise3 = 3 s², full angle).
      The right-hand side is c_{j,k} = Σ_i φ_j(s_i) noise3/4 — exact only if s_i does not
      contain n_i, hence speed_lag = 1 (the default there; docs/tuning.md §5 measures
      the bias of lag 0: 11-32 % more error at 1° noise).
    Correlated noise (`noise_cov`, C(τ) of noise_autocovariance; needs C up to
    h + taps − 1): the h ≥ 1 target's noise n_{i+h} correlates with the features,
    E[x_{i,k} · n_{i+h}/2] = (C(h+k) − C(h))/4, which is subtracted from the cross-moment;
    at h = 0 the cross-moment is (C(0) − C(k))/4 (noise3/4 for white noise).
    Knots: quantiles FIT_KNOT_QUANTILES of the measured speed on `index`."""
    if speed_lag is None:
        speed_lag = default_speed_lag(h, target is not None)
    q = qst.hold_valid(q_meas)
    n = len(q)
    x, speed = knot_features(q, taps, speed_window, speed_lag, form)
    idx = index[index + h < n]
    if knots_deg is None:
        knots_deg = np.quantile(speed[idx], FIT_KNOT_QUANTILES)
        knots_deg = np.maximum.accumulate(np.clip(knots_deg, 0.0, 180.0))
    phi = qo.hats(speed[idx], knots_deg)
    a = qo.knot_design(x[idx], phi)
    gram = a.T @ a
    if target is not None or h >= 1:
        ref = target if target is not None else q
        ref = qst.sign_continuous(ref / np.linalg.norm(ref, axis=1, keepdims=True))
        y = Q.log(Q.between(q[idx], ref[idx + h]))
        cross = a.T @ y.reshape(-1)
        if target is None and noise_cov is not None:
            k = np.arange(1, x.shape[1] + 1)
            bias = (noise_cov[h + k] - noise_cov[h]) / 4.0
            cross = cross - np.outer(phi.sum(axis=0), bias).reshape(-1)
    elif noise_cov is not None:
        k = np.arange(1, x.shape[1] + 1)
        cross = np.outer(phi.sum(axis=0), (noise_cov[0] - noise_cov[k]) / 4.0).reshape(-1)
    else:
        if noise3 is None:
            raise ValueError("the h = 0 fit without truth needs the noise variance")
        lags = x.shape[1]
        cross = np.repeat(phi.sum(axis=0) * noise3 / 4.0, lags)
    w = qo.solve_ridge(gram, cross, ridge).reshape(len(knots_deg), -1)
    return KnotFit(np.asarray(knots_deg, dtype=float), w, speed_window, speed_lag, form)


def fitted_candidate(motion: qst.Stream, noise3: float, h: int, index: np.ndarray,
                     cov: Optional[np.ndarray] = None, **kw) -> Estimate:
    """The fitted adaptive filter (weights from all of `index`) and its estimated error,
    2-fold cross-fitted: weights fitted on one half of `index` (by time), the error
    estimated (estimate_error, no truth) on the other, and the two combined; an
    in-sample estimate would reward the fit's own noise."""
    if cov is not None and np.any(cov[1:] != 0.0):
        kw = {**kw, "noise_cov": cov}
    else:
        cov = None
    full = fit_knot_weights(motion.q, h, index, noise3, **kw)
    halves = np.array_split(index, 2)
    mse, count = 0.0, 0
    for fit_i, test_i in ((halves[0], halves[1]), (halves[1], halves[0])):
        part = fit_knot_weights(motion.q, h, fit_i, noise3, **kw)
        e = estimate_error(part.settings(), motion.t_ns, motion.q, noise3, h, test_i, cov=cov)
        mse += math.radians(e) ** 2 * len(test_i)
        count += len(test_i)
    return Estimate(full.settings(), "adaptive", math.degrees(math.sqrt(mse / count)))


def tune(rest: qst.Stream, motion: qst.Stream, h: int, families: Optional[Sequence[str]] = None,
         progress=None) -> List[Estimate]:
    """Every candidate's estimated error, best first. Never reads any truth. Correlated
    noise (noise_autocovariance of the still capture) enters the estimates and the fit.
    progress(done, total, what): called before the first and after every candidate."""
    cov = noise_autocovariance(rest)
    noise3 = float(cov[0])
    cov = cov if np.any(cov[1:] != 0.0) else None
    noise_deg = math.degrees(math.sqrt(noise3))
    idx = np.arange(qd.MAX_TAPS, len(motion.q))
    valid = np.all(np.isfinite(motion.q), axis=1)
    idx = idx[valid[idx]]
    res = []
    grid = [(fam, s) for fam, s in candidates(h, noise_deg) if not families or fam in families]
    fitted = (not families or "adaptive" in families) and len(idx) >= FIT_MIN_SAMPLES + 2 * h
    total = len(grid) + int(fitted)
    for k, (fam, s) in enumerate(grid):
        if progress:
            progress(k, total, fam)
        res.append(Estimate(s, fam, estimate_error(s, motion.t_ns, motion.q, noise3, h, idx,
                                                   cov=cov)))
    # the fitted candidate needs rows enough for its 60 weights (and both cross-fit
    # halves, the later one h rows shorter)
    if fitted:
        if progress:
            progress(len(grid), total, "adaptive, fitted knot weights")
        res.append(fitted_candidate(motion, noise3, h, idx, cov=cov))
    if progress:
        progress(total, total, "done")
    # a candidate with no sample to estimate from (inf, NaN) is no candidate
    res = [e for e in res if math.isfinite(e.rms_deg)]
    res.sort(key=lambda e: e.rms_deg)
    return res


def c_header(settings: str, guard: str, note: str) -> str:
    from . import cheader  # the typed constants, read back from the library's parser
    fam = settings.split()[0]
    return (f"/* Generated by qf-tune (no ground truth): {note}.\n"
            f" * Use: qf_config_parse(&config, QF_TUNED_SETTINGS, NULL), or without the\n"
            f" * parser qf_{fam}_init(&f, &qf_tuned_{fam}_settings). */\n"
            f"#ifndef {guard}\n#define {guard}\n\n"
            f"static const char QF_TUNED_SETTINGS[] = \"{settings}\";\n\n"
            f"{cheader.initialisers(settings, 'qf_tuned')}\n#endif\n")


def write_outputs(results: List[Estimate], prefix: Path, h: int, noise_deg: float) -> dict:
    """All three texts are made (the JSON checked finite) before the first file is
    written; creates PREFIX's folder, not its parents."""
    best = results[0]
    note = (f"look-ahead {h} samples, tracker noise {noise_deg:.3f} deg RMS, estimated error "
            f"{best.rms_deg:.3f} deg")
    paths = {"settings": prefix.with_suffix(".settings"), "header": prefix.with_suffix(".h"),
             "json": prefix.with_suffix(".json")}
    guard = "QF_" + "".join(ch if ch.isalnum() else "_" for ch in prefix.name.upper()) + "_H"
    texts = {"settings": f"# qf-tune: {note}\n{best.settings}\n",
             "header": c_header(best.settings, guard, note),
             "json": json.dumps({"lookahead": h, "noise_deg": noise_deg,
                                 "candidates": [e.__dict__ for e in results]},
                                indent=1, allow_nan=False) + "\n"}
    usable.make_output_dir(prefix.parent)
    for key, path in paths.items():
        path.write_text(texts[key])
    return paths


def lookahead_samples(text: str, motion: qst.Stream) -> int:
    """'2' (samples) or '33ms' (rounded to the motion capture's mean interval)."""
    if text.endswith("ms"):
        return int(round(float(text[:-2]) * 1e-3 / motion.mean_dt))
    return int(text)


def progress_bar():
    """A tqdm bar on stderr for tune(progress=...): what is being estimated, k of N."""
    state = {}

    def progress(done, total, what):
        from tqdm import tqdm

        if "bar" not in state:
            print(f"qf-tune: estimating the error of {total} candidates without truth "
                  f"(one run each, two at look-ahead 0)", file=sys.stderr)
            state["bar"] = tqdm(total=total, desc="qf-tune", unit="cand", file=sys.stderr)
        bar = state["bar"]
        bar.set_postfix_str(what, refresh=False)
        bar.update(done - bar.n)
        if done >= total:
            bar.close()

    return progress


# ---- the measurement of docs/tuning.md ("beyond the thesis") --------------------
TABLE_FAMILIES = ("adaptive", "kalman", "oneeuro")
COST_ROWS = {"adaptive": "adaptive", "kalman": "kalman", "oneeuro": "oneeuro"}
FW_ROWS = {"adaptive": "adaptive16", "kalman": "kalman_cv", "oneeuro": "oneeuro",
           "adaptive, fitted": "adaptive_fit_inc"}  # the form qf-tune writes (FIT_FORM)


def table(conds: Dict[str, dict], lookaheads: Sequence[int] = (0, 1, 2),
          progress=None, say=None) -> List[dict]:
    """Per condition (with truth and a still capture) × look-ahead: both oracles
    (fit on the first half), the qf-tune recommendation (from the still capture
    and the first half of the motion capture, no truth), and each family tuned
    on its grid with the truth of the first half (adaptive: also the knot weights
    fitted to the truth of the first half); all scored against the truth on the
    second half. say(text): told what each step is doing (progress)."""
    rows = []
    verbose = say is not None
    say = say or (lambda text: None)
    for name, c in conds.items():
        if c.get("truth") is None or not c.get("noises"):
            continue
        ev, truth = c["eval"], c["truth"]
        n = len(ev.q)
        half = n // 2
        first = qst.Stream(ev.t_ns[:half], ev.q[:half], ev.name + " first half")
        for h in lookaheads:
            say(f"{name} look-ahead {h}: the oracles (least squares with the truth)")
            orc = qo.fit(ev.q, truth, h)
            fit_idx = np.arange(qd.MAX_TAPS, half - h)
            say(f"{name} look-ahead {h}: qf-tune on the still capture and the first half")
            auto = tune(c["noises"][0], first, h, progress=progress_bar() if verbose else None)
            say(f"{name} look-ahead {h}: every family's grid tuned with the truth")
            best = {}
            grid = candidates(h, 0.0)
            if verbose:
                from tqdm import tqdm

                grid = tqdm(grid, desc="truth-tuned grids", unit="run", file=sys.stderr)
            for fam, s in grid:
                st, out = run_chain(s, ev.t_ns, ev.q)
                ok = st == 0
                e_fit = qo.score(out, truth, h, fit_idx, ok)
                if fam not in best or e_fit < best[fam][0]:
                    best[fam] = (e_fit, s, qo.score(out, truth, h, orc.test_index, ok))
            # the truth-fitted knot filter (same structure as qf-tune's fitted
            # candidate, targets log(q_i⁻¹ g_{i+h}) on the first half), both speed lags
            for lag in (0, 1):
                s = fit_knot_weights(ev.q, h, fit_idx, target=truth, speed_lag=lag).settings()
                st, out = run_chain(s, ev.t_ns, ev.q)
                ok = st == 0
                e_fit = qo.score(out, truth, h, fit_idx, ok)
                if e_fit < best["adaptive"][0]:
                    best["adaptive"] = (e_fit, s, qo.score(out, truth, h, orc.test_index, ok))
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
    bench = {}
    if bench_json and bench_json.is_file():
        bench = {r["filter"]: r for r in json.loads(bench_json.read_text()).get("filters", [])}
    fitted = next((name for name in bench if name.startswith("adaptive knots=")
                   and f"form={FIT_FORM}" in name), None) or next(
        (name for name in bench if name.startswith("adaptive knots=")), None)
    fw = {}
    if bounds and bounds.is_file():
        for ln in bounds.read_text().splitlines():
            p = ln.split()
            if len(p) == 4 and not ln.startswith("#") and p[1] == "O2":
                fw[(p[0], p[2])] = int(p[3])
    for fam in TABLE_FAMILIES + ("adaptive, fitted",):
        parts = []
        row = bench.get(fitted) if fam == "adaptive, fitted" else bench.get(COST_ROWS[fam])
        if row:
            ir = row.get("instructions_per_step")
            parts.append(f"{row['ns_per_sample']:.0f} ns (x86)"
                         + (f", {ir:.0f} instr (x86)" if ir else ""))
        for target in ("m0plus", "m4f"):
            if fam in FW_ROWS and (target, FW_ROWS[fam]) in fw:
                parts.append(f"≤ {fw[(target, FW_ROWS[fam])]} instr ({target})")
        out[fam] = ", ".join(parts) if parts else "–"
    return out


def _label(settings: str) -> str:
    """Family of a settings text; "adaptive, fitted" for explicit knot weights."""
    fam = settings.split()[0]
    return fam + ", fitted" if " knots=" in settings else fam


def _short(settings: str) -> str:
    """A settings text with its weight lists elided (knots and the rest kept)."""
    return " ".join(p.split("=")[0] + "=…" if p.startswith("weights") else p
                    for p in settings.split())


def table_markdown(rows: List[dict], bench_json: Optional[Path] = None,
                   bounds: Optional[Path] = None) -> str:
    head = ["condition", "look-ahead", "linear oracle", "adaptive oracle", "qf-tune (no truth)",
            "÷ linear", "÷ adaptive", "adaptive, tuned", "Kalman, tuned", "1€+pred., tuned"]
    md = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        md.append("| " + " | ".join([
            r["condition"], str(r["lookahead"]), f"{r['linear_oracle_deg']:.4f}",
            f"{r['adaptive_oracle_deg']:.4f}", f"{r['auto_deg']:.4f} ({_label(r['auto_settings'])})",
            f"{r['auto_deg'] / r['linear_oracle_deg']:.3f}",
            f"{r['auto_deg'] / r['adaptive_oracle_deg']:.3f}", f"{r['adaptive_deg']:.4f}",
            f"{r['kalman_deg']:.4f}", f"{r['oneeuro_deg']:.4f}"]) + " |")
    cost = _costs(bench_json, bounds)
    md += ["", "Cost per step (default settings of each family; \"adaptive, fitted\": the "
           "shape qf-tune fits, 4 knots × 15 offsets, speed lag 1; the 1€ row without the "
           "predictor's share; Cortex-M: the bound of port/cortex-m/bounds.txt):", "",
           "| filter | cost per step |", "|---|---|"]
    md += [f"| {fam} | {cost[fam]} |" for fam in TABLE_FAMILIES + ("adaptive, fitted",)]
    md += ["", "Settings picked (qf-tune / truth-tuned adaptive / Kalman / 1€; fitted knot "
           "weights abbreviated, in full in beyond.json):", ""]
    for r in rows:
        md.append(f"* {r['condition']} h={r['lookahead']}: `{_short(r['auto_settings'])}` "
                  f"(estimated {r['auto_estimate_deg']:.4f}°) / `{_short(r['adaptive_settings'])}` / "
                  f"`{r['kalman_settings']}` / `{r['oneeuro_settings']}`")
    return "\n".join(md) + "\n"
