# SPDX-License-Identifier: MIT
# The tools layer: the host tools in C (qf-replay, qfc-dump, the capture
# reader and its fuzzer), the bundled captures, and what runs them for a
# person: make demo, view, report.

# ---- host tools: qf-replay, qfc-dump ---------------------------------------
# They and the bridge (port/posix) share port/common: the capture reader, the
# pose CSV and the command-line conventions, over the wire codec (port/wire).
# Layers: host_tools/c -> port/common -> port/wire, port/posix -> port/common.
HOST_DIR   := host_tools/c
COMMON_DIR := port/common
HOST_HDR   := $(COMMON_DIR)/capture.h port/wire/can.h port/wire/wire.h
HOST_FLAGS := -I$(COMMON_DIR) -Iport/wire
# the candump reader reassembles CAN frames with the wire codec (port/wire)
HOST_WIRE_SRC  := port/wire/can.c port/wire/wire.c port/wire/cobs.c port/wire/ctl.c
HOST_WIRE      := $(HOST_WIRE_SRC:port/wire/%.c=$(BUILD)/wire/%.o)
TOOLS      := $(BUILD)/qf-replay $(BUILD)/qfc-dump

tools: $(TOOLS)

$(BUILD)/common/%.o: $(COMMON_DIR)/%.c
	@mkdir -p $(dir $@)
	$(CC) $(QF_CFLAGS) $(QF_DEPFLAGS) $(HOST_FLAGS) -c $< -o $@

-include $(wildcard $(BUILD)/common/*.d)

$(BUILD)/qf-replay: $(HOST_DIR)/qf_replay.c $(BUILD)/common/capture.o $(BUILD)/common/pose_csv.o $(HOST_WIRE) $(BUILD)/libqfilter.a
	$(CC) $(QF_CFLAGS) $(HOST_FLAGS) $< $(BUILD)/common/capture.o $(BUILD)/common/pose_csv.o $(HOST_WIRE) -o $@ $(BUILD)/libqfilter.a $(LDLIBS)

$(BUILD)/qfc-dump: $(HOST_DIR)/qfc_dump.c $(BUILD)/common/capture.o $(HOST_WIRE)
	$(CC) $(QF_CFLAGS) $(HOST_FLAGS) $< $(BUILD)/common/capture.o $(HOST_WIRE) -o $@ $(LDLIBS)

# test_capture also links the reader (explicit rules override the patterns)
$(BUILD)/tests/test_capture: tests/c/test_capture.c tests/c/testutil.h $(BUILD)/common/capture.o $(HOST_WIRE) $(BUILD)/libqfilter.a | $(BUILD)/tests
	$(CC) $(QF_CFLAGS) $(HOST_FLAGS) -Wno-unused-parameter $< $(BUILD)/common/capture.o $(HOST_WIRE) -o $@ $(BUILD)/libqfilter.a -lcmocka $(LDLIBS)

# libFuzzer on the reader (clang). New corpus units go to build/, crash
# inputs to tests/fuzz/corpus/capture/ (commit them: they become seeds).
FUZZ_DIR  := $(BUILD)/fuzz
FUZZ_ARGS ?= -max_total_time=60

$(FUZZ_DIR)/fuzz_capture: tests/fuzz/fuzz_capture.c $(COMMON_DIR)/capture.c $(HOST_HDR) $(HOST_WIRE_SRC)
	@mkdir -p $(FUZZ_DIR)/corpus
	clang $(WARN) -g -O1 -fsanitize=fuzzer,address,undefined,float-cast-overflow -fno-sanitize-recover=all \
	  -fno-math-errno -Iinclude $(HOST_FLAGS) $< $(COMMON_DIR)/capture.c $(HOST_WIRE_SRC) -o $@ -lm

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
