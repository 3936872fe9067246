#!/usr/bin/env bash
# tests/hil/lcm_scene.sh - an ARM_SCENE sent over LCM during a run changes what the controller
# avoids (issue 17; run inside tools/netns-run). wam7_obstacle_line's line in real time against the
# in-process robot, the controller told nothing of the pole at start (obstacles_known = false, and
# the world has no pole either: nothing can be touched); mid-line `armcmd scene` sends the pole:
# FCC/OA's proximity rule fires from then on and the elbow yields (the strategy share has fcc_oa),
# the line completes. The same run without the scene: no fcc_oa at all. (Bad scenes are refused
# whole: tests/app/test_obstacle_avoidance.c; malformed messages: lcm_link's checks, fuzzed.)
set -uo pipefail
: "${BUILD:?set BUILD}"
out="$BUILD/hil-test/lcm-scene"
rm -rf "$out" && mkdir -p "$out"
url="udpm://239.255.76.67:7667?ttl=0"
fails=0
pass() { echo "PASS: $1"; }
fail() { echo "FAIL: $1"; fails=$((fails + 1)); }
# the scenario in real time, slower (4 s of line), no scene in the world, nothing known
sed -e 's/^mode = lockstep/mode = realtime/' -e 's/^obstacles_known = true/obstacles_known = false/' \
    -e '/^scene = /d' -e 's/^speed_m_s = 0.1 .*/speed_m_s = 0.05/' -e 's/^timeout_s = .*/timeout_s = 20/' \
    config/scenarios/wam7_obstacle_line.ini > "$out/scenario.ini"
run() { # $1 = name, $2 = send the scene (1/0)
    "$BUILD/bin/armctl" --scenario "$out/scenario.ini" --can inproc --lcm-url "$url" \
        --summary "$out/$1.json" 2> "$out/$1.log" & local ctl=$!
    for _ in $(seq 200); do grep -q "goal 1 accepted" "$out/$1.log" 2>/dev/null && break; sleep 0.05; done
    sleep 0.8 # mid-line: the elbow is still ~4 cm short of where the pole would be met
    if [ "$2" = 1 ]; then
        "$BUILD/bin/armcmd" --lcm-url="$url" scene config/scenes/wam7_pole.ini --id 17 >> "$out/armcmd.log" 2>&1
    fi
    wait $ctl
}
run with 1
run without 0
python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
w = json.load(open(out + "/with.json")); n = json.load(open(out + "/without.json"))
log = open(out + "/with.log").read()
def res(ok, name, detail):
    print("%s: %s (%s)" % ("PASS" if ok else "FAIL", name, detail))
    return ok
ok = True
ok &= res("scene 17: 1 obstacles, in effect from the next cycle" in log,
          "lcm-scene: the ARM_SCENE sent mid-run was staged", "armctl.log")
sw, sn = w.get("strategy_share") or {}, n.get("strategy_share") or {}
ok &= res(w["status"] == "completed" and not w["faults"] and sw.get("fcc_oa", 0) > 0.05 and
          (w.get("fcc_proximity_first_t_s") or -1) > 0.3,
          "lcm-scene: from the scene on, FCC/OA's proximity rule steers the elbow and the line completes",
          "status %s, faults %d, share %s, proximity rule first at %s s, path max %.2f mm" %
          (w["status"], len(w["faults"]), sw, w.get("fcc_proximity_first_t_s"), w.get("path_max_mm") or -1))
ok &= res(n["status"] == "completed" and sn.get("fcc_oa", 0) == 0,
          "lcm-scene: the same run without the scene never uses FCC/OA", "share %s" % sn)
sys.exit(0 if ok else 1)
PY
[ $? = 0 ] || fails=$((fails + 1))
exit $((fails > 0))
