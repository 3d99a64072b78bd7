//! The packaged FMU driven through the `fmi` crate's importer as a Model
//! Exchange model: the test plays the importer's solver, a fixed-step
//! classical RK4 over `fmi2GetDerivatives`, and handles the events itself.
//! What it must give: the Co-Simulation trajectory, the hand-computed slope
//! of docs/model.md, a stop that holds the car exactly at rest until the drive
//! pulls it away, FMU states that restore time, states and mode, and
//! directional derivatives that are the slopes of what they differentiate.

use std::sync::Arc;

use crate::common::reference::{self, Inputs, MODEL_TABLE, TyreModel};
use crate::common::{CORNERING, Integrated, STATES, Slave, Status, assert_close, model, vr};
use fmi::EventFlags;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{Common, FmuState, InstanceME, ModelExchange};
use fmi::fmi2::schema::ScalarVariableElement;
use fmi::traits::FmiStatus;

/// The nominal of each state (docs/fmu.md): the scale of each state's errors.
const NOMINALS: [f64; 6] = [1.0, 1.0, 10.0, 0.1, 0.1, 0.1];

/// One Model Exchange instance and the import it came from.
pub(crate) struct Model {
    // Declared before `_import`, so dropped (and its library unloaded)
    // before the unpacked FMU is deleted.
    instance: InstanceME,
    _import: Arc<Fmi2Import>,
}

impl Model {
    /// A freshly instantiated model (FMI state `instantiated`).
    fn instantiate(name: &str) -> Model {
        let import = crate::common::import();
        let instance = import
            .instantiate_me(name, false, true)
            .unwrap_or_else(|e| panic!("fmi2Instantiate of {name:?} for Model Exchange: {e}"));
        Model {
            instance,
            _import: import,
        }
    }

    /// Initialised with the DefaultExperiment and the given start values or
    /// inputs, its first event iteration done: in continuous-time mode at
    /// the start time.
    pub(crate) fn simulating(name: &str, start: &[(&str, f64)]) -> Model {
        let mut model = Model::instantiate(name);
        let (tolerance, t0) = (
            crate::common::default_tolerance(),
            crate::common::default_start_time(),
        );
        let status: Status = model
            .instance
            .setup_experiment(Some(tolerance), t0, None)
            .into();
        assert_eq!(status, Status::Ok, "fmi2SetupExperiment");
        let status: Status = model.instance.enter_initialization_mode().into();
        assert_eq!(status, Status::Ok, "fmi2EnterInitializationMode");
        for &(name, value) in start {
            assert_eq!(model.set(name, value), Status::Ok, "{name} = {value}");
        }
        let status: Status = model.instance.exit_initialization_mode().into();
        assert_eq!(status, Status::Ok, "fmi2ExitInitializationMode");
        let flags = model.event_iteration();
        assert!(!flags.values_of_continuous_states_changed, "{flags:?}");
        model.enter_continuous_time_mode();
        model
    }

    /// Sets a Real or an Integer variable by name.
    pub(crate) fn set(&mut self, name: &str, value: f64) -> Status {
        if crate::common::is_real(name) {
            self.instance.set_real(&[vr(name)], &[value]).into()
        } else {
            self.instance
                .set_integer(&[vr(name)], &[value as i32])
                .into()
        }
    }

    fn real(&mut self, name: &str) -> f64 {
        let mut value = [f64::NAN];
        let status: Status = self.instance.get_real(&[vr(name)], &mut value).into();
        assert_eq!(status, Status::Ok, "fmi2GetReal of {name}");
        value[0]
    }

    fn states(&mut self) -> [f64; 6] {
        let mut x = [f64::NAN; 6];
        let status: Status = self.instance.get_continuous_states(&mut x).into();
        assert_eq!(status, Status::Ok, "fmi2GetContinuousStates");
        x
    }

    fn set_states(&mut self, x: &[f64; 6]) {
        let status: Status = self.instance.set_continuous_states(x).into();
        assert_eq!(status, Status::Ok, "fmi2SetContinuousStates({x:?})");
    }

    fn set_time(&mut self, t: f64) {
        let status: Status = ModelExchange::set_time(&mut self.instance, t).into();
        assert_eq!(status, Status::Ok, "fmi2SetTime({t})");
    }

    fn derivatives(&mut self) -> [f64; 6] {
        let mut dx = [f64::NAN; 6];
        let status: Status = self.instance.get_derivatives(&mut dx).into();
        assert_eq!(status, Status::Ok, "fmi2GetDerivatives");
        dx
    }

    /// The first event indicator, the mode's: where the car stops or pulls
    /// away (the second, `cos(beta)`, is the heading's).
    fn event_indicator(&mut self) -> f64 {
        let mut z = [f64::NAN; 2];
        let computed = self.instance.get_event_indicators(&mut z);
        assert!(
            matches!(computed, Ok(true)),
            "fmi2GetEventIndicators: {computed:?}"
        );
        z[0]
    }

    fn enter_event_mode(&mut self) {
        let status: Status = ModelExchange::enter_event_mode(&mut self.instance).into();
        assert_eq!(status, Status::Ok, "fmi2EnterEventMode");
    }

    /// `fmi2NewDiscreteStates`, which must settle the mode in one call.
    fn event_iteration(&mut self) -> EventFlags {
        let mut flags = EventFlags::default();
        let status: Status = self.instance.new_discrete_states(&mut flags).into();
        assert_eq!(status, Status::Ok, "fmi2NewDiscreteStates");
        assert!(
            !flags.discrete_states_need_update
                && !flags.terminate_simulation
                && !flags.nominals_of_continuous_states_changed
                && flags.next_event_time.is_none(),
            "{flags:?}"
        );
        flags
    }

    fn enter_continuous_time_mode(&mut self) {
        let status: Status = ModelExchange::enter_continuous_time_mode(&mut self.instance).into();
        assert_eq!(status, Status::Ok, "fmi2EnterContinuousTimeMode");
    }

    fn save(&mut self) -> FmuState {
        self.instance
            .get_fmu_state()
            .unwrap_or_else(|e| panic!("fmi2GetFMUstate: {e}"))
    }

    fn serialize(&mut self, state: &FmuState) -> Vec<u8> {
        self.instance
            .serialize_fmu_state(state)
            .unwrap_or_else(|e| panic!("fmi2SerializeFMUstate: {e}"))
    }

    /// The instance as it is now, serialized: equal bytes are an equal instance.
    fn snapshot(&mut self) -> Vec<u8> {
        let state = self.save();
        self.serialize(&state)
    }

    /// d(unknown)/d(known) by `fmi2GetDirectionalDerivative` with seed 1,
    /// which must succeed.
    fn directional_derivative(&mut self, unknown: &str, known: &str) -> f64 {
        crate::common::directional_derivative(&self.instance, unknown, known)
    }
}

impl Integrated for Model {
    fn states(&mut self) -> [f64; 6] {
        Model::states(self)
    }

    fn set_time(&mut self, t: f64) {
        Model::set_time(self, t);
    }

    fn set_states(&mut self, x: &[f64; 6]) {
        Model::set_states(self, x);
    }

    fn derivatives(&mut self) -> [f64; 6] {
        Model::derivatives(self)
    }

    fn completed_integrator_step(&mut self) -> (bool, bool) {
        let (mut enter_event_mode, mut terminate) = (true, true);
        let status: Status = self
            .instance
            .completed_integrator_step(true, &mut enter_event_mode, &mut terminate)
            .into();
        assert_eq!(status, Status::Ok, "fmi2CompletedIntegratorStep");
        (enter_event_mode, terminate)
    }
}

/// The names of the continuous states in the order of `ModelStructure/Derivatives`.
fn continuous_states() -> Vec<&'static str> {
    let variables: Vec<_> = model().get_model_variables().collect();
    model()
        .model_structure
        .derivatives
        .unknowns
        .iter()
        .map(
            |unknown| match &variables[unknown.index as usize - 1].elem {
                ScalarVariableElement::Real(real) => {
                    let state = real.derivative.expect("a state derivative names its state");
                    variables[state as usize - 1].name.as_str()
                }
                _ => panic!("a state derivative is a Real"),
            },
        )
        .collect()
}

/// Coasting straight in third gear from 20 m/s, by hand from docs/model.md:
/// `v' = (F_lr - F_Ax + F_lf) / m`, with the engine's drag torque `f3` at
/// `w_mot = v*i_g3*i_t/R`, rolling resistance on both axles and air drag.
fn coasting_acceleration_at_20_m_per_s() -> f64 {
    let w_mot = 20.0 * 1.33 * 3.91 / 0.302;
    let wheel_force = 1.33 * 3.91 * (-34.9 - 0.04775 * w_mot) / 0.302;
    // f_R(V) at V = 72 km/h; the axle loads add up to m*g.
    let f_r = 0.009 + 0.002 * 0.72 + 0.0003 * 0.72_f64.powi(4);
    let rolling = f_r * 1239.0 * 9.81;
    let drag = 0.5 * 0.3 * 1.249512 * 1.4378946874 * 20.0 * 20.0;
    (wheel_force - rolling - drag) / 1239.0
}

#[test]
fn the_continuous_states_are_x_y_v_beta_psi_w_z_and_their_derivatives_are_readable() {
    assert_eq!(continuous_states(), STATES);
    let mut m = Model::simulating("derivatives by name", &[("delta", 0.03), ("phi", 0.4)]);
    let dx = m.derivatives();
    for (name, value) in STATES.iter().zip(dx) {
        let by_name = m.real(&format!("der({name})"));
        assert_eq!(by_name.to_bits(), value.to_bits(), "der({name})");
    }
}

#[test]
fn at_the_start_get_derivatives_is_the_hand_computed_coasting_slope() {
    let v_dot = coasting_acceleration_at_20_m_per_s();
    // docs/model.md's figures give -0.903797447932 m/s2 (12 digits).
    assert_close("v' by hand", v_dot, -0.903797447932, 1e-12, 0.0);
    let mut m = Model::simulating("coasting slope", &[]);
    let dx = m.derivatives();
    // x' = v cos(psi - beta) = 20 m/s exactly; nothing turns.
    assert_eq!(dx[0], 20.0, "x'");
    assert_close("v'", dx[2], v_dot, 1e-12, 0.0);
    for i in [1, 3, 4, 5] {
        assert_eq!(dx[i], 0.0, "{}'", STATES[i]);
    }
    // Rolling at 20 m/s, the event indicator is the speed.
    assert_eq!(m.event_indicator(), 20.0);
}

/// Inputs that use every force, for [`CORNERING`].
const CORNERING_INPUTS: Inputs = Inputs {
    delta: 0.03,
    F_B: 800.0,
    phi: 0.3,
    gear: 2,
    v_wind: 4.0,
};

/// The continuous inputs of [`CORNERING_INPUTS`], each with the scale of its
/// changes: the step of a central difference and the tolerance of a slope.
const CONTINUOUS_INPUTS: [(&str, f64, f64); 4] = [
    ("delta", CORNERING_INPUTS.delta, 0.1),
    ("F_B", CORNERING_INPUTS.F_B, 1000.0),
    ("phi", CORNERING_INPUTS.phi, 0.1),
    ("v_wind", CORNERING_INPUTS.v_wind, 1.0),
];

/// The cornering state and inputs as start values.
fn cornering_start() -> Vec<(&'static str, f64)> {
    let u = CORNERING_INPUTS;
    let mut start: Vec<(&str, f64)> = STATES.into_iter().zip(CORNERING.to_array()).collect();
    start.extend([
        ("delta", u.delta),
        ("F_B", u.F_B),
        ("phi", u.phi),
        ("v_wind", u.v_wind),
        ("gear", f64::from(u.gear)),
    ]);
    start
}

#[test]
fn in_a_turn_get_derivatives_is_equations_of_motion_i() {
    let mut m = Model::simulating("cornering slope", &cornering_start());
    let dx = m.derivatives();
    let expected = reference::derivatives(
        &MODEL_TABLE,
        &CORNERING,
        &CORNERING_INPUTS,
        TyreModel::Pacejka,
    );
    // The same formulas evaluated in another order: agreement to rounding,
    // relative to each derivative's scale (its state's nominal per second).
    for i in 0..6 {
        assert_close(
            &format!("{}'", STATES[i]),
            dx[i],
            expected[i],
            1e-12,
            1e-12 * NOMINALS[i],
        );
    }
}

/// The states after the default experiment (10 s coasting from 20 m/s in
/// third gear) with RK4 steps of `h` over `fmi2GetDerivatives`.
fn default_experiment_by_rk4(h: f64) -> [f64; 6] {
    let duration = crate::common::default_stop_time() - crate::common::default_start_time();
    let steps = (duration / h).round() as usize;
    let mut m = Model::simulating(&format!("RK4 at {h} s"), &[]);
    m.rk4(crate::common::default_start_time(), h, steps);
    // The car coasts at about 12 m/s: no event on the way.
    assert!(m.event_indicator() > 11.0);
    m.states()
}

#[test]
fn rk4_over_get_derivatives_reproduces_the_co_simulation_run_of_the_default_experiment() {
    let h = crate::common::default_step_size();
    assert_eq!(h, 0.001, "DefaultExperiment stepSize");
    let started = std::time::Instant::now();
    let me = default_experiment_by_rk4(h);
    let took = started.elapsed();

    // RK4's global error is O(h^4): halving the step size to 0.5 ms cuts it
    // 16-fold, so the difference of the two runs is 15/16 of the error at 1 ms.
    let finer = default_experiment_by_rk4(h / 2.0);
    let rk4_error = (me[2] - finer[2]).abs() * 16.0 / 15.0;

    let mut slave = Slave::initialized("coasting");
    let duration = crate::common::default_stop_time() - crate::common::default_start_time();
    slave.steps((duration / h).round() as usize, h);
    let cs: [f64; 6] = slave.reals(&STATES).try_into().expect("six states");
    println!(
        "v(10 s): Model Exchange with RK4 at 1 ms {:.15}, Co-Simulation {:.15}, relative \
         difference {:.1e}; RK4's own error at 1 ms, by step halving, {rk4_error:.1e} m/s; \
         10 000 RK4 steps over the FMI calls in {took:.2?}",
        me[2],
        cs[2],
        (me[2] - cs[2]).abs() / cs[2]
    );
    // v(10 s) of the Co-Simulation run, 11.797011171191... to 12 decimals.
    assert_close("v(10 s)", me[2], 11.797011171191, 1e-12, 0.0);
    assert!(
        rk4_error < 1e-12 * cs[2],
        "RK4 at 1 ms is off by {rk4_error:e} m/s"
    );
    assert_close("v(10 s)", me[2], cs[2], 1e-9, 0.0);
    assert_close("x(10 s)", me[0], cs[0], 1e-9, 0.0);
    for i in [1, 3, 4, 5] {
        assert_eq!((me[i], cs[i]), (0.0, 0.0), "{}", STATES[i]);
    }
}

#[test]
fn a_braked_car_stops_at_an_event_stays_exactly_at_rest_and_pulls_away_with_throttle() {
    let h = 1e-3;
    let start = [("v", 5.0), ("F_B", 6000.0)];
    let mut m = Model::simulating("braking", &start);
    let (mut t, mut steps) = (0.0, 0usize);
    let mut z = m.event_indicator();
    assert_eq!(z, 5.0, "rolling: the indicator is the speed");
    // The importer's event detection: a sign change of the indicator at
    // the end of a step.
    while z > 0.0 {
        m.rk4_step(t, h);
        t += h;
        steps += 1;
        z = m.event_indicator();
        assert!(steps < 5000, "no stop within 5 s: v = {}", m.states()[2]);
    }
    let overshoot = m.states()[2];
    assert!(
        overshoot < 0.0,
        "the step past the stop ends below 0: {overshoot}"
    );
    m.enter_event_mode();
    let flags = m.event_iteration();
    assert!(
        flags.values_of_continuous_states_changed,
        "v = {overshoot} was reset: {flags:?}"
    );
    let stopped = m.states();
    assert_eq!(stopped[2], 0.0, "v is 0 exactly");
    let z = m.event_indicator();
    assert!(z < 0.0, "held at rest, the indicator is negative: {z}");
    let dx = m.derivatives();
    assert_eq!((dx[0], dx[1], dx[2]), (0.0, 0.0, 0.0), "at rest: {dx:?}");

    // Where Co-Simulation stops the same car: within the step the event
    // was detected in.
    let mut slave = Slave::instantiate("braking");
    slave.enter_initialization();
    slave.set_reals(&start);
    slave.exit_initialization();
    let mut cs_steps = 0;
    while slave.real("v") > 0.0 {
        slave.step(h);
        cs_steps += 1;
    }
    println!(
        "braked from 5 m/s: Model Exchange detects the stop after {steps} RK4 steps of 1 ms \
         (overshoot v = {overshoot:.3e} m/s), Co-Simulation is at rest after {cs_steps} steps"
    );
    assert!(
        steps.abs_diff(cs_steps) <= 1,
        "Model Exchange {steps}, Co-Simulation {cs_steps}"
    );

    // Half a second at rest: nothing moves, no event.
    m.enter_continuous_time_mode();
    t = m.rk4(t, h, 500);
    let still = m.states();
    assert_eq!(&still[..3], &stopped[..3], "x, y and v held bitwise");
    assert!(m.event_indicator() < 0.0);

    // Brake off, full throttle in first gear: the drive overcomes what holds
    // the car, at the event the importer makes for the new inputs.
    m.enter_event_mode();
    for (name, value) in [("F_B", 0.0), ("phi", 1.0), ("gear", 1.0)] {
        assert_eq!(m.set(name, value), Status::Ok, "{name} = {value}");
    }
    let flags = m.event_iteration();
    assert!(!flags.values_of_continuous_states_changed, "{flags:?}");
    let z = m.event_indicator();
    assert!(z > 0.0, "pulling away, the indicator is positive: {z}");
    assert!(m.derivatives()[2] > 0.0, "v' > 0 at rest");
    m.enter_continuous_time_mode();
    m.rk4(t, h, 500);
    let v = m.states()[2];
    assert!(v > 1.0, "after 0.5 s of full throttle v = {v}");
    assert!(m.event_indicator() > 0.0);
}

#[test]
fn fmu_states_in_continuous_time_mode_restore_time_states_and_mode_bitwise() {
    let h = 1e-3;
    let mut m = Model::simulating("saved", &cornering_start());
    let t = m.rk4(0.0, h, 200);
    let saved = m.save();
    let (at_save, x_saved, dx_saved) = (m.snapshot(), m.states(), m.derivatives());
    let bytes = m.serialize(&saved);
    assert_eq!(bytes, at_save);

    // Go on, then back: the serialized instance is the same bytes again,
    // so time, states, inputs and mode are.
    m.rk4(t, h, 100);
    assert_ne!(m.states(), x_saved);
    let status: Status = m.instance.set_fmu_state(&saved).ok().into();
    assert_eq!(status, Status::Ok, "fmi2SetFMUstate");
    assert_eq!(m.snapshot(), at_save, "restored bitwise");
    assert_eq!(m.states().map(f64::to_bits), x_saved.map(f64::to_bits));
    assert_eq!(
        m.derivatives().map(f64::to_bits),
        dx_saved.map(f64::to_bits)
    );

    // The serialized state moves to another instance, which is then in
    // continuous-time mode too (fmi2SetContinuousStates is allowed there
    // only) and integrates on bitwise alike.
    let mut other = Model::instantiate("restored");
    let moved = other
        .instance
        .deserialize_fmu_state(&bytes)
        .unwrap_or_else(|e| panic!("fmi2DeSerializeFMUstate: {e}"));
    let status: Status = other.instance.set_fmu_state(&moved).ok().into();
    assert_eq!(status, Status::Ok);
    assert_eq!(other.snapshot(), at_save);
    let mut flags = EventFlags::default();
    let status: Status = other.instance.new_discrete_states(&mut flags).into();
    assert_eq!(status, Status::Error, "event mode only: refused");
    other.rk4(t, h, 100);
    m.rk4(t, h, 100);
    assert_eq!(
        other.states().map(f64::to_bits),
        m.states().map(f64::to_bits)
    );

    // A Co-Simulation state in step complete is no state of Model Exchange.
    let mut slave = Slave::initialized("step complete");
    slave.step(0.1);
    let cs_state = slave.save_state();
    let cs_bytes = slave.serialize(&cs_state);
    let refused = other.instance.deserialize_fmu_state(&cs_bytes).err();
    assert_eq!(refused.map(|e| Err(e).into()), Some(Status::Error));
}

#[test]
fn a_saved_stopped_car_is_restored_stopped() {
    let mut m = Model::simulating("parked", &[("v", 0.0), ("F_B", 2000.0)]);
    assert!(m.event_indicator() < 0.0, "held by the brake");
    let bytes = {
        let state = m.save();
        m.serialize(&state)
    };
    let mut other = Model::instantiate("parked again");
    let state = other
        .instance
        .deserialize_fmu_state(&bytes)
        .unwrap_or_else(|e| panic!("fmi2DeSerializeFMUstate: {e}"));
    let status: Status = other.instance.set_fmu_state(&state).ok().into();
    assert_eq!(status, Status::Ok);
    assert_eq!(
        other.event_indicator().to_bits(),
        m.event_indicator().to_bits()
    );
    // Stopped until an event says otherwise, wherever the solver puts the
    // lateral states: x, y and v do not move.
    other.set_states(&[0.0, 0.0, 0.0, 0.01, 0.0, 0.05]);
    let dx = other.derivatives();
    assert_eq!((dx[0], dx[1], dx[2]), (0.0, 0.0, 0.0), "{dx:?}");
    assert!(other.event_indicator() < 0.0);
}

/// `|got - expected| <= rel * (|expected| + scale)`, with a message.
fn assert_agrees(what: &str, got: f64, expected: f64, rel: f64, scale: f64) -> f64 {
    let deviation = (got - expected).abs() / (expected.abs() + scale);
    assert!(
        deviation <= rel,
        "{what}: {got:e} vs {expected:e}, relative deviation {deviation:.1e}"
    );
    deviation
}

/// The central-difference step for a known of value `value` and scale `scale`:
/// 1e-6 of it. The difference quotient's truncation error is of order
/// (1e-6)^2 of the slope, its round-off of order 1e-16 / 1e-6 = 1e-10 of the
/// values differenced: both far below the 1e-6 the tests demand (measured:
/// below 1e-9).
fn fd_step(value: f64, scale: f64) -> f64 {
    1e-6 * value.abs().max(scale)
}

#[test]
fn in_model_exchange_directional_derivatives_are_central_differences_of_get_derivatives() {
    let mut m = Model::simulating("jacobian", &cornering_start());
    let x0 = m.states();
    let derivative_names: Vec<String> = STATES.iter().map(|s| format!("der({s})")).collect();
    let mut worst = 0.0f64;
    let mut columns = 0;
    // The states as knowns.
    for (k, state) in STATES.iter().enumerate() {
        let step = fd_step(x0[k], NOMINALS[k]);
        let mut shifted = |sign: f64| {
            let mut x = x0;
            x[k] += sign * step;
            m.set_states(&x);
            m.derivatives()
        };
        let (up, down) = (shifted(1.0), shifted(-1.0));
        m.set_states(&x0);
        let slopes: [f64; 6] = std::array::from_fn(|i| (up[i] - down[i]) / (2.0 * step));
        for i in 0..6 {
            let exact = m.directional_derivative(&derivative_names[i], state);
            // Scale: the derivative's nominal per second over the state's nominal.
            let scale = NOMINALS[i] / NOMINALS[k];
            let what = format!("d {} / d {state}", derivative_names[i]);
            worst = worst.max(assert_agrees(&what, exact, slopes[i], 1e-6, scale));
        }
        columns += 1;
    }
    // The continuous inputs as knowns, set in continuous-time mode.
    for (input, value, scale) in CONTINUOUS_INPUTS {
        let step = fd_step(value, scale);
        let mut shifted = |at: f64| {
            assert_eq!(m.set(input, at), Status::Ok, "{input} = {at}");
            m.derivatives()
        };
        let (up, down) = (shifted(value + step), shifted(value - step));
        assert_eq!(m.set(input, value), Status::Ok);
        for i in 0..6 {
            let slope = (up[i] - down[i]) / (2.0 * step);
            let exact = m.directional_derivative(&derivative_names[i], input);
            let what = format!("d {} / d {input}", derivative_names[i]);
            worst = worst.max(assert_agrees(
                &what,
                exact,
                slope,
                1e-6,
                NOMINALS[i] / scale,
            ));
        }
        columns += 1;
    }
    println!(
        "Model Exchange Jacobian: {columns} columns of 6, largest deviation from central \
         differences {worst:.1e} (relative to |slope| + scale)"
    );
    assert_eq!(columns, 10);
}

#[test]
fn in_co_simulation_directional_derivatives_are_central_differences_of_the_outputs() {
    let mut slave = Slave::instantiate("jacobian");
    slave.enter_initialization();
    for (name, value) in cornering_start() {
        let status = if crate::common::is_real(name) {
            slave.set_real(name, value)
        } else {
            slave.set_integer(name, value as i32)
        };
        assert_eq!(status, Status::Ok, "{name} = {value}");
    }
    slave.exit_initialization();
    slave.step(0.05);
    // The knowns of Co-Simulation are the inputs; at a communication point
    // the states do not move with them (their derivatives by an input are 0),
    // the other outputs do, through direct feed-through.
    let outputs = crate::common::output_names();
    let mut worst = 0.0f64;
    for (input, value, scale) in CONTINUOUS_INPUTS {
        let step = fd_step(value, scale);
        let mut shifted = |at: f64| {
            assert_eq!(slave.set_real(input, at), Status::Ok, "{input} = {at}");
            slave.outputs()
        };
        let (up, down) = (shifted(value + step), shifted(value - step));
        assert_eq!(slave.set_real(input, value), Status::Ok);
        let base = slave.outputs();
        for (j, output) in outputs.iter().enumerate() {
            let slope = (up[j] - down[j]) / (2.0 * step);
            let exact = slave.directional_derivative(output, input);
            // Scale: the output's size (at least 1) per the input's scale.
            let what = format!("d {output} / d {input}");
            worst = worst.max(assert_agrees(
                &what,
                exact,
                slope,
                1e-6,
                base[j].abs().max(1.0) / scale,
            ));
        }
    }
    println!(
        "Co-Simulation Jacobian: 4 inputs x {} outputs, largest deviation from central \
         differences {worst:.1e}",
        outputs.len()
    );
}
