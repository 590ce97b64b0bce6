# SPDX-License-Identifier: MIT
"""The thesis's filter evaluation (§5.1) of one filter on one capture: the library of
`qf-eval` (qfilter.evaluate is its command line).

The filter is the C library's (through the binding, with the settings text of
``qf-replay``); this module only measures:

* **noise reduction %** (§5.1.1, its ten steps): the observed gain
  G_f = P_f/P_m of the angular-velocity spectra of filtered and unfiltered data
  (Welch, as in the design; displacements per sample over the mean interval), clipped at 1 (G_fsupp); squared differences to the
  constraint bands (gain 1 on [0, ω_slope], 0 on [ω_zero, π]); between the bands
  only the excess over the line joining them counts; the RMS over all
  frequencies is ε_f, and p_f = 100·(1 − ε_f/ε_id) with ε_id the same error of
  the identity filter (G = 1): 0 % for the identity, 100 % for a filter whose
  gain is the target.
* **lag** (§5.1.2): the integer shift s minimising the mean squared rotation angle
  between filtered[i] and unfiltered[i − s], refined by the vertex of the
  parabola through the minimum and its neighbours; in samples, negative for
  filters that run ahead (prediction).
* **overshoot** (§5.1.3): the RMS rotation angle (degrees) between the filtered
  signal and the "ideal" signal: the unfiltered capture filtered off-line by a
  non-causal high-order filter designed from the derived gain (a least-squares
  fit of order 32 to the piecewise-linear target of the constraints, run through
  the library's spfir and shifted back by its 16-sample delay).
* **truth_rms_deg**: the RMS rotation angle to the ground truth, when given.

All statistics use the samples whose status is ``ok`` (warm-up, resets and
rejected samples excluded).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from . import capture as qc
from . import fir_design as qd
from . import quat as Q
from . import streams as qst
from . import usable

IDEAL_ORDER = 32  # QF_MAX_TAPS - 1: the highest order the library's spfir runs
STATUS_OK = 0
REJECT_MIN = 4  # statuses 4..8 are reject_*
LAG_SHIFTS = range(-20, 41)


def _binding():
    from . import binding

    return binding


def run_chain(settings: str, t_ns: np.ndarray, q: np.ndarray):
    """The C chain over one stream: (status (N,), q_out (N,4))."""
    qb = _binding()
    st, qo, _ = qb.Chain(settings).run(t_ns, q)
    return st, qo


# ---- metric primitives (pure numpy, tested on known answers) ---------------------
def gain_error(omega: np.ndarray, g_f: np.ndarray, cons: qd.Constraints) -> float:
    """Steps 5–9 of §5.1.1: ε_f, the RMS error of the clipped gain against the
    constraints (in-band: squared difference; between bands: squared excess over
    the line joining the band edges)."""
    g = np.minimum(g_f, 1.0)  # step 5
    band1 = omega <= cons.omega_slope
    band2 = omega >= cons.omega_zero
    between = ~band1 & ~band2
    line = cons.target(omega)
    d = np.zeros_like(g)
    d[band1] = (g[band1] - 1.0) ** 2  # step 6
    d[band2] = g[band2] ** 2
    d[between] = np.maximum(g[between] - line[between], 0.0) ** 2  # step 7
    return float(np.sqrt(np.mean(d)))  # steps 8, 9


def noise_reduction_from_gain(omega, g_f, cons: qd.Constraints) -> float:
    """Step 10: 100·(1 − ε_f/ε_id)."""
    e_id = gain_error(omega, np.ones_like(omega), cons)
    if e_id <= 0:
        return 0.0
    return 100.0 * (1.0 - gain_error(omega, g_f, cons) / e_id)


def lag_samples(out_q: np.ndarray, ref_q: np.ndarray, mask: np.ndarray,
                shifts: Sequence[int] = LAG_SHIFTS, ref_valid: Optional[np.ndarray] = None
                ) -> float:
    """§5.1.2: argmin over s of mean angle²(out[i], ref[i − s]) over the i of `mask`
    whose ref[i − s] is a recorded sample (`ref_valid`; a held dropout would bias
    one side), refined by the vertex of the parabola through the minimum and its
    two neighbours."""
    shifts = list(shifts)
    n = len(out_q)
    if ref_valid is None:
        ref_valid = np.ones(n, dtype=bool)
    idx = np.arange(max(max(shifts), 0), n + min(min(shifts), 0))
    idx = idx[mask[idx]]
    if len(idx) == 0:
        return float("nan")
    ms = []
    for s in shifts:
        sel = idx[ref_valid[idx - s]]
        ms.append(np.mean(Q.angle(out_q[sel], ref_q[sel - s]) ** 2))
    ms = np.array(ms)
    if not np.all(np.isfinite(ms)):  # a shift with no sample to compare: no estimate
        return float("nan")
    k = int(np.argmin(ms))
    lag = float(shifts[k])
    if 0 < k < len(ms) - 1:
        denom = ms[k - 1] - 2 * ms[k] + ms[k + 1]
        if denom > 0:
            lag += 0.5 * (ms[k - 1] - ms[k + 1]) / denom
    return lag


def rms_deg(a, b, mask) -> float:
    if not np.any(mask):
        return float("nan")
    return float(np.degrees(np.sqrt(np.mean(Q.angle(a[mask], b[mask]) ** 2))))


# ---- the evaluation context of one capture ----------------------------------------
@dataclass
class Evaluator:
    """Everything one capture needs, computed once; `evaluate(settings)` per filter."""

    t_ns: np.ndarray
    q: np.ndarray  # as recorded (NaN at dropouts): what the chain is fed
    constraints: qd.Constraints
    segment: int = qd.DEFAULT_SEGMENT
    truth: Optional[np.ndarray] = None  # (N,4) aligned with t_ns, or None
    with_oracle: bool = False  # add the held-out error ÷ the look-ahead-0 oracles (needs truth)

    def __post_init__(self):
        self.valid = np.all(np.isfinite(self.q), axis=1)
        self.q_held = qst.hold_valid(self.q)  # the unfiltered reference, sign-continuous
        self.omega, self.p_m = self._spectrum(self.q_held)
        self.ideal_kernel = qd.target_fit(IDEAL_ORDER, self.constraints)
        # non-causal: the output for sample c appears delay samples later. The shift
        # counts accepted samples, so the ideal runs over the recorded rows only
        # (a dropout row in between would shift rows against samples).
        rows = np.nonzero(self.valid)[0]
        st, qi = run_chain(self.kernel_settings(self.ideal_kernel), self.t_ns[rows],
                           self.q[rows])
        delay = IDEAL_ORDER // 2
        self.ideal = np.full((len(self.q), 4), np.nan)
        self.ideal_ok = np.zeros(len(self.q), dtype=bool)
        if len(rows) > delay:
            self.ideal[rows[:-delay]] = qi[delay:]
            self.ideal_ok[rows[:-delay]] = st[delay:] == STATUS_OK
        self.oracle = None
        if self.truth is not None:
            self.truth = qst.sign_continuous(self.truth / np.linalg.norm(self.truth, axis=1,
                                                                      keepdims=True))
            from . import oracle as qo

            if self.with_oracle:
                try:  # the look-ahead-0 bounds (oracle.py), fitted once per capture
                    self.oracle = qo.fit(self.q, self.truth, 0)
                except ValueError:  # too short for the fit: no oracle columns
                    self.oracle = None

    @staticmethod
    def kernel_settings(kernel) -> str:
        return "spfir kernel=" + ",".join(f"{v:.9g}" for v in kernel)

    def _spectrum(self, q: np.ndarray):
        """Angular-velocity spectrum over the rows where the input was valid, the
        displacements divided by the mean interval: the filters act per sample, and a
        division by each jittering Δt_j would modulate the filtered signal with the
        clock's jitter (broadband power no per-sample filter removes: with the
        synthetic 25–40 Hz clock the ideal filter's observed gain would exceed 1 at
        high frequencies and score 26 % instead of 99.8 %)."""
        return qd.velocity_spectrum(self.t_ns[self.valid], q[self.valid], self.segment,
                                    mean_interval=True)

    def metrics(self, status: np.ndarray, out_q: np.ndarray) -> dict:
        ok = (status == STATUS_OK) & self.valid
        _, p_f = self._spectrum(out_q)
        g_f = p_f / np.maximum(self.p_m, 1e-300)
        res = {
            "noise_reduction_pct": noise_reduction_from_gain(self.omega, g_f, self.constraints),
            "lag_samples": lag_samples(out_q, self.q_held, ok, ref_valid=self.valid),
            "overshoot_deg": rms_deg(out_q, np.nan_to_num(self.ideal), ok & self.ideal_ok),
        }
        if self.truth is not None:
            res["truth_rms_deg"] = rms_deg(out_q, self.truth, ok)
        if self.oracle is not None:
            from . import oracle as qo

            held = qo.score(out_q, self.truth, 0, self.oracle.test_index, ok)
            res["heldout_truth_rms_deg"] = held
            res.update(qo.relative(held, self.oracle))
        return res

    def evaluate(self, settings: str) -> dict:
        status, out_q = run_chain(settings, self.t_ns, self.q)
        return self.metrics(status, out_q)


def align_truth(t_ns: np.ndarray, truth: qc.Capture, tol_ns: int = 500_000,
                name: str = "the truth file") -> np.ndarray:
    """Truth rows at the capture's times (nearest within tol_ns; error otherwise)."""
    tt = truth.t_ns
    if len(tt) == 0:
        raise usable.Unusable(f"{name}: no records")
    usable.check_times(tt, name)
    if len(tt) == 1:
        j = np.zeros(len(t_ns), dtype=np.int64)
    else:
        j = np.clip(np.searchsorted(tt, t_ns), 1, len(tt) - 1)
        # |a - b| of int64 times as float64: no overflow for far-apart times
        d0 = np.abs(tt[j - 1].astype(np.float64) - t_ns)
        d1 = np.abs(tt[j].astype(np.float64) - t_ns)
        j = np.where(d0 <= d1, j - 1, j)
    if np.any(np.abs(tt[j].astype(np.float64) - t_ns) > tol_ns):
        raise usable.Unusable(f"{name}: no sample at some capture times")
    q = truth.q[j, 0]
    if not np.all(qst.usable_rows(q)):
        raise usable.Unusable(f"{name}: non-finite or zero quaternions at some capture "
                              "times")
    return q


def residual_noise(t_ns: np.ndarray, q: np.ndarray, truth: np.ndarray) -> qst.Stream:
    """truth⁻¹·measured: a noise-only stream at the capture's times (when the truth
    is known, the spectrum of the noise is that of this residual)."""
    qh = qst.hold_valid(q)
    tr = truth / np.linalg.norm(truth, axis=1, keepdims=True)
    return qst.Stream(t_ns, Q.between(tr, qh), "residual")
