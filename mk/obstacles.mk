# Obstacles and contact (issue 17, docs/obstacles.md): the joint-space dynamics and the momentum
# observer live in firmware/core (rigid_body_dynamics.c, momentum_observer.c, built with armcore)
# and the collision-geometry loader in firmware/config (collision_config.c, armcfg); their suites
# are tests/core/test_{rigid_body_dynamics,momentum_observer,collision_config}.c and
# tests/sim/test_observer_sim.c. This file adds the Linux-side proximity module on libccd
# (armprox), its suites (tests/geom) and the benchmark (make bench -> obstacles.json).

DEPS_PKGS += libccd-dev

LIBS += armprox
LIB_SRCS_armprox := firmware/hal/proximity_ccd.c firmware/app/app_obstacles.c
LIB_VARIANTS_armprox := double asan
PROX_LDLIBS := $(shell pkg-config --libs ccd 2>/dev/null || echo -lccd) -linih

TESTDIRS += geom
TESTDIR_VARIANTS_geom := double asan
TESTDIR_LIBS_geom := armprox armcfg armcore
TESTDIR_LDLIBS_geom := $(PROX_LDLIBS)
TESTDIR_EXTRA_SRCS_geom := tests/support/test_support.c

PROGS += bench_obstacles
PROG_SRCS_bench_obstacles := tools/bench/bench_obstacles.c
PROG_LIBS_bench_obstacles := armprox armcfg armcore
PROG_LDLIBS_bench_obstacles := $(PROX_LDLIBS)

BENCH_TARGETS += bench-obstacles
.PHONY: bench-obstacles
bench-obstacles: $(BUILD)/bin/bench_obstacles
	@mkdir -p $(BUILD)/bench
	$(BUILD)/bin/bench_obstacles config/robots/wam7.ini config/robots/wam7_collision.ini $(BUILD)/bench/obstacles.json

# Who links armprox gets libccd (mk/rules.mk LIB_LDLIBS_); the controller's obstacle set
# (firmware/app/app_obstacles.c) is in armprox and called from armapp, the simulator's obstacle
# ground truth (sim/obstacle_truth.c) from armsim: each pulls it in after itself (LIB_DEPS_).
LIB_LDLIBS_armprox := $(PROX_LDLIBS)
LIB_DEPS_armapp += armprox
LIB_DEPS_armsim += armprox

# hil-lcm-scene: an ARM_SCENE sent over LCM mid-run changes what the controller avoids (real time,
# in-process robot, private network namespace).
TEST_LABELS += hil-lcm-scene
TEST_CMD_hil-lcm-scene := BUILD=$(BUILD) tools/netns-run tests/hil/lcm_scene.sh
