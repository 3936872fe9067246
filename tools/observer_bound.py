#!/usr/bin/python3
"""tools/observer_bound.py --run DIR [--robot FILE] - how well ANY estimator of the external joint torque
could do on a contact, from the encoders alone (docs/obstacles.md §5, "How much the shipped encoders can
tell"; issue 17's ext_torque_err_rms_nm).

DIR is an in-process run's folder (tools/hil --transport inproc: truth.csv, the simulator's ground truth
per period). For the joint the contact loads most:
  - its effective inertia M_jj at the first contact's configuration (armkin: the links' and the rotors'),
  - its position noise: each motor quantised to 2 pi / CTS, through the robot file's [transmission]
    (q = inverse(j2mp) . theta): sigma_q = sqrt(sum_m (inv_jm * 2 pi / CTS_m)^2 / 12),
  - sigma_tau(n): the standard deviation of the least-squares estimate of a torque step whose instant is
    KNOWN, from n periods of positions after it and --history periods before (offset, rate and
    acceleration fitted too): an ideal estimator, better than any causal one that must also find the
    instant,
  - n_needed: the fewest periods with sigma_tau <= --target (N*m),
  - delay_rms_nm[d]: what a pure delay of d periods of an otherwise EXACT estimate costs on this run's
    truth, RMS over the joints and the contact periods (the run's ext_torque_err_rms_nm definition).
delay_rms_nm at n_needed is then about the least RMS error an estimator can have on this contact.
Prints a table and writes DIR/observer_bound.json.
"""
import argparse
import csv
import json
import math
import os
import re
import subprocess
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def ini_values(path, section, key):
    """The comma-separated numbers of key in [section] of an INI file (comments after ';' or '#')."""
    sec = None
    for raw in open(path):
        line = re.split(r"[;#]", raw, 1)[0].strip()
        m = re.match(r"^\[(.+)\]$", line)
        if m:
            sec = m.group(1).strip()
        elif sec == section and "=" in line:
            k, v = (x.strip() for x in line.split("=", 1))
            if k == key:
                return [float(x) for x in v.split(",")]
    raise SystemExit("observer_bound: %s has no [%s] %s" % (path, section, key))


def sigma_tau(n, history, sigma_q, period_s, inertia):
    """The LS standard deviation (N*m) of a torque step's size from n periods after it (see the top)."""
    rows = []
    for i in range(-history + 1, n + 1):
        t = i * period_s
        rows.append([1.0, t, 0.5 * t * t, 0.5 * max(t, 0.0) ** 2])
    x = np.array(rows)
    cov = np.linalg.inv(x.T @ x)
    return inertia * sigma_q * math.sqrt(cov[3, 3])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--run", required=True, help="an in-process run's folder (truth.csv)")
    ap.add_argument("--robot", help="robot file (default: the run's scenario.ini robot)")
    ap.add_argument("--armkin", default=os.path.join(ROOT, "build", "bin", "armkin"))
    ap.add_argument("--target", type=float, default=0.5, help="N*m (issue 17's bar)")
    ap.add_argument("--history", type=int, default=50, help="periods of positions before the step")
    ap.add_argument("--max-delay", type=int, default=8)
    a = ap.parse_args()
    robot = a.robot
    if robot is None:
        for raw in open(os.path.join(a.run, "scenario.ini")):
            m = re.match(r"^\s*robot\s*=\s*([^;#\s]+)", raw)
            if m:
                robot = m.group(1)
        if robot is None:
            raise SystemExit("observer_bound: no robot in %s/scenario.ini: give --robot" % a.run)
        robot = robot if os.path.isabs(robot) else os.path.join(ROOT, robot)
    gt = list(csv.DictReader(open(os.path.join(a.run, "truth.csv"))))
    n = sum(1 for c in gt[0] if re.match(r"^tau_ext\d+$", c))
    contact = [float(r["contact"]) > 0 for r in gt]
    if not any(contact):
        raise SystemExit("observer_bound: no contact in %s/truth.csv" % a.run)
    tau = [[float(r["tau_ext%d" % (j + 1)]) for j in range(n)] for r in gt]
    period = float(gt[1]["t_s"]) - float(gt[0]["t_s"])
    onset = contact.index(True)
    joint = max(range(n), key=lambda j: max(abs(tau[k][j]) for k in range(len(gt)) if contact[k]))
    q = ",".join(gt[onset]["q%d" % (j + 1)] for j in range(n))
    kin = json.loads(subprocess.run([a.armkin, "--robot", robot, "--q", q], check=True, capture_output=True,
                                    text=True).stdout)
    inertia = kin["mass_matrix_kgm2"][joint][joint]
    j2mp = np.array([ini_values(robot, "transmission", "j2mp_row%d" % (m + 1)) for m in range(n)])
    cts = ini_values(robot, "transmission", "cts_counts_per_rev")
    inv = np.linalg.inv(j2mp)
    sigma_q = math.sqrt(sum((inv[joint][m] * 2 * math.pi / cts[m]) ** 2 / 12.0 for m in range(n)))
    sig = {k: sigma_tau(k, a.history, sigma_q, period, inertia) for k in range(1, 9)}
    needed = next((k for k in sorted(sig) if sig[k] <= a.target), None)
    delay = {}
    for d in range(0, a.max_delay + 1):
        sq = cyc = 0
        for k in range(len(gt)):
            if contact[k]:
                prev = tau[k - d] if k - d >= 0 else [0.0] * n
                sq += sum((tau[k][j] - prev[j]) ** 2 for j in range(n))
                cyc += 1
        delay[d] = math.sqrt(sq / (cyc * n))
    out = {"run": a.run, "robot": os.path.relpath(robot, ROOT), "joint": joint + 1, "period_s": period,
           "inertia_kgm2": inertia, "sigma_q_rad": sigma_q, "history_periods": a.history,
           "sigma_tau_nm": {str(k): v for k, v in sig.items()}, "target_nm": a.target, "n_needed": needed,
           "delay_rms_nm": {str(d): v for d, v in delay.items()},
           "bound_rms_nm": delay.get(needed) if needed is not None else None,
           "contact_periods": sum(contact), "tau_ext_max_nm": max(abs(tau[k][joint]) for k in range(len(gt))
                                                                if contact[k])}
    json.dump(out, open(os.path.join(a.run, "observer_bound.json"), "w"), indent=1)
    print("observer_bound: %s, joint %d: M %.3f kg*m^2, sigma_q %.3g rad (CTS %s), %d contact periods, "
          "|tau_ext| up to %.1f N*m" % (out["robot"], joint + 1, inertia, sigma_q,
                                         "/".join("%d" % c for c in sorted(set(cts))), out["contact_periods"],
                                         out["tau_ext_max_nm"]))
    print("  periods after a step      " + " ".join("%6d" % k for k in sorted(sig)))
    print("  sigma_tau (N*m, ideal LS) " + " ".join("%6.2f" % sig[k] for k in sorted(sig)))
    print("  pure delay d (periods)    " + " ".join("%6d" % d for d in sorted(delay)))
    print("  its RMS cost (N*m)        " + " ".join("%6.2f" % delay[d] for d in sorted(delay)))
    print("  sigma_tau <= %.2f N*m after %s periods: an estimate that late costs %s N*m RMS on this contact" %
          (a.target, needed, "%.2f" % out["bound_rms_nm"] if needed is not None else "?"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
