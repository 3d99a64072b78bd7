//! Equations of motion I (speed and side slip angle) and II (inertial
//! velocity), integrated from the same initial state over the same maneuvers,
//! give the same trajectory: `docs/model.md` calls this a strong check of an
//! implementation, since the two share the forces but not the kinematics.

use singletrack::model::{
    self, HeldInputs, INERTIAL_STATES, InertialState, InertialVector, Inputs, Motion, Parameters,
    STATES, State, StateVector, TyreModel,
};
use singletrack::solver::{Integrator, OdeSystem, Tolerances};

/// Equations of motion I, as the FMU integrates them above `v_blend`.
struct FormI<'a>(&'a Parameters, &'a Inputs);

impl OdeSystem<STATES> for FormI<'_> {
    type Evaluation = StateVector;

    fn evaluate(&self, _t: f64, y: &StateVector) -> StateVector {
        let held = HeldInputs::new(self.0, self.1);
        model::evaluate(self.0, &State::from_vector(y), &held, Motion::Rolling)
            .derivatives
            .to_vector()
    }
}

/// Equations of motion II.
struct FormII<'a>(&'a Parameters, &'a Inputs);

impl OdeSystem<INERTIAL_STATES> for FormII<'_> {
    type Evaluation = InertialVector;

    fn evaluate(&self, _t: f64, z: &InertialVector) -> InertialVector {
        model::inertial_derivatives(self.0, &InertialState::from_vector(z), self.1).to_vector()
    }
}

/// The tight tolerance both forms are integrated at.
const RTOL: f64 = 1e-12;
/// The agreement demanded, relative to `max(|value|, scale)`.
const AGREEMENT: f64 = 1e-7;
/// Each state's scale: 1 m, 1 m/s, 0.01 rad, 0.01 rad, 0.01 rad/s.
const SCALES: [f64; STATES] = [1.0, 1.0, 1.0, 0.01, 0.01, 0.01];
const NAMES: [&str; STATES] = ["x", "y", "v", "beta", "psi", "w_z"];

/// A maneuver: a start state and piecewise-constant inputs `(until, inputs)`.
struct Maneuver {
    name: &'static str,
    start: State,
    pieces: Vec<(f64, Inputs)>,
}

fn inputs(delta: f64, brake: f64, throttle: f64, wind: f64, gear: i32) -> Inputs {
    Inputs {
        delta,
        F_B: brake,
        phi: throttle,
        v_wind: wind,
        gear,
    }
}

fn moving_at(v: f64) -> State {
    State {
        v,
        ..State::default()
    }
}

fn maneuvers() -> Vec<Maneuver> {
    vec![
        Maneuver {
            name: "cornering with throttle, then a counter-steer",
            start: moving_at(25.0),
            pieces: vec![
                (2.0, inputs(0.04, 0.0, 0.3, 0.0, 4)),
                (4.0, inputs(-0.03, 0.0, 0.5, 0.0, 4)),
                (6.0, inputs(0.0, 0.0, 0.2, 0.0, 4)),
            ],
        },
        Maneuver {
            name: "braking in a turn",
            start: moving_at(28.0),
            pieces: vec![
                (1.0, inputs(0.03, 0.0, 0.2, 0.0, 4)),
                (3.5, inputs(0.03, 4000.0, 0.0, 0.0, 4)),
                (5.0, inputs(0.01, 1000.0, 0.0, 0.0, 3)),
            ],
        },
        Maneuver {
            name: "side-wind gust on the straight",
            start: moving_at(30.0),
            pieces: vec![
                (1.0, inputs(0.0, 0.0, 0.4, 0.0, 5)),
                (2.0, inputs(0.0, 0.0, 0.4, 20.0, 5)),
                (4.0, inputs(0.005, 0.0, 0.4, -10.0, 5)),
            ],
        },
        Maneuver {
            name: "full throttle through the gears while weaving",
            start: State {
                beta: 0.01,
                psi: 0.5,
                w_z: 0.05,
                ..moving_at(8.0)
            },
            pieces: vec![
                (1.5, inputs(0.02, 0.0, 1.0, 0.0, 1)),
                (3.0, inputs(-0.02, 0.0, 1.0, 3.0, 2)),
                (5.0, inputs(0.02, 0.0, 1.0, 3.0, 3)),
            ],
        },
    ]
}

/// Integrates `maneuver` in both forms and returns the worst disagreement of
/// each state, relative to `max(|value|, scale)`, over the ends of its pieces.
fn worst_disagreement(maneuver: &Maneuver, tyre_model: TyreModel) -> [f64; STATES] {
    let p = Parameters {
        tyreModel: tyre_model,
        ..Parameters::default()
    };
    let tolerances_i = Tolerances {
        relative: RTOL,
        absolute: StateVector::from(SCALES) * RTOL,
    };
    let tolerances_ii = Tolerances {
        relative: RTOL,
        absolute: InertialVector::from([1.0, 1.0, 1.0, 1.0, 0.01, 0.01]) * RTOL,
    };
    let (mut solver_i, mut solver_ii) = (Integrator::default(), Integrator::default());
    let mut y = maneuver.start.to_vector();
    let mut z = InertialState::from_state(&maneuver.start).to_vector();
    let mut t = 0.0;
    let mut worst = [0.0f64; STATES];
    for (until, u) in &maneuver.pieces {
        let one = solver_i
            .integrate(&FormI(&p, u), t, y, *until, &tolerances_i)
            .unwrap();
        let two = solver_ii
            .integrate(&FormII(&p, u), t, z, *until, &tolerances_ii)
            .unwrap();
        assert!(!one.event && !two.event);
        (y, z, t) = (one.y, two.y, *until);
        let from_ii = InertialState::from_vector(&z).to_state().to_vector();
        for i in 0..STATES {
            let scale = y[i].abs().max(SCALES[i]);
            worst[i] = worst[i].max((y[i] - from_ii[i]).abs() / scale);
        }
    }
    assert!(
        State::from_vector(&y).v > 2.0,
        "{}: stays above v_blend",
        maneuver.name
    );
    worst
}

#[test]
fn equations_of_motion_i_and_ii_give_the_same_trajectories() {
    let mut failures = Vec::new();
    for tyre_model in [TyreModel::Pacejka, TyreModel::AT] {
        for maneuver in maneuvers() {
            let worst = worst_disagreement(&maneuver, tyre_model);
            let (i, largest) = worst
                .iter()
                .copied()
                .enumerate()
                .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            println!(
                "{:?}, {}: worst relative disagreement {largest:.1e} ({})",
                tyre_model, maneuver.name, NAMES[i]
            );
            for (name, error) in NAMES.iter().zip(worst) {
                if error >= AGREEMENT {
                    failures.push(format!(
                        "{tyre_model:?}, {}: {name} differs by {error:.2e}",
                        maneuver.name
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn the_maneuvers_turn_brake_and_drift_enough_to_test_something() {
    // A check of the test: if the maneuvers stayed straight, agreement of
    // the two forms would say little about the lateral dynamics.
    let p = Parameters::default();
    for maneuver in maneuvers() {
        let mut y = maneuver.start.to_vector();
        let mut t = 0.0;
        let mut largest_yaw_rate = 0.0f64;
        let mut largest_side_slip = 0.0f64;
        let tolerances = Tolerances {
            relative: 1e-8,
            absolute: StateVector::from(SCALES) * 1e-8,
        };
        let mut solver = Integrator::default();
        for (until, u) in &maneuver.pieces {
            while t < *until {
                let next = (t + 0.05).min(*until);
                y = solver
                    .integrate(&FormI(&p, u), t, y, next, &tolerances)
                    .unwrap()
                    .y;
                t = next;
                largest_yaw_rate = largest_yaw_rate.max(y[5].abs());
                largest_side_slip = largest_side_slip.max(y[3].abs());
            }
        }
        assert!(
            largest_yaw_rate > 0.02 && largest_side_slip > 1e-3,
            "{}: w_z up to {largest_yaw_rate}, beta up to {largest_side_slip}",
            maneuver.name
        );
    }
}
