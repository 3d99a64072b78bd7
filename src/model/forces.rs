//! The forces on the car, one small function each, with `docs/model.md`'s formulas.

use super::{Inputs, Parameters, Scalar, State, TyreModel};

/// Every force and intermediate quantity of one evaluation of the model.
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Forces<T = f64> {
    /// Front slip angle \[rad\].
    pub alpha_f: T,
    /// Rear slip angle \[rad\].
    pub alpha_r: T,
    /// Front lateral tyre force \[N\].
    pub F_sf: T,
    /// Rear lateral tyre force \[N\].
    pub F_sr: T,
    /// Front longitudinal tyre force \[N\] (Gerdts's `F_uv`).
    pub F_lf: T,
    /// Rear longitudinal tyre force \[N\] (Gerdts's `F_uh`).
    pub F_lr: T,
    /// Longitudinal air resistance \[N\].
    pub F_Ax: T,
    /// Lateral air force from side wind \[N\].
    pub F_Ay: T,
    /// Engine speed at which the torque is evaluated [rad/s].
    pub w_mot: T,
    /// Engine torque [N m].
    pub M_mot: T,
}

/// The inputs, held constant over a communication step, with everything that
/// follows from them and the parameters alone: computed once per step rather
/// than at each of the integrator's stages (the exponential of the pedal
/// weight, the sine and cosine of the steering angle, the brake distribution,
/// the axle loads, the side wind force).
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeldInputs<T = f64> {
    /// The inputs themselves.
    pub inputs: Inputs<T>,
    /// `sin(delta)`.
    pub sin_delta: T,
    /// `cos(delta)`.
    pub cos_delta: T,
    /// The pedal weight `f1(phi)`.
    pub f1: T,
    /// The gear ratio `i_g(mu)`.
    pub i_g: f64,
    /// The overall ratio from the engine to the rear wheels, `i_g(mu)*i_t`.
    pub i_g_i_t: f64,
    /// The factor `1/2 * c_w * rho * A` of the air drag \[kg/m\].
    pub drag_factor: f64,
    /// Front brake force, 2/3 of `F_B` \[N\].
    pub F_Bf: T,
    /// Rear brake force, 1/3 of `F_B` \[N\].
    pub F_Br: T,
    /// Static front axle load \[N\].
    pub F_zf: f64,
    /// Static rear axle load \[N\].
    pub F_zr: f64,
    /// Lateral air force from side wind \[N\].
    pub F_Ay: T,
    /// Whether the car counts as moving forwards or tail first, if that is
    /// held (Model Exchange's discrete state); `None` decides it at each
    /// evaluation from the side slip angle.
    pub heading: Option<Heading>,
}

/// Which way the car moves along its own axis: what decides the direction
/// of the friction forces and whether the engine drives (see [`forces`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Heading {
    /// `cos(beta) > 0`: the case `docs/model.md`'s formulas are written for.
    Forwards,
    /// `cos(beta) <= 0`: a spinning car sliding tail first.
    TailFirst,
}

impl Heading {
    /// The heading of a car with side slip angle `beta`, held between the
    /// events of Model Exchange whose indicator is `cos(beta)`: tail first
    /// from where it reaches 0. (Decided at each evaluation, the forces take
    /// `cos(beta) = 0` as forwards; no `f64` angle has a cosine of exactly 0.)
    pub fn of(beta: f64) -> Self {
        if libm::cos(beta) > 0.0 {
            Heading::Forwards
        } else {
            Heading::TailFirst
        }
    }
}

impl<T: Scalar> HeldInputs<T> {
    /// What `u` fixes for the vehicle `p`.
    pub fn new(p: &Parameters, u: &Inputs<T>) -> Self {
        Self::with_transcendentals(p, u, u.delta.sine_cosine(), pedal_weight(u.phi))
    }

    /// What `u` fixes for the vehicle `p`, given the sine and cosine of its
    /// steering angle and its pedal weight, the transcendental functions of
    /// the inputs.
    #[allow(non_snake_case)]
    fn with_transcendentals(
        p: &Parameters,
        u: &Inputs<T>,
        (sin_delta, cos_delta): (T, T),
        f1: T,
    ) -> Self {
        let (F_zf, F_zr) = axle_loads(p);
        let i_g = p.gear_ratio(u.gear);
        Self {
            inputs: *u,
            sin_delta,
            cos_delta,
            f1,
            i_g,
            i_g_i_t: i_g * p.i_t,
            drag_factor: drag_factor(p),
            // Brake force distribution: 2/3 front, 1/3 rear.
            F_Bf: u.F_B * (2.0 / 3.0),
            F_Br: u.F_B * (1.0 / 3.0),
            F_zf,
            F_zr,
            F_Ay: side_wind_force(p, u.v_wind),
            heading: None,
        }
    }

    /// The same, with the heading held at `heading`.
    pub fn with_heading(self, heading: Option<Heading>) -> Self {
        Self { heading, ..self }
    }
}

impl HeldInputs {
    /// What `u` fixes for the vehicle `p`, these being what fixed
    /// `self.inputs`: [`HeldInputs::new`] to the bit, with the sine and
    /// cosine of the steering angle and the pedal weight of `self` where
    /// their input is the same bits (a steering angle of -0.0 has a sine of
    /// -0.0). A driver changes one or two inputs between steps.
    pub fn updated(&self, p: &Parameters, u: &Inputs) -> Self {
        let before = &self.inputs;
        let steering = if u.delta.to_bits() == before.delta.to_bits() {
            (self.sin_delta, self.cos_delta)
        } else {
            u.delta.sine_cosine()
        };
        let f1 = if u.phi.to_bits() == before.phi.to_bits() {
            self.f1
        } else {
            pedal_weight(u.phi)
        };
        Self::with_transcendentals(p, u, steering, f1).with_heading(self.heading)
    }
}

/// All forces for one state and set of inputs: `docs/model.md`'s formulas
/// while the car and its front wheel roll forwards. Sliding tail first,
/// brakes, rolling resistance and air drag still act against the motion and
/// no drive reaches the rear wheels (the clutch slips); friction follows
/// the car's axis, not each wheel's, which would chatter with a braked front
/// wheel turned across a slowly sliding car.
pub fn forces<T: Scalar>(p: &Parameters, s: &State<T>, u: &Inputs<T>) -> Forces<T> {
    forces_held(p, &HeldInputs::new(p, u), s, s.beta.sine_cosine())
}

/// [`forces`] with the inputs' share computed already, and `sin(beta)`,
/// `cos(beta)`, which the equations of motion use again.
#[allow(non_snake_case)]
pub(super) fn forces_held<T: Scalar>(
    p: &Parameters,
    held: &HeldInputs<T>,
    s: &State<T>,
    (sin_beta, cos_beta): (T, T),
) -> Forces<T> {
    let contact = contact_velocities(
        p,
        s,
        (sin_beta, cos_beta),
        (held.sin_delta, held.cos_delta),
        held.heading,
    );
    let (alpha_f, alpha_r) = slip_angles_from(&contact, held.inputs.delta);
    let f_R = rolling_resistance_coefficient(p, s.v);

    let w_mot = (s.v * held.i_g * p.i_t / p.R).at_least(p.w_idle);
    let M_mot = weighted_engine_torque(held.f1, w_mot);
    let M_wheel = if contact.tail_first {
        T::from(0.0)
    } else {
        M_mot * held.i_g_i_t
    };

    Forces {
        alpha_f,
        alpha_r,
        F_sf: lateral_force(
            p.tyreModel,
            alpha_f,
            p.B_f,
            p.C_f,
            p.D_f,
            p.E_f,
            p.cAT1_f,
            p.cAT2_f,
        ),
        F_sr: lateral_force(
            p.tyreModel,
            alpha_r,
            p.B_r,
            p.C_r,
            p.D_r,
            p.E_r,
            p.cAT1_r,
            p.cAT2_r,
        ),
        F_lf: against(contact.tail_first, held.F_Bf + f_R * held.F_zf),
        F_lr: M_wheel / p.R + against(contact.tail_first, held.F_Br + f_R * held.F_zr),
        F_Ax: -against(contact.tail_first, drag_force(held.drag_factor, s.v)),
        F_Ay: held.F_Ay,
        w_mot,
        M_mot,
    }
}

/// A friction force of size `resistance` along the car: backwards, as in
/// `docs/model.md`, unless the car slides tail first. At rest it is backwards too:
/// the low-speed extension decides whether it holds the car.
fn against<T: Scalar>(tail_first: bool, resistance: T) -> T {
    if tail_first { resistance } else { -resistance }
}

/// The velocities of the axles' contact points [m/s], along each wheel and
/// across it (positive to the left of it). The body moves with `v*cos(beta)`
/// forwards and `-v*sin(beta)` to the left, and turns with `w_z`; the front
/// wheel is turned by `delta`. At rest the kinematic model holds, in which
/// no wheel slips: all are 0 then, also while the car still turns.
struct ContactVelocities<T = f64> {
    /// Whether the car slides tail first, `cos(beta) < 0`. It is the side
    /// slip angle that decides this, not the sign of the velocity: the
    /// integrator's trial stages may overshoot to `v < 0` near a stop, and
    /// there the forces must continue smoothly to where the stop is located.
    tail_first: bool,
    /// Along the car, the same at every point of it.
    rear_along: T,
    /// Across the rear axle, to the left.
    rear_across: T,
    /// Across the car at the front axle, to the left.
    front_lateral: T,
    /// Along the front wheel.
    front_along: T,
    /// Across the front wheel, to its left.
    front_across: T,
}

fn contact_velocities<T: Scalar>(
    p: &Parameters,
    s: &State<T>,
    (sin_beta, cos_beta): (T, T),
    (sin_delta, cos_delta): (T, T),
    heading: Option<Heading>,
) -> ContactVelocities<T> {
    if s.v.re() == 0.0 {
        let zero = T::from(0.0);
        return ContactVelocities {
            tail_first: false,
            rear_along: zero,
            rear_across: zero,
            front_lateral: zero,
            front_along: zero,
            front_across: zero,
        };
    }
    let rear_along = s.v * cos_beta;
    let front_lateral = s.w_z * p.l_f - s.v * sin_beta;
    ContactVelocities {
        tail_first: heading.map_or(cos_beta.re() < 0.0, |h| h == Heading::TailFirst),
        rear_along,
        rear_across: -(s.w_z * p.l_r + s.v * sin_beta),
        front_lateral,
        front_along: rear_along * cos_delta + front_lateral * sin_delta,
        front_across: front_lateral * cos_delta - rear_along * sin_delta,
    }
}

/// Slip angles (`docs/model.md`, "Slip angles"):
/// `alpha_f = delta - arctan((l_f*w_z - v*sin(beta)) / (v*cos(beta)))`,
/// `alpha_r = arctan((l_r*w_z + v*sin(beta)) / (v*cos(beta)))`.
///
/// These hold while both wheels roll forwards. In general the slip angle of
/// a wheel is `-arctan(across / |along|)` with its contact point's velocity
/// across and along it, which is `docs/model.md`'s formula when `along > 0`, turns
/// the tyre force against the wheel's sideways slip when it rolls backwards,
/// and is continuous where it changes direction. At rest, or where a contact
/// point does not move sideways, the slip angle is 0.
pub fn slip_angles<T: Scalar>(p: &Parameters, s: &State<T>, delta: T) -> (T, T) {
    let contact = contact_velocities(p, s, s.beta.sine_cosine(), delta.sine_cosine(), None);
    slip_angles_from(&contact, delta)
}

fn slip_angles_from<T: Scalar>(c: &ContactVelocities<T>, delta: T) -> (T, T) {
    let slip = |across: T, along: T| {
        if across.re() != 0.0 {
            -across.divided_by(along.abs()).arctangent()
        } else if along.re() != 0.0 {
            // No sideways motion: the slip angle is +0, whatever the sign of
            // the zero across, and as arctan is the identity to first order
            // at 0, its derivative is that of -across/|along|.
            T::from(0.0) - across.divided_by(along.abs())
        } else {
            T::from(0.0)
        }
    };
    let alpha_r = slip(c.rear_across, c.rear_along);
    let alpha_f = if c.rear_along.re() > 0.0 && c.front_along.re() > 0.0 {
        delta - c.front_lateral.divided_by(c.rear_along).arctangent()
    } else {
        slip(c.front_across, c.front_along)
    };
    (alpha_f, alpha_r)
}

/// The lateral force of one axle for the selected tyre model
/// (`docs/model.md`, "Lateral tyre forces").
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn lateral_force<T: Scalar>(
    model: TyreModel,
    alpha: T,
    B: f64,
    C: f64,
    D: f64,
    E: f64,
    cAT1: f64,
    cAT2: f64,
) -> T {
    match model {
        // F_s = cAT1 * arctan(cAT2 * alpha)
        TyreModel::AT => (alpha * cAT2).arctangent() * cAT1,
        // F_s = D * sin(C * arctan(B*alpha - E*(B*alpha - arctan(B*alpha))))
        TyreModel::Pacejka => {
            let b_alpha = alpha * B;
            ((b_alpha - (b_alpha - b_alpha.arctangent()) * E).arctangent() * C).sine() * D
        }
    }
}

/// Pedal weighting `f1(phi) = 1 - exp(-3*phi)`.
pub fn pedal_weight<T: Scalar>(phi: T) -> T {
    T::from(1.0) - (phi * -3.0).exponential()
}

/// Full-load torque `f2(w) = -37.8 + 1.54*w - 0.0019*w^2` [N m].
pub fn full_load_torque<T: Scalar>(w: T) -> T {
    T::from(-37.8) + w * 1.54 - w * 0.0019 * w
}

/// Drag torque `f3(w) = -34.9 - 0.04775*w` [N m].
pub fn drag_torque<T: Scalar>(w: T) -> T {
    T::from(-34.9) - w * 0.04775
}

/// Engine torque `M_mot = f1(phi)*f2(w) + (1 - f1(phi))*f3(w)` [N m].
pub fn engine_torque<T: Scalar>(phi: T, w: T) -> T {
    weighted_engine_torque(pedal_weight(phi), w)
}

/// [`engine_torque`] for the pedal weight `f1 = f1(phi)`.
fn weighted_engine_torque<T: Scalar>(f1: T, w: T) -> T {
    f1 * full_load_torque(w) + (T::from(1.0) - f1) * drag_torque(w)
}

/// Static axle loads `(F_zf, F_zr) = (m*l_r*g, m*l_f*g) / (l_f + l_r)` \[N\].
#[allow(non_snake_case)]
pub fn axle_loads(p: &Parameters) -> (f64, f64) {
    let weight_per_length = p.m * p.g / p.wheel_base();
    (weight_per_length * p.l_r, weight_per_length * p.l_f)
}

/// Rolling resistance coefficient `f_R = f_R0 + f_R1*(V/100) + f_R4*(V/100)^4`
/// with `V = 3.6*v` in km/h.
pub fn rolling_resistance_coefficient<T: Scalar>(p: &Parameters, v: T) -> T {
    let speed = v * 3.6 / 100.0;
    let speed_squared = speed * speed;
    T::from(p.f_R0) + speed * p.f_R1 + speed_squared * p.f_R4 * speed_squared
}

/// Longitudinal air resistance `F_Ax = 1/2 * c_w * rho * A * v^2` \[N\].
pub fn air_drag<T: Scalar>(p: &Parameters, v: T) -> T {
    drag_force(drag_factor(p), v)
}

/// The factor `1/2 * c_w * rho * A` of [`air_drag`] \[kg/m\].
pub fn drag_factor(p: &Parameters) -> f64 {
    0.5 * p.c_w * p.rho * p.A
}

/// [`air_drag`] with its factor `1/2 * c_w * rho * A` computed already.
fn drag_force<T: Scalar>(factor: f64, v: T) -> T {
    v * factor * v
}

/// Lateral air force `F_Ay = 1/2 * c_y * rho * A * v_R * |v_R|` \[N\]: signed, so
/// that wind from the right pushes the other way.
pub fn side_wind_force<T: Scalar>(p: &Parameters, v_wind: T) -> T {
    v_wind * (0.5 * p.c_y * p.rho * p.A) * v_wind.abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn held_inputs_updated_from_others_are_the_bits_of_those_made_afresh() {
        let p = Parameters::default();
        let before = Inputs {
            delta: 0.0,
            F_B: 300.0,
            phi: 0.4,
            v_wind: 2.0,
            gear: 3,
        };
        let changes = [
            Inputs {
                delta: -0.0,
                ..before
            },
            Inputs {
                delta: 0.1,
                ..before
            },
            Inputs { F_B: 0.0, ..before },
            Inputs { phi: 0.7, ..before },
            Inputs {
                v_wind: -5.0,
                ..before
            },
            Inputs { gear: 5, ..before },
            Inputs {
                delta: 0.2,
                F_B: 10.0,
                phi: 0.0,
                v_wind: 1.0,
                gear: 1,
            },
            before,
        ];
        let held = HeldInputs::new(&p, &before);
        for u in changes {
            // Debug tells -0.0 from 0.0, which == does not.
            let (updated, afresh) = (held.updated(&p, &u), HeldInputs::new(&p, &u));
            assert_eq!(format!("{updated:?}"), format!("{afresh:?}"), "{u:?}");
        }
    }

    fn contact_at(p: &Parameters, s: &State, delta: f64) -> ContactVelocities {
        contact_velocities(p, s, libm::sincos(s.beta), libm::sincos(delta), None)
    }

    fn slope(f: impl Fn(f64) -> f64) -> f64 {
        let h = 1e-7;
        (f(h) - f(-h)) / (2.0 * h)
    }

    #[test]
    fn slip_angles_are_the_formulas_of_model_md_while_the_wheels_roll_forwards() {
        let p = Parameters::default();
        for (v, beta, w_z, delta) in [
            (20.0, 0.02, 0.1, 0.05),
            (3.0, -0.3, -0.8, -0.4),
            (40.0, 1.2, 0.5, 0.2),
        ] {
            let s = State {
                v,
                beta,
                w_z,
                ..State::default()
            };
            let (sin_beta, cos_beta) = libm::sincos(beta);
            let formula_f = delta - libm::atan((p.l_f * w_z - v * sin_beta) / (v * cos_beta));
            let formula_r = libm::atan((p.l_r * w_z + v * sin_beta) / (v * cos_beta));
            assert_eq!(slip_angles(&p, &s, delta), (formula_f, formula_r));
        }
    }

    /// States of a car spinning through `beta = +-pi/2` and beyond, at 30 m/s.
    fn spinning_states() -> impl Iterator<Item = (State, f64)> {
        (-40..=40).flat_map(|i| {
            [-2.0, 0.0, 1.5].into_iter().flat_map(move |w_z| {
                [-0.5, 0.0, 0.3].into_iter().map(move |delta| {
                    let state = State {
                        v: 30.0,
                        beta: f64::from(i) * 0.1,
                        w_z,
                        ..State::default()
                    };
                    (state, delta)
                })
            })
        })
    }

    #[test]
    fn friction_forces_work_against_the_motion_whatever_the_attitude() {
        for tyre_model in [TyreModel::AT, TyreModel::Pacejka] {
            let p = Parameters {
                tyreModel: tyre_model,
                ..Parameters::default()
            };
            for (s, delta) in spinning_states() {
                let u = Inputs {
                    delta,
                    F_B: 9000.0,
                    gear: 2,
                    ..Inputs::default()
                };
                let f = forces(&p, &s, &u);
                let c = contact_at(&p, &s, delta);
                // Power of each force at the point it acts on: tyre side forces
                // across their wheels, longitudinal forces along them, air drag
                // along the car at the centre of gravity. The front wheel's
                // longitudinal force follows the car's direction, so it is
                // friction where the wheel rolls the same way as the car.
                let front_longitudinal = if c.front_along * c.rear_along >= 0.0 {
                    f.F_lf * c.front_along
                } else {
                    0.0
                };
                let powers = [
                    f.F_sf * c.front_across,
                    f.F_sr * c.rear_across,
                    front_longitudinal,
                    (f.F_lr - f.F_Ax) * c.rear_along,
                ];
                assert!(
                    powers.iter().all(|&power| power <= 0.0),
                    "{s:?}, delta {delta}: {powers:?}"
                );
            }
        }
    }

    #[test]
    fn slip_angles_are_continuous_where_a_wheel_turns_from_forwards_to_backwards() {
        let p = Parameters::default();
        let half_pi = std::f64::consts::FRAC_PI_2;
        for (beta, delta) in [(half_pi, 0.0), (-half_pi, 0.0), (half_pi, 0.3)] {
            // Where the front wheel's velocity along it changes sign.
            let front_along = |beta: f64| {
                let s = State {
                    v: 30.0,
                    beta,
                    w_z: 0.4,
                    ..State::default()
                };
                contact_at(&p, &s, delta).front_along
            };
            let mut crossing = beta;
            for _ in 0..60 {
                // Newton steps on front_along(beta) = 0, from the rear's crossing.
                let h = 1e-7;
                let slope = (front_along(crossing + h) - front_along(crossing - h)) / (2.0 * h);
                crossing -= front_along(crossing) / slope;
            }
            for at in [beta, crossing] {
                let slips = |b: f64| {
                    let s = State {
                        v: 30.0,
                        beta: b,
                        w_z: 0.4,
                        ..State::default()
                    };
                    slip_angles(&p, &s, delta)
                };
                let (below, above) = (slips(at - 1e-9), slips(at + 1e-9));
                assert!(
                    (below.0 - above.0).abs() < 1e-6 && (below.1 - above.1).abs() < 1e-6,
                    "beta {at}, delta {delta}: {below:?} vs {above:?}"
                );
            }
        }
    }

    #[test]
    fn cornering_stiffness_is_bcd_for_pacejka_and_cat1_cat2_for_at() {
        let p = Parameters::default();
        let pacejka =
            |a| lateral_force(TyreModel::Pacejka, a, p.B_f, p.C_f, p.D_f, p.E_f, 0.0, 0.0);
        let at = |a| lateral_force(TyreModel::AT, a, 0.0, 0.0, 0.0, 0.0, p.cAT1_f, p.cAT2_f);
        let bcd = p.B_f * p.C_f * p.D_f;
        assert!((slope(pacejka) - bcd).abs() < 1e-6 * bcd);
        assert!((slope(at) - p.cAT1_f * p.cAT2_f).abs() < 1e-6 * bcd);
        // docs/model.md chooses cAT1 = B*C*D/30 so both laws start with the same slope.
        assert!((p.cAT1_f * p.cAT2_f - bcd).abs() < 1e-3 * bcd);
    }

    #[test]
    fn lateral_forces_are_odd_in_the_slip_angle() {
        let p = Parameters::default();
        for model in [TyreModel::AT, TyreModel::Pacejka] {
            for alpha in [0.01, 0.1, 0.3] {
                let f = |a| lateral_force(model, a, p.B_r, p.C_r, p.D_r, p.E_r, p.cAT1_r, p.cAT2_r);
                assert_eq!(f(-alpha), -f(alpha));
            }
        }
    }

    #[test]
    fn engine_torque_is_the_drag_torque_without_throttle_and_near_full_load_with_it() {
        let w = 300.0;
        assert_eq!(engine_torque(0.0, w), -34.9 - 0.04775 * w);
        let full = -37.8 + 1.54 * w - 0.0019 * w * w;
        let f1 = 1.0 - libm::exp(-3.0);
        assert!(
            (engine_torque(1.0, w) - (f1 * full + (1.0 - f1) * (-34.9 - 0.04775 * w))).abs()
                < 1e-12
        );
    }

    #[test]
    fn the_engine_speed_never_falls_below_idle() {
        let p = Parameters::default();
        let s = State {
            v: 1.0,
            ..State::default()
        };
        let u = Inputs {
            gear: 5,
            ..Inputs::default()
        };
        let f = forces(&p, &s, &u);
        assert_eq!(f.w_mot, p.w_idle);
    }

    #[test]
    fn axle_loads_add_up_to_the_weight() {
        let p = Parameters::default();
        let (front, rear) = axle_loads(&p);
        assert!((front + rear - p.m * p.g).abs() < 1e-9);
        assert!(
            front > rear,
            "the centre of gravity is nearer the front axle"
        );
    }

    #[test]
    fn side_wind_from_the_right_pushes_the_other_way() {
        let p = Parameters::default();
        assert_eq!(side_wind_force(&p, -5.0), -side_wind_force(&p, 5.0));
        assert!(side_wind_force(&p, 5.0) > 0.0);
    }
}
