# The controller application (issue 8): armctl (firmware/app), the HIL
# simulator program armsim (sim/main), tools/hil, the scenarios, make demo.

# firmware/app headers for the tests and the simulator glue
INCLUDES += -Ifirmware/app

TESTDIRS += app
TESTDIR_VARIANTS_app := double asan
# armpucks: the loop-step test (test_ctl_step) runs the controller against the emulated pucks on the loopback bus
TESTDIR_LIBS_app := armapp armpucks armhal armlcmlink armlcmtypes armcfg armcore
TESTDIR_LDLIBS_app = -linih $(LCM_LDLIBS)
TESTDIR_EXTRA_SRCS_app := tests/support/test_support.c tests/support/app_fixture.c

# libarmapp: the controller's per-cycle logic (app_ctl, app_body) and armctl's parts: the command line
# (ctl_args), the configuration (ctl_setup), the loop step (ctl_step), goals in (ctl_goal), telemetry
# (ctl_telem), the trace (ctl_trace), the run report (ctl_report), fault injection (ctl_fault) and the
# program's wiring functions (ctl_program). No simulator code (host, double + asan).
LIBS += armapp
LIB_SRCS_armapp := firmware/app/app_body.c firmware/app/app_ctl.c firmware/app/ini_patch.c \
	firmware/app/ctl_args.c firmware/app/ctl_fault.c firmware/app/ctl_goal.c firmware/app/ctl_program.c \
	firmware/app/ctl_report.c firmware/app/ctl_setup.c firmware/app/ctl_step.c firmware/app/ctl_telem.c \
	firmware/app/ctl_trace.c firmware/app/ctl_obstacles.c

# libarmsimnode: the simulated robot on a CAN endpoint (world + pucks + bus time), the in-process CAN
# bus between threads and the in-process robot for the harness (sim_plant: ctl_plant.h).
LIBS += armsimnode
LIB_SRCS_armsimnode := sim/main/sim_node.c sim/main/can_inproc.c sim/main/sim_plant.c

# armctl: the controller. No simulator, no ODE (tools/check-armctl-deps checks nm/ldd).
APP_LIBS := armapp armhal armlcmlink armlcmtypes armcfg armcore
APP_LDLIBS = -linih $(LCM_LDLIBS)
PROGS += armctl
PROG_SRCS_armctl := firmware/app/armctl.c
PROG_LIBS_armctl := $(APP_LIBS)
PROG_LDLIBS_armctl = $(APP_LDLIBS)

# armhil: the in-process harness: armctl's parts plus the simulated robot on the in-process CAN bus
# (armctl --can inproc runs it).
SIMAPP_LIBS := armsimnode armsim armpucks armhal armlcmlink armlcmtypes armcfg armcore
PROGS += armhil
PROG_SRCS_armhil := sim/main/armhil.c
PROG_LIBS_armhil := armsimnode armapp armsim armpucks armhal armlcmlink armlcmtypes armcfg armcore
PROG_LDLIBS_armhil = $(SIM_LDLIBS) -linih $(LCM_LDLIBS)

# armsim: the simulated robot on SocketCAN (vcan0) + LCM.
PROGS += armsim
PROG_SRCS_armsim := sim/main/armsim.c
PROG_LIBS_armsim := $(SIMAPP_LIBS)
PROG_LDLIBS_armsim = $(SIM_LDLIBS) -linih $(LCM_LDLIBS)

# the fault checks run armctl --can inproc (the ASan build too): the harness beside it
TEST_BUILD_EXTRA += $(BUILD)/asan/bin/armhil $(BUILD)/bin/armhil
faults: $(BUILD)/asan/bin/armhil $(BUILD)/bin/armhil

# armctl-interrupt: SIGTERM / SIGINT mid-motion end the run with a report saying so and exit 128 + signal
TEST_LABELS += armctl-interrupt
TEST_CMD_armctl-interrupt := BUILD=$(BUILD) tests/app/armctl_interrupt.sh

# func-length: no function in firmware/app over 120 lines (issue 16: the loop step, goal intake and the
# whole-body sequence as named stages a newcomer can read and test)
TEST_LABELS += func-length
TEST_CMD_func-length := tools/check-function-length 120 firmware/app

# armctl-deps: the controller binary carries no simulator and no ODE (nm: no sim_/dWorld/pucks_ symbols;
# ldd: no libode), host and (after make cross) aarch64
TEST_LABELS += armctl-deps
TEST_CMD_armctl-deps := tools/check-armctl-deps $(BUILD)/bin/armctl $(BUILD)/aarch64-linux-gnu/bin/armctl

# ---- make test: the HIL checks (tests/hil/hil_checks.py prints PASS:/FAIL: lines) ----
# hil-vm: one VM boot (native vcan where the kernel has it) running armsim + armctl over vcan0
# with lcm-logger, then the same run in-process (identical report required);
# hil-inproc: the done-when numbers on the whole scenarios, lockstep, in-process CAN;
# hil-rt: the real-time loop natively for 5 s at 500 Hz and at 1 kHz (the 60 s runs: make rt-timing).
HIL_BINS := $(BUILD)/bin/armctl $(BUILD)/bin/armhil $(BUILD)/bin/armsim
TEST_BUILD_EXTRA += $(HIL_BINS)
# hil-hubo: the humanoid's debris experiment, short (2 piles x 4 targets), in-process CAN (issue 9)
TEST_LABELS += hil-vm hil-inproc hil-rt hil-hubo
TEST_CMD_hil-hubo := BUILD=$(BUILD) tests/hil/hil_checks.py hubo
TEST_CMD_hil-vm := BUILD=$(BUILD) tests/hil/hil_checks.py vm
TEST_CMD_hil-inproc := BUILD=$(BUILD) tests/hil/hil_checks.py inproc
TEST_CMD_hil-rt := BUILD=$(BUILD) RT_SECONDS=5 tests/hil/hil_checks.py rt

# ---- make rt-timing: the 60 s real-time runs at 500 Hz and 1 kHz (native, in-process CAN) ----
.PHONY: rt-timing
rt-timing: $(HIL_BINS)
	BUILD=$(BUILD) RT_SECONDS=60 RT_STRICT=1 tests/hil/hil_checks.py rt

# ---- make bench: bench-rt, the real-time loop next to the machine's own floor ----
# cyclictest (rt-tests) then armctl's real-time loop, 10 s at 1 kHz and at 500 Hz each,
# -> $(BUILD)/bench/rt.json (docs/benchmarks.md, docs/hil.md).
DEPS_PKGS += rt-tests
BENCH_TARGETS += bench-rt
.PHONY: bench-rt
bench-rt: $(HIL_BINS) | deps
	@mkdir -p $(BUILD)/bench
	tools/bench/bench_rt.py $(BUILD) $(BUILD)/bench/rt.json 10

# ---- make hil-all: every scenario and variant at full length (lockstep, in-process) ----
.PHONY: hil-all
hil-all: $(HIL_BINS)
	BUILD=$(BUILD) tools/hil --transport inproc --out $(BUILD)/hil-all \
		config/scenarios/lau_wai_line.ini:fast_closed config/scenarios/lau_wai_line.ini:fast_open \
		config/scenarios/lau_wai_line.ini:slow_closed config/scenarios/lau_wai_line.ini:slow_open \
		config/scenarios/lau_wai_sine.ini config/scenarios/lau_wai_policies.ini \
		config/scenarios/wam7_square_singular_approach.ini:fixed config/scenarios/wam7_square_singular_approach.ini:hierarchy \
		config/scenarios/wam7_escapable_wrist.ini:fixed config/scenarios/wam7_escapable_wrist.ini:hierarchy

# lcm-commands: goals and operator commands over LCM (refusal published, E-stop / reset / enable),
# in a private network namespace, real time against the in-process simulated robot.
TEST_LABELS += hil-lcm-commands
TEST_CMD_hil-lcm-commands := BUILD=$(BUILD) tools/netns-run tests/hil/lcm_commands.sh
TEST_BUILD_EXTRA += $(BUILD)/bin/armcmd $(BUILD)/bin/lcmlog2csv
