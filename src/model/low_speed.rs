//! Standstill and low speed (`docs/model.md`, "Beyond the note"): the blend into
//! the kinematic single track model below `v_blend`, and the two longitudinal
//! modes, rolling and stopped.
//!
//! The dynamic model's equations (equations of motion I) divide by `v`.
//! Their limit for `v -> 0` is the kinematic model, in which neither axle
//! slips: `alpha_f = alpha_r = 0` gives `beta = -arctan(l_r*tan(delta)/(l_f+l_r))`
//! and `w_z = v*cos(beta)*tan(delta)/(l_f+l_r)`. Below `v_blend` the
//! derivative is `lambda*(dynamic) + (1 - lambda)*(kinematic)` with the weight
//! `lambda = s^2*(3 - 2*s)`, `s = v/v_blend`, which is 1 at and above `v_blend`
//! (the dynamic model exactly), 0 at rest, and continuously differentiable
//! in `v` everywhere. The kinematic part draws `beta` and `w_z` to the
//! kinematic values at the rate the dynamic model's lateral dynamics have at
//! `v_blend`, `(c_f + c_r)/(m*v_blend)` with the axles' cornering
//! stiffnesses, instead of their rate `(c_f + c_r)/(m*v)`, which grows
//! without bound as the car stops.
//!
//! Brakes, rolling resistance and engine drag are friction: while the car
//! rolls they act against the motion; at rest they hold it, up to their size.
//! So the car is in one of two [`Motion`]s. It stops where `v` reaches 0, and
//! it pulls away when the force along its direction of travel at rest,
//! [`rest_acceleration`], becomes positive; the integrator finds both events.

use super::{Forces, Inputs, Parameters, Scalar, State, TyreModel};

/// The longitudinal mode of the car.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motion {
    /// Moving (`v > 0`), or at rest with a net force that pulls it away.
    Rolling,
    /// At rest (`v = 0`), held there by brakes, rolling resistance and engine drag.
    Stopped,
}

impl Motion {
    /// The weight of the dynamic model in this mode at speed `v`:
    /// [`dynamic_weight`] while rolling, 0 while stopped.
    pub fn weight<T: Scalar>(self, p: &Parameters, v: T) -> T {
        match self {
            Self::Rolling => dynamic_weight(p, v),
            Self::Stopped => T::from(0.0),
        }
    }

    /// The mode of a car in state `s` with inputs `u`.
    pub fn of<T: Scalar>(p: &Parameters, s: &State<T>, u: &Inputs<T>) -> Self {
        if s.v.re() > 0.0 || rest_acceleration(p, s, u).re() > 0.0 {
            Self::Rolling
        } else {
            Self::Stopped
        }
    }
}

/// The weight `lambda` of the dynamic model at speed `v`:
/// `s^2*(3 - 2*s)` with `s = clamp(v/v_blend, 0, 1)`.
pub fn dynamic_weight<T: Scalar>(p: &Parameters, v: T) -> T {
    // Above v_blend, v/v_blend >= 1 is clamped to 1, and the weight is 1
    // with a derivative of 0: the dynamic model, without the arithmetic.
    if v.re() > p.v_blend {
        return T::from(1.0);
    }
    let s = (v / p.v_blend).clamped(0.0, 1.0);
    s * s * (T::from(3.0) - s * 2.0)
}

/// The kinematic model's side slip angle `-arctan(l_r*tan(delta)/(l_f+l_r))`
/// and its cosine, `1/sqrt(1 + (l_r*tan(delta)/(l_f+l_r))^2)`.
pub fn kinematic_side_slip<T: Scalar>(p: &Parameters, delta: T) -> (T, T) {
    let ratio = delta.tangent() * p.l_r / p.wheel_base();
    (
        -ratio.arctangent(),
        ratio.fused_mul_add(ratio, T::from(1.0)).sqrt().recip(),
    )
}

/// The rate [1/s] at which the kinematic part draws `beta` and `w_z` to their
/// kinematic values: `(c_f + c_r)/(m*v_blend)`, with the cornering stiffness
/// `c = B*C*D` (Pacejka) or `cAT1*cAT2` (AT) of each axle.
pub fn kinematic_rate(p: &Parameters) -> f64 {
    let stiffness = match p.tyreModel {
        TyreModel::Pacejka => p.B_f * p.C_f * p.D_f + p.B_r * p.C_r * p.D_r,
        TyreModel::AT => p.cAT1_f * p.cAT2_f + p.cAT1_r * p.cAT2_r,
    };
    stiffness / (p.m * p.v_blend)
}

/// The acceleration along the direction of travel from every force but the
/// tyres' lateral ones, which the kinematic model replaces by its constraint:
/// `[(F_lr - F_Ax)*cos(beta) + F_lf*cos(delta + beta) + F_Ay*sin(beta)] / m`.
pub fn kinematic_acceleration<T: Scalar>(
    p: &Parameters,
    s: &State<T>,
    u: &Inputs<T>,
    f: &Forces<T>,
) -> T {
    let (sin_beta, cos_beta) = s.beta.sine_cosine();
    ((f.F_lr - f.F_Ax) * cos_beta + f.F_lf * (u.delta + s.beta).cosine() + f.F_Ay * sin_beta) / p.m
}

/// [`kinematic_acceleration`] of the car at rest in state `s`: positive when
/// the drive overcomes brakes, rolling resistance and engine drag.
pub fn rest_acceleration<T: Scalar>(p: &Parameters, s: &State<T>, u: &Inputs<T>) -> T {
    let at_rest = State {
        v: T::from(0.0),
        ..*s
    };
    kinematic_acceleration(p, &at_rest, u, &super::forces(p, &at_rest, u))
}

/// The kinematic part of `(v', beta', w_z')` for mode `motion`.
pub fn kinematic_derivatives<T: Scalar>(
    p: &Parameters,
    s: &State<T>,
    u: &Inputs<T>,
    f: &Forces<T>,
    motion: Motion,
) -> (T, T, T) {
    let v_dot = match motion {
        Motion::Rolling => kinematic_acceleration(p, s, u, f),
        Motion::Stopped => T::from(0.0),
    };
    let (beta_kinematic, cos_beta_kinematic) = kinematic_side_slip(p, u.delta);
    // w_z = v*cos(beta)*tan(delta)/(l_f+l_r), and its derivative at constant delta.
    let curvature = cos_beta_kinematic * u.delta.tangent() / p.wheel_base();
    let rate = kinematic_rate(p);
    let beta_dot = (beta_kinematic - s.beta) * rate;
    let w_z_dot = v_dot * curvature + (s.v * curvature - s.w_z) * rate;
    (v_dot, beta_dot, w_z_dot)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_weight_is_one_from_v_blend_on_zero_at_rest_and_smooth_between() {
        let p = Parameters::default();
        assert_eq!(dynamic_weight(&p, 0.0), 0.0);
        assert_eq!(dynamic_weight(&p, p.v_blend), 1.0);
        assert_eq!(dynamic_weight(&p, 30.0), 1.0);
        assert_eq!(dynamic_weight(&p, 0.5 * p.v_blend), 0.5);
        // The slope is 0 at both ends, so the weight joins its constants smoothly.
        let h = 1e-6 * p.v_blend;
        assert!(dynamic_weight(&p, h) < 1e-11);
        assert!(1.0 - dynamic_weight(&p, p.v_blend - h) < 1e-11);
    }

    #[test]
    fn on_the_kinematic_model_neither_axle_slips() {
        let p = Parameters::default();
        for delta in [-0.5, -0.1, 0.02, 0.3, 0.5] {
            let (beta, cos_beta) = kinematic_side_slip(&p, delta);
            assert!((cos_beta - libm::cos(beta)).abs() < 1e-15);
            let v = 3.0;
            let s = State {
                v,
                beta,
                w_z: v * cos_beta * libm::tan(delta) / p.wheel_base(),
                ..State::default()
            };
            let (alpha_f, alpha_r) = super::super::slip_angles(&p, &s, delta);
            assert!(
                alpha_f.abs() < 1e-15 && alpha_r.abs() < 1e-15,
                "{alpha_f} {alpha_r}"
            );
        }
    }

    #[test]
    fn a_braked_car_at_rest_is_stopped_and_throttle_pulls_it_away() {
        let p = Parameters::default();
        let rest = State {
            v: 0.0,
            ..State::default()
        };
        let parked = Inputs {
            gear: 1,
            ..Inputs::default()
        };
        assert_eq!(Motion::of(&p, &rest, &parked), Motion::Stopped);
        let throttle = Inputs { phi: 1.0, ..parked };
        assert_eq!(Motion::of(&p, &rest, &throttle), Motion::Rolling);
        let braked = Inputs {
            F_B: 8000.0,
            ..throttle
        };
        assert_eq!(Motion::of(&p, &rest, &braked), Motion::Stopped);
    }
}
