//! The FMUs of this workspace: what sets one apart from the other when it is
//! built, checked, documented and packed. Everything else, from the
//! platforms to the archive's layout, is the same for each, so the tasks
//! take an [`Fmu`] rather than knowing either by name.
//!
//! | FMU | crate | model description | page | interfaces |
//! |---|---|---|---|---|
//! | `SingleTrack` | `singletrack` | `modelDescription/modelDescription.xml` | docs/model.md, docs/fmu.md | FMI 2.0 ME + CS, FMI 3.0 |
//! | `SingleTrackDriver` | `singletrack-driver` | `modelDescription/SingleTrackDriver.xml` | docs/driver.md | FMI 2.0 CS, FMI 3.0 |

use std::collections::BTreeSet;

use crate::binaries::{FMI2_CO_SIMULATION, FMI2_COMMON, FMI2_MODEL_EXCHANGE, FMI3_FUNCTIONS};
use crate::docs::{self, PageText};

/// One FMU of the workspace.
pub struct Fmu {
    /// The model identifier: the binaries' name (`SingleTrack.so`), the
    /// archives' (`SingleTrack.fmu`, `SingleTrack-fmi3.fmu`) and the macOS
    /// binary's install name. The model description must say the same.
    pub model_identifier: &'static str,
    /// The cargo package whose cdylib is the binary.
    pub package: &'static str,
    /// The FMI 2.0 model description, from the workspace root: the source
    /// of the FMI 2.0 archive's file (byte for byte) and of the FMI 3.0 one
    /// (translated).
    pub model_description: &'static str,
    /// The FMI 2.0 functions the binary exports, by interface (the common
    /// functions and those of each interface it implements); it exports
    /// every FMI 3.0 function besides, as FMI 3.0 requires (2.3.1).
    pub fmi2_functions: &'static [&'static [&'static str]],
    /// The text of `documentation/index.html`.
    pub page: &'static PageText,
    /// The variables through which the tests find the packed FMI 2.0 and
    /// FMI 3.0 archives.
    pub fmi2_variable: &'static str,
    pub fmi3_variable: &'static str,
    /// `model.png` of the FMI 2.0 archive and the icon of the FMI 3.0
    /// archive's `terminalsAndIcons/`, with its terminals; `None` packs
    /// neither.
    pub icon: Option<&'static [u8]>,
}

/// The car: the single track model.
pub const CAR: Fmu = Fmu {
    model_identifier: "SingleTrack",
    package: "singletrack",
    model_description: "modelDescription/modelDescription.xml",
    fmi2_functions: &[&FMI2_COMMON, &FMI2_MODEL_EXCHANGE, &FMI2_CO_SIMULATION],
    page: &docs::CAR_PAGE,
    fmi2_variable: "SINGLETRACK_FMU",
    fmi3_variable: "SINGLETRACK_FMU3",
    icon: Some(docs::MODEL_ICON),
};

/// The driver: a path follower that steers, accelerates, brakes and shifts
/// the car (docs/driver.md). Co-Simulation only.
pub const DRIVER: Fmu = Fmu {
    model_identifier: "SingleTrackDriver",
    package: "singletrack-driver",
    model_description: "modelDescription/SingleTrackDriver.xml",
    fmi2_functions: &[&FMI2_COMMON, &FMI2_CO_SIMULATION],
    page: &docs::DRIVER_PAGE,
    fmi2_variable: "SINGLETRACK_DRIVER_FMU",
    fmi3_variable: "SINGLETRACK_DRIVER_FMU3",
    icon: None,
};

/// Every FMU, in the order they are built and packed.
pub const ALL: [&Fmu; 2] = [&CAR, &DRIVER];

impl Fmu {
    /// Every function the binary exports: its FMI 2.0 functions and the 75
    /// of FMI 3.0, without a platform's prefix.
    pub fn exports(&self) -> BTreeSet<String> {
        self.fmi2_functions
            .iter()
            .flat_map(|group| group.iter())
            .chain(&FMI3_FUNCTIONS)
            .map(|name| name.to_string())
            .collect()
    }

    /// How many FMI 2.0 functions the binary exports.
    pub fn fmi2_count(&self) -> usize {
        self.fmi2_functions.iter().map(|group| group.len()).sum()
    }

    /// Whether the Mach-O symbol `name` (with its underscore) is one that
    /// the binary exports.
    pub fn exports_symbol(&self, name: &str) -> bool {
        let name = name.strip_prefix('_').unwrap_or(name);
        self.fmi2_functions
            .iter()
            .any(|group| group.contains(&name))
            || FMI3_FUNCTIONS.contains(&name)
    }

    /// The fact the binary checks report when the exports are right.
    pub fn exports_fact(&self) -> String {
        format!(
            "exports exactly the {} FMI 2.0 and the {} FMI 3.0 functions of {}",
            self.fmi2_count(),
            FMI3_FUNCTIONS.len(),
            self.model_identifier
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_car_exports_every_fmi2_function_and_the_driver_those_of_co_simulation() {
        // fmi2Functions.h: 25 common functions, 10 of Model Exchange, 9 of
        // Co-Simulation.
        assert_eq!(CAR.fmi2_count(), 25 + 10 + 9);
        assert_eq!(DRIVER.fmi2_count(), 25 + 9);
        assert_eq!(CAR.exports().len(), 44 + 75, "no function in two lists");
        assert_eq!(DRIVER.exports().len(), 34 + 75);
        assert!(DRIVER.exports_symbol("_fmi2DoStep"));
        assert!(!DRIVER.exports_symbol("_fmi2GetDerivatives"));
        assert!(CAR.exports_symbol("_fmi2GetDerivatives"));
        assert!(DRIVER.exports_symbol("fmi3GetContinuousStateDerivatives"));
    }

    #[test]
    fn the_fmus_have_names_and_files_of_their_own() {
        let identifiers: BTreeSet<&str> = ALL.iter().map(|fmu| fmu.model_identifier).collect();
        let packages: BTreeSet<&str> = ALL.iter().map(|fmu| fmu.package).collect();
        let descriptions: BTreeSet<&str> = ALL.iter().map(|fmu| fmu.model_description).collect();
        assert_eq!(identifiers.len(), ALL.len());
        assert_eq!(packages.len(), ALL.len());
        assert_eq!(descriptions.len(), ALL.len());
    }
}
