//! Adaptive, error-controlled embedded explicit Runge–Kutta pairs:
//! Dormand–Prince 5(4), Bogacki–Shampine 3(2) and Tsitouras 5(4), each
//! first-same-as-last (FSAL: the last stage is the derivative at the end
//! point, which the next step takes as its first). [`Method::for_tolerance`]
//! picks the pair by the relative tolerance, from the work-precision
//! measurements of `BENCHMARKS.md`.
//!
//! The error of a step is measured per component against
//! `absolute_i + relative * max(|y_i|, |y_new_i|)` in the root-mean-square
//! norm, the classical controller of Hairer, Nørsett and Wanner (Solving
//! Ordinary Differential Equations I, II.4) with the exponent `-1/(q+1)`,
//! `q` the order of the embedded (lower-order) solution. Each call
//! integrates exactly to its end time, or to the first event of the system
//! (a sign change of its event function, located to the resolution of `f64`
//! by re-taking the step with the length the Illinois variant of regula
//! falsi finds), and the step size it found is kept for the next call.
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

/// Where one call of [`Integrator::integrate`] ended.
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
    /// [`Integrator::integrate_from`]).
    pub evaluation: Option<E>,
    /// What it took.
    pub statistics: Statistics,
}

/// What one call of [`Integrator::integrate`] did.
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
    /// More steps than [`MAX_STEPS`] in one call.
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
                MAX_STEPS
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

/// The most steps one call may take before it gives up.
pub const MAX_STEPS: u64 = 1_000_000;

/// The most trial steps spent on locating one event.
pub const MAX_EVENT_ITERATIONS: u32 = 60;

/// The embedded pairs the integrator has.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// Bogacki and Shampine (1989), 3(2), 4 stages: 3 evaluations per step.
    BogackiShampine32,
    /// Dormand and Prince (1980), 5(4), 7 stages: 6 evaluations per step.
    DormandPrince54,
    /// Tsitouras (2011), 5(4), 7 stages: 6 evaluations per step.
    Tsitouras54,
}

impl Method {
    /// Every method, for the benchmarks and tests that compare them.
    pub const ALL: [Method; 3] = [
        Method::BogackiShampine32,
        Method::DormandPrince54,
        Method::Tsitouras54,
    ];

    /// The pair for a relative tolerance: Bogacki–Shampine 3(2) from
    /// [`Self::LOW_ORDER_DOWN_TO`] up, Tsitouras 5(4) below. On the
    /// measurements of `BENCHMARKS.md` (section "Work and precision", the
    /// sine steer at 1 ms and 10 ms communication steps): at loose
    /// tolerances the third-order pair takes one step of three evaluations
    /// per 1 ms communication step where a fifth-order pair spends six;
    /// tighter, it needs more steps than Tsitouras 5(4), which at the same
    /// evaluations as Dormand–Prince 5(4) errs a fifth as much. The default
    /// experiment's 1e-6 takes Tsitouras 5(4): there the third-order pair
    /// would err 10^3 to 10^5 times as much, and the accuracy users of the
    /// default have had (the fifth order's, far below the tolerance) stays.
    ///
    /// A build for the benchmarks' comparison of the pairs pins one with
    /// [`Self::PINNED`]; the FMUs `cargo xtask fmu` packages pin none.
    pub fn for_tolerance(relative: f64) -> Method {
        if let Some(pinned) = Self::PINNED {
            pinned
        } else if relative >= Self::LOW_ORDER_DOWN_TO {
            Method::BogackiShampine32
        } else {
            Method::Tsitouras54
        }
    }

    /// The tightest relative tolerance at which [`Self::for_tolerance`]
    /// takes the third-order pair.
    pub const LOW_ORDER_DOWN_TO: f64 = 1e-5;

    /// The pair a build takes at every tolerance, named at compile time by
    /// the environment variable `SINGLETRACK_PAIR` (`BS3`, `DP5` or `Tsit5`;
    /// any other value fails the build); `None` when it is unset.
    pub const PINNED: Option<Method> = match option_env!("SINGLETRACK_PAIR") {
        None => None,
        Some(name) if same_str(name, "BS3") => Some(Method::BogackiShampine32),
        Some(name) if same_str(name, "DP5") => Some(Method::DormandPrince54),
        Some(name) if same_str(name, "Tsit5") => Some(Method::Tsitouras54),
        Some(_) => panic!("SINGLETRACK_PAIR must name a pair, BS3, DP5 or Tsit5, or be unset"),
    };

    /// The name the documentation and the benchmarks give the pair.
    pub fn name(self) -> &'static str {
        match self {
            Method::BogackiShampine32 => "Bogacki–Shampine 3(2)",
            Method::DormandPrince54 => "Dormand–Prince 5(4)",
            Method::Tsitouras54 => "Tsitouras 5(4)",
        }
    }
}

/// Whether two strings are equal, in a constant (`str`'s `==` is not `const`).
const fn same_str(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// An embedded explicit Runge–Kutta pair with `S` stages whose last stage is
/// evaluated at the end point of the step (first same as last): `A[S-1]` is
/// the propagated solution's weights `b`, `C[S-1] = 1`, and `b_{S-1} = 0`.
/// The constants are the published tableau; the integrator is generic over
/// them, so that each pair compiles to its own straight-line stages.
pub trait EmbeddedPair<const S: usize> {
    /// The nodes `c_i`.
    const C: [f64; S];
    /// The coefficients `a_ij` (`j < i`); the last row is `b`.
    const A: [[f64; S]; S];
    /// The propagated minus the embedded weights, `b_j - b̂_j`: the error estimate.
    const E: [f64; S];
    /// The order of the propagated solution.
    const ORDER: u32;
    /// The order of the embedded solution, which the error estimate measures.
    const EMBEDDED_ORDER: u32;
    /// The power of the error norm in the step-size factor: `-1/(q+1)` with
    /// `q` the lower of the two orders.
    const CONTROL_EXPONENT: f64 = -1.0 / (Self::EMBEDDED_ORDER as f64 + 1.0);
    /// The power in Hairer's starting step size: `1/p` with `p` the order of
    /// the propagated solution.
    const STARTING_EXPONENT: f64 = 1.0 / Self::ORDER as f64;
}

/// Dormand and Prince, "A family of embedded Runge-Kutta formulae", J. Comp.
/// Appl. Math. 6 (1980) 19-26: the propagated solution of order 5, the
/// embedded one of order 4.
#[derive(Clone, Copy, Debug)]
pub struct DormandPrince54;

impl EmbeddedPair<7> for DormandPrince54 {
    const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
    const A: [[f64; 7]; 7] = [
        [0.0; 7],
        [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0, 0.0],
        [
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
            0.0,
            0.0,
        ],
        [
            35.0 / 384.0,
            0.0,
            500.0 / 1113.0,
            125.0 / 192.0,
            -2187.0 / 6784.0,
            11.0 / 84.0,
            0.0,
        ],
    ];
    const E: [f64; 7] = [
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ];
    const ORDER: u32 = 5;
    const EMBEDDED_ORDER: u32 = 4;
}

/// Bogacki and Shampine, "A 3(2) pair of Runge-Kutta formulas", Appl. Math.
/// Lett. 2 (1989) 321-325: the propagated solution of order 3, the embedded
/// one of order 2 (weights 7/24, 1/4, 1/3, 1/8).
#[derive(Clone, Copy, Debug)]
pub struct BogackiShampine32;

impl EmbeddedPair<4> for BogackiShampine32 {
    const C: [f64; 4] = [0.0, 1.0 / 2.0, 3.0 / 4.0, 1.0];
    const A: [[f64; 4]; 4] = [
        [0.0; 4],
        [1.0 / 2.0, 0.0, 0.0, 0.0],
        [0.0, 3.0 / 4.0, 0.0, 0.0],
        [2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0, 0.0],
    ];
    const E: [f64; 4] = [
        2.0 / 9.0 - 7.0 / 24.0,
        1.0 / 3.0 - 1.0 / 4.0,
        4.0 / 9.0 - 1.0 / 3.0,
        -1.0 / 8.0,
    ];
    const ORDER: u32 = 3;
    const EMBEDDED_ORDER: u32 = 2;
}

/// Tsitouras, "Runge-Kutta pairs of order 5(4) satisfying only the first
/// column simplifying assumption", Comput. Math. Appl. 62 (2011) 770-775:
/// the propagated solution of order 5, the embedded one of order 4; the
/// coefficients to the 16 digits the paper gives (`a_i1 = c_i - sum of the
/// rest of the row`).
#[derive(Clone, Copy, Debug)]
pub struct Tsitouras54;

impl EmbeddedPair<7> for Tsitouras54 {
    const C: [f64; 7] = [0.0, 0.161, 0.327, 0.9, 0.9800255409045097, 1.0, 1.0];
    const A: [[f64; 7]; 7] = [
        [0.0; 7],
        [0.161, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [
            -0.008480655492356989,
            0.335480655492357,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            2.897153057105493,
            -6.359448489975075,
            4.3622954328695815,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        [
            5.325864828439257,
            -11.748883564062828,
            7.4955393428898365,
            -0.09249506636175525,
            0.0,
            0.0,
            0.0,
        ],
        [
            5.86145544294642,
            -12.92096931784711,
            8.159367898576159,
            -0.071584973281401,
            -0.028269050394068383,
            0.0,
            0.0,
        ],
        [
            0.09646076681806523,
            0.01,
            0.4798896504144996,
            1.379008574103742,
            -3.290069515436081,
            2.324710524099774,
            0.0,
        ],
    ];
    const E: [f64; 7] = [
        -0.0017800110522257772,
        -0.0008164344596567469,
        0.007880878010261995,
        -0.1447110071732629,
        0.5823571654525552,
        -0.45808210592918697,
        1.0 / 66.0,
    ];
    const ORDER: u32 = 5;
    const EMBEDDED_ORDER: u32 = 4;
}

/// The integrator with its step-size memory; the pair is chosen by the
/// relative tolerance ([`Method::for_tolerance`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Integrator<const N: usize> {
    /// The step size proposed for the next step; 0 before the first step.
    pub step_size: f64,
}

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

impl<const N: usize> Integrator<N> {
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
        let method = Method::for_tolerance(tolerances.relative);
        self.integrate_with(method, system, t0, y0, first, t_end, tolerances)
    }

    /// [`Self::integrate_from`] with the pair `method` instead of the one
    /// the tolerance chooses.
    #[allow(clippy::too_many_arguments)]
    pub fn integrate_with<S: OdeSystem<N>>(
        &mut self,
        method: Method,
        system: &S,
        t0: f64,
        y0: SVector<f64, N>,
        first: Option<S::Evaluation>,
        t_end: f64,
        tolerances: &Tolerances<N>,
    ) -> Result<IntegrationEnd<S::Evaluation, N>, SolverError> {
        let h = &mut self.step_size;
        let span = (t0, y0, first, t_end);
        match method {
            Method::BogackiShampine32 => {
                integrate_pair::<BogackiShampine32, S, 4, N>(h, system, span, tolerances)
            }
            Method::DormandPrince54 => {
                integrate_pair::<DormandPrince54, S, 7, N>(h, system, span, tolerances)
            }
            Method::Tsitouras54 => {
                integrate_pair::<Tsitouras54, S, 7, N>(h, system, span, tolerances)
            }
        }
    }
}

/// What [`integrate_pair`] integrates: from `(t0, y0)`, with `f(t0, y0)` if
/// known, to `t_end`.
type Span<E, const N: usize> = (f64, SVector<f64, N>, Option<E>, f64);

/// [`Integrator::integrate_from`] with the pair `P`; `step_size` is the
/// integrator's memory.
fn integrate_pair<P: EmbeddedPair<K>, S: OdeSystem<N>, const K: usize, const N: usize>(
    step_size: &mut f64,
    system: &S,
    (t0, y0, first, t_end): Span<S::Evaluation, N>,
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
    let mut h = if *step_size > 0.0 {
        *step_size
    } else {
        let (h, evaluations) = initial_step::<P, S, K, N>(system, t, &y, &k1, tolerances);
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
        let trial = step::<P, S, K, N>(system, t, &y, &k1, h, tolerances);
        stats.evaluations += K as u64 - 1;
        if trial.error <= 1.0 && is_finite(&trial.y_new) {
            let k_new = trial.last.derivative();
            if !is_finite(&k_new) {
                return Err(SolverError::NotFinite { t: t + h });
            }
            stats.accepted += 1;
            let mut factor = step_factor::<P, K>(trial.error);
            if rejected_last {
                factor = factor.min(1.0);
            }
            rejected_last = false;
            let g_new = system.event(&trial.y_new);
            if g >= 0.0 && g_new < 0.0 {
                let event =
                    locate_event::<P, S, K, N>(system, t, &y, &k1, (h, trial.y_new), (g, g_new));
                stats.evaluations += (K as u64 - 2) * u64::from(event.iterations);
                *step_size = proposed;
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
                *step_size = (h * factor).max(proposed);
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
                step_factor::<P, K>(trial.error).min(1.0)
            } else {
                MIN_FACTOR
            };
        }
        if h <= 16.0 * f64::EPSILON * t.abs().max(1.0) {
            return Err(SolverError::StepSizeTooSmall { t, h });
        }
        if stats.accepted + stats.rejected >= MAX_STEPS {
            return Err(SolverError::TooManySteps { t });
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
/// accurate as the accepted one (only its end point is computed: all stages
/// but the first and the last). The Illinois variant of regula falsi keeps a
/// bracket `[a, b]` with `g >= 0` at `a` and `g < 0` at `b`, and halves the
/// value kept at an end that survives twice, so that it converges
/// superlinearly even when `g` is curved (where `g(a) = 0` it bisects); it
/// stops when the bracket is as narrow as `f64` resolves at `t`.
fn locate_event<P: EmbeddedPair<K>, S: OdeSystem<N>, const K: usize, const N: usize>(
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
    while b - a > resolution && iterations < MAX_EVENT_ITERATIONS {
        iterations += 1;
        let secant = (a * g_b - b * g_a) / (g_b - g_a);
        let c = if secant > a && secant < b {
            secant
        } else {
            0.5 * (a + b)
        };
        let y_c = stages::<P, S, K, N>(system, t, y, k1, c).1;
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
fn step_factor<P: EmbeddedPair<K>, const K: usize>(error: f64) -> f64 {
    if error == 0.0 {
        MAX_FACTOR
    } else {
        (SAFETY * libm::pow(error, P::CONTROL_EXPONENT)).clamp(MIN_FACTOR, MAX_FACTOR)
    }
}

fn is_finite<const N: usize>(y: &SVector<f64, N>) -> bool {
    y.iter().all(|v| v.is_finite())
}

/// One step of the pair `P` of size `h` from `(t, y)` with `k1 = f(t, y)`.
#[inline(always)]
fn step<P: EmbeddedPair<K>, S: OdeSystem<N>, const K: usize, const N: usize>(
    system: &S,
    t: f64,
    y: &SVector<f64, N>,
    k1: &SVector<f64, N>,
    h: f64,
    tolerances: &Tolerances<N>,
) -> Trial<S::Evaluation, N> {
    let (mut k, y_new) = stages::<P, S, K, N>(system, t, y, k1, h);
    let last = system.evaluate(t + P::C[K - 1] * h, &y_new);
    k[K - 1] = last.derivative();
    let local_error = increment(&k, &P::E, K, h);
    let error = scaled_norm(&local_error, y, &y_new, tolerances);
    Trial { y_new, last, error }
}

/// The stages of a step of size `h` from `(t, y)` but the last, and its end
/// point: `K - 2` evaluations. The last element of the stages is left as
/// `k1` for the caller to fill in.
#[inline(always)]
fn stages<P: EmbeddedPair<K>, S: OdeSystem<N>, const K: usize, const N: usize>(
    system: &S,
    t: f64,
    y: &SVector<f64, N>,
    k1: &SVector<f64, N>,
    h: f64,
) -> ([SVector<f64, N>; K], SVector<f64, N>) {
    const { assert!(K >= 3 && K <= 7, "the stages are written out for 3 to 7") };
    let mut k = [*k1; K];
    // Written out rather than looped, so that each stage's coefficients are
    // constants of straight-line code whatever the size of the evaluation.
    macro_rules! stage {
        ($i:literal) => {
            if $i < K - 1 {
                let y_i = y + increment(&k, &P::A[$i], $i, h);
                k[$i] = system.evaluate(t + P::C[$i] * h, &y_i).derivative();
            }
        };
    }
    stage!(1);
    stage!(2);
    stage!(3);
    stage!(4);
    stage!(5);
    let y_new = y + increment(&k, &P::A[K - 1], K - 1, h);
    (k, y_new)
}

/// `h` times the sum of `weights_j * k_j` over the first `count` stages,
/// skipping zero weights: with one term `k_j * (h * w_j)`, with more
/// `(sum of k_j * w_j) * h`, the terms added from the first on.
#[inline(always)]
fn increment<const K: usize, const N: usize>(
    k: &[SVector<f64, N>; K],
    weights: &[f64; K],
    count: usize,
    h: f64,
) -> SVector<f64, N> {
    let terms = weights[..count].iter().filter(|w| **w != 0.0).count();
    let mut sum: Option<SVector<f64, N>> = None;
    for j in 0..count {
        let w = weights[j];
        if w == 0.0 {
            continue;
        }
        if terms == 1 {
            return k[j] * (h * w);
        }
        sum = Some(match sum {
            None => k[j] * w,
            Some(sum) => sum + k[j] * w,
        });
    }
    sum.map_or_else(SVector::zeros, |sum| sum * h)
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
/// (Hairer, Nørsett and Wanner, II.4, "Starting step size"), for a method of
/// the order of `P`; also returns the number of evaluations it spent.
fn initial_step<P: EmbeddedPair<K>, S: OdeSystem<N>, const K: usize, const N: usize>(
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
        libm::pow(0.01 / largest, P::STARTING_EXPONENT)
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
            let mut solver = Integrator::default();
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
        let mut chopped = Integrator::default();
        let mut y = Vector2::new(1.0, 0.0);
        for i in 0..1000 {
            let (t0, t1) = (i as f64 * 0.01, (i + 1) as f64 * 0.01);
            y = chopped.integrate(&Oscillator, t0, y, t1, &tol).unwrap().y;
        }
        let whole = Integrator::default()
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
        let arrival = Integrator::default()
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
        let arrival = Integrator::default()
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
        let arrival = Integrator::default()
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
        let arrival = Integrator::default()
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

    /// The tableau of a pair as plain vectors, for the order conditions.
    struct Plain {
        c: Vec<f64>,
        a: Vec<Vec<f64>>,
        b: Vec<f64>,
        embedded: Vec<f64>,
        order: u32,
        embedded_order: u32,
    }

    fn plain<P: EmbeddedPair<K>, const K: usize>() -> Plain {
        let b = P::A[K - 1].to_vec();
        Plain {
            c: P::C.to_vec(),
            a: P::A.iter().map(|row| row.to_vec()).collect(),
            embedded: b.iter().zip(P::E).map(|(b, e)| b - e).collect(),
            b,
            order: P::ORDER,
            embedded_order: P::EMBEDDED_ORDER,
        }
    }

    fn pairs() -> [(Method, Plain); 3] {
        [
            (Method::BogackiShampine32, plain::<BogackiShampine32, 4>()),
            (Method::DormandPrince54, plain::<DormandPrince54, 7>()),
            (Method::Tsitouras54, plain::<Tsitouras54, 7>()),
        ]
    }

    /// The order conditions of the rooted trees up to order 5 (Butcher;
    /// Hairer, Nørsett and Wanner I, Table II.2.2), as (order, weights `w`
    /// with `sum w_i * Phi_i = 1 / gamma`, 1 / gamma) for weights `b`.
    fn order_conditions(t: &Plain, b: &[f64]) -> Vec<(u32, f64, f64)> {
        let s = t.c.len();
        let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(x, y)| x * y).sum::<f64>();
        let times = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(x, y)| x * y).collect::<Vec<_>>();
        let apply = |x: &[f64]| (0..s).map(|i| dot(&t.a[i], x)).collect::<Vec<_>>();
        let c = &t.c;
        let one = vec![1.0; s];
        let c2 = times(c, c);
        let c3 = times(&c2, c);
        let ac = apply(c);
        let ac2 = apply(&c2);
        let aac = apply(&ac);
        vec![
            (1, dot(b, &one), 1.0),
            (2, dot(b, c), 1.0 / 2.0),
            (3, dot(b, &c2), 1.0 / 3.0),
            (3, dot(b, &ac), 1.0 / 6.0),
            (4, dot(b, &c3), 1.0 / 4.0),
            (4, dot(b, &times(c, &ac)), 1.0 / 8.0),
            (4, dot(b, &ac2), 1.0 / 12.0),
            (4, dot(b, &aac), 1.0 / 24.0),
            (5, dot(b, &times(&c3, c)), 1.0 / 5.0),
            (5, dot(b, &times(&c2, &ac)), 1.0 / 10.0),
            (5, dot(b, &times(c, &ac2)), 1.0 / 15.0),
            (5, dot(b, &times(c, &aac)), 1.0 / 30.0),
            (5, dot(b, &times(&ac, &ac)), 1.0 / 20.0),
            (5, dot(b, &apply(&c3)), 1.0 / 20.0),
            (5, dot(b, &apply(&times(c, &ac))), 1.0 / 40.0),
            (5, dot(b, &apply(&ac2)), 1.0 / 60.0),
            (5, dot(b, &apply(&aac)), 1.0 / 120.0),
        ]
    }

    #[test]
    fn every_tableau_is_explicit_consistent_and_first_same_as_last() {
        for (method, t) in pairs() {
            let s = t.c.len();
            for i in 0..s {
                assert!(
                    t.a[i][i..].iter().all(|a| *a == 0.0),
                    "{method:?}: row {i} is not explicit"
                );
                let sum: f64 = t.a[i].iter().sum();
                assert!(
                    (sum - t.c[i]).abs() < 1e-14,
                    "{method:?}: row {i} sums to {sum}, c = {}",
                    t.c[i]
                );
            }
            assert_eq!(
                t.c[s - 1],
                1.0,
                "{method:?}: the last stage is not at the end point"
            );
            assert_eq!(t.b[s - 1], 0.0, "{method:?}: the last stage has a weight");
            assert!(
                t.embedded[s - 1] != 0.0,
                "{method:?}: the estimate does not use the last stage"
            );
        }
    }

    #[test]
    fn each_solution_meets_the_order_conditions_of_its_order_and_no_higher() {
        for (method, t) in pairs() {
            for (weights, order, what) in [
                (&t.b, t.order, "propagated"),
                (&t.embedded, t.embedded_order, "embedded"),
            ] {
                let conditions = order_conditions(&t, weights);
                for &(tree_order, value, expected) in &conditions {
                    if tree_order <= order {
                        assert!(
                            (value - expected).abs() < 1e-14,
                            "{method:?}, {what}: a tree of order {tree_order} gives {value}, not {expected}"
                        );
                    }
                }
                if order < 5 {
                    let worst = conditions
                        .iter()
                        .filter(|c| c.0 == order + 1)
                        .map(|c| (c.1 - c.2).abs())
                        .fold(0.0, f64::max);
                    assert!(
                        worst > 1e-6,
                        "{method:?}, {what}: of order {} too",
                        order + 1
                    );
                }
            }
        }
    }

    /// `y' = -2 t y^2`, `y(0) = 1`: `y = 1 / (1 + t^2)`, nonlinear and not
    /// autonomous, so every order condition and the nodes count.
    struct Rational;

    impl OdeSystem<1> for Rational {
        type Evaluation = SVector<f64, 1>;
        fn evaluate(&self, t: f64, y: &SVector<f64, 1>) -> SVector<f64, 1> {
            SVector::<f64, 1>::repeat(-2.0 * t * y[0] * y[0])
        }
    }

    /// The global error at t = 2 of `n` steps of equal length with the pair `P`.
    fn fixed_step_error<P: EmbeddedPair<K>, const K: usize>(n: u32) -> f64 {
        let h = 2.0 / f64::from(n);
        let tol = Tolerances {
            relative: 1.0,
            absolute: SVector::<f64, 1>::repeat(1.0),
        };
        let mut y = SVector::<f64, 1>::repeat(1.0);
        for i in 0..n {
            let t = f64::from(i) * h;
            let k1 = Rational.evaluate(t, &y);
            y = step::<P, Rational, K, 1>(&Rational, t, &y, &k1, h, &tol).y_new;
        }
        (y[0] - 1.0 / 5.0).abs()
    }

    /// The error estimate of one step of length `h` from the exact solution at t = 0.5.
    fn estimate<P: EmbeddedPair<K>, const K: usize>(h: f64) -> f64 {
        let tol = Tolerances {
            relative: 0.0,
            absolute: SVector::<f64, 1>::repeat(1.0),
        };
        let (t, y) = (0.5, SVector::<f64, 1>::repeat(1.0 / 1.25));
        let k1 = Rational.evaluate(t, &y);
        step::<P, Rational, K, 1>(&Rational, t, &y, &k1, h, &tol).error
    }

    /// The observed order from halving the step: log2 of the error ratio.
    fn observed(coarse: f64, fine: f64) -> f64 {
        (coarse / fine).log2()
    }

    #[test]
    fn halving_the_step_divides_the_global_error_by_two_to_the_order() {
        let measured = [
            (
                Method::BogackiShampine32,
                3,
                observed(
                    fixed_step_error::<BogackiShampine32, 4>(40),
                    fixed_step_error::<BogackiShampine32, 4>(80),
                ),
            ),
            (
                Method::DormandPrince54,
                5,
                observed(
                    fixed_step_error::<DormandPrince54, 7>(80),
                    fixed_step_error::<DormandPrince54, 7>(160),
                ),
            ),
            (
                Method::Tsitouras54,
                5,
                observed(
                    fixed_step_error::<Tsitouras54, 7>(80),
                    fixed_step_error::<Tsitouras54, 7>(160),
                ),
            ),
        ];
        for (method, order, p) in measured {
            assert!(
                (p - f64::from(order)).abs() < 0.3,
                "{method:?}: observed order {p}, expected {order}"
            );
        }
    }

    #[test]
    fn halving_the_step_divides_the_error_estimate_by_two_to_the_embedded_order_plus_one() {
        let measured = [
            (
                Method::BogackiShampine32,
                2,
                observed(
                    estimate::<BogackiShampine32, 4>(0.02),
                    estimate::<BogackiShampine32, 4>(0.01),
                ),
            ),
            (
                Method::DormandPrince54,
                4,
                observed(
                    estimate::<DormandPrince54, 7>(0.04),
                    estimate::<DormandPrince54, 7>(0.02),
                ),
            ),
            (
                Method::Tsitouras54,
                4,
                observed(
                    estimate::<Tsitouras54, 7>(0.04),
                    estimate::<Tsitouras54, 7>(0.02),
                ),
            ),
        ];
        for (method, q, p) in measured {
            assert!(
                (p - f64::from(q + 1)).abs() < 0.3,
                "{method:?}: the estimate shrinks as h^{p}, expected h^{}",
                q + 1
            );
        }
    }

    #[test]
    fn every_pair_meets_the_tolerance_and_hands_on_its_last_stage_bit_for_bit() {
        let exact = Vector2::new(libm::cos(10.0), -libm::sin(10.0));
        for method in Method::ALL {
            for relative in [1e-4, 1e-7, 1e-10] {
                let tol = tolerances(relative);
                let (mut whole, mut resumed) = (Integrator::default(), Integrator::default());
                let end = whole
                    .integrate_with(
                        method,
                        &Oscillator,
                        0.0,
                        Vector2::new(1.0, 0.0),
                        None,
                        10.0,
                        &tol,
                    )
                    .unwrap();
                assert!(
                    (end.y - exact).norm() < 100.0 * relative,
                    "{method:?} at {relative:e}: {}",
                    end.y
                );
                // First same as last: the end's evaluation is f(t_end, y_end),
                // and resuming from it gives the bits of evaluating afresh.
                let last = end.evaluation.unwrap();
                assert_eq!(last, Oscillator.evaluate(10.0, &end.y), "{method:?}");
                let mid = resumed
                    .integrate_with(
                        method,
                        &Oscillator,
                        0.0,
                        Vector2::new(1.0, 0.0),
                        None,
                        5.0,
                        &tol,
                    )
                    .unwrap();
                let mut afresh = resumed;
                let (from_last, from_scratch) = (
                    resumed
                        .integrate_with(method, &Oscillator, 5.0, mid.y, mid.evaluation, 10.0, &tol)
                        .unwrap(),
                    afresh
                        .integrate_with(method, &Oscillator, 5.0, mid.y, None, 10.0, &tol)
                        .unwrap(),
                );
                assert_eq!(from_last.y, from_scratch.y, "{method:?}");
                assert_eq!(
                    from_last.statistics.evaluations + 1,
                    from_scratch.statistics.evaluations
                );
            }
        }
    }

    #[test]
    fn every_pair_locates_events_to_rounding() {
        let impact = (2.0 * 10.0 / 9.81f64).sqrt();
        for method in Method::ALL {
            let arrival = Integrator::default()
                .integrate_with(
                    method,
                    &FallingBall,
                    0.0,
                    Vector2::new(10.0, 0.0),
                    None,
                    5.0,
                    &tolerances(1e-8),
                )
                .unwrap();
            assert!(arrival.event, "{method:?}");
            assert!(
                (arrival.t - impact).abs() < 1e-13,
                "{method:?}: {} vs {impact}",
                arrival.t
            );
            assert!(
                arrival.y[0] < 0.0 && arrival.y[0] > -1e-12,
                "{method:?}: {}",
                arrival.y[0]
            );
        }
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
        let result = Integrator::default().integrate(
            &Singular,
            0.0,
            SVector::<f64, 1>::repeat(1.0),
            1.0,
            &tol,
        );
        assert!(result.is_err(), "{result:?}");
    }
}
