//! Where things are: the workspace root, cargo's target directory, and the
//! paths of the files the tasks read and write.
//!
//! Everything is derived from this crate's own location, so the tasks work
//! from any current directory.

use std::env;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The package whose cdylib is the car FMU's binary.
pub const FMU_PACKAGE: &str = crate::fmus::CAR.package;

/// The workspace and the directories cargo builds into.
pub struct Workspace {
    root: PathBuf,
    target_dir: PathBuf,
}

impl Workspace {
    /// Finds the workspace root (the parent of this crate) and cargo's target
    /// directory, honouring `CARGO_TARGET_DIR` and `CARGO_BUILD_TARGET_DIR`.
    pub fn locate() -> Result<Self, String> {
        // Cargo sets the variable for `cargo run`; the compile-time value covers
        // running the binary directly.
        let xtask_dir = env::var_os("CARGO_MANIFEST_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")));
        let root = xtask_dir.parent().ok_or_else(|| {
            format!(
                "xtask's directory {} has no parent: xtask must live in a folder of the workspace",
                xtask_dir.display()
            )
        })?;
        let workspace = Workspace {
            root: root.to_path_buf(),
            target_dir: target_dir_for(root),
        };
        workspace.check_looks_like_singletrack()?;
        Ok(workspace)
    }

    /// Fails early, with a clear message, if xtask was moved out of the
    /// workspace it was written for.
    fn check_looks_like_singletrack(&self) -> Result<(), String> {
        for required in [self.root.join("Cargo.toml"), self.model_description()] {
            if !required.is_file() {
                return Err(format!(
                    "{} is missing: expected the SingleTrack workspace at {}",
                    required.display(),
                    self.root.display()
                ));
            }
        }
        Ok(())
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Cargo's target directory.
    pub fn target_dir(&self) -> &Path {
        &self.target_dir
    }

    /// The car's interface's single source of truth, copied into the FMU as is.
    pub fn model_description(&self) -> PathBuf {
        self.fmu_model_description(&crate::fmus::CAR)
    }

    /// The model description of `fmu`, copied into its FMI 2.0 archive as is.
    pub fn fmu_model_description(&self, fmu: &crate::fmus::Fmu) -> PathBuf {
        self.root.join(fmu.model_description)
    }

    /// Where `cargo xtask fmu` writes the systems of the car and the
    /// driver: `target/system/`.
    pub fn systems_dir(&self) -> PathBuf {
        self.target_dir.join("system")
    }

    /// Where the packaged FMU goes, named after its model identifier.
    pub fn fmu_archive(&self, model_identifier: &str) -> PathBuf {
        self.target_dir
            .join("fmu")
            .join(format!("{model_identifier}.fmu"))
    }

    /// Where the packaged FMI 3.0 FMU goes: `<model identifier>-fmi3.fmu`
    /// beside the FMI 2.0 one.
    pub fn fmu3_archive(&self, model_identifier: &str) -> PathBuf {
        self.target_dir
            .join("fmu")
            .join(format!("{model_identifier}-fmi3.fmu"))
    }

    /// The folder beside the archive that holds a platform's binary when FMI
    /// 2.0 has no folder for it: `target/fmu/binaries/<tuple>/`.
    pub fn side_binaries(&self, tuple: &str) -> PathBuf {
        self.target_dir.join("fmu").join("binaries").join(tuple)
    }

    /// Where `cargo xtask platforms` builds and runs the platform drivers.
    pub fn platforms_dir(&self) -> PathBuf {
        self.target_dir.join("platforms")
    }

    /// The pinned build tools of the cross builds (zig and cargo-zigbuild).
    pub fn build_tools(&self) -> PathBuf {
        self.root.join("xtask").join("build-tools.txt")
    }

    /// The virtual environment the build tools are installed into.
    pub fn build_tools_venv(&self) -> PathBuf {
        self.target_dir.join("build-tools")
    }

    /// Where `cargo xtask fmu` and `cargo xtask memcheck` unpack the packaged
    /// binary to run it.
    pub fn unpacked_binaries(&self) -> PathBuf {
        self.target_dir.join("fmu").join("unpacked")
    }

    /// Where `cargo xtask memcheck` has valgrind write its log.
    pub fn memcheck_log(&self) -> PathBuf {
        self.target_dir.join("memcheck").join("valgrind.log")
    }

    /// Where criterion writes its measurements (`cargo bench`).
    pub fn criterion_dir(&self) -> PathBuf {
        self.target_dir.join("criterion")
    }

    /// Where `cargo xtask bench` keeps its scratch files.
    pub fn bench_dir(&self) -> PathBuf {
        self.target_dir.join("bench")
    }

    /// The Python virtual environment for the Python tests and the examples:
    /// `.venv` beside the sources, where Python tools look for it, and which
    /// `cargo clean` leaves alone.
    pub fn python_venv(&self) -> PathBuf {
        self.root.join(".venv")
    }

    /// What pytest printed in the last `cargo xtask test`.
    pub fn pytest_log(&self) -> PathBuf {
        self.target_dir.join("pytest.log")
    }

    pub fn python_tests(&self) -> PathBuf {
        self.root.join("tests").join("python")
    }

    pub fn python_requirements(&self) -> PathBuf {
        self.python_tests().join("requirements.txt")
    }

    /// A `cargo` command run from the workspace root, using the cargo that
    /// runs xtask (cargo sets `CARGO` for the programs it runs).
    pub fn cargo(&self) -> Command {
        let cargo = env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let mut command = Command::new(cargo);
        command.current_dir(&self.root);
        command
    }
}

/// Cargo's target directory. A relative path is taken from the workspace root,
/// which is where the `cargo` commands of xtask run.
fn target_dir_for(root: &Path) -> PathBuf {
    let configured = ["CARGO_TARGET_DIR", "CARGO_BUILD_TARGET_DIR"]
        .into_iter()
        .filter_map(env::var_os)
        .find(|value| !value.is_empty());
    match configured {
        Some(dir) => root.join(dir),
        None => root.join("target"),
    }
}
