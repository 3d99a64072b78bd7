//! Building the FMU crate's library for each platform from this machine, and
//! installing what that takes.
//!
//! - Linux (x86_64 and aarch64) and macOS: cargo-zigbuild, with zig as the
//!   linker. zig carries the glibc symbol lists of every release, so the
//!   Linux binaries are linked against glibc 2.17 whatever this machine has,
//!   and the stubs of macOS's libSystem, so the macOS binary links without
//!   Apple's SDK; the two macOS architectures are joined here into one
//!   universal binary ([`universal_macho`]). zig and cargo-zigbuild come from
//!   PyPI (`ziglang`, `cargo-zigbuild`), pinned in `xtask/build-tools.txt`,
//!   into a virtual environment of their own in cargo's target directory.
//! - Windows: cargo with MinGW-w64's gcc (Debian's `gcc-mingw-w64-x86-64`) as
//!   the linker.
//! - The rustup targets of each, added when missing.
//!
//! Every FMU of the workspace ([`crate::fmus`]) is built for each target,
//! one after the other into the same target directory, so that the
//! dependencies they share are compiled once per target: `cargo rustc`,
//! which makes the library a cdylib alone (see [`release_build`]), takes one
//! package a run. Every binary is stripped (`CARGO_PROFILE_RELEASE_STRIP`),
//! and the macOS one gets the neutral install name
//! `@rpath/<model identifier>.dylib` and the
//! oldest macOS versions of [`crate::platforms`]; since zig's Mach-O linker
//! exports more than the FMI functions, the rest are taken out of each slice
//! ([`crate::macho`]) before the two are joined.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::fmus::Fmu;
use crate::macho;
use crate::package;
use crate::platforms::{self, Build, Platform};
use crate::process;
use crate::python_env;
use crate::system_packages::{self, Package};
use crate::workspace::Workspace;

/// The linker of the Windows target.
pub const MINGW_GCC: &str = "x86_64-w64-mingw32-gcc";

/// Debian's package of [`MINGW_GCC`].
const MINGW_PACKAGE: Package = Package {
    name: "gcc-mingw-w64-x86-64",
    reason: "MinGW-w64's gcc links the Windows DLL",
    present: || system_packages::find_on_path(MINGW_GCC).is_some(),
};

/// Installs what building `platforms` needs and is missing.
pub fn install_tools(workspace: &Workspace, platforms: &[&Platform]) -> Result<(), String> {
    let targets: Vec<&str> = platforms
        .iter()
        .flat_map(|platform| platform.build.rust_targets())
        .collect();
    add_rust_targets(&targets)?;
    if platforms
        .iter()
        .any(|platform| matches!(platform.build, Build::MinGw { .. }))
    {
        system_packages::install(&[MINGW_PACKAGE])?;
    }
    if platforms
        .iter()
        .any(|platform| matches!(platform.build, Build::Zig { .. }))
    {
        python_env::prepare_venv(&workspace.build_tools_venv(), &workspace.build_tools())?;
    }
    Ok(())
}

/// Adds the rustup targets among `targets` that are not installed yet.
fn add_rust_targets(targets: &[&str]) -> Result<(), String> {
    if targets.is_empty() {
        return Ok(());
    }
    let output = process::capture(Command::new("rustup").args(["target", "list", "--installed"]))
        .map_err(|error| {
        format!("{error}; the cross builds need rustup to add the targets {targets:?}")
    })?;
    let installed = String::from_utf8_lossy(&output.stdout);
    let missing: Vec<&str> = targets
        .iter()
        .copied()
        .filter(|target| !installed.lines().any(|line| line.trim() == *target))
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    process::run(
        Command::new("rustup")
            .args(["target", "add"])
            .args(&missing),
    )
}

/// Builds the library of each of `fmus` for each of `platforms` in release
/// mode, one cargo (or cargo-zigbuild) run per Rust target and FMU, and
/// returns where each binary is: by platform, then in the order of `fmus`.
pub fn build(
    workspace: &Workspace,
    platforms: &[&Platform],
    fmus: &[&Fmu],
) -> Result<Vec<Vec<PathBuf>>, String> {
    let mut libraries = Vec::new();
    for platform in platforms {
        let mut of_platform = Vec::new();
        for fmu in fmus {
            of_platform.push(build_one(workspace, platform, fmu)?);
        }
        libraries.push(of_platform);
    }
    Ok(libraries)
}

/// Builds the library of `fmu` for `platform` and returns its path.
fn build_one(workspace: &Workspace, platform: &Platform, fmu: &Fmu) -> Result<PathBuf, String> {
    let output = |triple: Option<&str>| {
        workspace
            .target_dir()
            .join(Build::release_folder(triple))
            .join(platform.cargo_output(fmu.package))
    };
    let failed = |what: &str, error: String| {
        format!(
            "building {} ({}) for {what} failed: {error}",
            fmu.model_identifier, fmu.package
        )
    };
    Ok(match platform.build {
        Build::Zig { targets } => {
            let mut slices = Vec::new();
            for target in targets {
                let mut zigbuild = zigbuild(workspace);
                let oldest_macos = platform.oldest_macos(target);
                if let Some((major, minor)) = oldest_macos {
                    zigbuild.env("MACOSX_DEPLOYMENT_TARGET", format!("{major}.{minor}"));
                }
                release_build(&mut zigbuild, fmu, &[target]);
                if oldest_macos.is_some() {
                    // Passed to the final link of this crate alone: the
                    // dependencies, shared by both FMUs, are not rebuilt.
                    zigbuild.args([
                        "--",
                        "-C",
                        &format!(
                            "link-arg=-Wl,-install_name,@rpath/{}.dylib",
                            fmu.model_identifier
                        ),
                    ]);
                }
                process::run(&mut zigbuild).map_err(|error| failed(target, error))?;
                slices.push(output(Some(platforms::rust_target(target))));
            }
            match slices.as_slice() {
                [one] => one.clone(),
                _ => join_universal(workspace, platform, fmu, &slices)?,
            }
        }
        Build::MinGw { triple } => {
            let mut cargo = workspace.cargo();
            cargo.env(linker_variable(triple), MINGW_GCC);
            release_build(&mut cargo, fmu, &[triple]);
            process::run(&mut cargo).map_err(|error| failed(triple, error))?;
            output(Some(triple))
        }
        Build::Host => {
            let mut cargo = workspace.cargo();
            release_build(&mut cargo, fmu, &[]);
            process::run(&mut cargo).map_err(|error| failed("this machine", error))?;
            output(None)
        }
    })
}

/// Joins the Mach-O files `slices` into one universal binary in
/// `target/universal-apple-darwin/release/` and returns its path.
fn join_universal(
    workspace: &Workspace,
    platform: &Platform,
    fmu: &Fmu,
    slices: &[PathBuf],
) -> Result<PathBuf, String> {
    let mut files = Vec::new();
    for slice in slices {
        let mut bytes = package::read(slice)?;
        let hidden = macho::keep_only_exports(&mut bytes, |name| fmu.exports_symbol(name))
            .map_err(|error| format!("{}: {error}", slice.display()))?;
        if !hidden.is_empty() {
            println!(
                "{}: exports only the FMI functions now; no longer exported: {}",
                slice.display(),
                hidden.join(", ")
            );
        }
        files.push(bytes);
    }
    let joined = universal_macho(&files)?;
    let path = workspace
        .target_dir()
        .join("universal-apple-darwin/release")
        .join(platform.cargo_output(fmu.package));
    package::write_file(&path, &joined)?;
    Ok(path)
}

/// The universal ("fat") Mach-O file of the 64-bit Mach-O files `slices`:
/// the big-endian fat header and one `fat_arch` record per slice (Apple's
/// `mach-o/fat.h`), then each slice at an offset aligned to 2^14 bytes, the
/// page size of arm64 macOS, as Apple's lipo places them.
pub fn universal_macho(slices: &[Vec<u8>]) -> Result<Vec<u8>, String> {
    const FAT_MAGIC: u32 = 0xcafe_babe;
    const MH_MAGIC_64: u32 = 0xfeed_facf;
    const ALIGN_POWER: u32 = 14;
    let align = 1usize << ALIGN_POWER;
    let header_size = 8 + 20 * slices.len();
    let mut header = Vec::with_capacity(header_size);
    header.extend(FAT_MAGIC.to_be_bytes());
    header.extend((slices.len() as u32).to_be_bytes());
    let mut offset = header_size.next_multiple_of(align);
    let mut placed = Vec::new();
    for slice in slices {
        let word = |at: usize| {
            slice
                .get(at..at + 4)
                .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        };
        if word(0) != Some(MH_MAGIC_64) {
            return Err(
                "a slice of the universal binary is not a little-endian 64-bit Mach-O file".into(),
            );
        }
        let (cpu_type, cpu_subtype) = (word(4).unwrap_or(0), word(8).unwrap_or(0));
        let too_big = || "a universal binary's slices must fit in 4 GiB".to_string();
        header.extend(cpu_type.to_be_bytes());
        header.extend(cpu_subtype.to_be_bytes());
        header.extend(u32::try_from(offset).map_err(|_| too_big())?.to_be_bytes());
        header.extend(
            u32::try_from(slice.len())
                .map_err(|_| too_big())?
                .to_be_bytes(),
        );
        header.extend(ALIGN_POWER.to_be_bytes());
        placed.push(offset);
        offset = (offset + slice.len()).next_multiple_of(align);
    }
    let mut file = header;
    for (slice, at) in slices.iter().zip(placed) {
        file.resize(at, 0);
        file.extend_from_slice(slice);
    }
    Ok(file)
}

/// cargo-zigbuild from the build tools' environment, whose `bin/` is put
/// first on `PATH` so that cargo-zigbuild finds zig there; its subcommand
/// `zigbuild` takes the arguments of `cargo build`.
pub fn zigbuild(workspace: &Workspace) -> Command {
    let bin = workspace.build_tools_venv().join("bin");
    let mut command = Command::new(bin.join("cargo-zigbuild"));
    command
        .current_dir(workspace.root())
        .env("PATH", path_with(&bin));
    if let Some(cargo) = std::env::var_os("CARGO") {
        command.env("CARGO", cargo);
    }
    command
}

/// `rustc --release --package <the FMU's> --lib --crate-type cdylib
/// [--target ...]`, stripped.
///
/// The crate is also an `rlib` (for its tests and benchmarks), and cargo
/// does not run link-time optimisation on a library built as an rlib too;
/// built as a cdylib alone, it does: the whole program is optimised at once,
/// and every symbol but the exported functions becomes internal, which a
/// linker that ignores the list of symbols to export (zig's for macOS) needs.
fn release_build(command: &mut Command, fmu: &Fmu, targets: &[&str]) {
    command.args(["rustc", "--release", "--package", fmu.package, "--lib"]);
    command.args(["--crate-type", "cdylib"]);
    for target in targets {
        command.args(["--target", target]);
    }
    command.env("CARGO_PROFILE_RELEASE_STRIP", "symbols");
}

/// `PATH` with `folder` first.
fn path_with(folder: &Path) -> std::ffi::OsString {
    let mut folders = vec![folder.to_path_buf()];
    if let Some(path) = std::env::var_os("PATH") {
        folders.extend(std::env::split_paths(&path));
    }
    std::env::join_paths(folders).unwrap_or_else(|_| folder.as_os_str().to_owned())
}

/// `CARGO_TARGET_<TRIPLE>_LINKER`.
pub fn linker_variable(triple: &str) -> String {
    format!("CARGO_TARGET_{}_LINKER", environment_name(triple))
}

fn environment_name(triple: &str) -> String {
    triple.to_ascii_uppercase().replace(['-', '.'], "_")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A Mach-O header alone: magic, CPU type and subtype, and zeros.
    fn macho_header(cpu_type: u32, cpu_subtype: u32, length: usize) -> Vec<u8> {
        let mut bytes = vec![0u8; length];
        bytes[..4].copy_from_slice(&0xfeed_facf_u32.to_le_bytes());
        bytes[4..8].copy_from_slice(&cpu_type.to_le_bytes());
        bytes[8..12].copy_from_slice(&cpu_subtype.to_le_bytes());
        bytes
    }

    #[test]
    fn a_universal_binary_holds_each_slice_at_an_aligned_offset() {
        use object::read::macho::{FatArch, MachOFatFile32};
        // CPU_TYPE_X86_64 and CPU_TYPE_ARM64 (mach/machine.h).
        let x86_64 = macho_header(0x0100_0007, 3, 40_000);
        let arm64 = macho_header(0x0100_000c, 0, 100);
        let joined = universal_macho(&[x86_64.clone(), arm64.clone()]).expect("two slices");
        let fat = MachOFatFile32::parse(&*joined).expect("a universal Mach-O");
        let arches = fat.arches();
        assert_eq!(arches.len(), 2);
        assert_eq!(arches[0].architecture(), object::Architecture::X86_64);
        assert_eq!(arches[1].architecture(), object::Architecture::Aarch64);
        assert_eq!(arches[0].data(&*joined).expect("in the file"), &x86_64[..]);
        assert_eq!(arches[1].data(&*joined).expect("in the file"), &arm64[..]);
        for arch in arches {
            assert_eq!(arch.offset.get(object::BigEndian) % (1 << 14), 0);
            assert_eq!(arch.align.get(object::BigEndian), 14);
        }
        assert!(
            universal_macho(&[vec![0; 64]]).is_err(),
            "not a Mach-O file"
        );
    }

    #[test]
    fn target_variables_are_named_as_cargo_reads_them() {
        assert_eq!(
            linker_variable("x86_64-pc-windows-gnu"),
            "CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER"
        );
    }
}
