#!/usr/bin/env bash
# tools/bench/check_admission_runs.sh BUILD - make test's check that bench_admission runs to its
# verdicts (label bench-admission-runs). Its cycle counts to each verdict are simulated-time figures
# and are checked here; its times are make bench's (docs/benchmarks.md).
set -uo pipefail
b="${1:?BUILD}"
out="$b/bench-admission-runs.json"
"$b/bin/bench_admission" "$out" || { echo "FAIL: bench_admission ran (exit $?)"; exit 1; }
python3 - "$out" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
keys = ["goal_admission_cycles_unreachable", "goal_admission_cycles_joint_limit", "goal_admission_cycles_long_line_wam7"]
ok = all(isinstance(r.get(k), int) and r[k] > 0 for k in keys)
print("%s: bench_admission reaches its verdicts (cycles: %s)" % ("PASS" if ok else "FAIL",
      ", ".join("%s %s" % (k[len("goal_admission_cycles_"):], r.get(k)) for k in keys)))
sys.exit(0 if ok else 1)
PY
