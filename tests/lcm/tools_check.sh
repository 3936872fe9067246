#!/usr/bin/env bash
# armcmd, record and spy from the command line (inside tools/netns-run):
# goals and operator commands armcmd sends arrive, recorded by tools/record,
# with the values given; bad goals are refused before sending.
set -uo pipefail
B=${BUILD:-build}
out="$B/lcm-tools"
rm -rf "$out" && mkdir -p "$out"
pass() { echo "PASS: $*"; }
fail() { echo "FAIL: $*"; }
expect_rc() { # expect_rc RC description cmd...
    local want=$1 what=$2; shift 2
    "$@" >"$out/last.txt" 2>&1; local rc=$?
    if [ $rc -eq "$want" ]; then pass "$what (exit $rc)"; else fail "$what: exit $rc, wanted $want: $(head -3 "$out/last.txt")"; fi
}

expect_rc 0 "armcmd --dry-run estop" "$B/bin/armcmd" --dry-run estop
grep -q '^ARM_OPERATOR_CMD .*,4,"armcmd' "$out/last.txt" && pass "dry-run prints the E-stop command" || fail "dry-run output: $(cat "$out/last.txt")"
expect_rc 1 "armcmd refuses a non-unit quaternion" "$B/bin/armcmd" --dry-run goal --to 0.5,0.1,0.3 --quat 2,0,0,0
expect_rc 1 "armcmd refuses 5 m/s" "$B/bin/armcmd" --dry-run goal --to 0.5,0.1,0.3 --speed 5
expect_rc 1 "armcmd refuses fixed joint 7 on a 7-joint arm" "$B/bin/armcmd" --dry-run goal --to 0.5,0.1,0.3 --fixed-joint 7
expect_rc 2 "armcmd refuses a NaN coordinate" "$B/bin/armcmd" --dry-run goal --to nan,0,0
expect_rc 2 "armcmd refuses an unknown verb" "$B/bin/armcmd" fly
expect_rc 2 "record without a log file" tools/record
expect_rc 0 "spy --help" tools/spy --help

tools/record -q -f "$out/cmd.lcmlog" >"$out/logger.txt" 2>&1 &
logger=$!
sleep 0.5
expect_rc 0 "armcmd sends a line goal" "$B/bin/armcmd" goal --from 0.52,0.30,0.67 --to -0.01,0.25,0.09 \
    --speed 0.5 --loop closed --fixed-joint 2 --policy sine --sine 0.2,4 --id 77
expect_rc 0 "armcmd sends enable" "$B/bin/armcmd" enable
expect_rc 0 "armcmd sends a pelvis target" "$B/bin/armcmd" pelvis 0.1,0,0.8 --speed 0.05
sleep 0.5
kill -INT $logger; wait $logger 2>/dev/null
"$B/bin/lcmlog2csv" "$out/cmd.lcmlog" "$out/csv" >/dev/null || fail "lcmlog2csv on the command log"
python3 - "$out/csv" <<'PY'
import csv, os, sys
d = sys.argv[1]
def one(ch):
    p = os.path.join(d, ch + ".csv")
    if not os.path.exists(p):
        return None
    r = list(csv.DictReader(open(p)))
    return r[0] if len(r) == 1 else None
g, c, p = one("ARM_GOAL"), one("ARM_OPERATOR_CMD"), one("ARM_PELVIS_CMD")
ok = g is not None and g["goal_id"] == "77" and g["kind"] == "1" and float(g["start_m_0"]) == 0.52 \
    and float(g["target.position_m_2"]) == 0.09 and g["policy"] == "2" and float(g["sine_period_s"]) == 4 \
    and g["fixed_joint"] == "2" and g["loop"] == "1"
print(("PASS: " if ok else "FAIL: ") + "the goal arrived with the values given: %s" % (g and {k: g[k] for k in ("goal_id", "kind", "policy", "fixed_joint")}))
ok2 = c is not None and c["command"] == "1" and c["source"].startswith("armcmd")
print(("PASS: " if ok2 else "FAIL: ") + "the enable command arrived")
ok3 = p is not None and p["mode"] == "1" and float(p["target.position_m_2"]) == 0.8
print(("PASS: " if ok3 else "FAIL: ") + "the pelvis command arrived")
PY
