use quick_xml::Reader;
use quick_xml::events::Event;

use super::*;

/// The car's model description, as packed.
const CAR_XML: &str = include_str!("../../../modelDescription/modelDescription.xml");

/// A stand-in of the driver's model description with docs/driver.md's
/// connected variables and a few of its parameters.
fn stand_in_driver(rename: Option<(&str, &str)>, delta_unit: &str) -> String {
    let mut xml = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="SingleTrackDriver" guid="{{70c49fe2-ed34-408d-b6b6-f508a488608c}}">
  <CoSimulation modelIdentifier="SingleTrackDriver"/>
  <UnitDefinitions>
    <Unit name="1"><BaseUnit/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
  </UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="1" causality="input" variability="continuous"><Real unit="m" start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="2" causality="input" variability="continuous"><Real unit="m" start="0"/></ScalarVariable>
    <ScalarVariable name="psi" valueReference="3" causality="input" variability="continuous"><Real unit="rad" start="0"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="4" causality="input" variability="continuous"><Real unit="m/s" start="0"/></ScalarVariable>
    <ScalarVariable name="w_mot" valueReference="5" causality="input" variability="continuous"><Real unit="rad/s" start="0"/></ScalarVariable>
    <ScalarVariable name="delta" valueReference="10" causality="output" variability="continuous" initial="exact"><Real unit="{delta_unit}" start="0"/></ScalarVariable>
    <ScalarVariable name="phi" valueReference="11" causality="output" variability="continuous" initial="exact"><Real unit="1" start="0"/></ScalarVariable>
    <ScalarVariable name="F_B" valueReference="12" causality="output" variability="continuous" initial="exact"><Real unit="N" start="0"/></ScalarVariable>
    <ScalarVariable name="gear" valueReference="13" causality="output" variability="discrete" initial="exact"><Integer start="4"/></ScalarVariable>
    <ScalarVariable name="course" valueReference="100" causality="parameter" variability="fixed"><Integer start="1"/></ScalarVariable>
    <ScalarVariable name="v_ref" valueReference="101" causality="parameter" variability="fixed"><Real unit="m/s" start="22.2222"/></ScalarVariable>
    <ScalarVariable name="gear_start" valueReference="115" causality="parameter" variability="fixed"><Integer start="4"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>
"#
    );
    if let Some((from, to)) = rename {
        xml = xml.replace(&format!("name=\"{from}\""), &format!("name=\"{to}\""));
    }
    xml
}

fn descriptions(driver: &str) -> (ModelDescription, ModelDescription) {
    (
        ModelDescription::parse(CAR_XML).expect("the car's model description parses"),
        ModelDescription::parse(driver).expect("the stand-in parses"),
    )
}

fn system<'a>(
    scenario: &'a Scenario,
    car: &'a ModelDescription,
    driver: &'a ModelDescription,
) -> Result<System<'a>, String> {
    System::new(
        scenario,
        [
            Component {
                name: CAR,
                file: "SingleTrack.fmu".into(),
                description: car,
            },
            Component {
                name: DRIVER,
                file: "SingleTrackDriver.fmu".into(),
                description: driver,
            },
        ],
    )
}

/// Every element of `xml` (well-formed, or the reader fails) with its
/// attributes, in document order; prefixes kept as written.
fn elements(xml: &str) -> Vec<(String, Vec<(String, String)>)> {
    let mut reader = Reader::from_str(xml);
    let mut found = Vec::new();
    loop {
        match reader.read_event().expect("well-formed XML") {
            Event::Start(element) | Event::Empty(element) => {
                let name = String::from_utf8_lossy(element.name().as_ref()).into_owned();
                let attributes = element
                    .attributes()
                    .map(|attribute| {
                        let attribute = attribute.expect("an attribute");
                        (
                            String::from_utf8_lossy(attribute.key.as_ref()).into_owned(),
                            attribute
                                .unescape_value()
                                .expect("an attribute value")
                                .into_owned(),
                        )
                    })
                    .collect();
                found.push((name, attributes));
            }
            Event::Eof => break,
            _ => {}
        }
    }
    found
}

fn attribute<'a>(element: &'a (String, Vec<(String, String)>), key: &str) -> Option<&'a str> {
    element
        .1
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
}

#[test]
fn the_ssd_connects_the_nine_variables_with_the_units_of_the_model_descriptions() {
    let driver = stand_in_driver(None, "rad");
    let (car, driver) = descriptions(&driver);
    let ssd = system(&SCENARIOS[0], &car, &driver)
        .expect("a system")
        .ssd();
    let found = elements(&ssd);
    assert_eq!(found[0].0, "ssd:SystemStructureDescription");
    assert_eq!(attribute(&found[0], "name"), Some("LaneChange"));
    assert_eq!(attribute(&found[0], "version"), Some("1.0"));
    let connections: Vec<_> = found
        .iter()
        .filter(|e| e.0 == "ssd:Connection")
        .map(|e| {
            (
                attribute(e, "startElement").unwrap_or_default().to_string(),
                attribute(e, "startConnector")
                    .unwrap_or_default()
                    .to_string(),
                attribute(e, "endElement").unwrap_or_default().to_string(),
                attribute(e, "endConnector").unwrap_or_default().to_string(),
            )
        })
        .collect();
    assert_eq!(connections.len(), 9);
    assert!(connections.contains(&("car".into(), "x".into(), "driver".into(), "x".into())));
    assert!(connections.contains(&("driver".into(), "gear".into(), "car".into(), "gear".into())));
    // Each connector once per component, typed: 9 on each side.
    let connectors: Vec<_> = found
        .iter()
        .enumerate()
        .filter(|(_, e)| e.0 == "ssd:Connector")
        .map(|(at, e)| {
            let typed = &found[at + 1];
            (
                attribute(e, "name").unwrap_or_default().to_string(),
                attribute(e, "kind").unwrap_or_default().to_string(),
                typed.0.clone(),
                attribute(typed, "unit").map(str::to_string),
            )
        })
        .collect();
    assert_eq!(connectors.len(), 18);
    // docs/driver.md's units, which are the car's.
    for (name, unit) in [
        ("x", "m"),
        ("y", "m"),
        ("psi", "rad"),
        ("v", "m/s"),
        ("w_mot", "rad/s"),
        ("delta", "rad"),
        ("phi", "1"),
        ("F_B", "N"),
    ] {
        let of_name: Vec<_> = connectors.iter().filter(|c| c.0 == name).collect();
        assert_eq!(of_name.len(), 2, "{name}");
        for connector in of_name {
            assert_eq!(connector.2, "ssc:Real", "{name}");
            assert_eq!(connector.3.as_deref(), Some(unit), "{name}");
        }
    }
    let gears: Vec<_> = connectors.iter().filter(|c| c.0 == "gear").collect();
    assert!(gears.iter().all(|c| c.2 == "ssc:Integer" && c.3.is_none()));
    assert!(
        !connectors.iter().any(|c| c.0 == "v_wind"),
        "no connector that nothing feeds"
    );
    // Every unit a connector uses is defined, with its base unit.
    let units: Vec<_> = found
        .iter()
        .filter(|e| e.0 == "ssc:Unit")
        .filter_map(|e| attribute(e, "name"))
        .collect();
    assert_eq!(units, ["1", "N", "m", "m/s", "rad", "rad/s"]);
    let newton = found
        .iter()
        .position(|e| e.0 == "ssc:Unit" && attribute(e, "name") == Some("N"))
        .expect("N");
    assert_eq!(
        found[newton + 1].1,
        [("kg", "1"), ("m", "1"), ("s", "-2")].map(|(k, v)| (k.to_string(), v.to_string()))
    );
}

#[test]
fn the_ssd_binds_every_parameter_and_the_initial_state() {
    let driver = stand_in_driver(None, "rad");
    let (car, driver) = descriptions(&driver);
    let ssd = system(&SCENARIOS[1], &car, &driver)
        .expect("a system")
        .ssd();
    let found = elements(&ssd);
    let sets: Vec<usize> = found
        .iter()
        .enumerate()
        .filter(|(_, e)| e.0 == "ssv:ParameterSet")
        .map(|(at, _)| at)
        .collect();
    assert_eq!(sets.len(), 2);
    assert_eq!(attribute(&found[sets[0]], "name"), Some("car"));
    let values_of = |from: usize, to: usize| -> Vec<(String, String, String)> {
        (from..to)
            .filter(|at| found[*at].0 == "ssv:Parameter")
            .map(|at| {
                (
                    attribute(&found[at], "name")
                        .unwrap_or_default()
                        .to_string(),
                    found[at + 1].0.clone(),
                    attribute(&found[at + 1], "value")
                        .unwrap_or_default()
                        .to_string(),
                )
            })
            .collect()
    };
    let car_values = values_of(sets[0], sets[1]);
    let car_parameters = car
        .variables
        .iter()
        .filter(|v| v.causality == "parameter")
        .count();
    assert_eq!(
        car_values.len(),
        car_parameters + 4,
        "every parameter and x, y, psi, v"
    );
    let value = |values: &[(String, String, String)], name: &str| {
        values
            .iter()
            .find(|(n, ..)| n == name)
            .map(|(_, kind, value)| (kind.clone(), value.clone()))
    };
    assert_eq!(
        value(&car_values, "m"),
        Some(("ssv:Real".into(), "1239".into()))
    );
    assert_eq!(
        value(&car_values, "tyreModel"),
        Some(("ssv:Integer".into(), "2".into()))
    );
    assert_eq!(
        value(&car_values, "v"),
        Some(("ssv:Real".into(), "22.2222".into()))
    );
    assert_eq!(
        value(&car_values, "x"),
        Some(("ssv:Real".into(), "0".into()))
    );
    let driver_values = values_of(sets[1], found.len());
    assert_eq!(
        driver_values,
        [
            ("course", "ssv:Integer", "2"),
            ("v_ref", "ssv:Real", "22.2222"),
            ("gear_start", "ssv:Integer", "4"),
        ]
        .map(|(a, b, c)| (a.to_string(), b.to_string(), c.to_string()))
    );
    // OMSimulator's master and libcosim's step.
    let master = found
        .iter()
        .find(|e| e.0 == "oms:FixedStepMaster")
        .expect("OMSimulator's fixed-step master");
    assert_eq!(attribute(master, "description"), Some("oms-ma"));
    assert_eq!(attribute(master, "stepSize"), Some("0.01"));
    let algorithm = found
        .iter()
        .find(|e| e.0 == "osp:FixedStepAlgorithm")
        .expect("libcosim's algorithm");
    assert_eq!(attribute(algorithm, "baseStepSize"), Some("0.01"));
    let experiment = found
        .iter()
        .find(|e| e.0 == "ssd:DefaultExperiment")
        .expect("a default experiment");
    assert_eq!(attribute(experiment, "stopTime"), Some("60"));
}

#[test]
fn the_osp_file_sets_the_same_values_and_connects_the_same_variables() {
    let driver = stand_in_driver(None, "rad");
    let (car, driver) = descriptions(&driver);
    let system = system(&SCENARIOS[0], &car, &driver).expect("a system");
    let found = elements(&system.osp());
    assert_eq!(found[0].0, "OspSystemStructure");
    let names: Vec<&str> = found.iter().map(|e| e.0.as_str()).collect();
    let position = |name: &str| names.iter().position(|n| *n == name).expect(name);
    assert!(
        position("StartTime") < position("EndTime")
            && position("EndTime") < position("BaseStepSize")
            && position("BaseStepSize") < position("Algorithm")
            && position("Algorithm") < position("Simulators")
            && position("Simulators") < position("Connections"),
        "in the order of OSP's schema"
    );
    let simulators: Vec<_> = found
        .iter()
        .filter(|e| e.0 == "Simulator")
        .map(|e| (attribute(e, "name"), attribute(e, "source")))
        .collect();
    assert_eq!(
        simulators,
        [
            (Some("car"), Some("SingleTrack.fmu")),
            (Some("driver"), Some("SingleTrackDriver.fmu"))
        ]
    );
    let initial = |name: &str| {
        let at = found
            .iter()
            .position(|e| e.0 == "InitialValue" && attribute(e, "variable") == Some(name))
            .expect(name);
        (
            found[at + 1].0.clone(),
            attribute(&found[at + 1], "value").map(str::to_string),
        )
    };
    assert_eq!(initial("x"), ("Real".into(), Some("-30".into())));
    assert_eq!(initial("course"), ("Integer".into(), Some("1".into())));
    let variables = found.iter().filter(|e| e.0 == "Variable").count();
    assert_eq!(variables, 2 * CONNECTIONS.len());
}

#[test]
fn a_renamed_or_mistyped_variable_fails_naming_it() {
    let renamed = stand_in_driver(Some(("w_mot", "omega")), "rad");
    let (car, driver) = descriptions(&renamed);
    let error = system(&SCENARIOS[0], &car, &driver).err().expect("refused");
    assert!(error.contains("driver.w_mot"), "{error}");

    let wrong_unit = stand_in_driver(None, "m");
    let (car, driver) = descriptions(&wrong_unit);
    let error = system(&SCENARIOS[0], &car, &driver).err().expect("refused");
    assert!(error.contains("driver.delta -> car.delta"), "{error}");

    let no_parameter = stand_in_driver(Some(("gear_start", "first_gear")), "rad");
    let (car, driver) = descriptions(&no_parameter);
    let error = system(&SCENARIOS[0], &car, &driver).err().expect("refused");
    assert!(error.contains("driver.gear_start"), "{error}");
}

/// The driver's model description, as packed.
const DRIVER_XML: &str = include_str!("../../../modelDescription/SingleTrackDriver.xml");

#[test]
fn the_systems_of_the_packed_model_descriptions_bind_every_parameter_of_docs_driver_md() {
    let (car, driver) = descriptions(DRIVER_XML);
    for scenario in &SCENARIOS {
        let system = system(scenario, &car, &driver).expect("a system");
        let osp = elements(&system.osp());
        let driver_at = osp
            .iter()
            .position(|e| e.0 == "Simulator" && attribute(e, "name") == Some("driver"))
            .expect("the driver");
        // docs/driver.md: the parameters have the value references 100 to 129.
        let driver_values = osp[driver_at..]
            .iter()
            .filter(|e| e.0 == "InitialValue")
            .count();
        assert_eq!(driver_values, 30, "{}", scenario.name);
        elements(&system.ssd());
    }
}
