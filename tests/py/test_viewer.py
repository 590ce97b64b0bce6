# SPDX-License-Identifier: MIT
"""qf-view end to end: the page in headless Chromium (DevTools protocol)
shows, at fixed times, the orientations qf-replay computes (<= 0.01 deg),
the statuses qf-replay prints, plays forward, takes new settings, shows
live UDP poses; plus the session split (smoother vs predictor), the UDP
relay and the matplotlib export without a browser.

The browser tests skip only when chromium is not installed (`make deps`).
The screenshot is kept as an artefact: build/viewer/screenshot.png.
"""

import json
import os
import select
import socket
import struct
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from wire_reference import cobs_encode

from conftest import ROOT
from qfilter import capture as qc
from qfilter.viewer import browser as qvb
from qfilter.viewer import live as qvl
from qfilter.quat import angle_deg
from qfilter.viewer.session import build_session, parse_replay_csv, strip_predictor_keys

BUILD = Path(os.environ.get("QF_BUILD", ROOT / "build"))
REPLAY = BUILD / "qf-replay"
BRIDGE = BUILD / "qf-bridge"
TRACKER_SIM = BUILD / "qf-tracker-sim"
SHORT = ROOT / "captures" / "synth_short.pss"
SCREENSHOT = BUILD / "viewer" / "screenshot.png"
TOL_DEG = 0.01
# sample indices of synth_short device 1 to step to: warm-up (0, 3), dropouts
# (7, 8, 39: raw 'dropout', qf-replay 'reject_nonfinite'), ordinary, last
INDICES = [0, 3, 7, 8, 39, 100, 201, 361]

needs_chromium = pytest.mark.skipif(qvb.find_chromium() is None,
                                    reason="chromium is not installed (make deps installs it)")


def wire_frame(device, flags, status, seq, t_ns, p, q, crc_fix=0):
    body = struct.pack("<BBBBIq3f4f", 1, device, flags, status, seq, t_ns, *p, *q)
    return body + struct.pack("<I", qvl.crc32c(body) ^ crc_fix)


def replay(*args):
    res = subprocess.run([str(REPLAY), *map(str, args), str(SHORT)], capture_output=True,
                         text=True, check=True)
    return parse_replay_csv(res.stdout)


def start_viewer(*args):
    """Starts qf-view on a free port; returns (process, url, first stdout line)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT / "host_tools"))
    proc = subprocess.Popen([sys.executable, "-m", "qfilter.viewer", "--port", "0",
                             "--build", str(BUILD), *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            cwd=ROOT)
    ready, _, _ = select.select([proc.stdout], [], [], 20)
    line = proc.stdout.readline() if ready else ""
    if not line.startswith("qf-view: serving "):
        proc.kill()
        raise AssertionError(f"qf-view did not start: {line!r} {proc.stderr.read()}")
    url = line.split()[2]
    return proc, url, line


def stop(proc):
    proc.terminate()
    proc.wait(timeout=5)


@pytest.fixture(scope="module")
def chromium():
    with qvb.Chromium(width=1280, height=760) as b:
        yield b


@pytest.fixture(scope="module")
def viewer():
    # relative to the repository (cwd): the page shows the path as a user would type it
    proc, url, _ = start_viewer(SHORT.relative_to(ROOT), "--device", "1", "--filter", "spfir",
                                "--predict", "2")
    yield url
    stop(proc)


def load(chromium, url):
    chromium.navigate(url)
    chromium.wait_for("window.qfView && window.qfView.ready")
    assert chromium.evaluate("window.qfView.error") is None


def check_cubes(page_q, expected, where):
    for name, q in expected.items():
        err = float(angle_deg(np.array(page_q[name]), np.asarray(q)))
        assert err <= TOL_DEG, f"{where}: {name} cube {err:.4g} deg from qf-replay"


@needs_chromium
def test_cubes_match_qf_replay_at_fixed_times(chromium, viewer):
    t_f, q_f, s_f = replay("--device", 1, "--filter", "spfir")
    t_p, q_p, s_p = replay("--device", 1, "--filter", "spfir", "--predict", 2)
    cap = qc.read(SHORT)
    raw = cap.q[:, 1, :]
    assert np.array_equal(t_f, cap.t_ns) and np.array_equal(t_p, cap.t_ns)
    t = cap.t_ns * 1e-9
    load(chromium, viewer)
    assert chromium.evaluate("window.qfView.mode()") == "replay"
    # predicted and filtered differ where the test looks: the comparison discriminates
    assert max(float(angle_deg(q_f[i], q_p[i])) for i in INDICES) > 0.5
    for i in INDICES:
        assert chromium.evaluate(f"window.qfView.seek({float(t[i])!r})") == i
        assert chromium.evaluate("window.qfView.index()") == i
        last_finite = max(k for k in range(i + 1) if np.all(np.isfinite(raw[k])))
        check_cubes(chromium.evaluate("window.qfView.orientations()"),
                    {"raw": raw[last_finite], "filtered": q_f[i], "predicted": q_p[i]}, f"t={t[i]}")
        st = chromium.evaluate("window.qfView.statuses()")
        assert st == {"raw": "ok" if last_finite == i else "dropout",
                      "filtered": s_f[i], "predicted": s_p[i]}, f"t={t[i]}"
    # between two samples the cubes hold the earlier one (outputs exist at sample times only)
    mid = t[150] + 0.4 * (t[151] - t[150])
    assert chromium.evaluate(f"window.qfView.seek({float(mid)!r})") == 150
    check_cubes(chromium.evaluate("window.qfView.orientations()"),
                {"raw": raw[150], "filtered": q_f[150], "predicted": q_p[150]}, f"t={mid}")
    # the status vocabulary reached the page: warm-up and rejection were shown above
    assert {"warmup", "reject_nonfinite"} <= set(s_f[i] for i in INDICES)
    # a frame in a turn (largest filtered-to-raw angle) for the screenshot artefact
    k = int(np.nanargmax(angle_deg(q_f, raw)))
    chromium.evaluate(f"window.qfView.seek({float(t[k])!r})")
    chromium.screenshot(SCREENSHOT)
    data = SCREENSHOT.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20000


@needs_chromium
def test_play_advances_time(chromium, viewer):
    load(chromium, viewer)
    t_f, q_f, _ = replay("--device", 1, "--filter", "spfir")
    t = t_f * 1e-9
    start = float(t[30])
    chromium.evaluate(f"window.qfView.seek({start!r})")
    chromium.evaluate("window.qfView.setSpeed(1)")
    chromium.evaluate("window.qfView.play()")
    wall0 = time.monotonic()
    time.sleep(0.8)
    assert chromium.evaluate("window.qfView.playing()")
    chromium.evaluate("window.qfView.pause()")
    wall = time.monotonic() - wall0
    now = chromium.evaluate("window.qfView.time()")
    assert 0.2 < now - start <= wall + 0.1, (start, now, wall)
    time.sleep(0.2)
    assert chromium.evaluate("window.qfView.time()") == now  # paused: time stands still
    i = chromium.evaluate("window.qfView.index()")
    assert i > 30 and t[i] <= now < (t[i + 1] if i + 1 < len(t) else np.inf)
    check_cubes(chromium.evaluate("window.qfView.orientations()"), {"filtered": q_f[i]}, "after play")
    # faster speed, faster time
    chromium.evaluate(f"window.qfView.seek({start!r})")
    chromium.evaluate("window.qfView.setSpeed(4)")
    chromium.evaluate("window.qfView.play()")
    time.sleep(0.5)
    chromium.evaluate("window.qfView.pause()")
    assert chromium.evaluate("window.qfView.time()") - start > 0.8


@needs_chromium
def test_settings_from_the_page(chromium, viewer):
    load(chromium, viewer)
    t_o, q_o, s_o = replay("--device", 1, "--filter", "oneeuro", "--beta", "0.2")
    t_p, q_p, _ = replay("--device", 1, "--filter", "oneeuro", "--beta", "0.2", "--predict", 2)
    t = t_o * 1e-9
    assert chromium.evaluate("window.qfView.applySettings('--device 1 --filter oneeuro --beta 0.2')")
    chromium.evaluate(f"window.qfView.seek({float(t[120])!r})")
    check_cubes(chromium.evaluate("window.qfView.orientations()"),
                {"filtered": q_o[120], "predicted": q_p[120]}, "oneeuro")
    assert not chromium.evaluate("window.qfView.applySettings('--device 1 --filter nosuch')")
    assert "unknown filter 'nosuch'" in chromium.evaluate(
        "document.getElementById('settings-error').textContent")
    # the page keeps the last good settings
    check_cubes(chromium.evaluate("window.qfView.orientations()"), {"filtered": q_o[120]}, "kept")


@needs_chromium
def test_live_mode_shows_udp_poses(chromium):
    proc, url, line = start_viewer("--live", "udp:127.0.0.1:0")
    try:
        port = int(line.rsplit(":", 1)[1].rstrip(")\n"))
        load(chromium, url)
        assert chromium.evaluate("window.qfView.mode()") == "live"
        rng = np.random.default_rng(5)
        sent = {}
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            for k in range(20):
                rows = []
                for stream in ("raw", "filtered", "predicted"):
                    q = rng.normal(size=4)
                    q /= np.linalg.norm(q)
                    sent[stream] = q
                    status = "warmup" if k < 3 else "ok"
                    if stream == "predicted":
                        rows.append(f"predicted,{10 + 0.033 * k:.9f},"
                                    + ",".join(f"{v:.9g}" for v in q) + f",{status}")
                    else:  # the bridge's wire frames: tracker (raw) and filtered
                        flags = 1 | (4 if stream == "filtered" else 0)
                        frame = wire_frame(0, flags, 1 if k < 3 else 0, k,
                                           10_000_000_000 + 33_000_000 * k, (0, 0, 0), q)
                        sock.sendto(b"\x00" + cobs_encode(frame) + b"\x00", ("127.0.0.1", port))
                sock.sendto(("\n".join(rows) + "\n").encode(), ("127.0.0.1", port))
                time.sleep(0.01)
        chromium.wait_for("window.qfView.liveCount() >= 60", timeout=10)
        # float32 on the wire: 1e-7 relative, far below the tolerance
        check_cubes(chromium.evaluate("window.qfView.orientations()"), sent, "live")
        assert chromium.evaluate("window.qfView.statuses()") == {
            "raw": "ok", "filtered": "ok", "predicted": "ok"}
    finally:
        stop(proc)


def test_relay_parses_rows_and_serves_latest():
    assert qvl.parse_endpoint("udp:9000") == ("127.0.0.1", 9000)
    assert qvl.parse_endpoint("udp:0.0.0.0:9000") == ("0.0.0.0", 9000)
    for bad in ("tcp:9000", "udp:x", "udp:70000"):
        with pytest.raises(ValueError):
            qvl.parse_endpoint(bad)
    assert qvl.parse_line("t,qw,qx,qy,qz,status") is None
    assert qvl.parse_line("# comment") is None
    pose = qvl.parse_line("10.5,1,0,0,0,reject_time,0.1,0.2,0.3")
    assert pose == {"stream": "filtered", "t": 10.5, "q": [1.0, 0.0, 0.0, 0.0],
                    "status": "reject_time", "p": [0.1, 0.2, 0.3]}
    assert qvl.parse_line("raw,1,0,1,0,0")["stream"] == "raw"
    for bad in ("1,2,3", "1,nan,0,0,0", "x,1,0,0,0"):
        with pytest.raises(ValueError):
            qvl.parse_line(bad)
    relay = qvl.LiveRelay("127.0.0.1", 0).start()
    try:
        sub = relay.subscribe()
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            sock.sendto(b"t,qw,qx,qy,qz,status\n1.0,1,0,0,0,ok\nraw,1.0,0,1,0,0\ngarbage\n",
                        relay.address)
        got = [sub.get(timeout=5), sub.get(timeout=5)]
        assert [p["stream"] for p in got] == ["filtered", "raw"]
        doc = json.loads(relay.snapshot())
        assert doc["stats"]["malformed"] == 1 and doc["stats"]["poses"] == 2
        assert doc["latest"]["raw"]["q"] == [0.0, 1.0, 0.0, 0.0]
    finally:
        relay.stop()


def test_config_predictor_goes_to_the_predicted_stream_only(tmp_path):
    cfg = tmp_path / "fir.cfg"
    cfg.write_text("# thesis FIR with prediction\nspfir kernel=1,4,6,4,1 future=2 predict=2 trace=5\n")
    assert strip_predictor_keys(cfg.read_text()).splitlines()[1] == "spfir kernel=1,4,6,4,1 future=2"
    session = build_session(REPLAY, SHORT, ["--device", "1", "--config", str(cfg)])
    plain = tmp_path / "plain.cfg"
    plain.write_text("spfir kernel=1,4,6,4,1 future=2\n")
    _, q_f, s_f = replay("--device", 1, "--config", plain)
    _, q_p, s_p = replay("--device", 1, "--config", cfg)
    assert np.array_equal(session.stream("filtered").q, q_f)
    assert session.stream("filtered").status == s_f
    assert np.array_equal(session.stream("predicted").q, q_p)
    assert session.stream("predicted").status == s_p
    assert session.truth is not None  # synth_short.truth.csv is device 1's
    # no predictor named anywhere: the viewer predicts 2 samples for the third cube
    s2 = build_session(REPLAY, SHORT, ["--device", "1", "--filter", "des"])
    assert s2.stream("predicted").args[-2:] == ["--predict", "2"]
    # device 0 is held still: its truth is the constant pose of the truth file's header,
    # and the raw stream is off it by the simulator's 0.2 deg RMS noise (docs/captures.md)
    s0 = build_session(REPLAY, SHORT, ["--filter", "none"])
    rms = float(np.sqrt(np.nanmean(s0.errors()["raw ↔ truth"] ** 2)))
    assert s0.truth is not None and 0.17 < rms < 0.23


def test_server_rejects_bad_settings_and_paths():
    proc, url, _ = start_viewer(SHORT, "--device", "1")
    try:
        req = urllib.request.Request(url + "api/session", method="POST",
                                     data=json.dumps({"args": "--alpha 2 --filter des"}).encode())
        with pytest.raises(urllib.error.HTTPError) as err:
            urllib.request.urlopen(req, timeout=10)
        assert err.value.code == 400 and "alpha" in json.load(err.value)["error"]
        with pytest.raises(urllib.error.HTTPError) as err:
            urllib.request.urlopen(url + "static/..%2F__init__.py", timeout=10)
        assert err.value.code == 404
        with urllib.request.urlopen(url + "api/session", timeout=10) as res:
            doc = json.load(res)
        assert doc["mode"] == "replay" and len(doc["t"]) == 362
    finally:
        stop(proc)
    res = subprocess.run([sys.executable, "-m", "qfilter.viewer", "--build", str(BUILD),
                          "nosuch.pss"], capture_output=True, text=True,
                         env=dict(os.environ, PYTHONPATH=str(ROOT / "host_tools")))
    assert res.returncode != 0 and "nosuch.pss" in res.stderr


def test_export_writes_frames_and_gif(tmp_path):
    from PIL import Image

    from qfilter.viewer.export import export

    session = build_session(REPLAY, SHORT, ["--device", "1", "--filter", "spfir"])
    files = export(session, tmp_path, start=15.0, duration=0.5, fps=4)
    frames = sorted(tmp_path.glob("frame_*.png"))
    assert [f.name for f in frames] == [f"frame_{k:04d}.png" for k in range(3)]
    with Image.open(tmp_path / "qf-view.gif") as gif:
        assert gif.n_frames == 3
    with Image.open(frames[0]) as png:
        assert png.size == (960, 540)
    assert (tmp_path / "qf-view.png") in files


def test_wire_codec_vectors():
    # CRC-32C check value and RFC 3720 B.4 vectors (docs/wire-format.md)
    assert qvl.crc32c(b"123456789") == 0xE3069283
    assert qvl.crc32c(bytes(32)) == 0x8A9136AA
    assert qvl.crc32c(b"\xff" * 32) == 0x62A8AB43
    assert qvl.crc32c(bytes(range(32))) == 0x46DD794E
    # COBS examples of Cheshire & Baker / Wikipedia
    for raw, enc in [(b"\x00", b"\x01\x01"), (b"\x00\x00", b"\x01\x01\x01"),
                     (b"\x11\x22\x00\x33", b"\x03\x11\x22\x02\x33"),
                     (b"\x11\x22\x33\x44", b"\x05\x11\x22\x33\x44"),
                     (bytes(range(1, 256)), b"\xff" + bytes(range(1, 255)) + b"\x02\xff")]:
        assert cobs_encode(raw) == enc
        assert qvl.cobs_decode(enc) == raw
    # 254 non-zero bytes: a full block, with or without the empty final group
    for enc in (b"\xff" + bytes(range(1, 255)), b"\xff" + bytes(range(1, 255)) + b"\x01"):
        assert qvl.cobs_decode(enc) == bytes(range(1, 255))
    with pytest.raises(ValueError):
        qvl.cobs_decode(b"\x05\x11")
    q = [0.5, 0.5, -0.5, 0.5]
    pose = qvl.decode_wire_frame(wire_frame(3, 1 | 2 | 4, 7, 42, -5, (1.0, 2.0, 3.0), q))
    assert pose == {"stream": "filtered", "t": -5e-9, "q": q, "status": "reject_time",
                    "device": 3, "seq": 42, "p": [1.0, 2.0, 3.0]}
    assert qvl.decode_wire_frame(wire_frame(0, 0, 0, 1, 0, (0, 0, 0), q))["status"] == "reject_lost"
    for bad in (wire_frame(0, 1, 0, 0, 0, (0, 0, 0), q, crc_fix=1),
                wire_frame(0, 8, 0, 0, 0, (0, 0, 0), q), wire_frame(0, 1, 0, 0, 0, (0, 0, 0), q)[:47]):
        with pytest.raises(ValueError):
            qvl.decode_wire_frame(bad)
    from qfilter import binding as qb

    # a filtered frame's status is named as the C library names it, an unknown code by number
    for code in (0, 1, 3, 8, 18, 99):
        frame = wire_frame(0, 1 | 4, code, 1, 0, (0, 0, 0), q)
        want = "status_99" if code == 99 else qb.status_str(code)
        assert qvl.decode_wire_frame(frame)["status"] == want


def test_relay_follows_one_device_of_wire_frames():
    relay = qvl.LiveRelay("127.0.0.1", 0, device=None)
    q = [1.0, 0.0, 0.0, 0.0]
    frames = [wire_frame(d, 5, 0, 1, 1000, (0, 0, 0), q) for d in (2, 1, 2)]
    frames.append(wire_frame(2, 5, 0, 2, 2000, (0, 0, 0), q, crc_fix=4))
    relay.feed(b"\x00" + b"\x00".join(cobs_encode(f) for f in frames) + b"\x00")
    doc = json.loads(relay.snapshot())
    assert doc["stats"] == {"datagrams": 1, "poses": 2, "malformed": 1, "other_devices": 1,
                            "last_error": "wire frame: CRC-32C mismatch"}
    assert doc["latest"]["filtered"]["device"] == 2
    relay.sock.close()


@needs_chromium
def test_page_rotation_matrix_against_scipy(chromium, viewer):
    from scipy.spatial.transform import Rotation

    load(chromium, viewer)
    qs = np.random.default_rng(11).normal(size=(50, 4))
    qs[0] = [1, 0, 0, 0]
    qs[1] = [0, 0, 0, -1]  # w = 0: the branches of the matrix-to-quaternion conversion
    qs[2] = [0.01, 0, 0.99995, 0]
    got = chromium.evaluate(
        f"{json.dumps(qs.tolist())}.map(q => [QfCube.matrixOfQuat(q), "
        "QfCube.quatOfMatrix(QfCube.matrixOfQuat(q))])")
    for q, (m, back) in zip(qs, got):
        ref = Rotation.from_quat([q[1], q[2], q[3], q[0]])  # SciPy is scalar last
        np.testing.assert_allclose(m, ref.as_matrix(), atol=1e-12)
        unit = q / np.linalg.norm(q)
        unit = unit if unit[0] > 0 else -unit  # w >= 0 (for w = 0 any sign will do)
        assert back[0] >= 0
        np.testing.assert_allclose(back, unit if unit[0] > 0 or back[1:] @ unit[1:] > 0 else -unit,
                                   atol=1e-12)


def test_command_line_split():
    from qfilter.viewer import split_argv

    view, capture, replay_args = split_argv(
        ["--port", "0", "captures/x.pss", "--device", "1", "--set", "max_jump=-1", "--alpha", "0.3",
         "--export", "out", "--fps", "5"])
    assert view == {"--port": "0", "--export": "out", "--fps": "5"}
    assert capture == "captures/x.pss"
    assert replay_args == ["--device", "1", "--set", "max_jump=-1", "--alpha", "0.3"]
    for bad, message in [(["--bogus", "1", "x.pss"], "unknown option '--bogus'"),
                         (["x.pss", "--alpha"], "option --alpha needs a value"),
                         (["a.pss", "b.pss"], "more than one capture")]:
        with pytest.raises(SystemExit) as err:
            split_argv(bad)
        assert message in str(err.value)


def read_events(url, count, out, timeout=20):
    """Collects `count` Server-Sent-Events poses from url into out (a list)."""
    with urllib.request.urlopen(url, timeout=timeout) as res:
        while len(out) < count:
            line = res.readline().decode()
            if not line:
                return
            if line.startswith("data: "):
                out.append(json.loads(line[6:]))


@needs_chromium
def test_live_mode_with_the_bridge(chromium, tmp_path):
    """qf-tracker-sim (real-time pace) -> qf-bridge -> UDP -> qf-view -> page: every
    filtered pose of device 1 equals qf-replay's row on the same capture."""
    capture = tmp_path / "first60.pss"
    capture.write_text("".join(SHORT.read_text().splitlines(keepends=True)[:61]))
    res = subprocess.run([str(REPLAY), "--device", "1", "--filter", "spfir", str(capture)],
                         capture_output=True, text=True, check=True)
    t_ref, q_ref, s_ref = parse_replay_csv(res.stdout)
    viewer, url, line = start_viewer("--live", "udp:127.0.0.1:0", "--device", "1")
    bridge = None
    try:
        view_port = int(line.rsplit(":", 1)[1].rstrip(")\n"))
        load(chromium, url)
        events = []
        reader = threading.Thread(target=read_events, args=(url + "api/live", len(t_ref), events))
        reader.start()
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
            probe.bind(("127.0.0.1", 0))
            bridge_port = probe.getsockname()[1]
        bridge = subprocess.Popen([str(BRIDGE), "--in", f"udp:127.0.0.1:{bridge_port}",
                                   "--out", f"udp:127.0.0.1:{view_port}", "--filter", "spfir"],
                                  stderr=subprocess.PIPE, text=True)
        ready, _, _ = select.select([bridge.stderr], [], [], 10)
        assert ready and "input up" in bridge.stderr.readline()
        subprocess.run([str(TRACKER_SIM), "--rate", "realtime", "--out",
                        f"udp:127.0.0.1:{bridge_port}", str(capture)], check=True,
                       capture_output=True, timeout=30)
        reader.join(timeout=10)
        assert len(events) == len(t_ref)
        assert [round(e["t"] * 1e9) for e in events] == t_ref.tolist()
        np.testing.assert_array_equal(np.array([e["q"] for e in events], dtype=np.float32),
                                      q_ref.astype(np.float32))  # the float32 bits of qf-replay
        assert [e["status"] for e in events] == s_ref
        chromium.wait_for(f"window.qfView.liveCount() >= {len(t_ref)}", timeout=10)
        check_cubes(chromium.evaluate("window.qfView.orientations()"), {"filtered": q_ref[-1]},
                    "bridge")
        assert chromium.evaluate("window.qfView.statuses()")["filtered"] == s_ref[-1]
        with urllib.request.urlopen(url + "api/live/latest", timeout=5) as r:
            stats = json.load(r)["stats"]
        assert stats["poses"] == len(t_ref) and stats["other_devices"] == len(t_ref)
        assert stats["malformed"] == 0
    finally:
        if bridge is not None:
            bridge.terminate()
            bridge.wait(timeout=5)
        stop(viewer)
