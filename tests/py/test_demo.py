# SPDX-License-Identifier: MIT
"""make demo's metrics (qfilter.demo): lag estimate, RMS, golden lookup, the table."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from conftest import ROOT
from qfilter import capture as qc
from qfilter import demo
from qfilter import quat as Q

BUILD = Path(os.environ.get("QF_BUILD", ROOT / "build"))


def smooth_path(n, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.03
    rv = np.stack([0.5 * np.sin(2 * np.pi * f * t + ph) for f, ph in
                   zip(rng.uniform(0.2, 1.0, 3), rng.uniform(0, 6, 3))], axis=1)
    return Rotation.from_rotvec(rv).as_quat()[:, [3, 0, 1, 2]]


def test_lag_of_a_delayed_copy_is_the_delay():
    truth = smooth_path(600)
    mask = np.ones(600, dtype=bool)
    for k in [0, 1, 3, 7]:
        out = np.roll(truth, k, axis=0)  # out[i] = truth[i - k]
        # exact at the integer minimum up to the slight asymmetry of the
        # neighbouring mean squares (different sample pairs): ~2e-4 samples
        assert abs(demo.lag_samples(out, truth, mask) - k) < 1e-3
    # half a sample: the average of two neighbours (normalised) lies between
    half = truth[:-1] + truth[1:]
    half /= np.linalg.norm(half, axis=1, keepdims=True)
    out = np.vstack([truth[:1], half])  # out[i] ~ truth[i - 0.5]
    assert abs(demo.lag_samples(out, truth, mask) - 0.5) < 0.01
    # a delayed copy with white tangent-space noise: the noise does not bias it
    rng = np.random.default_rng(4)
    noise = Rotation.from_rotvec(rng.normal(scale=np.radians(0.5), size=(600, 3)))
    noisy = (Rotation.from_quat(np.roll(truth, 2, axis=0)[:, [1, 2, 3, 0]]) * noise).as_quat()
    assert abs(demo.lag_samples(noisy[:, [3, 0, 1, 2]], truth, mask) - 2) < 0.05


def test_rms_and_angle_against_scipy():
    a = smooth_path(100, 1)
    b = smooth_path(100, 2)
    ang = Q.angle_deg(a, -b)  # sign does not matter (demo's angle is qfilter.quat's)
    want = np.degrees((Rotation.from_quat(a[:, [1, 2, 3, 0]]).inv()
                       * Rotation.from_quat(b[:, [1, 2, 3, 0]])).magnitude())
    np.testing.assert_allclose(ang, want, atol=1e-6)
    mask = np.arange(100) % 2 == 0
    assert abs(demo.rms_deg(a, b, mask) - np.sqrt(np.mean(want[mask] ** 2))) < 1e-6


def test_golden_deviation_matches_rows_by_time(tmp_path):
    t = np.arange(10, dtype=np.int64) * 30_000_000
    q = smooth_path(10)
    gold = q[::3].copy()
    turn = Rotation.from_rotvec([0, 0, np.radians(0.5)])
    gold[1] = (Rotation.from_quat(gold[1, [1, 2, 3, 0]]) * turn).as_quat()[[3, 0, 1, 2]]
    qc.write_csv(tmp_path / "cap__fam.csv", t[::3], gold)
    dev = demo.golden_deviation(tmp_path, "cap", "fam", t, q)
    assert abs(dev - 0.5) < 1e-4
    assert demo.golden_deviation(tmp_path, "cap", "other", t, q) is None
    assert demo.golden_deviation(tmp_path, "cap", "fam", t + 1, q) is None


def test_demo_prints_a_row_per_registered_family():
    families = subprocess.run([str(BUILD / "qf-replay"), "--list-filters"], capture_output=True,
                              text=True, check=True).stdout.split()
    res = subprocess.run([sys.executable, "-m", "qfilter.demo", "--build", str(BUILD),
                          str(ROOT / "captures" / "synth_short.pss")],
                         capture_output=True, text=True, cwd=ROOT / "host_tools")
    assert res.returncode == 0, res.stderr
    rows = {ln.split()[0]: ln.split() for ln in res.stdout.splitlines()[2:]}
    assert list(rows)[: len(families)] == families  # every family first, at its defaults
    assert "spfir_sym_pred" in rows and "kalman_cv_pred" in rows  # then the golden variants
    assert float(rows["spfir_sym_pred"][3]) < float(rows["spfir_sym"][3])  # prediction cuts lag
    none = rows["none"]
    assert abs(float(none[1]) - 0.2) < 0.03  # the raw stream: the simulator's 0.2 deg noise
    assert abs(float(none[3])) < 0.05  # and no lag


# ---- the short demo: its table against the float64 reference on the same capture ------
def _parse_demo(stdout):
    """(rows, settings by row index, verdict line, picture path) of qf-demo's output."""
    lines = stdout.splitlines()
    head = next(i for i, ln in enumerate(lines) if ln.lstrip().startswith("filter"))
    cols = lines[head]
    starts = {name: cols.index(name) for name in ("filter", "chosen as", "error")}
    rows = []
    for ln in lines[head + 2:]:
        if not ln.strip():
            break
        nums = ln[starts["error"]:].replace("%", "").split()
        rows.append({"index": int(ln[:starts["filter"]]),
                     "name": ln[starts["filter"]:starts["chosen as"]].strip(),
                     "how": ln[starts["chosen as"]:starts["error"]].strip(),
                     "error": float(nums[0]),
                     "gain": None if len(nums) == 5 else float(nums[1]),
                     "rest": float(nums[-4]), "motion": float(nums[-3]),
                     "lag_ms": float(nums[-2]), "ref_dev": float(nums[-1])})
    k = next(i for i, ln in enumerate(lines) if ln.startswith("settings that produced them"))
    settings = {}
    for ln in lines[k + 1:]:
        if not ln.strip():
            break
        idx, text = ln.split(None, 1)
        settings[int(idx)] = text.strip()
    verdict = next(ln for ln in lines if ln.startswith("Verdict:"))
    picture = next(ln.split(": ", 1)[1] for ln in lines if ln.startswith("picture: "))
    return rows, settings, verdict, picture


def _truth_columns(path):
    lines = [ln for ln in Path(path).read_text().splitlines() if ln and not ln.startswith("#")]
    head = lines[0].split(",")
    data = [ln.split(",") for ln in lines[1:]]
    q = np.array([[float(r[head.index(c)]) for c in ("qw", "qx", "qy", "qz")] for r in data])
    rest = np.array([r[head.index("rest")] == "1" for r in data])
    return q, rest


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    res = subprocess.run([sys.executable, "-m", "qfilter.demo", "--build", str(BUILD),
                          "--out", str(out), "--quiet"], capture_output=True, text=True,
                         cwd=ROOT / "host_tools", timeout=600)
    assert res.returncode == 0, res.stderr
    return out, res.stdout


def test_demo_table_matches_the_float64_reference(demo_run):
    from qfilter import reference as ref

    out, stdout = demo_run
    rows, settings, verdict, picture = _parse_demo(stdout)
    cap = qc.read(out / "synth_head.pss")
    truth_q, rest = _truth_columns(out / "synth_head.truth.csv")
    assert np.array_equal(cap.t_ns, qc.read(out / "synth_head.truth.csv").t_ns)
    r_truth = Rotation.from_quat(truth_q[:, [1, 2, 3, 0]])
    q_in = cap.q[:, 1].astype(np.float32).astype(np.float64)  # what the C reader stores
    dt_ms = float(np.mean(np.diff(cap.t_ns))) * 1e-6
    tuned = (out / "tuned.settings").read_text().splitlines()[-1]
    assert [r["index"] for r in rows] == list(range(len(rows))) and len(rows) >= 5
    assert rows[0]["name"] == "unfiltered" and settings[0] == "none"
    ref_err = []
    for r in rows:
        text = settings[r["index"]]
        if "…" in text:  # qf-tune's fitted weights are elided in the table
            assert r["how"].startswith("qf-tune's pick")
            text = tuned
        st, q, _ = ref.run(text, cap.t_ns, q_in)
        ok = st == ref.OK
        ang = np.degrees((r_truth.inv() * Rotation.from_quat(q[:, [1, 2, 3, 0]])).magnitude())
        err = np.sqrt(np.mean(ang[ok] ** 2))
        ref_err.append(err)
        # printed with 3 decimals; C float32 vs float64 moves them by ~1e-5 deg
        assert abs(r["error"] - err) <= 6e-4, (text, r["error"], err)
        assert abs(r["rest"] - np.sqrt(np.mean(ang[ok & rest] ** 2))) <= 6e-4
        assert abs(r["motion"] - np.sqrt(np.mean(ang[ok & ~rest] ** 2))) <= 6e-4
        lag = demo.lag_samples(q, truth_q, ok) * dt_ms
        assert abs(r["lag_ms"] - lag) <= 0.06, (text, r["lag_ms"], lag)
        if "best at lag ≤ 0" in r["how"]:
            assert lag <= 0.06
        assert r["ref_dev"] < 1e-3
    # the raw stream is the simulator's 0.5 deg white noise
    assert abs(ref_err[0] - 0.5) < 0.03
    # the first data row after "unfiltered" beats it, and the rows are sorted
    assert ref_err[1] < ref_err[0]
    assert all(a <= b + 1e-4 for a, b in zip(ref_err[1:], ref_err[2:]))
    assert any(r["how"].startswith("qf-tune's pick") for r in rows)
    # the verdict names row 1's filter and its gain, as the reference computes it
    assert rows[1]["name"] in verdict
    gain = 100 * (1 - ref_err[1] / ref_err[0])
    assert f"by {gain:.0f} %" in verdict or f"by {gain - 0.5:.0f} %" in verdict \
        or f"by {gain + 0.5:.0f} %" in verdict, (verdict, gain)
    for r, e in zip(rows[1:], ref_err[1:]):
        assert abs(r["gain"] - 100 * (e / ref_err[0] - 1)) <= 0.6
    png = ROOT / "host_tools" / picture if not Path(picture).is_absolute() else Path(picture)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
