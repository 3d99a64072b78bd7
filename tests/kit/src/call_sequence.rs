//! The random FMI call-sequence model, written once: a plain data model of
//! calls on a Co-Simulation or a Model Exchange instance, with random, often
//! wrong, arguments (a proptest strategy, [`sequence`]), and the reference
//! state machine that predicts each call's status (the fixture's `make`).
//! What must hold after each call: the process did not crash, the status is
//! one of the six, every `fmi2Error` was logged, what is plainly wrong is
//! refused (the other interface's functions among it), and no non-finite
//! Real is read with `fmi2OK`.
//!
//! The proptest property in `tests/abi/properties.rs` draws sequences from
//! the strategy with proptest's random numbers and runs them on the packaged
//! binary; the fuzz target `call_sequence` draws them from libFuzzer's bytes
//! (proptest's pass-through RNG) and runs them on the FMU crate linked in,
//! which the kit's `linked` feature selects.

#![allow(clippy::too_many_lines)]

use std::ffi::{CString, c_char, c_int, c_void};
use std::ptr::{null, null_mut};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::TestCaseError;

use crate::fmi2::*;
use crate::instance::Instance;
use crate::logger::{Log, callbacks, text};
use crate::model_description::{ModelDescription, Variable};
use crate::package::Fmu;

/// The FMU the sequences run on: the FMU crate linked in when the kit is
/// built with its `linked` feature (the fuzz targets), else the packaged one.
pub fn under_test() -> &'static Fmu {
    #[cfg(feature = "linked")]
    return crate::package::linked();
    #[cfg(not(feature = "linked"))]
    crate::package::packaged()
}

fn model() -> &'static ModelDescription {
    &under_test().model
}

fn api() -> &'static Api {
    &under_test().api
}

/// The corruptions of a serialized state that the properties try.
#[derive(Clone, Debug)]
pub enum Corruption {
    /// One bit flipped.
    Flip(Index),
    /// Cut short to fewer bytes than the state has.
    Truncate(Index),
    /// A range of bytes overwritten with other bytes.
    Overwrite { at: Index, with: Vec<u8> },
    /// Extra bytes after the state.
    Extend(Vec<u8>),
}

impl Corruption {
    pub fn apply(&self, bytes: &[u8]) -> Vec<u8> {
        let mut out = bytes.to_vec();
        match self {
            Corruption::Flip(bit) => {
                let bit = bit.index(bytes.len() * 8);
                out[bit / 8] ^= 1 << (bit % 8);
            }
            Corruption::Truncate(length) => out.truncate(length.index(bytes.len())),
            Corruption::Overwrite { at, with } => {
                let at = at.index(bytes.len());
                let end = (at + with.len()).min(bytes.len());
                out[at..end].copy_from_slice(&with[..end - at]);
            }
            Corruption::Extend(extra) => out.extend_from_slice(extra),
        }
        out
    }
}

pub fn corruption() -> impl Strategy<Value = Corruption> {
    prop_oneof![
        any::<Index>().prop_map(Corruption::Flip),
        any::<Index>().prop_map(Corruption::Truncate),
        (any::<Index>(), prop::collection::vec(any::<u8>(), 1..=24))
            .prop_map(|(at, with)| Corruption::Overwrite { at, with }),
        prop::collection::vec(any::<u8>(), 1..=16).prop_map(Corruption::Extend),
    ]
}

fn nx() -> usize {
    model().derivatives.len()
}

fn ni() -> usize {
    model().number_of_event_indicators
}

/// The value references of every Real variable, in the order of the description.
pub fn real_vrs() -> &'static [u32] {
    static VRS: OnceLock<Vec<u32>> = OnceLock::new();
    VRS.get_or_init(|| kinds(&["Real"]))
}

/// The value references read and written with `fmi2GetInteger`/`fmi2SetInteger`.
pub fn integer_vrs() -> &'static [u32] {
    static VRS: OnceLock<Vec<u32>> = OnceLock::new();
    VRS.get_or_init(|| kinds(&["Integer"]))
}

fn kinds(kinds: &[&str]) -> Vec<u32> {
    model()
        .variables
        .iter()
        .filter(|v| kinds.contains(&v.kind.as_str()))
        .map(|v| v.value_reference)
        .collect()
}

/// The variable with value reference `vr`, if there is one.
pub fn variable(vr: u32) -> Option<&'static Variable> {
    model().variables.iter().find(|v| v.value_reference == vr)
}

/// Calls made into the binary by the call-sequence property.
pub static CALLS: AtomicU64 = AtomicU64::new(0);

/// Counts one call into the binary.
pub fn counted<T>(call: impl FnOnce() -> T) -> T {
    CALLS.fetch_add(1, Ordering::Relaxed);
    call()
}

/// The component a call is made on.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Target {
    Live,
    Null,
}

/// A value reference: of any Real, of a Real input, of an Integer, or any
/// number (almost always no variable).
#[derive(Clone, Debug)]
enum Vr {
    Real(Index),
    Input(Index),
    Integer(Index),
    Number(u32),
}

impl Vr {
    fn resolve(&self) -> u32 {
        let pick = |vrs: &[u32], i: &Index| vrs[i.index(vrs.len())];
        match self {
            Vr::Real(i) => pick(real_vrs(), i),
            Vr::Input(i) => pick(real_input_vrs(), i),
            Vr::Integer(i) => pick(integer_vrs(), i),
            Vr::Number(n) => *n,
        }
    }
}

/// The value references of the Real inputs.
fn real_input_vrs() -> &'static [u32] {
    static VRS: OnceLock<Vec<u32>> = OnceLock::new();
    VRS.get_or_init(|| {
        model()
            .with_causality("input")
            .filter(|v| v.kind == "Real")
            .map(|v| v.value_reference)
            .collect()
    })
}

/// The value references of the continuous states, in the order of the state vector.
fn continuous_state_vrs() -> &'static [u32] {
    static VRS: OnceLock<Vec<u32>> = OnceLock::new();
    VRS.get_or_init(|| {
        model()
            .continuous_states()
            .iter()
            .map(|v| v.value_reference)
            .collect()
    })
}

fn value_reference() -> impl Strategy<Value = Vr> {
    prop_oneof![
        4 => any::<Index>().prop_map(Vr::Real),
        3 => any::<Index>().prop_map(Vr::Input),
        2 => any::<Index>().prop_map(Vr::Integer),
        2 => prop_oneof![
            Just(0u32),
            Just(6),
            Just(99),
            Just(135),
            Just(201),
            Just(u32::MAX),
            any::<u32>()
        ]
        .prop_map(Vr::Number),
    ]
}

/// A Real argument; `Valid` and `OutOfRange` are placed by the variable's
/// range; `Extreme` is a finite number far from any physical value, which
/// the variable's range may or may not admit.
#[derive(Clone, Copy, Debug)]
enum RealArg {
    Valid(f64),
    OutOfRange(f64),
    Extreme(f64),
    NaN,
    Infinity,
    NegativeInfinity,
}

fn real_arg() -> impl Strategy<Value = RealArg> {
    prop_oneof![
        6 => (0.0..=1.0f64).prop_map(RealArg::Valid),
        2 => (0.0..=1.0f64).prop_map(RealArg::OutOfRange),
        1 => prop::sample::select(&[1e160, -1e160, 1e300, -1e300, f64::MAX, f64::MIN, f64::MIN_POSITIVE, 5e-324][..])
            .prop_map(RealArg::Extreme),
        1 => Just(RealArg::NaN),
        1 => Just(RealArg::Infinity),
        1 => Just(RealArg::NegativeInfinity),
    ]
}

impl RealArg {
    fn resolve(self, variable: Option<&Variable>) -> f64 {
        let (min, max, start) = variable.map_or((None, None, None), |v| (v.min, v.max, v.start));
        let valid = |u: f64| match (min, max, start) {
            (Some(min), Some(max), _) => min + u * (max - min),
            (_, _, Some(start)) if start != 0.0 => start * (0.5 + 1.5 * u),
            (Some(min), None, _) => min + u,
            _ => 2.0 * u - 1.0,
        };
        match self {
            RealArg::Valid(u) => valid(u),
            RealArg::OutOfRange(u) => match (min, max) {
                (_, Some(max)) if u >= 0.5 => max + 0.01 + 1000.0 * (u - 0.5),
                (Some(min), _) => min - 0.01 - 1000.0 * u,
                (None, Some(max)) => max + 0.01 + 1000.0 * u,
                // Nothing is out of an unbounded range.
                (None, None) => valid(u),
            },
            RealArg::Extreme(x) => x,
            RealArg::NaN => f64::NAN,
            RealArg::Infinity => f64::INFINITY,
            RealArg::NegativeInfinity => f64::NEG_INFINITY,
        }
    }

    fn is_finite(self) -> bool {
        matches!(
            self,
            RealArg::Valid(_) | RealArg::OutOfRange(_) | RealArg::Extreme(_)
        )
    }
}

/// An Integer argument: a value the variable admits, or any number.
#[derive(Clone, Copy, Debug)]
enum IntArg {
    Valid(f64),
    Number(i32),
}

fn int_arg() -> impl Strategy<Value = IntArg> {
    prop_oneof![
        3 => (0.0..1.0f64).prop_map(IntArg::Valid),
        2 => prop_oneof![
            Just(0i32),
            Just(-1),
            Just(3),
            Just(6),
            Just(i32::MIN),
            Just(i32::MAX),
            any::<i32>()
        ]
        .prop_map(IntArg::Number),
    ]
}

impl IntArg {
    fn resolve(self, variable: Option<&Variable>) -> i32 {
        match self {
            IntArg::Number(n) => n,
            IntArg::Valid(u) => match variable.map(|v| (v.min, v.max)) {
                Some((Some(min), Some(max))) => {
                    (min + (u * (max - min + 1.0)).floor()).min(max) as i32
                }
                _ => 1,
            },
        }
    }
}

/// The arrays of a call with `n` elements: as they should be, or one of them null.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Arrays {
    Valid,
    NullVr,
    NullValue,
}

fn arrays() -> impl Strategy<Value = Arrays> {
    prop_oneof![8 => Just(Arrays::Valid), 1 => Just(Arrays::NullVr), 1 => Just(Arrays::NullValue)]
}

/// An `fmi2FMUstate` argument.
#[derive(Clone, Debug)]
enum StateRef {
    /// One this instance handed out earlier, maybe freed since.
    Earlier(Index),
    /// A live state of another instance.
    Foreign,
    /// The address of something that is no state.
    Bogus,
    Null,
}

fn state_ref() -> impl Strategy<Value = StateRef> {
    prop_oneof![
        6 => any::<Index>().prop_map(StateRef::Earlier),
        1 => Just(StateRef::Foreign),
        1 => Just(StateRef::Bogus),
        1 => Just(StateRef::Null),
    ]
}

/// An `fmi2FMUstate*` argument: the importer's slot and what it holds.
#[derive(Clone, Debug)]
enum Slot {
    /// Holding null: a new state is wanted.
    Fresh,
    /// Holding a state this instance handed out earlier, maybe freed since.
    Earlier(Index),
    Foreign,
    Bogus,
    /// The slot's pointer itself is null.
    NullPointer,
}

fn slot() -> impl Strategy<Value = Slot> {
    prop_oneof![
        4 => Just(Slot::Fresh),
        4 => any::<Index>().prop_map(Slot::Earlier),
        1 => Just(Slot::Foreign),
        1 => Just(Slot::Bogus),
        1 => Just(Slot::NullPointer),
    ]
}

/// The bytes given to `fmi2DeSerializeFMUstate`.
#[derive(Clone, Debug)]
enum Bytes {
    /// A state this instance serialized earlier.
    Earlier(Index),
    /// A state another instance of the FMU serialized.
    OtherInstance,
    Corrupted(Index, Corruption),
    Random(Vec<u8>),
    /// A null pointer with this size.
    Null(usize),
}

fn serialized_bytes() -> impl Strategy<Value = Bytes> {
    prop_oneof![
        4 => any::<Index>().prop_map(Bytes::Earlier),
        2 => Just(Bytes::OtherInstance),
        4 => (any::<Index>(), corruption()).prop_map(|(i, c)| Bytes::Corrupted(i, c)),
        1 => prop::collection::vec(any::<u8>(), 0..600).prop_map(Bytes::Random),
        1 => prop_oneof![Just(0usize), Just(1), 1..4096usize].prop_map(Bytes::Null),
    ]
}

/// The buffer given to `fmi2SerializeFMUstate`.
#[derive(Clone, Debug)]
enum Buffer {
    /// As large as `fmi2SerializedFMUstateSize` says.
    Exact,
    Short(Index),
    Long(usize),
    Null,
}

fn buffer() -> impl Strategy<Value = Buffer> {
    prop_oneof![
        6 => Just(Buffer::Exact),
        1 => any::<Index>().prop_map(Buffer::Short),
        1 => (1..64usize).prop_map(Buffer::Long),
        1 => Just(Buffer::Null),
    ]
}

/// `currentCommunicationPoint`, relative to the FMU's time.
#[derive(Clone, Copy, Debug)]
enum TimeArg {
    Current,
    /// The FMU's time with round-off, as importers that add up steps pass it.
    RoundOff(i8),
    /// The FMU's time plus this.
    Off(f64),
    NaN,
    Infinity,
}

fn time_arg() -> impl Strategy<Value = TimeArg> {
    prop_oneof![
        8 => Just(TimeArg::Current),
        2 => any::<i8>().prop_map(TimeArg::RoundOff),
        2 => prop_oneof![-1.0..-0.01f64, 0.01..1.0f64].prop_map(TimeArg::Off),
        1 => Just(TimeArg::NaN),
        1 => Just(TimeArg::Infinity),
    ]
}

/// `communicationStepSize`.
#[derive(Clone, Copy, Debug)]
enum StepArg {
    Small(f64),
    Zero,
    Negative(f64),
    NaN,
    Infinity,
    NegativeInfinity,
    /// Long stretches of simulated time, compared with the other steps.
    Huge(f64),
    /// The smallest positive double.
    Subnormal,
}

fn step_arg() -> impl Strategy<Value = StepArg> {
    prop_oneof![
        12 => (1e-4..0.05f64).prop_map(StepArg::Small),
        1 => Just(StepArg::Zero),
        1 => prop_oneof![Just(-0.0f64), -1.0..-1e-9f64, Just(f64::MIN)].prop_map(StepArg::Negative),
        1 => Just(StepArg::NaN),
        1 => Just(StepArg::Infinity),
        1 => Just(StepArg::NegativeInfinity),
        1 => prop_oneof![Just(50.0f64), Just(1e3)].prop_map(StepArg::Huge),
        1 => Just(StepArg::Subnormal),
    ]
}

impl StepArg {
    fn value(self) -> f64 {
        match self {
            StepArg::Small(h) | StepArg::Negative(h) | StepArg::Huge(h) => h,
            StepArg::Zero => 0.0,
            StepArg::NaN => f64::NAN,
            StepArg::Infinity => f64::INFINITY,
            StepArg::NegativeInfinity => f64::NEG_INFINITY,
            StepArg::Subnormal => f64::from_bits(1),
        }
    }
}

/// A double argument of `fmi2SetupExperiment`.
fn experiment_number() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => Just(0.0f64),
        4 => 1e-8..1e-3f64,
        2 => 0.5..20.0f64,
        1 => Just(-1.0f64),
        1 => Just(1e-20f64),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
    ]
}

/// The `categories` of `fmi2SetDebugLogging`.
#[derive(Clone, Debug)]
enum Categories {
    /// Names of the model description's categories (none means all).
    Known(Vec<Index>),
    Unknown,
    /// A null name among them.
    NullName,
    /// A null array of this many names.
    NullArray(usize),
}

const CATEGORIES: [&str; 4] = ["logEvents", "logStatusWarning", "logStatusError", "logAll"];

fn categories() -> impl Strategy<Value = Categories> {
    prop_oneof![
        6 => prop::collection::vec(any::<Index>(), 0..4).prop_map(Categories::Known),
        1 => Just(Categories::Unknown),
        1 => Just(Categories::NullName),
        1 => (1..4usize).prop_map(Categories::NullArray),
    ]
}

/// An `fmi2Instantiate` that must be refused, next to the instance under test.
#[derive(Clone, Copy, Debug)]
enum Refused {
    /// An `fmi2Type` that is neither `fmi2ModelExchange` nor `fmi2CoSimulation`.
    OtherType(c_int),
    WrongGuid,
    NullGuid,
    NullName,
    EmptyName,
    NullFunctions,
}

fn refused() -> impl Strategy<Value = Refused> {
    prop_oneof![
        prop_oneof![Just(-1), Just(2), any::<c_int>()].prop_map(Refused::OtherType),
        Just(Refused::WrongGuid),
        Just(Refused::NullGuid),
        Just(Refused::NullName),
        Just(Refused::EmptyName),
        Just(Refused::NullFunctions),
    ]
}

/// The interface an instance is instantiated for.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Interface {
    CoSimulation,
    ModelExchange,
}

impl Interface {
    fn fmu_type(self) -> c_int {
        match self {
            Interface::CoSimulation => fmi2CoSimulation,
            Interface::ModelExchange => fmi2ModelExchange,
        }
    }
}

fn interface() -> impl Strategy<Value = Interface> {
    prop_oneof![
        Just(Interface::CoSimulation),
        Just(Interface::ModelExchange)
    ]
}

/// The length announced with an array of a Model Exchange function (`nx` or
/// `ni`), and whether the array is null.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Length {
    Right,
    /// The right length plus this (never 0), at least 0.
    Off(i8),
    /// The right length, and a null array.
    Null,
}

fn length() -> impl Strategy<Value = Length> {
    prop_oneof![
        8 => Just(Length::Right),
        1 => prop_oneof![-7..=-1i8, 1..=3i8].prop_map(Length::Off),
        1 => Just(Length::Null),
    ]
}

impl Length {
    /// The length announced when `n` is right.
    fn of(self, n: usize) -> usize {
        match self {
            Length::Right | Length::Null => n,
            Length::Off(k) => usize::try_from(n as i64 + i64::from(k)).unwrap_or(0),
        }
    }

    /// Whether the call must be refused for it.
    fn is_wrong(self, n: usize) -> bool {
        self.of(n) != n || (self == Length::Null && n > 0)
    }
}

/// Which out-pointer of `fmi2CompletedIntegratorStep` is null, if any.
#[derive(Clone, Copy, Debug, PartialEq)]
enum NullFlag {
    Neither,
    EnterEventMode,
    TerminateSimulation,
}

fn null_flag() -> impl Strategy<Value = NullFlag> {
    prop_oneof![
        6 => Just(NullFlag::Neither),
        1 => Just(NullFlag::EnterEventMode),
        1 => Just(NullFlag::TerminateSimulation),
    ]
}

/// One call of the sequence, with its arguments.
#[derive(Clone, Debug)]
enum Call {
    GetTypesPlatform,
    GetVersion,
    SetDebugLogging(bool, Categories),
    Instantiate(Refused),
    /// A right `fmi2Instantiate` of either interface next to the instance
    /// under test, freed at once.
    InstantiateAndFree(Interface),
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
    SetReal(Vec<(Vr, RealArg)>, Arrays),
    SetInteger(Vec<(Vr, IntArg)>, Arrays),
    SetBoolean(Vec<(Vr, bool)>, Arrays),
    SetString(Vec<Vr>, Arrays),
    GetFMUstate(Slot),
    SetFMUstate(StateRef),
    FreeFMUstate(Slot),
    SerializedFMUstateSize(StateRef, bool),
    SerializeFMUstate(StateRef, Buffer),
    DeSerializeFMUstate(Bytes, Slot),
    GetDirectionalDerivative(Vec<Vr>, Vec<Vr>, Arrays),
    SetRealInputDerivatives(Vec<Vr>, Arrays),
    GetRealOutputDerivatives(Vec<Vr>, Arrays),
    DoStep(TimeArg, StepArg, bool),
    CancelStep,
    GetStatus(c_int, bool),
    GetRealStatus(c_int, bool),
    GetIntegerStatus(c_int, bool),
    GetBooleanStatus(c_int, bool),
    GetStringStatus(c_int, bool),
    EnterEventMode,
    NewDiscreteStates(bool),
    EnterContinuousTimeMode,
    CompletedIntegratorStep(NullFlag),
    SetTime(f64),
    SetContinuousStates(Vec<RealArg>, Length),
    GetDerivatives(Length),
    GetEventIndicators(Length),
    GetContinuousStates(Length),
    GetNominalsOfContinuousStates(Length),
}

impl Call {
    /// The interface whose function this is, `None` for the common ones.
    fn interface(&self) -> Option<Interface> {
        match self {
            Call::SetRealInputDerivatives(..)
            | Call::GetRealOutputDerivatives(..)
            | Call::DoStep(..)
            | Call::CancelStep
            | Call::GetStatus(..)
            | Call::GetRealStatus(..)
            | Call::GetIntegerStatus(..)
            | Call::GetBooleanStatus(..)
            | Call::GetStringStatus(..) => Some(Interface::CoSimulation),
            Call::EnterEventMode
            | Call::NewDiscreteStates(_)
            | Call::EnterContinuousTimeMode
            | Call::CompletedIntegratorStep(_)
            | Call::SetTime(_)
            | Call::SetContinuousStates(..)
            | Call::GetDerivatives(_)
            | Call::GetEventIndicators(_)
            | Call::GetContinuousStates(_)
            | Call::GetNominalsOfContinuousStates(_) => Some(Interface::ModelExchange),
            _ => None,
        }
    }
}

fn vrs() -> impl Strategy<Value = Vec<Vr>> {
    prop::collection::vec(value_reference(), 0..5)
}

fn status_kind() -> impl Strategy<Value = c_int> {
    prop_oneof![6 => 0..=3, 1 => Just(-1), 1 => Just(4), 1 => any::<c_int>()]
}

/// A null `value` pointer in one call out of eight.
fn null_out() -> impl Strategy<Value = bool> {
    prop::bool::weighted(0.125)
}

fn call() -> impl Strategy<Value = Call> {
    prop_oneof![
        1 => Just(Call::GetTypesPlatform),
        1 => Just(Call::GetVersion),
        1 => (any::<bool>(), categories()).prop_map(|(on, c)| Call::SetDebugLogging(on, c)),
        1 => refused().prop_map(Call::Instantiate),
        1 => interface().prop_map(Call::InstantiateAndFree),
        1 => Just(Call::FreeInstanceNull),
        2 => (prop::option::of(experiment_number()), experiment_number(), prop::option::of(experiment_number()))
            .prop_map(|(tolerance, start, stop)| Call::SetupExperiment(tolerance, start, stop)),
        3 => Just(Call::EnterInitializationMode),
        3 => Just(Call::ExitInitializationMode),
        1 => Just(Call::Terminate),
        1 => Just(Call::Reset),
        3 => (vrs(), arrays()).prop_map(|(v, a)| Call::GetReal(v, a)),
        4 => Just(Call::GetAllReals),
        2 => (vrs(), arrays()).prop_map(|(v, a)| Call::GetInteger(v, a)),
        1 => (vrs(), arrays()).prop_map(|(v, a)| Call::GetBoolean(v, a)),
        1 => (vrs(), arrays()).prop_map(|(v, a)| Call::GetString(v, a)),
        5 => (prop::collection::vec((value_reference(), real_arg()), 0..4), arrays())
            .prop_map(|(v, a)| Call::SetReal(v, a)),
        2 => (prop::collection::vec((value_reference(), int_arg()), 0..4), arrays())
            .prop_map(|(v, a)| Call::SetInteger(v, a)),
        1 => (prop::collection::vec((value_reference(), any::<bool>()), 0..3), arrays())
            .prop_map(|(v, a)| Call::SetBoolean(v, a)),
        1 => (vrs(), arrays()).prop_map(|(v, a)| Call::SetString(v, a)),
        3 => slot().prop_map(Call::GetFMUstate),
        3 => state_ref().prop_map(Call::SetFMUstate),
        2 => slot().prop_map(Call::FreeFMUstate),
        1 => (state_ref(), null_out()).prop_map(|(s, n)| Call::SerializedFMUstateSize(s, n)),
        3 => (state_ref(), buffer()).prop_map(|(s, b)| Call::SerializeFMUstate(s, b)),
        3 => (serialized_bytes(), slot()).prop_map(|(b, s)| Call::DeSerializeFMUstate(b, s)),
        1 => (vrs(), vrs(), arrays()).prop_map(|(u, k, a)| Call::GetDirectionalDerivative(u, k, a)),
        1 => (vrs(), arrays()).prop_map(|(v, a)| Call::SetRealInputDerivatives(v, a)),
        1 => (vrs(), arrays()).prop_map(|(v, a)| Call::GetRealOutputDerivatives(v, a)),
        10 => (time_arg(), step_arg(), any::<bool>()).prop_map(|(t, h, n)| Call::DoStep(t, h, n)),
        1 => Just(Call::CancelStep),
        1 => (status_kind(), null_out()).prop_map(|(k, n)| Call::GetStatus(k, n)),
        2 => (status_kind(), null_out()).prop_map(|(k, n)| Call::GetRealStatus(k, n)),
        1 => (status_kind(), null_out()).prop_map(|(k, n)| Call::GetIntegerStatus(k, n)),
        1 => (status_kind(), null_out()).prop_map(|(k, n)| Call::GetBooleanStatus(k, n)),
        1 => (status_kind(), null_out()).prop_map(|(k, n)| Call::GetStringStatus(k, n)),
        3 => Just(Call::EnterEventMode),
        3 => null_out().prop_map(Call::NewDiscreteStates),
        3 => Just(Call::EnterContinuousTimeMode),
        2 => null_flag().prop_map(Call::CompletedIntegratorStep),
        3 => experiment_number().prop_map(Call::SetTime),
        5 => (prop::collection::vec(real_arg(), nx()), length())
            .prop_map(|(x, n)| Call::SetContinuousStates(x, n)),
        5 => length().prop_map(Call::GetDerivatives),
        2 => length().prop_map(Call::GetEventIndicators),
        2 => length().prop_map(Call::GetContinuousStates),
        1 => length().prop_map(Call::GetNominalsOfContinuousStates),
    ]
}

/// The state of the state machine a sequence starts from, reached with right calls.
#[derive(Clone, Copy, Debug)]
enum Start {
    Instantiated,
    ExperimentSetUp,
    InitializationMode,
    Stepping(u8),
    Terminated,
}

fn start() -> impl Strategy<Value = Start> {
    prop_oneof![
        2 => Just(Start::Instantiated),
        1 => Just(Start::ExperimentSetUp),
        2 => Just(Start::InitializationMode),
        4 => (0..4u8).prop_map(Start::Stepping),
        1 => Just(Start::Terminated),
    ]
}

/// A random sequence: how the instance is instantiated, where it starts, the
/// calls (each on the live instance or on null).
#[derive(Clone, Debug)]
pub struct Sequence {
    interface: Interface,
    logging_on: bool,
    visible: bool,
    start: Start,
    calls: Vec<(Target, Call)>,
}

pub fn sequence() -> impl Strategy<Value = Sequence> {
    let target = prop_oneof![19 => Just(Target::Live), 1 => Just(Target::Null)];
    (
        interface(),
        any::<bool>(),
        any::<bool>(),
        start(),
        prop::collection::vec((target, call()), 1..=40),
    )
        .prop_map(|(interface, logging_on, visible, start, calls)| Sequence {
            interface,
            logging_on,
            visible,
            start,
            calls,
        })
}

/// Instantiates through the raw symbol with the harness's recording logger.
fn instantiate(
    name: Option<&str>,
    fmu_type: c_int,
    guid: Option<&str>,
    log: Option<&Log>,
    visible: bool,
    logging_on: bool,
) -> fmi2Component {
    let name = name.map(|n| CString::new(n).expect("no NUL"));
    let guid = guid.map(|g| CString::new(g).expect("no NUL"));
    let functions = log.map(callbacks);
    let pointer = |s: &Option<CString>| s.as_ref().map_or(null(), |s| s.as_ptr());
    // SAFETY: null or valid strings; null or valid callbacks whose log
    // outlives the instance (the caller keeps it).
    counted(|| unsafe {
        (api().fmi2Instantiate)(
            pointer(&name),
            fmu_type,
            pointer(&guid),
            c"file:///nonexistent/resources".as_ptr(),
            functions.as_ref().map_or(null(), |f| f),
            visible.into(),
            logging_on.into(),
        )
    })
}

/// What one sequence works with besides the instance under test.
struct Fixture {
    interface: Interface,
    fmu: Instance,
    /// Another live instance, whose state is foreign to the one under test.
    other: Instance,
    foreign_state: fmi2FMUstate,
    foreign_bytes: Vec<u8>,
    /// Every state the instance under test handed out, freed ones included.
    states: Vec<fmi2FMUstate>,
    /// Every state it serialized.
    serialized: Vec<Vec<u8>>,
    /// Something at an address that is no FMU state.
    bogus: Box<[u64; 8]>,
}

/// Why a call must return `fmi2Error` whatever the state, if it must.
#[derive(Debug, Default)]
struct Refusal(Option<String>);

impl Refusal {
    /// The call must be refused if `condition`, for `reason` (the first one given).
    fn because(&mut self, condition: bool, reason: &str) {
        if condition && self.0.is_none() {
            self.0 = Some(reason.into());
        }
    }
}

/// `Err` with `message` unless `condition`.
fn require(condition: bool, message: impl FnOnce() -> String) -> Result<(), TestCaseError> {
    if condition {
        Ok(())
    } else {
        Err(TestCaseError::fail(message()))
    }
}

impl Fixture {
    fn new(sequence: &Sequence) -> Result<Fixture, TestCaseError> {
        let log = Box::new(Log::default());
        let c = instantiate(
            Some("sequence"),
            sequence.interface.fmu_type(),
            Some(&model().guid),
            Some(&log),
            sequence.visible,
            sequence.logging_on,
        );
        require(!c.is_null(), || {
            format!("fmi2Instantiate: {:?}", log.messages())
        })?;
        let fmu = Instance {
            fmu: under_test(),
            api: api(),
            c,
            log,
        };
        let other = Instance::of(under_test(), "other", fmi2CoSimulation, &model().guid, true)
            .expect("fmi2Instantiate")
            .initialize(None, &[("delta", 0.1)]);
        require(counted(|| other.do_step(0.0, 0.01)) == fmi2OK, || {
            "other instance".into()
        })?;
        let (status, foreign_state) = counted(|| other.get_state());
        require(status == fmi2OK, || "other instance's state".into())?;
        let (status, foreign_bytes) = counted(|| other.serialize(foreign_state));
        require(status == fmi2OK, || {
            "other instance's serialized state".into()
        })?;
        let mut fixture = Fixture {
            interface: sequence.interface,
            fmu,
            other,
            foreign_state,
            foreign_bytes,
            states: Vec::new(),
            serialized: Vec::new(),
            bogus: Box::new([0x5354_4154_4542_4f47; 8]),
        };
        fixture.reach(sequence.start)?;
        Ok(fixture)
    }

    /// Brings the fresh instance to `start` with right calls, each checked.
    fn reach(&mut self, start: Start) -> Result<(), TestCaseError> {
        let mut calls = vec![];
        match start {
            Start::Instantiated => {}
            Start::ExperimentSetUp => calls.push(Call::SetupExperiment(Some(1e-6), 0.0, None)),
            Start::InitializationMode => calls.push(Call::EnterInitializationMode),
            Start::Stepping(steps) => {
                calls.extend([Call::EnterInitializationMode, Call::ExitInitializationMode]);
                match self.interface {
                    Interface::CoSimulation => calls.extend(
                        (0..steps)
                            .map(|_| Call::DoStep(TimeArg::Current, StepArg::Small(0.01), true)),
                    ),
                    Interface::ModelExchange => calls.extend([
                        Call::NewDiscreteStates(false),
                        Call::EnterContinuousTimeMode,
                    ]),
                }
            }
            Start::Terminated => {
                calls.extend([
                    Call::EnterInitializationMode,
                    Call::ExitInitializationMode,
                    Call::Terminate,
                ]);
            }
        }
        for call in calls {
            let status = self.make(Target::Live, &call)?;
            require(status == fmi2OK, || {
                format!(
                    "{call:?} on the way to {start:?}: {status}, {:?}",
                    self.fmu.log.messages()
                )
            })?;
        }
        if let (Start::Stepping(steps), Interface::ModelExchange) = (start, self.interface) {
            for step in 1..=steps {
                self.euler_step(f64::from(step) * 0.01, 0.01)?;
            }
        }
        Ok(())
    }

    /// One explicit Euler step of `h` to `t` of the Model Exchange instance
    /// in continuous-time mode, every call checked.
    fn euler_step(&self, t: f64, h: f64) -> Result<(), TestCaseError> {
        let fmu = &self.fmu;
        let (status, dx) = counted(|| fmu.get_derivatives(nx()));
        require(status == fmi2OK, || format!("fmi2GetDerivatives: {status}"))?;
        let (status, mut x) = counted(|| fmu.get_continuous_states(nx()));
        require(status == fmi2OK, || {
            format!("fmi2GetContinuousStates: {status}")
        })?;
        for (x, dx) in x.iter_mut().zip(&dx) {
            *x += h * dx;
        }
        require(counted(|| fmu.set_time(t)) == fmi2OK, || {
            "fmi2SetTime".into()
        })?;
        let status = counted(|| fmu.set_continuous_states(&x));
        require(status == fmi2OK, || {
            format!("fmi2SetContinuousStates: {status}")
        })
    }

    fn c(&self, target: Target) -> fmi2Component {
        match target {
            Target::Live => self.fmu.c,
            Target::Null => null_mut(),
        }
    }

    fn state(&self, state: &StateRef) -> fmi2FMUstate {
        match state {
            StateRef::Earlier(i) if !self.states.is_empty() => {
                self.states[i.index(self.states.len())]
            }
            StateRef::Earlier(_) | StateRef::Null => null_mut(),
            StateRef::Foreign => self.foreign_state,
            StateRef::Bogus => self.bogus_address(),
        }
    }

    fn bogus_address(&self) -> fmi2FMUstate {
        std::ptr::from_ref(&*self.bogus).cast_mut().cast::<c_void>()
    }

    /// The content of a slot, and whether the slot is no valid place for a
    /// state: a null pointer, or holding something this instance never made.
    fn slot(&self, slot: &Slot) -> (Option<fmi2FMUstate>, bool) {
        match slot {
            Slot::Fresh => (Some(null_mut()), false),
            Slot::Earlier(i) if !self.states.is_empty() => {
                (Some(self.states[i.index(self.states.len())]), false)
            }
            Slot::Earlier(_) => (Some(null_mut()), false),
            Slot::Foreign => (Some(self.foreign_state), true),
            Slot::Bogus => (Some(self.bogus_address()), true),
            Slot::NullPointer => (None, true),
        }
    }

    fn remember(&mut self, state: fmi2FMUstate) {
        if !state.is_null() && !self.states.contains(&state) {
            self.states.push(state);
        }
    }

    /// The FMU's time as `fmi2GetRealStatus(fmi2LastSuccessfulTime)` says, if it says.
    fn time(&self) -> Option<f64> {
        let mut t = f64::NAN;
        // SAFETY: a live instance and a place for the time.
        let status = counted(|| unsafe {
            (self.fmu.api.fmi2GetRealStatus)(self.fmu.c, fmi2LastSuccessfulTime, &mut t)
        });
        (status == fmi2OK).then_some(t)
    }

    /// Makes `call` on `target` and checks what holds for every call; returns its status.
    fn make(&mut self, target: Target, call: &Call) -> Result<fmi2Status, TestCaseError> {
        let mut must_fail = Refusal::default();
        must_fail.because(target == Target::Null, "the component is null");
        must_fail.because(
            call.interface().is_some_and(|own| own != self.interface),
            "a function of the other interface",
        );
        let c = self.c(target);
        let mut probe = None;
        if let Call::DoStep(TimeArg::Current | TimeArg::RoundOff(_) | TimeArg::Off(_), ..) = call
            && self.interface == Interface::CoSimulation
        {
            probe = self.time();
        }
        self.fmu.log.clear();
        let status = match call {
            Call::GetTypesPlatform
            | Call::GetVersion
            | Call::Instantiate(_)
            | Call::InstantiateAndFree(_)
            | Call::FreeInstanceNull => {
                return self.without_instance(call);
            }
            Call::SetDebugLogging(..)
            | Call::SetupExperiment(..)
            | Call::EnterInitializationMode
            | Call::ExitInitializationMode
            | Call::Terminate
            | Call::Reset => self.lifecycle(c, call, &mut must_fail),
            Call::GetReal(..)
            | Call::GetAllReals
            | Call::GetInteger(..)
            | Call::GetBoolean(..)
            | Call::GetString(..)
            | Call::SetReal(..)
            | Call::SetInteger(..)
            | Call::SetBoolean(..)
            | Call::SetString(..) => self.variables(c, call, &mut must_fail)?,
            Call::GetFMUstate(_)
            | Call::SetFMUstate(_)
            | Call::FreeFMUstate(_)
            | Call::SerializedFMUstateSize(..)
            | Call::SerializeFMUstate(..)
            | Call::DeSerializeFMUstate(..) => self.fmu_states(c, call, &mut must_fail)?,
            Call::EnterEventMode
            | Call::NewDiscreteStates(_)
            | Call::EnterContinuousTimeMode
            | Call::CompletedIntegratorStep(_)
            | Call::SetTime(_)
            | Call::SetContinuousStates(..)
            | Call::GetDerivatives(_)
            | Call::GetEventIndicators(_)
            | Call::GetContinuousStates(_)
            | Call::GetNominalsOfContinuousStates(_) => {
                self.model_exchange(c, call, &mut must_fail)?
            }
            _ => self.stepping(c, call, probe, &mut must_fail)?,
        };
        require(STATUSES.contains(&status), || {
            format!("{call:?} returned {status}, which is no fmi2Status")
        })?;
        if let Some(reason) = &must_fail.0 {
            require(status == fmi2Error, || {
                format!(
                    "{call:?} on {target:?} ({reason}) returned {status}, not fmi2Error; log {:?}",
                    self.fmu.log.messages()
                )
            })?;
        }
        if status == fmi2Error && target == Target::Live {
            require(!self.fmu.log.errors().is_empty(), || {
                format!(
                    "{call:?} returned fmi2Error without an fmi2Error message; log {:?}",
                    self.fmu.log.messages()
                )
            })?;
        }
        Ok(status)
    }
    /// Calls that need no instance: the platform, the version, refused instantiations, freeing null.
    fn without_instance(&self, call: &Call) -> Result<fmi2Status, TestCaseError> {
        let api = self.fmu.api;
        match call {
            Call::GetTypesPlatform | Call::GetVersion => {
                // SAFETY: both take no argument and return a static string.
                let (s, expected) = counted(|| unsafe {
                    match call {
                        Call::GetTypesPlatform => ((api.fmi2GetTypesPlatform)(), "default"),
                        _ => ((api.fmi2GetVersion)(), "2.0"),
                    }
                });
                require(text(s).as_deref() == Some(expected), || {
                    format!("{call:?} gave {:?}", text(s))
                })?;
                Ok(fmi2OK)
            }
            Call::Instantiate(refused) => {
                let log = Box::new(Log::default());
                let guid = model().guid.as_str();
                let (name, fmu_type, guid, functions) = match refused {
                    Refused::OtherType(t) if [fmi2ModelExchange, fmi2CoSimulation].contains(t) => {
                        (Some("refused"), 7, Some(guid), true)
                    }
                    Refused::OtherType(t) => (Some("refused"), *t, Some(guid), true),
                    Refused::WrongGuid => (
                        Some("refused"),
                        fmi2CoSimulation,
                        Some("{00000000-0000-0000-0000-000000000000}"),
                        true,
                    ),
                    Refused::NullGuid => (Some("refused"), fmi2CoSimulation, None, true),
                    Refused::NullName => (None, fmi2CoSimulation, Some(guid), true),
                    Refused::EmptyName => (Some(""), fmi2CoSimulation, Some(guid), true),
                    Refused::NullFunctions => {
                        (Some("refused"), fmi2CoSimulation, Some(guid), false)
                    }
                };
                let instance = instantiate(
                    name,
                    fmu_type,
                    guid,
                    functions.then_some(&*log),
                    true,
                    false,
                );
                if !instance.is_null() {
                    // SAFETY: the instance just returned, freed once.
                    counted(|| unsafe { (api.fmi2FreeInstance)(instance) });
                    return Err(TestCaseError::fail(format!("{refused:?} was instantiated")));
                }
                require(!functions || !log.errors().is_empty(), || {
                    format!("{refused:?} refused without a message")
                })?;
                Ok(fmi2OK)
            }
            Call::InstantiateAndFree(interface) => {
                let log = Box::new(Log::default());
                let instance = instantiate(
                    Some("next to it"),
                    interface.fmu_type(),
                    Some(&model().guid),
                    Some(&log),
                    false,
                    true,
                );
                require(!instance.is_null(), || {
                    format!("{interface:?} was refused: {:?}", log.messages())
                })?;
                // SAFETY: the instance just returned, freed once.
                counted(|| unsafe { (api.fmi2FreeInstance)(instance) });
                require(log.errors().is_empty(), || {
                    format!("{interface:?}: {:?}", log.errors())
                })?;
                Ok(fmi2OK)
            }
            Call::FreeInstanceNull => {
                // SAFETY: null is no instance; the FMU must ignore it.
                counted(|| unsafe { (api.fmi2FreeInstance)(null_mut()) });
                Ok(fmi2OK)
            }
            _ => unreachable!("{call:?} needs an instance"),
        }
    }

    /// fmi2SetDebugLogging, fmi2SetupExperiment and the calls that move the state machine.
    fn lifecycle(&mut self, c: fmi2Component, call: &Call, must_fail: &mut Refusal) -> fmi2Status {
        let api = self.fmu.api;
        match call {
            Call::SetDebugLogging(on, categories) => {
                let names: Vec<CString> = CATEGORIES
                    .iter()
                    .map(|n| CString::new(*n).unwrap())
                    .collect();
                let (pointers, n): (Vec<fmi2String>, usize) = match categories {
                    Categories::Known(indices) => {
                        let p: Vec<fmi2String> = indices
                            .iter()
                            .map(|i| names[i.index(names.len())].as_ptr())
                            .collect();
                        let n = p.len();
                        (p, n)
                    }
                    Categories::Unknown => (vec![c"logEverything".as_ptr()], 1),
                    Categories::NullName => (vec![names[0].as_ptr(), null()], 2),
                    Categories::NullArray(n) => (vec![], *n),
                };
                must_fail.because(
                    matches!(categories, Categories::Unknown),
                    "an unknown category",
                );
                must_fail.because(
                    matches!(categories, Categories::NullName),
                    "a null category name",
                );
                must_fail.because(
                    matches!(categories, Categories::NullArray(_)),
                    "a null array of categories",
                );
                let array = if pointers.is_empty() {
                    null()
                } else {
                    pointers.as_ptr()
                };
                // SAFETY: `n` valid strings at `array`, or a null array.
                counted(|| unsafe { (api.fmi2SetDebugLogging)(c, (*on).into(), n, array) })
            }
            Call::SetupExperiment(tolerance, start, stop) => {
                must_fail.because(
                    tolerance.is_some_and(|t| !t.is_finite()),
                    "a non-finite tolerance",
                );
                must_fail.because(!start.is_finite(), "a non-finite start time");
                must_fail.because(
                    stop.is_some_and(|t| !t.is_finite()),
                    "a non-finite stop time",
                );
                // SAFETY: plain values.
                counted(|| unsafe {
                    (api.fmi2SetupExperiment)(
                        c,
                        tolerance.is_some().into(),
                        tolerance.unwrap_or(f64::NAN),
                        *start,
                        stop.is_some().into(),
                        stop.unwrap_or(f64::NAN),
                    )
                })
            }
            Call::EnterInitializationMode
            | Call::ExitInitializationMode
            | Call::Terminate
            | Call::Reset => {
                let function = match call {
                    Call::EnterInitializationMode => api.fmi2EnterInitializationMode,
                    Call::ExitInitializationMode => api.fmi2ExitInitializationMode,
                    Call::Terminate => api.fmi2Terminate,
                    _ => api.fmi2Reset,
                };
                // SAFETY: `c` is the live instance or null.
                counted(|| unsafe { function(c) })
            }
            _ => unreachable!("{call:?} is not handled here"),
        }
    }

    /// The getters and setters of variable values.
    fn variables(
        &mut self,
        c: fmi2Component,
        call: &Call,
        must_fail: &mut Refusal,
    ) -> Result<fmi2Status, TestCaseError> {
        let api = self.fmu.api;
        Ok(match call {
            Call::GetReal(vrs, arrays) => {
                let vrs: Vec<u32> = vrs.iter().map(Vr::resolve).collect();
                self.get_reals(c, &vrs, *arrays, must_fail)?
            }
            Call::GetAllReals => self.get_reals(c, real_vrs(), Arrays::Valid, must_fail)?,
            Call::GetInteger(vrs, arrays)
            | Call::GetBoolean(vrs, arrays)
            | Call::GetString(vrs, arrays) => {
                let vrs: Vec<u32> = vrs.iter().map(Vr::resolve).collect();
                let n = vrs.len();
                must_fail.because(n > 0 && *arrays != Arrays::Valid, "a null array");
                let (vr_pointer, value_null) = pointers(&vrs, *arrays);
                let is = |kinds: &[&str], vr: &u32| {
                    variable(*vr).is_some_and(|v| kinds.contains(&v.kind.as_str()))
                };
                match call {
                    Call::GetInteger(..) => {
                        must_fail.because(vrs.iter().any(|v| !is(&["Integer"], v)), "no Integer");
                        let mut values = vec![i32::MIN; n];
                        let out = if value_null {
                            null_mut()
                        } else {
                            values.as_mut_ptr()
                        };
                        // SAFETY: arrays of `n` elements or null.
                        counted(|| unsafe { (api.fmi2GetInteger)(c, vr_pointer, n, out) })
                    }
                    Call::GetBoolean(..) => {
                        must_fail.because(n > 0, "this FMU has no Boolean variables");
                        let mut values = vec![fmi2False; n];
                        let out = if value_null {
                            null_mut()
                        } else {
                            values.as_mut_ptr()
                        };
                        // SAFETY: arrays of `n` elements or null.
                        counted(|| unsafe { (api.fmi2GetBoolean)(c, vr_pointer, n, out) })
                    }
                    _ => {
                        must_fail.because(n > 0, "this FMU has no String variables");
                        let mut values: Vec<fmi2String> = vec![null(); n];
                        let out = if value_null {
                            null_mut()
                        } else {
                            values.as_mut_ptr()
                        };
                        // SAFETY: arrays of `n` elements or null.
                        counted(|| unsafe { (api.fmi2GetString)(c, vr_pointer, n, out) })
                    }
                }
            }
            Call::SetReal(pairs, arrays) => {
                let vrs: Vec<u32> = pairs.iter().map(|(v, _)| v.resolve()).collect();
                let values: Vec<f64> = pairs
                    .iter()
                    .zip(&vrs)
                    .map(|((_, a), vr)| a.resolve(variable(*vr)))
                    .collect();
                must_fail.because(!vrs.is_empty() && *arrays != Arrays::Valid, "a null array");
                must_fail.because(
                    pairs.iter().any(|(_, a)| !a.is_finite()),
                    "a non-finite value",
                );
                must_fail.because(
                    vrs.iter()
                        .any(|v| variable(*v).is_none_or(|v| v.kind != "Real")),
                    "no Real",
                );
                let (vr_pointer, value_null) = pointers(&vrs, *arrays);
                let value_pointer = if value_null { null() } else { values.as_ptr() };
                // SAFETY: arrays of `n` elements or null.
                counted(|| unsafe { (api.fmi2SetReal)(c, vr_pointer, vrs.len(), value_pointer) })
            }
            Call::SetInteger(pairs, arrays) => {
                let vrs: Vec<u32> = pairs.iter().map(|(v, _)| v.resolve()).collect();
                let values: Vec<i32> = pairs
                    .iter()
                    .zip(&vrs)
                    .map(|((_, a), vr)| a.resolve(variable(*vr)))
                    .collect();
                must_fail.because(!vrs.is_empty() && *arrays != Arrays::Valid, "a null array");
                must_fail.because(
                    vrs.iter()
                        .any(|v| variable(*v).is_none_or(|v| v.kind != "Integer")),
                    "no Integer",
                );
                let (vr_pointer, value_null) = pointers(&vrs, *arrays);
                let value_pointer = if value_null { null() } else { values.as_ptr() };
                // SAFETY: arrays of `n` elements or null.
                counted(|| unsafe { (api.fmi2SetInteger)(c, vr_pointer, vrs.len(), value_pointer) })
            }
            Call::SetBoolean(pairs, arrays) => {
                let vrs: Vec<u32> = pairs.iter().map(|(v, _)| v.resolve()).collect();
                let values: Vec<c_int> = pairs
                    .iter()
                    .map(|(_, b)| if *b { fmi2True } else { fmi2False })
                    .collect();
                must_fail.because(!vrs.is_empty(), "this FMU has no Boolean variables");
                let (vr_pointer, value_null) = pointers(&vrs, *arrays);
                let value_pointer = if value_null { null() } else { values.as_ptr() };
                // SAFETY: arrays of `n` elements or null.
                counted(|| unsafe { (api.fmi2SetBoolean)(c, vr_pointer, vrs.len(), value_pointer) })
            }
            Call::SetString(vrs, arrays) => {
                let vrs: Vec<u32> = vrs.iter().map(Vr::resolve).collect();
                let values: Vec<fmi2String> = vrs.iter().map(|_| c"text".as_ptr()).collect();
                must_fail.because(!vrs.is_empty(), "this FMU has no String variables");
                let (vr_pointer, value_null) = pointers(&vrs, *arrays);
                let value_pointer = if value_null { null() } else { values.as_ptr() };
                // SAFETY: arrays of `n` elements or null.
                counted(|| unsafe { (api.fmi2SetString)(c, vr_pointer, vrs.len(), value_pointer) })
            }
            _ => unreachable!("{call:?} is not handled here"),
        })
    }

    /// The FMU state functions.
    fn fmu_states(
        &mut self,
        c: fmi2Component,
        call: &Call,
        must_fail: &mut Refusal,
    ) -> Result<fmi2Status, TestCaseError> {
        let api = self.fmu.api;
        Ok(match call {
            Call::GetFMUstate(slot) => {
                let (content, invalid) = self.slot(slot);
                must_fail.because(invalid, "no place for a state of this instance");
                let mut held = content.unwrap_or(null_mut());
                let pointer: *mut fmi2FMUstate = if content.is_some() {
                    &mut held
                } else {
                    null_mut()
                };
                // SAFETY: a readable and writable slot, or null.
                let status = counted(|| unsafe { (api.fmi2GetFMUstate)(c, pointer) });
                if status == fmi2OK {
                    self.remember(held);
                }
                status
            }
            Call::SetFMUstate(state) => {
                let handle = self.state(state);
                must_fail.because(
                    !matches!(state, StateRef::Earlier(_)) || handle.is_null(),
                    "no state of this instance",
                );
                // SAFETY: the FMU looks the state up without reading it.
                counted(|| unsafe { (api.fmi2SetFMUstate)(c, handle) })
            }
            Call::FreeFMUstate(slot) => {
                let (content, invalid) = self.slot(slot);
                // A null slot pointer is left unchecked: FMI 2.0 says a null
                // pointer "is ignored", docs/fmu.md that it is an error.
                must_fail.because(invalid && content.is_some(), "no state of this instance");
                let mut held = content.unwrap_or(null_mut());
                let pointer: *mut fmi2FMUstate = if content.is_some() {
                    &mut held
                } else {
                    null_mut()
                };
                // SAFETY: a readable and writable slot, or null.
                let status = counted(|| unsafe { (api.fmi2FreeFMUstate)(c, pointer) });
                if status == fmi2OK {
                    require(held.is_null(), || {
                        "fmi2FreeFMUstate left the slot non-null".into()
                    })?;
                }
                status
            }
            Call::SerializedFMUstateSize(state, null_size) => {
                let handle = self.state(state);
                must_fail.because(
                    !matches!(state, StateRef::Earlier(_)) || handle.is_null(),
                    "no state of this instance",
                );
                must_fail.because(*null_size, "a null size pointer");
                let mut size = 0usize;
                let pointer: *mut usize = if *null_size { null_mut() } else { &mut size };
                // SAFETY: a writable size or null; the state is looked up.
                counted(|| unsafe { (api.fmi2SerializedFMUstateSize)(c, handle, pointer) })
            }
            Call::SerializeFMUstate(state, buffer) => {
                let handle = self.state(state);
                must_fail.because(
                    !matches!(state, StateRef::Earlier(_)) || handle.is_null(),
                    "no state of this instance",
                );
                let exact = self.foreign_bytes.len();
                let length = match buffer {
                    Buffer::Exact | Buffer::Null => exact,
                    Buffer::Short(i) => i.index(exact),
                    Buffer::Long(extra) => exact + extra,
                };
                must_fail.because(
                    !matches!(buffer, Buffer::Exact),
                    "a buffer of the wrong size or null",
                );
                let mut bytes = vec![0u8; length];
                let pointer: *mut c_char = if matches!(buffer, Buffer::Null) {
                    null_mut()
                } else {
                    bytes.as_mut_ptr().cast()
                };
                // SAFETY: `length` writable bytes, or null.
                let status =
                    counted(|| unsafe { (api.fmi2SerializeFMUstate)(c, handle, pointer, length) });
                if status == fmi2OK {
                    self.serialized.push(bytes);
                }
                status
            }
            Call::DeSerializeFMUstate(bytes, slot) => {
                // The other instance is a Co-Simulation one in step complete,
                // a state no Model Exchange instance can be in.
                let other_interface = self.interface != Interface::CoSimulation;
                let (data, corrupt): (Option<Vec<u8>>, bool) = match bytes {
                    Bytes::Earlier(i) if !self.serialized.is_empty() => (
                        Some(self.serialized[i.index(self.serialized.len())].clone()),
                        false,
                    ),
                    Bytes::Earlier(_) | Bytes::OtherInstance => {
                        (Some(self.foreign_bytes.clone()), other_interface)
                    }
                    Bytes::Corrupted(i, corruption) => {
                        let mut all = self.serialized.clone();
                        all.push(self.foreign_bytes.clone());
                        let original = &all[i.index(all.len())];
                        let corrupted = corruption.apply(original);
                        let corrupt = &corrupted != original
                            || (other_interface && *original == self.foreign_bytes);
                        (Some(corrupted), corrupt)
                    }
                    Bytes::Random(random) => (Some(random.clone()), true),
                    Bytes::Null(_) => (None, true),
                };
                let (content, invalid) = self.slot(slot);
                must_fail.because(
                    corrupt,
                    "corrupted bytes, or a state of the other interface",
                );
                must_fail.because(invalid, "no place for a state of this instance");
                let size = match (bytes, &data) {
                    (Bytes::Null(n), _) => *n,
                    (_, Some(data)) => data.len(),
                    _ => 0,
                };
                let data_pointer: *const c_char =
                    data.as_ref().map_or(null(), |d| d.as_ptr().cast());
                let mut held = content.unwrap_or(null_mut());
                let pointer: *mut fmi2FMUstate = if content.is_some() {
                    &mut held
                } else {
                    null_mut()
                };
                // SAFETY: `size` readable bytes or null; a readable and writable slot or null.
                let status = counted(|| unsafe {
                    (api.fmi2DeSerializeFMUstate)(c, data_pointer, size, pointer)
                });
                if status == fmi2OK {
                    self.remember(held);
                }
                status
            }
            _ => unreachable!("{call:?} is not handled here"),
        })
    }

    /// Derivatives, stepping and the status inquiries.
    fn stepping(
        &mut self,
        c: fmi2Component,
        call: &Call,
        probe: Option<f64>,
        must_fail: &mut Refusal,
    ) -> Result<fmi2Status, TestCaseError> {
        let api = self.fmu.api;
        Ok(match call {
            Call::GetDirectionalDerivative(unknowns, knowns, arrays) => {
                let unknowns: Vec<u32> = unknowns.iter().map(Vr::resolve).collect();
                let knowns: Vec<u32> = knowns.iter().map(Vr::resolve).collect();
                let seed = vec![1.0; knowns.len()];
                let mut out = vec![f64::NAN; unknowns.len()];
                let valid = *arrays == Arrays::Valid;
                must_fail.because(
                    !valid && (!unknowns.is_empty() || !knowns.is_empty()),
                    "a null array",
                );
                // FMI 2.0.4, 2.1.9: the unknowns are outputs and state
                // derivatives (this FMU's states are outputs); the knowns are
                // Real inputs and, in Model Exchange, the continuous states.
                let is_unknown = |vr: &u32| {
                    variable(*vr).is_some_and(|v| v.causality == "output" || v.derivative.is_some())
                };
                let is_state = |vr: &u32| continuous_state_vrs().contains(vr);
                let is_known = |vr: &u32| {
                    variable(*vr).is_some_and(|v| v.causality == "input" && v.kind == "Real")
                        || (self.interface == Interface::ModelExchange && is_state(vr))
                };
                must_fail.because(!unknowns.iter().all(is_unknown), "no unknown");
                must_fail.because(!knowns.iter().all(is_known), "no known");
                // SAFETY: arrays of their announced lengths, or null.
                let status = counted(|| unsafe {
                    (api.fmi2GetDirectionalDerivative)(
                        c,
                        if valid { unknowns.as_ptr() } else { null() },
                        unknowns.len(),
                        if valid { knowns.as_ptr() } else { null() },
                        knowns.len(),
                        if valid { seed.as_ptr() } else { null() },
                        if valid { out.as_mut_ptr() } else { null_mut() },
                    )
                });
                require(
                    status != fmi2OK || out.iter().all(|d| d.is_finite()),
                    || format!("fmi2GetDirectionalDerivative gave {out:?} with fmi2OK"),
                )?;
                status
            }
            Call::SetRealInputDerivatives(vrs, arrays)
            | Call::GetRealOutputDerivatives(vrs, arrays) => {
                let vrs: Vec<u32> = vrs.iter().map(Vr::resolve).collect();
                let orders = vec![1 as c_int; vrs.len()];
                let mut values = vec![0.0; vrs.len()];
                let (vr_pointer, value_null) = pointers(&vrs, *arrays);
                let values_pointer = if value_null {
                    null_mut()
                } else {
                    values.as_mut_ptr()
                };
                if let Call::SetRealInputDerivatives(..) = call {
                    must_fail.because(true, "canInterpolateInputs is false");
                    // SAFETY: arrays of `n` elements, or null.
                    counted(|| unsafe {
                        (api.fmi2SetRealInputDerivatives)(
                            c,
                            vr_pointer,
                            vrs.len(),
                            orders.as_ptr(),
                            values_pointer,
                        )
                    })
                } else {
                    must_fail.because(true, "maxOutputDerivativeOrder is 0");
                    // SAFETY: arrays of `n` elements, or null.
                    counted(|| unsafe {
                        (api.fmi2GetRealOutputDerivatives)(
                            c,
                            vr_pointer,
                            vrs.len(),
                            orders.as_ptr(),
                            values_pointer,
                        )
                    })
                }
            }
            Call::DoStep(time, step, no_set_prior) => {
                let now = probe.unwrap_or(0.0);
                let t = match time {
                    TimeArg::Current => now,
                    TimeArg::RoundOff(ulps) => {
                        now + f64::from(*ulps) * f64::EPSILON * now.abs().max(1.0)
                    }
                    TimeArg::Off(offset) => now + offset,
                    TimeArg::NaN => f64::NAN,
                    TimeArg::Infinity => f64::INFINITY,
                };
                let h = step.value();
                must_fail.because(
                    !(h.is_finite() && h > 0.0),
                    "a step size that is not a positive number",
                );
                must_fail.because(!t.is_finite(), "a non-finite communication point");
                must_fail.because(
                    matches!(time, TimeArg::Off(_))
                        && probe.is_some()
                        && now.abs() < 1e3
                        && matches!(step, StepArg::Small(_)),
                    "a communication point that is not the FMU's time",
                );
                // SAFETY: plain values.
                counted(|| unsafe { (api.fmi2DoStep)(c, t, h, (*no_set_prior).into()) })
            }
            Call::CancelStep => {
                must_fail.because(true, "no step is ever pending");
                // SAFETY: `c` is the live instance or null.
                counted(|| unsafe { (api.fmi2CancelStep)(c) })
            }
            Call::GetStatus(kind, null_value) => {
                let mut value = fmi2OK;
                let pointer: *mut fmi2Status = if *null_value { null_mut() } else { &mut value };
                // SAFETY: a writable status or null.
                counted(|| unsafe { (api.fmi2GetStatus)(c, *kind, pointer) })
            }
            Call::GetRealStatus(kind, null_value) => {
                must_fail.because(
                    *kind == fmi2LastSuccessfulTime && *null_value,
                    "a null value pointer",
                );
                let mut value = f64::NAN;
                let pointer: *mut f64 = if *null_value { null_mut() } else { &mut value };
                // SAFETY: a writable value or null.
                let status = counted(|| unsafe { (api.fmi2GetRealStatus)(c, *kind, pointer) });
                require(
                    !(status == fmi2OK && *kind == fmi2LastSuccessfulTime && !*null_value)
                        || value.is_finite(),
                    || format!("fmi2LastSuccessfulTime is {value}"),
                )?;
                status
            }
            Call::GetIntegerStatus(kind, null_value) => {
                let mut value = 0;
                let pointer: *mut c_int = if *null_value { null_mut() } else { &mut value };
                // SAFETY: a writable value or null.
                counted(|| unsafe { (api.fmi2GetIntegerStatus)(c, *kind, pointer) })
            }
            Call::GetBooleanStatus(kind, null_value) => {
                must_fail.because(
                    *kind == fmi2Terminated && *null_value,
                    "a null value pointer",
                );
                let mut value = fmi2False;
                let pointer: *mut c_int = if *null_value { null_mut() } else { &mut value };
                // SAFETY: a writable value or null.
                counted(|| unsafe { (api.fmi2GetBooleanStatus)(c, *kind, pointer) })
            }
            Call::GetStringStatus(kind, null_value) => {
                let mut value: fmi2String = null();
                let pointer: *mut fmi2String = if *null_value { null_mut() } else { &mut value };
                // SAFETY: a writable value or null.
                counted(|| unsafe { (api.fmi2GetStringStatus)(c, *kind, pointer) })
            }
            _ => unreachable!("{call:?} is not handled here"),
        })
    }

    /// The Model Exchange functions; values they return with `fmi2OK` must be finite.
    fn model_exchange(
        &mut self,
        c: fmi2Component,
        call: &Call,
        must_fail: &mut Refusal,
    ) -> Result<fmi2Status, TestCaseError> {
        let api = self.fmu.api;
        Ok(match call {
            Call::EnterEventMode | Call::EnterContinuousTimeMode => {
                let function = match call {
                    Call::EnterEventMode => api.fmi2EnterEventMode,
                    _ => api.fmi2EnterContinuousTimeMode,
                };
                // SAFETY: `c` is the live instance or null.
                counted(|| unsafe { function(c) })
            }
            Call::NewDiscreteStates(null_info) => {
                must_fail.because(*null_info, "a null event info");
                let mut info = fmi2EventInfo::default();
                let pointer: *mut fmi2EventInfo = if *null_info { null_mut() } else { &mut info };
                // SAFETY: a writable event info, or null.
                let status = counted(|| unsafe { (api.fmi2NewDiscreteStates)(c, pointer) });
                // One event iteration settles the mode of this model.
                require(
                    status != fmi2OK || info.newDiscreteStatesNeeded == fmi2False,
                    || format!("fmi2NewDiscreteStates asked for another iteration: {info:?}"),
                )?;
                status
            }
            Call::CompletedIntegratorStep(null_flag) => {
                must_fail.because(*null_flag != NullFlag::Neither, "a null flag pointer");
                let (mut enter, mut terminate) = (fmi2False, fmi2False);
                let enter_pointer: *mut c_int = match null_flag {
                    NullFlag::EnterEventMode => null_mut(),
                    _ => &mut enter,
                };
                let terminate_pointer: *mut c_int = match null_flag {
                    NullFlag::TerminateSimulation => null_mut(),
                    _ => &mut terminate,
                };
                // SAFETY: writable flags, or null.
                counted(|| unsafe {
                    (api.fmi2CompletedIntegratorStep)(c, fmi2True, enter_pointer, terminate_pointer)
                })
            }
            Call::SetTime(time) => {
                must_fail.because(!time.is_finite(), "a non-finite time");
                // SAFETY: a plain value.
                counted(|| unsafe { (api.fmi2SetTime)(c, *time) })
            }
            Call::SetContinuousStates(values, length) => {
                let states = continuous_state_vrs();
                let x: Vec<f64> = values
                    .iter()
                    .zip(states)
                    .map(|(a, vr)| a.resolve(variable(*vr)))
                    .collect();
                let n = length.of(x.len());
                must_fail.because(length.is_wrong(x.len()), "a null array or a wrong nx");
                must_fail.because(
                    n == x.len() && values.iter().any(|a| !a.is_finite()),
                    "a non-finite state",
                );
                let mut padded = x.clone();
                padded.resize(n.max(1), 0.0);
                let pointer = if *length == Length::Null {
                    null()
                } else {
                    padded.as_ptr()
                };
                // SAFETY: an array of at least `n` elements, or null.
                counted(|| unsafe { (api.fmi2SetContinuousStates)(c, pointer, n) })
            }
            Call::GetDerivatives(length)
            | Call::GetEventIndicators(length)
            | Call::GetContinuousStates(length)
            | Call::GetNominalsOfContinuousStates(length) => {
                let (function, right) = match call {
                    Call::GetDerivatives(_) => (api.fmi2GetDerivatives, nx()),
                    Call::GetEventIndicators(_) => (api.fmi2GetEventIndicators, ni()),
                    Call::GetContinuousStates(_) => (api.fmi2GetContinuousStates, nx()),
                    _ => (api.fmi2GetNominalsOfContinuousStates, nx()),
                };
                let n = length.of(right);
                must_fail.because(length.is_wrong(right), "a null array or a wrong length");
                let mut values = vec![f64::NAN; n.max(1)];
                let pointer = if *length == Length::Null {
                    null_mut()
                } else {
                    values.as_mut_ptr()
                };
                // SAFETY: an array of at least `n` elements, or null.
                let status = counted(|| unsafe { function(c, pointer, n) });
                require(
                    status != fmi2OK || values[..n].iter().all(|v| v.is_finite()),
                    || format!("{call:?} gave {values:?} with fmi2OK"),
                )?;
                status
            }
            _ => unreachable!("{call:?} is not handled here"),
        })
    }

    /// `fmi2GetReal`; values it returns with `fmi2OK` must be finite.
    fn get_reals(
        &self,
        c: fmi2Component,
        vrs: &[u32],
        arrays: Arrays,
        must_fail: &mut Refusal,
    ) -> Result<fmi2Status, TestCaseError> {
        must_fail.because(!vrs.is_empty() && arrays != Arrays::Valid, "a null array");
        let no_real = |vr: &u32| variable(*vr).is_none_or(|v| v.kind != "Real");
        must_fail.because(vrs.iter().any(no_real), "no Real");
        let mut values = vec![f64::NAN; vrs.len()];
        let (vr_pointer, value_null) = pointers(vrs, arrays);
        let out = if value_null {
            null_mut()
        } else {
            values.as_mut_ptr()
        };
        // SAFETY: arrays of `vrs.len()` elements, or null.
        let status =
            counted(|| unsafe { (self.fmu.api.fmi2GetReal)(c, vr_pointer, vrs.len(), out) });
        if status == fmi2OK {
            for (vr, value) in vrs.iter().zip(&values) {
                require(value.is_finite(), || {
                    format!(
                        "fmi2GetReal gave {} = {value} with fmi2OK",
                        variable(*vr).map_or("?", |v| v.name.as_str())
                    )
                })?;
            }
        }
        Ok(status)
    }
}

/// The `vr` pointer of a call and whether its value pointer is to be null.
fn pointers(vrs: &[u32], arrays: Arrays) -> (*const u32, bool) {
    let vr_pointer = if arrays == Arrays::NullVr {
        null()
    } else {
        vrs.as_ptr()
    };
    (vr_pointer, arrays == Arrays::NullValue)
}

pub fn run_sequence(sequence: &Sequence) -> Result<(), TestCaseError> {
    let mut fixture = Fixture::new(sequence)?;
    for (target, call) in &sequence.calls {
        fixture.make(*target, call)?;
    }
    // The instance still answers, and what it reads with fmi2OK is finite.
    fixture.make(Target::Live, &Call::GetAllReals)?;
    let mut foreign = fixture.foreign_state;
    require(
        counted(|| fixture.other.free_state(&mut foreign)) == fmi2OK,
        || "the other instance's state".into(),
    )?;
    // Dropping the fixture frees both instances and every state left.
    CALLS.fetch_add(2, Ordering::Relaxed);
    Ok(())
}
