# libFuzzer targets for every decoder that takes outside bytes (issue 11).
#   make fuzz [FUZZ_SECONDS=600] [FUZZ_RUNS=10000000]
#                                  run each fuzzer for FUZZ_SECONDS (or FUZZ_RUNS executions,
#                                  whichever first), record them in $(BUILD)/fuzz/<name>.stats
#   make fuzz-<name> ...           the same for one fuzzer
#   make test                      runs each for FUZZ_TEST_SECONDS over its seed corpus (tests/fuzz/corpus/<name>/)
# An area adds:  FUZZERS += name; FUZZ_SRCS_name := <fuzz target + sources>; FUZZ_LDLIBS_name := -l...
#   and optionally FUZZ_NOCOV_name := <sources that are only scaffolding>: compiled without
#   coverage feedback (still under ASan/UBSan), so the fuzzer neither steers by nor pays for them.
# Results and the regression tests of every crash found: docs/fuzzing.md.

DEPS_PKGS += clang libclang-rt-14-dev
FUZZ_CC := clang
# Recursive on purpose: INCLUDES gets -Isim and -Ifirmware/app from area files read after this one.
FUZZ_CFLAGS = -std=c11 -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE -g -O1 -DREAL_DOUBLE -DFUZZING \
	-fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fsanitize-ignorelist=$(FUZZ_KNOWN_OPEN) $(INCLUDES)
# Known open bugs in other areas' code the runs must not stop at (each documented in the file).
FUZZ_KNOWN_OPEN := tests/fuzz/known_open.ignorelist
FUZZ_SECONDS ?= 60
FUZZ_RUNS ?= 0
FUZZ_TEST_SECONDS ?= 3

# mk/fuzz.mk is read before mk/lcm.mk, so GEN_STAMPS and LCM_GEN_C are still
# empty here: name lcm.mk's stamp and generated sources by their paths.
FUZZ_LCM_STAMP := $(BUILD)/gen/lcmtypes/.stamp
FUZZ_LCM_GEN_C := $(patsubst lcmtypes/%.lcm,$(BUILD)/gen/lcmtypes/armlcm_%.c,$(sort $(wildcard lcmtypes/*.lcm))) \
	$(BUILD)/gen/lcmtypes/armlcm_schema.c

# Sources several fuzzers need.
FUZZ_CFG := firmware/config/cfg_parse.c
FUZZ_ROBOT := $(FUZZ_CFG) firmware/config/robot_config.c firmware/core/chain_model.c
FUZZ_BUS := $(FUZZ_CFG) firmware/config/bus_config.c firmware/core/puck.c

FUZZERS += robot_config
FUZZ_SRCS_robot_config := tests/fuzz/fuzz_robot_config.c $(FUZZ_ROBOT)
FUZZ_LDLIBS_robot_config := -linih -lm

# Every LCM type through lcm_link_inject (the controller's receive path) and aw_decode.
FUZZERS += lcm_inbound
FUZZ_SRCS_lcm_inbound := tests/fuzz/fuzz_lcm_inbound.c firmware/hal/lcm_link.c lcmtypes/armlcm_wire.c $(FUZZ_LCM_GEN_C)
FUZZ_LDLIBS_lcm_inbound := -llcm -lpthread -lm

# The Puck protocol decoders and the emulated pucks + safety module on arbitrary frames.
FUZZERS += puck_frames
FUZZ_SRCS_puck_frames := tests/fuzz/fuzz_puck_frames.c sim/pucks.c sim/safety_module.c firmware/hal/can.c $(FUZZ_BUS)
FUZZ_LDLIBS_puck_frames := -linih -lm

# The controller's bus receive path (wam_bus) with injected frames among the emulated pucks' replies.
FUZZERS += wam_bus
FUZZ_SRCS_wam_bus := tests/fuzz/fuzz_wam_bus.c firmware/hal/wam_bus.c firmware/hal/can.c firmware/hal/can_loopback.c \
	firmware/core/bus_time.c sim/pucks.c sim/safety_module.c firmware/config/robot_config.c firmware/core/chain_model.c $(FUZZ_BUS)
FUZZ_LDLIBS_wam_bus := -linih -lm
# puck.c is fuzzed directly by puck_frames; here its transmission math would dominate the run time.
FUZZ_NOCOV_wam_bus := firmware/hal/can_loopback.c firmware/core/bus_time.c sim/pucks.c sim/safety_module.c firmware/core/puck.c

# The config loaders (path-only loaders are fed through a memfd, see fuzz_support.h).
# The core they validate with is scaffolding here (fuzzed through its own callers' tests).
FUZZ_CORE := $(sort $(wildcard firmware/core/*.c firmware/core/strategy/*.c))
FUZZ_CORE_NOCOV := $(filter-out firmware/core/chain_model.c firmware/core/puck.c,$(FUZZ_CORE))

FUZZERS += bus_config
FUZZ_SRCS_bus_config := tests/fuzz/fuzz_bus_config.c $(FUZZ_BUS)
FUZZ_LDLIBS_bus_config := -linih -lm

FUZZERS += controller_config
FUZZ_SRCS_controller_config := tests/fuzz/fuzz_controller_config.c firmware/config/controller_config.c \
	firmware/config/loop_config.c \
	firmware/config/robot_config.c $(FUZZ_CFG) $(FUZZ_CORE)
FUZZ_LDLIBS_controller_config := -linih -lm
FUZZ_NOCOV_controller_config := $(FUZZ_CORE_NOCOV)

FUZZERS += scenario_config
FUZZ_SRCS_scenario_config := tests/fuzz/fuzz_scenario_config.c firmware/config/scenario_config.c \
	firmware/config/robot_config.c $(FUZZ_CFG) $(FUZZ_CORE)
FUZZ_LDLIBS_scenario_config := -linih -lm
FUZZ_NOCOV_scenario_config := $(FUZZ_CORE_NOCOV)

FUZZERS += sim_configs
FUZZ_SRCS_sim_configs := tests/fuzz/fuzz_sim_configs.c sim/scene.c sim/sim_config.c $(FUZZ_CFG)
FUZZ_LDLIBS_sim_configs := -linih -lm

FUZZERS += body_config
FUZZ_SRCS_body_config := tests/fuzz/fuzz_body_config.c firmware/config/body_config.c $(FUZZ_CFG) $(FUZZ_CORE)
FUZZ_LDLIBS_body_config := -linih -lm
FUZZ_NOCOV_body_config := $(filter-out firmware/core/whole_body.c firmware/core/pelvis_opt.c,$(FUZZ_CORE_NOCOV))

define fuzz_rules
$(BUILD)/fuzz/$(1): $(FUZZ_SRCS_$(1)) $(FUZZ_LCM_STAMP) mk/fuzz.mk $(FUZZ_KNOWN_OPEN) | deps
	@mkdir -p $$(@D)
	@printf 'src:*%s\n' $(FUZZ_NOCOV_$(1)) /dev/null/none > $$@.nocov
	$$(FUZZ_CC) $$(FUZZ_CFLAGS) -fsanitize-coverage-ignorelist=$$@.nocov -MMD -MP -MF $$@.d -o $$@ \
		$$(filter %.c,$$^) $$(FUZZ_LDLIBS_$(1))
-include $(BUILD)/fuzz/$(1).d
TEST_LABELS += fuzz/$(1)
TEST_CMD_fuzz/$(1) := tools/fuzz-run $(BUILD) $(1) $(FUZZ_TEST_SECONDS)
TEST_BUILD_EXTRA += $(BUILD)/fuzz/$(1)
.PHONY: fuzz-$(1)
fuzz-$(1): $(BUILD)/fuzz/$(1)
	@nice -n 19 tools/fuzz-run $(BUILD) $(1) $$(FUZZ_SECONDS) $$(FUZZ_RUNS)
endef
$(foreach f,$(FUZZERS),$(eval $(call fuzz_rules,$(f))))

.PHONY: fuzz
fuzz: $(foreach f,$(FUZZERS),$(BUILD)/fuzz/$(f))
	@for f in $(FUZZERS); do nice -n 19 tools/fuzz-run $(BUILD) $$f $(FUZZ_SECONDS) $(FUZZ_RUNS) || exit 1; done

# Regression tests of the fuzzers' findings (CMocka, tests/fuzz/test_*.c).
TESTDIRS += fuzz
TESTDIR_VARIANTS_fuzz := double asan
TESTDIR_LIBS_fuzz := armpucks armhal armcfg armcore
TESTDIR_LDLIBS_fuzz := -linih
TESTDIR_EXTRA_SRCS_fuzz := tests/support/test_support.c

# Config validation (issue 11): the programs refuse broken config files naming file, line and key.
TEST_LABELS += config-errors
TEST_CMD_config-errors := BUILD=$(BUILD) tests/fuzz/check_config_errors.sh
