//! The FMI 3.0 archive through the `fmi` crate's FMI 3.0 importer, an
//! importer independent of this repository: its reading of the model
//! description against the kit's, and Co-Simulation and Model Exchange runs
//! against the FMI 2.0 archive driven through the same crate, which must give
//! the same bits.

use std::sync::Arc;

use fmi::EventFlags;
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::instance::{InstanceCS, InstanceME};
use fmi::fmi3::schema::{Causality, Variability, VariableType};
use fmi::fmi3::{CoSimulation, Common, Fmi3Error, Fmi3Model, Fmi3Res, GetSet, ModelExchange};
use fmi::traits::FmiImport;
use fmu_test_kit::fmi3::fmi3_type;
use fmu_test_kit::{fmu3_path, packaged3};

use crate::common::{Integrated, Slave, Status, output_names, vr};
use crate::model_exchange::Model;

impl From<Result<Fmi3Res, Fmi3Error>> for Status {
    fn from(result: Result<Fmi3Res, Fmi3Error>) -> Self {
        match result {
            Ok(Fmi3Res::OK) => Status::Ok,
            Ok(Fmi3Res::Warning) => Status::Warning,
            Err(Fmi3Error::Discard) => Status::Discard,
            Err(Fmi3Error::Error) => Status::Error,
            Err(Fmi3Error::Fatal) => Status::Fatal,
        }
    }
}

/// The FMI 3.0 archive as packaged, unpacked by the `fmi` crate. Its reader
/// (fmi-schema 0.8) refuses `quantity`, `unit`, `displayUnit` and `nominal`
/// on a `<Float64>`, so the model description gives them through each
/// variable's declared type (docs/fmu.md); a description it refuses fails here.
fn import() -> Arc<Fmi3Import> {
    let path = fmu3_path();
    let archive = std::fs::read(&path).expect("the archive");
    match fmi::import::new::<_, Fmi3Import>(std::io::Cursor::new(archive)) {
        Ok(import) => Arc::new(import),
        Err(error) => panic!("the fmi crate cannot import {}: {error}", path.display()),
    }
}

/// The `fmi` crate's name for the FMI 3.0 type of a variable.
fn type_name(data_type: VariableType) -> &'static str {
    match data_type {
        VariableType::FmiFloat64 => "Float64",
        VariableType::FmiInt32 => "Int32",
        VariableType::FmiInt64 => "Int64",
        other => panic!("this FMU has no variable of type {other:?}"),
    }
}

fn causality_name(causality: Causality) -> &'static str {
    match causality {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
        other => panic!("this FMU declares no causality {other:?}"),
    }
}

fn variability_name(variability: Variability) -> &'static str {
    match variability {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

#[test]
fn the_fmi_crate_reads_the_fmi3_description_as_the_kit_reads_its_source() {
    let import = import();
    let description = import.model_description();
    let kit = &packaged3().model;
    assert_eq!(description.fmi_version, "3.0");
    assert_eq!(description.instantiation_token, kit.guid);
    assert!(description.model_exchange.is_some() && description.co_simulation.is_some());
    let read: Vec<(String, u32, &str, &str, &str)> = description
        .model_variables
        .iter_abstract()
        .map(|v| {
            (
                v.name().to_owned(),
                v.value_reference(),
                causality_name(v.causality()),
                variability_name(v.variability()),
                type_name(v.data_type()),
            )
        })
        .collect();
    // fmi-schema 0.8 has no Enumeration variables (it drops the element), so
    // the kit's Enumerations are missing from its reading; every other
    // variable is there, with the same name, value reference, causality,
    // variability and FMI 3.0 type. The independent variable `time`, which
    // FMI 3.0 requires, is the one the FMI 2.0 source has not.
    let expected: Vec<(String, u32, &str, &str, &str)> = kit
        .variables
        .iter()
        .filter(|v| fmi3_type(v) != "Enumeration")
        .map(|v| {
            (
                v.name.clone(),
                v.value_reference,
                v.causality.as_str(),
                v.variability.as_str(),
                fmi3_type(v),
            )
        })
        .collect();
    let without_time: Vec<_> = read
        .iter()
        .filter(|(_, _, causality, _, _)| *causality != "independent")
        .cloned()
        .collect();
    let owned = |list: &[(String, u32, &str, &str, &str)]| -> Vec<String> {
        list.iter().map(|v| format!("{v:?}")).collect()
    };
    assert_eq!(owned(&without_time), owned(&expected));
    assert!(
        read.len() - without_time.len() <= 1,
        "at most one independent variable"
    );
    // Structure: the state derivatives in the order of the state vector, the
    // event indicators in the order of their indices, the outputs.
    let derivatives: Vec<u32> = description
        .model_structure
        .continuous_state_derivatives()
        .map(|u| u.value_reference)
        .collect();
    let kit_derivatives: Vec<u32> = kit
        .state_derivatives()
        .iter()
        .map(|d| d.value_reference)
        .collect();
    assert_eq!(derivatives, kit_derivatives);
    let indicators: Vec<u32> = description
        .model_structure
        .event_indicators()
        .map(|u| u.value_reference)
        .collect();
    let kit_indicators: Vec<u32> = kit
        .event_indicators()
        .iter()
        .map(|v| v.value_reference)
        .collect();
    assert_eq!(indicators, kit_indicators);
    assert_eq!(kit_indicators.len(), kit.number_of_event_indicators);
    let outputs: Vec<u32> = description
        .model_structure
        .outputs()
        .map(|u| u.value_reference)
        .collect();
    let kit_outputs: Vec<u32> = kit
        .with_causality("output")
        .map(|v| v.value_reference)
        .collect();
    assert_eq!(outputs, kit_outputs);
}

/// The maneuver of the comparisons at time `t`: a sine steer, throttle, a
/// brake pulse and side wind, all inside their ranges.
fn maneuver(t: f64) -> [(&'static str, f64); 4] {
    let braking = (1.0..1.5).contains(&t);
    [
        ("delta", 0.08 * (1.3 * t).sin()),
        ("phi", if braking { 0.0 } else { 0.4 }),
        ("F_B", if braking { 3000.0 } else { 0.0 }),
        ("v_wind", 3.0 * (0.7 * t).cos()),
    ]
}

/// A gear change of the maneuver: third gear from 2 s on.
fn gear(t: f64) -> i32 {
    if t >= 2.0 { 3 } else { 2 }
}

const H: f64 = 0.01;
const STEPS: usize = 300;

/// The FMI 3.0 Co-Simulation instance through the `fmi` crate.
struct Slave3 {
    instance: InstanceCS,
    _import: Arc<Fmi3Import>,
}

impl Slave3 {
    fn initialized(name: &str) -> Slave3 {
        let import = import();
        let mut instance = import
            .instantiate_cs(name, false, true, false, false, &[])
            .unwrap_or_else(|e| panic!("fmi3InstantiateCoSimulation: {e}"));
        let status: Status = instance.enter_initialization_mode(None, 0.0, None).into();
        assert_eq!(status, Status::Ok, "fmi3EnterInitializationMode");
        let status: Status = instance.exit_initialization_mode().into();
        assert_eq!(status, Status::Ok, "fmi3ExitInitializationMode");
        Slave3 {
            instance,
            _import: import,
        }
    }

    fn set(&mut self, name: &str, value: f64) {
        let status: Status = self.instance.set_float64(&[vr(name)], &[value]).into();
        assert_eq!(status, Status::Ok, "fmi3SetFloat64 of {name}");
    }

    fn set_gear(&mut self, gear: i32) {
        let status: Status = self.instance.set_int32(&[vr("gear")], &[gear]).into();
        assert_eq!(status, Status::Ok, "fmi3SetInt32 of gear");
    }

    fn step(&mut self, t: f64) {
        let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
        let status: Status = self
            .instance
            .do_step(
                t,
                H,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
            .into();
        assert_eq!(status, Status::Ok, "fmi3DoStep at {t}");
        assert!(!event && !terminate && !early, "fmi3DoStep at {t}: flags");
        assert_eq!(last, t + H, "lastSuccessfulTime");
    }

    fn outputs(&mut self) -> Vec<f64> {
        let vrs: Vec<u32> = output_names().iter().map(|n| vr(n)).collect();
        let mut values = vec![f64::NAN; vrs.len()];
        let status: Status = self.instance.get_float64(&vrs, &mut values).into();
        assert_eq!(status, Status::Ok, "fmi3GetFloat64 of the outputs");
        values
    }
}

#[test]
fn co_simulation_gives_bitwise_the_outputs_of_fmi2_on_the_same_maneuver() {
    let mut fmi2 = Slave::initialized("FMI 2.0");
    let mut fmi3 = Slave3::initialized("FMI 3.0");
    for _ in 0..STEPS {
        // The same communication points: the FMI 2.0 slave's, which it
        // advances by adding the step size.
        let t = fmi2.time();
        for (name, value) in maneuver(t) {
            assert_eq!(fmi2.set_real(name, value), Status::Ok);
            fmi3.set(name, value);
        }
        assert_eq!(fmi2.set_integer("gear", gear(t)), Status::Ok);
        fmi3.set_gear(gear(t));
        fmi2.step(H);
        fmi3.step(t);
        let (two, three) = (fmi2.outputs(), fmi3.outputs());
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&three), bits(&two), "the outputs at {} s", t + H);
    }
}

/// The FMI 3.0 Model Exchange instance through the `fmi` crate.
struct Model3 {
    instance: InstanceME,
    _import: Arc<Fmi3Import>,
}

impl Model3 {
    /// Initialised from time 0 with the model description's tolerance and
    /// the start values given, its event iteration done: in continuous-time
    /// mode.
    fn simulating(name: &str, start: &[(&str, f64)]) -> Model3 {
        let import = import();
        let mut instance = import
            .instantiate_me(name, false, true)
            .unwrap_or_else(|e| panic!("fmi3InstantiateModelExchange: {e}"));
        let tolerance = crate::common::default_tolerance();
        let status: Status = instance
            .enter_initialization_mode(Some(tolerance), 0.0, None)
            .into();
        assert_eq!(status, Status::Ok, "fmi3EnterInitializationMode");
        for &(name, value) in start {
            let status: Status = instance.set_float64(&[vr(name)], &[value]).into();
            assert_eq!(status, Status::Ok, "{name} = {value}");
        }
        let status: Status = instance.exit_initialization_mode().into();
        assert_eq!(status, Status::Ok, "fmi3ExitInitializationMode");
        let mut flags = EventFlags::default();
        let status: Status = instance.update_discrete_states(&mut flags).into();
        assert_eq!(status, Status::Ok, "fmi3UpdateDiscreteStates");
        assert!(!flags.discrete_states_need_update, "{flags:?}");
        let status: Status = instance.enter_continuous_time_mode().into();
        assert_eq!(status, Status::Ok, "fmi3EnterContinuousTimeMode");
        Model3 {
            instance,
            _import: import,
        }
    }

    fn set_input(&mut self, name: &str, value: f64) {
        let status: Status = self.instance.set_float64(&[vr(name)], &[value]).into();
        assert_eq!(status, Status::Ok, "fmi3SetFloat64 of {name}");
    }
}

impl Integrated for Model3 {
    fn states(&mut self) -> [f64; 6] {
        let mut x = [f64::NAN; 6];
        let status: Status = self.instance.get_continuous_states(&mut x).into();
        assert_eq!(status, Status::Ok, "fmi3GetContinuousStates");
        x
    }

    fn set_time(&mut self, t: f64) {
        let status: Status = ModelExchange::set_time(&mut self.instance, t).into();
        assert_eq!(status, Status::Ok, "fmi3SetTime({t})");
    }

    fn set_states(&mut self, x: &[f64; 6]) {
        let status: Status = self.instance.set_continuous_states(x).into();
        assert_eq!(status, Status::Ok, "fmi3SetContinuousStates({x:?})");
    }

    fn derivatives(&mut self) -> [f64; 6] {
        let mut dx = [f64::NAN; 6];
        let status: Status = self
            .instance
            .get_continuous_state_derivatives(&mut dx)
            .into();
        assert_eq!(status, Status::Ok, "fmi3GetContinuousStateDerivatives");
        dx
    }

    fn completed_integrator_step(&mut self) -> (bool, bool) {
        let (mut enter_event_mode, mut terminate) = (true, true);
        let status: Status = self
            .instance
            .completed_integrator_step(true, &mut enter_event_mode, &mut terminate)
            .into();
        assert_eq!(status, Status::Ok, "fmi3CompletedIntegratorStep");
        (enter_event_mode, terminate)
    }
}

#[test]
fn model_exchange_by_rk4_gives_bitwise_the_states_of_fmi2_on_the_same_maneuver() {
    let start = [("v", 18.0), ("w_z", 0.05)];
    let mut fmi2 = Model::simulating("FMI 2.0", &start);
    let mut fmi3 = Model3::simulating("FMI 3.0", &start);
    for i in 0..STEPS {
        let t = i as f64 * H;
        // The continuous inputs only: a gear change is an event.
        for (name, value) in maneuver(t) {
            assert_eq!(fmi2.set(name, value), Status::Ok);
            fmi3.set_input(name, value);
        }
        let (two, three) = (fmi2.rk4_step(t, H), fmi3.rk4_step(t, H));
        let bits = |x: &[f64; 6]| x.map(f64::to_bits);
        assert_eq!(bits(&three), bits(&two), "the states at {} s", t + H);
    }
}
