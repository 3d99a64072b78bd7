//! Project automation for SingleTrack, run as `cargo xtask <task>` (the alias
//! is in `.cargo/config.toml`).
//!
//! - `fmu` builds the crate of each FMU of the workspace ([`fmus`]: the car
//!   and the driver) for every platform ([`platforms`], [`cross_build`]),
//!   checks each binary ([`binaries`]) and packs `SingleTrack.fmu` and
//!   `SingleTrackDriver.fmu` and their FMI 3.0 twins ([`package`]), with
//!   documentation generated from docs/ and the model description
//!   ([`docs`]), then writes the systems of the two ([`systems`]).
//! - `platforms` runs the same checks on the binary of each platform that
//!   runs here and compares the results ([`platform_check`]).
//! - `test` installs what the tests need and runs every test of the project
//!   ([`test_suite`]).
//! - `bench` runs the criterion benchmarks and the peers, and writes
//!   `BENCHMARKS.md` ([`bench`]), with the batch runner's throughput and the
//!   batch studies ([`batch_bench`]).
//! - `memcheck` runs the test kit's loop over the FMU's functions
//!   (`tests/kit`) under valgrind and fails on a leak or a memory error
//!   ([`memcheck`]).

mod batch_bench;
mod bench;
mod binaries;
mod c_peer;
mod cross_build;
mod demo;
mod docs;
// The FMI 2.0 C types, from the one file that writes them, without building
// the model that the FMU crate is around them.
// The loops here use only some of them.
#[path = "../../boundary/src/fmi2/types.rs"]
#[allow(dead_code)]
mod fmi2_types;
mod fmus;
mod fuzz;
mod macho;
mod memcheck;
mod model_description;
mod package;
mod packaged_fmu;
mod platform_check;
mod platforms;
mod process;
mod python_env;
mod system_packages;
mod systems;
mod terminals;
mod test_suite;
mod work_precision;
mod workspace;

use std::env;
use std::path::PathBuf;
use std::process::ExitCode;

use workspace::Workspace;

const USAGE: &str = "\
Usage: cargo xtask <task>

Tasks:
  fmu [--host]
          Build the car's and the driver's crates in release mode for every platform
          (Linux x86_64, Windows x86_64, macOS x86_64 + arm64, Linux aarch64), check each
          binary, and write, for the car (and likewise SingleTrackDriver*.fmu for the driver)
          target/fmu/SingleTrack.fmu (FMI 2.0: modelDescription.xml, binaries/linux64,
          win64 and darwin64, documentation/index.html; the aarch64 binary, which has no
          FMI 2.0 folder, goes to target/fmu/binaries/aarch64-linux) and
          target/fmu/SingleTrack-fmi3.fmu (FMI 3.0: the model description translated
          from the same source, the same binaries in x86_64-linux, x86_64-windows,
          x86_64-darwin, aarch64-darwin and aarch64-linux, the documentation under FMI
          3.0's title, terminalsAndIcons/); write the systems of the two,
          target/system/LaneChange.ssp and Track.ssp (SSP 1.0) and LaneChange/ and Track/
          (OSP's OspSystemStructure.xml beside both FMI 2.0 FMUs); then run the car's default
          experiment and the lane change of the two in a plain fixed-step master, and
          check that each FMI 3.0 binary reports FMI 3.0. Installs what is missing: rustup
          targets, MinGW-w64 (apt-get, as root), zig and cargo-zigbuild (pip, into
          target/build-tools).
          --host builds Linux x86_64 alone with plain cargo, for a quick edit-build-test loop
  platforms
          Run the platform driver against the packaged binary of each platform that runs
          here (Linux x86_64; Windows under Wine; Linux aarch64 under qemu-user), exchange
          serialized FMU states between them, and compare every result with Linux x86_64
  test    Install missing system packages (libclang, valgrind, python3-venv), package
          the FMU for every platform, run memcheck and the platform checks (installing
          Wine, qemu-user and Debian's aarch64 glibc), prepare .venv (beside those), then
          run `cargo test --all-targets` for each package and pytest on tests/python with
          SINGLETRACK_FMU, SINGLETRACK_FMU3, SINGLETRACK_DRIVER_FMU, SINGLETRACK_DRIVER_FMU3
          set to the packaged FMUs and SINGLETRACK_SYSTEMS to target/system; the summary gives
          each step's time
  bench [--runs N] [--only batch|c|work-precision]
          Run the criterion benchmarks (cargo bench), the packaged FMU natively,
          through fmpy, and the same model in NumPy + scipy on a 60 s sine steer
          (median of N runs, default 5), and the scaling sweeps; print the table
          and write it to BENCHMARKS.md, the figure to benches/scaling.png. Where
          ../shared/perf-limit exists beside the workspace, the FMU against the same
          model and integrator in C (gcc -std=c99 -O2 into target/perf-limit/): the
          time per step cruising and on its 60 s sine steer, N rounds taken in turns,
          and with valgrind the instructions per step (callgrind), written as
          BENCHMARKS.md's section \"Against the same algorithm in C\", and the
          work-precision diagram of both (tolerances 1e-3 to 1e-10, 1 ms and 10 ms
          steps, error against scipy's DOP853 at rtol 1e-13 on the independent
          Python model) into benches/work_precision.png and the section \"Work and
          precision\". Then the
          batch runner: its throughput (serial loop, Dask with 1 and 2 workers, the
          overhead per run, the memory per worker, a 100 000-run projection) and
          the two studies of examples/studies/ at full size on 2 workers into
          target/batch/, their plots into examples/img/, written as BENCHMARKS.md's
          section \"Batch studies\".
          --only batch runs the batch part alone (on the FMUs of $SINGLETRACK_FMU and
          $SINGLETRACK_DRIVER_FMU, else target/fmu/, without packaging) and rewrites
          that section only
          --only c runs the comparison with C alone (on $SINGLETRACK_FMU, else
          target/fmu/SingleTrack.fmu, without packaging) and rewrites its section only
          --only work-precision runs the work-precision diagram alone (on the same
          FMU) and rewrites its section only
  memcheck [--cycles N]
          Run N cycles (default 1000) of instantiate, initialise, step (Co-Simulation)
          or integrate through events (Model Exchange), directional derivatives, FMU
          states, refused calls, reset and free on the packaged FMU ($SINGLETRACK_FMU
          or target/fmu/SingleTrack.fmu) under valgrind's memcheck, and fail on any
          memory definitely or indirectly lost and on any memory error
  fuzz    Build the libFuzzer targets of fuzz/ on the stable toolchain (coverage
          instrumentation, no sanitizer) and run each from a fixed seed for up to
          3000 executions or 60 s; a failing input is saved in target/fuzz/artifacts/
  help    Show this message

CARGO_TARGET_DIR, when set, replaces target/ in the paths above.";

fn main() -> ExitCode {
    let arguments: Vec<String> = env::args().skip(1).collect();
    let arguments: Vec<&str> = arguments.iter().map(String::as_str).collect();
    match arguments.as_slice() {
        ["fmu"] => run_fmu(package::Selection::All),
        ["fmu", "--host"] => run_fmu(package::Selection::Host),
        ["platforms"] => run_platforms(),
        ["test"] => run_test(),
        ["bench", options @ ..] => run_bench(options),
        ["memcheck", options @ ..] => run_memcheck(options),
        ["fuzz"] => match Workspace::locate().and_then(|workspace| fuzz::run(&workspace)) {
            Ok(account) => {
                println!("fuzz: {account}");
                ExitCode::SUCCESS
            }
            Err(error) => fail(&error),
        },
        [] | ["help"] | ["-h"] | ["--help"] => {
            println!("{USAGE}");
            ExitCode::SUCCESS
        }
        _ => {
            eprintln!(
                "error: unknown task `{}`; expected `fmu`, `platforms`, `test`, `bench`, `memcheck`, \
                 `fuzz` or `help`\n\n{USAGE}",
                arguments.join(" ")
            );
            ExitCode::from(2)
        }
    }
}

fn run_fmu(selection: package::Selection) -> ExitCode {
    let packaged = Workspace::locate().and_then(|workspace| {
        let [car, driver] = package::package_fmu(&workspace, selection)?;
        let written = systems::write_systems(&workspace, &car.fmi2, &driver.fmi2)?;
        for path in written {
            println!("system: {}", path.display());
        }
        demo::drive_default_experiment(&car.fmi2, &workspace.unpacked_binaries())?;
        demo::drive_system(
            &car.fmi2,
            &driver.fmi2,
            &systems::SCENARIOS[0],
            &workspace.unpacked_binaries(),
        )?;
        for archives in [&car, &driver] {
            demo::show_fmi3_version(&archives.fmi3, &workspace.unpacked_binaries())?;
        }
        Ok(())
    });
    match packaged {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => fail(&error),
    }
}

fn run_platforms() -> ExitCode {
    let checked = Workspace::locate().and_then(|workspace| {
        let archive = match env::var_os(packaged_fmu::FMU_VARIABLE) {
            Some(path) => PathBuf::from(path),
            None => package::archive_path(&workspace)?,
        };
        platform_check::run(&workspace, &archive)
    });
    match checked {
        Ok(account) => {
            println!("platforms: {account}");
            ExitCode::SUCCESS
        }
        Err(error) => fail(&error),
    }
}

fn run_test() -> ExitCode {
    match Workspace::locate() {
        Ok(workspace) if test_suite::run_every_test(&workspace) => ExitCode::SUCCESS,
        Ok(_) => ExitCode::FAILURE,
        Err(error) => fail(&error),
    }
}

fn run_bench(options: &[&str]) -> ExitCode {
    match bench::parse_options(options)
        .and_then(|options| bench::run(&Workspace::locate()?, options))
    {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => fail(&error),
    }
}

fn run_memcheck(options: &[&str]) -> ExitCode {
    let checked =
        memcheck::parse_options(options, memcheck::TEST_SUITE_CYCLES).and_then(|options| {
            let workspace = Workspace::locate()?;
            let archive = match env::var_os(packaged_fmu::FMU_VARIABLE) {
                Some(path) => PathBuf::from(path),
                None => package::archive_path(&workspace)?,
            };
            memcheck::run(&workspace, &archive, options.cycles)
        });
    match checked {
        Ok(account) => {
            println!("memcheck: {account}");
            ExitCode::SUCCESS
        }
        Err(error) => fail(&error),
    }
}

fn fail(error: &str) -> ExitCode {
    eprintln!("error: {error}");
    ExitCode::FAILURE
}
