"""Draws the work-precision diagram from the CSV of `cargo xtask bench`
(xtask/src/work_precision.rs): the error against the cost per simulated
second, log-log, one curve per peer (and pair, where the CSV names one) and
communication step, each point labelled with its tolerance.

    plot_work_precision.py POINTS.csv FIGURE.png
"""

from __future__ import annotations

import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main() -> None:
    points, figure = sys.argv[1], sys.argv[2]
    curves: dict[tuple[str, float], list[tuple[float, float, float]]] = {}
    with open(points) as f:
        for row in csv.DictReader(f):
            key = (row["peer"], float(row["step_s"]))
            curves.setdefault(key, []).append(
                (float(row["cost_s_per_s"]), float(row["error"]), float(row["tolerance"])))
    fig, ax = plt.subplots(figsize=(8, 6))
    markers = {1e-3: "o", 1e-2: "s"}
    for (peer, step), rows in sorted(curves.items()):
        rows.sort(key=lambda r: -r[2])
        cost = [1e3 * r[0] for r in rows]
        error = [r[1] for r in rows]
        line, = ax.plot(cost, error, marker=markers.get(step, "^"),
                        linestyle="-" if peer == "FMU" else "--",
                        label=f"{peer}, {step * 1e3:g} ms steps")
        for c, e, (_, _, tol) in zip(cost, error, rows):
            ax.annotate(f"{tol:.0e}", (c, e), textcoords="offset points", xytext=(4, 2),
                        fontsize=6, color=line.get_color())
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("cost per simulated second [ms] (median wall time)")
    ax.set_ylabel("largest scaled state error against the reference")
    ax.set_title("Work and precision: sine steer, tolerances 1e-3 to 1e-10")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(figure, dpi=120)


if __name__ == "__main__":
    main()
