#!/usr/bin/env python3
"""tools/docs_figures.py - the figures of the docs' result tables, written from the runs' reports.

The tables of docs/hil.md and docs/humanoid.md that hold measured numbers sit between markers

    <!-- figures: NAME -->
    ...generated...
    <!-- /figures -->

and this script rewrites what is between them from the reports (`make docs-figures` runs the
experiments first, then this). A block whose report is missing is left as it is and named on
stderr (exit 1 with --strict).

  docs_figures.py [--build DIR] [--check] [--strict]
    --build DIR  where the reports are (default $BUILD or build): DIR/docs-figures/hil/<run>/report.json,
                 DIR/docs-figures/hubo_debris_singular/report.json, DIR/docs-figures/hubo_debris/report.json
    --check      change nothing; exit 1 if a block differs from what the reports give

Blocks:
  hil_runs              docs/hil.md: one row per HIL run (path, ground truth, speed, singularity, strategies)
  hubo_debris_singular  docs/humanoid.md: the singularity experiment (outcomes, rates, near-singular cycles)
  hubo_debris_singular_react  docs/humanoid.md: the same, variant react (DIR/docs-figures/hubo_debris_singular_react)
  hubo_debris           docs/humanoid.md: the reach-extension comparison (outcomes, second attempts)
  lau_wai_hierarchies   docs/hil.md: the rule-based against the geometric hierarchy, and the crisp border
                        (DIR/docs-figures/lau_wai_hierarchies/report.json, tools/hil_compare.py)
"""
import argparse
import json
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# the runs of the hil_runs table, in order (the run folder names tools/hil gives them)
HIL_RUNS = [
    "lau_wai_line-fast_closed", "lau_wai_line-fast_open", "lau_wai_line-slow_closed", "lau_wai_line-slow_open",
    "lau_wai_sine", "lau_wai_policies", "wam7_square_singular_approach-fixed",
    "wam7_square_singular_approach-hierarchy", "wam7_escapable_wrist-fixed", "wam7_escapable_wrist-hierarchy",
]


def load(path):
    try:
        with open(path) as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return None


def f(x, fmt):
    return "–" if x is None else fmt % x


def hil_runs(build):
    rows = ["| run | status | path rms / max (mm) | ground truth max (mm) | max q̇/q̇max | needed q̇/q̇max | "
            "min path scale | min w (m³) | min det J_sq | escapable events | strategy share | faults |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    n = 0
    for run in HIL_RUNS:
        r = load(os.path.join(build, "docs-figures", "hil", run, "report.json"))
        if r is None:
            continue
        n += 1
        share = sorted((r.get("strategy_share") or {}).items(), key=lambda kv: -kv[1])
        sh = ", ".join("%s %.0f %%" % (k, 100 * v) for k, v in share if v >= 0.01) or "–"
        faults = [x for x in (r.get("faults") or []) if x.get("severity", 1) > 0]
        fl = "; ".join(x["name"] for x in faults) if faults else "0"
        rows.append("| %s | %s | %s / %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            run, r.get("status"), f(r.get("path_rms_mm"), "%.3f"), f(r.get("path_max_mm"), "%.3f"),
            f(r.get("ground_truth_path_max_mm"), "%.3f"), f(r.get("max_joint_velocity_ratio"), "%.2f"),
            f(r.get("max_unscaled_velocity_ratio"), "%.2f"), f(r.get("min_path_scale"), "%.2f"),
            f(r.get("min_manipulability"), "%.2g"), f(r.get("min_det_square"), "%.2g"),
            (r.get("singularity_events") or {}).get("escapable", "–"), sh, fl))
    return "\n".join(rows) if n else None


def debris_singular(build, sub="hubo_debris_singular"):
    r = load(os.path.join(build, "docs-figures", sub, "report.json"))
    if r is None:
        return None
    o = r["outcomes"]
    nc = r.get("near_cycles") or {}
    lines = ["| | targets | ok | singular | failed | not run | cycles near an inescapable / escapable singularity |",
             "|---|---|---|---|---|---|---|"]
    for key, label in (("baseline", "arm only (pelvis fixed)"), ("pelvis", "with the pelvis optimisation")):
        c = o[key]
        nr = sum(1 for x in r.get("not_run", []) if x["pelvis"] == ("fixed" if key == "baseline" else "optimise"))
        lines.append("| %s | %d | %d | %d | %d | %d | %d / %d |" % (
            label, sum(c.values()), c["ok"], c["singular"], c["failed"], nr,
            (nc.get(key) or {}).get("inescapable", 0), (nc.get(key) or {}).get("escapable", 0)))
    piles = len({p["pile"] for p in r.get("piles", [])})
    lines.append("")
    def upper(key):
        v = [x["min_upper_arm_m3"] for x in r["reaches"][key] if x["run"]]
        return (min(v), sum(v) / len(v)) if v else (0.0, 0.0)

    (pmin, pmean), (bmin, bmean) = upper("pelvis"), upper("baseline")
    lines.append("%d targets over %d piles: `success_rate` %.2f, `singular_rate` %.2f; arm only "
                 "`baseline_singular_rate` %.2f, `baseline_failed_at_singularity` %d (of its %d failures), "
                 "`baseline_unreachable_rate` %.2f; `targets_not_run` %d; fault recoveries %d; pelvis re-solves "
                 "during a reach %d. Least upper-arm measure along a reach: with the pelvis %.4f m³ at least "
                 "(mean %.4f), the arm alone %.4f (mean %.4f); the singular threshold is 0.005 m³." % (
                     r["targets"], piles, r["success_rate"] or 0, r.get("singular_rate") or 0,
                     r.get("baseline_singular_rate") or 0, r.get("baseline_failed_at_singularity", 0),
                     o["baseline"]["failed"], r.get("baseline_unreachable_rate") or 0,
                     r.get("targets_not_run", 0), r.get("recoveries", 0), r.get("react_moves", 0),
                     pmin, pmean, bmin, bmean))
    return "\n".join(lines)


def debris_reach(build):
    r = load(os.path.join(build, "docs-figures", "hubo_debris", "report.json"))
    if r is None:
        return None
    o = r["outcomes"]
    lines = ["| | ok | singular | failed | not run | second attempts |", "|---|---|---|---|---|---|"]
    for key, label in (("baseline", "arm only (pelvis fixed)"), ("pelvis", "with the pelvis optimisation")):
        c = o[key]
        rs = r["reaches"][key]
        lines.append("| %s | %d | %d | %d | %d | %d |" % (
            label, c["ok"], c["singular"], c["failed"], sum(1 for x in rs if not x["run"]),
            sum(1 for x in rs if x.get("attempts", 1) > 1)))
    lines.append("")
    lines.append("`success_rate` = %.2f, `baseline_success_rate` = %.2f." % (
        r["success_rate"] or 0, r["baseline_success_rate"] or 0))
    return "\n".join(lines)


def hierarchies(build):
    r = load(os.path.join(build, "docs-figures", "lau_wai_hierarchies", "report.json"))
    if r is None:
        return None
    lines = ["| arm | status | path rms / max (mm) | max q̇/q̇max | strategy share | U mean (J) | T mean / max (J) | "
             "actuator work (J) | θ3 travel (rad) | look-ahead kinematics passes per cycle | cycles in the band | "
             "max abs(Δq̇) in the band (rad/s) | max abs(Δ²q̇) in the band (rad/s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for arm in r["arms"]:
        a = r[arm]
        share = sorted((a.get("strategy_share") or {}).items(), key=lambda kv: -kv[1])
        sh = ", ".join("%s %.0f %%" % (k, 100 * v) for k, v in share if v >= 0.01) or "–"
        lines.append("| %s | %s | %s / %s | %s | %s | %s | %s / %s | %s | %s | %s | %s | %s | %s |" % (
            arm, a.get("status"), f(a.get("path_rms_mm"), "%.3f"), f(a.get("path_max_mm"), "%.3f"),
            f(a.get("max_joint_velocity_ratio"), "%.2f"), sh, f(a.get("potential_energy_mean_j"), "%.2f"),
            f(a.get("kinetic_energy_mean_j"), "%.4f"), f(a.get("kinetic_energy_max_j"), "%.3f"),
            f(a.get("actuator_work_j"), "%.2f"), f(a.get("theta3_travel_rad"), "%.2f"),
            f(a.get("hierarchy_kinematics_passes_per_cycle"), "%.2f"), a.get("border_band_cycles", "–"),
            f(a.get("border_velocity_jump_rad_s"), "%.4f"), f(a.get("border_jerk_rad_s"), "%.2e")))
    c = r.get("comparison", {})
    d = c.get("rule_minus_geometric", {})
    q = c.get("rule_over_geometric", {})
    lines.append("")
    lines.append("Rule − geometric: U mean %s J, T mean ×%s, actuator work ×%s, path rms %s mm; fuzzy / crisp "
                 "border: max abs(Δ²q̇) ×%s, max abs(Δq̇) ×%s." % (
                     f(d.get("potential_energy_mean_j"), "%+.2f"), f(q.get("kinetic_energy_mean_j"), "%.2f"),
                     f(q.get("actuator_work_j"), "%.2f"), f(d.get("path_rms_mm"), "%+.3f"),
                     f(c.get("fuzzy_over_crisp_border_jerk"), "%.2f"),
                     f(c.get("fuzzy_over_crisp_border_velocity_jump"), "%.2f")))
    return "\n".join(lines)


BLOCKS = {"hil_runs": ("docs/hil.md", hil_runs), "lau_wai_hierarchies": ("docs/hil.md", hierarchies), "hubo_debris_singular": ("docs/humanoid.md", debris_singular),
          "hubo_debris_singular_react": ("docs/humanoid.md",
                                         lambda b: debris_singular(b, "hubo_debris_singular_react")),
          "hubo_debris": ("docs/humanoid.md", debris_reach)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.environ.get("BUILD", "build"))
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--strict", action="store_true")
    a = ap.parse_args()
    bad = 0
    texts = {}
    for name, (doc, fn) in BLOCKS.items():
        path = os.path.join(ROOT, doc)
        text = texts.get(path) or open(path, encoding="utf-8").read()
        pat = re.compile(r"(<!-- figures: %s -->\n)(.*?)(<!-- /figures -->)" % re.escape(name), re.S)
        m = pat.search(text)
        if m is None:
            print("docs_figures: %s has no block %s" % (doc, name), file=sys.stderr)
            bad += 1
            continue
        body = fn(a.build)
        if body is None:
            print("docs_figures: %s: no report under %s (left as it is)" % (name, a.build), file=sys.stderr)
            bad += a.strict
            continue
        new = body.rstrip("\n") + "\n"
        if m.group(2) != new:
            if a.check:
                print("docs_figures: %s in %s differs from the reports" % (name, doc), file=sys.stderr)
                bad += 1
            text = text[:m.start(2)] + new + text[m.end(2):]
        texts[path] = text
    if not a.check:
        for path, text in texts.items():
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(text)
            print("docs_figures: wrote %s" % os.path.relpath(path, ROOT))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
