# sim/: the ODE world (world, scene, debris, sim_config, pace) as libarmsim,
# its tests (tests/sim/), and the simulator benchmark (make bench -> sim.json).
# The emulated pucks and safety module (sim/pucks.c, sim/safety_module.c,
# sim/bus_time.c) belong to libarmpucks (mk/can.mk) and are left out here.

DEPS_PKGS += libode-dev libccd-dev libinih-dev

# sim/ headers for the tests, tools and the glue program (includes are "world.h", "scene.h", ...)
INCLUDES += -Isim

SIM_FOREIGN_SRCS := sim/pucks.c sim/safety_module.c sim/bus_time.c $(LIB_SRCS_armpucks)
LIBS += armsim
LIB_SRCS_armsim := $(filter-out $(SIM_FOREIGN_SRCS) %main.c,$(sort $(wildcard sim/*.c)))
SIM_LDLIBS := $(shell pkg-config --libs ode 2>/dev/null || echo -lode) -linih

# tests/sim/ also holds the pucks' suites, so link their library when it exists.
TESTDIRS += sim
TESTDIR_LIBS_sim := $(filter armsimnode,$(LIBS)) armsim $(filter armpucks armhal,$(LIBS)) armcfg armcore
TESTDIR_LDLIBS_sim := $(SIM_LDLIBS) -lpthread
TESTDIR_EXTRA_SRCS_sim := tests/support/test_support.c

PROGS += bench_sim
PROG_SRCS_bench_sim := tools/bench/bench_sim.c
PROG_LIBS_bench_sim := armsim armcfg armcore
PROG_LDLIBS_bench_sim := $(SIM_LDLIBS)

BENCH_TARGETS += sim-bench
.PHONY: sim-bench
sim-bench: $(BUILD)/bin/bench_sim
	@mkdir -p $(BUILD)/bench
	$(BUILD)/bin/bench_sim $(BUILD)/bench/sim.json
