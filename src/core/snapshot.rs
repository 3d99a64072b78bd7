//! FMU states: copies of an instance's [`FmuState`], kept by the instance and serialized.
//!
//! The instance owns every state it hands out (`fmu_boundary::FmuStates`):
//! an FMU state handle (`fmi2FMUstate`) is the address of one of them, looked
//! up before it is used, so a stale or foreign pointer is refused without
//! being read, and freeing the instance frees whatever the importer did not.
//!
//! A serialized state is framed as every FMU of the workspace frames it
//! (`fmu_boundary::serialized`):
//!
//! ```text
//! "STFS" | format version: u16 | GUID length: u16 | GUID | payload length: u32 | payload | CRC-32: u32
//! ```
//!
//! all little-endian, the CRC-32 over everything before it. The payload holds
//! the phase, the experiment, the time, the integrator's step size, the
//! discrete mode and heading of Model Exchange and every stored variable in
//! the order of the model description. Deserializing checks
//! every part, so truncated, corrupted or foreign bytes are refused, and a
//! state that passes the checksum still has to hold admissible values.

use fmu_boundary::serialized::{Frame, Reader};

use crate::core::instance::{Experiment, FmuState, Instance, MIN_TOLERANCE, OK};
use crate::core::{Handle, Log, Outcome, Phase, Refusal};
use crate::interface::{GUID, Kind, Role, VARIABLES, Variables};
use crate::model::{Heading, Motion};

/// The frame of this FMU's serialized states.
fn frame() -> Frame {
    Frame {
        magic: b"STFS",
        // 3: the phase is the core's (`Phase::to_byte`), no longer FMI 2.0's state.
        version: 3,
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

    /// Restores the instance from the state `handle`: time, state, inputs,
    /// parameters and phase.
    pub fn set_fmu_state(&mut self, handle: Handle) -> Outcome {
        self.current = *self.states.get(handle)?;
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
                "the state was saved in the state {} by an instance of the other interface; \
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

fn payload_size() -> usize {
    let variables: usize = stored_variables()
        .map(|v| if v.kind == Kind::Real { 8 } else { 4 })
        .sum();
    // phase, tolerance, start time, stop flag, stop time, time, step size,
    // discrete mode, discrete heading, the variables, one clamp flag per variable.
    1 + 8 + 8 + 1 + 8 + 8 + 8 + 1 + 1 + variables + VARIABLES.len()
}

fn stored_variables() -> impl Iterator<Item = &'static crate::interface::Variable> {
    VARIABLES.iter().filter(|v| {
        !matches!(
            v.role,
            Role::Output | Role::Derivative | Role::EventIndicator
        )
    })
}

/// Writes `saved` into `out`, which must be [`serialized_size`] bytes long.
pub fn serialize(saved: &FmuState, out: &mut [u8]) -> Result<(), String> {
    frame().write(out, |w| {
        let simulation = &saved.simulation;
        w.bytes(&[saved.phase.to_byte()]);
        w.f64(saved.experiment.tolerance);
        w.f64(saved.experiment.start_time);
        w.flag(saved.experiment.stop_time.is_some());
        w.f64(saved.experiment.stop_time.unwrap_or(0.0));
        w.f64(simulation.time);
        w.f64(simulation.integrator.step_size);
        w.bytes(&[motion_to_byte(simulation.discrete_motion)]);
        w.bytes(&[heading_to_byte(simulation.discrete_heading)]);
        for variable in stored_variables() {
            let vr = variable.value_reference;
            match variable.kind {
                Kind::Real => w.f64(simulation.variables.real(vr).unwrap_or(f64::NAN)),
                _ => w.i32(simulation.variables.integer(vr).unwrap_or(i32::MIN)),
            }
        }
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
    let tolerance = r.f64()?;
    let start_time = r.f64()?;
    let stop_defined = r.flag()?;
    let stop_time = r.f64()?;
    let time = r.f64()?;
    let step_size = r.f64()?;
    let discrete_motion =
        motion_from_byte(r.byte()?).ok_or("the state's discrete mode is unknown")?;
    let discrete_heading =
        heading_from_byte(r.byte()?).ok_or("the state's discrete heading is unknown")?;
    let finite = [tolerance, start_time, stop_time, time, step_size];
    if finite.iter().any(|x| !x.is_finite()) || tolerance < MIN_TOLERANCE || step_size < 0.0 {
        return Err("the state's time, tolerance or step size is not admissible".into());
    }
    let mut variables = Variables::default();
    for variable in stored_variables() {
        let vr = variable.value_reference;
        let admissible = match variable.kind {
            Kind::Real => {
                let value = r.f64()?;
                let admissible = value.is_finite() && variable.contains(value);
                if let Some(slot) = variables.real_mut(vr) {
                    *slot = value;
                }
                admissible
            }
            _ => {
                let value = r.i32()?;
                variable.contains(f64::from(value)) && variables.set_integer(vr, value).is_some()
            }
        };
        if !admissible {
            return Err(format!(
                "the state's value of {} is not admissible",
                variable.name
            ));
        }
    }
    let mut clamp_logged = [false; VARIABLES.len()];
    for logged in &mut clamp_logged {
        *logged = r.flag()?;
    }
    let mut saved = FmuState {
        phase,
        experiment: Experiment {
            tolerance,
            start_time,
            stop_time: stop_defined.then_some(stop_time),
        },
        clamp_logged,
        ..FmuState::default()
    };
    saved.simulation.variables = variables;
    saved.simulation.time = time;
    saved.simulation.integrator.step_size = step_size;
    saved.simulation.discrete_motion = discrete_motion;
    saved.simulation.discrete_heading = discrete_heading;
    Ok(saved)
}

fn motion_to_byte(motion: Option<Motion>) -> u8 {
    match motion {
        None => 0,
        Some(Motion::Rolling) => 1,
        Some(Motion::Stopped) => 2,
    }
}

fn heading_to_byte(heading: Option<Heading>) -> u8 {
    match heading {
        None => 0,
        Some(Heading::Forwards) => 1,
        Some(Heading::TailFirst) => 2,
    }
}

/// The heading from [`heading_to_byte`]; `None` for a byte that is none.
fn heading_from_byte(byte: u8) -> Option<Option<Heading>> {
    match byte {
        0 => Some(None),
        1 => Some(Some(Heading::Forwards)),
        2 => Some(Some(Heading::TailFirst)),
        _ => None,
    }
}

/// The mode from [`motion_to_byte`]; `None` for a byte that is none.
fn motion_from_byte(byte: u8) -> Option<Option<Motion>> {
    match byte {
        0 => Some(None),
        1 => Some(Some(Motion::Rolling)),
        2 => Some(Some(Motion::Stopped)),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stepped_saved() -> FmuState {
        let mut saved = FmuState {
            phase: Phase::StepMode,
            ..FmuState::default()
        };
        saved.simulation.variables.inputs.delta = 0.05;
        saved.simulation.variables.inputs.gear = 4;
        saved.simulation.advance_to(0.5, 1e-8, |_| {}).unwrap();
        saved.clamp_logged[3] = true;
        saved
    }

    fn serialized(saved: &FmuState) -> Vec<u8> {
        let mut bytes = vec![0; serialized_size()];
        serialize(saved, &mut bytes).unwrap();
        bytes
    }

    #[test]
    fn a_serialized_state_reads_back_as_the_same_fmu_state() {
        let saved = stepped_saved();
        let restored = deserialize(&serialized(&saved)).unwrap();
        // The last stage's evaluation is not serialized: the restored
        // simulation evaluates the model again, to the same numbers.
        assert!(saved.simulation.last_stage.is_some());
        assert_eq!(
            restored.simulation.evaluation(),
            saved.simulation.evaluation()
        );
        let mut expected = saved;
        expected.simulation.last_stage = None;
        assert_eq!(restored, expected);
    }

    #[test]
    fn every_truncation_and_every_single_bit_flip_is_refused() {
        let bytes = serialized(&stepped_saved());
        for length in 0..bytes.len() {
            assert!(
                deserialize(&bytes[..length]).is_err(),
                "truncated to {length}"
            );
        }
        for bit in 0..bytes.len() * 8 {
            let mut flipped = bytes.clone();
            flipped[bit / 8] ^= 1 << (bit % 8);
            assert!(deserialize(&flipped).is_err(), "bit {bit} flipped");
        }
    }

    #[test]
    fn the_discrete_mode_and_heading_of_model_exchange_survive_serialization() {
        for motion in [Motion::Rolling, Motion::Stopped] {
            let mut saved = FmuState {
                phase: Phase::ContinuousTimeMode,
                ..FmuState::default()
            };
            saved.simulation.discrete_motion = Some(motion);
            for heading in [Heading::Forwards, Heading::TailFirst] {
                saved.simulation.discrete_heading = Some(heading);
                assert_eq!(deserialize(&serialized(&saved)), Ok(saved));
            }
        }
    }

    #[test]
    fn a_wrong_buffer_size_is_refused_with_the_right_size() {
        let mut small = vec![0; 10];
        let message = serialize(&FmuState::default(), &mut small).unwrap_err();
        assert!(
            message.contains(&serialized_size().to_string()),
            "{message}"
        );
    }
}

#[cfg(test)]
mod instance_tests {
    use super::*;
    use crate::core::InterfaceKind;
    use crate::core::test_logger::test_instance;

    #[test]
    fn an_fmu_state_restores_the_instance_and_survives_serialization_into_another() {
        let mut instance = test_instance(InterfaceKind::CoSimulation);
        instance.enter_initialization_mode().unwrap();
        instance.exit_initialization_mode().unwrap();
        let saved = instance.get_fmu_state(std::ptr::null_mut()).unwrap();
        let at_start = instance.current;
        instance.do_step(0.0, 0.5).unwrap();
        assert_ne!(instance.current, at_start);
        instance.set_fmu_state(saved).unwrap();
        assert_eq!(instance.current, at_start);

        let mut bytes = vec![0; instance.serialized_fmu_state_size(saved).unwrap()];
        instance.serialize_fmu_state(saved, &mut bytes).unwrap();
        let mut other = test_instance(InterfaceKind::CoSimulation);
        let copy = other
            .deserialize_fmu_state(&bytes, std::ptr::null_mut())
            .unwrap();
        other.set_fmu_state(copy).unwrap();
        assert_eq!(other.current, at_start);
    }

    #[test]
    fn a_freed_or_foreign_fmu_state_is_refused() {
        let mut instance = test_instance(InterfaceKind::CoSimulation);
        let mut other = test_instance(InterfaceKind::CoSimulation);
        let foreign = other.get_fmu_state(std::ptr::null_mut()).unwrap();
        assert!(instance.set_fmu_state(foreign).is_err());
        let own = instance.get_fmu_state(std::ptr::null_mut()).unwrap();
        instance.free_fmu_state(own).unwrap();
        let refusal = instance.set_fmu_state(own).unwrap_err();
        assert!(
            refusal.message().contains("not one this instance made"),
            "{refusal}"
        );
        assert!(instance.free_fmu_state(own).is_err());
    }

    #[test]
    fn a_state_of_the_other_interface_is_refused_naming_its_phase() {
        let mut co_simulation = test_instance(InterfaceKind::CoSimulation);
        co_simulation.enter_initialization_mode().unwrap();
        co_simulation.exit_initialization_mode().unwrap();
        let handle = co_simulation.get_fmu_state(std::ptr::null_mut()).unwrap();
        let mut bytes = vec![0; serialized_size()];
        co_simulation
            .serialize_fmu_state(handle, &mut bytes)
            .unwrap();
        let mut model_exchange = test_instance(InterfaceKind::ModelExchange);
        let refusal = model_exchange
            .deserialize_fmu_state(&bytes, std::ptr::null_mut())
            .unwrap_err();
        // "step mode" is the test logger's name of the phase.
        assert!(
            refusal.message().contains("in the state step mode"),
            "{refusal}"
        );
        assert!(refusal.message().contains("other interface"), "{refusal}");
    }
}
