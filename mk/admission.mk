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
