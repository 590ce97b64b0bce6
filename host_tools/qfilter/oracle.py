# SPDX-License-Identifier: MIT
"""Oracle bounds: the best causal filters one could fit with the ground truth in hand.

For a capture with ground truth this module fits, by least squares,

* the **linear oracle**: the best time-invariant causal FIR on tangent-space
  offsets. Per sample i the features are the offsets of the last N samples
  relative to the newest, x_k = log(q_i⁻¹ q_{i−k}) for k = 1..N−1 (x_0 = 0 carries
  nothing), and the target is the truth at look-ahead h relative to the newest,
  y = log(q_i⁻¹ g_{i+h}). One scalar weight per lag, shared by the three axes
  (the filter must not prefer a direction): y ≈ Σ_k w_k x_k, and the estimate is
  q_i · exp(Σ_k w_k x_k). This family contains the Lee–Shin FIR with any kernel
  (thesis eq. 3.10–3.12, expanded about the newest sample instead of the centre)
  and any velocity extrapolation over the same window (§4.3.2), so no tuned
  linear filter of this support can beat it on the samples it was fitted on.
* the **speed-adaptive oracle**: the same fit done separately per band of the
  recent measured angular speed s_i = 2·|log(q_i⁻¹ q_{i−M})|/M (rad/sample over
  the last M samples, from the measurements only: a causal filter can compute
  it); band edges are quantiles of s on the fit half.

Both are fitted on the first half of the capture and scored (RMS rotation angle
to g_{i+h}, degrees) on the second half, so they are bounds a filter tuned
elsewhere can approach, not in-sample minima. `score` gives any filter's
held-out error at the same look-ahead on the same samples, and `relative` the
ratios a user reads as "how far from the best possible".
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np

from . import quat as Q
from . import streams as qst

DEFAULT_TAPS = 16
DEFAULT_BANDS = 4
DEFAULT_SPEED_WINDOW = 4


def offsets(q: np.ndarray, taps: int) -> np.ndarray:
    """(n, taps−1, 3): x_k = log(q_i⁻¹ q_{i−k}), k = 1..taps−1; rows i < taps−1 use q_0
    for the missing history (they are never scored)."""
    n = len(q)
    out = np.zeros((n, taps - 1, 3))
    qi_inv = Q.conj(q)
    for k in range(1, taps):
        idx = np.maximum(np.arange(n) - k, 0)
        out[:, k - 1] = Q.log(Q.mul(qi_inv, q[idx]))
    return out


def speeds(q: np.ndarray, window: int = DEFAULT_SPEED_WINDOW) -> np.ndarray:
    """Recent measured angular speed, rad/sample: 2·|log(q_i⁻¹ q_{i−M})|/M."""
    idx = np.maximum(np.arange(len(q)) - window, 0)
    return 2.0 * np.linalg.norm(Q.log(Q.between(q, q[idx])), axis=1) / window


def lagged_speeds(q: np.ndarray, window: int, lag: int = 0) -> np.ndarray:
    """The adaptive filter's speed with speed_lag=L, rad/sample:
    2·|log(q_{i−L}⁻¹ q_{i−L−M})|/M (L = 0 is `speeds`)."""
    n = len(q)
    a = q[np.maximum(np.arange(n) - lag, 0)]
    b = q[np.maximum(np.arange(n) - lag - window, 0)]
    return 2.0 * np.linalg.norm(Q.log(Q.between(a, b)), axis=1) / window


def hats(s: np.ndarray, knots: np.ndarray) -> np.ndarray:
    """(len(s), K) hat functions φ_j(s) of the knots: piecewise linear, a partition of
    unity, constant beyond the end knots — the adaptive filter's weight interpolation
    A(s) = Σ_j φ_j(s) A^(j) (docs/filters.md)."""
    s = np.asarray(s, dtype=float)
    kn = np.asarray(knots, dtype=float)
    phi = np.zeros((len(s), len(kn)))
    if len(kn) == 1:
        phi[:, 0] = 1.0
        return phi
    seg = np.clip(np.searchsorted(kn, s, side="right") - 1, 0, len(kn) - 2)
    span = kn[seg + 1] - kn[seg]
    t = np.where(span > 0, np.clip((s - kn[seg]) / np.where(span > 0, span, 1.0), 0, 1),
                 (s >= kn[seg]).astype(float))
    rows = np.arange(len(s))
    phi[rows, seg] += 1.0 - t
    phi[rows, seg + 1] += t
    return phi


def knot_design(x: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Regression matrix (3m, K·L) of the knot weights: the features φ_j(s_i)·x_{i,k},
    one row per sample and axis (one weight per (knot, lag) shared by the axes)."""
    f = phi[:, :, None, None] * x[:, None, :, :]  # (m, K, L, 3)
    return np.transpose(f, (0, 3, 1, 2)).reshape(-1, phi.shape[1] * x.shape[1])


def solve_ridge(gram: np.ndarray, cross: np.ndarray, ridge: float) -> np.ndarray:
    """(G + λ I)⁻¹ c with λ = ridge · mean diagonal of G (scale-free)."""
    lam = ridge * float(np.trace(gram)) / len(gram)
    return np.linalg.solve(gram + lam * np.eye(len(gram)), cross)


def _fit(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Least squares of y (m,3) on x (m,K,3) with one weight per k for all axes."""
    a = np.transpose(x, (0, 2, 1)).reshape(-1, x.shape[1])
    w, *_ = np.linalg.lstsq(a, y.reshape(-1), rcond=None)
    return w


def _apply(q: np.ndarray, x: np.ndarray, w: np.ndarray) -> np.ndarray:
    return Q.mul(q, Q.exp(np.einsum("nkc,k->nc", x, w)))


@dataclass
class Oracle:
    """Both oracles of one capture at one look-ahead (fit on the first half)."""

    h: int
    taps: int
    linear_weights: np.ndarray
    band_edges: np.ndarray  # inner speed thresholds, rad/sample (bands − 1)
    band_weights: np.ndarray  # (bands, taps − 1)
    test_index: np.ndarray  # the scored samples i (targets g_{i+h})
    linear_deg: float
    adaptive_deg: float
    estimates: Dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    def to_dict(self) -> dict:
        return {"lookahead": self.h, "taps": self.taps, "linear_deg": self.linear_deg,
                "adaptive_deg": self.adaptive_deg,
                "linear_weights": self.linear_weights.tolist(),
                "band_edges_rad_per_sample": self.band_edges.tolist(),
                "band_weights": self.band_weights.tolist()}


def split_index(n: int, taps: int, h: int, valid: Optional[np.ndarray] = None):
    """(fit, test) sample indices: full history, a truth at i+h, halves of the span."""
    idx = np.arange(taps - 1, n - h)
    if valid is not None:
        idx = idx[valid[idx]]
    half = n // 2
    return idx[idx + h < half], idx[idx >= half]


def fit(q_meas: np.ndarray, truth: np.ndarray, h: int = 0, taps: int = DEFAULT_TAPS,
        bands: int = DEFAULT_BANDS, speed_window: int = DEFAULT_SPEED_WINDOW,
        valid: Optional[np.ndarray] = None) -> Oracle:
    """Fit both oracles on the first half, score them on the second.
    q_meas: (n,4) as recorded (NaN rows = dropouts, held like the guard holds them);
    truth: (n,4) aligned with q_meas."""
    if taps < 2:
        raise ValueError("the oracle needs at least 2 taps")
    if valid is None:
        valid = np.all(np.isfinite(q_meas), axis=1)
    q = qst.hold_valid(q_meas)
    g = qst.sign_continuous(truth / np.linalg.norm(truth, axis=1, keepdims=True))
    n = len(q)
    fit_i, test_i = split_index(n, max(taps, speed_window + 1), h, valid)
    if len(fit_i) < 4 * taps or len(test_i) == 0:
        raise ValueError("capture too short for the oracle fit")
    x = offsets(q, taps)
    y = Q.log(Q.between(q, g[np.minimum(np.arange(n) + h, n - 1)]))
    w_lin = _fit(x[fit_i], y[fit_i])
    s = speeds(q, speed_window)
    edges = np.quantile(s[fit_i], np.linspace(0, 1, bands + 1)[1:-1])
    band = np.searchsorted(edges, s)
    w_band = np.zeros((bands, taps - 1))
    for b in range(bands):
        sel = fit_i[band[fit_i] == b]
        # an empty band (ties in s) falls back to the linear fit
        w_band[b] = _fit(x[sel], y[sel]) if len(sel) >= taps else w_lin
    est_lin = _apply(q, x, w_lin)
    est_ad = Q.mul(q, Q.exp(np.einsum("nkc,nk->nc", x, w_band[band])))
    target = g[np.minimum(np.arange(n) + h, n - 1)]

    def rms(est):
        return float(np.degrees(np.sqrt(np.mean(Q.angle(est[test_i], target[test_i]) ** 2))))

    return Oracle(h, taps, w_lin, edges, w_band, test_i, rms(est_lin), rms(est_ad),
                  {"linear": est_lin, "adaptive": est_ad})


def score(out_q: np.ndarray, truth: np.ndarray, h: int, index: np.ndarray,
          ok: Optional[np.ndarray] = None) -> float:
    """A filter's held-out RMS error (deg) to the truth at look-ahead h: out[i] against
    truth[i+h] over `index` (restricted to ok[i] when given)."""
    g = truth / np.linalg.norm(truth, axis=1, keepdims=True)
    idx = index[index + h < len(g)]
    if ok is not None:
        idx = idx[ok[idx]]
    if len(idx) == 0:
        return float("nan")
    return float(np.degrees(np.sqrt(np.mean(Q.angle(out_q[idx], g[idx + h]) ** 2))))


def relative(err_deg: float, oracle: Oracle) -> Dict[str, float]:
    """A filter's error as a multiple of each oracle's (1.0 = as good as the bound)."""
    return {"vs_linear_oracle": err_deg / oracle.linear_deg if oracle.linear_deg > 0
            else float("inf"),
            "vs_adaptive_oracle": err_deg / oracle.adaptive_deg if oracle.adaptive_deg > 0
            else float("inf")}


def table(q_meas: np.ndarray, truth: np.ndarray, lookaheads: List[int] = (0, 1, 2),
          taps: int = DEFAULT_TAPS, bands: int = DEFAULT_BANDS) -> Dict[int, Oracle]:
    return {h: fit(q_meas, truth, h, taps, bands) for h in lookaheads}
