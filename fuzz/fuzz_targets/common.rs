//! What both fuzz targets share: the FMU crate linked in-process (so that
//! libFuzzer sees its coverage) and called through its C ABI as the test
//! kit's `Api::linked` resolves it, instances with the kit's recording
//! logger, and the invariants every call must keep.

// Each target compiles this module and uses a different part of it.
#![allow(dead_code)]

use std::ptr::null_mut;

// Every Real's value reference, as the kit's call model reads them from the
// same linked FMU's model description.
pub use fmu_test_kit::call_sequence::real_vrs;
use fmu_test_kit::{
    Api, Fmu, Instance, ModelDescription, STATUSES, fmi2CoSimulation, fmi2Error,
    fmi2LastSuccessfulTime, fmi2OK, fmi2Status,
};
use std::ffi::c_int;

// The exported functions that `Api::linked` resolves by name are the FMU crate's.
use singletrack as _;

/// The FMU crate linked into this fuzz target.
pub fn fmu() -> &'static Fmu {
    fmu_test_kit::package::linked()
}

pub fn api() -> &'static Api {
    &fmu().api
}

pub fn model() -> &'static ModelDescription {
    &fmu().model
}

/// Panics unless `status` is one of the six values of `fmi2Status`.
pub fn assert_valid(status: fmi2Status) {
    assert!(STATUSES.contains(&status), "{status} is no fmi2Status");
}

/// An instance of this FMU's GUID for `fmu_type`, `fmi2ModelExchange` or
/// `fmi2CoSimulation`.
pub fn instance(fmu_type: c_int, logging_on: bool) -> Instance {
    Instance::of(fmu(), "fuzz", fmu_type, &model().guid, logging_on)
        .unwrap_or_else(|log| panic!("fmi2Instantiate: {log:?}"))
}

/// A Co-Simulation instance initialised with the default experiment, at t = 0.
pub fn initialized() -> Instance {
    let fmu = instance(fmi2CoSimulation, false);
    assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
    assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
    assert_eq!(fmu.exit_initialization_mode(), fmi2OK);
    fmu
}

/// The checks every call's answer must pass.
pub trait Invariants {
    /// Panics unless `status` is valid and, if it is `fmi2Error`, a message
    /// with status `fmi2Error` was logged since the log was last cleared.
    fn check(&self, call: &dyn std::fmt::Debug, status: fmi2Status);

    /// `fmi2GetReal` of every Real; panics if it returns `fmi2OK` with a
    /// non-finite value.
    fn assert_reals_finite_if_ok(&self) -> fmi2Status;

    /// The FMU's time, if `fmi2GetRealStatus(fmi2LastSuccessfulTime)` tells it.
    fn time(&self) -> Option<f64>;

    /// A new FMU state of this instance, serialized.
    fn serialized_state(&self) -> Vec<u8>;
}

impl Invariants for Instance {
    fn check(&self, call: &dyn std::fmt::Debug, status: fmi2Status) {
        assert_valid(status);
        if status == fmi2Error {
            assert!(
                self.log.has_error(),
                "{call:?} returned fmi2Error without an fmi2Error message; log {:?}",
                self.log.messages()
            );
        }
    }

    fn assert_reals_finite_if_ok(&self) -> fmi2Status {
        self.log.clear();
        let (status, values) = self.get_reals(real_vrs());
        self.check(&"fmi2GetReal of every Real", status);
        if status == fmi2OK {
            for (vr, value) in real_vrs().iter().zip(&values) {
                let name = &model()
                    .variables
                    .iter()
                    .find(|v| v.value_reference == *vr)
                    .expect("a variable of the description")
                    .name;
                assert!(
                    value.is_finite(),
                    "fmi2GetReal gave {name} = {value} with fmi2OK"
                );
            }
        }
        status
    }

    fn time(&self) -> Option<f64> {
        let mut t = f64::NAN;
        // SAFETY: a live instance and a place for the time.
        let status =
            unsafe { (self.api.fmi2GetRealStatus)(self.c, fmi2LastSuccessfulTime, &mut t) };
        assert_valid(status);
        (status == fmi2OK).then(|| {
            assert!(t.is_finite(), "fmi2LastSuccessfulTime = {t}");
            t
        })
    }

    fn serialized_state(&self) -> Vec<u8> {
        let (status, mut state) = self.get_state();
        assert_eq!(status, fmi2OK);
        let (status, bytes) = self.serialize(state);
        assert_eq!(status, fmi2OK);
        assert_eq!(self.free_state(&mut state), fmi2OK);
        assert_eq!(state, null_mut());
        bytes
    }
}
