# SPDX-License-Identifier: MIT
# The checks layer: the C tests (cmocka) and their sanitizer, clang and
# coverage variants, benchmarks and sizes, lint, the source rules (SPDX, the
# registry), and the consumers of an installed or vendored library.

TEST_SRC := $(sort $(wildcard tests/c/test_*.c))
TEST_BIN := $(TEST_SRC:tests/c/%.c=$(BUILD)/tests/%)
TOOL_SRC := $(sort $(wildcard tests/c/tool_*.c))

# ---- C tests (cmocka) ----------------------------------------------------
$(BUILD)/tests/%: tests/c/%.c $(BUILD)/libqfilter.a | $(BUILD)/tests
	$(CC) $(QF_CFLAGS) $(QF_DEPFLAGS) -Wno-unused-parameter $< -o $@ $(BUILD)/libqfilter.a -lcmocka $(LDLIBS)

-include $(wildcard $(BUILD)/tests/*.d)

test-c: $(TEST_BIN)
	@set -e; for t in $(TEST_BIN); do echo "== $$t"; $$t; done

# The sanitizer, clang and coverage variants are the same rules in a build
# directory of their own with other flags (coverage: below).
SAN_FLAGS := -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all \
             -fno-omit-frame-pointer
ASAN_DIR  := $(BUILD)/asan
ASAN_MAKE  = $(MAKE) --no-print-directory BUILD=$(ASAN_DIR) CC="$(CC) $(SAN_FLAGS)" CFLAGS="-O1 -g"

test-asan:
	@echo "== the C tests under ASan+UBSan ($(ASAN_DIR))"
	$(ASAN_MAKE) test-c

# The library must build warning-free with clang too (and gcc above).
test-clang:
	$(MAKE) --no-print-directory BUILD=$(BUILD)/clang CC=clang lib tools test-c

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

# install into a temporary prefix, build a program with pkg-config, run it, uninstall
.PHONY: test-install
test-install: lib
	tests/install_check.sh "$(MAKE)" "$(CC)"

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
                          host_tools/c/*.c port/common/*.c port/common/*.h tests/fuzz/*.c)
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
	  $(CPPCHECK_SUPPRESS) -Iinclude -Iport/common -Iport/wire host_tools/c port/common tests/fuzz
	clang-tidy --quiet $(LIB_SRC) -- $(WARN) -fno-math-errno -Iinclude -Isrc
	@echo "lint clean"

# line coverage of src/ by the C tests; below 90 % fails
COV_DIR := $(BUILD)/coverage
coverage:
	@find $(COV_DIR) -name '*.gcda' -delete 2>/dev/null || true
	$(MAKE) --no-print-directory BUILD=$(COV_DIR) CFLAGS="-O0 -g --coverage" test-c
	gcovr --root . --filter 'src/' --print-summary --fail-under-line 90 $(COV_DIR)/obj
