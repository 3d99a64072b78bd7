//! The loop that `cargo xtask memcheck` runs under valgrind: the kit's
//! scenario, cycle after cycle, on the packaged FMU.
//!
//! `memcheck-loop [--cycles N] [--fmu PATH]`: N cycles (default 1000) on the
//! archive at PATH (default `$SINGLETRACK_FMU`, else
//! `target/fmu/SingleTrack.fmu`). Prints what the cycles did; exits with 1
//! and the reason on the first call that answers other than expected.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::OnceLock;

use fmu_test_kit::{Fmu, fmu_path, scenario};

fn main() -> ExitCode {
    // The FMU stays loaded until the process exits, reachable from here, so
    // that valgrind's leak check at exit counts it as still reachable.
    static FMU: OnceLock<Fmu> = OnceLock::new();
    match options().and_then(|(cycles, archive)| {
        let fmu = Fmu::open(&archive)?;
        scenario::run(FMU.get_or_init(|| fmu), cycles)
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

/// `--cycles N` and `--fmu PATH`.
fn options() -> Result<(u64, PathBuf), String> {
    let mut cycles = 1000;
    let mut archive = fmu_path();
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
            _ => {
                return Err(format!(
                    "unknown option `{option}`; expected --cycles N or --fmu PATH"
                ));
            }
        }
    }
    Ok((cycles, archive))
}
