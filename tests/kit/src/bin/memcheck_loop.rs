//! The loop that `cargo xtask memcheck` runs under valgrind: the kit's
//! scenario, cycle after cycle, on the packaged FMUs of both versions, then
//! as many cycles of the driver FMU ([`fmu_test_kit::driver`]).
//!
//! `memcheck-loop [--cycles N] [--fmu PATH] [--fmu3 PATH] [--driver PATH]
//! [--driver3 PATH]`: N cycles (default 1000), each on the FMI 2.0 archive
//! at `--fmu` (default `$SINGLETRACK_FMU`, else
//! `target/fmu/SingleTrack.fmu`) and then on the FMI 3.0 archive at `--fmu3`
//! (default `$SINGLETRACK_FMU3`, else `target/fmu/SingleTrack-fmi3.fmu`),
//! and N / 10 cycles (rounded up) of the driver of the archives at
//! `--driver` and `--driver3`
//! (defaults `$SINGLETRACK_DRIVER_FMU`, `$SINGLETRACK_DRIVER_FMU3`, else
//! `target/fmu/SingleTrackDriver.fmu` and `SingleTrackDriver-fmi3.fmu`).
//! Prints what the cycles did; exits with 1 and the reason on the first call
//! that answers other than expected.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::OnceLock;

use fmu_test_kit::driver::{Driver, driver_path, driver3_path};
use fmu_test_kit::{Fmu, Fmu3, fmu_path, fmu3_path, scenario};

/// One driver cycle for this many of the car's. A driver cycle builds its
/// course at each of its three initialisations, which under valgrind costs
/// as much as several car cycles, and the tenth of them still runs every
/// path of the driver's C boundary hundreds of times in a default run.
const CAR_CYCLES_PER_DRIVER_CYCLE: u64 = 10;

fn main() -> ExitCode {
    // The FMUs stay loaded until the process exits, reachable from here, so
    // that valgrind's leak check at exit counts them as still reachable.
    static FMU: OnceLock<Fmu> = OnceLock::new();
    static FMU3: OnceLock<Fmu3> = OnceLock::new();
    static DRIVER: OnceLock<Driver> = OnceLock::new();
    match options().and_then(|options| {
        let fmu = Fmu::open(&options.archive)?;
        let fmu3 = Fmu3::open(&options.archive3)?;
        let driver = Driver::open(&options.driver, &options.driver3)?;
        let tally = scenario::run_both(
            FMU.get_or_init(|| fmu),
            FMU3.get_or_init(|| fmu3),
            options.cycles,
        )?;
        let driver_tally = DRIVER
            .get_or_init(|| driver)
            .run(options.cycles.div_ceil(CAR_CYCLES_PER_DRIVER_CYCLE))?;
        Ok((tally, driver_tally))
    }) {
        Ok((tally, driver_tally)) => {
            println!("memcheck-loop: {tally}");
            println!("memcheck-loop: {driver_tally}");
            ExitCode::SUCCESS
        }
        Err(error) => {
            eprintln!("memcheck-loop: {error}");
            ExitCode::FAILURE
        }
    }
}

/// The command line's options.
struct Options {
    cycles: u64,
    archive: PathBuf,
    archive3: PathBuf,
    driver: PathBuf,
    driver3: PathBuf,
}

/// `--cycles N`, `--fmu PATH`, `--fmu3 PATH`, `--driver PATH` and
/// `--driver3 PATH`.
fn options() -> Result<Options, String> {
    let mut cycles = 1000;
    let mut archive = fmu_path();
    let mut archive3 = fmu3_path();
    let mut driver = driver_path();
    let mut driver3 = driver3_path();
    let mut arguments = std::env::args().skip(1);
    while let Some(option) = arguments.next() {
        let value = arguments.next().ok_or(format!("{option} needs a value"))?;
        match option.as_str() {
            "--cycles" => {
                cycles = value
                    .replace('_', "")
                    .parse()
                    .ok()
                    .filter(|&n| n > 0)
                    .ok_or(format!(
                        "--cycles takes a positive whole number, not `{value}`"
                    ))?;
            }
            "--fmu" => archive = PathBuf::from(value),
            "--fmu3" => archive3 = PathBuf::from(value),
            "--driver" => driver = PathBuf::from(value),
            "--driver3" => driver3 = PathBuf::from(value),
            _ => {
                return Err(format!(
                    "unknown option `{option}`; expected --cycles N, --fmu PATH, --fmu3 PATH, \
                     --driver PATH or --driver3 PATH"
                ));
            }
        }
    }
    Ok(Options {
        cycles,
        archive,
        archive3,
        driver,
        driver3,
    })
}
