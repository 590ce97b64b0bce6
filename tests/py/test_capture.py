# SPDX-License-Identifier: MIT
"""Python capture readers/writers, and agreement with the C reader (qfc-dump)
on the bundled captures and on every CSV of /work/shared/datasets."""

import io
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, SHARED
from qfilter import capture as qc

BUILD = Path(os.environ.get("QF_BUILD", ROOT / "build"))
QFC_DUMP = BUILD / "qfc-dump"
CAPTURES = ROOT / "captures"
DATASET_CSVS = sorted((SHARED / "datasets").glob("*/*.csv"))
BUNDLED = sorted(CAPTURES.glob("*.pss")) + sorted(CAPTURES.glob("*.truth.csv"))

THESIS_LINES = (
    "21.0001 : -0.193 -0.185 0.044 ((0.085335] -0.699060 -0.705084 -0.083000) 0.054 -0.187 "
    "0.051 ((0.374793] 0.002215 -0.927106 -0.000763)\n"
    "21.0640 : -0.193 -0.185 0.044 ((0.084453] -0.698900 -0.705541 -0.081353) 0.054 -0.187 "
    "0.051 ((0.375382] 0.003061 -0.926860 -0.002957)\n"
)


def test_thesis_table_4_2_lines():
    cap = qc.read(THESIS_LINES.encode())
    assert cap.format == "pss"
    assert cap.ndev == 2 and len(cap) == 2
    assert cap.t_ns.tolist() == [21_000_100_000, 21_064_000_000]
    np.testing.assert_array_equal(cap.p[0, 0], [-0.193, -0.185, 0.044])
    np.testing.assert_array_equal(cap.q[0, 0], [0.085335, -0.699060, -0.705084, -0.083000])
    np.testing.assert_array_equal(cap.p[1, 1], [0.054, -0.187, 0.051])
    np.testing.assert_array_equal(cap.q[1, 1], [0.375382, 0.003061, -0.926860, -0.002957])
    # the thesis's quaternions are unit to the printed precision
    np.testing.assert_allclose(np.linalg.norm(cap.q, axis=2), 1.0, atol=2e-6)


def test_writer_reproduces_thesis_lines():
    cap = qc.read(THESIS_LINES.encode())
    out = io.StringIO()
    qc.write_pss(out, cap.t_ns, cap.q, cap.p)
    assert out.getvalue() == THESIS_LINES


@pytest.mark.parametrize("text,ns", [
    ("21.0001", 21_000_100_000), ("0", 0), ("-0", 0), ("+3", 3_000_000_000),
    (".5", 500_000_000), ("5.", 5_000_000_000),
    ("1706706424.8986781", 1_706_706_424_898_678_100),
    ("1706706408.530490758", 1_706_706_408_530_490_758),
    ("-0.003678952473958", -3_678_952), ("866.0666666666666", 866_066_666_667),
    ("1.5e-3", 1_500_000), ("2E+2", 200_000_000_000), ("1e9", 10**18),
    ("0.0000000005", 1), ("-0.0000000005", -1), ("0.00000000049999", 0), ("1e-30", 0),
    ("9223372036.854775807", 2**63 - 1), ("00000000000000000000000000001", 10**9),
])
def test_parse_seconds_exact(text, ns):
    assert qc.parse_seconds(text) == ns


@pytest.mark.parametrize("text", ["", "abc", "1.2.3", "nan", "inf", "1e", "--1", ".", "1e+",
                                  " 1", "1 ", "9223372036.8547758075", "1e10", "0x10", "1,5"])
def test_parse_seconds_rejects(text):
    with pytest.raises(ValueError):
        qc.parse_seconds(text)


def test_format_seconds_inverts_parse():
    for ns in [0, 1, -1, 999_999_999, -1_500_050_000, 1_706_706_408_530_490_758]:
        assert qc.parse_seconds(qc.format_seconds(ns)) == ns
    assert qc.format_seconds(-1_500_050_000, 4) == "-1.5001"  # half away from zero
    assert qc.format_seconds(-40_000, 4) == "0.0000"


def test_csv_positions_nan_extra_columns():
    text = (b"\xef\xbb\xbft,qw,qx,qy,qz,gyr,px,py,pz,movement\r\n# c\r\n\r\n"
            b"0.5, 1, 0, 0, 0, junk, 0.1, 0.2, 0.3, 1\r\n"
            b"1.000000001,nan,NaN,nan,nan,,nan,nan,nan,\r\n"
            b"1.5e0,-0.5,0.5,0.5,0.5,x,1,2,3,0")
    cap = qc.read(text)
    assert cap.format == "csv" and cap.ndev == 1
    assert cap.t_ns.tolist() == [500_000_000, 1_000_000_001, 1_500_000_000]
    np.testing.assert_array_equal(cap.q[0, 0], [1, 0, 0, 0])
    np.testing.assert_array_equal(cap.p[0, 0], [0.1, 0.2, 0.3])
    assert np.isnan(cap.q[1]).all() and np.isnan(cap.p[1]).all()
    np.testing.assert_array_equal(cap.q[2, 0], [-0.5, 0.5, 0.5, 0.5])


def test_csv_roundtrip_through_writer(tmp_path):
    rng = np.random.default_rng(5)
    t = np.cumsum(rng.integers(1, 10**8, size=50)) - 10**9
    q = rng.normal(size=(50, 4))
    p = rng.normal(size=(50, 3))
    q[7] = np.nan
    path = tmp_path / "x.csv"
    qc.write_csv(path, t, q, p, extra={"flag": np.arange(50)})
    cap = qc.read(path)
    assert cap.t_ns.tolist() == t.tolist()
    np.testing.assert_allclose(cap.q[:, 0], q, rtol=1e-8)
    np.testing.assert_allclose(cap.p[:, 0], p, rtol=1e-8)


MALFORMED = [
    (b"t,qw,qx,qy,qz\n0,1,0,0,0\n1,1,0,zero,0\n", "<memory>:3: malformed number in column qy"),
    (b"t,qw,qx,qy,qz\n0,1,0,0\n", "<memory>:2: expected 5 fields"),
    (b"t,qw,qx,qy,qz\n0,1,,0,0\n", "<memory>:2: malformed number in column qx"),
    (b"t,qw,qx,qy,qz\nx,1,0,0,0\n", "<memory>:2: malformed number in column t"),
    (b"t,qw,qx,qy,qz\n0,1e99,0,0,0\n", "<memory>:2: number out of range"),
    (b"t,qx,qw,qy,qz\n", "<memory>:1: CSV header must start with t,qw,qx,qy,qz"),
    (b"t,qw,qx,qy,qz,px,py\n", "<memory>:1: need all of px,py,pz"),
    (b"hello world\n", "<memory>:1: cannot tell the format"),
    (b"1 : 0 0 0 ((1] 0 0 0)\n2 : 0 0 0 ((1] 0 0 0) 0 0 0 ((1] 0 0 0)\n",
     "<memory>:2: 2 devices, but earlier records have 1"),
    (b"1 : 0 0 0 (1] 0 0 0)\n", "<memory>:1: malformed device 0"),
    (b"1 : 0 0 0 ((1] 0 0 0\n", "<memory>:1: malformed device 0"),
    (b"1 :\n", "<memory>:1: no device data"),
    (b"\n\nx : 0 0 0 ((1] 0 0 0)\n", "<memory>:3: malformed time"),
    (b"1 :" + b" 0 0 0 ((1] 0 0 0)" * 9 + b"\n", "<memory>:1: more than 8 devices"),
    (b"t,qw,qx,qy,qz\n0,1\0,0,0,0\n", "<memory>:2: NUL byte"),
    (b"t,qw,qx,qy,qz\n1,1,0,0,0" + b" " * 5000 + b"\n", "<memory>:2: line longer than 4095"),
]


@pytest.mark.parametrize("text,message", MALFORMED)
def test_malformed_inputs_name_file_and_line(text, message):
    with pytest.raises(qc.CaptureError, match=message.replace("(", r"\(")):
        qc.read(text)


def test_error_message_names_the_file(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("t,qw,qx,qy,qz\n0,1,0,0,0\n0.1,1,0,0\n")
    with pytest.raises(qc.CaptureError, match=f"{path}:3: expected 5 fields"):
        qc.read(path)


# ---- agreement with the C reader ---------------------------------------------


def c_dump(path):
    """The C reader's records: t_ns (N,), q (N,ndev,4) float32, has_p, p."""
    res = subprocess.run([str(QFC_DUMP), str(path)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    rows = [ln.split(",") for ln in res.stdout.splitlines()[1:]]
    ndev = max(int(r[1]) for r in rows) + 1
    n = len(rows) // ndev
    t = np.array([int(r[0]) for r in rows[::ndev]], dtype=np.int64)
    vals = np.array([[float(v) for v in r[2:6] + r[7:10]] for r in rows], dtype=np.float32)
    has_p = {int(r[6]) for r in rows}
    vals = vals.reshape(n, ndev, 7)
    return t, vals[:, :, :4], has_p, vals[:, :, 4:]


def assert_same_float32(a64, b32):
    a32 = np.asarray(a64, dtype=np.float64).astype(np.float32)
    assert a32.shape == b32.shape
    same = (a32 == b32) | (np.isnan(a32) & np.isnan(b32))
    assert same.all(), np.argwhere(~same)[:5]


@pytest.mark.parametrize("path", BUNDLED + DATASET_CSVS, ids=lambda p: p.name)
def test_c_and_python_readers_agree(path):
    cap = qc.read(path)
    t, q, has_p, p = c_dump(path)
    assert len(cap) == len(t) > 0
    assert cap.t_ns.tolist() == t.tolist()
    assert_same_float32(cap.q, q)
    assert has_p == {1 if cap.p is not None else 0}
    if cap.p is not None:
        assert_same_float32(cap.p, p)


def test_every_dataset_csv_is_present():
    assert len(DATASET_CSVS) == 15


@pytest.mark.parametrize("path", sorted(CAPTURES.glob("*.pss")), ids=lambda p: p.name)
def test_c_and_python_pss_writers_agree_byte_for_byte(path):
    res = subprocess.run([str(QFC_DUMP), "--pss", str(path)], capture_output=True)
    assert res.returncode == 0
    cap = qc.read(path)
    out = io.StringIO()
    qc.write_pss(out, cap.t_ns, cap.q, cap.p)
    assert res.stdout.decode() == out.getvalue() == path.read_text()


def test_c_reader_reports_file_and_line(tmp_path):
    path = tmp_path / "bad.pss"
    path.write_text("1 : 0 0 0 ((1] 0 0 0)\n2 : 0 0 0 ((1] 0 0 zz)\n")
    res = subprocess.run([str(QFC_DUMP), str(path)], capture_output=True, text=True)
    assert res.returncode == 1
    assert f"{path}:2: malformed quaternion z: 'zz'" in res.stderr
