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
            libcmocka-dev pkg-config python3-venv

.PHONY: all lib test test-c test-asan test-clang test-py deps venv bench demo sizes \
        install uninstall clean lint coverage format help

all: lib

help:
	@echo "make demo      run the main job on the bundled default capture"
	@echo "make test      build and run every test (installs what is missing)"
	@echo "make bench     instruction counts (callgrind) and ns/sample per filter"
	@echo "make sizes     bytes per filter instance, deepest stack per step"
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
$(BUILD)/tests/%: tests/c/%.c tests/c/testutil.h $(BUILD)/libqfilter.a | $(BUILD)/tests
	$(CC) $(QF_CFLAGS) -Wno-unused-parameter $< -o $@ $(BUILD)/libqfilter.a -lcmocka $(LDLIBS)

test-c: $(TEST_BIN)
	@set -e; for t in $(TEST_BIN); do echo "== $$t"; $$t; done

$(ASAN_DIR)/obj/%.o: src/%.c $(wildcard include/qfilter/*.h src/*.h) | $(ASAN_DIR)/obj
	$(CC) $(WARN) $(ASAN_FLAGS) -fno-math-errno -Iinclude -Isrc -c $< -o $@

$(ASAN_DIR)/tests/%: tests/c/%.c tests/c/testutil.h $(ASAN_OBJ) | $(ASAN_DIR)/tests
	$(CC) $(WARN) $(ASAN_FLAGS) -Wno-unused-parameter -fno-math-errno -Iinclude -Isrc $< -o $@ $(ASAN_OBJ) -lcmocka $(LDLIBS)

test-asan: $(ASAN_BIN)
	@set -e; for t in $(ASAN_BIN); do echo "== $$t (ASan+UBSan)"; $$t; done

# The library must build warning-free with clang too (and gcc above).
test-clang:
	$(MAKE) --no-print-directory BUILD=$(BUILD)/clang CC=clang lib

# ---- Python (binding, oracles) --------------------------------------------
$(VENV)/.stamp: host_tools/pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -q --upgrade pip
	$(VPY) -m pip install -q -e 'host_tools[test]'
	touch $@

venv: $(VENV)/.stamp

test-py: lib venv
	QFILTER_LIB=$(abspath $(BUILD)/libqfilter.so) $(VPY) -m pytest -q tests/py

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
	$(MAKE) --no-print-directory test-py
	$(MAKE) --no-print-directory test-port
	@echo "all tests passed"

clean:
	rm -rf $(BUILD)

distclean: clean
	rm -rf $(VENV)
