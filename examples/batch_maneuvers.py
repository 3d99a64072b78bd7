"""The maneuvers a batch study runs (examples/batch.py, docs/batch.md): each
a `Maneuver` with its own settings and their defaults, the names of its key
figures and time series, and a `run(units, variant, tick)` that drives
freshly reset FMU instances (batch_runner.Instance) through one variant.

- `lane_change` (car and driver): the ISO 3888-1 double lane change as
  target/system/LaneChange.ssp runs it, through the master loop of
  in_a_system.run_loop (libcosim's fixed-step algorithm);
- `step_steer` (car): the ISO 7401 step steer of examples/step_steer.py at
  any speed and amplitude;
- `braking` (car): full braking on a straight line to standstill.

A variant is a dict name -> value: `car.<variable>` and `driver.<variable>`
are start values of the FMUs (parameters, initial states, inputs), names
without a dot the maneuver's settings. Three settings shape the car, and
each maneuver applies them on top of the variant's own car values:

- `speed_kmh`: the start speed (`car.v`, unless the variant sets `car.v`)
  and, in the lane change, the driver's target speed `v_ref`;
- `cog_shift` [m]: the centre of gravity moved along the wheelbase, towards
  the rear axle when positive: `l_f + cog_shift`, `l_r - cog_shift`, the
  wheelbase kept;
- `tyre_peak` [1]: both axles' lateral tyre laws scaled in force, their shape
  kept: Pacejka's `D_f`, `D_r` and the AT law's `cAT1_f`, `cAT1_r` times
  `tyre_peak` (so the cornering stiffnesses scale with it too).

The start gear follows from the start speed by the driver's shift rule
(docs/driver.md, "Gears"): from `gear_start` (4), one gear up while the
engine would turn at `w_up` (450 rad/s) or faster, one down while it would
turn slower than `w_down` (200 rad/s); 60 to 120 km/h is fourth gear, 40 km/h
second. The lane change takes the thresholds from the driver's parameters
(and a variant's `driver.gear_start` as it is); the car-only maneuvers the
driver's defaults, and a variant's `car.gear` overrides the rule.

A setting the maneuver cannot run (a speed at or below zero, a CoG shifted
past an axle, a tyre scaled to nothing, a step steer beyond the steering
range) raises ValueError before the FMU starts; a value the FMU refuses
raises fmpy's FMICallException from the call that refused it. The runner
records either with its message.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

import double_lane_change as dlc
import in_a_system
import singletrack as st
import step_steer

#: The driver's shift rule's defaults (docs/driver.md's parameters), for the
#: maneuvers without a driver.
GEAR_START, SHIFT_UP, SHIFT_DOWN = 4, 450.0, 200.0  # 1, rad/s, rad/s
#: The lane change's start: LaneChange.ssp's initial state of the car.
LANE_CHANGE_START = {"x": -30.0, "y": 0.0, "psi": 0.0}
#: Where the cones end, and where a lane change run ends: once the CoG is a
#: body length past the last cones, no part of the car can touch them.
COURSE_END = 125.0  # m
RUN_OUT = COURSE_END + dlc.LENGTH  # m


@dataclass(frozen=True)
class Maneuver:
    """One maneuver: the FMUs it needs, its settings (no dot) with their
    defaults, its key figures' and time series' column names (the unit in
    the name), and `run(units, variant, tick) -> (figures, series)`."""
    name: str
    fmus: tuple[str, ...]
    settings: dict[str, float]
    figures: tuple[str, ...]
    series: tuple[str, ...]
    run: Callable


# --- What the maneuvers share --------------------------------------------------------

def setting(variant: dict, maneuver: "Maneuver", name: str) -> float:
    """A setting of the variant, its default if the variant has none."""
    return float(variant.get(name, maneuver.settings[name]))


def own_values(variant: dict, role: str) -> dict:
    """The variant's start values of one FMU ("car.m" -> "m")."""
    prefix = role + "."
    return {name[len(prefix):]: value for name, value in variant.items() if name.startswith(prefix)}


def shaped_car(car, variant: dict) -> dict:
    """The car's start values that the variant's car values, `cog_shift` and
    `tyre_peak` give: the axle distances and the four peak forces always (the
    defaults where nothing changes them), and every `car.*` value."""
    values = own_values(variant, "car")
    p = {**car.defaults, **values}
    shift = float(variant.get("cog_shift", 0.0))
    peak = float(variant.get("tyre_peak", 1.0))
    least = float(car.variables["l_f"].min or 0.0)
    l_f, l_r = p["l_f"] + shift, p["l_r"] - shift
    if not (math.isfinite(shift) and l_f >= least and l_r >= least):
        raise ValueError(
            f"cog_shift = {shift!r} m moves the centre of gravity past an axle: l_f + cog_shift = "
            f"{l_f:.5g} m and l_r - cog_shift = {l_r:.5g} m must both be at least {least:g} m, "
            f"so cog_shift must lie in [{least - p['l_f']:.6g}, {p['l_r'] - least:.6g}] m "
            f"for a wheelbase of {p['l_f'] + p['l_r']:.5g} m")
    if not (math.isfinite(peak) and peak > 0):
        raise ValueError(f"tyre_peak = {peak!r} leaves the tyres no lateral force: it scales "
                         "the peak forces D_f, D_r, cAT1_f, cAT1_r and must be a positive factor")
    return {**values, "l_f": l_f, "l_r": l_r,
            **{name: p[name] * peak for name in ("D_f", "D_r", "cAT1_f", "cAT1_r")}}


def start_speed(variant: dict, maneuver: "Maneuver") -> float:
    """The start speed [m/s]: the variant's car.v, else speed_kmh."""
    speed_kmh = setting(variant, maneuver, "speed_kmh")
    if not (math.isfinite(speed_kmh) and speed_kmh > 0):
        raise ValueError(f"speed_kmh = {speed_kmh!r}: the {maneuver.name} starts from a "
                         "moving car, so its speed must be a positive number of km/h")
    return float(variant.get("car.v", speed_kmh * st.KMH))


def car_start(units: dict, variant: dict, maneuver: "Maneuver"):
    """What the car-only maneuvers start from: the car, its start values
    (shaped_car), its parameters with them, the start speed and the start
    gear (the variant's car.gear, else the shift rule's)."""
    car = units["car"]
    car_values = shaped_car(car, variant)
    p = {**car.defaults, **car_values}
    v0 = start_speed(variant, maneuver)
    gear = int(variant.get("car.gear", start_gear(v0, p)))
    return car, car_values, p, v0, gear


def start_gear(v: float, p: dict, shift_up: float = SHIFT_UP, shift_down: float = SHIFT_DOWN,
               gear: int = GEAR_START) -> int:
    """The gear the driver's shift rule settles in at speed v (see the module's docstring)."""
    return st.gear_for(v, p, shift_up, shift_down, int(gear))


def time_steps(variant: dict, maneuver: "Maneuver"):
    """The communication points (t, h) up to stop_s, on libcosim's grid of
    integer nanoseconds (in_a_system.time_grid)."""
    step, stop = setting(variant, maneuver, "step_s"), setting(variant, maneuver, "stop_s")
    if not (step > 0 and stop >= step):
        raise ValueError(f"step_s = {step!r} s and stop_s = {stop!r} s: the communication "
                         "step must be positive and no longer than the run")
    return in_a_system.time_grid(step, stop, "libcosim")


class Recorder:
    """The series of a run, one row per recorded communication point."""

    def __init__(self, names):
        self.columns = {name: [] for name in ("time", *names)}

    def keep(self, t: float, values) -> None:
        self.columns["time"].append(t)
        for name, value in zip(list(self.columns)[1:], values):
            self.columns[name].append(value)

    def arrays(self) -> dict:
        return {name: np.asarray(values, dtype=np.float64) for name, values in self.columns.items()}


def largest(values) -> float:
    """max |values|, NaN for no values."""
    return float(np.abs(values).max()) if len(values) else math.nan


# --- The ISO 3888-1 double lane change, car and driver ---------------------------------

#: The connections of LaneChange.ssp (car -> driver, driver -> car) and what
#: else the run records of the car.
CAR_TO_DRIVER = ("x", "y", "psi", "v", "w_mot")
DRIVER_TO_CAR = ("delta", "phi", "F_B", "gear")
CAR_RECORDED = ("w_z", "a_y", "beta")


@functools.lru_cache(maxsize=16)
def lane_change_centre_line(width: float, offset: float, into: float) -> in_a_system.Polyline:
    """The centre line the driver follows (docs/driver.md, course 1), as a
    polyline from before the start to past the end."""
    x = np.arange(-60.0, 220.0, 0.05)
    return in_a_system.Polyline(x, dlc.centre_line(x, width, offset, into))


def run_lane_change(units: dict, variant: dict, tick) -> tuple[dict, dict]:
    """The car from x = -30 m at the start speed, the driver on course 1
    holding v_ref = speed_kmh, through LaneChange.ssp's master loop: the
    inputs exchanged twice in initialisation mode and once after it, then
    every step both FMUs step from t to t + h with the inputs of t and the
    outputs are passed on. The run ends at stop_s, or once the car is a body
    length past the last cones."""
    car, driver = units["car"], units["driver"]
    maneuver = LANE_CHANGE
    car_values = shaped_car(car, variant)
    p = {**car.defaults, **car_values}
    v0 = start_speed(variant, maneuver)
    d = {**driver.defaults, **own_values(variant, "driver")}
    gear = (int(d["gear_start"]) if "driver.gear_start" in variant
            else start_gear(v0, p, d["w_up"], d["w_down"], d["gear_start"]))
    steps = time_steps(variant, maneuver)
    car.begin({**LANE_CHANGE_START, "v": v0, "gear": gear, **car_values})
    driver.begin({"course": 1, "v_ref": setting(variant, maneuver, "speed_kmh") * st.KMH,
                  **own_values(variant, "driver"), "gear_start": gear})

    car_names = CAR_TO_DRIVER + CAR_RECORDED
    recorder = Recorder(("x", "y", "psi", "v", "w_z", "a_y", "beta", "delta"))

    def exchange():
        motion = car.get(car_names)
        commands = driver.get(DRIVER_TO_CAR)
        car.set(dict(zip(DRIVER_TO_CAR, commands)))
        driver.set(dict(zip(CAR_TO_DRIVER, motion)))
        return motion, commands

    def keep(t, motion, commands):
        x, y, psi, v, _, w_z, a_y, beta = motion
        recorder.keep(t, (x, y, psi, v, w_z, a_y, beta, commands[0]))

    for _ in units:  # libcosim exchanges once per unit in initialisation mode
        exchange()
    car.end_initialization()
    driver.end_initialization()
    keep(0.0, *exchange())
    for t, h in steps:
        car.do_step(t, h)
        driver.do_step(t, h)
        motion, commands = exchange()
        keep(t + h, motion, commands)
        tick(t + h)
        if motion[0] >= RUN_OUT:
            break
    series = recorder.arrays()
    return lane_change_figures(series, d), series


def lane_change_figures(series: dict, driver: dict) -> dict:
    """The lane change's key figures over the cones (0 <= x <= 125 m), the
    cones hit by double_lane_change's rule for the driver's lane layout."""
    x, y = series["x"], series["y"]
    on_course = (x >= 0.0) & (x <= COURSE_END)
    width, offset, into = (float(driver[n]) for n in ("w_car", "lane_offset", "into"))
    if on_course.any():
        _, e = lane_change_centre_line(width, offset, into).project(x[on_course], y[on_course])
    else:
        e = np.array([])
    t_exit = st.crossing_time(series["time"], x, COURSE_END)
    return {
        "cones_hit": dlc.cones_hit(series, width=width, offset=offset),
        "peak_a_y_mps2": largest(series["a_y"][on_course]),
        "peak_yaw_rate_degps": math.degrees(largest(series["w_z"][on_course])),
        "peak_side_slip_deg": math.degrees(largest(series["beta"][on_course])),
        "max_deviation_m": largest(e),
        "peak_steering_deg": math.degrees(largest(series["delta"][on_course])),
        "exit_speed_kmh": (float(np.interp(t_exit, series["time"], series["v"])) * 3.6
                           if math.isfinite(t_exit) else math.nan),
    }


LANE_CHANGE = Maneuver(
    name="lane_change",
    fmus=("car", "driver"),
    settings={"speed_kmh": 80.0, "cog_shift": 0.0, "tyre_peak": 1.0, "step_s": 0.01, "stop_s": 12.0},
    figures=("cones_hit", "peak_a_y_mps2", "peak_yaw_rate_degps", "peak_side_slip_deg",
             "max_deviation_m", "peak_steering_deg", "exit_speed_kmh"),
    series=("x", "y", "psi", "v", "w_z", "a_y", "beta", "delta"),
    run=run_lane_change,
)


# --- The ISO 7401 step steer -------------------------------------------------------------

#: A car that does not settle: its side slip past this, or its yaw rate
#: over the last second spread by more than this fraction of its mean.
SPIN_SIDE_SLIP = math.radians(15.0)
SPIN_DRIFT = 0.05
#: The steady values are the means over the last second.
STEADY_SPAN = 1.0  # s


def run_step_steer(units: dict, variant: dict, tick) -> tuple[dict, dict]:
    """The car cruising at the start speed in the start gear with the pedal
    that holds that speed on the straight (held); at t = 1 s the front wheel's
    steering angle ramps to amplitude_deg in 0.1 s, a staircase of 20 steps
    (examples/step_steer.py's schedule), and holds it to stop_s. The series'
    delta at t is the input of the step that ends at t."""
    maneuver = STEP_STEER
    car, car_values, p, v0, gear = car_start(units, variant, maneuver)
    delta = math.radians(setting(variant, maneuver, "amplitude_deg"))
    limit = float(car.variables["delta"].max)
    if not (math.isfinite(delta) and 0 < abs(delta) <= limit):
        raise ValueError(f"amplitude_deg = {math.degrees(delta)!r}: a step steer steers the front "
                         f"wheel by a nonzero angle within the FMU's ±{math.degrees(limit):.2f} deg "
                         f"(±{limit:g} rad), beyond which the FMU clamps it")
    stop = setting(variant, maneuver, "stop_s")
    settled_from = step_steer.T_STEP + step_steer.RAMP + STEADY_SPAN
    if stop < settled_from:
        raise ValueError(f"stop_s = {stop!r} s: the step steer's ramp ends at "
                         f"{step_steer.T_STEP + step_steer.RAMP:g} s and the steady values need "
                         f"{STEADY_SPAN:g} s more, so stop_s must be at least {settled_from:g} s")
    try:
        phi = float(variant.get("car.phi", st.cruise_throttle(v0, gear, p)))
    except ValueError as refused:
        raise ValueError(f"speed_kmh = {v0 * 3.6:g}: no pedal holds it in gear {gear} "
                         f"({refused}); choose a speed the engine can hold, or car.gear") from None
    pieces = step_steer.schedule(delta, phi)
    pieces[0][1].update(gear=gear, v_wind=float(variant.get("car.v_wind", 0.0)))
    steps = time_steps(variant, maneuver)
    car.begin({**car_values, "v": v0, **pieces[0][1]})
    car.end_initialization()

    names = ("v", "beta", "w_z", "a_y")
    recorder = Recorder(("delta",) + names)
    recorder.keep(0.0, (0.0, *car.get(names)))
    upcoming = [(t_k, changes["delta"]) for t_k, changes in pieces[1:]]
    steering = 0.0
    for t, h in steps:
        while upcoming and upcoming[0][0] <= t + 1e-9:
            steering = upcoming.pop(0)[1]
            car.set({"delta": steering})
        car.do_step(t, h)
        recorder.keep(t + h, (steering, *car.get(names)))
        tick(t + h)
    series = recorder.arrays()
    return step_steer_figures(series, delta), series


def step_steer_figures(series: dict, delta: float) -> dict:
    """ISO 7401's figures of the yaw rate (step_steer.response: times from
    the instant the steering reaches half its amplitude), the lateral
    acceleration's and side slip's steady values and peak, and whether the
    car spun; the steady figures are NaN for a car that did not settle."""
    t = series["time"]
    t_50 = st.crossing_time(t, np.abs(series["delta"]), 0.5 * abs(delta))
    steady = t >= t[-1] - STEADY_SPAN - 1e-9
    w_last = series["w_z"][steady]
    w_steady = float(w_last.mean())
    spun = bool(np.abs(series["beta"]).max() > SPIN_SIDE_SLIP
                or np.ptp(w_last) > SPIN_DRIFT * abs(w_steady))
    yaw = step_steer.response(t, series["w_z"], t_50, w_steady)
    lateral = step_steer.response(t, series["a_y"], t_50, float(series["a_y"][steady].mean()))
    nan_if_spun = (lambda value: math.nan) if spun else float
    return {
        "steady_yaw_rate_degps": nan_if_spun(math.degrees(w_steady)),
        "peak_yaw_rate_degps": math.degrees(yaw["peak"]),
        "yaw_rate_overshoot_pct": nan_if_spun(100 * yaw["overshoot"]),
        "yaw_rate_response_s": nan_if_spun(yaw["response time"]),
        "yaw_rate_peak_time_s": float(yaw["peak response time"]),
        "steady_a_y_mps2": nan_if_spun(lateral["steady"]),
        "peak_a_y_mps2": float(lateral["peak"]),
        "steady_side_slip_deg": nan_if_spun(math.degrees(series["beta"][steady].mean())),
        "yaw_rate_gain_per_s": nan_if_spun(w_steady / delta),
        "spun": int(spun),
    }


STEP_STEER = Maneuver(
    name="step_steer",
    fmus=("car",),
    settings={"speed_kmh": 80.0, "amplitude_deg": 2.0, "cog_shift": 0.0, "tyre_peak": 1.0,
              "step_s": 0.005, "stop_s": 6.0},
    figures=("steady_yaw_rate_degps", "peak_yaw_rate_degps", "yaw_rate_overshoot_pct",
             "yaw_rate_response_s", "yaw_rate_peak_time_s", "steady_a_y_mps2", "peak_a_y_mps2",
             "steady_side_slip_deg", "yaw_rate_gain_per_s", "spun"),
    series=("delta", "v", "beta", "w_z", "a_y"),
    run=run_step_steer,
)


# --- Full braking on a straight line -------------------------------------------------------

#: The run ends at the first communication point below this speed.
STOPPED = 0.1  # m/s


def run_braking(units: dict, variant: dict, tick) -> tuple[dict, dict]:
    """From the start speed in the start gear, pedal released, brake force
    brake_N from t = 0, straight ahead, until the speed falls below 0.1 m/s
    or stop_s."""
    maneuver = BRAKING
    car, car_values, _, v0, gear = car_start(units, variant, maneuver)
    force = setting(variant, maneuver, "brake_N")
    most = float(car.variables["F_B"].max)
    if not (math.isfinite(force) and 0 < force <= most):
        raise ValueError(f"brake_N = {force!r} N: braking needs a brake force above 0 and at most "
                         f"the FMU's largest, {most:g} N (it clamps a larger one)")
    steps = time_steps(variant, maneuver)
    car.begin({**car_values, "v": v0, "gear": gear, "phi": 0.0, "delta": 0.0, "F_B": force})
    car.end_initialization()

    names = ("v", "a_x", "x")
    recorder = Recorder(names)
    recorder.keep(0.0, car.get(names))
    for t, h in steps:
        car.do_step(t, h)
        values = car.get(names)
        recorder.keep(t + h, values)
        tick(t + h)
        if values[0] < STOPPED:
            break
    series = recorder.arrays()
    return braking_figures(series), series


def braking_figures(series: dict) -> dict:
    """Stopping time and distance (NaN if the car is still moving at the
    end): the stop lies after the last sample that still moves, reached at
    that sample's deceleration (a few milliseconds at most)."""
    t, v, a, x = (series[n] for n in ("time", "v", "a_x", "x"))
    if v[-1] >= STOPPED:
        return {"stopping_time_s": math.nan, "stopping_distance_m": math.nan,
                "mean_deceleration_mps2": math.nan}
    k = int(np.flatnonzero(v > 0)[-1])
    dt = v[k] / -a[k] if a[k] < 0 else 0.0
    t_stop = float(t[k] + dt)
    return {"stopping_distance_m": float(x[k] + v[k] * dt + 0.5 * a[k] * dt * dt - x[0]),
            "stopping_time_s": t_stop,
            "mean_deceleration_mps2": float(v[0] / t_stop)}


BRAKING = Maneuver(
    name="braking",
    fmus=("car",),
    settings={"speed_kmh": 100.0, "brake_N": 15000.0, "cog_shift": 0.0, "tyre_peak": 1.0,
              "step_s": 0.01, "stop_s": 15.0},
    figures=("stopping_distance_m", "stopping_time_s", "mean_deceleration_mps2"),
    series=("v", "a_x", "x"),
    run=run_braking,
)


#: The maneuvers by the name a study file gives.
MANEUVERS: dict[str, Maneuver] = {m.name: m for m in (LANE_CHANGE, STEP_STEER, BRAKING)}
