import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host_tools"))
SHARED = ROOT.parent / "shared"
if not SHARED.is_dir():  # a git worktree one level deeper (/work/wt/<name>)
    SHARED = ROOT.parent.parent / "shared"
