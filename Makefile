# SPDX-License-Identifier: MIT
# qfilter — top-level build. `make test` runs every test, `make demo` the main job.
# Library sources: src/*.c (all of them). C tests: tests/c/test_*.c, one cmocka
# binary each. Python tests: tests/py/test_*.py (pytest, in .venv).

CC      ?= cc
PREFIX  ?= /usr/local
BUILD   ?= build
PYTHON  ?= python3
VENV    := .venv
VPY     := $(VENV)/bin/python

# the library's flags, shared with CMakeLists.txt
include flags.mk
WARN    := $(QF_STD) $(QF_WARN_FLAGS)
CFLAGS  ?= -O2
QF_CFLAGS := $(WARN) $(CFLAGS) $(QF_RESULT_FLAGS) -Iinclude -Isrc
LDLIBS  := -lm

# An optional feature found at build time is a stamp: $(call qf_feature,NAME,WHAT)
# writes WHAT (e.g. "libusb-1.0 1.0.26 -I... -lusb-1.0" or "none") to
# $(BUILD)/config/NAME, only when it differs from what is there, and expands to
# that path. Objects that depend on the feature depend on the stamp, so the
# build's result does not depend on the order in which targets ran or on when
# a package was installed (port/port.mk: QF_USB).
qf_feature = $(shell mkdir -p $(BUILD)/config && f=$(BUILD)/config/$(1) && \
  { printf '%s\n' '$(strip $(2))' | cmp -s - $$f || printf '%s\n' '$(strip $(2))' >$$f; } && echo $$f)

LIB_SRC  := $(sort $(wildcard src/*.c))
LIB_OBJ  := $(LIB_SRC:src/%.c=$(BUILD)/obj/%.o)
TEST_SRC := $(sort $(wildcard tests/c/test_*.c))
TEST_BIN := $(TEST_SRC:tests/c/%.c=$(BUILD)/tests/%)
ASAN_DIR := $(BUILD)/asan
ASAN_FLAGS := -O1 -g -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer
ASAN_OBJ := $(LIB_SRC:src/%.c=$(ASAN_DIR)/obj/%.o)
ASAN_BIN := $(TEST_SRC:tests/c/%.c=$(ASAN_DIR)/tests/%)
TOOL_SRC := $(sort $(wildcard tests/c/tool_*.c))

# Debian packages the build and tests need; `make deps` installs missing ones.
DEB_PKGS := build-essential clang clang-format clang-tidy cppcheck gcovr valgrind \
            libcmocka-dev pkg-config cmake python3-venv libclang-rt-14-dev \
            gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm chromium \
            qemu-system-x86 busybox-static cpio kmod can-utils libusb-1.0-0-dev

.PHONY: all lib tools captures fuzz-capture test test-c test-asan test-clang test-py deps venv bench demo demo-all sizes \
        install uninstall clean lint coverage format help report

all: lib tools

help:
	@echo "make demo      which filter, and what does it buy? (simulated head tracker; demo-all: every row)"
	@echo "make report    design + sweeps + ranked tables/plots on every data condition (report/;"
	@echo "               REPORT_ARGS=--full for the thesis grids)"
	@echo "make tools     build/qf-replay and build/qfc-dump (host tools)"
	@echo "make captures  regenerate the bundled synthetic captures (qf-synth, seeded)"
	@echo "make fuzz-capture  fuzz the capture reader (FUZZ_ARGS=-max_total_time=60)"
	@echo "make test      build and run every test (installs what is missing)"
	@echo "make view      qf-view: play VIEW_CAPTURE as cubes in the browser (VIEW_ARGS=qf-replay options)"
	@echo "make view-export  PNG frames + GIF of qf-view in $(BUILD)/viewer/export (for reports)"
	@echo "make bench     instruction counts (callgrind) and ns/sample per filter"
	@echo "make sizes     bytes per filter instance, deepest stack per step"
	@echo "make firmware  Cortex-M0+/M3/M4F/M7 builds (build/fw/); make profile runs them in QEMU"
	@echo "make test-qemu CAN and USB bridge links in a QEMU guest (Debian kernel, vcan, dummy_hcd)"
	@echo "make lint      clang-format check, cppcheck, clang-tidy"
	@echo "make coverage  line coverage of src/ (gcovr)"
	@echo "make install   PREFIX=$(PREFIX): headers, libqfilter.a/.so, qfilter.pc"

lib: $(BUILD)/libqfilter.a $(BUILD)/libqfilter.so

# Release and SONAME number from include/qfilter/version.h (read by CMake too):
# libqfilter.so.VERSION, SONAME libqfilter.so.QF_ABI_VERSION, two symlinks.
VERSION   := $(shell sed -n 's/^\#define QF_VERSION_STRING *"\(.*\)".*/\1/p' include/qfilter/version.h)
SOVERSION := $(shell sed -n 's/^\#define QF_ABI_VERSION *\([0-9]*\).*/\1/p' include/qfilter/version.h)
SONAME    := libqfilter.so.$(SOVERSION)

$(BUILD)/obj/%.o: src/%.c $(wildcard include/qfilter/*.h src/*.h) | $(BUILD)/obj
	$(CC) $(QF_CFLAGS) -fPIC -fstack-usage -c $< -o $@

$(BUILD)/libqfilter.a: $(LIB_OBJ)
	rm -f $@ && ar rcs $@ $^

$(BUILD)/libqfilter.so.$(VERSION): $(LIB_OBJ)
	$(CC) -shared -Wl,-soname,$(SONAME) -o $@ $^ $(LDLIBS)

$(BUILD)/libqfilter.so: $(BUILD)/libqfilter.so.$(VERSION)
	ln -sf libqfilter.so.$(VERSION) $(BUILD)/$(SONAME)
	ln -sf $(SONAME) $@

$(BUILD)/obj $(BUILD)/tests $(ASAN_DIR)/obj $(ASAN_DIR)/tests:
	mkdir -p $@

# ---- C tests (cmocka) ----------------------------------------------------
$(BUILD)/tests/%: tests/c/%.c $(wildcard tests/c/*.h) $(BUILD)/libqfilter.a | $(BUILD)/tests
	$(CC) $(QF_CFLAGS) -Wno-unused-parameter $< -o $@ $(BUILD)/libqfilter.a -lcmocka $(LDLIBS)

test-c: $(TEST_BIN)
	@set -e; for t in $(TEST_BIN); do echo "== $$t"; $$t; done

$(ASAN_DIR)/obj/%.o: src/%.c $(wildcard include/qfilter/*.h src/*.h) | $(ASAN_DIR)/obj
	$(CC) $(WARN) $(ASAN_FLAGS) -fno-math-errno -Iinclude -Isrc -c $< -o $@

$(ASAN_DIR)/tests/%: tests/c/%.c $(wildcard tests/c/*.h) $(ASAN_OBJ) | $(ASAN_DIR)/tests
	$(CC) $(WARN) $(ASAN_FLAGS) -Wno-unused-parameter -fno-math-errno -Iinclude -Isrc $< -o $@ $(ASAN_OBJ) -lcmocka $(LDLIBS)

test-asan: $(ASAN_BIN)
	@set -e; for t in $(ASAN_BIN); do echo "== $$t (ASan+UBSan)"; $$t; done

# The library must build warning-free with clang too (and gcc above).
test-clang:
	$(MAKE) --no-print-directory BUILD=$(BUILD)/clang CC=clang lib tools test-c

# ---- host tools: capture reader, qf-replay, qfc-dump -----------------------
HOST_DIR   := host_tools/c
HOST_HDR   := $(HOST_DIR)/capture.h port/wire/can.h port/wire/wire.h
HOST_FLAGS := -I$(HOST_DIR) -Iport/wire
# the candump reader reassembles CAN frames with the wire codec (port/wire)
HOST_WIRE_SRC  := port/wire/can.c port/wire/wire.c port/wire/cobs.c port/wire/ctl.c
HOST_WIRE      := $(HOST_WIRE_SRC:port/wire/%.c=$(BUILD)/wire/%.o)
HOST_WIRE_ASAN := $(HOST_WIRE_SRC:port/wire/%.c=$(ASAN_DIR)/wire/%.o)
TOOLS      := $(BUILD)/qf-replay $(BUILD)/qfc-dump

tools: $(TOOLS)

$(BUILD)/host/capture.o: $(HOST_DIR)/capture.c $(HOST_HDR) include/qfilter/types.h
	@mkdir -p $(dir $@)
	$(CC) $(QF_CFLAGS) $(HOST_FLAGS) -c $< -o $@

$(BUILD)/host/pose_csv.o: $(HOST_DIR)/pose_csv.c $(HOST_DIR)/pose_csv.h include/qfilter/types.h
	@mkdir -p $(dir $@)
	$(CC) $(QF_CFLAGS) $(HOST_FLAGS) -c $< -o $@

$(BUILD)/qf-replay: $(HOST_DIR)/qf_replay.c $(BUILD)/host/capture.o $(BUILD)/host/pose_csv.o $(HOST_WIRE) $(BUILD)/libqfilter.a
	$(CC) $(QF_CFLAGS) $(HOST_FLAGS) $< $(BUILD)/host/capture.o $(BUILD)/host/pose_csv.o $(HOST_WIRE) -o $@ $(BUILD)/libqfilter.a $(LDLIBS)

$(BUILD)/qfc-dump: $(HOST_DIR)/qfc_dump.c $(BUILD)/host/capture.o $(HOST_WIRE)
	$(CC) $(QF_CFLAGS) $(HOST_FLAGS) $< $(BUILD)/host/capture.o $(HOST_WIRE) -o $@ $(LDLIBS)

# test_capture also links the reader (explicit rules override the patterns)
$(BUILD)/tests/test_capture: tests/c/test_capture.c tests/c/testutil.h $(BUILD)/host/capture.o $(HOST_WIRE) $(BUILD)/libqfilter.a | $(BUILD)/tests
	$(CC) $(QF_CFLAGS) $(HOST_FLAGS) -Wno-unused-parameter $< $(BUILD)/host/capture.o $(HOST_WIRE) -o $@ $(BUILD)/libqfilter.a -lcmocka $(LDLIBS)

$(ASAN_DIR)/host/capture.o: $(HOST_DIR)/capture.c $(HOST_HDR) include/qfilter/types.h
	@mkdir -p $(dir $@)
	$(CC) $(WARN) $(ASAN_FLAGS) -fno-math-errno -Iinclude $(HOST_FLAGS) -c $< -o $@

$(ASAN_DIR)/tests/test_capture: tests/c/test_capture.c tests/c/testutil.h $(ASAN_DIR)/host/capture.o $(HOST_WIRE_ASAN) $(ASAN_OBJ) | $(ASAN_DIR)/tests
	$(CC) $(WARN) $(ASAN_FLAGS) -Wno-unused-parameter -fno-math-errno -Iinclude -Isrc $(HOST_FLAGS) $< $(ASAN_DIR)/host/capture.o $(HOST_WIRE_ASAN) -o $@ $(ASAN_OBJ) -lcmocka $(LDLIBS)

# libFuzzer on the reader (clang). New corpus units go to build/, crash
# inputs to tests/fuzz/corpus/capture/ (commit them: they become seeds).
FUZZ_DIR  := $(BUILD)/fuzz
FUZZ_ARGS ?= -max_total_time=60

$(FUZZ_DIR)/fuzz_capture: tests/fuzz/fuzz_capture.c $(HOST_DIR)/capture.c $(HOST_HDR) $(HOST_WIRE_SRC)
	@mkdir -p $(FUZZ_DIR)/corpus
	clang $(WARN) -g -O1 -fsanitize=fuzzer,address,undefined,float-cast-overflow -fno-sanitize-recover=all \
	  -fno-math-errno -Iinclude $(HOST_FLAGS) $< $(HOST_DIR)/capture.c $(HOST_WIRE_SRC) -o $@ -lm

fuzz-capture: $(FUZZ_DIR)/fuzz_capture
	$< $(FUZZ_DIR)/corpus tests/fuzz/corpus/capture -artifact_prefix=tests/fuzz/corpus/capture/ -max_len=20000 $(FUZZ_ARGS)

# ---- bundled captures and the demo ----------------------------------------
captures: venv
	$(VPY) -m qfilter.synth --preset default --out captures/synth_default
	$(VPY) -m qfilter.synth --preset short --out captures/synth_short

# make demo: a simulated head tracker (qf-synth --preset head, into $(BUILD)/demo/),
# every family swept and qf-tune run on it, a short table, a verdict and a picture;
# make demo-all: the same with every swept setting, then every golden setting on the
# bundled capture with its deviation from the golden file.
demo: deps-build
	$(MAKE) --no-print-directory lib tools venv
	QFILTER_LIB=$(abspath $(BUILD)/libqfilter.so) $(VPY) -m qfilter.demo --build $(BUILD)

demo-all: deps-build
	$(MAKE) --no-print-directory lib tools venv
	QFILTER_LIB=$(abspath $(BUILD)/libqfilter.so) $(VPY) -m qfilter.demo --build $(BUILD) --all
	$(VPY) -m qfilter.demo --build $(BUILD) captures/synth_default.pss

# ---- qf-view (host_tools/qfilter/viewer, docs/viewer.md) ------------------------
VIEW_CAPTURE ?= captures/synth_short.pss
VIEW_ARGS    ?= --device 1 --filter spfir --predict 2
VIEW_EXPORT  := $(BUILD)/viewer/export
.PHONY: view view-export

view: tools venv
	$(VENV)/bin/qf-view --build $(BUILD) $(VIEW_CAPTURE) $(VIEW_ARGS)

view-export: tools venv
	$(VENV)/bin/qf-view --build $(BUILD) --export $(VIEW_EXPORT) $(VIEW_CAPTURE) $(VIEW_ARGS)

# qf-design + qf-eval sweeps on the bundled captures and ../shared/datasets
# (docs/tuning.md); coarse grids, a few minutes on 2 cores; REPORT_ARGS=--full.
# The report also gets qf-view's still and animation (report/viewer/).
report: lib tools venv
	QFILTER_LIB=$(abspath $(BUILD)/libqfilter.so) $(VPY) -m qfilter.report --out report \
	  --bench $(BUILD)/bench/bench.json $(REPORT_ARGS)
	$(VENV)/bin/qf-view --build $(BUILD) --export report/viewer $(VIEW_CAPTURE) $(VIEW_ARGS)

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

# ---- port/: wire codec, bridge, tracker simulator, fuzz targets --------------
include port/port.mk

# ---- everything ------------------------------------------------------------
# `make deps` installs the missing ones of DEB_PKGS; `make demo` first installs
# the few the tools need (BUILD_PKGS), so what it builds is what `make test`
# builds later.
BUILD_PKGS := build-essential pkg-config python3-venv libusb-1.0-0-dev
define install_missing
	@missing=""; for p in $(1); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing:$$missing"; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing; \
	fi
endef
.PHONY: deps deps-build
deps:
	$(call install_missing,$(DEB_PKGS))

deps-build:
	$(call install_missing,$(BUILD_PKGS))

test: deps
	$(MAKE) --no-print-directory check-spdx check-registry
	$(MAKE) --no-print-directory lib
	$(MAKE) --no-print-directory test-install
	$(MAKE) --no-print-directory test-cmake test-firmware-guide
	$(MAKE) --no-print-directory test-clang
	$(MAKE) --no-print-directory test-c
	$(MAKE) --no-print-directory test-asan
	$(MAKE) --no-print-directory fuzz-capture FUZZ_ARGS="-runs=20000"
	$(MAKE) --no-print-directory test-py
	$(MAKE) --no-print-directory test-wheel
	sh tests/readme_example.sh $(BUILD)/readme
	$(MAKE) --no-print-directory test-firmware
	$(MAKE) --no-print-directory test-device
	$(MAKE) --no-print-directory test-port
	@cat $(BUILD)/qemu/can.time $(BUILD)/qemu/usb.time
	@echo "all tests passed"

include port/cortex-m/firmware.mk

clean:
	rm -rf $(BUILD)

distclean: clean
	rm -rf $(VENV)

.PHONY: test-install

# ---- benchmark, sizes ------------------------------------------------------
# The benchmark links the library as users do (static, -O2); see
# tests/bench/run_bench.sh for what is measured and how.
BENCH_DIR := $(BUILD)/bench
$(BENCH_DIR):
	mkdir -p $@

$(BENCH_DIR)/bench: tests/bench/bench.c $(BUILD)/libqfilter.a | $(BENCH_DIR)
	$(CC) $(WARN) -O2 -fno-math-errno -Iinclude $< -o $@ $(BUILD)/libqfilter.a $(LDLIBS)

bench: $(BENCH_DIR)/bench lib venv
	tests/bench/run_bench.sh $(BENCH_DIR)/bench $(BENCH_DIR)
	QFILTER_LIB=$(abspath $(BUILD)/libqfilter.so) $(VPY) tests/bench/py_batch.py $(BENCH_DIR)/bench.json

$(BENCH_DIR)/sizes: tests/bench/sizes.c $(BUILD)/libqfilter.a | $(BENCH_DIR)
	$(CC) $(WARN) -O2 -Iinclude $< -o $@ $(BUILD)/libqfilter.a $(LDLIBS)

# Frames from the -fstack-usage files of the library build; call edges from
# gcc's -fcallgraph-info (a separate gcc-only compile, so clang builds of the
# library are unaffected) to add up the deepest call chain below each step.
CI_DIR := $(BUILD)/callgraph
sizes: lib $(BENCH_DIR)/sizes
	@$(BENCH_DIR)/sizes
	@mkdir -p $(CI_DIR)
	@if $(CC) --version 2>/dev/null | grep -q 'Free Software Foundation'; then \
	  for f in $(LIB_SRC); do \
	    $(CC) $(QF_CFLAGS) -fPIC -fcallgraph-info=su -c $$f -o $(CI_DIR)/$$(basename $$f .c).o || exit 1; \
	  done; fi
	@$(PYTHON) tests/bench/stack_depth.py $(BUILD)/obj $(CI_DIR)

# ---- install ---------------------------------------------------------------
# qfilter.pc is generated at install time: it names the PREFIX of this install.
# The tools go to bin/ (qf-view and the demo run qf-replay from there).
INSTALL_TOOLS := qf-replay qfc-dump qf-bridge qf-tracker-sim
# consumers are compiled with the library's capacities (types.h defaults here)
# and its result flags
QF_CAPS   := $(foreach c,QF_MAX_TAPS QF_MAX_TRACE,-D$(c)=$(shell sed -n 's/^\#define $(c) *\([0-9]*\).*/\1/p' include/qfilter/types.h))
PC_CFLAGS := $(QF_RESULT_FLAGS) $(QF_CAPS)
install: lib tools
	install -d $(DESTDIR)$(PREFIX)/include/qfilter $(DESTDIR)$(PREFIX)/lib/pkgconfig \
	  $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/share/doc/qfilter
	install -m 644 include/qfilter/*.h include/qfilter/*.def $(DESTDIR)$(PREFIX)/include/qfilter/
	install -m 644 $(BUILD)/libqfilter.a $(DESTDIR)$(PREFIX)/lib/libqfilter.a
	install -m 755 $(BUILD)/libqfilter.so.$(VERSION) $(DESTDIR)$(PREFIX)/lib/libqfilter.so.$(VERSION)
	ln -sf libqfilter.so.$(VERSION) $(DESTDIR)$(PREFIX)/lib/$(SONAME)
	ln -sf $(SONAME) $(DESTDIR)$(PREFIX)/lib/libqfilter.so
	install -m 755 $(addprefix $(BUILD)/,$(INSTALL_TOOLS)) $(DESTDIR)$(PREFIX)/bin/
	install -m 644 LICENSE NOTICE $(DESTDIR)$(PREFIX)/share/doc/qfilter/
	sed -e 's|@PREFIX@|$(PREFIX)|g' -e 's|@VERSION@|$(VERSION)|g' -e 's|@LIBDIR@|$${exec_prefix}/lib|g' \
	  -e 's|@INCLUDEDIR@|$${prefix}/include|g' -e 's|@PC_CFLAGS@|$(PC_CFLAGS)|g' qfilter.pc.in \
	  > $(DESTDIR)$(PREFIX)/lib/pkgconfig/qfilter.pc
	@echo "installed in $(PREFIX); if programs cannot find $(SONAME) at run time, run ldconfig" \
	  "(system prefixes) or link them with -Wl,-rpath,$(PREFIX)/lib"

uninstall:
	rm -f $(addprefix $(DESTDIR)$(PREFIX)/include/qfilter/,$(notdir $(wildcard include/qfilter/*.h include/qfilter/*.def)))
	-rmdir $(DESTDIR)$(PREFIX)/include/qfilter 2>/dev/null
	rm -f $(DESTDIR)$(PREFIX)/lib/libqfilter.a $(DESTDIR)$(PREFIX)/lib/libqfilter.so \
	      $(DESTDIR)$(PREFIX)/lib/$(SONAME) $(DESTDIR)$(PREFIX)/lib/libqfilter.so.$(VERSION) \
	      $(DESTDIR)$(PREFIX)/lib/pkgconfig/qfilter.pc $(addprefix $(DESTDIR)$(PREFIX)/bin/,$(INSTALL_TOOLS)) \
	      $(DESTDIR)$(PREFIX)/share/doc/qfilter/LICENSE $(DESTDIR)$(PREFIX)/share/doc/qfilter/NOTICE
	-rmdir $(DESTDIR)$(PREFIX)/share/doc/qfilter 2>/dev/null

# install into a temporary prefix, build a program with pkg-config, run it, uninstall
test-install: lib
	tests/install_check.sh "$(MAKE)" "$(CC)"

# an application with other capacities than the library gets QF_ERR_ABI
.PHONY: test-abi
test-abi: lib
	sh tests/abi_check.sh "$(CC)" $(BUILD)/libqfilter.a $(BUILD)/abi

# CMake consumers (add_subdirectory, FetchContent, find_package) on the host,
# M4F and M0+ (QEMU), against the Makefile build's checksums; test-abi first
.PHONY: test-cmake
test-cmake: lib test-abi
	sh tests/cmake/run.sh $(BUILD)/cmake-test "$(CC)" $(BUILD)/libqfilter.a

# docs/firmware.md's own blocks: qf-tune header, M4F and M0+ firmware in QEMU
.PHONY: test-firmware-guide
test-firmware-guide: lib venv
	QFILTER_LIB=$(abspath $(BUILD)/libqfilter.so) sh tests/firmware_guide.sh $(BUILD)/fwguide \
	  $(VPY) $(BUILD)/libqfilter.so $(BUILD)/libqfilter.a

# a tracked source file without an SPDX line fails
.PHONY: check-spdx check-registry
check-spdx:
	sh tests/check_spdx.sh

# the registry (families.def, fx_families.def) against each family's files and includes
check-registry:
	sh tests/check_registry.sh

# ---- lint, coverage ----------------------------------------------------------
LINT_FILES := $(wildcard src/*.c src/*.h include/qfilter/*.h tests/c/*.c tests/c/*.h tests/bench/*.c \
                          host_tools/c/*.c host_tools/c/*.h tests/fuzz/*.c)
# cppcheck: missingIncludeSystem (it does not need libc headers to check our
# code), unusedFunction (public API used only by callers outside src/),
# unmatchedSuppression (the list is shared by all files), checkersReport
# (an informational message of newer versions).
CPPCHECK_SUPPRESS := --suppress=missingIncludeSystem --suppress=unusedFunction \
                     --suppress=unmatchedSuppression --suppress=checkersReport
lint:
	clang-format --dry-run --Werror $(LINT_FILES)
	cppcheck --quiet --enable=warning,performance,portability --error-exitcode=1 --std=c99 \
	  --inline-suppr $(CPPCHECK_SUPPRESS) -Iinclude -Isrc src
	cppcheck --quiet --enable=warning,performance,portability --error-exitcode=1 --std=c99 \
	  $(CPPCHECK_SUPPRESS) -Iinclude -Ihost_tools/c host_tools/c tests/fuzz
	clang-tidy --quiet $(LIB_SRC) -- $(WARN) -fno-math-errno -Iinclude -Isrc
	@echo "lint clean"

# line coverage of src/ by the C tests; below 90 % fails
COV_DIR := $(BUILD)/coverage
coverage:
	@find $(COV_DIR) -name '*.gcda' -delete 2>/dev/null || true
	$(MAKE) --no-print-directory BUILD=$(COV_DIR) CFLAGS="-O0 -g --coverage" test-c
	gcovr --root . --filter 'src/' --print-summary --fail-under-line 90 $(COV_DIR)/obj

# The SLP vectoriser packs the scalar quaternion algebra of the 1€ step into
# shuffles: gcc 12 -O2 gives 415 instructions a step with it, 342 without
# (make bench); the other families gain from it, so this is per file.
# The same for the Lee-Shin FIR and the predictor, whose quaternion products
# and logs it packs likewise (gcc 12 -O2, make bench): spfir 425 -> 374
# instructions a step, spfir predict=2 trace=5 820 -> 742. Their 4-wide tap
# sums are loops, which the loop vectoriser still handles. The list
# (oneeuro spfir predict) is QF_NO_SLP_SOURCES of flags.mk, CMake's too.
$(QF_NO_SLP_SOURCES:%=$(BUILD)/obj/%.o): QF_CFLAGS += -fno-tree-slp-vectorize
