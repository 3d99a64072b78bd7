//! The car and the driver FMU in a closed loop: the systems of
//! `target/system` (their connections, parameter values and communication
//! step) run by the plain fixed-step master of [`crate::master`], through
//! the FMI 2.0 functions of both binaries and again through their FMI 3.0
//! functions, recorded as `system.<scenario>.<k>` and
//! `fmi3.system.<scenario>.<k>`: every output of both units at every
//! communication point.
//!
//! The system file, written by the xtask from its description of the
//! systems:
//!
//! ```text
//! step H
//! connect FROM OUTPUT TO INPUT KIND        (KIND: Real or Integer)
//! record UNIT VARIABLE KIND
//! scenario NAME STOP
//! value SCENARIO UNIT VARIABLE KIND VALUE
//! ```
//!
//! Units are named `car` and `driver`, as in the systems.

use crate::fmi2_types::fmi2Status::fmi2OK;
use crate::fmi2_types::*;
use crate::master::{self, Link, Unit};
use crate::{Api, Plan, Records, ok};

/// The units' names, in the order of the master's units.
pub(crate) const UNITS: [&str; 2] = ["car", "driver"];

/// One scenario: its name, stop time, and the values set before the
/// initialisation ends, by unit: (name, value) of Reals and of Integers.
pub(crate) struct Scenario {
    pub(crate) name: String,
    pub(crate) stop: f64,
    pub(crate) reals: [Vec<(String, f64)>; 2],
    pub(crate) integers: [Vec<(String, fmi2Integer)>; 2],
}

/// The system file, read.
pub(crate) struct System {
    pub(crate) step: f64,
    /// (from unit, output, to unit, input, Integer).
    pub(crate) connections: Vec<(usize, String, usize, String, bool)>,
    /// (unit, variable, Integer).
    pub(crate) recorded: Vec<(usize, String, bool)>,
    pub(crate) scenarios: Vec<Scenario>,
}

fn unit_index(name: &str) -> Result<usize, String> {
    UNITS.iter().position(|unit| *unit == name).ok_or(format!(
        "unknown unit `{name}`; the units are car and driver"
    ))
}

fn is_integer(kind: &str) -> Result<bool, String> {
    match kind {
        "Integer" => Ok(true),
        "Real" => Ok(false),
        _ => Err(format!("unknown kind `{kind}`; expected Real or Integer")),
    }
}

impl System {
    pub(crate) fn read(path: &str) -> Result<System, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {path}: {e}"))?;
        let mut system = System {
            step: 0.0,
            connections: Vec::new(),
            recorded: Vec::new(),
            scenarios: Vec::new(),
        };
        for line in text.lines() {
            let words: Vec<&str> = line.split_whitespace().collect();
            let number = |text: &str| {
                text.parse::<f64>()
                    .map_err(|_| format!("{path}: `{text}` is no number in `{line}`"))
            };
            let at = |what: Result<(), String>| what.map_err(|e| format!("{path}: `{line}`: {e}"));
            match words.as_slice() {
                ["step", h] => system.step = number(h)?,
                ["connect", from, output, to, input, kind] => at((|| {
                    system.connections.push((
                        unit_index(from)?,
                        output.to_string(),
                        unit_index(to)?,
                        input.to_string(),
                        is_integer(kind)?,
                    ));
                    Ok(())
                })())?,
                ["record", unit, variable, kind] => at((|| {
                    system.recorded.push((
                        unit_index(unit)?,
                        variable.to_string(),
                        is_integer(kind)?,
                    ));
                    Ok(())
                })())?,
                ["scenario", name, stop] => system.scenarios.push(Scenario {
                    name: name.to_string(),
                    stop: number(stop)?,
                    reals: [Vec::new(), Vec::new()],
                    integers: [Vec::new(), Vec::new()],
                }),
                ["value", scenario, unit, variable, kind, value] => at((|| {
                    let unit = unit_index(unit)?;
                    let scenario = system
                        .scenarios
                        .iter_mut()
                        .find(|s| s.name == *scenario)
                        .ok_or(format!("no scenario {scenario} before its values"))?;
                    if is_integer(kind)? {
                        let value = value
                            .parse()
                            .map_err(|_| format!("{value} is no Integer"))?;
                        scenario.integers[unit].push((variable.to_string(), value));
                    } else {
                        let value = value.parse().map_err(|_| format!("{value} is no number"))?;
                        scenario.reals[unit].push((variable.to_string(), value));
                    }
                    Ok(())
                })())?,
                _ => return Err(format!("{path}: unexpected line `{line}`")),
            }
        }
        if system.step.is_nan()
            || system.step <= 0.0
            || system.scenarios.is_empty()
            || system.connections.is_empty()
        {
            return Err(format!(
                "{path} needs a positive step, a connection and a scenario"
            ));
        }
        Ok(system)
    }

    /// The connections by value reference, the units' plans given.
    pub(crate) fn links(&self, plans: [&Plan; 2]) -> Vec<Link> {
        self.connections
            .iter()
            .map(|(from, output, to, input, integer)| Link {
                from: *from,
                output: plans[*from].reference(output),
                to: *to,
                input: plans[*to].reference(input),
                integer: *integer,
            })
            .collect()
    }
}

/// A new unit of a scenario, initialised with its values: the unit's index
/// (0 the car, 1 the driver) and the scenario.
pub(crate) type Start<'a> = dyn Fn(usize, &Scenario) -> Result<Box<dyn Unit + 'a>, String> + 'a;

/// Every scenario of `system` run with the units `start` makes, recorded as
/// `{prefix}system.<scenario>.<k>`.
pub(crate) fn run(
    system: &System,
    plans: [&Plan; 2],
    start: &Start,
    prefix: &str,
    records: &mut Records,
) -> Result<(), String> {
    let links = system.links(plans);
    let recorded: Vec<(usize, fmi2ValueReference, bool)> = system
        .recorded
        .iter()
        .map(|(unit, name, integer)| (*unit, plans[*unit].reference(name), *integer))
        .collect();
    for scenario in &system.scenarios {
        let car = start(0, scenario)?;
        let driver = start(1, scenario)?;
        let units: [&dyn Unit; 2] = [car.as_ref(), driver.as_ref()];
        let steps = master::steps_to(scenario.stop, system.step);
        let mut row = Vec::with_capacity(recorded.len());
        master::run(&units, &links, system.step, steps, &mut |k, _| {
            row.clear();
            for &(unit, reference, integer) in &recorded {
                row.push(if integer {
                    f64::from(units[unit].get_integer(reference)?)
                } else {
                    units[unit].get_real(reference)?
                });
            }
            records.numbers(&format!("{prefix}system.{}.{k}", scenario.name), &row);
            Ok(())
        })
        .map_err(|e| format!("the system {}: {e}", scenario.name))?;
    }
    Ok(())
}

/// A live FMI 2.0 Co-Simulation instance of either binary, freed when dropped.
struct Unit2<'a> {
    api: &'a Api,
    c: fmi2Component,
}

impl Drop for Unit2<'_> {
    fn drop(&mut self) {
        // SAFETY: `c` came from fmi2Instantiate and is freed only here.
        unsafe { (self.api.fmi2FreeInstance)(self.c) }
    }
}

// The contract of every call below: `self.c` is a live instance of the
// binary, every pointer passed points at as many values as the count says,
// and the FMU keeps none of them after the call.
impl<'a> Unit2<'a> {
    /// A Co-Simulation instance of the binary of `api` and `plan`, set up
    /// from 0 with the plan's tolerance (as the car's checks and the FMI 3.0
    /// closed loop, so that both versions compute the same), initialised
    /// with the values given.
    fn new(
        api: &'a Api,
        plan: &Plan,
        reals: &[(String, f64)],
        integers: &[(String, fmi2Integer)],
    ) -> Result<Unit2<'a>, String> {
        let c = crate::instantiate(api, fmi2CoSimulation, &plan.guid);
        if c.is_null() {
            return Err("fmi2Instantiate returned null".into());
        }
        let unit = Unit2 { api, c };
        // SAFETY: the contract above.
        unsafe {
            ok(
                (api.fmi2SetupExperiment)(c, fmi2True, plan.tolerance, 0.0, fmi2False, 0.0),
                "fmi2SetupExperiment",
            )?;
            ok(
                (api.fmi2EnterInitializationMode)(c),
                "fmi2EnterInitializationMode",
            )?;
        }
        for (name, value) in reals {
            unit.set_real(plan.reference(name), *value)
                .map_err(|e| format!("{name} = {value}: {e}"))?;
        }
        for (name, value) in integers {
            unit.set_integer(plan.reference(name), *value)
                .map_err(|e| format!("{name} = {value}: {e}"))?;
        }
        // SAFETY: the contract above.
        unsafe {
            ok(
                (api.fmi2ExitInitializationMode)(c),
                "fmi2ExitInitializationMode",
            )?
        };
        Ok(unit)
    }
}

impl Unit for Unit2<'_> {
    fn get_real(&self, reference: u32) -> Result<f64, String> {
        let mut value = 0.0;
        // SAFETY: the contract above.
        let status = unsafe { (self.api.fmi2GetReal)(self.c, &reference, 1, &mut value) };
        ok(status, &format!("fmi2GetReal({reference})"))?;
        Ok(value)
    }

    fn get_integer(&self, reference: u32) -> Result<i32, String> {
        let mut value = 0;
        // SAFETY: the contract above.
        let status = unsafe { (self.api.fmi2GetInteger)(self.c, &reference, 1, &mut value) };
        ok(status, &format!("fmi2GetInteger({reference})"))?;
        Ok(value)
    }

    fn set_real(&self, reference: u32, value: f64) -> Result<(), String> {
        // SAFETY: the contract above.
        let status = unsafe { (self.api.fmi2SetReal)(self.c, &reference, 1, &value) };
        ok(status, &format!("fmi2SetReal({reference})"))
    }

    fn set_integer(&self, reference: u32, value: i32) -> Result<(), String> {
        // SAFETY: the contract above.
        let status = unsafe { (self.api.fmi2SetInteger)(self.c, &reference, 1, &value) };
        ok(status, &format!("fmi2SetInteger({reference})"))
    }

    fn step(&self, t: f64, h: f64) -> Result<(), String> {
        // SAFETY: the contract above.
        let status = unsafe { (self.api.fmi2DoStep)(self.c, t, h, fmi2True) };
        if status == fmi2OK {
            Ok(())
        } else {
            Err(format!("fmi2DoStep at t = {t} returned {status:?}"))
        }
    }
}

/// The closed loop through both binaries' FMI 2.0 functions.
pub(crate) fn run_fmi2(
    libraries: [&str; 2],
    plans: [&Plan; 2],
    system: &System,
    records: &mut Records,
) -> Result<(), String> {
    let apis = [Api::load(libraries[0])?, Api::load(libraries[1])?];
    let start: Box<Start> = Box::new(|at, scenario| {
        Ok(Box::new(Unit2::new(
            &apis[at],
            plans[at],
            &scenario.reals[at],
            &scenario.integers[at],
        )?) as Box<dyn Unit>)
    });
    run(system, plans, &start, "", records)
}
