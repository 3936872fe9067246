#!/usr/bin/env bash
# tests/hil/replay_check.sh - tools/replay (issue 20): a demo run's log played with lcm-logplayer
# into lcm-spy (under Xvfb, in a private network namespace) shows every channel decoded: lcm-spy's
# own table (SpyProbe) names each channel's type, counts 0 undecodable, and received exactly the
# messages the log holds (played twice with --loop 2 at --speed 4: twice as many). Then the same on
# a log recorded with tools/record (lcm_synth publishing), and --channels plays only the channels
# it names. The demo run: $BUILD/demo/lau_wai_line-fast_closed (make demo) when it is there, else a
# short run of the same scenario made here over vcan (armsim + armctl, the VM here: ~50 s).
set -uo pipefail
: "${BUILD:?set BUILD}"
out="$BUILD/hil-test/replay"
mkdir -p "$out"
fails=0
pass() { echo "PASS: $1"; }
fail() { echo "FAIL: $1"; fails=$((fails + 1)); }
run="$BUILD/demo/lau_wai_line-fast_closed"
if [ ! -f "$run/run.lcmlog" ]; then
    run="$out/demo-run"
    if [ ! -f "$run/run.lcmlog" ] || [ "$run/run.lcmlog" -ot "$BUILD/bin/armctl" ]; then
        tools/hil config/scenarios/lau_wai_line.ini --short --out "$run" --build "$BUILD" --no-plots --quiet \
            --set telemetry.joint_state_decimation=5 --set telemetry.ground_truth_decimation=25 ||
            { fail "the demo run (tools/hil lau_wai_line --short)"; exit 1; }
    fi
fi
check_table() { # TABLE LOG LOOPS WANT_CHANNELS_REGEX: every channel decoded, counts = the log's x LOOPS
    python3 - "$@" <<'PY'
import importlib.machinery, importlib.util, sys
sys.path.insert(0, "tools")
import hil_watch
spec = importlib.util.spec_from_loader("replay", importlib.machinery.SourceFileLoader("replay", "tools/replay"))
rp = importlib.util.module_from_spec(spec); spec.loader.exec_module(rp)
table, log, loops, want = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
import re
rows = {r["channel"]: r for r in hil_watch.spy_rows(table) or []}
inlog = {c: n for c, n in rp.log_channels(log).items() if re.fullmatch(want, c)}
bad = []
for c, n in sorted(inlog.items()):
    r = rows.get(c)
    if r is None or r["type"].startswith("??") or r["undecodable"] != "0" or int(r["num_msgs"]) != n * loops:
        bad.append("%s: %s" % (c, "missing" if r is None else "%s %s msgs (log %d x %d) %s undecodable" %
                               (r["type"], r["num_msgs"], n, loops, r["undecodable"])))
extra = sorted(set(rows) - set(inlog))
ok = inlog and not bad and not extra
print("%s: %s (%d channels of %s decoded, message counts = the log's x %d%s%s)" % (
    "PASS" if ok else "FAIL", sys.argv[5], len(inlog) - len(bad), log, loops,
    "; bad: " + ", ".join(bad) if bad else "", "; not asked for: " + ", ".join(extra) if extra else ""))
sys.exit(0 if ok else 1)
PY
}
# 1. the demo run: every channel (but LCM's untyped self test) decoded, twice through
tools/replay "$run" --build "$BUILD" --speed 4 --loop 2 --headless --table "$out/demo.tsv" \
    --screenshot "$out/demo.png" > "$out/demo.txt" 2>&1
rc=$?
[ $rc -eq 0 ] && pass "tools/replay on $run exits 0" || fail "tools/replay on $run exits 0 (exit $rc: $(tail -3 "$out/demo.txt"))"
check_table "$out/demo.tsv" "$run/run.lcmlog" 2 '(?!LCM_SELF_TEST$).*' "tools/replay $run: lcm-spy's table" ||
    fails=$((fails + 1))
grep -q "SIM_GROUND_TRUTH" "$out/demo.tsv" && pass "the simulator's ground truth is among them" ||
    fail "the simulator's ground truth is among them"
# 2. a channel filter
tools/replay "$run" --build "$BUILD" --speed 4 --headless --channels 'ARM_STATUS|ARM_TRAJ_STATUS' \
    --table "$out/filter.tsv" > "$out/filter.txt" 2>&1 || fail "tools/replay --channels exits 0"
check_table "$out/filter.tsv" "$run/run.lcmlog" 1 'ARM_STATUS|ARM_TRAJ_STATUS' "tools/replay --channels" ||
    fails=$((fails + 1))
# 3. a log recorded with tools/record
rec="$out/recorded.lcmlog"
rm -f "$rec"
tools/netns-run bash -c "tools/record -q -f '$rec' & r=\$!; sleep 0.5; '$BUILD/bin/lcm_synth' --cycles 400 > /dev/null 2>&1; sleep 0.5; kill -INT \$r; wait \$r" \
    > "$out/record.txt" 2>&1
tools/replay "$rec" --build "$BUILD" --speed 2 --headless --table "$out/recorded.tsv" > "$out/recorded.txt" 2>&1 ||
    fail "tools/replay on a tools/record log exits 0 ($(tail -2 "$out/recorded.txt"))"
check_table "$out/recorded.tsv" "$rec" 1 '(?!LCM_SELF_TEST$).*' "tools/replay on a tools/record log" ||
    fails=$((fails + 1))
# 4. bad input is refused
tools/replay "$run" --speed 0 > /dev/null 2>&1; [ $? -eq 2 ] && pass "--speed 0 refused (exit 2)" || fail "--speed 0 refused"
tools/replay "$out/nothing-here" > /dev/null 2>&1; [ $? -eq 2 ] && pass "a missing log refused (exit 2)" ||
    fail "a missing log refused"
[ $fails -eq 0 ]
