//! What the driver's C-ABI tests share: instances of either FMI version made
//! through the exported functions, with the recording logger of the test kit,
//! driven into each state of the standard's state machine, and the value
//! references of docs/driver.md.

#![allow(dead_code, non_snake_case)]

use std::ptr::{null, null_mut};

use fmu_boundary::fmi2::types::{
    fmi2CallbackFunctions, fmi2CoSimulation, fmi2Component, fmi2False, fmi2Status, fmi2True,
    fmi2ValueReference,
};
use fmu_boundary::fmi3::types::{
    fmi3False, fmi3Instance, fmi3LogMessageCallback, fmi3Status, fmi3True, fmi3ValueReference,
};
use fmu_test_kit::logger::{environment, fmi3_logger};
use fmu_test_kit::{Log, callbacks};
use singletrack_driver::fmi2::exports as fmi2;
use singletrack_driver::fmi3::exports as fmi3;

/// The driver's GUID and instantiation token (docs/driver.md, the contract).
pub const GUID: &std::ffi::CStr = c"{70c49fe2-ed34-408d-b6b6-f508a488608c}";

/// The value references of docs/driver.md's tables.
#[allow(non_upper_case_globals)]
pub mod vr {
    pub const x: u32 = 1;
    pub const y: u32 = 2;
    pub const psi: u32 = 3;
    pub const v: u32 = 4;
    pub const w_mot: u32 = 5;
    pub const delta: u32 = 10;
    pub const phi: u32 = 11;
    pub const F_B: u32 = 12;
    pub const gear: u32 = 13;
    pub const s: u32 = 14;
    pub const e_lat: u32 = 15;
    pub const e_psi: u32 = 16;
    pub const v_target: u32 = 17;
    pub const course: u32 = 100;
    pub const v_ref: u32 = 101;
    pub const k_stanley: u32 = 104;
    pub const gear_start: u32 = 115;
    pub const l_f: u32 = 116;
}

/// The Real outputs, in the order of docs/driver.md's table.
pub const REAL_OUTPUTS: [u32; 7] = [
    vr::delta,
    vr::phi,
    vr::F_B,
    vr::s,
    vr::e_lat,
    vr::e_psi,
    vr::v_target,
];

/// The states of the standard's Co-Simulation state machine that the
/// driver can be in (it never returns Discard or Pending from a step, so
/// never is in *step failed*, *step canceled* or *step pending*); FMI 3.0's
/// Step Mode is FMI 2.0's *step complete*.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    Error,
}

impl State {
    pub const ALL: [State; 5] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::Terminated,
        State::Error,
    ];

    /// FMI 2.0's name of the state (FMI 2.0.4, 4.2.4).
    pub fn fmi2_name(self) -> &'static str {
        match self {
            State::Instantiated => "instantiated",
            State::InitializationMode => "initialization mode",
            State::StepComplete => "step complete",
            State::Terminated => "terminated",
            State::Error => "error",
        }
    }

    /// FMI 3.0's name of the state (FMI 3.0.2, 4.2): an error puts the
    /// instance into Terminated, which the FMU's messages qualify.
    pub fn fmi3_name(self) -> &'static str {
        match self {
            State::Instantiated => "Instantiated",
            State::InitializationMode => "Initialization Mode",
            State::StepComplete => "Step Mode",
            State::Terminated => "Terminated",
            State::Error => "Terminated (after an error)",
        }
    }
}

/// A speed whose square is beyond `f64`: the curvature feedforward
/// (`K_us v^2` times the curvature, docs/driver.md) is no number, so the
/// step fails and the instance is in the error state.
pub const UNREACHABLE: f64 = 1e300;

/// What the tests do with an instance of either FMI version, each call
/// asserted to succeed.
pub trait Face: Sized {
    /// A Co-Simulation instance, debug logging off.
    fn new() -> Self;

    /// What the instance logged.
    fn log(&self) -> &Log;

    /// From instantiated into `state`.
    fn drive_to(&self, state: State);

    /// Reads Reals.
    fn reals(&self, vrs: &[u32]) -> Vec<f64>;

    /// Reads one Integer.
    fn integer(&self, vr: u32) -> i32;

    /// Sets Reals.
    fn set_reals(&self, vrs: &[u32], values: &[f64]);

    /// One step of `h` from `t`.
    fn step(&self, t: f64, h: f64);

    /// An instance in `state`, its log cleared.
    fn in_state(state: State) -> Self {
        let instance = Self::new();
        instance.drive_to(state);
        instance.log().clear();
        instance
    }

    /// Sets the car's position, heading and speed.
    fn set_car(&self, x: f64, y: f64, psi: f64, v: f64) {
        self.set_reals(&[vr::x, vr::y, vr::psi, vr::v], &[x, y, psi, v]);
    }
}

/// An FMI 2.0 instance and its log, freed on drop.
pub struct Fmi2 {
    pub c: fmi2Component,
    pub log: Box<Log>,
}

impl Face for Fmi2 {
    fn new() -> Fmi2 {
        let log = Box::new(Log::default());
        let c = instantiate2(&log, c"driver", fmi2CoSimulation, GUID.as_ptr());
        assert!(!c.is_null(), "{:?}", log.messages());
        Fmi2 { c, log }
    }

    fn log(&self) -> &Log {
        &self.log
    }

    fn drive_to(&self, state: State) {
        let c = self.c;
        // SAFETY: `c` is a live instance; the arrays are as long as announced.
        unsafe {
            if state == State::Instantiated {
                return;
            }
            assert_eq!(
                fmi2::fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                fmi2Status::fmi2OK
            );
            assert_eq!(fmi2::fmi2EnterInitializationMode(c), fmi2Status::fmi2OK);
            if state == State::InitializationMode {
                return;
            }
            assert_eq!(fmi2::fmi2ExitInitializationMode(c), fmi2Status::fmi2OK);
            match state {
                State::Terminated => assert_eq!(fmi2::fmi2Terminate(c), fmi2Status::fmi2OK),
                State::Error => {
                    assert_eq!(
                        fmi2::fmi2SetReal(c, &vr::v, 1, &UNREACHABLE),
                        fmi2Status::fmi2OK
                    );
                    assert_eq!(
                        fmi2::fmi2DoStep(c, 0.0, 0.01, fmi2True),
                        fmi2Status::fmi2Error
                    );
                }
                _ => {}
            }
        }
    }

    fn reals(&self, vrs: &[fmi2ValueReference]) -> Vec<f64> {
        let mut values = vec![f64::NAN; vrs.len()];
        // SAFETY: a live instance and arrays of the announced length.
        let status =
            unsafe { fmi2::fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        assert_eq!(status, fmi2Status::fmi2OK, "{:?}", self.log.messages());
        values
    }

    fn integer(&self, vr: fmi2ValueReference) -> i32 {
        let mut value = i32::MIN;
        // SAFETY: a live instance and arrays of the announced length.
        let status = unsafe { fmi2::fmi2GetInteger(self.c, &vr, 1, &mut value) };
        assert_eq!(status, fmi2Status::fmi2OK, "{:?}", self.log.messages());
        value
    }

    fn set_reals(&self, vrs: &[u32], values: &[f64]) {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: a live instance and arrays of the announced length.
        let status = unsafe { fmi2::fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        assert_eq!(status, fmi2Status::fmi2OK, "{:?}", self.log.messages());
    }

    fn step(&self, t: f64, h: f64) {
        // SAFETY: a live instance.
        let status = unsafe { fmi2::fmi2DoStep(self.c, t, h, fmi2True) };
        assert_eq!(status, fmi2Status::fmi2OK, "{:?}", self.log.messages());
    }
}

impl Drop for Fmi2 {
    fn drop(&mut self) {
        // SAFETY: the instance is freed once, here; a freed pointer is ignored.
        unsafe { fmi2::fmi2FreeInstance(self.c) };
    }
}

/// `fmi2Instantiate` with the kit's recording logger writing into `log`.
pub fn instantiate2(
    log: &Log,
    name: &std::ffi::CStr,
    fmu_type: i32,
    guid: *const std::ffi::c_char,
) -> fmi2Component {
    let functions = callbacks(log);
    // SAFETY: the kit's fmi2CallbackFunctions is the standard's struct, laid
    // out as fmu_boundary's (the same C fields: the logger, two memory
    // functions, stepFinished and the environment); the strings are valid
    // or null, and `log` outlives the instance.
    unsafe {
        fmi2::fmi2Instantiate(
            name.as_ptr(),
            fmu_type,
            guid,
            null(),
            std::ptr::from_ref(&functions).cast::<fmi2CallbackFunctions>(),
            fmi2False,
            fmi2False,
        )
    }
}

/// The kit's recording FMI 3.0 logger as fmu_boundary's callback type.
pub fn fmi3_recorder() -> fmi3LogMessageCallback {
    // SAFETY: both are `void (*)(void *, fmi3Status, const char *, const
    // char *)`: the kit takes the status as the C int that the enum
    // fmi3Status is passed as, fmu_boundary as its #[repr(C)] enum.
    unsafe {
        std::mem::transmute::<fmu_test_kit::fmi3::fmi3LogMessageCallback, fmi3LogMessageCallback>(
            fmi3_logger(),
        )
    }
}

/// An FMI 3.0 instance and its log, freed on drop.
pub struct Fmi3 {
    pub c: fmi3Instance,
    pub log: Box<Log>,
}

impl Face for Fmi3 {
    fn new() -> Fmi3 {
        let log = Box::new(Log::default());
        let c = instantiate3(&log, GUID.as_ptr(), fmi3False);
        assert!(!c.is_null(), "{:?}", log.messages());
        Fmi3 { c, log }
    }

    fn log(&self) -> &Log {
        &self.log
    }

    fn drive_to(&self, state: State) {
        let c = self.c;
        // SAFETY: `c` is a live instance; the pointers are writable.
        unsafe {
            if state == State::Instantiated {
                return;
            }
            assert_eq!(
                fmi3::fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0),
                fmi3Status::fmi3OK
            );
            if state == State::InitializationMode {
                return;
            }
            assert_eq!(fmi3::fmi3ExitInitializationMode(c), fmi3Status::fmi3OK);
            match state {
                State::Terminated => assert_eq!(fmi3::fmi3Terminate(c), fmi3Status::fmi3OK),
                State::Error => {
                    assert_eq!(
                        fmi3::fmi3SetFloat64(c, &vr::v, 1, &UNREACHABLE, 1),
                        fmi3Status::fmi3OK
                    );
                    assert_eq!(self.do_step(0.0, 0.01), fmi3Status::fmi3Error);
                }
                _ => {}
            }
        }
    }

    fn reals(&self, vrs: &[fmi3ValueReference]) -> Vec<f64> {
        let mut values = vec![f64::NAN; vrs.len()];
        // SAFETY: a live instance and arrays of the announced length.
        let status = unsafe {
            fmi3::fmi3GetFloat64(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
                vrs.len(),
            )
        };
        assert_eq!(status, fmi3Status::fmi3OK, "{:?}", self.log.messages());
        values
    }

    fn integer(&self, vr: fmi3ValueReference) -> i32 {
        let mut value = i32::MIN;
        // SAFETY: a live instance and arrays of the announced length.
        let status = unsafe { fmi3::fmi3GetInt32(self.c, &vr, 1, &mut value, 1) };
        assert_eq!(status, fmi3Status::fmi3OK, "{:?}", self.log.messages());
        value
    }

    fn set_reals(&self, vrs: &[u32], values: &[f64]) {
        // SAFETY: a live instance and arrays of the announced lengths.
        let status = unsafe {
            fmi3::fmi3SetFloat64(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        };
        assert_eq!(status, fmi3Status::fmi3OK, "{:?}", self.log.messages());
    }

    fn step(&self, t: f64, h: f64) {
        assert_eq!(
            self.do_step(t, h),
            fmi3Status::fmi3OK,
            "{:?}",
            self.log.messages()
        );
    }
}

impl Fmi3 {
    /// `fmi3DoStep`, its out-parameters discarded.
    pub fn do_step(&self, t: f64, h: f64) -> fmi3Status {
        let (mut event, mut terminate, mut early, mut last) =
            (fmi3True, fmi3True, fmi3True, f64::NAN);
        // SAFETY: a live instance and writable out-parameters.
        unsafe {
            fmi3::fmi3DoStep(
                self.c,
                t,
                h,
                fmi3True,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        }
    }
}

impl Drop for Fmi3 {
    fn drop(&mut self) {
        // SAFETY: the instance is freed once, here; a freed pointer is ignored.
        unsafe { fmi3::fmi3FreeInstance(self.c) };
    }
}

/// `fmi3InstantiateCoSimulation` with the kit's recording logger writing
/// into `log`, no intermediate variables.
pub fn instantiate3(
    log: &Log,
    token: *const std::ffi::c_char,
    event_mode_used: u8,
) -> fmi3Instance {
    // SAFETY: valid strings or null; `log` outlives the instance.
    unsafe {
        fmi3::fmi3InstantiateCoSimulation(
            c"driver".as_ptr(),
            token,
            null(),
            fmi3False,
            fmi3False,
            event_mode_used,
            fmi3False,
            null(),
            0,
            environment(log),
            Some(fmi3_recorder()),
            None,
        )
    }
}

/// Whether the last error names the function, the state it was refused in,
/// and each of `allowed`.
pub fn refused_in_state(
    log: &Log,
    function: &str,
    state: &str,
    allowed: &[&str],
) -> Result<(), String> {
    let errors = log.errors();
    let message = errors
        .last()
        .ok_or(format!("{function}: no error was logged"))?;
    let expected =
        format!("{function} must not be called in the state {state}; it is allowed in: ");
    let Some(list) = message.strip_prefix(&expected) else {
        return Err(format!(
            "{function} in {state}: the message was {message:?}"
        ));
    };
    for name in allowed {
        if !list.split(", ").any(|listed| listed == *name) {
            return Err(format!(
                "{function} in {state}: {name} is not in the allowed states {list:?}"
            ));
        }
    }
    Ok(())
}

/// A null pointer of an out-parameter's type, for calls that must not write.
pub fn nothing<T>() -> *mut T {
    null_mut()
}

/// A point mass steered like a kinematic bicycle, standing in for the car:
/// what the driver's outputs do to it is all the tests need, and the
/// driver's outputs depend on nothing else. Each step it gives the inputs
/// the driver reads and takes the outputs it gives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StandIn {
    pub x: f64,
    pub y: f64,
    pub psi: f64,
    pub v: f64,
}

impl StandIn {
    /// At the start of the lane change (the system's x = -30 m) at 80 km/h.
    pub fn at_lane_change_start() -> StandIn {
        StandIn {
            x: -30.0,
            y: 0.0,
            psi: 0.0,
            v: 22.2222,
        }
    }

    /// An engine speed that grows with the speed, as the car's does in a
    /// gear: enough to make the driver's gear logic act.
    pub fn w_mot(&self) -> f64 {
        self.v * 20.0
    }

    /// Moves over `h` under the steering angle, pedal and brake force.
    pub fn advance(&mut self, delta: f64, phi: f64, f_b: f64, h: f64) {
        self.x += self.v * self.psi.cos() * h;
        self.y += self.v * self.psi.sin() * h;
        self.psi += self.v / 2.565 * delta.tan() * h;
        self.v = (self.v + (3.0 * phi - f_b / 1239.0) * h).max(0.0);
    }
}

/// Drives `instance` from `t` over `steps` steps of 10 ms with the stand-in
/// car, returning the bits of every output at every step.
pub fn drive<F: Face>(instance: &F, car: &mut StandIn, t: f64, steps: usize) -> Vec<u64> {
    let h = 0.01;
    let mut bits = Vec::new();
    for i in 0..steps {
        instance.set_reals(
            &[vr::x, vr::y, vr::psi, vr::v, vr::w_mot],
            &[car.x, car.y, car.psi, car.v, car.w_mot()],
        );
        instance.step(t + i as f64 * h, h);
        let outputs = instance.reals(&REAL_OUTPUTS);
        bits.extend(outputs.iter().map(|value| value.to_bits()));
        bits.push(u64::from(instance.integer(vr::gear).unsigned_abs()));
        car.advance(outputs[0], outputs[1], outputs[2], h);
    }
    bits
}

/// An instance on the lane change, initialized with the stand-in car at its start.
pub fn on_the_lane_change<F: Face>() -> (F, StandIn) {
    let instance = F::new();
    let car = StandIn::at_lane_change_start();
    instance.set_car(car.x, car.y, car.psi, car.v);
    instance.drive_to(State::StepComplete);
    (instance, car)
}

/// Six seconds of the lane change by an instance on each of two threads and
/// one on this thread, which must agree bit for bit; the bits, and where the
/// stand-in car ended.
pub fn lane_change_on_two_threads<F: Face>() -> (Vec<u64>, StandIn) {
    let run = || {
        let (instance, mut car) = on_the_lane_change::<F>();
        let bits = drive(&instance, &mut car, 0.0, 600);
        (bits, car)
    };
    let threads = [std::thread::spawn(run), std::thread::spawn(run)];
    let [a, b] = threads.map(|thread| thread.join().unwrap());
    assert!(a == b, "the two threads differ");
    assert!(run() == a, "a thread and this one differ");
    a
}
