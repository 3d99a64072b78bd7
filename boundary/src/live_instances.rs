//! The instances alive in this process, by address and type: an instance
//! pointer is looked up here before anything is read through it, so that a
//! freed, foreign or made-up pointer, an instance of the other FMI version,
//! or of another FMU linked into the same program, is refused without being
//! dereferenced.
//!
//! Every call looks its instance up, three times per communication step of
//! a typical master (set the inputs, step, get the outputs), so the newest
//! instance is also found without the lock: one atomic load of its address
//! and the slot of its type, compared with the pointer and the type asked
//! for.

use std::any::TypeId;
use std::collections::BTreeMap;
use std::ffi::c_void;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{OnceLock, PoisonError, RwLock};

/// The live instances, written by instantiation and freeing, read by every
/// call. The one static of the boundary, and no model state: which
/// addresses are instances now, and of which type. Each face's instance has
/// a type of its own (its logger differs), so the type says the face, and
/// the FMU. Before a call has its instance there is nowhere else to look.
struct Registry {
    /// Every live instance. Calls only read it, so instances on different
    /// threads do not wait for each other.
    instances: RwLock<BTreeMap<usize, TypeId>>,
    /// The types of the instances recorded so far, each in the slot it
    /// took first: a slot, once set, never changes, so it is read without
    /// the lock.
    types: [OnceLock<TypeId>; TYPE_SLOTS],
    /// The newest live instance as its address plus the slot of its type
    /// (an instance is aligned to at least [`TYPE_SLOTS`] bytes, so the low
    /// bits of its address are free), or 0. Written only under the write
    /// lock of `instances`, after the instance is recorded there and before
    /// it is removed, so it only ever names a live instance.
    newest: AtomicUsize,
}

/// How many types the lock-free look-up of the newest instance tells apart:
/// the low bits of an instance's address that its alignment leaves 0. The
/// instances of types beyond these are found in the map alone.
const TYPE_SLOTS: usize = 8;

static LIVE_INSTANCES: Registry = Registry {
    instances: RwLock::new(BTreeMap::new()),
    types: [const { OnceLock::new() }; TYPE_SLOTS],
    newest: AtomicUsize::new(0),
};

impl Registry {
    /// The slot of `type_id` in `types`, taking a free one if it has none;
    /// `None` when all are taken by other types. Called under the write lock.
    fn slot_of(&self, type_id: TypeId) -> Option<usize> {
        self.types
            .iter()
            .position(|slot| *slot.get_or_init(|| type_id) == type_id)
    }

    /// `address` tagged with the slot of its type, if the address leaves
    /// room for the tag.
    fn tagged(address: usize, slot: usize) -> Option<usize> {
        (address.is_multiple_of(TYPE_SLOTS) && address != 0).then_some(address | slot)
    }

    /// Whether the newest instance is the one at `address` of type `type_id`.
    #[inline]
    fn is_newest(&self, address: usize, type_id: TypeId) -> bool {
        let newest = self.newest.load(Ordering::Acquire);
        let slot = newest % TYPE_SLOTS;
        newest != 0 && newest - slot == address && self.types[slot].get() == Some(&type_id)
    }
}

/// Records a new instance of type `I` at `instance`.
pub fn insert<I: 'static>(instance: *mut c_void) {
    let registry = &LIVE_INSTANCES;
    let mut live = registry
        .instances
        .write()
        .unwrap_or_else(PoisonError::into_inner);
    let type_id = TypeId::of::<I>();
    live.insert(instance.addr(), type_id);
    let newest = registry
        .slot_of(type_id)
        .and_then(|slot| Registry::tagged(instance.addr(), slot));
    registry
        .newest
        .store(newest.unwrap_or(0), Ordering::Release);
}

/// Forgets the instance of type `I` at `instance`; whether there was one.
pub fn remove<I: 'static>(instance: *mut c_void) -> bool {
    let registry = &LIVE_INSTANCES;
    let mut live = registry
        .instances
        .write()
        .unwrap_or_else(PoisonError::into_inner);
    if live.get(&instance.addr()) == Some(&TypeId::of::<I>()) {
        if registry.is_newest(instance.addr(), TypeId::of::<I>()) {
            registry.newest.store(0, Ordering::Release);
        }
        live.remove(&instance.addr());
        true
    } else {
        false
    }
}

/// Whether `instance` is a live instance of type `I`.
#[inline]
pub fn contains<I: 'static>(instance: *mut c_void) -> bool {
    let registry = &LIVE_INSTANCES;
    let type_id = TypeId::of::<I>();
    !instance.is_null()
        && (registry.is_newest(instance.addr(), type_id)
            || registry
                .instances
                .read()
                .unwrap_or_else(PoisonError::into_inner)
                .get(&instance.addr())
                == Some(&type_id))
}

#[cfg(test)]
mod tests {
    use super::*;

    struct OneFace;
    struct OtherFace;

    #[test]
    fn an_address_is_an_instance_of_its_own_type_only_until_it_is_removed() {
        let mut place = 0u64;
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

    #[test]
    fn an_older_instance_is_found_beside_the_newest_and_a_reused_address_has_its_new_type() {
        let mut places = [0u64; 2];
        let [first, second] = places
            .each_mut()
            .map(|p| std::ptr::from_mut(p).cast::<c_void>());
        insert::<OneFace>(first);
        insert::<OtherFace>(second);
        assert!(contains::<OneFace>(first) && contains::<OtherFace>(second));
        assert!(!contains::<OtherFace>(first) && !contains::<OneFace>(second));
        assert!(remove::<OtherFace>(second));
        assert!(!contains::<OtherFace>(second));
        assert!(contains::<OneFace>(first));
        // Freed, and taken again by an instance of the other type.
        assert!(remove::<OneFace>(first));
        insert::<OtherFace>(first);
        assert!(contains::<OtherFace>(first) && !contains::<OneFace>(first));
        // A pointer into the newest instance is none.
        assert!(!contains::<OtherFace>(first.wrapping_byte_add(1)));
        assert!(remove::<OtherFace>(first));
        assert!(!contains::<OtherFace>(first));
    }
}
