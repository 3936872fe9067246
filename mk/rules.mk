# Generic rules generated from the area files' variables. Included last.

.PHONY: all test test-build bench lint clean deps

# ---- packages ---------------------------------------------------------------
DEPS_STAMP := deps
deps:
	@tools/deps.sh $(sort $(DEPS_PKGS))

# ---- objects: build/<variant>/obj/<path>.o ---------------------------------
define variant_obj_rules
$(BUILD)/$(1)/obj/%.o: %.c | deps $(GEN_STAMPS)
	@mkdir -p $$(@D)
	$$(CC) $$(CSTD) $$(OPT) $$(WARN) $$(VARIANT_CFLAGS_$(1)) $$(INCLUDES) $$(DIRFLAGS) -MMD -MP -c $$< -o $$@
$(BUILD)/$(1)/obj/firmware/core/%.o: DIRFLAGS = $(CORE_WARN)
endef
$(foreach v,$(VARIANTS),$(eval $(call variant_obj_rules,$(v))))

objs_of = $(patsubst %.c,$(BUILD)/$(1)/obj/%.o,$(2))

# ---- libraries: build/<variant>/lib/lib<name>.a -----------------------------
define lib_rules
$(BUILD)/$(2)/lib/lib$(1).a: $(call objs_of,$(2),$(LIB_SRCS_$(1)))
	@mkdir -p $$(@D)
	@rm -f $$@
	$$(AR) rcs $$@ $$^
ALL_OBJS += $(call objs_of,$(2),$(LIB_SRCS_$(1)))
endef
$(foreach l,$(LIBS),$(foreach v,$(or $(LIB_VARIANTS_$(l)),$(HOST_VARIANTS)),$(eval $(call lib_rules,$(l),$(v)))))

# A library's own library dependencies (LIB_DEPS_x: linked after every listed library but the base
# ones, LINK_BASE_LIBS, which they may use themselves) and system libraries (LIB_LDLIBS_x: added to
# every link that uses x), so a program lists only what it calls.
LINK_BASE_LIBS := armcfg armcore
lib_closure = $(filter-out $(LINK_BASE_LIBS),$(1)) $(sort $(foreach l,$(1),$(LIB_DEPS_$(l)))) $(filter $(LINK_BASE_LIBS),$(1))
libfiles = $(foreach l,$(call lib_closure,$(2)),$(BUILD)/$(1)/lib/lib$(l).a)
lib_ldlibs = $(sort $(foreach l,$(call lib_closure,$(1)),$(LIB_LDLIBS_$(l))))

# ---- programs: build/bin/<name> (double) and build/asan/bin/<name> ----------
define prog_rules
$(3): $(call objs_of,$(2),$(PROG_SRCS_$(1))) $(call libfiles,$(2),$(PROG_LIBS_$(1)))
	@mkdir -p $$(@D)
	$$(CC) $$(VARIANT_LDFLAGS_$(2)) -o $$@ $$^ $$(PROG_LDLIBS_$(1)) $$(call lib_ldlibs,$$(PROG_LIBS_$(1))) -lm
ALL_OBJS += $(call objs_of,$(2),$(PROG_SRCS_$(1)))
endef
$(foreach p,$(PROGS),$(eval $(call prog_rules,$(p),double,$(BUILD)/bin/$(p))))
$(foreach p,$(PROGS),$(eval $(call prog_rules,$(p),asan,$(BUILD)/asan/bin/$(p))))
PROG_BINS := $(foreach p,$(PROGS),$(BUILD)/bin/$(p))
ASAN_PROG_BINS := $(foreach p,$(PROGS),$(BUILD)/asan/bin/$(p))

# ---- unit tests: build/<variant>/tests/<dir>/test_x -------------------------
# TEST_EXTRA_SRCS_<dir>_<test>: sources linked into that one test, before the libraries (so a test build
# may replace a library's object, e.g. tests/core/strategy_table_probe.c the strategy table).
define test_rules
$(BUILD)/$(2)/tests/$(1)/$(3): $(call objs_of,$(2),tests/$(1)/$(3).c $(TEST_EXTRA_SRCS_$(1)_$(3)) $(TESTDIR_EXTRA_SRCS_$(1))) $(call libfiles,$(2),$(TESTDIR_LIBS_$(1)))
	@mkdir -p $$(@D)
	$$(CC) $$(VARIANT_LDFLAGS_$(2)) -o $$@ $$^ $$(TESTDIR_LDLIBS_$(1)) $$(call lib_ldlibs,$$(TESTDIR_LIBS_$(1))) -lcmocka -lm
TEST_BINS += $(BUILD)/$(2)/tests/$(1)/$(3)
ALL_OBJS += $(call objs_of,$(2),tests/$(1)/$(3).c $(TEST_EXTRA_SRCS_$(1)_$(3)) $(TESTDIR_EXTRA_SRCS_$(1)))
endef
TEST_BINS :=
$(foreach d,$(TESTDIRS),$(foreach v,$(or $(TESTDIR_VARIANTS_$(d)),$(HOST_VARIANTS)),$(foreach t,$(basename $(notdir $(wildcard tests/$(d)/test_*.c))),$(eval $(call test_rules,$(d),$(v),$(t))))))

-include $(ALL_OBJS:.o=.d)

# ---- top-level targets -----------------------------------------------------
all: $(PROG_BINS) $(foreach l,$(LIBS),$(call libfiles,double,$(l)))

test-build: all $(ASAN_PROG_BINS) $(TEST_BINS) $(TEST_BUILD_EXTRA)

# The test list: one "label<TAB>command" line per suite, run by tools/run-tests.
$(BUILD)/test-list.txt: FORCE | deps
	@mkdir -p $(@D)
	@: > $@
	@$(foreach t,$(TEST_BINS),printf '%s\t%s\n' '$(patsubst $(BUILD)/%,%,$(t))' 'ASAN_OPTIONS=halt_on_error=1:detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 $(t)' >> $@;)
	@$(foreach l,$(TEST_LABELS),printf '%s\t%s\n' '$(l)' '$(TEST_CMD_$(l))' >> $@;)

test: test-build $(BUILD)/test-list.txt
	@tools/run-tests $(BUILD)/test-list.txt

bench: $(BENCH_TARGETS)
	@tools/bench-merge $(BUILD)/bench

lint: | deps
	@LINT_INCLUDES="$(INCLUDES)" tools/lint.sh $(LINT_DIRS)

# make test runs the lint too (after the generated headers exist).
TEST_LABELS += lint
TEST_CMD_lint := LINT_INCLUDES="$(INCLUDES)" tools/lint.sh $(LINT_DIRS)

clean:
	rm -rf $(BUILD)

.PHONY: FORCE
FORCE:
