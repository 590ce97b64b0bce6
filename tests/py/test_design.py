# SPDX-License-Identifier: MIT
"""qf-design (thesis §4.2.2): cutoff recovery on synthetic data with known spectra,
kernels against independent oracles, and the settings file / C header round trip
through qf-replay --config, the binding and qf_config_parse."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import signal
from scipy.spatial.transform import Rotation

from conftest import ROOT
from qfilter import binding as qb
from qfilter import fir_design as qd
from qfilter import streams as qst
from qfilter import reference as ref

BUILD = Path(os.environ.get("QF_BUILD", ROOT / "build"))
RATE = 60.0


def _stream(rotvec, name):
    n = len(rotvec)
    t_ns = (np.arange(n) * (1e9 / RATE)).astype(np.int64)
    q = Rotation.from_rotvec(rotvec).as_quat()[:, [3, 0, 1, 2]]
    return qst.Stream(t_ns, q, name)


def _known_streams(omega_c, n=8192, seed=1):
    """Noise only: white tangent noise 0.2° RMS. Signal: the same kind of noise plus a
    rotation whose angle is white noise low-passed at omega_c (rad/sample) by a
    sharp FIR, so the signal's velocity spectrum ends at omega_c."""
    rng = np.random.default_rng(seed)
    sigma = np.radians(0.2) / np.sqrt(3)
    lp = signal.firwin(201, omega_c / np.pi)
    motion = np.stack([signal.lfilter(lp, 1, rng.normal(size=n + 400))[400:] for _ in range(3)],
                      axis=1)
    motion *= np.radians(5.0) / np.sqrt(np.mean(np.sum(motion**2, axis=1)))
    still = rng.normal(scale=sigma, size=(n, 3))
    moving = motion + rng.normal(scale=sigma, size=(n, 3))
    return _stream(moving, "signal"), _stream(still, "noise")


@pytest.mark.parametrize("omega_c", [0.3 * np.pi, 0.5 * np.pi])
def test_design_recovers_the_cutoff(omega_c):
    sig, noise = _known_streams(omega_c)
    des = qd.design([sig], [noise], order=4, segment=256)
    # G is ~1 in the signal band and ~0 above it: the -3 dB point is the band edge,
    # up to the resolution of the estimate: the Hann window's main lobe (2 bins of
    # 2*pi/256 either side) and the 201-tap FIR's transition (3.3*2*pi/201 wide, the
    # motion is 30 dB above the noise, so G stays high well into it)
    bins2 = 2 * 2 * np.pi / 256
    transition = 3.3 * 2 * np.pi / 201
    assert omega_c - bins2 <= des.constraints.omega_cut <= omega_c + transition + bins2
    band = des.omega < 0.8 * omega_c
    assert np.mean(des.gain[band]) > 0.9
    # above the band C = N in expectation, so G = 1 - N/C scatters about 0 with the
    # spread of the two Welch estimates (~0.2 with 63 segments each); step 4 moves the
    # lowest scattered value to 0, which lifts the stop band's mean to about that spread
    above = des.gain[des.omega > 1.2 * omega_c]
    assert np.mean(above) < 0.35 and np.mean(above) < np.mean(des.gain[band]) - 0.6
    c = des.constraints
    assert 0 <= c.omega_slope < c.omega_cut < c.omega_zero <= np.pi
    # the constrained order-4 design passes the band start and attenuates near pi
    h = np.array(des.kernels["constrained"]["taps"])
    assert abs(h.sum() - 1) < 1e-12
    resp = qd.frequency_response(h, np.array([0.0, np.pi]))
    assert resp[0] == pytest.approx(1.0) and resp[1] < 0.5


def test_frequency_rescaling_puts_equal_physical_frequencies_together():
    # the same noise process captured at half the rate: its rad/sample axis is stretched
    om = np.linspace(0, np.pi, 65)
    p = np.exp(-om)
    got = qd.rescaled(om, p, 1 / 30.0, om, 1 / 60.0)  # noise at 30 Hz read on a 60 Hz grid
    # 60 Hz grid frequency w corresponds to 30 Hz grid frequency 2w
    assert np.allclose(got[:32], np.exp(-2 * om[:32]), rtol=1e-2)


def test_angular_velocity_is_the_full_angle_rate():
    t_ns = np.arange(50, dtype=np.int64) * 10_000_000  # 100 Hz
    rate = np.array([0.3, -0.2, 0.5])  # rad/s
    q = Rotation.from_rotvec(np.outer(t_ns * 1e-9, rate)).as_quat()[:, [3, 0, 1, 2]]
    q[::3] *= -1  # sign flips must not matter
    assert np.allclose(qd.angular_velocity(t_ns, q), rate, atol=1e-9)


def test_binomial_and_asymmetric_kernels_match_the_reference():
    assert np.allclose(qd.binomial(4), ref.binomial_kernel(4))
    for k in (2, 4, 6, 8):
        a, r = qd.truncated_asymmetric(k, qd.binomial(3 * k // 2))
        b, rb = ref.asymmetric_kernel(k)
        assert r == rb and np.allclose(a, b)


def test_segment_length_is_exposed_and_changes_the_estimate():
    sig, noise = _known_streams(0.4 * np.pi, n=4096, seed=3)
    grids = [len(qd.design([sig], [noise], 4, s).omega) for s in qd.SEGMENTS]
    assert grids == [s // 2 + 1 for s in qd.SEGMENTS]


def _replay(args):
    res = subprocess.run([str(BUILD / "qf-replay"), *args], capture_output=True, text=True,
                         check=True)
    rows = [ln.split(",") for ln in res.stdout.splitlines()[1:]]
    return np.array([[float(v) for v in r[1:5]] for r in rows])


@pytest.mark.skipif(not (BUILD / "qf-replay").exists(), reason="build/qf-replay not built")
def test_settings_file_round_trips_through_replay_and_binding(tmp_path):
    cap_path = ROOT / "captures" / "synth_short.pss"
    sig = qst.load_stream(f"{cap_path}:1")
    noise = qst.load_stream(f"{cap_path}:0")
    for kernel in ("constrained", "asymmetric"):
        des = qd.design([sig], [noise], order=4, segment=128, chosen=kernel)
        paths = qd.write_outputs(des, tmp_path / f"d_{kernel}")
        replayed = _replay(["--config", str(paths["settings"]), "--device", "1", str(cap_path)])
        _, qo, _ = qb.Chain(des.settings_text()).run(sig.t_ns, sig.q)
        # qf-replay prints %.9g of the same float32 values
        assert np.max(np.abs(replayed - qo)) < 1e-6
        header_text = paths["header"].read_text()
        text = re.search(r'QF_DESIGNED_SETTINGS\[\] = "([^"]*)"', header_text).group(1)
        assert text == des.settings_text()
        taps = re.search(r"QF_DESIGNED_KERNEL\[QF_DESIGNED_TAPS\] = \{([^}]*)\}", header_text)
        assert np.allclose([float(v.rstrip("f")) for v in taps.group(1).split(",")],
                           des.kernels[kernel]["taps"], rtol=1e-7)
        saved = json.loads(paths["json"].read_text())
        assert saved["settings"] == des.settings_text()


@pytest.mark.skipif(not (BUILD / "libqfilter.a").exists(), reason="build/libqfilter.a not built")
def test_c_header_compiles_and_parses(tmp_path):
    cap_path = ROOT / "captures" / "synth_short.pss"
    des = qd.design([qst.load_stream(f"{cap_path}:1")], [qst.load_stream(f"{cap_path}:0")])
    paths = qd.write_outputs(des, tmp_path / "designed")
    src = tmp_path / "main.c"
    src.write_text(
        '#include "qfilter/qfilter.h"\n#include "designed.h"\n'
        "int main(void) {\n  qf_config c;\n  qf_chain ch;\n  size_t err = 0;\n"
        "  if (qf_config_defaults(&c, QF_FILTER_NONE)) return 1;\n"
        "  if (qf_config_parse(&c, QF_DESIGNED_SETTINGS, &err)) return 2;\n"
        "  if (qf_chain_init(&ch, &c)) return 3;\n"
        "  if (c.s.spfir.length != QF_DESIGNED_TAPS) return 4;\n"
        "  for (int i = 0; i < QF_DESIGNED_TAPS; i++)\n"
        "    if (c.s.spfir.kernel[i] != QF_DESIGNED_KERNEL[i]) return 5;\n"
        "  return 0;\n}\n")
    exe = tmp_path / "main"
    subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror",
                    f"-I{ROOT / 'include'}", f"-I{tmp_path}", str(src), str(BUILD / "libqfilter.a"),
                    "-lm", "-o", str(exe)], check=True)
    assert subprocess.run([str(exe)]).returncode == 0
    assert paths["header"].is_file()


def test_cli_writes_outputs_and_plots(tmp_path):
    cap = ROOT / "captures" / "synth_short.pss"
    res = subprocess.run([sys.executable, "-m", "qfilter.design", "--signal", f"{cap}:1",
                          "--noise", f"{cap}:0", "--segment", "128", "--out",
                          str(tmp_path / "d"), "--plots", str(tmp_path / "plots"),
                          "--compare-segments"], capture_output=True, text=True,
                         cwd=ROOT / "host_tools")
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "d.settings").read_text().splitlines()[-1].startswith("spfir kernel=")
    for png in ("spectra.png", "gains.png", "kernels.png", "segments.png"):
        assert (tmp_path / "plots" / png).stat().st_size > 1000
