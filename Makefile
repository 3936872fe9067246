# Top-level Makefile: one entry point for everything.
#
#   make            build everything for the host (build/)
#   make test       build and run the whole test suite (last line: "N passed, N failed")
#   make bench      run the benchmarks, write build/bench/results.json
#   make lint       cppcheck over the project's C
#   make deps       install missing Debian packages (called by every target that needs one)
#   make clean      remove build/
#
# Each area of the project adds its libraries, programs, tests, packages and
# targets in its own mk/<area>.mk; this file holds only the shared machinery.
# Conventions an area file uses (all variables, rules come from below):
#   DEPS_PKGS += <debian packages>
#   LIBS += name; LIB_SRCS_name := ...; LIB_VARIANTS_name := <variants>
#   PROGS += name; PROG_SRCS_name := ...; PROG_LIBS_name := libs; PROG_LDLIBS_name := -l...
#   TESTDIRS += dir  (tests/dir/test_*.c, one binary each); TESTDIR_LIBS_dir,
#       TESTDIR_LDLIBS_dir, TESTDIR_VARIANTS_dir, TESTDIR_EXTRA_SRCS_dir
#   TEST_LABELS += label; TEST_CMD_label := <shell command>  (script checks)
#   BENCH_TARGETS += <targets run by make bench>
#   GEN_STAMPS += <stamp files every compile waits for (generated headers)>
#   TEST_BUILD_EXTRA += <files make test builds before running (fuzzers, images)>

.DEFAULT_GOAL := all
SHELL := /bin/bash
BUILD := build

include mk/common.mk
include $(sort $(filter-out mk/common.mk mk/rules.mk,$(wildcard mk/*.mk)))
include mk/rules.mk
