# SPDX-License-Identifier: MIT
# port/: the wire codec (port/wire, pure), the POSIX links and tools
# (port/posix) and their tests. Included by the top-level Makefile.

WIRE_SRC      := $(sort $(wildcard port/wire/*.c))
WIRE_HDR      := $(wildcard port/wire/*.h)
WIRE_OBJ      := $(WIRE_SRC:port/wire/%.c=$(BUILD)/wire/%.o)
PORT_INC      := -Iport/wire

$(BUILD)/wire/%.o: port/wire/%.c
	@mkdir -p $(@D)
	$(CC) $(QF_CFLAGS) $(QF_DEPFLAGS) $(PORT_INC) -c $< -o $@

# test_wire links the codec as well as the library.
$(BUILD)/tests/test_wire: tests/c/test_wire.c tests/c/testutil.h $(WIRE_OBJ) $(BUILD)/libqfilter.a | $(BUILD)/tests
	$(CC) $(QF_CFLAGS) $(PORT_INC) -Wno-unused-parameter $< -o $@ $(WIRE_OBJ) $(BUILD)/libqfilter.a -lcmocka $(LDLIBS)

# ---- libFuzzer targets (clang) ---------------------------------------------------
# tests/fuzz/fuzz_<target>.c; seeds and any crash inputs found are kept in
# tests/fuzz/corpus/<target>/ (read-only for the runs; new units go to
# $(BUILD)/fuzz/corpus-<target>). `make test` runs FUZZ_RUNS executions
# each, `make fuzz` FUZZ_LONG_RUNS.
FUZZ_CC        ?= clang
FUZZ_RUNS      ?= 50000
FUZZ_LONG_RUNS ?= 2000000
FUZZ_SRC       := tests/fuzz/fuzz_frame.c tests/fuzz/fuzz_cobs_stream.c tests/fuzz/fuzz_can.c \
                  tests/fuzz/fuzz_usb.c tests/fuzz/fuzz_chain.c
FUZZ_BIN       := $(FUZZ_SRC:tests/fuzz/%.c=$(BUILD)/fuzz/%)
FUZZ_FLAGS     := -g -O1 -fsanitize=fuzzer,address,undefined,float-cast-overflow -fno-sanitize-recover=all

$(BUILD)/fuzz/fuzz_%: tests/fuzz/fuzz_%.c $(WIRE_SRC) $(WIRE_HDR)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(WARN) $(FUZZ_FLAGS) -Iinclude $(PORT_INC) $< $(WIRE_SRC) -o $@

# the chain target links the library's sources (built with the fuzz flags)
$(BUILD)/fuzz/fuzz_chain: tests/fuzz/fuzz_chain.c $(LIB_SRC) $(wildcard include/qfilter/*.h src/*.h)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(WARN) $(FUZZ_FLAGS) -fno-math-errno -Iinclude -Isrc $< $(LIB_SRC) -o $@ -lm

define fuzz_run
	@set -e; for b in $(FUZZ_BIN); do t=$${b##*/fuzz_}; \
	  mkdir -p $(BUILD)/fuzz/corpus-$$t tests/fuzz/corpus/$$t; \
	  echo "== fuzz $$t ($(1) runs)"; \
	  $$b -runs=$(1) -seed=1 -max_len=2048 -artifact_prefix=tests/fuzz/corpus/$$t/ \
	      $(BUILD)/fuzz/corpus-$$t tests/fuzz/corpus/$$t >$(BUILD)/fuzz/$$t.log 2>&1 \
	    || { tail -n 40 $(BUILD)/fuzz/$$t.log; exit 1; }; \
	  grep -E '^Done' $(BUILD)/fuzz/$$t.log; \
	done
endef

.PHONY: test-fuzz fuzz
test-fuzz: $(FUZZ_BIN)
	$(call fuzz_run,$(FUZZ_RUNS))

fuzz: $(FUZZ_BIN)
	$(call fuzz_run,$(FUZZ_LONG_RUNS))

# ---- everything under port/ that `make test` runs -------------------------------
.PHONY: test-port
test-port: test-fuzz

# ---- POSIX bridge and tracker simulator --------------------------------------------
POSIX_INC  := $(PORT_INC) -Iport/posix -Iport/common
POSIX_DEPS := $(BUILD)/posix/link.o $(BUILD)/posix/link_usb.o $(WIRE_OBJ) $(BUILD)/common/capture.o \
              $(BUILD)/common/pose_csv.o
# The usb: link needs libusb-1.0 (pkg-config). QF_USB=auto (default) uses it
# when pkg-config finds it, QF_USB=on requires it, QF_USB=off builds without
# it (usb: is then a usage error that says so). What was found is a feature
# stamp (config.mk), so installing or removing libusb-1.0-0-dev rebuilds the
# objects that use it, whatever target built them first.
QF_USB ?= auto
ifneq ($(QF_USB),off)
USB_CFLAGS := $(shell pkg-config --cflags libusb-1.0 2>/dev/null)
USB_LIBS   := $(shell pkg-config --libs libusb-1.0 2>/dev/null)
endif
ifeq ($(QF_USB)$(USB_LIBS),on)
$(error QF_USB=on, but pkg-config finds no libusb-1.0 (apt-get install libusb-1.0-0-dev))
endif
USB_DEF   := $(if $(USB_LIBS),-DQF_HAVE_LIBUSB)
USB_STAMP := $(call qf_feature,usb,$(if $(USB_LIBS),libusb-1.0 $(shell pkg-config --modversion \
               libusb-1.0 2>/dev/null) $(USB_CFLAGS) $(USB_LIBS),none))

$(BUILD)/posix/%.o: port/posix/%.c
	@mkdir -p $(@D)
	$(CC) $(QF_CFLAGS) $(QF_DEPFLAGS) $(POSIX_INC) -c $< -o $@

$(BUILD)/posix/link_usb.o: port/posix/link_usb.c $(USB_STAMP)
	@mkdir -p $(@D)
	$(CC) $(QF_CFLAGS) $(QF_DEPFLAGS) $(POSIX_INC) $(USB_DEF) $(USB_CFLAGS) -c $< -o $@

-include $(wildcard $(BUILD)/wire/*.d $(BUILD)/posix/*.d)

$(BUILD)/qf-bridge: $(BUILD)/posix/qf_bridge.o $(POSIX_DEPS) $(BUILD)/libqfilter.a
	$(CC) $^ -o $@ $(USB_LIBS) $(LDLIBS)

$(BUILD)/qf-tracker-sim: $(BUILD)/posix/qf_tracker_sim.o $(BUILD)/posix/ffs_gadget.o $(POSIX_DEPS) $(BUILD)/libqfilter.a
	$(CC) $^ -o $@ $(USB_LIBS) $(LDLIBS)

BRIDGE_TOOLS := $(BUILD)/qf-bridge $(BUILD)/qf-tracker-sim $(BUILD)/qf-bridge-bench
tools: $(BRIDGE_TOOLS)

$(BUILD)/qf-bridge-bench: $(BUILD)/posix/qf_bridge_bench.o $(POSIX_DEPS) $(BUILD)/libqfilter.a
	$(CC) $^ -o $@ -lutil $(USB_LIBS) $(LDLIBS)

# Latency, throughput and CPU cost at 16 devices x 1 kHz (figures, no assertions).
.PHONY: bench-bridge
bench-bridge: $(BUILD)/qf-bridge $(BUILD)/qf-bridge-bench
	$(BUILD)/qf-bridge-bench --transport pty --bridge $(BUILD)/qf-bridge -- --filter none predict=2 trace=3
	$(BUILD)/qf-bridge-bench --transport udp --bridge $(BUILD)/qf-bridge -- --filter none predict=2 trace=3

# ---- the bridge and simulator under ASan+UBSan, through the same pty tests -----------
# (the same rules in the sanitizer build directory, mk/checks.mk)
.PHONY: test-port-asan
test-port-asan: $(BUILD)/qf-replay venv
	$(ASAN_MAKE) $(ASAN_DIR)/qf-bridge $(ASAN_DIR)/qf-tracker-sim
	@echo "== qf-bridge, qf-tracker-sim under ASan+UBSan (tests/py/test_bridge.py)"
	QF_BUILD=$(abspath $(BUILD)) QF_BRIDGE_BUILD=$(abspath $(ASAN_DIR)) \
	  $(VPY) -m pytest -q tests/py/test_bridge.py

test-port: test-port-asan

# ---- lint of port/ (part of `make lint`) ------------------------------------------
PORT_LINT_FILES := $(wildcard port/wire/*.c port/wire/*.h port/posix/*.c port/posix/*.h)
.PHONY: lint-port
lint-port:
	clang-format --dry-run --Werror $(PORT_LINT_FILES)
	cppcheck --quiet --enable=warning,performance,portability --error-exitcode=1 --std=c99 \
	  --suppress=missingIncludeSystem --suppress=unusedFunction --suppress=unmatchedSuppression \
	  --suppress=checkersReport -Iinclude -Iport/wire -Iport/posix -Iport/common port/wire port/posix
	clang-tidy --quiet $(WIRE_SRC) -- $(WARN) -fno-math-errno -Iinclude -Iport/wire
lint: lint-port

# ---- SocketCAN and USB against real kernel drivers, in a QEMU guest ---------------
# tests/qemu/run.sh boots Debian's stock kernel (fetched with apt-get download,
# cached in $(BUILD)/qemu/) with a busybox initramfs: one boot for every CAN
# case (vcan), one for every USB case (dummy_hcd + FunctionFS). A guest that
# fails a case, panics or hangs fails the target. Boot times in
# $(BUILD)/qemu/*.time.
.PHONY: test-qemu test-qemu-can test-qemu-usb
test-qemu-can: $(BUILD)/qf-bridge $(BUILD)/qf-tracker-sim $(BUILD)/qf-replay $(BUILD)/qfc-dump
	sh tests/qemu/run.sh can $(BUILD)

test-qemu-usb: $(BUILD)/qf-bridge $(BUILD)/qf-tracker-sim $(BUILD)/qf-replay
	sh tests/qemu/run.sh usb $(BUILD)

# Negative control of the USB suite's first case, after the suite passed: a
# bridge built without libusb (QF_USB=off, its own build dir) must make the
# suite fail within 60 s with the line that says so, not hang.
NOUSB := $(BUILD)/nousb
.PHONY: test-qemu-usb-nousb
test-qemu-usb-nousb: test-qemu-usb
	@$(MAKE) --no-print-directory BUILD=$(NOUSB) QF_USB=off $(NOUSB)/qf-bridge $(NOUSB)/qf-tracker-sim \
	  $(NOUSB)/qf-replay >$(NOUSB).build.log 2>&1 || { tail -n 20 $(NOUSB).build.log; exit 1; }
	@t0=$$(date +%s); \
	if QF_QEMU_KERNEL_DIR=$(abspath $(BUILD))/qemu sh tests/qemu/run.sh usb $(NOUSB) >$(NOUSB).qemu.log 2>&1; then \
	  echo "test-qemu-usb-nousb: FAILED: the USB suite passed with a bridge built without libusb"; exit 1; fi; \
	t=$$(( $$(date +%s) - t0 )); \
	line=$$(grep -o -m 1 'CASE usb_support FAIL .*no USB support.*' $(NOUSB).qemu.log) || \
	  { echo "test-qemu-usb-nousb: FAILED: no line naming the missing USB support"; tail -n 20 $(NOUSB).qemu.log; exit 1; }; \
	[ $$t -lt 60 ] || { echo "test-qemu-usb-nousb: FAILED: took $$t s (limit 60)"; exit 1; }; \
	echo "test-qemu-usb-nousb: the suite failed as it must, in $$t s: $$line"
	@# the same build dir, libusb found again (as after apt-get install): the
	@# feature stamp changes and the bridge is rebuilt with USB, no clean needed
	@$(MAKE) --no-print-directory BUILD=$(NOUSB) $(NOUSB)/qf-bridge >>$(NOUSB).build.log 2>&1
	@ldd $(NOUSB)/qf-bridge | grep -q libusb-1.0 || \
	  { echo "test-qemu-usb-nousb: FAILED: the stamp did not rebuild qf-bridge with libusb"; exit 1; }
	@echo "test-qemu-usb-nousb: stamp $$(cat $(NOUSB)/config/usb): qf-bridge rebuilt with libusb"

test-qemu: test-qemu-can test-qemu-usb test-qemu-usb-nousb

test-port: test-qemu

# qf-devctl: host side of the control frames for a filtering device (issue 17)
$(BUILD)/qf-devctl: $(BUILD)/posix/qf_devctl.o $(POSIX_DEPS) $(BUILD)/libqfilter.a
	$(CC) $^ -o $@ $(USB_LIBS) $(LDLIBS)
tools: $(BUILD)/qf-devctl
