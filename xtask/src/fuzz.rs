//! The fuzz step of `cargo xtask test`: the libFuzzer targets of `fuzz/`
//! built on the stable toolchain and each run briefly from a fixed seed, so
//! that they cannot break unnoticed.
//!
//! cargo-fuzz needs nightly only for its sanitizer flag (`-Zsanitizer`);
//! libFuzzer's coverage instrumentation (`-Cpasses=sancov-module` and the
//! `-sanitizer-coverage-*` LLVM options) is stable, and libfuzzer-sys builds
//! libFuzzer itself with the C++ compiler. So the targets are built with
//! plain `cargo build` and those flags, for the host target named explicitly
//! so that build scripts stay uninstrumented (as cargo-fuzz does), and run
//! coverage-guided, without AddressSanitizer.

use std::fs;
use std::process::Command;
use std::time::Instant;

use crate::process;
use crate::workspace::Workspace;

/// The fuzz targets of `fuzz/Cargo.toml`.
const TARGETS: [&str; 2] = ["call_sequence", "deserialize"];

/// Executions per target: enough to pass the inputs libFuzzer tries first
/// (every short input, then mutations).
const RUNS: u32 = 3000;

/// The seed of libFuzzer's mutations, fixed so that a run can be repeated.
const SEED: u32 = 1;

/// A cap per target [s], checked between executions: an edited serialized
/// state with its checksum recomputed can make one `fmi2DoStep` of 10 ms
/// take half a minute.
const MAX_SECONDS: u32 = 60;

/// The target triple the targets are built for: this machine's.
const HOST: &str = "x86_64-unknown-linux-gnu";

/// cargo-fuzz's instrumentation flags, less its sanitizer.
const RUSTFLAGS: &str = "-Cpasses=sancov-module \
    -Cllvm-args=-sanitizer-coverage-level=4 \
    -Cllvm-args=-sanitizer-coverage-inline-8bit-counters \
    -Cllvm-args=-sanitizer-coverage-pc-table \
    -Cllvm-args=-sanitizer-coverage-trace-compares \
    --cfg fuzzing -Cdebug-assertions -Coverflow-checks";

/// Builds both targets and runs each for [`RUNS`] executions; returns a line
/// for the summary.
pub fn run(workspace: &Workspace) -> Result<String, String> {
    let target_dir = workspace.target_dir().join("fuzz");
    let mut cargo = workspace.cargo();
    cargo
        .args(["build", "--release", "--bins", "--manifest-path"])
        .arg(workspace.root().join("fuzz/Cargo.toml"))
        .args(["--target", HOST, "--target-dir"])
        .arg(&target_dir)
        .env("RUSTFLAGS", RUSTFLAGS)
        // The workspace's own setting must not leak into the fuzz build.
        .env_remove("CARGO_ENCODED_RUSTFLAGS");
    process::run(&mut cargo)?;
    let mut account = Vec::new();
    for target in TARGETS {
        let binary = target_dir.join(HOST).join("release").join(target);
        let artifacts = target_dir.join("artifacts").join(target);
        fs::create_dir_all(&artifacts)
            .map_err(|e| format!("cannot create {}: {e}", artifacts.display()))?;
        let mut fuzz = Command::new(&binary);
        fuzz.arg(format!("-runs={RUNS}"))
            .arg(format!("-seed={SEED}"))
            .arg(format!("-max_total_time={MAX_SECONDS}"))
            .arg(format!("-artifact_prefix={}/", artifacts.display()));
        let started = Instant::now();
        process::run(&mut fuzz).map_err(|e| {
            format!(
                "the fuzz target {target} failed ({e}); the input that failed is in {}",
                artifacts.display()
            )
        })?;
        account.push(format!("{target} {:.0} s", started.elapsed().as_secs_f64()));
    }
    Ok(format!(
        "up to {RUNS} executions or {MAX_SECONDS} s each from seed {SEED}, no failure: {}",
        account.join(", ")
    ))
}
