#!/usr/bin/env bash
# lcm-logger records a synthetic run (lcm_synth: lcm_link's publisher thread
# fed by a fake control loop), lcmlog2csv turns the log into CSVs that must
# reproduce exactly the values published, and plot_run.py draws them.
# Run inside tools/netns-run. Output stays in $BUILD/lcm-run for a person to see.
set -uo pipefail
B=${BUILD:-build}
out="$B/lcm-run"
rm -rf "$out" && mkdir -p "$out"
pass() { echo "PASS: $*"; }
fail() { echo "FAIL: $*"; }

# Debian's lcm-logger (LCM 1.3.1) keeps LCM's default subscription queue of 30
# messages: when its handler thread is starved for ~60 ms on a loaded host, LCM
# drops the excess in user space (the kernel counters below show every datagram
# delivered). A higher priority keeps that rare; the check allows 2 %.
nice -n -10 tools/record -q -f "$out/run.lcmlog" >"$out/logger.txt" 2>&1 &
logger=$!
trap 'kill $logger 2>/dev/null || true' EXIT
sleep 0.5
if "$B/bin/lcm_synth" --no-setpoints --expect "$out" >"$out/synth.txt"; then
    pass "lcm_synth ran: $(cat "$out/synth.txt")"
else
    fail "lcm_synth exited non-zero"
fi
sleep 0.5
kill -INT $logger; wait $logger 2>/dev/null
trap - EXIT
# UDP counters of this namespace: RcvbufErrors > 0 means the logger fell behind
awk '/^Udp:/ { if (!h) { split($0, k); h = 1 } else { for (i = 2; i <= NF; i++) printf "%s=%s ", k[i], $i; print "" } }' /proc/net/snmp | sed 's/^/udp: /'
[ -s "$out/run.lcmlog" ] && pass "lcm-logger wrote $(stat -c %s "$out/run.lcmlog") bytes" || fail "no log written"

if "$B/bin/lcmlog2csv" "$out/run.lcmlog" "$out/csv" >"$out/lcmlog2csv.txt"; then
    pass "lcmlog2csv read the log"
    cat "$out/lcmlog2csv.txt"
else
    fail "lcmlog2csv failed"; cat "$out/lcmlog2csv.txt"
fi

python3 - "$out" <<'PY'
import csv, sys, os
out = sys.argv[1]
def rows(p):
    with open(p, newline="") as f:
        return list(csv.DictReader(f))
ok = True
def check(cond, msg):
    global ok
    print(("PASS: " if cond else "FAIL: ") + msg)
    ok = ok and cond
exp = {}
for l in open(os.path.join(out, "ARM_JOINT_STATE.expected.csv")):
    e = l.rstrip("\n").split(",")
    exp[int(e[1])] = e
got = rows(os.path.join(out, "csv", "ARM_JOINT_STATE.csv"))
# UDP on a loaded host may lose a few datagrams in the logger; every value that
# arrived must be exactly what was published, and losses must stay rare.
lost = len(exp) - len(got)
check(len(exp) > 1000 and 0 <= lost <= len(exp) // 50,
      "joint state: %d published, %d in the log (%d lost, at most 2 %% allowed)" % (len(exp), len(got), lost))
mism = 0
for g in got:
    e = exp.get(int(g["cycle"]))
    n = int(g["n_joints"])
    vals = [g["utime"], g["cycle"], g["n_joints"]] + [g["position_rad_%d" % j] for j in range(n)] + \
           [g["velocity_rad_s_%d" % j] for j in range(n)]
    # exact: %.17g on both sides, compared as the doubles they denote
    if e is None or [float(v) for v in vals] != [float(v) for v in e]:
        mism += 1
check(mism == 0 and len(got) > 0, "joint state values identical to the published ones (%d mismatching rows)" % mism)
st = rows(os.path.join(out, "csv", "ARM_STATUS.csv"))
check(len(st) >= len(exp) / 10 * 0.95, "status: %d rows for %d cycles (50 Hz of 500 Hz)" % (len(st), len(exp)))
check(all(r["robot"] == "wam4 (lcm_synth)" and r["state"] == "2" and r["strategy.n_strategies"] == "6" for r in st),
      "status fields decoded (robot, state, strategy)")
cyc = [int(r["cycle"]) for r in st]
ut = [int(r["utime"]) for r in st]
check(all(c % 10 == 0 for c in cyc), "status only on every 10th cycle")
check(all((ut[i + 1] - ut[i]) == (cyc[i + 1] - cyc[i]) * 2000 for i in range(len(st) - 1)),
      "status utime advances 2 ms per cycle: 20 ms = 50 Hz of simulated time")
lt = [float(r["log_utime"]) for r in st]
if len(lt) > 10:
    dl = (lt[-1] - lt[0]) / (cyc[-1] - cyc[0]) * 10 * 1e-6
    check(abs(dl - 0.020) < 0.004, "status received every %.4f s of wall time (paced at real time)" % dl)
for ch in ("ARM_TRAJ_STATUS", "SIM_GROUND_TRUTH", "ARM_SCENE", "ARM_FAULT"):
    p = os.path.join(out, "csv", ch + ".csv")
    check(os.path.exists(p) and len(rows(p)) >= 1, "%s.csv has rows" % ch)
sys.exit(0 if ok else 1)
PY

if tools/plot_run.py "$out/csv" --out "$out/plots" --robot config/robots/wam4.ini \
        --title "lcm_synth (synthetic)" >"$out/plot.txt" 2>&1; then
    for f in tool_path joint_angles joint_velocities strategy singularity arm_3d; do
        s=$(stat -c %s "$out/plots/$f.png" 2>/dev/null || echo 0)
        [ "$s" -gt 20000 ] && pass "plot $f.png ($s bytes)" || fail "plot $f.png missing or empty ($s bytes)"
    done
else
    fail "plot_run.py failed"; cat "$out/plot.txt"
fi
