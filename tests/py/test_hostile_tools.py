# SPDX-License-Identifier: MIT
"""Hostile inputs to the Python tools (issue 15): tiny, empty, NaN-only, truncated
and out-of-order captures, bad option values.

The contract every entry point is held to (host_tools/qfilter/usable.py):
* no traceback: main() returns (or argparse exits) 0, 1 (unusable data) or 2 (usage);
* a failure says why on stderr, its last line starting with the tool's name,
  and writes no file;
* a success reports only finite numbers (JSON parsed strictly, no nan/inf in the
  settings texts).
Tools are called in-process (main(argv)) for speed; one subprocess per tool checks
the exit code and the one-line stderr of the command line itself.
"""

import contextlib
import io
import json
import math
import re
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, event, example, given, settings, strategies as st
from hypothesis.errors import InvalidArgument

from conftest import ROOT
from qfilter import candump
from qfilter import capture as qc

CAPTURE = ROOT / "captures" / "synth_short.pss"
TRUTH = ROOT / "captures" / "synth_short.truth.csv"
BUILD = ROOT / "build"

FAST = settings(max_examples=25, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
SLOW = settings(FAST, max_examples=4)  # qf-view export renders frames, qf-check many filters

NONFINITE = re.compile(r"(?<![a-z_])(nan|inf|infinity)(?![a-z_])", re.IGNORECASE)


# ---- hostile captures ---------------------------------------------------------------
def _rows(kind: str, n: int, rng) -> np.ndarray:
    """(n, 4) quaternions: a slow random walk, NaN-only, with dropouts, or wild values."""
    if kind == "nan":
        return np.full((n, 4), np.nan)
    if kind == "wild":
        pool = np.array([0.0, -0.0, 1e-30, 1e30, 3.4e38, -3.4e38, np.inf, -np.inf, np.nan, 1, -1])
        return pool[rng.integers(0, len(pool), (n, 4))]
    v = np.cumsum(rng.normal(scale=0.02, size=(n, 3)), axis=0)
    ang = np.linalg.norm(v, axis=1, keepdims=True)
    q = np.hstack([np.cos(ang / 2), np.sin(ang / 2) * v / np.maximum(ang, 1e-12)])
    if kind == "dropouts":
        q[rng.random(n) < 0.3] = np.nan
    return q


def _times(kind: str, n: int, rng) -> np.ndarray:
    """int64 ns: regular 30 Hz, jittered, with a repeat, a step back or a far jump."""
    t = 10_000_000_000 + np.arange(n, dtype=np.int64) * 33_300_000
    if kind == "jitter":
        t = t + rng.integers(-5, 6, n) * 1_000_000
    elif kind == "repeat" and n > 1:
        i = int(rng.integers(1, n))
        t[i] = t[i - 1]
    elif kind == "back" and n > 1:
        i = int(rng.integers(1, n))
        t[i] = t[i - 1] - 50_000_000
    elif kind == "far" and n > 1:
        t[int(rng.integers(1, n)):] += 9_000_000_000 * 1_000_000_000
    return t


@st.composite
def captures(draw, max_rows: int = 40):
    """(text, fmt, rows, times kind, rows kind, truncated, t_ns, q): a capture file's
    text and what was written into it."""
    fmt = draw(st.sampled_from(["csv", "pss"]))
    if draw(st.integers(0, 3)) == 0:  # a usable one now and then: the success path too
        n, rows, times = draw(st.integers(min(20, max_rows), max_rows)), "walk", "regular"
    else:
        n = draw(st.one_of(st.integers(0, 4), st.integers(5, max_rows)))
        rows = draw(st.sampled_from(["walk", "walk", "dropouts", "nan", "wild"]))
        times = draw(st.sampled_from(["regular", "regular", "jitter", "repeat", "back", "far"]))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    t, q = _times(times, n, rng), _rows(rows, n, rng)
    buf = io.StringIO()
    if fmt == "csv":
        qc.write_csv(buf, t, q)
    else:  # two devices, as the thesis's captures (device 0 the same rows)
        qc.write_pss(buf, t, np.stack([q, q], axis=1))
    text = buf.getvalue()
    cut = draw(st.one_of(st.none(), st.none(), st.integers(0, max(len(text) - 1, 0))))
    if cut is not None:
        text = text[:cut]
    return text, fmt, n, times, rows, cut is not None, t, q


def _strict_json(text: str):
    def bad(name):
        raise AssertionError(f"non-finite number {name} in JSON output")

    return json.loads(text, parse_constant=bad)


def _run(main, argv):
    """(exit code, stdout, stderr) of an in-process main(argv); RuntimeWarnings (NaN
    arithmetic) are errors: a tool that computes on NaN has not refused its input."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), \
            warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        try:
            rc = main(argv)
        except SystemExit as e:  # argparse's usage errors; SystemExit("msg") is exit 1
            rc = e.code
            if isinstance(rc, str):
                print(rc, file=err)
                rc = 1
    with contextlib.suppress(InvalidArgument):  # outside @given: no statistics
        event(f"exit {rc}")  # --hypothesis-show-statistics: how often each path ran
    return rc, out.getvalue(), err.getvalue()


def _refused(prog, rc, err, outdir: Path):
    assert rc in (1, 2), (rc, err)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert lines and lines[-1].startswith(prog + ":"), err
    assert "Traceback" not in err
    assert not outdir.exists() or not any(outdir.iterdir()), sorted(outdir.iterdir())


def _finite_texts(paths):
    for p in paths:
        text = Path(p).read_text()
        if p.suffix == ".json":
            _strict_json(text)
        else:
            assert not NONFINITE.search(text), (p, NONFINITE.search(text))


# ---- the readers ---------------------------------------------------------------------
@FAST
@given(captures(max_rows=12))
def test_capture_reader_reads_or_says_where(cap):
    text, fmt, n, times, rows, truncated, t, q = cap
    try:
        c = qc.read(text.encode(), "auto")
    except qc.CaptureError as e:
        assert re.match(r"<memory>:\d+: ", str(e)), str(e)
        assert truncated, f"an untruncated written capture was refused: {e}"
        return
    assert c.t_ns.dtype == np.int64 and c.q.shape == (len(c), c.ndev, 4)
    if truncated:  # a cut inside the last line may still parse: never more records
        assert len(c) <= n
    else:  # what the writer wrote comes back: the times exactly, the dropouts where they were
        assert len(c) == n
        assert np.array_equal(c.t_ns, t)
        assert np.array_equal(np.isnan(c.q[:, 0]), np.isnan(q))
        fin = np.isfinite(q) & (np.abs(q) < 1e30)
        assert np.allclose(c.q[:, 0][fin], q[fin], rtol=1e-6, atol=1e-6)


@FAST
@given(st.binary(max_size=300))
def test_capture_reader_on_random_bytes(data):
    try:
        c = qc.read(data)
    except qc.CaptureError as e:
        assert str(e).startswith("<memory>:"), str(e)
        return
    assert c.q.shape[0] == len(c.t_ns)


def _decimal_ns(text: str):
    """Oracle: decimal seconds -> ns with Python's decimal (half away from zero); None
    if not a decimal number, 'range' if beyond int64."""
    import decimal

    if not re.fullmatch(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?", text):
        return None
    with decimal.localcontext() as ctx:
        ctx.prec, ctx.Emax, ctx.Emin = 400, 10**6, -(10**6)
        try:
            d = decimal.Decimal(text) * 10**9
        except (decimal.Overflow, decimal.InvalidOperation):
            return "range"
        if abs(d) > 2**63:
            return "range"
        ns = int(abs(d).quantize(decimal.Decimal(1), rounding=decimal.ROUND_HALF_UP))
    ns = -ns if d < 0 else ns
    return ns if -(2**63) < ns < 2**63 else "range"


@FAST
@given(st.one_of(st.text(alphabet="0123456789+-.eEnaifINF", max_size=30),
                 st.builds(lambda sign, whole, frac, exp: sign + whole + frac + exp,
                           st.sampled_from(["", "+", "-"]),
                           st.text(alphabet="0123456789", max_size=21),
                           st.one_of(st.just(""), st.text(alphabet="0123456789", max_size=21
                                                          ).map(lambda f: "." + f)),
                           st.one_of(st.just(""), st.integers(-9999, 9999).map(
                               lambda e: f"e{e:+d}")))))
@example("0.0000000005")  # exact halves of a nanosecond round away from zero
@example("-0.0000000005")
@example("1.5e-9")
@example("0.00000000049999")
@example("9223372036.854775807")  # INT64_MAX ns
@example("9223372036.854775808")
@example("-9223372036.854775807")
@example("0e999999999")  # was 10**999999999 computed (a hang)
@example("1e99999999999")
def test_parse_seconds_is_exact_or_refuses(text):
    expected = _decimal_ns(text)
    try:
        ns = qc.parse_seconds(text)
    except ValueError:
        assert expected is None or expected == "range", (text, expected)
        return
    assert ns == expected, (text, ns, expected)


@FAST
@given(st.integers(1, 6), st.integers(0, 2**32 - 1), st.booleans(),
       st.one_of(st.none(), st.integers(0, 4000)))
def test_candump_reader_on_tiny_and_truncated_logs(records, seed, fd, cut):
    rng = np.random.default_rng(seed)
    lines = []
    for seq in range(records):
        q = rng.normal(size=4)
        frame = candump.encode_frame(0, seq, 10**9 + seq * 33_000_000, q / np.linalg.norm(q))
        for ident, is_fd, data in candump.frames_of(frame, 0, seq, fd):
            lines.append(candump.format_line(1.0 + seq, "can0", ident, is_fd, data))
    text = "\n".join(lines) + "\n"
    c = qc.read(text.encode())
    assert len(c) == records  # positive: the whole log
    if cut is not None and cut < len(text):
        try:
            c = qc.read(text[:cut].encode())
        except qc.CaptureError as e:
            assert "candump" in str(e)
            return
        assert len(c) <= records
        assert np.all(np.isfinite(c.q)) or len(c) == 0


# ---- the tools, in process -------------------------------------------------------------
def _write(tmp: Path, name: str, cap) -> Path:
    text, fmt = cap[0], cap[1]
    path = tmp / f"{name}.{fmt}"
    path.write_text(text)
    return path


@settings(FAST, max_examples=30)
@given(captures(max_rows=90), st.sampled_from(["bundled", "noise", "truth", "none"]),
       st.booleans())
def test_qf_eval_contract(cap, model, as_json):
    from qfilter import evaluate

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        path = _write(tmp, "c", cap)
        argv = [str(path), "--filter", "des"] + (["--json"] if as_json else [])
        if model == "bundled":  # the bundled capture's still device as the noise
            argv += ["--noise", f"{CAPTURE}:0"]
        elif model == "noise":
            argv += ["--noise", f"{path}:0" if cap[1] == "pss" else str(path)]
        elif model == "truth":  # CSV: its own rows as the truth (as hostile); PSS: empty
            truth = tmp / "truth.csv"
            truth.write_text(cap[0] if cap[1] == "csv" else "t,qw,qx,qy,qz\n")
            argv += ["--truth", str(truth), "--device", "0"]
        rc, out, err = _run(evaluate.main, argv)
        if rc:
            _refused("qf-eval", rc, err, tmp / "none")
            assert out == ""
            return
        assert rc == 0
        if as_json:
            res = _strict_json(out)
            assert res and all(math.isfinite(v) for v in res.values())
        else:
            assert not NONFINITE.search(out), out


@FAST
@given(captures(), st.one_of(st.none(), captures()), st.sampled_from([4, 8]))
def test_qf_design_contract(sig, noise, order):
    from qfilter import design

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)  # noise None: the bundled capture's still device
        s = _write(tmp, "s", sig)
        n = f"{CAPTURE}:0" if noise is None else _write(tmp, "n", noise)
        out = tmp / "out"
        rc, _, err = _run(design.main, ["--signal", str(s), "--noise", str(n), "--order",
                                        str(order), "--segment", "16", "--out", str(out / "d")])
        if rc:
            _refused("qf-design", rc, err, out)
            return
        files = sorted(out.iterdir())
        assert [f.name for f in files] == ["d.h", "d.json", "d.settings"]
        _finite_texts(files)


@FAST
@given(st.one_of(st.none(), captures(max_rows=60)), captures(max_rows=60),
       st.sampled_from(["kalman", "oneeuro"]), st.sampled_from(["0", "1", "33ms"]))
def test_qf_tune_contract(rest, motion, family, lookahead):
    from qfilter import tune

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)  # rest None: the bundled capture's still device
        r = f"{CAPTURE}:0" if rest is None else _write(tmp, "r", rest)
        m = _write(tmp, "m", motion)
        out = tmp / "out"
        rc, stdout, err = _run(tune.main, ["--rest", str(r), "--motion", str(m), "--families",
                                           family, "--lookahead", lookahead,
                                           "--out", str(out / "t")])
        if rc:
            _refused("qf-tune", rc, err, out)
            return
        files = sorted(out.iterdir())
        assert [f.name for f in files] == ["t.h", "t.json", "t.settings"]
        _finite_texts(files)
        assert not NONFINITE.search(stdout), stdout


@SLOW
@given(captures(max_rows=20))
def test_qf_view_export_contract(cap):
    from qfilter import viewer

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        path = _write(tmp, "c", cap)
        out = tmp / "export"
        rc, stdout, err = _run(viewer.main, ["--build", str(BUILD), "--export", str(out),
                                             "--duration", "0.01", "--fps", "10",
                                             "--format-out", "none", str(path)])
        if rc:
            _refused("qf-view", rc, err, out)
            return
        assert (out / "qf-view.png").is_file()
        assert [Path(ln) for ln in stdout.split()] == sorted(out.iterdir())


@SLOW
@given(captures(max_rows=20))
def test_qf_check_datasets_contract(cap):
    from qfilter import check

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "ds").mkdir()
        if cap[1] == "csv":
            _write(tmp / "ds", "a", cap)
        rc, out, err = _run(check.main, ["--datasets", str(tmp / "ds")])
        assert rc in (0, 1), (rc, err)
        assert "Traceback" not in err
        if rc == 0:
            assert "qf-check: PASS" in out
        elif "qf-check: FAIL" not in out:  # refused before comparing: one line, why
            assert len(err.splitlines()) == 1 and err.startswith("qf-check: "), err
            assert ("no *.csv" in err) == (cap[1] != "csv"), err


BAD_NUMBERS = ["nan", "inf", "-inf", "-1", "0", "0.5", "1e300", "abc", ""]


@FAST
@given(st.sampled_from(["--duration", "--noise-deg", "--seed", "--dropouts"]),
       st.sampled_from(BAD_NUMBERS + ["1", "2"]))
def test_qf_synth_options(option, value):
    from qfilter import synth

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        argv = ["--out", str(out / "s"), "--duration", "1", option, value]
        rc, _, err = _run(synth.main, argv)
        if rc:
            _refused("qf-synth", rc, err, out)
            assert rc == 2
            return
        c = qc.read(out / "s.pss")
        assert len(c) >= 25 and np.all(c.t_ns[1:] > c.t_ns[:-1])


@FAST
@given(st.sampled_from([
    ("--segment", v) for v in ("1", "15", "-3", "0")] + [
    ("--order", v) for v in ("-1", "33", "1000")] + [
    ("--asymmetric", v) for v in ("3", "-2", "22", "100")] + [
    ("--out", "/nonexistent/dir/d")]))
def test_qf_design_bad_options_are_usage_errors(opt):
    from qfilter import design

    rc, _, err = _run(design.main, ["--signal", f"{CAPTURE}:1", "--noise", f"{CAPTURE}:0", *opt])
    assert rc == 2 and err.splitlines()[-1].startswith("qf-design: error: "), err
    assert not Path("/nonexistent").exists()


@FAST
@given(st.sampled_from([("--lookahead", v) for v in ("-1", "abc", "nanms", "infms", "1e9")]
                       + [("--families", "bogus"), ("--top", "-1"),
                          ("--out", "/nonexistent/dir/t")]))
def test_qf_tune_bad_options_are_usage_errors(opt):
    from qfilter import tune

    rc, _, err = _run(tune.main, ["--rest", f"{CAPTURE}:0", "--motion", f"{CAPTURE}:1", *opt])
    assert rc == 2 and err.splitlines()[-1].startswith("qf-tune: error: "), err


@FAST
@given(st.sampled_from([("--device", "-1"), ("--segment", "1"), ("--lookahead", "-1"),
                        ("--oracle-bands", "0"), ("--oracle-taps", "1")]))
def test_qf_eval_bad_options_are_usage_errors(opt):
    from qfilter import evaluate

    rc, out, err = _run(evaluate.main, [str(CAPTURE), "--truth", str(TRUTH), *opt])
    assert rc == 2 and err.splitlines()[-1].startswith("qf-eval: error: "), err
    assert out == ""


@FAST
@given(st.sampled_from([("--port", "99999"), ("--port", "x"), ("--fps", "abc"), ("--fps", "0"),
                        ("--duration", "nan"), ("--start", "inf"), ("--fps", "1e9"),
                        ("--format-out", "avi")]))
def test_qf_view_bad_options_are_usage_errors(opt):
    from qfilter import viewer

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "export"
        rc, _, err = _run(viewer.main, ["--build", str(BUILD), "--export", str(out), *opt,
                                        str(CAPTURE)])
        assert rc == 2 and err.splitlines()[-1].startswith("qf-view: "), err
        assert not out.exists()


# ---- the cases of the issue, positive first ------------------------------------------------
def test_qf_eval_json_of_a_good_capture_is_finite():
    from qfilter import evaluate

    rc, out, err = _run(evaluate.main, [str(CAPTURE), "--device", "1", "--filter", "des",
                                        "--truth", str(TRUTH), "--json"])
    assert rc == 0, err
    res = _strict_json(out)
    assert set(res) == {"noise_reduction_pct", "lag_samples", "overshoot_deg", "truth_rms_deg"}


def test_tiny_captures_write_nothing(tmp_path):
    from qfilter import design, evaluate, tune

    lines = [ln for ln in CAPTURE.read_text().splitlines() if ln.strip()]
    tiny = tmp_path / "tiny.pss"
    full = [f"{CAPTURE}:1", f"{CAPTURE}:0"]
    out = tmp_path / "out"
    # positive: the bundled capture evaluates and designs, its first 40 rows tune
    rc, o, err = _run(evaluate.main, ["--json", "--filter", "des", "--noise", full[1], "--device",
                                      "1", str(CAPTURE)])
    assert rc == 0 and set(_strict_json(o)) >= {"lag_samples", "overshoot_deg"}, err
    assert _run(design.main, ["--signal", full[0], "--noise", full[1],
                              "--out", str(out / "d")])[0] == 0
    assert _run(tune.main, ["--rest", full[1], "--motion", f"{_motion40(tmp_path)}:1",
                            "--families", "kalman",
                            "--out", str(out / "t")])[0] == 0
    assert len(list(out.iterdir())) == 6
    for f in out.iterdir():
        f.unlink()
    out.rmdir()
    for rows in (1, 2, 3):
        tiny.write_text("\n".join(lines[:rows]) + "\n")
        rc, o, err = _run(evaluate.main, ["--json", "--filter", "des", "--noise", f"{tiny}:0",
                                          f"{tiny}"])
        assert rc == 1 and o == "" and "usable samples" in err, err
        rc, _, err = _run(design.main, ["--signal", f"{tiny}:1", "--noise", full[1],
                                        "--out", str(out / "d")])
        assert rc == 1 and "at least 17 are needed" in err, err
        rc, _, err = _run(tune.main, ["--rest", full[1], "--motion", f"{tiny}:1",
                                      "--families", "kalman", "--out", str(out / "t")])
        assert rc == 1 and "at least 34 are needed" in err, err
        assert not out.exists()


def test_output_folder_convention(tmp_path):
    """Only the output's own folder is made, for every tool that writes files."""
    from qfilter import design, synth, tune, viewer

    runs = {
        "qf-design": (design.main, ["--signal", f"{CAPTURE}:1", "--noise", f"{CAPTURE}:0",
                                    "--out"], "d"),
        "qf-tune": (tune.main, ["--rest", f"{CAPTURE}:0", "--motion",
                                f"{_motion40(tmp_path)}:1", "--families", "kalman", "--out"],
                    "t"),
        "qf-synth": (synth.main, ["--duration", "1", "--out"], "s"),
    }
    for prog, (main, argv, name) in runs.items():
        rc, _, err = _run(main, argv + [str(tmp_path / prog / name)])
        assert rc == 0, (prog, err)  # positive: one new folder
        assert (tmp_path / prog).is_dir()
        rc, _, err = _run(main, argv + [str(tmp_path / "no" / prog / name)])
        assert rc == 2 and "does not exist" in err, (prog, err)
        assert not (tmp_path / "no").exists()
    rc, _, err = _run(viewer.main, ["--build", str(BUILD), "--export", str(tmp_path / "v"),
                                    "--duration", "0.01", "--format-out", "none", str(CAPTURE)])
    assert rc == 0 and (tmp_path / "v" / "qf-view.png").is_file(), err
    rc, _, err = _run(viewer.main, ["--build", str(BUILD), "--export", str(tmp_path / "no" / "v"),
                                    str(CAPTURE)])
    assert rc == 2 and "does not exist" in err, err
    assert not (tmp_path / "no").exists()


# ---- one subprocess per tool: the exit code and the one-line stderr -----------------------
def _start(module, *args):
    return subprocess.Popen([sys.executable, "-m", module, *map(str, args)], text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            cwd=ROOT / "host_tools")


def _one_line(proc, rc, prog, needle, timeout=120):
    """Waits (at most `timeout` s) for the tool to exit; checks its code and stderr."""
    try:
        _, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        raise AssertionError(f"{prog} did not exit within {timeout} s")
    assert proc.returncode == rc, (proc.returncode, err)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert "Traceback" not in err
    if rc == 1:
        assert len(lines) == 1, err
    assert lines[-1].startswith(prog + ":") and needle in lines[-1], err


def test_cli_exit_codes_and_messages(tmp_path):
    empty = tmp_path / "empty.csv"
    empty.write_text("t,qw,qx,qy,qz\n")
    (tmp_path / "ds").mkdir()
    runs = [  # started together (each spends most of its time importing numpy/scipy)
        (_start("qfilter.evaluate", "--truth", empty, "--device", "1", CAPTURE), 1,
         "qf-eval", "no records"),
        (_start("qfilter.design", "--signal", f"{CAPTURE}:1", "--noise", f"{CAPTURE}:0",
                "--segment", "1"), 2, "qf-design", "--segment must be at least 16"),
        (_start("qfilter.tune", "--rest", empty, "--motion", f"{CAPTURE}:1",
                "--out", tmp_path / "t"), 1, "qf-tune", "no records"),
        (_start("qfilter.viewer", "--build", BUILD, "--export", tmp_path / "v", empty), 1,
         "qf-view", "no records"),
        (_start("qfilter.synth", "--out", tmp_path / "s", "--duration", "nan"), 2,
         "qf-synth", "--duration"),
        (_start("qfilter.check", "--datasets", tmp_path / "ds"), 1, "qf-check",
         "no *.csv dataset"),
    ]
    for proc, rc, prog, needle in runs:
        _one_line(proc, rc, prog, needle)
    from qfilter import viewer  # server mode, in process: refused before it serves

    rc, _, err = _run(viewer.main, ["--build", str(BUILD), "--port", "0", str(empty)])
    assert rc == 1 and err.strip() == f"qf-view: {empty}: no records", err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ds", "empty.csv"]


# ---- every option of every tool with hostile values ------------------------------------------
HOSTILE_VALUES = ["nan", "inf", "-inf", "-1", "0", "-0.5", "1e300", "", "abc",
                  "/nonexistent/dir/x"]


def _value_options(main):
    """The options of an argparse tool that take one value, read from its --help (so an
    option added later is swept too)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):
        main(["--help"])
    text = out.getvalue()
    opts = set(re.findall(r"^\s+(?:-\w, )?(--[a-z][a-z-]*) [A-Z{]", text, re.M))
    # every settings key is an option too (--predict 2 = predict=2): the help
    # lists them as "chain keys: a, b" and "keys of FAMILY: c, d"
    for keys in re.findall(r"^\s*(?:chain keys|keys of \w+): (.*)$", text, re.M):
        opts.update("--" + k.strip().replace("_", "-") for k in keys.split(","))
    return sorted(opts)


@contextlib.contextmanager
def _cwd(path):
    """A relative output path ('abc', 'nan') lands in the test's folder, not the repo."""
    import os

    old = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(old)


def _files(folder: Path):
    return {p for p in folder.rglob("*") if p.is_file()}


def _sweep(prog, main, base, opt, value, tmp: Path):
    before = _files(tmp)
    with _cwd(tmp):
        rc, out, err = _run(main, base + [opt, value])
    new = _files(tmp) - before
    assert rc in (0, 1, 2), (opt, value, rc, err)
    assert "Traceback" not in err
    if rc:
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert lines and lines[-1].startswith(prog + ":"), (opt, value, err)
        assert not new, (opt, value, sorted(new))
        return
    _finite_texts(p for p in new if p.suffix in (".json", ".settings", ".h"))
    if "--json" in base:
        _strict_json(out)


def _motion40(tmp: Path) -> Path:
    lines = [ln for ln in CAPTURE.read_text().splitlines() if ln.strip()]
    path = tmp / "motion40.pss"
    path.write_text("\n".join(lines[:40]) + "\n")
    return path


def _tool_cases():
    from qfilter import check, design, evaluate, golden, synth, tune

    tools = {
        "qf-design": (design.main, lambda tmp: ["--signal", f"{CAPTURE}:1", "--noise",
                                                f"{CAPTURE}:0", "--out", str(tmp / "o" / "d")]),
        "qf-eval": (evaluate.main, lambda tmp: [str(CAPTURE), "--device", "1", "--noise",
                                                f"{CAPTURE}:0", "--filter", "des", "--json"]),
        "qf-tune": (tune.main, lambda tmp: ["--rest", f"{CAPTURE}:0", "--motion",
                                            f"{_motion40(tmp)}:1", "--families", "kalman",
                                            "--out", str(tmp / "o" / "t")]),
        "qf-synth": (synth.main, lambda tmp: ["--duration", "1", "--out", str(tmp / "o" / "s")]),
        "qf-check": (check.main, lambda tmp: ["--datasets", str(_dataset_dir(tmp))]),
        "qf-golden": (golden.main, lambda tmp: ["--captures", str(_motion40(tmp).parent),
                                                "--out", str(tmp / "o"), "--settings",
                                                str(ROOT / "captures" / "golden" /
                                                    "settings.txt")]),
    }
    return [(prog, opt) for prog, (main, _) in tools.items() for opt in _value_options(main)
            ], tools


def _dataset_dir(tmp: Path) -> Path:
    ds = tmp / "ds"
    ds.mkdir(exist_ok=True)
    rng = np.random.default_rng(7)
    qc.write_csv(ds / "a.csv", _times("regular", 30, rng), _rows("walk", 30, rng))
    return ds


SWEPT, TOOLS = _tool_cases()


def test_the_sweep_sees_every_tool_option():
    """The --help parsing finds the options (a positive control for the sweep below)."""
    names = {(p, o) for p, o in SWEPT}
    for case in [("qf-design", "--segment"), ("qf-design", "--out"), ("qf-eval", "--truth"),
                 ("qf-eval", "--oracle-bands"), ("qf-tune", "--lookahead"), ("qf-synth", "--seed"),
                 ("qf-check", "--max-rows"), ("qf-golden", "--budget-kb")]:
        assert case in names
    assert len(SWEPT) >= 45


@settings(FAST, max_examples=60)
@given(st.sampled_from(SWEPT), st.sampled_from(HOSTILE_VALUES))
def test_every_option_with_a_hostile_value(case, value):
    prog, opt = case
    main, base = TOOLS[prog]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        _sweep(prog, main, base(tmp), opt, value, tmp)


VIEW_SWEPT = sorted({"--host", "--port", "--build", "--live", "--export", "--start",
                     "--duration", "--fps", "--format-out", "--device", "--filter", "--config",
                     "--set", "--kernel", "--predict", "--format"})


@settings(SLOW, max_examples=10)
@given(st.sampled_from(VIEW_SWEPT), st.sampled_from(HOSTILE_VALUES))
def test_every_qf_view_option_with_a_hostile_value(opt, value):
    from qfilter import viewer

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        base = ["--build", str(BUILD), "--export", str(tmp / "v"), "--duration", "0.01",
                "--format-out", "none", str(CAPTURE)]
        _sweep("qf-view", viewer.main, base, opt, value, tmp)


def test_qf_view_server_refuses_hostile_posts():
    """The page's POST /api/session with hostile bodies: 400 and a JSON error each, the
    session served before is still served after (no traceback, no dead handler)."""
    import threading
    import urllib.error
    import urllib.request
    from http.server import ThreadingHTTPServer

    from qfilter.viewer import server
    from qfilter.viewer.session import build_session

    state = server.ViewerState(build=lambda args: build_session(BUILD / "qf-replay", CAPTURE,
                                                                args))
    first = state.load(["--device", "1"])
    httpd = ThreadingHTTPServer(("127.0.0.1", 0), server.make_handler(state))
    httpd.daemon_threads = True
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    url = "http://127.0.0.1:%d/api/session" % httpd.server_address[1]

    def post(body: bytes, headers=None):
        req = urllib.request.Request(url, data=body, method="POST", headers=headers or {})
        try:
            with urllib.request.urlopen(req, timeout=30) as res:
                return res.status, json.loads(res.read())
        except urllib.error.HTTPError as e:
            return e.code, json.loads(e.read())

    try:
        with urllib.request.urlopen(url, timeout=30) as res:  # what load() made is served
            assert res.read() == first
        code, doc = post(json.dumps({"args": "--device 1 --filter des"}).encode())
        assert code == 200 and doc["replay_args"] == ["--device", "1", "--filter", "des"]
        for body in [b"not json", b"[1, 2]", b'{"args": 5}', b'{"args": null}',
                     b'{"args": "--device nan"}', b'{"args": "--device 9"}',
                     b'{"args": "--filter bogus"}', b'{"args": "\\"unclosed"}',
                     b"[" * 100000, b"\xff\xfe"]:
            code, doc = post(body)
            assert code == 400 and doc["error"], (body[:30], code, doc)
        code, doc = post(b"{}", {"Content-Length": "-5"})
        assert code == 400 and "Content-Length" in doc["error"]
        with urllib.request.urlopen(url, timeout=30) as res:  # still the last good session
            assert json.loads(res.read())["replay_args"] == ["--device", "1", "--filter", "des"]
    finally:
        httpd.shutdown()
        httpd.server_close()
        thread.join(timeout=10)


@FAST
@given(st.one_of(
    st.binary(max_size=200),
    st.lists(st.sampled_from(["0.5", "nan", "inf", "-inf", "1e999", "1", "0", "ok", "raw",
                              "filtered", "x", ""]), max_size=10).map(
        lambda f: ",".join(f).encode())))
def test_qf_view_live_relay_publishes_only_finite_json(data):
    """Any datagram: counted as malformed or published; every published pose is strict
    JSON (the page's JSON.parse refuses NaN)."""
    from qfilter.viewer.live import LiveRelay

    relay = LiveRelay("127.0.0.1", 0)
    try:
        # positive control on the same relay: a good line with a NaN position is published
        relay.feed(b"raw,1.5,1,0,0,0,ok,nan,0,0\n")
        assert relay.latest["raw"]["q"] == [1.0, 0.0, 0.0, 0.0] and "p" not in relay.latest["raw"]
        relay.feed(data)
        for pose in relay.latest.values():
            json.dumps(pose, allow_nan=False)
        assert relay.stats["poses"] + relay.stats["malformed"] >= 1
    finally:
        relay.sock.close()


@settings(FAST, max_examples=40)
@given(captures(max_rows=12))
def test_python_and_c_readers_agree(cap):
    """Differential: build/qf-replay (the C reader, port/common/capture.c) and
    qfilter.capture accept and refuse the same hostile files, and read the same times."""
    text, fmt = cap[0], cap[1]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"c.{fmt}"
        path.write_text(text)
        res = subprocess.run([str(BUILD / "qf-replay"), "--filter", "none", str(path)],
                             capture_output=True, text=True, timeout=60)
        try:
            c = qc.read(path)
        except qc.CaptureError as e:
            assert res.returncode == 1, (str(e), res.returncode, res.stdout[-200:])
            # both name the same line
            c_where = res.stderr.removeprefix("qf-replay: ").split(":")[:2]
            assert c_where == str(e).split(":")[:2], (res.stderr, str(e))
            return
        assert res.returncode == 0, (res.stderr, len(c))
        rows = [ln.split(",")[0] for ln in res.stdout.splitlines()[1:]]
        assert [qc.parse_seconds(r) for r in rows] == [int(v) for v in c.t_ns]
