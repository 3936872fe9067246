#!/usr/bin/env python3
"""Independent check of hubo_reach --singular-targets' torso clearance (issue 19): reads its output on
stdin, and for each target's drawn configuration (the "# q_draw_rad" comment) computes, without any of
the project's code, the distance of the arm's capsules (config/robots/hubo_arm_collision.ini: upper arm
with the elbow offset, elbow, forearm, the hand to the tool point, the hand sphere) to the torso box,
by the DH rows of config/robots/hubo_arm.ini and a closed-form point-box distance sampled every 0.5 mm
along each axis. Exit 1 with the offenders when one is under CLEARANCE (m).

Usage: hubo_reach --singular-targets ... | check_singular_targets.py CLEARANCE
"""
import math
import sys

PI = math.pi
# (a, alpha, d, theta_offset) of joints 1..7, and the tool row (config/robots/hubo_arm.ini)
DH = [(0, PI / 2, 0, 0), (0, PI / 2, 0, -PI / 2), (0.035, -PI / 2, -0.35, PI / 2), (-0.035, PI / 2, 0, 0),
      (0, -PI / 2, -0.34, 0), (0, PI / 2, 0, 0), (0, 0, 0, 0)]
BASE = [(0, 0, -1), (-1, 0, 0), (0, 1, 0)]  # x0 = -z, y0 = -x, z0 = y of the shoulder frame ([base] rpy)
TORSO_C, TORSO_H = (0, 0.242, -0.206), (0.125, 0.15, 0.225)


def mat(R, p):
    return [R[0] + [p[0]], R[1] + [p[1]], R[2] + [p[2]], [0, 0, 0, 1]]


def mul(A, B):
    return [[sum(A[i][k] * B[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def dh(a, al, d, th):
    ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(al), math.sin(al)
    return [[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]]


def point(F, x, y, z):
    return [F[i][0] * x + F[i][1] * y + F[i][2] * z + F[i][3] for i in range(3)]


def box_dist(p):
    d = [abs(p[i] - TORSO_C[i]) - TORSO_H[i] for i in range(3)]
    if max(d) <= 0:
        return max(d)  # inside: minus the depth to the nearest face
    return math.sqrt(sum(x * x for x in d if x > 0))


def capsule(a, b, r):
    n = max(2, int(math.dist(a, b) / 0.0005) + 1)
    return min(box_dist([a[i] + (b[i] - a[i]) * k / (n - 1) for i in range(3)]) for k in range(n)) - r


def clearance(q):
    # the base rotation: its columns are x0, y0, z0 in the shoulder frame
    F = [mat([[BASE[c][r] for c in range(3)] for r in range(3)], [0, 0, 0])]
    for i, (a, al, d, to) in enumerate(DH):
        F.append(mul(F[-1], dh(a, al, d, q[i] + to)))
    F3, F4, F5, F7 = F[3], F[4], F[5], F[7]
    tool = point(F7, 0, 0, -0.16)
    parts = {
        "upper arm": min(capsule(point(F3, -0.035, -0.35, 0), point(F3, -0.035, 0, 0), 0.05),
                         capsule(point(F3, -0.035, 0, 0), point(F3, 0, 0, 0), 0.05)),
        "elbow": capsule(point(F4, 0.035, 0, 0), point(F4, 0, 0, 0), 0.045),
        "forearm": capsule(point(F5, 0, -0.34, 0), point(F5, 0, 0, 0), 0.04),
        "hand": min(capsule(point(F7, 0, 0, 0), tool, 0.045), box_dist(tool) - 0.05),
    }
    k = min(parts, key=parts.get)
    return parts[k], k


def main():
    lim = float(sys.argv[1])
    bad, n, least = [], 0, 1e9
    sec = None
    for line in sys.stdin:
        s = line.strip()
        if s.startswith("[reach"):
            sec = s
        elif s.startswith("# q_draw_rad"):
            q = [float(x) for x in s.split("=", 1)[1].split(",")]
            d, part = clearance(q)
            n += 1
            least = min(least, d)
            if d < lim:
                bad.append("%s: %s %.4f m" % (sec, part, d))
    print("%d targets, least link-torso distance at the drawn configuration %.4f m (>= %.3f)%s" %
          (n, least, lim, "; under it: " + ", ".join(bad) if bad else ""))
    sys.exit(1 if bad or n == 0 else 0)


if __name__ == "__main__":
    main()
