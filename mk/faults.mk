# Fault injection across the HIL (issue 11, docs/faults.md): config/scenarios/fault_*.ini run by
# tools/hil ([fault] section -> armctl/armsim --fault KEY=VALUE), checked by tests/hil/fault_checks.py
# (one PASS/FAIL line per fault with its measured latency), on the ASan/UBSan builds.
# fault-inproc: lockstep, in-process CAN (the CAN faults act on the robot's side of the bus);
# fault-vm: one VM boot (native vcan where available): armsim killed, armctl killed (heartbeat).
FAULT_BINS := $(BUILD)/asan/bin/armctl $(BUILD)/asan/bin/armsim $(BUILD)/bin/armctl $(BUILD)/bin/armsim \
              $(BUILD)/bin/lcmlog2csv
TEST_BUILD_EXTRA += $(FAULT_BINS)
TEST_LABELS += fault-inproc fault-vm
TEST_CMD_fault-inproc := BUILD=$(BUILD) tests/hil/fault_checks.py inproc
TEST_CMD_fault-vm := BUILD=$(BUILD) tests/hil/fault_checks.py vm

# make faults: every fault scenario at full length on the normal builds (in-process + one VM boot)
.PHONY: faults
faults: $(FAULT_BINS) $(BUILD)/bin/lcm-flood
	BUILD=$(BUILD) FAULT_ASAN=0 tests/hil/fault_checks.py inproc
	BUILD=$(BUILD) FAULT_ASAN=0 tests/hil/fault_checks.py vm
	BUILD=$(BUILD) FAULT_ASAN=0 FLOOD_S=10 tools/netns-run tests/hil/lcm_flood.sh

# lcm-flood: garbage on every inbound LCM channel (10 000 messages/s each by default)
PROGS += lcm-flood
PROG_SRCS_lcm-flood := tools/lcm-flood.c
PROG_LIBS_lcm-flood := armlcmtypes
PROG_LDLIBS_lcm-flood = $(LCM_LDLIBS)

# fault-lcm-flood: the garbage flood in a private network namespace, 2 s in make test (the full
# 10 s: FLOOD_S=10 tools/netns-run tests/hil/lcm_flood.sh, or make faults)
TEST_BUILD_EXTRA += $(BUILD)/asan/bin/lcm-flood $(BUILD)/bin/lcm-flood
TEST_LABELS += fault-lcm-flood
TEST_CMD_fault-lcm-flood := BUILD=$(BUILD) FLOOD_S=2 tools/netns-run tests/hil/lcm_flood.sh

# fault-host-stall: host stalls in real time (docs/faults.md "Host stalls"): the whole process paused
# mid-line (SIGSTOP/SIGCONT, a hypervisor's steal), the control thread alone asleep 30 ms and 80 ms
TEST_LABELS += fault-host-stall
TEST_CMD_fault-host-stall := BUILD=$(BUILD) tests/hil/host_stall.sh
