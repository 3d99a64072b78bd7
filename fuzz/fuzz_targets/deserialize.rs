//! Arbitrary bytes given to `fmi2DeSerializeFMUstate` of a live instance.
//!
//! The first byte of the input chooses what the rest is:
//!
//! - even: the bytes themselves;
//! - odd: edits to a real serialized state, `(offset low, offset high, byte)`
//!   triples that overwrite bytes of it, and, if bit 1 of the first byte is
//!   set, the CRC-32 at its end recomputed afterwards (the layout is in
//!   `src/core/snapshot.rs`), so that the checks behind the checksum are
//!   fuzzed too.
//!
//! Refused bytes must give `fmi2Error` with a message and no state. Accepted
//! bytes must give a state that `fmi2SetFMUstate` takes, after which every
//! call keeps the invariants: valid statuses, every `fmi2Error` logged, and
//! `fmi2GetReal` with `fmi2OK` only with finite values, also after a step.

#![no_main]

mod common;

use std::ptr::null_mut;
use std::sync::OnceLock;

use fmu_test_kit::{fmi2Error, fmi2OK};
use libfuzzer_sys::fuzz_target;

use common::{Invariants, initialized, model};

/// A state after a short maneuver: steered, accelerating, a clamped input.
fn template() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let fmu = initialized();
        let vrs = ["delta", "phi"].map(|name| model().variable(name).value_reference);
        // delta is clamped into its range, with a warning.
        fmu.set_reals(&vrs, &[0.7, 0.4]);
        assert_eq!(fmu.do_step(0.0, 0.05), fmi2OK);
        fmu.serialized_state()
    })
}

fn edited_template(mode: u8, edits: &[u8]) -> Vec<u8> {
    let mut bytes = template().to_vec();
    let length = bytes.len();
    for edit in edits.chunks_exact(3) {
        let offset = usize::from(u16::from_le_bytes([edit[0], edit[1]])) % length;
        bytes[offset] = edit[2];
    }
    if mode & 2 != 0 {
        let checksum = crc32fast::hash(&bytes[..length - 4]);
        bytes[length - 4..].copy_from_slice(&checksum.to_le_bytes());
    }
    bytes
}

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let bytes = if mode & 1 == 0 {
        rest.to_vec()
    } else {
        edited_template(mode, rest)
    };
    let fmu = initialized();
    fmu.log.clear();
    let mut state = null_mut();
    let status = fmu.deserialize_into(&bytes, &mut state);
    fmu.check(&"fmi2DeSerializeFMUstate", status);
    if status != fmi2OK {
        assert_eq!(status, fmi2Error, "refused with {status:?}");
        assert!(state.is_null(), "a refused state was handed out");
        return;
    }
    assert!(!state.is_null());
    fmu.log.clear();
    let status = fmu.set_state(state);
    assert_eq!(
        status,
        fmi2OK,
        "an accepted state does not set: {:?}",
        fmu.log.messages()
    );
    fmu.assert_reals_finite_if_ok();
    if let Some(t) = fmu.time() {
        fmu.log.clear();
        let status = fmu.do_step(t, 0.01);
        fmu.check(&"fmi2DoStep from the accepted state", status);
        fmu.assert_reals_finite_if_ok();
    }
    assert_eq!(fmu.free_state(&mut state), fmi2OK);
});
