"""The reference solution of the work-precision diagram: the sine steer of
the C reference's bench (20 m/s, gear 4, pedal 0.0885, delta = 0.03 sin(2 pi
0.5 t) sampled at each communication point and held over the step) from
tests/python/reference_model.py, the model written from docs/model.md alone,
integrated by scipy's DOP853 at rtol 1e-13 afresh over each held-input
interval, so that every row is the end of an integration, not an
interpolation.

    work_precision_reference.py OUT.csv DURATION STEP

writes `t,x,y,v,beta,psi,w_z` at every communication point (the first row
the initial state). The parameters are the start values of the model
description, as the tests' conftest.py takes them.
"""

from __future__ import annotations

import math
import pathlib
import sys
import xml.etree.ElementTree as ET

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "python"))

import reference_model  # noqa: E402

SPEED, GEAR, PEDAL = 20.0, 4, 0.0885
AMPLITUDE, FREQUENCY = 0.03, 0.5
RTOL = 1e-13
#: Absolute tolerances: RTOL times each state's nominal, scaled down by 100
#: so that even the angles (nominal 0.1) are resolved to 1e-16.
NOMINALS = (1.0, 1.0, 10.0, 0.1, 0.1, 0.1)


def parameters() -> dict:
    """Every parameter's start value in modelDescription/modelDescription.xml."""
    tree = ET.parse(ROOT / "modelDescription" / "modelDescription.xml")
    p = {}
    for v in tree.iter("ScalarVariable"):
        if v.get("causality") != "parameter":
            continue
        typed = next(iter(v))
        start = typed.get("start")
        if start is None:
            continue
        p[v.get("name")] = int(start) if typed.tag in ("Integer", "Enumeration") else (
            start in ("true", "1") if typed.tag == "Boolean" else float(start))
    return p


def main() -> None:
    out, duration, step = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
    p = parameters()
    tyre = p.get("tyreModel", reference_model.PACEJKA)
    steps = round(duration / step)
    atol = [RTOL * n / 100 for n in NOMINALS]
    y = [0.0, 0.0, SPEED, 0.0, 0.0, 0.0]
    rows = [(0.0, *y)]
    for k in range(steps):
        t0, t1 = k * step, (k + 1) * step
        u = {"delta": AMPLITUDE * math.sin(2 * math.pi * FREQUENCY * t0), "F_B": 0.0,
             "phi": PEDAL, "v_wind": 0.0, "gear": GEAR}
        sol = reference_model.solve_ivp(
            lambda _t, z: reference_model.rhs_eom1(z, u, p, tyre), (t0, t1), y,
            method="DOP853", rtol=RTOL, atol=atol)
        assert sol.success, sol.message
        y = list(sol.y[:, -1])
        rows.append((t1, *y))
    with open(out, "w") as f:
        f.write("t,x,y,v,beta,psi,w_z\n")
        for row in rows:
            f.write(",".join(repr(float(x)) for x in row) + "\n")


if __name__ == "__main__":
    main()
