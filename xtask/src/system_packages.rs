//! The system libraries the tests need beyond the Rust toolchain, and
//! installing them with apt-get where we may.
//!
//! The Rust tests load the FMU through the `fmi` crate, whose `fmi-sys` runs
//! bindgen, which needs libclang at build time. The Python tests need a
//! `python3` that can create virtual environments, which Debian splits into
//! the `python3-venv` package. `cargo xtask memcheck` runs the FMU under
//! valgrind.

use std::env;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::process;

/// A system package: its Debian name, why it is needed, and how to tell
/// that what it provides is there.
pub struct Package {
    pub name: &'static str,
    pub reason: &'static str,
    pub present: fn() -> bool,
}

/// What the tests need beyond the FMU's build.
const TEST_PACKAGES: [Package; 3] = [
    Package {
        name: "libclang-dev",
        reason: "bindgen in the fmi crate's build needs the libclang shared library",
        present: || find_libclang().is_some(),
    },
    Package {
        name: "valgrind",
        reason: "the memcheck step runs the FMU under valgrind's memcheck",
        present: || find_valgrind().is_some(),
    },
    Package {
        name: "python3-venv",
        reason: "`python3 -m venv` needs the venv and ensurepip modules",
        present: python_can_create_venvs,
    },
];

/// Checks the system libraries the tests need and installs the missing ones
/// when running as root on a system with apt-get. Returns a one-line account
/// of what it found.
pub fn ensure() -> Result<String, String> {
    let installed = install(&TEST_PACKAGES)?;
    let found = found_everything();
    Ok(if installed.is_empty() {
        found
    } else {
        format!("installed {installed}; {found}")
    })
}

/// Installs those of `packages` that are missing, with apt-get when running
/// as root; returns the names installed (empty if nothing was missing).
pub fn install(packages: &[Package]) -> Result<String, String> {
    let missing: Vec<&Package> = packages.iter().filter(|p| !(p.present)()).collect();
    if missing.is_empty() {
        return Ok(String::new());
    }
    for package in &missing {
        println!("missing: {} ({})", package.name, package.reason);
    }
    install_with_apt(&missing)?;
    if let Some(package) = missing.iter().find(|p| !(p.present)()) {
        return Err(format!(
            "{} is still missing after installing it ({}); install it by hand",
            package.name, package.reason
        ));
    }
    Ok(package_names(&missing))
}

fn found_everything() -> String {
    let mut found = Vec::new();
    if let Some(libclang) = find_libclang() {
        found.push(format!("libclang at {}", libclang.display()));
    }
    if let Some(valgrind) = find_valgrind() {
        found.push(format!("valgrind at {}", valgrind.display()));
    }
    found.push("python3 has venv".to_string());
    found.join("; ")
}

fn package_names(packages: &[&Package]) -> String {
    packages
        .iter()
        .map(|package| package.name)
        .collect::<Vec<_>>()
        .join(" ")
}

fn install_with_apt(missing: &[&Package]) -> Result<(), String> {
    let names = package_names(missing);
    if !running_as_root() || find_on_path("apt-get").is_none() {
        return Err(format!(
            "install these system packages and run again: {names} \
             (e.g. `sudo apt-get install {names}`; xtask installs them itself only as root \
             on a system with apt-get)"
        ));
    }
    println!("installing {names} with apt-get");
    process::run(apt_get().arg("update"))?;
    let mut install = apt_get();
    install.args(["install", "-y", "--no-install-recommends"]);
    install.args(missing.iter().map(|package| package.name));
    process::run(&mut install)
}

fn apt_get() -> Command {
    let mut command = Command::new("apt-get");
    command.env("DEBIAN_FRONTEND", "noninteractive");
    command
}

/// A libclang shared library where clang-sys (bindgen's loader) looks for one:
/// `LIBCLANG_PATH`, the dynamic linker's cache, and the LLVM installations of
/// Debian and Ubuntu.
pub fn find_libclang() -> Option<PathBuf> {
    libclang_in_libclang_path()
        .or_else(libclang_in_linker_cache)
        .or_else(libclang_in_llvm_folders)
}

fn libclang_in_libclang_path() -> Option<PathBuf> {
    let folder = env::var_os("LIBCLANG_PATH")?;
    libclang_in_folder(Path::new(&folder))
}

fn libclang_in_linker_cache() -> Option<PathBuf> {
    let output = ["ldconfig", "/sbin/ldconfig", "/usr/sbin/ldconfig"]
        .into_iter()
        .find_map(|ldconfig| process::capture(Command::new(ldconfig).arg("-p")).ok())?;
    libclang_in_ldconfig_listing(&String::from_utf8_lossy(&output.stdout))
}

/// Lines of `ldconfig -p` look like (after a tab)
/// `libclang-14.so.1 (libc6,x86-64) => /lib/x86_64-linux-gnu/libclang-14.so.1`.
fn libclang_in_ldconfig_listing(listing: &str) -> Option<PathBuf> {
    listing.lines().find_map(|line| {
        let (name, path) = line.trim().split_once(" => ")?;
        let name = name.split_whitespace().next()?;
        is_libclang_file_name(name).then(|| PathBuf::from(path.trim()))
    })
}

fn libclang_in_llvm_folders() -> Option<PathBuf> {
    let mut llvm_folders: Vec<PathBuf> = fs::read_dir("/usr/lib")
        .ok()?
        .filter_map(Result::ok)
        .filter(|entry| entry.file_name().to_string_lossy().starts_with("llvm-"))
        .map(|entry| entry.path().join("lib"))
        .collect();
    // Newest first, as clang-sys prefers.
    llvm_folders.sort();
    llvm_folders.reverse();
    llvm_folders
        .iter()
        .find_map(|folder| libclang_in_folder(folder))
}

fn libclang_in_folder(folder: &Path) -> Option<PathBuf> {
    fs::read_dir(folder)
        .ok()?
        .filter_map(Result::ok)
        .find(|entry| is_libclang_file_name(&entry.file_name().to_string_lossy()))
        .map(|entry| entry.path())
}

/// `libclang.so`, `libclang.so.1`, `libclang-14.so.1`, but not
/// `libclang-cpp.so.14` (the C++ library, which bindgen cannot use) nor the
/// static `libclangAST.a` and friends.
fn is_libclang_file_name(name: &str) -> bool {
    let is_version = |text: &str| text.chars().all(|c| c.is_ascii_digit() || c == '.');
    let Some(rest) = name.strip_prefix("libclang") else {
        return false;
    };
    let after_version = match rest.strip_prefix('-') {
        Some(versioned) if versioned.starts_with(|c: char| c.is_ascii_digit()) => {
            versioned.trim_start_matches(|c: char| c.is_ascii_digit() || c == '.')
        }
        Some(_) => return false,
        None => match rest.strip_prefix('.') {
            Some(unversioned) => unversioned,
            None => return false,
        },
    };
    match after_version.strip_prefix("so") {
        Some("") => true,
        Some(soname_version) => soname_version.starts_with('.') && is_version(soname_version),
        None => false,
    }
}

/// The `valgrind` program on `PATH`.
pub fn find_valgrind() -> Option<PathBuf> {
    find_on_path("valgrind")
}

fn python_can_create_venvs() -> bool {
    process::capture(Command::new("python3").args(["-c", "import venv, ensurepip"]))
        .is_ok_and(|output| output.status.success())
}

/// Whether the effective user is root, from `/proc/self/status`
/// (`Uid: real effective saved filesystem`).
fn running_as_root() -> bool {
    let Ok(status) = fs::read_to_string("/proc/self/status") else {
        return false;
    };
    status
        .lines()
        .find_map(|line| line.strip_prefix("Uid:"))
        .and_then(|ids| ids.split_whitespace().nth(1))
        .is_some_and(|effective| effective == "0")
}

/// The full path of an executable on `PATH`.
pub fn find_on_path(program: &str) -> Option<PathBuf> {
    let path = env::var_os("PATH")?;
    env::split_paths(&path)
        .map(|folder| folder.join(program))
        .find(|candidate| candidate.is_file())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn libclang_file_names_are_recognised() {
        for name in [
            "libclang.so",
            "libclang.so.1",
            "libclang-14.so",
            "libclang-14.so.1",
            "libclang-14.0.6.so",
            "libclang-18.so.18.1",
        ] {
            assert!(is_libclang_file_name(name), "{name}");
        }
    }

    #[test]
    fn other_clang_libraries_are_not_libclang() {
        for name in [
            "libclang-cpp.so.14",
            "libclangAST.a",
            "libclang.a",
            "libclang-14.a",
            "libclang.so.txt",
            "libclangBasic.so",
        ] {
            assert!(!is_libclang_file_name(name), "{name}");
        }
    }

    #[test]
    fn the_linker_cache_listing_gives_the_libclang_path() {
        let listing = "\
1234 libs found in cache `/etc/ld.so.cache'
	libclang-cpp.so.14 (libc6,x86-64) => /lib/x86_64-linux-gnu/libclang-cpp.so.14
	libclang-14.so.13 (libc6,x86-64) => /lib/x86_64-linux-gnu/libclang-14.so.13
";
        assert_eq!(
            libclang_in_ldconfig_listing(listing),
            Some(PathBuf::from("/lib/x86_64-linux-gnu/libclang-14.so.13"))
        );
    }
}
