#!/usr/bin/python3
"""Plot the debris-reaching experiment (hubo_reach output).

usage: plot_reach.py DIR OUT.png   (DIR holds reaches.csv and summary.json)
"""
import csv
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 3:
        sys.stderr.write(__doc__)
        return 2
    d, out = sys.argv[1], sys.argv[2]
    rows = list(csv.DictReader(open(d + "/reaches.csv")))
    summ = json.load(open(d + "/summary.json"))
    modes = ("baseline", "pelvis")
    labels = {"baseline": "arm only (fixed pelvis)", "pelvis": "with pelvis optimisation"}
    colors = {"ok": "tab:green", "singular": "tab:orange", "failed": "tab:red"}

    fig, axs = plt.subplots(1, 3, figsize=(12, 3.8), dpi=80)
    ax = axs[0]
    bottom = [0, 0]
    for oc in ("ok", "singular", "failed"):
        v = [sum(1 for r in rows if r["mode"] == m and r["outcome"] == oc) for m in modes]
        ax.bar([0, 1], v, bottom=bottom, color=colors[oc], label=oc)
        bottom = [b + x for b, x in zip(bottom, v)]
    ax.set_xticks([0, 1])
    ax.set_xticklabels(["arm only", "pelvis opt."])
    ax.set_ylabel("reaches (of %d targets)" % summ["targets"])
    ax.set_title("success %.0f %% vs baseline %.0f %%" % (100 * summ["success_rate"],
                                                         100 * summ["baseline_success_rate"]), fontsize=10)
    ax.legend(fontsize=8)

    ax = axs[1]
    for m, mk in (("baseline", "x"), ("pelvis", "o")):
        for oc in ("ok", "singular", "failed"):
            pts = [(float(r["r_final_m"]), float(r["min_upper_arm_m3"])) for r in rows
                   if r["mode"] == m and r["outcome"] == oc]
            if pts:
                ax.scatter([p[0] for p in pts], [p[1] for p in pts], marker=mk, s=14, color=colors[oc],
                           facecolors="none" if mk == "o" else None,
                           label="%s: %s" % ("arm only" if m == "baseline" else "pelvis", oc))
    c = summ["constraint"]
    ax.axvline(c["r_max_m"], color="k", lw=1, ls="--")
    ax.text(c["r_max_m"], ax.get_ylim()[1] * 0.95, " r_max %.4f" % c["r_max_m"], fontsize=7)
    ax.axhline(summ["epsilon_m3"], color="gray", lw=0.8, ls=":")
    ax.set_xlabel("shoulder-wrist distance of the target at the reaching pelvis (m)")
    ax.set_ylabel("min upper-arm measure along the reach (m$^3$)")
    ax.set_title("inescapable singularity = the stretch (r > r_max)", fontsize=10)
    ax.legend(fontsize=6, loc="lower left")

    ax = axs[2]
    sh = [float(r["shoulder_shift_m"]) for r in rows if r["mode"] == "pelvis"]
    moved = [x for x in sh if x > 0]
    ax.hist(moved, bins=20, color="tab:blue")
    ax.set_xlabel("shoulder displacement by the pelvis (m)")
    ax.set_ylabel("targets")
    ax.set_title("pelvis moved for %d of %d; solve %.1f us mean" % (len(moved), len(sh),
                                                                      summ["pelvis"]["mean_opt_time_us"]),
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
