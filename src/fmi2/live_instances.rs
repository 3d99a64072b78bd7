//! The instances alive in this process, by address: an `fmi2Component` is
//! looked up here before anything is read through it, so that a freed,
//! foreign or made-up pointer is refused without being dereferenced.

use std::collections::BTreeSet;
use std::sync::{PoisonError, RwLock};

use super::types::fmi2Component;

/// The only static of the crate, and no model state: which addresses are
/// instances now. Before a call has its instance there is nowhere else to
/// look. Calls only read it, so instances on different threads do not wait
/// for each other; instantiation and freeing write it.
static LIVE_INSTANCES: RwLock<BTreeSet<usize>> = RwLock::new(BTreeSet::new());

/// Records a new instance at `component`.
pub fn insert(component: fmi2Component) {
    LIVE_INSTANCES
        .write()
        .unwrap_or_else(PoisonError::into_inner)
        .insert(component.addr());
}

/// Forgets the instance at `component`; whether there was one.
pub fn remove(component: fmi2Component) -> bool {
    LIVE_INSTANCES
        .write()
        .unwrap_or_else(PoisonError::into_inner)
        .remove(&component.addr())
}

/// Whether `component` is a live instance.
pub fn contains(component: fmi2Component) -> bool {
    !component.is_null()
        && LIVE_INSTANCES
            .read()
            .unwrap_or_else(PoisonError::into_inner)
            .contains(&component.addr())
}
