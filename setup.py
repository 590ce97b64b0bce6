# SPDX-License-Identifier: MIT
"""The build step of the qfilter-tracking wheel (metadata: pyproject.toml).

The C library and qf-replay are compiled by the Makefile's own rules
(`make BUILD=<temp> <temp>/libqfilter.so <temp>/qf-replay`), so the wheel's
library has exactly the flags of build/libqfilter.so (-std=c99 -O2
-fno-math-errno and the per-file ones) and filters bit-identically to
build/qf-replay. Needs make and a C compiler ($CC, default cc); nothing from
the network besides setuptools.
"""
import os
import shutil
import subprocess
from pathlib import Path

from setuptools import Distribution, setup
from setuptools.command.build_py import build_py

try:  # setuptools >= 70.1 has its own
    from setuptools.command.bdist_wheel import bdist_wheel
except ImportError:  # pragma: no cover - older setuptools with the wheel package
    from wheel.bdist_wheel import bdist_wheel

ROOT = Path(__file__).resolve().parent


class build_py_with_c(build_py):
    """Python files as usual, then libqfilter.so and bin/qf-replay into the package."""

    def run(self):
        super().run()
        temp = Path(self.get_finalized_command("build").build_temp).resolve() / "c"
        make = os.environ.get("MAKE", "make")
        lib, replay = temp / "libqfilter.so", temp / "qf-replay"
        subprocess.run([make, "-C", str(ROOT), f"BUILD={temp}", str(lib), str(replay)],
                       check=True)
        pkg = Path(self.build_lib) / "qfilter"
        (pkg / "bin").mkdir(parents=True, exist_ok=True)
        shutil.copyfile(lib, pkg / "libqfilter.so")
        shutil.copyfile(replay, pkg / "bin" / "qf-replay")
        os.chmod(pkg / "bin" / "qf-replay", 0o755)

    def get_outputs(self, include_bytecode=1):
        pkg = Path(self.build_lib) / "qfilter"
        return super().get_outputs(include_bytecode) + [
            str(pkg / "libqfilter.so"), str(pkg / "bin" / "qf-replay")]


class BinaryDistribution(Distribution):
    """Holds machine code: installed to platlib, a platform wheel."""

    def has_ext_modules(self):
        return True


class bdist_wheel_c(bdist_wheel):
    """A platform wheel (it holds machine code) for any Python 3: the library
    is loaded with ctypes, not as an extension module."""

    def finalize_options(self):
        super().finalize_options()
        self.root_is_pure = False

    def get_tag(self):
        return ("py3", "none", super().get_tag()[2])


setup(distclass=BinaryDistribution,
      cmdclass={"build_py": build_py_with_c, "bdist_wheel": bdist_wheel_c},
      options={"build": {"build_base": "build/pywheel"}})
