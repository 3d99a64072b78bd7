//! `cargo xtask test`: every test of the project, from a machine that has
//! only the Rust toolchain and python3.
//!
//! The steps run in order, and each later step runs whenever what it needs is
//! there, so that one failure does not hide the others; the summary at the end
//! reports every step.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::mpsc;
use std::thread;
use std::time::{Duration, Instant};

use crate::fmus;
use crate::fuzz;
use crate::memcheck;
use crate::package;
use crate::package::Archives;
use crate::platform_check;
use crate::process;
use crate::python_env;
use crate::system_packages;
use crate::systems;
use crate::workspace::Workspace;

/// pytest's exit status when it collected no tests.
const PYTEST_NO_TESTS: i32 = 5;

/// Runs every step and prints the summary; true when every step succeeded.
pub fn run_every_test(workspace: &Workspace) -> bool {
    let started = Instant::now();
    let mut report = Report::default();

    report.run("system packages", system_packages::ensure, Clone::clone);
    let have_libclang = system_packages::find_libclang().is_some();
    let have_valgrind = system_packages::find_valgrind().is_some();

    thread::scope(|scope| {
        // The Python lane, beside the Rust steps: the venv while cargo builds
        // the FMU, then pytest while cargo builds and runs the Rust tests.
        let (fmu_ready, packaged) = mpsc::channel::<Option<Packaged>>();
        let python_lane = scope.spawn(move || {
            let started = Instant::now();
            let venv = python_env::prepare(workspace);
            let venv_took = started.elapsed();
            let tests = match (packaged.recv().ok().flatten(), &venv) {
                (Some(fmu), Ok(python)) => {
                    let started = Instant::now();
                    let result = pytest(workspace, python, &fmu);
                    Some((started.elapsed(), result))
                }
                _ => None,
            };
            ((venv_took, venv), tests)
        });

        let packaged = report.run(
            "package the FMUs and write the systems",
            || package_and_locate(workspace),
            |packaged| {
                format!(
                    "{} and {}, {} and {}, {}",
                    packaged.car.fmi2.display(),
                    packaged.car.fmi3.display(),
                    packaged.driver.fmi2.display(),
                    packaged.driver.fmi3.display(),
                    packaged.systems.display()
                )
            },
        );
        let fmu = packaged.as_ref().map(|packaged| packaged.car.clone());
        // The lane only waits for this; it has nothing to do if it is gone.
        let _ = fmu_ready.send(packaged.clone());

        // The loop under valgrind is the test kit's `memcheck-loop`, which
        // the step builds first.
        match (&fmu, have_valgrind) {
            (Some(fmu), true) => {
                report.run(
                    "memcheck",
                    || memcheck::run(workspace, &fmu.fmi2, memcheck::TEST_SUITE_CYCLES),
                    Clone::clone,
                );
            }
            (None, _) => report.skip("memcheck", "needs the packaged FMU"),
            (_, false) => report.skip("memcheck", "needs valgrind"),
        }

        // The fuzz targets link the FMU crate: they need no packaged FMU.
        report.run("fuzz targets", || fuzz::run(workspace), Clone::clone);

        match &fmu {
            Some(fmu) => {
                report.run(
                    "platforms",
                    || platform_check::run(workspace, &fmu.fmi2),
                    Clone::clone,
                );
            }
            None => report.skip("platforms", "needs the packaged FMU"),
        }

        match (&packaged, have_libclang) {
            (Some(packaged), true) => {
                report.run(
                    "cargo test",
                    || cargo_test(workspace, packaged),
                    |()| "every Rust test passed".to_string(),
                );
            }
            (None, _) => report.skip("cargo test", "needs the packaged FMU"),
            (_, false) => report.skip("cargo test", "needs libclang for the fmi crate's bindgen"),
        }

        let ((venv_took, venv), tests) = python_lane.join().unwrap_or_else(|_| {
            let panicked = Err("the Python lane panicked".to_string());
            ((Duration::ZERO, panicked), None)
        });
        println!("\n==> Python environment (beside the Rust steps)");
        let python = report.record("Python environment", venv_took, venv, |python| {
            python.display().to_string()
        });
        match (tests, &fmu, &python) {
            (Some((took, result)), _, _) => {
                println!("\n==> pytest (beside the Rust steps)");
                print_pytest_log(workspace);
                report.record("pytest", took, result, |()| {
                    "every Python test passed".to_string()
                });
            }
            (None, None, _) => report.skip("pytest", "needs the packaged FMU"),
            (None, _, _) => report.skip("pytest", "needs the Python environment"),
        }
    });

    report.print_summary(started.elapsed());
    println!(
        "disk: {} {}, {} {}",
        workspace.target_dir().display(),
        gigabytes(directory_size(workspace.target_dir())),
        workspace.python_venv().display(),
        gigabytes(directory_size(&workspace.python_venv()))
    );
    report.all_succeeded()
}

/// What the packaging step hands the tests: the archives of both FMUs and
/// the folder of the systems, as absolute paths.
#[derive(Clone)]
struct Packaged {
    car: Archives,
    driver: Archives,
    systems: PathBuf,
}

impl Packaged {
    /// The variables through which the tests find what was packed.
    fn variables(&self) -> Vec<(&'static str, &Path)> {
        let mut variables = Vec::new();
        for (fmu, archives) in [(&fmus::CAR, &self.car), (&fmus::DRIVER, &self.driver)] {
            variables.push((fmu.fmi2_variable, archives.fmi2.as_path()));
            variables.push((fmu.fmi3_variable, archives.fmi3.as_path()));
        }
        variables.push((systems::SYSTEMS_VARIABLE, self.systems.as_path()));
        variables
    }
}

/// Packages the FMUs, writes the systems, and returns their absolute paths,
/// which the tests get whatever their working directory.
fn package_and_locate(workspace: &Workspace) -> Result<Packaged, String> {
    let [car, driver] = package::package_fmu(workspace, package::Selection::All)?;
    systems::write_systems(workspace, &car.fmi2, &driver.fmi2)?;
    let absolute = |path: &PathBuf| {
        fs::canonicalize(path)
            .map_err(|error| format!("could not resolve {}: {error}", path.display()))
    };
    let archives = |archives: &Archives| -> Result<Archives, String> {
        Ok(Archives {
            fmi2: absolute(&archives.fmi2)?,
            fmi3: absolute(&archives.fmi3)?,
        })
    };
    Ok(Packaged {
        car: archives(&car)?,
        driver: archives(&driver)?,
        systems: absolute(&workspace.systems_dir())?,
    })
}

/// Each package's tests in its own cargo invocation: built together, the FMU
/// crate's dev-dependencies (the fmi crate's zip with every codec) would
/// change the xtask's features, and `cargo xtask` would then rebuild it.
/// `model-description` is the reader of modelDescription.xml they share.
fn cargo_test(workspace: &Workspace, packaged: &Packaged) -> Result<(), String> {
    let packages = [
        fmus::CAR.package,
        fmus::DRIVER.package,
        "fmu-boundary",
        "model-description",
        "xtask",
        "fmu-test-kit",
    ];
    for package in packages {
        let mut cargo = workspace.cargo();
        cargo.args(["test", "--package", package, "--all-targets"]);
        cargo.envs(packaged.variables());
        process::run(&mut cargo)?;
    }
    Ok(())
}

/// pytest on every core (pytest-xdist, whole files per worker so that their
/// module fixtures run once), its output in `target/pytest.log` while the Rust
/// steps print theirs. It fails on any skipped test and when fewer tests pass
/// than `tests/python/expected_test_count` says (conftest.py counts them), as
/// pytest itself exits 0 on both.
fn pytest(workspace: &Workspace, python: &Path, packaged: &Packaged) -> Result<(), String> {
    let log_path = workspace.pytest_log();
    let expected_count = workspace.python_tests().join("expected_test_count");
    let mut pytest = Command::new(python);
    pytest
        .args(["-m", "pytest"])
        .arg(workspace.python_tests())
        .args([
            "-q",
            "-ra",
            "-n",
            "auto",
            "--dist",
            "loadfile",
            "--durations=10",
        ])
        .arg("--expected-test-count")
        .arg(&expected_count)
        .current_dir(workspace.root())
        .envs(packaged.variables());
    let status = process::run_into_log(&mut pytest, &log_path)?;
    match status.code() {
        Some(0) => Ok(()),
        Some(PYTEST_NO_TESTS) => Err(format!(
            "pytest collected no tests in {}: the Python tests are missing or not named \
             test_*.py",
            workspace.python_tests().display()
        )),
        _ => Err(format!(
            "`{}` {} (its output is above and in {}; its section \"test count\" says whether \
             tests were skipped or fewer passed than {} expects)",
            process::command_line(&pytest),
            process::describe_status(status),
            log_path.display(),
            expected_count.display()
        )),
    }
}

fn print_pytest_log(workspace: &Workspace) {
    match fs::read_to_string(workspace.pytest_log()) {
        Ok(text) => print!("{text}"),
        Err(error) => eprintln!("pytest's log is unreadable: {error}"),
    }
}

enum Outcome {
    Succeeded(String),
    Failed(String),
    Skipped(String),
}

/// The outcome of each step and the time it took, in order.
#[derive(Default)]
struct Report {
    steps: Vec<(&'static str, Duration, Outcome)>,
}

impl Report {
    /// Runs a step under a banner, records its outcome, and hands back its
    /// value for the steps after it.
    fn run<T>(
        &mut self,
        title: &'static str,
        step: impl FnOnce() -> Result<T, String>,
        describe: impl FnOnce(&T) -> String,
    ) -> Option<T> {
        println!("\n==> {title}");
        let started = Instant::now();
        let result = step();
        self.record(title, started.elapsed(), result, describe)
    }

    /// Records the outcome of a step that ran elsewhere.
    fn record<T>(
        &mut self,
        title: &'static str,
        took: Duration,
        result: Result<T, String>,
        describe: impl FnOnce(&T) -> String,
    ) -> Option<T> {
        match result {
            Ok(value) => {
                let detail = describe(&value);
                self.steps.push((title, took, Outcome::Succeeded(detail)));
                Some(value)
            }
            Err(error) => {
                eprintln!("error: {title}: {error}");
                self.steps.push((title, took, Outcome::Failed(error)));
                None
            }
        }
    }

    fn skip(&mut self, title: &'static str, reason: &str) {
        println!("\n==> {title}\nskipped: {reason}");
        self.steps
            .push((title, Duration::ZERO, Outcome::Skipped(reason.to_string())));
    }

    fn unsuccessful(&self) -> usize {
        self.steps
            .iter()
            .filter(|(_, _, outcome)| !matches!(outcome, Outcome::Succeeded(_)))
            .count()
    }

    fn all_succeeded(&self) -> bool {
        self.unsuccessful() == 0
    }

    fn print_summary(&self, took: Duration) {
        println!("\n==> summary");
        for (title, step_took, outcome) in &self.steps {
            let (label, detail) = match outcome {
                Outcome::Succeeded(detail) => ("ok", detail),
                Outcome::Failed(detail) => ("FAILED", detail),
                Outcome::Skipped(detail) => ("skipped", detail),
            };
            println!("  {label:<8} {title} ({}): {detail}", minutes(*step_took));
        }
        match self.unsuccessful() {
            0 => println!("xtask test: every step succeeded in {}", minutes(took)),
            unsuccessful => println!(
                "xtask test: {unsuccessful} of {} steps did not succeed ({})",
                self.steps.len(),
                minutes(took)
            ),
        }
    }
}

/// The bytes of the files under `path`, links not followed; 0 if it is gone.
fn directory_size(path: &Path) -> u64 {
    let Ok(entries) = fs::read_dir(path) else {
        return 0;
    };
    entries
        .flatten()
        .map(|entry| match entry.file_type() {
            Ok(kind) if kind.is_dir() => directory_size(&entry.path()),
            Ok(kind) if kind.is_file() => entry.metadata().map_or(0, |m| m.len()),
            _ => 0,
        })
        .sum()
}

fn gigabytes(bytes: u64) -> String {
    format!("{:.2} GB", bytes as f64 / 1e9)
}

/// `took` as the summary shows it: `7 s`, `3 min 05 s`.
fn minutes(took: Duration) -> String {
    let seconds = took.as_secs();
    match seconds / 60 {
        0 => format!("{seconds} s"),
        whole => format!("{whole} min {:02} s", seconds % 60),
    }
}
