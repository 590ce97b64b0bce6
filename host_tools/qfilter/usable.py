# SPDX-License-Identifier: MIT
"""What the host tools refuse, in one place (issue 15).

The conventions every CLI follows:

* a bad option value is a usage error, exit 2, before any input is read: argparse's
  usage and a last line ``PROG: error: ...`` (``ap.error``), or one line ``PROG: ...``
  (qf-view, which splits its own arguments);
* an input the tool cannot use (empty, too short, only dropouts, times that do
  not increase, a result that would not be a finite number) is one line
  ``PROG: ...``, exit 1;
* nothing is written unless the whole result is there and finite: outputs are
  computed first, written last;
* an output path may need one new folder, the output's own (``--out a/b/d``
  creates ``a/b`` when ``a`` exists; ``--export DIR`` creates ``DIR`` when its
  parent exists); a missing folder above that is a usage error, never created
  silently.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Iterable, List

import numpy as np


class Unusable(ValueError):
    """An input the tool cannot use; the message says which and why."""


def output_dir_problem(folder: Path) -> str:
    """'' if `folder` exists or can be created as one new folder (its parent is an
    existing directory); else what is wrong with it."""
    folder = Path(folder)
    if folder.is_dir():
        return ""
    if folder.exists():
        return f"{folder} is not a directory"
    parent = folder.parent
    if not parent.is_dir():
        return f"{parent} does not exist (only the output's own folder is created)"
    return ""


def prefix_problem(prefix: Path) -> str:
    """'' if files PREFIX.* can be written (see output_dir_problem for PREFIX's
    folder); else what is wrong with it."""
    prefix = Path(prefix)
    if not prefix.name or prefix.name in (".", ".."):
        return f"{prefix} has no file name"
    return output_dir_problem(prefix.parent)


def make_output_dir(folder: Path) -> Path:
    """Create `folder` if missing (one level, never its parents)."""
    folder = Path(folder)
    problem = output_dir_problem(folder)
    if problem:
        raise OSError(problem)
    folder.mkdir(exist_ok=True)
    return folder


def non_finite(obj, path: str = "") -> List[str]:
    """Dotted names of every number in `obj` (dicts, lists, tuples, numpy arrays,
    numbers) that is NaN or infinite; [] if all are finite."""
    bad: List[str] = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            bad += non_finite(v, f"{path}.{k}" if path else str(k))
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            bad += non_finite(v, f"{path}[{i}]")
    elif isinstance(obj, np.ndarray):
        if obj.dtype.kind in "fc" and not np.all(np.isfinite(obj)):
            bad.append(path or "array")
    elif isinstance(obj, (float, np.floating)) and not math.isfinite(obj):
        bad.append(path or "value")
    return bad


def require_finite(obj, what: str) -> None:
    """Raise Unusable naming the non-finite numbers of `obj`."""
    bad = non_finite(obj)
    if bad:
        shown = ", ".join(_unique_heads(bad)[:6])
        raise Unusable(f"cannot estimate {shown} {what}")


def _unique_heads(names: Iterable[str]) -> List[str]:
    out: List[str] = []
    for n in names:
        head = n.split("[", 1)[0]
        if head not in out:
            out.append(head)
    return out


def check_times(t_ns: np.ndarray, name: str) -> None:
    """Sample times must increase strictly (the guard rejects the others, and a
    spectrum or a displacement per interval cannot use them)."""
    t = np.asarray(t_ns, dtype=np.int64)
    bad = np.nonzero(t[1:] <= t[:-1])[0]  # compared, not subtracted: no int64 overflow
    if len(bad):
        i = int(bad[0]) + 1
        raise Unusable(f"{name}: sample times do not increase at record {i + 1} "
                       f"(t = {int(t_ns[i]) * 1e-9:.9g} s after {int(t_ns[i - 1]) * 1e-9:.9g} s)")
