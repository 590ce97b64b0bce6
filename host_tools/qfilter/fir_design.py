# SPDX-License-Identifier: MIT
"""An FIR kernel for the tangent-space filter from captures (thesis §4.2): the library
of `qf-design` (qfilter.design is its command line).

From noise-only captures n (the tracked object held still) and signal+noise
captures c (the object moved) this module estimates the desired filter gain and
fits a kernel to it:

1. Angular velocity per axis, full angle: ω_j = 2·log(q_j⁻¹ q_{j+1}) / Δt_j (rad/s),
   the linearisation of §4.1.4 (the sign of q is made continuous first, §3.2).
2. Welch power spectra of the three axes, summed; the frequency axis in
   rad/sample (0..π). Captures with different mean sample intervals are put on
   the same physical frequency by scaling the frequency axis in proportion
   (§4.1.4): N is read at ω·Δt̄_n/Δt̄_c on the signal capture's grid.
3. G(ω) = 1 − N(ω)/C(ω) (eq. 4.2), normalised to [0, 1] (step 4), averaged over
   every (signal, noise) pair (step 5).
4. Refinement ("Refining the filter"): ω_cut where G first drops below 0.5
   (−3 dB), a straight line fitted to G on [0, ω_cut], ω_slope where the line
   drops below 1, ω_zero where it reaches 0; the constraints are gain 1 on
   [0, ω_slope] and gain 0 on [ω_zero, π].
5. Kernels of a chosen order: Parks–McClellan (scipy.signal.remez) on the
   constraints ("constrained", circles of fig 4.12) or on the measured G
   directly ("direct", squares), the binomial kernel (diamonds), and the
   truncated asymmetric kernels of §4.3.1 (the first K+1 taps of an order-1.5K
   design, renormalised).

The Welch segment length changes the estimate (128/256/512 give visibly
different order-4 kernels on the same data): it is an option, and
``--compare-segments`` designs with each and plots the difference.

Outputs: PREFIX.json (spectra, gain, constraints, kernels), PREFIX.settings
(settings text for ``qf-replay --config`` and ``qf_config_parse``), PREFIX.h (a
C header with the same text and the kernel as a float array), PNG plots.
The kernel is the only thing designed here; filtering is the C library's.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional, Sequence, Tuple

import numpy as np
from scipy import signal

from . import quat as Q
from . import usable
from .streams import Stream, hold_valid, usable_rows

SEGMENTS = (128, 256, 512)
DEFAULT_SEGMENT = 256
MIN_SEGMENT = 16  # the shortest Welch segment (9 frequency bins; refine() needs a few)
MAX_TAPS = 33  # QF_MAX_TAPS of include/qfilter/types.h


def check_stream(s: Stream, min_valid: int = MIN_SEGMENT + 1) -> None:
    """Refuse a stream a spectrum cannot be estimated from (usable.Unusable): fewer than
    `min_valid` recorded samples (MIN_SEGMENT angular velocities), or sample times
    that do not increase."""
    name = s.name or "capture"
    n_ok = int(np.sum(usable_rows(s.q)))
    if n_ok < min_valid:
        what = "no records" if len(s.q) == 0 else f"{n_ok} usable samples of {len(s.q)}"
        raise usable.Unusable(f"{name}: {what}; at least {min_valid} are needed")
    usable.check_times(s.t_ns, name)


def angular_velocity(t_ns: np.ndarray, q: np.ndarray, mean_interval: bool = False
                     ) -> np.ndarray:
    """Full-angle angular velocity per axis, 2·log(q_j⁻¹ q_{j+1})/Δt_j (rad/s), (N−1, 3).
    mean_interval: divide by the mean Δt instead (the displacement per sample)."""
    q = hold_valid(q)
    rel = Q.between(q[:-1], q[1:])
    dt = np.diff(np.asarray(t_ns, dtype=np.int64)) * 1e-9
    if mean_interval:
        dt = np.full_like(dt, np.mean(dt))
    return 2.0 * Q.log(rel) / dt[:, None]


def velocity_spectrum(t_ns, q, segment: int = DEFAULT_SEGMENT, mean_interval: bool = False):
    """Welch power spectrum of the angular velocity, summed over the three axes.
    Returns (omega in rad/sample 0..π, power)."""
    v = angular_velocity(t_ns, q, mean_interval)
    if len(v) < MIN_SEGMENT or segment < MIN_SEGMENT:
        raise usable.Unusable(f"{len(v)} angular velocities, Welch segment {segment}: the "
                              f"spectrum needs at least {MIN_SEGMENT} of each")
    nper = min(segment, len(v))
    om, p = signal.welch(v, fs=2 * np.pi, nperseg=nper, axis=0, detrend="constant")
    return om, p.sum(axis=1)


def interval_spectrum(t_ns, segment: int = DEFAULT_SEGMENT):
    """Welch spectrum of the sample-interval changes ΔΔT (figs 4.8/4.9, left)."""
    ddt = np.diff(np.diff(np.asarray(t_ns, dtype=np.int64)) * 1e-9)
    if len(ddt) < 8:
        return np.array([0.0]), np.array([0.0])
    om, p = signal.welch(ddt, fs=2 * np.pi, nperseg=min(segment, len(ddt)))
    return om, p


def rescaled(omega_from, power_from, dt_from, omega_to, dt_to):
    """A spectrum read at the same physical frequencies on another capture's
    rad/sample grid (§4.1.4): ω_to/Δt_to = ω_from/Δt_from."""
    return np.interp(omega_to * dt_from / dt_to, omega_from, power_from)


def pair_gain(c: Stream, n: Stream, segment: int, mean_interval: bool = False):
    """Steps 1–4 of §4.2.2 for one pair: (omega, C, N on C's grid, G normalised)."""
    om, pc = velocity_spectrum(c.t_ns, c.q, segment, mean_interval)
    omn, pn = velocity_spectrum(n.t_ns, n.q, segment, mean_interval)
    pn_on_c = rescaled(omn, pn, n.mean_dt, om, c.mean_dt)
    g = 1.0 - pn_on_c / np.maximum(pc, 1e-300)
    g = g - g.min()
    g = g / g.max() if g.max() > 0 else g
    return om, pc, pn_on_c, g


# ---- constraints -------------------------------------------------------------
@dataclass
class Constraints:
    """The refined gain model: gain 1 on [0, ω_slope], 0 on [ω_zero, π] (rad/sample)."""

    omega_cut: float
    omega_slope: float
    omega_zero: float
    line: Tuple[float, float]  # intercept, slope of the fit on [0, ω_cut]

    def bands(self) -> List[dict]:
        return [{"omega": [0.0, self.omega_slope], "gain": [1.0, 1.0]},
                {"omega": [self.omega_zero, math.pi], "gain": [0.0, 0.0]}]

    def target(self, omega: np.ndarray) -> np.ndarray:
        """The piecewise-linear target: 1, the line between the band edges, 0."""
        return np.interp(omega, [0.0, self.omega_slope, self.omega_zero, math.pi],
                         [1.0, 1.0, 0.0, 0.0])

    def to_dict(self) -> dict:
        return {"omega_cut": self.omega_cut, "omega_slope": self.omega_slope,
                "omega_zero": self.omega_zero, "line": list(self.line), "bands": self.bands()}

    @classmethod
    def from_dict(cls, d: dict) -> "Constraints":
        return cls(d["omega_cut"], d["omega_slope"], d["omega_zero"], tuple(d["line"]))


MIN_BAND = 0.02  # rad/sample: keeps the two bands and the transition non-empty


def refine(omega: np.ndarray, gain: np.ndarray) -> Constraints:
    """§4.2.2 "Refining the filter", steps 1–5."""
    below = np.nonzero(gain < 0.5)[0]
    k = int(below[0]) if len(below) else len(omega) - 1
    k = max(k, 1)
    omega_cut = float(omega[k])
    b, a = np.polyfit(omega[: k + 1], gain[: k + 1], 1)  # slope, intercept
    if b >= 0:  # no fall below the -3 dB point: the line cannot reach 0
        omega_slope, omega_zero = omega_cut, math.pi
    else:
        omega_slope = (1.0 - a) / b if a > 1.0 else 0.0
        omega_zero = -a / b
    omega_zero = float(np.clip(omega_zero, 2 * MIN_BAND, math.pi - MIN_BAND))
    omega_slope = float(np.clip(omega_slope, 0.0, omega_zero - MIN_BAND))
    return Constraints(omega_cut, omega_slope, omega_zero, (float(a), float(b)))


# ---- kernels -----------------------------------------------------------------
def _normalise(h) -> np.ndarray:
    h = np.asarray(h, dtype=np.float64)
    total = h.sum()
    if not (np.isfinite(total) and abs(total) > 1e-12):
        raise usable.Unusable("a kernel's taps sum to 0 (no gain at frequency 0 to fit)")
    return h / total


def remez_constrained(order: int, cons: Constraints) -> np.ndarray:
    """Parks–McClellan fit of order `order` (order+1 taps) to the constraints."""
    return _normalise(constrained_fit(order, cons)[0])


def constrained_fit(order: int, cons: Constraints):
    """(taps, method): Parks–McClellan when the exchange converges; otherwise (narrow
    transition at a high order) the least-squares fit to the same piecewise-linear
    target (scipy.signal.firls, or firwin2 for an even tap count)."""
    pass_edge = max(cons.omega_slope, 1e-3)
    try:
        h = signal.remez(order + 1, [0.0, pass_edge, cons.omega_zero, math.pi], [1.0, 0.0],
                         fs=2 * math.pi, maxiter=200)
        if np.all(np.isfinite(h)) and abs(np.sum(h)) > 1e-6:
            return h, "remez"
    except ValueError:
        pass
    if (order + 1) % 2:
        h = signal.firls(order + 1, [0.0, pass_edge, pass_edge, cons.omega_zero, cons.omega_zero,
                                     math.pi], [1, 1, 1, 0, 0, 0], fs=2 * math.pi)
        return h, "firls"
    h = signal.firwin2(order + 1, [0.0, pass_edge, cons.omega_zero, math.pi], [1, 1, 0, 0],
                       fs=2 * math.pi)
    return h, "firwin2"


def target_fit(order: int, cons: Constraints) -> np.ndarray:
    """A least-squares fit (scipy.signal.firls, even order) to the whole piecewise-
    linear target, the line between the bands included: the "ideal" filter of
    §5.1.3 (Parks–McClellan leaves the transition free, where a high-order fit
    may overshoot the line the noise-reduction measure penalises)."""
    if order % 2:
        raise ValueError("target_fit needs an even order (odd tap count)")
    pass_edge = max(cons.omega_slope, 1e-3)
    h = signal.firls(order + 1, [0.0, pass_edge, pass_edge, cons.omega_zero, cons.omega_zero,
                                 math.pi], [1, 1, 1, 0, 0, 0], fs=2 * math.pi)
    return _normalise(h)


def remez_direct(order: int, omega: np.ndarray, gain: np.ndarray, nbands: int = 12) -> np.ndarray:
    """Parks–McClellan fit to the measured G itself (squares of fig 4.12): G is
    approximated by `nbands` constant bands (remez takes piecewise constant
    specifications) separated by small don't-care gaps."""
    edges = np.linspace(0.0, math.pi, nbands + 1)
    gap = 0.15 * (edges[1] - edges[0])
    bands, desired = [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (omega >= lo) & (omega <= hi)
        bands += [lo + (gap if lo > 0 else 0.0), hi - (gap if hi < math.pi else 0.0)]
        desired.append(float(np.mean(gain[sel])) if np.any(sel) else 0.0)
    try:
        h = signal.remez(order + 1, bands, desired, fs=2 * math.pi, maxiter=200)
        if np.all(np.isfinite(h)) and abs(np.sum(h)) > 1e-6:
            return _normalise(h)
    except ValueError:
        pass
    # no convergence: the least-squares fit to the same band values (odd tap count)
    if (order + 1) % 2 == 0:
        raise ValueError("the direct design did not converge (try an even order)")
    h = signal.firls(order + 1, bands, np.repeat(desired, 2), fs=2 * math.pi)
    return _normalise(h)


def binomial(order: int) -> np.ndarray:
    return np.array([math.comb(order, k) for k in range(order + 1)], dtype=np.float64) / 2.0**order


def truncated_asymmetric(k: int, full: np.ndarray) -> Tuple[np.ndarray, int]:
    """§4.3.1: the first k+1 taps of an order-1.5k kernel `full`, renormalised; the
    original centre (tap ⌈0.75k⌉) stays the output sample, so R = k − ⌈0.75k⌉."""
    if len(full) != 3 * k // 2 + 1:
        raise ValueError("truncated_asymmetric needs the order-1.5k kernel")
    past = -(-3 * k // 4)
    return _normalise(full[: k + 1]), k - past


def frequency_response(h: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """|H(ω)| of a kernel (amplitude; the design fits |H| to G as in fig 4.12)."""
    _, resp = signal.freqz(h, worN=omega)
    return np.abs(resp)


# ---- the whole design ----------------------------------------------------------
@dataclass
class Design:
    segment: int
    order: int
    omega: np.ndarray
    gain: np.ndarray  # averaged measured gain G
    constraints: Constraints
    kernels: dict  # name -> {"taps": [...], "future": R or -1}
    pairs: list = field(default_factory=list)  # per pair: names, C, N, G
    chosen: str = "constrained"
    mean_interval: bool = False  # velocities over the mean Δt instead of each Δt_j

    def settings_text(self, name: Optional[str] = None) -> str:
        k = self.kernels[name or self.chosen]
        text = "spfir kernel=" + ",".join(f"{v:.9g}" for v in k["taps"])
        if k["future"] >= 0:
            text += f" future={k['future']}"
        return text

    def to_dict(self) -> dict:
        return {
            "segment": self.segment, "order": self.order, "chosen": self.chosen,
            "mean_interval": self.mean_interval,
            "settings": self.settings_text(),
            "constraints": self.constraints.to_dict(),
            "kernels": self.kernels,
            "omega": self.omega.tolist(), "gain": self.gain.tolist(),
            "pairs": [{"signal": p["signal"], "noise": p["noise"], "gain": p["gain"].tolist()}
                      for p in self.pairs],
        }


def design(signals: Sequence[Stream], noises: Sequence[Stream], order: int = 4,
           segment: int = DEFAULT_SEGMENT, asymmetric: int = 4, chosen: str = "constrained",
           mean_interval: bool = False) -> Design:
    """§4.2.2 on every (signal, noise) pair, averaged, refined, fitted."""
    if not signals or not noises:
        raise ValueError("design needs at least one signal+noise and one noise-only capture")
    for s in list(signals) + list(noises):
        check_stream(s)
    pairs = []
    omega = None
    gains = []
    for c in signals:
        for n in noises:
            om, pc, pn, g = pair_gain(c, n, segment, mean_interval)
            if omega is None:
                omega = om
            # pairs from captures of other lengths: onto the first pair's grid
            g_common = np.interp(omega, om, g)
            gains.append(g_common)
            pairs.append({"signal": c.name, "noise": n.name, "omega": om, "C": pc, "N": pn,
                          "gain": g_common})
    gain = np.mean(gains, axis=0)
    if not np.all(np.isfinite(gain)) or not np.any(gain > 0):
        raise usable.Unusable("no frequency where the signal captures have more power than the "
                              "noise captures: no gain to design")
    cons = refine(omega, gain)
    kernels = {
        "constrained": {"taps": remez_constrained(order, cons).tolist(), "future": -1},
        "direct": {"taps": remez_direct(order, omega, gain).tolist(), "future": -1},
        "binomial": {"taps": binomial(order).tolist(), "future": -1},
    }
    full_order = 3 * asymmetric // 2
    if asymmetric >= 2 and asymmetric % 2 == 0 and full_order + 1 <= MAX_TAPS:
        a, r = truncated_asymmetric(asymmetric, remez_constrained(full_order, cons))
        kernels["asymmetric"] = {"taps": a.tolist(), "future": r}
        b, rb = truncated_asymmetric(asymmetric, binomial(full_order))
        kernels["asymmetric_binomial"] = {"taps": b.tolist(), "future": rb}
    if chosen not in kernels:
        raise ValueError(f"unknown kernel {chosen!r} (one of {', '.join(kernels)})")
    names = ", ".join(s.name or "capture" for s in list(signals) + list(noises))
    usable.require_finite({"gain": gain, "constraints": cons.to_dict(), "kernels": kernels},
                          f"from {names} (the spectra are not finite: too few or too "
                          "irregular samples)")
    return Design(segment, order, omega, gain, cons, kernels, pairs, chosen, mean_interval)


def design_from_dict(d: dict) -> Design:
    return Design(d["segment"], d["order"], np.array(d["omega"]), np.array(d["gain"]),
                  Constraints.from_dict(d["constraints"]), d["kernels"], [], d["chosen"])


def c_header(des: Design, guard: str = "QF_DESIGNED_SETTINGS_H") -> str:
    k = des.kernels[des.chosen]
    taps = ", ".join(f"{v:.9g}f" for v in k["taps"])
    c = des.constraints
    return (
        f"/* Generated by qf-design (thesis §4.2.2): {des.chosen} kernel of order {des.order},\n"
        f" * Welch segment {des.segment}, constraints gain 1 on [0, {c.omega_slope:.4f}] and\n"
        f" * gain 0 on [{c.omega_zero:.4f}, pi] rad/sample (-3 dB at {c.omega_cut:.4f}).\n"
        f" * Use: qf_config_parse(&config, QF_DESIGNED_SETTINGS, NULL), or without the\n"
        f" * parser qf_spfir_init(&f, &qf_designed_spfir_settings). */\n"
        f"#ifndef {guard}\n#define {guard}\n\n"
        f"#define QF_DESIGNED_TAPS {len(k['taps'])}\n"
        f"#define QF_DESIGNED_FUTURE {k['future']} /* -1: symmetric */\n"
        f"static const float QF_DESIGNED_KERNEL[QF_DESIGNED_TAPS] = {{{taps}}};\n"
        f"static const char QF_DESIGNED_SETTINGS[] = \"{des.settings_text()}\";\n\n"
        f"{_typed(des.settings_text(), 'qf_designed')}\n"
        f"#endif\n")


def _typed(settings: str, prefix: str) -> str:
    from . import cheader  # loads the library (its parser gives the values)
    return cheader.initialisers(settings, prefix)


def write_outputs(des: Design, prefix: Path) -> dict:
    """PREFIX.json, .settings, .h; all texts are made (and the JSON checked finite)
    before the first file is written; creates PREFIX's folder, not its parents."""
    paths = {"json": prefix.with_suffix(".json"), "settings": prefix.with_suffix(".settings"),
             "header": prefix.with_suffix(".h")}
    guard = "QF_" + "".join(ch if ch.isalnum() else "_" for ch in prefix.name.upper()) + "_H"
    texts = {"json": json.dumps(des.to_dict(), indent=1, allow_nan=False) + "\n",
             "settings": "# qf-design: %s kernel, order %d, Welch segment %d\n%s\n"
                         % (des.chosen, des.order, des.segment, des.settings_text()),
             "header": c_header(des, guard)}
    usable.make_output_dir(prefix.parent)
    for key, path in paths.items():
        path.write_text(texts[key])
    return paths


# ---- plots ---------------------------------------------------------------------
def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_spectra(des: Design, signals, noises, path: Path) -> None:
    """Figs 4.8/4.9: ΔΔT and angular-velocity spectra (dB) over ω/π. A stream sampled
    at a constant interval has no ΔΔT spectrum: when no stream has one, the figure is
    the velocity spectra alone (and says so), not a column of empty panels."""
    plt = _plt()
    streams = list(signals) + list(noises)
    noise_ids = {id(s) for s in noises}
    dtt = [interval_spectrum(s.t_ns, des.segment) for s in streams]
    jitter = [bool(np.max(p) > 0) for _, p in dtt]
    ncol = 2 if any(jitter) else 1
    fig, axes = plt.subplots(len(streams), ncol, figsize=(4.8 * ncol + 0.6, 2.2 * len(streams)
                                                         + 0.4), squeeze=False)
    for row, s, (om, p), jit in zip(axes, streams, dtt, jitter):
        if ncol == 2:
            if jit:
                row[0].plot(om / np.pi, 10 * np.log10(np.maximum(p, np.max(p) * 1e-12)), lw=1)
            else:
                row[0].text(0.5, 0.5, "constant sample interval: ΔΔT = 0", ha="center",
                            va="center", transform=row[0].transAxes, fontsize=8)
            row[0].set_ylabel("dB")
            row[0].set_title(f"ΔΔT (sample-interval jitter) {s.name}", fontsize=8)
        om, p = velocity_spectrum(s.t_ns, s.q, des.segment, des.mean_interval)
        ax = row[-1]
        ax.plot(om / np.pi, 10 * np.log10(np.maximum(p, 1e-300)), lw=1,
                color="C1" if id(s) in noise_ids else "C0")
        ax.set_ylabel("dB")
        ax.set_title(("V (noise only) " if id(s) in noise_ids else "V (signal+noise) ") + s.name,
                     fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("ω/π (rad/sample)")
    note = (("Sample-interval (ΔΔT) and angular-velocity (V) spectra" if ncol == 2 else
             "Angular-velocity spectra V") + f", Welch segment {des.segment}."
            + ("" if ncol == 2 else " Every stream has a constant sample\ninterval, so the "
               "ΔΔT spectra of figs 4.8/4.9 are zero and not drawn."))
    fig.suptitle(note, fontsize=8)
    fig.tight_layout(rect=(0, 0, 1, 1 - (0.3 if ncol == 1 else 0.15) / fig.get_figheight()))
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_gains(des: Design, path: Path) -> None:
    """Fig 4.12: measured mean gain, constraints, designed gains."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    om = des.omega
    for p in des.pairs:
        ax.plot(om / np.pi, p["gain"], color="0.8", lw=0.7)
    ax.plot(om / np.pi, des.gain, "k-", lw=1.5, label="measured G (mean)")
    c = des.constraints
    for band in c.bands():
        ax.plot(np.array(band["omega"]) / np.pi, band["gain"], "k*-", lw=2.5, ms=8)
    ax.plot([c.omega_slope / np.pi, c.omega_zero / np.pi], [1, 0], "k*:", lw=1)
    markers = {"direct": "s", "constrained": "o", "binomial": "D", "asymmetric": "^"}
    fine = np.linspace(0, np.pi, 256)
    for name, mk in markers.items():
        if name in des.kernels:
            h = np.array(des.kernels[name]["taps"])
            ax.plot(fine / np.pi, frequency_response(h, fine), marker=mk, markevery=16, lw=1,
                    label=f"{name} (order {len(h) - 1})")
    ax.set_xlabel("ω/π (rad/sample)")
    ax.set_ylabel("gain")
    ax.set_ylim(-0.05, 1.15)
    ax.legend(fontsize=8)
    ax.set_title(f"gain designs, Welch segment {des.segment}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_kernels(des: Design, path: Path) -> None:
    """Fig 4.13: the order-`order` kernels."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 3.6))
    markers = {"direct": "s", "constrained": "o", "binomial": "D", "asymmetric": "^"}
    for name, mk in markers.items():
        if name in des.kernels:
            h = np.array(des.kernels[name]["taps"])
            r = des.kernels[name]["future"]
            r = (len(h) - 1) // 2 if r < 0 else r
            ax.plot(np.arange(len(h)) - (len(h) - 1 - r), h, marker=mk, label=name)
    ax.set_xlabel("tap m (0 = output sample; negative = past)")
    ax.set_ylabel("coefficient")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_segments(designs: Sequence[Design], path: Path) -> None:
    """The effect of the Welch segment length on G and the order-4 kernel."""
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8))
    fine = np.linspace(0, np.pi, 256)
    for i, d in enumerate(designs):
        a.plot(d.omega / np.pi, d.gain, color=f"C{i}", lw=0.8, alpha=0.6)
        h = np.array(d.kernels["constrained"]["taps"])
        a.plot(fine / np.pi, frequency_response(h, fine), color=f"C{i}", lw=2,
               label=f"segment {d.segment}: |H| of the constrained design")
        b.plot(np.arange(len(h)) - (len(h) - 1) // 2, h, "o-", color=f"C{i}",
               label=f"{d.segment}: " + " ".join(f"{v:.3f}" for v in h))
    a.set_xlabel("ω/π")
    a.set_ylabel("gain (thin: measured G)")
    a.legend(fontsize=7)
    b.set_xlabel("tap")
    b.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
