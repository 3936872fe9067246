#!/usr/bin/python3
"""tests/hil/watch_check.py - the live session (tools/hil --watch, issue 20), headless:

  lau_wai_line --short runs paced in real time (lockstep + armctl --pace) with lcm-spy under Xvfb in
  the run's network namespace; the session (--watch-cmd) publishes a goal with armcmd and waits
  for it on ARM_TRAJ_STATUS (tools/hil --traj-wait). Checked: the goal was accepted (running) and
  completed (done) live, the same in the run's log, the controller counted 2 goals done (the
  scenario's and ours); lcm-spy's own table (SpyProbe) shows every channel of the run decoded
  (Type a type name, Undecodable 0, messages > 0); the screenshot has text in each of those rows'
  Type cells and none in the row below; the run was paced: in the run's log, simulated time
  (ARM_JOINT_STATE's utime) never runs more than 0.25 s ahead of lcm-logger's wall-clock stamps.
Prints PASS:/FAIL: lines; exits 1 on any failure.
"""
import csv
import json
import os
import struct
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import hil_watch  # noqa: E402

BUILD = os.path.abspath(os.environ.get("BUILD", "build"))
FAILS = 0
GOAL = 77
# 0.5 m/s run's end -> 2.8 cm away, 0.05 m/s: about 0.6 s of motion
GOAL_CMD = "armcmd --joints 4 goal --to 0.49,0.29,0.62 --speed 0.05 --id %d" % GOAL


def check(name, ok, detail):
    global FAILS
    print("%s: %s (%s)" % ("PASS" if ok else "FAIL", name, detail))
    if not ok:
        FAILS += 1


def main():
    out = os.path.join(BUILD, "hil-test", "watch")
    session = os.path.join(out, "session.txt")
    os.makedirs(out, exist_ok=True)
    cmd = [os.path.join(ROOT, "tools", "hil"), "--watch", "config/scenarios/lau_wai_line.ini", "--short",
           "--out", out, "--build", BUILD, "--no-plots", "--headless", "--watch-time", "20",
           "--watch-cmd", "%s && tools/hil --traj-wait %d --timeout 30 > %s 2>&1" % (GOAL_CMD, GOAL, session)]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    check("tools/hil --watch ran", r.returncode == 0, "exit %d %s" % (r.returncode, r.stderr.strip()[-400:]))
    if r.returncode != 0:
        return
    rep = json.load(open(os.path.join(out, "report.json")))
    w = rep.get("watch") or {}
    live = open(session).read() if os.path.exists(session) else ""
    check("the session's goal accepted live on ARM_TRAJ_STATUS", "goal %d: running" % GOAL in live,
          live.strip().replace("\n", " | ")[:200])
    check("the session's goal completed live on ARM_TRAJ_STATUS", "goal %d: done" % GOAL in live,
          "exit of the session %s" % w.get("session_exit"))
    check("the controller did the scenario's goal and ours", rep["goals_done"] == 2 and rep["goals_refused"] == 0
          and not rep["faults"], "goals done %s, refused %s, faults %d" %
          (rep["goals_done"], rep["goals_refused"], len(rep["faults"] or [])))
    # the log, independently of the live reader
    csvd = os.path.join(out, "csv")
    os.makedirs(csvd, exist_ok=True)
    subprocess.run([os.path.join(BUILD, "bin", "lcmlog2csv"), os.path.join(out, "run.lcmlog"), csvd],
                   capture_output=True)
    states = set()
    try:
        for row in csv.DictReader(open(os.path.join(csvd, "ARM_TRAJ_STATUS.csv"))):
            if row.get("goal_id") == str(GOAL):
                states.add(row.get("state"))
    except OSError:
        pass
    check("run.lcmlog has goal %d running (1) and done (2) on ARM_TRAJ_STATUS" % GOAL, {"1", "2"} <= states,
          "states %s" % sorted(states))
    # lcm-spy's own table
    ch = w.get("spy_channels") or {}
    want = ["ARM_GOAL", "ARM_JOINT_SETPOINT", "ARM_JOINT_STATE", "ARM_STATUS", "ARM_TRAJ_STATUS"]
    bad = [c for c in want if c not in ch or ch[c]["type"].startswith("??") or ch[c]["undecodable"] != 0
           or ch[c]["messages"] < 1]
    check("lcm-spy's table: every channel of the run decoded (type named, 0 undecodable)",
          not bad and not w.get("spy_undecodable_channels"),
          "; ".join("%s %s %d msgs %d undecodable" % (c, v["type"], v["messages"], v["undecodable"])
                    for c, v in sorted(ch.items())))
    png = os.path.join(out, "spy.png")
    rows = hil_watch.spy_rows(os.path.join(out, "spy_table.tsv")) or []
    inks = hil_watch.screenshot_check(png, rows) if os.path.exists(png) else []
    text_rows = [c for c, v in inks[:-1] if v is not None and v < 0.4]
    below = inks[-1][1] if inks else None
    check("the screenshot shows lcm-spy's rows (text in each Type cell, none below the last)",
          len(rows) >= len(want) and len(text_rows) == len(rows) and below is not None and below > 0.8,
          "%s: %d/%d rows with text, row below: darkest %s" %
          (os.path.relpath(png, ROOT), len(text_rows), len(rows), below))
    # pacing, measured from the log alone: lcm-logger's receive time (wall) against the messages'
    # own utime (simulated) on ARM_JOINT_STATE; unpaced lockstep runs several times faster than that
    lead = sim_lead(os.path.join(out, "run.lcmlog"))
    check("paced in real time: simulated time never more than 0.25 s ahead of the wall clock (from the log)",
          lead is not None and lead[0] <= 0.25 and lead[1] > 1.0,
          "largest lead %.3f s over %.2f s of simulated time; on the bus: max lead %.3f s, max lag %.3f s" %
          ((lead or (-1, -1))[0], (lead or (-1, -1))[1], w.get("paced_max_lead_s") or 0, w.get("paced_max_lag_s") or 0))


def sim_lead(log):
    """(largest (simulated - wall) time since the first ARM_JOINT_STATE message of an LCM log,
    simulated seconds covered), None without such messages."""
    first, lead, span = None, None, 0.0
    with open(log, "rb") as fh:
        while True:
            h = fh.read(28)
            if len(h) < 28:
                break
            _, _, ts, cl, dl = struct.unpack(">IqqII", h)
            ch = fh.read(cl)
            data = fh.read(dl)
            if ch != b"ARM_JOINT_STATE" or len(data) < 16:
                continue
            ut = struct.unpack(">q", data[8:16])[0]
            if first is None:
                first = (ts, ut)
            d = (ut - first[1]) / 1e6 - (ts - first[0]) / 1e6
            lead = d if lead is None else max(lead, d)
            span = (ut - first[1]) / 1e6
    return None if lead is None else (lead, span)

if __name__ == "__main__":
    main()
    sys.exit(1 if FAILS else 0)
