# SPDX-License-Identifier: MIT
"""The binding's batch call against the C tool, and how the library is found.

Runs twice: in the development suite (`make test-py`: the checkout's qfilter,
build/libqfilter.so) and from a fresh venv outside the tree with the wheel
installed (`make test-wheel`, QF_WHEEL_TEST=1: the wheel's own libqfilter.so
and bin/qf-replay, no QFILTER_LIB). Needs QF_ROOT (the checkout, for the
bundled captures) or the conftest's layout, and QF_BUILD (build/qf-replay,
the independent C program of the comparison).

The oracle is build/qf-replay's CSV (%.9g: float32 round-trips), not the
binding: every output component must equal it bit for bit, every status by
name.
"""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import qfilter
from qfilter import binding as qb
from qfilter import capture as qc

ROOT = Path(os.environ.get("QF_ROOT") or Path(__file__).resolve().parents[2])
BUILD = Path(os.environ.get("QF_BUILD") or ROOT / "build")
CAPTURE = ROOT / "captures" / "synth_default.pss"
IN_WHEEL = os.environ.get("QF_WHEEL_TEST") == "1"
SETTINGS = ["none", "spfir predict=2 trace=5", "epfir binomial=6", "des alpha=0.3 tau=1",
            "kalman model=ca predict=1", "oneeuro min_cutoff=0.5 beta=10",
            "adaptive ahead=1 speed_window=4"]


def replay_csv(exe: Path, settings: str, device: int):
    words = settings.split()
    cmd = [str(exe), "--filter", words[0], *[f"--set={w}" for w in words[1:]],
           "--device", str(device), str(CAPTURE)]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    header = lines[0].split(",")
    assert header == ["t", "qw", "qx", "qy", "qz", "status", "px", "py", "pz"]
    rows = [ln.split(",") for ln in lines[1:]]
    vals = np.array([[float(r[k]) for k in (1, 2, 3, 4, 6, 7, 8)] for r in rows])
    return vals.astype(np.float32), [r[5] for r in rows]


@pytest.fixture(scope="module")
def capture():
    cap = qc.read(CAPTURE)
    assert cap.ndev == 2 and cap.p is not None and len(cap.t_ns) == 1808
    return cap


@pytest.mark.parametrize("settings", SETTINGS)
def test_batch_equals_qf_replay_bit_for_bit(capture, settings):
    exe = BUILD / "qf-replay"
    if not exe.is_file():
        pytest.skip(f"{exe} not built (make tools)")
    dev = 1  # the moving device of the bundled capture
    want, want_status = replay_csv(exe, settings, dev)
    st, out = qb.Chain(settings).run_f32(capture.t_ns, capture.q[:, dev], capture.p[:, dev])
    assert len(st) == len(want) == 1808
    assert [qb.STATUS[int(s)] for s in st] == want_status
    # bit for bit: the float32 words, not a tolerance
    assert np.array_equal(out.view(np.uint32), want.view(np.uint32))
    # and the float64 view of run() holds the same numbers
    st2, qo, po = qb.Chain(settings).run(capture.t_ns, capture.q[:, dev], capture.p[:, dev])
    assert np.array_equal(st2, st)
    assert np.array_equal(qo, out[:, :4].astype(np.float64))
    assert np.array_equal(po, out[:, 4:].astype(np.float64))


def test_batch_equals_step_by_step(capture):
    """One C call per capture gives what one call per sample gives."""
    dev = 1
    n = 400
    t, q, p = capture.t_ns[:n], capture.q[:n, dev], capture.p[:n, dev]
    st, qo, po = qb.Chain("spfir predict=2").run(t, q, p)
    one = qb.Chain("spfir predict=2")
    for i in range(n):
        s, qi, pi = one.step(int(t[i]), q[i], p[i])
        assert s == st[i] and np.array_equal(qi, qo[i]) and np.array_equal(pi, po[i]), i


def test_batch_rejects_bad_shapes():
    ch = qb.Chain("none")
    with pytest.raises(ValueError, match=r"q must have shape \(3, 4\)"):
        ch.run([0, 1, 2], np.zeros((3, 3)))
    with pytest.raises(ValueError, match="p must have shape"):
        ch.run([0, 1], np.tile([1.0, 0, 0, 0], (2, 1)), np.zeros((2, 2)))
    st, q, p = ch.run([], np.zeros((0, 4)))  # an empty capture: one empty call
    assert st.shape == (0,) and q.shape == (0, 4) and p.shape == (0, 3)


def test_library_found_in_package_when_installed():
    lib_path = Path(qb.lib._name).resolve()
    pkg = Path(qfilter.__file__).resolve().parent
    if IN_WHEEL:
        assert not str(pkg).startswith(str(ROOT.resolve()) + os.sep), pkg
        assert "QFILTER_LIB" not in os.environ
        assert lib_path == pkg / "libqfilter.so"
        assert (pkg / "bin" / "qf-replay").is_file()
    else:
        assert lib_path in [c.resolve() for c in qb.library_candidates() if c.is_file()]


def _import_in(pkg_copy: Path, env_lib):
    env = {k: v for k, v in os.environ.items() if k != "QFILTER_LIB"}
    if env_lib is not None:
        env["QFILTER_LIB"] = str(env_lib)
    env["PYTHONPATH"] = str(pkg_copy)
    code = "from qfilter import binding as b; print(b.lib._name)"
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, cwd=pkg_copy, timeout=60)


def test_missing_library_names_QFILTER_LIB(tmp_path):
    """A package without its library (the situation of a wheel built without
    C): the import fails with a message naming QFILTER_LIB; with QFILTER_LIB
    set to a real library the same copy imports (the positive control)."""
    import shutil

    src = Path(qfilter.__file__).resolve().parent
    dst = tmp_path / "site" / "qfilter"
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("*.so", "bin", "__pycache__"))
    real = Path(qb.lib._name).resolve()
    ok = _import_in(tmp_path / "site", real)
    assert ok.returncode == 0, ok.stderr
    assert Path(ok.stdout.strip()).resolve() == real
    bad = _import_in(tmp_path / "site", tmp_path / "nonexistent.so")
    assert bad.returncode != 0
    assert "QFILTER_LIB" in bad.stderr and "ImportError" in bad.stderr
    assert "nonexistent.so (not found)" in bad.stderr


def test_bundled_tool_runs_when_installed(capture):
    """The qf-replay entry point (qfilter._tools: the wheel's bundled binary,
    else build/qf-replay) gives the same CSV as build/qf-replay; from the
    wheel's venv also through its console script."""
    ref = BUILD / "qf-replay"
    assert ref.is_file(), f"{ref} not built (make tools)"
    args = ["--filter", "spfir", "predict=2", str(CAPTURE)]
    want = subprocess.run([str(ref), *args], capture_output=True, timeout=60)
    assert want.returncode == 0, want.stderr
    assert len(want.stdout.splitlines()) == 1809
    entry = [sys.executable, "-c", "import sys; from qfilter._tools import qf_replay; "
             "sys.exit(qf_replay())"]
    cmds = [entry] + ([[str(Path(sys.executable).parent / "qf-replay")]] if IN_WHEEL else [])
    for cmd in cmds:
        got = subprocess.run(cmd + args, capture_output=True, timeout=60)
        assert got.returncode == 0, (cmd, got.stderr)
        assert got.stdout == want.stdout, cmd


def test_distribution_lists_match():
    """The wheel's pyproject and the development one declare the same
    dependencies and console scripts (bar the wheel's qf-replay)."""
    try:
        import tomllib
    except ImportError:  # Python < 3.11
        pytest.skip("tomllib needs Python 3.11")
    top = ROOT / "pyproject.toml"
    dev = ROOT / "host_tools" / "pyproject.toml"
    if not (top.is_file() and dev.is_file()):
        pytest.skip("no checkout")
    a = tomllib.loads(top.read_text())["project"]
    b = tomllib.loads(dev.read_text())["project"]
    assert a["dependencies"] == b["dependencies"]
    assert a["optional-dependencies"] == b["optional-dependencies"]
    assert a["version"] == b["version"] == qfilter.__version__
    scripts = dict(a["scripts"])
    assert scripts.pop("qf-replay") == "qfilter._tools:qf_replay"
    assert scripts == b["scripts"]
