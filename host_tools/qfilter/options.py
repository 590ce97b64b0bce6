# SPDX-License-Identifier: MIT
"""One settings syntax for every tool (qf-replay, qf-bridge, qf-eval, qf-view,
qf-tune; docs/captures.md "Settings syntax"):

* ``--name VALUE``, ``--name=VALUE`` and the bare word ``name=VALUE`` are the
  same option; in a name ``-`` and ``_`` are the same (``--trace-weights`` is
  ``trace_weights=``). A bare word is an option only when it starts with a
  letter and has ``=`` after the name (``./a=b.pss`` stays a path).
* Every chain key of include/qfilter/chain.h and of the families' headers is
  an option of every tool that filters (``--predict 2`` is ``predict=2``).
* ``--device N`` picks a device of a multi-device capture; its default in
  every tool is the rule of :func:`default_device`: the first device that
  moves.
* ``--version`` prints ``TOOL (qfilter) VERSION``.

The key lists below are the names the C library accepts (src/*_set); the
error messages list them (tests/py/test_cli_syntax.py checks every name
against the library).
"""

from __future__ import annotations

import re
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np

from . import __version__

KERNEL_KEYS = ("kernel", "future", "binomial", "asymmetric")
FAMILY_KEYS: Dict[str, Tuple[str, ...]] = {
    "none": (),
    "spfir": KERNEL_KEYS,
    "epfir": KERNEL_KEYS,
    "des": ("alpha", "tau", "interp"),
    "kalman": ("model", "process", "measure", "tau"),
    "oneeuro": ("min_cutoff", "beta", "d_cutoff", "beta_position"),
    "adaptive": ("knots", "weights0", "weights1", "weights2", "weights3", "speed_lag",
                 "slow", "fast", "slow_ramp", "fast_ramp", "slow_binomial", "fast_binomial",
                 "ahead", "slow_ahead", "fast_ahead", "speed_lo", "speed_hi", "speed_window",
                 "form"),
}
FAMILIES = tuple(FAMILY_KEYS)
CHAIN_KEYS = ("predict", "trace", "trace_weights", "unit_tolerance", "max_jump", "max_gap_ms")
ALL_KEYS = tuple(sorted({k for ks in FAMILY_KEYS.values() for k in ks} | set(CHAIN_KEYS)))

# the device rule (default_device): a device "moves" when one of its valid
# orientations among the first MOVE_WINDOW records is more than MOVE_DEG
# from its first valid one (tracker noise is well below a degree)
MOVE_WINDOW = 512
MOVE_DEG = 5.0

_WORD = re.compile(r"^([A-Za-z][A-Za-z0-9_-]*)=(.*)$", re.S)


def canon(name: str) -> str:
    """'--trace-weights' / 'trace_weights' -> 'trace_weights'."""
    return name.lstrip("-").replace("-", "_")


def version_text(tool: str) -> str:
    return f"{tool} (qfilter) {__version__}"


def valid_keys_text(family: Optional[str]) -> str:
    fam = family if family in FAMILY_KEYS else None
    parts = []
    if fam is not None:
        keys = FAMILY_KEYS[fam]
        parts.append(f"keys of {fam}: {', '.join(keys) if keys else '(none)'}")
    parts.append("chain keys: " + ", ".join(CHAIN_KEYS))
    parts.append("families: " + ", ".join(FAMILIES))
    return "; ".join(parts)


def explain_setting_error(settings: str, offset: int) -> str:
    """The message for settings text the library refused at byte `offset`:
    the offending word, whether its key is unknown or its value bad, and the
    valid names."""
    words = settings.split()
    family = words[0] if words and "=" not in words[0] and words[0] in FAMILY_KEYS else "none"
    # the family in force at the offset: the last bare family word before it
    head = settings[:offset]
    for line in head.splitlines():
        if line.lstrip().startswith("#"):
            continue
        for w in line.split():
            if "=" not in w and w in FAMILY_KEYS:
                family = w
    tok = settings[offset:].split(None, 1)[0] if settings[offset:].strip() else ""
    key, eq, value = tok.partition("=")
    if not eq:
        if key in FAMILY_KEYS:
            what = f"family {key!r} must come first"
        else:
            what = f"unknown filter {key!r}"
        return f"{what}; {valid_keys_text(None)}"
    if key in CHAIN_KEYS or key in FAMILY_KEYS.get(family, ()):
        return f"bad value {value!r} for key {key!r} of filter {family}"
    return f"unknown key {key!r} for filter {family}; {valid_keys_text(family)}"


class OptionError(ValueError):
    """A command line that breaks the syntax; the message says which word."""


def normalize(argv: Sequence[str], value_options: Iterable[str],
              flag_options: Iterable[str] = (), settings_words: bool = True) -> List[str]:
    """argv with every option spelt ``--name VALUE`` (canonical name with
    ``-``): ``name=VALUE`` words and ``--name=VALUE`` are split, ``_`` in a
    name becomes ``-``. `value_options`: the tool's own options taking a value
    (canonical ``--name``); `flag_options` take none. With `settings_words`,
    any other ``name=VALUE`` word or ``--name VALUE`` whose name is a chain key
    becomes ``--set name=VALUE`` (qf-replay's generic form); other words are
    passed through (captures)."""
    value_options = {"--" + canon(o).replace("_", "-") for o in value_options}
    flag_options = {"--" + canon(o).replace("_", "-") for o in flag_options}
    out: List[str] = []
    i = 0
    argv = list(argv)
    while i < len(argv):
        a = argv[i]
        i += 1
        if a == "--":
            out += argv[i - 1:]
            break
        m = None
        if a.startswith("--") and len(a) > 2:
            name, eq, value = a[2:].partition("=")
            has_value = bool(eq)
        else:
            m = _WORD.match(a)
            if not m:
                out.append(a)
                continue
            name, value, has_value = m.group(1), m.group(2), True
        opt = "--" + canon(name).replace("_", "-")
        key = canon(name)
        if opt in flag_options:
            if has_value:
                raise OptionError(f"option {opt} takes no value ({a!r})")
            out.append(opt)
            continue
        if opt in value_options:
            if not has_value:
                if i >= len(argv):
                    raise OptionError(f"option {opt} needs a value")
                value = argv[i]
                i += 1
            out += [opt, value]
            continue
        if settings_words and (key in ALL_KEYS or m is not None):
            if not has_value:
                if i >= len(argv):
                    raise OptionError(f"option {opt} needs a value")
                value = argv[i]
                i += 1
            out += ["--set", f"{key}={value}"]
            continue
        names = ", ".join(sorted(value_options | flag_options))
        keys = f"; settings keys: {', '.join(ALL_KEYS)}" if settings_words else ""
        what = "setting" if m is not None else "option"
        raise OptionError(f"unknown {what} {a!r}; options: {names}{keys}")
    return out


def settings_pairs(pairs: Sequence[Tuple[str, str]]) -> List[Tuple[str, str]]:
    """(option, value) pairs of qf-replay form -> (chain key, value)."""
    out = []
    for opt, value in pairs:
        if opt == "--set":
            k, sep, v = value.partition("=")
            if not sep:
                raise OptionError(f"--set needs KEY=VALUE, not {value!r}")
            out.append((canon(k), v))
        else:
            out.append((canon(opt), value))
    return out


def default_device(q: np.ndarray) -> int:
    """The default device of a capture, q of shape (N, ndev, 4) (NaN at
    dropouts): the first device one of whose valid orientations among the
    first MOVE_WINDOW records is more than MOVE_DEG from its first valid one;
    0 when none moves. The same rule as qft_motion in port/common/tool_common.h."""
    q = np.asarray(q, dtype=np.float64)
    for d in range(q.shape[1]):
        if _moves(q[:, d]):
            return d
    return 0


def still_device(q: np.ndarray) -> int:
    """The first device that does not move by the rule of default_device (a
    rest capture's device); 0 when every device moves."""
    q = np.asarray(q, dtype=np.float64)
    for d in range(q.shape[1]):
        if not _moves(q[:, d]):
            return d
    return 0


def _moves(rows: np.ndarray) -> bool:
    rows = np.asarray(rows, dtype=np.float64)[:MOVE_WINDOW]
    n = np.linalg.norm(rows, axis=1)
    ok = np.all(np.isfinite(rows), axis=1) & (n > 1e-6)
    if not np.any(ok):
        return False
    u = rows[ok] / n[ok, None]
    return bool(np.any(np.abs(u @ u[0]) < np.cos(np.radians(MOVE_DEG) / 2.0)))


def parse_device(text: str, ndev: Optional[int] = None) -> int:
    try:
        d = int(text)
    except ValueError:
        raise OptionError(f"--device must be an integer 0..7, not {text!r}") from None
    if not 0 <= d < 8:
        raise OptionError(f"--device must be an integer 0..7, not {text!r}")
    if ndev is not None and d >= ndev:
        raise OptionError(f"--device {d}: the capture has {ndev} device(s)")
    return d
