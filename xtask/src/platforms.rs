//! The platforms the FMU is built for, how each is built from this machine,
//! and what its binary must be ([`crate::binaries`] checks it).
//!
//! | platform | FMI 2.0 folder | built with | runs here |
//! |---|---|---|---|
//! | Linux x86_64, glibc 2.17 and later | `linux64` | cargo-zigbuild, zig links against glibc 2.17 | natively |
//! | Windows x86_64 | `win64` | cargo, MinGW-w64's gcc links | under Wine |
//! | macOS x86_64 and arm64, one universal binary | `darwin64` | cargo-zigbuild, zig links against libSystem without Apple's SDK; the two joined here | no: checked on its bytes |
//! | Linux aarch64, glibc 2.17 and later | none in FMI 2.0 | cargo-zigbuild | under qemu-user |
//!
//! FMI 2.0 names one folder per operating system and word size, so Linux on
//! aarch64 has none (`linux64` is x86_64's): its binary goes into the FMI 3.0
//! archive's `aarch64-linux` folder, and beside the FMI 2.0 archive. FMI 3.0
//! names one folder per architecture and operating system, so the universal
//! macOS binary's two slices go into `x86_64-darwin` and `aarch64-darwin`.

use object::Architecture;

use crate::fmus::Fmu;

/// The oldest glibc the Linux binaries load on: that of RHEL 7 and of every
/// distribution since (2.17 is also the oldest Rust's standard library supports).
pub const OLDEST_GLIBC: (u32, u32) = (2, 17);
/// The oldest macOS the x86_64 slice loads on (10.13 High Sierra, 2017).
pub const OLDEST_MACOS_X86_64: (u32, u32) = (10, 13);
/// The oldest macOS the arm64 slice loads on: 11 Big Sur, the first for Apple
/// silicon.
pub const OLDEST_MACOS_ARM64: (u32, u32) = (11, 0);

/// One platform of the FMU.
pub struct Platform {
    /// The FMI 3.0 platform tuple (FMI 3.0, 2.5.1.1), which also names the
    /// platform's folder beside the archive.
    pub tuple: &'static str,
    /// The folder of `binaries/` in the FMI 2.0 archive, if FMI 2.0 has one.
    pub fmi2_folder: Option<&'static str>,
    /// What the platform is, for people.
    pub summary: &'static str,
    /// The shared library's file extension.
    pub extension: &'static str,
    /// What the binary must be.
    pub format: Format,
    /// How it is built from this machine.
    pub build: Build,
    /// How its test driver runs here, if it can.
    pub runner: Runner,
}

/// The binary's file format and what it is checked for.
#[derive(Clone, Copy)]
pub enum Format {
    /// An ELF shared library for `architecture`, needing glibc `newest_glibc`
    /// at most (`None`: the host's glibc, for a host-only build).
    Elf {
        architecture: Architecture,
        newest_glibc: Option<(u32, u32)>,
    },
    /// A 64-bit Windows DLL.
    Pe,
    /// A universal Mach-O with one slice per architecture, each with the
    /// oldest macOS it must load on.
    MachOUniversal {
        slices: &'static [(Architecture, (u32, u32))],
    },
}

/// How a platform's binary is built.
#[derive(Clone, Copy)]
pub enum Build {
    /// cargo-zigbuild for each of `targets` (a Rust target, for Linux with
    /// the glibc version to link against: `x86_64-unknown-linux-gnu.2.17`);
    /// two or more are joined into one universal Mach-O.
    Zig { targets: &'static [&'static str] },
    /// `cargo build --target <triple>` with MinGW-w64's gcc as the linker.
    MinGw { triple: &'static str },
    /// `cargo build` for the machine it runs on.
    Host,
}

/// How the platform's test driver runs on this machine.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Runner {
    Native,
    Wine,
    Qemu {
        program: &'static str,
    },
    /// Cannot run here: the binary is checked on its bytes only.
    None,
}

impl Build {
    /// The rustup targets the build needs.
    pub fn rust_targets(&self) -> Vec<&'static str> {
        match *self {
            Build::Zig { targets } => targets.iter().map(|target| rust_target(target)).collect(),
            Build::MinGw { triple } => vec![triple],
            Build::Host => Vec::new(),
        }
    }
}

/// The Rust target of a zig target: `x86_64-unknown-linux-gnu.2.17` is
/// `x86_64-unknown-linux-gnu` linked against glibc 2.17.
pub fn rust_target(zig_target: &str) -> &str {
    zig_target
        .split_once('.')
        .map_or(zig_target, |(target, _)| target)
}

impl Build {
    /// The folder under cargo's target directory that holds the release
    /// build of `triple`, or of the host.
    pub fn release_folder(triple: Option<&str>) -> String {
        match triple {
            Some(triple) => format!("{triple}/release"),
            None => "release".to_string(),
        }
    }
}

/// The FMI 3.0 platform tuple of a macOS slice of `architecture`.
pub fn darwin_tuple(architecture: Architecture) -> Option<&'static str> {
    match architecture {
        Architecture::X86_64 => Some("x86_64-darwin"),
        Architecture::Aarch64 => Some("aarch64-darwin"),
        _ => None,
    }
}

impl Platform {
    /// The folders of `binaries/` in the FMI 3.0 archive that hold this
    /// platform's binary: its tuple, or one per slice of a universal binary.
    pub fn fmi3_folders(&self) -> Vec<&'static str> {
        match self.format {
            Format::MachOUniversal { slices } => slices
                .iter()
                .filter_map(|(architecture, _)| darwin_tuple(*architecture))
                .collect(),
            _ => vec![self.tuple],
        }
    }

    /// The binary of `fmu` in the archive, named after its model
    /// identifier: `SingleTrack.so`, `SingleTrackDriver.dll`.
    pub fn library_name(&self, fmu: &Fmu) -> String {
        format!("{}.{}", fmu.model_identifier, self.extension)
    }

    /// The oldest macOS that the slice for the Rust target `target` must load
    /// on, if the platform is macOS.
    pub fn oldest_macos(&self, target: &str) -> Option<(u32, u32)> {
        let Format::MachOUniversal { slices } = self.format else {
            return None;
        };
        let architecture = match target.split('-').next() {
            Some("x86_64") => Architecture::X86_64,
            Some("aarch64") => Architecture::Aarch64,
            _ => return None,
        };
        slices
            .iter()
            .find(|(slice, _)| *slice == architecture)
            .map(|(_, oldest)| *oldest)
    }

    /// The file cargo writes for the library of the package `package`,
    /// named after the library, whose name is the package's with `_` for
    /// `-`: `lib<library>.so`, `<library>.dll`, `lib<library>.dylib`.
    pub fn cargo_output(&self, package: &str) -> String {
        let library = package.replace('-', "_");
        match self.extension {
            "dll" => format!("{library}.dll"),
            extension => format!("lib{library}.{extension}"),
        }
    }
}

const LINUX_X86_64: Platform = Platform {
    tuple: "x86_64-linux",
    fmi2_folder: Some("linux64"),
    summary: "Linux x86_64, glibc 2.17 and later",
    extension: "so",
    format: Format::Elf {
        architecture: Architecture::X86_64,
        newest_glibc: Some(OLDEST_GLIBC),
    },
    build: Build::Zig {
        targets: &["x86_64-unknown-linux-gnu.2.17"],
    },
    runner: Runner::Native,
};

const WINDOWS_X86_64: Platform = Platform {
    tuple: "x86_64-windows",
    fmi2_folder: Some("win64"),
    summary: "Windows x86_64 (Windows 10 and later)",
    extension: "dll",
    format: Format::Pe,
    build: Build::MinGw {
        triple: "x86_64-pc-windows-gnu",
    },
    runner: Runner::Wine,
};

const MACOS_UNIVERSAL: Platform = Platform {
    tuple: "universal-darwin",
    fmi2_folder: Some("darwin64"),
    summary: "macOS x86_64 (10.13 and later) and arm64 (11 and later), one universal binary",
    extension: "dylib",
    format: Format::MachOUniversal {
        slices: &[
            (Architecture::X86_64, OLDEST_MACOS_X86_64),
            (Architecture::Aarch64, OLDEST_MACOS_ARM64),
        ],
    },
    build: Build::Zig {
        targets: &["x86_64-apple-darwin", "aarch64-apple-darwin"],
    },
    runner: Runner::None,
};

const LINUX_AARCH64: Platform = Platform {
    tuple: "aarch64-linux",
    fmi2_folder: None,
    summary: "Linux aarch64, glibc 2.17 and later",
    extension: "so",
    format: Format::Elf {
        architecture: Architecture::Aarch64,
        newest_glibc: Some(OLDEST_GLIBC),
    },
    build: Build::Zig {
        targets: &["aarch64-unknown-linux-gnu.2.17"],
    },
    runner: Runner::Qemu {
        program: "qemu-aarch64",
    },
};

/// Every platform, in the order they are built and listed.
pub const ALL: [Platform; 4] = [LINUX_X86_64, WINDOWS_X86_64, MACOS_UNIVERSAL, LINUX_AARCH64];

/// The platform of a host-only build: x86_64 Linux, built by plain cargo
/// against the host's glibc.
pub const HOST_LINUX_X86_64: Platform = Platform {
    summary: "Linux x86_64, the host's glibc (host-only build)",
    format: Format::Elf {
        architecture: Architecture::X86_64,
        newest_glibc: None,
    },
    build: Build::Host,
    ..LINUX_X86_64
};

/// The platform of the machine xtask runs on, if it builds for it alone.
pub fn host() -> Result<&'static Platform, String> {
    if cfg!(all(target_os = "linux", target_arch = "x86_64")) {
        Ok(&HOST_LINUX_X86_64)
    } else {
        Err(format!(
            "a host-only build is for x86_64 Linux; this machine is {} {}: build every \
             platform instead (without --host)",
            std::env::consts::ARCH,
            std::env::consts::OS
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_specification_lists_every_platform_and_its_folder() {
        let specification = include_str!("../../docs/fmu.md");
        for platform in &ALL {
            assert!(
                specification.contains(&format!("| {} |", platform.summary)),
                "docs/fmu.md's table of platforms lacks \"{}\"",
                platform.summary
            );
            if let Some(folder) = platform.fmi2_folder {
                let binary = format!(
                    "`binaries/{folder}/{}`",
                    platform.library_name(&crate::fmus::CAR)
                );
                assert!(
                    specification.contains(&binary),
                    "docs/fmu.md lacks {binary}"
                );
            }
        }
    }

    #[test]
    fn every_fmi3_folder_is_a_platform_tuple_of_the_standard() {
        let folders: Vec<&str> = ALL.iter().flat_map(Platform::fmi3_folders).collect();
        // FMI 3.0, 2.5.1.1: <architecture>-<operating system>.
        assert_eq!(
            folders,
            [
                "x86_64-linux",
                "x86_64-windows",
                "x86_64-darwin",
                "aarch64-darwin",
                "aarch64-linux"
            ]
        );
        assert_eq!(HOST_LINUX_X86_64.fmi3_folders(), ["x86_64-linux"]);
    }

    #[test]
    fn zig_targets_name_their_rust_target_and_glibc() {
        assert_eq!(
            rust_target("x86_64-unknown-linux-gnu.2.17"),
            "x86_64-unknown-linux-gnu"
        );
        assert_eq!(rust_target("aarch64-apple-darwin"), "aarch64-apple-darwin");
        assert_eq!(
            LINUX_AARCH64.build.rust_targets(),
            ["aarch64-unknown-linux-gnu"]
        );
    }

    #[test]
    fn cargo_names_a_library_after_the_package_with_underscores() {
        assert_eq!(
            LINUX_X86_64.cargo_output("singletrack-driver"),
            "libsingletrack_driver.so"
        );
        assert_eq!(
            WINDOWS_X86_64.cargo_output("singletrack-driver"),
            "singletrack_driver.dll"
        );
        assert_eq!(
            MACOS_UNIVERSAL.cargo_output("singletrack"),
            "libsingletrack.dylib"
        );
    }

    #[test]
    fn each_macos_slice_has_its_oldest_version() {
        assert_eq!(
            MACOS_UNIVERSAL.oldest_macos("x86_64-apple-darwin"),
            Some(OLDEST_MACOS_X86_64)
        );
        assert_eq!(
            MACOS_UNIVERSAL.oldest_macos("aarch64-apple-darwin"),
            Some(OLDEST_MACOS_ARM64)
        );
        assert_eq!(
            LINUX_X86_64.oldest_macos("x86_64-unknown-linux-gnu.2.17"),
            None
        );
    }
}
