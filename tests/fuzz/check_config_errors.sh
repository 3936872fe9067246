#!/usr/bin/env bash
# Config validation (issue 11): every program refuses to start on a broken
# config file and names the file, the line and the key.
#
# For each (program, config file, section, key) it writes broken copies of a
# real file from config/ into $BUILD/fuzz/config-errors/ and runs the real
# program on each:
#   unknown  - an unknown key inserted after the section header
#   unit     - the key's value with a unit written into it ("0.5 m/s")
#   range    - the key's value replaced by an out-of-range value
#   missing  - the key's line deleted (only where the key is required)
# PASS needs: exit code != 0 within the time limit, and stderr naming
# "<file>:<line>:" (the line the error is on) and the key. A missing key has
# no line of its own: there the file, the section and the key are required.
#
# Usage: BUILD=build tests/fuzz/check_config_errors.sh
# A program that is not built is a FAIL (never skipped).
#
# KNOWN_OPEN lists the cases that fail today, reported to the lead with the
# owner's file (docs/fuzzing.md, "Config validation"): they print XFAIL and
# are not counted; once one passes it prints FAIL (XPASS) so the list is
# kept honest. Empty the list entry when the owner fixes the loader.
KNOWN_OPEN=" "
set -uo pipefail
BUILD=${BUILD:-build}
BIN=$BUILD/bin
OUT=$BUILD/fuzz/config-errors
rm -rf "$OUT" && mkdir -p "$OUT"
fails=0 passes=0

# line number of "key =" inside [section] of file (0 if absent)
key_line() {
    awk -v sec="[$2]" -v key="$3" '
        /^[[:space:]]*\[/ { gsub(/[[:space:]]/, ""); in_sec = ($0 == sec); next }
        in_sec && $0 ~ "^[[:space:]]*" key "[[:space:]]*=" { print NR; exit }' "$1"
}
section_line() {
    awk -v sec="[$2]" '{ l = $0; gsub(/[[:space:]]/, "", l) } l == sec { print NR; exit }' "$1"
}

# mutate SRC DST KIND SECTION KEY VALUE -> prints the expected line (0 = none)
mutate() {
    local src=$1 dst=$2 kind=$3 sec=$4 key=$5 val=$6 kl sl
    sl=$(section_line "$src" "$sec")
    kl=$(key_line "$src" "$sec" "$key")
    case $kind in
    unknown)
        [ -n "$sl" ] || return 1
        awk -v n="$sl" -v k="$key" '{ print } NR == n { print k " = 1" }' "$src" > "$dst"
        echo $((sl + 1)) ;;
    unit | range)
        [ -n "$kl" ] || return 1
        awk -v n="$kl" -v k="$key" -v v="$val" 'NR == n { print k " = " v; next } { print }' "$src" > "$dst"
        echo "$kl" ;;
    missing)
        [ -n "$kl" ] || return 1
        awk -v n="$kl" 'NR != n' "$src" > "$dst"
        echo 0 ;;
    esac
}

# verdict NAME OK MESSAGE: PASS/FAIL, or XFAIL/XPASS for a KNOWN_OPEN case
verdict() {
    local name=$1 ok=$2 text=$3
    if [[ "$KNOWN_OPEN" == *" $name "* ]]; then
        if [ "$ok" = 1 ]; then
            echo "FAIL: config-errors $name: XPASS, passes now: remove it from KNOWN_OPEN ($text)"
            fails=$((fails + 1))
        else
            echo "XFAIL: config-errors $name: known open issue: $text"
        fi
        return
    fi
    if [ "$ok" = 1 ]; then
        echo "PASS: config-errors $name: $text"
        passes=$((passes + 1))
    else
        echo "FAIL: config-errors $name: $text"
        fails=$((fails + 1))
    fi
}

# check NAME PROGRAM SRC KIND SECTION KEY VALUE -- ARGS (with @F@ = the broken file)
check() {
    local name=$1 prog=$2 src=$3 kind=$4 sec=$5 key=$6 val=$7
    shift 8
    local bin="$BIN/$prog"
    if [ ! -x "$bin" ]; then
        echo "FAIL: config-errors $name: $bin is not built"
        fails=$((fails + 1))
        return
    fi
    local dst="$OUT/$name.ini" line
    if ! line=$(mutate "$src" "$dst" "$kind" "$sec" "$key" "$val"); then
        echo "FAIL: config-errors $name: [$sec] $key not found in $src (the check is out of date)"
        fails=$((fails + 1))
        return
    fi
    local args=() a
    for a in "$@"; do args+=("${a//@F@/$dst}"); done
    local err="$OUT/$name.stderr" rc
    timeout 60 "$bin" "${args[@]}" >/dev/null 2>"$err"
    rc=$?
    local msg
    msg=$(head -c 400 "$err" | tr '\n' ' ')
    if [ $rc -eq 0 ] || [ $rc -eq 124 ]; then
        verdict "$name" 0 "$prog started on a broken $src ($kind [$sec] $key; rc $rc)"
        return
    fi
    local want_file="$dst:$line:"
    [ "$line" = 0 ] && want_file="$dst"
    if ! grep -qF -- "$want_file" "$err" || ! grep -qF -- "$key" "$err" ||
        { [ "$line" = 0 ] && ! grep -qF -- "[$sec]" "$err"; }; then
        verdict "$name" 0 "$prog refused (rc $rc) but the message does not name '$want_file' and key '$key': $msg"
        return
    fi
    verdict "$name" 1 "rc $rc: $msg"
}

R7=config/robots/wam7.ini
SC=config/scenarios/lau_wai_line.ini
CT=config/controllers/default.ini
SIM=config/sim/wam7.ini
BODY=config/robots/hubo_body.ini
Q7=0,0,0,0,0,0,0
CTL=(--can inproc --no-lcm --duration 0.05 --quiet)

# robot model: armkin and armctl
for p in armkin armctl; do
    if [ $p = armkin ]; then args=(--robot @F@ --q $Q7); else args=(--robot @F@ "${CTL[@]}"); fi
    check $p-robot-unknown $p $R7 unknown joint2 bogus_scale "" -- "${args[@]}"
    check $p-robot-unit $p $R7 unit joint2 mass_kg "10.7 kg" -- "${args[@]}"
    check $p-robot-range $p $R7 range robot n_joints 99 -- "${args[@]}"
    check $p-robot-missing $p $R7 missing joint3 d_m "" -- "${args[@]}"
done
# the bus sections of the robot file (armctl reads them)
check armctl-bus-unknown armctl $R7 unknown bus bogus_timeout_s "" -- --robot @F@ "${CTL[@]}"
check armctl-bus-unit armctl $R7 unit bus period_s "2 ms" -- --robot @F@ "${CTL[@]}"
check armctl-bus-range armctl $R7 range puck1 node_id 99 -- --robot @F@ "${CTL[@]}"
check armctl-bus-missing armctl $R7 missing puck2 pidx "" -- --robot @F@ "${CTL[@]}"
# the joint servo's section of the robot file (armctl reads it; every key required, servo_config.h)
check armctl-servo-unknown armctl $R7 unknown servo bogus_gain "" -- --robot @F@ "${CTL[@]}"
check armctl-servo-unit armctl $R7 unit servo kp_nm_rad "900 N*m/rad, 2500, 600, 500, 50, 50, 8" -- --robot @F@ "${CTL[@]}"
check armctl-servo-range armctl $R7 range servo integral_limit_frac 2 -- --robot @F@ "${CTL[@]}"
check armctl-servo-count armctl $R7 range servo kd_nm_s_rad "30, 40, 10, 4" -- --robot @F@ "${CTL[@]}"
check armctl-servo-missing armctl $R7 missing servo kd_nm_s_rad "" -- --robot @F@ "${CTL[@]}"
# scenario: armctl and armsim
for p in armctl armsim; do
    if [ $p = armctl ]; then args=(--scenario @F@ "${CTL[@]}"); else args=(--scenario @F@ --no-lcm); fi
    check $p-scenario-unknown $p $SC unknown goal1 bogus_gain "" -- "${args[@]}"
    check $p-scenario-unit $p $SC unit goal1 speed_m_s "0.5 m/s" -- "${args[@]}"
    check $p-scenario-range $p $SC range scenario rate_hz -500 -- "${args[@]}"
    check $p-scenario-missing $p $SC missing goal1 target_m "" -- "${args[@]}"
done
# controller (every key is optional: no 'missing' case, controller_config.h)
check armctl-controller-unknown armctl $CT unknown controller bogus_gain "" -- --robot $R7 --controller @F@ "${CTL[@]}"
check armctl-controller-unit armctl $CT unit controller period_s "2 ms" -- --robot $R7 --controller @F@ "${CTL[@]}"
check armctl-controller-range armctl $CT range controller task_dim 5 -- --robot $R7 --controller @F@ "${CTL[@]}"
check armctl-controller-range0 armctl $CT range controller period_s 0 -- --robot $R7 --controller @F@ "${CTL[@]}"
# the loop's sections of the controller file (every key optional: no 'missing' case, loop_config.h)
check armctl-loop-unknown armctl $CT unknown faults bogus_fault_m "" -- --robot $R7 --controller @F@ "${CTL[@]}"
check armctl-loop-unit armctl $CT unit enable torque_ramp_s "20 ms" -- --robot $R7 --controller @F@ "${CTL[@]}"
check armctl-loop-nan armctl $CT range faults tracking_fault_m nan -- --robot $R7 --controller @F@ "${CTL[@]}"
check armctl-loop-range armctl $CT range faults velocity_fault_cycles 0 -- --robot $R7 --controller @F@ "${CTL[@]}"
check armctl-loop-range-frac armctl $CT range trajectory home_vel_frac 1.5 -- --robot $R7 --controller @F@ "${CTL[@]}"
# the momentum observer's [observer] of the same file (observer_config.h)
check armctl-observer-unknown armctl $CT unknown observer bogus_gain "" -- --robot $R7 --controller @F@ "${CTL[@]}"
check armctl-observer-unit armctl $CT unit observer gain_1_s "100 1/s" -- --robot $R7 --controller @F@ "${CTL[@]}"
check armctl-observer-range armctl $CT range observer velocity_omega_rad_s 0 -- --robot $R7 --controller @F@ "${CTL[@]}"
# simulator config: armsim (and armctl --can inproc, which runs the simulated robot)
for p in armctl armsim; do
    if [ $p = armctl ]; then args=(--scenario config/scenarios/rt_hold_wam7.ini --sim-config @F@ "${CTL[@]}"); else
        args=(--scenario config/scenarios/rt_hold_wam7.ini --sim-config @F@ --no-lcm); fi
    check $p-sim-unknown $p $SIM unknown sim bogus_erp "" -- "${args[@]}"
    check $p-sim-unit $p $SIM unit sim dt_s "1 ms" -- "${args[@]}"
    check $p-sim-range $p $SIM range sim dt_s 0.5 -- "${args[@]}"
done
# humanoid body: hubo_reach
HR=(--targets 1 --out "$OUT/hubo_reach" --body @F@)
check hubo_reach-body-unknown hubo_reach $BODY unknown torso bogus_mass_kg "" -- "${HR[@]}"
check hubo_reach-body-unit hubo_reach $BODY unit torso waist_to_shoulder_m "0, -0.242, 0.456 m" -- "${HR[@]}"

echo "config-errors: $passes passed, $fails failed"
[ $fails -eq 0 ]
