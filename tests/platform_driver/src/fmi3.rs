//! The checks through the binary's FMI 3.0 functions: the maneuvers and the
//! Model Exchange run of FMI 2.0 again, which must give FMI 2.0's records bit
//! for bit, an FMU-state round trip, and the statuses of a few bad calls.

use std::ffi::c_char;
use std::ptr::{null, null_mut};

use crate::fmi2_types::fmi2Integer;
use crate::fmi3_types::fmi3Status::{fmi3Error, fmi3OK};
use crate::fmi3_types::*;
use crate::master::Unit;
use crate::system::{self, System};
use crate::{
    Face, INDICATORS, MANEUVER_STEP, Plan, Records, STATES, Start, maneuvers, model_exchange,
};

functions! {
    Api3, "The FMI 3.0 functions the driver calls, resolved from the binary.";
    fmi3InstantiateCoSimulation: fn(fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean,
        fmi3Boolean, fmi3Boolean, *const fmi3ValueReference, usize, fmi3InstanceEnvironment,
        Option<fmi3LogMessageCallback>, Option<fmi3IntermediateUpdateCallback>) -> fmi3Instance;
    fmi3InstantiateModelExchange: fn(fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean,
        fmi3InstanceEnvironment, Option<fmi3LogMessageCallback>) -> fmi3Instance;
    fmi3FreeInstance: fn(fmi3Instance);
    fmi3EnterInitializationMode: fn(fmi3Instance, fmi3Boolean, f64, f64, fmi3Boolean, f64) -> fmi3Status;
    fmi3ExitInitializationMode: fn(fmi3Instance) -> fmi3Status;
    fmi3GetFloat64: fn(fmi3Instance, *const fmi3ValueReference, usize, *mut f64, usize) -> fmi3Status;
    fmi3SetFloat64: fn(fmi3Instance, *const fmi3ValueReference, usize, *const f64, usize) -> fmi3Status;
    fmi3SetInt32: fn(fmi3Instance, *const fmi3ValueReference, usize, *const i32, usize) -> fmi3Status;
    fmi3GetInt32: fn(fmi3Instance, *const fmi3ValueReference, usize, *mut i32, usize) -> fmi3Status;
    fmi3SetInt64: fn(fmi3Instance, *const fmi3ValueReference, usize, *const i64, usize) -> fmi3Status;
    fmi3DoStep: fn(fmi3Instance, f64, f64, fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean,
        *mut fmi3Boolean, *mut f64) -> fmi3Status;
    fmi3GetFMUState: fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
    fmi3SetFMUState: fn(fmi3Instance, fmi3FMUState) -> fmi3Status;
    fmi3FreeFMUState: fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
    fmi3SerializedFMUStateSize: fn(fmi3Instance, fmi3FMUState, *mut usize) -> fmi3Status;
    fmi3SerializeFMUState: fn(fmi3Instance, fmi3FMUState, *mut fmi3Byte, usize) -> fmi3Status;
    fmi3DeserializeFMUState: fn(fmi3Instance, *const fmi3Byte, usize, *mut fmi3FMUState) -> fmi3Status;
    fmi3EnterEventMode: fn(fmi3Instance) -> fmi3Status;
    fmi3UpdateDiscreteStates: fn(fmi3Instance, *mut fmi3Boolean, *mut fmi3Boolean, *mut fmi3Boolean,
        *mut fmi3Boolean, *mut fmi3Boolean, *mut f64) -> fmi3Status;
    fmi3EnterContinuousTimeMode: fn(fmi3Instance) -> fmi3Status;
    fmi3SetTime: fn(fmi3Instance, f64) -> fmi3Status;
    fmi3SetContinuousStates: fn(fmi3Instance, *const f64, usize) -> fmi3Status;
    fmi3GetContinuousStateDerivatives: fn(fmi3Instance, *mut f64, usize) -> fmi3Status;
    fmi3GetEventIndicators: fn(fmi3Instance, *mut f64, usize) -> fmi3Status;
    fmi3GetContinuousStates: fn(fmi3Instance, *mut f64, usize) -> fmi3Status;
    fmi3GetDirectionalDerivative: fn(fmi3Instance, *const fmi3ValueReference, usize,
        *const fmi3ValueReference, usize, *const f64, usize, *mut f64, usize) -> fmi3Status;
    fmi3GetAdjointDerivative: fn(fmi3Instance, *const fmi3ValueReference, usize,
        *const fmi3ValueReference, usize, *const f64, usize, *mut f64, usize) -> fmi3Status;
}

/// Fails unless `status` is fmi3OK.
fn ok(status: fmi3Status, what: &str) -> Result<(), String> {
    if status == fmi3OK {
        Ok(())
    } else {
        Err(format!("{what} returned {status:?}"))
    }
}

/// A live FMI 3.0 instance, freed when dropped.
struct Instance3<'a> {
    api: &'a Api3,
    plan: &'a Plan,
    c: fmi3Instance,
}

impl Drop for Instance3<'_> {
    fn drop(&mut self) {
        // SAFETY: `c` came from an fmi3Instantiate function and is freed only here.
        unsafe { (self.api.fmi3FreeInstance)(self.c) }
    }
}

/// A new instance of Model Exchange or Co-Simulation without a logger, or
/// null if the FMU refuses; `event_mode_used` for Co-Simulation.
fn instantiate(
    api: &Api3,
    plan: &Plan,
    model_exchange: bool,
    token: fmi3String,
    event_mode_used: bool,
) -> fmi3Instance {
    // SAFETY: the strings are NUL-terminated and live for the call, which
    // copies what it keeps; no logger and no intermediate update.
    unsafe {
        if model_exchange {
            (api.fmi3InstantiateModelExchange)(
                c"platform".as_ptr(),
                token,
                null::<c_char>(),
                fmi3False,
                fmi3False,
                null_mut(),
                None,
            )
        } else {
            let _ = plan;
            (api.fmi3InstantiateCoSimulation)(
                c"platform".as_ptr(),
                token,
                null::<c_char>(),
                fmi3False,
                fmi3False,
                u8::from(event_mode_used),
                fmi3False,
                null(),
                0,
                null_mut(),
                None,
                None,
            )
        }
    }
}

// The contract of every call below: `self.c` is a live instance of the
// binary, every pointer passed points at as many values as the count says,
// and the FMU keeps none of them after the call.
impl<'a> Instance3<'a> {
    /// Initialised from time 0 with the plan's tolerance and the values given.
    fn new(
        api: &'a Api3,
        plan: &'a Plan,
        model_exchange: bool,
        reals: &[(&str, f64)],
        integers: &[(&str, fmi2Integer)],
    ) -> Result<Instance3<'a>, String> {
        let c = instantiate(api, plan, model_exchange, plan.guid.as_ptr(), false);
        if c.is_null() {
            return Err("an fmi3Instantiate function returned null".into());
        }
        let instance = Instance3 { api, plan, c };
        // SAFETY: the contract above.
        unsafe {
            ok(
                (api.fmi3EnterInitializationMode)(c, fmi3True, plan.tolerance, 0.0, fmi3False, 0.0),
                "fmi3EnterInitializationMode",
            )?;
        }
        for &(name, value) in reals {
            instance.put_real(name, value)?;
        }
        for &(name, value) in integers {
            instance.put_integer(name, value)?;
        }
        // SAFETY: the contract above.
        unsafe {
            ok(
                (api.fmi3ExitInitializationMode)(c),
                "fmi3ExitInitializationMode",
            )?
        };
        Ok(instance)
    }

    fn get_state(&self) -> Result<fmi3FMUState, String> {
        let mut state = null_mut();
        // SAFETY: the contract above.
        unsafe {
            ok(
                (self.api.fmi3GetFMUState)(self.c, &mut state),
                "fmi3GetFMUState",
            )?
        };
        Ok(state)
    }

    fn serialize(&self, state: fmi3FMUState) -> Result<Vec<u8>, String> {
        let mut size = 0;
        // SAFETY: the contract above; `bytes` holds `size` bytes.
        unsafe {
            ok(
                (self.api.fmi3SerializedFMUStateSize)(self.c, state, &mut size),
                "fmi3SerializedFMUStateSize",
            )?;
            let mut bytes = vec![0u8; size];
            ok(
                (self.api.fmi3SerializeFMUState)(self.c, state, bytes.as_mut_ptr(), size),
                "fmi3SerializeFMUState",
            )?;
            Ok(bytes)
        }
    }

    fn deserialize(&self, bytes: &[u8]) -> (fmi3Status, fmi3FMUState) {
        let mut state = null_mut();
        // SAFETY: the contract above.
        let status = unsafe {
            (self.api.fmi3DeserializeFMUState)(self.c, bytes.as_ptr(), bytes.len(), &mut state)
        };
        (status, state)
    }
}

impl Face for Instance3<'_> {
    fn put_real(&self, name: &str, value: f64) -> Result<(), String> {
        let reference = self.plan.reference(name);
        // SAFETY: the contract above.
        unsafe {
            ok(
                (self.api.fmi3SetFloat64)(self.c, &reference, 1, &value, 1),
                &format!("fmi3SetFloat64({name})"),
            )
        }
    }

    /// `gear` through fmi3SetInt32, the tyre model (an Enumeration) through
    /// fmi3SetInt64.
    fn put_integer(&self, name: &str, value: fmi2Integer) -> Result<(), String> {
        let reference = self.plan.reference(name);
        // SAFETY: the contract above.
        unsafe {
            if name == "tyreModel" {
                ok(
                    (self.api.fmi3SetInt64)(self.c, &reference, 1, &i64::from(value), 1),
                    "fmi3SetInt64(tyreModel)",
                )
            } else {
                ok(
                    (self.api.fmi3SetInt32)(self.c, &reference, 1, &value, 1),
                    &format!("fmi3SetInt32({name})"),
                )
            }
        }
    }

    fn step(&self, t: f64, h: f64) -> Result<(), String> {
        let (mut event, mut terminate, mut early, mut last) =
            (fmi3True, fmi3True, fmi3True, f64::NAN);
        // SAFETY: the contract above.
        let status = unsafe {
            (self.api.fmi3DoStep)(
                self.c,
                t,
                h,
                fmi3True,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        ok(status, &format!("fmi3DoStep at t = {t}"))?;
        if (event, terminate, early) != (fmi3False, fmi3False, fmi3False) || last != t + h {
            return Err(format!(
                "fmi3DoStep at t = {t} reported an event, the end, an early return or the time {last}"
            ));
        }
        Ok(())
    }

    fn read_outputs(&self) -> Result<Vec<f64>, String> {
        let references = &self.plan.outputs;
        let mut values = vec![0.0; references.len()];
        // SAFETY: the contract above.
        unsafe {
            ok(
                (self.api.fmi3GetFloat64)(
                    self.c,
                    references.as_ptr(),
                    references.len(),
                    values.as_mut_ptr(),
                    values.len(),
                ),
                "fmi3GetFloat64(outputs)",
            )?
        };
        Ok(values)
    }

    fn read_real(&self, name: &str) -> Result<f64, String> {
        let reference = self.plan.reference(name);
        let mut value = 0.0;
        // SAFETY: the contract above.
        unsafe {
            ok(
                (self.api.fmi3GetFloat64)(self.c, &reference, 1, &mut value, 1),
                "fmi3GetFloat64",
            )?
        };
        Ok(value)
    }

    fn put_time(&self, t: f64) -> Result<(), String> {
        // SAFETY: the contract above.
        unsafe { ok((self.api.fmi3SetTime)(self.c, t), "fmi3SetTime") }
    }

    fn put_states(&self, x: &[f64; STATES]) -> Result<(), String> {
        // SAFETY: the contract above.
        unsafe {
            ok(
                (self.api.fmi3SetContinuousStates)(self.c, x.as_ptr(), STATES),
                "fmi3SetContinuousStates",
            )
        }
    }

    fn read_derivatives(&self) -> Result<[f64; STATES], String> {
        let mut dx = [0.0; STATES];
        // SAFETY: the contract above.
        unsafe {
            ok(
                (self.api.fmi3GetContinuousStateDerivatives)(self.c, dx.as_mut_ptr(), STATES),
                "fmi3GetContinuousStateDerivatives",
            )?
        };
        Ok(dx)
    }

    fn read_indicators(&self) -> Result<[f64; INDICATORS], String> {
        let mut z = [0.0; INDICATORS];
        // SAFETY: the contract above.
        unsafe {
            ok(
                (self.api.fmi3GetEventIndicators)(self.c, z.as_mut_ptr(), INDICATORS),
                "fmi3GetEventIndicators",
            )?
        };
        Ok(z)
    }

    fn enter_event(&self) -> Result<(), String> {
        // SAFETY: the contract above.
        unsafe { ok((self.api.fmi3EnterEventMode)(self.c), "fmi3EnterEventMode") }
    }

    fn iterate(
        &self,
        x: &mut [f64; STATES],
        z: &mut [f64; INDICATORS],
        read_states: bool,
    ) -> Result<(), String> {
        let mut flags = [fmi3False; 5];
        let mut next = 0.0;
        let [need, terminate, nominals, values, next_defined] = &mut flags;
        // SAFETY: the contract above.
        unsafe {
            ok(
                (self.api.fmi3UpdateDiscreteStates)(
                    self.c,
                    need,
                    terminate,
                    nominals,
                    values,
                    next_defined,
                    &mut next,
                ),
                "fmi3UpdateDiscreteStates",
            )?;
            if *need != fmi3False {
                return Err("fmi3UpdateDiscreteStates asked for another iteration".into());
            }
            ok(
                (self.api.fmi3EnterContinuousTimeMode)(self.c),
                "fmi3EnterContinuousTimeMode",
            )?;
            if read_states || *values != fmi3False {
                ok(
                    (self.api.fmi3GetContinuousStates)(self.c, x.as_mut_ptr(), STATES),
                    "fmi3GetContinuousStates",
                )?;
            }
        }
        *z = self.read_indicators()?;
        Ok(())
    }
}

/// The closed loop's calls, by value reference, on either binary's
/// Co-Simulation instance.
impl Unit for Instance3<'_> {
    fn get_real(&self, reference: u32) -> Result<f64, String> {
        let mut value = 0.0;
        // SAFETY: the contract above.
        let status = unsafe { (self.api.fmi3GetFloat64)(self.c, &reference, 1, &mut value, 1) };
        ok(status, &format!("fmi3GetFloat64({reference})"))?;
        Ok(value)
    }

    fn get_integer(&self, reference: u32) -> Result<i32, String> {
        let mut value = 0;
        // SAFETY: the contract above.
        let status = unsafe { (self.api.fmi3GetInt32)(self.c, &reference, 1, &mut value, 1) };
        ok(status, &format!("fmi3GetInt32({reference})"))?;
        Ok(value)
    }

    fn set_real(&self, reference: u32, value: f64) -> Result<(), String> {
        // SAFETY: the contract above.
        let status = unsafe { (self.api.fmi3SetFloat64)(self.c, &reference, 1, &value, 1) };
        ok(status, &format!("fmi3SetFloat64({reference})"))
    }

    fn set_integer(&self, reference: u32, value: i32) -> Result<(), String> {
        // SAFETY: the contract above.
        let status = unsafe { (self.api.fmi3SetInt32)(self.c, &reference, 1, &value, 1) };
        ok(status, &format!("fmi3SetInt32({reference})"))
    }

    fn step(&self, t: f64, h: f64) -> Result<(), String> {
        Face::step(self, t, h)
    }
}

/// The car's binary at `library` with its plan, and the driver's with its
/// plan and the system they make.
pub(crate) struct Binaries<'a> {
    pub library: &'a str,
    pub plan: &'a Plan,
    pub driver_library: &'a str,
    pub driver_plan: &'a Plan,
    pub system: &'a System,
}

/// The FMI 3.0 checks on the binaries, recorded as `fmi3.*`.
pub(crate) fn run(binaries: &Binaries, records: &mut Records) -> Result<(), String> {
    let plan = binaries.plan;
    let api = Api3::load(binaries.library)?;
    let start: Box<Start> = Box::new(|model_exchange, reals, integers| {
        Ok(Box::new(Instance3::new(&api, plan, model_exchange, reals, integers)?) as Box<dyn Face>)
    });
    maneuvers(&start, "fmi3.", records)?;
    model_exchange(&start, "fmi3.", records)?;
    let driver_api = Api3::load(binaries.driver_library)?;
    let apis = [&api, &driver_api];
    let plans = [plan, binaries.driver_plan];
    let start_unit: Box<system::Start> = Box::new(|at, scenario| {
        let reals: Vec<(&str, f64)> = scenario.reals[at]
            .iter()
            .map(|(n, v)| (n.as_str(), *v))
            .collect();
        let integers: Vec<(&str, fmi2Integer)> = scenario.integers[at]
            .iter()
            .map(|(n, v)| (n.as_str(), *v))
            .collect();
        Ok(Box::new(Instance3::new(
            apis[at], plans[at], false, &reals, &integers,
        )?) as Box<dyn Unit>)
    });
    system::run(binaries.system, plans, &start_unit, "fmi3.", records)?;
    same_as_fmi2(records)?;
    round_trip(&api, plan, records)?;
    derivatives(&api, plan, records)?;
    bad_calls(&api, plan, records)
}

/// Every `fmi3.cs.*` and `fmi3.me.*` record holds the bits of FMI 2.0's.
fn same_as_fmi2(records: &Records) -> Result<(), String> {
    let mut compared = 0;
    for (key, bits) in &records.bits {
        let Some(fmi2_key) = key.strip_prefix("fmi3.") else {
            continue;
        };
        match records.bits.get(fmi2_key) {
            Some(expected) if expected == bits => compared += 1,
            Some(_) => {
                return Err(format!(
                    "the FMI 3.0 record {key} differs from FMI 2.0's {fmi2_key}"
                ));
            }
            None => {
                return Err(format!(
                    "the FMI 3.0 record {key} has no FMI 2.0 counterpart"
                ));
            }
        }
    }
    if compared == 0 {
        return Err("no FMI 3.0 record to compare".into());
    }
    Ok(())
}

/// An FMU state taken after 1 s of steering, the run continued, restored and
/// repeated, and serialized and deserialized and repeated: the same bits.
fn round_trip(api: &Api3, plan: &Plan, records: &mut Records) -> Result<(), String> {
    let instance = Instance3::new(api, plan, false, &[("v", 20.0)], &[])?;
    let run = |from: usize| -> Result<Vec<u64>, String> {
        let mut bits = Vec::new();
        for k in from..from + 100 {
            let t = k as f64 * MANEUVER_STEP;
            instance.put_real("delta", crate::rounded(0.05 * (2.0 * t).sin()))?;
            Face::step(&instance, t, MANEUVER_STEP)?;
            bits.extend(instance.read_outputs()?.iter().map(|v| v.to_bits()));
        }
        Ok(bits)
    };
    run(0)?;
    let state = instance.get_state()?;
    let bytes = instance.serialize(state)?;
    let first = run(100)?;
    // SAFETY: `instance.c` is live and `state` one of its FMU states.
    unsafe { ok((api.fmi3SetFMUState)(instance.c, state), "fmi3SetFMUState")? };
    let restored = run(100)?;
    let (status, copy) = instance.deserialize(&bytes);
    ok(status, "fmi3DeserializeFMUState")?;
    // SAFETY: as above, for the deserialized state.
    unsafe { ok((api.fmi3SetFMUState)(instance.c, copy), "fmi3SetFMUState")? };
    let deserialized = run(100)?;
    for mut s in [state, copy] {
        // SAFETY: `s` is one of the instance's states, freed once.
        unsafe {
            ok(
                (api.fmi3FreeFMUState)(instance.c, &mut s),
                "fmi3FreeFMUState",
            )?
        };
    }
    if restored != first || deserialized != first {
        return Err("an FMI 3.0 run from a restored or deserialized FMU state differs".into());
    }
    records.numbers("fmi3.state.serialized_bytes", &[bytes.len() as f64]);
    records.numbers("fmi3.state.restored_runs_identical", &[1.0]);
    Ok(())
}

/// The directional and adjoint derivatives of the outputs by the Real
/// inputs after 1 s of the first maneuver, recorded (and the same on every
/// platform).
fn derivatives(api: &Api3, plan: &Plan, records: &mut Records) -> Result<(), String> {
    let instance = Instance3::new(api, plan, false, &[("v", 20.0)], &[])?;
    for k in 0..100 {
        instance.put_real("delta", 0.03)?;
        Face::step(&instance, k as f64 * MANEUVER_STEP, MANEUVER_STEP)?;
    }
    let knowns: Vec<fmi3ValueReference> =
        ["delta", "phi", "F_B"].map(|n| plan.reference(n)).to_vec();
    let unknowns = &plan.outputs;
    let mut ju = vec![0.0; unknowns.len()];
    let mut jtv = vec![0.0; knowns.len()];
    let (u, v) = (vec![1.0; knowns.len()], vec![1.0; unknowns.len()]);
    // SAFETY: `instance.c` is live and every array holds the count passed.
    unsafe {
        ok(
            (api.fmi3GetDirectionalDerivative)(
                instance.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                u.as_ptr(),
                u.len(),
                ju.as_mut_ptr(),
                ju.len(),
            ),
            "fmi3GetDirectionalDerivative",
        )?;
        ok(
            (api.fmi3GetAdjointDerivative)(
                instance.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                v.as_ptr(),
                v.len(),
                jtv.as_mut_ptr(),
                jtv.len(),
            ),
            "fmi3GetAdjointDerivative",
        )?;
    }
    records.numbers("fmi3.derivatives.directional", &ju);
    records.numbers("fmi3.derivatives.adjoint", &jtv);
    Ok(())
}

/// Calls the FMU must refuse, with the statuses docs/fmu.md gives them.
fn bad_calls(api: &Api3, plan: &Plan, records: &mut Records) -> Result<(), String> {
    let mut status = |call: &str, status: fmi3Status, expected: fmi3Status| -> Result<(), String> {
        records.numbers(&format!("fmi3.status.{call}"), &[f64::from(status as i32)]);
        if status == expected {
            Ok(())
        } else {
            Err(format!(
                "FMI 3.0 {call} returned {status:?}; docs/fmu.md promises {expected:?}"
            ))
        }
    };
    let foreign = c"{00000000-0000-0000-0000-000000000000}";
    let refused = [
        (
            "instantiate_foreign_token",
            instantiate(api, plan, false, foreign.as_ptr(), false),
        ),
        (
            "instantiate_event_mode_used",
            instantiate(api, plan, false, plan.guid.as_ptr(), true),
        ),
    ];
    for (call, c) in refused {
        let answered = if c.is_null() { fmi3Error } else { fmi3OK };
        // SAFETY: frees the instance if the FMU wrongly returned one; null is ignored.
        unsafe { (api.fmi3FreeInstance)(c) };
        status(call, answered, fmi3Error)?;
    }
    let instance = Instance3::new(api, plan, false, &[], &[])?;
    let unknown: fmi3ValueReference = 999_999;
    let mut value = 0.0;
    status(
        "get_float64_unknown_reference",
        // SAFETY: `instance.c` is live; one value reference and one value.
        unsafe { (api.fmi3GetFloat64)(instance.c, &unknown, 1, &mut value, 1) },
        fmi3Error,
    )?;
    let gear = plan.reference("gear");
    status(
        "get_float64_of_gear",
        // SAFETY: `instance.c` is live; one value reference and one value.
        unsafe { (api.fmi3GetFloat64)(instance.c, &gear, 1, &mut value, 1) },
        fmi3Error,
    )?;
    let state = instance.get_state()?;
    let mut bytes = instance.serialize(state)?;
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x55;
    status(
        "deserialize_corrupted",
        instance.deserialize(&bytes).0,
        fmi3Error,
    )?;
    status(
        "deserialize_truncated",
        instance.deserialize(&bytes[..middle]).0,
        fmi3Error,
    )?;
    let mut state = state;
    // SAFETY: `state` is one of the instance's states, freed once.
    unsafe {
        ok(
            (api.fmi3FreeFMUState)(instance.c, &mut state),
            "fmi3FreeFMUState",
        )?
    };
    let (mut a, mut b, mut e, mut last) = (fmi3False, fmi3False, fmi3False, 0.0);
    // SAFETY: a null instance, which the FMU must refuse without reading it.
    let answered = unsafe {
        (api.fmi3DoStep)(
            null_mut(),
            0.0,
            0.01,
            fmi3True,
            &mut a,
            &mut b,
            &mut e,
            &mut last,
        )
    };
    status("do_step_null_instance", answered, fmi3Error)
}
