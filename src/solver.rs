//! An adaptive, error-controlled Dormand–Prince 5(4) integrator.
//!
//! Fifth-order solution, fourth-order error estimate, first-same-as-last. The
//! error of a step is measured per component against
//! `absolute_i + relative * max(|y_i|, |y_new_i|)` in the root-mean-square
//! norm, the classical controller of Hairer, Nørsett and Wanner (Solving
//! Ordinary Differential Equations I, II.4). Each call integrates exactly to
//! its end time, or to the first event of the system (a sign change of its
//! event function, located to the resolution of `f64` by re-taking the step
//! with the length the Illinois variant of regula falsi finds), and the step
//! size it found is kept for the next call.
//!
//! The step-size control's powers are `libm::pow`, not the C library's
//! `pow` that `f64::powf` calls, so that the steps, like the model's values,
//! are the same bits on every platform (see [`crate::model`]).

use std::fmt;

use nalgebra::SVector;

/// A system of ordinary differential equations `y' = f(t, y)`.
pub trait OdeSystem<const N: usize> {
    /// What one evaluation of `f` gives: the derivative, and whatever else
    /// the system computes with it and its caller wants at the end point.
    type Evaluation: Evaluation<N>;

    /// Evaluates `f(t, y)`.
    fn evaluate(&self, t: f64, y: &SVector<f64, N>) -> Self::Evaluation;

    /// The event function: an integration ends where it falls from zero or
    /// above to below zero. Without events, it is always positive.
    fn event(&self, _y: &SVector<f64, N>) -> f64 {
        f64::INFINITY
    }
}

/// One evaluation of a right-hand side, as the integrator reads it.
pub trait Evaluation<const N: usize>: Copy {
    /// The derivative `f(t, y)`.
    fn derivative(&self) -> SVector<f64, N>;
}

/// A system that computes nothing but its derivative.
impl<const N: usize> Evaluation<N> for SVector<f64, N> {
    fn derivative(&self) -> SVector<f64, N> {
        *self
    }
}

/// The tolerances of the error control.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances<const N: usize> {
    /// Relative tolerance, the same for every component.
    pub relative: f64,
    /// Absolute tolerance per component.
    pub absolute: SVector<f64, N>,
}

/// Where one call of [`DormandPrince::integrate`] ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntegrationEnd<E, const N: usize> {
    /// The end time, or the time of the event.
    pub t: f64,
    /// The state at `t`.
    pub y: SVector<f64, N>,
    /// Whether the integration ended at an event, before the end time.
    pub event: bool,
    /// The system's evaluation at `(t, y)` when the integration reached the
    /// end time: the last stage of the last step, which the next call may
    /// take as its first (first same as last across calls, see
    /// [`DormandPrince::integrate_from`]).
    pub evaluation: Option<E>,
    /// What it took.
    pub statistics: Statistics,
}

/// What one call of [`DormandPrince::integrate`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Statistics {
    /// Steps whose error was within the tolerance.
    pub accepted: u64,
    /// Steps that were repeated with a smaller step size.
    pub rejected: u64,
    /// Evaluations of the right-hand side.
    pub evaluations: u64,
}

impl std::ops::AddAssign for Statistics {
    fn add_assign(&mut self, other: Self) {
        self.accepted += other.accepted;
        self.rejected += other.rejected;
        self.evaluations += other.evaluations;
    }
}

/// Why the integration stopped before the end time.
#[derive(Clone, Debug, PartialEq)]
pub enum SolverError {
    /// The step size fell below what `f64` can resolve at this time.
    StepSizeTooSmall { t: f64, h: f64 },
    /// More steps than [`DormandPrince::MAX_STEPS`] in one call.
    TooManySteps { t: f64 },
    /// The right-hand side was not finite at an accepted point.
    NotFinite { t: f64 },
    /// The system's mode changed more than `limit` times, the most its caller allows.
    Chattering { t: f64, limit: u32 },
}

impl fmt::Display for SolverError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::StepSizeTooSmall { t, h } => write!(
                f,
                "the step size fell to {h:e} s at t = {t} s, below what the tolerance can be met with; \
                 the model is too stiff or singular there (a looser tolerance or other inputs may help)"
            ),
            Self::TooManySteps { t } => write!(
                f,
                "more than {} integrator steps in one communication step, stopped at t = {t} s; \
                 use a shorter communication step",
                DormandPrince::<1>::MAX_STEPS
            ),
            Self::NotFinite { t } => {
                write!(f, "the right-hand side is not finite at t = {t} s")
            }
            Self::Chattering { t, limit } => write!(
                f,
                "the mode changed more than {limit} times in one communication step, until \
                 t = {t} s: the solution chatters between modes (here: rolling and stopped)"
            ),
        }
    }
}

/// The Dormand–Prince 5(4) method with its step-size memory.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DormandPrince<const N: usize> {
    /// The step size proposed for the next step; 0 before the first step.
    pub step_size: f64,
}

// The Butcher tableau of Dormand and Prince (1980).
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A2: [f64; 1] = [1.0 / 5.0];
const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
const A5: [f64; 4] = [
    19372.0 / 6561.0,
    -25360.0 / 2187.0,
    64448.0 / 6561.0,
    -212.0 / 729.0,
];
const A6: [f64; 5] = [
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
];
/// Fifth-order weights; also the last stage's coefficients (first same as last).
const B: [f64; 6] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
/// Fifth- minus fourth-order weights: the error estimate.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

const SAFETY: f64 = 0.9;
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 5.0;

/// The result of one trial step.
struct Trial<E, const N: usize> {
    y_new: SVector<f64, N>,
    /// The evaluation at `y_new`, the step's last stage.
    last: E,
    error: f64,
}

impl<const N: usize> DormandPrince<N> {
    /// The most steps one call may take before it gives up.
    pub const MAX_STEPS: u64 = 1_000_000;

    /// The most trial steps spent on locating one event.
    pub const MAX_EVENT_ITERATIONS: u32 = 60;

    /// Integrates `system` from `(t0, y0)` to exactly `t_end`, or to its first
    /// event after `t0`.
    pub fn integrate<S: OdeSystem<N>>(
        &mut self,
        system: &S,
        t0: f64,
        y0: SVector<f64, N>,
        t_end: f64,
        tolerances: &Tolerances<N>,
    ) -> Result<IntegrationEnd<S::Evaluation, N>, SolverError> {
        self.integrate_from(system, t0, y0, None, t_end, tolerances)
    }

    /// [`Self::integrate`] given the evaluation `first = f(t0, y0)` if the
    /// caller knows it: the [`IntegrationEnd::evaluation`] of the call that
    /// ended at `(t0, y0)` with the same system. The caller decides that the
    /// system is the same (inputs, parameters, mode); the result is then bit
    /// for bit that of [`Self::integrate`], one evaluation cheaper.
    pub fn integrate_from<S: OdeSystem<N>>(
        &mut self,
        system: &S,
        t0: f64,
        y0: SVector<f64, N>,
        first: Option<S::Evaluation>,
        t_end: f64,
        tolerances: &Tolerances<N>,
    ) -> Result<IntegrationEnd<S::Evaluation, N>, SolverError> {
        let mut stats = Statistics::default();
        let (mut t, mut y) = (t0, y0);
        if t_end <= t0 {
            return Ok(IntegrationEnd {
                t: t_end.max(t0),
                y,
                event: false,
                evaluation: first,
                statistics: stats,
            });
        }
        let mut g = system.event(&y);
        let mut first = match first {
            Some(first) => first,
            None => {
                stats.evaluations += 1;
                system.evaluate(t, &y)
            }
        };
        let mut k1 = first.derivative();
        if !is_finite(&k1) {
            return Err(SolverError::NotFinite { t });
        }
        let mut h = if self.step_size > 0.0 {
            self.step_size
        } else {
            let (h, evaluations) = initial_step(system, t, &y, &k1, tolerances);
            stats.evaluations += evaluations;
            h
        };
        let mut rejected_last = false;
        loop {
            let remaining = t_end - t;
            let proposed = h;
            let last = h >= remaining;
            if last {
                h = remaining;
            }
            let trial = step(system, t, &y, &k1, h, tolerances);
            stats.evaluations += 6;
            if trial.error <= 1.0 && is_finite(&trial.y_new) {
                let k_new = trial.last.derivative();
                if !is_finite(&k_new) {
                    return Err(SolverError::NotFinite { t: t + h });
                }
                stats.accepted += 1;
                let mut factor = step_factor(trial.error);
                if rejected_last {
                    factor = factor.min(1.0);
                }
                rejected_last = false;
                let g_new = system.event(&trial.y_new);
                if g >= 0.0 && g_new < 0.0 {
                    let event = locate_event(system, t, &y, &k1, (h, trial.y_new), (g, g_new));
                    stats.evaluations += 5 * u64::from(event.iterations);
                    self.step_size = proposed;
                    let at_end = last && event.h == h;
                    return Ok(IntegrationEnd {
                        t: if at_end { t_end } else { t + event.h },
                        y: event.y,
                        event: true,
                        evaluation: None,
                        statistics: stats,
                    });
                }
                g = g_new;
                y = trial.y_new;
                (first, k1) = (trial.last, k_new);
                if last {
                    // A step shortened to land on t_end says little about the
                    // step size the solution allows: keep the larger proposal.
                    self.step_size = (h * factor).max(proposed);
                    return Ok(IntegrationEnd {
                        t: t_end,
                        y,
                        event: false,
                        evaluation: Some(first),
                        statistics: stats,
                    });
                }
                t += h;
                h *= factor;
            } else {
                stats.rejected += 1;
                rejected_last = true;
                h *= if trial.error.is_finite() {
                    step_factor(trial.error).min(1.0)
                } else {
                    MIN_FACTOR
                };
            }
            if h <= 16.0 * f64::EPSILON * t.abs().max(1.0) {
                return Err(SolverError::StepSizeTooSmall { t, h });
            }
            if stats.accepted + stats.rejected >= Self::MAX_STEPS {
                return Err(SolverError::TooManySteps { t });
            }
        }
    }
}

/// An event located inside one step.
struct Event<const N: usize> {
    /// The length of the step from its start to the event.
    h: f64,
    /// The state there, where the event function is just below zero.
    y: SVector<f64, N>,
    /// The trial steps it took.
    iterations: u32,
}

/// Finds the length `h` of the step from `(t, y)` at which the event function
/// `g` of its end point falls below zero, given an accepted step `(h, y_new)`
/// with `g(y) >= 0 > g(y_new)`. Each guess is a full step of that length, as
/// accurate as the accepted one (only its end point is computed: five
/// evaluations). The Illinois variant of regula falsi keeps a
/// bracket `[a, b]` with `g >= 0` at `a` and `g < 0` at `b`, and halves the
/// value kept at an end that survives twice, so that it converges
/// superlinearly even when `g` is curved (where `g(a) = 0` it bisects); it
/// stops when the bracket is as narrow as `f64` resolves at `t`.
fn locate_event<S: OdeSystem<N>, const N: usize>(
    system: &S,
    t: f64,
    y: &SVector<f64, N>,
    k1: &SVector<f64, N>,
    (h, y_new): (f64, SVector<f64, N>),
    (g, g_new): (f64, f64),
) -> Event<N> {
    let resolution = 4.0 * f64::EPSILON * (t.abs() + h);
    let (mut a, mut g_a) = (0.0, g);
    let (mut b, mut g_b, mut y_b) = (h, g_new, y_new);
    let mut kept = 0i8; // +1: `a` survived the last iteration, -1: `b` did
    let mut iterations = 0;
    while b - a > resolution && iterations < DormandPrince::<N>::MAX_EVENT_ITERATIONS {
        iterations += 1;
        let secant = (a * g_b - b * g_a) / (g_b - g_a);
        let c = if secant > a && secant < b {
            secant
        } else {
            0.5 * (a + b)
        };
        let y_c = stages(system, t, y, k1, c).y_new;
        let g_c = system.event(&y_c);
        if g_c < 0.0 {
            (b, g_b, y_b) = (c, g_c, y_c);
            if kept == 1 {
                g_a *= 0.5;
            }
            kept = 1;
        } else {
            (a, g_a) = (c, g_c);
            if kept == -1 {
                g_b *= 0.5;
            }
            kept = -1;
        }
    }
    Event {
        h: b,
        y: y_b,
        iterations,
    }
}

/// The factor by which the next step may grow or must shrink, from the error
/// norm of this one.
fn step_factor(error: f64) -> f64 {
    if error == 0.0 {
        MAX_FACTOR
    } else {
        (SAFETY * libm::pow(error, -0.2)).clamp(MIN_FACTOR, MAX_FACTOR)
    }
}

fn is_finite<const N: usize>(y: &SVector<f64, N>) -> bool {
    y.iter().all(|v| v.is_finite())
}

/// One Dormand–Prince step of size `h` from `(t, y)` with `k1 = f(t, y)`.
fn step<S: OdeSystem<N>, const N: usize>(
    system: &S,
    t: f64,
    y: &SVector<f64, N>,
    k1: &SVector<f64, N>,
    h: f64,
    tolerances: &Tolerances<N>,
) -> Trial<S::Evaluation, N> {
    let Stages {
        y_new,
        k3,
        k4,
        k5,
        k6,
    } = stages(system, t, y, k1, h);
    let last = system.evaluate(t + C[6] * h, &y_new);
    let k7 = last.derivative();
    let local_error = (k1 * E[0] + k3 * E[2] + k4 * E[3] + k5 * E[4] + k6 * E[5] + k7 * E[6]) * h;
    let error = scaled_norm(&local_error, y, &y_new, tolerances);
    Trial { y_new, last, error }
}

/// The fifth-order end point of a step and the stages its error estimate
/// needs besides the last (`k2` has weight 0 in both).
struct Stages<const N: usize> {
    y_new: SVector<f64, N>,
    k3: SVector<f64, N>,
    k4: SVector<f64, N>,
    k5: SVector<f64, N>,
    k6: SVector<f64, N>,
}

/// Stages 2 to 6 of a step of size `h` from `(t, y)` and its end point: five
/// evaluations.
fn stages<S: OdeSystem<N>, const N: usize>(
    system: &S,
    t: f64,
    y: &SVector<f64, N>,
    k1: &SVector<f64, N>,
    h: f64,
) -> Stages<N> {
    let k = |t_i: f64, y_i: SVector<f64, N>| system.evaluate(t_i, &y_i).derivative();
    let k2 = k(t + C[1] * h, y + k1 * (h * A2[0]));
    let k3 = k(t + C[2] * h, y + (k1 * A3[0] + k2 * A3[1]) * h);
    let k4 = k(t + C[3] * h, y + (k1 * A4[0] + k2 * A4[1] + k3 * A4[2]) * h);
    let k5 = k(
        t + C[4] * h,
        y + (k1 * A5[0] + k2 * A5[1] + k3 * A5[2] + k4 * A5[3]) * h,
    );
    let k6 = k(
        t + C[5] * h,
        y + (k1 * A6[0] + k2 * A6[1] + k3 * A6[2] + k4 * A6[3] + k5 * A6[4]) * h,
    );
    let y_new = y + (k1 * B[0] + k3 * B[2] + k4 * B[3] + k5 * B[4] + k6 * B[5]) * h;
    Stages {
        y_new,
        k3,
        k4,
        k5,
        k6,
    }
}

/// The root-mean-square of `e_i / (absolute_i + relative * max(|y_i|, |z_i|))`.
fn scaled_norm<const N: usize>(
    e: &SVector<f64, N>,
    y: &SVector<f64, N>,
    z: &SVector<f64, N>,
    tolerances: &Tolerances<N>,
) -> f64 {
    let sum: f64 = (0..N)
        .map(|i| {
            let scale = tolerances.absolute[i] + tolerances.relative * y[i].abs().max(z[i].abs());
            // powi is no C library call: LLVM multiplies out a small
            // constant power, or calls compiler-builtins' __powidf2 (debug
            // builds), which squares the same way on every platform.
            (e[i] / scale).powi(2)
        })
        .sum();
    (sum / N as f64).sqrt()
}

/// A first step size from the size of the solution and its derivatives
/// (Hairer, Nørsett and Wanner, II.4, "Starting step size"); also returns the
/// number of evaluations it spent.
fn initial_step<S: OdeSystem<N>, const N: usize>(
    system: &S,
    t: f64,
    y: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    tolerances: &Tolerances<N>,
) -> (f64, u64) {
    let zero = SVector::<f64, N>::zeros();
    let d0 = scaled_norm(y, &zero, y, tolerances);
    let d1 = scaled_norm(f0, &zero, y, tolerances);
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    let f1 = system.evaluate(t + h0, &(y + f0 * h0)).derivative();
    let d2 = scaled_norm(&(f1 - f0), &zero, y, tolerances) / h0;
    if !d2.is_finite() {
        return (h0, 1);
    }
    let largest = d1.max(d2);
    let h1 = if largest <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        libm::pow(0.01 / largest, 0.2)
    };
    ((100.0 * h0).min(h1), 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// The harmonic oscillator `y'' = -y`, with exact solution `(cos t, -sin t)`.
    struct Oscillator;

    impl OdeSystem<2> for Oscillator {
        type Evaluation = Vector2<f64>;
        fn evaluate(&self, _t: f64, y: &Vector2<f64>) -> Vector2<f64> {
            Vector2::new(y[1], -y[0])
        }
    }

    fn tolerances(relative: f64) -> Tolerances<2> {
        Tolerances {
            relative,
            absolute: Vector2::repeat(relative),
        }
    }

    #[test]
    fn oscillator_error_shrinks_with_the_tolerance() {
        let exact = Vector2::new(libm::cos(10.0), -libm::sin(10.0));
        let mut previous = f64::INFINITY;
        for relative in [1e-4, 1e-7, 1e-10] {
            let mut solver = DormandPrince::default();
            let y = solver
                .integrate(
                    &Oscillator,
                    0.0,
                    Vector2::new(1.0, 0.0),
                    10.0,
                    &tolerances(relative),
                )
                .unwrap()
                .y;
            let error = (y - exact).norm();
            assert!(
                error < 100.0 * relative,
                "error {error:e} at tolerance {relative:e}"
            );
            assert!(error < previous);
            previous = error;
        }
    }

    #[test]
    fn lands_exactly_on_every_end_time_and_matches_one_long_call() {
        let tol = tolerances(1e-10);
        let mut chopped = DormandPrince::default();
        let mut y = Vector2::new(1.0, 0.0);
        for i in 0..1000 {
            let (t0, t1) = (i as f64 * 0.01, (i + 1) as f64 * 0.01);
            y = chopped.integrate(&Oscillator, t0, y, t1, &tol).unwrap().y;
        }
        let whole = DormandPrince::default()
            .integrate(&Oscillator, 0.0, Vector2::new(1.0, 0.0), 10.0, &tol)
            .unwrap()
            .y;
        assert!((y - whole).norm() < 1e-8, "{y} vs {whole}");
    }

    #[test]
    fn exponential_growth_matches_exp_within_tolerance() {
        struct Growth;
        impl OdeSystem<1> for Growth {
            type Evaluation = SVector<f64, 1>;
            fn evaluate(&self, _t: f64, y: &SVector<f64, 1>) -> SVector<f64, 1> {
                *y
            }
        }
        let tol = Tolerances {
            relative: 1e-9,
            absolute: SVector::<f64, 1>::repeat(1e-9),
        };
        let arrival = DormandPrince::default()
            .integrate(&Growth, 0.0, SVector::<f64, 1>::repeat(1.0), 2.0, &tol)
            .unwrap();
        assert!((arrival.y[0] - libm::exp(2.0)).abs() / libm::exp(2.0) < 1e-8);
        assert!(arrival.statistics.accepted > 0);
    }

    /// A ball dropped from height 10 m: `(height, velocity)`, falling at 9.81 m/s2
    /// until it hits the ground.
    struct FallingBall;

    impl OdeSystem<2> for FallingBall {
        type Evaluation = Vector2<f64>;
        fn evaluate(&self, _t: f64, y: &Vector2<f64>) -> Vector2<f64> {
            Vector2::new(y[1], -9.81)
        }
        fn event(&self, y: &Vector2<f64>) -> f64 {
            y[0]
        }
    }

    #[test]
    fn an_event_ends_the_integration_where_it_happens() {
        let impact = (2.0 * 10.0 / 9.81f64).sqrt(); // 1.4278 s
        let arrival = DormandPrince::default()
            .integrate(
                &FallingBall,
                0.0,
                Vector2::new(10.0, 0.0),
                5.0,
                &tolerances(1e-8),
            )
            .unwrap();
        assert!(arrival.event);
        assert!(
            (arrival.t - impact).abs() < 1e-13,
            "{} vs {impact}",
            arrival.t
        );
        assert!(
            arrival.y[0] < 0.0 && arrival.y[0] > -1e-12,
            "{}",
            arrival.y[0]
        );
        assert!((arrival.y[1] + 9.81 * impact).abs() < 1e-12);
    }

    #[test]
    fn an_event_on_a_curved_path_is_located_to_rounding() {
        // The oscillator's first component cos(t) falls through 0 at pi/2.
        struct Crossing;
        impl OdeSystem<2> for Crossing {
            type Evaluation = Vector2<f64>;
            fn evaluate(&self, t: f64, y: &Vector2<f64>) -> Vector2<f64> {
                Oscillator.evaluate(t, y)
            }
            fn event(&self, y: &Vector2<f64>) -> f64 {
                y[0]
            }
        }
        let arrival = DormandPrince::default()
            .integrate(
                &Crossing,
                0.0,
                Vector2::new(1.0, 0.0),
                3.0,
                &tolerances(1e-12),
            )
            .unwrap();
        assert!(arrival.event);
        assert!(
            (arrival.t - std::f64::consts::FRAC_PI_2).abs() < 1e-11,
            "{}",
            arrival.t
        );
    }

    #[test]
    fn an_event_function_that_starts_at_zero_ends_the_integration_where_it_falls_below() {
        // Thrown up from the ground at 5 m/s: in the air for 2*5/9.81 s.
        let landing = 2.0 * 5.0 / 9.81;
        let arrival = DormandPrince::default()
            .integrate(
                &FallingBall,
                0.0,
                Vector2::new(0.0, 5.0),
                3.0,
                &tolerances(1e-8),
            )
            .unwrap();
        assert!(arrival.event);
        assert!(
            (arrival.t - landing).abs() < 1e-12,
            "{} vs {landing}",
            arrival.t
        );
    }

    #[test]
    fn a_singular_right_hand_side_is_an_error_not_a_nan() {
        struct Singular;
        impl OdeSystem<1> for Singular {
            type Evaluation = SVector<f64, 1>;
            fn evaluate(&self, _t: f64, y: &SVector<f64, 1>) -> SVector<f64, 1> {
                // y' = -1/y reaches y = 0 at t = 0.5 and is singular there.
                SVector::<f64, 1>::repeat(-1.0 / y[0])
            }
        }
        let tol = Tolerances {
            relative: 1e-8,
            absolute: SVector::<f64, 1>::repeat(1e-8),
        };
        let result = DormandPrince::default().integrate(
            &Singular,
            0.0,
            SVector::<f64, 1>::repeat(1.0),
            1.0,
            &tol,
        );
        assert!(result.is_err(), "{result:?}");
    }
}
