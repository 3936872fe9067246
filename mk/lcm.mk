# LCM messaging (issue 5): the armlcm types generated for C and Java, the
# bounded wire checker, firmware/hal/lcm_link, the tools (spy, record,
# armcmd, lcmlog2csv, plot_run.py) and their tests. Channels: docs/lcm.md.

DEPS_PKGS += liblcm-dev liblcm-bin liblcm-java openjdk-17-jdk-headless libglib2.0-dev libjchart2d-java \
	python3-matplotlib xvfb imagemagick xdotool iproute2

LINT_DIRS += lcmtypes

# ---- generation: build/gen/lcmtypes/armlcm_<type>.{c,h} + the wire schema ----
LCM_TYPES := $(sort $(wildcard lcmtypes/*.lcm))
LCM_GEN_DIR := $(BUILD)/gen/lcmtypes
LCM_GEN_C := $(patsubst lcmtypes/%.lcm,$(LCM_GEN_DIR)/armlcm_%.c,$(LCM_TYPES)) $(LCM_GEN_DIR)/armlcm_schema.c
LCM_STAMP := $(LCM_GEN_DIR)/.stamp

$(LCM_STAMP): $(LCM_TYPES) lcmtypes/armlcm_schema_gen.py lcmtypes/armlcm_wire.h | deps
	@rm -rf $(LCM_GEN_DIR) && mkdir -p $(LCM_GEN_DIR)
	lcm-gen -c --c-cpath $(LCM_GEN_DIR) --c-hpath $(LCM_GEN_DIR) --cinclude lcmtypes $(LCM_TYPES)
	python3 lcmtypes/armlcm_schema_gen.py $(LCM_GEN_DIR) $(LCM_TYPES)
	@cp lcmtypes/armlcm_wire.h $(LCM_GEN_DIR)/armlcm_wire.h
	@touch $@
$(LCM_GEN_C): $(LCM_STAMP) ;
GEN_STAMPS += $(LCM_STAMP)

# lcm-gen's C is not -Wpedantic clean (function pointer <-> void*, %p).
$(foreach v,$(VARIANTS),$(eval $(BUILD)/$(v)/obj/$(LCM_GEN_DIR)/%.o: DIRFLAGS = -Wno-pedantic -Wno-format -Wno-missing-prototypes -Wno-unused-parameter -Wno-shadow))

# libarmlcmtypes: generated encoders/decoders + armlcm_wire (checker, CSV, random).
LIBS += armlcmtypes armlcmlink
LIB_SRCS_armlcmtypes := $(LCM_GEN_C) lcmtypes/armlcm_wire.c
LIB_SRCS_armlcmlink := firmware/hal/lcm_link.c
LCM_LDLIBS := -llcm -lpthread

# ---- Java: build/java/armlcm.jar for lcm-spy ----
LCM_JAR := $(BUILD)/java/armlcm.jar
$(LCM_JAR): $(LCM_TYPES) | deps
	@rm -rf $(BUILD)/java/src $(BUILD)/java/classes && mkdir -p $(BUILD)/java/classes
	lcm-gen -j --jpath $(BUILD)/java/src $(LCM_TYPES)
	javac -nowarn -cp /usr/share/java/lcm.jar -d $(BUILD)/java/classes $$(find $(BUILD)/java/src -name '*.java')
	jar cf $@ -C $(BUILD)/java/classes .
all: $(LCM_JAR)

# SpyProbe: lcm-spy with its channel table written to a file (tools/spy --table; the live-session,
# replay and screenshot checks read lcm-spy's own Type and Undecodable cells from it).
SPY_PROBE_JAR := $(BUILD)/java/spyprobe.jar
$(SPY_PROBE_JAR): tools/spy_probe/SpyProbe.java | deps
	@rm -rf $(BUILD)/java/probe && mkdir -p $(BUILD)/java/probe
	javac -nowarn -cp /usr/share/java/lcm.jar -d $(BUILD)/java/probe $<
	jar cf $@ -C $(BUILD)/java/probe .
all: $(SPY_PROBE_JAR)

# ---- tools ----
PROGS += armcmd lcmlog2csv lcm_synth
PROG_SRCS_armcmd := tools/armcmd/armcmd.c
PROG_LIBS_armcmd := armlcmlink armlcmtypes armcfg armcore
PROG_LDLIBS_armcmd := $(LCM_LDLIBS)
PROG_SRCS_lcmlog2csv := tools/lcmlog2csv/lcmlog2csv.c tools/lcmlog2csv/lcmlog_read.c tools/lcmlog2csv/lcmlog_convert.c
PROG_LIBS_lcmlog2csv := armlcmtypes
PROG_LDLIBS_lcmlog2csv := $(LCM_LDLIBS)
# lcm_synth: a fake controller + simulator publishing through lcm_link (tests, plots, screenshot).
PROG_SRCS_lcm_synth := tests/lcm/lcm_synth.c
PROG_LIBS_lcm_synth := armlcmlink armlcmtypes
PROG_LDLIBS_lcm_synth := $(LCM_LDLIBS)

# ---- tests ----
# tests/lcm/test_*.c need no network (offline link, wire checker): plain TESTDIR.
TESTDIRS += lcm
TESTDIR_LIBS_lcm := armlcmlink armlcmtypes
TESTDIR_LDLIBS_lcm := $(LCM_LDLIBS)
TESTDIR_EXTRA_SRCS_lcm := tools/lcmlog2csv/lcmlog_read.c tools/lcmlog2csv/lcmlog_convert.c

# tests/lcm/net/test_*.c talk udpm: built here, run inside tools/netns-run.
LCM_NET_TESTS := $(basename $(notdir $(wildcard tests/lcm/net/test_*.c)))
define lcm_net_test
$(BUILD)/$(2)/tests/lcm/net/$(1): $(BUILD)/$(2)/obj/tests/lcm/net/$(1).o \
		$(BUILD)/$(2)/lib/libarmlcmlink.a $(BUILD)/$(2)/lib/libarmlcmtypes.a
	@mkdir -p $$(@D)
	$$(CC) $$(VARIANT_LDFLAGS_$(2)) -o $$@ $$^ $(LCM_LDLIBS) -lcmocka -lm
ALL_OBJS += $(BUILD)/$(2)/obj/tests/lcm/net/$(1).o
TEST_BUILD_EXTRA += $(BUILD)/$(2)/tests/lcm/net/$(1)
TEST_LABELS += lcm-net/$(2)/$(1)
TEST_CMD_lcm-net/$(2)/$(1) := ASAN_OPTIONS=halt_on_error=1:detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 tools/netns-run $(BUILD)/$(2)/tests/lcm/net/$(1)
endef
$(foreach t,$(LCM_NET_TESTS),$(foreach v,double asan,$(eval $(call lcm_net_test,$(t),$(v)))))

# Script checks (in a netns): lcm-logger records a run, lcmlog2csv reproduces
# it, plot_run.py draws it; the tools' command lines work.
TEST_BUILD_EXTRA += $(LCM_JAR)
TEST_LABELS += lcm-logger-roundtrip lcm-tools
# armcmd's command line (--dry-run only: no network): strict values, repeated/unknown options, --help.
TEST_LABELS += armcmd-cli
TEST_CMD_armcmd-cli := python3 tools/armcmd/check_armcmd.py $(BUILD)/bin/armcmd
TEST_CMD_lcm-logger-roundtrip := BUILD=$(BUILD) tools/netns-run tests/lcm/logger_roundtrip.sh
TEST_CMD_lcm-tools := BUILD=$(BUILD) tools/netns-run tests/lcm/tools_check.sh

# Watching and replaying a run (issue 20): the live session headless (a goal from armcmd accepted and
# completed on ARM_TRAJ_STATUS, lcm-spy's table all decoded, its screenshot), tools/replay on a demo
# run and on a tools/record log (0 undecodable in lcm-spy's table).
TEST_BUILD_EXTRA += $(SPY_PROBE_JAR)
TEST_LABELS += hil-watch hil-replay hil-jobs hil-help
TEST_CMD_hil-help := BUILD=$(BUILD) tests/hil/help_check.sh
TEST_CMD_hil-jobs := BUILD=$(BUILD) tests/hil/jobs_check.py
TEST_CMD_hil-watch := BUILD=$(BUILD) tests/hil/watch_check.py
TEST_CMD_hil-replay := BUILD=$(BUILD) tests/hil/replay_check.sh

# ---- make watch SCENARIO=FILE[:VARIANT] [WATCH_ARGS="--speed 0.5 ..."]: a live session (docs/hil.md) ----
.PHONY: watch
watch: $(LCM_JAR) $(SPY_PROBE_JAR) $(HIL_BINS) $(BUILD)/bin/armcmd | deps
	@test -n "$(SCENARIO)" || { echo "usage: make watch SCENARIO=config/scenarios/NAME.ini[:VARIANT] [WATCH_ARGS=...]" >&2; exit 2; }
	BUILD=$(BUILD) tools/hil --watch $(SCENARIO) --out $(BUILD)/watch/$(basename $(notdir $(firstword $(subst :, ,$(SCENARIO))))) $(WATCH_ARGS)

# ---- opt-in: docs/img/lcm-spy.png from a real HIL run ----
# wam7_square_singular_approach (the hierarchy near the fixed-joint scheme's own singularity) in a --watch session at a
# quarter speed, lcm-spy under Xvfb, ARM_STATUS's detail window opened with xdotool; the screenshot
# is taken by the session mid-motion (goal 1 running with progress >= 0.4 on ARM_TRAJ_STATUS), and
# the run's lcm-spy table checked (0 undecodable, the detail window opened, the session's exit 0).
SPY_SHOT_DIR := $(BUILD)/spy-shot
.PHONY: spy-screenshot
spy-screenshot: $(LCM_JAR) $(SPY_PROBE_JAR) $(HIL_BINS) | deps
	rm -rf $(SPY_SHOT_DIR)
	BUILD=$(BUILD) tools/hil --watch config/scenarios/wam7_square_singular_approach.ini:hierarchy --out $(SPY_SHOT_DIR) \
		--no-plots --headless --speed 0.25 --watch-early --watch-time 0.5 --spy-detail ARM_STATUS \
		--watch-cmd 'tools/hil --traj-wait 1 --until running --progress 0.4 --timeout 60 && \
		             import -window root $$HIL_RUN_DIR/spy-mid.png'
	python3 -c 'import json,sys; w=json.load(open("$(SPY_SHOT_DIR)/report.json"))["watch"]; \
		bad=w["spy_undecodable_channels"]; print("spy-screenshot: channels", sorted(w["spy_channels"]), \
		"undecodable", bad, "detail window", w["detail_window"], "session exit", w["session_exit"]); \
		sys.exit(1 if bad or "ARM_STATUS" not in w["spy_channels"] or not w["detail_window"] or w["session_exit"] else 0)'
	cp $(SPY_SHOT_DIR)/spy-mid.png docs/img/lcm-spy.png
	@echo "spy-screenshot: docs/img/lcm-spy.png from $(SPY_SHOT_DIR) (a HIL run)"

# ---- benchmark: the control thread's cost of the hand-over ----
PROGS += bench_lcm_link
PROG_SRCS_bench_lcm_link := tests/lcm/bench_lcm_link.c
PROG_LIBS_bench_lcm_link := armlcmlink armlcmtypes
PROG_LDLIBS_bench_lcm_link := $(LCM_LDLIBS)
BENCH_TARGETS += bench-lcm
.PHONY: bench-lcm
bench-lcm: $(BUILD)/bin/bench_lcm_link
	@mkdir -p $(BUILD)/bench
	$(BUILD)/bin/bench_lcm_link $(BUILD)/bench/lcm_link.json
