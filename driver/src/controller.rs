//! The driver's control laws of docs/driver.md: Stanley steering with
//! curvature feedforward and a rate limit ("Lateral"), the speed PI with
//! anti-windup, the brake and the gears ("Longitudinal"), and the step that
//! advances them over one communication step. Plain Rust: no FMI here.

use std::f64::consts::PI;

use crate::course::{Course, Projection};
use crate::interface::{Inputs, Outputs, Parameters};

/// What the controller carries from one step to the next.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    /// The steering angle given at the end of the last step.
    pub delta: f64,
    /// The speed PI's integral of the speed error.
    pub integral: f64,
    pub gear: i32,
    /// The time since the last shift.
    pub tau: f64,
    /// The laps counted on the closed track.
    pub laps: i32,
    /// The arc length within the lap of the last projection, against which
    /// the next one counts a lap.
    pub s_within: f64,
}

/// A gear shift a step made, for the log.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shift {
    pub from: i32,
    pub to: i32,
}

/// Wraps an angle into `(-pi, pi]`.
pub fn wrap(angle: f64) -> f64 {
    let wrapped = (angle + PI).rem_euclid(2.0 * PI) - PI;
    if wrapped == -PI { PI } else { wrapped }
}

/// The front axle, `l_f` ahead of the centre of gravity along the heading.
pub fn front_axle(p: &Parameters, inputs: &Inputs) -> (f64, f64) {
    (
        inputs.x + p.l_f * libm::cos(inputs.psi),
        inputs.y + p.l_f * libm::sin(inputs.psi),
    )
}

/// The steering angle the driver wants: the heading error, the Stanley term
/// on the distance `e_f` and the feedforward of the linear bicycle model for
/// the curvature `kappa` ahead.
pub fn wanted_steering(p: &Parameters, e_psi: f64, e_f: f64, v: f64, kappa: f64) -> f64 {
    let feedforward = (p.wheelbase + p.K_us * v * v) * kappa;
    e_psi - libm::atan(p.k_stanley * e_f / (p.k_soft + v)) + feedforward
}

/// The steering angle after a step of `h` towards `wanted`, at most
/// `steering_rate` fast and at most `delta_max` large.
pub fn rate_limited(p: &Parameters, delta: f64, wanted: f64, h: f64) -> f64 {
    let largest_change = p.steering_rate * h;
    (delta + (wanted - delta).clamp(-largest_change, largest_change))
        .clamp(-p.delta_max, p.delta_max)
}

/// The speed PI over a step of `h`: the command `u` in `[-1, 1]`, positive
/// for the pedal and negative for the brake. The integral grows only while
/// the command it gives is within `[-1, 1]` (anti-windup).
pub fn speed_command(p: &Parameters, integral: &mut f64, e_v: f64, h: f64) -> f64 {
    let unlimited = p.kp * e_v + p.ki * (*integral + e_v * h);
    if unlimited.abs() <= 1.0 {
        *integral += e_v * h;
        unlimited
    } else {
        (p.kp * e_v + p.ki * *integral).clamp(-1.0, 1.0)
    }
}

/// The pedal and the brake force of a command `u`.
pub fn pedal_and_brake(p: &Parameters, u: f64) -> (f64, f64) {
    (u.max(0.0), p.F_B_max * (-u).max(0.0))
}

/// The gear after a step of `h` at the engine speed `w_mot`: one up above
/// `w_up`, one down below `w_down`, once `t_shift` has passed since the last
/// shift.
pub fn shift(p: &Parameters, state: &mut State, w_mot: f64, h: f64) -> Option<Shift> {
    state.tau += h;
    if state.tau < p.t_shift {
        return None;
    }
    let to = if w_mot > p.w_up && state.gear < 5 {
        state.gear + 1
    } else if w_mot < p.w_down && state.gear > 1 {
        state.gear - 1
    } else {
        return None;
    };
    let made = Shift {
        from: state.gear,
        to,
    };
    state.gear = to;
    state.tau = 0.0;
    Some(made)
}

/// The projection of the front axle, its arc length unwrapped over the
/// laps: a projection that falls by more than half a lap from the last one
/// counts a lap more, one that rises by more than half a lap one less.
fn unwrapped(course: &Course, state: &mut State, projection: &Projection) -> f64 {
    if course.is_closed() {
        let lap = course.length();
        if projection.s < state.s_within - lap / 2.0 {
            state.laps += 1;
        } else if projection.s > state.s_within + lap / 2.0 {
            state.laps -= 1;
        }
        state.s_within = projection.s;
        projection.s + f64::from(state.laps) * lap
    } else {
        state.s_within = projection.s;
        projection.s
    }
}

/// What the driver sees of the course from the car `inputs`: the outputs
/// `s`, `e_lat`, `e_psi` and `v_target`, and the arc length within the
/// course, where the curvature and the speed are read.
fn observe(p: &Parameters, course: &Course, state: &mut State, inputs: &Inputs) -> (Outputs, f64) {
    let (x_f, y_f) = front_axle(p, inputs);
    let projection = course.project(x_f, y_f);
    let s = unwrapped(course, state, &projection);
    let outputs = Outputs {
        delta: state.delta,
        phi: 0.0,
        F_B: 0.0,
        gear: state.gear,
        s,
        e_lat: projection.e,
        e_psi: wrap(projection.theta - inputs.psi),
        v_target: course.speed_at(projection.s),
    };
    (outputs, projection.s)
}

/// The controller before the first step, for the car `inputs`: no steering,
/// no pedal, no brake, `gear_start`, and what it sees of the course.
pub fn initial(p: &Parameters, course: &Course, inputs: &Inputs) -> (State, Outputs) {
    let mut state = State {
        delta: 0.0,
        integral: 0.0,
        gear: p.gear_start,
        tau: 0.0,
        laps: 0,
        s_within: 0.0,
    };
    if course.is_closed() {
        // The first projection counts no lap.
        let (x_f, y_f) = front_axle(p, inputs);
        state.s_within = course.project(x_f, y_f).s;
    }
    let (outputs, _) = observe(p, course, &mut state, inputs);
    (state, outputs)
}

/// One communication step of `h`: reads the car `inputs` (at the step's
/// start), advances the controller's states over `h` and gives the outputs
/// for the step's end, and the shift it made, if any.
pub fn step(
    p: &Parameters,
    course: &Course,
    state: &mut State,
    inputs: &Inputs,
    h: f64,
) -> (Outputs, Option<Shift>) {
    let (mut outputs, s_within) = observe(p, course, state, inputs);
    let v = inputs.v;
    let kappa = course.curvature_at(s_within + p.t_preview * v);
    let wanted = wanted_steering(p, outputs.e_psi, outputs.e_lat, v, kappa);
    state.delta = rate_limited(p, state.delta, wanted, h);
    let u = speed_command(p, &mut state.integral, outputs.v_target - v, h);
    let (phi, brake) = pedal_and_brake(p, u);
    let made = shift(p, state, inputs.w_mot, h);
    outputs.delta = state.delta;
    outputs.phi = phi;
    outputs.F_B = brake;
    outputs.gear = state.gear;
    (outputs, made)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parameters() -> Parameters {
        Parameters::default()
    }

    #[test]
    fn angles_wrap_into_minus_pi_exclusive_to_pi_inclusive() {
        assert_eq!(wrap(0.0), 0.0);
        assert_eq!(wrap(PI), PI);
        assert_eq!(wrap(-PI), PI);
        assert!((wrap(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((wrap(-2.0 * PI + 0.1) - 0.1).abs() < 1e-12);
        assert!((wrap(7.0 * PI) - PI).abs() < 1e-12);
    }

    /// docs/driver.md, "Lateral": with the car's defaults, wheelbase 2.565 m
    /// and K_us 1.38765e-3 rad/(m/s2).
    #[test]
    fn the_feedforward_is_the_bicycle_models_steady_state_angle() {
        let p = parameters();
        let (v, kappa) = (20.0, 1.0 / 50.0);
        let delta = wanted_steering(&p, 0.0, 0.0, v, kappa);
        assert!((delta - (2.565 + 1.38765e-3 * 400.0) / 50.0).abs() < 1e-15);
        // 0.78 deg/g is the understeer gradient.
        assert!((0.78_f64.to_radians() / 9.81 - 1.38765e-3).abs() < 1e-7);
    }

    #[test]
    fn the_stanley_term_steers_back_towards_the_course() {
        let p = parameters();
        // 1 m left of the course at 9 m/s: atan(3 * 1 / (1 + 9)) to the right.
        let delta = wanted_steering(&p, 0.0, 1.0, 9.0, 0.0);
        assert!((delta + 0.3_f64.atan()).abs() < 1e-15);
        assert!(wanted_steering(&p, 0.0, -1.0, 9.0, 0.0) > 0.0);
        assert_eq!(wanted_steering(&p, 0.1, 0.0, 9.0, 0.0), 0.1);
    }

    #[test]
    fn the_steering_moves_at_most_its_rate_and_stays_within_its_range() {
        let p = parameters();
        // 0.5 rad/s over 0.01 s: at most 0.005 rad.
        assert!((rate_limited(&p, 0.0, 1.0, 0.01) - 0.005).abs() < 1e-15);
        assert!((rate_limited(&p, 0.0, -1.0, 0.01) + 0.005).abs() < 1e-15);
        assert_eq!(rate_limited(&p, 0.1, 0.102, 0.01), 0.102);
        assert_eq!(rate_limited(&p, 0.499, 2.0, 0.01), 0.5);
        assert_eq!(rate_limited(&p, -0.499, -2.0, 0.01), -0.5);
    }

    #[test]
    fn the_pi_integrates_within_its_range_and_holds_the_integral_beyond() {
        let p = parameters();
        let mut integral = 2.0;
        // 0.3 * 1 + 0.05 * (2 + 0.01) = 0.4005
        let u = speed_command(&p, &mut integral, 1.0, 0.01);
        assert!((u - 0.4005).abs() < 1e-15);
        assert!((integral - 2.01).abs() < 1e-15);
        // 0.3 * 5 = 1.5 > 1: the integral is held, the command clamped.
        let u = speed_command(&p, &mut integral, 5.0, 0.01);
        assert_eq!(u, 1.0);
        assert!((integral - 2.01).abs() < 1e-15);
        let mut integral = 0.0;
        let u = speed_command(&p, &mut integral, -10.0, 0.01);
        assert_eq!((u, integral), (-1.0, 0.0));
        assert_eq!(pedal_and_brake(&p, u), (0.0, 8000.0));
        assert_eq!(pedal_and_brake(&p, 0.25), (0.25, 0.0));
        assert_eq!(pedal_and_brake(&p, -0.25), (0.0, 2000.0));
    }

    fn at_gear(gear: i32) -> State {
        State {
            delta: 0.0,
            integral: 0.0,
            gear,
            tau: 0.0,
            laps: 0,
            s_within: 0.0,
        }
    }

    #[test]
    fn gears_shift_once_the_hold_time_has_passed_and_not_beyond_1_and_5() {
        let p = parameters();
        let mut state = at_gear(4);
        // 0.5 s: too early, however fast the engine.
        assert_eq!(shift(&p, &mut state, 600.0, 0.5), None);
        assert_eq!(
            shift(&p, &mut state, 600.0, 0.5),
            Some(Shift { from: 4, to: 5 })
        );
        assert_eq!((state.gear, state.tau), (5, 0.0));
        assert_eq!(shift(&p, &mut state, 600.0, 2.0), None, "no sixth gear");
        assert_eq!(state.tau, 2.0, "the hold time goes on");
        // Between w_down and w_up: no shift.
        assert_eq!(shift(&p, &mut state, 300.0, 1.0), None);
        assert_eq!(
            shift(&p, &mut state, 150.0, 0.01),
            Some(Shift { from: 5, to: 4 })
        );
        let mut state = at_gear(1);
        state.tau = 5.0;
        assert_eq!(shift(&p, &mut state, 10.0, 0.01), None, "no gear 0");
    }

    /// The hysteresis: after an upshift at w_up the engine turns slower by
    /// the ratio of the gears, at most i_g1/i_g2 = 1.953, which leaves it
    /// above w_down, so the shift does not call for the opposite one.
    #[test]
    fn a_shift_does_not_call_for_the_opposite_one() {
        let p = parameters();
        let largest_ratio = 3.91 / 2.002;
        assert!((largest_ratio - 1.953_f64).abs() < 1e-3);
        assert!(p.w_up / largest_ratio > p.w_down);
        let mut state = at_gear(1);
        state.tau = 1.0;
        assert_eq!(
            shift(&p, &mut state, p.w_up + 1.0, 0.01),
            Some(Shift { from: 1, to: 2 })
        );
        // The car's engine speed after the upshift: one sample later the
        // step sees it lower by the ratio; and a second later still no shift.
        let slower = (p.w_up + 1.0) / largest_ratio;
        for _ in 0..200 {
            assert_eq!(shift(&p, &mut state, slower, 0.01), None);
        }
    }

    #[test]
    fn the_car_on_the_course_at_its_speed_gets_no_command() {
        let p = Parameters {
            course: 2,
            ..parameters()
        };
        let course = Course::of(&p).unwrap();
        let inputs = Inputs {
            x: 50.0,
            y: 0.0,
            psi: 0.0,
            v: 22.2222,
            w_mot: 300.0,
        };
        let (mut state, initial_outputs) = initial(&p, &course, &inputs);
        assert_eq!(
            (
                initial_outputs.delta,
                initial_outputs.phi,
                initial_outputs.F_B,
                initial_outputs.gear
            ),
            (0.0, 0.0, 0.0, 4)
        );
        assert!((initial_outputs.s - (50.0 + 1.19016)).abs() < 1e-12);
        let (outputs, shift) = step(&p, &course, &mut state, &inputs, 0.01);
        assert_eq!(shift, None);
        assert_eq!((outputs.delta, outputs.phi, outputs.F_B), (0.0, 0.0, 0.0));
        assert_eq!((outputs.e_lat, outputs.e_psi), (0.0, 0.0));
        assert_eq!(outputs.v_target, 22.2222);
    }

    #[test]
    fn a_lap_is_counted_where_the_projection_wraps() {
        let p = Parameters {
            course: 2,
            ..parameters()
        };
        let course = Course::of(&p).unwrap();
        let lap = course.length();
        // Just before the start, heading east on the last arc's end.
        let before = Inputs {
            x: -1.5 - p.l_f,
            y: 0.0,
            psi: 0.0,
            v: 20.0,
            w_mot: 300.0,
        };
        let (mut state, outputs) = initial(&p, &course, &before);
        assert!((outputs.s - (lap - 1.5)).abs() < 1e-3, "{}", outputs.s);
        let after = Inputs {
            x: 0.5 - p.l_f,
            ..before
        };
        let (outputs, _) = step(&p, &course, &mut state, &after, 0.1);
        assert_eq!(state.laps, 1);
        assert!((outputs.s - (lap + 0.5)).abs() < 1e-9, "{}", outputs.s);
        // Back over the line: the lap is taken back.
        let (outputs, _) = step(&p, &course, &mut state, &before, 0.1);
        assert_eq!(state.laps, 0);
        assert!((outputs.s - (lap - 1.5)).abs() < 1e-3);
    }

    #[test]
    fn the_lane_change_target_is_v_ref_and_a_slow_car_is_given_the_pedal() {
        let p = parameters();
        let course = Course::of(&p).unwrap();
        let inputs = Inputs {
            x: -30.0,
            y: 0.0,
            psi: 0.0,
            v: 20.0,
            w_mot: 300.0,
        };
        let (mut state, _) = initial(&p, &course, &inputs);
        let (outputs, _) = step(&p, &course, &mut state, &inputs, 0.01);
        // e_v = 2.2222: 0.3 * 2.2222 + 0.05 * 0.022222
        assert!((outputs.phi - (0.3 * 2.2222 + 0.05 * 0.022222)).abs() < 1e-12);
        assert_eq!(outputs.F_B, 0.0);
        assert_eq!(outputs.v_target, 22.2222);
    }
}
