# SPDX-License-Identifier: MIT
"""Golden machinery: qf-golden writes the reference's results, qf-check
compares the C chain with them (bundled captures) and with the reference on
the fly (recorded datasets). Families the C build does not register yet are
skipped by qf-check itself."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as Rot

from qfilter import check as ck
from qfilter import golden as gd
from qfilter import reference as ref


def synthetic(n=240, seed=4):
    """25 ms samples: slow rotation, sign flips, a NaN, a non-unit sample,
    a repeated time, a 120 degree jump and a 400 ms gap; positions."""
    rng = np.random.default_rng(seed)
    t = (10_000_000_000 + np.arange(n) * 25_000_000).astype(np.int64)
    vel = np.cumsum(rng.normal(0, 0.05, (n, 3)), axis=0) * 0.1
    q = Rot.from_rotvec(np.cumsum(vel, axis=0) * 0.1).as_quat()[:, [3, 0, 1, 2]]
    q *= np.where(rng.random(n) < 0.2, -1, 1)[:, None]
    q[30] = np.nan
    q[31] *= 1.3
    t[60] = t[59]
    q[120:] = ref.qmul(q[120:], [0.5, 0.5, 0.5, 0.5])
    t[180:] += 400_000_000
    p = np.cumsum(rng.normal(0, 0.005, (n, 3)), axis=0)
    return t, q, p


@pytest.fixture
def capdir(tmp_path):
    t, q, p = synthetic()
    (tmp_path / "golden").mkdir()
    gd.write_pss(tmp_path / "synthetic.pss", t, q, p)
    (tmp_path / "golden" / "settings.txt").write_text(gd.SETTINGS.read_text())
    return tmp_path


def test_parse_seconds_is_exact_and_rounds_half_away():
    assert gd.parse_seconds("21.0640") == 21_064_000_000
    assert gd.parse_seconds("1700000000.123456789") == 1_700_000_000_123_456_789
    assert gd.parse_seconds("0.0000000005") == 1
    assert gd.parse_seconds("-0.0000000015") == -2
    assert gd.parse_seconds("1e-3") == 1_000_000
    assert gd.format_time(1_700_000_000_123_456_789) == "1700000000.123456789"
    assert gd.format_time(-5) == "-0.000000005"


def test_capture_readers_pss_and_csv(tmp_path):
    pss = tmp_path / "a.pss"
    pss.write_text("# comment\n21.0001 : -0.193 -0.185 0.044 ((0.085335] -0.699060 -0.705084 -0.083000)"
                   " 0.054 -0.187 0.051 ((0.374793] 0.002215 -0.927106 -0.000763)\n"
                   "21.0640 : nan nan nan ((nan] nan nan nan) 1 2 3 ((1] 0 0 0)\n")
    c0 = gd.read_capture(pss, device=0)
    c1 = gd.read_capture(pss)  # golden default: the last device
    assert c1.device == 1
    assert list(c0.t_ns) == [21_000_100_000, 21_064_000_000]
    np.testing.assert_array_equal(c0.q[0], np.float32([0.085335, -0.699060, -0.705084, -0.083000]))
    np.testing.assert_array_equal(c0.p[0], np.float32([-0.193, -0.185, 0.044]))
    assert np.all(np.isnan(c0.q[1]))
    np.testing.assert_array_equal(c1.q[1], [1, 0, 0, 0])
    csv = tmp_path / "b.csv"
    csv.write_text("t,qw,qx,qy,qz,extra\n0.5,1,0,0,0,7\n0.51,nan,nan,nan,nan,8\n")
    c = gd.read_capture(csv)
    assert c.p is None and list(c.t_ns) == [500_000_000, 510_000_000]


def test_golden_files_have_qf_replay_layout(capdir):
    assert gd.main(["--captures", str(capdir)]) == 0
    files = sorted((capdir / "golden").glob("synthetic__*.csv"))
    assert [f.name for f in files] == sorted(f"synthetic__{n}.csv" for n, _ in gd.read_settings(gd.SETTINGS))
    lines = files[0].read_text().splitlines()
    assert lines[0].startswith("# qf-golden reference: capture=synthetic")
    assert lines[1] == "t,qw,qx,qy,qz,status,px,py,pz"
    first = lines[2].split(",")
    assert first[0] == "10.000000000" and len(first) == 9
    assert first[5] in gd.STATUS_CODES
    out = gd.read_output(files[0])
    assert len(out.t_ns) == 240  # within budget: every row kept
    np.testing.assert_allclose(np.linalg.norm(out.q, axis=1), 1, atol=1e-8)


def test_golden_thinning_keeps_every_special_row(capdir):
    # a budget far below the full files (thinning is forced), scaled with the
    # number of golden settings: each file keeps its header and its special
    # rows whatever the stride (about 2.4 kB on this capture)
    budget = 2500 * len(gd.read_settings(gd.SETTINGS))
    assert gd.main(["--captures", str(capdir), "--budget-kb", str(budget / 1000)]) == 0
    total = sum(f.stat().st_size for f in (capdir / "golden").glob("*__*.csv"))
    assert total <= budget
    cap = gd.read_capture(capdir / "synthetic.pss")
    for name, text in gd.read_settings(gd.SETTINGS):
        st, _, _ = ref.run(text, cap.t_ns, cap.q, cap.p)
        out = gd.read_output(gd.golden_path(capdir / "golden", "synthetic", name))
        idx = ck.match_rows(cap.t_ns, out.t_ns)
        assert len(idx) < len(st)
        assert set(np.flatnonzero(st != ref.OK)) <= set(idx)
        np.testing.assert_array_equal(out.status, st[idx])


def test_check_passes_on_fresh_golden_and_catches_corruption(capdir):
    gd.main(["--captures", str(capdir)])
    results = ck.check_golden(capdir, replay=None)
    compared = [r for r in results if not r.skipped]
    assert compared, "the 'none' family is always registered"
    assert not any(r.failed for r in results), [(r.name, r.max_deg, r.status_mismatches, r.error) for r in results if r.failed]
    assert all(r.max_deg < ck.MAX_DEG for r in compared)
    # rotate one golden row by 0.01 degree and flip one status: both caught
    path = gd.golden_path(capdir / "golden", "synthetic", "none")
    lines = path.read_text().splitlines()
    cells = lines[100].split(",")
    qv = np.array([float(x) for x in cells[1:5]])
    qv = ref.qmul(qv, ref.qexp([0.005 * math.pi / 180, 0, 0]))
    cells[1:5] = [f"{v:.9g}" for v in qv]
    cells[5] = "warmup" if cells[5] != "warmup" else "ok"
    lines[100] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")
    res = [r for r in ck.check_golden(capdir, replay=None) if r.name == "none"][0]
    assert res.failed and res.status_mismatches == 1 and 0.009 < res.max_deg < 0.011
    # settings changed after the golden files were made: stale
    (capdir / "golden" / "settings.txt").write_text("none none max_gap_ms=100\n")
    res = ck.check_golden(capdir, replay=None)[0]
    assert res.failed and "stale" in res.error
    # the capture changed after the golden files were made: stale too
    (capdir / "golden" / "settings.txt").write_text(gd.SETTINGS.read_text())
    gd.main(["--captures", str(capdir)])
    with open(capdir / "synthetic.pss", "a") as f:
        f.write("99.0000 : 0 0 0 ((1] 0 0 0)\n")
    stale = ck.check_golden(capdir, replay=None)
    assert stale and all("stale" in r.error for r in stale)


def test_bundled_captures_match_golden():
    if not list(gd.CAPTURES.glob("*.pss")):
        pytest.skip("no bundled captures/*.pss yet (they come from the replay branch)")
    size = sum(f.stat().st_size for f in gd.CAPTURES.rglob("*") if f.is_file())
    assert size <= gd.SIZE_LIMIT, f"captures/ holds {size} bytes"
    # both engines, every setting: a family skipped as unregistered, or no
    # qf-replay, would pass this test without comparing anything
    assert ck.REPLAY.exists(), f"{ck.REPLAY} not built (make tools)"
    results = ck.check_golden(gd.CAPTURES, replay=ck.REPLAY)
    assert results and not [r.name for r in results if r.skipped]
    assert {r.engine for r in results} >= {"binding", "qf-replay"}, {r.engine for r in results}
    bad = [(r.name, r.engine, r.source, r.max_deg, r.status_mismatches, r.error, r.where) for r in results if r.failed]
    assert not bad


def test_datasets_reference_matches_c_library():
    files = ck.dataset_files()
    if not files:
        pytest.skip(f"no datasets in {ck.DATASETS}")
    # every file, at most 500 contiguous rows each (from the middle), to stay
    # fast; `make check-datasets` runs every row
    results = ck.check_datasets(files=files, max_rows=500)
    sources = {r.source for r in results}
    assert len(sources) == len(files)
    assert not [r.name for r in results if r.skipped]
    assert all(r.samples > 0 for r in results if not r.error)
    bad = [(r.name, r.source, r.max_deg, r.status_mismatches, r.max_pos, r.where) for r in results if r.failed]
    assert not bad


def test_hostile_capture_matches_golden():
    """tests/golden_hostile (a far-future row, a restarted clock, duplicates,
    reordering, far-behind rows that must not restart, positions beyond the
    guard's range) through every setting: the C chain matches the golden
    files of the reference (docs/filters.md, Guard), statuses included."""
    hostile = gd.ROOT / "tests" / "golden_hostile"
    replay = ck.REPLAY if ck.REPLAY.exists() else None
    results = ck.check_golden(hostile, hostile / "golden", gd.SETTINGS, replay=replay)
    assert results and not [r.name for r in results if r.skipped]
    bad = [(r.name, r.engine, r.max_deg, r.status_mismatches, r.error, r.where) for r in results if r.failed]
    assert not bad
    # the golden rows hold the cases this capture is for
    gold = gd.read_output(gd.golden_path(hostile / "golden", "time_and_range", "none"))
    counts = {s: int(np.sum(gold.status == s)) for s in (ref.RESET_GAP, ref.REJECT_TIME, ref.REJECT_NONFINITE)}
    assert counts == {ref.RESET_GAP: 3, ref.REJECT_TIME: 16, ref.REJECT_NONFINITE: 3}, counts
