# Goal admission (firmware/core/goal_admission.c, run in slices by firmware/app/app_ctl.c): the
# control cycle's work while a goal is admitted, for make bench (docs/benchmarks.md).
PROGS += bench_admission
PROG_SRCS_bench_admission := tools/bench/bench_admission.c
PROG_LIBS_bench_admission := armapp armhal armcfg armcore
PROG_LDLIBS_bench_admission := -linih -lpthread
CROSS_EXCLUDE += bench_admission

BENCH_TARGETS += bench-admission
.PHONY: bench-admission
bench-admission: $(BUILD)/bin/bench_admission
	@mkdir -p $(BUILD)/bench
	$(BUILD)/bin/bench_admission $(BUILD)/bench/admission.json

# bench-admission-runs (make test): the benchmark's program runs to its verdicts (it was broken for a
# round, unnoticed, when enable came to need the pucks' torque-mode confirmation): the cycle counts
# to each verdict are simulated-time figures, so they are checked; its times are make bench's
TEST_BUILD_EXTRA += $(BUILD)/bin/bench_admission
TEST_LABELS += bench-admission-runs
TEST_CMD_bench-admission-runs := tools/bench/check_admission_runs.sh $(BUILD)
