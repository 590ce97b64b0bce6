# SPDX-License-Identifier: MIT
# The library layer: src/*.c -> $(BUILD)/libqfilter.a and libqfilter.so (with
# its SONAME), `make install` / `make uninstall` with qfilter.pc. The sources
# are every src/*.c and the flags are flags.mk's, as for CMakeLists.txt.
# Objects record the headers they include (-MMD -MP): a header change
# rebuilds what includes it, and only that.

LIB_SRC  := $(sort $(wildcard src/*.c))
LIB_OBJ  := $(LIB_SRC:src/%.c=$(BUILD)/obj/%.o)
QF_DEPFLAGS := -MMD -MP

lib: $(BUILD)/libqfilter.a $(BUILD)/libqfilter.so

# Release and SONAME number from include/qfilter/version.h (read by CMake too):
# libqfilter.so.VERSION, SONAME libqfilter.so.QF_ABI_VERSION, two symlinks.
VERSION   := $(shell sed -n 's/^\#define QF_VERSION_STRING *"\(.*\)".*/\1/p' include/qfilter/version.h)
SOVERSION := $(shell sed -n 's/^\#define QF_ABI_VERSION *\([0-9]*\).*/\1/p' include/qfilter/version.h)
SONAME    := libqfilter.so.$(SOVERSION)

$(BUILD)/obj/%.o: src/%.c | $(BUILD)/obj
	$(CC) $(QF_CFLAGS) $(QF_DEPFLAGS) -fPIC -fstack-usage -c $< -o $@

$(BUILD)/libqfilter.a: $(LIB_OBJ)
	rm -f $@ && ar rcs $@ $^

$(BUILD)/libqfilter.so.$(VERSION): $(LIB_OBJ)
	$(CC) -shared -Wl,-soname,$(SONAME) -o $@ $^ $(LDLIBS)

$(BUILD)/libqfilter.so: $(BUILD)/libqfilter.so.$(VERSION)
	ln -sf libqfilter.so.$(VERSION) $(BUILD)/$(SONAME)
	ln -sf $(SONAME) $@

$(BUILD)/obj $(BUILD)/tests:
	mkdir -p $@

-include $(LIB_OBJ:.o=.d)


# The SLP vectoriser packs the scalar quaternion algebra of the 1€ step into
# shuffles: gcc 12 -O2 gives 415 instructions a step with it, 342 without
# (make bench); the other families gain from it, so this is per file.
# The same for the Lee-Shin FIR and the predictor, whose quaternion products
# and logs it packs likewise (gcc 12 -O2, make bench): spfir 425 -> 374
# instructions a step, spfir predict=2 trace=5 820 -> 742. Their 4-wide tap
# sums are loops, which the loop vectoriser still handles. The list
# (oneeuro spfir predict) is QF_NO_SLP_SOURCES of flags.mk, CMake's too.
$(QF_NO_SLP_SOURCES:%=$(BUILD)/obj/%.o): QF_CFLAGS += -fno-tree-slp-vectorize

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
