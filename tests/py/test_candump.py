# SPDX-License-Identifier: MIT
"""candump -L logs of qfilter CAN traffic as captures: the Python reader
(qfilter.candump, written from docs/wire-format.md) against the capture it
encodes, the C reader (qfc-dump) against the Python one, and qf-replay of a
log against qf-replay of the capture. The logs are written here in Python,
so the C side is checked against an encoder it does not share code with;
the QEMU CAN test (make test-qemu-can) does the same with real candump logs."""

import os
import random
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT
from qfilter import candump as cd
from qfilter import capture as qc

BUILD = Path(os.environ.get("QF_BUILD", ROOT / "build"))
QFC_DUMP = BUILD / "qfc-dump"
REPLAY = BUILD / "qf-replay"
CAPTURE = ROOT / "captures" / "synth_short.pss"


def same32(a, b):
    """Equal as float32, NaN equal to NaN (the capture has dropouts)."""
    a, b = np.asarray(a, np.float32), np.asarray(b, np.float32)
    return a.shape == b.shape and bool(((a == b) | (np.isnan(a) & np.isnan(b))).all())


def test_crc32c_check_value():
    assert cd.crc32c(b"123456789") == 0xE3069283


def test_frame_round_trip():
    f = cd.encode_frame(3, 0x12345678, -5, (1.0, 0.0, 0.5, -0.25), (0.1, 0.2, 0.3))
    assert len(f) == cd.FRAME_SIZE
    dev, flags, seq, t, q, p = cd.decode_frame(f)
    assert (dev, flags, seq, t) == (3, cd.F_VALID | cd.F_POSITION, 0x12345678, -5)
    assert cd.decode_frame(f[:-1] + bytes([f[-1] ^ 1])) is None


def write_log(path, cap, lose=(), fd_every=0, dup=0.0, seed=1):
    """The capture as qf-tracker-sim --interleave sends it; `lose` holds
    (record, device, fragment) to leave out; every fd_every-th record as CAN FD;
    fragments repeated with probability dup; foreign, remote and error frames
    mixed in."""
    rng = random.Random(seed)
    lines = ["(0.000000) vcan0 123#DEADBEEF", "(0.000000) vcan0 07A80000#R",
             "(0.000000) vcan0 20000004#0000000000000000"]
    for r in range(len(cap)):
        fd = fd_every and r % fd_every == 0
        per_dev = []
        for d in range(cap.ndev):
            p = None if cap.p is None else cap.p[r, d]
            frame = cd.encode_frame(d, r, int(cap.t_ns[r]), cap.q[r, d], p)
            per_dev.append(cd.frames_of(frame, d, r, fd=fd))
        t = 1.0 + r * 0.001
        for k in range(len(per_dev[0])):
            for d in range(cap.ndev):
                if (r, d, k) in lose:
                    continue
                ident, is_fd, data = per_dev[d][k]
                lines.append(cd.format_line(t, "vcan0", ident, is_fd, data))
                if rng.random() < dup:
                    lines.append(cd.format_line(t, "vcan0", ident, is_fd, data))
        if r % 50 == 0:
            lines.append(f"({t:.6f}) vcan0 7FF#0102")  # standard id: never ours
    path.write_text("\n".join(lines) + "\n")


def test_python_reader_returns_the_capture(tmp_path):
    cap = qc.read(CAPTURE)
    log = tmp_path / "clean.log"
    write_log(log, cap, fd_every=5, dup=0.05)
    got = qc.read(log)
    assert got.format == "candump" and got.ndev == 2 and len(got) == len(cap)
    assert (got.t_ns == cap.t_ns).all()
    assert same32(got.q, cap.q)
    assert same32(got.p, cap.p)


def test_lost_fragment_is_a_dropout(tmp_path):
    cap = qc.read(CAPTURE)
    log = tmp_path / "lossy.log"
    lose = {(10, 1, 3), (11, 0, 0), (200, 1, 5)}
    write_log(log, cap, lose=lose)
    got = qc.read(log)
    assert len(got) == len(cap)
    dropouts = set(map(tuple, np.argwhere(np.isnan(cap.q[:, :, 0]))))
    nan = set(map(tuple, np.argwhere(np.isnan(got.q[:, :, 0]))))
    assert nan == dropouts | {(10, 1), (11, 0), (200, 1)}
    keep = ~np.isnan(got.q)
    assert (got.q[keep] == cap.q.astype(np.float32)[keep]).all()


def test_malformed_lines():
    with pytest.raises(qc.CaptureError, match="mem.*:2: candump"):
        qc.read(b"(1.0) vcan0 07A80000#00\n(1.0) vcan0 07A8#00\n", "candump")
    with pytest.raises(qc.CaptureError, match=":1: candump: bad data bytes"):
        qc.read(b"(1.0) vcan0 07A80000#001122334455667788\n")


needs_tools = pytest.mark.skipif(not (QFC_DUMP.exists() and REPLAY.exists()),
                                 reason="build/qfc-dump, build/qf-replay not built")


@needs_tools
def test_c_reader_equals_python_reader(tmp_path):
    cap = qc.read(CAPTURE)
    log = tmp_path / "lossy.log"
    rng = random.Random(5)
    lose = {(r, rng.randrange(2), rng.randrange(6)) for r in rng.sample(range(len(cap)), 30)}
    write_log(log, cap, lose=lose, fd_every=7, dup=0.1)
    py = qc.read(log)
    res = subprocess.run([str(QFC_DUMP), "--format", "candump", str(log)], capture_output=True,
                         text=True)
    assert res.returncode == 0, res.stderr
    rows = [ln.split(",") for ln in res.stdout.splitlines()[1:]]
    assert len(rows) == len(py) * 2
    t = np.array([int(r[0]) for r in rows[::2]], dtype=np.int64)
    vals = np.array([[float(v) for v in r[2:6] + r[7:10]] for r in rows],
                    dtype=np.float32).reshape(len(py), 2, 7)
    assert (t == py.t_ns).all()
    q32 = py.q.astype(np.float32)
    same = (vals[:, :, :4] == q32) | (np.isnan(vals[:, :, :4]) & np.isnan(q32))
    assert same.all(), np.argwhere(~same)[:5]
    dropouts = set(map(tuple, np.argwhere(np.isnan(cap.q[:, :, 0]))))
    # in an FD record (every 7th) only "fragment" 0 exists to be lost
    lost = {(r, d) for r, d, k in lose if r % 7 != 0 or k == 0}
    assert set(map(tuple, np.argwhere(np.isnan(vals[:, :, 0])))) == dropouts | lost


@needs_tools
@pytest.mark.parametrize("device", [0, 1])
def test_replay_of_log_equals_replay_of_capture(tmp_path, device):
    cap = qc.read(CAPTURE)
    log = tmp_path / "clean.log"
    write_log(log, cap, fd_every=3, dup=0.05)
    args = [str(REPLAY), "--filter", "oneeuro", "--device", str(device)]
    ref = subprocess.run(args + [str(CAPTURE)], capture_output=True, check=True).stdout
    got = subprocess.run(args + [str(log)], capture_output=True, check=True).stdout
    assert got == ref
