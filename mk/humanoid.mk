# The humanoid (issue 9): the body model and the pelvis optimisation live in
# firmware/core (whole_body.c, pelvis_opt.c, built into armcore by mk/core.mk),
# their loader in firmware/config/body_config.c (armcfg). This file adds the
# Monte Carlo tool of the geometric constraint and the debris-reaching driver.
#
#   make montecarlo     the full study (10^6 samples): rewrites config/robots/hubo_constraint.ini
#                       and docs/img/hubo_constraint.png
#   make hubo-reach     the 100-target debris experiment, arm only vs pelvis optimisation:
#                       $(BUILD)/hubo_reach/summary.json (+ per-reach CSV) and docs/img/hubo_reach.png
#   make bench          bench-humanoid: the same 100 targets -> $(BUILD)/bench/humanoid.json
#   make test           runs the Monte Carlo checks at 10^5 samples and a 20-target reach check

DEPS_PKGS += python3-matplotlib python3-numpy
HUM_PYTHON := /usr/bin/python3

PROGS += hubo_montecarlo
PROG_SRCS_hubo_montecarlo := tools/montecarlo/hubo_montecarlo.c
PROG_LIBS_hubo_montecarlo := armcfg armcore
PROG_LDLIBS_hubo_montecarlo := -linih

PROGS += hubo_reach
PROG_SRCS_hubo_reach := tools/hubo_reach/hubo_reach.c tools/hubo_reach/reach_lib.c
PROG_LIBS_hubo_reach := armsim armcfg armcore
PROG_LDLIBS_hubo_reach = $(SIM_LDLIBS) -linih

HUM_MC_SAMPLES ?= 1000000
HUM_MC_SEED ?= 1

.PHONY: montecarlo hubo-reach bench-humanoid
montecarlo: $(BUILD)/bin/hubo_montecarlo
	@mkdir -p $(BUILD)/montecarlo docs/img
	$(BUILD)/bin/hubo_montecarlo --samples $(HUM_MC_SAMPLES) --seed $(HUM_MC_SEED) \
		--out config/robots/hubo_constraint.ini --hist $(BUILD)/montecarlo/hist.csv
	$(HUM_PYTHON) tools/montecarlo/plot_constraint.py $(BUILD)/montecarlo/hist.csv docs/img/hubo_constraint.png

hubo-reach: $(BUILD)/bin/hubo_reach
	@mkdir -p $(BUILD)/hubo_reach docs/img
	$(BUILD)/bin/hubo_reach --targets 100 --seed 1 --out $(BUILD)/hubo_reach
	$(HUM_PYTHON) tools/hubo_reach/plot_reach.py $(BUILD)/hubo_reach docs/img/hubo_reach.png

# make bench: the 100-target experiment's rates and the optimisation's time per solve
BENCH_TARGETS += bench-humanoid
bench-humanoid: $(BUILD)/bin/hubo_reach
	@mkdir -p $(BUILD)/bench $(BUILD)/hubo_reach
	$(BUILD)/bin/hubo_reach --targets 100 --seed 1 --out $(BUILD)/hubo_reach
	$(HUM_PYTHON) tools/hubo_reach/bench_fragment.py $(BUILD)/hubo_reach/summary.json $(BUILD)/bench/humanoid.json

TEST_LABELS += montecarlo
TEST_CMD_montecarlo := tools/montecarlo/check_montecarlo.sh $(BUILD)
TEST_LABELS += hubo-reach
TEST_CMD_hubo-reach := tools/hubo_reach/check_reach.sh $(BUILD)

# ---- issue 19: the singularity version of the debris experiment, and the docs' figures ----
#   make hubo-debris-singular   10 piles x 10 targets the arm alone reaches but ends near the
#                               inescapable stretch (config/scenarios/hubo_debris_singular.ini),
#                               arm only vs pelvis optimisation, in-process CAN
#   make docs-figures           runs the HIL scenarios of docs/hil.md's table, hubo_debris_singular and
#                               hubo_debris (in-process CAN, lockstep) into $(BUILD)/docs-figures and
#                               rewrites the tables between <!-- figures: ... --> markers in docs/hil.md
#                               and docs/humanoid.md from their reports (tools/docs_figures.py)
HUM_HIL_SET := --set telemetry.joint_state_decimation=5 --set telemetry.ground_truth_decimation=25
DOCS_FIG_HIL := config/scenarios/lau_wai_line.ini:fast_closed config/scenarios/lau_wai_line.ini:fast_open \
	config/scenarios/lau_wai_line.ini:slow_closed config/scenarios/lau_wai_line.ini:slow_open \
	config/scenarios/lau_wai_sine.ini config/scenarios/lau_wai_policies.ini \
	config/scenarios/wam7_square_singular_approach.ini:fixed config/scenarios/wam7_square_singular_approach.ini:hierarchy \
	config/scenarios/wam7_escapable_wrist.ini:fixed config/scenarios/wam7_escapable_wrist.ini:hierarchy

.PHONY: hubo-debris-singular docs-figures
hubo-debris-singular: $(HIL_BINS) $(BUILD)/bin/hubo_reach
	BUILD=$(BUILD) tools/hil config/scenarios/hubo_debris_singular.ini --transport inproc \
		--out $(BUILD)/hubo_debris_singular $(HUM_HIL_SET)

docs-figures: $(HIL_BINS) $(BUILD)/bin/hubo_reach
	BUILD=$(BUILD) tools/hil --transport inproc --no-plots --out $(BUILD)/docs-figures/hil $(DOCS_FIG_HIL)
	BUILD=$(BUILD) tools/hil --transport inproc --out $(BUILD)/docs-figures/lau_wai_hierarchies \
		config/scenarios/lau_wai_hierarchies.ini
	BUILD=$(BUILD) tools/hil config/scenarios/hubo_debris_singular.ini --transport inproc \
		--out $(BUILD)/docs-figures/hubo_debris_singular $(HUM_HIL_SET)
	BUILD=$(BUILD) tools/hil config/scenarios/hubo_debris_singular.ini:react --transport inproc \
		--out $(BUILD)/docs-figures/hubo_debris_singular_react $(HUM_HIL_SET)
	BUILD=$(BUILD) tools/hil config/scenarios/hubo_debris.ini --transport inproc \
		--out $(BUILD)/docs-figures/hubo_debris $(HUM_HIL_SET)
	$(HUM_PYTHON) tools/docs_figures.py --build $(BUILD)
