//! The instances alive in this process, by address and face: an instance
//! pointer is looked up here before anything is read through it, so that a
//! freed, foreign or made-up pointer, or an instance of the other FMI
//! version, is refused without being dereferenced.

use std::collections::BTreeMap;
use std::ffi::c_void;
use std::sync::{PoisonError, RwLock};

/// The face an instance was made by: its address holds an instance with that
/// face's logger, so a call through the other face must not read it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Version {
    Fmi2,
    Fmi3,
}

/// The only static of the crate, and no model state: which addresses are
/// instances now, and of which face. Before a call has its instance there is
/// nowhere else to look. Calls only read it, so instances on different
/// threads do not wait for each other; instantiation and freeing write it.
static LIVE_INSTANCES: RwLock<BTreeMap<usize, Version>> = RwLock::new(BTreeMap::new());

/// Records a new instance of `version` at `instance`.
pub fn insert(instance: *mut c_void, version: Version) {
    LIVE_INSTANCES
        .write()
        .unwrap_or_else(PoisonError::into_inner)
        .insert(instance.addr(), version);
}

/// Forgets the instance of `version` at `instance`; whether there was one.
pub fn remove(instance: *mut c_void, version: Version) -> bool {
    let mut live = LIVE_INSTANCES
        .write()
        .unwrap_or_else(PoisonError::into_inner);
    if live.get(&instance.addr()) == Some(&version) {
        live.remove(&instance.addr());
        true
    } else {
        false
    }
}

/// Whether `instance` is a live instance of `version`.
pub fn contains(instance: *mut c_void, version: Version) -> bool {
    !instance.is_null()
        && LIVE_INSTANCES
            .read()
            .unwrap_or_else(PoisonError::into_inner)
            .get(&instance.addr())
            == Some(&version)
}
