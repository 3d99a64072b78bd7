//! Shows the packaged FMU working: loads its binary from the archive, runs the
//! `<DefaultExperiment>` through the C functions, and prints the trajectory.
//!
//! This is what `cargo xtask fmu` ends with, so that whoever builds the FMU
//! sees it drive before handing it on.

use std::path::Path;

use crate::fmi2_types::*;

use crate::packaged_fmu::*;

/// The variables printed, by name.
const SHOWN: [&str; 6] = ["v", "x", "y", "psi", "a_x", "w_mot"];

/// Runs the default experiment of the FMU at `archive` and prints one row per second.
pub fn drive_default_experiment(archive: &Path, unpack_to: &Path) -> Result<(), String> {
    let fmu = PackagedFmu::load(archive, unpack_to)?;
    let (start, stop, step) = (
        fmu.default_experiment("startTime").unwrap_or(0.0),
        fmu.default_experiment("stopTime").unwrap_or(10.0),
        fmu.default_experiment("stepSize").unwrap_or(0.01),
    );
    let references: Vec<u32> = SHOWN
        .iter()
        .map(|name| fmu.value_reference(name))
        .collect::<Result<_, _>>()?;

    // SAFETY: each function is declared with its signature in the FMI 2.0
    // headers, and none is called after `fmu` is dropped at the end.
    unsafe {
        let setup: SetupExperiment = fmu.function("fmi2SetupExperiment")?;
        let enter: Lifecycle = fmu.function("fmi2EnterInitializationMode")?;
        let exit: Lifecycle = fmu.function("fmi2ExitInitializationMode")?;
        let terminate: Lifecycle = fmu.function("fmi2Terminate")?;
        let get_real: GetReal = fmu.function("fmi2GetReal")?;
        let do_step: DoStep = fmu.function("fmi2DoStep")?;
        let free: FreeInstance = fmu.function("fmi2FreeInstance")?;

        let c = fmu.instantiate_silently(c"xtask")?;
        let run = || -> Result<(), String> {
            check(
                setup(c, fmi2False, 0.0, start, fmi2True, stop),
                "fmi2SetupExperiment",
            )?;
            check(enter(c), "fmi2EnterInitializationMode")?;
            check(exit(c), "fmi2ExitInitializationMode")?;
            println!("\nthe default experiment, {start} s to {stop} s in steps of {step} s:");
            println!(
                "{:>6} {}",
                "t [s]",
                SHOWN.map(|n| format!("{n:>12}")).join("")
            );
            let steps = ((stop - start) / step).round() as u64;
            let per_second = (1.0 / step).round().max(1.0) as u64;
            let mut values = vec![0.0; references.len()];
            for k in 0..=steps {
                let t = start + k as f64 * step;
                if k % per_second == 0 || k == steps {
                    check(
                        get_real(
                            c,
                            references.as_ptr(),
                            references.len(),
                            values.as_mut_ptr(),
                        ),
                        "fmi2GetReal",
                    )?;
                    println!(
                        "{t:>6.2} {}",
                        values
                            .iter()
                            .map(|v| format!("{v:>12.5}"))
                            .collect::<String>()
                    );
                }
                if k < steps {
                    check(do_step(c, t, step, fmi2True), "fmi2DoStep")?;
                }
            }
            check(terminate(c), "fmi2Terminate")
        };
        let result = run();
        free(c);
        result
    }
}

/// `fmi3GetVersion` (fmi3FunctionTypes.h).
type GetVersion = unsafe extern "C" fn() -> *const std::ffi::c_char;

/// The first `modelIdentifier` attribute of an FMI 3.0 model description:
/// every interface element names the same one.
fn fmi3_model_identifier(xml: &str) -> Option<String> {
    let start = xml.find("modelIdentifier=\"")? + "modelIdentifier=\"".len();
    let length = xml[start..].find('"')?;
    Some(xml[start..start + length].to_string())
}

/// Loads the Linux x86_64 binary of the FMI 3.0 archive at `archive` and
/// prints the FMI version it reports, which must be FMI 3.0's: the binary
/// is the one the FMI 2.0 archive holds.
pub fn show_fmi3_version(archive: &Path, unpack_to: &Path) -> Result<(), String> {
    let xml = crate::package::read_entry(archive, "modelDescription.xml")?;
    let model_identifier = fmi3_model_identifier(&String::from_utf8_lossy(&xml)).ok_or(format!(
        "the model description of {} names no modelIdentifier",
        archive.display()
    ))?;
    let name = format!("binaries/x86_64-linux/{model_identifier}.so");
    let bytes = crate::package::read_entry(archive, &name)?;
    let binary = unpack_to.join(format!("{model_identifier}-fmi3.so"));
    replace_file(&binary, &bytes)?;
    // SAFETY: the library is the FMU's own binary, whose initialisers do
    // nothing but set up the Rust runtime; fmi3GetVersion has the signature
    // of GetVersion in the FMI 3.0 headers and returns a static string, read
    // before the library is unloaded.
    let version = unsafe {
        let library = libloading::Library::new(&binary)
            .map_err(|e| format!("cannot load {}: {e}", binary.display()))?;
        let get_version = library.get::<GetVersion>(b"fmi3GetVersion").map_err(|e| {
            format!(
                "{name} of {} does not export fmi3GetVersion: {e}",
                archive.display()
            )
        })?;
        let text = get_version();
        if text.is_null() {
            return Err("fmi3GetVersion returned null".into());
        }
        std::ffi::CStr::from_ptr(text)
            .to_string_lossy()
            .into_owned()
    };
    if version != "3.0" {
        return Err(format!(
            "fmi3GetVersion of {name} returned \"{version}\"; an FMI 3.0 binary returns \"3.0\""
        ));
    }
    println!(
        "\n{}: {name} reports FMI version {version}",
        archive.display()
    );
    Ok(())
}

/// Runs the system `scenario` of the packed car and driver (their FMI 2.0
/// Linux x86_64 binaries) in a plain fixed-step master, the systems'
/// communication step and connections, and prints the car's path and the
/// driver's commands once a second and the largest distance of the front
/// axle from the course.
///
/// The master is [`master::run`], Jacobi's, as libcosim's fixed-step
/// algorithm, the one the platform driver runs on every platform.
pub fn drive_system(
    car_archive: &Path,
    driver_archive: &Path,
    scenario: &crate::systems::Scenario,
    unpack_to: &Path,
) -> Result<(), String> {
    use crate::systems::{CONNECTIONS, Component, STEP_SIZE, System};

    let car = PackagedFmu::load(car_archive, unpack_to)?;
    let driver = PackagedFmu::load(driver_archive, unpack_to)?;
    let fmus = [&car, &driver];
    let system = System::new(
        scenario,
        [
            Component {
                name: crate::systems::CAR,
                file: car_archive.display().to_string(),
                description: &car.description,
            },
            Component {
                name: crate::systems::DRIVER,
                file: driver_archive.display().to_string(),
                description: &driver.description,
            },
        ],
    )?;
    let index = |name: &str| usize::from(name == crate::systems::DRIVER);
    let number = |text: &str| {
        text.parse::<f64>()
            .map_err(|_| format!("the system's value {text} is no number"))
    };
    let step = number(STEP_SIZE)?;
    let stop = number(system.scenario().stop_time)?;
    let mut links = Vec::new();
    for (from, output, to, input) in CONNECTIONS {
        let (from, to) = (index(from), index(to));
        let integer = fmus[from]
            .description
            .variables
            .iter()
            .any(|variable| variable.name == output && variable.kind == "Integer");
        links.push(master::Link {
            from,
            output: fmus[from].value_reference(output)?,
            to,
            input: fmus[to].value_reference(input)?,
            integer,
        });
    }
    let shown = [
        (0, "x"),
        (0, "y"),
        (0, "v"),
        (1, "delta"),
        (1, "phi"),
        (1, "F_B"),
    ];
    let shown_references: Vec<(usize, u32)> = shown
        .iter()
        .map(|(at, name)| Ok((*at, fmus[*at].value_reference(name)?)))
        .collect::<Result<_, String>>()?;
    let gear = driver.value_reference("gear")?;
    let e_lat = driver.value_reference("e_lat")?;

    let mut units = Vec::new();
    for (at, fmu) in fmus.iter().enumerate() {
        let unit = Unit::new(fmu)?;
        for (name, kind, value) in system.values(at) {
            let reference = fmu.value_reference(name)?;
            match kind {
                "Integer" => {
                    let value: fmi2Integer = value
                        .parse()
                        .map_err(|_| format!("{name} = {value} is no Integer"))?;
                    master::Unit::set_integer(&unit, reference, value)
                }
                _ => master::Unit::set_real(&unit, reference, number(value)?),
            }
            .map_err(|e| format!("setting {name} = {value}: {e}"))?;
        }
        unit.initialize(stop)?;
        units.push(unit);
    }
    println!(
        "\nthe system {}, 0 s to {stop} s in communication steps of {step} s:",
        system.scenario().name
    );
    println!(
        "{:>6} {}{:>11}{:>6}",
        "t [s]",
        shown.map(|(_, n)| format!("{n:>11}")).join(""),
        "e_lat",
        "gear"
    );
    let steps = master::steps_to(stop, step);
    let per_second = (1.0 / step).round().max(1.0) as u64;
    let mut largest_e_lat: f64 = 0.0;
    let unit_refs: Vec<&dyn master::Unit> =
        units.iter().map(|unit| unit as &dyn master::Unit).collect();
    master::run(&unit_refs, &links, step, steps, &mut |k, t| {
        let e = unit_refs[1].get_real(e_lat)?;
        largest_e_lat = largest_e_lat.max(e.abs());
        if k % per_second == 0 || k == steps {
            let mut row = String::new();
            for (at, reference) in &shown_references {
                row.push_str(&format!("{:>11.4}", unit_refs[*at].get_real(*reference)?));
            }
            let selected = unit_refs[1].get_integer(gear)?;
            println!("{t:>6.2} {row}{e:>11.4}{selected:>6}");
        }
        Ok(())
    })?;
    println!("the front axle was at most {largest_e_lat:.3} m from the course's centre line");
    for unit in &units {
        unit.terminate()?;
    }
    Ok(())
}

/// The shared fixed-step master of the car and the driver.
#[path = "../../tests/platform_driver/src/master.rs"]
mod master;

/// A Co-Simulation instance of a packaged FMU's Linux x86_64 binary, with
/// the functions the master calls; freed when dropped.
struct Unit<'a> {
    fmu: &'a PackagedFmu,
    c: fmi2Component,
    get_real: GetReal,
    get_integer: GetInteger,
    set_real: SetReal,
    set_integer: SetInteger,
    do_step: DoStep,
}

// The contract of every call below: `self.c` is a live instance of the
// binary, whose functions have the signatures of the FMI 2.0 headers; every
// pointer passed points at one value, which the FMU does not keep.
impl<'a> Unit<'a> {
    fn new(fmu: &'a PackagedFmu) -> Result<Unit<'a>, String> {
        // SAFETY: each function is declared with its signature in the FMI
        // 2.0 headers; none is called after `fmu` is dropped, which
        // outlives the unit.
        unsafe {
            let c = fmu.instantiate_silently(c"xtask")?;
            Ok(Unit {
                fmu,
                c,
                get_real: fmu.function("fmi2GetReal")?,
                get_integer: fmu.function("fmi2GetInteger")?,
                set_real: fmu.function("fmi2SetReal")?,
                set_integer: fmu.function("fmi2SetInteger")?,
                do_step: fmu.function("fmi2DoStep")?,
            })
        }
    }

    /// Sets up the experiment from 0 to `stop` and initialises.
    fn initialize(&self, stop: f64) -> Result<(), String> {
        // SAFETY: the contract above.
        unsafe {
            let setup: SetupExperiment = self.fmu.function("fmi2SetupExperiment")?;
            let enter: Lifecycle = self.fmu.function("fmi2EnterInitializationMode")?;
            let exit: Lifecycle = self.fmu.function("fmi2ExitInitializationMode")?;
            check(
                setup(self.c, fmi2False, 0.0, 0.0, fmi2True, stop),
                "fmi2SetupExperiment",
            )?;
            check(enter(self.c), "fmi2EnterInitializationMode")?;
            check(exit(self.c), "fmi2ExitInitializationMode")
        }
    }

    fn terminate(&self) -> Result<(), String> {
        // SAFETY: the contract above.
        unsafe {
            let terminate: Lifecycle = self.fmu.function("fmi2Terminate")?;
            check(terminate(self.c), "fmi2Terminate")
        }
    }
}

impl Drop for Unit<'_> {
    fn drop(&mut self) {
        // SAFETY: `c` came from fmi2Instantiate and is freed only here.
        unsafe {
            if let Ok(free) = self.fmu.function::<FreeInstance>("fmi2FreeInstance") {
                free(self.c);
            }
        }
    }
}

impl master::Unit for Unit<'_> {
    fn get_real(&self, reference: u32) -> Result<f64, String> {
        let mut value = 0.0;
        // SAFETY: the contract above.
        let status = unsafe { (self.get_real)(self.c, &reference, 1, &mut value) };
        check(status, "fmi2GetReal")?;
        Ok(value)
    }

    fn get_integer(&self, reference: u32) -> Result<i32, String> {
        let mut value = 0;
        // SAFETY: the contract above.
        let status = unsafe { (self.get_integer)(self.c, &reference, 1, &mut value) };
        check(status, "fmi2GetInteger")?;
        Ok(value)
    }

    fn set_real(&self, reference: u32, value: f64) -> Result<(), String> {
        // SAFETY: the contract above.
        let status = unsafe { (self.set_real)(self.c, &reference, 1, &value) };
        check(status, "fmi2SetReal")
    }

    fn set_integer(&self, reference: u32, value: i32) -> Result<(), String> {
        // SAFETY: the contract above.
        let status = unsafe { (self.set_integer)(self.c, &reference, 1, &value) };
        check(status, "fmi2SetInteger")
    }

    fn step(&self, t: f64, h: f64) -> Result<(), String> {
        // SAFETY: the contract above.
        let status = unsafe { (self.do_step)(self.c, t, h, fmi2True) };
        check(status, &format!("fmi2DoStep at t = {t}"))
    }
}
