#!/usr/bin/env python3
"""The real-time loop against the machine's own floor (issue 8), for make bench.

For each rate (1 kHz, 500 Hz): cyclictest (rt-tests: one SCHED_FIFO 80 thread waking on an absolute
timer, mlockall, cpu_dma_latency 0 - the standard test of what the kernel and the machine give), then
armctl's real-time loop on rt_hold_wam7 with the in-process robot (make rt-timing's run), back to back,
SECONDS each. Writes one flat JSON fragment (tools/bench-merge) and prints both side by side.

usage: bench_rt.py BUILD_DIR OUT.json [SECONDS]
"""
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def cyclictest(period_us, seconds):
    """Wake-up latency of cyclictest (µs): p99, max, and wake-ups later than one period (a loop doing no
    work would have overrun)."""
    loops = int(seconds * 1e6 / period_us)
    with tempfile.NamedTemporaryFile(suffix=".hist") as h:
        subprocess.run(["cyclictest", "-m", "-p", "80", "-i", str(period_us), "-l", str(loops), "-q",
                        "-h", "20000", "--histfile=" + h.name], check=True, capture_output=True)
        hist = {}
        for line in open(h.name):
            if line.startswith("#") or not line.strip():
                continue
            us, n = line.split()[:2]
            if int(n):
                hist[int(us)] = int(n)
    total = sum(hist.values())
    acc, p99 = 0, None
    for us in sorted(hist):
        acc += hist[us]
        if p99 is None and acc >= 0.99 * total:
            p99 = us
    return {"p99_us": p99, "max_us": max(hist), "late": sum(n for us, n in hist.items() if us > period_us)}


def armctl(build, rate, seconds):
    with tempfile.NamedTemporaryFile(suffix=".json") as s:
        r = subprocess.run([os.path.join(build, "bin", "armctl"), "--scenario", "config/scenarios/rt_hold_wam7.ini",
                            "--can", "inproc", "--no-lcm", "--mode", "realtime", "--rate", str(rate), "--duration",
                            str(seconds), "--summary", s.name, "--quiet"], cwd=ROOT, capture_output=True, text=True)
        try:
            return json.load(open(s.name))
        except ValueError:
            sys.exit("bench-rt: armctl wrote no summary: " + r.stderr.strip()[-300:])


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    build, out = sys.argv[1], sys.argv[2]
    seconds = float(sys.argv[3]) if len(sys.argv) > 3 else 10.0
    res = {"rt_bench_seconds": seconds, "rt_load_avg_1min": os.getloadavg()[0]}
    for rate in (1000, 500):
        period_us = 1000000 // rate
        c = cyclictest(period_us, seconds)
        a = armctl(build, rate, seconds)
        k = "rt_%dhz_" % rate
        res[k + "cyclictest_p99_us"] = c["p99_us"]
        res[k + "cyclictest_max_us"] = c["max_us"]
        res[k + "cyclictest_late_wakeups"] = c["late"]
        res[k + "armctl_jitter_p99_us"] = a["jitter_p99_us"]
        res[k + "armctl_jitter_max_us"] = round(a["jitter_max_us"], 1)
        res[k + "armctl_overruns"] = a["overruns"]
        res[k + "armctl_missed_releases"] = a.get("missed_releases", 0)
        res[k + "armctl_cycles"] = a["cycles"]
        print("bench-rt %4d Hz, %g s: cyclictest p99 %s us, max %s us, %d wake-ups later than a period | armctl "
              "jitter p99 %.0f us, max %.0f us, overruns %d (%d releases skipped), %d cycles, %s" %
              (rate, seconds, c["p99_us"], c["max_us"], c["late"], a["jitter_p99_us"], a["jitter_max_us"],
               a["overruns"], a.get("missed_releases", 0), a["cycles"], a["status"]))
    with open(out, "w") as f:
        json.dump(res, f, indent=2, sort_keys=True)
        f.write("\n")


if __name__ == "__main__":
    main()
