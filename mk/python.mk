# SPDX-License-Identifier: MIT
# The Python layer: the venv with host_tools (binding, oracles, CLIs), its
# tests, the wheel, and the golden results of the float64 reference.

# ---- Python (binding, oracles) --------------------------------------------
$(VENV)/.stamp: host_tools/pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -q --upgrade pip
	$(VPY) -m pip install -q -e 'host_tools[test]'
	touch $@

venv: $(VENV)/.stamp

# Test-only array shim over the public API (tests/c/tool_batch.c) for the
# 10^6-point oracle tests; linked against the library objects, not installed.
$(BUILD)/libqf_batch.so: tests/c/tool_batch.c $(LIB_OBJ)
	$(CC) $(QF_CFLAGS) -fPIC -shared -o $@ $< $(LIB_OBJ) $(LDLIBS)

test-py: lib tools venv $(BUILD)/libqf_batch.so
	QFILTER_LIB=$(abspath $(BUILD)/libqfilter.so) QF_BUILD=$(abspath $(BUILD)) \
	  QF_BATCH_LIB=$(abspath $(BUILD)/libqf_batch.so) QF_NO_SKIP=1 $(VPY) -m pytest -q tests/py

# ---- the Python distribution (pyproject.toml + setup.py at the root): the
# wheel built, installed into a fresh venv outside the tree, tested there
.PHONY: test-wheel
test-wheel: tools
	tests/wheel_check.sh "$(PYTHON)" $(abspath $(BUILD))

# ---- golden results of the float64 reference, and the check against them --
# `make golden` rewrites captures/golden/*.csv from captures/*.pss and
# captures/golden/settings.txt; `make check` runs the C chain (binding, and
# build/qf-replay when built) against them; `make check-datasets` compares
# the C chain with the reference over every CSV in ../shared/datasets.
.PHONY: golden check check-datasets

# tests/golden_hostile/: a capture of broken timelines and out-of-range
# positions (docs/filters.md, Guard) through the same settings, kept apart
# from captures/ (its 1 MB budget).
HOSTILE_GOLDEN := --captures tests/golden_hostile --settings captures/golden/settings.txt

golden: venv
	$(VPY) -m qfilter.golden
	$(VPY) -m qfilter.golden $(HOSTILE_GOLDEN) --budget-kb 160

check: lib venv
	QFILTER_LIB=$(abspath $(BUILD)/libqfilter.so) $(VPY) -m qfilter.check
	QFILTER_LIB=$(abspath $(BUILD)/libqfilter.so) $(VPY) -m qfilter.check $(HOSTILE_GOLDEN)

check-datasets: lib venv
	QFILTER_LIB=$(abspath $(BUILD)/libqfilter.so) $(VPY) -m qfilter.check --datasets
