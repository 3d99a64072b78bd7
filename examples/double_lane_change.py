"""Double lane change, ISO 3888-1 style, driven by a Stanley path
follower: the car enters at 80 km/h in fourth gear with the pedal held where
it holds that speed, and the controller steers it along the centre line of
the cone lanes, for both tyre models.

    .venv/bin/python examples/double_lane_change.py [--fmu F] [--out DIR]

writes double_lane_change.csv and .png (the path with the cones) and prints
the key figures: peak steering angle, yaw rate and lateral acceleration,
largest distance from the centre line, and the cones hit.

The track after ISO 3888-1's table, for a car 1.75 m wide (the single track
model has no width; this is the example's assumption) and 4.4 m long:

    section  x [m]      lane width              lane centre y [m]
    1        0 .. 15    1.1 * width + 0.25 m    0
    2        15 .. 45   (change lanes)
    3        45 .. 70   1.2 * width + 0.25 m    shifted 3.5 m left (right cone rows)
    4        70 .. 95   (change back)
    5, 6     95 .. 125  1.3 * width + 0.25 m    right cone row as in section 1
"""

from __future__ import annotations

import math

import numpy as np

import singletrack as st

SPEED = 80 * st.KMH  # m/s, entry speed
GEAR = 4
WIDTH, LENGTH = 1.75, 4.4  # m, the car's body (for the cones only)
OFFSET = 3.5  # m, lateral offset of the middle lane's right cone row
STEP = 0.01  # s, the controller's sample time
X_START, X_END = -30.0, 160.0  # m, run-up and run-out
#: Stanley's gain on the front axle's distance from the path [1/s], a preview of
#: the path's curvature [s], and a yaw-rate damping [s]; steering rate limited
#: as docs/model.md asks of a driver.
GAIN, T_PREVIEW, DAMPING = 3.0, 0.15, 0.05
STEERING_RATE = 0.5  # rad/s
#: How far into the lanes the reference path's transitions reach.
INTO = 5.0  # m


def lanes(width: float = WIDTH, offset: float = OFFSET) -> list[tuple[float, float, float, float]]:
    """The cone lanes as (x_start, x_end, y_right, y_left) [m], laid out for
    a car `width` wide with the middle lane's right cone row `offset` to the
    left (the driver FMU's w_car and lane_offset)."""
    w1, w3, w5 = 1.1 * width + 0.25, 1.2 * width + 0.25, 1.3 * width + 0.25
    right = -w1 / 2
    return [(0.0, 15.0, right, right + w1),
            (45.0, 70.0, right + offset, right + offset + w3),
            (95.0, 125.0, right, right + w5)]


def cones(width: float = WIDTH, offset: float = OFFSET) -> np.ndarray:
    """Cone positions (x, y): five along each side of the 15 m and 25 m
    lanes, nine along the 30 m exit lane."""
    points = []
    for x0, x1, y_right, y_left in lanes(width, offset):
        count = 9 if x1 - x0 > 25 else 5
        for x in np.linspace(x0, x1, count):
            points += [(x, y_right), (x, y_left)]
    return np.array(points)


def centre_line(x, width: float = WIDTH, offset: float = OFFSET, into: float = INTO):
    """The reference path y(x) [m]: the lane centres joined by half-cosine
    transitions that begin INTO before a lane ends and end INTO after the
    next begins (a driver uses the lanes' width: the transitions over the
    sections 2 and 4 alone would need more lateral acceleration than the
    tyres give)."""
    x = np.asarray(x, dtype=float)
    (a0, a1, ar, al), (b0, b1, br, bl), (c0, c1, cr, cl) = lanes(width, offset)
    ya, yb, yc = (ar + al) / 2, (br + bl) / 2, (cr + cl) / 2

    def blend(x, x0, x1, y0, y1):
        s = np.clip((x - x0) / (x1 - x0), 0.0, 1.0)
        return y0 + (y1 - y0) * (1 - np.cos(math.pi * s)) / 2

    return np.where(x < (b0 + b1) / 2, blend(x, a1 - into, b0 + into, ya, yb),
                    blend(x, b1 - into, c0 + into, yb, yc))


def slope(x: float, h: float = 0.01) -> float:
    """dy/dx of the centre line."""
    return float(centre_line(x + h) - centre_line(x - h)) / (2 * h)


def curvature(x: float, h: float = 0.05) -> float:
    """The centre line's curvature [1/m]."""
    d1 = slope(x)
    d2 = float(centre_line(x + h) - 2 * centre_line(x) + centre_line(x - h)) / h**2
    return d2 / (1 + d1 * d1) ** 1.5


def drive(fmu, tyre: int = st.PACEJKA, start_values=None) -> dict:
    """Drives the track from X_START to X_END with the Stanley
    controller. Returns the recorded signals {name: array}."""
    p = {**st.parameters(fmu), **(start_values or {})}
    L = p["l_f"] + p["l_r"]
    K = st.understeer_gradient(p, tyre)
    phi = st.cruise_throttle(SPEED, GEAR, p)
    start = {"x": X_START, "v": SPEED, "gear": GEAR, "phi": phi, "tyreModel": tyre,
             **(start_values or {})}
    names = ("x", "y", "v", "beta", "psi", "w_z", "a_y", "delta")
    log = {n: [] for n in ("time",) + names}
    delta = 0.0
    with st.Car(fmu, start) as car:
        while True:
            x, y, v, beta, psi, w_z, a_y, _ = car.get(*names)
            for name, value in zip(("time",) + names, (car.time, x, y, v, beta, psi, w_z, a_y, delta)):
                log[name].append(value)
            if x >= X_END or car.time > 60.0:
                break
            # Stanley: the path's heading minus the car's, plus the arctangent
            # of the front axle's distance from the path, plus the steady
            # steering angle of the path's curvature (linear bicycle model).
            x_f, y_f = x + p["l_f"] * math.cos(psi), y + p["l_f"] * math.sin(psi)
            path_heading = math.atan(slope(x_f))
            offset = (float(centre_line(x_f)) - y_f) * math.cos(path_heading)
            feedforward = (L + K * v * v) * curvature(x_f + T_PREVIEW * v)
            wanted = (path_heading - psi + math.atan(GAIN * offset / (1.0 + v)) + feedforward
                      - DAMPING * (w_z - v * curvature(x_f)))
            change = min(max(wanted - delta, -STEERING_RATE * STEP), STEERING_RATE * STEP)
            delta = min(max(delta + change, -0.5), 0.5)
            car.set(delta=delta)
            car.step(STEP)
    return {name: np.asarray(values) for name, values in log.items()}


def body_corners(x, y, psi) -> np.ndarray:
    """The corners of the car's body (front overhang ahead of the front axle,
    rear overhang behind the rear one), shape (4, 2, samples)."""
    front, rear = LENGTH / 2 + 0.1, LENGTH / 2 - 0.1  # the CoG sits a little forward
    corners = []
    for along, across in ((front, WIDTH / 2), (front, -WIDTH / 2), (-rear, -WIDTH / 2), (-rear, WIDTH / 2)):
        corners.append((x + along * np.cos(psi) - across * np.sin(psi),
                        y + along * np.sin(psi) + across * np.cos(psi)))
    return np.array(corners)


def cones_hit(run: dict, width: float = WIDTH, offset: float = OFFSET) -> int:
    """How many cones the car's body (`width` wide, the cones laid out for
    it) touched at some sample."""
    x, y, psi = run["x"], run["y"], run["psi"]
    front, rear = LENGTH / 2 + 0.1, LENGTH / 2 - 0.1
    hit = 0
    for cx, cy in cones(width, offset):
        near = np.abs(x - cx) < LENGTH
        dx, dy = cx - x[near], cy - y[near]
        along = dx * np.cos(psi[near]) + dy * np.sin(psi[near])
        across = -dx * np.sin(psi[near]) + dy * np.cos(psi[near])
        inside = (along <= front) & (along >= -rear) & (np.abs(across) <= width / 2)
        hit += bool(inside.any())
    return hit


def key_figures(run: dict) -> dict:
    on_track = (run["x"] >= 0.0) & (run["x"] <= 125.0)
    return {
        "peak steering angle [deg]": math.degrees(np.abs(run["delta"][on_track]).max()),
        "peak yaw rate [deg/s]": math.degrees(np.abs(run["w_z"][on_track]).max()),
        "peak lateral acceleration [m/s2]": float(np.abs(run["a_y"][on_track]).max()),
        "peak side slip [deg]": math.degrees(np.abs(run["beta"][on_track]).max()),
        "largest distance from the centre line [m]":
            float(np.abs(run["y"] - centre_line(run["x"]))[on_track].max()),
        "speed at the exit [km/h]": float(np.interp(125.0, run["x"], run["v"]) * 3.6),
        "cones hit": cones_hit(run),
    }


def plot(runs: dict, path) -> None:
    fig, (top, bottom) = st.figure(2, 1, size=(10.0, 6.8),
                                   gridspec_kw={"height_ratios": [1.5, 1]})
    x = np.linspace(X_START, X_END, 800)
    top.plot(x, centre_line(x), ":", color="0.4", lw=1, label="centre line (reference)")
    for x0, x1, y_right, y_left in lanes():
        for y_edge in (y_right, y_left):
            top.plot([x0, x1], [y_edge, y_edge], color="tab:red", lw=0.8, alpha=0.4)
    c = cones()
    top.plot(c[:, 0], c[:, 1], "^", color="tab:red", markersize=6, label="cones")
    for tyre, run in runs.items():
        name = st.TYRE_NAMES[tyre]
        line, = top.plot(run["x"], run["y"], label=f"CoG path, {name} tyres")
        # The body's outline every 0.25 s.
        corners = body_corners(run["x"], run["y"], run["psi"])
        for k in range(0, len(run["x"]), 25):
            if 0 <= run["x"][k] <= 125:
                outline = np.vstack([corners[:, :, k], corners[:1, :, k]])
                top.plot(outline[:, 0], outline[:, 1], color=line.get_color(), lw=0.5, alpha=0.5)
        bottom.plot(run["x"], run["a_y"], color=line.get_color(), label=f"a_y, {name}")
        bottom.plot(run["x"], np.degrees(run["delta"]) * 10, "--", color=line.get_color(), lw=1,
                    label=f"10 × δ [deg], {name}")
    top.set(ylabel="y [m]", xlim=(-10, 140), ylim=(-2.5, 6.0),
            title=f"ISO 3888-1 double lane change at {SPEED * 3.6:.0f} km/h, Stanley path follower")
    top.legend(loc="upper right", fontsize=8, ncols=2)
    bottom.set(xlabel="x [m]", ylabel="a_y [m/s²], 10 × δ [deg]", xlim=(-10, 140))
    bottom.legend(loc="lower left", fontsize=8, ncols=2)
    st.save_figure(fig, path)


def main() -> None:
    arguments = st.parse_arguments(__doc__.splitlines()[0])
    runs = {tyre: drive(arguments.fmu, tyre) for tyre in (st.PACEJKA, st.AT)}
    print(f"double lane change at {SPEED * 3.6:.0f} km/h, car {WIDTH} m wide")
    for tyre, run in runs.items():
        print(f"  {st.TYRE_NAMES[tyre]} tyres:")
        for name, value in key_figures(run).items():
            print(f"    {name:44s} {value:8.3f}" if isinstance(value, float) else
                  f"    {name:44s} {value:8d}")
    pacejka, at = runs[st.PACEJKA], runs[st.AT]
    columns = {"time [s]": pacejka["time"]}
    for tyre, run in runs.items():
        for name, unit in (("x", "m"), ("y", "m"), ("psi", "rad"), ("v", "m/s"),
                           ("delta", "rad"), ("w_z", "rad/s"), ("a_y", "m/s2"), ("beta", "rad")):
            values = np.interp(pacejka["time"], run["time"], run[name], right=math.nan)
            columns[f"{name} {st.TYRE_NAMES[tyre]} [{unit}]"] = values
    del at
    st.write_csv(arguments.out / "double_lane_change.csv", columns)
    plot(runs, arguments.out / "double_lane_change.png")
    print(f"  wrote {arguments.out / 'double_lane_change.csv'} and .png")


if __name__ == "__main__":
    main()
