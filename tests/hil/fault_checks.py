#!/usr/bin/python3
"""tests/hil/fault_checks.py inproc|vm - make test's fault-injection checks (issue 11, docs/faults.md).

  inproc  lockstep, in-process CAN (armctl --can inproc: the simulated robot is a thread on an
          in-process bus; the faults act on the robot's side of that bus): a silent puck, 50 % of
          the robot's frames lost, replies delayed beyond the reply timeout, the robot's side dead
          (the plant thread stops), operator E-stop, pendant E-stop and the safety module's torque limit
          mid-line, NaN / infinite / out-of-workspace / unreachable goals and a goal that drives a
          joint into its limit while holding
  vm      one VM boot (native vcan where the kernel has it), armsim + armctl as processes over
          vcan0 with lcm-logger: armsim killed mid-line (SIGKILL), armctl killed mid-line (the
          safety module's heartbeat idles the arm); the LCM log is read to its end by lcmlog2csv

FAULT_ASAN=1 (default) runs the ASan/UBSan builds ($BUILD/asan/bin/armctl, armsim); FAULT_ASAN=0 the
normal ones. Prints one PASS:/FAIL: line per fault (with the measured latency) and per extra
property; exits 1 on any failure. The expected outcomes are docs/faults.md's table.
"""
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.path.abspath(os.environ.get("BUILD", "build"))
ASAN = os.environ.get("FAULT_ASAN", "1") != "0"
FAILS = 0


def check(name, ok, detail):
    global FAILS
    print("%s: %s (%s)" % ("PASS" if ok else "FAIL", name, detail))
    if not ok:
        FAILS += 1


# fault scenario -> (safe state, fault code name published, worst latency in cycles from the first
# affected cycle to the safe state, worst detection -> safe state in cycles)
EXPECT = {
    "fault_can_silent_puck": ("fault", "can_link", 4, 0),
    "fault_can_drop": ("fault", "can_link", 60, 0),
    # replies 30 ms late, past the next GET P: wam_bus's markers show them stale, every cycle misses
    # from the first affected one, FAULT at the miss_cycles_fault-th (as a silent puck)
    "fault_can_delay": ("fault", "can_link", 4, 0),
    "fault_sim_kill": ("fault", "can_link", 4, 0),
    "fault_estop": ("estop", "safety_estop", 0, 0),
    # the pendant's E-stop brakes the arm at once; wam_bus decodes the safety module's 0x540 broadcast
    # (and reads its MODE/PEN) and the controller goes to ESTOP in the cycle that sees it (<= 2)
    "fault_pendant_estop": ("estop", "safety_estop", 2, 0),
    # the safety module's TL2 lowered below the arm's torques: it idles the arm on the next torque
    # frame; the controller sees the broadcast and the TORQUE fault in PEN and goes to FAULT (<= 2)
    "fault_torque_limit": ("fault", "safety_idle", 2, 0),
    "fault_goal_nan": ("refused", "goal_refused", 0, 0),
    "fault_goal_inf": ("refused", "goal_refused", 0, 0),
    "fault_goal_out_of_workspace": ("refused", "goal_refused", 0, 0),
    # the reach and limit predictions run in slices of the control cycle (goal_admission.h,
    # admission_work_per_cycle): the verdict comes when they end, before anything moves (measured 9
    # and 22 cycles, make bench goal_admission_cycles_*)
    "fault_goal_unreachable": ("refused", "goal_refused", 30, 0),
    # a line that, with joint 3 held (policy fixed), swings joint 1 into its limit: refused up front
    "fault_goal_joint_limit": ("refused", "goal_refused", 30, 0),
    "fault_ctl_kill": ("idle", None, 52, 0),  # heartbeat 0.1 s = 50 cycles (+2)
}


# the published text each fault must carry (a substring of its first ARM_FAULT)
TEXT = {
    "fault_pendant_estop": "safety module: E-stop (pendant)",
    "fault_torque_limit": "safety module idled the pucks (torque fault)",
    "fault_goal_joint_limit": "joint 1 would run into its upper limit",
}


def ctl_json(out, n, names):
    """The controller's own summary of a run (counters report.json does not copy)."""
    p = os.path.join(out, n, "ctl.json") if len(names) > 1 else os.path.join(out, "ctl.json")
    with open(p) as fh:
        return json.load(fh)


def run(out, names, transport):
    specs = [os.path.join(ROOT, "config", "scenarios", n + ".ini") for n in names]
    cmd = [os.path.join(ROOT, "tools", "hil")] + specs + ["--out", out, "--build", BUILD, "--quiet",
                                                           "--no-plots", "--transport", transport]
    if ASAN:
        cmd.append("--asan")
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if r.returncode != 0:
        print("FAIL: tools/hil ran the fault batch (exit %d): %s" % (r.returncode, r.stderr.strip()[-800:]))
        sys.exit(1)
    reps = {}
    for n in names:
        p = os.path.join(out, n, "report.json") if len(names) > 1 else os.path.join(out, "report.json")
        with open(p) as fh:
            reps[n] = json.load(fh)
    return reps


def check_fault(n, r):
    state, code, worst, det_safe = EXPECT[n]
    names = [f["name"] for f in r.get("faults") or []]
    text = (r.get("faults") or [{}])[0].get("text", "")
    lat = r.get("fault_latency_cycles")
    sad = r.get("safe_after_detect_cycles")
    ok = (r.get("fault_detected") == 1 and r.get("safe_state") == state and r.get("crashed") == 0 and
          lat is not None and 0 <= lat <= worst and sad is not None and sad <= det_safe and
          (code is None or (names and names[0] in (code if isinstance(code, tuple) else (code,)))) and
          TEXT.get(n, "") in text)
    check("%s -> %s" % (n, state), ok,
          "%s, latency %s cycles (first affected cycle %s -> safe %s; detected at cycle %s, safe %s cycles "
          "after detection), bound %d, fault %s, crashed %s, %s" %
          (r.get("can_transport"), lat, r.get("fault_inject_cycle"),
           (r.get("fault_inject_cycle") or 0) + (lat or 0), r.get("fault_detect_cycle"), sad, worst,
           names[0] if names else "-", r.get("crashed"), "asan" if ASAN else "plain") +
          (" \"%s\"" % text if n in TEXT else ""))
    return ok


def main():
    mode = sys.argv[1] if len(sys.argv) > 1 else "inproc"
    if mode == "inproc":
        names = ["fault_can_silent_puck", "fault_can_drop", "fault_can_delay", "fault_sim_kill", "fault_estop",
                 "fault_pendant_estop", "fault_torque_limit", "fault_goal_nan", "fault_goal_inf",
                 "fault_goal_out_of_workspace", "fault_goal_unreachable", "fault_goal_joint_limit"]
        out = os.path.join(BUILD, "hil-test", "faults-inproc")
        reps = run(out, names, "inproc")
        for n in names:
            check_fault(n, reps[n])
        r = reps["fault_can_silent_puck"]
        check("silent puck: detected at the miss_cycles_fault-th missed cycle",
              r["fault_detect_cycle"] - r["link_first_miss_cycle"] + 1 == r["miss_cycles_fault"],
              "misses from cycle %s, fault at %s, miss_cycles_fault %s" %
              (r["link_first_miss_cycle"], r["fault_detect_cycle"], r["miss_cycles_fault"]))
        r = reps["fault_can_drop"]
        check("50 % drop: degraded from the first affected cycle, fault when one puck missed miss_cycles_fault in a row",
              r["link_first_miss_cycle"] == r["fault_inject_cycle"] and
              r.get("can_max_consecutive_miss") == r["miss_cycles_fault"],
              "degraded from cycle %s, fault at %s, worst run of misses %s, %s lost replies, %s cycles degraded" %
              (r["link_first_miss_cycle"], r["fault_detect_cycle"], r.get("can_max_consecutive_miss"),
               r["can_lost_replies"], r.get("can_degraded_cycles")))
        for n in ("fault_can_silent_puck", "fault_can_delay", "fault_sim_kill", "fault_estop", "fault_pendant_estop",
                  "fault_torque_limit"):
            r = reps[n]
            il = r.get("robot_idle_latency_cycles")
            if n == "fault_sim_kill":
                continue  # the robot thread is dead: nothing on its side records
            check("%s: the robot's pucks leave TORQUE within latency + 1" % n,
                  il is not None and il <= r["fault_latency_cycles"] + 1,
                  "robot side %s cycles, controller side %s" % (il, r["fault_latency_cycles"]))
        r = reps["fault_can_delay"]
        c = ctl_json(out, "fault_can_delay", names)
        check("delayed replies: a link FAULT at the miss_cycles_fault-th late cycle, before the safety module acts",
              r["link_first_miss_cycle"] == r["fault_inject_cycle"] and
              r["fault_detect_cycle"] - r["link_first_miss_cycle"] + 1 == r["miss_cycles_fault"] and
              c.get("can_unconfirmed_replies", 0) >= r["miss_cycles_fault"] - 1 and
              not any((r.get("safety_faults") or {}).values()),
              "misses from cycle %s, fault at %s, %s position replies without their cycle's marker, %s markers "
              "sent, safety module faults %s" %
              (r["link_first_miss_cycle"], r["fault_detect_cycle"], c.get("can_unconfirmed_replies"),
               c.get("can_resync_markers"), r.get("safety_faults")))
        for n in ("fault_pendant_estop", "fault_torque_limit"):
            r = reps[n]
            c = ctl_json(out, n, names)
            check("%s: the safety module's 0x540 broadcast decoded, the controller safe within 2 cycles" % n,
                  c.get("can_safety_broadcasts", 0) >= 2 and r["fault_latency_cycles"] <= 2 and
                  r.get("robot_idle_latency_cycles") is not None and
                  r["fault_latency_cycles"] <= r["robot_idle_latency_cycles"] + 1,
                  "%s broadcasts (activate + idle), robot braked after %s cycles, controller %s after %s" %
                  (c.get("can_safety_broadcasts"), r.get("robot_idle_latency_cycles"), r["safe_state"],
                   r["fault_latency_cycles"]))
        for n in names:
            if n.startswith("fault_goal_"):
                r = reps[n]
                check("%s: the set-point did not move" % n,
                      r.get("refused_setpoint_change_rad") == 0.0 and r["status"] == "completed" and
                      r["final_state"] == "hold",
                      "max |q_sp - q_sp(before)| = %s rad after the refusal, final state %s, %s" %
                      (r.get("refused_setpoint_change_rad"), r["final_state"], r["faults"][0]["text"]))
    elif mode == "vm":
        names = ["fault_sim_kill", "fault_ctl_kill"]
        reps = run(os.path.join(BUILD, "hil-test", "faults-vm"), names, "auto")
        for n in names:
            check_fault(n, reps[n])
            r = reps[n]
            rows = r.get("lcm_log_rows") or {}
            check("%s: LCM log complete and readable" % n, r.get("lcm_log_ok") == 1,
                  "lcmlog2csv rows %s" % ", ".join("%s %d" % kv for kv in sorted(rows.items())))
        r = reps["fault_sim_kill"]
        js = (r.get("lcm_log_rows") or {}).get("ARM_JOINT_STATE")
        check("fault_sim_kill: every cycle's joint state is in the log", js == r.get("cycles"),
              "ARM_JOINT_STATE rows %s, controller cycles %s" % (js, r.get("cycles")))
        check("fault_sim_kill: ARM_FAULT published and logged", (r.get("lcm_log_rows") or {}).get("ARM_FAULT", 0) >= 1,
              "ARM_FAULT rows %s; armsim exit %s (the injected SIGKILL)" %
              ((r.get("lcm_log_rows") or {}).get("ARM_FAULT"), r.get("armsim_exit")))
        r = reps["fault_ctl_kill"]
        check("fault_ctl_kill: the safety module's heartbeat idled the arm",
              (r.get("safety_faults") or {}).get("heartbeat") == 1 and r.get("safe_state") == "idle",
              "heartbeat faults %s, pucks IDLE %s robot cycles after the controller's last cycle "
              "(heartbeat timeout %s cycles); armctl exit %s (the injected SIGKILL)" %
              ((r.get("safety_faults") or {}).get("heartbeat"), r.get("robot_idle_latency_cycles"),
               r.get("heartbeat_timeout_cycles"), r.get("armctl_exit")))
    else:
        sys.stderr.write(__doc__)
        sys.exit(2)
    sys.exit(1 if FAILS else 0)


if __name__ == "__main__":
    main()
