# SPDX-License-Identifier: MIT
import os

import pytest
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host_tools"))


def _find_shared() -> Path:
    """../shared beside the checkout (CI and main), or $QFILTER_SHARED."""
    if os.environ.get("QFILTER_SHARED"):
        return Path(os.environ["QFILTER_SHARED"])
    for base in (ROOT.parent, ROOT.parents[1]):
        if (base / "shared" / "datasets").is_dir():
            return base / "shared"
    return ROOT.parent / "shared"


SHARED = _find_shared()


# Under `make test` (QF_NO_SKIP=1, set by the Makefile's test-py) a skipped
# test is a failure: every skip condition here is "something is not built or
# installed", and `make test` builds and installs all of it, so a skip there
# would be a check that passed without running (a missing tool, browser or
# data set must fail loudly, not vanish from the count).
NO_SKIP = os.environ.get("QF_NO_SKIP") == "1"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    rep = outcome.get_result()
    if NO_SKIP and rep.skipped and not hasattr(rep, "wasxfail"):
        reason = rep.longrepr[2] if isinstance(rep.longrepr, tuple) else str(rep.longrepr)
        rep.outcome = "failed"
        rep.longrepr = f"skipped under make test (QF_NO_SKIP=1), which must run every case: {reason}"
