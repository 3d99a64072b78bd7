//! The instances alive in this process, by address and type: an instance
//! pointer is looked up here before anything is read through it, so that a
//! freed, foreign or made-up pointer, an instance of the other FMI version,
//! or of another FMU linked into the same program, is refused without being
//! dereferenced.

use std::any::TypeId;
use std::collections::BTreeMap;
use std::ffi::c_void;
use std::sync::{PoisonError, RwLock};

/// The one static of the boundary, and no model state: which addresses are
/// instances now, and of which type. Each face's instance has a type of its
/// own (its logger differs), so the type says the face, and the FMU. Before
/// a call has its instance there is nowhere else to look. Calls only read
/// it, so instances on different threads do not wait for each other;
/// instantiation and freeing write it.
static LIVE_INSTANCES: RwLock<BTreeMap<usize, TypeId>> = RwLock::new(BTreeMap::new());

/// Records a new instance of type `I` at `instance`.
pub fn insert<I: 'static>(instance: *mut c_void) {
    LIVE_INSTANCES
        .write()
        .unwrap_or_else(PoisonError::into_inner)
        .insert(instance.addr(), TypeId::of::<I>());
}

/// Forgets the instance of type `I` at `instance`; whether there was one.
pub fn remove<I: 'static>(instance: *mut c_void) -> bool {
    let mut live = LIVE_INSTANCES
        .write()
        .unwrap_or_else(PoisonError::into_inner);
    if live.get(&instance.addr()) == Some(&TypeId::of::<I>()) {
        live.remove(&instance.addr());
        true
    } else {
        false
    }
}

/// Whether `instance` is a live instance of type `I`.
pub fn contains<I: 'static>(instance: *mut c_void) -> bool {
    !instance.is_null()
        && LIVE_INSTANCES
            .read()
            .unwrap_or_else(PoisonError::into_inner)
            .get(&instance.addr())
            == Some(&TypeId::of::<I>())
}

#[cfg(test)]
mod tests {
    use super::*;

    struct OneFace;
    struct OtherFace;

    #[test]
    fn an_address_is_an_instance_of_its_own_type_only_until_it_is_removed() {
        let mut place = 0u8;
        let address = std::ptr::from_mut(&mut place).cast::<c_void>();
        assert!(!contains::<OneFace>(address));
        insert::<OneFace>(address);
        assert!(contains::<OneFace>(address));
        assert!(!contains::<OtherFace>(address));
        assert!(!remove::<OtherFace>(address));
        assert!(contains::<OneFace>(address));
        assert!(remove::<OneFace>(address));
        assert!(!contains::<OneFace>(address));
        assert!(!remove::<OneFace>(address));
        assert!(!contains::<OneFace>(std::ptr::null_mut()));
    }
}
