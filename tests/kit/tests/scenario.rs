//! The leak check's scenario on the packaged FMU, without valgrind: every
//! call answers as docs/fmu.md promises, cycle after cycle.

use fmu_test_kit::fmi3::FUNCTIONS;
use fmu_test_kit::{packaged, packaged3, scenario};

#[test]
fn two_cycles_of_the_scenario_answer_as_promised() {
    let tally = scenario::run(packaged(), 2).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(tally.cycles, 2);
    // Per cycle: a refused, a Co-Simulation, a quiet and a Model Exchange
    // instantiation, of which three give an instance.
    assert_eq!(tally.instances, 6);
    assert_eq!(tally.model_exchange_instances, 2);
    assert!(tally.refused_calls >= 2 * 19, "{tally}");
}

#[test]
fn two_cycles_of_both_versions_call_every_fmi3_function_and_answer_as_promised() {
    let tally = scenario::run_both(packaged(), packaged3(), 2).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(tally.cycles, 2);
    // Per cycle, FMI 3.0 adds a Co-Simulation and a Model Exchange instance.
    assert_eq!(tally.instances, 10);
    assert_eq!(tally.fmi3_instances, 4);
    assert_eq!(tally.fmi3_functions, FUNCTIONS.len());
}
