#!/usr/bin/python3
"""Plot the Monte Carlo distribution of the upper-block measure against the
shoulder-wrist distance, with the chosen shell bounds.

usage: plot_constraint.py HIST.csv OUT.png   (HIST.csv from hubo_montecarlo --hist)
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    if len(sys.argv) != 3:
        sys.stderr.write(__doc__)
        return 2
    src, out = sys.argv[1], sys.argv[2]
    meta = {}
    rows = []
    with open(src) as f:
        for line in f:
            if line.startswith("#"):
                for tok in line[1:].split():
                    if "=" in tok:
                        k, v = tok.split("=", 1)
                        meta[k] = float(v)
                continue
            rows.append([float(x) for x in line.strip().split(",")])
    a = np.array(rows)
    r_lo, r_hi, count = a[:, 0], a[:, 1], a[:, 2]
    p10, p50, pp, mx = a[:, 3], a[:, 4], a[:, 5], a[:, 6]
    hist = a[:, 7:]
    m_range = 0.1
    rc = 0.5 * (r_lo + r_hi)

    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(6.4, 5.2), dpi=80, sharex=True,
                                  gridspec_kw={"height_ratios": [3, 1]})
    dens = hist / np.maximum(count[:, None], 1)
    ax.imshow(np.log10(dens.T + 1e-5), origin="lower", aspect="auto", cmap="Greys",
              extent=[r_lo.min(), r_hi.max(), 0, m_range])
    ax.plot(rc, pp, color="tab:blue", lw=1.5, label="90th percentile per distance bin")
    ax.plot(rc, p50, color="tab:green", lw=1, label="median")
    ax.plot(rc, mx, color="tab:gray", lw=0.8, ls=":", label="max")
    eps = meta.get("epsilon_m3", 0.02)
    ax.axhline(eps, color="tab:red", lw=1, ls="--", label=r"$\varepsilon$ = %g m$^3$" % eps)
    for key, lab in (("r_min_m", "r_min"), ("r_max_m", "r_max")):
        if key in meta:
            ax.axvline(meta[key], color="tab:red", lw=1.5)
            ax.text(meta[key], 0.003, " %s = %.4f m" % (lab, meta[key]), color="tab:red", fontsize=8,
                    ha="left" if lab == "r_min" else "right")
    if "r_stretch_max_m" in meta:
        ax.axvline(meta["r_stretch_max_m"], color="k", lw=0.8, ls=":")
    ax.set_ylim(0, m_range)
    ax.set_ylabel(r"upper-block measure $\sqrt{\det J_C J_C^T}$ (m$^3$)")
    ax.set_title("DRC-HUBO+ right arm, four upper joints: N = %d, seed %d"
                 % (int(meta.get("samples", 0)), int(meta.get("seed", 0))), fontsize=10)
    ax.legend(fontsize=7, loc="upper center")
    ax2.bar(rc, count, width=(r_hi - r_lo), color="tab:gray")
    for key in ("r_min_m", "r_max_m"):
        if key in meta:
            ax2.axvline(meta[key], color="tab:red", lw=1.5)
    ax2.set_xlabel("shoulder-wrist distance r (m)")
    ax2.set_ylabel("samples")
    fig.tight_layout()
    fig.savefig(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
