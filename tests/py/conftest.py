import os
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
