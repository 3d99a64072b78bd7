//! What each packed binary must be, checked on its bytes before it is packed:
//! the platform's file format and architectures, exactly the FMU's own FMI
//! 2.0 and FMI 3.0 functions exported (one binary serves both archives; the
//! car's exports none of the driver's, nor the driver's the car's), only the
//! platform's own system libraries imported, the
//! oldest system it loads on, no symbol table, and on macOS a neutral install
//! name and, for arm64, a valid ad-hoc signature.
//!
//! Nothing here runs the binary, so the macOS one, which cannot run on this
//! machine, is held to the same account as the others. [`inspect`] returns
//! what it found, for `cargo xtask fmu` to print; a binary that falls short
//! fails the packaging with every shortcoming named.

use std::collections::BTreeSet;

use object::macho;
use object::read::elf::{Dyn as _, ElfFile64};
use object::read::macho::{FatArch, MachHeader, MachOFatFile32, MachOFile64, Nlist};
use object::{Architecture, Object, ObjectSection, ObjectSymbol};

use crate::fmus::Fmu;
use crate::platforms::{Format, Platform};

/// The FMI 2.0 functions every binary exports, `fmi2Functions.h`: the 25
/// common to both interfaces.
pub const FMI2_COMMON: [&str; 25] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
];

/// The 10 FMI 2.0 functions for Model Exchange.
pub const FMI2_MODEL_EXCHANGE: [&str; 10] = [
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
];

/// The 9 FMI 2.0 functions for Co-Simulation.
pub const FMI2_CO_SIMULATION: [&str; 9] = [
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// The FMI 3.0 functions, `fmi3Functions.h` of FMI 3.0: every one of
/// them, for all three interfaces, as the standard requires of a binary
/// whatever interfaces it implements (FMI 3.0, 2.3.1). The binary exports
/// these and the FMI 2.0 functions of its interfaces, and nothing else.
pub const FMI3_FUNCTIONS: [&str; 75] = [
    // Inquire version numbers and set debug logging.
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    // Creation and destruction of instances.
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    // Enter and exit the different modes.
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    // Getting and setting variable values.
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    // Getting variable dependency information.
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    // Getting and setting the internal FMU state.
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    // Getting partial derivatives.
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    // Entering and exiting the Configuration or Reconfiguration Mode.
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    // Clock related functions.
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    // Functions for Model Exchange.
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    // Functions for Co-Simulation.
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    // Functions for Scheduled Execution.
    "fmi3ActivateModelPartition",
];

/// The shared libraries of glibc (and GCC's unwinder, which glibc's own
/// `pthread_cancel` loads) that every Linux distribution has.
const LINUX_SYSTEM_LIBRARIES: [&str; 8] = [
    "libc.so.6",
    "libm.so.6",
    "libpthread.so.0",
    "libdl.so.2",
    "librt.so.1",
    "libgcc_s.so.1",
    "ld-linux-x86-64.so.2",
    "ld-linux-aarch64.so.1",
];

/// The DLLs of Windows itself; `api-ms-win-*` API sets are Windows's too. A
/// MinGW runtime (`libgcc_s_seh-1.dll`, `libwinpthread-1.dll`) is not among
/// them: it would have to be shipped beside the FMU.
const WINDOWS_SYSTEM_LIBRARIES: [&str; 9] = [
    "kernel32.dll",
    "ntdll.dll",
    "msvcrt.dll",
    "userenv.dll",
    "ws2_32.dll",
    "advapi32.dll",
    "bcrypt.dll",
    "bcryptprimitives.dll",
    "ucrtbase.dll",
];

/// The one library a macOS binary may link: the system's libSystem.
const LIBSYSTEM: &str = "/usr/lib/libSystem.B.dylib";

/// A Mach-O symbol's name without the underscore C names get.
fn unprefixed(name: &str) -> String {
    name.strip_prefix('_').unwrap_or(name).to_string()
}

/// Inspects the binary `bytes` that is to be packed for `platform`, and
/// returns what it found, one fact a line, or every requirement it misses.
pub fn inspect(platform: &Platform, fmu: &Fmu, bytes: &[u8]) -> Result<Vec<String>, Vec<String>> {
    let mut account = Account::default();
    match platform.format {
        Format::Elf {
            architecture,
            newest_glibc,
        } => inspect_elf(bytes, fmu, architecture, newest_glibc, &mut account),
        Format::Pe => inspect_pe(bytes, fmu, &mut account),
        Format::MachOUniversal { slices } => inspect_universal(bytes, fmu, slices, &mut account),
    }
    account.into_result()
}

/// Facts found and requirements missed.
#[derive(Default)]
struct Account {
    facts: Vec<String>,
    faults: Vec<String>,
}

impl Account {
    fn fact(&mut self, fact: String) {
        self.facts.push(fact);
    }

    /// Records `fact` if `holds`, else `fault`.
    fn require(&mut self, holds: bool, fact: String, fault: String) {
        if holds {
            self.facts.push(fact);
        } else {
            self.faults.push(fault);
        }
    }

    fn fault(&mut self, fault: String) {
        self.faults.push(fault);
    }

    fn into_result(self) -> Result<Vec<String>, Vec<String>> {
        if self.faults.is_empty() {
            Ok(self.facts)
        } else {
            Err(self.faults)
        }
    }
}

/// Checks that `exported` (symbol names with the platform's prefix removed)
/// are exactly the FMI 2.0 and FMI 3.0 functions of `fmu`.
fn check_exports(exported: &BTreeSet<String>, fmu: &Fmu, what: &str, account: &mut Account) {
    let expected = fmu.exports();
    let missing: Vec<&String> = expected.difference(exported).collect();
    let extra: Vec<&String> = exported.difference(&expected).collect();
    account.require(
        missing.is_empty() && extra.is_empty(),
        format!("{what}{}", fmu.exports_fact()),
        format!(
            "{what}must export exactly the {} FMI 2.0 and {} FMI 3.0 functions of {}; it lacks \
             {} and also exports {} symbol(s){}",
            fmu.fmi2_count(),
            FMI3_FUNCTIONS.len(),
            fmu.model_identifier,
            shortened(&missing, 10),
            extra.len(),
            if extra.is_empty() {
                String::new()
            } else {
                format!(", e.g. {}", listing(&extra[..extra.len().min(5)]))
            }
        ),
    );
}

/// The names of the symbols the ELF or PE file exports; an unreadable table
/// is a fault of its own.
fn export_names<'data>(file: &impl Object<'data>, account: &mut Account) -> BTreeSet<String> {
    match file.exports() {
        Ok(exports) => exports
            .iter()
            .map(|export| String::from_utf8_lossy(export.name()).into_owned())
            .collect(),
        Err(error) => {
            account.fault(format!("has an unreadable table of exports: {error}"));
            BTreeSet::new()
        }
    }
}

/// The first `count` of `items` as [`listing`] gives them, and `…` for the rest.
fn shortened<T: AsRef<str>>(items: &[T], count: usize) -> String {
    let text = listing(&items[..items.len().min(count)]);
    if items.len() > count {
        format!("{text}, … ({} in all)", items.len())
    } else {
        text
    }
}

fn listing<T: AsRef<str>>(items: &[T]) -> String {
    if items.is_empty() {
        "nothing".to_string()
    } else {
        items
            .iter()
            .map(AsRef::as_ref)
            .collect::<Vec<_>>()
            .join(", ")
    }
}

fn inspect_elf(
    bytes: &[u8],
    fmu: &Fmu,
    architecture: Architecture,
    newest_glibc: Option<(u32, u32)>,
    account: &mut Account,
) {
    let file = match ElfFile64::<object::Endianness>::parse(bytes) {
        Ok(file) => file,
        Err(error) => return account.fault(format!("is not a 64-bit ELF file: {error}")),
    };
    account.require(
        file.architecture() == architecture,
        format!("ELF shared library for {architecture:?}"),
        format!(
            "is an ELF file for {:?}, not {architecture:?}",
            file.architecture()
        ),
    );
    check_exports(&export_names(&file, account), fmu, "", account);

    match needed_libraries(&file) {
        Ok(needed) => {
            let foreign: Vec<&String> = needed
                .iter()
                .filter(|name| !LINUX_SYSTEM_LIBRARIES.contains(&name.as_str()))
                .collect();
            account.require(
                foreign.is_empty(),
                format!("links only glibc: {}", listing(&needed)),
                format!(
                    "needs {} beside glibc; an FMU's binary can only count on glibc",
                    listing(&foreign)
                ),
            );
        }
        Err(error) => account.fault(format!("has an unreadable dynamic section: {error}")),
    }

    match newest_glibc_version(&file) {
        Ok(Some(newest)) => {
            let text = format!("GLIBC_{}.{}", newest.0, newest.1);
            match newest_glibc {
                Some(limit) => account.require(
                    newest <= limit,
                    format!(
                        "needs glibc {}.{} at most (symbol version {text})",
                        newest.0, newest.1
                    ),
                    format!(
                        "needs {text}, newer than glibc {}.{} that the build targets",
                        limit.0, limit.1
                    ),
                ),
                None => account.fact(format!(
                    "needs {text} (the host's glibc: the full build targets an older one)"
                )),
            }
        }
        Ok(None) => account.fact("needs no versioned glibc symbol".to_string()),
        Err(error) => account.fault(format!("has unreadable symbol versions: {error}")),
    }

    let unstripped: Vec<&str> = file
        .sections()
        .filter_map(|section| section.name().ok())
        .filter(|name| *name == ".symtab" || name.starts_with(".debug"))
        .collect();
    account.require(
        unstripped.is_empty(),
        "stripped: no .symtab, no debug sections".to_string(),
        format!("is not stripped: it has {}", listing(&unstripped)),
    );
}

/// The `DT_NEEDED` entries of the dynamic section.
fn needed_libraries(file: &ElfFile64<object::Endianness>) -> object::Result<Vec<String>> {
    let endian = file.endian();
    let sections = file.elf_section_table();
    let Some((entries, strings_index)) = sections.dynamic(endian, file.data())? else {
        return Ok(Vec::new());
    };
    let strings = sections.strings(endian, file.data(), strings_index)?;
    let mut needed = Vec::new();
    for entry in entries {
        if entry.tag32(endian) == Some(object::elf::DT_NEEDED) {
            let name = entry.string(endian, strings)?;
            needed.push(String::from_utf8_lossy(name).into_owned());
        }
    }
    Ok(needed)
}

/// The newest `GLIBC_x.y` version among the binary's needed symbol versions.
fn newest_glibc_version(
    file: &ElfFile64<object::Endianness>,
) -> object::Result<Option<(u32, u32)>> {
    let endian = file.endian();
    let sections = file.elf_section_table();
    let Some((mut needs, strings_index)) = sections.gnu_verneed(endian, file.data())? else {
        return Ok(None);
    };
    let strings = sections.strings(endian, file.data(), strings_index)?;
    let mut newest = None;
    while let Some((_, mut versions)) = needs.next()? {
        while let Some(version) = versions.next()? {
            let name = String::from_utf8_lossy(version.name(endian, strings)?).into_owned();
            if let Some(parsed) = parse_glibc_version(&name) {
                newest = newest.max(Some(parsed));
            }
        }
    }
    Ok(newest)
}

/// `GLIBC_2.17` as `(2, 17)`; `GLIBC_2.2.5` as `(2, 2)`; other names `None`.
pub fn parse_glibc_version(name: &str) -> Option<(u32, u32)> {
    let mut parts = name.strip_prefix("GLIBC_")?.split('.');
    let major = parts.next()?.parse().ok()?;
    let minor = parts.next()?.parse().ok()?;
    Some((major, minor))
}

fn inspect_pe(bytes: &[u8], fmu: &Fmu, account: &mut Account) {
    let file = match object::read::pe::PeFile64::parse(bytes) {
        Ok(file) => file,
        Err(error) => return account.fault(format!("is not a 64-bit PE file: {error}")),
    };
    account.require(
        file.architecture() == Architecture::X86_64,
        "PE DLL for X86_64".to_string(),
        format!("is a PE file for {:?}, not X86_64", file.architecture()),
    );
    check_exports(&export_names(&file, account), fmu, "", account);

    let imported: BTreeSet<String> = file
        .imports()
        .unwrap_or_default()
        .iter()
        .map(|import| String::from_utf8_lossy(import.library()).to_ascii_lowercase())
        .collect();
    let foreign: Vec<&String> = imported
        .iter()
        .filter(|dll| {
            !(WINDOWS_SYSTEM_LIBRARIES.contains(&dll.as_str()) || dll.starts_with("api-ms-win-"))
        })
        .collect();
    let imported: Vec<&String> = imported.iter().collect();
    account.require(
        foreign.is_empty(),
        format!("imports only Windows system DLLs: {}", listing(&imported)),
        format!(
            "imports {}, which Windows does not have: it would have to be shipped beside the FMU",
            listing(&foreign)
        ),
    );
    account.require(
        file.symbols().next().is_none(),
        "stripped: no COFF symbol table".to_string(),
        "is not stripped: it has a COFF symbol table".to_string(),
    );
}

/// A universal Mach-O: one slice for each of `slices`, each with its oldest
/// macOS version.
fn inspect_universal(
    bytes: &[u8],
    fmu: &Fmu,
    slices: &[(Architecture, (u32, u32))],
    account: &mut Account,
) {
    let fat = match MachOFatFile32::parse(bytes) {
        Ok(fat) => fat,
        Err(error) => return account.fault(format!("is not a universal Mach-O file: {error}")),
    };
    let found: Vec<Architecture> = fat.arches().iter().map(FatArch::architecture).collect();
    let expected: Vec<Architecture> = slices
        .iter()
        .map(|(architecture, _)| *architecture)
        .collect();
    account.require(
        found.len() == expected.len() && expected.iter().all(|a| found.contains(a)),
        format!("universal Mach-O with {found:?}"),
        format!("is a universal Mach-O with {found:?}; it must hold {expected:?}"),
    );
    for arch in fat.arches() {
        let architecture = arch.architecture();
        let Some(&(_, oldest_macos)) = slices.iter().find(|(a, _)| *a == architecture) else {
            continue;
        };
        let what = format!("{architecture:?} ");
        match arch.data(bytes) {
            Ok(slice) => inspect_macho_slice(slice, &what, fmu, oldest_macos, account),
            Err(error) => account.fault(format!("{what}slice is out of the file: {error}")),
        }
    }
}

/// Inspects one thin Mach-O binary of a universal `platform`'s slices, as
/// the FMI 3.0 archive holds them: each slice is checked as within the
/// universal binary.
pub fn inspect_thin_macho(
    platform: &Platform,
    fmu: &Fmu,
    architecture: Architecture,
    bytes: &[u8],
) -> Result<Vec<String>, Vec<String>> {
    let mut account = Account::default();
    let Format::MachOUniversal { slices } = platform.format else {
        account.fault(format!("{} has no Mach-O slices", platform.summary));
        return account.into_result();
    };
    match slices.iter().find(|(slice, _)| *slice == architecture) {
        Some(&(_, oldest_macos)) => {
            let what = format!("{architecture:?} ");
            match object::FileKind::parse(bytes) {
                Ok(object::FileKind::MachO64) => {
                    inspect_macho_slice(bytes, &what, fmu, oldest_macos, &mut account)
                }
                kind => account.fault(format!("is not a thin 64-bit Mach-O file: {kind:?}")),
            }
            if let Ok(file) = MachOFile64::<object::Endianness>::parse(bytes) {
                account.require(
                    file.architecture() == architecture,
                    format!("Mach-O for {architecture:?}"),
                    format!(
                        "is a Mach-O file for {:?}, not {architecture:?}",
                        file.architecture()
                    ),
                );
            }
        }
        None => account.fault(format!(
            "{} has no {architecture:?} slice",
            platform.summary
        )),
    }
    account.into_result()
}

fn inspect_macho_slice(
    slice: &[u8],
    what: &str,
    fmu: &Fmu,
    oldest_macos: (u32, u32),
    account: &mut Account,
) {
    let file = match MachOFile64::<object::Endianness>::parse(slice) {
        Ok(file) => file,
        Err(error) => return account.fault(format!("{what}slice is not a Mach-O file: {error}")),
    };
    // What dyld finds: the export trie.
    match crate::macho::exports(slice) {
        Ok(trie) => {
            let exported: BTreeSet<String> =
                trie.iter().map(|export| unprefixed(&export.name)).collect();
            check_exports(&exported, fmu, &format!("{what}export trie: "), account);
        }
        Err(error) => account.fault(format!("{what}has an unreadable export trie: {error}")),
    }
    // What `nm -gU` lists: the external symbols defined in the symbol table.
    let external: BTreeSet<String> = file
        .symbols()
        .filter(|symbol| symbol.is_global() && !symbol.is_undefined())
        .filter_map(|symbol| symbol.name().ok().map(unprefixed))
        .collect();
    check_exports(&external, fmu, &format!("{what}symbol table: "), account);

    let imports = file.imports().unwrap_or_default();
    let foreign: BTreeSet<String> = imports
        .iter()
        .filter(|import| import.library() != LIBSYSTEM.as_bytes())
        .map(|import| {
            format!(
                "{} (from {})",
                String::from_utf8_lossy(import.name()),
                String::from_utf8_lossy(import.library())
            )
        })
        .collect();
    let foreign: Vec<&String> = foreign.iter().collect();
    account.require(
        foreign.is_empty(),
        format!(
            "{what}takes all of its {} undefined symbols from libSystem",
            imports.len()
        ),
        format!(
            "{what}has undefined symbols from elsewhere than libSystem: {}",
            listing(&foreign[..foreign.len().min(5)])
        ),
    );

    let commands = match load_commands(&file) {
        Ok(commands) => commands,
        Err(error) => return account.fault(format!("{what}has unreadable load commands: {error}")),
    };
    account.require(
        commands.linked == [LIBSYSTEM],
        format!("{what}links only {LIBSYSTEM}"),
        format!(
            "{what}links {}; it may link only {LIBSYSTEM}",
            listing(&commands.linked)
        ),
    );
    let neutral_name = format!("@rpath/{}.dylib", fmu.model_identifier);
    account.require(
        commands.install_name.as_deref() == Some(neutral_name.as_str()),
        format!("{what}install name {neutral_name}"),
        format!(
            "{what}has the install name {:?}; it must be {neutral_name}, which names no folder \
             of the machine it was built on",
            commands.install_name
        ),
    );
    match commands.minimum_macos {
        Some(minimum) => account.require(
            minimum <= oldest_macos,
            format!("{what}loads on macOS {}.{} and later", minimum.0, minimum.1),
            format!(
                "{what}needs macOS {}.{}; it must load on {}.{}",
                minimum.0, minimum.1, oldest_macos.0, oldest_macos.1
            ),
        ),
        None => account.fault(format!(
            "{what}states no minimum macOS version (no LC_BUILD_VERSION)"
        )),
    }
    // Private external symbols (N_PEXT) are what was made private of the
    // exports: they stay, local, in the table, as Apple's linker leaves them.
    let local_symbols = file
        .symbols()
        .filter(|symbol| symbol.is_local() && !symbol.is_undefined())
        .filter(|symbol| symbol.macho_symbol().n_type() & macho::N_PEXT == 0)
        .count();
    account.require(
        local_symbols == 0,
        format!("{what}stripped: no local symbols"),
        format!("{what}is not stripped: it has {local_symbols} local symbols"),
    );
    if file.architecture() == Architecture::Aarch64 {
        match commands.code_signature {
            Some((offset, size)) => match check_ad_hoc_signature(slice, offset, size) {
                Ok(fact) => account.fact(format!("{what}{fact}")),
                Err(fault) => account.fault(format!("{what}{fault}")),
            },
            None => account.fault(format!(
                "{what}has no code signature; macOS on arm64 loads only signed code"
            )),
        }
    }
}

/// What the load commands of one Mach-O slice say.
struct LoadCommands {
    linked: Vec<String>,
    install_name: Option<String>,
    minimum_macos: Option<(u32, u32)>,
    code_signature: Option<(usize, usize)>,
}

fn load_commands(file: &MachOFile64<object::Endianness>) -> object::Result<LoadCommands> {
    let endian = file.endian();
    let mut commands = file.macho_header().load_commands(endian, file.data(), 0)?;
    let mut found = LoadCommands {
        linked: Vec::new(),
        install_name: None,
        minimum_macos: None,
        code_signature: None,
    };
    let text = |bytes: &[u8]| String::from_utf8_lossy(bytes).into_owned();
    while let Some(command) = commands.next()? {
        match command.variant()? {
            object::read::macho::LoadCommandVariant::Dylib(dylib) => {
                found
                    .linked
                    .push(text(command.string(endian, dylib.dylib.name)?));
            }
            object::read::macho::LoadCommandVariant::IdDylib(dylib) => {
                found.install_name = Some(text(command.string(endian, dylib.dylib.name)?));
            }
            object::read::macho::LoadCommandVariant::BuildVersion(build) => {
                found.minimum_macos = Some(version_of(build.minos.get(endian)));
            }
            object::read::macho::LoadCommandVariant::VersionMin(version) => {
                found.minimum_macos = Some(version_of(version.version.get(endian)));
            }
            object::read::macho::LoadCommandVariant::LinkeditData(data)
                if command.cmd() == macho::LC_CODE_SIGNATURE =>
            {
                found.code_signature = Some((
                    data.dataoff.get(endian) as usize,
                    data.datasize.get(endian) as usize,
                ));
            }
            _ => {}
        }
    }
    Ok(found)
}

/// A Mach-O version `xxxx.yy.zz` packed as `0xXXXXYYZZ`, without the patch.
fn version_of(packed: u32) -> (u32, u32) {
    (packed >> 16, (packed >> 8) & 0xff)
}

/// Checks the embedded signature at `offset..offset + size` of `slice`: a
/// super blob whose code directory is ad hoc, hashes with SHA-256, and holds
/// the hash of every page of the file up to its code limit.
fn check_ad_hoc_signature(slice: &[u8], offset: usize, size: usize) -> Result<String, String> {
    let directory = crate::macho::code_directory(slice, offset, size)?;
    for slot in 0..directory.code_slots {
        let at = directory.hashes_at + 32 * slot;
        if crate::macho::page_hash(slice, &directory, slot)[..] != slice[at..at + 32] {
            return Err(format!(
                "has a code signature whose hash of page {slot} does not match the page"
            ));
        }
    }
    Ok(format!(
        "ad-hoc signed as \"{}\" (flags {:#x}): all {} page hashes (SHA-256) match",
        directory.identity, directory.flags, directory.code_slots
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmus::{CAR, DRIVER};

    #[test]
    fn glibc_versions_are_read_from_their_names() {
        assert_eq!(parse_glibc_version("GLIBC_2.17"), Some((2, 17)));
        assert_eq!(parse_glibc_version("GLIBC_2.2.5"), Some((2, 2)));
        assert_eq!(parse_glibc_version("GLIBC_2.34"), Some((2, 34)));
        assert_eq!(parse_glibc_version("GCC_3.0"), None);
        assert_eq!(parse_glibc_version("GLIBC_PRIVATE"), None);
        // Versions compare as numbers, not as text.
        assert!(parse_glibc_version("GLIBC_2.9") < parse_glibc_version("GLIBC_2.17"));
    }

    #[test]
    fn exports_other_than_the_fmi_functions_are_named() {
        let mut exported = CAR.exports();
        assert_eq!(exported.len(), 44 + 75, "no function is in both lists");
        let mut account = Account::default();
        check_exports(&exported, &CAR, "", &mut account);
        assert!(account.faults.is_empty(), "{:?}", account.faults);

        exported.remove("fmi2DoStep");
        exported.remove("fmi3GetAdjointDerivative");
        exported.insert("rust_begin_unwind".to_string());
        let mut account = Account::default();
        check_exports(&exported, &CAR, "x86_64 ", &mut account);
        let fault = account.into_result().expect_err("refused");
        assert!(
            fault[0].contains("lacks fmi2DoStep, fmi3GetAdjointDerivative"),
            "{fault:?}"
        );
        assert!(fault[0].contains("rust_begin_unwind"), "{fault:?}");
    }

    #[test]
    fn each_fmu_exports_its_own_functions_and_no_others() {
        // The car's set is the driver's and Model Exchange's 10 functions:
        // a binary with it is not the driver's, nor the driver's the car's.
        let mut account = Account::default();
        check_exports(&CAR.exports(), &DRIVER, "", &mut account);
        let fault = account
            .into_result()
            .expect_err("the car's exports are refused");
        assert!(fault[0].contains("also exports 10 symbol(s)"), "{fault:?}");
        assert!(fault[0].contains("SingleTrackDriver"), "{fault:?}");
        let mut account = Account::default();
        check_exports(&DRIVER.exports(), &CAR, "", &mut account);
        let fault = account
            .into_result()
            .expect_err("the driver's exports are refused");
        assert!(
            fault[0].contains("lacks fmi2CompletedIntegratorStep"),
            "{fault:?}"
        );
        let mut account = Account::default();
        check_exports(&DRIVER.exports(), &DRIVER, "", &mut account);
        assert_eq!(
            account.into_result().expect("the driver's own"),
            [DRIVER.exports_fact()]
        );
    }

    /// The FMI 2.0 archive of `fmu` the tests check: its variable
    /// (`$SINGLETRACK_FMU`, `$SINGLETRACK_DRIVER_FMU`), or what `cargo xtask
    /// fmu` wrote.
    fn packaged_archive(fmu: &Fmu) -> std::path::PathBuf {
        let workspace = crate::workspace::Workspace::locate().expect("the workspace");
        crate::package::packaged_archives(&workspace, fmu).fmi2
    }

    #[test]
    fn every_packed_binary_passes_its_checks() {
        for fmu in crate::fmus::ALL {
            every_packed_binary_of(fmu);
        }
    }

    fn every_packed_binary_of(fmu: &Fmu) {
        let archive = packaged_archive(fmu);
        let names: Vec<String> = crate::package::list_archive(&archive)
            .unwrap_or_else(|e| panic!("{e} (run `cargo xtask fmu` first)"))
            .into_iter()
            .map(|(name, ..)| name)
            .collect();
        assert!(
            names.iter().any(|name| name.starts_with("binaries/win64/")),
            "{} holds no Windows binary: it is a host-only build (`cargo xtask fmu --host`), \
             and these tests check the full build's; run `cargo xtask fmu`",
            archive.display()
        );
        let mut packed = 0;
        for platform in crate::platforms::ALL.iter() {
            let Some(folder) = platform.fmi2_folder else {
                continue;
            };
            let name = format!("binaries/{folder}/{}", platform.library_name(fmu));
            let bytes = crate::package::read_entry(&archive, &name)
                .unwrap_or_else(|e| panic!("{e} (run `cargo xtask fmu` first)"));
            let facts = inspect(platform, fmu, &bytes)
                .unwrap_or_else(|faults| panic!("{name}: {faults:#?}"));
            assert!(
                facts.iter().any(|fact| fact.contains(&fmu.exports_fact())),
                "{facts:?}"
            );
            packed += 1;
        }
        assert_eq!(packed, 3, "linux64, win64 and darwin64");
    }

    #[test]
    fn the_fmi3_archive_holds_the_same_binaries_in_fmi3s_folders() {
        for fmu in crate::fmus::ALL {
            the_same_binaries_in_fmi3s_folders(fmu);
        }
    }

    fn the_same_binaries_in_fmi3s_folders(fmu: &Fmu) {
        let workspace = crate::workspace::Workspace::locate().expect("the workspace");
        let crate::package::Archives { fmi2, fmi3 } =
            crate::package::packaged_archives(&workspace, fmu);
        let names: Vec<String> = crate::package::list_archive(&fmi3)
            .unwrap_or_else(|e| panic!("{e} (run `cargo xtask fmu` first)"))
            .into_iter()
            .map(|(name, ..)| name)
            .filter(|name| name.starts_with("binaries/"))
            .collect();
        assert!(
            names
                .iter()
                .any(|name| name.starts_with("binaries/x86_64-windows/")),
            "{} holds no Windows binary: it is a host-only build; run `cargo xtask fmu`",
            fmi3.display()
        );
        let mut expected = Vec::new();
        for platform in crate::platforms::ALL.iter() {
            let fmi2_binary = platform.fmi2_folder.map(|folder| {
                let name = format!("binaries/{folder}/{}", platform.library_name(fmu));
                crate::package::read_entry(&fmi2, &name).expect("the FMI 2.0 binary")
            });
            for folder in platform.fmi3_folders() {
                let name = format!("binaries/{folder}/{}", platform.library_name(fmu));
                let bytes = crate::package::read_entry(&fmi3, &name)
                    .unwrap_or_else(|e| panic!("{e} (run `cargo xtask fmu` first)"));
                let facts = match platform.format {
                    Format::MachOUniversal { .. } => {
                        let architecture = match folder {
                            "x86_64-darwin" => Architecture::X86_64,
                            _ => Architecture::Aarch64,
                        };
                        // The slice of the FMI 2.0 archive's universal binary, byte for byte.
                        let universal = fmi2_binary.as_deref().expect("darwin64");
                        let fat = MachOFatFile32::parse(universal).expect("universal");
                        let slice = fat
                            .arches()
                            .iter()
                            .find(|arch| arch.architecture() == architecture)
                            .and_then(|arch| arch.data(universal).ok())
                            .expect("the slice");
                        assert!(slice == bytes.as_slice(), "{name} is the darwin64 slice");
                        inspect_thin_macho(platform, fmu, architecture, &bytes)
                    }
                    _ => {
                        if let Some(fmi2_binary) = &fmi2_binary {
                            assert!(*fmi2_binary == bytes, "{name} is the FMI 2.0 binary");
                        }
                        inspect(platform, fmu, &bytes)
                    }
                };
                let facts = facts.unwrap_or_else(|faults| panic!("{name}: {faults:#?}"));
                assert!(
                    facts.iter().any(|fact| fact.contains(&fmu.exports_fact())),
                    "{name}: {facts:?}"
                );
                expected.push(name);
            }
        }
        expected.sort();
        let mut names = names;
        names.sort();
        assert_eq!(
            names, expected,
            "exactly one binary per FMI 3.0 platform folder"
        );
    }

    #[test]
    fn a_binary_of_another_format_is_refused() {
        let archive = packaged_archive(&CAR);
        let linux = crate::package::read_entry(&archive, "binaries/linux64/SingleTrack.so")
            .expect("the Linux binary (run `cargo xtask fmu` first)");
        let [_, windows, macos, aarch64] = &crate::platforms::ALL;
        for platform in [windows, macos, aarch64] {
            let faults = inspect(platform, &CAR, &linux).expect_err("the wrong format");
            assert!(!faults.is_empty());
        }
        let faults = inspect(aarch64, &CAR, &linux).expect_err("x86_64, not aarch64");
        assert!(faults[0].contains("not Aarch64"), "{faults:?}");
    }

    #[test]
    fn macho_versions_unpack_major_and_minor() {
        assert_eq!(version_of(0x000a_0d00), (10, 13));
        assert_eq!(version_of(0x000b_0000), (11, 0));
        assert_eq!(version_of(0x000f_0102), (15, 1));
    }
}
