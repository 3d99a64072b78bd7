//! The driver FMU (`SingleTrackDriver`, Co-Simulation only) as the leak
//! check exercises it: [`Driver::run_cycle`] instantiates it through both
//! FMI versions, drives it along the lane change through an up- and a
//! downshift, gets, sets, serializes and deserializes FMU states, makes the
//! bad calls its tests make (each refused with `Error`), and frees every
//! instance and state, so that valgrind sees whatever one cycle leaks.
//!
//! The FMI 2.0 archive is `$SINGLETRACK_DRIVER_FMU`, else
//! `target/fmu/SingleTrackDriver.fmu`; the FMI 3.0 one
//! `$SINGLETRACK_DRIVER_FMU3`, else `target/fmu/SingleTrackDriver-fmi3.fmu`.

use std::ffi::{CString, c_void};
use std::path::{Path, PathBuf};
use std::ptr::{null, null_mut};

use crate::fmi2::{
    fmi2CoSimulation, fmi2Component, fmi2Error, fmi2False, fmi2ModelExchange, fmi2OK, fmi2True,
};
use crate::fmi3::{self, fmi3Error, fmi3Instance, fmi3OK};
use crate::logger::{Log, callbacks, environment, fmi3_logger};
use crate::model_description::ModelDescription;
use crate::package::archive_file;

/// The driver's FMI 2.0 functions: the common ones and Co-Simulation's, all
/// it exports.
pub mod fmi2 {
    #![allow(non_snake_case)]
    use crate::fmi2::*;

    crate::c_api::api! {
        "The FMI 2.0 functions of the driver FMU that the leak check calls.";
        fmi2SetDebugLogging: fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status;
        fmi2Instantiate: fn(fmi2String, std::ffi::c_int, fmi2String, fmi2String,
            *const fmi2CallbackFunctions, fmi2Boolean, fmi2Boolean) -> fmi2Component;
        fmi2FreeInstance: fn(fmi2Component);
        fmi2SetupExperiment: fn(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean,
            fmi2Real) -> fmi2Status;
        fmi2EnterInitializationMode: fn(fmi2Component) -> fmi2Status;
        fmi2ExitInitializationMode: fn(fmi2Component) -> fmi2Status;
        fmi2Terminate: fn(fmi2Component) -> fmi2Status;
        fmi2GetReal: fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real)
            -> fmi2Status;
        fmi2GetInteger: fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Integer)
            -> fmi2Status;
        fmi2SetReal: fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real)
            -> fmi2Status;
        fmi2SetInteger: fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer)
            -> fmi2Status;
        fmi2GetFMUstate: fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
        fmi2SetFMUstate: fn(fmi2Component, fmi2FMUstate) -> fmi2Status;
        fmi2FreeFMUstate: fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
        fmi2SerializedFMUstateSize: fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status;
        fmi2SerializeFMUstate: fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize)
            -> fmi2Status;
        fmi2DeSerializeFMUstate: fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate)
            -> fmi2Status;
        fmi2DoStep: fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
    }
}

/// Where the driver's FMI 2.0 archive is.
pub fn driver_path() -> PathBuf {
    archive_path("SINGLETRACK_DRIVER_FMU", "SingleTrackDriver.fmu")
}

/// Where the driver's FMI 3.0 archive is.
pub fn driver3_path() -> PathBuf {
    archive_path("SINGLETRACK_DRIVER_FMU3", "SingleTrackDriver-fmi3.fmu")
}

fn archive_path(variable: &str, file: &str) -> PathBuf {
    match std::env::var_os(variable) {
        Some(path) => PathBuf::from(path),
        None => Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../target/fmu")
            .join(file),
    }
}

/// The communication step of the cycle [s]: long, so that a few steps pass
/// the driver's least time between shifts (`t_shift`, 1 s).
const STEP: f64 = 0.1;
/// The steps of a cycle, per version.
const STEPS: usize = 30;
/// The engine speed the cycle feeds the driver [rad/s]: above `w_up`
/// (450) for the first 1.5 s, so that it shifts up once `t_shift` has
/// passed, then below `w_down` (200), so that it shifts down again.
fn engine_speed(t: f64) -> f64 {
    if t < 1.5 { 500.0 } else { 150.0 }
}
/// The lane change's course and the gear the cycle starts in.
const COURSE: i32 = 1;
const GEAR_START: i32 = 3;
/// The speed the cycle feeds the driver [m/s].
const SPEED: f64 = 22.0;

/// What the driver's cycles did, for the loop's last line.
#[derive(Debug, Default)]
pub struct Tally {
    pub cycles: u64,
    pub instances: u64,
    pub fmi3_instances: u64,
    pub steps: u64,
    pub shifts: u64,
    pub states_created: u64,
    pub refused_calls: u64,
    pub messages: u64,
}

impl std::fmt::Display for Tally {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} driver cycles: {} FMI 2.0 and {} FMI 3.0 instances, {} communication steps, {} \
             shifts, {} FMU states created, {} refused calls, {} messages logged",
            self.cycles,
            self.instances,
            self.fmi3_instances,
            self.steps,
            self.shifts,
            self.states_created,
            self.refused_calls,
            self.messages
        )
    }
}

/// The value references of the variables the cycle uses.
#[derive(Debug)]
struct References {
    inputs: [u32; 5],
    outputs: Vec<u32>,
    gear: u32,
    course: u32,
    gear_start: u32,
}

impl References {
    fn of(model: &ModelDescription) -> Result<References, String> {
        let vr = |name: &str| {
            model
                .find(name)
                .map(|v| v.value_reference)
                .ok_or(format!("the driver's model description has no {name}"))
        };
        Ok(References {
            inputs: [vr("x")?, vr("y")?, vr("psi")?, vr("v")?, vr("w_mot")?],
            outputs: model
                .with_causality("output")
                .filter(|v| v.kind == "Real")
                .map(|v| v.value_reference)
                .collect(),
            gear: vr("gear")?,
            course: vr("course")?,
            gear_start: vr("gear_start")?,
        })
    }
}

/// The car's motion the cycle feeds the driver at `t`: straight along x at
/// [`SPEED`] from 30 m before the lane change, and [`engine_speed`].
fn inputs(t: f64) -> [f64; 5] {
    [-30.0 + SPEED * t, 0.0, 0.0, SPEED, engine_speed(t)]
}

/// The driver FMU of both versions, loaded.
#[derive(Debug)]
pub struct Driver {
    api: fmi2::Api,
    api3: fmi3::Api,
    guid: CString,
    /// The FMI 2.0 value references, which FMI 3.0's are too (docs/driver.md).
    references: References,
}

/// Unpacks `binary` of `archive` into the temporary folder and loads it with
/// `load`; the file is removed once loaded.
fn load<T>(
    archive: &Path,
    binary: &str,
    load: impl FnOnce(&Path) -> Result<T, String>,
) -> Result<T, String> {
    let bytes = archive_file(archive, binary)?;
    let directory = std::env::temp_dir().join("singletrack-test-kit");
    std::fs::create_dir_all(&directory)
        .map_err(|e| format!("cannot create {}: {e}", directory.display()))?;
    let name = archive.file_stem().unwrap_or_default().to_string_lossy();
    let path = directory.join(format!("{name}-{}.so", std::process::id()));
    std::fs::write(&path, bytes)
        .map_err(|e| format!("cannot unpack the binary to {}: {e}", path.display()))?;
    let loaded = load(&path);
    let _ = std::fs::remove_file(&path);
    loaded
}

fn description(archive: &Path) -> Result<ModelDescription, String> {
    let xml = String::from_utf8(archive_file(archive, "modelDescription.xml")?).map_err(|e| {
        format!(
            "{}: modelDescription.xml is not UTF-8: {e}",
            archive.display()
        )
    })?;
    Ok(crate::model_description::parse(&xml))
}

/// Fails naming `what` unless `status` is `expected`.
fn expect(status: i32, expected: i32, what: &str) -> Result<(), String> {
    if status == expected {
        Ok(())
    } else {
        Err(format!(
            "the driver's {what} returned status {status}, not {expected}"
        ))
    }
}

impl Driver {
    /// The driver packed in the FMI 2.0 archive `archive` and the FMI 3.0
    /// archive `archive3`.
    pub fn open(archive: &Path, archive3: &Path) -> Result<Driver, String> {
        let model = description(archive)?;
        Ok(Driver {
            api: load(
                archive,
                "binaries/linux64/SingleTrackDriver.so",
                fmi2::Api::load,
            )?,
            api3: load(
                archive3,
                "binaries/x86_64-linux/SingleTrackDriver.so",
                fmi3::Api::load,
            )?,
            guid: CString::new(model.guid.clone())
                .map_err(|_| "the driver's GUID holds a NUL".to_string())?,
            references: References::of(&model)?,
        })
    }

    /// `cycles` cycles.
    pub fn run(&self, cycles: u64) -> Result<Tally, String> {
        let mut tally = Tally::default();
        for _ in 0..cycles {
            self.run_cycle(&mut tally)?;
        }
        Ok(tally)
    }

    /// One cycle: FMI 2.0, then FMI 3.0.
    pub fn run_cycle(&self, tally: &mut Tally) -> Result<(), String> {
        let log = Log::default();
        self.fmi2_cycle(&log, tally)?;
        self.fmi3_cycle(&log, tally)?;
        tally.messages += log.len() as u64;
        tally.cycles += 1;
        Ok(())
    }

    /// A new FMI 2.0 instance of `kind` logging into `log`, or null.
    fn instantiate2(&self, log: &Log, kind: i32, guid: &CString) -> fmi2Component {
        let callbacks = callbacks(log);
        // SAFETY: the strings are NUL-terminated and live for the call, as
        // do the callbacks; `log` outlives every instance of the cycle.
        unsafe {
            (self.api.fmi2Instantiate)(
                c"driver".as_ptr(),
                kind,
                guid.as_ptr(),
                null(),
                &callbacks,
                fmi2False,
                fmi2True,
            )
        }
    }

    /// An FMI 2.0 Co-Simulation instance in initialization mode, with the
    /// lane change and the start gear set, or the exited one if `exit`.
    fn initialized2(
        &self,
        log: &Log,
        tally: &mut Tally,
        exit: bool,
    ) -> Result<Instance2<'_>, String> {
        let c = self.instantiate2(log, fmi2CoSimulation, &self.guid);
        if c.is_null() {
            return Err("the driver's fmi2Instantiate returned null".into());
        }
        tally.instances += 1;
        let instance = Instance2 { api: &self.api, c };
        let r = &self.references;
        let api = &self.api;
        // SAFETY: `c` is live; each array holds the count passed.
        unsafe {
            expect(
                (api.fmi2SetDebugLogging)(c, fmi2True, 0, null()),
                fmi2OK,
                "fmi2SetDebugLogging",
            )?;
            expect(
                (api.fmi2SetupExperiment)(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                fmi2OK,
                "fmi2SetupExperiment",
            )?;
            expect(
                (api.fmi2EnterInitializationMode)(c),
                fmi2OK,
                "fmi2EnterInitializationMode",
            )?;
            expect(
                (api.fmi2SetInteger)(c, &r.course, 1, &COURSE),
                fmi2OK,
                "fmi2SetInteger(course)",
            )?;
            expect(
                (api.fmi2SetInteger)(c, &r.gear_start, 1, &GEAR_START),
                fmi2OK,
                "fmi2SetInteger(gear_start)",
            )?;
            if exit {
                expect(
                    (api.fmi2ExitInitializationMode)(c),
                    fmi2OK,
                    "fmi2ExitInitializationMode",
                )?;
            }
        }
        Ok(instance)
    }

    /// One FMI 2.0 step of the live instance `c` at `t` with the cycle's
    /// inputs; returns the gear and the Real outputs.
    fn step2(&self, c: fmi2Component, t: f64) -> Result<(i32, Vec<f64>), String> {
        let api = &self.api;
        let r = &self.references;
        let values = inputs(t);
        let mut gear = 0;
        let mut outputs = vec![0.0; r.outputs.len()];
        // SAFETY: `c` is live; each array holds the count passed.
        unsafe {
            expect(
                (api.fmi2SetReal)(c, r.inputs.as_ptr(), 5, values.as_ptr()),
                fmi2OK,
                "fmi2SetReal(inputs)",
            )?;
            expect((api.fmi2DoStep)(c, t, STEP, fmi2True), fmi2OK, "fmi2DoStep")?;
            expect(
                (api.fmi2GetInteger)(c, &r.gear, 1, &mut gear),
                fmi2OK,
                "fmi2GetInteger(gear)",
            )?;
            expect(
                (api.fmi2GetReal)(c, r.outputs.as_ptr(), r.outputs.len(), outputs.as_mut_ptr()),
                fmi2OK,
                "fmi2GetReal(outputs)",
            )?;
        }
        Ok((gear, outputs))
    }

    fn fmi2_cycle(&self, log: &Log, tally: &mut Tally) -> Result<(), String> {
        let api = &self.api;
        let r = &self.references;
        // Refused at instantiation: Model Exchange, another FMU's GUID.
        let foreign = CString::new("{00000000-0000-0000-0000-000000000000}").expect("no NUL");
        for (kind, guid, what) in [
            (fmi2ModelExchange, &self.guid, "Model Exchange"),
            (fmi2CoSimulation, &foreign, "another GUID"),
        ] {
            let c = self.instantiate2(log, kind, guid);
            if !c.is_null() {
                // SAFETY: the instance the FMU wrongly returned, freed once.
                unsafe { (api.fmi2FreeInstance)(c) };
                return Err(format!("the driver's fmi2Instantiate accepted {what}"));
            }
            tally.refused_calls += 1;
        }

        let instance = self.initialized2(log, tally, true)?;
        let c = instance.c;
        let mut gear = GEAR_START;
        let mut history = Vec::new();
        let mut saved = null_mut();
        for k in 0..STEPS {
            let (now, outputs) = self.step2(c, k as f64 * STEP)?;
            if now != gear {
                tally.shifts += 1;
                gear = now;
            }
            if k >= STEPS / 2 {
                history.extend(outputs.iter().map(|v| v.to_bits()));
            }
            if k + 1 == STEPS / 2 {
                // SAFETY: `c` is live; `saved` is writable.
                let status = unsafe { (api.fmi2GetFMUstate)(c, &mut saved) };
                expect(status, fmi2OK, "fmi2GetFMUstate")?;
                tally.states_created += 1;
            }
            tally.steps += 1;
        }
        // The second half again from the state restored, then from its
        // serialized copy: the same bits.
        let rerun = |state| -> Result<Vec<u64>, String> {
            // SAFETY: `c` is live and `state` one of its states.
            let status = unsafe { (api.fmi2SetFMUstate)(c, state) };
            expect(status, fmi2OK, "fmi2SetFMUstate")?;
            let mut bits = Vec::new();
            for k in STEPS / 2..STEPS {
                let (_, outputs) = self.step2(c, k as f64 * STEP)?;
                bits.extend(outputs.iter().map(|v| v.to_bits()));
            }
            Ok(bits)
        };
        let restored = rerun(saved)?;
        let mut size = 0;
        // SAFETY: `c` is live and `saved` one of its states; `bytes` holds `size` bytes.
        let mut bytes = unsafe {
            expect(
                (api.fmi2SerializedFMUstateSize)(c, saved, &mut size),
                fmi2OK,
                "fmi2SerializedFMUstateSize",
            )?;
            let mut bytes = vec![0u8; size];
            expect(
                (api.fmi2SerializeFMUstate)(c, saved, bytes.as_mut_ptr().cast(), size),
                fmi2OK,
                "fmi2SerializeFMUstate",
            )?;
            // Too short a buffer: refused.
            expect(
                (api.fmi2SerializeFMUstate)(c, saved, bytes.as_mut_ptr().cast(), size - 1),
                fmi2Error,
                "fmi2SerializeFMUstate into a short buffer",
            )?;
            bytes
        };
        tally.refused_calls += 1;
        let mut copy = null_mut();
        // SAFETY: `c` is live; `bytes` holds `bytes.len()` bytes.
        unsafe {
            expect(
                (api.fmi2DeSerializeFMUstate)(c, bytes.as_ptr().cast(), bytes.len(), &mut copy),
                fmi2OK,
                "fmi2DeSerializeFMUstate",
            )?;
        }
        tally.states_created += 1;
        let deserialized = rerun(copy)?;
        if restored != history || deserialized != history {
            return Err(
                "the driver's FMI 2.0 run from a restored or deserialized FMU state differs".into(),
            );
        }
        // SAFETY: `saved` is one of the instance's states, freed once; `copy`
        // is left for fmi2FreeInstance to free.
        unsafe {
            expect(
                (api.fmi2FreeFMUstate)(c, &mut saved),
                fmi2OK,
                "fmi2FreeFMUstate",
            )?;
            expect((api.fmi2Terminate)(c), fmi2OK, "fmi2Terminate")?;
        }
        drop(instance);

        // The bad calls, each on an instance of its own, as one that
        // returned fmi2Error may only be freed.
        // All but the negative step in initialization mode, which they may
        // be called in: building the course at its end is the costly part
        // of an instance, and what valgrind sees of it the driven instance
        // has shown.
        let fresh = |tally: &mut Tally| self.initialized2(log, tally, false);
        let instance = fresh(tally)?;
        expect(
            // SAFETY: `instance.c` is live; no step in initialization mode.
            unsafe { (api.fmi2DoStep)(instance.c, 0.0, STEP, fmi2True) },
            fmi2Error,
            "fmi2DoStep in initialization mode",
        )?;
        let unknown = 999_999u32;
        let mut value = 0.0;
        let instance = fresh(tally)?;
        expect(
            // SAFETY: `instance.c` is live; one value reference and one value.
            unsafe { (api.fmi2GetReal)(instance.c, &unknown, 1, &mut value) },
            fmi2Error,
            "fmi2GetReal of an unknown value reference",
        )?;
        let instance = fresh(tally)?;
        expect(
            // SAFETY: as above.
            unsafe { (api.fmi2SetReal)(instance.c, &r.inputs[0], 1, &f64::NAN) },
            fmi2Error,
            "fmi2SetReal(x = NaN)",
        )?;
        let instance = self.initialized2(log, tally, true)?;
        expect(
            // SAFETY: `instance.c` is live; a negative step is refused.
            unsafe { (api.fmi2DoStep)(instance.c, 0.0, -STEP, fmi2True) },
            fmi2Error,
            "fmi2DoStep of a negative step",
        )?;
        let instance = fresh(tally)?;
        let middle = bytes.len() / 2;
        bytes[middle] ^= 0x55;
        let mut state = null_mut();
        expect(
            // SAFETY: `instance.c` is live; `bytes` holds `bytes.len()` bytes.
            unsafe {
                (api.fmi2DeSerializeFMUstate)(
                    instance.c,
                    bytes.as_ptr().cast(),
                    bytes.len(),
                    &mut state,
                )
            },
            fmi2Error,
            "fmi2DeSerializeFMUstate of corrupted bytes",
        )?;
        bytes[middle] ^= 0x55;
        let instance = fresh(tally)?;
        expect(
            // SAFETY: as above, one byte fewer.
            unsafe {
                (api.fmi2DeSerializeFMUstate)(
                    instance.c,
                    bytes.as_ptr().cast(),
                    bytes.len() - 1,
                    &mut state,
                )
            },
            fmi2Error,
            "fmi2DeSerializeFMUstate of truncated bytes",
        )?;
        let instance = fresh(tally)?;
        expect(
            // SAFETY: `instance.c` is live; the null state is refused.
            unsafe { (api.fmi2SetFMUstate)(instance.c, null_mut()) },
            fmi2Error,
            "fmi2SetFMUstate(null)",
        )?;
        drop(instance);
        expect(
            // SAFETY: a null instance, which the FMU refuses without reading it.
            unsafe { (api.fmi2DoStep)(null_mut(), 0.0, STEP, fmi2True) },
            fmi2Error,
            "fmi2DoStep(null)",
        )?;
        tally.refused_calls += 7;
        Ok(())
    }

    /// An FMI 3.0 Co-Simulation instance logging into `log`, in
    /// initialization mode with the lane change and the start gear set, or
    /// the exited one if `exit`.
    fn initialized3(
        &self,
        log: &Log,
        tally: &mut Tally,
        exit: bool,
    ) -> Result<Instance3<'_>, String> {
        let api = &self.api3;
        let r = &self.references;
        // SAFETY: the strings are NUL-terminated and live for the call;
        // `log` outlives the instance.
        let c = unsafe {
            (api.fmi3InstantiateCoSimulation)(
                c"driver".as_ptr(),
                self.guid.as_ptr(),
                null(),
                false,
                true,
                false,
                false,
                null(),
                0,
                environment(log),
                Some(fmi3_logger()),
                None,
            )
        };
        if c.is_null() {
            return Err("the driver's fmi3InstantiateCoSimulation returned null".into());
        }
        tally.fmi3_instances += 1;
        let instance = Instance3 { api, c };
        // SAFETY: `c` is live; each array holds the count passed.
        unsafe {
            expect(
                (api.fmi3EnterInitializationMode)(c, false, 0.0, 0.0, false, 0.0),
                fmi3OK,
                "fmi3EnterInitializationMode",
            )?;
            expect(
                (api.fmi3SetInt32)(c, &r.course, 1, &COURSE, 1),
                fmi3OK,
                "fmi3SetInt32(course)",
            )?;
            expect(
                (api.fmi3SetInt32)(c, &r.gear_start, 1, &GEAR_START, 1),
                fmi3OK,
                "fmi3SetInt32(gear_start)",
            )?;
            if exit {
                expect(
                    (api.fmi3ExitInitializationMode)(c),
                    fmi3OK,
                    "fmi3ExitInitializationMode",
                )?;
            }
        }
        Ok(instance)
    }

    /// One FMI 3.0 step at `t` with the cycle's inputs; returns the gear.
    fn step3(&self, c: fmi3Instance, t: f64) -> Result<i32, String> {
        let api = &self.api3;
        let r = &self.references;
        let values = inputs(t);
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
        let mut gear = 0;
        // SAFETY: `c` is live; each array holds the count passed.
        unsafe {
            expect(
                (api.fmi3SetFloat64)(c, r.inputs.as_ptr(), 5, values.as_ptr(), 5),
                fmi3OK,
                "fmi3SetFloat64(inputs)",
            )?;
            expect(
                (api.fmi3DoStep)(
                    c,
                    t,
                    STEP,
                    true,
                    &mut event,
                    &mut terminate,
                    &mut early,
                    &mut last,
                ),
                fmi3OK,
                "fmi3DoStep",
            )?;
            expect(
                (api.fmi3GetInt32)(c, &r.gear, 1, &mut gear, 1),
                fmi3OK,
                "fmi3GetInt32(gear)",
            )?;
        }
        Ok(gear)
    }

    fn fmi3_cycle(&self, log: &Log, tally: &mut Tally) -> Result<(), String> {
        let api = &self.api3;
        // Refused at instantiation: Model Exchange, Scheduled Execution.
        // SAFETY: the strings are NUL-terminated and live for the calls.
        let refused = unsafe {
            [
                (api.fmi3InstantiateModelExchange)(
                    c"driver".as_ptr(),
                    self.guid.as_ptr(),
                    null(),
                    false,
                    true,
                    environment(log),
                    Some(fmi3_logger()),
                ),
                (api.fmi3InstantiateScheduledExecution)(
                    c"driver".as_ptr(),
                    self.guid.as_ptr(),
                    null(),
                    false,
                    true,
                    environment(log),
                    Some(fmi3_logger()),
                    None,
                    None,
                    None,
                ),
            ]
        };
        for c in refused {
            if !c.is_null() {
                // SAFETY: the instance the FMU wrongly returned, freed once.
                unsafe { (api.fmi3FreeInstance)(c) };
                return Err("the driver accepted an FMI 3.0 interface it lacks".into());
            }
            tally.refused_calls += 1;
        }

        let instance = self.initialized3(log, tally, true)?;
        let c = instance.c;
        let mut gear = GEAR_START;
        let mut saved: *mut c_void = null_mut();
        for k in 0..STEPS {
            let now = self.step3(c, k as f64 * STEP)?;
            if now != gear {
                tally.shifts += 1;
                gear = now;
            }
            if k + 1 == STEPS / 2 {
                expect(
                    // SAFETY: `c` is live; `saved` is writable.
                    unsafe { (api.fmi3GetFMUState)(c, &mut saved) },
                    fmi3OK,
                    "fmi3GetFMUState",
                )?;
                tally.states_created += 1;
            }
            tally.steps += 1;
        }
        let mut size = 0;
        // SAFETY: `c` is live and `saved` one of its states; `bytes` holds `size` bytes.
        let bytes = unsafe {
            expect(
                (api.fmi3SerializedFMUStateSize)(c, saved, &mut size),
                fmi3OK,
                "fmi3SerializedFMUStateSize",
            )?;
            let mut bytes = vec![0u8; size];
            expect(
                (api.fmi3SerializeFMUState)(c, saved, bytes.as_mut_ptr(), size),
                fmi3OK,
                "fmi3SerializeFMUState",
            )?;
            expect((api.fmi3SetFMUState)(c, saved), fmi3OK, "fmi3SetFMUState")?;
            bytes
        };
        let restored = (STEPS / 2..STEPS)
            .map(|k| self.step3(c, k as f64 * STEP))
            .collect::<Result<Vec<i32>, String>>()?;
        let mut copy = null_mut();
        // SAFETY: `c` is live; `bytes` holds `bytes.len()` bytes.
        unsafe {
            expect(
                (api.fmi3DeserializeFMUState)(c, bytes.as_ptr(), bytes.len(), &mut copy),
                fmi3OK,
                "fmi3DeserializeFMUState",
            )?;
            expect((api.fmi3SetFMUState)(c, copy), fmi3OK, "fmi3SetFMUState")?;
        }
        tally.states_created += 1;
        let deserialized = (STEPS / 2..STEPS)
            .map(|k| self.step3(c, k as f64 * STEP))
            .collect::<Result<Vec<i32>, String>>()?;
        if restored != deserialized || restored.last() != Some(&gear) {
            return Err(
                "the driver's FMI 3.0 runs from a restored and a deserialized FMU state differ"
                    .into(),
            );
        }
        let mut unknown_value = 0.0;
        // SAFETY: `c` is live; the bad calls are refused without reading
        // more than the counts say.
        unsafe {
            expect(
                (api.fmi3FreeFMUState)(c, &mut saved),
                fmi3OK,
                "fmi3FreeFMUState",
            )?;
            expect(
                (api.fmi3EnterContinuousTimeMode)(c),
                fmi3Error,
                "fmi3EnterContinuousTimeMode of Co-Simulation",
            )?;
        }
        drop(instance);
        let instance = self.initialized3(log, tally, false)?;
        // SAFETY: as above.
        unsafe {
            expect(
                (api.fmi3GetFloat64)(instance.c, &999_999, 1, &mut unknown_value, 1),
                fmi3Error,
                "fmi3GetFloat64 of an unknown value reference",
            )?;
        }
        let instance = self.initialized3(log, tally, false)?;
        // SAFETY: as above.
        unsafe {
            expect(
                (api.fmi3DeserializeFMUState)(
                    instance.c,
                    bytes.as_ptr(),
                    bytes.len() / 2,
                    &mut copy,
                ),
                fmi3Error,
                "fmi3DeserializeFMUState of truncated bytes",
            )?;
        }
        drop(instance);
        tally.refused_calls += 3;
        Ok(())
    }
}

/// A live FMI 2.0 instance of the driver, freed when dropped.
struct Instance2<'a> {
    api: &'a fmi2::Api,
    c: fmi2Component,
}

impl Drop for Instance2<'_> {
    fn drop(&mut self) {
        // SAFETY: `c` came from fmi2Instantiate and is freed only here.
        unsafe { (self.api.fmi2FreeInstance)(self.c) }
    }
}

/// A live FMI 3.0 instance of the driver, freed when dropped.
struct Instance3<'a> {
    api: &'a fmi3::Api,
    c: fmi3Instance,
}

impl Drop for Instance3<'_> {
    fn drop(&mut self) {
        // SAFETY: `c` came from fmi3InstantiateCoSimulation and is freed only here.
        unsafe { (self.api.fmi3FreeInstance)(self.c) }
    }
}
