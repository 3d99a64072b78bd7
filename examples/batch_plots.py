"""The plots of the two shipped batch studies, drawn from a study's results
folder (what examples/batch.py writes: batch_runner.read_runs):

- a lane change study (examples/studies/lane_change_monte_carlo.toml): the
  probability of hitting a cone against speed with its 95 % Wilson interval,
  the mean number of cones hit, the spread of the largest deviation from the
  centre line, and at the speed nearest an even chance which cars hit;
- a step steer study (examples/studies/handling_map.toml): per tyre model,
  maps over speed x steering amplitude of the steady lateral acceleration,
  the yaw rate's overshoot and its response time, the cells where the car
  did not settle (spun, or still sliding wide) marked.

    .venv/bin/python examples/batch_plots.py RESULTS_DIR [--out PNG]

Only the runs that completed ("ok") are counted; the titles say how many
failed. Without --out the picture goes into RESULTS_DIR, named after the
study.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib

import numpy as np

import batch_runner
import singletrack as st

#: The two-sided 95 % quantile of the normal distribution.
Z95 = 1.959963984540054


def wilson_interval(hits: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion hits/n: unlike the
    normal approximation it stays inside [0, 1] and is not empty at 0 or n
    hits (E. B. Wilson, 1927)."""
    if n == 0:
        return math.nan, math.nan
    p = hits / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def read_results(out) -> tuple[dict, int]:
    """The completed runs of a results folder as {column: numpy array}, and
    how many runs failed (status "error" or "timeout")."""
    table = batch_runner.read_runs(out).to_pydict()
    if "status" not in table:  # no run recorded yet
        return {}, 0
    ok = np.array([status == "ok" for status in table["status"]], dtype=bool)
    columns = {}
    for name, values in table.items():
        array = np.array([math.nan if v is None else v for v in values], dtype=object)
        try:
            array = array.astype(float)
        except (TypeError, ValueError):
            pass
        columns[name] = array[ok]
    return columns, int((~ok).sum())


def study_name(out) -> str:
    """The study's name from study.json, else the folder's name."""
    try:
        study = json.loads((pathlib.Path(out) / "study.json").read_text())
        return str(study.get("study", study).get("name") or pathlib.Path(out).name)
    except (OSError, ValueError, AttributeError):
        return pathlib.Path(out).name


def failed_note(failed: int) -> str:
    return f", {failed} failed runs left out" if failed else ""


# --- The lane change under Monte Carlo variation -------------------------------------------

def cone_statistics(runs: dict) -> list[dict]:
    """Per speed: runs, cars that hit a cone, the Wilson interval, the mean
    cones hit with its 95 % half-width, and the deviations."""
    rows = []
    for speed in np.unique(runs["speed_kmh"]):
        at = runs["speed_kmh"] == speed
        cones = runs["cones_hit"][at]
        n, hits = int(at.sum()), int((cones > 0).sum())
        low, high = wilson_interval(hits, n)
        rows.append({"speed": float(speed), "n": n, "hits": hits, "p": hits / n, "low": low,
                     "high": high, "mean_cones": float(cones.mean()),
                     "mean_half": Z95 * float(cones.std(ddof=1)) / math.sqrt(n) if n > 1 else math.nan,
                     "deviation": runs["max_deviation_m"][at]})
    return rows


def plot_monte_carlo(runs: dict, failed: int, path) -> None:
    rows = cone_statistics(runs)
    speed = np.array([r["speed"] for r in rows])
    fig, ((chance, mean), (spread, cars)) = st.figure(2, 2, size=(11.0, 7.6))
    p = np.array([r["p"] for r in rows])
    low, high = np.array([r["low"] for r in rows]), np.array([r["high"] for r in rows])
    chance.fill_between(speed, low, high, color="tab:red", alpha=0.2, label="95 % Wilson interval")
    chance.plot(speed, p, "o-", color="tab:red", label="cars that hit a cone")
    for r in rows:
        chance.annotate(f"{r['hits']}/{r['n']}", (r["speed"], r["p"]), textcoords="offset points",
                        xytext=(0, 7), ha="center", fontsize=7.5)
    chance.set(xlabel="speed [km/h]", ylabel="P(at least one cone hit)", ylim=(-0.03, 1.08),
               title=f"ISO 3888-1 lane change: {sum(r['n'] for r in rows)} runs{failed_note(failed)}")
    chance.legend(loc="upper left", fontsize=8)

    means = np.array([r["mean_cones"] for r in rows])
    halves = np.array([r["mean_half"] for r in rows])
    mean.errorbar(speed, means, yerr=halves, fmt="s-", color="tab:purple", capsize=3,
                  label="mean ± 95 % interval")
    mean.set(xlabel="speed [km/h]", ylabel="cones hit per run", title="how many cones")
    mean.legend(loc="upper left", fontsize=8)

    spread.boxplot([r["deviation"] for r in rows], positions=speed, widths=2.5, whis=(5, 95),
                   showfliers=False, manage_ticks=False)
    spread.set_yscale("log")  # a car that spins leaves the course by metres
    spread.set(xlabel="speed [km/h]", ylabel="largest distance of the CoG from the centre line [m]",
               title="the path: median, quartiles, 5 .. 95 %")

    # The speed where hitting is closest to an even chance: which cars hit there.
    middle = rows[int(np.argmin(np.abs(p - 0.5)))]
    at = runs["speed_kmh"] == middle["speed"]
    hit = runs["cones_hit"][at] > 0
    mass = runs["car.m"][at] if "car.m" in runs else np.full(at.sum(), math.nan)
    shift = runs["cog_shift"][at] if "cog_shift" in runs else np.zeros(at.sum())
    peak = runs["tyre_peak"][at] if "tyre_peak" in runs else np.ones(at.sum())
    size = 12 + 400 * (peak - 0.85) ** 2 / 0.0625
    cars.scatter(mass[~hit], shift[~hit], s=size[~hit], facecolors="none", edgecolors="tab:green",
                 label="no cone hit")
    cars.scatter(mass[hit], shift[hit], s=size[hit], color="tab:red", alpha=0.7, label="cone hit")
    cars.set(xlabel="mass [kg]", ylabel="CoG shift towards the rear axle [m]",
             title=f"at {middle['speed']:g} km/h: each car (the larger, the stronger its tyres)")
    cars.legend(loc="upper right", fontsize=8)
    st.save_figure(fig, path)


# --- The handling map of the step steer ------------------------------------------------------

#: The maps: column, colour-bar label, format of the cell's number.
MAPS = (("steady_a_y_mps2", "steady lateral acceleration [m/s²]", "{:.1f}"),
        ("yaw_rate_overshoot_pct", "yaw rate overshoot [%]", "{:.0f}"),
        ("yaw_rate_response_s", "yaw rate response time [s]", "{:.2f}"))


def handling_grid(runs: dict, tyre: int, column: str):
    """(speeds, amplitudes, values, unsettled) of one tyre model: values[i, j]
    at amplitude i and speed j (NaN where no run), unsettled where the car
    did not settle."""
    tyres = runs.get("car.tyreModel", np.full(len(runs["speed_kmh"]), float(st.PACEJKA)))
    mine = tyres == tyre
    speeds, amplitudes = np.unique(runs["speed_kmh"]), np.unique(runs["amplitude_deg"])
    values = np.full((len(amplitudes), len(speeds)), math.nan)
    unsettled = np.zeros_like(values, dtype=bool)
    for k in np.flatnonzero(mine):
        i = int(np.searchsorted(amplitudes, runs["amplitude_deg"][k]))
        j = int(np.searchsorted(speeds, runs["speed_kmh"][k]))
        values[i, j] = runs[column][k]
        unsettled[i, j] = runs["spun"][k] > 0
    return speeds, amplitudes, values, unsettled


def plot_handling_map(runs: dict, failed: int, path) -> None:
    tyres = sorted({int(t) for t in runs.get("car.tyreModel", [st.PACEJKA])})
    fig, axes = st.figure(len(tyres), len(MAPS), size=(13.0, 3.9 * len(tyres) + 0.6), squeeze=False)
    for row, tyre in enumerate(tyres):
        for col, (column, label, form) in enumerate(MAPS):
            ax = axes[row, col]
            speeds, amplitudes, values, unsettled = handling_grid(runs, tyre, column)
            image = ax.pcolormesh(np.arange(len(speeds) + 1) - 0.5, np.arange(len(amplitudes) + 1) - 0.5,
                                  np.ma.masked_invalid(values), cmap="viridis", shading="flat")
            fig.colorbar(image, ax=ax, label=label)
            for i in range(len(amplitudes)):
                for j in range(len(speeds)):
                    if unsettled[i, j]:
                        ax.text(j, i, "×", ha="center", va="center", color="tab:red", fontsize=11)
                    elif math.isfinite(values[i, j]):
                        ax.text(j, i, form.format(values[i, j]), ha="center", va="center",
                                fontsize=6.5, color="white" if values[i, j] < np.nanmean(values) else "black")
            ax.set_xticks(range(len(speeds)), [f"{s:g}" for s in speeds])
            ax.set_yticks(range(len(amplitudes)), [f"{a:g}" for a in amplitudes])
            ax.grid(False)
            ax.set(xlabel="speed [km/h]", ylabel="steering amplitude, front wheel [deg]",
                   title=f"{st.TYRE_NAMES.get(tyre, tyre)} tyres: {label.split(' [')[0]}")
    fig.suptitle(f"ISO 7401 step steer handling map: {len(runs['speed_kmh'])} runs{failed_note(failed)}; "
                 "× = did not settle (spun, or still sliding wide in the last second)", fontsize=10)
    st.save_figure(fig, path)


# --- The command line ------------------------------------------------------------------------

def plot(out, path=None) -> pathlib.Path:
    """The study's plot from its results folder `out`, by the figures its
    runs have: cones hit (lane change) or the step steer's; returns the PNG's path."""
    runs, failed = read_results(out)
    path = pathlib.Path(path) if path else pathlib.Path(out) / f"{study_name(out)}.png"
    if not len(runs.get("run", [])):
        raise SystemExit(f"{out}: no completed run to plot")
    if "cones_hit" in runs:
        plot_monte_carlo(runs, failed, path)
    elif "steady_a_y_mps2" in runs:
        plot_handling_map(runs, failed, path)
    else:
        raise SystemExit(f"{out}: its runs have neither cones_hit (a lane change study) nor "
                         "steady_a_y_mps2 (a step steer study); there is no plot for them")
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=pathlib.Path, help="the study's results folder (batch.py --out)")
    parser.add_argument("--out", type=pathlib.Path, help="the PNG (default: RESULTS/<study name>.png)")
    arguments = parser.parse_args()
    print(f"wrote {plot(arguments.results, arguments.out)}")


if __name__ == "__main__":
    main()
