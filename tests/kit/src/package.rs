//! The FMU under test: the packaged archive's binary, loaded by its symbols,
//! with the archive's own model description; or, for the in-process fuzz
//! targets, the FMU crate linked into the program with the repository's
//! model description.
//!
//! The FMI 2.0 archive is `$SINGLETRACK_FMU`, or else
//! `target/fmu/SingleTrack.fmu`; the FMI 3.0 archive `$SINGLETRACK_FMU3`, or
//! else `target/fmu/SingleTrack-fmi3.fmu`; `cargo xtask fmu` builds both.
//! The binary is unpacked into the system's temporary folder, loaded, and the
//! file removed.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::c_api::Version;
use crate::fmi2::Api;
use crate::fmi3;
use crate::model_description::ModelDescription;

/// An FMU's functions, of FMI version `V` (FMI 2.0 unless said), and what its
/// model description says.
#[derive(Debug)]
pub struct Fmu<V: Version = Api> {
    pub api: V,
    pub model: ModelDescription,
}

/// The FMI 3.0 FMU.
pub type Fmu3 = Fmu<fmi3::Api>;

impl<V: Version> Fmu<V> {
    /// The FMU packed in the archive at `archive`: its binary loaded, its
    /// model description read.
    pub fn open(archive: &Path) -> Result<Fmu<V>, String> {
        let xml =
            String::from_utf8(archive_file(archive, "modelDescription.xml")?).map_err(|e| {
                format!(
                    "{}: modelDescription.xml is not UTF-8: {e}",
                    archive.display()
                )
            })?;
        let binary = archive_file(archive, V::BINARY_IN_ARCHIVE)?;
        let directory = std::env::temp_dir().join("singletrack-test-kit");
        std::fs::create_dir_all(&directory)
            .map_err(|e| format!("cannot create {}: {e}", directory.display()))?;
        // One file per process and version: test binaries may run at once.
        let version = V::NAME.replace([' ', '.'], "");
        let path = directory.join(format!("SingleTrack-{version}-{}.so", std::process::id()));
        std::fs::write(&path, binary)
            .map_err(|e| format!("cannot unpack the binary to {}: {e}", path.display()))?;
        let api = V::load(&path);
        // The loaded library stays mapped; the file is no longer needed.
        let _ = std::fs::remove_file(&path);
        let model =
            V::model_description(&xml).map_err(|e| format!("{}: {e}", archive.display()))?;
        Ok(Fmu { api: api?, model })
    }

    /// The FMU crate linked into this program, described by the repository's
    /// `modelDescription/modelDescription.xml`, from which it was built.
    #[cfg(feature = "linked")]
    pub fn linked() -> Fmu<V> {
        Fmu {
            api: V::linked(),
            model: crate::model_description::parse(include_str!(
                "../../../modelDescription/modelDescription.xml"
            )),
        }
    }
}

/// Where the packaged FMU is: `$SINGLETRACK_FMU`, else `target/fmu/SingleTrack.fmu`.
pub fn fmu_path() -> PathBuf {
    match std::env::var_os("SINGLETRACK_FMU") {
        Some(path) => PathBuf::from(path),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/fmu/SingleTrack.fmu"),
    }
}

/// Where the packaged FMI 3.0 FMU is: `$SINGLETRACK_FMU3`, else
/// `target/fmu/SingleTrack-fmi3.fmu`.
pub fn fmu3_path() -> PathBuf {
    match std::env::var_os("SINGLETRACK_FMU3") {
        Some(path) => PathBuf::from(path),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/fmu/SingleTrack-fmi3.fmu"),
    }
}

/// The entry `name` of the archive at `archive`.
pub fn archive_file(archive: &Path, name: &str) -> Result<Vec<u8>, String> {
    let file = std::fs::File::open(archive).map_err(|e| {
        format!(
            "no FMU at {}: {e}; run `cargo xtask fmu` first (or set SINGLETRACK_FMU or SINGLETRACK_FMU3)",
            archive.display()
        )
    })?;
    let mut zip = zip::ZipArchive::new(file)
        .map_err(|e| format!("{} is not a zip archive: {e}", archive.display()))?;
    let mut entry = zip
        .by_name(name)
        .map_err(|e| format!("{name} is not in {}: {e}", archive.display()))?;
    let mut bytes = Vec::new();
    entry
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot read {name} of {}: {e}", archive.display()))?;
    Ok(bytes)
}

/// The packaged FMU of [`fmu_path`], opened once per process.
pub fn packaged() -> &'static Fmu {
    static PACKAGED: OnceLock<Fmu> = OnceLock::new();
    PACKAGED.get_or_init(|| Fmu::open(&fmu_path()).unwrap_or_else(|e| panic!("{e}")))
}

/// The packaged FMI 3.0 FMU of [`fmu3_path`], opened once per process.
pub fn packaged3() -> &'static Fmu3 {
    static PACKAGED: OnceLock<Fmu3> = OnceLock::new();
    PACKAGED.get_or_init(|| Fmu::open(&fmu3_path()).unwrap_or_else(|e| panic!("{e}")))
}

/// The FMU crate linked into this program, set up once per process.
#[cfg(feature = "linked")]
pub fn linked() -> &'static Fmu {
    static LINKED: OnceLock<Fmu> = OnceLock::new();
    LINKED.get_or_init(Fmu::linked)
}

/// The FMU crate linked into this program, through its FMI 3.0 functions.
#[cfg(feature = "linked")]
pub fn linked3() -> &'static Fmu3 {
    static LINKED: OnceLock<Fmu3> = OnceLock::new();
    LINKED.get_or_init(Fmu::linked)
}

/// The packaged FMU's functions.
pub fn api() -> &'static Api {
    &packaged().api
}

/// The packaged FMU's model description.
pub fn model() -> &'static ModelDescription {
    &packaged().model
}

/// One file of the packaged FMU.
pub fn packaged_file(name: &str) -> Vec<u8> {
    archive_file(&fmu_path(), name).unwrap_or_else(|e| panic!("{e}"))
}

/// The value reference of the packaged FMU's variable called `name`.
pub fn vr(name: &str) -> u32 {
    model().variable(name).value_reference
}

/// The number of continuous states, `nx`, of the packaged model description.
pub fn nx() -> usize {
    model().derivatives.len()
}

/// The number of event indicators, `ni`, of the packaged model description.
pub fn ni() -> usize {
    model().number_of_event_indicators
}
