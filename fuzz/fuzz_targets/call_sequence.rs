//! Random sequences of FMI calls, decoded from the fuzz input, on the FMU
//! crate linked in-process: the test kit's call-sequence model
//! (`fmu_test_kit::call_sequence`), the same one that the property test in
//! `tests/abi/properties.rs` runs, with its reference state machine that
//! predicts each call's status. libFuzzer's bytes seed the random numbers the
//! model's proptest strategy draws, so that each input is one sequence and
//! libFuzzer keeps the inputs whose sequences reach new code. (Proptest's
//! pass-through RNG, which would hand the bytes over as they are, runs the
//! strategy into an endless loop once they run out and give zeros.)
//!
//! Every call of the 44 is drawn, with value references right, wrong and of
//! other types, any doubles, communication points and step sizes right and
//! wrong, state vectors and array lengths right and wrong, FMU states handed
//! out earlier, freed, foreign or null, and serialized states right and
//! corrupted. What must hold after each call is the model's: the status is
//! the one the state machine predicts, every `fmi2Error` is logged, and no
//! non-finite Real is read with `fmi2OK`.

#![no_main]

use fmu_test_kit::call_sequence::{run_sequence, sequence};
use fmu_test_kit::proptest::strategy::{Strategy, ValueTree};
use fmu_test_kit::proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use libfuzzer_sys::fuzz_target;

// The exported functions that the kit's `linked` feature resolves by name
// are the FMU crate's.
use singletrack as _;

fuzz_target!(|data: &[u8]| {
    let mut seed = [0u8; 32];
    for (i, byte) in data.iter().enumerate() {
        seed[i % 32] ^= byte.rotate_left((i / 32) as u32 % 8);
    }
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &seed);
    let mut runner = TestRunner::new_with_rng(Config::default(), rng);
    let sequence = sequence()
        .new_tree(&mut runner)
        .expect("the strategy draws from any bytes")
        .current();
    if let Err(failure) = run_sequence(&sequence) {
        panic!("{failure}\nsequence: {sequence:?}");
    }
});
