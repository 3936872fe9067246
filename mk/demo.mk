# make demo: install what is missing, build, run the papers' experiments as HIL
# runs over vcan (a qemu VM here: this kernel has no SocketCAN; native vcan
# elsewhere) in one VM boot, and print a summary table and where the plots are.
#   lau_wai_line      0.5 m/s, closed loop (Lau & Wai 2002 Figs. 6-8)
#   lau_wai_policies  Policy 1 / Policy 2 with the fuzzy transition (Figs. 10-11)
#   lau_wai_hierarchies  the same line under the rule-based and the geometric hierarchy (and the
#                     geometric one with a crisp border) side by side in one report (Lau & Wai §3;
#                     in-process CAN, lockstep; tools/hil_compare.py)
#   hubo_debris       Jeong & Lee 2022: the humanoid's debris reaches, arm only vs pelvis
#                     optimisation, short (2 piles x 4 targets), armctl and the ODE robot
#                     (arm and pelvis pucks) on the in-process CAN bus (lockstep; the full
#                     100 targets: make hubo-debris); plus the kinematic 100-target run.
#   wam7_obstacle_line / wam7_elbow_contact  FCC/OA (Lau & Wai 2002 sec. 2-3): a pole the controller
#                     knows, and one only the world has (the momentum observer detects the contact);
#                     each with theta_3 held beside it; wam7_escapable_wrist (Jeong & Lee's escapable
#                     singularity); in-process CAN, lockstep, with plots.

.PHONY: demo
demo: deps $(HIL_BINS) $(BUILD)/bin/lcmlog2csv $(BUILD)/bin/hubo_reach
	@echo "demo: HIL runs (armsim + armctl over vcan, lcm-logger recording) ..."
	BUILD=$(BUILD) tools/hil --out $(BUILD)/demo \
		--set telemetry.joint_state_decimation=5 --set telemetry.ground_truth_decimation=25 \
		config/scenarios/lau_wai_line.ini:fast_closed config/scenarios/lau_wai_policies.ini
	@echo "demo: lau_wai_hierarchies: the rule-based against the geometric hierarchy on lau_wai_policies' line (in-process CAN) ..."
	BUILD=$(BUILD) tools/hil --transport inproc --out $(BUILD)/demo/lau_wai_hierarchies config/scenarios/lau_wai_hierarchies.ini
	@echo "demo: FCC/OA and the escapable singularity on the 7-DOF WAM (in-process CAN, lockstep) ..."
	BUILD=$(BUILD) tools/hil --transport inproc --out $(BUILD)/demo/wam7 \
		config/scenarios/wam7_obstacle_line.ini:hierarchy config/scenarios/wam7_obstacle_line.ini:fixed \
		config/scenarios/wam7_elbow_contact.ini:hierarchy config/scenarios/wam7_elbow_contact.ini:fixed \
		config/scenarios/wam7_escapable_wrist.ini:hierarchy config/scenarios/wam7_escapable_wrist.ini:fixed
	@echo "demo: hubo_debris HIL (in-process CAN), short: 2 piles x 4 targets, arm only vs pelvis optimisation ..."
	BUILD=$(BUILD) tools/hil config/scenarios/hubo_debris.ini --short --transport inproc --out $(BUILD)/demo/hubo_debris
	@echo "demo: hubo_debris, kinematic (no CAN): 100 seeded reaches, arm only vs pelvis optimisation ..."
	@mkdir -p $(BUILD)/demo/hubo_debris_kinematic
	@$(BUILD)/bin/hubo_reach --targets 100 --seed 1 --out $(BUILD)/demo/hubo_debris_kinematic
	@$(HUM_PYTHON) tools/hubo_reach/plot_reach.py $(BUILD)/demo/hubo_debris_kinematic $(BUILD)/demo/hubo_debris_kinematic/hubo_reach.png
	@echo "demo: reports and plots in $(BUILD)/demo/*/ (report.json, plots/*.png, lcm_plots/*.png, run.lcmlog; lau_wai_hierarchies/report.json + plots/lau_wai_hierarchies.png; hubo_debris/report.json + plots/hubo_debris.png; hubo_debris_kinematic/summary.json, hubo_reach.png)"

# make hubo-debris: the full experiment (10 piles x 10 targets = 100 seeded reaches, each with the pelvis
# fixed and with the pelvis optimisation) over the in-process CAN bus, 138 s here one run at a time;
# HUBO_JOBS runs that many piles at once (tools/hil --jobs; the same report.json figures as serial,
# docs/hil.md), HUBO_OUT is the output folder.
HUBO_JOBS ?= 2
HUBO_OUT ?= $(BUILD)/hubo_debris
.PHONY: hubo-debris
hubo-debris: deps $(HIL_BINS)
	BUILD=$(BUILD) tools/hil config/scenarios/hubo_debris.ini --transport inproc --jobs $(HUBO_JOBS) --out $(HUBO_OUT)
