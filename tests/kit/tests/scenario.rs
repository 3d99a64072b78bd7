//! The leak check's scenario on the packaged FMU, without valgrind: every
//! call answers as docs/fmu.md promises, cycle after cycle.

use fmu_test_kit::{packaged, scenario};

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
