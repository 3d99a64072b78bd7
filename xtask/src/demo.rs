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
