//! The single track model of `docs/model.md`: parameters, inputs, state, forces and
//! equations of motion. Above `v_blend` it is the dynamic single track model
//! of M. Gerdts's lecture note, with tyre slip; below, a blend into the
//! kinematic one ([`low_speed`]).
//!
//! Plain Rust: no FMI types, no `unsafe`, no allocation. The names of the
//! fields are those of `docs/model.md` and of the model description, which is
//! where their defaults come from (see [`crate::interface`]).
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

use nalgebra::SVector;

/// The number of states of equations of motion I.
pub const STATES: usize = 6;

/// A state vector as the integrator sees it: `[x, y, v, beta, psi, w_z]`.
pub type StateVector = SVector<f64, STATES>;

// `TyreModel`, the lateral tyre force law, and its conversions from and to
// the code of the Integer parameter `tyreModel`: build.rs generates them from
// the model description's Enumeration type of that name.
include!(concat!(env!("OUT_DIR"), "/enumerations.rs"));

/// The vehicle's parameters, named and in the order of `docs/model.md`'s table.
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parameters {
    /// Car mass [kg].
    pub m: f64,
    /// Acceleration due to gravity [m/s2].
    pub g: f64,
    /// Centre of gravity to front axle [m].
    pub l_f: f64,
    /// Centre of gravity to rear axle [m].
    pub l_r: f64,
    /// Centre of gravity to drag mount point [m].
    pub e_SP: f64,
    /// Wheel radius [m].
    pub R: f64,
    /// Yaw moment of inertia [kg m2].
    pub I_zz: f64,
    /// Steering wheel transmission [1].
    pub i_L: f64,
    /// Air drag coefficient [1].
    pub c_w: f64,
    /// Air density [kg/m3].
    pub rho: f64,
    /// Effective flow surface [m2].
    pub A: f64,
    /// Lateral air drag coefficient [1].
    pub c_y: f64,
    /// Gear ratio of first gear [1].
    pub i_g1: f64,
    /// Gear ratio of second gear [1].
    pub i_g2: f64,
    /// Gear ratio of third gear [1].
    pub i_g3: f64,
    /// Gear ratio of fourth gear [1].
    pub i_g4: f64,
    /// Gear ratio of fifth gear [1].
    pub i_g5: f64,
    /// Motor torque transmission [1].
    pub i_t: f64,
    /// Pacejka stiffness factor, front [1].
    pub B_f: f64,
    /// Pacejka shape factor, front [1].
    pub C_f: f64,
    /// Pacejka peak value, front [N].
    pub D_f: f64,
    /// Pacejka curvature factor, front [1].
    pub E_f: f64,
    /// Pacejka stiffness factor, rear [1].
    pub B_r: f64,
    /// Pacejka shape factor, rear [1].
    pub C_r: f64,
    /// Pacejka peak value, rear [N].
    pub D_r: f64,
    /// Pacejka curvature factor, rear [1].
    pub E_r: f64,
    /// AT model force scale, front [N].
    pub cAT1_f: f64,
    /// AT model slip scale, front [1].
    pub cAT2_f: f64,
    /// AT model force scale, rear [N].
    pub cAT1_r: f64,
    /// AT model slip scale, rear [1].
    pub cAT2_r: f64,
    /// Rolling resistance, constant term [1].
    pub f_R0: f64,
    /// Rolling resistance, linear term in V/100 with V in km/h [1].
    pub f_R1: f64,
    /// Rolling resistance, quartic term in V/100 with V in km/h [1].
    pub f_R4: f64,
    /// Idle engine speed: the torque is evaluated at `max(w_mot, w_idle)` [rad/s].
    pub w_idle: f64,
    /// Speed below which the kinematic model takes over [m/s].
    pub v_blend: f64,
    /// Which lateral tyre force law is used.
    pub tyreModel: TyreModel,
}

impl Parameters {
    /// The wheel base `l_f + l_r` [m].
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

/// The driver's and the environment's inputs, held constant over a step.
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inputs<T = f64> {
    /// Steering angle of the front wheel [rad].
    pub delta: T,
    /// Total brake force [N].
    pub F_B: T,
    /// Accelerator pedal position [1].
    pub phi: T,
    /// Lateral air velocity `v_R` [m/s].
    pub v_wind: T,
    /// Selected gear `mu` in 1..=5.
    pub gear: i32,
}

/// The state of equations of motion I.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State<T = f64> {
    /// Position of the centre of gravity [m].
    pub x: T,
    /// Position of the centre of gravity, to the left of `x` [m].
    pub y: T,
    /// Speed of the centre of gravity [m/s].
    pub v: T,
    /// Side slip angle [rad]: the velocity points in direction `psi - beta`.
    pub beta: T,
    /// Yaw angle [rad].
    pub psi: T,
    /// Yaw rate [rad/s].
    pub w_z: T,
}

impl State {
    /// The state as the integrator's vector.
    pub fn to_vector(&self) -> StateVector {
        StateVector::new(self.x, self.y, self.v, self.beta, self.psi, self.w_z)
    }

    /// The state from the integrator's vector.
    pub fn from_vector(y: &StateVector) -> Self {
        Self {
            x: y[0],
            y: y[1],
            v: y[2],
            beta: y[3],
            psi: y[4],
            w_z: y[5],
        }
    }
}

impl<T: Copy> State<T> {
    /// The state with `f` applied to each component.
    fn map<U>(&self, f: impl Fn(T) -> U) -> State<U> {
        State {
            x: f(self.x),
            y: f(self.y),
            v: f(self.v),
            beta: f(self.beta),
            psi: f(self.psi),
            w_z: f(self.w_z),
        }
    }
}

/// The model's computed outputs, consistent with one state and one set of inputs.
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outputs<T = f64> {
    /// Longitudinal acceleration in the body frame [m/s2].
    pub a_x: T,
    /// Lateral acceleration in the body frame, positive to the left [m/s2].
    pub a_y: T,
    /// Front slip angle [rad].
    pub alpha_f: T,
    /// Rear slip angle [rad].
    pub alpha_r: T,
    /// Front lateral tyre force [N].
    pub F_sf: T,
    /// Rear lateral tyre force [N].
    pub F_sr: T,
    /// Front longitudinal tyre force [N].
    pub F_lf: T,
    /// Rear longitudinal tyre force [N].
    pub F_lr: T,
    /// Engine speed used for the torque [rad/s].
    pub w_mot: T,
    /// Engine torque [N m].
    pub M_mot: T,
    /// Steering wheel angle [rad].
    pub delta_w: T,
}

impl<T: Copy> Outputs<T> {
    /// The outputs with `f` applied to each of them.
    fn map<U>(&self, f: impl Fn(T) -> U) -> Outputs<U> {
        Outputs {
            a_x: f(self.a_x),
            a_y: f(self.a_y),
            alpha_f: f(self.alpha_f),
            alpha_r: f(self.alpha_r),
            F_sf: f(self.F_sf),
            F_sr: f(self.F_sr),
            F_lf: f(self.F_lf),
            F_lr: f(self.F_lr),
            w_mot: f(self.w_mot),
            M_mot: f(self.M_mot),
            delta_w: f(self.delta_w),
        }
    }
}
