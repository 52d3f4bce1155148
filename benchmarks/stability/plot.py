#!/usr/bin/env python3
"""Figures and checks of seed 2 sections 5.1-5.2 from impm's stability.csv files.

Usage: plot.py OUTPUT_DIR FIGURE_DIR
OUTPUT_DIR is what benchmarks/stability/run wrote: cases.csv (one line per
case: case,dim,cells,scheme,masses,red,blue,xi_b,eta_r) and CASE/stability.csv
(xi,R_exact,R_original,R_one_cell,R_two_cell). Writes PNGs to FIGURE_DIR and
prints the checks against the paper's text.

Besides impm's columns, the fully-reconstructed-mass panels of the USL figures
show the one-cell formula (eq. 75) evaluated with fully reconstructed nodal
masses, which the paper plots in Figs. 5D-F, 6 and 7; impm's R_one_cell
always uses the cell's own points (the paper's "1-cell formula" masses,
M_I = 0.005 kg at xi_r = -0.99). This script recomputes impm's R_one_cell the
same way first and stops if it does not match, so the extra curve is the same
formula with only the masses changed.
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

XB = ["-0.99", "0", "0.99"]
PANEL = "ABCDEF"


def load(out):
    cases = {}
    with open(os.path.join(out, "cases.csv")) as f:
        for row in csv.DictReader(f):
            with open(os.path.join(out, row["case"], "stability.csv")) as g:
                data = {k: [] for k in ("xi", "R_exact", "R_original", "R_one_cell", "R_two_cell")}
                for r in csv.DictReader(g):
                    for k in data:
                        data[k].append(float(r[k]))
            row["data"] = data
            cases[row["case"]] = row
    return cases


def one_cell_1d(case, xi_r, full):
    """Eq. 75 over all cells of a 1D case (m_p = 1 kg, h = 1 m, R = alpha).

    As in impm (and seed 2), the fixed Right end node counts with its mass."""
    n, red, blue = int(case["cells"]), int(case["red"]), int(case["blue"])
    xi = [0.0] * n
    xi[blue] = float(case["xi_b"])
    xi[red] = xi_r
    lower = [(1 - s) / 2 for s in xi]  # share of node c
    upper = [(1 + s) / 2 for s in xi]  # share of node c + 1
    nodal = [0.0] * (n + 1)
    for c in range(n):
        nodal[c] += lower[c]
        nodal[c + 1] += upper[c]
    best = math.inf
    for c in range(n):
        a, b = (nodal[c], nodal[c + 1]) if full else (lower[c], upper[c])
        s = (1 / a if a > 0 else 0) + (1 / b if b > 0 else 0)
        if s > 0:
            best = min(best, 2 / math.sqrt(s))
    return best


def panel(ax, case, title, usl, extra_one_cell=False, exact_label="exact (20-cell system)"):
    d = case["data"]
    x = d["xi"]
    # The exact curve is drawn wide underneath, so that it shows where a
    # formula coincides with it.
    ax.plot(x, d["R_exact"], "k-", lw=3.0, label=exact_label, zorder=1)
    ax.plot(x, d["R_two_cell"], "-", color="tab:red", lw=1.4, label="2-cell formula")
    if usl:
        ax.plot(x, d["R_one_cell"], "-", color="tab:blue", lw=1.2, label="1-cell formula (impm, cell's own masses)")
        if extra_one_cell:
            ax.plot(x, [one_cell_1d(case, s, True) for s in x], ":", color="tab:cyan", lw=1.6,
                    label="1-cell formula, full masses (plot.py)")
    ax.plot(x, d["R_original"], "--", color="0.4", lw=1.0, label="original formula")
    ax.set_title(title, fontsize=9)
    ax.set_xlim(-1, 1)
    top = max(max(d["R_exact"]), max(d["R_two_cell"]), 1.0)
    ax.set_ylim(0, max(ax.get_ylim()[1], min(1.08 * top, 3.0)))
    ax.grid(alpha=0.3)
    ax.tick_params(labelsize=8)


def save(fig, path, handles_from):
    handles, labels = handles_from.get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 4), fontsize=8, frameon=False)
    fig.savefig(path, dpi=80)
    plt.close(fig)


def grid_figure(cases, path, suptitle, rows, usl):
    """rows: list of (label, case-name pattern with {xb})."""
    fig, axes = plt.subplots(len(rows), 3, figsize=(11, 3.1 * len(rows) + 0.8), squeeze=False, sharey="row")
    k = 0
    for i, (label, pattern, extra) in enumerate(rows):
        for j, xb in enumerate(XB):
            case = cases[pattern.format(xb=xb)]
            panel(axes[i][j], case, f"({PANEL[k]}) {label}, $\\xi_b$ = {xb}", usl, extra)
            axes[i][j].set_xlabel(r"$\xi_r$", fontsize=9)
            k += 1
        axes[i][0].set_ylabel("R", fontsize=9)
    fig.suptitle(suptitle, fontsize=10)
    fig.tight_layout(rect=(0, 0.09 if len(rows) == 1 else 0.05, 1, 0.96))
    save(fig, path, axes[-1][0])


def fig8(cases, path):
    fig, axes = plt.subplots(2, 3, figsize=(11, 7), sharey=True)
    colours = {"3": "tab:green", "5": "tab:orange", "10": "tab:purple"}
    k = 0
    for i, masses in enumerate(["partial", "full"]):
        for j, xb in enumerate(XB):
            ax = axes[i][j]
            for n, c in colours.items():
                d = cases[f"t1_musl_{masses}_xb{xb}_n{n}"]["data"]
                ax.plot(d["xi"], d["R_exact"], "-", color=c, lw=1.0, label=f"exact ({n}-cell system)", zorder=3)
            panel(ax, cases[f"t1_musl_{masses}_xb{xb}"],
                  f"({PANEL[k]}) {masses} masses, $\\xi_b$ = {xb}", False)
            ax.set_xlabel(r"$\xi_r$", fontsize=9)
            k += 1
        axes[i][0].set_ylabel("R", fontsize=9)
    fig.suptitle("Fig. 8: Test 1 (pair at the free end), MUSL; partial masses top, full bottom", fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 0.96))
    save(fig, path, axes[-1][0])


def fig12c(cases, path):
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.9))
    spec = [("2d_usl_full_red0", "(C) USL, red point in corner cell 0 (lower left)", True),
            ("2d_usl_full_red399", "USL, red point in corner cell 399 (top right)", True),
            ("2d_musl_partial_red0", "MUSL, partial masses, red in cell 0", False)]
    for ax, (name, title, usl) in zip(axes, spec):
        panel(ax, cases[name], title + r", $\eta_r$ = 0.99", usl, exact_label="exact (400-cell system)")
        ax.set_xlabel(r"$\xi_r$", fontsize=9)
    axes[0].set_ylabel("R", fontsize=9)
    fig.suptitle("Fig. 12C: 20 x 20 cells, one point per cell, free boundaries, "
                 "extended (orthogonal) 2-cell formula", fontsize=10)
    fig.tight_layout(rect=(0, 0.09, 1, 0.95))
    save(fig, path, axes[0])


def ratio_extremes(d):
    r = [t / e for t, e in zip(d["R_two_cell"], d["R_exact"])]
    i_max = max(range(len(r)), key=r.__getitem__)
    i_min = min(range(len(r)), key=r.__getitem__)
    return r[i_max], d["xi"][i_max], r[i_min], d["xi"][i_min]


def at(d, xi, key):
    i = min(range(len(d["xi"])), key=lambda k: abs(d["xi"][k] - xi))
    return d[key][i]


def main(out, figures):
    cases = load(out)

    # impm's R_one_cell must be eq. 75 with the cell's own masses.
    for name, case in cases.items():
        if case["dim"] == "1":
            d = case["data"]
            for xi, r in zip(d["xi"], d["R_one_cell"]):
                mine = one_cell_1d(case, xi, False)
                if abs(mine - r) > 1e-9 * max(1, r):
                    sys.exit(f"plot.py: {name} xi={xi}: R_one_cell {r} but eq. 75 gives {mine}")

    os.makedirs(figures, exist_ok=True)
    f = lambda n: os.path.join(figures, n)  # noqa: E731
    grid_figure(cases, f("fig05_usl_test1.png"),
                "Fig. 5: Test 1 (pair at the free end), USL; partial masses top, full bottom",
                [("partial masses", "t1_usl_partial_xb{xb}", False),
                 ("full masses", "t1_usl_full_xb{xb}", True)], True)
    grid_figure(cases, f("fig06_usl_test2.png"), "Fig. 6: Test 2 (interior pair), USL, full masses",
                [("full masses", "t2_usl_full_xb{xb}", True)], True)
    grid_figure(cases, f("fig07_usl_test3.png"),
                "Fig. 7: Test 3 (pair at the fixed end: red cell 18, blue cell 19), USL, full masses",
                [("full masses", "t3_usl_full_xb{xb}", True)], True)
    fig8(cases, f("fig08_musl_test1.png"))
    grid_figure(cases, f("fig09_musl_test2.png"), "Fig. 9: Test 2 (interior pair), MUSL, partial masses",
                [("partial masses", "t2_musl_partial_xb{xb}", False)], False)
    grid_figure(cases, f("fig10_musl_test3.png"),
                "Fig. 10: Test 3 (pair at the fixed end: red cell 18, blue cell 19), MUSL, partial masses",
                [("partial masses", "t3_musl_partial_xb{xb}", False)], False)
    fig12c(cases, f("fig12c_2d_usl.png"))
    fig, axes = plt.subplots(2, 3, figsize=(11, 7))
    for j, xb in enumerate(XB):
        panel(axes[0][j], cases[f"t3alt_usl_full_xb{xb}"], f"USL, full masses, $\\xi_b$ = {xb}", True, True)
        panel(axes[1][j], cases[f"t3alt_musl_partial_xb{xb}"], f"MUSL, partial masses, $\\xi_b$ = {xb}", False)
        axes[1][j].set_xlabel(r"$\xi_r$", fontsize=9)
    fig.suptitle("Test 3, other arrangement (blue cell 18, red cell 19 at the fixed end): "
                 "compare Figs. 7 and 10", fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 0.96))
    save(fig, f("test3_alternative.png"), axes[0][0])

    # ---- checks -----------------------------------------------------------
    print("Checks against seed 2 section 5.1-5.2 (R = critical time step / original formula's)")
    print()
    d = cases["t1_usl_full_xb0"]["data"]
    dp = cases["t1_usl_partial_xb0"]["data"]
    print(f"{'Test 1, USL, xi_b = 0, xi_r = -0.99':52s} {'impm':>8s} {'paper':>8s}")
    print(f"{'  R_exact':52s} {at(d, -0.99, 'R_exact'):8.4f} {0.88:8.2f}")
    print(f"{'  R_one_cell':52s} {at(d, -0.99, 'R_one_cell'):8.4f} {0.14:8.2f}")
    print(f"{'  R_two_cell, full masses':52s} {at(d, -0.99, 'R_two_cell'):8.4f} {0.91:8.2f}")
    print(f"{'  R_two_cell, partial masses (text cites Fig. 5B)':52s} {at(dp, -0.99, 'R_two_cell'):8.4f} {0.91:8.2f}")
    print()

    def extreme(prefix_ok, key, pick):
        best = None
        for name, c in cases.items():
            if c["dim"] != "1" or not prefix_ok(name, c):
                continue
            for xi, v in zip(c["data"]["xi"], c["data"][key]):
                if best is None or pick(v, best[0]):
                    best = (v, name, xi)
        return best

    lt, gt = (lambda a, b: a < b), (lambda a, b: a > b)
    musl = lambda n, c: c["scheme"] == "MUSL" and not n.endswith("extreme")  # noqa: E731
    usl = lambda n, c: c["scheme"] == "USL" and not n.endswith("extreme")  # noqa: E731
    musl20 = lambda n, c: musl(n, c) and c["cells"] == "20"  # noqa: E731
    rows = [("min R_exact, all MUSL 1D sweeps", extreme(musl, "R_exact", lt), "> 1 everywhere"),
            ("min R_exact, MUSL 20-cell sweeps", extreme(musl20, "R_exact", lt), "> 1 everywhere"),
            ("max R_exact, all MUSL 1D sweeps", extreme(musl, "R_exact", gt), ""),
            ("min R_exact, all USL 1D sweeps", extreme(usl, "R_exact", lt), "-> 0 at extremes"),
            ("max R_exact, all USL 1D sweeps", extreme(usl, "R_exact", gt), "< 1 (\"all smaller\")")]
    print(f"{'Extremes of the exact ratio':40s} {'value':>8s}  {'case':26s} {'xi_r':>6s}  paper")
    for label, (v, name, xi), paper in rows:
        print(f"{label:40s} {v:8.4f}  {name:26s} {xi:6.2f}  {paper}")
    for scheme in ("usl_full", "musl_partial"):
        e = cases[f"t1_{scheme}_xb0.9999_extreme"]["data"]
        label = f"{scheme.split('_')[0].upper()} Test 1, xi_b = 0.9999"
        print(f"{label:40s} {e['R_exact'][0]:8.4f}  {'(free-end node mass 5e-5)':26s} {e['xi'][0]:6.2f}")
    print()

    print("Fig. 8 (MUSL, Test 1): max |R_exact(n cells) / R_exact(20 cells) - 1| over xi_r and xi_b")
    for n in ("3", "5", "10"):
        worst = 0
        for xb in XB:
            for masses in ("partial", "full"):
                a = cases[f"t1_musl_{masses}_xb{xb}_n{n}"]["data"]["R_exact"]
                b = cases[f"t1_musl_{masses}_xb{xb}"]["data"]["R_exact"]
                worst = max(worst, max(abs(p / q - 1) for p, q in zip(a, b)))
        print(f"  {n:>2s} cells: {worst:.4f}")
    print("Fig. 8: mean |R_two_cell / R_exact - 1| over xi_r, MUSL Test 1 "
          "(paper: partial masses fit better)")
    for xb in XB:
        vals = []
        for masses in ("partial", "full"):
            d = cases[f"t1_musl_{masses}_xb{xb}"]["data"]
            vals.append(sum(abs(t / x - 1) for t, x in zip(d["R_two_cell"], d["R_exact"])) / len(d["xi"]))
        print(f"  xi_b = {xb:>5s}: partial {vals[0]:.4f}   full {vals[1]:.4f}")
    print("Figs. 8-10: mean |R_two_cell / R_exact - 1| over xi_r, MUSL partial masses "
          "(paper: good fit in Test 1, large deviation in Tests 2 and 3)")
    for t, label in (("t1", "Test 1"), ("t2", "Test 2"), ("t3", "Test 3"), ("t3alt", "Test 3, other")):
        vals = []
        for xb in XB:
            d = cases[f"{t}_musl_partial_xb{xb}"]["data"]
            vals.append(sum(abs(a / b - 1) for a, b in zip(d["R_two_cell"], d["R_exact"])) / len(d["xi"]))
        print(f"  {label:14s} " + "   ".join(f"xi_b = {xb}: {v:.4f}" for xb, v in zip(XB, vals)))
    print("Figs. 5D-F, 6, 7: max 1-cell formula with full masses / R_exact (paper: overestimates too much)")
    for t, label in (("t1", "Test 1"), ("t2", "Test 2"), ("t3", "Test 3"), ("t3alt", "Test 3, other")):
        worst = 0
        for xb in XB:
            c = cases[f"{t}_usl_full_xb{xb}"]
            worst = max([worst] + [one_cell_1d(c, x, True) / e for x, e in zip(c["data"]["xi"], c["data"]["R_exact"])])
        print(f"  {label:14s} {worst:.3f}")
    print()

    print("R_two_cell / R_exact per case (> 1: the formula overestimates the critical time step)")
    print(f"{'case':26s} {'max':>7s} {'at xi_r':>8s} {'min':>7s} {'at xi_r':>8s}")
    order = [n for n, c in cases.items()
             if c["dim"] == "1" and not n.endswith("extreme") and "_n" not in n]
    order += [n for n, c in cases.items() if c["dim"] == "2"]
    for name in order:
        mx, xmx, mn, xmn = ratio_extremes(cases[name]["data"])
        print(f"{name:26s} {mx:7.3f} {xmx:8.2f} {mn:7.3f} {xmn:8.2f}")
    print()

    print("2D (20 x 20 cells, eta_r = 0.99, free boundaries)")
    print(f"{'case':26s} {'xi_r':>6s} {'R_exact':>8s} {'R_two_cell':>10s}")
    for name in ("2d_usl_full_red0", "2d_usl_full_red399", "2d_musl_partial_red0"):
        d = cases[name]["data"]
        for xi in (-0.99, 0.0, 0.5, 0.9, 0.99):
            print(f"{name:26s} {at(d, xi, 'xi'):6.3f} {at(d, xi, 'R_exact'):8.4f} {at(d, xi, 'R_two_cell'):10.4f}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
