//! Extreme but admissible driving through the raw C symbols, with both tyre
//! models, the default tolerance and communication steps of 1 ms and 10 ms:
//! full lock at 40 m/s, a spin, full throttle in first gear far above the
//! engine's speed range, full braking from 70 m/s to rest, ±40 m/s of side
//! wind and a random-ish mix. After every step every Real (outputs and states)
//! is finite and `v >= 0` (docs/model.md, "Beyond the note", 1 and 2).
//!
//! Where the solver cannot go on, docs/fmu.md requires `fmi2Error` with a message
//! and the instance left at the last good communication point. No realistic
//! driving scenario makes it fail; the failures below need conditions far
//! outside physical driving (10 km/s at full lock; mass and yaw inertia at
//! their lower bounds with a 30 s communication step), and they check that
//! contract.
//!
//! Each scenario prints its figures (steps, largest |beta|, the range of v).

use std::f64::consts::FRAC_PI_2;

use crate::raw::{Instance, fmi2Error, fmi2LastSuccessfulTime, fmi2OK, model, vr};

const TYRE_MODELS: [(&str, f64); 2] = [("AT", 1.0), ("Pacejka", 2.0)];
const STEP_SIZES: [f64; 2] = [0.001, 0.01];

/// The driver's inputs over one communication step.
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug)]
struct Inputs {
    delta: f64,
    F_B: f64,
    phi: f64,
    gear: i32,
    v_wind: f64,
}

const COASTING: Inputs = Inputs {
    delta: 0.0,
    F_B: 0.0,
    phi: 0.0,
    gear: 3,
    v_wind: 0.0,
};

/// What one run of a scenario showed.
#[derive(Debug)]
struct Figures {
    steps: usize,
    max_abs_beta: f64,
    min_v: f64,
    max_v: f64,
    /// The end of the first step after which |beta| > pi/2.
    spun_at: Option<f64>,
    /// `v` after each step.
    speeds: Vec<f64>,
    /// Every Real at the end, by name.
    last: Vec<(String, f64)>,
}

impl Figures {
    fn last(&self, name: &str) -> f64 {
        self.last
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| *v)
            .expect("a Real")
    }
}

fn real_names() -> Vec<String> {
    model()
        .variables
        .iter()
        .filter(|v| v.kind == "Real")
        .map(|v| v.name.clone())
        .collect()
}

/// Sets the inputs; they are within their ranges, so nothing is clamped.
fn apply(fmu: &Instance, u: &Inputs) {
    let reals = [vr("delta"), vr("F_B"), vr("phi"), vr("v_wind")];
    assert_eq!(
        fmu.set_reals(&reals, &[u.delta, u.F_B, u.phi, u.v_wind]),
        fmi2OK,
        "{u:?}"
    );
    assert_eq!(fmu.set_integers(&[vr("gear")], &[u.gear]), fmi2OK, "{u:?}");
}

/// Every Real, which must be readable and finite, and `v >= 0`.
fn finite_reals(fmu: &Instance, what: &str) -> Vec<f64> {
    let (status, values) = fmu.all_reals();
    assert_eq!(status, fmi2OK, "{what}: fmi2GetReal");
    for (name, value) in real_names().iter().zip(&values) {
        assert!(value.is_finite(), "{what}: {name} = {value}");
    }
    let v = fmu.real("v");
    assert!(v >= 0.0, "{what}: v = {v}");
    values
}

/// Drives `fmu` from t = 0 for `duration` in steps of `h` with `inputs(t)`;
/// every step must succeed.
fn drive(
    scenario: &str,
    tyre: (&str, f64),
    start: &[(&str, f64)],
    h: f64,
    duration: f64,
    inputs: impl Fn(f64) -> Inputs,
) -> Figures {
    let mut start = start.to_vec();
    start.push(("tyreModel", tyre.1));
    let fmu = Instance::initialized(scenario, None, &start);
    let steps = (duration / h).round() as usize;
    let mut figures = Figures {
        steps: 0,
        max_abs_beta: fmu.real("beta").abs(),
        min_v: fmu.real("v"),
        max_v: fmu.real("v"),
        spun_at: None,
        speeds: Vec::with_capacity(steps),
        last: Vec::new(),
    };
    for i in 0..steps {
        // The time the FMU is at, as an importer computes it without drift.
        let t = i as f64 * h;
        apply(&fmu, &inputs(t));
        let what = format!(
            "{scenario}, {} tyres, h = {h}: step {i} from t = {t}",
            tyre.0
        );
        assert_eq!(fmu.do_step(t, h), fmi2OK, "{what}: {:?}", fmu.log.errors());
        finite_reals(&fmu, &what);
        let (v, beta) = (fmu.real("v"), fmu.real("beta"));
        figures.steps += 1;
        figures.max_abs_beta = figures.max_abs_beta.max(beta.abs());
        figures.min_v = figures.min_v.min(v);
        figures.max_v = figures.max_v.max(v);
        if figures.spun_at.is_none() && beta.abs() > FRAC_PI_2 {
            figures.spun_at = Some(t + h);
        }
        figures.speeds.push(v);
    }
    assert!(fmu.log.errors().is_empty(), "{:?}", fmu.log.errors());
    assert!(fmu.log.warnings().is_empty(), "{:?}", fmu.log.warnings());
    let values = finite_reals(&fmu, scenario);
    figures.last = real_names().into_iter().zip(values).collect();
    println!(
        "{scenario:<40} {:<7} h = {:>5} s: {:>5} steps, max|beta| {:8.4} rad, v in [{:8.3}, {:8.3}] m/s, \
         spun past pi/2 at {}",
        tyre.0,
        h,
        figures.steps,
        figures.max_abs_beta,
        figures.min_v,
        figures.max_v,
        figures
            .spun_at
            .map_or("never".to_owned(), |t| format!("t = {t:.3} s"))
    );
    figures
}

/// Every scenario with both tyre models and both step sizes.
fn for_all(mut check: impl FnMut((&str, f64), f64)) {
    for tyre in TYRE_MODELS {
        for h in STEP_SIZES {
            check(tyre, h);
        }
    }
}

#[test]
fn full_lock_at_40_m_s_turns_the_car_left_and_stays_finite() {
    for_all(|tyre, h| {
        let figures = drive("full lock at 40 m/s", tyre, &[("v", 40.0)], h, 5.0, |_| {
            Inputs {
                delta: 0.5,
                ..COASTING
            }
        });
        assert!(figures.last("psi") > 0.5, "the car turns left: {figures:?}");
        assert!(figures.last("w_z") > 0.0);
    });
}

#[test]
fn full_lock_left_and_right_at_40_m_s_spins_the_car_past_a_right_angle() {
    // Held full lock understeers; swinging the wheel from lock to lock every
    // 1.5 s throws the rear out until the car slides sideways and beyond.
    for_all(|tyre, h| {
        let figures = drive(
            "full lock left and right at 40 m/s",
            tyre,
            &[("v", 40.0)],
            h,
            6.0,
            |t| {
                let left = (t / 1.5 + 1e-9).floor() as i64 % 2 == 0;
                Inputs {
                    delta: if left { 0.5 } else { -0.5 },
                    ..COASTING
                }
            },
        );
        assert!(figures.spun_at.is_some(), "the car spins: {figures:?}");
        assert!(figures.max_abs_beta > FRAC_PI_2);
    });
}

/// The start value of a parameter in the model description.
fn start(name: &str) -> f64 {
    model().variable(name).start.expect("a start value")
}

/// The engine speed at which the full-load torque
/// `f2(w) = -37.8 + 1.54*w - 0.0019*w^2` (docs/model.md) falls back to zero.
fn full_load_zero() -> f64 {
    let (a, b, c): (f64, f64, f64) = (-0.0019, 1.54, -37.8);
    (-b - (b * b - 4.0 * a * c).sqrt()) / (2.0 * a)
}

#[test]
fn full_throttle_in_first_gear_at_40_m_s_brakes_the_car_down_to_the_engine_s_range() {
    let w_zero = full_load_zero();
    assert!((w_zero - 785.2).abs() < 0.1, "{w_zero}");
    for_all(|tyre, h| {
        let (i_g1, i_t, r) = (start("i_g1"), start("i_t"), start("R"));
        // Above w_zero the full-load torque is negative: the engine brakes
        // the car until w_mot = v*i_g1*i_t/R falls to about w_zero.
        let v_zero = w_zero * r / (i_g1 * i_t);
        let w_start = 40.0 * i_g1 * i_t / r;
        assert!(w_start > 2.5 * w_zero, "{w_start}");
        let figures = drive(
            "full throttle, first gear, 40 m/s",
            tyre,
            &[("v", 40.0), ("gear", 1.0)],
            h,
            3.0,
            |_| Inputs {
                phi: 1.0,
                gear: 1,
                ..COASTING
            },
        );
        assert!(
            figures.speeds.windows(2).all(|w| w[1] < w[0]),
            "the speed falls throughout"
        );
        let v = figures.last("v");
        assert!(
            v < v_zero && v > 0.95 * v_zero,
            "v = {v}, v_zero = {v_zero}"
        );
        let w_mot = figures.last("w_mot");
        assert!((w_mot - v * i_g1 * i_t / r).abs() < 1e-9 * w_mot, "{w_mot}");
    });
}

#[test]
fn full_braking_from_70_m_s_stops_the_car_and_holds_it() {
    for_all(|tyre, h| {
        let braking = Inputs {
            F_B: 15000.0,
            gear: 5,
            ..COASTING
        };
        let figures = drive(
            "full brake from 70 m/s",
            tyre,
            &[("v", 70.0), ("gear", 5.0)],
            h,
            8.0,
            |_| braking,
        );
        // The brake alone decelerates by F_B/m; resistances only add to it.
        let deceleration = braking.F_B / start("m");
        let stopped = figures
            .speeds
            .iter()
            .position(|&v| v == 0.0)
            .expect("the car stops");
        let t_stop = (stopped + 1) as f64 * h;
        assert!(t_stop <= 70.0 / deceleration + h, "stopped at {t_stop} s");
        assert!(
            figures.speeds[stopped..].iter().all(|&v| v == 0.0),
            "and stays stopped"
        );
        let x = figures.last("x");
        assert!(x > 0.0 && x < 70.0 * 70.0 / (2.0 * deceleration), "x = {x}");
        println!("    stopped after {t_stop:.3} s and {x:.2} m");
    });
}

#[test]
fn side_wind_of_40_m_s_from_either_side_drifts_the_car_leeward_in_mirror_images() {
    let v_wind = model().variable("v_wind");
    assert!(
        v_wind.min.is_none_or(|min| min <= -40.0) && v_wind.max.is_none_or(|max| max >= 40.0),
        "40 m/s is within the range of v_wind: {:?}",
        (v_wind.min, v_wind.max)
    );
    for_all(|tyre, h| {
        let gusty = |wind: f64| {
            move |_| Inputs {
                phi: 0.5,
                gear: 4,
                v_wind: wind,
                ..COASTING
            }
        };
        let start = [("v", 30.0), ("gear", 4.0)];
        let left = drive(
            "side wind +40 m/s at 30 m/s",
            tyre,
            &start,
            h,
            5.0,
            gusty(40.0),
        );
        let right = drive(
            "side wind -40 m/s at 30 m/s",
            tyre,
            &start,
            h,
            5.0,
            gusty(-40.0),
        );
        // Wind from the left (positive) pushes the car to the right.
        assert!(left.last("y") < 0.0 && right.last("y") > 0.0);
        for name in ["x", "v", "a_x", "w_mot"] {
            let (l, r) = (left.last(name), right.last(name));
            assert!(
                (l - r).abs() <= 1e-9 * l.abs().max(1.0),
                "{name}: {l} vs {r}"
            );
        }
        for name in ["y", "beta", "psi", "w_z", "a_y", "F_sf", "F_sr"] {
            let (l, r) = (left.last(name), right.last(name));
            assert!(
                (l + r).abs() <= 1e-9 * l.abs().max(1.0),
                "{name}: {l} vs {r}"
            );
        }
    });
}

/// A small linear congruential generator: the same "random" inputs every run.
struct Lcg(u64);

impl Lcg {
    /// A number in [0, 1).
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Inputs drawn anew every 0.2 s over their whole ranges (`v_wind` within ±40 m/s).
fn random_inputs(seed: u64, duration: f64) -> Vec<Inputs> {
    let mut random = Lcg(seed);
    let mut draw = |lo: f64, hi: f64| lo + (hi - lo) * random.next();
    (0..(duration / 0.2).ceil() as usize)
        .map(|_| Inputs {
            delta: draw(-0.5, 0.5),
            F_B: if draw(0.0, 1.0) < 0.6 {
                0.0
            } else {
                draw(0.0, 15000.0)
            },
            phi: draw(0.0, 1.0),
            gear: 1 + (draw(0.0, 5.0) as i32).min(4),
            v_wind: draw(-40.0, 40.0),
        })
        .collect()
}

#[test]
fn random_inputs_over_their_whole_ranges_keep_every_value_finite() {
    const DURATION: f64 = 10.0;
    for seed in [1, 2, 3] {
        let schedule = random_inputs(seed, DURATION);
        for_all(|tyre, h| {
            let scenario = format!("random inputs, seed {seed}");
            let figures = drive(&scenario, tyre, &[("v", 30.0)], h, DURATION, |t| {
                schedule[((t + 1e-9) / 0.2) as usize]
            });
            assert_eq!(figures.steps, (DURATION / h).round() as usize);
        });
    }
}

/// The kinetic energy `m*v^2/2 + I_zz*w_z^2/2` of the car, with the default `m` and `I_zz`.
fn kinetic_energy(fmu: &Instance) -> f64 {
    let (v, w_z) = (fmu.real("v"), fmu.real("w_z"));
    0.5 * start("m") * v * v + 0.5 * start("I_zz") * w_z * w_z
}

#[test]
fn a_car_spinning_under_full_brake_never_gains_kinetic_energy() {
    // With phi = 0 and no wind every force on the car is friction (docs/model.md,
    // "Beyond the note", 2: brake, rolling resistance, drag and engine drag
    // slow the car, they do not push it): brakes, rolling resistance and
    // engine drag oppose the motion of the wheels, air drag that of the car,
    // and a lateral tyre force opposes the slip of its axle. So the kinetic
    // energy cannot grow, whatever the car's attitude, also when it slides
    // tail first (|beta| > pi/2) after a spin started by a yaw rate of 2 rad/s
    // at full lock.
    for tyre in TYRE_MODELS {
        let fmu = Instance::initialized(
            "spinning under full brake",
            None,
            &[("v", 40.0), ("w_z", 2.0), ("tyreModel", tyre.1)],
        );
        apply(
            &fmu,
            &Inputs {
                delta: 0.5,
                F_B: 15000.0,
                ..COASTING
            },
        );
        let h = 0.01;
        let mut energy = kinetic_energy(&fmu);
        let mut max_abs_beta: f64 = 0.0;
        for i in 0..1000 {
            let t = i as f64 * h;
            assert_eq!(fmu.do_step(t, h), fmi2OK);
            finite_reals(&fmu, "spinning under full brake");
            let (now, beta, v) = (kinetic_energy(&fmu), fmu.real("beta"), fmu.real("v"));
            max_abs_beta = max_abs_beta.max(beta.abs());
            assert!(
                now <= energy * (1.0 + 1e-9),
                "{} tyres, t = {} s: the kinetic energy grew by {:.3e} (relative) under full \
                 brake, beta = {beta:.3} rad, v = {v:.3} m/s",
                tyre.0,
                t + h,
                now / energy - 1.0
            );
            energy = now;
        }
        println!(
            "{} tyres: max|beta| {max_abs_beta:.3} rad, v = {} m/s at 10 s",
            tyre.0,
            fmu.real("v")
        );
        // The test is about a car sliding tail first: it must get there.
        assert!(
            max_abs_beta > std::f64::consts::FRAC_PI_2,
            "{} tyres: |beta| reached only {max_abs_beta:.3} rad, the car never slid tail first \
             (|beta| > pi/2), so the energy was not checked there",
            tyre.0
        );
    }
}

// --- Where the solver cannot go on ------------------------------------------------

/// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
fn time(fmu: &Instance) -> f64 {
    let mut t = f64::NAN;
    // SAFETY: a live instance and a place for the value.
    let status = unsafe { (fmu.api.fmi2GetRealStatus)(fmu.c, fmi2LastSuccessfulTime, &mut t) };
    assert_eq!(status, fmi2OK);
    t
}

/// Steps of `h` from the FMU's time until one fails, at most `limit`; checks
/// that the failed step returned `fmi2Error` with a message and changed
/// nothing, and that the state saved before it restores the instance.
/// Returns the time of the last good communication point.
fn fails_and_keeps_the_last_good_point(fmu: &Instance, h: f64, limit: usize) -> f64 {
    for _ in 0..limit {
        let t = time(fmu);
        let (status, saved) = fmu.get_state();
        assert_eq!(status, fmi2OK);
        let before = finite_reals(fmu, "before the step");
        fmu.log.clear();
        let status = fmu.do_step(t, h);
        if status == fmi2OK {
            let mut saved = saved;
            assert_eq!(fmu.free_state(&mut saved), fmi2OK);
            continue;
        }
        assert_eq!(status, fmi2Error, "a failed step");
        let errors = fmu.log.errors();
        assert_eq!(errors.len(), 1, "{errors:?}");
        assert!(
            errors[0].contains("fmi2DoStep") && errors[0].contains(&format!("t = {t} s")),
            "the message names the function and the time it stays at: {errors:?}"
        );
        let (status, after) = fmu.all_reals();
        assert_eq!(status, fmi2OK, "fmi2GetReal after the failure");
        assert_eq!(
            after.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            before.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            "the state and the outputs are those of t = {t}"
        );
        // A master rolls back to the last good point and goes on from there.
        assert_eq!(fmu.set_state(saved), fmi2OK);
        assert_eq!(time(fmu), t);
        assert_eq!(finite_reals(fmu, "restored"), before);
        println!("    failed in the step from t = {t} s: {}", errors[0]);
        return t;
    }
    panic!("no step failed");
}

#[test]
fn at_10_km_s_on_full_lock_the_car_spins_and_every_value_stays_finite() {
    // Far beyond any car, but admissible: the slip angles stay continuous
    // through the spin, so the integrator follows it with steps that shrink
    // only as far as the dynamics demand.
    for tyre in TYRE_MODELS {
        let fmu = Instance::initialized(
            "10 km/s on full lock",
            None,
            &[("v", 1e4), ("delta", 0.5), ("tyreModel", tyre.1)],
        );
        let mut max_abs_beta: f64 = 0.0;
        for i in 0..20 {
            assert_eq!(
                fmu.do_step(f64::from(i) * 0.001, 0.001),
                fmi2OK,
                "{}",
                tyre.0
            );
            finite_reals(&fmu, "10 km/s on full lock");
            max_abs_beta = max_abs_beta.max(fmu.real("beta").abs());
        }
        assert!(
            max_abs_beta > std::f64::consts::FRAC_PI_2,
            "{}: {max_abs_beta}",
            tyre.0
        );
        println!(
            "    {} tyres: max|beta| {max_abs_beta:.3} rad in 20 ms",
            tyre.0
        );
    }
}

#[test]
fn a_light_car_with_a_long_communication_step_exceeds_the_step_limit_and_shorter_steps_go_on() {
    // Mass and yaw inertia at their lower bounds make the lateral dynamics
    // (and, at rest, the kinematic model's relaxation) very fast, so the
    // explicit integrator needs tens of thousands of steps per second.
    let light = [("m", 1.0), ("I_zz", 1.0), ("delta", 0.1)];
    for (name, value) in light.iter().take(2) {
        assert_eq!(
            model().variable(name).min,
            Some(*value),
            "{name} is at its bound"
        );
    }
    let fmu = Instance::initialized("light car", None, &light);
    for i in 0..2 {
        assert_eq!(fmu.do_step(f64::from(i), 1.0), fmi2OK);
    }
    let t = fails_and_keeps_the_last_good_point(&fmu, 30.0, 1);
    assert_eq!(t, 2.0);
    assert_eq!(fmu.do_step(2.0, 1.0), fmi2OK, "a shorter step");
    finite_reals(&fmu, "after the shorter step");
}
