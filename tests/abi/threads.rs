//! Instances are independent (docs/fmu.md: "no global mutable state; many
//! instances in many threads give the same results as one at a time"): 16
//! instances with different start values, tolerances, tyre models and
//! maneuvers, stepped concurrently by 8 threads that own 2 instances each, end
//! bitwise where the same 16 end when stepped one after another on one thread;
//! and FMU states taken, restored, serialized and deserialized concurrently
//! give the same results as sequentially, also when a state moves from one
//! thread's instance to another's.
//!
//! Each test runs for both FMI versions, which share the instances' code
//! here but for the calls [`Face`] names; and the two versions end bitwise
//! where each other end.

use std::sync::{Barrier, OnceLock};

use fmu_test_kit::c_api::Version;
use fmu_test_kit::fmi3::{self, fmi3_type, fmi3OK};
use fmu_test_kit::{Instance3, instance::Instance};

use crate::raw::{fmi2OK, model, vr};

const INSTANCES: usize = 16;
const THREADS: usize = 8;
const H: f64 = 0.01;
/// Steps to the middle of a run (2 s) and to its end (4 s).
const MIDDLE: usize = 200;
const END: usize = 400;
/// How often the concurrent runs are repeated, to give races a chance.
const REPETITIONS: usize = 3;

/// Instance `k`'s start values: speed, yaw rate, gear, tyre model.
fn start(k: usize) -> Vec<(&'static str, f64)> {
    vec![
        ("v", 8.0 + 2.0 * k as f64),
        ("w_z", 0.02 * (k as f64 - 8.0)),
        ("gear", (1 + k % 5) as f64),
        ("tyreModel", (1 + k % 2) as f64),
    ]
}

/// Instance `k`'s relative tolerance: the default, finer or coarser.
fn tolerance(k: usize) -> Option<f64> {
    [None, Some(1e-8), Some(1e-4)][k % 3]
}

/// What the tests call differently in each FMI version.
trait Face: Version {
    /// Instance `k`, initialised with its start values and tolerance.
    fn instance(k: usize) -> Instance<Self>;
    /// Sets the Real inputs `vrs` to `values`.
    fn set_inputs(fmu: &Instance<Self>, vrs: &[u32], values: &[f64]) -> bool;
    /// One communication step.
    fn step(fmu: &Instance<Self>, t: f64, h: f64) -> bool;
    /// Every Real as bits, and every integer (FMI 2.0's Integers, which FMI
    /// 3.0 reads as Int32 or as an Enumeration through Int64).
    fn fingerprint(fmu: &Instance<Self>) -> Fingerprint;
}

impl Face for fmu_test_kit::Api {
    fn instance(k: usize) -> Instance {
        Instance::initialized(&format!("instance {k}"), tolerance(k), &start(k))
    }

    fn set_inputs(fmu: &Instance, vrs: &[u32], values: &[f64]) -> bool {
        fmu.set_reals(vrs, values) == fmi2OK
    }

    fn step(fmu: &Instance, t: f64, h: f64) -> bool {
        fmu.do_step(t, h) == fmi2OK
    }

    fn fingerprint(fmu: &Instance) -> Fingerprint {
        let (status, reals) = fmu.all_reals();
        assert_eq!(status, fmi2OK);
        let (status, integers) = fmu.get_integers(&integer_vrs());
        assert_eq!(status, fmi2OK);
        (reals.into_iter().map(f64::to_bits).collect(), integers)
    }
}

impl Face for fmi3::Api {
    fn instance(k: usize) -> Instance3 {
        Instance3::co_simulation(&format!("instance {k}")).initialize(tolerance(k), &start(k))
    }

    fn set_inputs(fmu: &Instance3, vrs: &[u32], values: &[f64]) -> bool {
        fmu.set_float64(vrs, values) == fmi3OK
    }

    fn step(fmu: &Instance3, t: f64, h: f64) -> bool {
        fmu.do_step(t, h).0 == fmi3OK
    }

    fn fingerprint(fmu: &Instance3) -> Fingerprint {
        let (status, reals) = fmu.all_reals();
        assert_eq!(status, fmi3OK);
        let integers = model()
            .variables
            .iter()
            .filter(|v| v.kind == "Integer")
            .map(|v| {
                let vr = [v.value_reference];
                let (status, value) = match fmi3_type(v) {
                    "Enumeration" => {
                        let (status, values) = fmu.get_int64(&vr);
                        (status, i32::try_from(values[0]).expect("an item's code"))
                    }
                    _ => {
                        let (status, values) = fmu.get_int32(&vr);
                        (status, values[0])
                    }
                };
                assert_eq!(status, fmi3OK, "{}", v.name);
                value
            })
            .collect();
        (reals.into_iter().map(f64::to_bits).collect(), integers)
    }
}

/// The value references of FMI 2.0's Integers, in the order of the description.
fn integer_vrs() -> Vec<u32> {
    model()
        .variables
        .iter()
        .filter(|v| v.kind == "Integer")
        .map(|v| v.value_reference)
        .collect()
}

/// Instance `k`'s inputs at time `t`: a sine steer of its own amplitude and
/// frequency, its own throttle, brake pulses on every third instance, and
/// side wind; all within range.
fn apply_maneuver<V: Face>(fmu: &Instance<V>, k: usize, t: f64) {
    let kf = k as f64;
    let delta = (0.02 + 0.01 * (k % 5) as f64) * ((0.3 + 0.1 * (k % 4) as f64) * t * 6.0).sin();
    let braking = k.is_multiple_of(3) && (t * 2.0) as i64 % 2 == 1;
    let values = [
        delta,
        if braking { 2000.0 + 500.0 * kf } else { 0.0 },
        if braking { 0.0 } else { 0.05 * (k % 7) as f64 },
        2.0 * (kf - 8.0),
    ];
    let inputs = [vr("delta"), vr("F_B"), vr("phi"), vr("v_wind")];
    assert!(
        V::set_inputs(fmu, &inputs, &values),
        "{}: instance {k}, t = {t}",
        V::NAME
    );
}

/// Steps instance `k` from step `from` to step `to` of its maneuver.
fn run<V: Face>(fmu: &Instance<V>, k: usize, from: usize, to: usize) {
    for i in from..to {
        let t = i as f64 * H;
        apply_maneuver(fmu, k, t);
        assert!(V::step(fmu, t, H), "{}: instance {k}, t = {t}", V::NAME);
    }
}

/// Every Real of an instance as bits, and every Integer.
type Fingerprint = (Vec<u64>, Vec<i32>);

/// The threads' instances: thread `j` owns instances `2j` and `2j + 1`.
fn owned_by(thread: usize) -> [usize; 2] {
    [
        INSTANCES / THREADS * thread,
        INSTANCES / THREADS * thread + 1,
    ]
}

/// The 16 instances, made on this thread, stepped to the end by 8 threads
/// that own 2 each and step them in turns; their fingerprints by instance.
fn stepped_concurrently<V: Face>() -> Vec<(usize, Fingerprint)> {
    // Made here, stepped there: `Instance` is Send.
    let mut instances: Vec<Option<Instance<V>>> =
        (0..INSTANCES).map(|k| Some(V::instance(k))).collect();
    let start_together = Barrier::new(THREADS);
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..THREADS)
            .map(|thread| {
                let owned = owned_by(thread).map(|k| (k, instances[k].take().expect("unowned")));
                let start_together = &start_together;
                scope.spawn(move || {
                    start_together.wait();
                    for i in 0..END {
                        for (k, fmu) in &owned {
                            run(fmu, *k, i, i + 1);
                        }
                    }
                    owned.map(|(k, fmu)| (k, V::fingerprint(&fmu)))
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|handle| handle.join().expect("a thread"))
            .collect()
    })
}

/// The 16 instances stepped one after another on this thread.
fn stepped_sequentially<V: Face>() -> Vec<Fingerprint> {
    (0..INSTANCES)
        .map(|k| {
            let fmu = V::instance(k);
            run(&fmu, k, 0, END);
            V::fingerprint(&fmu)
        })
        .collect()
}

#[test]
fn fmi2_sixteen_instances_on_eight_threads_end_bitwise_where_they_end_one_after_another() {
    concurrent_steps_end_where_sequential_ones_do::<fmu_test_kit::Api>();
}

#[test]
fn fmi3_sixteen_instances_on_eight_threads_end_bitwise_where_they_end_one_after_another() {
    concurrent_steps_end_where_sequential_ones_do::<fmi3::Api>();
}

#[test]
fn fmi2_and_fmi3_instances_end_bitwise_where_each_other_end() {
    assert_eq!(
        stepped_sequentially::<fmi3::Api>(),
        stepped_sequentially::<fmu_test_kit::Api>(),
        "the 16 instances' values after 4 s, FMI 3.0 against FMI 2.0"
    );
}

fn concurrent_steps_end_where_sequential_ones_do<V: Face>() {
    let begun = std::time::Instant::now();
    let sequential = stepped_sequentially::<V>();
    let one_thread = begun.elapsed();
    // The instances differ from each other: equal results are not trivial.
    for k in 1..INSTANCES {
        assert_ne!(
            sequential[k].0,
            sequential[k - 1].0,
            "instances {} and {k}",
            k - 1
        );
    }

    let begun = std::time::Instant::now();
    for repetition in 0..REPETITIONS {
        let concurrent = stepped_concurrently::<V>();
        assert_eq!(concurrent.len(), INSTANCES);
        for (k, result) in &concurrent {
            assert_eq!(
                *result, sequential[*k],
                "instance {k}, repetition {repetition}"
            );
        }
    }
    println!(
        "{}: {INSTANCES} instances x {END} steps: one thread {one_thread:?}, {THREADS} threads {:?} per repetition",
        V::NAME,
        begun.elapsed() / REPETITIONS as u32
    );
}

/// What one instance's state round trips give: its values at the end, after
/// restoring the state of the middle and running again, after deserializing
/// that state and running again, and the serialized bytes.
#[derive(Debug, PartialEq)]
struct RoundTrips {
    end: Fingerprint,
    restored: Fingerprint,
    deserialized: Fingerprint,
    bytes: Vec<u8>,
}

/// Runs instance `k` to the middle, saves its state, runs to the end,
/// restores and runs again, then serializes, deserializes, restores and runs again.
fn round_trips<V: Face>(fmu: &Instance<V>, k: usize) -> RoundTrips {
    run(fmu, k, 0, MIDDLE);
    let (status, mut middle) = fmu.get_state();
    assert_eq!(status, fmi2OK);
    run(fmu, k, MIDDLE, END);
    let end = V::fingerprint(fmu);
    assert_eq!(fmu.set_state(middle), fmi2OK);
    run(fmu, k, MIDDLE, END);
    let restored = V::fingerprint(fmu);
    let (status, bytes) = fmu.serialize(middle);
    assert_eq!(status, fmi2OK);
    let (status, mut copy) = fmu.deserialize(&bytes);
    assert_eq!(status, fmi2OK);
    assert_eq!(fmu.set_state(copy), fmi2OK);
    run(fmu, k, MIDDLE, END);
    let deserialized = V::fingerprint(fmu);
    assert_eq!(fmu.free_state(&mut middle), fmi2OK);
    assert_eq!(fmu.free_state(&mut copy), fmi2OK);
    RoundTrips {
        end,
        restored,
        deserialized,
        bytes,
    }
}

/// Deserializes `bytes`, the middle state of instance `from`, into `fmu`
/// and runs `from`'s maneuver to the end.
fn adopt<V: Face>(fmu: &Instance<V>, from: usize, bytes: &[u8]) -> Fingerprint {
    let (status, mut state) = fmu.deserialize(bytes);
    assert_eq!(status, fmi2OK);
    assert_eq!(fmu.set_state(state), fmi2OK);
    assert_eq!(fmu.free_state(&mut state), fmi2OK);
    run(fmu, from, MIDDLE, END);
    V::fingerprint(fmu)
}

/// The instance whose state thread `thread`'s instance `k` adopts: one of
/// the next thread's.
fn source_of(k: usize) -> usize {
    (k + INSTANCES / THREADS) % INSTANCES
}

/// Every thread makes the round trips of its 2 instances, publishes their
/// middle states' bytes, waits for all others, then adopts into each of its
/// instances a state made on the next thread.
fn round_trips_concurrently<V: Face>() -> Vec<(usize, RoundTrips, Fingerprint)> {
    let published: Vec<OnceLock<Vec<u8>>> = (0..INSTANCES).map(|_| OnceLock::new()).collect();
    let all_published = Barrier::new(THREADS);
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..THREADS)
            .map(|thread| {
                let (published, all_published) = (&published, &all_published);
                scope.spawn(move || {
                    let owned = owned_by(thread).map(|k| (k, V::instance(k)));
                    let trips = owned.each_ref().map(|(k, fmu)| round_trips(fmu, *k));
                    for ((k, _), trips) in owned.iter().zip(&trips) {
                        published[*k]
                            .set(trips.bytes.clone())
                            .expect("published once");
                    }
                    all_published.wait();
                    let adopted = owned.each_ref().map(|(k, fmu)| {
                        let from = source_of(*k);
                        adopt(fmu, from, published[from].get().expect("published"))
                    });
                    let [(a, _), (b, _)] = owned;
                    let [trips_a, trips_b] = trips;
                    let [adopted_a, adopted_b] = adopted;
                    [(a, trips_a, adopted_a), (b, trips_b, adopted_b)]
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|handle| handle.join().expect("a thread"))
            .collect()
    })
}

#[test]
fn fmi2_fmu_states_restored_and_serialized_concurrently_give_the_sequential_results() {
    concurrent_round_trips_give_the_sequential_results::<fmu_test_kit::Api>();
}

#[test]
fn fmi3_fmu_states_restored_and_serialized_concurrently_give_the_sequential_results() {
    concurrent_round_trips_give_the_sequential_results::<fmi3::Api>();
}

fn concurrent_round_trips_give_the_sequential_results<V: Face>() {
    let sequential: Vec<RoundTrips> = (0..INSTANCES)
        .map(|k| round_trips(&V::instance(k), k))
        .collect();
    for (k, trips) in sequential.iter().enumerate() {
        assert_eq!(trips.restored, trips.end, "instance {k}: restored");
        assert_eq!(trips.deserialized, trips.end, "instance {k}: deserialized");
    }
    let adopted_sequentially: Vec<Fingerprint> = (0..INSTANCES)
        .map(|k| {
            adopt(
                &V::instance(k),
                source_of(k),
                &sequential[source_of(k)].bytes,
            )
        })
        .collect();
    for (k, adopted) in adopted_sequentially.iter().enumerate() {
        // An adopted state continues exactly as the instance it came from.
        assert_eq!(
            *adopted,
            sequential[source_of(k)].end,
            "instance {k} adopted"
        );
    }

    for repetition in 0..REPETITIONS {
        let concurrent = round_trips_concurrently::<V>();
        assert_eq!(concurrent.len(), INSTANCES);
        for (k, trips, adopted) in &concurrent {
            assert_eq!(
                *trips, sequential[*k],
                "instance {k}, repetition {repetition}: round trips"
            );
            assert_eq!(
                *adopted, adopted_sequentially[*k],
                "instance {k}, repetition {repetition}: adopted"
            );
        }
    }
    println!(
        "{}: {INSTANCES} instances x {REPETITIONS} repetitions: each restored from its middle state, \
         deserialized, and one state adopted from another thread",
        V::NAME
    );
}
