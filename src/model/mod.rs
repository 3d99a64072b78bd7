//! The single track model of `docs/model.md`: parameters, inputs, state, forces and
//! equations of motion. Above `v_blend` it is the dynamic single track model
//! of M. Gerdts's lecture note, with tyre slip; below, a blend into the
//! kinematic one (`low_speed.rs`).
//!
//! Plain Rust: no FMI types, no `unsafe`, no allocation. [`Parameters`],
//! [`Inputs`], [`State`] and [`Outputs`] have a field for each variable of
//! the model description, named like it and like `docs/model.md`: build.rs
//! writes them, with their defaults (see [`crate::interface`]), so that a
//! new variable is declared once, in the XML, and computed here.
//!
//! Inputs, state, forces and outputs are generic over the number type,
//! [`Scalar`]: `f64`, the default, for simulation, and a dual number for
//! exact directional derivatives ([`tangent`]). One call, [`evaluate`],
//! gives the state derivative and the outputs at a point, an [`Evaluation`]. The
//! parameters are always `f64`: nothing is differentiated with respect to
//! them.
//!
//! Every sine, arctangent or exponential, in the model and in the solver,
//! comes from the `libm` crate rather than the platform's C library: one
//! implementation, so the same bits on every platform, and a study reruns
//! identically anywhere (see [`Scalar`]). The generic functions call it
//! through [`Scalar`]'s methods (`sine`, `arctangent`, ...), code on `f64`
//! alone calls `libm::` directly.

mod forces;
mod inertial;
mod low_speed;
mod motion;
mod scalar;
mod tangent;

pub use forces::{
    Forces, Heading, HeldInputs, air_drag, axle_loads, drag_torque, engine_torque, forces,
    full_load_torque, lateral_force, pedal_weight, rolling_resistance_coefficient, side_wind_force,
    slip_angles,
};
pub use inertial::{INERTIAL_STATES, InertialState, InertialVector, inertial_derivatives};
pub use low_speed::{
    Motion, dynamic_weight, kinematic_acceleration, kinematic_rate, kinematic_side_slip,
    rest_acceleration,
};
pub use motion::{Evaluation, body_accelerations, evaluate, yaw_acceleration};
pub use scalar::Scalar;
pub use tangent::{Tangent, tangent};

// `TyreModel`, the lateral tyre force law, and its conversions from and to
// the code of the Integer parameter `tyreModel`: build.rs generates them from
// the model description's Enumeration type of that name.
include!(concat!(env!("OUT_DIR"), "/enumerations.rs"));

// `Parameters`, `Inputs`, `State` and `Outputs`, a field for each variable of
// the model description, and `STATES` and `StateVector`: build.rs generates
// them, and the methods that go over every field, from the model
// description.
include!(concat!(env!("OUT_DIR"), "/model_structs.rs"));

impl Parameters {
    /// The wheel base `l_f + l_r` \[m\].
    pub fn wheel_base(&self) -> f64 {
        self.l_f + self.l_r
    }

    /// The gear ratio `i_g(mu)`; gears outside 1..=5 take the nearest gear.
    pub fn gear_ratio(&self, gear: i32) -> f64 {
        match gear {
            ..=1 => self.i_g1,
            2 => self.i_g2,
            3 => self.i_g3,
            4 => self.i_g4,
            5.. => self.i_g5,
        }
    }
}
