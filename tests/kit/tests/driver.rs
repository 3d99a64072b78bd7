//! The leak check's driver cycle on the packaged driver FMU, without
//! valgrind: every call answers as the driver's tests expect, cycle after
//! cycle.

use fmu_test_kit::driver::{Driver, driver_path, driver3_path};

#[test]
fn two_driver_cycles_shift_up_and_down_in_both_versions_and_answer_as_promised() {
    let driver = Driver::open(&driver_path(), &driver3_path()).unwrap_or_else(|e| panic!("{e}"));
    let tally = driver.run(2).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(tally.cycles, 2);
    // Per cycle and FMI 2.0: the instance driven and seven for the bad
    // calls, one each; FMI 3.0: the instance driven and two for bad calls.
    assert_eq!(tally.instances, 2 * 8);
    assert_eq!(tally.fmi3_instances, 2 * 3);
    // 30 steps of 0.1 s per version and cycle.
    assert_eq!(tally.steps, 2 * 2 * 30);
    // docs/driver.md: from gear 3 with w_mot = 500 rad/s > w_up = 450 the
    // driver shifts up once t_shift = 1 s has passed (t = 1.0 to 1.1 s);
    // from t = 1.5 s w_mot = 150 rad/s < w_down = 200, so it shifts down 1 s
    // after the upshift (t = 2.0 to 2.2 s); the next shift could come only
    // after 3 s. Two shifts per version and cycle.
    assert_eq!(tally.shifts, 2 * 2 * 2, "{tally}");
    // Each refusal logs its reason.
    assert!(tally.messages >= tally.refused_calls, "{tally}");
}
