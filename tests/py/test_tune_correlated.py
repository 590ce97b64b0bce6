# SPDX-License-Identifier: MIT
"""qf-tune under correlated tracker noise (issue 18): the noise autocovariance from the
still capture, and qf-tune's pick on captures with AR(1) tangent noise against a
16-tap FIR fitted with the truth (oracle.fit's linear oracle) on the same half."""
import math
import os

import numpy as np
import pytest

from qfilter import streams as qst
from qfilter import oracle as qo
from qfilter import quat as Q
from qfilter import report as qr
from qfilter import tuning

pytestmark = pytest.mark.skipif(not os.environ.get("QFILTER_LIB"), reason="needs the C binding")

HEAD = qr.ROOT.parent / "shared" / "datasets" / qr.HEAD_FILE
NOISE_DEG = 0.6  # total RMS of the tangent noise, full angle


def ar1_noise(n, rho, deg, rng):
    """(n, 3) full-angle tangent noise, AR(1) with lag-1 correlation rho, RMS deg."""
    sigma = math.radians(deg) / math.sqrt(3.0)
    w = rng.standard_normal((n, 3)) * sigma
    out = np.empty((n, 3))
    out[0] = w[0]
    k = math.sqrt(1.0 - rho * rho)
    for i in range(1, n):
        out[i] = rho * out[i - 1] + k * w[i]
    return out


def with_noise(q, noise):
    return Q.mul(q, Q.exp(0.5 * noise))


def still_capture(n, rate, rho, rng):
    q = with_noise(np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)), ar1_noise(n, rho, NOISE_DEG, rng))
    return qst.Stream(np.arange(n, dtype=np.int64) * int(round(1e9 / rate)), q, "still")


@pytest.mark.parametrize("rho", [0.3, 0.8])
def test_autocovariance_of_an_ar1_still_capture(rho):
    rng = np.random.default_rng(int(rho * 100))
    rest = still_capture(20000, 60, rho, rng)
    cov = tuning.noise_autocovariance(rest)
    c0 = math.radians(NOISE_DEG) ** 2
    assert cov[0] == pytest.approx(c0, rel=0.08)
    assert tuning.noise_correlation(cov) == pytest.approx(rho, abs=0.04)
    assert cov[3] / cov[0] == pytest.approx(rho ** 3, abs=0.05)
    # the white-noise estimate (consecutive differences) sees only C(0) - C(1)
    assert tuning.noise_variance(rest) == pytest.approx(c0 * (1 - rho), rel=0.08)


def test_white_still_capture_stays_white():
    rest = still_capture(20000, 60, 0.0, np.random.default_rng(5))
    cov = tuning.noise_autocovariance(rest)
    assert np.all(cov[1:] == 0.0)
    assert cov[0] == tuning.noise_variance(rest)


def _head(rate, seconds):
    from qfilter import capture as qc

    head = qc.read(HEAD)
    t_ns, clean = qr.resample(head.t_ns, head.q[:, 0], rate)
    n = int(seconds * rate)
    return t_ns[:n], clean[:n]


CASES = [(0.3, 30, 0), (0.8, 30, 2), (0.55, 60, 1), (0.3, 90, 2), (0.8, 90, 0), (0.8, 60, 1)]


@pytest.mark.skipif(not HEAD.is_file(), reason="needs ../shared/datasets")
@pytest.mark.parametrize("rho,rate,h", CASES)
def test_pick_is_no_worse_than_the_truth_fitted_fir(rho, rate, h):
    rng = np.random.default_rng(1000 + rate + int(100 * rho) + h)
    t_ns, truth = _head(rate, 80)
    meas = with_noise(truth, ar1_noise(len(truth), rho, NOISE_DEG, rng))
    rest = still_capture(len(truth), rate, rho, rng)
    half = len(meas) // 2
    first = qst.Stream(t_ns[:half], meas[:half], "first half")
    picks = tuning.tune(rest, first, h)
    st, out = tuning.run_chain(picks[0].settings, t_ns, meas)
    orc = qo.fit(meas, truth, h)  # 16 taps, truth of the first half, scored on the second
    err = qo.score(out, truth, h, orc.test_index, st == 0)
    print(f"rho {rho} {rate} Hz h={h}: qf-tune {err:.4f} deg ({picks[0].family}, estimated "
          f"{picks[0].rms_deg:.4f}), truth-fitted 16-tap FIR {orc.linear_deg:.4f} deg, ratio "
          f"{err / orc.linear_deg:.4f}, estimated correlation "
          f"{tuning.noise_correlation(tuning.noise_autocovariance(rest)):.3f}")
    assert err <= orc.linear_deg


@pytest.mark.skipif(not HEAD.is_file(), reason="needs ../shared/datasets")
def test_estimate_follows_the_correlation(monkeypatch):
    """The pick's estimated error against its true error (rho 0.8, 60 Hz, h = 1): with the
    autocovariance it is close (measured 0.6752 vs 0.6650 deg); the negative control, the
    same data with the noise taken as white, is optimistic (measured 0.3476 vs 0.6715)."""
    rho, rate, h = 0.8, 60, 1
    rng = np.random.default_rng(1000 + rate + int(100 * rho) + h)
    t_ns, truth = _head(rate, 80)
    meas = with_noise(truth, ar1_noise(len(truth), rho, NOISE_DEG, rng))
    rest = still_capture(len(truth), rate, rho, rng)
    half = len(meas) // 2
    first = qst.Stream(t_ns[:half], meas[:half], "first half")
    orc_index = qo.fit(meas, truth, h).test_index

    def pick_and_truth():
        pick = tuning.tune(rest, first, h)[0]
        st, out = tuning.run_chain(pick.settings, t_ns, meas)
        return pick.rms_deg, qo.score(out, truth, h, orc_index, st == 0)

    est, err = pick_and_truth()
    assert abs(est / err - 1.0) <= 0.1
    monkeypatch.setattr(tuning, "noise_autocovariance",
                        lambda r, lags=tuning.NOISE_LAGS: np.concatenate(
                            [[tuning.noise_variance(r)], np.zeros(lags)]))
    est_w, err_w = pick_and_truth()
    assert est_w / err_w < 0.7
