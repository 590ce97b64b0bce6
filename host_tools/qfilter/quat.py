# SPDX-License-Identifier: MIT
"""Quaternion maths of the host tools: float64, vectorised over leading axes.

The project's conventions (docs/filters.md): quaternions scalar first
(w, x, y, z), the Hamilton product, radians; a *half-angle vector* is
(θ/2)·n (what ``log`` returns and ``exp`` takes, as the C library's
qf_quat_log/qf_quat_exp), a *rotation vector* is the full angle θ·n (SciPy's
``as_rotvec``). q and −q are the same rotation.

Every tool uses this module; the independent float64 reference
(``qfilter.reference``) keeps its own copies on purpose, and
tests/py/test_quat.py checks this module against SciPy's ``Rotation``.
SciPy orders quaternions scalar last: ``to_rotation``/``from_rotation`` are
the only places that reorder the components.
"""

from __future__ import annotations

import numpy as np

CONJ = np.array([1.0, -1.0, -1.0, -1.0])
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
# below this |vector part| (log) or |half-angle vector| (exp), sin(a)/a is 1
# in float64, and the ratio is taken as 1 (no 0/0)
_TINY = 1e-12


def mul(a, b) -> np.ndarray:
    """Hamilton product a·b of (..., 4) arrays."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw],
                    axis=-1)


def conj(q) -> np.ndarray:
    """The conjugate (the inverse of a unit quaternion)."""
    return q * CONJ


def between(a, b) -> np.ndarray:
    """a⁻¹·b of unit quaternions: the rotation from a to b in a's frame."""
    return mul(conj(a), b)


def log(q) -> np.ndarray:
    """Half-angle vector (θ/2)·n of unit quaternions, of the shorter of q and −q
    (|result| <= π/2): a displacement."""
    q = q * np.where(q[..., :1] < 0, -1.0, 1.0)
    s = np.linalg.norm(q[..., 1:], axis=-1)
    half = np.arctan2(s, q[..., 0])
    k = np.where(s < _TINY, 1.0, half / np.where(s < _TINY, 1.0, s))
    return q[..., 1:] * k[..., None]


def exp(v) -> np.ndarray:
    """Unit quaternion of half-angle vectors (..., 3) (the inverse of ``log``)."""
    a = np.linalg.norm(v, axis=-1)
    k = np.where(a < _TINY, 1.0, np.sin(a) / np.where(a < _TINY, 1.0, a))
    return np.concatenate([np.cos(a)[..., None], v * k[..., None]], axis=-1)


def from_rotvec(v) -> np.ndarray:
    """Unit quaternion of rotation vectors (full angle |v| about v/|v|): exp(v/2)."""
    return exp(0.5 * np.asarray(v, dtype=np.float64))


def to_rotvec(q) -> np.ndarray:
    """Rotation vector (full angle, |result| <= π) of unit quaternions: 2·log(q)."""
    return 2.0 * log(q)


def angle(a, b) -> np.ndarray:
    """Rotation angle between quaternion rows a and b (q ~ −q), radians in [0, π]:
    2·atan2(|vec(a⁻¹b)|, |w(a⁻¹b)|), accurate near 0 and near π (arccos of the dot
    product is not), independent of the rows' lengths; NaN rows give NaN."""
    rel = between(a, b)
    s = np.linalg.norm(rel[..., 1:], axis=-1)
    return 2.0 * np.arctan2(s, np.abs(rel[..., 0]))


def angle_deg(a, b) -> np.ndarray:
    """``angle`` in degrees."""
    return np.degrees(angle(a, b))


def to_matrix(q) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (v' = M v)."""
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def from_matrix(m) -> np.ndarray:
    """Unit quaternions of rotation matrices (..., 3, 3), Shepperd's method: the
    largest of 4w², 4x², 4y², 4z² is taken positive, the others follow from the
    off-diagonal terms. No sign convention beyond that, so the sign flips when the
    largest component changes (as a tracker's would)."""
    m = np.asarray(m, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):  # the unselected candidates
        tr = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
        cand = np.stack([tr, m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]], -1)
        k = np.argmax(cand, axis=-1)
        q = np.empty(m.shape[:-2] + (4,))
        r = m
        # w largest
        s = np.sqrt(np.maximum(1 + tr, 0)) * 2
        qw = np.stack([s / 4, (r[..., 2, 1] - r[..., 1, 2]) / s, (r[..., 0, 2] - r[..., 2, 0]) / s,
                       (r[..., 1, 0] - r[..., 0, 1]) / s], -1)
        s = np.sqrt(np.maximum(1 + r[..., 0, 0] - r[..., 1, 1] - r[..., 2, 2], 0)) * 2
        qx = np.stack([(r[..., 2, 1] - r[..., 1, 2]) / s, s / 4, (r[..., 0, 1] + r[..., 1, 0]) / s,
                       (r[..., 0, 2] + r[..., 2, 0]) / s], -1)
        s = np.sqrt(np.maximum(1 - r[..., 0, 0] + r[..., 1, 1] - r[..., 2, 2], 0)) * 2
        qy = np.stack([(r[..., 0, 2] - r[..., 2, 0]) / s, (r[..., 0, 1] + r[..., 1, 0]) / s, s / 4,
                       (r[..., 1, 2] + r[..., 2, 1]) / s], -1)
        s = np.sqrt(np.maximum(1 - r[..., 0, 0] - r[..., 1, 1] + r[..., 2, 2], 0)) * 2
        qz = np.stack([(r[..., 1, 0] - r[..., 0, 1]) / s, (r[..., 0, 2] + r[..., 2, 0]) / s,
                       (r[..., 1, 2] + r[..., 2, 1]) / s, s / 4], -1)
        for idx, cand_q in enumerate((qw, qx, qy, qz)):
            sel = k == idx
            q[sel] = cand_q[sel]
    return q


def to_rotation(q):
    """SciPy ``Rotation`` of (w, x, y, z) rows (SciPy stores x, y, z, w)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_quat(np.asarray(q)[..., [1, 2, 3, 0]])


def from_rotation(r) -> np.ndarray:
    """(w, x, y, z) rows of a SciPy ``Rotation`` (its sign as SciPy gives it)."""
    return r.as_quat()[..., [3, 0, 1, 2]]
