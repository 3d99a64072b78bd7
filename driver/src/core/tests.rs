//! The instance through its calls: phases, values, steps and FMU states,
//! with the numbers of docs/driver.md.

use super::test_logger::{RecordingLogger, test_instance};
use super::*;
use crate::core::snapshot::{deserialize, serialize, serialized_size};
use crate::interface::{GUID, Kind, ValueReference, vr};

fn real(instance: &Instance<impl Log>, vr: ValueReference) -> f64 {
    let mut value = [f64::NAN];
    instance.get_real(&[vr], &mut value).unwrap();
    value[0]
}

fn integer(instance: &Instance<impl Log>, vr: ValueReference) -> i32 {
    let mut value = [i32::MIN];
    instance.get_integer(&[vr], &mut value).unwrap();
    value[0]
}

/// An instance on `course` with the car at `(x, 0)`, heading east at `v`,
/// initialized.
fn initialized(course: i32, x: f64, v: f64) -> Instance<RecordingLogger> {
    let mut instance = test_instance();
    instance.set_integer(&[vr::course], &[course]).unwrap();
    instance.enter_initialization_mode().unwrap();
    instance.set_real(&[vr::x, vr::v], &[x, v]).unwrap();
    instance.exit_initialization_mode().unwrap();
    instance
}

#[test]
fn an_instance_passes_through_its_phases_and_a_reset_starts_again() {
    let mut instance = test_instance();
    assert_eq!(instance.phase(), Phase::Instantiated);
    assert_eq!(
        instance.setup_experiment(None, 2.0, Some(3.0)),
        Ok(Success::Ok)
    );
    instance.enter_initialization_mode().unwrap();
    assert_eq!(instance.phase(), Phase::InitializationMode);
    instance.exit_initialization_mode().unwrap();
    assert_eq!(instance.phase(), Phase::StepMode);
    assert_eq!(instance.do_step(2.0, 0.25), Ok(Success::Ok));
    assert_eq!(instance.last_successful_time(), 2.25);
    assert!(instance.do_step(2.25, 1.0).is_err(), "beyond the stop time");
    instance.terminate().unwrap();
    assert_eq!(instance.phase(), Phase::Terminated);
    instance.reset().unwrap();
    assert_eq!(instance.phase(), Phase::Instantiated);
    assert_eq!(instance.time(), 0.0);
    let events = instance.logger().of(LogKind::Event);
    assert!(
        events[0].contains("instantiated for Co-Simulation"),
        "{events:?}"
    );
    assert!(
        events
            .iter()
            .any(|e| e.contains("initialized at t = 2 s on the double lane change")),
        "{events:?}"
    );
    assert!(
        events
            .iter()
            .any(|e| e.contains("terminated at t = 2.25 s")),
        "{events:?}"
    );
}

#[test]
fn model_exchange_and_a_foreign_guid_are_refused() {
    let refused = Instance::instantiate(
        InterfaceKind::ModelExchange,
        GUID,
        RecordingLogger::default(),
    );
    let (_, refusal) = refused.expect_err("no Model Exchange");
    assert!(
        refusal.message().contains("Co-Simulation only"),
        "{refusal}"
    );
    let refused = Instance::instantiate(
        InterfaceKind::CoSimulation,
        "{not-this-fmu}",
        RecordingLogger::default(),
    );
    let (_, refusal) = refused.expect_err("a foreign GUID");
    assert_eq!(refusal.severity(), Severity::Error);
    assert!(refusal.message().contains("{not-this-fmu}"), "{refusal}");
}

/// docs/driver.md, "Timing": before the first step the outputs are their
/// initial values, delta = phi = F_B = 0 and gear = gear_start.
#[test]
fn before_the_first_step_the_outputs_are_their_initial_values() {
    let mut instance = test_instance();
    instance.set_integer(&[vr::gear_start], &[2]).unwrap();
    assert_eq!(integer(&instance, vr::gear), 2);
    instance.enter_initialization_mode().unwrap();
    // The car 0.5 m left of the lane change's start, at 20 m/s.
    instance
        .set_real(&[vr::x, vr::y, vr::v], &[-30.0, 0.5, 20.0])
        .unwrap();
    instance.exit_initialization_mode().unwrap();
    for output in [vr::delta, vr::phi, vr::F_B] {
        assert_eq!(real(&instance, output), 0.0);
    }
    assert_eq!(integer(&instance, vr::gear), 2);
    // The front axle is l_f ahead: s = 20 + 1.19016, e_lat = 0.5.
    assert!((real(&instance, vr::s) - 21.19016).abs() < 1e-9);
    assert!((real(&instance, vr::e_lat) - 0.5).abs() < 1e-12);
    assert_eq!(real(&instance, vr::v_target), 22.2222);
    // Setting the inputs changes no output until the next step.
    instance.set_real(&[vr::y], &[-0.5]).unwrap();
    assert!((real(&instance, vr::e_lat) - 0.5).abs() < 1e-12);
    instance.do_step(0.0, 0.01).unwrap();
    assert!((real(&instance, vr::e_lat) + 0.5).abs() < 1e-12);
    // Right of the course: steering to the left, at 0.5 rad/s for 0.01 s.
    assert!((real(&instance, vr::delta) - 0.005).abs() < 1e-15);
    assert!(real(&instance, vr::phi) > 0.0);
}

#[test]
fn a_parameter_outside_its_range_is_refused_naming_the_range_and_nothing_is_stored() {
    let mut instance = test_instance();
    let refusal = instance
        .set_real(&[vr::v_ref, vr::delta_max], &[10.0, 0.6])
        .unwrap_err();
    assert_eq!(
        refusal.message(),
        "delta_max = 0.6 is outside its range [0, 0.5]; the value stays 0.5"
    );
    assert_eq!(real(&instance, vr::v_ref), 22.2222, "all or nothing");
    let refusal = instance.set_integer(&[vr::course], &[3]).unwrap_err();
    assert!(
        refusal
            .message()
            .starts_with("course = 3 is outside its range [1, 2]"),
        "{refusal}"
    );
    assert!(instance.set_integer(&[vr::gear_start], &[0]).is_err());
    assert!(instance.set_real(&[vr::k_stanley], &[f64::NAN]).is_err());
    assert_eq!(instance.set_integer(&[vr::course], &[2]), Ok(Success::Ok));
    assert_eq!(integer(&instance, vr::course), 2);
}

#[test]
fn an_input_outside_its_range_is_clamped_with_a_warning_logged_once_per_run() {
    let mut instance = initialized(1, -30.0, 20.0);
    assert_eq!(instance.set_real(&[vr::v], &[-1.0]), Ok(Success::Warning));
    assert_eq!(real(&instance, vr::v), 0.0);
    assert_eq!(instance.set_real(&[vr::v], &[-2.0]), Ok(Success::Warning));
    let warnings = instance.logger().of(LogKind::Warning);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0].starts_with("v = -1 is outside its range [0, inf); using 0"),
        "{warnings:?}"
    );
}

#[test]
fn parameters_are_fixed_after_initialization_and_outputs_never_settable() {
    let mut instance = initialized(1, -30.0, 20.0);
    let refusal = instance.set_real(&[vr::kp], &[1.0]).unwrap_err();
    assert!(refusal.message().contains("a fixed parameter"), "{refusal}");
    assert!(
        refusal.message().ends_with("in the state step mode"),
        "{refusal}"
    );
    assert!(instance.set_integer(&[vr::gear_start], &[3]).is_err());
    let refusal = instance.set_real(&[vr::delta], &[0.1]).unwrap_err();
    assert!(
        refusal
            .message()
            .contains("delta (value reference 10) is an output"),
        "{refusal}"
    );
    assert!(instance.set_integer(&[vr::gear], &[3]).is_err());
    let mut test = test_instance();
    assert!(test.set_real(&[vr::s], &[1.0]).is_err());
    // Inputs may be set in every phase the face lets through.
    assert_eq!(instance.set_real(&[vr::x], &[-29.0]), Ok(Success::Ok));
}

#[test]
fn a_value_of_another_type_is_refused_with_the_function_to_use() {
    let instance = test_instance();
    let refusal = instance.get_real(&[vr::gear], &mut [0.0]).unwrap_err();
    assert!(
        refusal.message().contains(
            "gear (value reference 13) is an Int32, not a Float64; use GetInt32/SetInt32"
        ),
        "{refusal}"
    );
    assert!(instance.get_real(&[999], &mut [0.0]).is_err());
    assert!(instance.get_integer(&[vr::x], &mut [0]).is_err());
    assert!(
        instance
            .refuse_unknown_kind(&[vr::x], Kind::Boolean)
            .is_err()
    );
    assert_eq!(
        instance.refuse_unknown_kind(&[], Kind::Boolean),
        Ok(Success::Ok)
    );
    let refusal = instance.refuse_type(&[vr::x], "Float32").unwrap_err();
    assert!(
        refusal.message().contains("no Float32 variables"),
        "{refusal}"
    );
}

#[test]
fn radii_that_do_not_fit_are_refused_at_exit_naming_both_straights() {
    let mut instance = test_instance();
    instance
        .set_real(&[vr::L_2, vr::R_3], &[20.0, 200.0])
        .unwrap();
    instance.set_integer(&[vr::course], &[2]).unwrap();
    instance.enter_initialization_mode().unwrap();
    let refusal = instance.exit_initialization_mode().unwrap_err();
    assert!(
        refusal
            .message()
            .starts_with("ExitInitializationMode: the closed track"),
        "{refusal}"
    );
    assert!(refusal.message().contains("L_3 = "), "{refusal}");
    assert!(refusal.message().contains("L_4 = "), "{refusal}");
    assert_eq!(instance.phase(), Phase::InitializationMode);
    instance
        .set_real(&[vr::L_2, vr::R_3], &[80.0, 100.0])
        .unwrap();
    instance.exit_initialization_mode().unwrap();
    assert!(instance.course().is_closed());
}

#[test]
fn a_step_from_another_time_or_of_no_length_is_refused_and_changes_nothing() {
    let mut instance = initialized(1, -30.0, 20.0);
    let refusal = instance.do_step(1.0, 0.01).unwrap_err();
    assert!(
        refusal.message().contains("is not the FMU's time 0"),
        "{refusal}"
    );
    assert!(instance.do_step(0.0, 0.0).is_err());
    assert!(instance.do_step(0.0, f64::NAN).is_err());
    assert_eq!(instance.phase(), Phase::StepMode);
    assert_eq!(instance.last_successful_time(), 0.0);
    assert_eq!(real(&instance, vr::phi), 0.0);
}

#[test]
fn the_gear_shifts_up_after_the_hold_time_and_the_shift_is_logged() {
    let mut instance = initialized(1, -30.0, 20.0);
    instance.set_real(&[vr::w_mot], &[500.0]).unwrap();
    let mut time = 0.0;
    for _ in 0..99 {
        instance.do_step(time, 0.01).unwrap();
        time += 0.01;
    }
    assert_eq!(integer(&instance, vr::gear), 4, "tau = 0.99 s < t_shift");
    instance.do_step(time, 0.01).unwrap();
    assert_eq!(integer(&instance, vr::gear), 5);
    let events = instance.logger().of(LogKind::Event);
    assert!(
        events
            .iter()
            .any(|e| e.starts_with("shifted up from gear 4 to 5 at t = 1")),
        "{events:?}"
    );
}

#[test]
fn the_laps_of_the_closed_track_unwrap_s() {
    // Heading east 2 m before the start, on the last arc's end: 40 asin(2 /
    // 40.05) = 1.998 m of arc length before the end of the lap.
    let mut instance = initialized(2, -2.0 - 1.19016, 20.0);
    let lap = instance.course().length();
    assert!((real(&instance, vr::s) - (lap - 1.998)).abs() < 1e-3);
    instance.set_real(&[vr::x], &[1.0 - 1.19016]).unwrap();
    instance.do_step(0.0, 0.1).unwrap();
    assert!((real(&instance, vr::s) - (lap + 1.0)).abs() < 1e-9);
}

#[test]
fn an_fmu_state_restores_the_instance_and_survives_serialization_into_another() {
    let mut instance = initialized(2, 10.0, 15.0);
    instance
        .set_real(&[vr::y, vr::w_mot], &[0.3, 460.0])
        .unwrap();
    let mut time = 0.0;
    for _ in 0..120 {
        instance.do_step(time, 0.01).unwrap();
        time += 0.01;
    }
    let saved = instance.get_fmu_state(std::ptr::null_mut()).unwrap();
    let at_save = instance.current;
    instance.do_step(time, 0.5).unwrap();
    assert_ne!(instance.current, at_save);
    instance.set_fmu_state(saved).unwrap();
    assert_eq!(instance.current, at_save);

    let mut bytes = vec![0; instance.serialized_fmu_state_size(saved).unwrap()];
    instance.serialize_fmu_state(saved, &mut bytes).unwrap();
    // Another instance, still on the lane change's default course: the
    // restored state brings the closed track's parameters, and its course.
    let mut other = test_instance();
    let copy = other
        .deserialize_fmu_state(&bytes, std::ptr::null_mut())
        .unwrap();
    other.set_fmu_state(copy).unwrap();
    assert_eq!(other.current, at_save);
    assert!(other.course().is_closed());
    other.do_step(time, 0.01).unwrap();
    instance.do_step(time, 0.01).unwrap();
    assert_eq!(other.current, instance.current);
}

#[test]
fn a_freed_or_foreign_fmu_state_is_refused() {
    let mut instance = test_instance();
    let mut other = test_instance();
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

fn serialized(saved: &FmuState) -> Vec<u8> {
    let mut bytes = vec![0; serialized_size()];
    serialize(saved, &mut bytes).unwrap();
    bytes
}

#[test]
fn every_truncation_and_every_single_bit_flip_is_refused() {
    let mut instance = initialized(1, -30.0, 20.0);
    instance.do_step(0.0, 0.01).unwrap();
    let bytes = serialized(&instance.current);
    assert_eq!(deserialize(&bytes), Ok(instance.current));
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
    let mut small = vec![0; 10];
    let message = serialize(&instance.current, &mut small).unwrap_err();
    assert!(
        message.contains(&serialized_size().to_string()),
        "{message}"
    );
}

/// A drive along the lane change's straight start with the car's speed
/// low: the driver accelerates in a straight line, and a step allocates
/// nothing it keeps (the course is as long as it was).
#[test]
fn on_the_straight_the_driver_only_accelerates() {
    let mut instance = initialized(1, -40.0, 15.0);
    let samples = instance.course().samples().len();
    let mut time = 0.0;
    for _ in 0..50 {
        instance.do_step(time, 0.01).unwrap();
        time += 0.01;
    }
    assert_eq!(real(&instance, vr::delta), 0.0);
    assert_eq!(real(&instance, vr::F_B), 0.0);
    // 0.3 * 7.2222 is above 1: the pedal is floored, the integral held.
    assert_eq!(real(&instance, vr::phi), 1.0);
    assert_eq!(instance.current.controller.integral, 0.0);
    assert_eq!(instance.course().samples().len(), samples);
}

/// A logger that wants nothing: an importer with debug logging off.
#[derive(Debug)]
struct Quiet;

impl Log for Quiet {
    fn wants(&self, _kind: LogKind) -> bool {
        false
    }

    fn log(&self, _kind: LogKind, _message: &str) {}

    fn phase_name(&self, _phase: Phase) -> &'static str {
        "a phase"
    }

    fn prefix(&self) -> &'static str {
        ""
    }

    fn setup_function(&self) -> &'static str {
        "setup"
    }

    fn identity_argument(&self) -> &'static str {
        "token"
    }

    fn type_name(&self, _kind: Kind) -> &'static str {
        "type"
    }
}

/// The samples are allocated at ExitInitializationMode; setting the inputs,
/// stepping (gear shifts included) and reading the outputs allocate nothing.
#[test]
fn a_step_allocates_nothing() {
    use crate::counting_allocator::allocations;
    let mut instance = Instance::instantiate(InterfaceKind::CoSimulation, GUID, Quiet)
        .map_err(|(_, refusal)| refusal)
        .unwrap();
    instance.set_integer(&[vr::course], &[2]).unwrap();
    instance.enter_initialization_mode().unwrap();
    instance.exit_initialization_mode().unwrap();
    let mut outputs = [0.0; 4];
    let mut gear = [0];
    let before = allocations();
    let mut time = 0.0;
    for k in 0..300 {
        let x = f64::from(k) * 0.2;
        instance
            .set_real(&[vr::x, vr::y, vr::v, vr::w_mot], &[x, 0.1, 20.0, 500.0])
            .unwrap();
        instance.do_step(time, 0.01).unwrap();
        time += 0.01;
        instance
            .get_real(&[vr::delta, vr::phi, vr::F_B, vr::s], &mut outputs)
            .unwrap();
        instance.get_integer(&[vr::gear], &mut gear).unwrap();
    }
    assert_eq!(allocations(), before);
    assert_eq!(gear, [5], "a shift was made");
}
