#!/usr/bin/env bash
# spy_screenshot.sh OUT.png - lcm-spy under Xvfb with lcm_synth publishing,
# the ARM_STATUS detail window opened: a screenshot showing the controller
# status decoded. Run inside tools/netns-run (Xvfb must be in the same
# network namespace as lcm-spy: X's abstract socket is per namespace).
# Opt-in: `make spy-screenshot`. Needs xvfb, xdotool, imagemagick.
set -euo pipefail
B=${BUILD:-build}
out=${1:-docs/img/lcm-spy.png}
dpy=":$((90 + RANDOM % 9))"
export DISPLAY=$dpy
log="$B/lcm-spy-shot"
mkdir -p "$log"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; }
trap cleanup EXIT
Xvfb "$dpy" -screen 0 800x900x24 -nolisten tcp >"$log/xvfb.log" 2>&1 & pids+=($!)
sleep 1
"$B/bin/lcm_synth" --loop >"$log/synth.log" 2>&1 & pids+=($!)
tools/spy "$B" >"$log/spy.log" 2>&1 & pids+=($!)
# wait for the main window and a few seconds of traffic
for _ in $(seq 40); do xdotool search --name '^LCM Spy$' >/dev/null 2>&1 && break; sleep 0.25; done
main=$(xdotool search --name '^LCM Spy$' | head -1)
xdotool windowmove "$main" 0 0 windowsize "$main" 800 190
sleep 4
# rows are sorted by channel name: ARM_JOINT_SETPOINT, ARM_JOINT_STATE, ARM_SCENE, ARM_STATUS, ...
xdotool mousemove 40 75 click --repeat 2 --delay 100 1
for _ in $(seq 40); do xdotool search --name '^ARM_STATUS$' >/dev/null 2>&1 && break; sleep 0.25; done
det=$(xdotool search --name '^ARM_STATUS$' | head -1)
[ -n "$det" ] || { echo "FAIL: the ARM_STATUS detail window did not open"; exit 1; }
xdotool windowmove "$det" 0 195 windowsize "$det" 800 705
sleep 3
mkdir -p "$(dirname "$out")"
import -window root -colors 64 "$out"
echo "PASS: screenshot $out ($(stat -c %s "$out") bytes)"
