#!/usr/bin/env bash
# tests/app/armctl_interrupt.sh - SIGTERM and SIGINT mid-motion (issue 15 item 10): armctl (the
# in-process robot, real time) on the Lau & Wai line is signalled once the line is running; it must
# exit non-zero (128 + the signal), and its report must say "interrupted" (by which signal) with the
# state the controller was in (active), not "completed". Prints PASS:/FAIL: lines.
set -uo pipefail
BUILD=${BUILD:-build}
out=$BUILD/app-test/interrupt
mkdir -p "$out"
fails=0
for sig in TERM INT; do
    log=$out/armctl-$sig.log
    rep=$out/ctl-$sig.json
    rm -f "$log" "$rep"
    "$BUILD/bin/armctl" --scenario config/scenarios/lau_wai_line.ini --can inproc --no-lcm --mode realtime \
        --summary "$rep" 2>"$log" &
    pid=$!
    for _ in $(seq 300); do grep -q "hold -> active" "$log" 2>/dev/null && break; sleep 0.05; done
    sleep 0.3
    kill -$sig $pid
    wait $pid
    rc=$?
    want=$((128 + $(kill -l $sig)))
    res=$(python3 - "$rep" <<'PY'
import json, sys
try:
    r = json.load(open(sys.argv[1]))
except Exception as e:
    print("no report (%s)" % e); sys.exit()
print("%s %s %s" % (r.get("status"), r.get("interrupted_by"), r.get("final_state")))
PY
)
    if [ "$rc" -eq "$want" ] && [ "$res" = "interrupted SIG$sig active" ]; then
        echo "PASS: armctl SIG$sig mid-motion: exit $rc, report status/by/final_state: $res"
    else
        echo "FAIL: armctl SIG$sig mid-motion: exit $rc (want $want), report: $res (want 'interrupted SIG$sig active'; $log)"
        fails=$((fails + 1))
    fi
done
exit $((fails > 0))
