#!/usr/bin/env bash
# tests/hil/host_stall.sh [SCENARIO] - host stalls in real time (docs/faults.md "Host stalls"): the
# in-process robot (armhil --can inproc, ASan build unless FAULT_ASAN=0) runs the scenario's line on
# the wall clock three times:
#   pause   the whole process stopped host_pauses times for host_pause_s (SIGSTOP .. SIGCONT, as a
#           hypervisor's steal stops both threads): the line completes, no fault, the stalls measured
#   stall   the control thread alone asleep ctl_stall_s once at start_s (--fault): completes, no fault
#   long    the same for 0.08 s, past stall_fault_s: a stall fault that names the span
# Fails if a pause was not seen (the check would not be testing anything).
set -uo pipefail
: "${BUILD:?set BUILD}"
scn="${1:-config/scenarios/fault_host_stall.ini}"
out="$BUILD/hil-test/host-stall"
rm -rf "$out" && mkdir -p "$out"
bin="$BUILD/asan/bin"; [ "${FAULT_ASAN:-1}" = 0 ] && bin="$BUILD/bin"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:halt_on_error=1}"
key() { awk -F'=' -v k="$1" '/^\[fault\]/{f=1;next} /^\[/{f=0} f && $1 ~ "^"k"[ \t]*$" {sub(/;.*/,"",$2); gsub(/[ \t]/,"",$2); print $2}' "$scn"; }
pause=$(key host_pause_s); n=$(key host_pauses); first=$(key host_pause_first_s); gap=$(key host_pause_interval_s)
st=$(key start_s); stall=$(key ctl_stall_s)
for v in pause n first gap st stall; do
    [ -n "${!v}" ] || { echo "FAIL: host-stall: $scn [fault] lacks a key ($v)"; exit 1; }
done
# the programs know nothing of [fault]
awk '/^\[fault\]/{f=1;next} /^\[/{f=0} !f' "$scn" > "$out/scenario.ini"

run() { # run NAME [--fault K=V ...]: armhil in the background, its pid in $pid
    local name=$1; shift
    mkdir -p "$out/$name"
    "$bin/armhil" --scenario "$out/scenario.ini" --can inproc --summary "$out/$name/ctl.json" \
        --trace "$out/$name/trace.csv" "$@" 2> "$out/$name/armctl.log" & pid=$!
}
started() { for _ in $(seq 1000); do grep -q "start-up done" "$1" 2>/dev/null && return 0; sleep 0.01; done; return 1; }

run pause
if started "$out/pause/armctl.log"; then
    sleep "$first"
    for _ in $(seq "$n"); do
        kill -STOP $pid; sleep "$pause"; kill -CONT $pid; sleep "$gap"
    done
fi
wait $pid; rc_pause=$?
run stall --fault "start_s=$st" --fault "ctl_stall_s=$stall"; wait $pid; rc_stall=$?
run long --fault "start_s=$st" --fault "ctl_stall_s=0.08"; wait $pid; rc_long=$?

OUT="$out" RCS="$rc_pause $rc_stall $rc_long" PAUSES="$n" python3 - <<'PY'
import json, os
out = os.environ["OUT"]
rcs = [int(x) for x in os.environ["RCS"].split()]
fails = 0
def res(ok, name, detail):
    global fails
    print("%s: %s (%s)" % ("PASS" if ok else "FAIL", name, detail))
    fails += 0 if ok else 1
def load(n):
    p = os.path.join(out, n, "ctl.json")
    return json.load(open(p)) if os.path.exists(p) else {}
def desc(c):
    return "status %s, faults %s, path max %s mm, stalled cycles %s, longest %.1f ms" % (
        c.get("status"), [f["text"] for f in c.get("faults", [])], c.get("path_max_mm"), c.get("stalled_cycles"),
        c.get("stall_max_ms") or 0)
p, s, l = load("pause"), load("stall"), load("long")
res(rcs[0] == 0 and p.get("status") == "completed" and not p.get("faults") and (p.get("path_max_mm") or 99) <= 5.0
    and (p.get("stall_max_ms") or 0) >= 20 and (p.get("stalled_cycles") or 0) >= int(os.environ["PAUSES"]),
    "host-stall: the whole process paused %s times mid-line (>= 20 ms seen): the line completes within 5 mm, "
    "no fault" % os.environ["PAUSES"], "exit %d, %s" % (rcs[0], desc(p)))
# what the pause checks: the first cycle after it reads the arm where the pause left it (the robot's world
# stepped what it owes before answering), not where it was before: the joints' displacement over the
# stall's span against their speed before it (a stale answer shows ~one period's motion in ~15 periods)
import csv
rows = list(csv.DictReader(open(os.path.join(out, "pause", "trace.csv")))) if p else []
nj = sum(1 for k in (rows[0] if rows else {}) if k.startswith("qd") and not k.startswith("qd_sp"))
ratios = []
for i in range(2, len(rows)):
    t0, t1 = float(rows[i - 1]["t_s"]), float(rows[i]["t_s"])
    if t1 - t0 < 0.01:
        continue
    j = max(range(1, nj + 1), key=lambda j: abs(float(rows[i - 1]["qd%d" % j])))
    v = float(rows[i - 1]["qd%d" % j])
    if abs(v) < 0.2:
        continue
    ratios.append((float(rows[i]["q%d" % j]) - float(rows[i - 1]["q%d" % j])) / (t1 - t0) / v)
res(len(ratios) >= 1 and all(0.5 <= r <= 2.0 for r in ratios),
    "host-stall: after each pause the first position read is the arm's then (displacement over the span "
    "0.5-2x the speed before it)", "ratios %s" % ", ".join("%.2f" % r for r in ratios))
res(rcs[1] == 0 and s.get("status") == "completed" and not s.get("faults") and (s.get("path_max_mm") or 99) <= 5.0
    and (s.get("stall_max_ms") or 0) >= 25, "host-stall: the control thread asleep 30 ms mid-line: completes, no fault",
    "exit %d, %s" % (rcs[1], desc(s)))
lf = l.get("faults") or [{}]
res(rcs[2] == 0 and l.get("status") == "fault" and lf[0].get("name") == "stall" and
    "control loop stalled" in lf[0].get("text", ""),
    "host-stall: asleep 80 ms (past stall_fault_s 50 ms): a stall fault that names the span",
    "exit %d, %s" % (rcs[2], desc(l)))
raise SystemExit(1 if fails else 0)
PY
