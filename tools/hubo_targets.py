#!/usr/bin/env python3
"""Grasp targets on a settled debris pile for the humanoid's HIL experiment (issue 9).

The "perception" of the experiment: reads what `armsim --dump-objects` wrote (the world as the
run starts it: the debris settled by ODE, the tool pose at the start) and picks grasp targets the
way the kinematic experiment does (tools/hubo_reach/reach_lib.c reach_make_target), on the
settled poses instead of the stacked ones:
  - a debris box with a free top (no other box over its footprint above its top face) and room
    for the hand (no neighbour whose top reaches the face within HAND_CLEARANCE_M of the grasp);
  - its top-face centre g (the face whose normal is closest to world up);
  - approached from above, tilted theta in [tilt_min, tilt_max] away from the shoulder
    (a = (sin t cos phi, sin t sin phi, -cos t), phi the azimuth from the shoulder to g);
  - the hand across the box: tool x along one of the box's four horizontal edge directions,
    the one needing the least rotation from the start orientation;
  - the tool point standoff_m short of g along the approach (a pre-grasp pose).
Seeded: the same dump and seed give the same targets.

Usage: hubo_targets.py DUMP.json --seed S --pile P --count N [--standoff M]
           [--tilt-min-deg A] [--tilt-max-deg B] [--shoulder x,y,z]
prints the [reachN] sections to stdout.
"""
import argparse
import json
import math
import random
import sys

# the right shoulder centre at the nominal stance (config/robots/hubo_body.ini: waist_to_shoulder
# (0, -0.242, 0.456) over the nominal waist height 0.806971 m)
SHOULDER_NOMINAL = (0.0, -0.242, 1.262971)


def col(R, k):
    return [R[3 * r + k] for r in range(3)]


def norm(v):
    return math.sqrt(sum(x * x for x in v))


def unit(v):
    n = norm(v)
    return [x / n for x in v]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def quat_wxyz(x, y, z):
    """Unit quaternion of the rotation whose columns are x, y, z (Shepperd)."""
    m = [[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]]
    tr = m[0][0] + m[1][1] + m[2][2]
    if tr > max(m[0][0], m[1][1], m[2][2]):
        s = 2 * math.sqrt(1 + tr)
        q = [0.25 * s, (m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s]
    elif m[0][0] > m[1][1] and m[0][0] > m[2][2]:
        s = 2 * math.sqrt(1 + m[0][0] - m[1][1] - m[2][2])
        q = [(m[2][1] - m[1][2]) / s, 0.25 * s, (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s]
    elif m[1][1] > m[2][2]:
        s = 2 * math.sqrt(1 + m[1][1] - m[0][0] - m[2][2])
        q = [(m[0][2] - m[2][0]) / s, (m[0][1] + m[1][0]) / s, 0.25 * s, (m[1][2] + m[2][1]) / s]
    else:
        s = 2 * math.sqrt(1 + m[2][2] - m[0][0] - m[1][1])
        q = [(m[1][0] - m[0][1]) / s, (m[0][2] + m[2][0]) / s, (m[1][2] + m[2][1]) / s, 0.25 * s]
    n = norm(q)
    q = [c / n for c in q]
    return q if q[0] >= 0 else [-c for c in q]


def box_geometry(o):
    """Up axis index and sign, top-face centre, footprint radius, lowest z of a box."""
    R, s, p = o["R"], o["size_m"], o["p_m"]
    k = max(range(3), key=lambda i: abs(R[6 + i]))
    sign = 1.0 if R[6 + k] > 0 else -1.0
    up = [sign * c for c in col(R, k)]
    g = [p[i] + 0.5 * s[k] * up[i] for i in range(3)]
    others = [i for i in range(3) if i != k]
    r_foot = 0.5 * math.hypot(s[others[0]], s[others[1]])
    z_extent = sum(abs(R[6 + i]) * 0.5 * s[i] for i in range(3))
    return k, others, g, r_foot, p[2] - z_extent


# the hand (a 5 cm sphere in the simulator) needs this much room beside the grasp point: no other box
# whose top reaches the grasp face may stand closer (centre to the grasp point, less its footprint)
HAND_CLEARANCE_M = 0.07


def free_boxes(objs):
    """Boxes with a free top (nothing over the footprint) and room for the hand (no neighbour as tall)."""
    geo = {i: box_geometry(o) for i, o in enumerate(objs) if not o["static"] and o["shape"] == 0}
    free = []
    for i, (_, _, g, rk, _) in geo.items():
        blocked = False
        for j, (_, _, gj, rj, zlow) in geo.items():
            if j == i:
                continue
            pj = objs[j]["p_m"]
            d = math.hypot(pj[0] - g[0], pj[1] - g[1])
            covered = zlow >= g[2] - 0.01 and d < rk + rj
            crowded = gj[2] > g[2] - 0.005 and d < rj + HAND_CLEARANCE_M
            if covered or crowded:
                blocked = True
                break
        if not blocked:
            free.append(i)
    return geo, free


def make_targets(dump, seed, pile, count, standoff, tilt_min, tilt_max, shoulder=SHOULDER_NOMINAL):
    objs = dump["objects"]
    geo, free = free_boxes(objs)
    if not free:
        raise ValueError("no debris box with a free top in the pile")
    rng = random.Random(seed * 1000003 + pile * 7919 + 1)
    order = free[:]
    rng.shuffle(order)
    Rs = dump["tool_R"]
    ready = [col(Rs, 0), col(Rs, 1), col(Rs, 2)]
    out = []
    for n in range(count):
        i = order[n % len(order)]
        _, others, g, _, _ = geo[i]
        phi = math.atan2(g[1] - shoulder[1], g[0] - shoulder[0])
        th = rng.uniform(tilt_min, tilt_max)
        a = [math.sin(th) * math.cos(phi), math.sin(th) * math.sin(phi), -math.cos(th)]
        best = None
        R = objs[i]["R"]
        for k in others:
            e = col(R, k)
            e = [e[0], e[1], 0.0]
            if norm(e) < 1e-6:
                continue
            for sgn in (1.0, -1.0):
                ee = unit([sgn * c for c in e])
                ea = dot(ee, a)
                x = unit([ee[c] - ea * a[c] for c in range(3)])
                y = cross(a, x)
                tr = dot(ready[0], x) + dot(ready[1], y) + dot(ready[2], a)
                ang = math.acos(max(-1.0, min(1.0, 0.5 * (tr - 1.0))))
                if best is None or ang < best[0]:
                    best = (ang, x, y)
        _, x, y = best
        p = [g[c] - standoff * a[c] for c in range(3)]
        out.append({"box": i, "target_m": p, "quat_wxyz": quat_wxyz(x, y, a), "grasp_m": g, "tilt_rad": th})
    return out


def sections(targets):
    lines = []
    for n, t in enumerate(targets, 1):
        lines.append("[reach%d]" % n)
        lines.append("target_m = %.6f, %.6f, %.6f" % tuple(t["target_m"]))
        lines.append("target_quat_wxyz = %.9f, %.9f, %.9f, %.9f" % tuple(t["quat_wxyz"]))
        lines.append("box = %d" % t["box"])
        lines.append("")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dump")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--pile", type=int, default=0)
    ap.add_argument("--count", type=int, default=10)
    ap.add_argument("--standoff", type=float, default=0.07)
    ap.add_argument("--tilt-min-deg", type=float, default=0.0)
    ap.add_argument("--tilt-max-deg", type=float, default=20.0)
    args = ap.parse_args()
    dump = json.load(open(args.dump))
    try:
        t = make_targets(dump, args.seed, args.pile, args.count, args.standoff, math.radians(args.tilt_min_deg),
                         math.radians(args.tilt_max_deg))
    except ValueError as e:
        sys.exit("hubo_targets: %s" % e)
    sys.stdout.write(sections(t))


if __name__ == "__main__":
    main()
