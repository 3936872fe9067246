#!/usr/bin/env python3
"""Script check of armkin (make test): runs the CLI on a few cases and checks the
JSON values and the exit codes. Prints PASS:/FAIL: lines; exit 1 on any failure."""
import json
import math
import subprocess
import sys

ARMKIN = sys.argv[1] if len(sys.argv) > 1 else "build/bin/armkin"
fails = 0


def check(name, ok, detail=""):
    global fails
    print(("PASS: " if ok else "FAIL: ") + name + ("" if ok else "  " + detail))
    if not ok:
        fails += 1


def run(*args):
    p = subprocess.run([ARMKIN, *args], capture_output=True, text=True, timeout=30)
    return p.returncode, p.stdout, p.stderr


def near(a, b, tol):
    return all(abs(x - y) <= tol for x, y in zip(a, b)) and len(a) == len(b)


def matvec(J, x):
    return [sum(r[i] * x[i] for i in range(len(x))) for r in J]


W7 = "config/robots/wam7.ini"
W4 = "config/robots/wam4.ini"
HU = "config/robots/hubo_arm.ini"

# FK vectors of wam.md §1.2
for q, p in [("0,0,0,0,0,0,0", [0, 0, 0.9109]),
             ("0,-2,0,3.13,0,0,0", [-0.21164, 0, 0.00672]),
             ("0.5,0.3,-0.4,1.2,0.2,-0.6,0.9", [0.52421, 0.12703, 0.62420])]:
    rc, out, err = run("--robot", W7, "--q", q)
    ok = rc == 0
    if ok:
        d = json.loads(out)
        ok = near(d["position"], p, 6e-5) and d["robot"] == "wam7" and len(d["jacobian"]) == 6 \
            and all(len(r) == 7 for r in d["jacobian"]) and len(d["rotation"]) == 3
    check("armkin wam7 fk q=" + q, ok, out + err)

# q = 0 of the WAM is singular (wrist and shoulder aligned, wrist centre on the base axis)
rc, out, err = run("--robot", W7, "--q", "0,0,0,0,0,0,0")
d = json.loads(out) if rc == 0 else {}
check("armkin wam7 q=0 singular", rc == 0 and d["manipulability"] < 1e-9 and d["singularity"] != "regular", out + err)

# twist solve: J·qdot reproduces the twist, qdot[k-1] = 0
q = "0.1,0.2,0.3,0.4,0.5,0.6,0.7"
V = [0.05, -0.02, 0.03, 0.1, -0.2, 0.05]
rc, out, err = run("--robot", W7, "--q", q, "--fixed-joint", "3", "--twist", ",".join(map(str, V)))
ok = rc == 0
if ok:
    d = json.loads(out)
    ok = d["status"] == "ok" and d["fixed_joint"] == 3 and abs(d["qdot"][2]) < 1e-12 \
        and near(matvec(d["jacobian"], d["qdot"]), V, 1e-7) and d["singularity"] == "regular" \
        and d["within_limits"] is True and isinstance(d["det_jw"], float) \
        and abs(d["det_jw"] - d["manipulability"] ** 2) <= 1e-9 * max(1.0, d["det_jw"])
check("armkin wam7 twist solve", ok, out + err)

# wrist reference: position rows at the wrist centre
rc, out, err = run("--robot", W7, "--q", q, "--ref", "wrist")
check("armkin wam7 --ref wrist", rc == 0 and json.loads(out)["ref"] == "wrist", out + err)

# the joint-space inertia: symmetric, the links' plus the rotors' reflected inertia on the diagonal only
# (the robot file's rotor_inertia_kgm2, in joint order), and positive definite (Cholesky)
rc, out, err = run("--robot", W7, "--q", "0,0.1,0,1.7,-0.1,0.35,0")
d = json.loads(out) if rc == 0 else {}
rot = [float(l.split("=")[1].split(";")[0]) for l in open(W7) if l.strip().startswith("rotor_inertia_kgm2")]
M, ML = d.get("mass_matrix_kgm2", []), d.get("mass_matrix_links_kgm2", [])
ok = len(M) == 7 and len(ML) == 7 and len(rot) == 7
ok = ok and all(abs(M[i][j] - M[j][i]) <= 1e-9 for i in range(7) for j in range(7))
ok = ok and all(abs(M[i][j] - ML[i][j] - (rot[i] if i == j else 0.0)) <= 1e-6 for i in range(7) for j in range(7))
if ok:
    L = [[0.0] * 7 for _ in range(7)]
    for i in range(7):
        for j in range(i + 1):
            v = M[i][j] - sum(L[i][k] * L[j][k] for k in range(j))
            if i == j:
                ok = ok and v > 0
                L[i][i] = math.sqrt(max(v, 1e-30))
            else:
                L[i][j] = v / L[j][j]
check("armkin wam7 mass matrix: symmetric, links + rotor inertias on the diagonal, positive definite", ok,
      "rotors %s, diag %s" % (rot, [M[i][i] for i in range(len(M))]))

# 4-DOF position-only, joint 3 fixed (the paper's experiment)
Vp = [0.02, 0.01, -0.03]
rc, out, err = run("--robot", W4, "--q", "0.3,0.5,-0.2,1.4", "--velocity", ",".join(map(str, Vp)), "--fixed-joint", "3")
ok = rc == 0
if ok:
    d = json.loads(out)
    ok = d["status"] == "ok" and near(matvec(d["jacobian"][:3], d["qdot"]), Vp, 1e-7) and d["det_jw"] is None
check("armkin wam4 velocity solve", ok, out + err)

# HUBO: wrist centre 0.69 m below the shoulder at q = 0
rc, out, err = run("--robot", HU, "--q", "0,0,0,-0.202249,0,0.5,0")
ok = rc == 0
if ok:
    d = json.loads(out)
    ok = abs(d["measures"]["sw_distance"] - 0.6935424) < 1e-5 and d["singularity"] == "inescapable"
check("armkin hubo stretch inescapable", ok, out + err)

# singular square solve reports 'singular' (home: wrist axes 5 and 7 aligned)
rc, out, err = run("--robot", W7, "--q", "0,-2,0,3.13,0,0,0", "--twist", "0.01,0,0,0,0,0")
ok = rc == 0 and json.loads(out)["status"] == "singular"
check("armkin singular status", ok, out + err)

# bad input: exit 2, the argument named on stderr, nothing on stdout
for name, args, word in [
    ("wrong joint count", ["--robot", W7, "--q", "0,0,0"], "--q"),
    ("NaN", ["--robot", W7, "--q", "0,0,nan,0,0,0,0"], "--q"),
    ("inf", ["--robot", W7, "--q", "0,0,inf,0,0,0,0"], "--q"),
    ("junk number", ["--robot", W7, "--q", "0,0,x,0,0,0,0"], "--q"),
    ("unknown flag", ["--robot", W7, "--q", "0,0,0,0,0,0,0", "--bogus", "1"], "--bogus"),
    ("missing robot file", ["--robot", "config/robots/nope.ini", "--q", "0"], "--robot"),
    ("invalid robot file", ["--robot", "Makefile", "--q", "0"], "--robot"),
    ("missing --robot", ["--q", "0"], "--robot"),
    ("missing --q", ["--robot", W7], "--q"),
    ("bad fixed joint", ["--robot", W7, "--q", "0,0,0,0,0,0,0", "--fixed-joint", "9", "--twist", "0,0,0,0,0,0"],
     "--fixed-joint"),
    ("short twist", ["--robot", W7, "--q", "0,0,0,0,0,0,0", "--twist", "0,0,0"], "--twist"),
    ("bad ref", ["--robot", W7, "--q", "0,0,0,0,0,0,0", "--ref", "elbow"], "--ref"),
    ("no wrist ref", ["--robot", W4, "--q", "0,0,0,0", "--ref", "wrist"], "--ref"),
    ("missing value", ["--robot", W7, "--q"], "--q"),
    # issue 15 item 10: hex, inf and nan are not numbers; an overlong list says so
    ("hex number", ["--robot", W7, "--q", "0x10,0,0,0,0,0,0"], "value 1 ('0x10') is not a finite decimal number"),
    ("hex exponent", ["--robot", W4, "--q", "0,0,0,0", "--velocity", "0x1p3,0,0"], "--velocity: value 1"),
    ("overflow", ["--robot", W7, "--q", "1e400,0,0,0,0,0,0"], "value 1 ('1e400') is not a finite decimal"),
    ("too many values", ["--robot", W7, "--q", "1,2,3,4,5,6,7,8,9"], "--q: too many values: 9, at most 8"),
    ("hex fixed joint", ["--robot", W7, "--q", "0,0,0,0,0,0,0", "--fixed-joint", "0x3", "--twist", "0,0,0,0,0,0"],
     "--fixed-joint: must be an integer"),
    ("repeated option", ["--robot", W7, "--q", "0,0,0,0,0,0,0", "--q", "0,0,0,0,0,0,0"], "--q: given twice"),
]:
    rc, out, err = run(*args)
    check("armkin bad input: " + name, rc == 2 and out == "" and word in err, "rc=%d out=%r err=%r" % (rc, out, err))

# --help: every option has a one-line description; a bad value prints its option's line, an unknown
# option the list of options
OPTIONS = ["--robot", "--q", "--fixed-joint", "--twist", "--velocity", "--ref", "--help"]
rc, out, err = run("--help")
lines = {l.split()[0]: l for l in out.splitlines() if l.startswith("  --")}
check("armkin --help describes every option", rc == 0 and all(o in lines and len(lines[o].split()) >= 3
                                                                for o in OPTIONS), out)
rc, out, err = run("--robot", W7, "--q", "0,0,0,0,0,0,0", "--ref", "elbow")
check("armkin bad value prints the option's line", rc == 2 and "\n  --ref tool|wrist " in err, err)
rc, out, err = run("--robot", W7, "--q", "0,0,0,0,0,0,0", "--bogus", "1")
check("armkin unknown option lists the options", rc == 2 and all(("  " + o) in err for o in OPTIONS), err)

sys.exit(1 if fails else 0)
