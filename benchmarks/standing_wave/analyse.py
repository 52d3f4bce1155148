#!/usr/bin/env python3
"""The period and decay rate of a standing wave from impm's statistics.csv.

Usage: analyse.py statistics.csv [mean level] [column]

The elevation eta = surface_height_0 - mean level (default 1). The zero
crossings are interpolated linearly between rows, the extrema by a parabola
through the largest |eta| between two crossings and its neighbours. The
period is twice the mean spacing of the crossings; the decay rate is the
least-squares slope of ln |eta| at the first four extrema after t = 0 (the
start, at rest, is not a normal mode: Prosperetti 1981).
"""
import csv
import math
import sys


def analyse(path, level=1.0, column="surface_height_0"):
    t, eta = [], []
    with open(path) as f:
        for row in csv.DictReader(f):
            t.append(float(row["time"]))
            eta.append(float(row[column]) - level)
    zeros = []
    for i in range(len(t) - 1):
        if eta[i] == 0 or eta[i] * eta[i + 1] < 0:
            zeros.append(t[i] + (t[i + 1] - t[i]) * eta[i] / (eta[i] - eta[i + 1]))
    extrema = []
    bounds = [0] + [i for i in range(len(t) - 1) if eta[i] * eta[i + 1] < 0]
    for a, b in zip(bounds[1:], bounds[2:]):
        i = max(range(a + 1, b + 1), key=lambda j: abs(eta[j]))
        if 0 < i < len(t) - 1:
            # The vertex of the parabola through rows i - 1, i, i + 1.
            y0, y1, y2 = eta[i - 1], eta[i], eta[i + 1]
            h = t[i + 1] - t[i]
            curvature = y0 - 2 * y1 + y2
            shift = 0.5 * (y0 - y2) / curvature if curvature != 0 else 0
            extrema.append((t[i] + shift * h, y1 - 0.25 * (y0 - y2) * shift))
    result = {"first zero": zeros[0] if zeros else float("nan")}
    if len(zeros) >= 2:
        result["period"] = 2 * (zeros[-1] - zeros[0]) / (len(zeros) - 1)
    used = extrema[:4]
    if len(used) >= 2:
        xs = [e[0] for e in used]
        ys = [math.log(abs(e[1])) for e in used]
        mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
        slope = (sum((x - mx) * (y - my) for x, y in zip(xs, ys))
                 / sum((x - mx) ** 2 for x in xs))
        result["decay rate"] = -slope
    result["zeros"] = zeros
    result["extrema"] = used
    return result


if __name__ == "__main__":
    r = analyse(sys.argv[1], float(sys.argv[2]) if len(sys.argv) > 2 else 1.0,
                sys.argv[3] if len(sys.argv) > 3 else "surface_height_0")
    print("first zero %.4f s, period %.4f s, decay rate %.4f /s (extrema %s)"
          % (r["first zero"], r.get("period", float("nan")),
             r.get("decay rate", float("nan")),
             ", ".join("%.3f: %.5f" % e for e in r["extrema"])))
