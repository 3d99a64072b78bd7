//! The same model and integrator written plainly in C, as a peer of the FMU:
//! the folder `../shared/perf-limit` beside the workspace (read-only, never
//! copied into the repository), compiled with gcc into `target/perf-limit/`.
//!
//! Both are optional: without the folder or without gcc the bench says what
//! is missing and measures the rest.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::process;
use crate::system_packages;
use crate::workspace::Workspace;

/// The C reference's folder, relative to the workspace root.
pub const PERF_LIMIT: &str = "../shared/perf-limit";

/// The C sources every program built against the reference is linked with.
const MODEL_SOURCE: &str = "single_track.c";

/// The folder of the C reference (`<workspace>/../shared/perf-limit`), if it exists.
pub fn perf_limit_dir(workspace: &Workspace) -> Option<PathBuf> {
    let folder = workspace.root().join(PERF_LIMIT);
    folder
        .join(MODEL_SOURCE)
        .is_file()
        .then(|| folder.canonicalize().unwrap_or(folder))
}

/// Where the programs built against the C reference go: `target/perf-limit/`.
pub fn output_dir(workspace: &Workspace) -> PathBuf {
    workspace.target_dir().join("perf-limit")
}

/// Why the C peer cannot be built here, if it cannot: the folder or gcc is
/// missing. A line for the bench's output ("not measured: …").
pub fn unavailable(workspace: &Workspace) -> Option<String> {
    if perf_limit_dir(workspace).is_none() {
        return Some(format!(
            "not measured: {PERF_LIMIT} not found (expected {}/{MODEL_SOURCE} beside the \
             workspace, with the C model and integrator)",
            workspace.root().join(PERF_LIMIT).display()
        ));
    }
    if system_packages::find_on_path("gcc").is_none() {
        return Some(
            "not measured: gcc not found on PATH (the C peer is compiled with \
             `gcc -std=c99 -O2`; install gcc, e.g. `apt-get install gcc`)"
                .to_string(),
        );
    }
    None
}

/// Compiles `gcc -std=c99 -O2 <perf-limit>/single_track.c <sources...> -lm -o target/perf-limit/<name>`
/// (plus `-ldl` if needed); Ok(None) when the C reference or gcc is absent (the bench says so and goes on).
///
/// The reference's folder is on the include path (`#include "single_track.h"`),
/// and `-g` keeps the symbols for callgrind without changing the code.
/// `-std=c99` keeps floating-point contraction off, so the results do not
/// depend on the optimisation level.
pub fn compile(
    workspace: &Workspace,
    name: &str,
    sources: &[PathBuf],
) -> Result<Option<PathBuf>, String> {
    if let Some(reason) = unavailable(workspace) {
        println!("{reason}");
        return Ok(None);
    }
    let Some(folder) = perf_limit_dir(workspace) else {
        return Ok(None);
    };
    let out_dir = output_dir(workspace);
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let program = out_dir.join(name);
    let mut gcc = compile_command(&folder, sources, &program);
    process::run(&mut gcc).map_err(|error| {
        format!(
            "{error}: the C peer {name} did not compile (gcc -std=c99 -O2 against {PERF_LIMIT})"
        )
    })?;
    Ok(Some(program))
}

/// The gcc command line of [`compile`].
fn compile_command(folder: &Path, sources: &[PathBuf], program: &Path) -> Command {
    let mut gcc = Command::new("gcc");
    gcc.args(["-std=c99", "-O2", "-g"])
        .arg("-I")
        .arg(folder)
        .arg(folder.join(MODEL_SOURCE))
        .args(sources)
        .args(["-lm", "-ldl", "-o"])
        .arg(program);
    gcc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_compile_command_is_the_documented_one() {
        let folder = Path::new("/x/perf-limit");
        let command = compile_command(
            folder,
            &[folder.join("bench.c")],
            Path::new("/t/perf-limit/bench"),
        );
        assert_eq!(
            process::command_line(&command),
            "gcc -std=c99 -O2 -g -I /x/perf-limit /x/perf-limit/single_track.c \
             /x/perf-limit/bench.c -lm -ldl -o /t/perf-limit/bench"
        );
    }
}
