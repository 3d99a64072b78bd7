//! The packaged FMU driven as a Co-Simulation slave: the trajectory it computes
//! (against independent integrations of docs/model.md), its outputs, and the
//! machinery a master relies on (FMU state, serialization, reset, step sizes,
//! many instances).

use crate::common::reference::{self, Inputs, MODEL_TABLE, State, TyreModel};
use crate::common::{
    CORNERING, STATES, Slave, Status, assert_bitwise_equal, assert_close, output_names,
};

/// The nominal of each state (docs/fmu.md): the scale of its absolute tolerance.
const NOMINALS: [f64; 6] = [1.0, 1.0, 10.0, 0.1, 0.1, 0.1];

fn set_inputs(slave: &mut Slave, u: &Inputs) {
    slave.set_reals(&[
        ("delta", u.delta),
        ("F_B", u.F_B),
        ("phi", u.phi),
        ("v_wind", u.v_wind),
    ]);
    assert_eq!(slave.set_integer("gear", u.gear), Status::Ok, "gear");
}

fn set_start_state(slave: &mut Slave, s: &State) {
    let values = s.to_array();
    let named: Vec<(&str, f64)> = STATES.iter().copied().zip(values).collect();
    slave.set_reals(&named);
}

fn state_of(slave: &mut Slave) -> [f64; 6] {
    slave.reals(&STATES).try_into().expect("six states")
}

/// How far a run of the FMU may end from the exact trajectory, relative to
/// `|state| + nominal`: the adaptive solver keeps each step's error below
/// rtol (DefaultExperiment, 1e-6) on that scale; over a few seconds the
/// global error grows to a small multiple of it (2 rtol was measured for
/// 100 ms steps), and 20 rtol leaves room without hiding a wrong model.
fn global_error_allowance() -> f64 {
    20.0 * crate::common::default_tolerance()
}

/// The same for communication steps of 10 ms and less: they, not the
/// tolerance, bound the solver's steps, and its error is far below what the
/// tolerance asks (measured at most 1.4e-11 over 3 to 5 s, with 1 and 10 ms).
const SHORT_STEP_ALLOWANCE: f64 = 1e-9;

/// Asserts that each state agrees within `rel * (|expected| + nominal)`.
fn assert_states_close(what: &str, got: [f64; 6], expected: [f64; 6], rel: f64) {
    for i in 0..6 {
        assert_close(
            &format!("{what}: {}", STATES[i]),
            got[i],
            expected[i],
            rel,
            rel * NOMINALS[i],
        );
    }
}

#[test]
fn parameters_inputs_and_states_start_at_the_values_of_model_and_fmu_specification() {
    // FMI 2.0 allows fmi2GetReal from Initialization Mode on, not before.
    let mut slave = Slave::instantiate("defaults");
    slave.enter_initialization();
    for (name, value) in MODEL_TABLE.named() {
        assert_eq!(slave.real(name), value, "start value of parameter {name}");
    }
    assert_eq!(slave.integer("tyreModel"), TyreModel::Pacejka as i32);
    for name in ["delta", "F_B", "phi", "v_wind"] {
        assert_eq!(slave.real(name), 0.0, "start value of input {name}");
    }
    assert_eq!(slave.integer("gear"), 3);
    assert_eq!(
        state_of(&mut slave),
        State::START.to_array(),
        "start values of x, y, v, beta, psi, w_z"
    );
}

/// Straight-line coasting (`beta = delta = 0`, `F_B = 0`, `phi = 0`) reduces
/// equations of motion I to `v' = (F_lr - F_Ax + F_lf) / m` with
/// `F_lr = i_g3 i_t f3(w_mot) / R - f_R(v) F_zr` and `F_lf = -f_R(v) F_zf`.
fn coasting_acceleration(v: f64) -> f64 {
    let p = MODEL_TABLE;
    let w_mot = (v * p.i_g[2] * p.i_t / p.R).max(p.w_idle);
    let drag_torque = -34.9 - 0.04775 * w_mot;
    let v_kmh = 3.6 * v;
    let f_r = p.f_R0 + p.f_R1 * (v_kmh / 100.0) + p.f_R4 * (v_kmh / 100.0).powi(4);
    let axle_load_front = p.m * p.l_r * p.g / (p.l_f + p.l_r);
    let axle_load_rear = p.m * p.l_f * p.g / (p.l_f + p.l_r);
    let rear = p.i_g[2] * p.i_t * drag_torque / p.R - f_r * axle_load_rear;
    let front = -f_r * axle_load_front;
    let air = 0.5 * p.c_w * p.rho * p.A * v * v;
    (rear - air + front) / p.m
}

/// Speed and distance after coasting for `duration` from `v0`: RK4 on
/// `(x, v)` with 0.1 ms steps, whose error (~h^4) is far below 1e-10.
fn coast(v0: f64, duration: f64) -> (f64, f64) {
    let steps = 100_000;
    let h = duration / steps as f64;
    let f = |[_, v]: [f64; 2]| [v, coasting_acceleration(v)];
    let mut y = [0.0, v0];
    for _ in 0..steps {
        let k1 = f(y);
        let k2 = f([y[0] + h / 2.0 * k1[0], y[1] + h / 2.0 * k1[1]]);
        let k3 = f([y[0] + h / 2.0 * k2[0], y[1] + h / 2.0 * k2[1]]);
        let k4 = f([y[0] + h * k3[0], y[1] + h * k3[1]]);
        for i in 0..2 {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    (y[1], y[0])
}

#[test]
fn default_experiment_coasts_in_third_gear_from_20_to_about_12_m_per_s() {
    let mut slave = Slave::initialized("coasting");
    let h = crate::common::default_step_size();
    let duration = crate::common::default_stop_time() - crate::common::default_start_time();
    assert_eq!(
        (h, duration),
        (0.001, 10.0),
        "DefaultExperiment of docs/fmu.md"
    );
    let steps = (duration / h).round() as usize;
    slave.steps(steps, h);

    let (v_expected, x_expected) = coast(20.0, duration);
    let v = slave.real("v");
    assert!((11.0..13.0).contains(&v), "about 12 m/s, got {v}");
    assert_close("v(10 s)", v, v_expected, 1e-5, 0.0);
    assert_close("x(10 s)", slave.real("x"), x_expected, 1e-5, 0.0);
    for name in ["y", "beta", "psi", "w_z"] {
        assert_close(name, slave.real(name), 0.0, 0.0, 1e-12);
    }
    // Still in the regime where Gerdts's equations hold.
    let w_mot = slave.real("w_mot");
    assert!(w_mot > MODEL_TABLE.w_idle, "w_mot {w_mot} above idle");
    let p = MODEL_TABLE;
    assert_close("w_mot(10 s)", w_mot, v * p.i_g[2] * p.i_t / p.R, 1e-12, 0.0);
}

/// Inputs that use every force, for [`CORNERING`].
const ALL_INPUTS: Inputs = Inputs {
    delta: 0.05,
    F_B: 1200.0,
    phi: 0.4,
    gear: 2,
    v_wind: -3.0,
};

/// Outputs of a slave that starts in `start` and receives `inputs` after initialisation.
fn outputs_right_after_initialization(
    tyre: TyreModel,
    start: &State,
    inputs: &Inputs,
) -> (Slave, reference::Outputs) {
    let mut slave = Slave::instantiate("outputs");
    set_start_state(&mut slave, start);
    assert_eq!(slave.set_integer("tyreModel", tyre as i32), Status::Ok);
    slave.enter_initialization();
    slave.exit_initialization();
    set_inputs(&mut slave, inputs);
    let expected = reference::outputs(&MODEL_TABLE, start, inputs, tyre);
    (slave, expected)
}

fn assert_outputs_match(slave: &mut Slave, expected: &reference::Outputs) {
    for (name, value) in expected.named() {
        assert_close(name, slave.real(name), value, 1e-12, 1e-12);
    }
}

#[test]
fn outputs_follow_the_model_equations_for_the_current_state_and_inputs() {
    let (mut slave, expected) =
        outputs_right_after_initialization(TyreModel::Pacejka, &CORNERING, &ALL_INPUTS);
    // Outputs read before any step reflect the inputs set after initialisation.
    assert_outputs_match(&mut slave, &expected);
    assert_eq!(
        state_of(&mut slave),
        CORNERING.to_array(),
        "states unchanged"
    );
}

#[test]
fn tyre_model_1_selects_the_arctangent_lateral_force_law() {
    let (mut slave, expected) =
        outputs_right_after_initialization(TyreModel::AT, &CORNERING, &ALL_INPUTS);
    assert_outputs_match(&mut slave, &expected);
    let pacejka = reference::outputs(&MODEL_TABLE, &CORNERING, &ALL_INPUTS, TyreModel::Pacejka);
    assert!(
        (expected.F_sf - pacejka.F_sf).abs() > 10.0,
        "the two laws differ at this slip angle, so the test can tell them apart"
    );
}

#[test]
fn steering_input_changes_the_outputs_without_a_step() {
    let mut slave = Slave::initialized("feedthrough");
    assert_eq!(slave.real("F_sf"), 0.0, "no slip when driving straight");
    slave.set_reals(&[("delta", 0.1)]);
    let u = Inputs {
        delta: 0.1,
        ..Inputs::START
    };
    let expected = reference::outputs(&MODEL_TABLE, &State::START, &u, TyreModel::Pacejka);
    assert_outputs_match(&mut slave, &expected);
}

#[test]
fn steered_run_matches_an_independent_rk4_integration_of_equations_of_motion_i() {
    let inputs = Inputs {
        delta: 0.04,
        F_B: 0.0,
        phi: 0.3,
        gear: 3,
        v_wind: 1.5,
    };
    let mut slave = Slave::initialized("steered");
    set_inputs(&mut slave, &inputs);
    slave.steps(300, 0.01);

    let expected = reference::rk4(
        &MODEL_TABLE,
        State::START,
        &inputs,
        TyreModel::Pacejka,
        3.0,
        30_000,
    );
    // RK4 at 0.1 ms is exact to ~1e-12 here; the FMU's error is its own.
    assert_states_close(
        "after 3 s",
        state_of(&mut slave),
        expected.to_array(),
        SHORT_STEP_ALLOWANCE,
    );
    assert!(
        slave.real("psi") > 0.5,
        "the car really turned left: psi = {}",
        slave.real("psi")
    );
}

/// docs/model.md's parameters, each moved off its default by its own factor,
/// `1 +- (3 % + 0.4 % * k)` for the `k`-th parameter (alternating sign, and
/// a little further where that lands within 0.5 % of a value taken before),
/// so that two parameters with equal defaults (`c_w` and `c_y`, `C_f` and
/// `C_r`, `cAT2_f` and `cAT2_r`) differ and a parameter read in another's
/// place shows.
fn off_default_car() -> reference::Params {
    let mut taken: Vec<f64> = Vec::new();
    MODEL_TABLE.map(|_, default| {
        let k = taken.len();
        let sign = if k.is_multiple_of(2) { 1.0 } else { -1.0 };
        let mut shift = 0.03 + 0.004 * k as f64;
        let mut value = default * (1.0 + sign * shift);
        while taken.iter().any(|&t| alike(t, value)) {
            shift += 0.002;
            value = default * (1.0 + sign * shift);
        }
        taken.push(value);
        value
    })
}

/// Within 0.5 % of each other.
fn alike(a: f64, b: f64) -> bool {
    (a - b).abs() <= 0.005 * a.abs().max(b.abs())
}

#[test]
fn the_off_default_car_has_every_parameter_moved_and_no_two_alike() {
    let car = off_default_car().named();
    let defaults = MODEL_TABLE.named();
    for ((name, value), (_, default)) in car.iter().zip(&defaults) {
        assert!(
            ((value - default) / default).abs() >= 0.03 - 1e-12,
            "{name} = {value} is its default"
        );
    }
    for (i, (a, x)) in car.iter().enumerate() {
        for (b, y) in &car[i + 1..] {
            assert!(
                !alike(*x, *y),
                "{a} = {x} and {b} = {y} are alike: a swap would not show"
            );
        }
    }
}

#[test]
fn a_car_with_every_parameter_off_its_default_follows_the_reference() {
    // Every input acts (steering, brake, throttle, side wind) so that every
    // parameter of Gerdts's equations enters; the engine turns above idle
    // (w_idle enters as the output w_mot's lower bound only), and v stays far
    // above v_blend.
    let car = off_default_car();
    let inputs = ALL_INPUTS;
    for tyre in [TyreModel::AT, TyreModel::Pacejka] {
        let mut slave = Slave::instantiate("off-default car");
        slave.set_reals(&car.named());
        set_start_state(&mut slave, &CORNERING);
        assert_eq!(slave.set_integer("tyreModel", tyre as i32), Status::Ok);
        slave.enter_initialization();
        slave.exit_initialization();
        set_inputs(&mut slave, &inputs);
        // The outputs: the same formulas, to rounding.
        let outputs = reference::outputs(&car, &CORNERING, &inputs, tyre);
        assert_outputs_match(&mut slave, &outputs);

        slave.steps(300, 0.01);
        let expected = reference::rk4(&car, CORNERING, &inputs, tyre, 3.0, 30_000);
        let engine = expected.v * car.i_g(inputs.gear) * car.i_t / car.R;
        assert!(engine > car.w_idle && expected.v > 2.0 * car.v_blend);
        // RK4 at 0.1 ms is exact to ~1e-12 here; the FMU's error is its own.
        assert_states_close(
            &format!("off-default car, {tyre:?} tyres, after 3 s"),
            state_of(&mut slave),
            expected.to_array(),
            SHORT_STEP_ALLOWANCE,
        );
    }
}

/// The inputs on the `k`-th 100 ms interval: a slalom with throttle and a gust.
fn slalom_inputs(k: usize) -> Inputs {
    let t = k as f64 * 0.1;
    Inputs {
        delta: 0.04 * (2.0 * std::f64::consts::PI * t / 2.5).sin(),
        F_B: if (30..35).contains(&k) { 2000.0 } else { 0.0 },
        phi: 0.5,
        gear: if k < 25 { 3 } else { 4 },
        v_wind: if (10..20).contains(&k) { 4.0 } else { 0.0 },
    }
}

/// The slalom's state at 5 s by RK4 with 0.1 ms steps, interval by interval.
fn slalom_reference_at_5_s() -> [f64; 6] {
    let mut state = State::START;
    for k in 0..50 {
        let u = slalom_inputs(k);
        state = reference::rk4(&MODEL_TABLE, state, &u, TyreModel::Pacejka, 0.1, 1000);
    }
    state.to_array()
}

/// Runs the slalom to 5 s with `per_interval` communication steps per 100 ms.
fn slalom_state_at_5_s(per_interval: usize) -> [f64; 6] {
    let mut slave = Slave::initialized("slalom");
    let h = 0.1 / per_interval as f64;
    for k in 0..50 {
        set_inputs(&mut slave, &slalom_inputs(k));
        slave.steps(per_interval, h);
    }
    assert_close("time", slave.time(), 5.0, 1e-12, 0.0);
    state_of(&mut slave)
}

#[test]
fn state_at_5_s_does_not_depend_on_the_communication_step_size_beyond_the_tolerance() {
    let fine = slalom_state_at_5_s(100); // 1 ms
    let coarse = slalom_state_at_5_s(1); // 100 ms
    // Both runs integrate the same piecewise-constant inputs.
    let allowance = global_error_allowance();
    assert_states_close("1 ms vs 100 ms", fine, coarse, allowance);
    // And both are the trajectory of docs/model.md.
    let reference = slalom_reference_at_5_s();
    assert_states_close("1 ms vs RK4", fine, reference, SHORT_STEP_ALLOWANCE);
    assert_states_close("100 ms vs RK4", coarse, reference, allowance);
    assert!(fine[0] > 90.0, "the car drove: x = {}", fine[0]);
}

const MANOEUVRE: Inputs = Inputs {
    delta: 0.05,
    F_B: 0.0,
    phi: 0.5,
    gear: 3,
    v_wind: 2.0,
};

/// All outputs after each of `n` steps of 10 ms.
fn trajectory(slave: &mut Slave, n: usize) -> Vec<Vec<f64>> {
    (0..n)
        .map(|_| {
            slave.step(0.01);
            slave.outputs()
        })
        .collect()
}

fn assert_trajectories_bitwise_equal(expected: &[Vec<f64>], got: &[Vec<f64>]) {
    assert_eq!(expected.len(), got.len());
    for (i, (e, g)) in expected.iter().zip(got).enumerate() {
        assert_bitwise_equal(&format!("after step {}", i + 1), e, g);
    }
}

#[test]
fn restoring_a_saved_fmu_state_replays_the_same_steps_bitwise() {
    let mut slave = Slave::initialized("rollback");
    set_inputs(&mut slave, &MANOEUVRE);
    slave.steps(50, 0.01);
    let saved = slave.save_state();
    let first = trajectory(&mut slave, 40);

    // Change what the restore must undo: an input and the time.
    slave.set_reals(&[("delta", -0.3), ("phi", 0.0)]);
    slave.steps(5, 0.01);

    assert_eq!(slave.restore_state(&saved), Status::Ok);
    assert_eq!(slave.real("delta"), MANOEUVRE.delta, "input restored");
    assert_eq!(slave.real("phi"), MANOEUVRE.phi, "input restored");
    // Re-stepping starts at the saved communication point, inputs untouched.
    let second = trajectory(&mut slave, 40);
    assert_trajectories_bitwise_equal(&first, &second);
}

#[test]
fn serialized_fmu_state_continues_bitwise_identically_in_another_instance() {
    let mut a = Slave::initialized("A");
    set_inputs(&mut a, &MANOEUVRE);
    a.steps(50, 0.01);
    let saved = a.save_state();
    let bytes = a.serialize(&saved);
    assert!(!bytes.is_empty(), "a serialized state has content");

    // B differs in parameters, inputs and time before it takes A's state.
    let mut b = Slave::instantiate("B");
    b.set_reals(&[("m", 1500.0), ("v", 25.0)]);
    b.enter_initialization();
    b.exit_initialization();
    b.set_reals(&[("delta", -0.1)]);
    b.steps(7, 0.01);

    let restored = b.deserialize(&bytes, saved.time()).expect("deserialized");
    assert_eq!(b.restore_state(&restored), Status::Ok);
    assert_eq!(b.real("m"), MODEL_TABLE.m, "parameters come with the state");
    assert_bitwise_equal("right after the restore", &a.outputs(), &b.outputs());

    let from_a = trajectory(&mut a, 40);
    let from_b = trajectory(&mut b, 40);
    assert_trajectories_bitwise_equal(&from_a, &from_b);
}

#[test]
fn reset_returns_to_the_start_values_and_the_rerun_is_bitwise_identical() {
    let mut fresh = Slave::initialized("fresh");
    set_inputs(&mut fresh, &MANOEUVRE);
    let reference_run = trajectory(&mut fresh, 30);

    let mut reused = Slave::instantiate("reused");
    reused.set_reals(&[("m", 2000.0), ("v", 5.0)]);
    reused.enter_initialization();
    reused.exit_initialization();
    reused.set_reals(&[("delta", -0.2), ("phi", 1.0)]);
    reused.steps(20, 0.01);

    assert_eq!(reused.reset(), Status::Ok);
    reused.enter_initialization();
    assert_eq!(
        reused.real("m"),
        MODEL_TABLE.m,
        "parameter back to its start value"
    );
    assert_eq!(reused.real("v"), 20.0, "state back to its start value");
    assert_eq!(reused.real("delta"), 0.0, "input back to its start value");
    reused.exit_initialization();
    set_inputs(&mut reused, &MANOEUVRE);
    let rerun = trajectory(&mut reused, 30);
    assert_trajectories_bitwise_equal(&reference_run, &rerun);
}

/// All outputs after 1 s of 1 ms steps with steering angle `delta`.
fn one_second_with_steering(name: &str, delta: f64) -> Vec<f64> {
    let mut slave = Slave::initialized(name);
    set_inputs(&mut slave, &Inputs { delta, ..MANOEUVRE });
    slave.steps(1000, 0.001);
    slave.outputs()
}

#[test]
fn instances_in_parallel_threads_compute_the_same_as_one_at_a_time() {
    let deltas = [-0.05, 0.0, 0.02, 0.05];
    let sequential: Vec<Vec<f64>> = deltas
        .iter()
        .map(|&d| one_second_with_steering("sequential", d))
        .collect();
    let parallel: Vec<Vec<f64>> = std::thread::scope(|scope| {
        let handles: Vec<_> = deltas
            .iter()
            .map(|&d| scope.spawn(move || one_second_with_steering("parallel", d)))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (i, (s, p)) in sequential.iter().zip(&parallel).enumerate() {
        assert_bitwise_equal(&format!("delta = {}", deltas[i]), s, p);
    }
    assert_ne!(
        sequential[0], sequential[3],
        "different inputs give different outputs"
    );
    assert_eq!(output_names().len(), 17, "6 states and 11 further outputs");
}

/// The inputs each output depends on according to `ModelStructure/Outputs`.
fn declared_dependencies(output: &str) -> Vec<&'static str> {
    let variables: Vec<_> = crate::common::model().get_model_variables().collect();
    let unknown = crate::common::model()
        .model_structure
        .outputs
        .unknowns
        .iter()
        .find(|u| variables[u.index as usize - 1].name == output)
        .unwrap_or_else(|| panic!("{output} is not listed in ModelStructure/Outputs"));
    unknown
        .dependencies
        .iter()
        .map(|&i| variables[i as usize - 1].name.as_str())
        .collect()
}

#[test]
fn every_output_that_reacts_to_an_input_declares_that_dependency() {
    let changes: [(&str, Inputs); 5] = [
        (
            "delta",
            Inputs {
                delta: 0.07,
                ..ALL_INPUTS
            },
        ),
        (
            "F_B",
            Inputs {
                F_B: 1500.0,
                ..ALL_INPUTS
            },
        ),
        (
            "phi",
            Inputs {
                phi: 0.6,
                ..ALL_INPUTS
            },
        ),
        (
            "v_wind",
            Inputs {
                v_wind: -1.0,
                ..ALL_INPUTS
            },
        ),
        (
            "gear",
            Inputs {
                gear: 3,
                ..ALL_INPUTS
            },
        ),
    ];
    let names = output_names();
    for (input, changed) in changes {
        let (mut slave, _) =
            outputs_right_after_initialization(TyreModel::Pacejka, &CORNERING, &ALL_INPUTS);
        let before = slave.outputs();
        set_inputs(&mut slave, &changed);
        let after = slave.outputs();
        for ((name, b), a) in names.iter().zip(&before).zip(&after) {
            if a != b {
                assert!(
                    declared_dependencies(name).contains(&input),
                    "{name} changes with {input} ({b} -> {a}) but does not declare it"
                );
            }
        }
        assert_ne!(before, after, "{input} changes some output");
    }
}

#[test]
fn model_description_declares_the_capabilities_these_tests_rely_on() {
    let cs = crate::common::model()
        .co_simulation
        .as_ref()
        .expect("a CoSimulation element");
    assert_eq!(cs.model_identifier, "SingleTrack");
    assert_eq!(cs.can_handle_variable_communication_step_size, Some(true));
    assert_eq!(cs.can_get_and_set_fmu_state, Some(true));
    assert_eq!(cs.can_serialize_fmu_state, Some(true));
    assert_eq!(cs.can_be_instantiated_only_once_per_process, Some(false));
    assert_eq!(cs.needs_execution_tool, Some(false));
    assert_eq!(crate::common::default_tolerance(), 1e-6);
}
