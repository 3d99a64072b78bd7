//! One evaluation of the model, [`model::evaluate`]: equations of motion I
//! and the outputs, for each lateral tyre model. `<tyre>` is what the
//! integrator pays per stage (the inputs' share, [`HeldInputs`], is computed
//! once per communication step), `<tyre>_from_inputs` is one evaluation from
//! scratch.
//!
//! The state is a car cornering at 20 m/s with some throttle, in the regime
//! where Gerdts's equations hold exactly (`v >= v_blend`).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use singletrack::model::{self, HeldInputs, Inputs, Motion, Parameters, State, TyreModel};

fn cornering() -> (State, Inputs) {
    let state = State {
        x: 120.0,
        y: 35.0,
        v: 20.0,
        beta: 0.012,
        psi: 0.7,
        w_z: 0.25,
    };
    let inputs = Inputs {
        delta: 0.03,
        F_B: 0.0,
        phi: 0.3,
        v_wind: 0.0,
        gear: 3,
    };
    (state, inputs)
}

fn right_hand_side(c: &mut Criterion) {
    let mut group = c.benchmark_group("right_hand_side");
    let (state, inputs) = cornering();
    for (name, tyre_model) in [("Pacejka", TyreModel::Pacejka), ("AT", TyreModel::AT)] {
        let parameters = Parameters {
            tyreModel: tyre_model,
            ..Parameters::default()
        };
        let held = HeldInputs::new(&parameters, &inputs);
        group.bench_function(name, |b| {
            b.iter(|| {
                model::evaluate(
                    black_box(&parameters),
                    black_box(&state),
                    black_box(&held),
                    Motion::Rolling,
                )
            })
        });
        group.bench_function(format!("{name}_from_inputs"), |b| {
            b.iter(|| {
                let parameters = black_box(&parameters);
                let held = HeldInputs::new(parameters, black_box(&inputs));
                model::evaluate(parameters, black_box(&state), &held, Motion::Rolling)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, right_hand_side);
criterion_main!(benches);
