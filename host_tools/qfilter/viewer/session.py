# SPDX-License-Identifier: MIT
"""The data qf-view plays: one capture device as three streams.

* **raw**: the capture's quaternions as recorded (normalised for display;
  a NaN dropout holds the previous pose, identity before the first one),
  status ``ok`` or ``dropout``;
* **filtered**: ``build/qf-replay`` with the user's settings and the
  predictor removed (``predict``/``trace``/``trace_weights`` stripped from
  the options and from a copy of the ``--config`` file), so that the chain
  is guard -> smoother only;
* **predicted**: ``build/qf-replay`` with the user's settings as given
  (guard -> smoother -> predictor); if they name no ``predict`` the viewer
  adds ``--predict 2`` (two samples ahead, about the 66 ms of a 30 Hz
  tracker; the thesis's §4.3.2 predictor) so the third cube differs.

Statuses of the replayed streams are qf-replay's (``qf_status_str``).
Ground truth: ``X.truth.csv`` beside ``X.pss`` (the qf-synth format: its
first ``#`` line names the device it belongs to; its ``device 0 (held
still): q=...`` line gives that device's constant pose). Angular errors are
the rotation angle between rows (q ~ -q), degrees, at the same sample time.
"""

from __future__ import annotations

import re
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional, Sequence

import numpy as np

from .. import capture as qc
from .. import quat as Q

DEFAULT_PREDICT = "2"
# qf-replay options that take a value (docs/captures.md); the viewer splits
# the user's options into the smoother's and the predictor's with this table.
VALUE_OPTIONS = {
    "--format", "--device", "--filter", "--config", "--set", "--kernel", "--future",
    "--predict", "--trace", "--trace-weights", "--alpha", "--tau", "--interp", "--model",
    "--process", "--measure", "--min-cutoff", "--beta", "--d-cutoff",
}
PREDICTOR_OPTIONS = {"--predict", "--trace", "--trace-weights"}
PREDICTOR_KEYS = {"predict", "trace", "trace_weights"}
STREAMS = ("raw", "filtered", "predicted")


class SessionError(RuntimeError):
    """qf-replay failed or the settings are malformed (the message says why)."""


def split_options(args: Sequence[str]):
    """(pairs, device, config): the user's qf-replay options as (option, value)
    pairs in order; --device and --config are taken out (the viewer passes
    them itself). Raises SessionError on an unknown option or a missing value."""
    pairs = []
    device = None  # auto: options.default_device
    config = None
    i = 0
    args = list(args)
    while i < len(args):
        opt = args[i]
        if opt not in VALUE_OPTIONS:
            raise SessionError(f"unknown qf-replay option {opt!r}")
        if i + 1 >= len(args):
            raise SessionError(f"option {opt} needs a value")
        value = args[i + 1]
        i += 2
        if opt == "--device":
            if value == "auto":
                device = None
                continue
            try:
                device = int(value)
            except ValueError:
                raise SessionError("--device must be an integer or auto") from None
        elif opt == "--config":
            config = Path(value)
        else:
            pairs.append((opt, value))
    return pairs, device, config


def _is_predictor(opt: str, value: str) -> bool:
    if opt in PREDICTOR_OPTIONS:
        return True
    return opt == "--set" and value.split("=", 1)[0].strip() in PREDICTOR_KEYS


def strip_predictor_keys(config_text: str) -> str:
    """The config text without its predict/trace/trace_weights tokens
    (qf_config_parse syntax: "FAMILY key=value ..." or key=value lines,
    '#' comment lines)."""
    out = []
    for line in config_text.splitlines():
        if line.lstrip().startswith("#"):
            out.append(line)
            continue
        tokens = [tok for tok in line.split()
                  if tok.split("=", 1)[0] not in PREDICTOR_KEYS or "=" not in tok]
        out.append(" ".join(tokens))
    return "\n".join(out) + "\n"


def _has_predict(pairs, config_text: Optional[str]) -> bool:
    if any(opt == "--predict" or (opt == "--set" and value.split("=", 1)[0].strip() == "predict")
           for opt, value in pairs):
        return True
    if config_text is None:
        return False
    for line in config_text.splitlines():
        if line.lstrip().startswith("#"):
            continue
        if any(tok.startswith("predict=") for tok in line.split()):
            return True
    return False


def flatten(pairs) -> List[str]:
    return [item for pair in pairs for item in pair]


@dataclass
class Stream:
    name: str
    q: np.ndarray  # (N, 4) w x y z, unit
    status: List[str]
    args: List[str] = field(default_factory=list)  # qf-replay arguments (empty for raw)


@dataclass
class Session:
    capture: Path
    device: int
    t_ns: np.ndarray
    streams: List[Stream]
    truth: Optional[np.ndarray]  # (N, 4) or None
    truth_note: str

    @property
    def t(self) -> np.ndarray:
        return self.t_ns * 1e-9

    def stream(self, name: str) -> Stream:
        return next(s for s in self.streams if s.name == name)

    def errors(self):
        """{label: angle array (deg)}: between the streams, then against truth."""
        raw, fil, pre = (self.stream(n).q for n in STREAMS)
        dropout = np.array([s == "dropout" for s in self.stream("raw").status])
        out = {}
        e = Q.angle_deg(fil, raw)
        e[dropout] = np.nan
        out["filtered ↔ raw"] = e
        e = Q.angle_deg(pre, raw)
        e[dropout] = np.nan
        out["predicted ↔ raw"] = e
        out["predicted ↔ filtered"] = Q.angle_deg(pre, fil)
        if self.truth is not None:
            e = Q.angle_deg(raw, self.truth)
            e[dropout] = np.nan
            out["raw ↔ truth"] = e
            out["filtered ↔ truth"] = Q.angle_deg(fil, self.truth)
            out["predicted ↔ truth"] = Q.angle_deg(pre, self.truth)
        return out

    def to_json(self) -> dict:
        def rows(a):
            return [[float(v) for v in r] for r in a]

        def series(a):
            return [None if not np.isfinite(v) else round(float(v), 6) for v in a]

        return {
            "mode": "replay",
            "capture": str(self.capture),
            "device": self.device,
            "t": [int(v) * 1e-9 for v in self.t_ns],
            "streams": [{"name": s.name, "args": s.args, "q": rows(s.q), "status": s.status}
                        for s in self.streams],
            "truth": None if self.truth is None else rows(self.truth),
            "truth_note": self.truth_note,
            "errors": {k: series(v) for k, v in self.errors().items()},
        }


def parse_replay_csv(text: str):
    """qf-replay's output: (t_ns, q (N,4), statuses)."""
    lines = text.splitlines()
    if not lines or lines[0].split(",")[:6] != ["t", "qw", "qx", "qy", "qz", "status"]:
        raise SessionError(f"unexpected qf-replay header {lines[:1]!r}")
    rows = [ln.split(",") for ln in lines[1:] if ln]
    t_ns = np.array([qc.parse_seconds(r[0]) for r in rows], dtype=np.int64)
    q = np.array([[float(v) for v in r[1:5]] for r in rows], dtype=np.float64).reshape(-1, 4)
    return t_ns, q, [r[5] for r in rows]


def run_replay(replay: Path, capture: Path, args: Sequence[str]):
    cmd = [str(replay), *args, str(capture)]
    try:
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    except FileNotFoundError:
        raise SessionError(f"{replay} not found (run `make tools`)") from None
    if res.returncode != 0:
        raise SessionError(res.stderr.strip() or f"qf-replay exited {res.returncode}")
    return parse_replay_csv(res.stdout)


def raw_stream(q: np.ndarray):
    """Normalised capture quaternions; dropouts (non-finite) hold the last pose."""
    out = np.empty_like(q)
    status = []
    last = np.array([1.0, 0.0, 0.0, 0.0])
    for i, row in enumerate(q):
        n = np.linalg.norm(row)
        if np.all(np.isfinite(row)) and n > 1e-9:
            last = row / n
            status.append("ok")
        else:
            status.append("dropout")
        out[i] = last
    return out, status


_TRUTH_DEVICE = re.compile(r"#.*ground truth of device (\d+)")
_STILL_DEVICE = re.compile(r"#\s*device (\d+) \(held still\): q=([^ ]+)")


def load_truth(capture: Path, device: int, t_ns: np.ndarray):
    """(truth (N,4) or None, note) for the capture's device."""
    path = capture.with_name(capture.stem + ".truth.csv")
    if not path.exists():
        return None, f"no ground truth ({path.name} not found)"
    try:
        return _load_truth(path, device, t_ns)
    except (qc.CaptureError, ValueError, OSError) as err:  # shown on the page, not fatal
        return None, f"no ground truth ({path.name} unusable: {err})"


def _load_truth(path: Path, device: int, t_ns: np.ndarray):
    with open(path, encoding="utf-8", errors="replace") as f:
        header = [ln.rstrip("\n") for _, ln in zip(range(20), f) if ln.startswith("#")]
    truth_device = None
    for ln in header:
        m = _TRUTH_DEVICE.match(ln)
        if m:
            truth_device = int(m.group(1))
        m = _STILL_DEVICE.match(ln)
        if m and int(m.group(1)) == device:
            q = np.array([float(v) for v in m.group(2).split(",")])
            if q.shape != (4,) or not (np.all(np.isfinite(q)) and np.linalg.norm(q) > 0):
                raise ValueError(f"device {device}'s still pose is not a quaternion")
            return np.tile(q / np.linalg.norm(q), (len(t_ns), 1)), f"{path.name} (device {device}, held still)"
    if truth_device is not None and truth_device != device:
        return None, f"no ground truth for device {device} ({path.name} is device {truth_device})"
    cap = qc.read_csv(path)
    index = {int(t): i for i, t in enumerate(cap.t_ns)}
    if not all(int(t) in index for t in t_ns):
        return None, f"no ground truth ({path.name}: sample times differ from the capture)"
    q = cap.q[[index[int(t)] for t in t_ns], 0, :]
    n = np.linalg.norm(q, axis=1, keepdims=True)
    if not (np.all(np.isfinite(q)) and np.all(n > 0)):
        raise ValueError("non-finite or zero quaternions at some capture times")
    return q / n, f"{path.name} (device {device})"


def build_session(replay: Path, capture: Path, replay_args: Sequence[str]) -> Session:
    """Reads the capture, runs qf-replay twice (filtered, predicted)."""
    pairs, device, config = split_options(replay_args)
    config_text = None
    if config is not None:
        try:
            config_text = config.read_text()
        except OSError as err:
            raise SessionError(f"--config {config}: {err.strerror}") from None
    try:
        fmt = next((v for o, v in pairs if o == "--format"), "auto")
        cap = qc.read(capture, fmt)
    except (qc.CaptureError, OSError) as err:
        raise SessionError(str(err)) from None
    if len(cap) == 0:
        raise SessionError(f"{capture}: no records")
    if device is None:
        from ..options import default_device

        device = default_device(cap.q)
    if not 0 <= device < cap.ndev:
        raise SessionError(f"--device {device}: the capture has {cap.ndev} device(s)")
    base = [("--device", str(device))]
    smoother = [(o, v) for o, v in pairs if not _is_predictor(o, v)]
    predicted = list(pairs)
    if not _has_predict(pairs, config_text):
        predicted.append(("--predict", DEFAULT_PREDICT))
    with tempfile.TemporaryDirectory(prefix="qf-view-") as tmp:
        filtered_cfg = []
        predicted_cfg = []
        if config is not None:
            stripped = Path(tmp) / "filtered.cfg"
            stripped.write_text(strip_predictor_keys(config_text))
            filtered_cfg = [("--config", str(stripped))]
            predicted_cfg = [("--config", str(config))]
        f_args = flatten(base + filtered_cfg + smoother)
        p_args = flatten(base + predicted_cfg + predicted)
        t_f, q_f, s_f = run_replay(replay, capture, f_args)
        t_p, q_p, s_p = run_replay(replay, capture, p_args)
    if config is not None:  # show the user's file, not the temporary copy
        f_args = flatten(base + [("--config", f"{config} (without predict/trace)")] + smoother)
    if not (np.array_equal(t_f, cap.t_ns) and np.array_equal(t_p, cap.t_ns)):
        raise SessionError("qf-replay's sample times differ from the capture's")
    raw_q, raw_status = raw_stream(cap.q[:, device, :])
    truth, note = load_truth(capture, device, cap.t_ns)
    return Session(
        capture=capture, device=device, t_ns=cap.t_ns,
        streams=[Stream("raw", raw_q, raw_status),
                 Stream("filtered", q_f, s_f, f_args),
                 Stream("predicted", q_p, s_p, p_args)],
        truth=truth, truth_note=note)
