# SPDX-License-Identifier: MIT
"""qf-replay CLI: options, errors, output contract, agreement with the
library through the binding, every dataset, --config, constant memory."""

import os
import re
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, SHARED
from qfilter import binding as qb
from qfilter import capture as qc
from qfilter.demo import parse_replay_output

BUILD = Path(os.environ.get("QF_BUILD", ROOT / "build"))
REPLAY = BUILD / "qf-replay"
CAPTURES = ROOT / "captures"
DEFAULT = CAPTURES / "synth_default.pss"
SHORT = CAPTURES / "synth_short.pss"
DATASETS = sorted((SHARED / "datasets").glob("*/*.csv"))
STATUS_NAMES = set(qb.STATUS.values())


def replay(*args, stdin=None):
    return subprocess.run([str(REPLAY), *map(str, args)], capture_output=True, text=True,
                          input=stdin)


def registered_families():
    text = (ROOT / "include/qfilter/families.def").read_text()
    return re.findall(r"^QF_FAMILY\((\w+),", text, re.M)


FAMILIES = registered_families()


def test_help_and_list_filters():
    res = replay("--help")
    assert res.returncode == 0
    assert res.stdout.startswith("usage: qf-replay")
    for opt in ["--format", "--device", "--filter", "--kernel", "--future", "--predict",
                "--trace", "--trace-weights", "--alpha", "--tau", "--interp", "--model",
                "--process", "--measure", "--min-cutoff", "--beta", "--d-cutoff", "--config"]:
        assert opt in res.stdout
    res = replay("--list-filters")
    assert res.returncode == 0
    assert res.stdout.split() == FAMILIES


@pytest.mark.parametrize("args,code,message", [
    (["--bogus", "1", SHORT], 2, "unknown option '--bogus'"),
    ([SHORT, "--alpha"], 2, "option --alpha needs a value"),
    (["--format", "xml", SHORT], 2, "--format must be auto, pss, csv or candump"),
    (["--device", "x", SHORT], 2, "--device must be an integer"),
    (["--device", "-1", SHORT], 2, "--device must be an integer"),
    (["--filter", "nosuch", SHORT], 2, "unknown filter 'nosuch'"),
    ([], 2, "no capture given"),
    ([SHORT, SHORT], 2, "more than one capture"),
    (["--alpha", "0.5", SHORT], 2, "invalid setting alpha=0.5 for filter none"),
    (["--predict", "abc", SHORT], 2, "invalid setting predict=abc"),
    (["--trace-weights", "gauss", SHORT], 2, "invalid setting trace_weights=gauss"),
    (["--set", "max_gap_ms", SHORT], 2, "--set needs KEY=VALUE"),
    (["--set", "unit_tolerance=2", SHORT], 2, "invalid settings for filter none"),
    (["--device", "2", SHORT], 1, "--device 2: the capture has fewer devices"),
    (["/nonexistent.pss"], 1, "/nonexistent.pss: cannot open"),
    (["--format", "pss", CAPTURES / "synth_short.truth.csv"], 1, "malformed time"),
    (["--config", "/nonexistent.cfg", SHORT], 1, "/nonexistent.cfg: cannot open"),
])
def test_bad_options_and_input_exit_nonzero_with_one_line(args, code, message):
    res = replay(*args)
    assert res.returncode == code
    last = res.stderr.strip().splitlines()[-1]
    assert last.startswith("qf-replay: ")
    assert message in last


def test_malformed_capture_names_file_and_line(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("t,qw,qx,qy,qz\n0,1,0,0,0\n0.01,1,0,0,0\n0.02,1,0,x,0\n0.03,1,0,0,0\n")
    res = replay(path)
    assert res.returncode == 1
    assert res.stderr.strip() == f"qf-replay: {path}:4: malformed number in column qy: 'x'"
    assert res.stdout.count("\n") == 3  # header and the two good rows


@pytest.mark.parametrize("capture,device", [(DEFAULT, 0), (DEFAULT, 1), (SHORT, 1)])
def test_output_contract(capture, device):
    cap = qc.read(capture)
    res = replay("--device", device, capture)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert lines[0] == "t,qw,qx,qy,qz,status,px,py,pz"
    assert len(lines) == len(cap) + 1  # one row per input sample, dropouts included
    assert all(re.match(r"-?\d+\.\d{9},", ln) for ln in lines[1:])
    t_ns, q, status = parse_replay_output(res.stdout)
    assert np.array_equal(t_ns, cap.t_ns)  # the input's time, exactly
    assert set(status) <= STATUS_NAMES
    assert np.isfinite(q).all()
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-6)
    dropped = np.isnan(cap.q[:, device, 0])
    assert [s for s, d in zip(status, dropped) if d] == ["reject_nonfinite"] * dropped.sum()


def test_none_filter_is_normalised_sign_continuous_input():
    """Oracle in numpy: q/|q| with the sign of the previous output; a rejected
    row repeats the previous output (docs/filters.md, guard)."""
    cap = qc.read(DEFAULT)
    t_ns, q, status = parse_replay_output(replay("--device", 1, DEFAULT).stdout)
    prev = None
    for i in range(len(cap)):
        raw = cap.q[i, 1]
        if np.isnan(raw).any():
            assert status[i] == "reject_nonfinite"
            np.testing.assert_array_equal(q[i], prev)
            continue
        want = raw / np.linalg.norm(raw)
        if prev is not None and np.dot(want, prev) < 0:
            want = -want
        np.testing.assert_allclose(q[i], want, atol=2e-7)
        prev = q[i]


def test_csv_without_positions_has_no_position_columns(tmp_path):
    path = tmp_path / "q.csv"
    path.write_text("t,qw,qx,qy,qz,extra\n0,1,0,0,0,a\n0.03,0.99,0.1,0,0,b\n0.06,nan,nan,nan,nan,c\n")
    res = replay(path)
    assert res.returncode == 0
    lines = res.stdout.splitlines()
    assert lines[0] == "t,qw,qx,qy,qz,status"
    assert lines[1] == "0.000000000,1,0,0,0,ok"
    assert lines[3].endswith(",reject_nonfinite") and lines[3].split(",")[1:5] == \
        lines[2].split(",")[1:5]


def test_stdin_and_format_option():
    text = SHORT.read_text()
    a = replay("--device", 1, SHORT)
    b = replay("--device", 1, "--format", "pss", "-", stdin=text)
    assert a.returncode == b.returncode == 0
    assert a.stdout == b.stdout


def test_empty_capture_prints_the_header(tmp_path):
    path = tmp_path / "e.csv"
    path.write_text("t,qw,qx,qy,qz\n")
    res = replay(path)
    assert res.returncode == 0 and res.stdout == "t,qw,qx,qy,qz,status\n"


# ---- the tool is only plumbing: same result as the library through the binding


@pytest.mark.parametrize("family", FAMILIES)
def test_replay_equals_library_through_binding(family):
    cap = qc.read(SHORT)
    res = replay("--filter", family, "--device", 1, SHORT)
    assert res.returncode == 0, res.stderr
    _, q, status = parse_replay_output(res.stdout)
    st, q_lib, _ = qb.Chain(family).run(cap.t_ns, cap.q[:, 1], cap.p[:, 1])
    assert status == [qb.STATUS[s] for s in st]
    np.testing.assert_array_equal(q.astype(np.float32), q_lib.astype(np.float32))


@pytest.mark.parametrize("text", ["spfir kernel=1,4,6,4,1 predict=2 trace=5",
                                  "adaptive form=incremental", "adaptive form=incremental ahead=2"])
def test_replay_fixed_equals_fixed_point_binding(text):
    """--fixed runs qf_fx_chain: the binding's FxChain gives the same rows."""
    cap = qc.read(SHORT)
    family, *keys = text.split()
    res = replay("--fixed", "--filter", family, *keys, "--device", 1, SHORT)
    assert res.returncode == 0, res.stderr
    _, q, status = parse_replay_output(res.stdout)
    st, q_fx, _ = qb.FxChain(text).run(cap.t_ns, cap.q[:, 1], cap.p[:, 1])
    assert status == [qb.STATUS[s] for s in st]
    np.testing.assert_array_equal(q.astype(np.float32), q_fx.astype(np.float32))
    # and it is not the float chain's output (the two builds round differently)
    _, q_fl, _ = qb.Chain(text).run(cap.t_ns, cap.q[:, 1], cap.p[:, 1])
    assert not np.array_equal(q_fx.astype(np.float32), q_fl.astype(np.float32))


def test_replay_fixed_without_fixed_point_build():
    """The adaptive filter's direct form (its default) has no fixed-point build."""
    res = replay("--fixed", "--filter", "adaptive", SHORT)
    assert res.returncode == 2
    assert res.stderr.strip() == ("qf-replay: invalid settings for filter adaptive in fixed point"
                                  " (err_param)")


CHAIN_OPTIONS = [
    (["--predict", "1.5", "--trace", "3", "--trace-weights", "uniform"],
     "predict=1.5 trace=3 trace_weights=uniform"),
    (["--predict=2", "--trace=4", "--set", "max_gap_ms=60", "--set", "max_jump=1.0"],
     "predict=2 trace=4 max_gap_ms=60 max_jump=1.0"),
]


@pytest.mark.parametrize("args,settings", CHAIN_OPTIONS)
def test_chain_options_map_to_keys(args, settings):
    cap = qc.read(SHORT)
    res = replay(*args, "--device", 1, SHORT)
    assert res.returncode == 0, res.stderr
    _, q, status = parse_replay_output(res.stdout)
    st, q_lib, _ = qb.Chain("none " + settings).run(cap.t_ns, cap.q[:, 1], cap.p[:, 1])
    assert status == [qb.STATUS[s] for s in st]
    np.testing.assert_array_equal(q.astype(np.float32), q_lib.astype(np.float32))


# (family, --config text, the same on the command line)
CONFIG_CASES = [
    ("none", "none\npredict=1 trace=3\n", ["--filter", "none", "--predict", "1", "--trace", "3"]),
    ("spfir", "spfir kernel=1,2,3,2,1 future=1\n# comment\npredict=1",
     ["--filter", "spfir", "--kernel", "1,2,3,2,1", "--future", "1", "--predict", "1"]),
    ("epfir", "epfir kernel=1,2,3,2,1 future=1",
     ["--filter", "epfir", "--kernel", "1,2,3,2,1", "--future", "1"]),
    ("des", "des alpha=0.4 tau=1.5 interp=lerp",
     ["--filter", "des", "--alpha", "0.4", "--tau", "1.5", "--interp", "lerp"]),
    ("kalman", "kalman model=ca process=0.0001 measure=0.01",
     ["--filter", "kalman", "--model", "ca", "--process", "0.0001", "--measure", "0.01"]),
    ("oneeuro", "oneeuro min_cutoff=0.8 beta=0.3 d_cutoff=1.5",
     ["--filter", "oneeuro", "--min-cutoff", "0.8", "--beta", "0.3", "--d-cutoff", "1.5"]),
]


@pytest.mark.parametrize("family,text,args", CONFIG_CASES, ids=[c[0] for c in CONFIG_CASES])
def test_config_file_equals_command_line(tmp_path, family, text, args):
    if family not in FAMILIES:
        pytest.skip(f"{family} is not registered in this build")
    cfg = tmp_path / "f.cfg"
    cfg.write_text(text)
    a = replay("--config", cfg, "--device", 1, SHORT)
    b = replay(*args, "--device", 1, SHORT)
    assert a.returncode == 0, a.stderr
    assert b.returncode == 0, b.stderr
    assert a.stdout == b.stdout
    # and the configuration really changes something (except the identity filter)
    c = replay("--filter", family, "--device", 1, SHORT)
    assert (a.stdout != c.stdout) or family == "none"


def test_config_then_options_override(tmp_path):
    cfg = tmp_path / "f.cfg"
    cfg.write_text("none predict=3 trace=2\n")
    a = replay("--config", cfg, "--predict", "1", "--device", 1, SHORT)
    b = replay("--predict", "1", "--trace", "2", "--device", 1, SHORT)
    assert a.returncode == b.returncode == 0
    assert a.stdout == b.stdout


def test_config_errors(tmp_path):
    cfg = tmp_path / "bad.cfg"
    cfg.write_text("# settings\nnone\npredict=1 trace=banana\n")
    res = replay("--config", cfg, SHORT)
    assert res.returncode == 1
    assert res.stderr.strip() == f"qf-replay: {cfg}:3: invalid setting 'trace=banana'"
    if len(FAMILIES) > 1:
        cfg.write_text(FAMILIES[1] + "\n")
        res = replay("--config", cfg, "--filter", "none", SHORT)
        assert res.returncode == 2 and "conflicts" in res.stderr


# ---- every recorded dataset, every family -----------------------------------


@pytest.mark.parametrize("path", DATASETS, ids=lambda p: p.name)
def test_every_dataset_replays_without_nan(path):
    n_in = len(qc.read(path))
    for family in FAMILIES:
        res = replay("--filter", family, path)
        assert res.returncode == 0, res.stderr
        assert res.stdout.count("\n") == n_in + 1
        assert "nan" not in res.stdout.lower() and "inf" not in res.stdout.lower()


# ---- constant memory ----------------------------------------------------------


def peak_rss_kib(pid: int) -> int:
    """VmHWM: peak resident set of the process's own image (reset by exec,
    unlike ru_maxrss, which counts the pre-exec copy of this interpreter)."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0


def test_streams_in_constant_memory():
    """300 000 samples piped through stdin; the peak RSS seen early in the
    output stream and at its end must be the same (and small)."""
    n_samples = 300_000
    proc = subprocess.Popen([str(REPLAY), "--predict", "1", "-"], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE)

    def feed():
        proc.stdin.write(b"t,qw,qx,qy,qz,px,py,pz\n")
        block = 10_000
        for start in range(0, n_samples, block):
            rows = [f"{i // 100}.{i % 100:02d}0,{np.cos(i * 1e-3):.6f},{np.sin(i * 1e-3):.6f},0,0,"
                    f"{i % 7},0,1\n" for i in range(start, min(n_samples, start + block))]
            proc.stdin.write("".join(rows).encode())
        proc.stdin.close()

    writer = threading.Thread(target=feed)
    writer.start()
    lines = 0
    readings = []
    while True:
        chunk = proc.stdout.read(1 << 14)
        if not chunk:
            break
        lines += chunk.count(b"\n")
        if lines > n_samples // 100:
            rss = peak_rss_kib(proc.pid)
            if rss:
                readings.append(rss)
    writer.join()
    assert proc.wait() == 0
    assert lines == n_samples + 1
    assert len(readings) > 10
    assert readings[-1] - readings[0] < 256  # KiB: no growth with the stream
    assert readings[-1] < 8 * 1024
