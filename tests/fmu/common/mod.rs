//! Harness for the integration tests that drive the packaged `SingleTrack.fmu`
//! as a Co-Simulation slave through the `fmi` crate's importer, the way a
//! co-simulation master would.
//!
//! The FMU is taken from `$SINGLETRACK_FMU`, or else from
//! `target/fmu/SingleTrack.fmu`, which `cargo xtask fmu` builds. Variables are
//! addressed by the names of the model description inside that archive, so the
//! tests never repeat a value reference by hand.

// Each test binary compiles this module and uses a different part of it.
#![allow(dead_code)]

pub mod reference;

use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock, PoisonError, Weak};

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, FmuState, InstanceCS};
use fmi::fmi2::schema::{Causality, Fmi2ModelDescription, ScalarVariableElement};
use fmi::fmi2::{Fmi2Error, Fmi2Res};
use fmi::traits::{FmiImport, FmiStatus};

/// The status an FMI 2.0 function returned, in a form tests can compare.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok,
    Warning,
    Pending,
    Discard,
    Error,
    Fatal,
}

impl From<Result<Fmi2Res, Fmi2Error>> for Status {
    fn from(result: Result<Fmi2Res, Fmi2Error>) -> Self {
        match result {
            Ok(Fmi2Res::OK) => Status::Ok,
            Ok(Fmi2Res::Warning) => Status::Warning,
            Ok(Fmi2Res::Pending) => Status::Pending,
            Err(Fmi2Error::Discard) => Status::Discard,
            Err(Fmi2Error::Error) => Status::Error,
            Err(Fmi2Error::Fatal) => Status::Fatal,
            Err(other) => panic!("not an fmi2Status: {other}"),
        }
    }
}

/// Where the packaged FMU is: `$SINGLETRACK_FMU`, else `target/fmu/SingleTrack.fmu`.
pub fn fmu_path() -> PathBuf {
    match std::env::var_os("SINGLETRACK_FMU") {
        Some(path) => PathBuf::from(path),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/fmu/SingleTrack.fmu"),
    }
}

/// Unpacks the FMU into a fresh temporary directory, removed when dropped.
fn unpack() -> Fmi2Import {
    let path = fmu_path();
    assert!(
        path.is_file(),
        "no FMU at {}: run `cargo xtask fmu` first (or set SINGLETRACK_FMU)",
        path.display()
    );
    fmi::import::from_path(&path)
        .unwrap_or_else(|e| panic!("cannot import {}: {e}", path.display()))
}

/// The unpacked FMU, shared by all slaves alive at the same time. It is
/// unpacked again once all have gone, so no temporary directory outlives
/// the tests (a `static` import would never be dropped).
pub fn import() -> Arc<Fmi2Import> {
    static SHARED: Mutex<Weak<Fmi2Import>> = Mutex::new(Weak::new());
    let mut shared = SHARED.lock().unwrap_or_else(PoisonError::into_inner);
    shared.upgrade().unwrap_or_else(|| {
        let import = Arc::new(unpack());
        *shared = Arc::downgrade(&import);
        import
    })
}

/// The model description inside the packaged FMU, parsed by the `fmi` crate.
pub fn model() -> &'static Fmi2ModelDescription {
    static MODEL: OnceLock<Fmi2ModelDescription> = OnceLock::new();
    MODEL.get_or_init(|| {
        let import = import();
        let xml = std::fs::read_to_string(import.archive_path().join("modelDescription.xml"))
            .expect("modelDescription.xml in the FMU");
        xml.parse()
            .unwrap_or_else(|e| panic!("the fmi crate rejects modelDescription.xml: {e}"))
    })
}

/// The value reference of the variable called `name` in the model description.
pub fn vr(name: &str) -> u32 {
    model()
        .model_variable_by_name(name)
        .unwrap_or_else(|_| panic!("the model description has no variable {name:?}"))
        .value_reference
}

/// True if `name` is a Real variable in the model description.
pub fn is_real(name: &str) -> bool {
    matches!(
        model().model_variable_by_name(name).map(|v| &v.elem),
        Ok(ScalarVariableElement::Real(_))
    )
}

/// The names of all outputs (the states exposed as outputs included), in the
/// order of the model description.
pub fn output_names() -> Vec<&'static str> {
    model()
        .get_model_variables()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| v.name.as_str())
        .collect()
}

/// The names of the continuous states, which the FMU exposes as outputs.
pub const STATES: [&str; 6] = ["x", "y", "v", "beta", "psi", "w_z"];

/// A state away from straight running, in which every force acts.
pub const CORNERING: reference::State = reference::State {
    x: 3.0,
    y: -2.0,
    v: 15.0,
    beta: 0.02,
    psi: 0.3,
    w_z: 0.1,
};

/// One instance of the FMU, driven as a Co-Simulation slave. The harness plays
/// the master: it keeps the communication time and checks the statuses of the
/// calls that a test does not examine itself.
pub struct Slave {
    // Declared before `_import`, so dropped (and its library unloaded)
    // before the unpacked FMU is deleted.
    instance: InstanceCS,
    _import: Arc<Fmi2Import>,
    time: f64,
}

impl Slave {
    /// A freshly instantiated slave (FMI state `instantiated`).
    pub fn instantiate(name: &str) -> Slave {
        let import = import();
        let instance = import
            .instantiate_cs(name, false, true)
            .unwrap_or_else(|e| panic!("fmi2Instantiate of {name:?} failed: {e}"));
        Slave {
            instance,
            _import: import,
            time: 0.0,
        }
    }

    /// A slave initialised with the model description's DefaultExperiment and
    /// all start values (FMI state `stepComplete` at the start time).
    pub fn initialized(name: &str) -> Slave {
        let mut slave = Slave::instantiate(name);
        slave.enter_initialization();
        slave.exit_initialization();
        slave
    }

    /// fmi2SetupExperiment with the DefaultExperiment, then fmi2EnterInitializationMode.
    pub fn enter_initialization(&mut self) {
        let start = default_start_time();
        let status = self.setup_experiment(Some(default_tolerance()), start, None);
        assert_eq!(status, Status::Ok, "fmi2SetupExperiment");
        let status = self.enter_initialization_mode();
        assert_eq!(status, Status::Ok, "fmi2EnterInitializationMode");
        self.time = start;
    }

    /// fmi2ExitInitializationMode, which must succeed.
    pub fn exit_initialization(&mut self) {
        let status = self.exit_initialization_mode();
        assert_eq!(status, Status::Ok, "fmi2ExitInitializationMode");
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Status {
        let status = Common::setup_experiment(&mut self.instance, tolerance, start_time, stop_time);
        if status.is_ok() {
            self.time = start_time;
        }
        status.into()
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        Common::enter_initialization_mode(&mut self.instance).into()
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        Common::exit_initialization_mode(&mut self.instance).into()
    }

    pub fn terminate(&mut self) -> Status {
        Common::terminate(&mut self.instance).into()
    }

    pub fn reset(&mut self) -> Status {
        Common::reset(&mut self.instance).into()
    }

    /// The master's communication time: where the next step starts.
    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn set_real(&mut self, name: &str, value: f64) -> Status {
        self.set_real_vr(vr(name), value)
    }

    pub fn set_real_vr(&mut self, vr: u32, value: f64) -> Status {
        self.instance.set_real(&[vr], &[value]).into()
    }

    pub fn set_integer(&mut self, name: &str, value: i32) -> Status {
        self.set_integer_vr(vr(name), value)
    }

    pub fn set_integer_vr(&mut self, vr: u32, value: i32) -> Status {
        self.instance.set_integer(&[vr], &[value]).into()
    }

    /// fmi2GetReal of one value reference: the status and the value written.
    pub fn get_real_vr(&mut self, vr: u32) -> (Status, f64) {
        let mut value = [f64::NAN];
        let status = self.instance.get_real(&[vr], &mut value).into();
        (status, value[0])
    }

    /// fmi2GetInteger of one value reference: the status and the value written.
    pub fn get_integer_vr(&mut self, vr: u32) -> (Status, i32) {
        let mut value = [i32::MIN];
        let status = self.instance.get_integer(&[vr], &mut value).into();
        (status, value[0])
    }

    /// The current value of the Real variable `name`; the call must succeed.
    pub fn real(&mut self, name: &str) -> f64 {
        let (status, value) = self.get_real_vr(vr(name));
        assert_eq!(status, Status::Ok, "fmi2GetReal of {name}");
        value
    }

    /// The current value of the Integer variable `name`; the call must succeed.
    pub fn integer(&mut self, name: &str) -> i32 {
        let (status, value) = self.get_integer_vr(vr(name));
        assert_eq!(status, Status::Ok, "fmi2GetInteger of {name}");
        value
    }

    /// Sets inputs and parameters by name (Reals); every call must return fmi2OK.
    pub fn set_reals(&mut self, values: &[(&str, f64)]) {
        for &(name, value) in values {
            let status = self.set_real(name, value);
            assert_eq!(status, Status::Ok, "fmi2SetReal of {name} = {value}");
        }
    }

    /// The current values of the Real variables `names`, fetched in one call.
    pub fn reals(&mut self, names: &[&str]) -> Vec<f64> {
        let vrs: Vec<u32> = names.iter().map(|name| vr(name)).collect();
        let mut values = vec![f64::NAN; vrs.len()];
        let status: Status = self.instance.get_real(&vrs, &mut values).into();
        assert_eq!(status, Status::Ok, "fmi2GetReal of {names:?}");
        values
    }

    /// All outputs, in the order of [`output_names`].
    pub fn outputs(&mut self) -> Vec<f64> {
        self.reals(&output_names())
    }

    /// fmi2DoStep from an arbitrary communication point; the master's time
    /// follows only if the step succeeds.
    pub fn do_step(&mut self, current_communication_point: f64, step_size: f64) -> Status {
        let status: Status = self
            .instance
            .do_step(current_communication_point, step_size, true)
            .into();
        if status == Status::Ok {
            self.time = current_communication_point + step_size;
        }
        status
    }

    /// One communication step of size `h` from the master's time; it must succeed.
    pub fn step(&mut self, h: f64) {
        let t = self.time;
        let status = self.do_step(t, h);
        assert_eq!(status, Status::Ok, "fmi2DoStep({t}, {h})");
    }

    /// `n` communication steps of size `h`, the time accumulated like fmpy does.
    pub fn steps(&mut self, n: usize, h: f64) {
        for _ in 0..n {
            self.step(h);
        }
    }

    /// d(unknown)/d(known) by fmi2GetDirectionalDerivative with seed 1, which
    /// must succeed.
    pub fn directional_derivative(&mut self, unknown: &str, known: &str) -> f64 {
        directional_derivative(&self.instance, unknown, known)
    }

    /// fmi2GetFMUstate, which must succeed; the master time is saved beside it.
    pub fn save_state(&mut self) -> SavedState {
        let state = self
            .instance
            .get_fmu_state()
            .unwrap_or_else(|e| panic!("fmi2GetFMUstate failed: {e}"));
        SavedState {
            state,
            time: self.time,
        }
    }

    /// fmi2SetFMUstate; on success the master's time goes back with it.
    pub fn restore_state(&mut self, saved: &SavedState) -> Status {
        let status: Status = self.instance.set_fmu_state(&saved.state).ok().into();
        if status == Status::Ok {
            self.time = saved.time;
        }
        status
    }

    /// fmi2SerializedFMUstateSize and fmi2SerializeFMUstate, which must succeed.
    pub fn serialize(&mut self, saved: &SavedState) -> Vec<u8> {
        self.instance
            .serialize_fmu_state(&saved.state)
            .unwrap_or_else(|e| panic!("fmi2SerializeFMUstate failed: {e}"))
    }

    /// fmi2DeSerializeFMUstate of `bytes`, taken from a slave at master time `time`.
    pub fn deserialize(&mut self, bytes: &[u8], time: f64) -> Result<SavedState, Status> {
        self.instance
            .deserialize_fmu_state(bytes)
            .map(|state| SavedState { state, time })
            .map_err(|e| Err::<Fmi2Res, _>(e).into())
    }
}

/// An FMU state taken with fmi2GetFMUstate, and the master time it was taken at.
pub struct SavedState {
    state: FmuState,
    time: f64,
}

impl SavedState {
    pub fn time(&self) -> f64 {
        self.time
    }
}

/// d(unknown)/d(known) by fmi2GetDirectionalDerivative with seed 1 on an
/// instance of either interface, which must succeed. One unknown per call:
/// the `fmi` crate asserts that as many knowns as unknowns are passed.
pub fn directional_derivative(instance: &impl Common, unknown: &str, known: &str) -> f64 {
    let mut derivative = [f64::NAN];
    let status: Status = instance
        .get_directional_derivative(&[vr(unknown)], &[vr(known)], &[1.0], &mut derivative)
        .into();
    assert_eq!(status, Status::Ok, "d {unknown} / d {known}");
    derivative[0]
}

pub fn default_start_time() -> f64 {
    let experiment = model().default_experiment.as_ref();
    experiment.and_then(|e| e.start_time).unwrap_or(0.0)
}

pub fn default_stop_time() -> f64 {
    let experiment = model().default_experiment.as_ref();
    experiment
        .and_then(|e| e.stop_time)
        .expect("DefaultExperiment stopTime")
}

pub fn default_tolerance() -> f64 {
    let experiment = model().default_experiment.as_ref();
    experiment
        .and_then(|e| e.tolerance)
        .expect("DefaultExperiment tolerance")
}

pub fn default_step_size() -> f64 {
    let experiment = model().default_experiment.as_ref();
    experiment
        .and_then(|e| e.step_size)
        .expect("DefaultExperiment stepSize")
}

/// Asserts that two snapshots of the outputs are identical bit for bit, and
/// names the first output that differs.
pub fn assert_bitwise_equal(context: &str, expected: &[f64], got: &[f64]) {
    let names = output_names();
    assert_eq!(expected.len(), got.len(), "{context}: number of outputs");
    for ((name, e), g) in names.iter().zip(expected).zip(got) {
        assert!(
            e.to_bits() == g.to_bits(),
            "{context}: output {name} differs: expected {e:e} ({:#018x}), got {g:e} ({:#018x})",
            e.to_bits(),
            g.to_bits()
        );
    }
}

/// Asserts `|got - expected| <= rel * |expected| + abs`.
pub fn assert_close(what: &str, got: f64, expected: f64, rel: f64, abs: f64) {
    let error = (got - expected).abs();
    let allowed = rel * expected.abs() + abs;
    assert!(
        error <= allowed,
        "{what}: expected {expected:.15e}, got {got:.15e}; error {error:.3e} > allowed {allowed:.3e}"
    );
}

/// A Model Exchange instance of either FMI version as an explicit solver
/// drives it: the calls it makes, and the classical RK4 step over them.
pub trait Integrated {
    fn states(&mut self) -> [f64; 6];
    fn set_time(&mut self, t: f64);
    fn set_states(&mut self, x: &[f64; 6]);
    fn derivatives(&mut self) -> [f64; 6];
    /// `CompletedIntegratorStep`, which must succeed: `enterEventMode` and
    /// `terminateSimulation`.
    fn completed_integrator_step(&mut self) -> (bool, bool);

    /// The derivative at time `t` and states `x`, as a solver evaluates it.
    fn f(&mut self, t: f64, x: &[f64; 6]) -> [f64; 6] {
        self.set_time(t);
        self.set_states(x);
        self.derivatives()
    }

    /// One classical RK4 step of `h` from `t`, its end state set and the
    /// step completed; the end state.
    fn rk4_step(&mut self, t: f64, h: f64) -> [f64; 6] {
        let x = self.states();
        let axpy = |a: f64, k: &[f64; 6]| -> [f64; 6] { std::array::from_fn(|i| x[i] + a * k[i]) };
        let k1 = self.f(t, &x);
        let k2 = self.f(t + h / 2.0, &axpy(h / 2.0, &k1));
        let k3 = self.f(t + h / 2.0, &axpy(h / 2.0, &k2));
        let k4 = self.f(t + h, &axpy(h, &k3));
        let end: [f64; 6] =
            std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        self.set_time(t + h);
        self.set_states(&end);
        let (enter_event_mode, terminate) = self.completed_integrator_step();
        assert!(
            !enter_event_mode && !terminate,
            "the model has no step events"
        );
        end
    }

    /// `n` RK4 steps of `h` from `t`; the end time.
    fn rk4(&mut self, mut t: f64, h: f64, n: usize) -> f64 {
        for _ in 0..n {
            self.rk4_step(t, h);
            t += h;
        }
        t
    }
}
