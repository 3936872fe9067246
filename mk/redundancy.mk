# Redundancy resolution (trajectory, schemes, strategies, hierarchy): the core
# files and tests/core/test_* are picked up by mk/core.mk; this adds the
# per-cycle benchmark (make bench).

PROGS += bench_redundancy
PROG_SRCS_bench_redundancy := tools/bench/bench_redundancy.c
PROG_LIBS_bench_redundancy := armcfg armcore
PROG_LDLIBS_bench_redundancy := -linih
CROSS_EXCLUDE += bench_redundancy

BENCH_TARGETS += bench-redundancy
.PHONY: bench-redundancy
bench-redundancy: $(BUILD)/bin/bench_redundancy
	@mkdir -p $(BUILD)/bench
	$(BUILD)/bin/bench_redundancy $(BUILD)/bench/redundancy.json
