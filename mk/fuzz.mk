# libFuzzer targets for every decoder that takes outside bytes.
#   make fuzz [FUZZ_SECONDS=600]   run each fuzzer for FUZZ_SECONDS, record executions in $(BUILD)/fuzz/*.stats
#   make test                      runs each briefly over its seed corpus (tests/fuzz/corpus/<name>/)
# An area adds:  FUZZERS += name; FUZZ_SRCS_name := <fuzz target + sources>; FUZZ_LDLIBS_name := -l...

DEPS_PKGS += clang libclang-rt-14-dev
FUZZ_CC := clang
FUZZ_CFLAGS := -std=c11 -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE -g -O1 -DREAL_DOUBLE -DFUZZING \
	-fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all $(INCLUDES)
FUZZ_SECONDS ?= 60
FUZZ_TEST_SECONDS ?= 4

FUZZERS += robot_config
FUZZ_SRCS_robot_config := tests/fuzz/fuzz_robot_config.c firmware/config/cfg_parse.c firmware/config/robot_config.c firmware/core/chain_model.c
FUZZ_LDLIBS_robot_config := -linih -lm

define fuzz_rules
$(BUILD)/fuzz/$(1): $(FUZZ_SRCS_$(1)) | deps $(GEN_STAMPS)
	@mkdir -p $$(@D)
	$$(FUZZ_CC) $$(FUZZ_CFLAGS) -o $$@ $$(filter %.c,$$^) $$(FUZZ_LDLIBS_$(1))
TEST_LABELS += fuzz/$(1)
TEST_CMD_fuzz/$(1) := tools/fuzz-run $(BUILD) $(1) $(FUZZ_TEST_SECONDS)
TEST_BUILD_EXTRA += $(BUILD)/fuzz/$(1)
endef
$(foreach f,$(FUZZERS),$(eval $(call fuzz_rules,$(f))))

.PHONY: fuzz
fuzz: $(foreach f,$(FUZZERS),$(BUILD)/fuzz/$(f))
	@for f in $(FUZZERS); do tools/fuzz-run $(BUILD) $$f $(FUZZ_SECONDS) || exit 1; done
