# SPDX-License-Identifier: MIT
"""qf-synth: a seeded simulator of the Personal Space Station tracker (thesis §4.1).

It writes a PSS capture (thesis table 4.2) and, beside it, the clean ground
truth. Everything is drawn from one ``numpy.random.default_rng(seed)``: the
same seed and settings give byte-identical files.

Model (the numbers are the defaults; ``SynthConfig`` holds them all):

* **Devices** as in thesis table 4.3, sessions 2 and 3: device 0 is held
  still (a constant pose), device 1 is moved by hand.
* **Hand motion** (device 1, §4.1.1): slow plateaus (0.5–3 s) alternate
  with quick turns (0.25–0.9 s, 10–70° about a random body axis) whose angle
  follows a minimum-jerk profile 10u³ − 15u⁴ + 6u⁵, plus a slow wander (a sum
  of sinusoids of 0.05–0.5 Hz, 1° RMS per axis). The signal is smooth
  and band-limited: most of the angular-velocity power lies below 8 Hz (the
  thesis's limit for intended motion, fig. 4.1). The hand also translates a
  few centimetres (sinusoids of 0.05–1 Hz).
* **Tracker noise**: white in the tangent space, q_meas = q_true · exp(n/2),
  n ~ N(0, σ² I₃) independently per sample, σ = noise_deg/√3, so the RMS
  rotation angle between measurement and truth is ``noise_deg`` (0.2°); flat
  spectrum up to the Nyquist rate. Positions get white noise of
  ``pos_noise_mm`` (0.5 mm) RMS per axis. The PSS text then rounds to 1 mm
  and 1e-6 (table 4.2 precision).
* **Sample times** (§4.1.2): intervals jitter like the PSS's 25–40 Hz: an
  AR(1) sequence (correlation 0.6) of mean 33 ms and 5 ms standard deviation,
  clipped to [25, 40] ms and rounded to the format's 0.1 ms.
* **Sign flips**: the tracker delivers a rotation matrix; it is converted
  back with Shepperd's method (largest of w, x, y, z taken positive), as a
  matrix→quaternion conversion does, so q and −q alternate where the
  largest component changes (thesis fig. 4.4). No sign is enforced.
* **Dropouts**: a few runs of 1–4 samples where device 1 is not found are
  written as ``nan`` (quaternion and translation); device 0 gets one.

Truth file (``PREFIX.truth.csv``): the CSV capture format with
t,qw,qx,qy,qz,px,py,pz of device 1 (the clean pose at the capture's sample
times, sign-continuous, no NaN) and a column ``dropout`` (1 where the
capture has NaN for device 1); device 0's constant pose is in a comment line.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, fields, replace
from pathlib import Path

import numpy as np

from . import capture as qc
from . import quat as Q
from . import streams as qst
from . import usable

TICK_NS = 100_000  # PSS time resolution: 0.1 ms
MAX_DURATION_S = 86400.0  # a day (2.6 million samples at 30 Hz)


@dataclass(frozen=True)
class SynthConfig:
    seed: int = 5
    duration_s: float = 60.0
    t0_s: float = 10.0
    interval_mean_ms: float = 33.0
    interval_std_ms: float = 5.0
    interval_corr: float = 0.6
    interval_min_ms: float = 25.0
    interval_max_ms: float = 40.0
    noise_deg: float = 0.2  # RMS rotation angle of the white tangent-space noise
    pos_noise_mm: float = 0.5  # RMS per axis
    plateau_s: tuple = (0.5, 3.0)
    turn_s: tuple = (0.25, 0.9)
    turn_deg: tuple = (10.0, 70.0)
    wander_deg: float = 1.0  # RMS per axis of the slow wander
    wander_hz: tuple = (0.05, 0.5)
    dropouts: int = 4  # runs on device 1 (device 0 gets one)
    dropout_len: tuple = (1, 4)
    motion: str = "hand"  # "hand" (HandMotion) or "head" (HeadMotion)
    # head motion only (HeadMotion; not written to a hand capture's truth header)
    head_rest_s: tuple = (1.5, 3.0)  # held still
    head_active_s: tuple = (4.0, 8.0)  # looking around: turns + sway
    head_fixation_s: tuple = (0.3, 1.6)  # between two turns
    head_turn_deg: tuple = (4.0, 60.0)  # log-uniform amplitude of a turn
    head_sway_deg: tuple = (2.5, 1.5, 2.0)  # RMS (yaw, pitch, roll) of the sway while active
    head_sway_hz: tuple = (0.1, 1.0)
    head_rest_sway: float = 0.03  # sway left while held still (fraction)


PRESETS = {
    "default": SynthConfig(),
    "short": SynthConfig(seed=3, duration_s=12.0, dropouts=2),
    # a VR headset / optical head tracker at 60 Hz: head motion (HeadMotion), 0.5 deg
    # white tangent noise (between docs/tuning.md's 0.3 and 1 deg conditions), a
    # steady clock (0.3 ms jitter), a few 1-3 sample occlusions
    "head": SynthConfig(seed=11, duration_s=20.0, t0_s=0.0, interval_mean_ms=1000.0 / 60,
                        interval_std_ms=0.3, interval_corr=0.0, interval_min_ms=15.6,
                        interval_max_ms=17.8, noise_deg=0.5, pos_noise_mm=0.3, dropouts=3,
                        dropout_len=(1, 3), motion="head"),
}
# The presets' seeds were picked so that each bundled capture shows raw sign
# flips (they occur only when the largest component changes, so some seeds
# have none in a short capture).


# ---- random rotations (the quaternion maths is qfilter.quat) ------------------


def random_unit_quat(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return q


def random_axis(rng):
    a = rng.normal(size=3)
    return a / np.linalg.norm(a)


# ---- the motion --------------------------------------------------------------


class HandMotion:
    """Device 1's true pose as a function of continuous time (seconds from t0)."""

    def __init__(self, cfg: SynthConfig, rng):
        self.q_start = random_unit_quat(rng)
        # plateau / turn schedule covering the duration
        self.turn_t0, self.turn_T, self.turn_vec = [], [], []
        t = rng.uniform(*cfg.plateau_s)
        while t < cfg.duration_s + 1.0:
            T = rng.uniform(*cfg.turn_s)
            angle = math.radians(rng.uniform(*cfg.turn_deg)) * rng.choice([-1.0, 1.0])
            self.turn_t0.append(t)
            self.turn_T.append(T)
            self.turn_vec.append(random_axis(rng) * angle)
            t += T + rng.uniform(*cfg.plateau_s)
        self.turn_t0 = np.array(self.turn_t0)
        self.turn_T = np.array(self.turn_T)
        self.turn_vec = np.array(self.turn_vec)
        # orientation at the start of every turn
        ends = [self.q_start]
        for v in self.turn_vec:
            ends.append(Q.mul(ends[-1], Q.from_rotvec(v)))
        self.q_before = np.array(ends[:-1])
        # slow wander: 4 sinusoids per axis, amplitudes scaled to wander_deg RMS
        n = 4
        self.w_freq = rng.uniform(*cfg.wander_hz, size=(3, n))
        self.w_phase = rng.uniform(0, 2 * np.pi, size=(3, n))
        amp = rng.uniform(0.5, 1.0, size=(3, n))
        amp *= math.radians(cfg.wander_deg) / np.sqrt(0.5 * (amp**2).sum(axis=1, keepdims=True))
        self.w_amp = amp
        # translation: p0 plus 3 sinusoids per axis of a few cm
        self.p0 = np.array([0.05, -0.19, 0.05])
        self.p_freq = rng.uniform(0.05, 1.0, size=(3, 3))
        self.p_phase = rng.uniform(0, 2 * np.pi, size=(3, 3))
        self.p_amp = rng.uniform(0.005, 0.02, size=(3, 3))

    def orientation(self, t):
        t = np.asarray(t, dtype=np.float64)
        k = np.searchsorted(self.turn_t0, t, side="right") - 1
        q = np.tile(self.q_start, (len(t), 1))
        has = k >= 0
        kk = np.clip(k, 0, None)
        u = np.clip((t - self.turn_t0[kk]) / self.turn_T[kk], 0.0, 1.0)
        s = u**3 * (10 - 15 * u + 6 * u * u)  # minimum-jerk profile
        turn = Q.from_rotvec(self.turn_vec[kk] * s[:, None])
        q[has] = Q.mul(self.q_before[kk], turn)[has]
        wander = (self.w_amp[None] * np.sin(2 * np.pi * self.w_freq[None] * t[:, None, None]
                                            + self.w_phase[None])).sum(axis=2)
        return Q.mul(q, Q.from_rotvec(wander))

    def position(self, t):
        t = np.asarray(t, dtype=np.float64)
        d = (self.p_amp[None] * np.sin(2 * np.pi * self.p_freq[None] * t[:, None, None]
                                       + self.p_phase[None])).sum(axis=2)
        return self.p0 + d


def _smoothstep(u):
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3 - 2 * u)


class HeadMotion:
    """Device 1's true pose for ``motion="head"``: a head (VR headset) that alternates
    between being held still (``head_rest_s``) and looking around (``head_active_s``).

    Looking around is a sequence of head turns (gaze shifts) with fixations between
    them: amplitude log-uniform in ``head_turn_deg``, duration from the head-movement
    main sequence, 0.2 s + 7.5 ms per degree (x0.85..1.2), minimum-jerk profile (peak
    speed 1.875 x amplitude / duration), about an axis of the head frame that is mostly
    yaw (y up), with some pitch pulled back towards level and a little roll; plus a
    smooth sway (4 sinusoids per axis, ``head_sway_hz``, RMS ``head_sway_deg`` for
    yaw, pitch, roll) that fades to ``head_rest_sway`` of itself over 0.5 s when the
    head comes to rest. Calibrated against the OptiTrack head recording of VR play in
    ../shared/datasets (speed median / p90 / p99 11.7 / 44 / 124 deg/s at 60 Hz, yaw
    the largest axis): tests/py/test_synth.py compares the looking-around phases with
    those figures."""

    RAMP_S = 0.5

    def __init__(self, cfg: SynthConfig, rng):
        self.q_start = random_unit_quat(rng)
        self.active = []  # (start, end) of the looking-around phases
        self.turn_t0, self.turn_T, self.turn_vec = [], [], []
        t = rng.uniform(*cfg.head_rest_s)
        pitch = 0.0
        lo, hi = (math.log(v) for v in cfg.head_turn_deg)
        while t < cfg.duration_s + 1.0:
            end = t + rng.uniform(*cfg.head_active_s)
            self.active.append((t, end))
            tc = t + rng.uniform(0.1, 0.4)
            while True:
                amp = math.exp(rng.uniform(lo, hi))
                T = (0.2 + 0.0075 * amp) * rng.uniform(0.85, 1.2)
                if tc + T > end:
                    break
                p_deg = float(np.clip(rng.normal(0.0, 0.2) * amp - 0.5 * pitch, -amp, amp))
                pitch += p_deg
                r_deg = rng.normal(0.0, 0.15) * amp
                y_deg = math.sqrt(max(amp * amp - p_deg * p_deg - r_deg * r_deg, 0.0))
                y_deg *= rng.choice([-1.0, 1.0])
                self.turn_t0.append(tc)
                self.turn_T.append(T)
                self.turn_vec.append(np.radians([p_deg, y_deg, r_deg]))
                tc += T + rng.uniform(*cfg.head_fixation_s)
            t = end + rng.uniform(*cfg.head_rest_s)
        self.turn_t0 = np.array(self.turn_t0)
        self.turn_T = np.array(self.turn_T)
        self.turn_vec = np.array(self.turn_vec).reshape(-1, 3)
        ends = [self.q_start]
        for v in self.turn_vec:
            ends.append(Q.mul(ends[-1], Q.from_rotvec(v)))
        self.q_before = np.array(ends[:-1]).reshape(-1, 4)
        n = 4
        self.w_freq = rng.uniform(*cfg.head_sway_hz, size=(3, n))
        self.w_phase = rng.uniform(0, 2 * np.pi, size=(3, n))
        amp = rng.uniform(0.5, 1.0, size=(3, n))
        rms = np.radians(np.asarray(cfg.head_sway_deg, dtype=float))[:, None]
        self.w_amp = amp * rms / np.sqrt(0.5 * (amp**2).sum(axis=1, keepdims=True))
        self.rest_sway = cfg.head_rest_sway
        self.p0 = np.array([0.0, 1.65, 0.0])  # standing height, metres
        self.p_freq = rng.uniform(0.05, 0.8, size=(3, 3))
        self.p_phase = rng.uniform(0, 2 * np.pi, size=(3, 3))
        self.p_amp = rng.uniform(0.005, 0.03, size=(3, 3))

    def activity(self, t):
        """1 while looking around, 0 while held still, smooth 0.5 s ramps between."""
        t = np.asarray(t, dtype=np.float64)
        e = np.zeros_like(t)
        for a, b in self.active:
            e += _smoothstep((t - a) / self.RAMP_S) * (1 - _smoothstep((t - b) / self.RAMP_S
                                                                        + 1))
        return e

    def at_rest(self, t):
        """True where the head is held still (no turn, sway at its rest level)."""
        t = np.asarray(t, dtype=np.float64)
        still = np.ones(t.shape, dtype=bool)
        for a, b in self.active:
            still &= (t < a) | (t > b)
        return still

    def orientation(self, t):
        t = np.asarray(t, dtype=np.float64)
        q = np.tile(self.q_start, (len(t), 1))
        if len(self.turn_t0):
            k = np.searchsorted(self.turn_t0, t, side="right") - 1
            has = k >= 0
            kk = np.clip(k, 0, None)
            u = np.clip((t - self.turn_t0[kk]) / self.turn_T[kk], 0.0, 1.0)
            s = u**3 * (10 - 15 * u + 6 * u * u)  # minimum-jerk profile
            turn = Q.from_rotvec(self.turn_vec[kk] * s[:, None])
            q[has] = Q.mul(self.q_before[kk], turn)[has]
        env = self.rest_sway + (1 - self.rest_sway) * self.activity(t)
        sway = (self.w_amp[None] * np.sin(2 * np.pi * self.w_freq[None] * t[:, None, None]
                                          + self.w_phase[None])).sum(axis=2)
        return Q.mul(q, Q.from_rotvec(sway * env[:, None]))

    def position(self, t):
        t = np.asarray(t, dtype=np.float64)
        d = (self.p_amp[None] * np.sin(2 * np.pi * self.p_freq[None] * t[:, None, None]
                                       + self.p_phase[None])).sum(axis=2)
        return self.p0 + d


def sample_times_ns(cfg: SynthConfig, rng) -> np.ndarray:
    n_max = int(cfg.duration_s * 1000 / cfg.interval_min_ms) + 2
    e = rng.normal(size=n_max)
    ar = np.empty(n_max)
    c = cfg.interval_corr
    ar[0] = e[0]
    for i in range(1, n_max):  # unit-variance AR(1)
        ar[i] = c * ar[i - 1] + math.sqrt(1 - c * c) * e[i]
    dt_ms = np.clip(cfg.interval_mean_ms + cfg.interval_std_ms * ar, cfg.interval_min_ms,
                    cfg.interval_max_ms)
    ticks = np.round(dt_ms * 1e6 / TICK_NS).astype(np.int64)
    rel = np.concatenate([[0], np.cumsum(ticks)]) * TICK_NS
    rel = rel[rel <= int(round(cfg.duration_s * 1e9))]
    return int(round(cfg.t0_s * 1e9 / TICK_NS)) * TICK_NS + rel


def noisy(q_true, noise_deg, rng):
    sigma = math.radians(noise_deg) / math.sqrt(3.0)
    n = rng.normal(scale=sigma, size=q_true.shape[:-1] + (3,))
    return Q.mul(q_true, Q.from_rotvec(n))


def dropout_mask(n, runs, length, rng):
    mask = np.zeros(n, dtype=bool)
    for _ in range(runs):
        ln = int(rng.integers(length[0], length[1] + 1))
        start = int(rng.integers(5, max(6, n - ln - 5)))
        mask[start:start + ln] = True
    return mask


def simulate(cfg: SynthConfig):
    """Returns dict with t_ns (N,), q_meas (N,2,4), p_meas (N,2,3) (NaN at
    dropouts), q_true (N,2,4), p_true (N,2,3), dropout (N,2)."""
    rng = np.random.default_rng(cfg.seed)
    t_ns = sample_times_ns(cfg, rng)
    t = (t_ns - t_ns[0]) * 1e-9
    n = len(t_ns)
    hand = HeadMotion(cfg, rng) if cfg.motion == "head" else HandMotion(cfg, rng)
    q_still = random_unit_quat(rng)
    p_still = np.array([-0.193, -0.185, 0.044])
    q_true = np.stack([np.tile(q_still, (n, 1)), hand.orientation(t)], axis=1)
    p_true = np.stack([np.tile(p_still, (n, 1)), hand.position(t)], axis=1)
    # sign-continuous truth (the measurement's signs come from the matrix route)
    for d in range(2):
        q_true[:, d] = qst.sign_continuous(q_true[:, d])
    q_meas = Q.from_matrix(Q.to_matrix(noisy(q_true, cfg.noise_deg, rng)))
    p_meas = p_true + rng.normal(scale=cfg.pos_noise_mm * 1e-3, size=p_true.shape)
    drop = np.stack([dropout_mask(n, 1, cfg.dropout_len, rng),
                     dropout_mask(n, cfg.dropouts, cfg.dropout_len, rng)], axis=1)
    q_meas[drop] = np.nan
    p_meas[drop] = np.nan
    out = dict(t_ns=t_ns, q_meas=q_meas, p_meas=p_meas, q_true=q_true, p_true=p_true,
               dropout=drop)
    if isinstance(hand, HeadMotion):
        out["rest"] = hand.at_rest(t)
    return out


def write(cfg: SynthConfig, prefix) -> tuple:
    """Write PREFIX.pss and PREFIX.truth.csv; returns their paths."""
    sim = simulate(cfg)
    prefix = Path(prefix)
    usable.make_output_dir(prefix.parent)
    pss = prefix.with_name(prefix.name + ".pss")
    truth = prefix.with_name(prefix.name + ".truth.csv")
    qc.write_pss(pss, sim["t_ns"], sim["q_meas"], sim["p_meas"])
    q0, p0 = sim["q_true"][0, 0], sim["p_true"][0, 0]
    comments = [
        "qf-synth ground truth of device 1 (moving) at the capture's sample times",
        "settings: " + " ".join(f"{f.name}={getattr(cfg, f.name)!r}".replace(" ", "")
                                for f in fields(cfg) if cfg.motion == "head"
                                or not (f.name == "motion" or f.name.startswith("head_"))),
        "device 0 (held still): q=" + ",".join(f"{v:.9g}" for v in q0)
        + " p=" + ",".join(f"{v:.9g}" for v in p0),
    ]
    extra = {"dropout": sim["dropout"][:, 1].astype(np.int64)}
    if "rest" in sim:  # head motion: 1 where the head is held still
        extra["rest"] = sim["rest"].astype(np.int64)
    qc.write_csv(truth, sim["t_ns"], sim["q_true"][:, 1], sim["p_true"][:, 1], extra=extra,
                 time_decimals=4, comments=comments)
    return pss, truth


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="qf-synth",
        description="Seeded PSS tracker simulator (thesis §4.1): writes PREFIX.pss "
                    "(2 devices: 0 still, 1 hand-moved) and PREFIX.truth.csv.")
    ap.add_argument("--preset", choices=sorted(PRESETS), default="default")
    ap.add_argument("--out", required=True, help="output prefix, e.g. captures/synth_default")
    ap.add_argument("--seed", type=int)
    ap.add_argument("--duration", type=float, help="seconds")
    ap.add_argument("--noise-deg", type=float, help="RMS rotation angle of the noise")
    ap.add_argument("--dropouts", type=int, help="dropout runs on device 1")
    args = ap.parse_args(argv)
    cfg = PRESETS[args.preset]
    over = {k: v for k, v in (("seed", args.seed), ("duration_s", args.duration),
                              ("noise_deg", args.noise_deg), ("dropouts", args.dropouts))
            if v is not None}
    cfg = replace(cfg, **over)
    if not 1.0 <= cfg.duration_s <= MAX_DURATION_S:  # NaN fails too
        ap.error(f"--duration must be 1..{MAX_DURATION_S:g} s")
    if not 0.0 <= cfg.noise_deg <= 180.0:
        ap.error("--noise-deg must be 0..180")
    if cfg.seed < 0 or cfg.dropouts < 0:
        ap.error("--seed and --dropouts must be >= 0")
    problem = ("ends in a folder separator, not a file name" if args.out.endswith(("/", "\\"))
               else usable.prefix_problem(Path(args.out)))
    if problem:
        ap.error(f"--out: {problem}")
    pss, truth = write(cfg, args.out)
    print(f"qf-synth: wrote {pss} ({pss.stat().st_size} bytes) and {truth} "
          f"({truth.stat().st_size} bytes)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
