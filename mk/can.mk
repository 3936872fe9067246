# The CAN link to the joints (issue 6): the Puck protocol lives in
# firmware/core (puck.c, bus_time.c, built with armcore), the bus loader in
# firmware/config (bus_config.c, built with armcfg); this file adds the CAN
# HAL (armhal: SocketCAN + loopback backends, the controller's wam_bus), the
# emulated pucks and safety module (armpucks), the tools, the tests, the VM
# runner and the bench.

DEPS_PKGS += qemu-system-x86 linux-image-amd64 busybox-static can-utils cpio iproute2

LIBS += armhal armpucks
LIB_SRCS_armhal := firmware/hal/can.c firmware/hal/can_registry.c firmware/hal/can_socketcan.c firmware/hal/can_loopback.c firmware/hal/wam_bus.c \
	firmware/hal/rt.c
LIB_SRCS_armpucks := sim/pucks.c sim/safety_module.c

CAN_LIBS := armpucks armhal armcfg armcore

# tools/can-cycle-check: controller + emulated pucks over SocketCAN (the vcan check).
PROGS += can-cycle-check can-bench
PROG_SRCS_can-cycle-check := tools/can-cycle-check.c
PROG_LIBS_can-cycle-check := $(CAN_LIBS)
PROG_LDLIBS_can-cycle-check := -linih
PROG_SRCS_can-bench := tools/can-bench.c
PROG_LIBS_can-bench := $(CAN_LIBS)
PROG_LDLIBS_can-bench := -linih

TESTDIRS += hal
TESTDIR_LIBS_hal := $(CAN_LIBS)
TESTDIR_LDLIBS_hal := -linih
TESTDIR_EXTRA_SRCS_hal := tests/support/test_support.c

# The vcan check: one cycle of real SocketCAN traffic captured by candump,
# natively when the host has vcan, in a qemu VM otherwise (never skipped).
TEST_LABELS += can-vcan
TEST_CMD_can-vcan := BUILD=$(BUILD) tools/can-vcan-check $(BUILD)/bin/can-cycle-check
TEST_BUILD_EXTRA += $(BUILD)/bin/can-cycle-check

BENCH_TARGETS += can-bench
.PHONY: can-bench
can-bench: $(BUILD)/bin/can-bench
	@mkdir -p $(BUILD)/bench
	$(BUILD)/bin/can-bench config/robots/wam7.ini config/robots/wam4.ini $(BUILD)/bench/can.json
