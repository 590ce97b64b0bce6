# SPDX-License-Identifier: MIT
"""Console entry points for the C tools the wheel ships (qfilter/bin/)."""
from __future__ import annotations

import os
import sys
from pathlib import Path

BIN = Path(__file__).resolve().parent / "bin"


def tool_path(name: str) -> Path:
    """The wheel's copy of a C tool, else build/NAME of the checkout ($QF_BUILD)."""
    p = BIN / name
    if p.is_file():
        return p
    build = os.environ.get("QF_BUILD") or str(Path(__file__).resolve().parents[2] / "build")
    return Path(build) / name


def qf_replay() -> int:
    exe = tool_path("qf-replay")
    if not exe.is_file():
        print(f"qf-replay: {exe} not found (build it with `make tools`, or install the wheel)",
              file=sys.stderr)
        return 2
    os.execv(str(exe), [str(exe), *sys.argv[1:]])
    return 127  # not reached
