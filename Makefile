# SPDX-License-Identifier: MIT
# qfilter — top-level build. `make test` runs every test, `make demo` the main job.
# By layer: mk/lib.mk (the library, install), mk/tools.mk (host tools, demo,
# viewer, report), mk/python.mk (venv, Python tests, wheel, golden results),
# mk/checks.mk (C tests and their variants, bench, lint, coverage),
# port/port.mk (wire codec, bridge, QEMU links), port/cortex-m/firmware.mk.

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

include mk/lib.mk
include mk/checks.mk
include mk/tools.mk
include mk/python.mk
include port/port.mk
include port/cortex-m/firmware.mk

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

clean:
	rm -rf $(BUILD)

distclean: clean
	rm -rf $(VENV)
