# SPDX-License-Identifier: MIT
"""Streams of one capture device, as the host tools read them.

A ``Stream`` is a device's sample times (int64 ns) and quaternions (N, 4),
NaN rows at dropouts; ``hold_valid`` gives what the C library's guard lets
through (dropouts held at the previous valid sample, unit length, signs
made continuous) and ``sign_continuous`` flips q to −q where a row's dot
product with the previous one is negative (§3.2 of the thesis). Used by
qf-design, qf-eval, qf-tune, the oracle, the report and the demo.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Tuple

import numpy as np

from . import capture as qc


@dataclass
class Stream:
    """One device of a capture: times (ns), quaternions (N,4) with NaN at dropouts."""

    t_ns: np.ndarray
    q: np.ndarray
    name: str = ""

    @property
    def mean_dt(self) -> float:
        return float(np.mean(np.diff(self.t_ns))) * 1e-9


def split_device(spec: str) -> Tuple[str, int]:
    """'path' or 'path:DEV' (DEV a device index of a multi-device PSS file)."""
    head, sep, tail = spec.rpartition(":")
    if sep and tail.isdigit() and not Path(spec).exists():
        return head, int(tail)
    return spec, 0


def load_stream(spec: str, device: Optional[int] = None) -> Stream:
    path, dev = split_device(spec)
    if device is not None:
        dev = device
    cap = qc.read(path)
    if dev >= cap.ndev:
        raise ValueError(f"{path}: no device {dev} (the capture has {cap.ndev})")
    return Stream(cap.t_ns.copy(), cap.q[:, dev].copy(), f"{Path(path).name}:{dev}")


def usable_rows(q: np.ndarray) -> np.ndarray:
    """The rows hold_valid keeps: finite and not (near) zero."""
    q = np.asarray(q, dtype=np.float64)
    finite = np.all(np.isfinite(q), axis=1)
    return finite & (np.linalg.norm(np.where(finite[:, None], q, 0.0), axis=1) > 1e-6)


def hold_valid(q: np.ndarray) -> np.ndarray:
    """Dropouts (non-finite rows) replaced by the previous valid sample (the first
    valid one before it), signs made continuous: what the guard lets through."""
    q = np.array(q, dtype=np.float64)
    good = usable_rows(q)
    if not np.any(good):
        raise ValueError("no valid sample")
    idx = np.where(good, np.arange(len(q)), 0)
    np.maximum.accumulate(idx, out=idx)
    idx[: np.argmax(good)] = np.argmax(good)
    q = q[idx]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return sign_continuous(q)


def sign_continuous(q: np.ndarray) -> np.ndarray:
    flip = np.cumsum(np.r_[0, np.sum(q[1:] * q[:-1], axis=1) < 0]) % 2
    return q * np.where(flip, -1.0, 1.0)[:, None]
