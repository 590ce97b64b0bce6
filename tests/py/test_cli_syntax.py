# SPDX-License-Identifier: MIT
"""One settings syntax in every tool (host_tools/qfilter/options.py,
port/common/tool_common.h): the same settings words, spelt `--key value`,
`--key=value` and `key=value`, drive qf-replay, qf-bridge, qf-eval, qf-view
and qf-tune to the same result; every tool has the same default device (the
first device that moves), --version and errors that name the key and list
the valid names.

The oracle of the filtered output is build/qf-replay's CSV, which the
binding's batch call must equal bit for bit; of the device rule, captures
written here whose moving device is known by construction. Also run from the
wheel's venv (make test-wheel): then qf-replay is the wheel's own and
qf-bridge, if built, the checkout's.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import qfilter
from qfilter import binding as qb
from qfilter import capture as qc
from qfilter import options as qopt

ROOT = Path(os.environ.get("QF_ROOT") or Path(__file__).resolve().parents[2])
BUILD = Path(os.environ.get("QF_BUILD") or ROOT / "build")
CAP = ROOT / "captures" / "synth_default.pss"  # device 0 held still, device 1 moved
SHORT = ROOT / "captures" / "synth_short.pss"
TRUTH = ROOT / "captures" / "synth_default.truth.csv"

# the same settings words, three spellings
WORDS = [("filter", "spfir"), ("predict", "2"), ("trace_weights", "uniform"),
         ("max_gap_ms", "300")]
SPELLINGS = {
    "dashed": [a for k, v in WORDS for a in (f"--{k.replace('_', '-')}", v)],
    "dashed=": [f"--{k}={v}" for k, v in WORDS],
    "words": [f"{k}={v}" for k, v in WORDS],
    "words-": [f"{k.replace('_', '-')}={v}" for k, v in WORDS],
    "set": ["--filter", "spfir", *[a for k, v in WORDS[1:] for a in ("--set", f"{k}={v}")]],
}
SETTINGS_TEXT = "spfir predict=2 trace_weights=uniform max_gap_ms=300"
TIMEOUT = 120  # seconds for one tool run (each is a few seconds on an idle machine)


def tool(name: str) -> Path:
    """A C tool: the checkout's build, else the wheel's console script."""
    p = BUILD / name
    if p.is_file():
        return p
    p = Path(sys.executable).parent / name
    if not p.is_file():
        pytest.skip(f"{name} not built (make tools)")
    return p


def run(cmd, **kw):
    res = subprocess.run([str(c) for c in cmd], capture_output=True, text=True,
                         timeout=TIMEOUT, **kw)
    return res


def py_tool(module: str):
    return [sys.executable, "-m", module]


def replay(*args):
    res = run([tool("qf-replay"), *args])
    assert res.returncode == 0, res.stderr
    return res.stdout


@pytest.fixture(scope="module")
def replay_ref():
    """qf-replay with the words in its original spelling and the device named."""
    return replay("--device", "1", *SPELLINGS["dashed"], CAP)


def test_replay_every_spelling_same_output_as_the_binding(replay_ref):
    lines = replay_ref.splitlines()
    assert len(lines) == 1809 and lines[0] == "t,qw,qx,qy,qz,status,px,py,pz"
    for name, words in SPELLINGS.items():
        assert replay(*words, CAP) == replay_ref, name  # default device: the moving one
    # the binding's batch call on the same words: bit for bit
    cap = qc.read(CAP)
    st, out = qb.Chain(SETTINGS_TEXT).run_f32(cap.t_ns, cap.q[:, 1], cap.p[:, 1])
    rows = [ln.split(",") for ln in lines[1:]]
    want = np.array([[float(r[k]) for k in (1, 2, 3, 4, 6, 7, 8)] for r in rows],
                    dtype=np.float64).astype(np.float32)
    assert np.array_equal(out.view(np.uint32), want.view(np.uint32))
    assert [qb.STATUS[int(s)] for s in st] == [r[5] for r in rows]
    # negative control: the still device gives another output
    assert replay("--device", "0", *SPELLINGS["words"], CAP) != replay_ref


def test_bridge_every_spelling_same_output_as_replay(replay_ref):
    bridge = BUILD / "qf-bridge"
    if not bridge.is_file():
        pytest.skip("qf-bridge not built (make port)")
    for name, words in SPELLINGS.items():
        for io in (["--in", f"file:{CAP}", "--out", "stdout"],
                   [f"in=file:{CAP}", "out=stdout"]):
            res = run([bridge, *io, *words])
            assert res.returncode == 0, (name, res.stderr)
            assert res.stdout == replay_ref, (name, io)


def test_eval_every_spelling_same_result():
    base = py_tool("qfilter.evaluate") + ["--json", CAP]
    results = {}
    for name, words in SPELLINGS.items():
        res = run(base + [f"truth={TRUTH}" if name == "words" else f"--truth={TRUTH}", *words])
        assert res.returncode == 0, (name, res.stderr)
        results[name] = json.loads(res.stdout)
    ref = run(base + ["--truth", TRUTH, "--device", "1", "--filter", "spfir", "--set",
                      "predict=2", "--set", "trace_weights=uniform", "--set", "max_gap_ms=300"])
    assert ref.returncode == 0, ref.stderr
    want = json.loads(ref.stdout)
    assert set(want) >= {"noise_reduction_pct", "lag_samples", "overshoot_deg", "truth_rms_deg"}
    for name, got in results.items():
        assert got == want, name
    still = run(base + ["--truth", TRUTH, "--device", "0", *SPELLINGS["words"]])
    assert still.returncode != 0 or json.loads(still.stdout) != want  # negative control


def test_view_every_spelling_same_session(replay_ref):
    from qfilter.viewer import split_argv
    from qfilter.viewer.session import build_session

    sessions = {}
    for name, words in SPELLINGS.items():
        view, capture, replay_args = split_argv(["--port", "0", str(CAP), *words])
        assert view == {"--port": "0"} and capture == str(CAP)
        sessions[name] = build_session(tool("qf-replay"), Path(capture), replay_args)
    rows = [ln.split(",") for ln in replay_ref.splitlines()[1:]]
    want_q = np.array([[float(v) for v in r[1:5]] for r in rows])
    for name, s in sessions.items():
        assert s.device == 1, name
        pred = s.stream("predicted")
        assert np.array_equal(pred.q, want_q), name  # the user's settings, predict included
        assert pred.status == [r[5] for r in rows]
        ref = sessions["dashed"]
        assert np.array_equal(s.stream("filtered").q, ref.stream("filtered").q), name
    # the filtered stream has the predictor removed: it differs from the predicted one
    assert not np.array_equal(sessions["words"].stream("filtered").q, want_q)


def test_tune_every_spelling_same_recommendation(tmp_path):
    outs = {}
    spell = {
        "dashed": ["--rest", f"{SHORT}:0", "--motion", f"{SHORT}:1", "--lookahead", "1",
                   "--families", "kalman", "--out"],
        "dashed=": [f"--rest={SHORT}:0", f"--motion={SHORT}:1", "--lookahead=1",
                    "--families=kalman", "--out"],
        # default devices: the still one for --rest, the moving one for --motion
        "words": [f"rest={SHORT}", f"motion={SHORT}", "lookahead=1", "families=kalman",
                  "out="],
    }
    for name, args in spell.items():
        prefix = tmp_path / name.replace("=", "_eq")
        argv = args[:-1] + [f"out={prefix}"] if args[-1] == "out=" else args + [prefix]
        res = run(py_tool("qfilter.tune") + argv)
        assert res.returncode == 0, (name, res.stderr)
        outs[name] = (prefix.with_suffix(".settings").read_text().splitlines()[1:],
                      [ln for ln in res.stdout.splitlines() if not ln.startswith("wrote")])
    assert outs["dashed"][0] and outs["dashed"][0][0].startswith("kalman ")
    assert outs["dashed="] == outs["dashed"] and outs["words"] == outs["dashed"]


VERSION_TOOLS = {
    "qf-replay": lambda: [tool("qf-replay")],
    "qf-bridge": lambda: [BUILD / "qf-bridge"],
    "qf-eval": lambda: py_tool("qfilter.evaluate"),
    "qf-view": lambda: py_tool("qfilter.viewer"),
    "qf-tune": lambda: py_tool("qfilter.tune"),
}


@pytest.mark.parametrize("name", list(VERSION_TOOLS))
def test_version_everywhere(name):
    cmd = VERSION_TOOLS[name]()
    if not Path(cmd[0]).is_file():
        pytest.skip(f"{cmd[0]} not built")
    res = run(cmd + ["--version"])
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == f"{name} (qfilter) {qfilter.__version__}"


@pytest.mark.parametrize("name", ["qf-replay", "qf-bridge", "qf-eval"])
def test_errors_name_the_key_and_list_the_valid_names(name):
    cmd = VERSION_TOOLS[name]()
    if not Path(cmd[0]).is_file():
        pytest.skip(f"{cmd[0]} not built")
    io = {"qf-bridge": ["--in", f"file:{SHORT}", "--out", "stdout"],
          "qf-eval": [SHORT, "--truth", SHORT.with_name("synth_short.truth.csv")]
          }.get(name, [SHORT])
    # positive control: the same command with a valid key runs
    ok = run(cmd + io + ["--filter", "spfir", "future=1"])
    assert ok.returncode == 0, ok.stderr
    bad = run(cmd + io + ["--filter", "spfir", "alpha=0.3"])
    assert bad.returncode != 0
    err = bad.stderr
    assert "alpha" in err and "kernel, future, binomial, asymmetric" in err, err
    assert ", ".join(qopt.CHAIN_KEYS) in err and ", ".join(qopt.FAMILIES) in err, err


def test_python_settings_error_names_key_or_value():
    with pytest.raises(qb.QfError) as e:
        qb.Chain("des alpha=0.3 kernel=1,2,1")
    assert "unknown key 'kernel' for filter des" in str(e.value)
    assert "keys of des: alpha, tau, interp" in str(e.value)
    with pytest.raises(qb.QfError) as e:
        qb.Chain("des alpha=x")
    assert "bad value 'x' for key 'alpha' of filter des" in str(e.value)
    with pytest.raises(qb.QfError) as e:
        qb.Chain("nosuch predict=1")
    assert "unknown filter 'nosuch'" in str(e.value) and "oneeuro" in str(e.value)


def test_key_tables_match_the_library():
    """Every key the tools list is one the library accepts for that family
    (qf_config_set), and qf-replay's table is the Python one."""
    samples = {"kernel": "1,2,1", "future": "1", "binomial": "4", "asymmetric": "4",
               "alpha": "0.3", "tau": "1", "interp": "lerp", "model": "ca", "process": "0.01",
               "measure": "0.1", "min_cutoff": "1", "beta": "1", "d_cutoff": "1",
               "beta_position": "1", "speed_lag": "1", "slow": "1,1", "fast": "1,1",
               "slow_ramp": "3", "fast_ramp": "3", "slow_binomial": "2", "fast_binomial": "2",
               "ahead": "1", "slow_ahead": "1", "fast_ahead": "1", "speed_lo": "0.1",
               "speed_hi": "1", "speed_window": "3", "predict": "1", "trace": "4",
               "trace_weights": "uniform", "unit_tolerance": "0.1", "max_jump": "1",
               "max_gap_ms": "100", "form": "incremental"}
    for fam, keys in qopt.FAMILY_KEYS.items():
        for k in keys + qopt.CHAIN_KEYS:
            if k == "knots" or k.startswith("weights"):
                text = f"{fam} knots=0.1,0.5,1,2 {k}={'1,0' if k != 'knots' else '0.2,0.4'}"
            else:
                text = f"{fam} {k}={samples[k]}"
            qb.parse_config(text)  # raises on a key the library does not know
        with pytest.raises(qb.QfError):  # negative control: a key of no family
            qb.parse_config(f"{fam} nosuchkey=1")
    exe = tool("qf-replay")
    res = run([exe, "--list-keys"])
    assert res.returncode == 0, res.stderr
    listed = dict(ln.split(": ", 1) if ": " in ln else (ln.rstrip(":"), "")
                  for ln in res.stdout.splitlines())
    assert listed.pop("chain") == ", ".join(qopt.CHAIN_KEYS)
    assert {f: [k for k in v.split(", ") if k] for f, v in listed.items()} == \
        {f: list(k) for f, k in qopt.FAMILY_KEYS.items()}


def _write_capture(path, moving):
    """A 3-device PSS capture: the devices of `moving` turn 20 deg over 2 s."""
    n = 300
    t = np.arange(n, dtype=np.int64) * 10_000_000 + 1_000_000_000
    q = np.zeros((n, 3, 4))
    rng = np.random.default_rng(3)
    for d in range(3):
        ang = np.radians(20.0) * np.arange(n) / n if d in moving else np.zeros(n)
        ang = ang + np.radians(0.3) * rng.standard_normal(n)  # tracker noise, still < 5 deg
        q[:, d] = np.column_stack([np.cos(ang / 2), np.sin(ang / 2), np.zeros(n), np.zeros(n)])
    p = np.zeros((n, 3, 3))
    qc.write_pss(path, t, q, p)


@pytest.mark.parametrize("moving,want", [((), 0), ((0,), 0), ((1,), 1), ((2,), 2),
                                         ((1, 2), 1)])
def test_default_device_is_the_first_that_moves(tmp_path, moving, want):
    path = tmp_path / "c.pss"
    _write_capture(path, moving)
    cap = qc.read(path)
    assert qopt.default_device(cap.q) == want
    auto = replay(path)
    named = [replay("--device", str(d), path) for d in range(3)]
    assert auto == named[want]
    for d in range(3):  # every device has its own noise: the rule picked one device
        assert d == want or named[d] != auto, d
    bridge = BUILD / "qf-bridge"
    if bridge.is_file():
        res = run([bridge, "--in", f"file:{path}", "--out", "stdout"])
        assert res.returncode == 0 and res.stdout == auto, res.stderr


def test_help_lists_every_option():
    from qfilter import evaluate as qe
    from qfilter.viewer import HELP, VIEW_OPTIONS
    from qfilter.viewer.session import VALUE_OPTIONS

    for opt in VIEW_OPTIONS | {"--device", "--filter", "--config", "--format", "--set",
                               "--version"}:
        assert opt in HELP, opt
    assert VALUE_OPTIONS - {"--device", "--filter", "--config", "--format", "--set"} <= \
        {f"--{k.replace('_', '-')}" for k in qopt.ALL_KEYS}
    for action in qe.build_parser()._actions:
        assert action.help, action.option_strings
    res = run([tool("qf-replay"), "--help"])
    for opt in ("--format", "--device", "--filter", "--config", "--set", "--list-filters",
                "--list-keys", "--version", "--help"):
        assert opt in res.stdout, opt
