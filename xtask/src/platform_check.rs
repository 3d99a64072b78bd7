//! `cargo xtask platforms`: runs the platform driver (`tests/platform_driver`)
//! against the packaged binary of every platform that runs on this machine,
//! and compares what each computes with what the Linux x86_64 binary does.
//!
//! - Linux x86_64: natively.
//! - Windows x86_64: under Wine, the driver cross-compiled with MinGW-w64.
//!   Wine 8.0 lacks `bcryptprimitives.dll`, whose `ProcessPrng` Rust's
//!   standard library imports on Windows (Windows 10 and later have it): a
//!   stand-in, `tests/platform_driver/wine/bcryptprimitives.c`, is built for
//!   the test and put beside the driver; it is never packed.
//! - Linux aarch64: under qemu-user, with Debian's aarch64 glibc.
//!
//! Beside the car's checks, each driver runs the car and the driver FMU
//! (`SingleTrackDriver`) in the closed loop of each system of
//! `target/system` (the lane change, and the first [`TRACK_PIECE`] seconds
//! of the track) in a plain fixed-step master, through the FMI 2.0 and the
//! FMI 3.0 functions of both binaries.
//!
//! Each driver writes its records and the FMU state it serialized halfway
//! through the default experiment; then each platform's driver reads every
//! other platform's state and runs the rest of the experiment from it. Every
//! record of every platform, and every resumed run, must equal the Linux
//! x86_64 one to within [`LARGEST_DIFFERENCE`].

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::cross_build::{self, MINGW_GCC};
use crate::model_description::ModelDescription;
use crate::package::{read, read_entry, write_file as write};
use crate::platforms::{self, Platform, Runner};
use crate::process;
use crate::system_packages::{self, Package};
use crate::workspace::Workspace;

/// The largest difference allowed between a platform's number and the Linux
/// x86_64 one, relative to the largest magnitude the quantity takes in that
/// run.
pub const LARGEST_DIFFERENCE: f64 = 0.0;

/// How much of the track's lap the closed loop runs [s]: enough for the
/// driver to steer into the first curve, brake and shift.
pub const TRACK_PIECE: f64 = 10.0;

/// The driver's package.
const DRIVER_PACKAGE: &str = "platform-driver";
/// The aarch64 glibc that qemu-user runs the aarch64 driver with.
const AARCH64_SYSROOT: &str = "/usr/aarch64-linux-gnu";

const RUNNER_PACKAGES: [Package; 3] = [
    Package {
        name: "wine",
        reason: "the Windows DLL and its test driver run under Wine",
        present: || system_packages::find_on_path("wine").is_some(),
    },
    Package {
        name: "qemu-user",
        reason: "the aarch64 binary and its test driver run under qemu-aarch64",
        present: || system_packages::find_on_path("qemu-aarch64").is_some(),
    },
    Package {
        name: "libc6-arm64-cross",
        reason: "qemu-aarch64 runs the aarch64 driver with Debian's aarch64 glibc",
        present: || {
            Path::new(AARCH64_SYSROOT)
                .join("lib/ld-linux-aarch64.so.1")
                .is_file()
        },
    },
];

/// One platform's run: where its files are.
struct Run<'a> {
    platform: &'a Platform,
    folder: PathBuf,
    driver: PathBuf,
    library: PathBuf,
    /// The driver FMU's binary for the platform.
    driver_library: PathBuf,
}

impl Run<'_> {
    fn results(&self) -> PathBuf {
        self.folder.join("results.txt")
    }

    fn state(&self) -> PathBuf {
        self.folder.join("results.txt.state")
    }

    fn resumed_from(&self, other: &Platform) -> PathBuf {
        self.folder
            .join(format!("resumed-from-{}.txt", other.tuple))
    }
}

/// Runs the drivers on the archive at `archive`, prints the table of
/// platform × check × result, and returns a one-line account; fails naming
/// every check that fails.
pub fn run(workspace: &Workspace, archive: &Path) -> Result<String, String> {
    system_packages::install(&RUNNER_PACKAGES)?;
    let runnable: Vec<&Platform> = platforms::ALL
        .iter()
        .filter(|platform| platform.runner != Runner::None)
        .collect();
    cross_build::install_tools(workspace, &runnable)?;
    let xml = read_entry(archive, "modelDescription.xml")?;
    let description = ModelDescription::parse(&String::from_utf8_lossy(&xml))?;
    let plan_path = workspace.platforms_dir().join("plan.txt");
    write(&plan_path, plan(&description)?.as_bytes())?;
    let driver_archive = match std::env::var_os(crate::fmus::DRIVER.fmi2_variable) {
        Some(path) => PathBuf::from(path),
        None => workspace.fmu_archive(crate::fmus::DRIVER.model_identifier),
    };
    let xml = read_entry(&driver_archive, "modelDescription.xml")?;
    let driver_description = ModelDescription::parse(&String::from_utf8_lossy(&xml))?;
    let driver_plan_path = workspace.platforms_dir().join("driver-plan.txt");
    write(&driver_plan_path, plan(&driver_description)?.as_bytes())?;
    let system_path = workspace.platforms_dir().join("system.txt");
    let system = system_plan(
        [&description, &driver_description],
        [archive, &driver_archive],
    )?;
    write(&system_path, system.as_bytes())?;

    let mut runs = Vec::new();
    for platform in &runnable {
        runs.push(prepare(workspace, [archive, &driver_archive], platform)?);
    }
    let files = |run: &Run, results: PathBuf| -> Vec<PathBuf> {
        vec![
            run.library.clone(),
            plan_path.clone(),
            run.driver_library.clone(),
            driver_plan_path.clone(),
            system_path.clone(),
            results,
        ]
    };
    for run in &runs {
        let mut driver = driver_command(workspace, run);
        driver.args(files(run, run.results()));
        process::run(&mut driver)
            .map_err(|error| format!("the {} driver failed: {error}", run.platform.tuple))?;
    }
    for run in &runs {
        for other in runs
            .iter()
            .filter(|other| other.platform.tuple != run.platform.tuple)
        {
            let mut driver = driver_command(workspace, run);
            driver
                .args(files(run, run.resumed_from(other.platform)))
                .arg(other.state());
            process::run(&mut driver).map_err(|error| {
                format!(
                    "the {} driver could not resume from the {} state: {error}",
                    run.platform.tuple, other.platform.tuple
                )
            })?;
        }
    }
    let table = compare(&runs)?;
    println!("{table}");
    let checks = table.lines().count() - 2;
    Ok(format!(
        "{checks} checks on {}: every result equals Linux x86_64's to {}",
        runs.iter()
            .map(|run| run.platform.tuple)
            .collect::<Vec<_>>()
            .join(", "),
        describe(LARGEST_DIFFERENCE)
    ))
}

/// The plan the driver reads: the GUID, the default experiment and every
/// variable's value reference and causality (the driver records every
/// output, in the order of the description).
fn plan(description: &ModelDescription) -> Result<String, String> {
    let experiment = |key: &str, default: &str| -> String {
        description
            .default_experiment
            .as_ref()
            .and_then(|attributes| attributes.iter().find(|(k, _)| k == key))
            .map_or(default.to_string(), |(_, value)| value.clone())
    };
    let mut plan = format!("guid {}\n", description.guid);
    let _ = writeln!(
        plan,
        "experiment {} {} {} {}",
        experiment("startTime", "0"),
        experiment("stopTime", "10"),
        experiment("stepSize", "0.01"),
        experiment("tolerance", "1e-6")
    );
    for variable in &description.variables {
        if variable.name.contains(char::is_whitespace) {
            return Err(format!("variable name {:?} holds a space", variable.name));
        }
        let _ = writeln!(
            plan,
            "variable {} {} {}",
            variable.name, variable.value_reference, variable.causality
        );
    }
    Ok(plan)
}

/// The systems as the platform driver reads them (tests/platform_driver's
/// `system` module): the communication step, the connections, every output
/// of both FMUs recorded, and each scenario with every value the system
/// sets, from [`crate::systems`], the source of `target/system`. The track
/// runs for its first [`TRACK_PIECE`] seconds.
fn system_plan(
    descriptions: [&ModelDescription; 2],
    archives: [&Path; 2],
) -> Result<String, String> {
    use crate::systems::{CAR, CONNECTIONS, Component, DRIVER, SCENARIOS, STEP_SIZE, System};
    let names = [CAR, DRIVER];
    let kind = |at: usize, name: &str| -> Result<&str, String> {
        let variable = descriptions[at]
            .variables
            .iter()
            .find(|variable| variable.name == name)
            .ok_or(format!("{} has no variable {name}", names[at]))?;
        match variable.kind.as_str() {
            "Real" => Ok("Real"),
            "Integer" => Ok("Integer"),
            other => Err(format!(
                "{}.{name} is a {other}: the closed loop moves and records Reals and Integers",
                names[at]
            )),
        }
    };
    let at = |name: &str| usize::from(name == DRIVER);
    let mut text = format!("step {STEP_SIZE}\n");
    for (from, output, to, input) in CONNECTIONS {
        let _ = writeln!(
            text,
            "connect {from} {output} {to} {input} {}",
            kind(at(from), output)?
        );
    }
    for (unit, description) in descriptions.iter().enumerate() {
        for variable in description
            .variables
            .iter()
            .filter(|v| v.causality == "output")
        {
            let _ = writeln!(
                text,
                "record {} {} {}",
                names[unit],
                variable.name,
                kind(unit, &variable.name)?
            );
        }
    }
    for scenario in &SCENARIOS {
        let components = [0, 1].map(|unit| Component {
            name: names[unit],
            file: archives[unit].display().to_string(),
            description: descriptions[unit],
        });
        let system = System::new(scenario, components)?;
        let stop: f64 = scenario
            .stop_time
            .parse()
            .map_err(|_| format!("the stop time {} is no number", scenario.stop_time))?;
        let _ = writeln!(text, "scenario {} {}", scenario.name, stop.min(TRACK_PIECE));
        for (unit, unit_name) in names.iter().enumerate() {
            for (name, kind, value) in system.values(unit) {
                let _ = writeln!(
                    text,
                    "value {} {unit_name} {name} {kind} {value}",
                    scenario.name
                );
            }
        }
    }
    Ok(text)
}

/// The binary of `fmu` for `platform`: from the archive, or from beside it
/// for a platform the archive does not hold.
fn binary(
    workspace: &Workspace,
    archive: &Path,
    fmu: &crate::fmus::Fmu,
    platform: &Platform,
) -> Result<Vec<u8>, String> {
    let name = platform.library_name(fmu);
    match platform.fmi2_folder {
        Some(fmi2_folder) => read_entry(archive, &format!("binaries/{fmi2_folder}/{name}")),
        None => read(&workspace.side_binaries(platform.tuple).join(name)),
    }
}

/// Builds the platform's driver and puts it, the platform's binaries of the
/// car and the driver FMU from their `archives`, and what the runner needs,
/// into the platform's folder.
fn prepare<'a>(
    workspace: &Workspace,
    archives: [&Path; 2],
    platform: &'a Platform,
) -> Result<Run<'a>, String> {
    let folder = workspace.platforms_dir().join(platform.tuple);
    fs::create_dir_all(&folder).map_err(|e| format!("{}: {e}", folder.display()))?;
    let library = folder.join(platform.library_name(&crate::fmus::CAR));
    let bytes = binary(workspace, archives[0], &crate::fmus::CAR, platform)?;
    write(&library, &bytes)?;
    let driver_library = folder.join(platform.library_name(&crate::fmus::DRIVER));
    let bytes = binary(workspace, archives[1], &crate::fmus::DRIVER, platform)?;
    write(&driver_library, &bytes)?;

    let (mut cargo, output) = match platform.runner {
        Runner::Native => {
            let mut cargo = workspace.cargo();
            cargo.args(["build", "--package", DRIVER_PACKAGE]);
            (
                cargo,
                workspace.target_dir().join("debug").join(DRIVER_PACKAGE),
            )
        }
        Runner::Wine => {
            let triple = "x86_64-pc-windows-gnu";
            let mut cargo = workspace.cargo();
            cargo
                .env(cross_build::linker_variable(triple), MINGW_GCC)
                .args(["build", "--package", DRIVER_PACKAGE, "--target", triple]);
            let output = workspace.target_dir().join(triple).join("debug");
            (cargo, output.join(format!("{DRIVER_PACKAGE}.exe")))
        }
        Runner::Qemu { .. } => {
            let mut zigbuild = cross_build::zigbuild(workspace);
            zigbuild.args([
                "zigbuild",
                "--package",
                DRIVER_PACKAGE,
                "--target",
                "aarch64-unknown-linux-gnu.2.17",
            ]);
            let output = workspace
                .target_dir()
                .join("aarch64-unknown-linux-gnu/debug");
            (zigbuild, output.join(DRIVER_PACKAGE))
        }
        Runner::None => return Err(format!("{} does not run here", platform.summary)),
    };
    process::run(&mut cargo)
        .map_err(|error| format!("building the {} driver failed: {error}", platform.tuple))?;
    let driver = folder.join(output.file_name().unwrap_or_default());
    write(&driver, &read(&output)?)?;
    make_executable(&driver)?;
    if platform.runner == Runner::Wine {
        build_wine_stand_in(workspace, &folder)?;
    }
    Ok(Run {
        platform,
        folder,
        driver,
        library,
        driver_library,
    })
}

/// Builds `bcryptprimitives.dll`, the stand-in that Wine 8.0 lacks, into
/// `folder`, where Windows looks first for the DLLs a program imports.
fn build_wine_stand_in(workspace: &Workspace, folder: &Path) -> Result<(), String> {
    let source = workspace
        .root()
        .join("tests/platform_driver/wine/bcryptprimitives.c");
    let mut gcc = Command::new(MINGW_GCC);
    gcc.args(["-O2", "-shared", "-s", "-o"])
        .arg(folder.join("bcryptprimitives.dll"))
        .arg(source)
        .arg("-ladvapi32");
    process::run(&mut gcc).map_err(|error| format!("building Wine's stand-in failed: {error}"))
}

/// The command that runs the platform's driver on this machine.
fn driver_command(workspace: &Workspace, run: &Run) -> Command {
    match run.platform.runner {
        Runner::Wine => {
            let mut wine = Command::new("wine");
            wine.arg(&run.driver)
                .env("WINEPREFIX", workspace.platforms_dir().join("wine-prefix"))
                .env("WINEDEBUG", "-all")
                // No Mono or Gecko installer at the prefix's first start.
                .env("WINEDLLOVERRIDES", "mscoree,mshtml=");
            wine
        }
        Runner::Qemu { program } => {
            let mut qemu = Command::new(program);
            qemu.arg("-L").arg(AARCH64_SYSROOT).arg(&run.driver);
            qemu
        }
        Runner::Native | Runner::None => Command::new(&run.driver),
    }
}

/// A driver's records: key to numbers.
type Records = BTreeMap<String, Vec<f64>>;

fn read_records(path: &Path) -> Result<Records, String> {
    let text =
        fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut records = Records::new();
    for line in text.lines() {
        let mut words = line.split_whitespace();
        let key = words
            .next()
            .ok_or(format!("{}: empty line", path.display()))?;
        let numbers: Result<Vec<f64>, _> = words.map(str::parse).collect();
        let numbers = numbers.map_err(|e| format!("{}: `{line}`: {e}", path.display()))?;
        records.insert(key.to_string(), numbers);
    }
    Ok(records)
}

/// The records grouped by the series they belong to (the key without its
/// trailing step number): `cs.step_steer.17` is in `cs.step_steer`.
fn series_of(key: &str) -> &str {
    match key.rsplit_once('.') {
        Some((series, index)) if index.chars().all(|c| c.is_ascii_digit()) => series,
        _ => key,
    }
}

/// The largest difference of each series between `found` and `expected`,
/// relative to the largest magnitude of each quantity over the series.
fn differences(expected: &Records, found: &Records) -> Result<BTreeMap<String, f64>, String> {
    let missing: Vec<&String> = expected
        .keys()
        .filter(|k| !found.contains_key(*k))
        .collect();
    let extra: Vec<&String> = found
        .keys()
        .filter(|k| !expected.contains_key(*k))
        .collect();
    if !missing.is_empty() || !extra.is_empty() {
        return Err(format!(
            "the records differ: {} missing (e.g. {:?}), {} extra (e.g. {:?})",
            missing.len(),
            missing.first(),
            extra.len(),
            extra.first()
        ));
    }
    let mut scales: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    for (key, values) in expected {
        let scale = scales.entry(series_of(key)).or_default();
        scale.resize(scale.len().max(values.len()), 0.0);
        for (s, v) in scale.iter_mut().zip(values) {
            *s = s.max(v.abs());
        }
    }
    let mut largest: BTreeMap<String, f64> = BTreeMap::new();
    for (key, values) in expected {
        let other = &found[key];
        if other.len() != values.len() {
            return Err(format!(
                "{key} has {} numbers, not {}",
                other.len(),
                values.len()
            ));
        }
        let series = series_of(key);
        let scale = &scales[series];
        let entry = largest.entry(series.to_string()).or_insert(0.0);
        for ((a, b), s) in values.iter().zip(other).zip(scale) {
            let difference = if a.to_bits() == b.to_bits() {
                0.0
            } else if *s > 0.0 {
                (a - b).abs() / s
            } else {
                f64::INFINITY
            };
            *entry = entry.max(difference);
        }
    }
    Ok(largest)
}

/// The checks, by the series that make them up.
const CHECKS: [(&str, &str); 9] = [
    ("default experiment (Co-Simulation)", "default"),
    ("maneuvers (Co-Simulation)", "cs."),
    ("Model Exchange with events", "me"),
    ("FMU state get, set, serialize, deserialize", "state."),
    ("bad calls and their statuses", "status."),
    ("the same through the FMI 3.0 functions", "fmi3."),
    ("car + driver FMU, closed loop (FMI 2.0)", "system."),
    ("car + driver FMU, closed loop (FMI 3.0)", "fmi3.system."),
    ("resumed from a serialized state", "resumed"),
];

/// Compares every platform's records and resumed runs with Linux x86_64's.
fn compare(runs: &[Run]) -> Result<String, String> {
    let reference = &runs[0];
    let expected = read_records(&reference.results())?;
    // The resumed runs continue the default experiment: their records are
    // the default experiment's second half.
    let half = steps_in_default(&expected) / 2;
    let expected_resumed: Records = expected
        .iter()
        .filter(|(key, _)| series_of(key) == "default")
        .filter_map(|(key, values)| {
            let step: usize = key.rsplit_once('.')?.1.parse().ok()?;
            (step > half).then(|| (format!("resumed.{step}"), values.clone()))
        })
        .collect();
    let mut table = String::from(
        "| platform | check | largest difference from Linux x86_64 |\n|---|---|---|\n",
    );
    let mut failures = Vec::new();
    for run in runs {
        let mut found = read_records(&run.results())?;
        for other in runs
            .iter()
            .filter(|o| o.platform.tuple != run.platform.tuple)
        {
            let resumed = read_records(&run.resumed_from(other.platform))?;
            let largest = differences(&expected_resumed, &resumed)?;
            let worst = largest.values().fold(0.0, |a: f64, b| a.max(*b));
            let check = format!("resumed from the {} state", other.platform.tuple);
            let _ = writeln!(
                table,
                "| {} | {check} | {} |",
                run.platform.tuple,
                describe(worst)
            );
            if worst > LARGEST_DIFFERENCE {
                failures.push(format!("{}: {check}: {worst:e}", run.platform.tuple));
            }
        }
        if run.platform.tuple == reference.platform.tuple {
            continue;
        }
        found.retain(|key, _| !key.starts_with("resumed"));
        let largest = differences(&expected, &found)
            .map_err(|error| format!("{}: {error}", run.platform.tuple))?;
        for (check, prefix) in CHECKS.iter().filter(|(_, prefix)| *prefix != "resumed") {
            let worst = largest
                .iter()
                .filter(|(series, _)| series.starts_with(prefix))
                .fold(0.0, |a: f64, (_, b)| a.max(*b));
            let _ = writeln!(
                table,
                "| {} | {check} | {} |",
                run.platform.tuple,
                describe(worst)
            );
            if worst > LARGEST_DIFFERENCE {
                failures.push(format!("{}: {check}: {worst:e}", run.platform.tuple));
            }
        }
    }
    if failures.is_empty() {
        Ok(table)
    } else {
        Err(format!(
            "{table}\nthese differ from Linux x86_64 by more than {LARGEST_DIFFERENCE:e}:\n  {}",
            failures.join("\n  ")
        ))
    }
}

/// The number of communication steps of the default experiment: the largest
/// step number among its records.
fn steps_in_default(records: &Records) -> usize {
    records
        .keys()
        .filter(|key| series_of(key) == "default")
        .filter_map(|key| key.rsplit_once('.')?.1.parse().ok())
        .max()
        .unwrap_or(0)
}

fn describe(difference: f64) -> String {
    if difference == 0.0 {
        "0 (identical bits)".to_string()
    } else {
        format!("{difference:.1e}")
    }
}

fn make_executable(path: &Path) -> Result<(), String> {
    use std::os::unix::fs::PermissionsExt;
    fs::set_permissions(path, fs::Permissions::from_mode(0o755))
        .map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn records(lines: &[(&str, &[f64])]) -> Records {
        lines
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_vec()))
            .collect()
    }

    #[test]
    fn series_are_keys_without_their_step_number() {
        assert_eq!(series_of("cs.step_steer.17"), "cs.step_steer");
        assert_eq!(series_of("default.100"), "default");
        assert_eq!(series_of("status.set_real_nan"), "status.set_real_nan");
        assert_eq!(
            series_of("cs.step_steer.final_gear"),
            "cs.step_steer.final_gear"
        );
    }

    #[test]
    fn differences_are_relative_to_the_largest_magnitude_of_each_quantity() {
        let expected = records(&[("a.1", &[100.0, 0.0]), ("a.2", &[50.0, 2.0])]);
        let found = records(&[("a.1", &[100.0, 0.0]), ("a.2", &[50.0 + 1e-12, 2.0])]);
        let largest = differences(&expected, &found).expect("same keys");
        assert!((largest["a"] - 1e-14).abs() < 1e-16, "{largest:?}");
        assert_eq!(differences(&expected, &expected).expect("same")["a"], 0.0);
    }

    #[test]
    fn a_missing_record_or_a_status_that_differs_is_found() {
        let expected = records(&[("a.1", &[1.0]), ("status.x", &[3.0])]);
        assert!(differences(&expected, &records(&[("a.1", &[1.0])])).is_err());
        let other_status = records(&[("a.1", &[1.0]), ("status.x", &[0.0])]);
        assert!(differences(&expected, &other_status).expect("same keys")["status.x"] > 0.0);
    }
}
