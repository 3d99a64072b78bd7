//! `cargo xtask fmu`: builds the crate of each FMU of the workspace
//! ([`crate::fmus`]) in release mode and packs its two archives from the
//! same binaries. The FMI 2.0 one holds exactly the model description (byte
//! for byte), the shared libraries, the generated documentation and, if the
//! FMU has one, the icon `model.png`; the FMI 3.0 one the FMI 3.0 model
//! description translated from it, the same libraries in FMI 3.0's platform
//! folders, the documentation under FMI 3.0's title, and (with an icon)
//! `terminalsAndIcons/` with the terminals and the icon.

use std::fs::{self, File};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use object::read::macho::{FatArch, MachOFatFile32};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipArchive, ZipWriter};

use crate::binaries;
use crate::cross_build;
use crate::docs;
use crate::fmus::{self, CAR, Fmu};
use crate::model_description::{ModelDescription, fmi3_model_description};
use crate::platforms::{self, Format, Platform};
use crate::process;
use crate::terminals;
use crate::workspace::Workspace;

/// Where [`package_fmu`] writes the car's FMI 2.0 archive.
pub fn archive_path(workspace: &Workspace) -> Result<PathBuf, String> {
    Ok(workspace.fmu_archive(CAR.model_identifier))
}

/// The archives of `fmu` that the tests check: those its variables name
/// (`$SINGLETRACK_FMU`, `$SINGLETRACK_DRIVER_FMU3`, ...), or where
/// `cargo xtask fmu` writes them.
#[cfg(test)]
pub fn packaged_archives(workspace: &Workspace, fmu: &Fmu) -> Archives {
    let path = |variable: &str, default: PathBuf| {
        std::env::var_os(variable)
            .map(PathBuf::from)
            .unwrap_or(default)
    };
    Archives {
        fmi2: path(
            fmu.fmi2_variable,
            workspace.fmu_archive(fmu.model_identifier),
        ),
        fmi3: path(
            fmu.fmi3_variable,
            workspace.fmu3_archive(fmu.model_identifier),
        ),
    }
}

/// One file of the archive.
pub struct Entry {
    pub name: String,
    pub bytes: Vec<u8>,
    /// Unix permission bits, so that unpacked files get sensible modes.
    pub mode: u32,
}

/// Which platforms `cargo xtask fmu` builds.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Selection {
    /// Every platform of [`platforms::ALL`].
    All,
    /// The machine's own platform alone, built by plain cargo: the quick
    /// edit-build-test loop.
    Host,
}

impl Selection {
    pub fn platforms(self) -> Result<Vec<&'static Platform>, String> {
        match self {
            Selection::All => Ok(platforms::ALL.iter().collect()),
            Selection::Host => Ok(vec![platforms::host()?]),
        }
    }
}

/// The two archives `cargo xtask fmu` writes.
#[derive(Clone, Debug)]
pub struct Archives {
    /// The FMI 2.0 FMU, `target/fmu/SingleTrack.fmu` for the car.
    pub fmi2: PathBuf,
    /// The FMI 3.0 FMU, `target/fmu/SingleTrack-fmi3.fmu` for the car.
    pub fmi3: PathBuf,
}

/// The compile-time variable that pins the FMU's integrator to one pair
/// (`singletrack::solver::Method::PINNED`), for the bench's builds alone.
pub const PAIR_VARIABLE: &str = "SINGLETRACK_PAIR";

/// Builds the library of every FMU of the workspace ([`fmus::ALL`]) for
/// every platform of `selection`, checks each binary, writes the two
/// archives of each FMU from the same binaries (and, beside the FMI 2.0
/// ones, the binaries FMI 2.0 has no folder for), prints what they hold, and
/// returns their paths in the order of [`fmus::ALL`].
pub fn package_fmu(
    workspace: &Workspace,
    selection: Selection,
) -> Result<[Archives; fmus::ALL.len()], String> {
    if let Some(pair) = std::env::var_os(PAIR_VARIABLE) {
        return Err(format!(
            "{PAIR_VARIABLE} is set (to {}), which would pin the integrator's pair in the \
             packaged FMUs; unset it to package them (the bench sets it only for its own builds)",
            pair.to_string_lossy()
        ));
    }
    let platforms = selection.platforms()?;
    cross_build::install_tools(workspace, &platforms)?;
    // Read first, so that a broken model description fails before the builds.
    let mut sources = Vec::new();
    for fmu in fmus::ALL {
        sources.push(Source::read(workspace, fmu)?);
    }
    let libraries = cross_build::build(workspace, &platforms, &fmus::ALL)?;
    let mut packed = Vec::new();
    for (index, (fmu, source)) in fmus::ALL.iter().zip(&sources).enumerate() {
        let of_fmu: Vec<&PathBuf> = libraries
            .iter()
            .map(|of_platform| &of_platform[index])
            .collect();
        packed.push(pack(workspace, fmu, source, &platforms, &of_fmu)?);
    }
    packed
        .try_into()
        .map_err(|_| "one pair of archives per FMU".to_string())
}

/// The model description of an FMU as packed: the FMI 2.0 source stamped
/// with the generation date, and its FMI 3.0 translation.
struct Source {
    description: ModelDescription,
    fmi2_xml: Vec<u8>,
    fmi3_xml: String,
}

impl Source {
    fn read(workspace: &Workspace, fmu: &Fmu) -> Result<Source, String> {
        let xml_path = workspace.fmu_model_description(fmu);
        let xml = read(&xml_path)?;
        let description = parse_model_description(&xml_path, &xml)?;
        let model_identifier = model_identifier(&description)?;
        if model_identifier != fmu.model_identifier {
            return Err(format!(
                "{}: modelIdentifier \"{model_identifier}\" is not {}, the name its binaries \
                 are built and packed under (xtask/src/fmus.rs)",
                xml_path.display(),
                fmu.model_identifier
            ));
        }
        let fmi2_xml = match generation_time(workspace)? {
            Some(seconds) => with_generation_date(&xml, seconds)?,
            None => {
                println!(
                    "note: no SOURCE_DATE_EPOCH and no git commit: {} is packed without \
                     generationDateAndTime",
                    xml_path.display()
                );
                xml
            }
        };
        // Translated from the stamped source, so that both carry the same date.
        let fmi3_xml = fmi3_model_description(&parse_model_description(&xml_path, &fmi2_xml)?)
            .map_err(|error| {
                format!(
                    "the FMI 3.0 model description of {} cannot be written: {error}",
                    fmu.model_identifier
                )
            })?;
        Ok(Source {
            description,
            fmi2_xml,
            fmi3_xml,
        })
    }
}

/// Checks the binaries `libraries` of `fmu` (one per platform of
/// `platforms`), writes its two archives and prints what they hold.
fn pack(
    workspace: &Workspace,
    fmu: &Fmu,
    source: &Source,
    platforms: &[&Platform],
    libraries: &[&PathBuf],
) -> Result<Archives, String> {
    let description = &source.description;
    let documentation = docs::render_page(fmu.page, description).into_bytes();
    let fmi3_documentation = docs::render_page_fmi3(fmu.page, description).into_bytes();
    let mut fmi2 = vec![Entry::file("modelDescription.xml", source.fmi2_xml.clone())];
    let mut fmi3 = vec![Entry::file(
        "modelDescription.xml",
        source.fmi3_xml.clone().into_bytes(),
    )];
    let mut packed = Vec::new();
    for (platform, library) in platforms.iter().zip(libraries) {
        let bytes = read(library)?;
        let facts = binaries::inspect(platform, fmu, &bytes).map_err(|faults| {
            format!(
                "the {} binary for {} is not fit to ship:\n  - {}",
                fmu.model_identifier,
                platform.summary,
                faults.join("\n  - ")
            )
        })?;
        let mut places = Vec::new();
        for (folder, binary) in fmi3_binaries(platform, fmu, &bytes)? {
            let name = format!("binaries/{folder}/{}", platform.library_name(fmu));
            fmi3.push(Entry::binary(&name, binary));
            places.push(format!("{name} (FMI 3.0)"));
        }
        match platform.fmi2_folder {
            Some(folder) => {
                let name = format!("binaries/{folder}/{}", platform.library_name(fmu));
                fmi2.push(Entry::binary(&name, bytes));
                places.insert(0, format!("{name} (FMI 2.0)"));
            }
            None => {
                let path = workspace
                    .side_binaries(platform.tuple)
                    .join(platform.library_name(fmu));
                write_file(&path, &bytes)?;
                places.push(format!("{} (FMI 2.0 has no folder for it)", path.display()));
            }
        }
        packed.push((platform, places, facts));
    }
    fmi2.push(Entry::file("documentation/index.html", documentation));
    fmi3.push(Entry::file("documentation/index.html", fmi3_documentation));
    if let Some(icon) = fmu.icon {
        fmi2.push(Entry::file("model.png", icon.to_vec()));
        fmi3.push(Entry::file(
            terminals::XML_PATH,
            terminals::terminals_and_icons(description)?.into_bytes(),
        ));
        fmi3.push(Entry::file(terminals::ICON_PATH, icon.to_vec()));
    }
    let archives = Archives {
        fmi2: workspace.fmu_archive(fmu.model_identifier),
        fmi3: workspace.fmu3_archive(fmu.model_identifier),
    };
    write_archive(&archives.fmi2, &fmi2)?;
    write_archive(&archives.fmi3, &fmi3)?;
    print_contents(&archives.fmi2)?;
    print_contents(&archives.fmi3)?;
    let count = match packed.len() {
        1 => "1 platform".to_string(),
        count => format!("{count} platforms"),
    };
    println!("{} for {count}:", fmu.model_identifier);
    for (platform, places, facts) in &packed {
        println!("  {}: {}", platform.summary, places.join(", "));
        for fact in facts {
            println!("    - {fact}");
        }
    }
    Ok(archives)
}

impl Entry {
    pub fn file(name: &str, bytes: Vec<u8>) -> Entry {
        Entry {
            name: name.to_string(),
            bytes,
            mode: 0o644,
        }
    }

    fn binary(name: &str, bytes: Vec<u8>) -> Entry {
        Entry {
            name: name.to_string(),
            bytes,
            mode: 0o755,
        }
    }
}

/// The binaries of the FMI 3.0 archive from the platform's checked binary
/// `bytes`, by folder: the binary itself, or, for the universal macOS
/// binary, each of its slices, whose export tries and signatures
/// [`cross_build`] already made what they must be. Each slice is checked
/// again as the thin binary it now is.
pub fn fmi3_binaries(
    platform: &Platform,
    fmu: &Fmu,
    bytes: &[u8],
) -> Result<Vec<(&'static str, Vec<u8>)>, String> {
    let Format::MachOUniversal { .. } = platform.format else {
        return Ok(vec![(platform.tuple, bytes.to_vec())]);
    };
    let fat = MachOFatFile32::parse(bytes).map_err(|error| {
        format!(
            "the binary for {} is no universal Mach-O: {error}",
            platform.summary
        )
    })?;
    let mut binaries = Vec::new();
    for arch in fat.arches() {
        let architecture = arch.architecture();
        let folder = platforms::darwin_tuple(architecture).ok_or_else(|| {
            format!(
                "the macOS binary has a slice for {architecture:?}, which FMI 3.0 has no folder for"
            )
        })?;
        let slice = arch
            .data(bytes)
            .map_err(|error| format!("the {architecture:?} slice is out of the file: {error}"))?;
        binaries::inspect_thin_macho(platform, fmu, architecture, slice).map_err(|faults| {
            format!(
                "the {architecture:?} slice for binaries/{folder} is not fit to ship:\n  - {}",
                faults.join("\n  - ")
            )
        })?;
        binaries.push((folder, slice.to_vec()));
    }
    let expected = platform.fmi3_folders();
    let found: Vec<&str> = binaries.iter().map(|(folder, _)| *folder).collect();
    if found != expected {
        return Err(format!(
            "the macOS binary's slices go to {found:?}; FMI 3.0 needs {expected:?}"
        ));
    }
    Ok(binaries)
}

/// Writes `bytes` to `path`, creating its folder first.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), String> {
    if let Some(folder) = path.parent() {
        fs::create_dir_all(folder)
            .map_err(|error| format!("could not create {}: {error}", folder.display()))?;
    }
    fs::write(path, bytes).map_err(|error| format!("could not write {}: {error}", path.display()))
}

/// When the packed sources were made, in seconds since 1970: the usual
/// `SOURCE_DATE_EPOCH` if set, else the time of the checked-out commit, so
/// that the same commit always packs the same bytes.
fn generation_time(workspace: &Workspace) -> Result<Option<i64>, String> {
    if let Some(epoch) = std::env::var_os("SOURCE_DATE_EPOCH") {
        let epoch = epoch.to_string_lossy();
        return epoch.trim().parse().map(Some).map_err(|_| {
            format!("SOURCE_DATE_EPOCH=\"{epoch}\" is not a whole number of seconds since 1970")
        });
    }
    let mut git = std::process::Command::new("git");
    git.args(["log", "-1", "--format=%ct"])
        .current_dir(workspace.root());
    Ok(process::capture(&mut git)
        .ok()
        .filter(|output| output.status.success())
        .and_then(|output| String::from_utf8_lossy(&output.stdout).trim().parse().ok()))
}

/// The model description with `generationDateAndTime` (FMI 2.0, 2.2.1) set to
/// `seconds` after 1970, in UTC, as the root element's first attribute.
fn with_generation_date(xml: &[u8], seconds: i64) -> Result<Vec<u8>, String> {
    const ROOT: &[u8] = b"<fmiModelDescription";
    let at = xml
        .windows(ROOT.len())
        .position(|window| window == ROOT)
        .ok_or("modelDescription.xml has no <fmiModelDescription element")?
        + ROOT.len();
    let attribute = format!("\n  generationDateAndTime=\"{}\"", utc_date_time(seconds));
    Ok([&xml[..at], attribute.as_bytes(), &xml[at..]].concat())
}

/// `seconds` after 1970-01-01T00:00:00Z as an XML Schema dateTime in UTC,
/// e.g. `2026-12-17T12:16:58Z`: the civil date from the day count of
/// H. Hinnant's `civil_from_days`.
fn utc_date_time(seconds: i64) -> String {
    let (days, second_of_day) = (seconds.div_euclid(86_400), seconds.rem_euclid(86_400));
    let shifted = days + 719_468; // days since 0000-03-01
    let era = shifted.div_euclid(146_097);
    let day_of_era = shifted.rem_euclid(146_097);
    let year_of_era =
        (day_of_era - day_of_era / 1460 + day_of_era / 36_524 - day_of_era / 146_096) / 365;
    let day_of_year = day_of_era - (365 * year_of_era + year_of_era / 4 - year_of_era / 100);
    let month_from_march = (5 * day_of_year + 2) / 153;
    let day = day_of_year - (153 * month_from_march + 2) / 5 + 1;
    let month = if month_from_march < 10 {
        month_from_march + 3
    } else {
        month_from_march - 9
    };
    let year = year_of_era + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        second_of_day / 3600,
        second_of_day / 60 % 60,
        second_of_day % 60
    )
}

fn parse_model_description(path: &Path, xml: &[u8]) -> Result<ModelDescription, String> {
    let text = std::str::from_utf8(xml)
        .map_err(|error| format!("{} is not UTF-8 text: {error}", path.display()))?;
    ModelDescription::parse(text).map_err(|error| format!("{}: {error}", path.display()))
}

/// The name of the shared library and of the archive. FMI requires it to be
/// usable as a file name, which a path separator would break.
fn model_identifier(description: &ModelDescription) -> Result<&str, String> {
    let co_simulation = description.co_simulation.as_ref().ok_or(
        "modelDescription.xml has no <CoSimulation> element; the FMU is a Co-Simulation FMU \
         and needs one with a modelIdentifier",
    )?;
    let identifier = co_simulation.model_identifier.as_str();
    let is_file_name = !identifier.is_empty()
        && identifier
            .chars()
            .all(|character| character.is_ascii_alphanumeric() || character == '_');
    if is_file_name {
        Ok(identifier)
    } else {
        Err(format!(
            "modelIdentifier \"{identifier}\" is not a valid C identifier, which FMI requires \
             (it names the shared library and prefixes its functions)"
        ))
    }
}

/// The bytes of the file at `path`, or an error that names it.
pub fn read(path: &Path) -> Result<Vec<u8>, String> {
    fs::read(path).map_err(|error| format!("could not read {}: {error}", path.display()))
}

/// Writes the archive next to its final path and renames it into place, so a
/// failed run never leaves a truncated FMU for the tests to load.
pub fn write_archive(path: &Path, entries: &[Entry]) -> Result<(), String> {
    if let Some(folder) = path.parent() {
        fs::create_dir_all(folder)
            .map_err(|error| format!("could not create {}: {error}", folder.display()))?;
    }
    let partial = path.with_extension("fmu.partial");
    let result = write_zip(&partial, entries).and_then(|()| {
        fs::rename(&partial, path).map_err(|error| {
            format!(
                "could not move {} to {}: {error}",
                partial.display(),
                path.display()
            )
        })
    });
    if result.is_err() {
        let _ = fs::remove_file(&partial);
    }
    result
}

fn write_zip(path: &Path, entries: &[Entry]) -> Result<(), String> {
    let context = |error: &dyn std::fmt::Display| format!("writing {}: {error}", path.display());
    let file = File::create(path).map_err(|error| context(&error))?;
    let mut zip = ZipWriter::new(file);
    for entry in entries {
        // A fixed timestamp makes the archive depend on its contents only.
        let options = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .last_modified_time(DateTime::default())
            .unix_permissions(entry.mode);
        zip.start_file(entry.name.as_str(), options)
            .map_err(|error| context(&error))?;
        zip.write_all(&entry.bytes)
            .map_err(|error| context(&error))?;
    }
    zip.finish().map_err(|error| context(&error))?;
    Ok(())
}

/// Lists the archive as written, read back from disk.
fn print_contents(path: &Path) -> Result<(), String> {
    let listing = list_archive(path)?;
    let total = fs::metadata(path)
        .map(|metadata| metadata.len())
        .map_err(|error| format!("could not stat {}: {error}", path.display()))?;
    println!("wrote {} ({total} bytes)", path.display());
    println!("{:>10}  {:>10}  name", "size", "packed");
    for (name, size, packed) in listing {
        println!("{size:>10}  {packed:>10}  {name}");
    }
    Ok(())
}

/// The bytes of the entry `name` of the zip archive at `path`.
pub fn read_entry(path: &Path, name: &str) -> Result<Vec<u8>, String> {
    let context =
        |error: &dyn std::fmt::Display| format!("reading {name} of {}: {error}", path.display());
    let file = File::open(path).map_err(|error| context(&error))?;
    let mut archive = ZipArchive::new(file).map_err(|error| context(&error))?;
    let mut entry = archive.by_name(name).map_err(|error| context(&error))?;
    let mut bytes = Vec::new();
    entry
        .read_to_end(&mut bytes)
        .map_err(|error| context(&error))?;
    Ok(bytes)
}

/// Name, size and compressed size of every entry of a zip archive.
pub fn list_archive(path: &Path) -> Result<Vec<(String, u64, u64)>, String> {
    let context = |error: &dyn std::fmt::Display| format!("reading {}: {error}", path.display());
    let file = File::open(path).map_err(|error| context(&error))?;
    let mut archive = ZipArchive::new(file).map_err(|error| context(&error))?;
    let mut listing = Vec::with_capacity(archive.len());
    for index in 0..archive.len() {
        let entry = archive.by_index(index).map_err(|error| context(&error))?;
        listing.push((
            entry.name().to_string(),
            entry.size(),
            entry.compressed_size(),
        ));
    }
    Ok(listing)
}

#[cfg(test)]
mod tests {
    use super::{utc_date_time, with_generation_date};

    #[test]
    fn dates_are_utc_civil_dates() {
        // Expected values from Python's datetime.fromtimestamp(t, timezone.utc).
        for (seconds, expected) in [
            (0, "1970-01-01T00:00:00Z"),
            (951_782_400, "2000-02-29T00:00:00Z"),
            (1_798_069_018, "2026-12-23T23:36:58Z"),
            (4_107_542_399, "2100-02-28T23:59:59Z"),
            (-1, "1969-12-31T23:59:59Z"),
        ] {
            assert_eq!(utc_date_time(seconds), expected, "{seconds}");
        }
    }

    #[test]
    fn the_generation_date_is_the_root_elements_first_attribute() {
        let xml = b"<?xml version=\"1.0\"?>\n<fmiModelDescription\n  fmiVersion=\"2.0\"/>\n";
        let stamped = with_generation_date(xml, 0).expect("a root element");
        assert_eq!(
            String::from_utf8(stamped).expect("UTF-8"),
            "<?xml version=\"1.0\"?>\n<fmiModelDescription\n  generationDateAndTime=\
             \"1970-01-01T00:00:00Z\"\n  fmiVersion=\"2.0\"/>\n"
        );
        assert!(with_generation_date(b"<other/>", 0).is_err());
    }

    use super::*;

    /// A folder of its own for each test, as tests run in parallel.
    fn scratch_folder(test: &str) -> PathBuf {
        std::env::temp_dir().join(format!("xtask-{test}-{}", std::process::id()))
    }

    fn sample_entries() -> Vec<Entry> {
        vec![
            Entry {
                name: "modelDescription.xml".into(),
                bytes: b"<?xml version=\"1.0\"?>\n<fmiModelDescription/>\r\n".to_vec(),
                mode: 0o644,
            },
            Entry {
                name: "binaries/linux64/M.so".into(),
                bytes: vec![0x7f, b'E', b'L', b'F', 0, 1, 2, 3],
                mode: 0o755,
            },
        ]
    }

    #[test]
    fn the_archive_holds_exactly_the_entries_byte_for_byte() {
        let folder = scratch_folder("exact");
        let path = folder.join("M.fmu");
        let entries = sample_entries();
        write_archive(&path, &entries).expect("the archive is written");
        let names: Vec<String> = list_archive(&path)
            .expect("the archive is readable")
            .into_iter()
            .map(|(name, ..)| name)
            .collect();
        assert_eq!(names, ["modelDescription.xml", "binaries/linux64/M.so"]);
        for entry in &entries {
            assert_eq!(
                read_entry(&path, &entry.name).expect("readable"),
                entry.bytes
            );
        }
        assert!(!path.with_extension("fmu.partial").exists());
        let _ = fs::remove_dir_all(folder);
    }

    #[test]
    fn the_same_entries_give_the_same_archive() {
        let folder = scratch_folder("reproducible");
        let first = folder.join("first.fmu");
        let second = folder.join("second.fmu");
        write_archive(&first, &sample_entries()).expect("written");
        write_archive(&second, &sample_entries()).expect("written");
        assert_eq!(read(&first), read(&second));
        let _ = fs::remove_dir_all(folder);
    }

    #[test]
    fn the_fmi3_archive_describes_what_the_fmi2_archive_does() {
        for fmu in fmus::ALL {
            the_fmi3_archive_of(fmu);
        }
    }

    fn the_fmi3_archive_of(fmu: &Fmu) {
        let workspace = Workspace::locate().expect("the workspace");
        let archives = packaged_archives(&workspace, fmu);
        let entry = |archive: &Path, name: &str| {
            read_entry(archive, name)
                .unwrap_or_else(|e| panic!("{e} (run `cargo xtask fmu` first)"))
        };
        let fmi2_xml = entry(&archives.fmi2, "modelDescription.xml");
        let fmi2 = ModelDescription::parse(std::str::from_utf8(&fmi2_xml).expect("UTF-8"))
            .expect("the FMI 2.0 model description parses");
        let fmi3_xml = entry(&archives.fmi3, "modelDescription.xml");
        assert!(
            fmi3_xml
                == fmi3_model_description(&fmi2)
                    .expect("translates")
                    .into_bytes(),
            "the FMI 3.0 model description is the translation of the FMI 2.0 archive's, byte for byte"
        );
        assert!(
            String::from_utf8_lossy(&fmi3_xml).contains("generationDateAndTime=")
                == fmi2.generation_date_and_time.is_some(),
            "both carry the generation date, or neither"
        );
        if let Some(icon) = fmu.icon {
            assert_eq!(
                entry(&archives.fmi3, terminals::XML_PATH),
                terminals::terminals_and_icons(&fmi2)
                    .expect("the terminals' members exist")
                    .into_bytes()
            );
            assert!(entry(&archives.fmi3, terminals::ICON_PATH) == icon);
            assert!(entry(&archives.fmi2, "model.png") == icon);
        }
        assert!(
            entry(&archives.fmi3, "documentation/index.html")
                == docs::render_page_fmi3(fmu.page, &fmi2).into_bytes(),
            "the FMI 3.0 archive's page is that of its source"
        );
        assert!(
            entry(&archives.fmi2, "documentation/index.html")
                == docs::render_page(fmu.page, &fmi2).into_bytes(),
            "the FMI 2.0 archive's page is that of its model description"
        );
        let source = read(&workspace.fmu_model_description(fmu)).expect("the source");
        assert!(
            fmi2_xml.ends_with(&source[source.len() - 200..]),
            "the FMI 2.0 model description is {} (stamped with its date)",
            fmu.model_description
        );
        let names: Vec<String> = list_archive(&archives.fmi3)
            .expect("readable")
            .into_iter()
            .map(|(name, ..)| name)
            .filter(|name| !name.starts_with("binaries/"))
            .collect();
        let mut expected = vec!["modelDescription.xml", "documentation/index.html"];
        if fmu.icon.is_some() {
            expected.extend([terminals::XML_PATH, terminals::ICON_PATH]);
        }
        assert_eq!(
            names, expected,
            "and nothing else but binaries (model.png is FMI 2.0's icon)"
        );
    }

    #[test]
    fn a_model_identifier_with_a_path_separator_is_refused() {
        let xml = r#"<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{0}">
            <CoSimulation modelIdentifier="../M"/></fmiModelDescription>"#;
        let description = ModelDescription::parse(xml).expect("parses");
        let error = model_identifier(&description).expect_err("refused");
        assert!(error.contains("../M"), "{error}");
    }
}
