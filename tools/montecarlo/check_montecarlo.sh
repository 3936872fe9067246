#!/usr/bin/env bash
# Script checks of the Monte Carlo tool (make test): determinism for a seed, stability of the
# constraint across seeds and against the committed 10^6-sample config, progress bar only on a tty.
# Runs at 10^5 samples (~0.1 s each). Usage: check_montecarlo.sh BUILD_DIR
set -uo pipefail
build=${1:?usage: check_montecarlo.sh BUILD_DIR}
bin=$build/bin/hubo_montecarlo
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# Seed tolerance: two bins of the distance histogram (bin_width_m 0.0025), see docs/humanoid.md.
tol=0.005
key() { awk -F'[=;]' -v k="$1" '$1 ~ "^"k" *$" {gsub(/ /, "", $2); print $2}' "$2"; }
check() { if [ "$1" = 0 ]; then echo "PASS: $2"; else echo "FAIL: $2"; fi; }
near() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= t) }'; }

"$bin" --samples 100000 --seed 1 --out "$tmp/a.ini" --hist "$tmp/a.csv" >/dev/null 2>"$tmp/a.err"
rc_a=$?
"$bin" --samples 100000 --seed 1 --out "$tmp/b.ini" --hist "$tmp/b.csv" >/dev/null 2>/dev/null
cmp -s "$tmp/a.ini" "$tmp/b.ini" && cmp -s "$tmp/a.csv" "$tmp/b.csv"
check $(( rc_a != 0 || $? != 0 )) "montecarlo deterministic for a seed (ini and histogram identical)"
[ ! -s "$tmp/a.err" ]
check $? "montecarlo: no progress bar when stderr is not a terminal"

"$bin" --samples 100000 --seed 2 --out "$tmp/c.ini" >/dev/null 2>&1
ok=0
for k in r_min_m r_max_m; do
    near "$(key $k "$tmp/a.ini")" "$(key $k "$tmp/c.ini")" $tol || ok=1
done
check $ok "montecarlo: seeds 1 and 2 give shells within $tol m ($(key r_min_m "$tmp/a.ini")..$(key r_max_m "$tmp/a.ini") vs $(key r_min_m "$tmp/c.ini")..$(key r_max_m "$tmp/c.ini"))"
ok=0
for k in r_min_m r_max_m; do
    near "$(key $k "$tmp/a.ini")" "$(key $k config/robots/hubo_constraint.ini)" $tol || ok=1
done
check $ok "montecarlo: 10^5 samples agree with the committed 10^6-sample constraint within $tol m"
[ "$(key samples config/robots/hubo_constraint.ini)" -ge 1000000 ]
check $? "montecarlo: committed constraint from >= 10^6 samples"
near "$(key r_stretch_max_m "$tmp/a.ini")" 0.6935 0.0005
check $? "montecarlo: sampled stretch distance = 0.6935 m (REB at -11.59 deg)"

if command -v script >/dev/null 2>&1; then
    script -qec "$bin --samples 100000 --seed 3 --out $tmp/d.ini" /dev/null >"$tmp/tty.out" 2>&1
    grep -q "ETA" "$tmp/tty.out"
    check $? "montecarlo: progress bar with rate and ETA on a terminal"
fi
"$bin" --samples 10 >/dev/null 2>&1
check $(( $? == 0 )) "montecarlo: refuses fewer than 1000 samples"
