//! What the benchmarks through the C ABI share: an instance made in-process.

use std::ffi::CString;
use std::ptr::{null, null_mut};

use singletrack::fmi2::exports::fmi2Instantiate;
use singletrack::fmi2::types::*;
use singletrack::interface::GUID;

/// A new instance of interface `fmu_type`, without a logger.
pub fn instantiate(fmu_type: fmi2Type) -> fmi2Component {
    let callbacks = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    };
    let guid = CString::new(GUID).unwrap();
    // SAFETY: valid strings and callbacks, which fmi2Instantiate copies; the
    // caller frees the instance.
    let c = unsafe {
        fmi2Instantiate(
            c"bench".as_ptr(),
            fmu_type,
            guid.as_ptr(),
            null(),
            &callbacks,
            fmi2False,
            fmi2False,
        )
    };
    assert!(!c.is_null(), "fmi2Instantiate returned null");
    c
}
