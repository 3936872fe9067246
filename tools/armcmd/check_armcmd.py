#!/usr/bin/env python3
"""Script check of armcmd's command line (make test, label armcmd-cli): every case uses --dry-run,
so nothing is sent and no network is needed. Bad values, repeated and unknown options are refused
with exit 2 and the option's line of --help (issue 15 item 10, issue 20); --help describes every
option. Prints PASS:/FAIL: lines; exit 1 on any failure."""
import subprocess
import sys

ARMCMD = sys.argv[1] if len(sys.argv) > 1 else "build/bin/armcmd"
fails = 0
OPTIONS = ["--lcm-url", "--dry-run", "--joints", "--help", "--to", "--from", "--quat", "--speed", "--angular-speed", "--frame",
           "--loop", "--fixed-joint", "--policy", "--sine", "--id"]


def check(name, ok, detail=""):
    global fails
    print(("PASS: " if ok else "FAIL: ") + name + ("" if ok else "  " + detail))
    if not ok:
        fails += 1


def run(*args):
    p = subprocess.run([ARMCMD, *args], capture_output=True, text=True, timeout=30)
    return p.returncode, p.stdout, p.stderr


rc, out, err = run("--help")
lines = {l.split()[0]: l for l in out.splitlines() if l.startswith("  --")}
missing = [o for o in OPTIONS if o not in lines or len(lines[o].split()) < 3]
check("armcmd --help describes every option in one line", rc == 0 and not missing, "missing %s: %s" % (missing, out))

G = ["--dry-run", "goal", "--to", "0.5,0.1,0.3"]
# refused: exit 2, the option named, its line of --help on stderr
for name, args, opt in [
    ("--joints x (was atoi: 0)", ["--dry-run", "--joints", "x", "estop"], "--joints"),
    ("--joints 7x", ["--dry-run", "--joints", "7x", "estop"], "--joints"),
    ("--joints 0", ["--dry-run", "--joints", "0", "estop"], "--joints"),
    ("--joints 0x7", ["--dry-run", "--joints", "0x7", "estop"], "--joints"),
    ("repeated --to (the later silently won)", G + ["--to", "0.1,0.1,0.1"], "--to"),
    ("repeated --speed", G + ["--speed", "0.1", "--speed", "0.2"], "--speed"),
    ("repeated --dry-run", ["--dry-run", "--dry-run", "estop"], "--dry-run"),
    ("hex coordinate", ["--dry-run", "goal", "--to", "0x1,0,0"], "--to"),
    ("inf coordinate", ["--dry-run", "goal", "--to", "inf,0,0"], "--to"),
    ("overflow coordinate", ["--dry-run", "goal", "--to", "1e999,0,0"], "--to"),
    ("denormal speed", G + ["--speed", "5e-324"], "--speed"),
    ("four coordinates", ["--dry-run", "goal", "--to", "1,2,3,4"], "--to"),
    ("blank in a list", ["--dry-run", "goal", "--to", "1, 2,3"], "--to"),
    ("bad frame", G + ["--frame", "moon"], "--frame"),
    ("bad loop", G + ["--loop", "half"], "--loop"),
    ("bad policy", G + ["--policy", "random"], "--policy"),
    ("fixed joint 1.5", G + ["--fixed-joint", "1.5"], "--fixed-joint"),
    ("bad sine", G + ["--sine", "0.2"], "--sine"),
    ("negative id", G + ["--id", "-3"], "--id"),
    ("missing value", G + ["--speed"], "--speed"),
    ("value on a flag", ["--dry-run=1", "estop"], "--dry-run"),
    ("goal option on estop", ["--dry-run", "estop", "--to", "1,2,3"], "--to"),
    ("goal option on pelvis", ["--dry-run", "pelvis", "hold", "--quat", "1,0,0,0"], "--quat"),
]:
    rc, out, err = run(*args)
    line = lines.get(opt, "\0")
    check("armcmd refuses " + name, rc == 2 and out == "" and err.startswith("armcmd: " + opt) and line in err,
          "rc=%d out=%r err=%r" % (rc, out, err))

rc, out, err = run("--dry-run", "--bogus", "estop")
check("armcmd refuses an unknown option, listing the options",
      rc == 2 and "--bogus: unknown option" in err and all(lines[o] in err for o in OPTIONS), err)
rc, out, err = run("--dry-run", "fly")
check("armcmd refuses an unknown command", rc == 2 and "unknown command 'fly'" in err, err)
rc, out, err = run("--dry-run", "estop", "now")
check("armcmd refuses an extra argument", rc == 2 and "unexpected argument 'now'" in err, err)

# accepted: both option forms, options before or after the command, negative numbers
for name, args, want in [
    ("--joints=4 and --fixed-joint=2", ["--dry-run", "--joints=4", "goal", "--to", "0.5,0.1,0.3", "--fixed-joint=2"],
     "ARM_GOAL"),
    ("a negative coordinate", ["--dry-run", "goal", "--to", "-0.01,0.25,0.09", "--speed", "1e-3"], "ARM_GOAL"),
    ("options after the command", ["goal", "--to", "0.5,0.1,0.3", "--dry-run", "--joints", "7"], "ARM_GOAL"),
    ("a pelvis target", ["--dry-run", "pelvis", "-0.1,0,0.8", "--speed", "0.05"], "ARM_PELVIS_CMD"),
    ("an angular speed", ["--dry-run", "goal", "--to", "0.5,0.1,0.3", "--angular-speed", "0.3"], "ARM_GOAL"),
    ("estop", ["--dry-run", "estop"], "ARM_OPERATOR_CMD"),
]:
    rc, out, err = run(*args)
    check("armcmd accepts " + name, rc == 0 and out.startswith(want), "rc=%d out=%r err=%r" % (rc, out, err))

# the controller's own check still runs after the parse (exit 1)
rc, out, err = run("--dry-run", "--joints", "4", "goal", "--to", "0.5,0.1,0.3", "--fixed-joint", "4")
check("armcmd: fixed joint 4 of 4 is the controller's refusal (exit 1)", rc == 1 and "would reject" in err, err)
# the controller's limits (default.ini [goal]) with the controller's reason
rc, out, err = run("--dry-run", "goal", "--to", "0.5,0.1,0.3", "--speed", "2.5")
check("armcmd: 2.5 m/s is refused with the controller's reason (exit 1)",
      rc == 1 and "speed 2.5 m/s outside [0.0001, 2]" in err, err)
rc, out, err = run("--dry-run", "goal", "--to", "0.5,0.1,0.3", "--angular-speed", "5")
check("armcmd: 5 rad/s is refused with the controller's reason (exit 1)",
      rc == 1 and "angular speed 5 rad/s outside (0, 4.1888]" in err, err)

sys.exit(1 if fails else 0)
