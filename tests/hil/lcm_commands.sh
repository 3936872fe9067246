#!/usr/bin/env bash
# tests/hil/lcm_commands.sh - armctl takes goals and operator commands over LCM (run inside
# tools/netns-run): a goal out of reach is refused with a published fault and nothing moves;
# E-stop, reset and enable drive the state machine, every transition published with its reason.
# The controller runs in real time against the in-process simulated robot (--can inproc).
set -uo pipefail
: "${BUILD:?set BUILD}"
out="$BUILD/hil-test/lcm-commands"
rm -rf "$out" && mkdir -p "$out"
url="udpm://239.255.76.67:7667?ttl=0"
fails=0
pass() { echo "PASS: $1"; }
fail() { echo "FAIL: $1"; fails=$((fails + 1)); }
lcm-logger --lcm-url="$url" -q -f "$out/run.lcmlog" & logger=$!
sleep 0.3
"$BUILD/bin/armctl" --robot config/robots/wam4.ini --can inproc --lcm-url "$url" --duration 8 \
    --summary "$out/ctl.json" 2> "$out/armctl.log" & ctl=$!
for _ in $(seq 100); do grep -q "hold (enable)" "$out/armctl.log" 2>/dev/null && break; sleep 0.1; done
grep -q "hold (enable)" "$out/armctl.log" && pass "armctl came up and holds" || fail "armctl came up and holds"
cmd() { "$BUILD/bin/armcmd" --lcm-url="$url" --joints 4 "$@" >> "$out/armcmd.log" 2>&1; sleep 0.4; }
cmd goal --to 2,0,0.3 --speed 0.1 --id 11
grep -qE "goal 11 refused: .*out of reach" "$out/armctl.log" &&
    pass "an unreachable goal is refused with its reason" || fail "an unreachable goal is refused with its reason"
cmd estop
grep -q "hold -> estop (estop): operator estop from armcmd" "$out/armctl.log" &&
    pass "E-stop over LCM" || fail "E-stop over LCM"
cmd goal --to 0.1,0,0.3 --speed 0.1 --id 12
grep -q "goal 12 refused: state estop does not accept goals" "$out/armctl.log" &&
    pass "goals refused in E-stop" || fail "goals refused in E-stop"
cmd reset
grep -q "estop -> idle (reset)" "$out/armctl.log" && pass "reset over LCM" || fail "reset over LCM"
cmd enable
grep -q "idle -> hold (enable): operator enable from armcmd" "$out/armctl.log" &&
    pass "enable over LCM" || fail "enable over LCM"
wait $ctl
kill -INT $logger 2>/dev/null; wait $logger 2>/dev/null
csv="$out/csv"; mkdir -p "$csv"
"$BUILD/bin/lcmlog2csv" "$out/run.lcmlog" "$csv" > /dev/null 2>&1
if [ -f "$csv/ARM_FAULT.csv" ] && grep -q "goal 11 refused" "$csv/ARM_FAULT.csv"; then
    pass "the refusal is published on ARM_FAULT"
else
    fail "the refusal is published on ARM_FAULT ($(ls "$csv" 2>/dev/null | tr '\n' ' '))"
fi
if [ -f "$csv/ARM_STATUS.csv" ] && grep -q "operator reset from armcmd" "$csv/ARM_STATUS.csv"; then
    pass "transitions published with their reason on ARM_STATUS"
else
    fail "transitions published with their reason on ARM_STATUS"
fi
python3 - "$out/ctl.json" <<'PY' || fails=$((fails + 1))
import json, sys
j = json.load(open(sys.argv[1]))
ok = j["goals_refused"] == 2 and j["goals_done"] == 0 and j["max_joint_velocity_ratio"] < 0.05
print("%s: nothing moved on the refused goals (refused %d, done %d, max velocity ratio %.4f)" %
      ("PASS" if ok else "FAIL", j["goals_refused"], j["goals_done"], j["max_joint_velocity_ratio"]))
sys.exit(0 if ok else 1)
PY
[ $fails -eq 0 ]
