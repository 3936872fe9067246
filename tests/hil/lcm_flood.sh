#!/usr/bin/env bash
# tests/hil/lcm_flood.sh [SCENARIO] - the LCM garbage flood (issue 11, docs/faults.md), run inside
# tools/netns-run: armctl (ASan build unless FAULT_ASAN=0) runs the scenario's line in real time
# against the in-process robot with LCM on, lcm-logger records, and lcm-flood sends
# flood_rate_hz garbage messages per second on every inbound channel for flood_s (FLOOD_S
# overrides) while the line runs. Passes when nothing crashed, the line completed within its
# bounds with no fault, every garbage message was rejected (none accepted) and the LCM log reads
# to its end.
set -uo pipefail
: "${BUILD:?set BUILD}"
scn="${1:-config/scenarios/fault_lcm_flood.ini}"
out="$BUILD/hil-test/lcm-flood"
rm -rf "$out" && mkdir -p "$out"
url="udpm://239.255.76.67:7667?ttl=0"
bin="$BUILD/asan/bin"; [ "${FAULT_ASAN:-1}" = 0 ] && bin="$BUILD/bin"
fails=0
pass() { echo "PASS: $1"; }
fail() { echo "FAIL: $1"; fails=$((fails + 1)); }
key() { awk -F'=' -v k="$1" '/^\[fault\]/{f=1;next} /^\[/{f=0} f && $1 ~ "^"k"[ \t]*$" {sub(/;.*/,"",$2); gsub(/[ \t]/,"",$2); print $2}' "$scn"; }
rate=$(key flood_rate_hz); secs="${FLOOD_S:-$(key flood_s)}"
[ -n "$rate" ] && [ -n "$secs" ] || { fail "lcm-flood: $scn has no [fault] flood_rate_hz / flood_s"; exit 1; }
# the programs know nothing of [fault]: strip it; the run holds for the whole flood after the line
awk '/^\[fault\]/{f=1;next} /^\[/{f=0} !f' "$scn" |
    sed -e "s/^tail_s *=.*/tail_s = $secs   ; lcm_flood.sh: hold through the flood/" \
        -e "s/^timeout_s *=.*/timeout_s = $(awk -v s="$secs" 'BEGIN{print s+20}')/" > "$out/scenario.ini"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:halt_on_error=1}"
# the logger shares the flood's multicast group: a large receive buffer keeps it from losing telemetry
sysctl -qw net.core.rmem_max=8388608 2>/dev/null || true
lcm-logger --lcm-url="$url&recv_buf_size=8388608" -q -f "$out/run.lcmlog" & logger=$!
sleep 0.3
"$bin/armctl" --scenario "$out/scenario.ini" --can inproc --lcm-url "$url" --summary "$out/ctl.json" \
    --trace "$out/trace.csv" 2> "$out/armctl.log" & ctl=$!
for _ in $(seq 200); do grep -q "start-up done" "$out/armctl.log" 2>/dev/null && break; sleep 0.05; done
t0=$(date +%s.%N)
"$bin/lcm-flood" --lcm-url "$url" --rate "$rate" --seconds "$secs" > "$out/flood.log" 2>&1; frc=$?
wait $ctl; crc=$?
# the logger lags the flood: give it a second to drain its socket before it is stopped, or the run's
# last messages still queued there are lost by the stop, not by the flood
sleep 1
kill -INT $logger; wait $logger; lrc=$?
cat "$out/flood.log"
[ $frc = 0 ] && [ $crc = 0 ] && [ $lrc = 0 ] &&
    pass "lcm-flood ($rate/s per channel, ${secs} s): nothing crashed" ||
    fail "lcm-flood: nothing crashed (flood exit $frc, armctl exit $crc, lcm-logger exit $lrc; $out/armctl.log)"
"$BUILD/bin/lcmlog2csv" "$out/run.lcmlog" "$out/csv" > "$out/lcmlog2csv.txt" 2>&1; rc=$?
BUILD="$BUILD" OUT="$out" RC="$rc" RATE="$rate" SECS="$secs" python3 - <<'PY'
import json, os, re
out = os.environ["OUT"]
c = json.load(open(os.path.join(out, "ctl.json")))
def res(ok, name, detail):
    print("%s: %s (%s)" % ("PASS" if ok else "FAIL", name, detail))
    return ok
ok = True
# real time on a shared 2-core machine under the flood: a stalled cycle advances the set-point by the
# time that passed (docs/goals.md), so the path bound is the loop's, 5 mm, not the lockstep runs' 2 mm
ok &= res(c["status"] == "completed" and c["goals_done"] == 1 and not c["faults"] and c["path_max_mm"] <= 5.0,
          "lcm-flood: the line completed within 5 mm (real time, flooded), no fault",
          "status %s, goals done %s, faults %d, path max %.3f mm, overruns %s of %s cycles" %
          (c["status"], c["goals_done"], len(c["faults"]), c["path_max_mm"], c["overruns"], c["cycles"]))
li = c["lcm_inbound"]
rx = sum(v["received"] for v in li.values()); acc = sum(v["accepted"] for v in li.values())
rej = sum(v["rejected"] for v in li.values())
sent = int(re.search(r"lcm-flood: (\d+) messages", open(os.path.join(out, "flood.log")).read()).group(1))
ok &= res(acc == 0 and rej > 0 and rx == rej,
          "lcm-flood: every garbage message that arrived was rejected by lcm_link, none accepted",
          "sent %d, received %d, rejected %d, accepted %d, receive queue overflows %d; %s" %
          (sent, rx, rej, acc, c["lcm_rx_dropped_full"],
           ", ".join("%s %d/%d" % (k, v["rejected"], v["received"]) for k, v in sorted(li.items()))))
txt = open(os.path.join(out, "lcmlog2csv.txt")).read()
rows = {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\S+)\s+\S+\s+rows\s+(\d+)", txt, re.M)}
last = None
js = os.path.join(out, "csv", "ARM_JOINT_STATE.csv")
if os.path.exists(js):
    lines = open(js).read().strip().splitlines()
    col = lines[0].split(",").index("cycle")
    last = int(lines[-1].split(",")[col]) if len(lines) > 1 else None
ok &= res(os.environ["RC"] == "0" and last == c["cycles"],
          "lcm-flood: the LCM log reads to its end and is not truncated (the last cycle's joint state is in it)",
          "lcmlog2csv exit %s, last ARM_JOINT_STATE cycle %s of %s, rows %s (%s lost to the flood in the "
          "logger's UDP socket; armctl dropped %d), ARM_STATUS %s, garbage rows rejected by lcmlog2csv %s" %
          (os.environ["RC"], last, c["cycles"], rows.get("ARM_JOINT_STATE"),
           c["cycles"] - (rows.get("ARM_JOINT_STATE") or 0), c["lcm_tx_dropped_full"], rows.get("ARM_STATUS"),
           sum(int(m.group(1)) for m in re.finditer(r"rejected\s+(\d+)", txt))))
raise SystemExit(0 if ok else 1)
PY
[ $? = 0 ] || fails=$((fails + 1))
exit $((fails > 0))
