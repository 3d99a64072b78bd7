"""An independent Python implementation of the driver of `docs/driver.md`
(courses, projection, Stanley steering with feedforward, speed profile, PI
with anti-windup, gears, timing), written from that text and not from the
driver FMU's Rust source, so that the tests can compute what the FMU must
output and check, with the car, that the specified defaults drive the
maneuvers.

    driver = Driver(course=2)          # any parameter of docs/driver.md, by name
    out = driver.initialize(x, y, psi)       # the outputs before the first step
    out = driver.step(h, x, y, psi, v, w_mot)

`step` is one `DoStep` from `t` to `t + h`: it reads the car at `t` and
returns the outputs the master reads at `t + h` (docs/driver.md, "Timing").

The course helpers (`Course`, `lane_change_centre_line`, `cone_lanes`,
`cone_clearance`, `track_point`) are usable alone, e.g. to measure a
simulated path's distance from the centre line or its clearance to the
cones.

Where docs/driver.md leaves a detail open this module decides it as follows
(each decision is marked "Reading:" where it is made):

- the samples lie at `s_k = k * ds` (a product, not a running sum) for
  `k = 0 .. floor(L / ds)`, and one more at the course's end `s = L` when
  `L - s_last > 1e-9 m`: on the closed track that last sample is the origin
  again, with `theta = 2 pi` and the curvature of the first straight;
- a track sample on a boundary between two segments belongs to the segment
  that starts there;
- the speed profile's backward pass uses each sample interval's own length
  `s_{i+1} - s_i` (equal to `ds` except the short last interval);
- on the closed track the preview `s_f + t_preview v` and the speed
  profile are read at their arc length modulo the lap;
- before the first step the monitoring outputs `s`, `e_lat`, `e_psi`,
  `v_target` are those of the inputs' values at ExitInitializationMode
  (`initialize(x, y, psi)`; the inputs' start values are 0), and the lap
  counter starts from that projection (docs/driver.md: a projected `s`
  that falls by more than half a lap from the previous one's counts a lap
  more, one that rises by more than half a lap a lap less).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Sample spacing of the centre line [m].
DS = 0.1

#: Course codes of the parameter `course`.
LANE_CHANGE = 1
TRACK = 2

#: docs/driver.md "Variables": name -> value reference.
INPUTS = {"x": 1, "y": 2, "psi": 3, "v": 4, "w_mot": 5}
OUTPUTS = {"delta": 10, "phi": 11, "F_B": 12, "gear": 13,
           "s": 14, "e_lat": 15, "e_psi": 16, "v_target": 17}
#: Parameters: name -> (value reference, default).
PARAMETERS = {
    "course": (100, 1),
    "v_ref": (101, 22.2222),
    "a_y_max": (102, 3.5),
    "a_brake": (103, 4.0),
    "k_stanley": (104, 3.0),
    "k_soft": (105, 1.0),
    "t_preview": (106, 0.15),
    "steering_rate": (107, 0.5),
    "delta_max": (108, 0.5),
    "kp": (109, 0.3),
    "ki": (110, 0.05),
    "F_B_max": (111, 8000.0),
    "w_up": (112, 450.0),
    "w_down": (113, 200.0),
    "t_shift": (114, 1.0),
    "gear_start": (115, 4),
    "l_f": (116, 1.19016),
    "wheelbase": (117, 2.565),
    "K_us": (118, 1.38765e-3),
    "w_car": (119, 1.75),
    "lane_offset": (120, 3.5),
    "into": (121, 5.0),
    "x_start": (122, -50.0),
    "x_end": (123, 200.0),
    "R_1": (124, 30.0),
    "R_2": (125, 60.0),
    "R_3": (126, 100.0),
    "R_4": (127, 40.0),
    "L_1": (128, 200.0),
    "L_2": (129, 80.0),
}
#: The Integer parameters.
INTEGER_PARAMETERS = ("course", "gear_start")
#: The defaults as a dict.
DEFAULTS = {name: default for name, (_vr, default) in PARAMETERS.items()}


def parameters(**overrides) -> dict:
    """The defaults of docs/driver.md with `overrides` applied (names checked)."""
    unknown = set(overrides) - set(DEFAULTS)
    if unknown:
        raise KeyError(f"not parameters of the driver: {sorted(unknown)}")
    p = dict(DEFAULTS)
    p.update(overrides)
    return p


def wrap(angle: float) -> float:
    """`angle` wrapped into (-pi, pi]."""
    a = math.fmod(angle, 2.0 * math.pi)
    if a <= -math.pi:
        a += 2.0 * math.pi
    elif a > math.pi:
        a -= 2.0 * math.pi
    return a


def clamp(value: float, low: float, high: float) -> float:
    return min(max(value, low), high)


# --- The ISO 3888-1 double lane change ----------------------------------------

def lane_widths(p: dict) -> tuple[float, float, float]:
    """The widths of sections 1, 3 and 5: 1.1, 1.2, 1.3 w_car + 0.25."""
    w = p["w_car"]
    return 1.1 * w + 0.25, 1.2 * w + 0.25, 1.3 * w + 0.25


def lane_centres(p: dict) -> tuple[float, float, float]:
    """The lane centres y of sections 1, 3 and 5."""
    w1, w3, w5 = lane_widths(p)
    y3 = p["lane_offset"] - w1 / 2.0 + w3 / 2.0
    y5 = -w1 / 2.0 + w5 / 2.0
    return 0.0, y3, y5


def cone_lanes(p: dict) -> list[tuple[float, float, float, float]]:
    """The three cone lanes as (x_from, x_to, y_right, y_left) [m]."""
    widths = lane_widths(p)
    centres = lane_centres(p)
    spans = ((0.0, 15.0), (45.0, 70.0), (95.0, 125.0))
    return [(x0, x1, yc - w / 2.0, yc + w / 2.0)
            for (x0, x1), yc, w in zip(spans, centres, widths)]


def _transitions(p: dict):
    """The two cosine blends as (x0, x1, y0, y1)."""
    _y1, y3, y5 = lane_centres(p)
    into = p["into"]
    return ((15.0 - into, 45.0 + into, 0.0, y3),
            (70.0 - into, 95.0 + into, y3, y5))


def lane_change_centre_line(x: float, p: dict) -> tuple[float, float, float]:
    """(f(x), f'(x), f''(x)) of the lane change's centre line."""
    first, second = _transitions(p)
    x0, x1, y0, y1 = first if x < 57.5 else second
    span = x1 - x0
    c = (x - x0) / span
    if c <= 0.0:
        return y0, 0.0, 0.0
    if c >= 1.0:
        return y1, 0.0, 0.0
    a = (y1 - y0) / 2.0
    k = math.pi / span
    return (y0 + a * (1.0 - math.cos(math.pi * c)),
            a * k * math.sin(math.pi * c),
            a * k * k * math.cos(math.pi * c))


def _heading_curvature(fp: float, fpp: float) -> tuple[float, float]:
    """Heading and curvature of a graph y = f(x) from f' and f''."""
    return math.atan(fp), fpp / (1.0 + fp * fp) ** 1.5


# Gauss-Legendre nodes and weights on [0, 1] (8 points) for the arc length.
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(8)
_GL_NODES = (_GL_NODES + 1.0) / 2.0
_GL_WEIGHTS = _GL_WEIGHTS / 2.0


def _slope(x: np.ndarray, p: dict) -> np.ndarray:
    """f'(x) of the lane change's centre line, for an array of x."""
    first, second = _transitions(p)
    x0 = np.where(x < 57.5, first[0], second[0])
    x1 = np.where(x < 57.5, first[1], second[1])
    y0 = np.where(x < 57.5, first[2], second[2])
    y1 = np.where(x < 57.5, first[3], second[3])
    c = (x - x0) / (x1 - x0)
    inside = (c > 0.0) & (c < 1.0)
    slope = (y1 - y0) / 2.0 * (np.pi / (x1 - x0)) * np.sin(np.pi * c)
    return np.where(inside, slope, 0.0)


def _arc_lengths(a: np.ndarray, b: np.ndarray, p: dict) -> np.ndarray:
    """The arc length of the centre line from each a to each b, on one
    smooth piece each (8-point Gauss-Legendre, exact to rounding on
    intervals of a few cm)."""
    x = a[:, None] + _GL_NODES[None, :] * (b - a)[:, None]
    fp = _slope(x, p)
    return (np.sqrt(1.0 + fp * fp) @ _GL_WEIGHTS) * (b - a)


def _lane_change_samples(p: dict, ds: float = DS) -> dict:
    """The lane change's centre line sampled every `ds` of arc length.

    Reading: the arc length is integrated on a grid of 1 cm in x that holds
    every break point of f'' (the blends' ends), each interval by
    Gauss-Legendre, so the arc length is exact to rounding; a sample's x is
    found by Newton's method on s(x) within its grid interval."""
    x_start, x_end = p["x_start"], p["x_end"]
    if not x_end > x_start:
        raise ValueError(f"x_end ({x_end}) must exceed x_start ({x_start})")
    breaks = sorted({x_start, x_end, *(b for t in _transitions(p) for b in t[:2])})
    breaks = [b for b in breaks if x_start <= b <= x_end]
    grid = [x_start]
    for a, b in zip(breaks, breaks[1:]):
        n = max(1, math.ceil((b - a) / 0.01))
        grid.extend(a + (b - a) * i / n for i in range(1, n))
        grid.append(b)
    grid = np.array(grid)
    cumulative = np.concatenate(([0.0], np.cumsum(_arc_lengths(grid[:-1], grid[1:], p))))
    length = float(cumulative[-1])
    targets = np.array(_sample_positions(length, ds))
    j = np.clip(np.searchsorted(cumulative, targets, side="left") - 1, 0, len(grid) - 2)
    a, b, s_a = grid[j], grid[j + 1], cumulative[j]
    # Newton on s(x) = s, started by linear interpolation in the interval.
    x = a + (b - a) * np.clip((targets - s_a) / (cumulative[j + 1] - s_a), 0.0, 1.0)
    for _ in range(30):
        fp = _slope(x, p)
        step = (s_a + _arc_lengths(a, x, p) - targets) / np.sqrt(1.0 + fp * fp)
        x = x - step
        if np.max(np.abs(step)) < 1e-13:
            break
    x[0], x[-1] = x_start, x_end
    # Reading: before the first transition the centre line is straight and
    # s = x - x_start exactly; there a sample's x is that, not the quadrature's
    # (which lands within 1e-14 m of it, on either side). The sample at the
    # transition's start (x = 15 - into, where the curvature jumps from 0)
    # then has the straight's curvature 0, as exact arithmetic gives.
    lead_in = max(0.0, min(_transitions(p)[0][0], x_end) - x_start)
    x = np.where(targets <= lead_in, x_start + targets, x)
    columns = {"s": [], "x": [], "y": [], "theta": [], "kappa": []}
    for s, xi in zip(targets, x):
        f, fp, fpp = lane_change_centre_line(float(xi), p)
        theta, kappa = _heading_curvature(fp, fpp)
        for key, value in zip(columns, (float(s), float(xi), f, theta, kappa)):
            columns[key].append(value)
    return {key: np.array(value) for key, value in columns.items()}


def _sample_positions(length: float, ds: float) -> list[float]:
    """Reading: k * ds for k = 0 .. floor(length / ds), and the end `length`
    itself when the last of those is more than 1e-9 m short of it."""
    n = int(math.floor(length / ds + 1e-9))
    positions = [k * ds for k in range(n + 1)]
    if length - positions[-1] > 1e-9:
        positions.append(length)
    else:
        positions[-1] = length
    return positions


# --- The closed track ---------------------------------------------------------

def track_straights(p: dict) -> tuple[float, float, float, float]:
    """L_1 .. L_4; L_3 and L_4 close the track (negative: the radii do not fit)."""
    r1, r2, r3, r4 = p["R_1"], p["R_2"], p["R_3"], p["R_4"]
    l1, l2 = p["L_1"], p["L_2"]
    return l1, l2, l1 + r1 - r2 - r3 + r4, r1 + l2 + r2 - r3 - r4


def track_segments(p: dict) -> list[dict]:
    """The eight segments, each with its start s0, length, start point,
    start heading and radius (None for a straight)."""
    straights = track_straights(p)
    if straights[2] < 0.0 or straights[3] < 0.0:
        raise ValueError(f"the radii do not fit the straights: L_3 = {straights[2]}, "
                         f"L_4 = {straights[3]} (both must be >= 0)")
    radii = (p["R_1"], p["R_2"], p["R_3"], p["R_4"])
    segments = []
    s0, x, y, heading = 0.0, 0.0, 0.0, 0.0
    for i in range(4):
        for radius, length in ((None, straights[i]), (radii[i], math.pi / 2.0 * radii[i])):
            segment = {"s0": s0, "length": length, "x0": x, "y0": y,
                       "theta0": heading, "radius": radius}
            segments.append(segment)
            x, y, heading = _segment_point(segment, length)
            s0 += length
    return segments


def _segment_point(segment: dict, u: float) -> tuple[float, float, float]:
    """(x, y, theta) at the arc length u into a segment."""
    x0, y0, th0, radius = segment["x0"], segment["y0"], segment["theta0"], segment["radius"]
    if radius is None:
        return x0 + u * math.cos(th0), y0 + u * math.sin(th0), th0
    th = th0 + u / radius
    cx, cy = x0 - radius * math.sin(th0), y0 + radius * math.cos(th0)
    return cx + radius * math.sin(th), cy - radius * math.cos(th), th


def track_length(p: dict) -> float:
    """The lap length L_1 + .. + L_4 + (pi/2)(R_1 + .. + R_4)."""
    radii = p["R_1"] + p["R_2"] + p["R_3"] + p["R_4"]
    return sum(track_straights(p)) + math.pi / 2.0 * radii


def track_point(s: float, p: dict) -> tuple[float, float, float, float]:
    """(x, y, theta, kappa) of the track's centre line at arc length s
    (modulo the lap; theta within the lap, 0 .. 2 pi)."""
    segments = track_segments(p)
    lap = segments[-1]["s0"] + segments[-1]["length"]
    s = math.fmod(s, lap)
    if s < 0.0:
        s += lap
    return _track_sample(s, segments)


def _track_sample(s: float, segments: list[dict]) -> tuple[float, float, float, float]:
    """Reading: a sample on a boundary belongs to the segment starting there."""
    chosen = segments[0]
    for segment in segments:
        if segment["s0"] <= s:
            chosen = segment
    if chosen["length"] == 0.0:
        chosen = next((g for g in segments if g["s0"] >= s and g["length"] > 0.0), chosen)
    x, y, theta = _segment_point(chosen, s - chosen["s0"])
    kappa = 0.0 if chosen["radius"] is None else 1.0 / chosen["radius"]
    return x, y, theta, kappa


def _track_samples(p: dict, ds: float = DS) -> dict:
    segments = track_segments(p)
    lap = segments[-1]["s0"] + segments[-1]["length"]
    positions = _sample_positions(lap, ds)
    columns = {"s": [], "x": [], "y": [], "theta": [], "kappa": []}
    for s in positions[:-1]:
        x, y, theta, kappa = _track_sample(s, segments)
        for key, value in zip(columns, (s, x, y, theta, kappa)):
            columns[key].append(value)
    # The last sample closes the lap: the origin again, heading 2 pi, and the
    # curvature of the first straight (the segment that starts there).
    for key, value in zip(columns, (lap, 0.0, 0.0, 2.0 * math.pi, columns["kappa"][0])):
        columns[key].append(value)
    return {key: np.array(value) for key, value in columns.items()}


# --- A course as samples, with the projection ------------------------------------

@dataclass
class Projection:
    s: float       # arc length of the foot (within the samples' range)
    e: float       # signed distance, positive to the left
    theta: float   # interpolated heading
    segment: int   # index of the nearest segment
    t: float       # the foot's position along it, 0 .. 1


class Course:
    """A course of docs/driver.md as its samples (s, x, y, theta, kappa), the
    projection onto the polyline, and for the track the speed profile."""

    def __init__(self, p: dict, ds: float = DS):
        self.p = p
        self.closed = int(p["course"]) == TRACK
        if int(p["course"]) == LANE_CHANGE:
            samples = _lane_change_samples(p, ds)
        elif self.closed:
            samples = _track_samples(p, ds)
        else:
            raise ValueError(f"course must be 1 (lane change) or 2 (closed track), not {p['course']}")
        self.s = samples["s"]
        self.x = samples["x"]
        self.y = samples["y"]
        self.theta = samples["theta"]
        self.kappa = samples["kappa"]
        self.length = float(self.s[-1])
        self.v_target_samples = self._speed_profile() if self.closed else None
        # Segment geometry for the projection.
        self._dx = self.x[1:] - self.x[:-1]
        self._dy = self.y[1:] - self.y[:-1]
        self._len2 = self._dx * self._dx + self._dy * self._dy
        self._len = np.sqrt(self._len2)

    def project(self, qx: float, qy: float) -> Projection:
        """The nearest segment's foot of (qx, qy), the first of equals."""
        px, py = self.x[:-1], self.y[:-1]
        t = ((qx - px) * self._dx + (qy - py) * self._dy) / self._len2
        t = np.clip(t, 0.0, 1.0)
        fx = px + t * self._dx
        fy = py + t * self._dy
        distance2 = (qx - fx) ** 2 + (qy - fy) ** 2
        i = int(np.argmin(distance2))
        ti = float(t[i])
        d_x, d_y = self._dx[i] / self._len[i], self._dy[i] / self._len[i]
        e = d_x * (qy - fy[i]) - d_y * (qx - fx[i])
        s = self.s[i] + ti * (self.s[i + 1] - self.s[i])
        theta = self.theta[i] + ti * (self.theta[i + 1] - self.theta[i])
        return Projection(float(s), float(e), float(theta), i, ti)

    def _interpolate(self, values: np.ndarray, s: float) -> float:
        """Linear interpolation of sample values at s (within the samples)."""
        i = int(np.searchsorted(self.s, s, side="right")) - 1
        i = min(max(i, 0), len(self.s) - 2)
        t = (s - self.s[i]) / (self.s[i + 1] - self.s[i])
        return float(values[i] + t * (values[i + 1] - values[i]))

    def _on_lap(self, s: float) -> float:
        s = math.fmod(s, self.length)
        return s + self.length if s < 0.0 else s

    def curvature(self, s: float) -> float:
        """kappa_p(s): interpolated; 0 past either end of the open course;
        on the track read modulo the lap."""
        if self.closed:
            return self._interpolate(self.kappa, self._on_lap(s))
        if s < 0.0 or s > self.length:
            return 0.0
        return self._interpolate(self.kappa, s)

    def target_speed(self, s: float) -> float:
        """v_t(s): v_ref on the lane change, the speed profile on the track."""
        if not self.closed:
            return float(self.p["v_ref"])
        return self._interpolate(self.v_target_samples, self._on_lap(s))

    def _speed_profile(self) -> np.ndarray:
        """v_c = min(v_ref, sqrt(a_y_max / |kappa|)), then backward passes
        v_t(s_i) = min(v_c(s_i), sqrt(v_t(s_{i+1})^2 + 2 a_brake (s_{i+1} - s_i)))
        around the closed track until nothing changes."""
        v_ref, a_y, a_b = self.p["v_ref"], self.p["a_y_max"], self.p["a_brake"]
        v_c = [v_ref if k == 0.0 else min(v_ref, math.sqrt(a_y / abs(k))) for k in self.kappa]
        v_t = list(v_c)
        n = len(v_t) - 1
        while True:
            before = list(v_t)
            v_t[n] = min(v_c[n], v_t[0])
            for i in range(n - 1, -1, -1):
                v_t[i] = min(v_c[i], math.sqrt(v_t[i + 1] ** 2 + 2.0 * a_b * (self.s[i + 1] - self.s[i])))
            v_t[n] = min(v_c[n], v_t[0])
            if v_t == before:
                return np.array(v_t)


# --- Distances from the course ---------------------------------------------------

def cone_clearance(x: float, y: float, p: dict, width: float | None = None) -> float | None:
    """The lateral clearance [m] between a car of `width` (default w_car)
    centred at (x, y) and the nearer cone row of the lane it is in; negative:
    it hits a cone. None outside the three cone lanes."""
    width = p["w_car"] if width is None else width
    for x0, x1, y_right, y_left in cone_lanes(p):
        if x0 <= x <= x1:
            return min(y_left - (y + width / 2.0), (y - width / 2.0) - y_right)
    return None


def car_corners(x: float, y: float, psi: float, front: float, rear: float, width: float):
    """The four corners of a rectangle `front` ahead and `rear` behind (x, y)
    along psi, `width` wide: to check a body, not just the CoG, against cones."""
    c, s = math.cos(psi), math.sin(psi)
    return [(x + a * c - b * s, y + a * s + b * c)
            for a in (front, -rear) for b in (width / 2.0, -width / 2.0)]


# --- The driver ------------------------------------------------------------------

class Driver:
    """The sampled controller of docs/driver.md: one instance, one course."""

    def __init__(self, **overrides):
        self.p = parameters(**overrides)
        self.course: Course | None = None

    def initialize(self, x: float = 0.0, y: float = 0.0, psi: float = 0.0) -> dict:
        """ExitInitializationMode with the inputs x, y, psi as set (their
        start values by default): sample the course, reset the states;
        returns the outputs before the first step."""
        p = self.p
        self.course = Course(p)
        self.delta = 0.0
        self.integral = 0.0
        self.gear = int(p["gear_start"])
        self.tau = 0.0
        self.laps = 0
        self.previous_s = None
        self.phi = 0.0
        self.F_B = 0.0
        s_f, proj = self.project_front_axle(x, y, psi)
        self.outputs = {"delta": 0.0, "phi": 0.0, "F_B": 0.0, "gear": self.gear,
                        "s": s_f, "e_lat": proj.e, "e_psi": wrap(proj.theta - psi),
                        "v_target": self.course.target_speed(s_f)}
        return dict(self.outputs)

    def project_front_axle(self, x: float, y: float, psi: float) -> tuple[float, Projection]:
        """The front axle's projection and its arc length, unwrapped over laps
        on the track (updates the lap count)."""
        p, course = self.p, self.course
        qx = x + p["l_f"] * math.cos(psi)
        qy = y + p["l_f"] * math.sin(psi)
        proj = course.project(qx, qy)
        if course.closed:
            if self.previous_s is not None:
                if proj.s < self.previous_s - course.length / 2.0:
                    self.laps += 1
                elif proj.s > self.previous_s + course.length / 2.0:
                    self.laps -= 1  # driven back over the start
            self.previous_s = proj.s
            return self.laps * course.length + proj.s, proj
        return proj.s, proj

    def step(self, h: float, x: float, y: float, psi: float, v: float, w_mot: float) -> dict:
        """DoStep from t to t + h with the car at t; the outputs at t + h."""
        p, course = self.p, self.course
        if course is None:
            raise RuntimeError("initialize() first")
        s_f, proj = self.project_front_axle(x, y, psi)
        # Lateral: Stanley with feedforward, rate and angle limits.
        e_psi = wrap(proj.theta - psi)
        kappa = course.curvature(s_f + p["t_preview"] * v)
        delta_ff = (p["wheelbase"] + p["K_us"] * v * v) * kappa
        delta_w = e_psi - math.atan(p["k_stanley"] * proj.e / (p["k_soft"] + v)) + delta_ff
        rate = p["steering_rate"] * h
        self.delta = clamp(self.delta + clamp(delta_w - self.delta, -rate, rate),
                           -p["delta_max"], p["delta_max"])
        # Longitudinal: PI with anti-windup.
        v_t = course.target_speed(s_f)
        e_v = v_t - v
        u_star = p["kp"] * e_v + p["ki"] * (self.integral + e_v * h)
        if abs(u_star) <= 1.0:
            self.integral += e_v * h
            u = u_star
        else:
            u = clamp(p["kp"] * e_v + p["ki"] * self.integral, -1.0, 1.0)
        self.phi = max(u, 0.0)
        self.F_B = p["F_B_max"] * max(-u, 0.0)
        # Gears: shift after the hold time.
        self.tau += h
        if self.tau >= p["t_shift"]:
            if w_mot > p["w_up"] and self.gear < 5:
                self.gear += 1
                self.tau = 0.0
            elif w_mot < p["w_down"] and self.gear > 1:
                self.gear -= 1
                self.tau = 0.0
        self.outputs = {"delta": self.delta, "phi": self.phi, "F_B": self.F_B,
                        "gear": self.gear, "s": s_f, "e_lat": proj.e,
                        "e_psi": e_psi, "v_target": v_t}
        return dict(self.outputs)
