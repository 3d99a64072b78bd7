//! FMU states: copies of an instance's [`FmuState`], kept by the instance and serialized.
//!
//! The instance owns every state it hands out (`fmu_boundary::FmuStates`):
//! an FMU state handle is the address of one of them, looked up before it is
//! used, so a stale or foreign pointer is refused without being read, and
//! freeing the instance frees whatever the importer did not.
//!
//! A serialized state is framed as every FMU of the workspace frames it
//! (`fmu_boundary::serialized`):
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

use fmu_boundary::serialized::{Frame, Reader};

use crate::controller;
use crate::core::instance::{Experiment, FmuState, Instance, OK};
use crate::core::{Handle, Log, Outcome, Phase, Refusal};
use crate::interface::{Causality, GUID, Kind, Outputs, VARIABLES, Variable, Variables};

/// The FMU states one instance has handed out and not yet freed.
pub type FmuStates = fmu_boundary::fmu_states::FmuStates<FmuState>;

/// The frame of the driver's serialized states.
fn frame() -> Frame {
    Frame {
        magic: b"STDS",
        version: 1,
        guid: GUID,
        payload_size: payload_size(),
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
    frame().size()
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
    frame().write(out, |w| {
        w.bytes(&[saved.phase.to_byte()]);
        w.f64(saved.experiment.start_time);
        w.flag(saved.experiment.stop_time.is_some());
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
            w.flag(logged);
        }
    })
}

/// Reads a state written by [`serialize`], checking every part of it.
pub fn deserialize(bytes: &[u8]) -> Result<FmuState, String> {
    frame().read(bytes, read_payload)
}

fn read_payload(r: &mut Reader) -> Result<FmuState, String> {
    let phase = Phase::from_byte(r.byte()?).ok_or("the state's phase is unknown")?;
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
