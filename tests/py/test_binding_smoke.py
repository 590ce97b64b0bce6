# SPDX-License-Identifier: MIT
import numpy as np

from qfilter import binding as qb


def test_status_strings_match_binding_table():
    for code, name in qb.STATUS.items():
        assert qb.status_str(code) == name


def test_none_chain_passes_samples_and_rejects_repeats():
    ch = qb.Chain("none")
    q = np.array([np.cos(0.2), np.sin(0.2), 0, 0])
    st, out, _ = ch.step(1000, q)
    assert qb.STATUS[st] == "ok"
    np.testing.assert_allclose(out, q, atol=1e-7)
    st, out2, _ = ch.step(1000, -q)
    assert qb.STATUS[st] == "reject_time"
    np.testing.assert_array_equal(out2, out)


def test_bad_settings_raise():
    import pytest

    with pytest.raises(qb.QfError):
        qb.Chain("nosuchfilter")
