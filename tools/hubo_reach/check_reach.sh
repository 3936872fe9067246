#!/usr/bin/env bash
# Script checks of the debris-reaching driver (make test): 20 seeded targets (the full 100 are
# `make hubo-reach`), the summary's keys and rates, and determinism of the outcomes.
# Usage: check_reach.sh BUILD_DIR
set -uo pipefail
build=${1:?usage: check_reach.sh BUILD_DIR}
bin=$build/bin/hubo_reach
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
check() { if [ "$1" = 0 ]; then echo "PASS: $2"; else echo "FAIL: $2"; fi; }

"$bin" --targets 20 --seed 1 --out "$tmp/a" >"$tmp/a.log" 2>&1
check $? "hubo_reach runs 20 targets ($(cat "$tmp/a.log"))"
/usr/bin/python3 - "$tmp/a/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
def check(ok, what):
    print(("PASS: " if ok else "FAIL: ") + what)
need = ["targets", "success_rate", "baseline_success_rate", "pelvis", "baseline", "constraint", "debris"]
check(all(k in s for k in need), "hubo_reach summary has " + ", ".join(need))
check(s["targets"] == 20, "hubo_reach: 20 targets")
check(s["success_rate"] >= 0.95, "hubo_reach: success_rate %.2f >= 0.95 with the pelvis optimisation" % s["success_rate"])
check(s["success_rate"] - s["baseline_success_rate"] >= 0.2,
      "hubo_reach: margin over the fixed-pelvis baseline (%.2f vs %.2f)" % (s["success_rate"], s["baseline_success_rate"]))
p = s["pelvis"]
check(p["opt_infeasible"] == 0 and p["stalled_at_stretch"] == 0,
      "hubo_reach: pelvis optimisation feasible everywhere, no reach stalled at the stretch")
check(s["baseline"]["stalled_at_stretch"] > 0, "hubo_reach: the baseline does stall at the stretch singularity")
check(0 < p["mean_opt_time_us"] < 1000, "hubo_reach: optimisation time measured (%.2f us)" % p["mean_opt_time_us"])
PY
"$bin" --targets 20 --seed 1 --out "$tmp/b" >/dev/null 2>&1
# every column but the measured optimisation time (16) must repeat exactly
cmp -s <(cut -d, -f1-15,17- "$tmp/a/reaches.csv") <(cut -d, -f1-15,17- "$tmp/b/reaches.csv")
check $? "hubo_reach: outcomes deterministic for a seed"

# issue 19: the singularity experiment's 100 targets (10 piles x 10, seed 1), drawn with the HIL scenario's
# criteria, keep every link of the arm clear of its torso at the drawn configuration by FCC/OA's margin +
# band: checked by an independent FK and point-box distance (check_singular_targets.py), not by libccd
sargs=$(/usr/bin/python3 - <<'PY'
import sys
sys.path.insert(0, "tools")
import hil_experiment as h
text = open("config/scenarios/hubo_debris_singular.ini", encoding="utf-8").read()
def die(msg, code=1):
    sys.exit(msg)
print(" ".join(h._run_like(h._sections(text), "hubo_debris_singular", die)))
PY
)
clear=$(echo "$sargs" | awk '{for (i = 1; i < NF; i++) if ($i == "--clearance") print $(i + 1)}')
for p in 0 1 2 3 4 5 6 7 8 9; do
    # shellcheck disable=SC2086
    "$bin" --singular-targets 10 --seed 1 --pile $p $sargs || echo "hubo_reach failed for pile $p"
done >"$tmp/singular.txt" 2>&1
out=$(/usr/bin/python3 tools/hubo_reach/check_singular_targets.py "$clear" <"$tmp/singular.txt")
check $? "hubo_reach --singular-targets ($sargs): $out"
