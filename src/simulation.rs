//! One simulation of the model: its variables and time, advanced by the
//! integrator (Co-Simulation) or by the importer's solver through the
//! derivative, the event indicators and the event iteration (Model Exchange).
//! No FMI here: the FMI layer wraps this with its state machines.

use nalgebra::ArrayStorage;

use crate::interface::{CONTINUOUS_STATE_NOMINALS, NUMBER_OF_EVENT_INDICATORS, Variables};
use crate::model::{
    self, Evaluation, Heading, HeldInputs, Inputs, Motion, Parameters, STATES, State, StateVector,
};
use crate::solver::{self, Integrator, OdeSystem, SolverError, Statistics, Tolerances};

/// The model's right-hand side for fixed parameters, inputs and mode, as the solver sees it.
struct Vehicle<'a> {
    parameters: &'a Parameters,
    inputs: &'a Inputs,
    /// What the inputs fix for every stage of every step of this call.
    held: HeldInputs,
    motion: Motion,
}

impl solver::Evaluation<STATES> for Evaluation {
    fn derivative(&self) -> StateVector {
        self.derivatives.to_vector()
    }
}

impl OdeSystem<STATES> for Vehicle<'_> {
    type Evaluation = Evaluation;

    // Inlined, like model::evaluate, so that a stage that reads only the
    // derivative does not compute the outputs.
    #[inline(always)]
    fn evaluate(&self, _t: f64, y: &StateVector) -> Evaluation {
        model::evaluate(
            self.parameters,
            &State::from_vector(y),
            &self.held,
            self.motion,
        )
    }

    /// Rolling, the car stops where `v` reaches 0; stopped, it pulls away
    /// where the force at rest turns positive.
    fn event(&self, y: &StateVector) -> f64 {
        let state = State::from_vector(y);
        match self.motion {
            Motion::Rolling => state.v,
            Motion::Stopped => -model::rest_acceleration(self.parameters, &state, self.inputs),
        }
    }
}

/// The model evaluated at a simulation's state and inputs in one mode: what
/// the last stage of [`Simulation::advance_to`]'s last step computed, with
/// the inputs' share of it. It serves while the state and inputs stay as
/// they were: as the outputs and derivatives `fmi2GetReal` reads, as the
/// first stage of the next step (first same as last across communication
/// steps), and its held inputs for every stage of that step.
///
/// The parameters are not part of what it is compared with: they are fixed
/// from the end of initialization on, before any step stores an
/// evaluation, and the instance drops the stored evaluation when one is set
/// (see [`Simulation::forget_last_stage`]). The comparison is that of `f64`:
/// NaN never matches, so a NaN state is always evaluated afresh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EvaluationAt {
    state: State,
    /// The inputs, `held.inputs`, and what they fix for every stage.
    held: HeldInputs,
    mode: (Motion, Option<Heading>),
    evaluation: Evaluation,
}

impl EvaluationAt {
    /// Whether it was made at `state` and `inputs` in `mode`.
    #[inline]
    fn is_at(&self, state: &State, inputs: &Inputs, mode: (Motion, Option<Heading>)) -> bool {
        (self.mode == mode) & self.state.equals(state) & self.held.inputs.equals(inputs)
    }
}

/// A change of mode inside a step, as [`Simulation::advance_to`] reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeChange {
    pub time: f64,
    pub motion: Motion,
}

/// The time \[s\] that turns the acceleration at rest into the speed of the
/// event indicator while rolling. Any positive time does; this one makes a
/// pull-away at 1 m/s2 look, to the solver, like rolling at 1 m/s.
pub const PULL_AWAY_TIME: f64 = 1.0;

/// The most changes of mode in one call of [`Simulation::advance_to`]: with
/// the inputs held, a car stops or pulls away once, and more means chattering.
pub const MAX_MODE_CHANGES: u32 = 100;

/// Variables, time and the integrator's memory: everything that evolves.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Simulation {
    pub variables: Variables,
    pub time: f64,
    pub integrator: Integrator<STATES>,
    /// The last stage of the last step, if it was evaluated at the end
    /// point in the mode the simulation is in there. It is not serialized:
    /// the next step or read evaluates it again, to the same bits.
    pub last_stage: Option<EvaluationAt>,
    /// The mode as a discrete state, which only [`Simulation::update_mode`]
    /// changes: Model Exchange's, from the end of its initialization on, so
    /// that the importer's solver sees one smooth right-hand side between
    /// events. `None` in Co-Simulation, where each step finds the mode itself.
    pub discrete_motion: Option<Motion>,
    /// The heading as a discrete state, held like the mode: whether a
    /// spinning car counts as sliding tail first, which flips its friction
    /// forces and cuts the drive (see [`model::forces`]). `None` in
    /// Co-Simulation, where each evaluation takes it from the side slip angle.
    pub discrete_heading: Option<Heading>,
}

/// What [`Simulation::update_mode`] changed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeUpdate {
    /// The new mode, if there was a mode before and it changed.
    pub change: Option<ModeChange>,
    /// The new heading, if there was one before and it changed, with the time.
    pub heading_change: Option<(f64, Heading)>,
    /// Whether the state changed: a speed below 0 was set to 0.
    pub state_changed: bool,
}

impl Simulation {
    /// The model at the current variables and mode: the state derivative
    /// and the outputs.
    // Inlined, so that a caller that reads only the derivatives
    // (fmi2GetDerivatives) does not compute the outputs.
    #[inline(always)]
    pub fn evaluation(&self) -> Evaluation {
        let mode = self.mode();
        match self.stored_evaluation_in(mode) {
            Some(stored) => *stored,
            None => {
                let v = &self.variables;
                let held = HeldInputs::new(&v.parameters, &v.inputs).with_heading(mode.1);
                model::evaluate(&v.parameters, &v.state, &held, mode.0)
            }
        }
    }

    /// The last stage's evaluation, if it was made at the current state and
    /// inputs in the current mode: the model at the current variables.
    #[inline]
    pub fn stored_evaluation(&self) -> Option<&Evaluation> {
        self.stored_evaluation_in(self.mode())
    }

    /// The last stage's evaluation, if it was made at the current state and inputs in `mode`.
    #[inline]
    fn stored_evaluation_in(&self, mode: (Motion, Option<Heading>)) -> Option<&Evaluation> {
        let v = &self.variables;
        self.last_stage
            .as_ref()
            .filter(|stored| stored.is_at(&v.state, &v.inputs, mode))
            .map(|stored| &stored.evaluation)
    }

    /// Drops the last stage's evaluation: to be called when a parameter
    /// changes, since the stored evaluation is compared with the state and
    /// inputs only.
    pub fn forget_last_stage(&mut self) {
        self.last_stage = None;
    }

    /// The discrete states of Model Exchange: the mode and the heading.
    pub fn mode(&self) -> (Motion, Option<Heading>) {
        (self.motion(), self.discrete_heading)
    }

    /// The mode at the current time: the discrete state if there is one,
    /// else the mode the state and inputs put the car in.
    pub fn motion(&self) -> Motion {
        let v = &self.variables;
        self.discrete_motion
            .unwrap_or_else(|| Motion::of(&v.parameters, &v.state, &v.inputs))
    }

    /// The event indicators of Model Exchange, whose zero crossings are its
    /// events: [`Simulation::motion_indicator`], where the car comes to rest
    /// or pulls away, and `cos(beta)`, where a spinning car turns tail first
    /// or forwards again (positive exactly while it moves forwards).
    pub fn event_indicators(&self) -> [f64; NUMBER_OF_EVENT_INDICATORS] {
        [
            self.motion_indicator(),
            libm::cos(self.variables.state.beta),
        ]
    }

    /// The event indicator of the mode (`docs/fmu.md`): stopped, the
    /// acceleration at rest [`model::rest_acceleration`], rising through 0
    /// where the car pulls away; rolling, `v + PULL_AWAY_TIME * max(that, 0)`,
    /// falling through 0 where it comes to rest. It keeps its side of 0
    /// across both events, so a solver restarting after one sees no crossing.
    pub fn motion_indicator(&self) -> f64 {
        let v = &self.variables;
        let at_rest = model::rest_acceleration(&v.parameters, &v.state, &v.inputs);
        match self.motion() {
            Motion::Rolling => v.state.v + PULL_AWAY_TIME * at_rest.max(0.0),
            Motion::Stopped => at_rest,
        }
    }

    /// The event iteration of Model Exchange, at an event or at the end of
    /// initialization: a speed a solver overshot below 0 becomes 0, and the
    /// mode becomes the one the state and inputs put the car in (the same
    /// rule [`Simulation::advance_to`] applies at its events); the heading
    /// becomes that of the side slip angle. One call settles both: a second
    /// changes nothing.
    pub fn update_mode(&mut self) -> ModeUpdate {
        let before = self.discrete_motion;
        let heading_before = self.discrete_heading;
        let state = &mut self.variables.state;
        let state_changed = state.v < 0.0;
        if state_changed {
            state.v = 0.0;
        }
        let v = &self.variables;
        let motion = Motion::of(&v.parameters, &v.state, &v.inputs);
        self.discrete_motion = Some(motion);
        let heading = Heading::of(v.state.beta);
        self.discrete_heading = Some(heading);
        let change = before.is_some_and(|b| b != motion).then_some(ModeChange {
            time: self.time,
            motion,
        });
        let heading_change = heading_before
            .is_some_and(|b| b != heading)
            .then_some((self.time, heading));
        ModeUpdate {
            change,
            heading_change,
            state_changed,
        }
    }

    /// Integrates to `t_end` with inputs held constant, stopping the car where
    /// it comes to rest and letting it pull away where the drive overcomes
    /// what holds it; `on_change` hears of each change of mode. On error the
    /// simulation is left as it was.
    pub fn advance_to(
        &mut self,
        t_end: f64,
        relative_tolerance: f64,
        mut on_change: impl FnMut(ModeChange),
    ) -> Result<Statistics, SolverError> {
        let Variables {
            parameters, inputs, ..
        } = &self.variables;
        let tolerances = Tolerances {
            relative: relative_tolerance,
            absolute: STATE_NOMINALS * relative_tolerance,
        };
        // What the inputs fix: from the last step's, for what did not change.
        let held = match &self.last_stage {
            Some(stored) => stored.held.updated(parameters, inputs),
            None => HeldInputs::new(parameters, inputs),
        };
        let mut integrator = self.integrator;
        let (mut time, mut state) = (self.time, self.variables.state);
        let mut statistics = Statistics::default();
        let mut changes = 0;
        let mut motion = Motion::of(parameters, &state, inputs);
        if state.v == 0.0 && motion == Motion::Rolling {
            on_change(ModeChange { time, motion });
        }
        // Only the first integration of a call can start where the last call
        // ended; after an event, the state or the mode is new.
        let mut first = self.stored_evaluation_in((motion, None)).copied();
        let last = loop {
            let vehicle = Vehicle {
                parameters,
                inputs,
                held,
                motion,
            };
            let end = integrator.integrate_from(
                &vehicle,
                time,
                state.to_vector(),
                first.take(),
                t_end,
                &tolerances,
            )?;
            statistics += end.statistics;
            time = end.t;
            state = State::from_vector(&end.y);
            if !end.event {
                break end.evaluation;
            }
            if motion == Motion::Rolling {
                state.v = 0.0;
            }
            changes += 1;
            if changes > MAX_MODE_CHANGES {
                return Err(SolverError::Chattering {
                    t: time,
                    limit: MAX_MODE_CHANGES,
                });
            }
            motion = Motion::of(parameters, &state, inputs);
            on_change(ModeChange { time, motion });
        };
        self.variables.state = state;
        self.integrator = integrator;
        self.time = t_end;
        // Kept only in the mode the simulation is in at the end point, which
        // is the one every later read and step compares with.
        let mode = (motion, None);
        self.last_stage = last
            .filter(|_| self.mode() == mode)
            .map(|evaluation| EvaluationAt {
                state: self.variables.state,
                held,
                mode,
                evaluation,
            });
        Ok(statistics)
    }
}

/// The `nominal` of each state variable in the model description, as a state vector.
pub const STATE_NOMINALS: StateVector =
    StateVector::from_array_storage(ArrayStorage([CONTINUOUS_STATE_NOMINALS]));

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_specification_gives_the_event_indicator_with_this_pull_away_time() {
        let contract = include_str!("../docs/fmu.md");
        let formula = format!("z = v + {PULL_AWAY_TIME} s * max(a_rest, 0)");
        assert!(contract.contains(&formula), "docs/fmu.md lacks `{formula}`");
    }

    /// A car spinning at 12 m/s with the brakes on and some throttle, its
    /// side slip angle `half_pi + offset` (tail first for `offset > 0`).
    fn spinning(offset: f64) -> Simulation {
        let mut simulation = Simulation::default();
        simulation.variables.state = State {
            v: 12.0,
            beta: std::f64::consts::FRAC_PI_2 + offset,
            w_z: 1.0,
            ..State::default()
        };
        simulation.variables.inputs = Inputs {
            delta: 0.1,
            F_B: 800.0,
            phi: 0.4,
            v_wind: 0.0,
            gear: 2,
        };
        simulation
    }

    #[test]
    fn a_held_heading_keeps_the_derivative_smooth_through_cos_beta_0_and_the_event_switches_it() {
        let h = 1e-9;
        let (before, after) = (spinning(-h), spinning(h));
        // Decided at each evaluation, as in Co-Simulation, the friction
        // forces flip and the drive is cut between the two: a jump.
        let jump =
            (after.evaluation().derivatives.beta - before.evaluation().derivatives.beta).abs();
        assert!(jump > 0.1, "{jump}");
        // Held forwards across it, as Model Exchange does between events,
        // the derivative moves by no more than its slope times 2h.
        let mut held = after;
        held.update_mode();
        held.discrete_heading = Some(Heading::Forwards);
        let mut at_the_event = before;
        at_the_event.update_mode();
        assert_eq!(at_the_event.discrete_heading, Some(Heading::Forwards));
        let (d0, d1) = (
            at_the_event.evaluation().derivatives,
            held.evaluation().derivatives,
        );
        for (a, b) in [(d0.v, d1.v), (d0.beta, d1.beta), (d0.w_z, d1.w_z)] {
            assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        }
        // The second event indicator is cos(beta): it changes sign between them.
        assert!(before.event_indicators()[1] > 0.0 && after.event_indicators()[1] < 0.0);
        // The event iteration turns the car tail first, and from then on the
        // derivative is the one decided at each evaluation, bit for bit.
        let update = held.update_mode();
        assert_eq!(update.heading_change, Some((0.0, Heading::TailFirst)));
        assert_eq!(held.discrete_heading, Some(Heading::TailFirst));
        assert_eq!(held.evaluation(), after.evaluation());
        assert_eq!(
            held.update_mode().heading_change,
            None,
            "one iteration settles it"
        );
    }

    #[test]
    fn the_last_stages_evaluation_is_bitwise_the_one_computed_afresh() {
        let cases = [
            // cornering, creeping below v_blend, braking to a stop, parked
            (20.0, 0.04, 0.0, 0.3, 3),
            (0.6, 0.3, 0.0, 0.2, 1),
            (1.5, -0.1, 6000.0, 0.0, 1),
            (0.0, 0.2, 0.0, 0.0, 1),
        ];
        for (v, delta, brake, phi, gear) in cases {
            let mut simulation = Simulation::default();
            simulation.variables.state.v = v;
            simulation.variables.inputs = Inputs {
                delta,
                F_B: brake,
                phi,
                v_wind: 3.0,
                gear,
            };
            let mut remembered = 0;
            for k in 1..=500 {
                // A new steering angle every 50 ms, as a driver would set it.
                if k % 50 == 0 {
                    simulation.variables.inputs.delta = -simulation.variables.inputs.delta;
                }
                simulation
                    .advance_to(f64::from(k) * 1e-3, 1e-6, |_| {})
                    .unwrap();
                let v = &simulation.variables;
                let held = HeldInputs::new(&v.parameters, &v.inputs);
                let motion = Motion::of(&v.parameters, &v.state, &v.inputs);
                let afresh = model::evaluate(&v.parameters, &v.state, &held, motion);
                if let Some(stored) = simulation.stored_evaluation() {
                    remembered += 1;
                    // Debug tells -0.0 from 0.0, which == does not.
                    let (stored, afresh) = (format!("{stored:?}"), format!("{afresh:?}"));
                    assert_eq!(stored, afresh, "{v:?}");
                }
                assert_eq!(simulation.evaluation(), afresh);
            }
            assert!(remembered > 400, "{v} m/s: remembered {remembered} of 500");
        }
    }
}
