"""The results of a shipped batch study as `cargo xtask bench` writes them
into BENCHMARKS.md: the counts of its runs by status and a table of its
figures, from the study file and the runner's Parquet results.

    python batch_results.py STUDY.toml OUT

- `lane_change_monte_carlo`: per speed, the runs that finished, how many hit
  at least one cone, P(cone hit) and its 95 % Wilson score interval (as
  examples/batch_plots.py draws it).
- `handling_map`: per tyre model and speed, for each steering amplitude the
  steady lateral acceleration and the yaw rate's overshoot, or "spun" where
  the car did not settle (maneuver step_steer's `spun`), or the status of a
  run that failed.

Any other study gets its figures' mean per grid point. Prints one JSON
object (a single line): {"title", "description", "runs", "ok", "error",
"timeout", "note", "header": [...], "rows": [[cell, ...], ...]}.
"""

from __future__ import annotations

import json
import math
import pathlib
import sys
import tomllib
from collections import defaultdict

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "examples"))
import batch_runner  # noqa: E402
from batch_plots import wilson_interval  # noqa: E402

TYRE_NAMES = {1: "AT", 2: "Pacejka"}


def number(value: float, digits: int = 3) -> str:
    """`value` with `digits` significant digits, or an em dash for NaN."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "—"
    return f"{value:.{digits}g}"


def lane_change_table(rows: list[dict]) -> dict:
    speeds = sorted({r["speed_kmh"] for r in rows})
    table = []
    for speed in speeds:
        done = [r for r in rows if r["speed_kmh"] == speed and r["status"] == "ok"]
        hits = sum(1 for r in done if r["cones_hit"] > 0)
        low, high = wilson_interval(hits, len(done))
        table.append([f"{speed:g} km/h", str(len(done)), str(hits),
                      f"{hits / len(done):.3f}" if done else "—",
                      f"{low:.3f} .. {high:.3f}" if done else "—",
                      number(mean(r["cones_hit"] for r in done)),
                      number(mean(r["peak_a_y_mps2"] for r in done))])
    return {"header": ["speed", "runs ok", "runs with a cone hit", "P(cone hit)",
                       "95 % interval (Wilson)", "cones hit, mean", "peak a_y, mean [m/s²]"],
            "rows": table}


def mean(values) -> float:
    values = [v for v in values if v is not None and not math.isnan(v)]
    return sum(values) / len(values) if values else math.nan


def handling_map_table(rows: list[dict], grid: dict) -> dict:
    tyre_key = next((k for k in grid if k == "car.tyreModel"), None)
    amplitudes = sorted({r["amplitude_deg"] for r in rows})
    cells = defaultdict(dict)
    for r in rows:
        tyre = TYRE_NAMES.get(r[tyre_key], str(r[tyre_key])) if tyre_key else "—"
        if r["status"] != "ok":
            cell = r["status"]
        elif r["spun"]:
            cell = "spun"
        else:
            cell = f"{number(r['steady_a_y_mps2'])} / {number(r['yaw_rate_overshoot_pct'], 2)} %"
        cells[(tyre, r["speed_kmh"])][r["amplitude_deg"]] = cell
    table = [[tyre, f"{speed:g} km/h"] + [by_amplitude.get(a, "") for a in amplitudes]
             for (tyre, speed), by_amplitude in sorted(cells.items())]
    spun = sum(1 for r in rows if r["status"] == "ok" and r["spun"])
    return {"header": ["tyres", "speed"] + [f"δ = {a:g}°" for a in amplitudes],
            "rows": table,
            "note": (f"Each cell: the steady lateral acceleration [m/s²] / the yaw rate's "
                     f"overshoot over its steady value, at the front wheel's steering angle δ "
                     f"of the column; \"spun\" where the car did not settle ({spun} runs: side "
                     f"slip past 15° or the yaw rate still drifting over the last second).")}


def generic_table(rows: list[dict], grid: dict, figures: list[str]) -> dict:
    groups = defaultdict(list)
    for r in rows:
        groups[tuple(r[k] for k in grid)].append(r)
    table = [[f"{v:g}" if isinstance(v, float) else str(v) for v in key]
             + [number(mean(r[f] for r in group if r["status"] == "ok")) for f in figures]
             for key, group in sorted(groups.items())]
    return {"header": list(grid) + figures, "rows": table}


def main() -> None:
    study_path, out = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    with open(study_path, "rb") as file:
        study = tomllib.load(file)
    rows = batch_runner.read_runs(out).to_pylist()
    statuses = [r["status"] for r in rows]
    grid = study.get("grid", {})
    if study["name"] == "lane_change_monte_carlo":
        report = lane_change_table(rows)
        title = "Lane change under Monte Carlo variation"
    elif study["name"] == "handling_map":
        report = handling_map_table(rows, grid)
        title = "Handling map: step steer over speed and steering amplitude"
    else:
        known = set(grid) | {"run", "key", "status", "message", "seconds", "worker", "pid"}
        figures = [k for k in (rows[0] if rows else {}) if k not in known
                   and isinstance(rows[0][k], (int, float))]
        report = generic_table(rows, grid, figures)
        title = study["name"]
    report.update({"title": title, "description": study.get("description", ""),
                   "runs": len(rows), "ok": statuses.count("ok"),
                   "error": statuses.count("error"), "timeout": statuses.count("timeout")})
    print(json.dumps(report, ensure_ascii=False), flush=True)


if __name__ == "__main__":
    main()
