"""A comparison experiment in tools/hil (issue 17: Lau & Wai 2002 §3-4, the rule-based against the
geometric hierarchy on one line; issue 19: the fuzzy border against a crisp one).

A scenario with an [experiment] section of kind = compare is not one run but one run per arm of
another scenario: [experiment] scenario names it, runs lists the arms and variant.ARM the
scenario's variants each arm applies (empty: the scenario as written). --short applies the
scenario's [variant.short] to every arm ([variant.short] of the experiment sets short = 1),
--set applies to every arm. After the batch the arms' reports, ctl.json and trace.csv are merged
into one report.json: one block per arm (report.json keys, the internal energies, the hierarchy's
work per cycle, and figures taken from the trace inside the geometric border's band) and a
comparison block; plots/<name>.png shows the arms side by side (strategy timeline, θ3, joint
rates and their second difference at the border).

The border figures are taken where the tool point is within half a band of the border of the
region named by [experiment] border (of the base scenario's controller file as written, so a
crisp arm is measured over the same cycles as the fuzzy one):
  border_velocity_jump_rad_s  max over those cycles and joints of |q̇_sp,i(k) − q̇_sp,i(k−1)|
  border_jerk_rad_s           max of |q̇_sp,i(k) − 2 q̇_sp,i(k−1) + q̇_sp,i(k−2)| (rad/s per cycle²):
                              the fixed joint's rate window (hierarchy.h) bounds the first
                              difference whatever the weights do, so only the second one shows
                              whether the switch was blended or stepped
"""
import csv
import json
import math
import os
import re

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
# the trace's strategy column is an index into the strategy table (one list, tools/hil_plots.py)
STRATEGY_NAMES = ["fcc_oa", "sjvem", "mjac", "ieo", "explicit", "hold", "escape"]
STATE_ACTIVE = 3  # sup_state_t SUP_ACTIVE (the trace's state column)


def _sections(text):
    out, cur = {}, None
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("[") and s.endswith("]"):
            cur = s[1:-1].strip()
            out.setdefault(cur, {})
        elif cur and "=" in s and not s.startswith(("#", ";")):
            k, v = s.split("=", 1)
            out[cur][k.strip()] = v.split(";")[0].split("#")[0].strip()
    return out


def is_compare(text):
    return _sections(text).get("experiment", {}).get("kind") == "compare"


def _number(v):
    """A number of a controller file: a float, pi, or pi/N, N*pi (controller_config.c's forms)."""
    v = v.replace(" ", "")
    m = re.match(r"^(-?[0-9.eE+-]*)\*?pi(?:/([0-9.eE+-]+))?$", v)
    if m:
        a = float(m.group(1)) if m.group(1) not in ("", "-") else (-1.0 if m.group(1) == "-" else 1.0)
        return a * math.pi / (float(m.group(2)) if m.group(2) else 1.0)
    return float(v)


def expand(text, name, short, sets, resolve, die):
    """The arms of a compare experiment: a list of (run_name, scenario_text, meta). resolve is
    tools/hil's resolve(path, variant, short, sets) -> (name, text, applied)."""
    secs = _sections(text)
    ex = secs["experiment"]
    base = ex.get("scenario")
    if not base or not os.path.isfile(base):
        die("%s: [experiment] scenario: no such file %s" % (name, base), 2)
    arms = [a.strip() for a in ex.get("runs", "").split(",") if a.strip()]
    if len(arms) < 2:
        die("%s: [experiment] runs: at least two arms (comma-separated)" % name, 2)
    border = ex.get("border", "")
    short = short or ex.get("short", "0") in ("1", "true", "yes")
    runs = []
    for arm in arms:
        if not re.match(r"^[a-z0-9_]+$", arm):
            die("%s: [experiment] runs: '%s' is not a name (a-z, 0-9, _)" % (name, arm), 2)
        variant = ex.get("variant." + arm, "") or None
        _, rt, applied = resolve(base, variant, short, sets)
        runs.append(("%s-%s" % (name, arm), rt, {"arm": arm, "variants": applied, "base": base,
                                                  "border": border, "plots": True}))
    return runs


def _border_region(base, region):
    """(shape, az_min, az_max, band_m) of the base scenario's controller file's [region] as written."""
    scen = _sections(open(base, encoding="utf-8").read())
    ctl = scen.get("scenario", {}).get("controller")
    if not region or not ctl or not os.path.isfile(ctl):
        return None
    r = _sections(open(ctl, encoding="utf-8").read()).get(region)
    if not r or r.get("shape") != "azimuth":
        return None  # only the azimuth border is measured (lau_wai_policies' Fig. 5 split)
    return {"region": region, "shape": "azimuth", "az_min_rad": _number(r["az_min_rad"]),
            "az_max_rad": _number(r["az_max_rad"]), "band_m": _number(r["band_m"]),
            "controller": ctl}


def _azimuth_distance(b, x, y):
    """hierarchy_region_distance for an azimuth region (shoulder on the z axis): > 0 inside."""
    az = math.atan2(y, x)

    def wrap(a):
        return (a + math.pi) % (2 * math.pi) - math.pi
    return math.hypot(x, y) * min(wrap(az - b["az_min_rad"]), wrap(b["az_max_rad"] - az))


def trace_figures(run_dir, border):
    """Figures of one arm from its trace.csv (one row per cycle): actuator work, θ3 travel and the
    border figures; plus the series the plot needs."""
    path = os.path.join(run_dir, "trace.csv")
    if not os.path.exists(path):
        return {}, {}
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    n = sum(1 for k in (rows[0] if rows else {}) if k.startswith("qd_sp"))
    work, prev_t, travel, prev_q3 = 0.0, None, 0.0, None
    jump, jerk, band_cycles = 0.0, 0.0, 0
    jerk_joint = [0.0] * n
    prev_v, prev_d = None, None
    ser = {"t": [], "d": [], "strategy": [], "q3": [], "qd_sp": [[] for _ in range(n)], "jerk": []}
    switches, last_s = 0, None
    for r in rows:
        t = float(r["t_s"])
        dt = t - prev_t if prev_t is not None else 0.0
        prev_t = t
        if int(float(r["state"])) != STATE_ACTIVE or int(float(r["goal_id"])) < 1:
            prev_v, prev_d = None, None
            continue
        tau = [float(r["tau%d" % (i + 1)]) for i in range(n)]
        qd = [float(r["qd%d" % (i + 1)]) for i in range(n)]
        work += sum(abs(a * b) for a, b in zip(tau, qd)) * dt
        q3 = float(r["q3"]) if "q3" in r else 0.0
        if prev_q3 is not None:
            travel += abs(q3 - prev_q3)
        prev_q3 = q3
        s = int(float(r["strategy"]))
        if last_s is not None and s != last_s:
            switches += 1
        last_s = s
        d = _azimuth_distance(border, float(r["p_x"]), float(r["p_y"])) if border else None
        inb = border is not None and abs(d) <= 0.5 * border["band_m"]
        v = [float(r["qd_sp%d" % (i + 1)]) for i in range(n)]
        jk = 0.0
        if prev_v is not None:
            dv = [v[i] - prev_v[i] for i in range(n)]
            if inb:
                jump = max(jump, max(abs(x) for x in dv))
            if prev_d is not None:
                j = [abs(dv[i] - prev_d[i]) for i in range(n)]
                jk = max(j)
                if inb:
                    jerk = max(jerk, jk)
                    jerk_joint = [max(a, b) for a, b in zip(jerk_joint, j)]
            prev_d = dv
        prev_v = v
        band_cycles += 1 if inb else 0
        ser["t"].append(float(r["path_time_s"]))
        ser["d"].append(d)
        ser["strategy"].append(s)
        ser["q3"].append(q3)
        for i in range(n):
            ser["qd_sp"][i].append(v[i])
        ser["jerk"].append(jk)
    fig = {"actuator_work_j": work, "theta3_travel_rad": travel, "strategy_switches": switches}
    if border:
        fig.update({"border_band_cycles": band_cycles, "border_velocity_jump_rad_s": jump,
                    "border_jerk_rad_s": jerk, "border_jerk_per_joint_rad_s": jerk_joint})
    return fig, ser


ARM_KEYS = ["status", "goals_done", "path_rms_mm", "path_max_mm", "ground_truth_path_max_mm", "duration_s",
            "max_joint_velocity_ratio", "min_joint_limit_margin_rad", "min_manipulability", "min_det_square",
            "strategy_share", "velocity_jump_max_rad_s", "velocity_jump_border_rad_s", "velocity_jump_bound_rad_s",
            "border_cycles", "torque_max_ratio", "potential_energy_mean_j", "kinetic_energy_mean_j",
            "kinetic_energy_max_j", "hierarchy_solves_per_cycle", "hierarchy_kinematics_passes_per_cycle"]


def aggregate(name, members, transport, out_dir):
    """The experiment's report.json: one block per arm and the comparison."""
    border = _border_region(members[0]["meta"]["base"], members[0]["meta"]["border"]) if members else None
    arms, series = {}, {}
    for m in members:
        r = m["report"]
        blk = {k: r.get(k) for k in ARM_KEYS}
        blk["variants"] = m["meta"]["variants"]
        blk["faults"] = len([f for f in (r.get("faults") or []) if f.get("severity", 1) > 0])
        fig, ser = trace_figures(m["dir"], border)
        blk.update(fig)
        arms[m["meta"]["arm"]] = blk
        series[m["meta"]["arm"]] = ser
    rep = {"scenario": name, "run": name, "kind": "compare", "base_scenario": members[0]["meta"]["base"] if members
           else None, "arms": [m["meta"]["arm"] for m in members],
           "status": "completed" if all(a.get("status") == "completed" for a in arms.values()) else "incomplete",
           "can_transport": transport, "border": border,
           "faults": [dict(f, run=m["name"]) for m in members for f in (m["report"].get("faults") or [])],
           "timing_note": members[0]["report"].get("timing_note") if members else None}
    rep.update(arms)
    rep["comparison"] = compare(arms)
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "report.json"), "w") as fh:
        json.dump(rep, fh, indent=2)
    plot(name, rep, series, os.path.join(out_dir, "plots"))
    return rep


def _ratio(a, b):
    return a / b if a is not None and b not in (None, 0) else None


def _diff(a, b):
    return a - b if a is not None and b is not None else None


def compare(arms):
    """The comparison block: the rule-based against the geometric arm (Lau & Wai §3: "the rule-based
    system will give a better-optimized performance than the geometrical constraints approach", the
    geometric one "required the least computation loading"), and the fuzzy geometric border against
    the crisp one (issue 19)."""
    out = {}
    g, r, c = arms.get("geometric"), arms.get("rule"), arms.get("geometric_crisp")
    if g and r:
        keys = ["path_rms_mm", "path_max_mm", "max_joint_velocity_ratio", "potential_energy_mean_j",
                "kinetic_energy_mean_j", "kinetic_energy_max_j", "actuator_work_j", "theta3_travel_rad",
                "hierarchy_kinematics_passes_per_cycle", "hierarchy_solves_per_cycle", "border_velocity_jump_rad_s",
                "border_jerk_rad_s"]
        out["rule_minus_geometric"] = {k: _diff(r.get(k), g.get(k)) for k in keys}
        out["rule_over_geometric"] = {k: _ratio(r.get(k), g.get(k)) for k in keys}
    if g and c:
        out["fuzzy_over_crisp_border_jerk"] = _ratio(g.get("border_jerk_rad_s"), c.get("border_jerk_rad_s"))
        out["fuzzy_over_crisp_border_velocity_jump"] = _ratio(g.get("border_velocity_jump_rad_s"),
                                                             c.get("border_velocity_jump_rad_s"))
    return out


def plot(name, rep, series, plot_dir):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    os.makedirs(plot_dir, exist_ok=True)
    colors = {"geometric": "tab:blue", "rule": "tab:red", "geometric_crisp": "tab:gray"}
    fig, ax = plt.subplots(2, 2, figsize=(14, 8.5))
    border = rep.get("border")
    # 1. the strategy timeline of every arm (one row each)
    arms = list(series)
    for k, arm in enumerate(arms):
        s = series[arm]
        ax[0][0].scatter(s["t"], [k + 0.8 * (x / (len(STRATEGY_NAMES) - 1) - 0.5) for x in s["strategy"]], s=2,
                         color=colors.get(arm, "k"))
    ax[0][0].set_yticks(range(len(arms)))
    ax[0][0].set_yticklabels(arms)
    for k, arm in enumerate(arms):
        seen = sorted(set(series[arm]["strategy"]))
        for x in seen:
            ax[0][0].text(series[arm]["t"][-1] if series[arm]["t"] else 0, k + 0.8 * (x / (len(STRATEGY_NAMES) - 1) - 0.5),
                          " " + STRATEGY_NAMES[x], fontsize=7, va="center")
    ax[0][0].set_xlabel("path time [s]")
    ax[0][0].set_title("active strategy (largest blend weight) per arm", fontsize=9)

    def shade(a, arm):
        s = series[arm]
        if not border:
            return
        ins = [t for t, d in zip(s["t"], s["d"]) if d is not None and abs(d) <= 0.5 * border["band_m"]]
        if ins:
            a.axvspan(min(ins), max(ins), color="yellow", alpha=0.3, label="fuzzy band (%s)" % arm)
    if "geometric" in series:
        shade(ax[0][0], "geometric")
    # 2. the redundant joint over the line
    for arm in arms:
        ax[0][1].plot(series[arm]["t"], series[arm]["q3"], color=colors.get(arm, "k"), label=arm)
    ax[0][1].set_xlabel("path time [s]")
    ax[0][1].set_ylabel("theta_3 [rad]")
    ax[0][1].legend(fontsize=7)
    ax[0][1].set_title("the redundant joint (Fig. 11b)", fontsize=9)
    # 3. joint-rate set-points near the border (signed distance of the tool to it)
    def border_window(s):  # the samples within two band widths of the border
        return [i for i, d in enumerate(s["d"]) if d is not None and abs(d) <= 2 * border["band_m"]]
    for arm in arms if border else []:
        s = series[arm]
        win = border_window(s)
        for j in range(len(s["qd_sp"])):
            ax[1][0].plot([s["d"][i] * 100 for i in win], [s["qd_sp"][j][i] for i in win], color=colors.get(arm, "k"),
                          lw=0.9, alpha=1.0 if j == 2 else 0.45, label=arm if j == 2 else None)
    if border:
        ax[1][0].axvspan(-50 * border["band_m"], 50 * border["band_m"], color="yellow", alpha=0.3)
    ax[1][0].set_xlabel("tool's distance past the policy border [cm] (band shaded; joint 3 bold)")
    ax[1][0].set_ylabel("commanded joint rates [rad/s]")
    ax[1][0].legend(fontsize=7)
    ax[1][0].set_title("joint velocity at the border", fontsize=9)
    # 4. the second difference of the rates there
    for arm in arms if border else []:
        s = series[arm]
        win = border_window(s)
        b = rep.get(arm, {}).get("border_jerk_rad_s")
        ax[1][1].plot([s["d"][i] * 100 for i in win], [s["jerk"][i] for i in win], color=colors.get(arm, "k"), lw=0.9,
                      label="%s (max in the band %.2e)" % (arm, b or 0))
    if border:
        ax[1][1].axvspan(-50 * border["band_m"], 50 * border["band_m"], color="yellow", alpha=0.3)
    ax[1][1].set_xlabel("tool's distance past the policy border [cm]")
    ax[1][1].set_ylabel("max_i |second difference of qdot_sp,i| [rad/s per cycle]")
    ax[1][1].legend(fontsize=7)
    ax[1][1].set_title("how abruptly the rates change at the border", fontsize=9)
    cmp_ = rep.get("comparison", {}).get("rule_minus_geometric", {})
    fig.suptitle("%s: rule-based vs geometric hierarchy (Lau & Wai 2002 §3-4); rule − geometric: U %+.2f J, "
                 "T %+.4f J, path rms %+.3f mm" % (name, cmp_.get("potential_energy_mean_j") or 0,
                                                    cmp_.get("kinetic_energy_mean_j") or 0,
                                                    cmp_.get("path_rms_mm") or 0), fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(plot_dir, name + ".png"), dpi=90)
    plt.close(fig)
