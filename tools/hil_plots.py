#!/usr/bin/python3
"""hil_plots.py RUN_DIR - PNG plots of one HIL run from the controller's trace
(RUN_DIR/trace.csv, one row per control cycle) in the style of Lau & Wai 2002
Figs. 6-11, into RUN_DIR/plots/:
  tool_path.png         measured tool path vs the commanded line (3-D, per axis) and the path error
  joint_angles.png      joint angles and set-points
  joint_velocities.png  joint velocities against their limits (from the scenario's robot)
  strategy.png          active strategy, largest blend weight and theta_pre over time
  singularity.png       manipulability, |det J_sq| and the singularity class over time
  contact.png           (in-process runs whose ground truth, RUN_DIR/truth.csv, has a robot-obstacle
                        contact) the contact force and, per joint 1-4, the momentum observer's tau_ext
                        estimate against the simulator's tau_ext (truth row r - 1 is trace row r)
"""
import configparser
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STRATEGY_NAMES = ["fcc_oa", "sjvem", "mjac", "ieo", "explicit", "hold", "escape"]


def main():
    if len(sys.argv) != 2:
        sys.stderr.write(__doc__)
        sys.exit(2)
    run = sys.argv[1]
    rows = list(csv.DictReader(open(os.path.join(run, "trace.csv"))))
    if not rows:
        sys.exit("hil_plots: empty trace")
    cols = {k: [float(r[k]) for r in rows] for k in rows[0]}
    n = sum(1 for k in cols if k.startswith("q_sp"))
    t = cols["t_s"]
    out = os.path.join(run, "plots")
    os.makedirs(out, exist_ok=True)
    scen = configparser.ConfigParser(inline_comment_prefixes=(";", "#"), strict=False)
    scen.read(os.path.join(run, "scenario.ini"))
    title = scen.get("scenario", "name", fallback="run")
    paper = scen.get("scenario", "paper", fallback="")
    limits = [None] * n
    robot = scen.get("scenario", "robot", fallback="")
    if robot and os.path.exists(robot):
        rc = configparser.ConfigParser(inline_comment_prefixes=(";", "#"), strict=False)
        rc.read(robot)
        for j in range(n):
            try:
                limits[j] = float(rc.get("joint%d" % (j + 1), "qd_max_rad_s"))
            except (configparser.Error, ValueError):
                pass
    active = [i for i, s in enumerate(cols["state"]) if int(s) == 3]
    ta = [t[i] for i in active]

    # tool path
    fig = plt.figure(figsize=(12, 8))
    ax = fig.add_subplot(2, 2, 1, projection="3d")
    ax.plot(cols["p_x"], cols["p_y"], cols["p_z"], label="measured (FK of encoders)")
    if active:
        ax.plot([cols["pd_x"][i] for i in active], [cols["pd_y"][i] for i in active],
                [cols["pd_z"][i] for i in active], "--", label="commanded line")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(fontsize=7)
    ax.set_title("tool path (base frame)")
    for k, c in enumerate("xyz"):
        a = fig.add_subplot(4, 2, 2 * (k + 1) if k < 2 else 6)
        a.plot(t, cols["p_" + c], label="measured")
        if active:
            a.plot(ta, [cols["pd_" + c][i] for i in active], "--", label="desired")
        a.set_ylabel(c + " [m]")
        if k == 0:
            a.legend(fontsize=7)
    a = fig.add_subplot(4, 2, 8)
    a.plot(ta, [cols["path_err_m"][i] * 1e3 for i in active], label="distance to the line")
    a.plot(ta, [cols["track_err_m"][i] * 1e3 for i in active], alpha=0.6, label="|p_d - p|")
    a.set_ylabel("error [mm]")
    a.set_xlabel("t [s]")
    a.legend(fontsize=7)
    fig.suptitle("%s - %s" % (title, paper), fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "tool_path.png"), dpi=90)
    plt.close(fig)

    # joint angles
    fig, axs = plt.subplots(n, 1, figsize=(9, 1.8 * n), sharex=True)
    for j in range(n):
        axs[j].plot(t, cols["q%d" % (j + 1)], label="measured")
        axs[j].plot(t, cols["q_sp%d" % (j + 1)], "--", label="set-point")
        axs[j].set_ylabel("q%d [rad]" % (j + 1))
    axs[0].legend(fontsize=7)
    axs[-1].set_xlabel("t [s]")
    fig.suptitle(title + ": joint angles", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "joint_angles.png"), dpi=90)
    plt.close(fig)

    # joint velocities vs limits
    fig, axs = plt.subplots(n, 1, figsize=(9, 1.8 * n), sharex=True)
    for j in range(n):
        axs[j].plot(t, cols["qd%d" % (j + 1)], label="measured (filtered)")
        axs[j].plot(t, cols["qd_sp%d" % (j + 1)], "--", label="commanded")
        if limits[j]:
            axs[j].axhline(limits[j], color="r", lw=0.8)
            axs[j].axhline(-limits[j], color="r", lw=0.8)
        axs[j].set_ylabel("qd%d [rad/s]" % (j + 1))
        blend = [i for i in active if cols["blend_max"][i] < 0.999]
        if blend:
            axs[j].scatter([t[i] for i in blend], [cols["qd_sp%d" % (j + 1)][i] for i in blend], s=2, c="orange",
                           label="inside a fuzzy band")
    axs[0].legend(fontsize=7)
    axs[-1].set_xlabel("t [s]")
    fig.suptitle(title + ": joint velocities (red: limits)", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "joint_velocities.png"), dpi=90)
    plt.close(fig)

    # strategy
    fig, axs = plt.subplots(3, 1, figsize=(9, 6), sharex=True)
    axs[0].plot(ta, [cols["strategy"][i] for i in active], ".", ms=2)
    axs[0].set_yticks(range(len(STRATEGY_NAMES)))
    axs[0].set_yticklabels(STRATEGY_NAMES, fontsize=7)
    axs[0].set_ylabel("active")
    axs[1].plot(ta, [cols["blend_max"][i] for i in active])
    axs[1].set_ylabel("largest weight")
    axs[2].plot(ta, [cols["theta_pre_rad"][i] for i in active])
    axs[2].set_ylabel("theta_pre [rad]")
    axs[2].set_xlabel("t [s]")
    fig.suptitle(title + ": strategy hierarchy", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "strategy.png"), dpi=90)
    plt.close(fig)

    # singularity
    fig, axs = plt.subplots(3, 1, figsize=(9, 6), sharex=True)
    axs[0].plot(ta, [cols["manipulability"][i] for i in active])
    axs[0].set_ylabel("manipulability w")
    axs[1].semilogy(ta, [max(abs(cols["det_square"][i]), 1e-12) for i in active])
    axs[1].set_ylabel("|det J_sq|")
    axs[2].plot(ta, [cols["sing_class"][i] for i in active], ".", ms=2)
    axs[2].set_yticks([0, 1, 2])
    axs[2].set_yticklabels(["regular", "escapable", "inescapable"], fontsize=7)
    axs[2].set_xlabel("t [s]")
    fig.suptitle(title + ": singularity measures", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "singularity.png"), dpi=90)
    plt.close(fig)

    # contact: the observer against the ground truth
    tpath = os.path.join(run, "truth.csv")
    gt = list(csv.DictReader(open(tpath))) if os.path.exists(tpath) else []
    if gt and "tau_ext1" in rows[0] and any(float(g["contact"]) > 0 for g in gt):
        m = min(len(rows) - 1, len(gt))
        tg = [t[r] for r in range(1, m + 1)]
        fig, axs = plt.subplots(5, 1, figsize=(9, 9), sharex=True)
        axs[0].plot(tg, [float(gt[r]["contact_force_n"]) for r in range(m)])
        axs[0].set_ylabel("contact force [N]")
        for j in range(min(4, n)):
            axs[j + 1].plot(tg, [float(gt[r]["tau_ext%d" % (j + 1)]) for r in range(m)], label="ground truth")
            axs[j + 1].plot(tg, [cols["tau_ext%d" % (j + 1)][r] for r in range(1, m + 1)], "--",
                            label="observer")
            axs[j + 1].set_ylabel("tau_ext%d [N m]" % (j + 1))
        axs[1].legend(fontsize=7)
        axs[-1].set_xlabel("t [s]")
        fig.suptitle(title + ": contact force and external torques (momentum observer vs ground truth)",
                     fontsize=9)
        fig.tight_layout()
        fig.savefig(os.path.join(out, "contact.png"), dpi=90)
        plt.close(fig)


if __name__ == "__main__":
    main()
