//! The platform driver: the same checks of the FMU's binary on every platform
//! that runs on this machine (Linux x86_64 natively, Windows under Wine,
//! Linux aarch64 under qemu-user), built for each platform with its own
//! toolchain, so that `cargo xtask platforms` can compare what each binary
//! computes with what the Linux x86_64 one does.
//!
//! ```text
//! platform-driver LIBRARY PLAN DRIVER_LIBRARY DRIVER_PLAN SYSTEM RESULTS [STATE]
//! ```
//!
//! - `LIBRARY`: the car FMU's binary for this platform.
//! - `PLAN`: what the driver needs of the model description, written by the
//!   xtask (which reads it): `guid GUID`, `experiment START STOP STEP
//!   TOLERANCE`, and `variable NAME VALUE_REFERENCE CAUSALITY` lines.
//! - `DRIVER_LIBRARY`, `DRIVER_PLAN`: the same of the driver FMU
//!   (`SingleTrackDriver`).
//! - `SYSTEM`: the systems of the car and the driver, as [`system`] reads
//!   them: connections, recorded outputs, scenarios and their values.
//! - `RESULTS`: written, one record a line, `KEY VALUE...`, every number as
//!   Rust prints an `f64` (shortest text that reads back to the same bits);
//!   the serialized FMU state taken halfway through the default experiment
//!   is written beside it, to `RESULTS.state`.
//! - `STATE`: a serialized FMU state that another platform's driver wrote:
//!   the driver reads it into a new instance and runs the rest of the default
//!   experiment from it (records `resumed.*`).
//!
//! The records:
//! - `default.*`: the default experiment in Co-Simulation, every output at
//!   every hundredth communication point;
//! - `cs.<maneuver>.*`: open-loop maneuvers in Co-Simulation (a steering step,
//!   a sine steer with the arctangent tyres, braking in a turn, full throttle
//!   through the gears), every output at every communication point;
//! - `me.<maneuver>.*`: Model Exchange with the driver's own fixed-step
//!   classic Runge-Kutta integrator, through a stop and a pull-away event:
//!   states, derivatives and event indicators;
//! - `state.*`: an FMU state taken, the run continued, the state restored and
//!   the run repeated, then serialized and deserialized and repeated again:
//!   each repeat must give the same bits, which the driver checks itself;
//! - `status.*`: the status of each of a set of bad calls, each checked
//!   against the status docs/fmu.md promises;
//! - `system.<scenario>.*`: the car and the driver FMU in the closed loop of
//!   each system (the lane change, a piece of the track) in a plain
//!   fixed-step master ([`master`]), every output of both at every
//!   communication point;
//! - `fmi3.*`: the maneuvers and the Model Exchange run again through the
//!   binary's FMI 3.0 functions (`fmi3.cs.<maneuver>.*`, `fmi3.me.*`), and
//!   the closed loops through both binaries' (`fmi3.system.*`), which
//!   the driver checks are the FMI 2.0 records bit for bit, and the FMI 3.0
//!   state round trip and bad calls (`fmi3.state.*`, `fmi3.status.*`).
//!
//! The driver exits with status 1, naming the check, when a call returns
//! what it must not; comparing with other platforms is the xtask's part.

#![allow(non_camel_case_types, non_snake_case, non_upper_case_globals)]

// The FMI 2.0 C types, from the one file that writes them.
#[path = "../../../boundary/src/fmi2/types.rs"]
#[allow(dead_code)]
mod fmi2_types;

// The FMI 3.0 C types, likewise.
#[path = "../../../boundary/src/fmi3/types.rs"]
#[allow(dead_code)]
mod fmi3_types;

use std::collections::BTreeMap;
use std::ffi::{CString, c_char};
use std::fmt::Write as _;
use std::process::ExitCode;
use std::ptr::{null, null_mut};

use fmi2_types::fmi2Status::{fmi2Error, fmi2OK, fmi2Warning};
use fmi2_types::*;

/// Declares `$api`, the functions given resolved by name from a library.
macro_rules! functions {
    ($api:ident, $doc:literal; $($name:ident: fn($($arg:ty),*) $(-> $ret:ty)?;)*) => {
        #[doc = $doc]
        struct $api {
            $($name: unsafe extern "C" fn($($arg),*) $(-> $ret)?,)*
            _library: libloading::Library,
        }

        impl $api {
            fn load(path: &str) -> Result<$api, String> {
                // SAFETY: loading the FMU runs no initialisers beyond Rust's
                // own; each symbol is declared with its signature in the
                // headers of its FMI version, which the FMU implements.
                unsafe {
                    let library = libloading::Library::new(path)
                        .map_err(|e| format!("cannot load {path}: {e}"))?;
                    Ok($api {
                        $($name: *library
                            .get::<unsafe extern "C" fn($($arg),*) $(-> $ret)?>(
                                concat!(stringify!($name), "\0").as_bytes(),
                            )
                            .map_err(|e| format!("{path} lacks {}: {e}", stringify!($name)))?,)*
                        _library: library,
                    })
                }
            }
        }
    };
}

// After the macro, which they use.
mod fmi3;
mod master;
mod system;

functions! {
    Api, "The FMI 2.0 common and Co-Simulation functions the driver calls, resolved from the \
        binary: those of the car's and of the driver FMU's.";
    fmi2Instantiate: fn(fmi2String, fmi2Type, fmi2String, fmi2String,
        *const fmi2CallbackFunctions, fmi2Boolean, fmi2Boolean) -> fmi2Component;
    fmi2FreeInstance: fn(fmi2Component);
    fmi2SetDebugLogging: fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status;
    fmi2SetupExperiment: fn(fmi2Component, fmi2Boolean, f64, f64, fmi2Boolean, f64) -> fmi2Status;
    fmi2EnterInitializationMode: fn(fmi2Component) -> fmi2Status;
    fmi2ExitInitializationMode: fn(fmi2Component) -> fmi2Status;
    fmi2Terminate: fn(fmi2Component) -> fmi2Status;
    fmi2GetReal: fn(fmi2Component, *const fmi2ValueReference, usize, *mut f64) -> fmi2Status;
    fmi2SetReal: fn(fmi2Component, *const fmi2ValueReference, usize, *const f64) -> fmi2Status;
    fmi2GetInteger: fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Integer)
        -> fmi2Status;
    fmi2SetInteger: fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer)
        -> fmi2Status;
    fmi2GetFMUstate: fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
    fmi2SetFMUstate: fn(fmi2Component, fmi2FMUstate) -> fmi2Status;
    fmi2FreeFMUstate: fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
    fmi2SerializedFMUstateSize: fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status;
    fmi2SerializeFMUstate: fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status;
    fmi2DeSerializeFMUstate: fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate)
        -> fmi2Status;
    fmi2DoStep: fn(fmi2Component, f64, f64, fmi2Boolean) -> fmi2Status;
}

functions! {
    ModelExchange, "The FMI 2.0 Model Exchange functions the driver calls, which only the car \
        exports.";
    fmi2EnterEventMode: fn(fmi2Component) -> fmi2Status;
    fmi2NewDiscreteStates: fn(fmi2Component, *mut fmi2EventInfo) -> fmi2Status;
    fmi2EnterContinuousTimeMode: fn(fmi2Component) -> fmi2Status;
    fmi2SetTime: fn(fmi2Component, f64) -> fmi2Status;
    fmi2SetContinuousStates: fn(fmi2Component, *const f64, usize) -> fmi2Status;
    fmi2GetDerivatives: fn(fmi2Component, *mut f64, usize) -> fmi2Status;
    fmi2GetEventIndicators: fn(fmi2Component, *mut f64, usize) -> fmi2Status;
    fmi2GetContinuousStates: fn(fmi2Component, *mut f64, usize) -> fmi2Status;
}

/// The continuous states and event indicators of the model (docs/fmu.md).
const STATES: usize = 6;
const INDICATORS: usize = 2;
/// The communication step of the maneuvers [s].
const MANEUVER_STEP: f64 = 0.01;
/// The fixed step of the driver's Runge-Kutta integrator in Model Exchange [s].
const RK4_STEP: f64 = 0.001;
/// The arctangent and Pacejka tyre models (the `tyreModel` parameter).
const TYRES_AT: fmi2Integer = 1;
const TYRES_PACEJKA: fmi2Integer = 2;

fn main() -> ExitCode {
    let arguments: Vec<String> = std::env::args().skip(1).collect();
    let (files, state) = match arguments.as_slice() {
        [files @ .., state] if files.len() == 6 => (files, Some(state.as_str())),
        files if files.len() == 6 => (files, None),
        _ => {
            eprintln!(
                "usage: platform-driver LIBRARY PLAN DRIVER_LIBRARY DRIVER_PLAN SYSTEM RESULTS \
                 [STATE]"
            );
            return ExitCode::from(2);
        }
    };
    let files = Files {
        library: &files[0],
        plan: &files[1],
        driver_library: &files[2],
        driver_plan: &files[3],
        system: &files[4],
        results: &files[5],
    };
    match run(&files, state) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("platform-driver: {error}");
            ExitCode::FAILURE
        }
    }
}

/// The files of the command line but the state.
struct Files<'a> {
    library: &'a str,
    plan: &'a str,
    driver_library: &'a str,
    driver_plan: &'a str,
    system: &'a str,
    results: &'a str,
}

fn run(files: &Files, state: Option<&str>) -> Result<(), String> {
    let results = files.results;
    let plan = Plan::read(files.plan)?;
    let api = Api::load(files.library)?;
    let me = ModelExchange::load(files.library)?;
    let fmu = Fmu {
        api: &api,
        me: &me,
        plan: &plan,
    };
    let mut records = Records::default();
    match state {
        Some(path) => resume(&fmu, path, &mut records)?,
        None => {
            let serialized = default_experiment(&fmu, &mut records)?;
            std::fs::write(format!("{results}.state"), &serialized)
                .map_err(|e| format!("cannot write {results}.state: {e}"))?;
            maneuvers(&fmi2_start(&fmu), "", &mut records)?;
            model_exchange(&fmi2_start(&fmu), "", &mut records)?;
            bad_calls(&fmu, &mut records)?;
            let driver_plan = Plan::read(files.driver_plan)?;
            let system = system::System::read(files.system)?;
            system::run_fmi2(
                [files.library, files.driver_library],
                [&plan, &driver_plan],
                &system,
                &mut records,
            )?;
            let binaries = fmi3::Binaries {
                library: files.library,
                plan: &plan,
                driver_library: files.driver_library,
                driver_plan: &driver_plan,
                system: &system,
            };
            fmi3::run(&binaries, &mut records)?;
        }
    }
    std::fs::write(results, records.text).map_err(|e| format!("cannot write {results}: {e}"))
}

/// What the driver needs of the model description.
struct Plan {
    guid: CString,
    start: f64,
    stop: f64,
    step: f64,
    tolerance: f64,
    references: BTreeMap<String, fmi2ValueReference>,
    /// The value references of the outputs, in the order of the model
    /// description: what the checks record.
    outputs: Vec<fmi2ValueReference>,
}

impl Plan {
    fn read(path: &str) -> Result<Plan, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {path}: {e}"))?;
        let mut guid = None;
        let mut experiment = None;
        let mut references = BTreeMap::new();
        let mut outputs = Vec::new();
        for line in text.lines() {
            let words: Vec<&str> = line.split_whitespace().collect();
            match words.as_slice() {
                ["guid", value] => guid = CString::new(*value).ok(),
                ["experiment", numbers @ ..] if numbers.len() == 4 => {
                    let parsed: Result<Vec<f64>, _> = numbers.iter().map(|n| n.parse()).collect();
                    experiment = parsed.ok();
                }
                ["variable", name, reference, causality] => {
                    let reference = reference
                        .parse()
                        .map_err(|_| format!("{path}: bad value reference in `{line}`"))?;
                    references.insert(name.to_string(), reference);
                    if *causality == "output" {
                        outputs.push(reference);
                    }
                }
                _ => return Err(format!("{path}: unexpected line `{line}`")),
            }
        }
        let experiment = experiment.ok_or(format!("{path} has no experiment line"))?;
        Ok(Plan {
            guid: guid.ok_or(format!("{path} has no guid line"))?,
            start: experiment[0],
            stop: experiment[1],
            step: experiment[2],
            tolerance: experiment[3],
            references,
            outputs,
        })
    }

    fn reference(&self, name: &str) -> fmi2ValueReference {
        self.references[name]
    }
}

/// The records, as the text written to `RESULTS`, and the numbers of each
/// key as bits, for the FMI 3.0 records to be compared with FMI 2.0's.
#[derive(Default)]
struct Records {
    text: String,
    bits: BTreeMap<String, Vec<u64>>,
}

impl Records {
    fn numbers(&mut self, key: &str, values: &[f64]) {
        self.bits
            .insert(key.to_owned(), values.iter().map(|v| v.to_bits()).collect());
        let _ = write!(self.text, "{key}");
        for value in values {
            let _ = write!(self.text, " {value:?}");
        }
        self.text.push('\n');
    }

    fn status(
        &mut self,
        call: &str,
        status: fmi2Status,
        expected: fmi2Status,
    ) -> Result<(), String> {
        let _ = writeln!(self.text, "status.{call} {}", status as i32);
        if status == expected {
            Ok(())
        } else {
            Err(format!(
                "{call} returned {status:?}; docs/fmu.md promises {expected:?}"
            ))
        }
    }
}

/// The loaded binary and the plan, with the calls the checks are made of.
struct Fmu<'a> {
    api: &'a Api,
    me: &'a ModelExchange,
    plan: &'a Plan,
}

/// Fails unless `status` is fmi2OK.
fn ok(status: fmi2Status, what: &str) -> Result<(), String> {
    if status == fmi2OK {
        Ok(())
    } else {
        Err(format!("{what} returned {status:?}"))
    }
}

/// A new instance of `kind` of the binary of `api` without a logger, or
/// null if the FMU refuses.
fn instantiate(api: &Api, kind: fmi2Type, guid: &CString) -> fmi2Component {
    let callbacks = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    };
    // SAFETY: the strings are NUL-terminated and, like the callbacks, live
    // for the call, which copies what it keeps.
    unsafe {
        (api.fmi2Instantiate)(
            c"platform".as_ptr(),
            kind,
            guid.as_ptr(),
            null::<c_char>(),
            &callbacks,
            fmi2False,
            fmi2False,
        )
    }
}

impl Fmu<'_> {
    /// A new instance of `kind` without a logger, or null if the FMU refuses.
    fn instantiate_with_guid(&self, kind: fmi2Type, guid: &CString) -> fmi2Component {
        instantiate(self.api, kind, guid)
    }

    fn instantiate(&self, kind: fmi2Type) -> Result<Instance<'_>, String> {
        let component = self.instantiate_with_guid(kind, &self.plan.guid);
        if component.is_null() {
            Err("fmi2Instantiate returned null".into())
        } else {
            Ok(Instance {
                fmu: self,
                c: component,
            })
        }
    }
}

/// A live instance, freed when dropped.
struct Instance<'a> {
    fmu: &'a Fmu<'a>,
    c: fmi2Component,
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // SAFETY: `c` came from fmi2Instantiate and is freed only here.
        unsafe { (self.fmu.api.fmi2FreeInstance)(self.c) }
    }
}

// The contract of every call below: `self.c` is a live instance of the
// binary, every pointer passed points at as many values as the count says,
// and the FMU keeps none of them after the call.
impl Instance<'_> {
    fn api(&self) -> &Api {
        self.fmu.api
    }

    fn me(&self) -> &ModelExchange {
        self.fmu.me
    }

    fn reference(&self, name: &str) -> fmi2ValueReference {
        self.fmu.plan.reference(name)
    }

    /// fmi2SetupExperiment with the plan's tolerance, then initialisation
    /// mode with `reals` and `integers` set, then exits it.
    fn initialize(
        &self,
        start: f64,
        reals: &[(&str, f64)],
        integers: &[(&str, fmi2Integer)],
    ) -> Result<(), String> {
        let plan = self.fmu.plan;
        // SAFETY: `self.c` is live and each pointer covers its count (the contract above).
        unsafe {
            ok(
                (self.api().fmi2SetupExperiment)(
                    self.c,
                    fmi2True,
                    plan.tolerance,
                    start,
                    fmi2False,
                    0.0,
                ),
                "fmi2SetupExperiment",
            )?;
            ok(
                (self.api().fmi2EnterInitializationMode)(self.c),
                "fmi2EnterInitializationMode",
            )?;
        }
        for &(name, value) in reals {
            ok(self.set_real(name, value), &format!("fmi2SetReal({name})"))?;
        }
        for &(name, value) in integers {
            ok(
                self.set_integer(name, value),
                &format!("fmi2SetInteger({name})"),
            )?;
        }
        // SAFETY: `self.c` is live and each pointer covers its count (the contract above).
        unsafe {
            ok(
                (self.api().fmi2ExitInitializationMode)(self.c),
                "fmi2ExitInitializationMode",
            )
        }
    }

    fn set_real(&self, name: &str, value: f64) -> fmi2Status {
        let reference = self.reference(name);
        // SAFETY: `self.c` is live and each pointer covers its count (the contract above).
        unsafe { (self.api().fmi2SetReal)(self.c, &reference, 1, &value) }
    }

    fn set_integer(&self, name: &str, value: fmi2Integer) -> fmi2Status {
        let reference = self.reference(name);
        // SAFETY: `self.c` is live and each pointer covers its count (the contract above).
        unsafe { (self.api().fmi2SetInteger)(self.c, &reference, 1, &value) }
    }

    fn outputs(&self) -> Result<Vec<f64>, String> {
        let references = &self.fmu.plan.outputs;
        let mut values = vec![0.0; references.len()];
        // SAFETY: `self.c` is live and each pointer covers its count (the contract above).
        unsafe {
            ok(
                (self.api().fmi2GetReal)(
                    self.c,
                    references.as_ptr(),
                    references.len(),
                    values.as_mut_ptr(),
                ),
                "fmi2GetReal(outputs)",
            )?;
        }
        Ok(values)
    }

    fn real(&self, name: &str) -> Result<f64, String> {
        let reference = self.reference(name);
        let mut value = 0.0;
        // SAFETY: `self.c` is live and each pointer covers its count (the contract above).
        unsafe {
            ok(
                (self.api().fmi2GetReal)(self.c, &reference, 1, &mut value),
                "fmi2GetReal",
            )?
        };
        Ok(value)
    }

    fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: `self.c` is live and each pointer covers its count (the contract above).
        unsafe { (self.api().fmi2DoStep)(self.c, t, h, fmi2True) }
    }

    fn get_state(&self) -> Result<fmi2FMUstate, String> {
        let mut state = null_mut();
        // SAFETY: `self.c` is live and each pointer covers its count (the contract above).
        unsafe {
            ok(
                (self.api().fmi2GetFMUstate)(self.c, &mut state),
                "fmi2GetFMUstate",
            )?
        };
        Ok(state)
    }

    fn set_state(&self, state: fmi2FMUstate) -> Result<(), String> {
        // SAFETY: `self.c` is live and `state` one of its FMU states (the contract above).
        unsafe {
            ok(
                (self.api().fmi2SetFMUstate)(self.c, state),
                "fmi2SetFMUstate",
            )
        }
    }

    fn free_state(&self, mut state: fmi2FMUstate) -> Result<(), String> {
        // SAFETY: `self.c` is live and `state` one of its FMU states, freed only here.
        unsafe {
            ok(
                (self.api().fmi2FreeFMUstate)(self.c, &mut state),
                "fmi2FreeFMUstate",
            )
        }
    }

    fn serialize(&self, state: fmi2FMUstate) -> Result<Vec<u8>, String> {
        let mut size = 0;
        // SAFETY: `self.c` is live, `state` one of its FMU states, `bytes` holds `size` bytes.
        unsafe {
            ok(
                (self.api().fmi2SerializedFMUstateSize)(self.c, state, &mut size),
                "fmi2SerializedFMUstateSize",
            )?;
            let mut bytes = vec![0u8; size];
            ok(
                (self.api().fmi2SerializeFMUstate)(self.c, state, bytes.as_mut_ptr().cast(), size),
                "fmi2SerializeFMUstate",
            )?;
            Ok(bytes)
        }
    }

    fn deserialize(&self, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
        let mut state = null_mut();
        // SAFETY: `self.c` is live and `bytes` points at `bytes.len()` bytes.
        let status = unsafe {
            (self.api().fmi2DeSerializeFMUstate)(
                self.c,
                bytes.as_ptr().cast(),
                bytes.len(),
                &mut state,
            )
        };
        (status, state)
    }

    /// The event iteration of Model Exchange, in event mode:
    /// `fmi2NewDiscreteStates`, then `fmi2EnterContinuousTimeMode`; reads the
    /// states into `x` when they changed (or always, with `read_states`) and
    /// the event indicators into `z`.
    fn event_iteration(
        &self,
        x: &mut [f64; STATES],
        z: &mut [f64; INDICATORS],
        read_states: bool,
    ) -> Result<(), String> {
        let mut info = fmi2EventInfo {
            newDiscreteStatesNeeded: fmi2False,
            terminateSimulation: fmi2False,
            nominalsOfContinuousStatesChanged: fmi2False,
            valuesOfContinuousStatesChanged: fmi2False,
            nextEventTimeDefined: fmi2False,
            nextEventTime: 0.0,
        };
        let me = self.me();
        // SAFETY: `self.c` is live, `x` holds STATES values and `z` INDICATORS.
        unsafe {
            ok(
                (me.fmi2NewDiscreteStates)(self.c, &mut info),
                "fmi2NewDiscreteStates",
            )?;
            ok(
                (me.fmi2EnterContinuousTimeMode)(self.c),
                "fmi2EnterContinuousTimeMode",
            )?;
            if read_states || info.valuesOfContinuousStatesChanged == fmi2True {
                ok(
                    (me.fmi2GetContinuousStates)(self.c, x.as_mut_ptr(), STATES),
                    "fmi2GetContinuousStates",
                )?;
            }
            ok(
                (me.fmi2GetEventIndicators)(self.c, z.as_mut_ptr(), INDICATORS),
                "fmi2GetEventIndicators",
            )
        }
    }

    /// Steps from `from` to the plan's stop time and returns the outputs at
    /// every `every`-th communication point (and the last).
    fn run_to_stop(&self, from: usize, every: usize) -> Result<Vec<(usize, Vec<f64>)>, String> {
        let plan = self.fmu.plan;
        let steps = steps_of(plan.stop - plan.start, plan.step);
        let mut rows = Vec::new();
        for k in from..steps {
            let t = plan.start + k as f64 * plan.step;
            ok(
                self.do_step(t, plan.step),
                &format!("fmi2DoStep at t = {t}"),
            )?;
            if (k + 1) % every == 0 || k + 1 == steps {
                rows.push((k + 1, self.outputs()?));
            }
        }
        Ok(rows)
    }
}

/// The number of steps of size `step` in `duration`.
fn steps_of(duration: f64, step: f64) -> usize {
    (duration / step).round() as usize
}

/// The default experiment with the FMU states taken, restored, serialized and
/// deserialized halfway; returns the serialized state.
fn default_experiment(fmu: &Fmu, records: &mut Records) -> Result<Vec<u8>, String> {
    let plan = fmu.plan;
    let steps = steps_of(plan.stop - plan.start, plan.step);
    let half = steps / 2;
    let every = (steps / 100).max(1);
    let instance = fmu.instantiate(fmi2CoSimulation)?;
    instance.initialize(plan.start, &[], &[])?;
    let mut rows = Vec::new();
    for k in 0..half {
        let t = plan.start + k as f64 * plan.step;
        ok(
            instance.do_step(t, plan.step),
            &format!("fmi2DoStep at t = {t}"),
        )?;
        if (k + 1) % every == 0 {
            rows.push((k + 1, instance.outputs()?));
        }
    }
    let state = instance.get_state()?;
    let serialized = instance.serialize(state)?;
    let second_half = instance.run_to_stop(half, every)?;
    rows.extend(second_half.iter().cloned());
    for (k, outputs) in &rows {
        records.numbers(&format!("default.{k}"), outputs);
    }

    // The state restored: the second half again, bit for bit.
    instance.set_state(state)?;
    let again = instance.run_to_stop(half, every)?;
    check_same(&second_half, &again, "the run from a restored FMU state")?;
    // Deserialized into a new FMU state: the same again.
    let (status, restored) = instance.deserialize(&serialized);
    ok(status, "fmi2DeSerializeFMUstate")?;
    instance.set_state(restored)?;
    let from_bytes = instance.run_to_stop(half, every)?;
    check_same(
        &second_half,
        &from_bytes,
        "the run from a deserialized FMU state",
    )?;
    instance.free_state(restored)?;
    instance.free_state(state)?;
    records.numbers("state.serialized_bytes", &[serialized.len() as f64]);
    records.numbers("state.restored_runs_identical", &[1.0]);
    // SAFETY: `instance.c` is live until `instance` is dropped.
    unsafe { ok((fmu.api.fmi2Terminate)(instance.c), "fmi2Terminate")? };
    Ok(serialized)
}

fn check_same(
    expected: &[(usize, Vec<f64>)],
    found: &[(usize, Vec<f64>)],
    what: &str,
) -> Result<(), String> {
    let bits = |rows: &[(usize, Vec<f64>)]| -> Vec<u64> {
        rows.iter()
            .flat_map(|(_, row)| row.iter().map(|v| v.to_bits()))
            .collect()
    };
    if bits(expected) == bits(found) {
        Ok(())
    } else {
        Err(format!("{what} does not repeat the first run bit for bit"))
    }
}

/// The rest of the default experiment from a state another platform
/// serialized halfway through it.
fn resume(fmu: &Fmu, path: &str, records: &mut Records) -> Result<(), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {path}: {e}"))?;
    let plan = fmu.plan;
    let steps = steps_of(plan.stop - plan.start, plan.step);
    let every = (steps / 100).max(1);
    let instance = fmu.instantiate(fmi2CoSimulation)?;
    instance.initialize(plan.start, &[], &[])?;
    let (status, state) = instance.deserialize(&bytes);
    ok(status, &format!("fmi2DeSerializeFMUstate of {path}"))?;
    instance.set_state(state)?;
    instance.free_state(state)?;
    for (k, outputs) in instance.run_to_stop(steps / 2, every)? {
        records.numbers(&format!("resumed.{k}"), &outputs);
    }
    Ok(())
}

/// An open-loop maneuver in Co-Simulation: start values, and the inputs at
/// each communication point.
struct Maneuver {
    name: &'static str,
    tyres: fmi2Integer,
    start_speed: f64,
    duration: f64,
    inputs: fn(t: f64, w_mot: f64, gear: fmi2Integer) -> Inputs,
}

struct Inputs {
    delta: f64,
    phi: f64,
    F_B: f64,
    gear: fmi2Integer,
}

const MANEUVERS: [Maneuver; 4] = [
    Maneuver {
        name: "step_steer",
        tyres: TYRES_PACEJKA,
        start_speed: 20.0,
        duration: 6.0,
        inputs: |t, _, _| Inputs {
            delta: if t < 1.0 { 0.0 } else { 0.03 },
            phi: 0.2,
            F_B: 0.0,
            gear: 3,
        },
    },
    Maneuver {
        name: "sine_steer_AT",
        tyres: TYRES_AT,
        start_speed: 15.0,
        duration: 8.0,
        inputs: |t, _, _| Inputs {
            delta: 0.04 * (std::f64::consts::TAU * 0.5 * t).sin(),
            phi: 0.3,
            F_B: 0.0,
            gear: 2,
        },
    },
    Maneuver {
        name: "braking_in_turn",
        tyres: TYRES_PACEJKA,
        start_speed: 25.0,
        duration: 6.0,
        inputs: |t, _, _| Inputs {
            delta: 0.02,
            phi: if t < 2.0 { 0.2 } else { 0.0 },
            F_B: if t < 2.0 { 0.0 } else { 3000.0 },
            gear: 4,
        },
    },
    Maneuver {
        name: "full_throttle",
        tyres: TYRES_PACEJKA,
        start_speed: 5.0,
        duration: 15.0,
        inputs: |_, w_mot, gear| Inputs {
            delta: 0.0,
            phi: 1.0,
            F_B: 0.0,
            gear: if w_mot > 450.0 && gear < 5 {
                gear + 1
            } else {
                gear
            },
        },
    },
];

/// The sine of the steering schedule is the driver's own: both sides compute
/// it with the platform's C library, which may differ in the last bit, so it
/// is rounded to a grid that no such difference moves.
fn rounded(value: f64) -> f64 {
    (value * 1e9).round() / 1e9
}

/// What the maneuvers and the Model Exchange run call, in the functions of
/// either FMI version; each fails with the name of the function that did.
trait Face {
    fn put_real(&self, name: &str, value: f64) -> Result<(), String>;
    fn put_integer(&self, name: &str, value: fmi2Integer) -> Result<(), String>;
    fn step(&self, t: f64, h: f64) -> Result<(), String>;
    fn read_outputs(&self) -> Result<Vec<f64>, String>;
    fn read_real(&self, name: &str) -> Result<f64, String>;
    fn put_time(&self, t: f64) -> Result<(), String>;
    fn put_states(&self, x: &[f64; STATES]) -> Result<(), String>;
    fn read_derivatives(&self) -> Result<[f64; STATES], String>;
    fn read_indicators(&self) -> Result<[f64; INDICATORS], String>;
    fn enter_event(&self) -> Result<(), String>;
    /// The event iteration into continuous-time mode, as
    /// [`Instance::event_iteration`] does it.
    fn iterate(
        &self,
        x: &mut [f64; STATES],
        z: &mut [f64; INDICATORS],
        read_states: bool,
    ) -> Result<(), String>;
}

/// A new instance, of Model Exchange if asked, initialised from time 0 with
/// the reals and integers given.
type Start<'a> =
    dyn Fn(bool, &[(&str, f64)], &[(&str, fmi2Integer)]) -> Result<Box<dyn Face + 'a>, String> + 'a;

impl Face for Instance<'_> {
    fn put_real(&self, name: &str, value: f64) -> Result<(), String> {
        ok(self.set_real(name, value), &format!("fmi2SetReal({name})"))
    }

    fn put_integer(&self, name: &str, value: fmi2Integer) -> Result<(), String> {
        ok(
            self.set_integer(name, value),
            &format!("fmi2SetInteger({name})"),
        )
    }

    fn step(&self, t: f64, h: f64) -> Result<(), String> {
        ok(self.do_step(t, h), &format!("fmi2DoStep at t = {t}"))
    }

    fn read_outputs(&self) -> Result<Vec<f64>, String> {
        self.outputs()
    }

    fn read_real(&self, name: &str) -> Result<f64, String> {
        self.real(name)
    }

    fn put_time(&self, t: f64) -> Result<(), String> {
        // SAFETY: `self.c` is live (the contract of `Instance`).
        unsafe { ok((self.me().fmi2SetTime)(self.c, t), "fmi2SetTime") }
    }

    fn put_states(&self, x: &[f64; STATES]) -> Result<(), String> {
        // SAFETY: `self.c` is live and `x` holds STATES values.
        unsafe {
            ok(
                (self.me().fmi2SetContinuousStates)(self.c, x.as_ptr(), STATES),
                "fmi2SetContinuousStates",
            )
        }
    }

    fn read_derivatives(&self) -> Result<[f64; STATES], String> {
        let mut dx = [0.0; STATES];
        // SAFETY: `self.c` is live and `dx` holds STATES values.
        unsafe {
            ok(
                (self.me().fmi2GetDerivatives)(self.c, dx.as_mut_ptr(), STATES),
                "fmi2GetDerivatives",
            )?
        };
        Ok(dx)
    }

    fn read_indicators(&self) -> Result<[f64; INDICATORS], String> {
        let mut z = [0.0; INDICATORS];
        // SAFETY: `self.c` is live and `z` holds INDICATORS values.
        unsafe {
            ok(
                (self.me().fmi2GetEventIndicators)(self.c, z.as_mut_ptr(), INDICATORS),
                "fmi2GetEventIndicators",
            )?
        };
        Ok(z)
    }

    fn enter_event(&self) -> Result<(), String> {
        // SAFETY: `self.c` is live.
        unsafe { ok((self.me().fmi2EnterEventMode)(self.c), "fmi2EnterEventMode") }
    }

    fn iterate(
        &self,
        x: &mut [f64; STATES],
        z: &mut [f64; INDICATORS],
        read_states: bool,
    ) -> Result<(), String> {
        self.event_iteration(x, z, read_states)
    }
}

/// The FMI 2.0 instances of the checks, through [`Face`].
fn fmi2_start<'a>(fmu: &'a Fmu<'a>) -> Box<Start<'a>> {
    Box::new(move |model_exchange, reals, integers| {
        let kind = if model_exchange {
            fmi2ModelExchange
        } else {
            fmi2CoSimulation
        };
        let instance = fmu.instantiate(kind)?;
        instance.initialize(0.0, reals, integers)?;
        Ok(Box::new(instance) as Box<dyn Face + 'a>)
    })
}

/// The maneuvers in Co-Simulation, recorded as `{prefix}cs.<maneuver>.*`.
fn maneuvers(start: &Start, prefix: &str, records: &mut Records) -> Result<(), String> {
    for maneuver in &MANEUVERS {
        let first = (maneuver.inputs)(0.0, 0.0, 1);
        let instance = start(
            false,
            &[("v", maneuver.start_speed)],
            &[("tyreModel", maneuver.tyres), ("gear", first.gear)],
        )?;
        let mut gear = first.gear;
        let mut w_mot = instance.read_real("w_mot")?;
        for k in 0..steps_of(maneuver.duration, MANEUVER_STEP) {
            let t = k as f64 * MANEUVER_STEP;
            let inputs = (maneuver.inputs)(t, w_mot, gear);
            for (name, value) in [
                ("delta", rounded(inputs.delta)),
                ("phi", inputs.phi),
                ("F_B", inputs.F_B),
            ] {
                instance.put_real(name, value)?;
            }
            if inputs.gear != gear {
                instance.put_integer("gear", inputs.gear)?;
                gear = inputs.gear;
            }
            instance
                .step(t, MANEUVER_STEP)
                .map_err(|e| format!("{}: {e}", maneuver.name))?;
            let outputs = instance.read_outputs()?;
            w_mot = outputs[14];
            records.numbers(&format!("{prefix}cs.{}.{}", maneuver.name, k + 1), &outputs);
        }
        records.numbers(
            &format!("{prefix}cs.{}.final_gear", maneuver.name),
            &[f64::from(gear)],
        );
    }
    Ok(())
}

/// Model Exchange, integrated by classic Runge-Kutta at a fixed step: a car
/// at 3 m/s braked to a stop (an event), held, then released with throttle
/// (the pull-away event) and steered; recorded as `{prefix}me.*`.
fn model_exchange(start: &Start, prefix: &str, records: &mut Records) -> Result<(), String> {
    let instance = start(true, &[("v", 3.0), ("F_B", 6000.0)], &[("gear", 1)])?;
    let mut events = 0usize;
    let mut x = [0.0; STATES];
    let mut z = [0.0; INDICATORS];
    instance.iterate(&mut x, &mut z, true)?;
    let steps = steps_of(6.0, RK4_STEP);
    let inputs = |t: f64| -> [(&str, f64); 3] {
        if t < 2.0 {
            [("F_B", 6000.0), ("phi", 0.0), ("delta", 0.0)]
        } else {
            [("F_B", 0.0), ("phi", 0.6), ("delta", 0.05)]
        }
    };
    // The derivatives at (t, x) with the inputs of the step that starts at t0.
    let derivatives = |t: f64, t0: f64, x: &[f64; STATES]| -> Result<[f64; STATES], String> {
        instance.put_time(t)?;
        instance.put_states(x)?;
        for (name, value) in inputs(t0) {
            instance.put_real(name, value)?;
        }
        instance.read_derivatives()
    };
    for k in 0..steps {
        let t = k as f64 * RK4_STEP;
        let h = RK4_STEP;
        let k1 = derivatives(t, t, &x)?;
        let k2 = derivatives(t + h / 2.0, t, &along(&x, &k1, h / 2.0))?;
        let k3 = derivatives(t + h / 2.0, t, &along(&x, &k2, h / 2.0))?;
        let k4 = derivatives(t + h, t, &along(&x, &k3, h))?;
        for i in 0..STATES {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        let dx = derivatives(t + h, t + h, &x)?;
        let before = z;
        z = instance.read_indicators()?;
        let crossed = before.iter().zip(&z).any(|(a, b)| (*a > 0.0) != (*b > 0.0));
        if crossed {
            events += 1;
            instance.enter_event()?;
            instance.iterate(&mut x, &mut z, false)?;
            records.numbers(&format!("{prefix}me.event.{events}"), &[t + h]);
        }
        if (k + 1) % 10 == 0 {
            let row: Vec<f64> = x.iter().chain(&dx).chain(&z).copied().collect();
            records.numbers(&format!("{prefix}me.{}", k + 1), &row);
        }
    }
    if events < 2 {
        return Err(format!(
            "Model Exchange saw {events} events; the car must stop and pull away"
        ));
    }
    records.numbers(&format!("{prefix}me.events"), &[events as f64]);
    Ok(())
}

fn along(x: &[f64; STATES], dx: &[f64; STATES], h: f64) -> [f64; STATES] {
    std::array::from_fn(|i| x[i] + h * dx[i])
}

/// Calls the FMU must refuse, or accept with a warning, with the statuses
/// docs/fmu.md gives them.
fn bad_calls(fmu: &Fmu, records: &mut Records) -> Result<(), String> {
    let api = fmu.api;
    let foreign = CString::new("{00000000-0000-0000-0000-000000000000}").expect("no NUL");
    let refused = fmu.instantiate_with_guid(fmi2CoSimulation, &foreign);
    records.numbers(
        "status.instantiate_foreign_guid_is_null",
        &[f64::from(u8::from(refused.is_null()))],
    );
    if !refused.is_null() {
        return Err("fmi2Instantiate accepted another FMU's GUID".into());
    }

    // Each refusal on an instance of its own, as an instance that returned
    // fmi2Error may only be freed or reset.
    let fresh = || -> Result<Instance<'_>, String> {
        let instance = fmu.instantiate(fmi2CoSimulation)?;
        instance.initialize(0.0, &[], &[])?;
        Ok(instance)
    };
    let instance = fmu.instantiate(fmi2CoSimulation)?;
    records.status(
        "do_step_before_initialization",
        instance.do_step(0.0, 0.01),
        fmi2Error,
    )?;

    let instance = fresh()?;
    let unknown: fmi2ValueReference = 999_999;
    let mut value = 0.0;
    // SAFETY: `instance.c` is live; one value reference and one value.
    let status = unsafe { (api.fmi2GetReal)(instance.c, &unknown, 1, &mut value) };
    records.status("get_real_unknown_reference", status, fmi2Error)?;

    let instance = fresh()?;
    records.status(
        "set_real_nan",
        instance.set_real("delta", f64::NAN),
        fmi2Error,
    )?;

    let instance = fresh()?;
    records.status(
        "set_real_out_of_range_is_clamped",
        instance.set_real("phi", 2.0),
        fmi2Warning,
    )?;
    records.numbers("status.clamped_phi", &[instance.real("phi")?]);

    let instance = fresh()?;
    records.status(
        "do_step_negative_size",
        instance.do_step(0.0, -0.01),
        fmi2Error,
    )?;

    let instance = fresh()?;
    records.status("do_step_wrong_time", instance.do_step(1.0, 0.01), fmi2Error)?;

    let instance = fresh()?;
    let category = c"noSuchCategory";
    let categories = [category.as_ptr()];
    // SAFETY: `instance.c` is live; one category, a NUL-terminated string.
    let status = unsafe { (api.fmi2SetDebugLogging)(instance.c, fmi2True, 1, categories.as_ptr()) };
    records.status("set_debug_logging_unknown_category", status, fmi2Error)?;

    let instance = fresh()?;
    let state = instance.get_state()?;
    let mut bytes = instance.serialize(state)?;
    let mut size = 0;
    // SAFETY: `instance.c` is live and `state` one of its FMU states.
    let status = unsafe { (api.fmi2SerializedFMUstateSize)(instance.c, state, &mut size) };
    ok(status, "fmi2SerializedFMUstateSize")?;
    // SAFETY: `bytes` holds `size` bytes; the FMU may write only `size - 1`.
    let status = unsafe {
        (api.fmi2SerializeFMUstate)(instance.c, state, bytes.as_mut_ptr().cast(), size - 1)
    };
    records.status("serialize_into_short_buffer", status, fmi2Error)?;
    instance.free_state(state)?;

    let instance = fresh()?;
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x55;
    records.status(
        "deserialize_corrupted",
        instance.deserialize(&bytes).0,
        fmi2Error,
    )?;
    bytes[middle] ^= 0x55;

    let instance = fresh()?;
    records.status(
        "deserialize_truncated",
        instance.deserialize(&bytes[..bytes.len() - 1]).0,
        fmi2Error,
    )?;

    let instance = fresh()?;
    records.status(
        "set_fmu_state_null",
        // SAFETY: `instance.c` is live; the FMU must refuse the null state.
        unsafe { (api.fmi2SetFMUstate)(instance.c, null_mut()) },
        fmi2Error,
    )?;

    let instance = fresh()?;
    let wrong_length = [0.0; STATES + 1];
    records.status(
        "set_continuous_states_in_co_simulation",
        // SAFETY: `instance.c` is live and `wrong_length` holds `len()` values.
        unsafe {
            (fmu.me.fmi2SetContinuousStates)(instance.c, wrong_length.as_ptr(), wrong_length.len())
        },
        fmi2Error,
    )?;

    records.status(
        "do_step_null_instance",
        // SAFETY: a null instance, which the FMU must refuse without reading it.
        unsafe { (api.fmi2DoStep)(null_mut(), 0.0, 0.01, fmi2True) },
        fmi2Error,
    )?;
    Ok(())
}
