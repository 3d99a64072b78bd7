//! Model Exchange through the C ABI, called in-process as an importer's
//! solver calls it: one right-hand-side evaluation (`fmi2SetTime`,
//! `fmi2SetContinuousStates`, `fmi2GetDerivatives`), the event indicators, and
//! the Jacobian by `fmi2GetDirectionalDerivative`, one column and all ten
//! (six states, four Real inputs), cornering at 20 m/s.
//!
//! The state set at each evaluation is moved a little from call to call, as
//! a solver's stages are, so that nothing is served from a memo.

use std::hint::black_box;

mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use singletrack::fmi2::exports::*;
use singletrack::fmi2::types::*;
use singletrack::interface::{
    CONTINUOUS_STATES, NUMBER_OF_EVENT_INDICATORS, STATE_DERIVATIVES, vr,
};

use fmi2Status::fmi2OK;

fn ok(status: fmi2Status, what: &str) {
    assert_eq!(status, fmi2OK, "{what}");
}

/// One Model Exchange instance in continuous-time mode, freed on drop.
struct Fmu {
    c: fmi2Component,
    x: [f64; 6],
}

impl Fmu {
    /// Cornering at 20 m/s with a little throttle, in continuous-time mode at t = 0.
    fn cornering(tyre_model: i32) -> Self {
        let c = common::instantiate(fmi2ModelExchange);
        let start = [(vr::v, 20.0), (vr::beta, 0.02), (vr::w_z, 0.3)];
        let inputs = [(vr::delta, 0.05), (vr::phi, 0.3)];
        let mut info = fmi2EventInfo {
            newDiscreteStatesNeeded: fmi2False,
            terminateSimulation: fmi2False,
            nominalsOfContinuousStatesChanged: fmi2False,
            valuesOfContinuousStatesChanged: fmi2False,
            nextEventTimeDefined: fmi2False,
            nextEventTime: 0.0,
        };
        let mut x = [0.0; 6];
        // SAFETY: a live instance, one element per pointer, six states.
        unsafe {
            ok(
                fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                "setup",
            );
            ok(fmi2SetInteger(c, &vr::tyreModel, 1, &tyre_model), "tyre");
            ok(fmi2EnterInitializationMode(c), "enter");
            for (reference, value) in start.iter().chain(&inputs) {
                ok(fmi2SetReal(c, reference, 1, value), "start value");
            }
            ok(fmi2ExitInitializationMode(c), "exit");
            ok(fmi2NewDiscreteStates(c, &mut info), "event iteration");
            ok(fmi2EnterContinuousTimeMode(c), "continuous time");
            ok(fmi2GetContinuousStates(c, x.as_mut_ptr(), x.len()), "x");
        }
        Self { c, x }
    }

    /// What a solver does at each stage: time, states, derivatives.
    fn right_hand_side(&mut self, t: f64, dx: &mut [f64; 6]) {
        self.x[0] += 1e-9;
        // SAFETY: a live instance; six states and six derivatives.
        unsafe {
            ok(fmi2SetTime(self.c, t), "time");
            ok(
                fmi2SetContinuousStates(self.c, self.x.as_ptr(), self.x.len()),
                "set x",
            );
            ok(
                fmi2GetDerivatives(self.c, dx.as_mut_ptr(), dx.len()),
                "derivatives",
            );
        }
    }

    fn event_indicators(&self) -> [f64; NUMBER_OF_EVENT_INDICATORS] {
        let mut z = [0.0; NUMBER_OF_EVENT_INDICATORS];
        // SAFETY: a live instance; one element per event indicator.
        ok(
            unsafe { fmi2GetEventIndicators(self.c, z.as_mut_ptr(), z.len()) },
            "indicators",
        );
        z
    }

    /// The derivatives' directional derivative along one known.
    fn column(&self, known: fmi2ValueReference, out: &mut [f64; 6]) {
        // SAFETY: a live instance; six unknowns, one known and its seed.
        ok(
            unsafe {
                fmi2GetDirectionalDerivative(
                    self.c,
                    STATE_DERIVATIVES.as_ptr(),
                    STATE_DERIVATIVES.len(),
                    &known,
                    1,
                    &1.0,
                    out.as_mut_ptr(),
                )
            },
            "directional derivative",
        );
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: the instance is live and not used afterwards.
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// The knowns of the Jacobian: the states, then the Real inputs.
const KNOWNS: [fmi2ValueReference; 10] = [
    CONTINUOUS_STATES[0],
    CONTINUOUS_STATES[1],
    CONTINUOUS_STATES[2],
    CONTINUOUS_STATES[3],
    CONTINUOUS_STATES[4],
    CONTINUOUS_STATES[5],
    vr::delta,
    vr::F_B,
    vr::phi,
    vr::v_wind,
];

fn model_exchange(c: &mut Criterion) {
    let mut group = c.benchmark_group("model_exchange");
    for (tyre_model, label) in [(2, "Pacejka"), (1, "AT")] {
        let mut fmu = Fmu::cornering(tyre_model);
        let mut dx = [0.0; 6];
        let mut t = 0.0;
        group.bench_function(format!("right_hand_side_{label}"), |b| {
            b.iter(|| {
                t += 1e-6;
                fmu.right_hand_side(t, &mut dx);
                black_box(&dx);
            })
        });
        group.bench_function(format!("event_indicator_{label}"), |b| {
            b.iter(|| black_box(fmu.event_indicators()))
        });
        let mut column = [0.0; 6];
        group.bench_function(format!("jacobian_column_{label}"), |b| {
            b.iter(|| {
                fmu.column(vr::beta, &mut column);
                black_box(&column);
            })
        });
        group.bench_function(format!("jacobian_10_columns_{label}"), |b| {
            b.iter(|| {
                for known in KNOWNS {
                    fmu.column(known, &mut column);
                    black_box(&column);
                }
            })
        });
    }
    group.finish();
}

criterion_group!(benches, model_exchange);
criterion_main!(benches);
