#!/usr/bin/env python3
"""impm's standing wave against Prosperetti's initial-value solution.

Usage: compare.py statistics.csv x_probe [nu] [column]

Prints, at each extremum of the simulated elevation eta = surface_height - 1
(analyse.py), its value and time against a0 a(t) cos(k x_probe) of
prosperetti.py (a0 = 0.01, k = pi, g = 1, h = 1), and the largest difference
over the record in units of a0.
"""
import csv
import math
import sys

from analyse import analyse
from prosperetti import amplitude


def main():
    path, x = sys.argv[1], float(sys.argv[2])
    nu = float(sys.argv[3]) if len(sys.argv) > 3 else 0.005
    column = sys.argv[4] if len(sys.argv) > 4 else "surface_height_0"
    a0 = 0.01 * math.cos(math.pi * x)
    rows = list(csv.DictReader(open(path)))
    t = [float(r["time"]) for r in rows]
    eta = [float(r[column]) - 1 for r in rows]
    theory = amplitude(t, nu=nu, a0=a0)
    worst = max(abs(e - a) for e, a in zip(eta, theory)) / a0
    r = analyse(path, 1.0, column)
    print("%s: largest |eta - theory| = %.3f a0 over t <= %g s" % (path, worst, t[-1]))
    extrema = analyse_all(t, eta)
    for te, ee in extrema:
        at = amplitude([te], nu=nu, a0=a0)[0]
        print("  extremum t = %.3f: eta / a0 = %+.4f, theory %+.4f (ratio %.3f)"
              % (te, ee / a0, at / a0, ee / at))
    print("  zeros: " + ", ".join("%.3f" % z for z in r["zeros"]))


def analyse_all(t, eta):
    """All interior extrema (parabolic vertex between crossings)."""
    bounds = [0] + [i for i in range(len(t) - 1) if eta[i] * eta[i + 1] < 0]
    out = []
    for a, b in zip(bounds[1:], bounds[2:]):
        i = max(range(a + 1, b + 1), key=lambda j: abs(eta[j]))
        y0, y1, y2 = eta[i - 1], eta[i], eta[i + 1]
        c = y0 - 2 * y1 + y2
        s = 0.5 * (y0 - y2) / c if c != 0 else 0
        out.append((t[i] + s * (t[i + 1] - t[i]), y1 - 0.25 * (y0 - y2) * s))
    return out


if __name__ == "__main__":
    main()
