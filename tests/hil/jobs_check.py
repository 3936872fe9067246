#!/usr/bin/python3
"""tests/hil/jobs_check.py - tools/hil --jobs N (issue 20): the short hubo_debris (2 piles x 4
targets, 4 lockstep runs in-process) serially and with --jobs 2 gives identical report.json,
ctl.json and sim.json files in every run folder and the experiment's report.json, except the
wall-clock timing keys (TIMING below) and start-up's frame counts (STARTUP). Also: the figures are not trivially equal (the reports hold
real numbers), and --jobs 0 is refused. Prints PASS:/FAIL: lines; exits 1 on any failure.
"""
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.path.abspath(os.environ.get("BUILD", "build"))
# measured on the wall clock: differ from run to run whatever the jobs
TIMING = {"wall_s", "period_min_us", "period_mean_us", "period_max_us", "period_p99_us", "jitter_p99_us",
          "jitter_max_us", "compute_max_us", "opt_time_us", "opt_time_us_mean", "opt_time_us_max"}
# in-process: the robot thread's count of CAN frames read and its world steps once included or not the
# controller's last safe-hold frames, sent just before the thread is stopped (a shutdown race: +-1 step,
# +-4 frames, seen in make test); the thread now answers every frame on the bus before it ends
# (sim_node_drain), so nothing here is excepted any more
SHUTDOWN_RACE = set()
# start-up runs on the wall clock (per-ID scan timeouts, retries, wait-for-idle polls): its frame
# counts follow the host's load; the stepped run's counts and bus load (sim_node.c) do not
STARTUP = {"sim_startup_frames_rx", "sim_startup_frames_tx"}
SKIP = TIMING | SHUTDOWN_RACE | STARTUP
FAILS = 0


def check(name, ok, detail):
    global FAILS
    print("%s: %s (%s)" % ("PASS" if ok else "FAIL", name, detail))
    if not ok:
        FAILS += 1


def diff(a, b, path, out):
    """Paths where a and b differ, timing keys skipped."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in SKIP:
                diff(a.get(k), b.get(k), path + "." + k, out)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            diff(x, y, "%s[%d]" % (path, i), out)
    elif a != b:
        out.append(path)


def run(out, jobs):
    t0 = time.time()
    r = subprocess.run([os.path.join(ROOT, "tools", "hil"), "config/scenarios/hubo_debris.ini", "--short",
                        "--transport", "inproc", "--out", out, "--build", BUILD, "--quiet", "--no-plots",
                        "--jobs", str(jobs)], cwd=ROOT, capture_output=True, text=True)
    check("tools/hil --jobs %d ran" % jobs, r.returncode == 0, "exit %d, %.1f s %s" %
          (r.returncode, time.time() - t0, r.stderr.strip()[-300:] if r.returncode else ""))
    return time.time() - t0


def main():
    a, b = os.path.join(BUILD, "hil-test", "jobs-1"), os.path.join(BUILD, "hil-test", "jobs-2")
    ta, tb = run(a, 1), run(b, 2)
    files, diffs, numbers = 0, [], 0
    for root, _, names in os.walk(a):
        for n in names:
            if n not in ("report.json", "ctl.json", "sim.json"):
                continue
            pa = os.path.join(root, n)
            pb = os.path.join(b, os.path.relpath(pa, a))
            if not os.path.exists(pb):
                diffs.append(os.path.relpath(pb, b) + " missing")
                continue
            ja, jb = json.load(open(pa)), json.load(open(pb))
            d = []
            diff(ja, jb, "", d)
            diffs += ["%s%s" % (os.path.relpath(pa, a), p) for p in d]
            files += 1
            numbers += sum(1 for k, v in ja.items() if isinstance(v, float) and k not in TIMING)
    check("the same reports serially and with --jobs 2 (timing keys and start-up frame counts excepted)", files >= 9 and not diffs,
          "%d files compared, %d float figures at top level, differences: %s" %
          (files, numbers, ", ".join(diffs[:8]) or "none"))
    rep = json.load(open(os.path.join(b, "report.json")))
    check("the experiment's figures are real", rep["targets"] == 8 and rep["success_rate"] is not None,
          "targets %s, success %s, baseline %s" % (rep["targets"], rep["success_rate"], rep["baseline_success_rate"]))
    print("INFO: wall time serial %.1f s, --jobs 2 %.1f s (ratio %.2f; the machine is shared)" % (ta, tb, tb / ta))
    r = subprocess.run([os.path.join(ROOT, "tools", "hil"), "x.ini", "--out", "y", "--jobs", "0"], cwd=ROOT,
                       capture_output=True, text=True)
    check("--jobs 0 refused with its description", r.returncode == 2 and "--jobs N" in r.stderr,
          r.stderr.strip().replace("\n", " | "))


if __name__ == "__main__":
    main()
    sys.exit(1 if FAILS else 0)
