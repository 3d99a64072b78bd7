//! The loop that `cargo xtask memcheck` runs under valgrind: the kit's
//! scenario, cycle after cycle, on the packaged FMUs of both versions.
//!
//! `memcheck-loop [--cycles N] [--fmu PATH] [--fmu3 PATH]`: N cycles
//! (default 1000), each on the FMI 2.0 archive at `--fmu` (default
//! `$SINGLETRACK_FMU`, else `target/fmu/SingleTrack.fmu`) and then on the FMI
//! 3.0 archive at `--fmu3` (default `$SINGLETRACK_FMU3`, else
//! `target/fmu/SingleTrack-fmi3.fmu`). Prints what the cycles did; exits with
//! 1 and the reason on the first call that answers other than expected.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::OnceLock;

use fmu_test_kit::{Fmu, Fmu3, fmu_path, fmu3_path, scenario};

fn main() -> ExitCode {
    // The FMUs stay loaded until the process exits, reachable from here, so
    // that valgrind's leak check at exit counts them as still reachable.
    static FMU: OnceLock<Fmu> = OnceLock::new();
    static FMU3: OnceLock<Fmu3> = OnceLock::new();
    match options().and_then(|(cycles, archive, archive3)| {
        let fmu = Fmu::open(&archive)?;
        let fmu3 = Fmu3::open(&archive3)?;
        scenario::run_both(FMU.get_or_init(|| fmu), FMU3.get_or_init(|| fmu3), cycles)
    }) {
        Ok(tally) => {
            println!("memcheck-loop: {tally}");
            ExitCode::SUCCESS
        }
        Err(error) => {
            eprintln!("memcheck-loop: {error}");
            ExitCode::FAILURE
        }
    }
}

/// `--cycles N`, `--fmu PATH` and `--fmu3 PATH`.
fn options() -> Result<(u64, PathBuf, PathBuf), String> {
    let mut cycles = 1000;
    let mut archive = fmu_path();
    let mut archive3 = fmu3_path();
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
            _ => {
                return Err(format!(
                    "unknown option `{option}`; expected --cycles N, --fmu PATH or --fmu3 PATH"
                ));
            }
        }
    }
    Ok((cycles, archive, archive3))
}
