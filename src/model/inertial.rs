//! Equations of motion II (`docs/model.md`): the same physics in the inertial frame,
//! with the velocity of the centre of gravity as two states instead of speed
//! and side slip angle.
//!
//! The FMU integrates equations of motion I; this form exists to check them:
//! integrated from the same initial state, the two must give the same
//! trajectory. Like `docs/model.md`'s form, it holds for `v > 0` and has no
//! low-speed blend.

use nalgebra::SVector;

use super::{Inputs, Parameters, Scalar, State, body_accelerations, forces, yaw_acceleration};

/// The number of states of equations of motion II.
pub const INERTIAL_STATES: usize = 6;

/// A state vector of equations of motion II: `[x, y, x', y', psi, psi']`.
pub type InertialVector = SVector<f64, INERTIAL_STATES>;

/// The state of equations of motion II.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct InertialState {
    /// Position of the centre of gravity \[m\].
    pub x: f64,
    /// Position of the centre of gravity, to the left of `x` \[m\].
    pub y: f64,
    /// Velocity of the centre of gravity along `x` [m/s].
    pub x_dot: f64,
    /// Velocity of the centre of gravity along `y` [m/s].
    pub y_dot: f64,
    /// Yaw angle \[rad\].
    pub psi: f64,
    /// Yaw rate [rad/s].
    pub psi_dot: f64,
}

impl InertialState {
    /// The inertial state of a state of equations of motion I: the velocity
    /// has size `v` and direction `psi - beta`.
    pub fn from_state(s: &State) -> Self {
        let (sin_course, cos_course) = libm::sincos(s.psi - s.beta);
        Self {
            x: s.x,
            y: s.y,
            x_dot: s.v * cos_course,
            y_dot: s.v * sin_course,
            psi: s.psi,
            psi_dot: s.w_z,
        }
    }

    /// The state of equations of motion I: `v = sqrt(x'^2 + y'^2)`,
    /// `beta = psi - arctan2(y', x')` wrapped to `(-pi, pi]`.
    pub fn to_state(&self) -> State {
        State {
            x: self.x,
            y: self.y,
            v: libm::hypot(self.x_dot, self.y_dot),
            beta: wrap_angle(self.psi - libm::atan2(self.y_dot, self.x_dot)),
            psi: self.psi,
            w_z: self.psi_dot,
        }
    }

    /// The state as the integrator's vector.
    pub fn to_vector(&self) -> InertialVector {
        InertialVector::new(
            self.x,
            self.y,
            self.x_dot,
            self.y_dot,
            self.psi,
            self.psi_dot,
        )
    }

    /// The state from the integrator's vector.
    pub fn from_vector(z: &InertialVector) -> Self {
        Self {
            x: z[0],
            y: z[1],
            x_dot: z[2],
            y_dot: z[3],
            psi: z[4],
            psi_dot: z[5],
        }
    }
}

/// The time derivative of the state of equations of motion II: the body-frame
/// accelerations turned by `psi` into the inertial frame, and the yaw
/// acceleration of equations of motion I.
pub fn inertial_derivatives(p: &Parameters, z: &InertialState, u: &Inputs) -> InertialState {
    let f = forces(p, &z.to_state(), u);
    let delta = u.delta.sine_cosine();
    let (a_x, a_y) = body_accelerations(p, &f, delta);
    let (sin_psi, cos_psi) = libm::sincos(z.psi);
    InertialState {
        x: z.x_dot,
        y: z.y_dot,
        x_dot: a_x * cos_psi - a_y * sin_psi,
        y_dot: a_x * sin_psi + a_y * cos_psi,
        psi: z.psi_dot,
        psi_dot: yaw_acceleration(p, &f, delta),
    }
}

/// `angle` wrapped to `(-pi, pi]`.
fn wrap_angle(angle: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let wrapped = (angle + PI).rem_euclid(TAU) - PI;
    if wrapped == -PI { PI } else { wrapped }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_state_survives_the_round_trip_through_the_inertial_form() {
        let s = State {
            x: 3.0,
            y: -2.0,
            v: 17.0,
            beta: -0.04,
            psi: 2.9,
            w_z: 0.3,
        };
        let back = InertialState::from_state(&s).to_state();
        for (got, want) in [
            (back.x, s.x),
            (back.y, s.y),
            (back.v, s.v),
            (back.beta, s.beta),
            (back.psi, s.psi),
            (back.w_z, s.w_z),
        ] {
            assert!(
                (got - want).abs() < 1e-14 * want.abs().max(1.0),
                "{got} vs {want}"
            );
        }
    }

    #[test]
    fn angles_wrap_into_the_half_open_interval() {
        use std::f64::consts::PI;
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert_eq!(wrap_angle(0.25), 0.25);
    }
}
