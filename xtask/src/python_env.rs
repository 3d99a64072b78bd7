//! The Python virtual environment the Python tests run in, with the pinned
//! requirements of `tests/python/requirements.txt` installed.
//!
//! A stamp file in the environment records the requirements it was last
//! installed from, so that a repeated run skips pip when nothing changed.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::process;
use crate::workspace::Workspace;

/// Written into the venv after a successful install; holds the requirements
/// text that was installed.
const STAMP_FILE: &str = "xtask-requirements.txt";

/// Creates the tests' venv if needed and installs the requirements unless the
/// stamp says they are installed already. Returns the venv's Python.
pub fn prepare(workspace: &Workspace) -> Result<PathBuf, String> {
    prepare_venv(&workspace.python_venv(), &workspace.python_requirements())
}

/// Creates the venv `venv` if needed and installs the pinned requirements of
/// the file `requirements_path` unless the stamp says they are installed
/// already. Returns the venv's Python.
pub fn prepare_venv(venv: &Path, requirements_path: &Path) -> Result<PathBuf, String> {
    let requirements = fs::read_to_string(requirements_path).map_err(|error| {
        format!(
            "could not read {}: {error}; it lists the pinned Python packages to install",
            requirements_path.display()
        )
    })?;
    let python = venv_python(venv);
    if !python.is_file() {
        create_venv(venv)?;
    }
    let stamp = venv.join(STAMP_FILE);
    if is_installed(&stamp, &requirements) {
        println!(
            "requirements unchanged since the last install into {}; skipping pip",
            venv.display()
        );
        return Ok(python);
    }
    install_requirements(&python, requirements_path, &stamp, &requirements)?;
    Ok(python)
}

fn venv_python(venv: &Path) -> PathBuf {
    venv.join("bin").join("python")
}

fn create_venv(venv: &Path) -> Result<(), String> {
    let mut python3 = Command::new("python3");
    python3.arg("-m").arg("venv").arg(venv);
    process::run(&mut python3)
        .map_err(|error| format!("could not create the Python environment: {error}"))
}

fn is_installed(stamp: &Path, requirements: &str) -> bool {
    fs::read_to_string(stamp).is_ok_and(|installed| installed == requirements)
}

fn install_requirements(
    python: &Path,
    requirements_path: &Path,
    stamp: &Path,
    requirements: &str,
) -> Result<(), String> {
    // A stale stamp must not survive a failed install.
    let _ = fs::remove_file(stamp);
    let mut pip = Command::new(python);
    pip.args([
        "-m",
        "pip",
        "install",
        "--disable-pip-version-check",
        "-q",
        "-r",
    ])
    .arg(requirements_path);
    process::run(&mut pip)
        .map_err(|error| format!("installing {} failed: {error}", requirements_path.display()))?;
    fs::write(stamp, requirements)
        .map_err(|error| format!("could not write {}: {error}", stamp.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stamp_matches_only_the_requirements_it_records() {
        let folder = std::env::temp_dir().join(format!("xtask-stamp-{}", std::process::id()));
        fs::create_dir_all(&folder).expect("scratch folder");
        let stamp = folder.join(STAMP_FILE);
        assert!(!is_installed(&stamp, "fmpy==0.3.32\n"));
        fs::write(&stamp, "fmpy==0.3.32\n").expect("stamp written");
        assert!(is_installed(&stamp, "fmpy==0.3.32\n"));
        assert!(!is_installed(&stamp, "fmpy==0.3.33\n"));
        let _ = fs::remove_dir_all(folder);
    }
}
