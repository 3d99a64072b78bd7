//! The car and the driver in one system, with the `fmi` crate's importers as
//! the master: both packaged FMUs of each FMI version, connected as the
//! systems of `target/system` connect them (docs/driver.md), stepped in
//! libcosim's order (every unit from `t` to `t + h` with the inputs of `t`,
//! then the outputs are transferred). The ISO 3888-1 lane change at 80 km/h
//! must keep the car inside the cone lanes of docs/driver.md's table, and the
//! two FMI versions must give the same bits.

use std::path::PathBuf;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation as _, Common as _};
use fmi::fmi2::schema::Fmi2ModelDescription;
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::{CoSimulation as _, Common as _, Fmi3Model as _, GetSet as _};
use fmi::traits::FmiImport;

/// The communication step of the systems [s].
const H: f64 = 0.01;
/// The lane change's duration in the systems [s].
const STOP: f64 = 9.0;
/// The car's start on the lane change (docs/driver.md; the systems' values).
const CAR_START: [(&str, f64); 4] = [("x", -30.0), ("y", 0.0), ("psi", 0.0), ("v", 22.2222)];
/// The car's outputs the driver reads, and the names they have there.
const CAR_TO_DRIVER: [&str; 5] = ["x", "y", "psi", "v", "w_mot"];
/// The driver's Real outputs the car reads (its `gear` is the Integer one).
const DRIVER_TO_CAR: [&str; 3] = ["delta", "phi", "F_B"];

/// An archive of this workspace: `$variable`, else `target/fmu/<file>`.
fn archive(variable: &str, file: &str) -> PathBuf {
    let path = std::env::var_os(variable).map_or_else(
        || {
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("target/fmu")
                .join(file)
        },
        PathBuf::from,
    );
    assert!(
        path.is_file(),
        "no FMU at {}: run `cargo xtask fmu` first (or set {variable})",
        path.display()
    );
    path
}

/// The value references of `names` in an FMI 2.0 archive's model description.
fn value_references(import: &Fmi2Import, names: &[&str]) -> Vec<u32> {
    let xml = std::fs::read_to_string(import.archive_path().join("modelDescription.xml"))
        .expect("modelDescription.xml in the archive");
    let model: Fmi2ModelDescription = xml.parse().expect("the fmi crate reads it");
    names
        .iter()
        .map(|name| {
            model
                .model_variable_by_name(name)
                .unwrap_or_else(|_| panic!("no variable {name:?}"))
                .value_reference
        })
        .collect()
}

/// One unit of the system, whatever its FMI version: Reals and Integers by
/// value reference, and one communication step.
trait Unit {
    fn set_reals(&mut self, vrs: &[u32], values: &[f64]);
    fn set_integer(&mut self, vr: u32, value: i32);
    fn reals(&mut self, vrs: &[u32]) -> Vec<f64>;
    fn integer(&mut self, vr: u32) -> i32;
    fn step(&mut self, t: f64);
}

impl Unit for fmi::fmi2::instance::InstanceCS {
    fn set_reals(&mut self, vrs: &[u32], values: &[f64]) {
        assert!(self.set_real(vrs, values).is_ok(), "fmi2SetReal {vrs:?}");
    }
    fn set_integer(&mut self, vr: u32, value: i32) {
        let status = fmi::fmi2::instance::Common::set_integer(self, &[vr], &[value]);
        assert!(status.is_ok(), "fmi2SetInteger {vr}");
    }
    fn reals(&mut self, vrs: &[u32]) -> Vec<f64> {
        let mut values = vec![f64::NAN; vrs.len()];
        assert!(self.get_real(vrs, &mut values).is_ok(), "fmi2GetReal");
        values
    }
    fn integer(&mut self, vr: u32) -> i32 {
        let mut value = [0];
        let status = fmi::fmi2::instance::Common::get_integer(self, &[vr], &mut value);
        assert!(status.is_ok(), "fmi2GetInteger {vr}");
        value[0]
    }
    fn step(&mut self, t: f64) {
        assert!(self.do_step(t, H, true).is_ok(), "fmi2DoStep at {t}");
    }
}

impl Unit for fmi::fmi3::instance::InstanceCS {
    fn set_reals(&mut self, vrs: &[u32], values: &[f64]) {
        assert!(
            self.set_float64(vrs, values).is_ok(),
            "fmi3SetFloat64 {vrs:?}"
        );
    }
    fn set_integer(&mut self, vr: u32, value: i32) {
        assert!(self.set_int32(&[vr], &[value]).is_ok(), "fmi3SetInt32 {vr}");
    }
    fn reals(&mut self, vrs: &[u32]) -> Vec<f64> {
        let mut values = vec![f64::NAN; vrs.len()];
        assert!(self.get_float64(vrs, &mut values).is_ok(), "fmi3GetFloat64");
        values
    }
    fn integer(&mut self, vr: u32) -> i32 {
        let mut value = [0];
        assert!(
            self.get_int32(&[vr], &mut value).is_ok(),
            "fmi3GetInt32 {vr}"
        );
        value[0]
    }
    fn step(&mut self, t: f64) {
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, f64::NAN);
        let status = self.do_step(
            t,
            H,
            true,
            &mut event,
            &mut terminate,
            &mut early,
            &mut last,
        );
        assert!(status.is_ok(), "fmi3DoStep at {t}");
    }
}

/// The value references a run needs, read from the FMI 2.0 archives (FMI
/// 3.0 keeps them).
struct References {
    car_start: Vec<u32>,
    car_out: Vec<u32>,
    car_in: Vec<u32>,
    car_gear: u32,
    driver_in: Vec<u32>,
    driver_out: Vec<u32>,
    driver_gear: u32,
}

impl References {
    fn of(car: &Fmi2Import, driver: &Fmi2Import) -> Self {
        let start: Vec<&str> = CAR_START.iter().map(|(name, _)| *name).collect();
        Self {
            car_start: value_references(car, &start),
            car_out: value_references(car, &CAR_TO_DRIVER),
            car_in: value_references(car, &DRIVER_TO_CAR),
            car_gear: value_references(car, &["gear"])[0],
            driver_in: value_references(driver, &CAR_TO_DRIVER),
            driver_out: value_references(driver, &DRIVER_TO_CAR),
            driver_gear: value_references(driver, &["gear"])[0],
        }
    }
}

/// One row per communication point: the car's x, y, psi, v, w_mot, the
/// driver's delta, phi, F_B and gear.
type Record = Vec<[f64; 9]>;

/// The lane change of two initialized units in libcosim's order.
fn lane_change(car: &mut dyn Unit, driver: &mut dyn Unit, r: &References) -> Record {
    let steps = (STOP / H).round() as usize;
    let mut record = Vec::with_capacity(steps + 1);
    for k in 0..=steps {
        let car_out = car.reals(&r.car_out);
        let driver_out = driver.reals(&r.driver_out);
        let gear = driver.integer(r.driver_gear);
        let mut row = [0.0; 9];
        row[..5].copy_from_slice(&car_out);
        row[5..8].copy_from_slice(&driver_out);
        row[8] = f64::from(gear);
        record.push(row);
        if k == steps {
            break;
        }
        driver.set_reals(&r.driver_in, &car_out);
        car.set_reals(&r.car_in, &driver_out);
        car.set_integer(r.car_gear, gear);
        let t = k as f64 * H;
        car.step(t);
        driver.step(t);
    }
    record
}

fn fmi2_run(car: &Fmi2Import, driver: &Fmi2Import, r: &References) -> Record {
    let mut car_instance = car.instantiate_cs("car", false, true).expect("the car");
    let mut driver_instance = driver
        .instantiate_cs("driver", false, true)
        .expect("the driver");
    let values: Vec<f64> = CAR_START.iter().map(|(_, value)| *value).collect();
    car_instance.set_reals(&r.car_start, &values);
    for instance in [&mut car_instance, &mut driver_instance] {
        assert!(instance.setup_experiment(None, 0.0, None).is_ok());
        assert!(instance.enter_initialization_mode().is_ok());
        assert!(instance.exit_initialization_mode().is_ok());
    }
    lane_change(&mut car_instance, &mut driver_instance, r)
}

fn fmi3_run(car: &Fmi3Import, driver: &Fmi3Import, r: &References) -> Record {
    let mut car_instance = car
        .instantiate_cs("car", false, true, false, false, &[])
        .expect("the car");
    let mut driver_instance = driver
        .instantiate_cs("driver", false, true, false, false, &[])
        .expect("the driver");
    let values: Vec<f64> = CAR_START.iter().map(|(_, value)| *value).collect();
    car_instance.set_reals(&r.car_start, &values);
    for instance in [&mut car_instance, &mut driver_instance] {
        assert!(instance.enter_initialization_mode(None, 0.0, None).is_ok());
        assert!(instance.exit_initialization_mode().is_ok());
    }
    lane_change(&mut car_instance, &mut driver_instance, r)
}

/// docs/driver.md's cone lanes for a car 1.75 m wide: (x from, x to, lane
/// centre, half the lane's width), the lane centres worked out from its table.
fn cone_lanes() -> [(f64, f64, f64, f64); 3] {
    let w = 1.75;
    let (w1, w3, w5) = (1.1 * w + 0.25, 1.2 * w + 0.25, 1.3 * w + 0.25);
    let y_3 = 3.5 - w1 / 2.0 + w3 / 2.0;
    let y_5 = -w1 / 2.0 + w5 / 2.0;
    [
        (0.0, 15.0, 0.0, w1 / 2.0),
        (45.0, 70.0, y_3, w3 / 2.0),
        (95.0, 125.0, y_5, w5 / 2.0),
    ]
}

#[test]
fn the_lane_change_through_the_fmi_crate_keeps_inside_the_cones_in_either_fmi_version() {
    let car2: Fmi2Import = fmi::import::from_path(archive("SINGLETRACK_FMU", "SingleTrack.fmu"))
        .expect("the car's FMI 2.0 archive");
    let driver2: Fmi2Import =
        fmi::import::from_path(archive("SINGLETRACK_DRIVER_FMU", "SingleTrackDriver.fmu"))
            .expect("the driver's FMI 2.0 archive");
    let car3: Fmi3Import =
        fmi::import::from_path(archive("SINGLETRACK_FMU3", "SingleTrack-fmi3.fmu"))
            .expect("the car's FMI 3.0 archive");
    let driver3: Fmi3Import = fmi::import::from_path(archive(
        "SINGLETRACK_DRIVER_FMU3",
        "SingleTrackDriver-fmi3.fmu",
    ))
    .expect("the driver's FMI 3.0 archive");
    let references = References::of(&car2, &driver2);
    let record = fmi2_run(&car2, &driver2, &references);
    let record3 = fmi3_run(&car3, &driver3, &references);
    assert!(
        record
            .iter()
            .zip(&record3)
            .all(|(a, b)| a.iter().zip(b).all(|(a, b)| a.to_bits() == b.to_bits())),
        "FMI 2.0 and FMI 3.0 differ"
    );
    // The car's centre of gravity keeps half the car's width from each cone
    // row: the body, 1.75 m wide, passes between the cones.
    let half_car = 1.75 / 2.0;
    for (from, to, centre, half_lane) in cone_lanes() {
        let worst = record
            .iter()
            .filter(|row| (from..=to).contains(&row[0]))
            .map(|row| (row[1] - centre).abs())
            .fold(0.0, f64::max);
        assert!(
            worst <= half_lane - half_car,
            "x in {from}..{to} m: the centre of gravity strays {worst:.3} m from the lane's centre, \
             more than the {:.3} m the car's width leaves",
            half_lane - half_car
        );
    }
    // Through the lanes at 80 km/h in fourth gear: 287 rad/s of engine speed
    // (docs/model.md: v i_g4 i_t / R) lies between the shift thresholds.
    let through = record.iter().filter(|row| (0.0..=125.0).contains(&row[0]));
    for row in through {
        assert!(
            (row[3] - 22.2222).abs() < 0.5,
            "v = {} m/s at x = {} m",
            row[3],
            row[0]
        );
        assert_eq!(row[8], 4.0, "gear at x = {} m", row[0]);
    }
    assert!(
        record.last().expect("a record")[0] > 125.0,
        "the car leaves the last lane"
    );
}
