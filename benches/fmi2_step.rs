//! The FMU through its C ABI, called in-process as an importer calls it:
//! `fmi2DoStep` of 1 ms and 10 ms at tolerance 1e-6 in three regimes, whole
//! 60 s maneuvers at 1 ms communication steps, and the life cycle
//! instantiate + initialise + free.
//!
//! Each `fmi2DoStep` is followed by one `fmi2GetReal` of every output, as a
//! co-simulation master does. A regime starts from a state reached after a
//! warm-up, saved with `fmi2GetFMUstate`; every 1000 steps the benchmark
//! restores it, outside the timed part, so the car stays in its regime
//! however many iterations criterion asks for.

use std::hint::black_box;
use std::ptr::null_mut;
use std::time::{Duration, Instant};

mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use singletrack::fmi2::exports::*;
use singletrack::fmi2::types::*;
use singletrack::interface::{Causality, VARIABLES, vr};

use fmi2Status::fmi2OK;

/// The relative tolerance of every benchmark (the default experiment's).
const TOLERANCE: f64 = 1e-6;

/// Steps run from the saved state before it is restored.
const STEPS_PER_RESTORE: u64 = 1000;

/// One in-process instance, freed on drop.
struct Fmu {
    c: fmi2Component,
    time: f64,
    outputs: Vec<fmi2ValueReference>,
    values: Vec<f64>,
}

fn ok(status: fmi2Status, what: &str) {
    assert_eq!(status, fmi2OK, "{what}");
}

impl Fmu {
    /// Instantiated with `start` values and initialised at t = 0.
    fn initialized(start: &[(fmi2ValueReference, f64)], tyre_model: i32) -> Self {
        let c = common::instantiate(fmi2CoSimulation);
        let outputs: Vec<_> = VARIABLES
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .map(|v| v.value_reference)
            .collect();
        let fmu = Self {
            c,
            time: 0.0,
            values: vec![0.0; outputs.len()],
            outputs,
        };
        // SAFETY: a live instance, one element per pointer.
        unsafe {
            ok(
                fmi2SetupExperiment(c, fmi2True, TOLERANCE, 0.0, fmi2False, 0.0),
                "setup",
            );
            ok(fmi2SetInteger(c, &vr::tyreModel, 1, &tyre_model), "tyre");
            ok(fmi2EnterInitializationMode(c), "enter");
            for &(reference, value) in start {
                ok(fmi2SetReal(c, &reference, 1, &value), "start value");
            }
            ok(fmi2ExitInitializationMode(c), "exit");
        }
        fmu
    }

    fn set_real(&self, reference: fmi2ValueReference, value: f64) {
        // SAFETY: one element each.
        ok(unsafe { fmi2SetReal(self.c, &reference, 1, &value) }, "set");
    }

    /// One communication step and one read of every output.
    fn step(&mut self, h: f64) {
        // SAFETY: a live instance; `values` holds one element per output.
        unsafe {
            ok(fmi2DoStep(self.c, self.time, h, fmi2True), "step");
            ok(
                fmi2GetReal(
                    self.c,
                    self.outputs.as_ptr(),
                    self.outputs.len(),
                    self.values.as_mut_ptr(),
                ),
                "outputs",
            );
        }
        self.time += h;
        black_box(&self.values);
    }

    fn save(&self) -> fmi2FMUstate {
        let mut state: fmi2FMUstate = null_mut();
        // SAFETY: a live instance and a null state to be filled.
        ok(unsafe { fmi2GetFMUstate(self.c, &mut state) }, "save");
        state
    }

    fn restore(&mut self, state: fmi2FMUstate, time: f64) {
        // SAFETY: a state this instance made.
        ok(unsafe { fmi2SetFMUstate(self.c, state) }, "restore");
        self.time = time;
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: the instance is live and not used afterwards; it frees its states.
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// A car in one regime, after a warm-up of 3 s in 10 ms steps.
struct Regime {
    name: &'static str,
    start: &'static [(fmi2ValueReference, f64)],
    inputs: &'static [(fmi2ValueReference, f64)],
}

const REGIMES: [Regime; 3] = [
    // Straight on at 20 m/s in third gear, the throttle about holding the speed.
    Regime {
        name: "cruising",
        start: &[(vr::v, 20.0)],
        inputs: &[(vr::phi, 0.07)],
    },
    // A steady left turn at 20 m/s with both axles near their peak side force.
    Regime {
        name: "cornering_at_the_grip_limit",
        start: &[(vr::v, 20.0)],
        inputs: &[(vr::phi, 0.3), (vr::delta, 0.1)],
    },
    // Creeping at walking pace below v_blend, where the kinematic model blends in.
    Regime {
        name: "low_speed",
        start: &[(vr::v, 0.6)],
        inputs: &[(vr::phi, 0.02), (vr::delta, 0.2)],
    },
];

fn do_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("fmi2_do_step");
    for regime in &REGIMES {
        let mut fmu = Fmu::initialized(regime.start, 2);
        for &(reference, value) in regime.inputs {
            fmu.set_real(reference, value);
        }
        for _ in 0..300 {
            fmu.step(0.01);
        }
        let (saved, saved_time) = (fmu.save(), fmu.time);
        for (label, h) in [("1ms", 0.001), ("10ms", 0.01)] {
            group.bench_function(format!("{}_{label}", regime.name), |b| {
                b.iter_custom(|iterations| {
                    let mut elapsed = Duration::ZERO;
                    let mut done = 0;
                    while done < iterations {
                        fmu.restore(saved, saved_time);
                        let batch = STEPS_PER_RESTORE.min(iterations - done);
                        let start = Instant::now();
                        for _ in 0..batch {
                            fmu.step(h);
                        }
                        elapsed += start.elapsed();
                        done += batch;
                    }
                    elapsed
                })
            });
        }
    }
    group.finish();
}

/// The steering angle of the 60 s double lane change at time `t`: the test
/// suite's 8 s double lane change (left, back, right, back at 0.03 rad, one
/// second each from t = 1 s), repeated every 10 s.
fn double_lane_change(t: f64) -> f64 {
    match (t % 10.0) as u32 {
        1 | 5 => 0.03,
        2 | 4 => -0.03,
        _ => 0.0,
    }
}

/// The steering angle of the 60 s sine steer: 0.03 rad at 0.5 Hz.
fn sine_steer(t: f64) -> f64 {
    0.03 * (std::f64::consts::PI * t).sin()
}

/// A whole maneuver of 60 s at 1 ms steps, from instantiation to free, with
/// the steering angle set before every step.
fn maneuver(phi: f64, steering: fn(f64) -> f64) {
    let mut fmu = Fmu::initialized(&[(vr::v, 20.0)], 2);
    fmu.set_real(vr::phi, phi);
    let h = 0.001;
    for k in 0..60_000 {
        fmu.set_real(vr::delta, steering(k as f64 * h));
        fmu.step(h);
    }
}

fn maneuvers(c: &mut Criterion) {
    let mut group = c.benchmark_group("maneuver_60s_1ms");
    group.sample_size(10);
    group.bench_function("double_lane_change", |b| {
        b.iter(|| maneuver(0.1, double_lane_change))
    });
    group.bench_function("sine_steer", |b| b.iter(|| maneuver(0.3, sine_steer)));
    group.finish();
}

fn life_cycle(c: &mut Criterion) {
    c.bench_function("instantiate_initialise_free", |b| {
        b.iter(|| drop(black_box(Fmu::initialized(&[(vr::v, 20.0)], 2))))
    });
}

criterion_group!(benches, do_step, maneuvers, life_cycle);
criterion_main!(benches);
