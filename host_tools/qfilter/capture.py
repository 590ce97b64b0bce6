# SPDX-License-Identifier: MIT
"""Capture files in Python: the same formats and rules as the C reader
(port/common/capture.h, docs/captures.md).

PSS (thesis table 4.2), one record per line::

    t : x y z ((w] x y z) x y z ((w] x y z) ...

t in seconds; per device a translation in metres and a scalar-first
quaternion. CSV: a header whose first columns are ``t,qw,qx,qy,qz``;
``px,py,pz`` (all three, anywhere) give a position; other columns are
ignored; t in seconds; one device.

Both: numbers are decimal or nan/inf; ``nan`` marks a dropout (the record
is kept). Times become int64 nanoseconds exactly from the decimal text
(half away from zero below 1 ns), never through a float. Blank lines and
``#`` lines are skipped, a trailing CR is ignored, lines longer than
``LINE_MAX - 1`` bytes are errors. Errors raise :class:`CaptureError` with
``FILE:LINE: message``.

candump: a can-utils ``candump -L`` log of qfilter CAN frames, read
through :mod:`qfilter.candump` (detected by a first line starting with
``(``).

Arrays: ``t_ns`` int64 (N,), ``q`` float64 (N, ndev, 4) as written
(not normalised, signs as recorded), ``p`` float64 (N, ndev, 3) or None.
"""

from __future__ import annotations

import io
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Optional, Sequence, TextIO, Union

import numpy as np

LINE_MAX = 4096  # as QFC_LINE_MAX: longest accepted line, newline included
MAX_DEVICES = 8  # as QFC_MAX_DEVICES
MAX_COLUMNS = 64  # as QFC_MAX_COLUMNS
FLT_MAX = 3.4028234663852886e38
INT64_MAX = 2**63 - 1

_NUM = r"[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|[nN][aA][nN]|[iI][nN][fF](?:[iI][nN][iI][tT][yY])?)"
_NUM_RE = re.compile(_NUM + r"\Z")
_SECONDS_RE = re.compile(r"([+-]?)(\d*)(?:\.(\d*))?(?:[eE]([+-]?\d+))?\Z")
_WS = "[ \t]"
_DEVICE_RE = re.compile(
    rf"{_WS}*({_NUM}){_WS}+({_NUM}){_WS}+({_NUM}){_WS}*\(\({_WS}*({_NUM}){_WS}*\]"
    rf"{_WS}*({_NUM}){_WS}+({_NUM}){_WS}+({_NUM}){_WS}*\)"
)
_TIME_RE = re.compile(rf"{_WS}*([^ \t:]+){_WS}*:")

PathLike = Union[str, Path]


class CaptureError(ValueError):
    """A capture file could not be read; the message is FILE:LINE: what."""


@dataclass
class Capture:
    t_ns: np.ndarray  # int64 (N,)
    q: np.ndarray  # float64 (N, ndev, 4), w x y z
    p: Optional[np.ndarray]  # float64 (N, ndev, 3), metres, or None
    format: str  # "pss" or "csv"

    @property
    def ndev(self) -> int:
        return self.q.shape[1]

    def __len__(self) -> int:
        return len(self.t_ns)

    @property
    def t(self) -> np.ndarray:
        """Times in seconds (float64; t_ns is the exact value)."""
        return self.t_ns * 1e-9


def parse_seconds(text: str) -> int:
    """Decimal seconds to int64 ns exactly (ValueError if malformed or out of range)."""
    m = _SECONDS_RE.match(text)
    if not m or not (m.group(2) or m.group(3)):
        raise ValueError(f"malformed time: {text!r}")
    sign, ipart, fpart, exp = m.group(1), m.group(2), m.group(3) or "", m.group(4)
    digits = int((ipart + fpart) or "0")
    power = (int(exp) if exp else 0) - len(fpart) + 9  # value = digits * 10**power ns
    n_digits = len(str(digits))
    if digits == 0:
        return 0  # before any 10**power: "0e999999999" is 0, at once
    if power >= 0:
        if digits and n_digits + power > 19:
            raise ValueError(f"time out of range: {text!r}")
        ns = digits * 10**power
    elif n_digits + power <= -1:
        ns = 0  # below 0.1 ns
    else:
        whole, rest = divmod(digits, 10**-power)
        ns = whole + (1 if 2 * rest >= 10**-power else 0)
    if ns > INT64_MAX + (sign == "-"):  # INT64_MIN = -(INT64_MAX + 1) fits
        raise ValueError(f"time out of range: {text!r}")
    return -ns if sign == "-" else ns


def _number(text: str) -> float:
    if not _NUM_RE.match(text):
        raise ValueError("malformed")
    v = float(text)
    if np.isfinite(v) and abs(v) > FLT_MAX:
        raise OverflowError("out of range")
    return v


def _lines(f, name: str) -> Iterator[tuple]:
    """(line number, text) of every line, with the C reader's checks."""
    for lineno, raw in enumerate(f, 1):
        if raw.endswith(b"\n"):
            raw = raw[:-1]
        if len(raw) >= LINE_MAX:
            raise CaptureError(f"{name}:{lineno}: line longer than {LINE_MAX - 1} bytes")
        if b"\0" in raw:
            raise CaptureError(f"{name}:{lineno}: NUL byte in line")
        if raw.endswith(b"\r"):
            raw = raw[:-1]
        if lineno == 1 and raw.startswith(b"\xef\xbb\xbf"):
            raw = raw[3:]
        yield lineno, raw.decode("utf-8", errors="replace")


def _open_binary(source):
    if isinstance(source, (bytes, bytearray)):
        return io.BytesIO(source), "<memory>"
    if hasattr(source, "read"):
        return source, getattr(source, "name", "<stream>")
    return open(source, "rb"), str(source)


_PSS_WHAT = ("translation x", "translation y", "translation z", "quaternion w", "quaternion x",
             "quaternion y", "quaternion z")


def _parse_pss_line(line: str, where: str):
    m = _TIME_RE.match(line)
    if not m:
        raise CaptureError(f"{where}: malformed time or missing ':'")
    try:
        t_ns = parse_seconds(m.group(1))
    except ValueError:
        raise CaptureError(f"{where}: malformed time: {m.group(1)[:40]!r}") from None
    pos = m.end()
    devices = []
    while line[pos:].strip(" \t"):
        if len(devices) == MAX_DEVICES:
            raise CaptureError(f"{where}: more than {MAX_DEVICES} devices")
        d = _DEVICE_RE.match(line, pos)
        if not d:
            raise CaptureError(f"{where}: malformed device {len(devices)}: "
                               f"{line[pos:pos + 40].strip()!r}")
        vals = []
        for k in range(7):
            try:
                vals.append(_number(d.group(k + 1)))
            except OverflowError:
                raise CaptureError(f"{where}: {_PSS_WHAT[k]} out of range") from None
        devices.append(vals)
        pos = d.end()
    if not devices:
        raise CaptureError(f"{where}: no device data after the time")
    return t_ns, devices


class CaptureReader:
    """Streaming reader: iterate for (t_ns, q (ndev,4), p (ndev,3) or None)
    records; `format` is "pss" or "csv" once the first line was seen."""

    def __init__(self, source, fmt: str = "auto"):
        if fmt not in ("auto", "pss", "csv", "candump"):
            raise CaptureError(f"{source}: unknown capture format {fmt!r}")
        self.source = source
        self.format = fmt

    def __iter__(self) -> Iterator[tuple]:
        f, name = _open_binary(self.source)
        try:
            yield from self._records(f, name)
        finally:
            if f is not self.source:
                f.close()

    def _records(self, f, name):
        lines = _lines(f, name)
        if self.format == "candump":
            yield from self._candump(lines, name, [])
            return
        ndev = 0
        header = None
        for lineno, line in lines:
            s = line.lstrip(" \t")
            if not s or s.startswith("#"):
                continue
            where = f"{name}:{lineno}"
            if self.format == "auto" and s[0] == "(":
                self.format = "candump"
                yield from self._candump(lines, name, [(lineno, s)])
                return
            if self.format == "auto":
                if s[0] == "t" and (len(s) == 1 or s[1] in ", \t"):
                    self.format = "csv"
                elif ":" in s:
                    self.format = "pss"
                else:
                    raise CaptureError(f"{where}: cannot tell the format: expected a CSV header "
                                       "'t,qw,qx,qy,qz,...' or PSS lines 't : x y z ((w] x y z) ...'")
            if self.format == "pss":
                t_ns, devices = _parse_pss_line(s, where)
                if ndev == 0:
                    ndev = len(devices)
                elif len(devices) != ndev:
                    raise CaptureError(f"{where}: {len(devices)} devices, but earlier records "
                                       f"have {ndev}")
                a = np.array(devices, dtype=np.float64)
                yield t_ns, a[:, 3:7], a[:, 0:3]
            else:
                fields = [x.strip(" \t") for x in line.split(",")]
                if len(fields) > MAX_COLUMNS:
                    raise CaptureError(f"{where}: more than {MAX_COLUMNS} columns")
                if header is None:
                    header = _csv_header(fields, where)
                    continue
                yield _csv_row(fields, header, where)


    @staticmethod
    def _candump(lines, name, first):
        from qfilter import candump

        def useful():
            yield from first
            for lineno, line in lines:
                s = line.strip(" \t")
                if s and not s.startswith("#"):
                    yield lineno, s

        try:
            yield from candump.iter_records(useful(), name)
        except ValueError as e:
            raise CaptureError(str(e)) from None


def iter_records(source, fmt: str = "auto") -> Iterator[tuple]:
    """Stream (t_ns, q (ndev,4), p (ndev,3) or None) records, one per line."""
    return iter(CaptureReader(source, fmt))


_CSV_NAMES = ("t", "qw", "qx", "qy", "qz", "px", "py", "pz")


def _csv_header(fields, where):
    for k in range(5):
        if k >= len(fields) or fields[k] != _CSV_NAMES[k]:
            got = fields[k] if k < len(fields) else ""
            raise CaptureError(f"{where}: CSV header must start with t,qw,qx,qy,qz "
                               f"(column {k + 1} is {got!r})")
    cols = list(range(5))
    for name in ("px", "py", "pz"):
        idx = [c for c in range(5, len(fields)) if fields[c] == name]
        if len(idx) > 1:
            raise CaptureError(f"{where}: column {name} appears twice")
        cols.append(idx[0] if idx else -1)
    found = sum(c >= 0 for c in cols[5:])
    if found not in (0, 3):
        raise CaptureError(f"{where}: need all of px,py,pz or none of them")
    return len(fields), cols if found else cols[:5]


def _csv_row(fields, header, where):
    ncol, cols = header
    if len(fields) != ncol:
        raise CaptureError(f"{where}: expected {ncol} fields as in the header, found {len(fields)}")
    try:
        t_ns = parse_seconds(fields[0])
    except ValueError:
        raise CaptureError(f"{where}: malformed number in column t: {fields[0][:40]!r}") from None
    vals = []
    for k in range(1, len(cols)):
        text = fields[cols[k]]
        try:
            vals.append(_number(text))
        except OverflowError:
            raise CaptureError(f"{where}: number out of range in column {_CSV_NAMES[k]}") from None
        except ValueError:
            raise CaptureError(f"{where}: malformed number in column {_CSV_NAMES[k]}: "
                               f"{text[:40]!r}") from None
    q = np.array([vals[0:4]])
    p = np.array([vals[4:7]]) if len(cols) == 8 else None
    return t_ns, q, p


def read(source, fmt: str = "auto") -> Capture:
    """Read a whole capture (path, bytes or binary file) into arrays."""
    reader = CaptureReader(source, fmt)
    t, qs, ps = [], [], []
    for t_ns, q, p in reader:
        t.append(t_ns)
        qs.append(q)
        ps.append(p)
    detected = reader.format if reader.format != "auto" else "csv"
    if not t:
        return Capture(np.zeros(0, np.int64), np.zeros((0, 1, 4)), None, detected)
    q = np.stack(qs)
    p = np.stack(ps) if ps[0] is not None else None
    return Capture(np.array(t, dtype=np.int64), q, p, detected)


def read_pss(source) -> Capture:
    return read(source, "pss")


def read_csv(source) -> Capture:
    return read(source, "csv")


# ---- writers -------------------------------------------------------------


def format_seconds(t_ns: int, decimals: int = 9) -> str:
    """int64 ns as decimal seconds with `decimals` digits, rounded half away from zero."""
    t_ns = int(t_ns)
    unit = 10 ** (9 - decimals)
    mag = (abs(t_ns) + unit // 2) // unit if unit > 1 else abs(t_ns)
    sign = "-" if t_ns < 0 and mag else ""
    if decimals == 0:
        return f"{sign}{mag}"
    return f"{sign}{mag // 10**decimals}.{mag % 10**decimals:0{decimals}d}"


def _fmt(v: float, decimals: int) -> str:
    if np.isnan(v):
        return "nan"
    if np.isinf(v):
        return "-inf" if v < 0 else "inf"
    return f"{v:.{decimals}f}"


def format_pss_line(t_ns: int, q: np.ndarray, p: Optional[np.ndarray]) -> str:
    """One PSS line (no newline) at the thesis's precision: t 0.1 ms, p 1 mm, q 1e-6.
    q: (ndev, 4); p: (ndev, 3) or None (written as zeros), as qfc_write_pss."""
    q = np.asarray(q, dtype=np.float64).reshape(-1, 4)
    parts = [format_seconds(t_ns, 4), ":"]
    for d in range(q.shape[0]):
        pd = np.zeros(3) if p is None else np.asarray(p, dtype=np.float64).reshape(-1, 3)[d]
        w, x, y, z = q[d]
        parts += [_fmt(pd[0], 3), _fmt(pd[1], 3), _fmt(pd[2], 3),
                  f"(({_fmt(w, 6)}]", _fmt(x, 6), _fmt(y, 6), f"{_fmt(z, 6)})"]
    return " ".join(parts)


def write_pss(dest: Union[PathLike, TextIO], t_ns, q, p=None) -> None:
    """Write records as PSS lines. q: (N, ndev, 4) or (N, 4); p likewise or None."""
    t_ns = np.asarray(t_ns, dtype=np.int64)
    if len(t_ns) == 0:  # no record: an empty file (reshape(0, -1, 4) is ambiguous)
        _write_text(dest, "")
        return
    q = np.asarray(q, dtype=np.float64).reshape(len(t_ns), -1, 4)
    if p is not None:
        p = np.asarray(p, dtype=np.float64).reshape(len(t_ns), -1, 3)
    lines = [format_pss_line(t_ns[i], q[i], None if p is None else p[i]) + "\n"
             for i in range(len(t_ns))]
    _write_text(dest, "".join(lines))


def write_csv(dest: Union[PathLike, TextIO], t_ns, q, p=None, extra: Optional[dict] = None,
              time_decimals: int = 9, comments: Sequence[str] = ()) -> None:
    """Write a one-device CSV capture: t,qw,qx,qy,qz[,px,py,pz][,extra...].
    Values with %.9g (float32 round-trips), t with `time_decimals` decimals
    (exact when the times are multiples of that unit)."""
    t_ns = np.asarray(t_ns, dtype=np.int64)
    q = np.asarray(q, dtype=np.float64).reshape(len(t_ns), 4)
    cols = ["t", "qw", "qx", "qy", "qz"]
    data = [q[:, k] for k in range(4)]
    if p is not None:
        p = np.asarray(p, dtype=np.float64).reshape(len(t_ns), 3)
        cols += ["px", "py", "pz"]
        data += [p[:, k] for k in range(3)]
    for name, values in (extra or {}).items():
        cols.append(name)
        data.append(np.asarray(values))
    out = ["# " + c + "\n" for c in comments]
    out.append(",".join(cols) + "\n")
    for i in range(len(t_ns)):
        row = [format_seconds(t_ns[i], time_decimals)]
        for col in data:
            v = col[i]
            row.append(str(int(v)) if np.issubdtype(col.dtype, np.integer) else
                       ("nan" if np.isnan(v) else f"{v:.9g}"))
        out.append(",".join(row) + "\n")
    _write_text(dest, "".join(out))


def _write_text(dest, text: str) -> None:
    if hasattr(dest, "write"):
        dest.write(text)
    else:
        with open(dest, "w", newline="\n") as f:
            f.write(text)
