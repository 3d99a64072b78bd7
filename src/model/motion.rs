//! Equations of motion I, blended into the kinematic model at low speed, and
//! the outputs, from one evaluation of the forces.

use super::forces::{HeldInputs, forces_held};
use super::low_speed::{Motion, kinematic_derivatives};
use super::{Forces, Outputs, Parameters, Scalar, State};

/// The model evaluated at one point (parameters, state, inputs and mode):
/// the state derivative and the outputs, from one computation of the forces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation<T = f64> {
    /// The time derivative of the state.
    pub derivatives: State<T>,
    /// The outputs.
    pub outputs: Outputs<T>,
}

impl<T: Copy> Evaluation<T> {
    /// The evaluation with `f` applied to each of its numbers.
    pub(super) fn map<U>(&self, f: impl Fn(T) -> U) -> Evaluation<U> {
        Evaluation {
            derivatives: self.derivatives.map(&f),
            outputs: self.outputs.map(&f),
        }
    }
}

/// The model at state `s` with the inputs `held` in mode `motion`:
/// equations of motion I at and above `v_blend`, their blend with the
/// kinematic model below it (see `low_speed.rs`).
///
/// Below `v_blend` the tyre laws' lateral forces act with the weight of the
/// dynamic model, and the accelerations are those of the blended motion:
/// the centre of gravity moves with speed `v` along the course `psi - beta`,
/// so in the body frame `a_x = v'*cos(beta) + v*(w_z - beta')*sin(beta)` and
/// `a_y = -v'*sin(beta) + v*(w_z - beta')*cos(beta)`.
//
// Inlined into the integrator's stages, which read only the derivative, so
// that the compiler drops the outputs they do not need.
#[inline(always)]
pub fn evaluate<T: Scalar>(
    p: &Parameters,
    s: &State<T>,
    held: &HeldInputs<T>,
    motion: Motion,
) -> Evaluation<T> {
    let beta = s.beta.sine_cosine();
    let f = forces_held(p, held, s, beta);
    let weight = motion.weight(p, s.v);
    let (derivatives, (a_x, a_y)) = if weight.re() == 1.0 {
        let delta = (held.sin_delta, held.cos_delta);
        (
            dynamic_derivatives(p, held, s, &f, beta),
            body_accelerations(p, &f, delta),
        )
    } else {
        let d = blended_derivatives(p, held, s, &f, beta, motion, weight);
        let (sin_beta, cos_beta) = beta;
        let turning = s.v * (s.w_z - d.beta);
        (
            d,
            (
                d.v * cos_beta + turning * sin_beta,
                -d.v * sin_beta + turning * cos_beta,
            ),
        )
    };
    Evaluation {
        derivatives,
        outputs: Outputs {
            a_x,
            a_y,
            alpha_f: f.alpha_f,
            alpha_r: f.alpha_r,
            F_sf: weight * f.F_sf,
            F_sr: weight * f.F_sr,
            F_lf: f.F_lf,
            F_lr: f.F_lr,
            w_mot: f.w_mot,
            M_mot: f.M_mot,
            delta_w: held.inputs.delta * p.i_L,
        },
    }
}

/// The derivative below `v_blend`, where the dynamic model has the weight
/// `weight < 1` and the kinematic model the rest: the kinematic model alone
/// at rest.
fn blended_derivatives<T: Scalar>(
    p: &Parameters,
    held: &HeldInputs<T>,
    s: &State<T>,
    f: &Forces<T>,
    beta: (T, T),
    motion: Motion,
    weight: T,
) -> State<T> {
    let (v_dot, beta_dot, w_z_dot) = kinematic_derivatives(p, s, &held.inputs, f, motion);
    let (sin_course, cos_course) = (s.psi - s.beta).sine_cosine();
    let mut blended = State {
        x: s.v * cos_course,
        y: s.v * sin_course,
        v: v_dot,
        beta: beta_dot,
        psi: s.w_z,
        w_z: w_z_dot,
    };
    if weight.re() > 0.0 {
        let dynamic = dynamic_derivatives(p, held, s, f, beta);
        let blend =
            |dynamic: T, kinematic: T| weight * dynamic + (T::from(1.0) - weight) * kinematic;
        blended.v = blend(dynamic.v, v_dot);
        blended.beta = blend(dynamic.beta, beta_dot);
        blended.w_z = blend(dynamic.w_z, w_z_dot);
    }
    blended
}

/// Equations of motion I of `docs/model.md`, the dynamic single track model
/// with tyre slip, for `v > 0`. The sine and cosine of
/// `delta + beta` come from those of `delta` and `beta` by the addition
/// theorems, which saves two transcendental functions per evaluation.
fn dynamic_derivatives<T: Scalar>(
    p: &Parameters,
    held: &HeldInputs<T>,
    s: &State<T>,
    f: &Forces<T>,
    (sin_beta, cos_beta): (T, T),
) -> State<T> {
    let (sin_delta, cos_delta) = (held.sin_delta, held.cos_delta);
    let sin_delta_beta = sin_delta * cos_beta + cos_delta * sin_beta;
    let cos_delta_beta = cos_delta * cos_beta - sin_delta * sin_beta;
    let (sin_course, cos_course) = (s.psi - s.beta).sine_cosine();

    let rear_longitudinal = f.F_lr - f.F_Ax;
    let rear_lateral = f.F_sr - f.F_Ay;

    let v_dot = (rear_longitudinal * cos_beta + f.F_lf * cos_delta_beta
        - rear_lateral * sin_beta
        - f.F_sf * sin_delta_beta)
        / p.m;
    let beta_dot = s.w_z
        - (rear_longitudinal * sin_beta
            + f.F_lf * sin_delta_beta
            + rear_lateral * cos_beta
            + f.F_sf * cos_delta_beta)
            .divided_by(s.v * p.m);

    State {
        x: s.v * cos_course,
        y: s.v * sin_course,
        v: v_dot,
        beta: beta_dot,
        psi: s.w_z,
        w_z: yaw_acceleration(p, f, (sin_delta, cos_delta)),
    }
}

/// `w_z' = psi'' = [F_sf*l_f*cos(delta) - F_sr*l_r - F_Ay*e_SP + F_lf*l_f*sin(delta)] / I_zz`,
/// the same in both forms of the equations of motion; `delta` is given by
/// its sine and cosine.
pub fn yaw_acceleration<T: Scalar>(
    p: &Parameters,
    f: &Forces<T>,
    (sin_delta, cos_delta): (T, T),
) -> T {
    (f.F_sf * p.l_f * cos_delta - f.F_sr * p.l_r - f.F_Ay * p.e_SP + f.F_lf * p.l_f * sin_delta)
        / p.I_zz
}

/// Body-frame accelerations of the centre of gravity (`docs/model.md`, "Equations of
/// motion II"): `a_x = (F_lr - F_Ax + F_lf*cos(delta) - F_sf*sin(delta)) / m`,
/// `a_y = (F_sr - F_Ay + F_lf*sin(delta) + F_sf*cos(delta)) / m`; `delta` is
/// given by its sine and cosine.
pub fn body_accelerations<T: Scalar>(
    p: &Parameters,
    f: &Forces<T>,
    (sin_delta, cos_delta): (T, T),
) -> (T, T) {
    let a_x = (f.F_lr - f.F_Ax + f.F_lf * cos_delta - f.F_sf * sin_delta) / p.m;
    let a_y = (f.F_sr - f.F_Ay + f.F_lf * sin_delta + f.F_sf * cos_delta) / p.m;
    (a_x, a_y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Inputs, TyreModel};

    /// The model at `s` with inputs `u` in mode `motion`.
    fn at(p: &Parameters, s: &State, u: &Inputs, motion: Motion) -> Evaluation {
        evaluate(p, s, &HeldInputs::new(p, u), motion)
    }

    /// The mirror image of a state in the x axis.
    fn mirrored(s: &State) -> State {
        State {
            y: -s.y,
            beta: -s.beta,
            psi: -s.psi,
            w_z: -s.w_z,
            ..*s
        }
    }

    #[test]
    fn steering_right_is_the_mirror_image_of_steering_left() {
        for tyre_model in [TyreModel::AT, TyreModel::Pacejka] {
            let p = Parameters {
                tyreModel: tyre_model,
                ..Parameters::default()
            };
            let s = State {
                x: 3.0,
                y: 2.0,
                v: 22.0,
                beta: 0.03,
                psi: 0.4,
                w_z: 0.2,
            };
            let u = Inputs {
                delta: 0.04,
                F_B: 300.0,
                phi: 0.5,
                v_wind: 4.0,
                gear: 3,
            };
            let left = at(&p, &s, &u, Motion::Rolling).derivatives;
            let right = at(
                &p,
                &mirrored(&s),
                &Inputs {
                    delta: -0.04,
                    v_wind: -4.0,
                    ..u
                },
                Motion::Rolling,
            )
            .derivatives;
            let expected = mirrored(&left);
            for (got, want) in [
                (right.x, expected.x),
                (right.y, expected.y),
                (right.v, expected.v),
                (right.beta, expected.beta),
                (right.psi, expected.psi),
                (right.w_z, expected.w_z),
            ] {
                assert!(
                    (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                    "{got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn straight_coasting_decelerates_by_drag_rolling_resistance_and_engine_drag() {
        let p = Parameters::default();
        let s = State {
            v: 20.0,
            ..State::default()
        };
        let u = Inputs {
            gear: 3,
            ..Inputs::default()
        };
        // docs/model.md by hand: engine speed 20*1.33*3.91/0.302, torque f3 at phi = 0.
        let w = 20.0 * 1.33 * 3.91 / 0.302;
        let wheel_force = 1.33 * 3.91 * (-34.9 - 0.04775 * w) / 0.302;
        let f_r = 0.009 + 0.002 * 0.72 + 0.0003 * 0.72f64.powi(4);
        let rolling = f_r * 1239.0 * 9.81;
        let drag = 0.5 * 0.3 * 1.249512 * 1.4378946874 * 400.0;
        let expected = (wheel_force - rolling - drag) / 1239.0;
        let evaluation = at(&p, &s, &u, Motion::of(&p, &s, &u));
        let got = evaluation.derivatives.v;
        assert!((got - expected).abs() < 1e-12, "{got} vs {expected}");
        assert_eq!(evaluation.outputs.a_x, got);
    }

    #[test]
    fn no_admissible_state_and_input_gives_a_nan_or_an_infinity() {
        let speeds = [
            0.0, 1e-300, 1e-12, 1e-6, 0.01, 0.5, 0.999_999, 1.0, 1.000_001, 5.0, 30.0, 70.0,
        ];
        let mut evaluations = 0;
        for tyre_model in [TyreModel::AT, TyreModel::Pacejka] {
            let p = Parameters {
                tyreModel: tyre_model,
                ..Parameters::default()
            };
            for v in speeds {
                for beta in [-1.0, -0.3, 0.0, 0.3, 1.0] {
                    for w_z in [-3.0, 0.0, 3.0] {
                        let s = State {
                            v,
                            beta,
                            w_z,
                            ..State::default()
                        };
                        for u in admissible_inputs() {
                            let motion = Motion::of(&p, &s, &u);
                            let Evaluation {
                                derivatives: d,
                                outputs: o,
                            } = at(&p, &s, &u, motion);
                            let values = [d.x, d.y, d.v, d.beta, d.psi, d.w_z, o.a_x, o.a_y];
                            let forces = [o.alpha_f, o.alpha_r, o.F_sf, o.F_sr, o.F_lf, o.F_lr];
                            assert!(
                                values.iter().chain(&forces).all(|x| x.is_finite()),
                                "{s:?} {u:?} {motion:?}: {d:?} {o:?}"
                            );
                            if motion == Motion::Stopped {
                                assert_eq!((d.x, d.y, d.v), (0.0, 0.0, 0.0));
                            }
                            evaluations += 1;
                        }
                    }
                }
            }
        }
        assert_eq!(evaluations, 2 * 12 * 5 * 3 * 72);
    }

    /// Every corner of the admissible inputs, and their middles.
    fn admissible_inputs() -> impl Iterator<Item = Inputs> {
        let mut all = Vec::new();
        for delta in [-0.5, 0.0, 0.5] {
            for brake in [0.0, 15000.0] {
                for phi in [0.0, 1.0] {
                    for v_wind in [-40.0, 0.0, 40.0] {
                        for gear in [1, 5] {
                            all.push(Inputs {
                                delta,
                                F_B: brake,
                                phi,
                                v_wind,
                                gear,
                            });
                        }
                    }
                }
            }
        }
        all.into_iter()
    }

    #[test]
    fn the_derivative_is_continuous_in_the_speed_at_v_blend_and_at_rest() {
        let p = Parameters::default();
        let u = Inputs {
            delta: 0.2,
            phi: 0.6,
            gear: 1,
            ..Inputs::default()
        };
        let at = |v: f64| {
            let s = State {
                v,
                beta: -0.08,
                w_z: 0.05 * v,
                ..State::default()
            };
            at(&p, &s, &u, Motion::Rolling).derivatives
        };
        for (v, below) in [(p.v_blend, p.v_blend * (1.0 - 1e-9)), (1e-9, 0.0)] {
            let (a, b) = (at(v), at(below));
            for (x, y) in [(a.v, b.v), (a.beta, b.beta), (a.w_z, b.w_z)] {
                assert!(
                    (x - y).abs() < 1e-6 * x.abs().max(1.0),
                    "at {v}: {x} vs {y}"
                );
            }
        }
    }
}
