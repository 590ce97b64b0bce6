# SPDX-License-Identifier: MIT
"""qfilter host tools: a thin ctypes binding to libqfilter plus capture I/O,
an independent float64 reference, filter design and evaluation.

Conventions follow the C library (include/qfilter/types.h): quaternions
scalar-first (w, x, y, z), Hamilton product, radians, timestamps in ns.
"""

__version__ = "0.1.0"  # the Makefile's VERSION and the distribution's
