# SPDX-License-Identifier: MIT
# Cortex-M firmware: builds of the unchanged library sources for four cores,
# the profiling firmware, and its run in QEMU. Included by the top Makefile.
#   make firmware       build/fw/<target>/<opt>/profile.elf for every target and opt
#   make profile        run them in QEMU; table + build/profile/profile.json
#   make test-firmware  fail if a filter exceeds its bound or its output is not
#                       bit-identical to the host's; then the negative test of that
#                       check (test-firmware-negative)
#   make rebaseline     rewrite port/cortex-m/bounds.txt from a fresh run (+10 %)

FW_PORT    := port/cortex-m
FW_DIR     := $(BUILD)/fw
FW_GEN     := $(FW_DIR)/gen
FW_CC      := arm-none-eabi-gcc
FW_TARGETS := m0plus m3 m4f m7
FW_OPTS    := O2 Os

FW_CPU_m0plus := -mcpu=cortex-m0plus -mfloat-abi=soft
FW_CPU_m3     := -mcpu=cortex-m3 -mfloat-abi=soft
FW_CPU_m4f    := -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard
FW_CPU_m7     := -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard
FW_LD_m0plus  := microbit.ld
FW_LD_m3      := mps2-an385.ld
FW_LD_m4f     := mps2-an386.ld
FW_LD_m7      := mps2-an500.ld

# The project's warning flags (WARN) plus what embedded builds want. FP
# contraction is off explicitly (gcc's -std=c99 already implies it; this
# keeps it off with other compilers too), so no fused multiply-add can make
# the firmware differ from the host.
FW_CFLAGS = -mthumb $(FW_CPU_$(1)) -$(2) $(WARN) -fno-math-errno -ffp-contract=off \
            -ffunction-sections -fdata-sections -fstack-usage -fcallgraph-info=su \
            -Iinclude -Isrc -I$(FW_PORT) -I$(FW_GEN) -DQFP_TARGET='"$(1)"' -DQFP_OPT='"$(2)"'
FW_LDFLAGS = -mthumb $(FW_CPU_$(1)) -nostartfiles --specs=nano.specs --specs=rdimon.specs \
             -L$(FW_PORT) -T$(FW_LD_$(1)) -Wl,--gc-sections \
             -Wl,-Map=$(FW_DIR)/$(1)/$(2)/$(or $(3),profile).map

FW_HDRS     := $(wildcard include/qfilter/*.h include/qfilter/*.def src/*.h)
FW_PORT_SRC := startup.c counter.c filters.c profile.c profile_fx.c
FW_GEN_SRC  := input.c expected.c bounds.c
FW_ELFS     := $(foreach t,$(FW_TARGETS),$(foreach o,$(FW_OPTS),$(FW_DIR)/$(t)/$(o)/profile.elf))

.PHONY: firmware profile test-firmware test-firmware-negative rebaseline

# ---- generated data (target independent) -----------------------------------
# FW_CAPTURE=file.csv profiles a recorded capture instead of the synthetic
# sequence (which host_ref checks for coverage of every guard outcome).
FW_CAPTURE ?=
$(FW_GEN)/input.c: $(FW_PORT)/capture2c.py $(FW_CAPTURE) | $(VENV)/.stamp
	@mkdir -p $(@D)
	$(VPY) $(FW_PORT)/capture2c.py $(if $(FW_CAPTURE),--csv $(FW_CAPTURE)) -o $@

$(FW_GEN)/host_ref: $(FW_PORT)/host_ref.c $(FW_PORT)/filters.c $(FW_GEN)/input.c \
                    $(FW_PORT)/profile_data.h $(BUILD)/libqfilter.a
	$(CC) $(QF_CFLAGS) -I$(FW_PORT) $(FW_PORT)/host_ref.c $(FW_PORT)/filters.c \
	      $(FW_GEN)/input.c -o $@ $(BUILD)/libqfilter.a $(LDLIBS)

$(FW_GEN)/expected.c: $(FW_GEN)/host_ref
	$< $(if $(FW_CAPTURE),,--require-guard-coverage) > $@.tmp && mv $@.tmp $@

$(FW_GEN)/bounds.c: $(FW_PORT)/bounds.txt $(FW_PORT)/profile.py
	@mkdir -p $(@D)
	$(PYTHON) $(FW_PORT)/profile.py bounds2c $< -o $@

# ---- the negative test of the parity check ----------------------------------
# Deliberately wrong expectations from host_ref: `output` flips the lowest
# mantissa bit of q.x at step 200 of kalman_cv (a 1-ulp change, ~6e-8 rad, so
# a tolerance would let it through); `checksum` flips one bit of adaptive16's
# stream checksum and leaves its step tags right. Each is linked with every
# target's -O2 objects; the firmware must fail parity (exit 2) for exactly
# that row, at exactly that step (profile.py expect-fail).
FW_NEG_CASES          := output checksum
FW_NEG_ARGS_output    := --flip-output kalman_cv,200,2,0
FW_NEG_CHECK_output   := --row kalman_cv --first-mismatch 200
FW_NEG_ARGS_checksum  := --flip-checksum adaptive16,31
FW_NEG_CHECK_checksum := --row adaptive16 --first-mismatch -1
FW_NEG_ELFS := $(foreach t,$(FW_TARGETS),$(foreach c,$(FW_NEG_CASES),$(FW_DIR)/$(t)/O2/neg-$(c).elf))
# generated through pattern rules: keep them (no rebuild on every run)
.SECONDARY: $(FW_NEG_CASES:%=$(FW_GEN)/expected_neg_%.c) \
            $(foreach t,$(FW_TARGETS),$(FW_NEG_CASES:%=$(FW_DIR)/$(t)/O2/gen/expected_neg_%.o))

$(FW_GEN)/expected_neg_%.c: $(FW_GEN)/host_ref
	$< $(FW_NEG_ARGS_$*) > $@.tmp && mv $@.tmp $@

# ---- per target and optimisation level ---------------------------------------
define FW_RULES
$(FW_DIR)/$(1)/$(2)/obj/%.o: src/%.c $(FW_HDRS)
	@mkdir -p $$(@D)
	$(FW_CC) $(call FW_CFLAGS,$(1),$(2)) -c $$< -o $$@

$(FW_DIR)/$(1)/$(2)/port/%.o: $(FW_PORT)/%.c $(FW_HDRS) $(wildcard $(FW_PORT)/*.h)
	@mkdir -p $$(@D)
	$(FW_CC) $(call FW_CFLAGS,$(1),$(2)) -c $$< -o $$@

$(FW_DIR)/$(1)/$(2)/gen/%.o: $(FW_GEN)/%.c $(FW_PORT)/profile_data.h
	@mkdir -p $$(@D)
	$(FW_CC) $(call FW_CFLAGS,$(1),$(2)) -c $$< -o $$@

$(FW_DIR)/$(1)/$(2)/profile.elf: $(LIB_SRC:src/%.c=$(FW_DIR)/$(1)/$(2)/obj/%.o) \
        $(FW_PORT_SRC:%.c=$(FW_DIR)/$(1)/$(2)/port/%.o) \
        $(FW_GEN_SRC:%.c=$(FW_DIR)/$(1)/$(2)/gen/%.o) \
        $(FW_PORT)/$(FW_LD_$(1)) $(FW_PORT)/sections.ld
	$(FW_CC) $(call FW_LDFLAGS,$(1),$(2)) -o $$@ $$(filter %.o,$$^) -lm

$(FW_DIR)/$(1)/$(2)/neg-%.elf: $(LIB_SRC:src/%.c=$(FW_DIR)/$(1)/$(2)/obj/%.o) \
        $(FW_PORT_SRC:%.c=$(FW_DIR)/$(1)/$(2)/port/%.o) \
        $(FW_DIR)/$(1)/$(2)/gen/input.o $(FW_DIR)/$(1)/$(2)/gen/bounds.o \
        $(FW_DIR)/$(1)/$(2)/gen/expected_neg_%.o \
        $(FW_PORT)/$(FW_LD_$(1)) $(FW_PORT)/sections.ld
	$(FW_CC) $(call FW_LDFLAGS,$(1),$(2),neg-$$*) -o $$@ $$(filter %.o,$$^) -lm
endef
$(foreach t,$(FW_TARGETS),$(foreach o,$(FW_OPTS),$(eval $(call FW_RULES,$(t),$(o)))))

firmware: $(FW_ELFS)

FW_PROFILE = $(PYTHON) $(FW_PORT)/profile.py run --build $(FW_DIR) \
             --targets "$(FW_TARGETS)" --opts "$(FW_OPTS)" --json $(BUILD)/profile/profile.json

profile: firmware
	$(FW_PROFILE)

test-firmware: firmware
	$(FW_PROFILE) --check
	$(MAKE) --no-print-directory test-firmware-negative

test-firmware-negative: $(FW_NEG_ELFS)
	$(foreach t,$(FW_TARGETS),$(foreach c,$(FW_NEG_CASES),$(PYTHON) $(FW_PORT)/profile.py \
	  expect-fail --target $(t) --elf $(FW_DIR)/$(t)/O2/neg-$(c).elf $(FW_NEG_CHECK_$(c)) &&)) \
	  echo "test-firmware-negative: a flipped output bit and a wrong checksum fail the run"

rebaseline: firmware
	$(FW_PROFILE) --rebaseline $(FW_PORT)/bounds.txt

# ---- the device firmware (port/cortex-m/device, issue 17) --------------------
# build/fw/<target>/<opt>/device.elf: the device loop (device.c) on a board
# (board_<board>.c), with the wire codec (port/wire) and the library built
# for the target. m4f: mps2-an386, float chain; m0plus: microbit, fixed point.
FW_DEV_DIR     := $(FW_PORT)/device
FW_DEV_TARGETS := m4f m0plus
FW_DEV_BOARD_m4f    := mps2
FW_DEV_DEFS_m4f     := -DQFD_BOARD_IDLE_WFI
FW_DEV_BOARD_m0plus := nrf51
# 16 KiB of RAM: one fixed-point chain (6.5 KiB) and no scratch chain (device.c)
FW_DEV_DEFS_m0plus  := -DQFD_FX -DQFD_NO_SCRATCH -DQFD_MAX_DEVICES=1 -DQFD_TX_RING=256u \
                       '-DQFD_DEFAULT_SETTINGS={"spfir kernel=1,4,6,4,1 predict=2 trace=5"}'
FW_DEV_SRC      = vectors.c device.c board_$(FW_DEV_BOARD_$(1)).c
FW_DEV_WIRE_SRC := wire.c cobs.c ctl.c
FW_DEV_ELFS := $(foreach t,$(FW_DEV_TARGETS),$(foreach o,$(FW_OPTS),$(FW_DIR)/$(t)/$(o)/device.elf))

define FW_DEV_RULES
$(FW_DIR)/$(1)/$(2)/dev/%.o: $(FW_DEV_DIR)/%.c $(FW_HDRS) $(wildcard $(FW_DEV_DIR)/*.h) $(wildcard port/wire/*.h)
	@mkdir -p $$(@D)
	$(FW_CC) $(call FW_CFLAGS,$(1),$(2)) $(FW_DEV_DEFS_$(1)) -Iport/wire -I$(FW_DEV_DIR) -c $$< -o $$@

$(FW_DIR)/$(1)/$(2)/wire/%.o: port/wire/%.c $(FW_HDRS) $(wildcard port/wire/*.h)
	@mkdir -p $$(@D)
	$(FW_CC) $(call FW_CFLAGS,$(1),$(2)) -Iport/wire -c $$< -o $$@

$(FW_DIR)/$(1)/$(2)/device.elf: $(LIB_SRC:src/%.c=$(FW_DIR)/$(1)/$(2)/obj/%.o) \
        $(FW_DIR)/$(1)/$(2)/port/counter.o \
        $(FW_DEV_WIRE_SRC:%.c=$(FW_DIR)/$(1)/$(2)/wire/%.o) \
        $(patsubst %.c,$(FW_DIR)/$(1)/$(2)/dev/%.o,$(call FW_DEV_SRC,$(1))) \
        $(FW_PORT)/$(FW_LD_$(1)) $(FW_PORT)/sections.ld
	$(FW_CC) $(call FW_LDFLAGS,$(1),$(2),device) -o $$@ $$(filter %.o,$$^) -lm
endef
$(foreach t,$(FW_DEV_TARGETS),$(foreach o,$(FW_OPTS),$(eval $(call FW_DEV_RULES,$(t),$(o)))))

.PHONY: firmware-device
firmware-device: $(FW_DEV_ELFS)
firmware: $(FW_DEV_ELFS)

# End to end: qf-tracker-sim -> QEMU UART -> device firmware -> host, compared
# with qf-replay byte for byte (tests/device/test_device.py; bounded waits).
.PHONY: test-device
test-device: $(FW_DEV_ELFS) $(BUILD)/qf-tracker-sim $(BUILD)/qf-replay $(BUILD)/qf-devctl lib venv
	QF_BUILD=$(abspath $(BUILD)) QFILTER_LIB=$(abspath $(BUILD)/libqfilter.so) \
	  timeout 600 $(VPY) -m pytest -q tests/device
