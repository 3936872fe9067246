# Robot targets: the project cross-compiled for a Linux robot computer
# (aarch64, armhf) and firmware/core on Cortex-M. See docs/targets.md.
#
#   make cross [TARGET=aarch64-linux-gnu]   libs, programs, unit tests -> $(BUILD)/<target>/
#   make cross-test                         those unit tests under qemu-user
#   make cortex-m                           firmware/core for cortex-m3 (fixed) and cortex-m4f
#                                           (float) + the test-vector images; sizes
#   make cortex-m-test                      the images under qemu-system-arm
#   make cortex-m-bench                     instructions of one control cycle (make bench)
#   make install [DESTDIR=] [PREFIX=] [TARGET=]   programs, configs, docs
# make test runs: cross/<target> (tools/cross/run-tests), cross/<target>/armctl
# (tools/cross/armctl-compare: the cross controller on lau_wai_line against the
# native one, in-process), cross/<target>/hil (tools/cross/hil-compare: the
# cross controller under qemu-user in the HIL over vcan against the native
# armsim) and cortex-m (tools/cross/cortex-m-check).
#
# Overrides: CROSS_COMPILE (tool prefix, default <target>-), CC (the cross
# compiler when given on the command line of `make cross`/`make cross-test`),
# CROSS_CC, SYSROOT (your own sysroot: used as is, never
# created), CROSS_SYSROOT_PKGS (+= Debian packages the sysroot needs).
#
# For other areas:
#   CROSS_EXCLUDE += name   a LIBS/PROGS/TESTDIRS entry that cannot be cross-built
#                           (host-only: KDL benchmark, Java, ...). A program that
#                           links an excluded library must be excluded too.
#   CROSS_NORUN += dir      a TESTDIRS entry that is cross-built but not run under
#                           qemu-user by cross-test (needs a VM, vcan, a netns ...).
#   CROSS_SYSROOT_PKGS += pkg   target-architecture Debian packages to unpack.
#   HOST_CC                 use it (not $(CC)) for build-time generators that run
#                           on the build machine: CC is the cross compiler inside
#                           the cross build.

DEPS_PKGS += gcc-aarch64-linux-gnu qemu-user-static gcc-arm-none-eabi libnewlib-arm-none-eabi \
	qemu-system-arm file binutils-aarch64-linux-gnu binutils-arm-none-eabi

HOST_CC := gcc
TARGET ?= aarch64-linux-gnu
CROSS_VARIANTS := double
CROSS_EXCLUDE ?=
CROSS_NORUN ?=

# Debian architecture and qemu-user binary per GNU triplet.
CROSS_DEB_ARCH_aarch64-linux-gnu := arm64
CROSS_DEB_ARCH_arm-linux-gnueabihf := armhf
CROSS_QEMU_aarch64-linux-gnu := qemu-aarch64-static
CROSS_QEMU_arm-linux-gnueabihf := qemu-arm-static
CROSS_FILE_aarch64-linux-gnu := ARM aarch64
CROSS_FILE_arm-linux-gnueabihf := ARM, EABI5

CROSS_SYSROOT_PKGS += libc6 libc6-dev linux-libc-dev libgcc-s1 libstdc++6 \
	liblcm1 liblcm-dev libglib2.0-0 libffi8 libmount1 libblkid1 libpcre2-8-0 libselinux1 zlib1g \
	libode8 libode-dev libccd2 libccd-dev libcmocka0 libcmocka-dev libinih1 libinih-dev

ifndef CROSS_INNER

CROSS_COMPILE ?= $(TARGET)-
# CC given on the command line of `make cross`/`make cross-test` is the user's
# cross compiler (make cross CC=...); otherwise the toolchain named by
# CROSS_COMPILE (so `make test CC=clang` still cross-builds with gcc).
ifeq ($(origin CC)$(if $(filter cross cross-test,$(MAKECMDGOALS)),+),command line+)
CROSS_CC ?= $(CC)
else
CROSS_CC ?= $(CROSS_COMPILE)gcc
endif
CROSS_AR ?= $(CROSS_COMPILE)ar
XBUILD := $(BUILD)/$(TARGET)
CROSS_DEB_ARCH := $(CROSS_DEB_ARCH_$(TARGET))
CROSS_QEMU := $(or $(CROSS_QEMU_$(TARGET)),qemu-$(firstword $(subst -, ,$(TARGET)))-static)
# The sysroot: the user's (SYSROOT=...) or one built here from Debian's packages.
ifeq ($(origin SYSROOT),undefined)
SYSROOT := $(BUILD)/sysroot-$(TARGET)
CROSS_MAKE_SYSROOT := 1
endif
CROSS_SYSROOT_ABS = $(abspath $(SYSROOT))

# Cross toolchain packages a fresh machine needs for this TARGET.
CROSS_TOOL_PKGS := $(if $(filter aarch64-linux-gnu,$(TARGET)),gcc-aarch64-linux-gnu binutils-aarch64-linux-gnu,$(if $(filter arm-linux-gnueabihf,$(TARGET)),gcc-arm-linux-gnueabihf binutils-arm-linux-gnueabihf)) qemu-user-static file

# What the cross build makes, from the area files' variables (evaluated in
# recipes, so every area file has been read).
cross_has_double = $(filter double,$(or $(1),$(HOST_VARIANTS)))
CROSS_LIBS = $(foreach l,$(filter-out $(CROSS_EXCLUDE),$(LIBS)),$(if $(call cross_has_double,$(LIB_VARIANTS_$(l))),$(l)))
CROSS_PROGS = $(filter-out $(CROSS_EXCLUDE),$(PROGS))
CROSS_TESTDIRS = $(foreach d,$(filter-out $(CROSS_EXCLUDE),$(TESTDIRS)),$(if $(call cross_has_double,$(TESTDIR_VARIANTS_$(d))),$(d)))
cross_tests_of = $(foreach t,$(basename $(notdir $(wildcard tests/$(1)/test_*.c))),$(XBUILD)/double/tests/$(1)/$(t))
CROSS_GOALS = $(foreach l,$(CROSS_LIBS),$(XBUILD)/double/lib/lib$(l).a) \
	$(foreach p,$(CROSS_PROGS),$(XBUILD)/bin/$(p)) \
	$(foreach d,$(CROSS_TESTDIRS),$(call cross_tests_of,$(d)))
CROSS_RUN_TESTS = $(foreach d,$(filter-out $(CROSS_NORUN),$(CROSS_TESTDIRS)),$(call cross_tests_of,$(d)))
# Only the double variant, for every library and test directory.
CROSS_VARIANT_ARGS = $(foreach l,$(LIBS),LIB_VARIANTS_$(l)=double) $(foreach d,$(TESTDIRS),TESTDIR_VARIANTS_$(d)=double)

.PHONY: cross cross-sysroot cross-test cross-for-test cortex-m cortex-m-test cortex-m-for-test cortex-m-bench install

cross-sysroot: | deps
ifdef CROSS_MAKE_SYSROOT
	@test -n "$(CROSS_DEB_ARCH)" || { echo "cross: unknown TARGET $(TARGET) (known: aarch64-linux-gnu arm-linux-gnueabihf); give SYSROOT=" >&2; exit 1; }
	@tools/deps.sh $(CROSS_TOOL_PKGS)
	@tools/cross/make-sysroot $(SYSROOT) $(CROSS_DEB_ARCH) $(sort $(CROSS_SYSROOT_PKGS))
else
	@test -d "$(SYSROOT)" || { echo "cross: SYSROOT=$(SYSROOT) is not a directory" >&2; exit 1; }
endif

# The build itself is this Makefile again with BUILD=$(XBUILD), the cross
# compiler (with --sysroot) as CC, and only the double variant.
cross: cross-sysroot
	@mkdir -p $(XBUILD)
	@rm -f $(XBUILD)/.cross-ok
	+@$(MAKE) --no-print-directory CROSS_INNER=1 BUILD=$(XBUILD) \
		CC="$(CROSS_CC) --sysroot=$(CROSS_SYSROOT_ABS)" AR="$(CROSS_AR)" \
		VARIANTS=double HOST_VARIANTS=double $(CROSS_VARIANT_ARGS) $(CROSS_GOALS)
	@printf '%s\n' $(CROSS_RUN_TESTS) >$(XBUILD)/cross-tests.txt
	@printf '%s\n' $(foreach p,$(CROSS_PROGS),$(XBUILD)/bin/$(p)) >$(XBUILD)/cross-progs.txt
	@printf 'target="%s"\nsysroot="%s"\nqemu="%s"\nfile="%s"\n' '$(TARGET)' '$(CROSS_SYSROOT_ABS)' '$(CROSS_QEMU)' '$(CROSS_FILE_$(TARGET))' >$(XBUILD)/cross.env
	@touch $(XBUILD)/.cross-ok
	@echo "cross: $(TARGET): $(words $(CROSS_LIBS)) libraries, $(words $(CROSS_PROGS)) programs, $(words $(foreach d,$(CROSS_TESTDIRS),$(call cross_tests_of,$(d)))) unit tests in $(XBUILD)/"

# qemu-user does not translate the CAN_RAW_FILTER socket option (ENOPROTOOPT):
# the SocketCAN backend then applies the same filters in user space
# (firmware/hal/can_socketcan.c; tests/hal/test_can_socketcan.c runs natively
# and under qemu-user with the cross unit tests).

cross-test: cross
	@tools/cross/run-tests $(XBUILD)

# make test: a failed cross build (or sysroot download) must not stop the
# host build; the cross check then FAILS with the reason.
cross-for-test: | deps
	+@$(MAKE) --no-print-directory cross || echo "cross: the $(TARGET) build FAILED (see above); make test's cross check will fail" >&2

TEST_BUILD_EXTRA += cross-for-test
TEST_LABELS += cross/$(TARGET)
TEST_CMD_cross/$(TARGET) := tools/cross/run-tests $(XBUILD)
# The cross-built controller on the paper's line, against the native one.
TEST_LABELS += cross/$(TARGET)/armctl
TEST_CMD_cross/$(TARGET)/armctl := tools/cross/armctl-compare $(BUILD) $(XBUILD) config/scenarios/lau_wai_line.ini
# The cross-built controller in the HIL: the whole lau_wai_line at 0.5 m/s
# closed loop, armctl under qemu-user inside the VM (vm-vcan) against the native
# armsim over vcan0, LCM recorded; the native bounds, and the figures of the
# native lockstep run exactly (about 45 s, one VM boot).
TEST_LABELS += cross/$(TARGET)/hil
TEST_CMD_cross/$(TARGET)/hil := tools/cross/hil-compare $(BUILD) $(XBUILD) config/scenarios/lau_wai_line.ini:fast_closed

# ---- Cortex-M: firmware/core on the MCU, checked by test vectors ------------
# cortex-m3: the fixed-point build (no FPU); cortex-m4f: the float build on
# the single-precision FPU. Each gets $(BUILD)/<cpu>/lib/libarmcore.a and
# three images: core-vectors.elf (the vector set from the host double build,
# checked on target, result = exit status), core-vectors-corrupt.elf (the same
# with one expected value wrong: must fail) and core-step.elf (one control
# step between two markers, for the instruction count of make bench).
CM_CC := arm-none-eabi-gcc
CM_AR := arm-none-eabi-ar
CM_SIZE := arm-none-eabi-size
CM_BUILDS := cortex-m3 cortex-m4f
CM_ARCH_cortex-m3 := -mcpu=cortex-m3 -mthumb -mfloat-abi=soft
CM_ARCH_cortex-m4f := -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard
CM_REAL_cortex-m3 := -DREAL_FIXED
CM_REAL_cortex-m4f := -DREAL_FLOAT
CM_SCALAR_cortex-m3 := fixed
CM_SCALAR_cortex-m4f := float
CM_BOARD_cortex-m3 := mps2-an385
CM_BOARD_cortex-m4f := mps2-an386
CM_OPT := -O2 -g -ffunction-sections -fdata-sections
CM_INCLUDES := -Ifirmware/core -Ifirmware/target/cortex-m -Itests/target
CM_LDFLAGS := --specs=rdimon.specs -Wl,--section-start=.vectors=0 -Wl,-u,startup_vectors -Wl,--gc-sections
CM_CORE_SRCS = $(LIB_SRCS_armcore)
CM_TARGET_SRCS := firmware/target/cortex-m/startup.c firmware/target/cortex-m/semihost.c
CM_ROBOT := config/robots/wam7.ini
GEN_VECTORS := $(BUILD)/double/tools/gen_vectors

$(GEN_VECTORS): $(BUILD)/double/obj/tools/cross/gen_vectors.o $(BUILD)/double/lib/libarmcfg.a $(BUILD)/double/lib/libarmcore.a
	@mkdir -p $(@D)
	$(HOST_CC) -o $@ $^ -linih -lm
-include $(BUILD)/double/obj/tools/cross/gen_vectors.d

define cm_rules
$(BUILD)/$(1)/obj/%.o: %.c | deps $(GEN_STAMPS)
	@mkdir -p $$(@D)
	$(CM_CC) $(CSTD) $(CM_OPT) $(WARN) $(CORE_WARN) $(CM_ARCH_$(1)) $(CM_REAL_$(1)) $(CM_INCLUDES) -MMD -MP -c $$< -o $$@
$(BUILD)/$(1)/gen/%.o: $(BUILD)/$(1)/gen/%.c
	$(CM_CC) $(CSTD) $(CM_OPT) $(WARN) $(CM_ARCH_$(1)) $(CM_REAL_$(1)) $(CM_INCLUDES) -MMD -MP -c $$< -o $$@
$(BUILD)/$(1)/gen/core_vectors.c: $(GEN_VECTORS) $(CM_ROBOT)
	@mkdir -p $$(@D)
	$(GEN_VECTORS) --scalar $(CM_SCALAR_$(1)) --robot $(CM_ROBOT) -o $$@
$(BUILD)/$(1)/gen/core_vectors_corrupt.c: $(GEN_VECTORS) $(CM_ROBOT)
	@mkdir -p $$(@D)
	$(GEN_VECTORS) --scalar $(CM_SCALAR_$(1)) --robot $(CM_ROBOT) --corrupt -o $$@
$(BUILD)/$(1)/lib/libarmcore.a: $$(patsubst %.c,$(BUILD)/$(1)/obj/%.o,$$(CM_CORE_SRCS))
	@mkdir -p $$(@D)
	@rm -f $$@
	$(CM_AR) rcs $$@ $$^
CM_$(1)_BASE = $$(patsubst %.c,$(BUILD)/$(1)/obj/%.o,$(CM_TARGET_SRCS))
$(BUILD)/$(1)/core-vectors.elf: $$(CM_$(1)_BASE) $(BUILD)/$(1)/obj/tests/target/cm_vectors_runner.o $(BUILD)/$(1)/gen/core_vectors.o $(BUILD)/$(1)/lib/libarmcore.a
	$(CM_CC) $(CM_ARCH_$(1)) $(CM_LDFLAGS) -o $$@ $$^ -lm
$(BUILD)/$(1)/core-vectors-corrupt.elf: $$(CM_$(1)_BASE) $(BUILD)/$(1)/obj/tests/target/cm_vectors_runner.o $(BUILD)/$(1)/gen/core_vectors_corrupt.o $(BUILD)/$(1)/lib/libarmcore.a
	$(CM_CC) $(CM_ARCH_$(1)) $(CM_LDFLAGS) -o $$@ $$^ -lm
$(BUILD)/$(1)/core-step.elf: $$(CM_$(1)_BASE) $(BUILD)/$(1)/obj/tests/target/cm_step_bench.o $(BUILD)/$(1)/gen/core_vectors.o $(BUILD)/$(1)/lib/libarmcore.a
	$(CM_CC) $(CM_ARCH_$(1)) $(CM_LDFLAGS) -o $$@ $$^ -lm
-include $$(patsubst %.c,$(BUILD)/$(1)/obj/%.d,$$(CM_CORE_SRCS) $(CM_TARGET_SRCS) tests/target/cm_vectors_runner.c tests/target/cm_step_bench.c)
CM_IMAGES += $(BUILD)/$(1)/core-vectors.elf $(BUILD)/$(1)/core-vectors-corrupt.elf $(BUILD)/$(1)/core-step.elf
endef
CM_IMAGES :=
$(foreach b,$(CM_BUILDS),$(eval $(call cm_rules,$(b))))

cortex-m: $(CM_IMAGES)
	@rm -f $(BUILD)/cortex-m.ok
	@tools/cross/cortex-m-size $(BUILD) $(CM_BUILDS)
	@touch $(BUILD)/cortex-m.ok

cortex-m-test: cortex-m
	@tools/cross/cortex-m-check $(BUILD)

# The generator links the host double libraries: built here, by this make,
# not concurrently by the sub-make.
cortex-m-for-test: $(GEN_VECTORS) | deps
	@rm -f $(BUILD)/cortex-m.ok
	+@$(MAKE) --no-print-directory cortex-m || echo "cortex-m: the Cortex-M build FAILED (see above); make test's cortex-m check will fail" >&2

cortex-m-bench: cortex-m
	@tools/cross/cortex-m-count $(BUILD) $(CM_BUILDS)

TEST_BUILD_EXTRA += cortex-m-for-test
TEST_LABELS += cortex-m
TEST_CMD_cortex-m := tools/cross/cortex-m-check $(BUILD)
BENCH_TARGETS += cortex-m-bench

# ---- deployment ---------------------------------------------------------------
# make install [DESTDIR=/staging] [PREFIX=/usr/local] [TARGET=aarch64-linux-gnu]
# Host programs ($(BUILD)/bin) or, with TARGET given, the cross-built ones
# ($(BUILD)/<target>/bin), every entry of PROGS not in CROSS_EXCLUDE for a
# target; configs, LCM type definitions and docs beside them:
#   $(PREFIX)/bin/<prog>
#   $(PREFIX)/share/$(INSTALL_NAME)/config/...      (config/ as in the tree)
#   $(PREFIX)/share/$(INSTALL_NAME)/lcmtypes/*.lcm
#   $(PREFIX)/share/doc/$(INSTALL_NAME)/*.md
# Copy the DESTDIR tree to the robot as is.
PREFIX ?= /usr/local
DESTDIR ?=
INSTALL_NAME ?= armctl
ifeq ($(origin TARGET),file)
INSTALL_BIN_DIR = $(BUILD)/bin
INSTALL_PROGS = $(PROGS)
INSTALL_DEP := all
else
INSTALL_BIN_DIR = $(XBUILD)/bin
INSTALL_PROGS = $(CROSS_PROGS)
INSTALL_DEP := cross
endif
install: $(INSTALL_DEP)
	@test -n "$(PREFIX)" || { echo "install: PREFIX is empty" >&2; exit 1; }
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/share/$(INSTALL_NAME) $(DESTDIR)$(PREFIX)/share/doc/$(INSTALL_NAME)
	$(if $(strip $(INSTALL_PROGS)),install -m 0755 $(foreach p,$(INSTALL_PROGS),$(INSTALL_BIN_DIR)/$(p)) $(DESTDIR)$(PREFIX)/bin/)
	cp -R config $(DESTDIR)$(PREFIX)/share/$(INSTALL_NAME)/
	$(if $(wildcard lcmtypes/*.lcm),install -d $(DESTDIR)$(PREFIX)/share/$(INSTALL_NAME)/lcmtypes && install -m 0644 $(wildcard lcmtypes/*.lcm) $(DESTDIR)$(PREFIX)/share/$(INSTALL_NAME)/lcmtypes/)
	$(if $(wildcard docs/*.md),install -m 0644 $(wildcard docs/*.md) $(DESTDIR)$(PREFIX)/share/doc/$(INSTALL_NAME)/)
	@echo "install: $(words $(INSTALL_PROGS)) programs ($(if $(filter file,$(origin TARGET)),host,$(TARGET))) and configs under $(DESTDIR)$(PREFIX)"

endif # CROSS_INNER
