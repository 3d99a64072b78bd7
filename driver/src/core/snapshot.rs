//! FMU states: copies of an instance's [`FmuState`], kept by the instance and serialized.
//!
//! The instance owns every state it hands out ([`FmuStates`]): an FMU state
//! handle is the address of one of them, looked up before it is used, so a
//! stale or foreign pointer is refused without being read, and freeing the
//! instance frees whatever the importer did not.
//!
//! A serialized state is laid out as
//!
//! ```text
//! "STDS" | format version: u16 | GUID length: u16 | GUID | payload length: u32 | payload | CRC-32: u32
//! ```
//!
//! all little-endian, the CRC-32 over everything before it. The payload
//! holds the phase, the experiment, the time, every parameter and input in
//! the order of the model description, the controller's states, every
//! output in the same order, and one clamp flag per variable. Deserializing
//! checks every part, so truncated, corrupted or foreign bytes are refused,
//! and a state that passes the checksum still has to hold admissible values.
//! The course is not serialized: it follows from the parameters.

use std::ffi::c_void;

use crate::controller;
use crate::core::instance::{Experiment, FmuState, Instance, OK};
use crate::core::{Handle, Log, Outcome, Phase, Refusal};
use crate::interface::{Causality, GUID, Kind, Outputs, VARIABLES, Variable, Variables};

const MAGIC: &[u8; 4] = b"STDS";
const FORMAT_VERSION: u16 = 1;

/// The FMU states one instance has handed out and not yet freed.
#[derive(Debug, Default)]
pub struct FmuStates {
    #[expect(
        clippy::vec_box,
        reason = "a state's address is the handle the importer holds, so it must not move"
    )]
    states: Vec<Box<FmuState>>,
}

impl FmuStates {
    /// Stores `saved` in the state `handle`, or in a new state if `handle`
    /// is null; returns the state's handle.
    pub fn store(&mut self, handle: Handle, saved: FmuState) -> Result<Handle, String> {
        if handle.is_null() {
            let mut state = Box::new(saved);
            let handle = std::ptr::from_mut::<FmuState>(&mut state).cast::<c_void>();
            self.states.push(state);
            Ok(handle)
        } else {
            let index = self.find(handle)?;
            *self.states[index] = saved;
            Ok(handle)
        }
    }

    /// The FMU state saved in `handle`.
    pub fn get(&self, handle: Handle) -> Result<&FmuState, String> {
        Ok(&self.states[self.find(handle)?])
    }

    /// Frees the state `handle`.
    pub fn free(&mut self, handle: Handle) -> Result<(), String> {
        let index = self.find(handle)?;
        self.states.swap_remove(index);
        Ok(())
    }

    fn find(&self, handle: Handle) -> Result<usize, String> {
        if handle.is_null() {
            return Err("the FMU state is null".into());
        }
        self.states
            .iter()
            .position(|state| std::ptr::eq::<FmuState>(&**state, handle.cast()))
            .ok_or_else(|| {
                "the FMU state is not one this instance made, or it was freed; \
                 to move a state between instances, serialize it"
                    .to_owned()
            })
    }
}

/// What the FMU-state functions do to an instance. A handle is looked up
/// among the instance's own states before it is used.
impl<L: Log> Instance<L> {
    /// Copies the instance into the state `handle`, or into a new state if
    /// `handle` is null; returns the state's handle.
    pub fn get_fmu_state(&mut self, handle: Handle) -> Outcome<Handle> {
        Ok(self.states.store(handle, self.current)?)
    }

    /// Restores the instance from the state `handle`: time, parameters,
    /// inputs, controller, outputs and phase. In step mode the course of the
    /// restored parameters is sampled again if it is not the one built;
    /// nothing changes if it cannot be.
    pub fn set_fmu_state(&mut self, handle: Handle) -> Outcome {
        let saved = *self.states.get(handle)?;
        if saved.phase == Phase::StepMode {
            self.build_course(&saved.variables.parameters)
                .map_err(|message| {
                    Refusal::error(format!("the state's parameters give no course: {message}"))
                })?;
        }
        self.current = saved;
        OK
    }

    /// Frees the state `handle`.
    pub fn free_fmu_state(&mut self, handle: Handle) -> Outcome {
        self.states.free(handle)?;
        OK
    }

    /// The size of the state `handle` serialized.
    pub fn serialized_fmu_state_size(&self, handle: Handle) -> Outcome<usize> {
        self.states.get(handle)?;
        Ok(serialized_size())
    }

    /// Writes the state `handle` into `out`, of [`serialized_size`] bytes.
    pub fn serialize_fmu_state(&self, handle: Handle, out: &mut [u8]) -> Outcome {
        serialize(self.states.get(handle)?, out)?;
        OK
    }

    /// Reads serialized bytes into the state `handle`, or into a new state if
    /// `handle` is null; returns the state's handle. Nothing changes unless
    /// the bytes are a state an instance of this interface can be in.
    pub fn deserialize_fmu_state(&mut self, bytes: &[u8], handle: Handle) -> Outcome<Handle> {
        let saved = deserialize(bytes)?;
        if !self.interface.has(saved.phase) {
            return Err(Refusal::error(format!(
                "the state was saved in the state {} by an instance of another interface; \
                 this instance is {}",
                self.logger.phase_name(saved.phase),
                self.interface
            )));
        }
        Ok(self.states.store(handle, saved)?)
    }
}

/// The number of bytes [`serialize`] writes; the same for every state.
pub fn serialized_size() -> usize {
    MAGIC.len() + 2 + 2 + GUID.len() + 4 + payload_size() + 4
}

fn width(variable: &Variable) -> usize {
    if variable.kind == Kind::Real { 8 } else { 4 }
}

fn payload_size() -> usize {
    let variables: usize = VARIABLES.iter().map(width).sum();
    // phase, start time, stop flag, stop time, time; the variables (stored
    // and outputs); the controller's delta, integral, gear, tau, laps and
    // arc length within the lap; one clamp flag per variable.
    1 + 8 + 1 + 8 + 8 + variables + (8 + 8 + 4 + 8 + 4 + 8) + VARIABLES.len()
}

/// Writes `saved` into `out`, which must be [`serialized_size`] bytes long.
pub fn serialize(saved: &FmuState, out: &mut [u8]) -> Result<(), String> {
    let size = serialized_size();
    if out.len() != size {
        return Err(format!(
            "the buffer holds {} bytes, but a serialized state takes {size}, the size the FMU \
             reports for it",
            out.len()
        ));
    }
    let mut w = Writer { out, at: 0 };
    w.bytes(MAGIC);
    w.bytes(&FORMAT_VERSION.to_le_bytes());
    w.bytes(&(GUID.len() as u16).to_le_bytes());
    w.bytes(GUID.as_bytes());
    w.bytes(&(payload_size() as u32).to_le_bytes());

    w.bytes(&[saved.phase.to_byte()]);
    w.f64(saved.experiment.start_time);
    w.bytes(&[u8::from(saved.experiment.stop_time.is_some())]);
    w.f64(saved.experiment.stop_time.unwrap_or(0.0));
    w.f64(saved.time);
    for variable in &VARIABLES {
        let vr = variable.value_reference;
        match variable.kind {
            Kind::Real => w.f64(
                saved
                    .variables
                    .real(vr)
                    .or_else(|| saved.outputs.real(vr))
                    .unwrap_or(f64::NAN),
            ),
            _ => w.i32(
                saved
                    .variables
                    .integer(vr)
                    .or_else(|| saved.outputs.integer(vr))
                    .unwrap_or(i32::MIN),
            ),
        }
    }
    let c = &saved.controller;
    w.f64(c.delta);
    w.f64(c.integral);
    w.i32(c.gear);
    w.f64(c.tau);
    w.i32(c.laps);
    w.f64(c.s_within);
    for &logged in &saved.clamp_logged {
        w.bytes(&[u8::from(logged)]);
    }
    let checksum = crc32fast::hash(&w.out[..w.at]);
    w.bytes(&checksum.to_le_bytes());
    debug_assert_eq!(w.at, size);
    Ok(())
}

/// Reads a state written by [`serialize`], checking every part of it.
pub fn deserialize(bytes: &[u8]) -> Result<FmuState, String> {
    let size = serialized_size();
    if bytes.len() != size {
        return Err(format!(
            "a serialized state of this FMU has {size} bytes, these are {}",
            bytes.len()
        ));
    }
    let (body, checksum) = bytes.split_at(size - 4);
    let mut r = Reader { bytes: body, at: 0 };
    if r.take(4)? != MAGIC {
        return Err("these bytes are not a serialized state of this FMU".into());
    }
    let version = u16::from_le_bytes(r.array()?);
    if version != FORMAT_VERSION {
        return Err(format!(
            "the state has format version {version}; this FMU reads version {FORMAT_VERSION}"
        ));
    }
    let guid_length = usize::from(u16::from_le_bytes(r.array()?));
    if r.take(guid_length)? != GUID.as_bytes() {
        return Err(format!(
            "the state belongs to another FMU; this one's GUID is {GUID}"
        ));
    }
    if u32::from_le_bytes(r.array()?) as usize != payload_size() {
        return Err("the state's payload length does not match this FMU's".into());
    }
    if u32::from_le_bytes(checksum.try_into().map_err(|_| "no checksum")?) != crc32fast::hash(body)
    {
        return Err(
            "the state's checksum does not match its contents: the bytes are corrupted".into(),
        );
    }
    read_payload(&mut r)
}

fn read_payload(r: &mut Reader) -> Result<FmuState, String> {
    let phase = Phase::from_byte(r.take(1)?[0]).ok_or("the state's phase is unknown")?;
    let start_time = r.f64()?;
    let stop_defined = r.flag()?;
    let stop_time = r.f64()?;
    let time = r.f64()?;
    if [start_time, stop_time, time].iter().any(|x| !x.is_finite()) {
        return Err("the state's start, stop or current time is not finite".into());
    }
    let mut saved = FmuState {
        phase,
        experiment: Experiment {
            start_time,
            stop_time: stop_defined.then_some(stop_time),
        },
        time,
        ..FmuState::default()
    };
    read_variables(r, &mut saved.variables, &mut saved.outputs)?;
    let controller = controller::State {
        delta: r.f64()?,
        integral: r.f64()?,
        gear: r.i32()?,
        tau: r.f64()?,
        laps: r.i32()?,
        s_within: r.f64()?,
    };
    let c = &controller;
    if ![c.delta, c.integral, c.tau, c.s_within]
        .iter()
        .all(|x| x.is_finite())
        || !(1..=5).contains(&c.gear)
        || c.tau < 0.0
    {
        return Err("the state's controller values are not admissible".into());
    }
    saved.controller = controller;
    for logged in &mut saved.clamp_logged {
        *logged = r.flag()?;
    }
    Ok(saved)
}

/// Reads every variable in the order of the model description: the
/// parameters and inputs into `variables`, the outputs into `outputs`, each
/// checked against its range.
fn read_variables(
    r: &mut Reader,
    variables: &mut Variables,
    outputs: &mut Outputs,
) -> Result<(), String> {
    for variable in &VARIABLES {
        let vr = variable.value_reference;
        let output = variable.causality == Causality::Output;
        let admissible = match variable.kind {
            Kind::Real => {
                let value = r.f64()?;
                let slot = if output {
                    outputs.real_mut(vr)
                } else {
                    variables.real_mut(vr)
                };
                let stored = slot.map(|slot| *slot = value).is_some();
                stored && value.is_finite() && variable.contains(value)
            }
            _ => {
                let value = r.i32()?;
                let slot = if output {
                    outputs.integer_mut(vr)
                } else {
                    variables.integer_mut(vr)
                };
                let stored = slot.map(|slot| *slot = value).is_some();
                stored && variable.contains(f64::from(value))
            }
        };
        if !admissible {
            return Err(format!(
                "the state's value of {} is not admissible",
                variable.name
            ));
        }
    }
    Ok(())
}

struct Writer<'a> {
    out: &'a mut [u8],
    at: usize,
}

impl Writer<'_> {
    fn bytes(&mut self, bytes: &[u8]) {
        self.out[self.at..self.at + bytes.len()].copy_from_slice(bytes);
        self.at += bytes.len();
    }

    fn f64(&mut self, value: f64) {
        self.bytes(&value.to_le_bytes());
    }

    fn i32(&mut self, value: i32) {
        self.bytes(&value.to_le_bytes());
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&end| end <= self.bytes.len());
        let end = end.ok_or("the state ends too early")?;
        let taken = &self.bytes[self.at..end];
        self.at = end;
        Ok(taken)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], String> {
        self.take(N)?
            .try_into()
            .map_err(|_| "the state ends too early".to_owned())
    }

    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.array()?))
    }

    fn i32(&mut self) -> Result<i32, String> {
        Ok(i32::from_le_bytes(self.array()?))
    }

    fn flag(&mut self) -> Result<bool, String> {
        match self.take(1)?[0] {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err("the state holds a flag that is neither 0 nor 1".into()),
        }
    }
}
