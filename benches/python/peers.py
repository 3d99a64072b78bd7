"""The peers of `cargo xtask bench`: what a user would run instead of driving
the FMU natively, on the same maneuver, at the same tolerance, on the same
output grid.

- `numpy`: the same model in NumPy (tests/python/reference_model.py, written
  from docs/model.md independently of the Rust code), integrated by scipy's
  solve_ivp with RK45 (the Dormand-Prince 5(4) pair; the FMU takes
  Tsitouras 5(4) at this tolerance, see BENCHMARKS.md), at
  rtol = 1e-6 and atol = 1e-6 times each state's nominal, with the steering
  angle sampled at each communication point and held until the next, as the
  FMU sees it, and the states returned on the communication grid.
- `fmpy`: the packaged FMU driven by fmpy's simulate_fmu with the same input
  signal, to show the importer's share.

Usage: python peers.py FMU RUNS [DURATION]. Prints one JSON object per line:
{"peer": ..., "seconds": [wall time of each run], "simulated": DURATION,
"steps": communication steps}.
"""

from __future__ import annotations

import json
import math
import pathlib
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

import fmpy

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tests" / "python"))
import reference_model as ref  # noqa: E402

#: The maneuver of the table: a sine steer of 0.03 rad at 0.5 Hz from 20 m/s
#: in third gear with the pedal at 0.3, communication step 1 ms.
AMPLITUDE, FREQUENCY, SPEED, GEAR, PEDAL = 0.03, 0.5, 20.0, 3, 0.3
STEP = 1e-3
TOLERANCE = 1e-6
#: The states' nominals of the model description: 1 m, 10 m/s, 0.1 rad, 0.1 rad/s.
NOMINALS = {"x": 1.0, "y": 1.0, "v": 10.0, "beta": 0.1, "psi": 0.1, "w_z": 0.1}


def steering(t: np.ndarray | float):
    """The steering angle at the communication points t."""
    return AMPLITUDE * np.sin(2.0 * math.pi * FREQUENCY * np.asarray(t))


def parameters(fmu: str) -> dict:
    """The parameters' start values of the FMU's model description, by name."""
    description = fmpy.read_model_description(fmu)
    values = {}
    for variable in description.modelVariables:
        if variable.causality == "parameter" and variable.type == "Real":
            values[variable.name] = float(variable.start)
    return values


def run_numpy(fmu: str, duration: float) -> float:
    p = parameters(fmu)
    n = int(round(duration / STEP))
    grid = np.arange(n + 1) * STEP
    samples = steering(grid)
    u = {"delta": 0.0, "F_B": 0.0, "phi": PEDAL, "v_wind": 0.0, "gear": GEAR}

    def rhs(t, y):
        # The input of the communication step that t lies in, held over it.
        u["delta"] = samples[min(int(t / STEP), n - 1)]
        return ref.rhs_eom1(y, u, p, ref.PACEJKA)

    y0 = np.array([0.0, 0.0, SPEED, 0.0, 0.0, 0.0])
    atol = TOLERANCE * np.array([NOMINALS[name] for name in ref.STATE_NAMES])
    start = time.perf_counter()
    solution = solve_ivp(rhs, (0.0, duration), y0, method="RK45", rtol=TOLERANCE,
                         atol=atol, t_eval=grid)
    elapsed = time.perf_counter() - start
    assert solution.success, solution.message
    return elapsed


def run_fmpy(fmu: str, duration: float, unzipdir: str) -> float:
    n = int(round(duration / STEP))
    grid = np.arange(n + 1) * STEP
    signal = np.array(list(zip(grid, steering(grid))),
                      dtype=[("time", float), ("delta", float)])
    start = time.perf_counter()
    fmpy.simulate_fmu(unzipdir, start_time=0.0, stop_time=duration, step_size=STEP,
                      output_interval=STEP, relative_tolerance=TOLERANCE,
                      start_values={"v": SPEED, "gear": GEAR, "phi": PEDAL},
                      input=signal, output=list(ref.STATE_NAMES))
    return time.perf_counter() - start


def main() -> None:
    fmu, runs = sys.argv[1], int(sys.argv[2])
    duration = float(sys.argv[3]) if len(sys.argv) > 3 else 60.0
    unzipdir = fmpy.extract(fmu)
    steps = int(round(duration / STEP))
    for peer, run in (("fmpy", lambda: run_fmpy(fmu, duration, unzipdir)),
                      ("numpy", lambda: run_numpy(fmu, duration))):
        seconds = [run() for _ in range(runs)]
        print(json.dumps({"peer": peer, "seconds": seconds, "simulated": duration,
                          "steps": steps}), flush=True)


if __name__ == "__main__":
    import warnings
    warnings.simplefilter("ignore")
    main()
