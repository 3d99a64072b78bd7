//! Sequences of FMI calls with arbitrary arguments, decoded from the fuzz
//! input, against one live instance, in-process, of either interface
//! (Co-Simulation or Model Exchange, as the input chooses).
//!
//! Every call of the 44 is drawn (`fmi2Instantiate` and `fmi2FreeInstance`
//! with wrong arguments, on null, or at the start and end), with value
//! references right, wrong and of other types, any doubles (NaN, infinities,
//! out of range), communication points and step sizes right and wrong, state
//! vectors and array lengths right and wrong, FMU states handed out earlier,
//! freed, foreign or null, and serialized states right and corrupted. What
//! must hold after each call: the status is one of the six, every
//! `fmi2Error` on the instance was logged with status `fmi2Error`, a call on
//! a null component or of the other interface's functions is `fmi2Error`,
//! and `fmi2GetReal`, `fmi2GetDerivatives`, `fmi2GetContinuousStates` and
//! `fmi2GetEventIndicators` return non-finite values never with `fmi2OK`.

#![no_main]

mod common;

use std::ffi::{c_char, c_int, c_void};
use std::ptr::{null, null_mut};

use arbitrary::Arbitrary;
use fmu_test_kit::*;
use libfuzzer_sys::fuzz_target;

use common::{Invariants, api, assert_valid, continuous_state_vrs, model, real_vrs};

/// A value reference: one of the variables', or any number.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Vr {
    Variable(u8),
    Number(u32),
}

impl Vr {
    fn resolve(self) -> u32 {
        match self {
            Vr::Variable(i) => {
                model().variables[usize::from(i) % model().variables.len()].value_reference
            }
            Vr::Number(n) => n,
        }
    }
}

/// A double: inside the variable's range (by a fraction of it), or any bits.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Real {
    InRange(u8),
    Bits(f64),
}

impl Real {
    fn resolve(self, vr: u32) -> f64 {
        match self {
            Real::Bits(x) => x,
            Real::InRange(u) => {
                let u = f64::from(u) / 255.0;
                let v = model().variables.iter().find(|v| v.value_reference == vr);
                match v.map(|v| (v.min, v.max, v.start)) {
                    Some((Some(min), Some(max), _)) => min + u * (max - min),
                    Some((_, _, Some(start))) if start != 0.0 => start * (0.5 + 1.5 * u),
                    _ => 2.0 * u - 1.0,
                }
            }
        }
    }
}

/// Which of a call's arrays are null.
#[derive(Arbitrary, Debug, Clone, Copy, PartialEq)]
enum Arrays {
    Valid,
    NullVr,
    NullValue,
}

/// An `fmi2FMUstate`.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum State {
    Earlier(u8),
    Foreign,
    Bogus,
    Null,
}

/// An `fmi2FMUstate*`: what the importer's slot holds, or a null slot.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Slot {
    Fresh,
    Holding(State),
    NullPointer,
}

/// Bytes for `fmi2DeSerializeFMUstate`.
#[derive(Arbitrary, Debug, Clone)]
enum Bytes {
    Earlier(u8),
    Foreign,
    Flipped(u8, u16),
    Truncated(u8, u16),
    Raw(Vec<u8>),
    Null(u16),
}

/// `currentCommunicationPoint`: the FMU's time, off by this, or any bits.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Time {
    Current,
    Off(f64),
    Bits(f64),
}

/// `communicationStepSize`: a small one (in units of 10 µs), or any bits. Any
/// bits are capped at 100 s of simulated time, to keep executions short.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Step {
    Small(u16),
    Bits(f64),
}

impl Step {
    fn value(self) -> f64 {
        match self {
            Step::Small(n) => f64::from(n) * 1e-5,
            Step::Bits(h) if h.is_finite() && h > 100.0 => 100.0,
            Step::Bits(h) => h,
        }
    }
}

/// The categories of `fmi2SetDebugLogging`: indices into the known names
/// (an index past them is an unknown name), or a null array.
#[derive(Arbitrary, Debug, Clone)]
enum Categories {
    Names(Vec<u8>),
    NullArray(u8),
}

#[derive(Arbitrary, Debug, Clone)]
enum Call {
    GetTypesPlatform,
    GetVersion,
    SetDebugLogging(bool, Categories),
    /// A second instance with this type and GUID (true: the right one).
    Instantiate(c_int, bool, bool),
    FreeInstanceNull,
    SetupExperiment(Option<f64>, f64, Option<f64>),
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal(Vec<Vr>, Arrays),
    GetAllReals,
    GetInteger(Vec<Vr>, Arrays),
    GetBoolean(Vec<Vr>, Arrays),
    GetString(Vec<Vr>, Arrays),
    SetReal(Vec<(Vr, Real)>, Arrays),
    SetInteger(Vec<(Vr, i32)>, Arrays),
    SetBoolean(Vec<(Vr, c_int)>, Arrays),
    SetString(Vec<Vr>, Arrays),
    GetFMUstate(Slot),
    SetFMUstate(State),
    FreeFMUstate(Slot),
    SerializedFMUstateSize(State, bool),
    SerializeFMUstate(State, i16),
    DeSerializeFMUstate(Bytes, Slot),
    GetDirectionalDerivative(Vec<Vr>, Vec<Vr>, Arrays),
    SetRealInputDerivatives(Vec<Vr>, Arrays),
    GetRealOutputDerivatives(Vec<Vr>, Arrays),
    DoStep(Time, Step, bool),
    CancelStep,
    GetStatus(c_int, bool),
    GetRealStatus(c_int, bool),
    GetIntegerStatus(c_int, bool),
    GetBooleanStatus(c_int, bool),
    GetStringStatus(c_int, bool),
    EnterEventMode,
    /// With a null event info if true.
    NewDiscreteStates(bool),
    EnterContinuousTimeMode,
    /// Bit 0 and 1: a null `enterEventMode`, a null `terminateSimulation`.
    CompletedIntegratorStep(u8),
    SetTime(f64),
    /// As many states as given, `Real`s placed by each state's range.
    SetContinuousStates(Vec<Real>, bool),
    /// The array length, as off the right one, and a null array if true.
    GetDerivatives(i8, bool),
    GetEventIndicators(i8, bool),
    GetContinuousStates(i8, bool),
    GetNominalsOfContinuousStates(i8, bool),
}

impl Call {
    /// Whether this is a function of the other interface than `model_exchange` says.
    fn is_of_the_other_interface(&self, model_exchange: bool) -> bool {
        let co_simulation_only = matches!(
            self,
            Call::SetRealInputDerivatives(..)
                | Call::GetRealOutputDerivatives(..)
                | Call::DoStep(..)
                | Call::CancelStep
                | Call::GetStatus(..)
                | Call::GetRealStatus(..)
                | Call::GetIntegerStatus(..)
                | Call::GetBooleanStatus(..)
                | Call::GetStringStatus(..)
        );
        let model_exchange_only = matches!(
            self,
            Call::EnterEventMode
                | Call::NewDiscreteStates(_)
                | Call::EnterContinuousTimeMode
                | Call::CompletedIntegratorStep(_)
                | Call::SetTime(_)
                | Call::SetContinuousStates(..)
                | Call::GetDerivatives(..)
                | Call::GetEventIndicators(..)
                | Call::GetContinuousStates(..)
                | Call::GetNominalsOfContinuousStates(..)
        );
        if model_exchange {
            co_simulation_only
        } else {
            model_exchange_only
        }
    }
}

#[derive(Arbitrary, Debug)]
struct Input {
    logging_on: bool,
    /// The instance under test is one of Model Exchange if true.
    model_exchange: bool,
    /// Right calls first: 0 instantiated, 1 initialization mode, 2 stepping
    /// (Model Exchange: continuous-time mode).
    start: u8,
    calls: Vec<(bool, Call)>,
}

/// The instance under test and what the sequence has collected.
struct Run {
    model_exchange: bool,
    fmu: Instance,
    other: Instance,
    foreign: fmi2FMUstate,
    foreign_bytes: Vec<u8>,
    states: Vec<fmi2FMUstate>,
    serialized: Vec<Vec<u8>>,
    bogus: Box<[u64; 4]>,
}

fn pick<T: Copy>(items: &[T], i: u8) -> Option<T> {
    (!items.is_empty()).then(|| items[usize::from(i) % items.len()])
}

impl Run {
    fn state(&self, state: State) -> fmi2FMUstate {
        match state {
            State::Earlier(i) => pick(&self.states, i).unwrap_or(null_mut()),
            State::Foreign => self.foreign,
            State::Bogus => std::ptr::from_ref(&*self.bogus).cast_mut().cast::<c_void>(),
            State::Null => null_mut(),
        }
    }

    /// The slot's content, or `None` for a null slot pointer.
    fn slot(&self, slot: Slot) -> Option<fmi2FMUstate> {
        match slot {
            Slot::Fresh => Some(null_mut()),
            Slot::Holding(state) => Some(self.state(state)),
            Slot::NullPointer => None,
        }
    }

    fn remember(&mut self, state: fmi2FMUstate) {
        if !state.is_null() && !self.states.contains(&state) {
            self.states.push(state);
        }
    }

    /// Makes `call` on the instance (or on null) and checks the invariants.
    fn make(&mut self, on_null: bool, call: &Call) {
        let c = if on_null { null_mut() } else { self.fmu.c };
        let now = self.fmu.time();
        self.fmu.log.clear();
        let status = self.invoke(c, call, now);
        let Some(status) = status else { return };
        assert_valid(status);
        if on_null {
            assert_eq!(status, fmi2Error, "{call:?} on a null component");
        } else {
            self.fmu.check(call, status);
            if call.is_of_the_other_interface(self.model_exchange) {
                assert_eq!(
                    status, fmi2Error,
                    "{call:?}: the other interface's function"
                );
            }
        }
    }

    /// The status of `call`, or `None` for the calls that return none.
    fn invoke(&mut self, c: fmi2Component, call: &Call, now: Option<f64>) -> Option<fmi2Status> {
        // SAFETY (for every call below): `c` is the live instance or null;
        // every array is valid for its announced length or null; every out
        // pointer is writable or null; FMU states are looked up, not read.
        unsafe {
            Some(match call {
                Call::GetTypesPlatform => {
                    assert_eq!(
                        std::ffi::CStr::from_ptr((api().fmi2GetTypesPlatform)()),
                        c"default"
                    );
                    return None;
                }
                Call::GetVersion => {
                    assert_eq!(std::ffi::CStr::from_ptr((api().fmi2GetVersion)()), c"2.0");
                    return None;
                }
                Call::SetDebugLogging(on, categories) => {
                    let names = [
                        c"logEvents",
                        c"logStatusWarning",
                        c"logStatusError",
                        c"logAll",
                        c"logNothing",
                    ];
                    match categories {
                        Categories::Names(indices) => {
                            let p: Vec<fmi2String> = indices
                                .iter()
                                .map(|i| names[usize::from(*i) % names.len()].as_ptr())
                                .collect();
                            (api().fmi2SetDebugLogging)(
                                c,
                                c_int::from(*on),
                                p.len(),
                                if p.is_empty() { null() } else { p.as_ptr() },
                            )
                        }
                        Categories::NullArray(n) => (api().fmi2SetDebugLogging)(
                            c,
                            c_int::from(*on),
                            usize::from(*n),
                            null(),
                        ),
                    }
                }
                Call::Instantiate(fmu_type, right_guid, with_logger) => {
                    let log = Box::new(Log::default());
                    let functions = callbacks(&log);
                    let guid = if *right_guid {
                        std::ffi::CString::new(model().guid.as_str()).unwrap()
                    } else {
                        c"{not-this-fmu}".into()
                    };
                    let other = (api().fmi2Instantiate)(
                        c"second".as_ptr(),
                        *fmu_type,
                        guid.as_ptr(),
                        null(),
                        if *with_logger { &functions } else { null() },
                        fmi2False,
                        fmi2False,
                    );
                    let valid = [fmi2ModelExchange, fmi2CoSimulation].contains(fmu_type)
                        && *right_guid
                        && *with_logger;
                    assert_eq!(
                        other.is_null(),
                        !valid,
                        "(api().fmi2Instantiate)({fmu_type}, right GUID: {right_guid})"
                    );
                    if other.is_null() && *with_logger {
                        assert!(log.has_error(), "a refused fmi2Instantiate logs why");
                    }
                    (api().fmi2FreeInstance)(other);
                    return None;
                }
                Call::FreeInstanceNull => {
                    (api().fmi2FreeInstance)(null_mut());
                    return None;
                }
                Call::SetupExperiment(tolerance, start, stop) => (api().fmi2SetupExperiment)(
                    c,
                    c_int::from(tolerance.is_some()),
                    tolerance.unwrap_or(0.0),
                    *start,
                    c_int::from(stop.is_some()),
                    stop.unwrap_or(0.0),
                ),
                Call::EnterInitializationMode => (api().fmi2EnterInitializationMode)(c),
                Call::ExitInitializationMode => (api().fmi2ExitInitializationMode)(c),
                Call::Terminate => (api().fmi2Terminate)(c),
                Call::Reset => (api().fmi2Reset)(c),
                Call::GetAllReals => {
                    if c.is_null() {
                        let mut values = vec![0.0; real_vrs().len()];
                        (api().fmi2GetReal)(
                            c,
                            real_vrs().as_ptr(),
                            values.len(),
                            values.as_mut_ptr(),
                        )
                    } else {
                        self.fmu.assert_reals_finite_if_ok()
                    }
                }
                Call::GetReal(vrs, arrays) => {
                    let vrs: Vec<u32> = vrs.iter().map(|v| v.resolve()).collect();
                    let mut values = vec![f64::NAN; vrs.len()];
                    let (v, out) = arrays_of(&vrs, values.as_mut_ptr(), *arrays);
                    let status = (api().fmi2GetReal)(c, v, vrs.len(), out);
                    if status == fmi2OK && !out.is_null() {
                        assert!(
                            values.iter().all(|x| x.is_finite()),
                            "(api().fmi2GetReal)({vrs:?}) gave {values:?} with fmi2OK"
                        );
                    }
                    status
                }
                Call::GetInteger(vrs, arrays) => {
                    let vrs: Vec<u32> = vrs.iter().map(|v| v.resolve()).collect();
                    let mut values = vec![0; vrs.len()];
                    let (v, out) = arrays_of(&vrs, values.as_mut_ptr(), *arrays);
                    (api().fmi2GetInteger)(c, v, vrs.len(), out)
                }
                Call::GetBoolean(vrs, arrays) => {
                    let vrs: Vec<u32> = vrs.iter().map(|v| v.resolve()).collect();
                    let mut values = vec![0; vrs.len()];
                    let (v, out) = arrays_of(&vrs, values.as_mut_ptr(), *arrays);
                    (api().fmi2GetBoolean)(c, v, vrs.len(), out)
                }
                Call::GetString(vrs, arrays) => {
                    let vrs: Vec<u32> = vrs.iter().map(|v| v.resolve()).collect();
                    let mut values: Vec<fmi2String> = vec![null(); vrs.len()];
                    let (v, out) = arrays_of(&vrs, values.as_mut_ptr(), *arrays);
                    (api().fmi2GetString)(c, v, vrs.len(), out)
                }
                Call::SetReal(pairs, arrays) => {
                    let vrs: Vec<u32> = pairs.iter().map(|(v, _)| v.resolve()).collect();
                    let mut values: Vec<f64> = pairs
                        .iter()
                        .zip(&vrs)
                        .map(|((_, x), vr)| x.resolve(*vr))
                        .collect();
                    let (v, input) = arrays_of(&vrs, values.as_mut_ptr(), *arrays);
                    (api().fmi2SetReal)(c, v, vrs.len(), input)
                }
                Call::SetInteger(pairs, arrays) => {
                    let vrs: Vec<u32> = pairs.iter().map(|(v, _)| v.resolve()).collect();
                    let mut values: Vec<i32> = pairs.iter().map(|(_, x)| *x).collect();
                    let (v, input) = arrays_of(&vrs, values.as_mut_ptr(), *arrays);
                    (api().fmi2SetInteger)(c, v, vrs.len(), input)
                }
                Call::SetBoolean(pairs, arrays) => {
                    let vrs: Vec<u32> = pairs.iter().map(|(v, _)| v.resolve()).collect();
                    let mut values: Vec<c_int> = pairs.iter().map(|(_, x)| *x).collect();
                    let (v, input) = arrays_of(&vrs, values.as_mut_ptr(), *arrays);
                    (api().fmi2SetBoolean)(c, v, vrs.len(), input)
                }
                Call::SetString(vrs, arrays) => {
                    let vrs: Vec<u32> = vrs.iter().map(|v| v.resolve()).collect();
                    let mut values: Vec<fmi2String> = vec![c"text".as_ptr(); vrs.len()];
                    let (v, input) = arrays_of(&vrs, values.as_mut_ptr(), *arrays);
                    (api().fmi2SetString)(c, v, vrs.len(), input)
                }
                Call::GetFMUstate(slot) => {
                    let content = self.slot(*slot);
                    let mut held = content.unwrap_or(null_mut());
                    let status = (api().fmi2GetFMUstate)(
                        c,
                        if content.is_some() {
                            &mut held
                        } else {
                            null_mut()
                        },
                    );
                    if status == fmi2OK {
                        self.remember(held);
                    }
                    status
                }
                Call::SetFMUstate(state) => (api().fmi2SetFMUstate)(c, self.state(*state)),
                Call::FreeFMUstate(slot) => {
                    let content = self.slot(*slot);
                    let mut held = content.unwrap_or(null_mut());
                    let status = (api().fmi2FreeFMUstate)(
                        c,
                        if content.is_some() {
                            &mut held
                        } else {
                            null_mut()
                        },
                    );
                    if status == fmi2OK {
                        assert!(held.is_null(), "fmi2FreeFMUstate left the slot non-null");
                    }
                    status
                }
                Call::SerializedFMUstateSize(state, null_size) => {
                    let mut size = 0;
                    (api().fmi2SerializedFMUstateSize)(
                        c,
                        self.state(*state),
                        if *null_size { null_mut() } else { &mut size },
                    )
                }
                Call::SerializeFMUstate(state, size_error) => {
                    let size = self
                        .foreign_bytes
                        .len()
                        .saturating_add_signed(isize::from(*size_error));
                    let mut bytes = vec![0u8; size];
                    let status = (api().fmi2SerializeFMUstate)(
                        c,
                        self.state(*state),
                        bytes.as_mut_ptr().cast::<c_char>(),
                        size,
                    );
                    if status == fmi2OK {
                        self.serialized.push(bytes);
                    }
                    status
                }
                Call::DeSerializeFMUstate(bytes, slot) => {
                    let original =
                        |i: u8| match pick(&(0..self.serialized.len()).collect::<Vec<_>>(), i) {
                            Some(k) => self.serialized[k].clone(),
                            None => self.foreign_bytes.clone(),
                        };
                    let data: Option<Vec<u8>> = match bytes {
                        Bytes::Earlier(i) => Some(original(*i)),
                        Bytes::Foreign => Some(self.foreign_bytes.clone()),
                        Bytes::Flipped(i, bit) => {
                            let mut b = original(*i);
                            let bit = usize::from(*bit) % (b.len() * 8);
                            b[bit / 8] ^= 1 << (bit % 8);
                            Some(b)
                        }
                        Bytes::Truncated(i, length) => {
                            let mut b = original(*i);
                            b.truncate(usize::from(*length) % b.len());
                            Some(b)
                        }
                        Bytes::Raw(raw) => Some(raw.clone()),
                        Bytes::Null(_) => None,
                    };
                    let size = match (bytes, &data) {
                        (Bytes::Null(n), _) => usize::from(*n),
                        (_, Some(d)) => d.len(),
                        _ => 0,
                    };
                    let pointer = data
                        .as_ref()
                        .map_or(null(), |d| d.as_ptr().cast::<c_char>());
                    let content = self.slot(*slot);
                    let mut held = content.unwrap_or(null_mut());
                    let status = (api().fmi2DeSerializeFMUstate)(
                        c,
                        pointer,
                        size,
                        if content.is_some() {
                            &mut held
                        } else {
                            null_mut()
                        },
                    );
                    if status == fmi2OK {
                        self.remember(held);
                    }
                    status
                }
                Call::GetDirectionalDerivative(unknowns, knowns, arrays) => {
                    let u: Vec<u32> = unknowns.iter().map(|v| v.resolve()).collect();
                    let k: Vec<u32> = knowns.iter().map(|v| v.resolve()).collect();
                    let seed = vec![1.0; k.len()];
                    let mut out = vec![0.0; u.len()];
                    let valid = *arrays == Arrays::Valid;
                    (api().fmi2GetDirectionalDerivative)(
                        c,
                        if valid { u.as_ptr() } else { null() },
                        u.len(),
                        if valid { k.as_ptr() } else { null() },
                        k.len(),
                        if valid { seed.as_ptr() } else { null() },
                        if valid { out.as_mut_ptr() } else { null_mut() },
                    )
                }
                Call::SetRealInputDerivatives(vrs, arrays)
                | Call::GetRealOutputDerivatives(vrs, arrays) => {
                    let vrs: Vec<u32> = vrs.iter().map(|v| v.resolve()).collect();
                    let orders = vec![1; vrs.len()];
                    let mut values = vec![0.0; vrs.len()];
                    let (v, out) = arrays_of(&vrs, values.as_mut_ptr(), *arrays);
                    if let Call::SetRealInputDerivatives(..) = call {
                        (api().fmi2SetRealInputDerivatives)(c, v, vrs.len(), orders.as_ptr(), out)
                    } else {
                        (api().fmi2GetRealOutputDerivatives)(c, v, vrs.len(), orders.as_ptr(), out)
                    }
                }
                Call::DoStep(time, step, no_set_prior) => {
                    let now = now.unwrap_or(0.0);
                    let t = match time {
                        Time::Current => now,
                        Time::Off(offset) => now + offset,
                        Time::Bits(t) => *t,
                    };
                    (api().fmi2DoStep)(c, t, step.value(), c_int::from(*no_set_prior))
                }
                Call::CancelStep => (api().fmi2CancelStep)(c),
                Call::GetStatus(kind, null_value) => {
                    let mut value = fmi2OK;
                    (api().fmi2GetStatus)(
                        c,
                        *kind,
                        if *null_value { null_mut() } else { &mut value },
                    )
                }
                Call::GetRealStatus(kind, null_value) => {
                    let mut value = 0.0;
                    (api().fmi2GetRealStatus)(
                        c,
                        *kind,
                        if *null_value { null_mut() } else { &mut value },
                    )
                }
                Call::GetIntegerStatus(kind, null_value) => {
                    let mut value = 0;
                    (api().fmi2GetIntegerStatus)(
                        c,
                        *kind,
                        if *null_value { null_mut() } else { &mut value },
                    )
                }
                Call::GetBooleanStatus(kind, null_value) => {
                    let mut value = 0;
                    (api().fmi2GetBooleanStatus)(
                        c,
                        *kind,
                        if *null_value { null_mut() } else { &mut value },
                    )
                }
                Call::GetStringStatus(kind, null_value) => {
                    let mut value = null();
                    (api().fmi2GetStringStatus)(
                        c,
                        *kind,
                        if *null_value { null_mut() } else { &mut value },
                    )
                }
                Call::EnterEventMode => (api().fmi2EnterEventMode)(c),
                Call::NewDiscreteStates(null_info) => {
                    let mut info = std::mem::MaybeUninit::<fmi2EventInfo>::zeroed();
                    (api().fmi2NewDiscreteStates)(
                        c,
                        if *null_info {
                            null_mut()
                        } else {
                            info.as_mut_ptr()
                        },
                    )
                }
                Call::EnterContinuousTimeMode => (api().fmi2EnterContinuousTimeMode)(c),
                Call::CompletedIntegratorStep(nulls) => {
                    let (mut enter, mut terminate) = (fmi2False, fmi2False);
                    (api().fmi2CompletedIntegratorStep)(
                        c,
                        fmi2True,
                        if nulls & 1 != 0 {
                            null_mut()
                        } else {
                            &mut enter
                        },
                        if nulls & 2 != 0 {
                            null_mut()
                        } else {
                            &mut terminate
                        },
                    )
                }
                Call::SetTime(t) => (api().fmi2SetTime)(c, *t),
                Call::SetContinuousStates(values, null_array) => {
                    let x: Vec<f64> = values
                        .iter()
                        .zip(continuous_state_vrs().iter().cycle())
                        .map(|(x, vr)| x.resolve(*vr))
                        .collect();
                    (api().fmi2SetContinuousStates)(
                        c,
                        if *null_array { null() } else { x.as_ptr() },
                        x.len(),
                    )
                }
                Call::GetDerivatives(off, null_array)
                | Call::GetEventIndicators(off, null_array)
                | Call::GetContinuousStates(off, null_array)
                | Call::GetNominalsOfContinuousStates(off, null_array) => {
                    let (function, right): (
                        unsafe extern "C" fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status,
                        usize,
                    ) = match call {
                        Call::GetDerivatives(..) => {
                            (api().fmi2GetDerivatives, continuous_state_vrs().len())
                        }
                        Call::GetEventIndicators(..) => (
                            api().fmi2GetEventIndicators,
                            model().number_of_event_indicators,
                        ),
                        Call::GetContinuousStates(..) => {
                            (api().fmi2GetContinuousStates, continuous_state_vrs().len())
                        }
                        _ => (
                            api().fmi2GetNominalsOfContinuousStates,
                            continuous_state_vrs().len(),
                        ),
                    };
                    let n = right.saturating_add_signed(isize::from(*off));
                    let mut values = vec![f64::NAN; n];
                    let out = if *null_array {
                        null_mut()
                    } else {
                        values.as_mut_ptr()
                    };
                    let status = function(c, out, n);
                    if status == fmi2OK && !out.is_null() {
                        assert!(
                            values.iter().all(|x| x.is_finite()),
                            "{call:?} gave {values:?} with fmi2OK"
                        );
                    }
                    status
                }
            })
        }
    }
}

/// The `vr` and `value` pointers of a call, one of them null if `arrays` says so.
fn arrays_of<T>(vrs: &[u32], values: *mut T, arrays: Arrays) -> (*const u32, *mut T) {
    (
        if arrays == Arrays::NullVr {
            null()
        } else {
            vrs.as_ptr()
        },
        if arrays == Arrays::NullValue {
            null_mut()
        } else {
            values
        },
    )
}

fuzz_target!(|input: Input| {
    let other = common::initialized();
    let foreign_bytes = other.serialized_state();
    let mut foreign = null_mut();
    assert_eq!(other.get_state_into(&mut foreign), fmi2OK);
    let fmu_type = if input.model_exchange {
        fmi2ModelExchange
    } else {
        fmi2CoSimulation
    };
    let mut run = Run {
        model_exchange: input.model_exchange,
        fmu: common::instance(fmu_type, input.logging_on),
        other,
        foreign,
        foreign_bytes,
        states: Vec::new(),
        serialized: Vec::new(),
        bogus: Box::new([0x5354_4154_4542_4f47; 4]),
    };
    let start: &[Call] = match (input.start % 3, input.model_exchange) {
        (0, _) => &[],
        (1, _) => &[Call::EnterInitializationMode],
        (_, false) => &[Call::EnterInitializationMode, Call::ExitInitializationMode],
        (_, true) => &[
            Call::EnterInitializationMode,
            Call::ExitInitializationMode,
            Call::NewDiscreteStates(false),
            Call::EnterContinuousTimeMode,
        ],
    };
    for call in start {
        run.make(false, call);
    }
    for (on_null, call) in input.calls.iter().take(64) {
        run.make(*on_null, call);
    }
    run.make(false, &Call::GetAllReals);
    assert_eq!(run.other.free_state(&mut run.foreign), fmi2OK);
});
