//! The courses of docs/driver.md, "Courses": the centre line of the ISO
//! 3888-1 double lane change and of the closed track, sampled every
//! [`DS`] of arc length, the projection of a point onto it, and the
//! closed track's speed profile.
//!
//! Everything here is allocated once, when a [`Course`] is built (at
//! `ExitInitializationMode`); projecting and reading the course during a
//! step allocates nothing.

use std::f64::consts::{FRAC_PI_2, PI};

use crate::interface::Parameters;

/// The spacing of the samples in arc length.
pub const DS: f64 = 0.1;

/// The spacing of the grid in `x` on which the lane change's arc length is
/// integrated before it is resampled in `s`: with three-point Gauss
/// quadrature on each interval the arc length is exact to round-off, and the
/// linear inverse between grid points places a sample within 1e-6 m.
const LANE_CHANGE_DX: f64 = 0.01;

/// One sample of a centre line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Arc length from the start of the course.
    pub s: f64,
    pub x: f64,
    pub y: f64,
    /// Heading, unwrapped: it grows by 2 pi over a lap of the closed track.
    pub theta: f64,
    /// Curvature, positive to the left.
    pub kappa: f64,
}

/// The double lane change: its lanes and its centre line `y = f(x)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneChange {
    pub w_car: f64,
    pub lane_offset: f64,
    pub into: f64,
    pub x_start: f64,
    pub x_end: f64,
}

impl LaneChange {
    /// The lane change of the driver's parameters.
    pub fn of(p: &Parameters) -> LaneChange {
        LaneChange {
            w_car: p.w_car,
            lane_offset: p.lane_offset,
            into: p.into,
            x_start: p.x_start,
            x_end: p.x_end,
        }
    }

    /// The width of the lane of section 1, 3 or 5: `1.1`, `1.2` or `1.3`
    /// times the car's width, plus 0.25 m.
    pub fn lane_width(&self, section: u8) -> f64 {
        let factor = match section {
            1 => 1.1,
            3 => 1.2,
            _ => 1.3,
        };
        factor * self.w_car + 0.25
    }

    /// The centre of section 3's lane: its right cone row is `lane_offset`
    /// left of section 1's.
    pub fn y_3(&self) -> f64 {
        self.lane_offset - self.lane_width(1) / 2.0 + self.lane_width(3) / 2.0
    }

    /// The centre of section 5's lane: its right cone row is section 1's.
    pub fn y_5(&self) -> f64 {
        -self.lane_width(1) / 2.0 + self.lane_width(5) / 2.0
    }

    /// The transition that `f` follows at `x`: `(x0, x1, y0, y1)`.
    fn transition(&self, x: f64) -> (f64, f64, f64, f64) {
        if x < 57.5 {
            (15.0 - self.into, 45.0 + self.into, 0.0, self.y_3())
        } else {
            (70.0 - self.into, 95.0 + self.into, self.y_3(), self.y_5())
        }
    }

    /// The centre line `f(x)` and its first two derivatives, in closed form.
    pub fn f(&self, x: f64) -> (f64, f64, f64) {
        let (x0, x1, y0, y1) = self.transition(x);
        let length = x1 - x0;
        let c = ((x - x0) / length).clamp(0.0, 1.0);
        let value = y0 + (y1 - y0) * (1.0 - libm::cos(PI * c)) / 2.0;
        if c <= 0.0 || c >= 1.0 {
            return (value, 0.0, 0.0);
        }
        let k = PI / length;
        let slope = (y1 - y0) * k * libm::sin(PI * c) / 2.0;
        let second = (y1 - y0) * k * k * libm::cos(PI * c) / 2.0;
        (value, slope, second)
    }

    /// The centre line's sample at `x`, with arc length `s`.
    fn sample(&self, x: f64, s: f64) -> Sample {
        let (y, slope, second) = self.f(x);
        let stretch = 1.0 + slope * slope;
        Sample {
            s,
            x,
            y,
            theta: libm::atan(slope),
            kappa: second / (stretch * libm::sqrt(stretch)),
        }
    }

    /// The arc length of the centre line from `a` to `b`: three-point
    /// Gauss–Legendre quadrature of `sqrt(1 + f'^2)`.
    fn arc_length(&self, a: f64, b: f64) -> f64 {
        let (middle, half) = ((a + b) / 2.0, (b - a) / 2.0);
        let node = libm::sqrt(0.6);
        let speed = |x: f64| {
            let slope = self.f(x).1;
            libm::sqrt(1.0 + slope * slope)
        };
        half * (5.0 * speed(middle - half * node)
            + 8.0 * speed(middle)
            + 5.0 * speed(middle + half * node))
            / 9.0
    }

    /// The samples every [`DS`] of arc length from `x_start` to `x_end`, the
    /// last one at `x_end`: the arc length is integrated on a grid in `x`
    /// and each sample placed by linear inverse interpolation in it.
    pub fn samples(&self) -> Vec<Sample> {
        let span = self.x_end - self.x_start;
        let intervals = libm::ceil(span / LANE_CHANGE_DX).max(1.0) as usize;
        let dx = span / intervals as f64;
        let mut samples = Vec::with_capacity((span * 1.1 / DS) as usize + 2);
        samples.push(self.sample(self.x_start, 0.0));
        let mut length = 0.0;
        for j in 0..intervals {
            let a = self.x_start + j as f64 * dx;
            let b = if j + 1 == intervals {
                self.x_end
            } else {
                self.x_start + (j + 1) as f64 * dx
            };
            let grown = length + self.arc_length(a, b);
            loop {
                let next = samples.len() as f64 * DS;
                if next > grown {
                    break;
                }
                let x = a + (b - a) * (next - length) / (grown - length);
                samples.push(self.sample(x, next));
            }
            length = grown;
        }
        let last = samples.last().expect("the first sample").s;
        if length - last > 1e-9 {
            samples.push(self.sample(self.x_end, length));
        }
        samples
    }
}

/// The closed track: four straights and four left-hand quarter circles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Track {
    /// `R_1 .. R_4`.
    pub radii: [f64; 4],
    pub l_1: f64,
    pub l_2: f64,
}

/// One piece of the closed track, from its start point and heading.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Piece {
    s: f64,
    x: f64,
    y: f64,
    theta: f64,
    length: f64,
    /// The radius of a quarter circle; `None` for a straight.
    radius: Option<f64>,
}

impl Piece {
    /// The sample `u` along the piece.
    fn at(&self, u: f64) -> Sample {
        let (sin, cos) = (libm::sin(self.theta), libm::cos(self.theta));
        match self.radius {
            None => Sample {
                s: self.s + u,
                x: self.x + u * cos,
                y: self.y + u * sin,
                theta: self.theta,
                kappa: 0.0,
            },
            Some(r) => {
                let (centre_x, centre_y) = (self.x - r * sin, self.y + r * cos);
                let theta = self.theta + u / r;
                Sample {
                    s: self.s + u,
                    x: centre_x + r * libm::sin(theta),
                    y: centre_y - r * libm::cos(theta),
                    theta,
                    kappa: 1.0 / r,
                }
            }
        }
    }
}

impl Track {
    /// The track of the driver's parameters.
    pub fn of(p: &Parameters) -> Track {
        Track {
            radii: [p.R_1, p.R_2, p.R_3, p.R_4],
            l_1: p.L_1,
            l_2: p.L_2,
        }
    }

    /// The third straight, which closes the track in `x`.
    pub fn l_3(&self) -> f64 {
        let [r_1, r_2, r_3, r_4] = self.radii;
        self.l_1 + r_1 - r_2 - r_3 + r_4
    }

    /// The fourth straight, which closes the track in `y`.
    pub fn l_4(&self) -> f64 {
        let [r_1, r_2, r_3, r_4] = self.radii;
        r_1 + self.l_2 + r_2 - r_3 - r_4
    }

    /// The length of a lap.
    pub fn lap_length(&self) -> f64 {
        self.l_1 + self.l_2 + self.l_3() + self.l_4() + FRAC_PI_2 * self.radii.iter().sum::<f64>()
    }

    /// Refuses radii that do not fit the straights: a negative `L_3` or `L_4`.
    pub fn check(&self) -> Result<(), String> {
        let (l_3, l_4) = (self.l_3(), self.l_4());
        if l_3 < 0.0 || l_4 < 0.0 {
            return Err(format!(
                "the closed track's radii do not fit its straights: L_3 = L_1 + R_1 - R_2 - R_3 + R_4 \
                 = {l_3} m and L_4 = R_1 + L_2 + R_2 - R_3 - R_4 = {l_4} m, and both must be at \
                 least 0; lengthen L_1 or L_2, or change the radii"
            ));
        }
        Ok(())
    }

    /// The eight pieces, each from where the previous one ends, and the
    /// end of the last, which closes the track.
    fn pieces(&self) -> ([Piece; 8], Sample) {
        let lengths = [self.l_1, self.l_2, self.l_3(), self.l_4()];
        let mut pieces = [Piece {
            s: 0.0,
            x: 0.0,
            y: 0.0,
            theta: 0.0,
            length: 0.0,
            radius: None,
        }; 8];
        let mut end = Sample {
            s: 0.0,
            x: 0.0,
            y: 0.0,
            theta: 0.0,
            kappa: 0.0,
        };
        for (i, piece) in pieces.iter_mut().enumerate() {
            let radius = (i % 2 == 1).then(|| self.radii[i / 2]);
            *piece = Piece {
                s: end.s,
                x: end.x,
                y: end.y,
                theta: end.theta,
                length: radius.map_or(lengths[i / 2], |r| FRAC_PI_2 * r),
                radius,
            };
            end = piece.at(piece.length);
        }
        (pieces, end)
    }

    /// The samples every [`DS`] of arc length, each on its piece exactly,
    /// and the last at the end of the lap (the start again, with heading
    /// 2 pi and the first piece's curvature). A sample where a piece begins
    /// has that piece's curvature.
    pub fn samples(&self) -> Vec<Sample> {
        let (pieces, end) = self.pieces();
        let lap = end.s;
        let count = libm::ceil(lap / DS) as usize;
        let mut samples = Vec::with_capacity(count + 1);
        let mut piece = 0;
        loop {
            let s = samples.len() as f64 * DS;
            if s > lap - 1e-9 {
                break;
            }
            while piece + 1 < pieces.len() && s >= pieces[piece + 1].s {
                piece += 1;
            }
            samples.push(pieces[piece].at(s - pieces[piece].s));
        }
        samples.push(Sample {
            kappa: pieces[0].at(0.0).kappa,
            ..end
        });
        samples
    }
}

/// Where a point projects onto the course.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// Arc length of the foot, within the course (a lap of the closed track).
    pub s: f64,
    /// Signed distance from the centre line, positive to the left.
    pub e: f64,
    /// The course's heading at the foot, interpolated.
    pub theta: f64,
}

/// A course as samples, with its target speed at each.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Course {
    samples: Vec<Sample>,
    /// The target speed at each sample.
    speeds: Vec<f64>,
    closed: bool,
    /// The bounds of each chunk of [`CHUNK`] segments, by which
    /// [`Course::project`] skips the chunks far from a point.
    chunks: Vec<Bounds>,
}

impl Course {
    /// The course the parameters choose, with its target speeds; refused
    /// if the closed track's radii do not fit its straights.
    pub fn of(p: &Parameters) -> Result<Course, String> {
        match p.course {
            2 => {
                let track = Track::of(p);
                track.check()?;
                let mut course = Course::new(track.samples(), true);
                course.speed_profile(p.v_ref, p.a_y_max, p.a_brake);
                Ok(course)
            }
            _ => {
                let mut course = Course::new(LaneChange::of(p).samples(), false);
                course.speeds.fill(p.v_ref);
                Ok(course)
            }
        }
    }

    /// A course of these samples, its target speeds 0 until
    /// [`Course::speed_profile`] sets them.
    pub fn new(samples: Vec<Sample>, closed: bool) -> Course {
        let speeds = vec![0.0; samples.len()];
        let chunks = chunks_of(&samples);
        Course {
            samples,
            speeds,
            closed,
            chunks,
        }
    }

    /// Whether the course has been built: an instance has none before
    /// `ExitInitializationMode`.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// Whether the course is the closed track, whose arc length wraps.
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// The arc length of the course: a lap of the closed track.
    pub fn length(&self) -> f64 {
        self.samples.last().map_or(0.0, |sample| sample.s)
    }

    /// The closed track's speed profile: at each sample the speed of
    /// `a_y_max` in its curve (at most `v_ref`), then backward passes that
    /// brake at `a_brake` before each curve, around the track until nothing
    /// changes.
    pub fn speed_profile(&mut self, v_ref: f64, a_y_max: f64, a_brake: f64) {
        let cornering: Vec<f64> = self
            .samples
            .iter()
            .map(|sample| match sample.kappa.abs() {
                0.0 => v_ref,
                kappa => v_ref.min(libm::sqrt(a_y_max / kappa)),
            })
            .collect();
        self.speeds.clone_from(&cornering);
        let last = self.samples.len() - 1;
        loop {
            let mut changed = false;
            if self.closed && self.speeds[last] != self.speeds[0] {
                // The last sample is the first point again.
                self.speeds[last] = self.speeds[last].min(self.speeds[0]);
                changed = true;
            }
            for i in (0..last).rev() {
                let ds = self.samples[i + 1].s - self.samples[i].s;
                let next = self.speeds[i + 1];
                let speed = cornering[i].min(libm::sqrt(next * next + 2.0 * a_brake * ds));
                if speed != self.speeds[i] {
                    self.speeds[i] = speed;
                    changed = true;
                }
            }
            if !self.closed || !changed {
                break;
            }
        }
    }

    /// The index `i` of the samples around `s` and the fraction of the way
    /// from sample `i` to `i + 1`, for an `s` within the course.
    fn locate(&self, s: f64) -> (usize, f64) {
        let last = self.samples.len() - 1;
        let mut i = ((s / DS).max(0.0) as usize).min(last - 1);
        while i + 1 < last && s > self.samples[i + 1].s {
            i += 1;
        }
        while i > 0 && s < self.samples[i].s {
            i -= 1;
        }
        let (a, b) = (self.samples[i].s, self.samples[i + 1].s);
        (i, ((s - a) / (b - a)).clamp(0.0, 1.0))
    }

    /// `s` as a place on the course: wrapped into the lap on the closed
    /// track, `None` past either end of the open course.
    fn place(&self, s: f64) -> Option<f64> {
        let length = self.length();
        if self.closed {
            Some(s.rem_euclid(length))
        } else {
            (0.0..=length).contains(&s).then_some(s)
        }
    }

    /// The curvature at `s`, interpolated; 0 past either end of the open course.
    pub fn curvature_at(&self, s: f64) -> f64 {
        self.place(s).map_or(0.0, |s| {
            let (i, t) = self.locate(s);
            let (a, b) = (self.samples[i].kappa, self.samples[i + 1].kappa);
            a + t * (b - a)
        })
    }

    /// The target speed at `s`, interpolated; that of the nearer end past
    /// either end of the open course.
    pub fn speed_at(&self, s: f64) -> f64 {
        let s = self.place(s).unwrap_or(s.clamp(0.0, self.length()));
        let (i, t) = self.locate(s);
        let (a, b) = (self.speeds[i], self.speeds[i + 1]);
        a + t * (b - a)
    }

    /// The projection of the point `(x, y)` onto the nearest segment of the
    /// polyline (the first of equals), with its arc length, signed distance
    /// and heading. Past an end of the open course the foot is that end, so
    /// the distance is from the end segment extended straight and the
    /// heading is the end's.
    ///
    /// The segments are searched by chunks: first the chunk whose bounds
    /// are nearest, then every other chunk in order whose bounds are not
    /// farther than the nearest segment found so far. A chunk is skipped
    /// only when none of its segments could be as near (see [`Bounds`]), and
    /// among segments of equal distance the lowest index wins, so the result
    /// is the exhaustive search's, bit for bit, in any order of the chunks.
    pub fn project(&self, x: f64, y: f64) -> Projection {
        let mut nearest = Nearest::none(self);
        let bound = |chunk: &Bounds| chunk.lower_bound(x, y);
        let mut first = 0;
        let mut first_bound = f64::INFINITY;
        for (c, chunk) in self.chunks.iter().enumerate() {
            let lower = bound(chunk);
            if lower < first_bound {
                (first, first_bound) = (c, lower);
            }
        }
        if !self.chunks.is_empty() {
            self.search_chunk(first, x, y, &mut nearest);
        }
        for (c, chunk) in self.chunks.iter().enumerate() {
            // Skipped only when strictly farther: a bound that is not a
            // number (of a point that is not finite) skips nothing.
            let farther = bound(chunk) > nearest.distance;
            if c != first && !farther {
                self.search_chunk(c, x, y, &mut nearest);
            }
        }
        nearest.projection
    }

    /// Searches the segments of chunk `c` for one nearer than `nearest`, or
    /// as near with a lower index.
    fn search_chunk(&self, c: usize, x: f64, y: f64, nearest: &mut Nearest) {
        let segments = self.samples.len() - 1;
        let (from, to) = (c * CHUNK, ((c + 1) * CHUNK).min(segments));
        for i in from..to {
            if let Some((distance, projection)) =
                onto_segment(&self.samples[i], &self.samples[i + 1], x, y)
            {
                let earlier_equal =
                    distance == nearest.distance && nearest.index.is_some_and(|best| i < best);
                if distance < nearest.distance || earlier_equal {
                    *nearest = Nearest {
                        distance,
                        index: Some(i),
                        projection,
                    };
                }
            }
        }
    }

    /// The projection by the exhaustive search of every segment in order,
    /// which defines the result of [`Course::project`].
    #[cfg(test)]
    fn project_exhaustively(&self, x: f64, y: f64) -> Projection {
        let mut nearest = Nearest::none(self);
        for pair in self.samples.windows(2) {
            if let Some((distance, projection)) = onto_segment(&pair[0], &pair[1], x, y)
                && distance < nearest.distance
            {
                (nearest.distance, nearest.projection) = (distance, projection);
            }
        }
        nearest.projection
    }
}

/// The number of segments of a chunk of the projection's search: the
/// chunk's bounds are then 3.2 m long along the course, so that a point
/// near it searches two or three chunks, and a lap of the closed track has
/// about 250 bounds to test.
const CHUNK: usize = 32;

/// The nearest segment found so far.
#[derive(Clone, Copy, Debug)]
struct Nearest {
    /// The squared distance from the point to the segment's foot.
    distance: f64,
    /// The index of the segment; `None` before any.
    index: Option<usize>,
    projection: Projection,
}

impl Nearest {
    /// None found yet: what a point projects to when no segment has a
    /// finite distance from it (a course without segments, or a point not
    /// finite).
    fn none(course: &Course) -> Nearest {
        Nearest {
            distance: f64::INFINITY,
            index: None,
            projection: Projection {
                s: 0.0,
                e: 0.0,
                theta: course.samples.first().map_or(0.0, |sample| sample.theta),
            },
        }
    }
}

/// The squared distance from `(x, y)` to the foot on the segment from `a`
/// to `b`, and the projection there; `None` for a segment of no length.
fn onto_segment(a: &Sample, b: &Sample, x: f64, y: f64) -> Option<(f64, Projection)> {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let length = libm::sqrt(dx * dx + dy * dy);
    if length == 0.0 {
        return None;
    }
    let (d_x, d_y) = (dx / length, dy / length);
    let t = (((x - a.x) * d_x + (y - a.y) * d_y) / length).clamp(0.0, 1.0);
    let (foot_x, foot_y) = (a.x + t * dx, a.y + t * dy);
    let distance = (x - foot_x) * (x - foot_x) + (y - foot_y) * (y - foot_y);
    Some((
        distance,
        Projection {
            s: a.s + t * (b.s - a.s),
            e: d_x * (y - foot_y) - d_y * (x - foot_x),
            theta: a.theta + t * (b.theta - a.theta),
        },
    ))
}

/// The axis-aligned bounds of a chunk's samples, widened by a margin, and
/// so of every foot computed on its segments.
///
/// A foot `a + t (b - a)` is computed with a rounding error of a few units
/// in the last place of the coordinates, so it lies within the bounds of
/// `a` and `b` widened by a billionth of their size (and of a metre). The
/// squared distance from a point to the widened bounds, computed and then
/// lowered by a billionth, is therefore below the squared distance computed
/// to any foot in the chunk, whose rounding is a few units in the last
/// place, a millionth of a billionth: a chunk whose lower bound exceeds the
/// nearest distance found holds no segment as near.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Bounds {
    x_min: f64,
    x_max: f64,
    y_min: f64,
    y_max: f64,
}

impl Bounds {
    /// The widened bounds of these samples.
    fn of(samples: &[Sample]) -> Bounds {
        let mut bounds = Bounds {
            x_min: f64::INFINITY,
            x_max: f64::NEG_INFINITY,
            y_min: f64::INFINITY,
            y_max: f64::NEG_INFINITY,
        };
        for sample in samples {
            bounds.x_min = bounds.x_min.min(sample.x);
            bounds.x_max = bounds.x_max.max(sample.x);
            bounds.y_min = bounds.y_min.min(sample.y);
            bounds.y_max = bounds.y_max.max(sample.y);
        }
        let size = [bounds.x_min, bounds.x_max, bounds.y_min, bounds.y_max]
            .iter()
            .fold(1.0_f64, |size, value| size.max(value.abs()));
        let margin = 1e-9 * size;
        Bounds {
            x_min: bounds.x_min - margin,
            x_max: bounds.x_max + margin,
            y_min: bounds.y_min - margin,
            y_max: bounds.y_max + margin,
        }
    }

    /// A lower bound of the squared distance computed from `(x, y)` to any
    /// foot within the bounds; 0 inside them.
    fn lower_bound(&self, x: f64, y: f64) -> f64 {
        let dx = (self.x_min - x).max(x - self.x_max).max(0.0);
        let dy = (self.y_min - y).max(y - self.y_max).max(0.0);
        (dx * dx + dy * dy) * (1.0 - 1e-9)
    }
}

/// The bounds of each chunk of [`CHUNK`] segments: of its samples from the
/// chunk's first to the end of its last segment.
fn chunks_of(samples: &[Sample]) -> Vec<Bounds> {
    let segments = samples.len().saturating_sub(1);
    (0..segments.div_ceil(CHUNK))
        .map(|c| Bounds::of(&samples[c * CHUNK..=((c + 1) * CHUNK).min(segments)]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lane_change() -> LaneChange {
        LaneChange::of(&Parameters::default())
    }

    fn track() -> Track {
        Track::of(&Parameters::default())
    }

    /// The points of each course on which the chunked search is compared
    /// with the exhaustive one.
    const POINTS: usize = 20_000;

    /// docs/driver.md: y_3 = 3.5 - 2.175/2 + 2.35/2 and y_5 = -2.175/2 + 2.525/2.
    #[test]
    fn the_lane_centres_are_those_of_the_cone_rows() {
        let course = lane_change();
        assert!((course.lane_width(1) - 2.175).abs() < 1e-12);
        assert!((course.lane_width(3) - 2.35).abs() < 1e-12);
        assert!((course.lane_width(5) - 2.525).abs() < 1e-12);
        assert!((course.y_3() - 3.5875).abs() < 1e-12, "{}", course.y_3());
        assert!((course.y_5() - 0.175).abs() < 1e-12, "{}", course.y_5());
    }

    #[test]
    fn the_lane_change_lies_in_its_lanes_and_blends_between_them() {
        let course = lane_change();
        for x in [-50.0, 0.0, 10.0] {
            assert_eq!(course.f(x), (0.0, 0.0, 0.0), "x = {x}");
        }
        for x in [50.0, 57.0, 58.0, 65.0] {
            assert!((course.f(x).0 - 3.5875).abs() < 1e-12, "x = {x}");
        }
        for x in [100.0, 125.0, 200.0] {
            assert!((course.f(x).0 - 0.175).abs() < 1e-12, "x = {x}");
        }
        // Half way through the first transition, from x = 10 to 50: half
        // the offset, the steepest slope y_3 pi / (2 * 40), no curvature.
        let (y, slope, second) = course.f(30.0);
        assert!((y - 3.5875 / 2.0).abs() < 1e-12);
        assert!((slope - 3.5875 * PI / 80.0).abs() < 1e-12);
        assert!(second.abs() < 1e-12);
        // Where it begins, the curvature y_3 (pi/40)^2 / 2.
        let (_, _, second) = course.f(10.0 + 1e-9);
        assert!((second - 3.5875 * (PI / 40.0).powi(2) / 2.0).abs() < 1e-9);
    }

    #[test]
    fn the_lane_change_samples_are_a_tenth_of_a_metre_apart_on_the_curve() {
        let samples = lane_change().samples();
        let first = samples[0];
        assert_eq!((first.s, first.x, first.y), (0.0, -50.0, 0.0));
        let last = *samples.last().unwrap();
        assert_eq!(last.x, 200.0);
        assert!((last.y - 0.175).abs() < 1e-12);
        // On the straight start, s = x - x_start.
        let at_40 = samples[400];
        assert!((at_40.s - 40.0).abs() < 1e-12);
        assert!((at_40.x + 10.0).abs() < 1e-9, "{at_40:?}");
        // Each sample is DS of arc length from the previous one; the chord is
        // shorter by at most DS^3 kappa^2 / 24.
        for pair in samples[..samples.len() - 1].windows(2) {
            let chord = (pair[1].x - pair[0].x).hypot(pair[1].y - pair[0].y);
            assert!((pair[1].s - pair[0].s - DS).abs() < 1e-9);
            assert!(
                chord <= DS + 1e-6 && chord > DS - 1e-6,
                "{chord} at {:?}",
                pair[0]
            );
        }
        // The length exceeds the 250 m in x: by the integral of
        // sqrt(1 + f'^2) - 1, about (pi^2/16) (y_3^2/40 + (y_3 - y_5)^2/35).
        let stretch = PI * PI / 16.0 * (3.5875_f64.powi(2) / 40.0 + 3.4125_f64.powi(2) / 35.0);
        assert!(
            (last.s - 250.0 - stretch).abs() < 0.01 * stretch,
            "{}",
            last.s
        );
    }

    #[test]
    fn the_straights_close_the_track_and_a_lap_is_781_28_m() {
        let track = track();
        assert_eq!((track.l_3(), track.l_4()), (110.0, 30.0));
        assert!((track.lap_length() - (420.0 + 115.0 * PI)).abs() < 1e-12);
        assert!((track.lap_length() - 781.28).abs() < 0.005);
        let samples = track.samples();
        let (first, last) = (samples[0], *samples.last().unwrap());
        assert!(
            (last.x - first.x).hypot(last.y - first.y) < 1e-9,
            "{last:?}"
        );
        assert!((last.theta - 2.0 * PI).abs() < 1e-12);
        assert!((last.s - track.lap_length()).abs() < 1e-9);
        assert_eq!(samples.len(), 7814, "0 .. 781.2 every 0.1 m, and the end");
    }

    #[test]
    fn the_curvature_is_zero_on_straights_and_one_over_r_on_arcs() {
        let samples = track().samples();
        let at = |s: f64| samples[(s / DS).round() as usize];
        // The pieces begin at 0, 200, 200 + 15 pi, 280 + 15 pi, 280 + 45 pi,
        // 390 + 45 pi, 390 + 95 pi, 420 + 95 pi; the lap ends at 420 + 115 pi.
        let checks = [
            (100.0, 0.0),
            (210.0, 1.0 / 30.0),
            (200.0, 1.0 / 30.0),
            (300.0, 0.0),
            (280.0 + 15.0 * PI + 10.0, 1.0 / 60.0),
            (280.0 + 45.0 * PI + 10.0, 0.0),
            (500.0, 0.0),
            (390.0 + 95.0 * PI - 10.0, 1.0 / 100.0),
            (420.0 + 95.0 * PI + 10.0, 1.0 / 40.0),
        ];
        for (s, kappa) in checks {
            assert_eq!(at(s).kappa, kappa, "s = {s}");
        }
        // On the first arc, the point is on the circle about (200, 30).
        let sample = at(210.0);
        assert!(((sample.x - 200.0).hypot(sample.y - 30.0) - 30.0).abs() < 1e-9);
        assert!((sample.theta - 10.0 / 30.0).abs() < 1e-12);
    }

    #[test]
    fn radii_that_do_not_fit_the_straights_are_refused_naming_both() {
        let parameters = Parameters {
            course: 2,
            L_2: 20.0,
            R_3: 200.0,
            ..Parameters::default()
        };
        let error = Course::of(&parameters).expect_err("L_3 < 0");
        assert!(
            error.contains("L_3 = L_1 + R_1 - R_2 - R_3 + R_4 = 10 m"),
            "{error}"
        );
        assert!(
            error.contains("L_4 = R_1 + L_2 + R_2 - R_3 - R_4 = -130 m"),
            "{error}"
        );
    }

    #[test]
    fn a_point_left_of_the_course_has_a_positive_distance() {
        let parameters = Parameters {
            course: 2,
            ..Parameters::default()
        };
        let course = Course::of(&parameters).unwrap();
        let p = course.project(50.0, 2.0);
        assert!(
            (p.s - 50.0).abs() < 1e-12 && (p.e - 2.0).abs() < 1e-12,
            "{p:?}"
        );
        assert_eq!(p.theta, 0.0);
        let p = course.project(50.0, -1.5);
        assert!((p.e + 1.5).abs() < 1e-12, "{p:?}");
        // Inside the first arc (left of the course) by 5 m, at 45 degrees.
        let angle = PI / 4.0;
        let (x, y) = (200.0 + 25.0 * angle.sin(), 30.0 - 25.0 * angle.cos());
        let p = course.project(x, y);
        // The chord of the polyline lies inside the circle by at most
        // R (1 - cos(DS / 2R)) = 4.2e-5 m.
        assert!((p.e - 5.0).abs() < 5e-5, "{p:?}");
        // The foot on a chord lies off the radius through the point by at
        // most (R - r) DS / 2R = 8.3e-3 m.
        assert!((p.s - (200.0 + 30.0 * angle)).abs() < 8.4e-3, "{p:?}");
        assert!((p.theta - angle).abs() < 1e-3, "{p:?}");
    }

    #[test]
    fn past_the_end_of_the_lane_change_the_last_segment_extends_straight() {
        let course = Course::of(&Parameters::default()).unwrap();
        let end = *course.samples().last().unwrap();
        let p = course.project(250.0, 0.175 + 1.0);
        assert_eq!(p.s, end.s);
        assert!((p.e - 1.0).abs() < 1e-9, "{p:?}");
        assert!(p.theta.abs() < 1e-12);
        assert_eq!(course.curvature_at(end.s + 1.0), 0.0);
        assert_eq!(course.curvature_at(-1.0), 0.0);
        let p = course.project(-60.0, -0.5);
        assert_eq!(p.s, 0.0);
        assert!((p.e + 0.5).abs() < 1e-12);
    }

    /// A stream of pseudo-random numbers (splitmix64), the same on every run.
    struct Random(u64);

    impl Random {
        /// A number in `[0, 1)`.
        fn unit(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            (z ^ (z >> 31)) as f64 / 2.0_f64.powi(64)
        }

        /// A number in `[low, high)`.
        fn within(&mut self, low: f64, high: f64) -> f64 {
            low + (high - low) * self.unit()
        }
    }

    /// Points that test the search where it is hardest: near the course on
    /// either side, on the samples themselves (two segments at distance 0),
    /// on the bisector at each sample (two segments at equal distance),
    /// anywhere around the course and far from it, past its ends, and not
    /// finite.
    fn hard_points(course: &Course, random: &mut Random, count: usize) -> Vec<(f64, f64)> {
        let samples = course.samples();
        let (mut x_min, mut x_max, mut y_min, mut y_max) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for sample in samples {
            (x_min, x_max) = (x_min.min(sample.x), x_max.max(sample.x));
            (y_min, y_max) = (y_min.min(sample.y), y_max.max(sample.y));
        }
        let mut points = vec![
            (f64::NAN, 0.0),
            (0.0, f64::NAN),
            (f64::INFINITY, 0.0),
            (0.0, f64::NEG_INFINITY),
            (f64::INFINITY, f64::INFINITY),
            (1e300, -1e300),
            (x_min - 1e6, y_min - 1e6),
        ];
        while points.len() < count {
            let i = (random.unit() * samples.len() as f64) as usize;
            let sample = samples[i];
            let (normal_x, normal_y) = (-libm::sin(sample.theta), libm::cos(sample.theta));
            let point = match points.len() % 6 {
                // Near the course, up to 5 m either side.
                0 => {
                    let (along, off) = (random.within(0.0, DS), random.within(-5.0, 5.0));
                    let (x, y) = (
                        sample.x + along * libm::cos(sample.theta),
                        sample.y + along * libm::sin(sample.theta),
                    );
                    (x + off * normal_x, y + off * normal_y)
                }
                // On a sample.
                1 => (sample.x, sample.y),
                // On the bisector of the two segments at a sample.
                2 => {
                    let off = random.within(-50.0, 50.0);
                    (sample.x + off * normal_x, sample.y + off * normal_y)
                }
                // Anywhere around the course.
                3 => (
                    random.within(x_min - 50.0, x_max + 50.0),
                    random.within(y_min - 50.0, y_max + 50.0),
                ),
                // Far from it.
                4 => (random.within(-1e5, 1e5), random.within(-1e5, 1e5)),
                // Past the ends, and anywhere beside the first or last sample.
                _ => {
                    let end = if random.unit() < 0.5 {
                        samples[0]
                    } else {
                        *samples.last().unwrap()
                    };
                    (
                        end.x + random.within(-30.0, 30.0),
                        end.y + random.within(-30.0, 30.0),
                    )
                }
            };
            points.push(point);
        }
        points
    }

    /// Asserts that the chunked search and the exhaustive one project each
    /// point to the same bits.
    fn assert_same_projections(course: &Course, points: &[(f64, f64)]) {
        let bits = |p: Projection| (p.s.to_bits(), p.e.to_bits(), p.theta.to_bits());
        for &(x, y) in points {
            let (fast, reference) = (course.project(x, y), course.project_exhaustively(x, y));
            assert_eq!(
                bits(fast),
                bits(reference),
                "({x}, {y}): {fast:?} and, searched exhaustively, {reference:?}"
            );
        }
    }

    #[test]
    fn the_chunked_search_projects_as_the_exhaustive_one_on_the_lane_change() {
        let course = Course::of(&Parameters::default()).unwrap();
        let mut random = Random(1);
        assert_same_projections(&course, &hard_points(&course, &mut random, POINTS));
        // The ends of the straight start, and points equidistant from the
        // two transitions' middle lanes.
        let lane_change = lane_change();
        let y_3 = lane_change.y_3();
        let points: Vec<(f64, f64)> = (0..1000)
            .map(|k| {
                (
                    random.within(-60.0, 210.0),
                    if k % 2 == 0 { y_3 / 2.0 } else { y_3 },
                )
            })
            .collect();
        assert_same_projections(&course, &points);
    }

    #[test]
    fn the_chunked_search_projects_as_the_exhaustive_one_on_the_closed_track() {
        let parameters = Parameters {
            course: 2,
            ..Parameters::default()
        };
        let course = Course::of(&parameters).unwrap();
        let mut random = Random(2);
        assert_same_projections(&course, &hard_points(&course, &mut random, POINTS));
        // The centre of each arc is equidistant from all its segments; the
        // line half way between two parallel straights from both; a square
        // corner's bisector from two straights meeting there.
        let (pieces, _) = track().pieces();
        let mut points = Vec::new();
        for piece in pieces.iter().filter(|piece| piece.radius.is_some()) {
            let r = piece.radius.unwrap();
            let (sin, cos) = (libm::sin(piece.theta), libm::cos(piece.theta));
            let (centre_x, centre_y) = (piece.x - r * sin, piece.y + r * cos);
            points.push((centre_x, centre_y));
            for _ in 0..200 {
                let (reach, angle) = (random.within(0.0, 2.0 * r), random.within(0.0, 2.0 * PI));
                points.push((
                    centre_x + reach * libm::cos(angle),
                    centre_y + reach * libm::sin(angle),
                ));
            }
        }
        let (top, right) = (pieces[4].y, pieces[2].x);
        for _ in 0..2000 {
            points.push((random.within(-50.0, right + 50.0), top / 2.0));
            let along = random.within(-100.0, 100.0);
            points.push((along, along));
        }
        assert_same_projections(&course, &points);
    }

    #[test]
    fn the_chunked_search_projects_as_the_exhaustive_one_on_other_courses() {
        // A track of other radii, and a square of four straights whose
        // corners lie on one sample each: points on the diagonals are
        // equidistant from two sides.
        let course = Course::of(&Parameters {
            course: 2,
            R_1: 5.0,
            R_2: 80.0,
            ..Parameters::default()
        })
        .unwrap();
        let mut random = Random(3);
        assert_same_projections(&course, &hard_points(&course, &mut random, POINTS / 4));
        let side = 1000;
        let corners = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
        let samples: Vec<Sample> = (0..=4 * side)
            .map(|k| {
                let (edge, step) = ((k / side) % 4, f64::from((k % side) as u32) * DS);
                let ((x0, y0), (x1, y1)) = (corners[edge], corners[(edge + 1) % 4]);
                let length = side as f64 * DS;
                Sample {
                    s: f64::from(k as u32) * DS,
                    x: length * x0 + step * (x1 - x0),
                    y: length * y0 + step * (y1 - y0),
                    theta: PI / 2.0 * edge as f64,
                    kappa: 0.0,
                }
            })
            .collect();
        let square = Course::new(samples, true);
        let mut points = hard_points(&square, &mut random, POINTS / 4);
        for _ in 0..5000 {
            let along = random.within(-50.0, 150.0);
            points.push((along, along));
            points.push((along, 100.0 - along));
            points.push((along, 50.0));
            points.push((50.0, along));
        }
        assert_same_projections(&square, &points);
    }

    /// docs/driver.md, "Target speed": with a_y_max = 4.5 m/s2, in R_1 the
    /// speed sqrt(135) m/s, and before it braking at 4 m/s2 from 22.2222 m/s,
    /// which takes (22.2222^2 - 135) / 8 = 44.85 m.
    #[test]
    fn the_speed_profile_brakes_before_r_1() {
        let course = Course::of(&Parameters {
            course: 2,
            a_y_max: 4.5,
            ..Parameters::default()
        })
        .unwrap();
        let v_curve = 135.0_f64.sqrt();
        assert!((course.speed_at(200.0) - v_curve).abs() < 1e-9);
        assert!((course.speed_at(210.0) - v_curve).abs() < 1e-9);
        let braking = (22.2222_f64.powi(2) - 135.0) / 8.0;
        assert!((braking - 44.8533).abs() < 1e-4);
        for s in [160.0_f64, 180.0, 199.0] {
            let expected = (135.0 + 8.0 * (200.0 - s)).sqrt();
            assert!((course.speed_at(s) - expected).abs() < 1e-9, "s = {s}");
        }
        assert_eq!(course.speed_at(200.0 - braking - 0.2), 22.2222);
        assert_eq!(course.speed_at(100.0), 22.2222);
        // The last curve, R_4 = 40 m, ends the lap, and the first straight
        // follows without a brake.
        assert!((course.speed_at(781.0) - 180.0_f64.sqrt()).abs() < 1e-9);
        assert_eq!(course.speed_at(0.05), 22.2222);
        // Between two samples the target is interpolated.
        let (a, b) = (course.speed_at(180.0), course.speed_at(180.1));
        assert!((course.speed_at(180.05) - (a + b) / 2.0).abs() < 1e-12);
    }

    #[test]
    fn a_profile_around_the_closed_track_carries_braking_over_the_start() {
        // A curve that begins 1 m after the start: the braking before it
        // begins on the lap's end.
        let samples: Vec<Sample> = (0..=100)
            .map(|i| Sample {
                s: f64::from(i) * DS,
                x: f64::from(i) * DS,
                y: 0.0,
                theta: 0.0,
                kappa: if (10..20).contains(&i) { 1.0 } else { 0.0 },
            })
            .collect();
        let mut course = Course::new(samples, true);
        course.speed_profile(10.0, 1.0, 2.0);
        assert!((course.speed_at(1.0) - 1.0).abs() < 1e-12);
        let expected = (1.0 + 4.0 * 2.0_f64).sqrt();
        assert!((course.speed_at(9.0) - expected).abs() < 1e-9);
        assert!((course.speed_at(0.0) - (1.0 + 4.0 * 1.0_f64).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn the_curvature_wraps_on_the_closed_track() {
        let course = Course::of(&Parameters {
            course: 2,
            ..Parameters::default()
        })
        .unwrap();
        let lap = course.length();
        assert_eq!(course.curvature_at(210.0 + lap), 1.0 / 30.0);
        assert_eq!(course.curvature_at(210.0 - 2.0 * lap), 1.0 / 30.0);
    }
}
