# qfilter — top-level build. `make test` runs every test, `make demo` the main job.
# Library sources: src/*.c (all of them). C tests: tests/c/test_*.c, one cmocka
# binary each. Python tests: tests/py/test_*.py (pytest, in .venv).

CC      ?= cc
PREFIX  ?= /usr/local
BUILD   ?= build
PYTHON  ?= python3
VENV    := .venv
VPY     := $(VENV)/bin/python

WARN    := -std=c99 -Wall -Wextra -Wpedantic -Werror -Wshadow -Wstrict-prototypes
CFLAGS  ?= -O2
QF_CFLAGS := $(WARN) $(CFLAGS) -fno-math-errno -Iinclude -Isrc
LDLIBS  := -lm

LIB_SRC  := $(sort $(wildcard src/*.c))
LIB_OBJ  := $(LIB_SRC:src/%.c=$(BUILD)/obj/%.o)
TEST_SRC := $(sort $(wildcard tests/c/test_*.c))
TEST_BIN := $(TEST_SRC:tests/c/%.c=$(BUILD)/tests/%)
ASAN_DIR := $(BUILD)/asan
ASAN_FLAGS := -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
ASAN_OBJ := $(LIB_SRC:src/%.c=$(ASAN_DIR)/obj/%.o)
ASAN_BIN := $(TEST_SRC:tests/c/%.c=$(ASAN_DIR)/tests/%)
TOOL_SRC := $(sort $(wildcard tests/c/tool_*.c))

# Debian packages the build and tests need; `make deps` installs missing ones.
DEB_PKGS := build-essential clang clang-format clang-tidy cppcheck gcovr valgrind \
            libcmocka-dev pkg-config python3-venv \
            gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm

.PHONY: all lib tools captures fuzz-capture test test-c test-asan test-clang test-py deps venv bench demo sizes \
        install uninstall clean lint coverage format help

all: lib tools

help:
	@echo "make demo      run the main job on the bundled default capture"
	@echo "make tools     build/qf-replay and build/qfc-dump (host tools)"
	@echo "make captures  regenerate the bundled synthetic captures (qf-synth, seeded)"
	@echo "make fuzz-capture  fuzz the capture reader (FUZZ_ARGS=-max_total_time=60)"
	@echo "make test      build and run every test (installs what is missing)"
	@echo "make bench     instruction counts (callgrind) and ns/sample per filter"
	@echo "make sizes     bytes per filter instance, deepest stack per step"
	@echo "make firmware  Cortex-M0+/M3/M4F/M7 builds (build/fw/); make profile runs them in QEMU"
	@echo "make lint      clang-format check, cppcheck, clang-tidy"
	@echo "make coverage  line coverage of src/ (gcovr)"
	@echo "make install   PREFIX=$(PREFIX): headers, libqfilter.a/.so, qfilter.pc"

lib: $(BUILD)/libqfilter.a $(BUILD)/libqfilter.so

$(BUILD)/obj/%.o: src/%.c $(wildcard include/qfilter/*.h src/*.h) | $(BUILD)/obj
	$(CC) $(QF_CFLAGS) -fPIC -fstack-usage -c $< -o $@

$(BUILD)/libqfilter.a: $(LIB_OBJ)
	rm -f $@ && ar rcs $@ $^

$(BUILD)/libqfilter.so: $(LIB_OBJ)
	$(CC) -shared -o $@ $^ $(LDLIBS)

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
	$(MAKE) --no-print-directory BUILD=$(BUILD)/clang CC=clang lib tools

# ---- host tools: capture reader, qf-replay, qfc-dump -----------------------
HOST_DIR   := host_tools/c
HOST_HDR   := $(HOST_DIR)/capture.h
HOST_FLAGS := -I$(HOST_DIR)
TOOLS      := $(BUILD)/qf-replay $(BUILD)/qfc-dump

tools: $(TOOLS)

$(BUILD)/host/capture.o: $(HOST_DIR)/capture.c $(HOST_HDR) include/qfilter/types.h
	@mkdir -p $(dir $@)
	$(CC) $(QF_CFLAGS) $(HOST_FLAGS) -c $< -o $@

$(BUILD)/host/pose_csv.o: $(HOST_DIR)/pose_csv.c $(HOST_DIR)/pose_csv.h include/qfilter/types.h
	@mkdir -p $(dir $@)
	$(CC) $(QF_CFLAGS) $(HOST_FLAGS) -c $< -o $@

$(BUILD)/qf-replay: $(HOST_DIR)/qf_replay.c $(BUILD)/host/capture.o $(BUILD)/host/pose_csv.o $(BUILD)/libqfilter.a
	$(CC) $(QF_CFLAGS) $(HOST_FLAGS) $< $(BUILD)/host/capture.o $(BUILD)/host/pose_csv.o -o $@ $(BUILD)/libqfilter.a $(LDLIBS)

$(BUILD)/qfc-dump: $(HOST_DIR)/qfc_dump.c $(BUILD)/host/capture.o
	$(CC) $(QF_CFLAGS) $(HOST_FLAGS) $< $(BUILD)/host/capture.o -o $@ $(LDLIBS)

# test_capture also links the reader (explicit rules override the patterns)
$(BUILD)/tests/test_capture: tests/c/test_capture.c tests/c/testutil.h $(BUILD)/host/capture.o $(BUILD)/libqfilter.a | $(BUILD)/tests
	$(CC) $(QF_CFLAGS) $(HOST_FLAGS) -Wno-unused-parameter $< $(BUILD)/host/capture.o -o $@ $(BUILD)/libqfilter.a -lcmocka $(LDLIBS)

$(ASAN_DIR)/host/capture.o: $(HOST_DIR)/capture.c $(HOST_HDR) include/qfilter/types.h
	@mkdir -p $(dir $@)
	$(CC) $(WARN) $(ASAN_FLAGS) -fno-math-errno -Iinclude $(HOST_FLAGS) -c $< -o $@

$(ASAN_DIR)/tests/test_capture: tests/c/test_capture.c tests/c/testutil.h $(ASAN_DIR)/host/capture.o $(ASAN_OBJ) | $(ASAN_DIR)/tests
	$(CC) $(WARN) $(ASAN_FLAGS) -Wno-unused-parameter -fno-math-errno -Iinclude -Isrc $(HOST_FLAGS) $< $(ASAN_DIR)/host/capture.o -o $@ $(ASAN_OBJ) -lcmocka $(LDLIBS)

# libFuzzer on the reader (clang). New corpus units go to build/, crash
# inputs to tests/fuzz/corpus/capture/ (commit them: they become seeds).
FUZZ_DIR  := $(BUILD)/fuzz
FUZZ_ARGS ?= -max_total_time=60

$(FUZZ_DIR)/fuzz_capture: tests/fuzz/fuzz_capture.c $(HOST_DIR)/capture.c $(HOST_HDR)
	@mkdir -p $(FUZZ_DIR)/corpus
	clang $(WARN) -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
	  -fno-math-errno -Iinclude $(HOST_FLAGS) $< $(HOST_DIR)/capture.c -o $@ -lm

fuzz-capture: $(FUZZ_DIR)/fuzz_capture
	$< $(FUZZ_DIR)/corpus tests/fuzz/corpus/capture -artifact_prefix=tests/fuzz/corpus/capture/ -max_len=20000 $(FUZZ_ARGS)

# ---- bundled captures and the demo ----------------------------------------
captures: venv
	$(VPY) -m qfilter.synth --preset default --out captures/synth_default
	$(VPY) -m qfilter.synth --preset short --out captures/synth_short

demo: tools venv
	$(VPY) -m qfilter.demo --build $(BUILD) captures/synth_default.pss

# ---- Python (binding, oracles) --------------------------------------------
$(VENV)/.stamp: host_tools/pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -q --upgrade pip
	$(VPY) -m pip install -q -e 'host_tools[test]'
	touch $@

venv: $(VENV)/.stamp

test-py: lib tools venv
	QFILTER_LIB=$(abspath $(BUILD)/libqfilter.so) QF_BUILD=$(abspath $(BUILD)) \
	  $(VPY) -m pytest -q tests/py

# ---- port/: wire codec, bridge, tracker simulator, fuzz targets --------------
include port/port.mk

# ---- everything ------------------------------------------------------------
deps:
	@missing=""; for p in $(DEB_PKGS); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing:$$missing"; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing; \
	fi

test: deps
	$(MAKE) --no-print-directory lib
	$(MAKE) --no-print-directory test-clang
	$(MAKE) --no-print-directory test-c
	$(MAKE) --no-print-directory test-asan
	$(MAKE) --no-print-directory fuzz-capture FUZZ_ARGS="-runs=20000"
	$(MAKE) --no-print-directory test-py
	sh tests/readme_example.sh $(BUILD)/readme
	$(MAKE) --no-print-directory test-firmware
	$(MAKE) --no-print-directory test-port
	@echo "all tests passed"

include port/cortex-m/firmware.mk

clean:
	rm -rf $(BUILD)

distclean: clean
	rm -rf $(VENV)
