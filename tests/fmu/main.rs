//! The packaged FMU through the `fmi` crate's FMI 2.0 importer: Co-Simulation
//! and Model Exchange runs against the independent reference of `common`;
//! the FMI 3.0 archive through its FMI 3.0 importer, against FMI 2.0; and the
//! car with the driver FMU in a system, the crate's importers as the master.
//! (The calls the FMU refuses are tested over the raw C symbols, in
//! tests/abi/bad_arguments.rs.)

mod common;

mod cosimulation;
mod fmi3;
mod model_exchange;
mod system;
