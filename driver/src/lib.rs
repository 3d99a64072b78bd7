//! SingleTrackDriver: a path-following driver for the SingleTrack car as an
//! FMI 2.0 and FMI 3.0 Co-Simulation FMU (docs/driver.md).
//!
//! Layers with one direction of dependency:
//!
//! - [`course`]: the double lane change and the closed track as samples,
//!   the projection onto them and the speed profile;
//! - [`controller`]: Stanley steering with feedforward, the speed PI, the
//!   brake and the gears, one communication step at a time;
//! - [`core`]: the instance as any FMI version sees it: its phases, values,
//!   step and FMU states;
//! - [`fmi2`], [`fmi3`]: the FMI faces over the core, the exported
//!   functions, on the C boundary of `fmu_boundary`.
//!
//! [`interface`] is generated from `modelDescription/SingleTrackDriver.xml`
//! and binds its variables to the fields of the structs.

pub mod controller;
pub mod core;
pub mod course;
pub mod fmi2;
pub mod fmi3;
pub mod interface;

/// The test build's allocator: the system's, counting the allocations of
/// each thread, so that a test can show a step allocates nothing.
#[cfg(test)]
pub(crate) mod counting_allocator {
    use std::alloc::{GlobalAlloc, Layout, System};
    use std::cell::Cell;

    thread_local! {
        static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
    }

    struct Counting;

    // SAFETY: every call is passed on to the system allocator unchanged;
    // counting touches only a thread-local counter, which allocates nothing.
    unsafe impl GlobalAlloc for Counting {
        unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
            ALLOCATIONS.with(|count| count.set(count.get() + 1));
            // SAFETY: the caller's contract is the system allocator's.
            unsafe { System.alloc(layout) }
        }

        unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
            // SAFETY: the caller's contract is the system allocator's.
            unsafe { System.dealloc(ptr, layout) }
        }
    }

    #[global_allocator]
    static ALLOCATOR: Counting = Counting;

    /// The allocations this thread has made so far.
    pub fn allocations() -> usize {
        ALLOCATIONS.with(Cell::get)
    }
}
