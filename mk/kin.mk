# The kinematic core (issue 3): firmware/core/{linalg,kinematics,jacobian_decoupled,
# singularity,square_solve}.c build with armcore (mk/core.mk) and their suites live in
# tests/core. This file adds the armkin CLI and its script check, the fixed-point
# purity check of firmware/core on Cortex-M3, and the kinematics benchmark against
# Orocos KDL (host only, C++ for the KDL side).

DEPS_PKGS += liborocos-kdl-dev gcc-arm-none-eabi libnewlib-arm-none-eabi

# ---- armkin -------------------------------------------------------------------------
PROGS += armkin
PROG_SRCS_armkin := tools/armkin/armkin.c
PROG_LIBS_armkin := armcfg armcore
PROG_LDLIBS_armkin := -linih

TEST_LABELS += armkin-cli
TEST_CMD_armkin-cli := python3 tools/armkin/check_armkin.py $(BUILD)/bin/armkin

# ---- fixed-point purity: firmware/core for Cortex-M3 with no soft-float helper -------
NOFLOAT_CC := arm-none-eabi-gcc
NOFLOAT_NM := arm-none-eabi-nm
NOFLOAT_DIR := $(BUILD)/cortex-m3-check
NOFLOAT_SRCS := $(sort $(wildcard firmware/core/*.c firmware/core/*/*.c))
NOFLOAT_OBJS := $(patsubst %.c,$(NOFLOAT_DIR)/%.o,$(NOFLOAT_SRCS))

$(NOFLOAT_DIR)/%.o: %.c | deps $(GEN_STAMPS)
	@mkdir -p $(@D)
	$(NOFLOAT_CC) -mcpu=cortex-m3 -mthumb -DREAL_FIXED -O2 $(CSTD) $(WARN) $(CORE_WARN) -ffreestanding \
		$(INCLUDES) -MMD -MP -c $< -o $@
-include $(NOFLOAT_OBJS:.o=.d)

# Prints PASS/FAIL per object (a script check of make test): any undefined
# __aeabi_f*/__aeabi_d* (soft float), or libgcc's float helpers (__addsf3,
# __muldf3, __floatsisf, ... *sf*/*df*), or a libm function, fails.
.PHONY: check-core-nofloat
check-core-nofloat: $(NOFLOAT_OBJS)
	@bad=0; for o in $(NOFLOAT_OBJS); do \
	  u=$$($(NOFLOAT_NM) -u $$o | awk '{print $$NF}' | \
	      grep -E '^(__aeabi_[fd]|__aeabi_[lu]?[il]?2[fd]|__.*[sdt]f[23]$$|__.*[sd]f[sd]i$$|__float|__fix|__extend|__trunc|(sin|cos|tan|atan2?|sqrt|acos|asin|exp|log|pow|floor|ceil|fabs|fmod|hypot)f?$$)' ); \
	  if [ -n "$$u" ]; then echo "FAIL: core-nofloat $$o references $$(echo $$u | tr '\n' ' ')"; bad=1; \
	  else echo "PASS: core-nofloat $$o"; fi; \
	done; exit $$bad

TEST_LABELS += core-nofloat
TEST_CMD_core-nofloat := $(MAKE) --no-print-directory -s BUILD=$(BUILD) check-core-nofloat

# ---- benchmark vs Orocos KDL (make bench) --------------------------------------------
CROSS_EXCLUDE += bench-kin
BENCH_KIN_BIN := $(BUILD)/bench-kin/bench_kin
BENCH_KIN_OBJS := $(BUILD)/double/obj/tools/bench/bench_kin.o $(BUILD)/bench-kin/bench_kin_kdl.o

$(BUILD)/bench-kin/bench_kin_kdl.o: tools/bench/bench_kin_kdl.cpp tools/bench/bench_kin.h | deps
	@mkdir -p $(@D)
	g++ -std=c++14 -O2 -g -Wall -Wextra -Werror $$(pkg-config --cflags orocos-kdl 2>/dev/null) -Itools/bench -c $< -o $@

$(BENCH_KIN_BIN): $(BENCH_KIN_OBJS) $(BUILD)/double/lib/libarmcfg.a $(BUILD)/double/lib/libarmcore.a
	@mkdir -p $(@D)
	g++ -o $@ $^ $$(pkg-config --libs orocos-kdl 2>/dev/null || echo -lorocos-kdl) -linih -lm

BENCH_TARGETS += bench-kin
.PHONY: bench-kin
bench-kin: $(BENCH_KIN_BIN)
	@mkdir -p $(BUILD)/bench
	$(BENCH_KIN_BIN) config/robots/wam7.ini $(BUILD)/bench/kin.json
