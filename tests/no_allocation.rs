//! The stepping path allocates nothing: `fmi2DoStep`, `fmi2GetReal`,
//! `fmi2SetReal` and `fmi2GetFMUstate` into a state that exists already, in
//! every regime (cruising, cornering at the grip limit, creeping below
//! `v_blend`, coming to rest and pulling away), with an importer's logger
//! installed and debug logging off. Nor does the loop of a Model Exchange
//! importer's solver: `fmi2SetTime`, `fmi2SetContinuousStates`,
//! `fmi2GetDerivatives`, `fmi2GetEventIndicators`,
//! `fmi2CompletedIntegratorStep`, and the event iteration at the stop.
//!
//! A counting global allocator of this test binary counts the allocations of
//! the thread that asks for it; the exported functions are called in-process.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::CString;
use std::ptr::{null, null_mut};

use fmu_test_kit::Log;

use singletrack::fmi2::exports::*;
use singletrack::fmi2::types::*;
use singletrack::interface::{Causality, GUID, NUMBER_OF_EVENT_INDICATORS, VARIABLES, vr};

use fmi2Status::fmi2OK;

/// The system allocator, counting the allocations of threads that count.
struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count_one() {
    // `try_with`: a thread being torn down has no thread-locals any more.
    let _ = COUNTING.try_with(|counting| {
        if counting.get() {
            let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        }
    });
}

// SAFETY: every call is passed on to the system allocator unchanged; the
// counting touches only `Cell`s of constant-initialised thread-locals, which
// allocate nothing.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: as the caller guarantees for `GlobalAlloc::alloc`.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: as the caller guarantees for `GlobalAlloc::alloc_zeroed`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        // SAFETY: as the caller guarantees for `GlobalAlloc::realloc`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as the caller guarantees for `GlobalAlloc::dealloc`.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// How many allocations `body` made on this thread.
fn allocations_of(body: impl FnOnce()) -> u64 {
    ALLOCATIONS.with(|n| n.set(0));
    COUNTING.with(|c| c.set(true));
    body();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(Cell::get)
}

fn ok(status: fmi2Status) {
    assert_eq!(status, fmi2OK);
}

/// An instance initialised at t = 0 with `start` values, freed on drop. Its
/// logger is the test kit's recording one: with debug logging off the
/// stepping path must not even format a message, and recording one would
/// allocate.
struct Fmu {
    c: fmi2Component,
    time: f64,
    log: Box<Log>,
}

impl Fmu {
    fn initialized(start: &[(fmi2ValueReference, f64)]) -> Self {
        Self::initialized_as(fmi2CoSimulation, DEFAULT_TOLERANCE, start)
    }

    /// Initialised as an instance of `fmu_type`: a Model Exchange one is then
    /// in event mode.
    fn initialized_as(
        fmu_type: fmi2Type,
        tolerance: f64,
        start: &[(fmi2ValueReference, f64)],
    ) -> Self {
        let log = Box::new(Log::default());
        let recording = fmu_test_kit::callbacks(&log);
        // The same C layout, field by field.
        let callbacks = fmi2CallbackFunctions {
            logger: recording.logger,
            allocateMemory: recording.allocateMemory,
            freeMemory: recording.freeMemory,
            stepFinished: recording.stepFinished,
            componentEnvironment: recording.componentEnvironment,
        };
        let guid = CString::new(GUID).unwrap();
        // SAFETY: valid strings and callbacks; the instance is freed on drop,
        // before its log.
        let c = unsafe {
            fmi2Instantiate(
                c"no allocation".as_ptr(),
                fmu_type,
                guid.as_ptr(),
                null(),
                &callbacks,
                fmi2False,
                fmi2False,
            )
        };
        assert!(!c.is_null());
        // SAFETY: a live instance, one element per pointer.
        unsafe {
            ok(fmi2SetupExperiment(
                c, fmi2True, tolerance, 0.0, fmi2False, 0.0,
            ));
            ok(fmi2EnterInitializationMode(c));
            for &(reference, value) in start {
                ok(fmi2SetReal(c, &reference, 1, &value));
            }
            ok(fmi2ExitInitializationMode(c));
        }
        Self { c, time: 0.0, log }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: the instance is live and freed once.
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// The default experiment's relative tolerance.
const DEFAULT_TOLERANCE: f64 = 1e-6;

/// Values to set, by value reference.
type Values = &'static [(fmi2ValueReference, f64)];

fn outputs() -> Vec<fmi2ValueReference> {
    VARIABLES
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| v.value_reference)
        .collect()
}

/// Drives `fmu` for `steps` communication steps of `h` with `inputs` set
/// before each, reading every output and saving an FMU state after each;
/// returns the allocations it made.
fn allocations_while_driving(
    fmu: &mut Fmu,
    inputs: &[(fmi2ValueReference, f64)],
    steps: u32,
    h: f64,
) -> u64 {
    let references = outputs();
    let mut values = vec![0.0; references.len()];
    let (input_references, input_values): (Vec<_>, Vec<_>) = inputs.iter().copied().unzip();
    let mut saved: fmi2FMUstate = null_mut();
    // SAFETY: a live instance and a null state: the first save allocates it.
    ok(unsafe { fmi2GetFMUstate(fmu.c, &mut saved) });
    let c = fmu.c;
    let mut time = fmu.time;
    let allocations = allocations_of(|| {
        for _ in 0..steps {
            // SAFETY: a live instance; every array holds its announced length.
            unsafe {
                ok(fmi2SetReal(
                    c,
                    input_references.as_ptr(),
                    input_references.len(),
                    input_values.as_ptr(),
                ));
                ok(fmi2DoStep(c, time, h, fmi2True));
                ok(fmi2GetReal(
                    c,
                    references.as_ptr(),
                    references.len(),
                    values.as_mut_ptr(),
                ));
                ok(fmi2GetFMUstate(c, &mut saved));
            }
            time += h;
        }
    });
    fmu.time = time;
    assert!(values.iter().all(|v| v.is_finite()));
    assert!(fmu.log.is_empty(), "logged {:?}", fmu.log.messages());
    allocations
}

#[test]
fn cruising_cornering_and_creeping_allocate_nothing() {
    let regimes: [(Values, Values); 3] = [
        (&[(vr::v, 20.0)], &[(vr::phi, 0.07), (vr::delta, 0.0)]),
        (&[(vr::v, 20.0)], &[(vr::phi, 0.3), (vr::delta, 0.1)]),
        (&[(vr::v, 0.6)], &[(vr::phi, 0.02), (vr::delta, 0.2)]),
    ];
    // 1e-5 takes Bogacki-Shampine 3(2), the default 1e-6 Tsitouras 5(4)
    for tolerance in [1e-5, DEFAULT_TOLERANCE] {
        for (start, inputs) in regimes {
            let mut fmu = Fmu::initialized_as(fmi2CoSimulation, tolerance, start);
            for h in [0.001, 0.01, 0.1] {
                assert_eq!(
                    allocations_while_driving(&mut fmu, inputs, 200, h),
                    0,
                    "tolerance {tolerance}, start {start:?}, inputs {inputs:?}, steps of {h} s"
                );
            }
        }
    }
}

#[test]
fn stopping_and_pulling_away_allocate_nothing() {
    // Braking from 3 m/s to rest (the event of the stop), held there, then
    // full throttle pulls away (the event of the start).
    let mut fmu = Fmu::initialized(&[(vr::v, 3.0)]);
    let braking =
        allocations_while_driving(&mut fmu, &[(vr::F_B, 8000.0), (vr::phi, 0.0)], 100, 0.01);
    let mut v = f64::NAN;
    // SAFETY: a live instance, one element each.
    ok(unsafe { fmi2GetReal(fmu.c, &vr::v, 1, &mut v) });
    assert_eq!(v, 0.0, "the car has stopped");
    let pulling_away =
        allocations_while_driving(&mut fmu, &[(vr::F_B, 0.0), (vr::phi, 1.0)], 100, 0.01);
    // SAFETY: as above.
    ok(unsafe { fmi2GetReal(fmu.c, &vr::v, 1, &mut v) });
    assert!(v > 0.5, "the car has pulled away: v = {v}");
    assert_eq!((braking, pulling_away), (0, 0));
}

#[test]
fn a_model_exchange_solver_loop_through_a_stop_allocates_nothing() {
    // Braking from 3 m/s: explicit Euler steps of 1 ms, the stop found by
    // the event indicator and settled by the event iteration, then held.
    let fmu = Fmu::initialized_as(
        fmi2ModelExchange,
        DEFAULT_TOLERANCE,
        &[(vr::v, 3.0), (vr::F_B, 8000.0)],
    );
    let c = fmu.c;
    let mut info = std::mem::MaybeUninit::<fmi2EventInfo>::zeroed();
    // SAFETY: a live instance and a place for the event info.
    unsafe {
        ok(fmi2NewDiscreteStates(c, info.as_mut_ptr()));
        ok(fmi2EnterContinuousTimeMode(c));
    }
    let references = outputs();
    let mut values = vec![0.0; references.len()];
    let (mut x, mut dx, mut z) = ([0.0; 6], [0.0; 6], [0.0; NUMBER_OF_EVENT_INDICATORS]);
    let (mut enter_event_mode, mut terminate) = (fmi2False, fmi2False);
    let mut saved: fmi2FMUstate = null_mut();
    // SAFETY: a live instance and a null state: the first save allocates it.
    ok(unsafe { fmi2GetFMUstate(c, &mut saved) });
    let mut events = 0;
    let allocations = allocations_of(|| {
        for step in 1..=1000 {
            // SAFETY: a live instance; every array holds its announced length.
            unsafe {
                ok(fmi2GetContinuousStates(c, x.as_mut_ptr(), x.len()));
                ok(fmi2GetDerivatives(c, dx.as_mut_ptr(), dx.len()));
                for (x, dx) in x.iter_mut().zip(&dx) {
                    *x += 1e-3 * dx;
                }
                ok(fmi2SetTime(c, f64::from(step) * 1e-3));
                ok(fmi2SetContinuousStates(c, x.as_ptr(), x.len()));
                ok(fmi2CompletedIntegratorStep(
                    c,
                    fmi2True,
                    &mut enter_event_mode,
                    &mut terminate,
                ));
                ok(fmi2GetEventIndicators(c, z.as_mut_ptr(), z.len()));
                if z[0] <= 0.0 && events == 0 {
                    events += 1;
                    ok(fmi2EnterEventMode(c));
                    ok(fmi2NewDiscreteStates(c, info.as_mut_ptr()));
                    ok(fmi2EnterContinuousTimeMode(c));
                }
                ok(fmi2GetReal(
                    c,
                    references.as_ptr(),
                    references.len(),
                    values.as_mut_ptr(),
                ));
                ok(fmi2GetFMUstate(c, &mut saved));
            }
        }
    });
    assert_eq!(events, 1, "the car stopped once");
    // SAFETY: a live instance and an array of six.
    ok(unsafe { fmi2GetContinuousStates(c, x.as_mut_ptr(), x.len()) });
    assert_eq!(x[2], 0.0, "and stays at rest");
    assert!(fmu.log.is_empty(), "logged {:?}", fmu.log.messages());
    assert_eq!(allocations, 0);
}

#[test]
fn the_counter_sees_an_allocation() {
    let n = allocations_of(|| drop(std::hint::black_box(vec![1u8; 16])));
    assert_eq!(n, 1);
}
