//! Exact directional derivatives of the model by forward-mode automatic
//! differentiation: one evaluation on dual numbers ([`Dual64`]) whose
//! derivative parts are seeded with a direction in the state and the
//! continuous inputs gives the Jacobians of the state derivative and of the
//! outputs times that direction, with no step size to choose.
//!
//! The mode and the gear are discrete and are not differentiated. Where the
//! model branches on a value (at rest, tail first, the engine at idle, the
//! blend's ends), the derivative is that of the branch the point lies in.

use num_dual::Dual64;

use super::forces::{Heading, HeldInputs};
use super::low_speed::Motion;
use super::motion::{Evaluation, evaluate};
use super::{Inputs, Parameters, State};

/// The model's evaluation at one point and its directional derivative along
/// one direction `(ds, du)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tangent {
    /// The evaluation on `f64`, [`evaluate`], bit for bit.
    pub value: Evaluation,
    /// The Jacobians of the state derivative and of the outputs times `(ds, du)`.
    pub directional: Evaluation,
}

/// [`evaluate`] at `(p, s, u)` in mode `motion`, with the heading held at
/// `heading` if that is given (see [`HeldInputs::heading`]), and its
/// directional derivative along the change `ds` of the state and `du` of
/// the inputs (`du.gear` is ignored), in one forward pass on dual numbers.
pub fn tangent(
    p: &Parameters,
    s: &State,
    u: &Inputs,
    (motion, heading): (Motion, Option<Heading>),
    ds: &State,
    du: &Inputs,
) -> Tangent {
    let s = s.zip(ds, Dual64::new);
    let u = u.zip(du, Dual64::new);
    let held = HeldInputs::new(p, &u).with_heading(heading);
    let evaluation = evaluate(p, &s, &held, motion);
    Tangent {
        value: evaluation.map(|x| x.re),
        directional: evaluation.map(|x| x.eps),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interface::{Role, VARIABLES, Variable};
    use crate::model::TyreModel;

    /// The `f64` model at `s` with inputs `u` in mode `motion`.
    fn model(p: &Parameters, s: &State, u: &Inputs, motion: Motion) -> Evaluation {
        evaluate(p, s, &HeldInputs::new(p, u), motion)
    }

    /// The differentiated variables, in the order of a [`Point`]'s array:
    /// the state, then the continuous inputs.
    const NAMES: [&str; 10] = [
        "x", "y", "v", "beta", "psi", "w_z", "delta", "F_B", "phi", "v_wind",
    ];

    /// One operating point: the state and the continuous inputs as one
    /// array in the order of [`NAMES`], the gear and the mode.
    #[derive(Clone, Copy, Debug)]
    struct Point {
        name: &'static str,
        values: [f64; 10],
        gear: i32,
        motion: Motion,
        /// The weights of the mixed direction's components.
        mixed: [f64; 10],
    }

    /// A mixed direction that moves every variable at once.
    const MIXED: [f64; 10] = [0.3, -0.2, 0.7, 0.5, -0.4, 0.6, -0.8, 0.9, 0.35, -0.45];

    /// [`MIXED`] without a change of speed, for a car at rest: off `v = 0`
    /// together with `beta`, `w_z` or `delta`, the slip angles jump from the
    /// at-rest 0 to values of order 1 (their ratio of the contact
    /// velocities), a discontinuity no finite difference resolves.
    const MIXED_AT_REST: [f64; 10] = [0.3, -0.2, 0.0, 0.5, -0.4, 0.6, -0.8, 0.9, 0.35, -0.45];

    fn points(p: &Parameters) -> Vec<Point> {
        let point = |name, values, gear, motion| Point {
            name,
            values,
            gear,
            motion,
            mixed: MIXED,
        };
        let v_blend = p.v_blend;
        vec![
            // x, y, v, beta, psi, w_z, delta, F_B, phi, v_wind
            //
            // Straight ahead no contact point moves sideways: the slip
            // angles' case of exactly 0 across, which must still carry
            // their derivatives.
            point(
                "cruising at 20 m/s",
                [10.0, -3.0, 20.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.2, 0.0],
                4,
                Motion::Rolling,
            ),
            point(
                "cornering at 30 m/s",
                [50.0, 20.0, 30.0, 0.05, 0.8, 0.3, 0.04, 0.0, 0.5, 3.0],
                4,
                Motion::Rolling,
            ),
            point(
                "braking",
                [0.0, 0.0, 15.0, 0.01, -0.3, 0.05, 0.02, 9000.0, 0.0, -2.0],
                3,
                Motion::Rolling,
            ),
            point(
                "full throttle in gear 1 at 5 m/s",
                [0.0, 0.0, 5.0, -0.02, 0.0, 0.1, 0.05, 0.0, 1.0, 0.0],
                1,
                Motion::Rolling,
            ),
            point(
                "spinning, tail first",
                [0.0, 0.0, 20.0, 2.5, 1.0, 1.0, 0.1, 2000.0, 0.3, 1.0],
                2,
                Motion::Rolling,
            ),
            point(
                "steering below v_blend",
                [0.0, 0.0, 0.9 * v_blend, -0.05, 0.2, 0.1, 0.2, 0.0, 0.4, 0.0],
                1,
                Motion::Rolling,
            ),
            point(
                "steering above v_blend",
                [0.0, 0.0, 1.1 * v_blend, -0.05, 0.2, 0.1, 0.2, 0.0, 0.4, 0.0],
                1,
                Motion::Rolling,
            ),
            // Straight, so that along v every slip angle stays 0 on both
            // sides of rest (with steering, alpha_f jumps from -delta to
            // delta through its at-rest 0).
            Point {
                mixed: MIXED_AT_REST,
                ..point(
                    "stopped, braked",
                    [5.0, 1.0, 0.0, 0.0, 0.3, 0.0, 0.0, 5000.0, 0.1, 0.0],
                    1,
                    Motion::Stopped,
                )
            },
        ]
    }

    #[allow(non_snake_case)]
    fn split(values: &[f64; 10], gear: i32) -> (State, Inputs) {
        let [x, y, v, beta, psi, w_z, delta, F_B, phi, v_wind] = *values;
        let state = State {
            x,
            y,
            v,
            beta,
            psi,
            w_z,
        };
        let inputs = Inputs {
            delta,
            F_B,
            phi,
            v_wind,
            gear,
        };
        (state, inputs)
    }

    /// The state derivative and the outputs as one named list, those of the
    /// model description in the order of its value references.
    fn quantities(e: &Evaluation) -> Vec<(&'static str, f64)> {
        let value = |v: &Variable| match v.role {
            Role::Derivative => e.derivatives.derivative(v.value_reference),
            Role::Output => e.outputs.real(v.value_reference),
            _ => None,
        };
        VARIABLES
            .iter()
            .filter(|v| matches!(v.role, Role::Derivative | Role::Output))
            .map(|v| {
                (
                    v.name,
                    value(v).expect("every output and derivative has a value"),
                )
            })
            .collect()
    }

    /// The f64 model at `values`: state derivative and outputs.
    fn model_at(p: &Parameters, point: &Point, values: &[f64; 10]) -> Vec<(&'static str, f64)> {
        let (s, u) = split(values, point.gear);
        quantities(&model(p, &s, &u, point.motion))
    }

    /// The automatic derivative along `direction`.
    fn ad(p: &Parameters, point: &Point, direction: &[f64; 10]) -> Vec<(&'static str, f64)> {
        let (s, u) = split(&point.values, point.gear);
        let (ds, du) = split(direction, 0);
        quantities(&tangent(p, &s, &u, (point.motion, None), &ds, &du).directional)
    }

    /// The directions at a point: each variable alone, and the mixed one.
    /// Each component is scaled by `max(|value|, 1)`, the variable's size,
    /// so that the finite difference's step `STEP` along it is a relative
    /// step of `1e-6` for a large variable and an absolute one for a small
    /// one, such as an angle near 0.
    fn directions(point: &Point) -> Vec<(String, [f64; 10])> {
        let scale = point.values.map(|x| x.abs().max(1.0));
        let mut all: Vec<_> = (0..10)
            .map(|i| {
                let mut d = [0.0; 10];
                d[i] = scale[i];
                (NAMES[i].to_owned(), d)
            })
            .collect();
        let mixed = std::array::from_fn(|i| point.mixed[i] * scale[i]);
        all.push(("mixed".to_owned(), mixed));
        all
    }

    /// The step of the central finite differences along a scaled direction:
    /// small enough that the truncation error, of order `STEP^2` times the
    /// third derivative, is near 1e-12, large enough that the rounding error,
    /// about `1e-16 * |f| / STEP`, is near 1e-10 of the quantity's size.
    const STEP: f64 = 1e-6;

    fn central_difference(
        p: &Parameters,
        point: &Point,
        direction: &[f64; 10],
    ) -> Vec<(&'static str, f64)> {
        let at = |t: f64| {
            model_at(
                p,
                point,
                &std::array::from_fn(|i| point.values[i] + t * direction[i]),
            )
        };
        let (ahead, behind) = (at(STEP), at(-STEP));
        ahead
            .iter()
            .zip(&behind)
            .map(|(&(name, ahead), &(_, behind))| (name, (ahead - behind) / (2.0 * STEP)))
            .collect()
    }

    fn tyre_models() -> [Parameters; 2] {
        [TyreModel::AT, TyreModel::Pacejka].map(|tyre_model| Parameters {
            tyreModel: tyre_model,
            ..Parameters::default()
        })
    }

    /// The largest relative error of the automatic derivatives against
    /// central finite differences over every point and direction, for `p`.
    ///
    /// An error counts relative to the larger of the derivative and the
    /// quantity's own size (at least 1): along a direction that hardly
    /// changes a quantity, the finite difference cannot resolve less than
    /// its rounding error, a fixed fraction of the quantity itself.
    fn largest_error_against_finite_differences(p: &Parameters) -> f64 {
        let mut largest = 0.0f64;
        for point in points(p) {
            let values = model_at(p, &point, &point.values);
            for (name, direction) in directions(&point) {
                let automatic = ad(p, &point, &direction);
                let finite = central_difference(p, &point, &direction);
                for ((&(quantity, ad), &(_, fd)), &(_, value)) in
                    automatic.iter().zip(&finite).zip(&values)
                {
                    let scale = value.abs().max(1.0);
                    let error = (ad - fd).abs() / ad.abs().max(scale);
                    assert!(
                        error <= 1e-6,
                        "{:?}, {}: d{quantity} along {name}: automatic {ad}, finite {fd}",
                        p.tyreModel,
                        point.name,
                    );
                    largest = largest.max(error);
                }
            }
        }
        largest
    }

    #[test]
    fn directional_derivatives_agree_with_central_finite_differences() {
        for p in tyre_models() {
            let largest = largest_error_against_finite_differences(&p);
            println!(
                "{:?}: largest relative error against finite differences {largest:.2e}",
                p.tyreModel
            );
        }
    }

    #[test]
    fn directional_derivatives_are_linear_in_the_direction() {
        for p in tyre_models() {
            for point in points(&p) {
                let all = directions(&point);
                let (a, b) = (&all[3].1, &all[10].1); // beta alone, and the mixed one
                let combinations: [(f64, [f64; 10]); 2] = [
                    (1.0, std::array::from_fn(|i| a[i] + b[i])),
                    (-2.5, std::array::from_fn(|i| a[i] - 2.5 * b[i])),
                ];
                let (ja, jb) = (ad(&p, &point, a), ad(&p, &point, b));
                for (factor, combination) in combinations {
                    let got = ad(&p, &point, &combination);
                    for ((&(quantity, a), &(_, b)), &(_, got)) in ja.iter().zip(&jb).zip(&got) {
                        let expected = a + factor * b;
                        let size = a.abs() + (factor * b).abs();
                        assert!(
                            (got - expected).abs() <= 1e-12 * size,
                            "{}: d{quantity} along a {factor:+} b: {got} vs {expected}",
                            point.name,
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_values_of_the_tangent_are_the_f64_model_bit_for_bit() {
        for p in tyre_models() {
            for point in points(&p) {
                let (s, u) = split(&point.values, point.gear);
                let expected = model(&p, &s, &u, point.motion).map(f64::to_bits);
                for (name, direction) in directions(&point) {
                    let (ds, du) = split(&direction, 0);
                    let t = tangent(&p, &s, &u, (point.motion, None), &ds, &du);
                    assert_eq!(
                        t.value.map(f64::to_bits),
                        expected,
                        "{}, along {name}",
                        point.name
                    );
                }
            }
        }
    }

    #[test]
    fn a_gear_change_in_the_direction_is_ignored() {
        let p = Parameters::default();
        let point = points(&p)[3];
        let (s, u) = split(&point.values, point.gear);
        let (ds, du) = split(&directions(&point)[10].1, 0);
        let shifted = Inputs { gear: 5, ..du };
        assert_eq!(
            tangent(&p, &s, &u, (point.motion, None), &ds, &du),
            tangent(&p, &s, &u, (point.motion, None), &ds, &shifted)
        );
    }
}
