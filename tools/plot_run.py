#!/usr/bin/python3
"""plot_run.py - PNG plots of a run from the CSVs lcmlog2csv wrote.

usage: plot_run.py CSV_DIR [--out DIR] [--robot config/robots/wam7.ini]
                   [--instants T1,T2,...] [--title TEXT]

Reads (whichever exist) ARM_JOINT_STATE.csv, ARM_STATUS.csv,
ARM_TRAJ_STATUS.csv, SIM_GROUND_TRUTH.csv, ARM_SCENE.csv and writes, in the
style of Lau & Wai 2002 Figs. 6-11:
  tool_path.png        tool path vs the commanded line (3-D and per axis) + path error
  joint_angles.png     joint angles over time
  joint_velocities.png joint velocities against their limits (from --robot)
  strategy.png         active strategy, fuzzy blend weights and theta_pre over time
  singularity.png      manipulability, determinant and singularity class over time
  arm_3d.png           the arm (link frames from ground truth), obstacles and tool path
                       at the chosen instants (seconds from the start; default start/middle/end)
Times are seconds since the first message of the run, from the messages' own
utime (the sender's clock), else the logger's time. Run it as tools/plot_run.py
(#!/usr/bin/python3: Debian's matplotlib, not a pyenv python). Uses matplotlib's Agg
backend (Debian python3-matplotlib), no display needed.
"""
import argparse
import configparser
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

STRATEGIES = ["FCC/OA", "S/JVEM", "MJAC", "IEO", "explicit", "fixed", "escape"]  # strategy_telemetry_t STRATEGY_*
CLASSES = ["regular", "escapable", "inescapable"]


def read_csv(path):
    """Columns of a CSV as a dict name -> list of strings (empty cells kept)."""
    if not os.path.exists(path):
        return None
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    if len(rows) < 2:
        return None
    head = rows[0]
    return {h: [r[i] if i < len(r) else "" for r in rows[1:]] for i, h in enumerate(head)}


def col(table, name):
    """A numeric column as a float array (NaN for empty cells)."""
    return np.array([float(v) if v != "" else np.nan for v in table[name]])


def stamp(table):
    """The messages' own time [us] (the sender's clock: simulated time in lockstep runs),
    else the logger's receive time."""
    return col(table, "utime") if "utime" in table else col(table, "log_utime")


def n_indexed(table, prefix):
    n = 0
    while "%s_%d" % (prefix, n) in table:
        n += 1
    return n


def velocity_limits(robot_ini):
    if not robot_ini:
        return None
    cp = configparser.ConfigParser(inline_comment_prefixes=(";", "#"))
    cp.read(robot_ini)
    lim = []
    i = 1
    while cp.has_section("joint%d" % i):
        lim.append(float(cp.get("joint%d" % i, "qd_max_rad_s")))
        i += 1
    return lim


def save(fig, out, name):
    path = os.path.join(out, name)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    print("wrote", path)


def plot_tool_path(traj, t0, out, title):
    t = (stamp(traj) - t0) * 1e-6
    des = np.stack([col(traj, "desired.position_m_%d" % i) for i in range(3)], axis=1)
    act = np.stack([col(traj, "actual.position_m_%d" % i) for i in range(3)], axis=1)
    err_mm = col(traj, "position_error_m") * 1e3
    fig = plt.figure(figsize=(11, 7))
    ax = fig.add_subplot(2, 2, 1, projection="3d")
    ax.plot(des[:, 0], des[:, 1], des[:, 2], "k--", label="commanded line")
    ax.plot(act[:, 0], act[:, 1], act[:, 2], "r-", label="tool path")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(fontsize=8)
    ax.set_title("tool path vs commanded line")
    ax2 = fig.add_subplot(2, 2, 2)
    for i, c in enumerate("xyz"):
        ax2.plot(t, des[:, i], "--", color="C%d" % i, label="%s commanded" % c)
        ax2.plot(t, act[:, i], "-", color="C%d" % i, alpha=0.7, label="%s actual" % c)
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("position [m]")
    ax2.legend(fontsize=7, ncol=2)
    ax3 = fig.add_subplot(2, 1, 2)
    ax3.plot(t, err_mm, "r-")
    ax3.set_xlabel("time [s]")
    ax3.set_ylabel("path error [mm]")
    ax3.set_title("distance from the commanded point (rms %.3f mm, max %.3f mm)" %
                  (float(np.sqrt(np.nanmean(err_mm ** 2))), float(np.nanmax(err_mm))))
    ax3.grid(True, alpha=0.3)
    fig.suptitle(title)
    save(fig, out, "tool_path.png")


def plot_joints(js, t0, out, title, limits):
    t = (stamp(js) - t0) * 1e-6
    n = int(np.nanmax(col(js, "n_joints")))
    fig, ax = plt.subplots(figsize=(10, 5))
    for j in range(n):
        ax.plot(t, col(js, "position_rad_%d" % j), label="joint %d" % (j + 1))
    ax.set_xlabel("time [s]")
    ax.set_ylabel("joint angle [rad]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("joint angles")
    fig.suptitle(title)
    save(fig, out, "joint_angles.png")

    fig, axes = plt.subplots(n, 1, figsize=(10, 1.8 * n + 1), sharex=True)
    axes = np.atleast_1d(axes)
    for j in range(n):
        a = axes[j]
        qd = col(js, "velocity_rad_s_%d" % j)
        a.plot(t, qd, "C%d" % j)
        if limits and j < len(limits):
            a.axhline(limits[j], color="k", ls="--", lw=0.8)
            a.axhline(-limits[j], color="k", ls="--", lw=0.8)
            a.set_title("joint %d: max |qd| %.3f rad/s = %.0f %% of the limit" %
                        (j + 1, float(np.nanmax(np.abs(qd))), 100 * float(np.nanmax(np.abs(qd))) / limits[j]),
                        fontsize=9)
        a.set_ylabel("[rad/s]")
        a.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title + " - joint velocities vs limits (dashed)")
    save(fig, out, "joint_velocities.png")


def plot_strategy(st, t0, out, title):
    t = (stamp(st) - t0) * 1e-6
    active = col(st, "strategy.active_strategy")
    fig, axes = plt.subplots(3, 1, figsize=(10, 7), sharex=True)
    axes[0].step(t, active, where="post")
    axes[0].set_yticks(range(-1, len(STRATEGIES)))
    axes[0].set_yticklabels(["none"] + STRATEGIES)
    axes[0].set_title("active strategy")
    axes[0].grid(True, alpha=0.3)
    # only the strategies the controller reported (columns past n_strategies are empty)
    ks = [k for k in range(n_indexed(st, "strategy.blend_weight"))
          if not np.all(np.isnan(col(st, "strategy.blend_weight_%d" % k)))]
    if ks:
        w = np.stack([np.nan_to_num(col(st, "strategy.blend_weight_%d" % k)) for k in ks])
        axes[1].stackplot(t, w, labels=[STRATEGIES[k] if k < len(STRATEGIES) else str(k) for k in ks])
        axes[1].legend(fontsize=7, loc="upper left", ncol=3)
    axes[1].set_ylabel("blend weight")
    axes[1].set_ylim(0, 1.05)
    axes[2].plot(t, col(st, "strategy.theta_pre_rad"))
    axes[2].set_ylabel("theta_pre [rad]")
    axes[2].set_xlabel("time [s]")
    axes[2].grid(True, alpha=0.3)
    fig.suptitle(title + " - redundancy resolution")
    save(fig, out, "strategy.png")


def plot_singularity(st, t0, out, title):
    t = (stamp(st) - t0) * 1e-6
    fig, axes = plt.subplots(3, 1, figsize=(10, 7), sharex=True)
    axes[0].plot(t, col(st, "singularity.manipulability"))
    axes[0].set_ylabel("manipulability")
    axes[0].grid(True, alpha=0.3)
    axes[1].plot(t, col(st, "strategy.determinant"))
    axes[1].set_ylabel("det(square J)")
    axes[1].grid(True, alpha=0.3)
    axes[2].step(t, col(st, "singularity.singularity_class"), where="post", color="C3")
    axes[2].set_yticks(range(len(CLASSES)))
    axes[2].set_yticklabels(CLASSES)
    axes[2].set_xlabel("time [s]")
    fig.suptitle(title + " - singularity measures and class")
    save(fig, out, "singularity.png")


def quat_to_mat(w, x, y, z):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def draw_obstacle(ax, kind, shape, p, q, size):
    R = quat_to_mat(*q)
    color = "tab:orange" if kind == 1 else "tab:gray"
    if shape == 0:  # box, full lengths
        hx, hy, hz = [s / 2 for s in size]
        corners = np.array([[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        pts = corners @ R.T + p
        for a in range(8):
            for b in range(a + 1, 8):
                if bin(a ^ b).count("1") == 1:
                    ax.plot(*zip(pts[a], pts[b]), color=color, lw=1)
    elif shape == 1:  # cylinder: radius, length along z
        r, h = size[0], size[1]
        th = np.linspace(0, 2 * math.pi, 24)
        for zz in (-h / 2, h / 2):
            ring = np.stack([r * np.cos(th), r * np.sin(th), np.full_like(th, zz)], axis=1) @ R.T + p
            ax.plot(ring[:, 0], ring[:, 1], ring[:, 2], color=color, lw=1)
        for k in range(0, 24, 6):
            seg = np.array([[r * math.cos(th[k]), r * math.sin(th[k]), -h / 2],
                            [r * math.cos(th[k]), r * math.sin(th[k]), h / 2]]) @ R.T + p
            ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color=color, lw=1)
    else:  # sphere
        u, v = np.mgrid[0:2 * math.pi:16j, 0:math.pi:8j]
        r = size[0]
        ax.plot_wireframe(p[0] + r * np.cos(u) * np.sin(v), p[1] + r * np.sin(u) * np.sin(v), p[2] + r * np.cos(v),
                          color=color, lw=0.5)


def plot_arm_3d(gt, scene, traj, t0, out, title, instants):
    t = (stamp(gt) - t0) * 1e-6
    nl = int(np.nanmax(col(gt, "n_links")))
    if not instants:
        instants = [t[0], t[len(t) // 2], t[-1]]
    fig = plt.figure(figsize=(8, 7))
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    tool = np.stack([col(gt, "tool_pose.position_m_%d" % i) for i in range(3)], axis=1)
    ax.plot(tool[:, 0], tool[:, 1], tool[:, 2], "r-", lw=1, label="tool path")
    if traj is not None:
        des = np.stack([col(traj, "desired.position_m_%d" % i) for i in range(3)], axis=1)
        ax.plot([des[0, 0], des[-1, 0]], [des[0, 1], des[-1, 1]], [des[0, 2], des[-1, 2]], "k--", lw=1,
                label="commanded line")
    for k, ti in enumerate(instants):
        i = int(np.argmin(np.abs(t - ti)))
        pts = [[0.0, 0.0, 0.0]]
        pts += [[float(gt["link_pose_%d.position_m_%d" % (j, c)][i]) for c in range(3)] for j in range(nl)]
        pts.append(list(tool[i]))
        pts = np.array(pts)
        shade = 0.3 + 0.7 * (k + 1) / len(instants)
        ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], "o-", color=(0, 0, shade), lw=3, ms=4,
                label="arm at t = %.2f s" % t[i])
    if scene is not None:
        last = len(scene["n_obstacles"]) - 1
        for j in range(int(float(scene["n_obstacles"][last]))):
            pre = "obstacles_%d." % j
            p = np.array([float(scene[pre + "pose.position_m_%d" % c][last]) for c in range(3)])
            q = [float(scene[pre + "pose.quat_wxyz_%d" % c][last]) for c in range(4)]
            size = [float(scene[pre + "size_m_%d" % c][last]) for c in range(3)]
            draw_obstacle(ax, int(float(scene[pre + "kind"][last])), int(float(scene[pre + "shape"][last])), p, q, size)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    lim = 0.8
    ax.set_xlim(-lim / 2, lim)
    ax.set_ylim(-lim / 2, lim)
    ax.set_zlim(0, 1.2)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(title + " - arm, obstacles (grey), debris (orange)")
    save(fig, out, "arm_3d.png")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv_dir")
    ap.add_argument("--out", default=None, help="output folder (default: CSV_DIR)")
    ap.add_argument("--robot", default=None, help="robot INI for the joint velocity limits")
    ap.add_argument("--instants", default=None, help="comma-separated times [s] for arm_3d.png")
    ap.add_argument("--title", default="run")
    a = ap.parse_args()
    out = a.out or a.csv_dir
    os.makedirs(out, exist_ok=True)
    tables = {n: read_csv(os.path.join(a.csv_dir, n + ".csv")) for n in
              ("ARM_JOINT_STATE", "ARM_STATUS", "ARM_TRAJ_STATUS", "SIM_GROUND_TRUTH", "ARM_SCENE")}
    present = [v for v in tables.values() if v is not None]
    if not present:
        sys.exit("plot_run.py: no CSVs of a run in %s" % a.csv_dir)
    t0 = min(float(stamp(v)[0]) for v in present)
    instants = [float(x) for x in a.instants.split(",")] if a.instants else None
    written = 0
    if tables["ARM_TRAJ_STATUS"]:
        plot_tool_path(tables["ARM_TRAJ_STATUS"], t0, out, a.title)
        written += 1
    if tables["ARM_JOINT_STATE"]:
        plot_joints(tables["ARM_JOINT_STATE"], t0, out, a.title, velocity_limits(a.robot))
        written += 2
    if tables["ARM_STATUS"]:
        plot_strategy(tables["ARM_STATUS"], t0, out, a.title)
        plot_singularity(tables["ARM_STATUS"], t0, out, a.title)
        written += 2
    if tables["SIM_GROUND_TRUTH"]:
        plot_arm_3d(tables["SIM_GROUND_TRUTH"], tables["ARM_SCENE"], tables["ARM_TRAJ_STATUS"], t0, out, a.title,
                    instants)
        written += 1
    print("plot_run.py: %d plots in %s" % (written, out))


if __name__ == "__main__":
    main()
