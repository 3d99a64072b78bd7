//! Properties of the packaged binary's C ABI under bad and random input
//! (docs/fmu.md, "Behaviour an importer can rely on"):
//!
//! - a serialized FMU state is versioned and checked: every truncation,
//!   extension and single-bit flip of one is refused with `fmi2Error` and a
//!   message, exhaustively, and harms neither the instance nor its states;
//! - for random maneuvers, random corruptions of the serialized state are
//!   refused, and the intact bytes carry the whole instance to another one,
//!   which then computes bitwise the same (with two cases the property found
//!   kept as plain tests);
//! - no finite value, however far beyond physics, makes `fmi2GetReal` report
//!   a non-finite value with `fmi2OK`;
//! - random sequences of all 44 functions with random, often wrong, arguments,
//!   on a Co-Simulation or a Model Exchange instance, never crash the process,
//!   only return valid statuses, log every `fmi2Error`, refuse what is plainly
//!   wrong (the other interface's functions among it), and never report a
//!   non-finite Real with `fmi2OK`.
//!
//! The property tests use proptest without failure persistence, so that
//! nothing is written into the source tree; a failure prints its minimal case.

use std::ptr::null_mut;
use std::sync::atomic::Ordering;

use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};

use fmu_test_kit::call_sequence::{CALLS, Corruption, corruption, run_sequence, sequence};

use crate::raw::{Instance, fmi2Error, fmi2FMUstate, fmi2OK, fmi2Status, fmi2Warning, model};

// --- Shared helpers ------------------------------------------------------------------

/// The bit patterns of `values`: "bitwise identical" compares these.
fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

/// `fmi2DeSerializeFMUstate` of `bytes` into the importer's `slot`.
fn deserialize_into(fmu: &Instance, bytes: &[u8], slot: &mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: `bytes.len()` readable bytes and a readable, writable slot.
    unsafe { (fmu.api.fmi2DeSerializeFMUstate)(fmu.c, bytes.as_ptr().cast(), bytes.len(), slot) }
}

/// Sets the variable `name` and requires the FMU to take it (clamping counts).
fn set(fmu: &Instance, name: &str, value: f64) {
    let status = fmu.set_by_name(name, value);
    assert!(
        status == fmi2OK || status == fmi2Warning,
        "{name} = {value}: status {status}, log {:?}",
        fmu.log.messages()
    );
}

// --- 1. Every truncation, extension and bit flip of one serialized state ---------------

/// An instance after a maneuver that touches every part of a state: changed
/// parameters and start values, the arctangent tyres, acceleration, a steered
/// turn in side wind, a clamped input (whose logged flag the state keeps), a
/// gear change and braking. Returns the instance and its time.
fn maneuvered_instance() -> (Instance, f64) {
    let fmu = Instance::initialized(
        "maneuver",
        Some(1e-7),
        &[
            ("tyreModel", 1.0),
            ("m", 1450.0),
            ("I_zz", 2100.0),
            ("v", 15.0),
            ("gear", 2.0),
        ],
    );
    type Inputs = &'static [(&'static str, f64)];
    let segments: [(Inputs, f64, usize); 4] = [
        (&[("phi", 0.7)], 0.05, 10),
        (&[("delta", 0.06), ("v_wind", 4.0)], 0.03, 10),
        (&[("delta", 0.9), ("delta", -0.08)], 0.1, 5),
        (&[("phi", 0.0), ("F_B", 4000.0), ("gear", 3.0)], 0.07, 8),
    ];
    let mut t = 0.0;
    for (inputs, h, steps) in segments {
        for &(name, value) in inputs {
            set(&fmu, name, value);
        }
        for _ in 0..steps {
            assert_eq!(fmu.do_step(t, h), fmi2OK, "{:?}", fmu.log.errors());
            t += h;
        }
    }
    (fmu, t)
}

/// Every wrong length and every single-bit flip of `bytes`, each with a label.
fn exhaustive_variants(bytes: &[u8]) -> Vec<(String, Vec<u8>)> {
    let mut variants = Vec::new();
    for length in 0..bytes.len() {
        variants.push((
            format!("truncated to {length} bytes"),
            bytes[..length].to_vec(),
        ));
    }
    // Longer buffers: zeros, a byte pattern, and the state twice over.
    for extra in 1..=32usize {
        let mut longer = bytes.to_vec();
        longer.resize(bytes.len() + extra, 0);
        variants.push((format!("{extra} zero bytes appended"), longer));
    }
    for extra in 1..=32usize {
        let mut longer = bytes.to_vec();
        longer.extend((0..extra).map(|i| (i as u8).wrapping_mul(151).wrapping_add(7)));
        variants.push((format!("{extra} patterned bytes appended"), longer));
    }
    variants.push(("the state twice over".into(), [bytes, bytes].concat()));
    for bit in 0..bytes.len() * 8 {
        let mut flipped = bytes.to_vec();
        flipped[bit / 8] ^= 1 << (bit % 8);
        variants.push((
            format!("bit {} of byte {} flipped", bit % 8, bit / 8),
            flipped,
        ));
    }
    variants
}

#[test]
fn every_truncation_extension_and_bit_flip_of_a_serialized_state_is_refused_and_harms_nothing() {
    let (fmu, t) = maneuvered_instance();
    let (status, mut state) = fmu.get_state();
    assert_eq!(status, fmi2OK);
    let (status, reals_at_state) = fmu.all_reals();
    assert_eq!(status, fmi2OK);
    let (status, bytes) = fmu.serialize(state);
    assert_eq!(status, fmi2OK);
    // Move on, so that a restore shows.
    set(&fmu, "delta", 0.0);
    assert_eq!(fmu.do_step(t, 0.2), fmi2OK);

    let variants = exhaustive_variants(&bytes);
    let size = bytes.len();
    let expected = size + 65 + size * 8;
    assert_eq!(variants.len(), expected);
    for (label, variant) in &variants {
        // Into a new state, and over the existing state, which must survive.
        for existing in [null_mut(), state] {
            let mut slot = existing;
            fmu.log.clear();
            let status = deserialize_into(&fmu, variant, &mut slot);
            assert_eq!(status, fmi2Error, "{label} was not refused");
            assert!(
                !fmu.log.errors().is_empty(),
                "{label}: refused without an error message: {:?}",
                fmu.log.messages()
            );
            assert_eq!(
                slot, existing,
                "{label}: the refusal changed the importer's handle"
            );
        }
    }
    println!(
        "a serialized state of {size} bytes: {} variants ({size} truncations, 65 extensions, {} bit flips), \
         each refused into a new and into an existing state",
        variants.len(),
        size * 8
    );

    // Unharmed: the intact bytes still deserialize and restore bitwise, and
    // so does the state that refused deserializations tried to overwrite.
    let (status, restored) = fmu.deserialize(&bytes);
    assert_eq!(status, fmi2OK, "{:?}", fmu.log.errors());
    for handle in [restored, state] {
        assert_eq!(fmu.set_state(handle), fmi2OK);
        let (status, reals) = fmu.all_reals();
        assert_eq!(status, fmi2OK);
        assert_eq!(bits(&reals), bits(&reals_at_state));
    }
    assert_eq!(fmu.do_step(t, 0.1), fmi2OK, "{:?}", fmu.log.errors());
    assert_eq!(fmu.free_state(&mut state), fmi2OK);
}

// --- 2. Random maneuvers, random corruptions, and a move to another instance ----------

/// One communication step with the inputs held over it.
#[derive(Clone, Debug)]
struct Segment {
    delta: f64,
    f_b: f64,
    phi: f64,
    v_wind: f64,
    gear: i32,
    h: f64,
}

fn segment() -> impl Strategy<Value = Segment> {
    (
        -0.5..0.5f64,
        0.0..15000.0f64,
        0.0..1.0f64,
        -8.0..8.0f64,
        1..=5i32,
        0.005..0.25f64,
    )
        .prop_map(|(delta, f_b, phi, v_wind, gear, h)| Segment {
            delta,
            f_b,
            phi,
            v_wind,
            gear,
            h,
        })
}

impl Segment {
    fn apply(&self, fmu: &Instance, t: &mut f64) -> Result<(), TestCaseError> {
        for (name, value) in [
            ("delta", self.delta),
            ("F_B", self.f_b),
            ("phi", self.phi),
            ("v_wind", self.v_wind),
            ("gear", f64::from(self.gear)),
        ] {
            prop_assert_eq!(fmu.set_by_name(name, value), fmi2OK, "{} = {}", name, value);
        }
        let status = fmu.do_step(*t, self.h);
        prop_assert_eq!(status, fmi2OK, "step at t = {}: {:?}", t, fmu.log.errors());
        *t += self.h;
        Ok(())
    }
}

/// A random experiment: tyres, parameters and start values within sensible
/// bounds, a tolerance, and the segments driven before the state is taken.
#[derive(Clone, Debug)]
struct Maneuver {
    tyre_model: i32,
    tolerance: Option<f64>,
    start: Vec<(&'static str, f64)>,
    segments: Vec<Segment>,
}

/// Parameters and start values with sensible bounds around the defaults.
const SENSIBLE: [(&str, f64, f64); 14] = [
    ("m", 800.0, 2500.0),
    ("I_zz", 1000.0, 3500.0),
    ("l_f", 0.9, 1.6),
    ("l_r", 0.9, 1.6),
    ("R", 0.25, 0.35),
    ("c_w", 0.2, 0.45),
    ("D_f", 3000.0, 6000.0),
    ("D_r", 3000.0, 6000.0),
    ("cAT1_f", 1500.0, 3000.0),
    ("cAT1_r", 1500.0, 3000.0),
    ("v_blend", 0.3, 3.0),
    ("v", 0.0, 40.0),
    ("beta", -0.05, 0.05),
    ("w_z", -0.2, 0.2),
];

fn maneuver() -> impl Strategy<Value = Maneuver> {
    let start = SENSIBLE
        .map(|(name, low, high)| prop::option::of((low..high).prop_map(move |v| (name, v))));
    (
        1..=2i32,
        prop::option::of((-9.0..-4.0f64).prop_map(|e| 10f64.powf(e))),
        start,
        prop::collection::vec(segment(), 1..=6),
    )
        .prop_map(|(tyre_model, tolerance, start, segments)| Maneuver {
            tyre_model,
            tolerance,
            start: start.into_iter().flatten().collect(),
            segments,
        })
}

impl Maneuver {
    fn drive(&self) -> Result<(Instance, f64), TestCaseError> {
        let mut start = self.start.clone();
        start.push(("tyreModel", f64::from(self.tyre_model)));
        let fmu = Instance::initialized("random maneuver", self.tolerance, &start);
        let mut t = 0.0;
        for segment in &self.segments {
            segment.apply(&fmu, &mut t)?;
        }
        Ok((fmu, t))
    }
}

fn reals_of(fmu: &Instance) -> Result<Vec<u64>, TestCaseError> {
    let (status, reals) = fmu.all_reals();
    prop_assert_eq!(status, fmi2OK, "{:?}", fmu.log.errors());
    Ok(bits(&reals))
}

fn corrupted_state_is_refused_and_intact_state_moves_to_another_instance(
    maneuver: &Maneuver,
    corruption: &Corruption,
    further: &[Segment],
) -> Result<(), TestCaseError> {
    let (fmu, mut t) = maneuver.drive()?;
    let (status, mut state) = fmu.get_state();
    prop_assert_eq!(status, fmi2OK);
    let (status, bytes) = fmu.serialize(state);
    prop_assert_eq!(status, fmi2OK);
    prop_assert_eq!(fmu.free_state(&mut state), fmi2OK);

    let corrupted = corruption.apply(&bytes);
    prop_assume!(corrupted != bytes, "the overwrite wrote the same bytes");
    fmu.log.clear();
    let (status, refused) = fmu.deserialize(&corrupted);
    prop_assert_eq!(status, fmi2Error, "{:?} was not refused", corruption);
    prop_assert!(!fmu.log.errors().is_empty(), "refused without a message");
    prop_assert!(refused.is_null(), "a refused state was handed out");

    let other = Instance::new("another instance");
    let (status, moved) = other.deserialize(&bytes);
    prop_assert_eq!(status, fmi2OK, "{:?}", other.log.errors());
    prop_assert_eq!(other.set_state(moved), fmi2OK, "{:?}", other.log.errors());
    prop_assert_eq!(reals_of(&other)?, reals_of(&fmu)?, "right after the move");
    let mut t_other = t;
    for (i, segment) in further.iter().enumerate() {
        segment.apply(&fmu, &mut t)?;
        segment.apply(&other, &mut t_other)?;
        prop_assert_eq!(
            reals_of(&other)?,
            reals_of(&fmu)?,
            "after further step {}",
            i
        );
    }
    Ok(())
}

const MANEUVER_CASES: u32 = 200;

#[test]
fn random_corruptions_of_random_states_are_refused_and_intact_states_move_bitwise() {
    let mut runner = TestRunner::new(Config {
        cases: MANEUVER_CASES,
        failure_persistence: None,
        ..Config::default()
    });
    let strategy = (
        maneuver(),
        corruption(),
        prop::collection::vec(segment(), 1..=3),
    );
    runner
        .run(&strategy, |(maneuver, corruption, further)| {
            corrupted_state_is_refused_and_intact_state_moves_to_another_instance(
                &maneuver,
                &corruption,
                &further,
            )
        })
        .unwrap();
    println!(
        "{MANEUVER_CASES} random maneuvers, each with one random corruption refused and a move to another instance"
    );
}

/// A case the property above found: a car parked with its wheels turned one
/// way pulls away with them turned the other, the drive just above what the
/// brake holds. Every state the FMU hands out must read back, and `v` must
/// stay in its declared range (the car never rolls backwards).
#[test]
fn a_state_taken_while_pulling_away_from_rest_reads_back_and_v_stays_in_its_range() {
    let fmu = Instance::initialized("pull away", None, &[("v", 0.0)]);
    set(&fmu, "delta", -0.39);
    assert_eq!(fmu.do_step(0.0, 0.1), fmi2OK);
    for (name, value) in [("delta", 0.4), ("F_B", 1153.0), ("phi", 0.757)] {
        set(&fmu, name, value);
    }
    let v_min = model().variable("v").min.expect("v has a declared min");
    let mut t = 0.1;
    for _ in 0..10 {
        assert_eq!(fmu.do_step(t, 0.01), fmi2OK, "{:?}", fmu.log.errors());
        t += 0.01;
        let v = fmu.real("v");
        let (status, mut state) = fmu.get_state();
        assert_eq!(status, fmi2OK);
        let (status, bytes) = fmu.serialize(state);
        assert_eq!(status, fmi2OK);
        fmu.log.clear();
        let (read_back, mut copy) = fmu.deserialize(&bytes);
        assert!(
            v >= v_min && read_back == fmi2OK,
            "at t = {t} s: v = {v:e} (declared min {v_min}); its own serialized state gives {read_back}: {:?}",
            fmu.log.errors()
        );
        assert_eq!(fmu.free_state(&mut copy), fmi2OK);
        assert_eq!(fmu.free_state(&mut state), fmi2OK);
    }
}

/// Another case the property found: the car pulls away in first gear, and
/// one step later brakes hard with the wheels turned, from a crawl of about
/// 1 cm/s, to a stop. docs/fmu.md: any positive step size works, at the
/// tolerance given to fmi2SetupExperiment.
#[test]
fn braking_to_a_stop_from_a_crawl_with_the_wheels_turned_completes_the_step_at_tight_tolerances() {
    for tolerance in [1e-6, 1e-7, 1.2e-8] {
        let start = [("tyreModel", 1.0), ("R", 0.3424), ("v", 0.0), ("gear", 1.0)];
        let fmu = Instance::initialized("crawl", Some(tolerance), &start);
        assert_eq!(fmu.do_step(0.0, 0.005), fmi2OK);
        set(&fmu, "phi", 0.93);
        assert_eq!(fmu.do_step(0.005, 0.005), fmi2OK);
        for (name, value) in [("delta", -0.44), ("F_B", 12456.0), ("phi", 0.0)] {
            set(&fmu, name, value);
        }
        let status = fmu.do_step(0.01, 0.1925);
        assert_eq!(
            status,
            fmi2OK,
            "at tolerance {tolerance:e}: {:?}",
            fmu.log.errors()
        );
        assert_eq!(fmu.real("v"), 0.0, "the car has stopped");
    }
}

// --- 3. Finite values whose outputs overflow ---------------------------------------------

/// Finite values, each admitted by its variable's declared range today, that
/// are far beyond physics: the random call sequences draw such values, and
/// these are the ones that made outputs overflow.
const OVERFLOWING: [(&str, f64); 4] = [
    ("v", 1e160),
    ("v_wind", 1e160),
    ("w_idle", 1e300),
    ("i_t", 1e300),
];

#[test]
fn no_finite_value_makes_get_real_report_a_non_finite_output_with_ok() {
    let non_finite = |fmu: &Instance| -> Option<Vec<String>> {
        let (status, values) = fmu.all_reals();
        let names = model().variables.iter().filter(|v| v.kind == "Real");
        let bad: Vec<String> = names
            .zip(&values)
            .filter(|(_, value)| !value.is_finite())
            .map(|(v, value)| format!("{} = {value}", v.name))
            .collect();
        (status == fmi2OK && !bad.is_empty()).then_some(bad)
    };
    let mut violations = Vec::new();
    for (name, value) in OVERFLOWING {
        let fmu = Instance::new("overflow");
        assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
        // Whether the FMU takes the value (docs/fmu.md: clamped or refused only
        // outside the declared range) or not, what it then reports with
        // fmi2OK must be finite.
        let set = fmu.set_by_name(name, value);
        if let Some(bad) = non_finite(&fmu) {
            violations.push(format!(
                "{name} = {value:e} (fmi2SetReal: {set}), in initialization mode: {bad:?}"
            ));
        }
        assert_eq!(fmu.exit_initialization_mode(), fmi2OK);
        let step = fmu.do_step(0.0, 0.01);
        if let Some(bad) = non_finite(&fmu) {
            violations.push(format!(
                "{name} = {value:e}, after fmi2DoStep (status {step}): {bad:?}"
            ));
        }
    }
    assert!(
        violations.is_empty(),
        "fmi2GetReal returned fmi2OK with non-finite values:\n{}",
        violations.join("\n")
    );
}

// --- 4. Random call sequences --------------------------------------------------------
// The model and its reference state machine are the test kit's
// (`fmu_test_kit::call_sequence`), which the fuzz target `call_sequence` runs too.

const SEQUENCE_CASES: u32 = 400;

#[test]
fn random_call_sequences_never_crash_and_every_error_is_logged_and_reals_read_ok_are_finite() {
    let started = std::time::Instant::now();
    let calls_before = CALLS.load(Ordering::Relaxed);
    let mut runner = TestRunner::new(Config {
        cases: SEQUENCE_CASES,
        failure_persistence: None,
        ..Config::default()
    });
    runner
        .run(&sequence(), |sequence| run_sequence(&sequence))
        .unwrap();
    println!(
        "{SEQUENCE_CASES} random call sequences: {} calls into the binary in {:.2?}",
        CALLS.load(Ordering::Relaxed) - calls_before,
        started.elapsed()
    );
    // Sanity: the setup alone takes several calls per sequence.
    assert!(CALLS.load(Ordering::Relaxed) - calls_before > u64::from(SEQUENCE_CASES) * 10);
}
