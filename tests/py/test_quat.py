# SPDX-License-Identifier: MIT
"""qfilter.quat (the host tools' quaternion maths) against SciPy's Rotation, an
oracle nobody here wrote: products, inverses, log/exp and rotation vectors,
matrices and angles, on random rotations and on the identity, antipodal signs,
angles near 0 and near π."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from qfilter import quat as Q

N = 2000
TOL = 1e-12  # float64 round-off on values of order 1 (the errors measured are ~1e-15)


def unit(rng, n):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def scipy_wxyz(r: Rotation) -> np.ndarray:
    """SciPy's quaternions reordered here, independently of Q.from_rotation."""
    xyzw = r.as_quat()
    return np.concatenate([xyzw[..., 3:], xyzw[..., :3]], axis=-1)


def scipy_rot(q) -> Rotation:
    q = np.asarray(q, dtype=np.float64)
    return Rotation.from_quat(np.concatenate([q[..., 1:], q[..., :1]], axis=-1))


def same_rotation(a, b, tol=TOL):
    """q ~ -q: the rows agree up to one sign per row."""
    sign = np.where(np.sum(a * b, axis=-1) < 0, -1.0, 1.0)[..., None]
    np.testing.assert_allclose(a, sign * b, rtol=0, atol=tol)


@pytest.fixture
def rng():
    return np.random.default_rng(20261219)


def test_product_is_scipy_composition(rng):
    a, b = unit(rng, N), unit(rng, N)
    same_rotation(Q.mul(a, b), scipy_wxyz(scipy_rot(a) * scipy_rot(b)))
    # Hamilton, not the reverse order: a·b rotates by b first (SciPy's a * b)
    v = rng.normal(size=(N, 3))
    np.testing.assert_allclose(np.einsum("nij,nj->ni", Q.to_matrix(Q.mul(a, b)), v),
                               scipy_rot(a).apply(scipy_rot(b).apply(v)), rtol=0, atol=1e-11)


def test_conjugate_and_between_are_scipy_inverse(rng):
    a, b = unit(rng, N), unit(rng, N)
    same_rotation(Q.conj(a), scipy_wxyz(scipy_rot(a).inv()))
    same_rotation(Q.between(a, b), scipy_wxyz(scipy_rot(a).inv() * scipy_rot(b)))


def test_rotation_vectors_are_scipy_rotvec(rng):
    v = rng.normal(size=(N, 3)) * rng.uniform(0, np.pi, (N, 1)) / np.sqrt(3)
    v = v[np.linalg.norm(v, axis=1) < np.pi - 1e-6]  # |v| < π: the rotvec is unique
    same_rotation(Q.from_rotvec(v), scipy_wxyz(Rotation.from_rotvec(v)))
    q = unit(rng, N)
    np.testing.assert_allclose(Q.to_rotvec(q), scipy_rot(q).as_rotvec(), rtol=0, atol=TOL)
    # half-angle log/exp: log is half the rotation vector, exp its inverse (w >= 0)
    np.testing.assert_allclose(Q.log(q), 0.5 * scipy_rot(q).as_rotvec(), rtol=0, atol=TOL)
    np.testing.assert_allclose(Q.exp(Q.log(q)), q * np.where(q[:, :1] < 0, -1, 1), rtol=0,
                               atol=TOL)
    assert np.all(np.linalg.norm(Q.log(q), axis=1) <= np.pi / 2 + 1e-15)


def test_matrices_are_scipy_matrices(rng):
    q = unit(rng, N)
    np.testing.assert_allclose(Q.to_matrix(q), scipy_rot(q).as_matrix(), rtol=0, atol=TOL)
    same_rotation(Q.from_matrix(Rotation.from_quat(q).as_matrix()),
                  scipy_wxyz(Rotation.from_quat(q)))


def test_angle_is_scipy_magnitude(rng):
    a, b = unit(rng, N), unit(rng, N)
    np.testing.assert_allclose(Q.angle(a, b), (scipy_rot(a).inv() * scipy_rot(b)).magnitude(),
                               rtol=0, atol=TOL)
    np.testing.assert_allclose(Q.angle_deg(a, b), np.degrees(Q.angle(a, b)), rtol=1e-15, atol=0)


@pytest.mark.parametrize("theta", [1e-12, 1e-9, 1e-6, 1e-3])
def test_angle_near_zero_keeps_its_relative_precision(rng, theta):
    """arccos of the dot product would give 0 or ~2e-8 here; the angle must be θ
    to a relative 1e-6, plus the float64 round-off (1e-15) with which b = a·offset
    (built by SciPy) holds an offset of θ in components of order 1."""
    a = unit(rng, 200)
    axis = rng.normal(size=(200, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    b = scipy_wxyz(scipy_rot(a) * Rotation.from_rotvec(axis * theta))
    np.testing.assert_allclose(Q.angle(a, b), theta, rtol=1e-6, atol=1e-15)
    np.testing.assert_allclose(Q.angle(a, -b), theta, rtol=1e-6, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(Q.to_rotvec(Q.between(a, b)), axis=1), theta,
                               rtol=1e-6, atol=1e-15)


@pytest.mark.parametrize("gap", [1e-9, 1e-6, 1e-3])
def test_angle_near_pi(rng, gap):
    a = unit(rng, 200)
    axis = rng.normal(size=(200, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    b = scipy_wxyz(scipy_rot(a) * Rotation.from_rotvec(axis * (np.pi - gap)))
    np.testing.assert_allclose(Q.angle(a, b), np.pi - gap, rtol=0, atol=1e-12)
    np.testing.assert_allclose(Q.angle(a, b), (scipy_rot(a).inv() * scipy_rot(b)).magnitude(),
                               rtol=0, atol=1e-12)
    # the log of a near-π rotation: the shorter sign, |log| just below π/2
    rel = Q.between(a, b)
    np.testing.assert_allclose(2 * np.linalg.norm(Q.log(rel), axis=1), np.pi - gap, rtol=0,
                               atol=1e-12)
    same_rotation(Q.exp(Q.log(rel)), rel)
    # exactly π (w = 0): the angle is π, and the rotation survives log/exp
    half_turn = np.c_[np.zeros(200), axis]
    np.testing.assert_allclose(Q.angle(Q.IDENTITY, half_turn), np.pi, rtol=0, atol=1e-15)
    same_rotation(Q.exp(Q.log(half_turn)), half_turn)
    same_rotation(Q.from_rotvec(axis * np.pi), scipy_wxyz(Rotation.from_rotvec(axis * np.pi)))


def test_antipodal_signs_are_the_same_rotation(rng):
    q = unit(rng, N)
    p = unit(rng, N)
    assert np.array_equal(Q.angle(q, -q), Q.angle(q, q))
    assert np.max(Q.angle(q, -q)) < 1e-15  # the round-off of q⁻¹·q, no 2π−ε or π
    assert np.array_equal(Q.angle(q, p), Q.angle(-q, p))
    assert np.array_equal(Q.angle(q, p), Q.angle(q, -p))
    assert np.array_equal(Q.log(-q), Q.log(q))
    assert np.array_equal(Q.to_matrix(-q), Q.to_matrix(q))
    assert np.array_equal(Q.mul(-q, p), -Q.mul(q, p))
    # SciPy agrees that -q is q
    np.testing.assert_allclose(scipy_rot(-q).as_matrix(), Q.to_matrix(q), rtol=0, atol=TOL)
    # the scale of a row does not change its angle (the viewer's rows are not unit)
    np.testing.assert_allclose(Q.angle(3.0 * q, 0.5 * p), Q.angle(q, p), rtol=0, atol=TOL)


def test_identity_exactly():
    i = Q.IDENTITY
    q = np.array([[0.5, 0.5, -0.5, 0.5], [0.0, 0.0, 0.0, 1.0], [0.6, 0.0, 0.8, 0.0]])
    assert np.array_equal(Q.mul(i, q), q)
    assert np.array_equal(Q.mul(q, i), q)
    assert np.array_equal(Q.log(i), np.zeros(3))
    assert np.array_equal(Q.log(-i), np.zeros(3))
    assert np.array_equal(Q.exp(np.zeros(3)), i)
    assert np.array_equal(Q.from_rotvec(np.zeros((2, 3))), np.tile(i, (2, 1)))
    assert np.array_equal(Q.to_matrix(i), np.eye(3))
    assert np.array_equal(Q.from_matrix(np.eye(3)), i)
    assert Q.angle(i, i) == 0.0 and Q.angle(i, -i) == 0.0
    np.testing.assert_array_equal(scipy_rot(i).as_matrix(), np.eye(3))


def test_nan_rows_give_nan_angles_not_errors():
    a = np.array([[1.0, 0, 0, 0], [np.nan, 0, 0, 0]])
    ang = Q.angle(a, np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0]]))
    assert ang[0] == 0.0 and np.isnan(ang[1])


def test_scipy_reorder_in_one_place(rng):
    q = unit(rng, 50)
    r = Q.to_rotation(q)
    np.testing.assert_allclose(r.as_matrix(), Q.to_matrix(q), rtol=0, atol=TOL)
    same_rotation(Q.from_rotation(r), q)
    assert np.array_equal(Q.from_rotation(Rotation.identity()), Q.IDENTITY)


def test_the_firmware_input_generator_product_is_the_same_product(rng):
    """port/cortex-m/capture2c.py runs without numpy (stdlib only), so it keeps a
    scalar copy of the Hamilton product; it must give the same bits as Q.mul."""
    import importlib.util

    from conftest import ROOT

    spec = importlib.util.spec_from_file_location("capture2c", ROOT / "port/cortex-m/capture2c.py")
    c2c = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(c2c)
    a, b = unit(rng, 500), unit(rng, 500)
    scalar = np.array([c2c.qmul(tuple(x), tuple(y)) for x, y in zip(a, b)])
    assert np.array_equal(scalar, Q.mul(a, b))
    assert c2c.qmul((1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0)) == (0.0, 1.0, 0.0, 0.0)
