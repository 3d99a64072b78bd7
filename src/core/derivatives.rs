//! Directional derivatives: the Jacobian of the unknowns with respect to
//! the knowns, times the importer's seed, exact to rounding (forward-mode
//! automatic differentiation of the model, see [`crate::model::tangent`]).
//!
//! The knowns and unknowns are those of the standard (FMI 2.0.4, 2.1.9), at
//! the instance's current time, state, inputs and mode:
//!
//! - Model Exchange: knowns are the continuous states and the Real inputs;
//!   unknowns are the state derivatives and the outputs, the states among
//!   them (whose derivative with respect to themselves is 1).
//! - Co-Simulation: knowns are the Real inputs, unknowns the outputs, with
//!   the state held: the direct feed-through of an input to an output at a
//!   communication point. The states, outputs too, do not move with an
//!   input at the same instant. The state derivatives, locals here, may be
//!   asked for as well: their feed-through from the inputs.
//!
//! The discrete input `gear` and the parameters are no knowns: a gear has no
//! derivative, and the parameters enter the model as constants.

use crate::core::instance::{Instance, OK, refuse};
use crate::core::{InterfaceKind, Log, Outcome};
use crate::interface::{Kind, Role, ValueReference, Variable, Variables};
use crate::model::{self, Inputs, State, StateVector};

impl<L: Log> Instance<L> {
    /// The directional derivative `dv_unknown = J * dv_known`. Nothing is
    /// written unless every value reference is admissible.
    pub fn get_directional_derivative(
        &self,
        unknowns: &[ValueReference],
        knowns: &[ValueReference],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Outcome {
        let mut seed = zero_direction();
        for (&vr, &dv) in knowns.iter().zip(dv_known) {
            let variable = self.known(vr)?;
            if !dv.is_finite() {
                return refuse(format!(
                    "dvKnown for {} is {dv}; a seed must be a finite number",
                    variable.name
                ));
            }
            if let Some(slot) = seed.real_mut(vr) {
                *slot += dv;
            }
        }
        for &vr in unknowns {
            unknown(vr)?;
        }
        let simulation = &self.current.simulation;
        let v = &simulation.variables;
        let d = model::tangent(
            &v.parameters,
            &v.state,
            &v.inputs,
            simulation.mode(),
            &seed.state,
            &seed.inputs,
        )
        .directional;
        for (&vr, value) in unknowns.iter().zip(dv_unknown.iter_mut()) {
            let derivative = d
                .outputs
                .real(vr)
                .or_else(|| d.derivatives.derivative(vr))
                .or_else(|| seed.real(vr))
                .ok_or_else(|| format!("value reference {vr} has no directional derivative"))?;
            if !derivative.is_finite() {
                let name = Variable::find(vr).map_or("?", |v| v.name);
                return refuse(format!(
                    "the directional derivative of {name} is {derivative}: the state, inputs \
                     and parameters are beyond what f64 can evaluate the model at"
                ));
            }
            *value = derivative;
        }
        OK
    }

    /// The adjoint derivative `sensitivity = Jᵀ * seed`, with `seed` over the
    /// unknowns and `sensitivity` over the knowns (FMI 3.0,
    /// `fmi3GetAdjointDerivative`). It is built from the same forward-mode
    /// derivatives as [`Instance::get_directional_derivative`], one column of
    /// `J` per known, so that `vᵀ(J u) = (Jᵀ v)ᵀ u` holds to rounding. Nothing
    /// is written unless every value reference and seed is admissible.
    pub fn get_adjoint_derivative(
        &self,
        unknowns: &[ValueReference],
        knowns: &[ValueReference],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Outcome {
        for (&vr, &w) in unknowns.iter().zip(seed) {
            let variable = unknown(vr)?;
            if !w.is_finite() {
                return refuse(format!(
                    "the seed for {} is {w}; a seed must be a finite number",
                    variable.name
                ));
            }
        }
        let mut unit = vec![0.0; knowns.len()];
        let mut column = vec![0.0; unknowns.len()];
        let mut result = vec![0.0; knowns.len()];
        for (j, total) in result.iter_mut().enumerate() {
            unit[j] = 1.0;
            self.get_directional_derivative(unknowns, knowns, &unit, &mut column)?;
            unit[j] = 0.0;
            *total = column.iter().zip(seed).map(|(d, w)| d * w).sum();
        }
        sensitivity.copy_from_slice(&result);
        OK
    }

    /// The variable behind a known's value reference, if this interface
    /// differentiates with respect to it.
    fn known(&self, vr: ValueReference) -> Outcome<&'static Variable> {
        let variable = Variable::find(vr)
            .ok_or_else(|| format!("value reference {vr} is not a variable of this FMU"))?;
        let name = variable.name;
        let admissible = match (variable.role, self.interface) {
            (Role::Input, _) => variable.kind == Kind::Real,
            (Role::State, InterfaceKind::ModelExchange) => true,
            _ => false,
        };
        if admissible {
            return Ok(variable);
        }
        let knowns = match self.interface {
            InterfaceKind::ModelExchange => "the continuous states and the Real inputs",
            InterfaceKind::CoSimulation => "the Real inputs",
        };
        refuse(format!(
            "{name} (value reference {vr}) is no known of a directional derivative; \
             in {} they are {knowns}",
            self.interface
        ))
    }
}

/// The variable behind an unknown's value reference, if it is one: a state
/// derivative, an output or a state.
fn unknown(vr: ValueReference) -> Outcome<&'static Variable> {
    let variable = Variable::find(vr)
        .ok_or_else(|| format!("value reference {vr} is not a variable of this FMU"))?;
    match variable.role {
        Role::Output | Role::Derivative | Role::State => Ok(variable),
        Role::Input | Role::Parameter | Role::EventIndicator => refuse(format!(
            "{} (value reference {vr}) is no unknown of a directional derivative; \
             the unknowns are the outputs and the state derivatives",
            variable.name
        )),
    }
}

/// Variables whose state and inputs are all 0: a seed to add the importer's to.
fn zero_direction() -> Variables {
    let mut direction = Variables {
        state: State::from_vector(&StateVector::zeros()),
        ..Variables::default()
    };
    direction.inputs = Inputs {
        delta: 0.0,
        F_B: 0.0,
        phi: 0.0,
        v_wind: 0.0,
        ..direction.inputs
    };
    direction
}

#[cfg(test)]
mod tests {
    use crate::core::InterfaceKind;
    use crate::core::test_logger::test_instance;
    use crate::interface::vr;

    #[test]
    fn the_adjoint_is_the_transpose_of_the_directional_derivative() {
        let mut instance = test_instance(InterfaceKind::ModelExchange);
        instance
            .set_real(&[vr::delta, vr::phi], &[0.05, 0.4])
            .unwrap();
        instance.enter_initialization_mode().unwrap();
        instance.exit_initialization_mode().unwrap();
        let knowns = [vr::v, vr::beta, vr::w_z, vr::delta, vr::phi];
        let unknowns = [vr::der_v, vr::der_beta, vr::der_w_z, vr::a_y];
        let u = [0.3, -1.2, 0.7, 2.0, -0.5];
        let w = [1.5, 0.25, -2.0, 0.125];
        let mut ju = [0.0; 4];
        instance
            .get_directional_derivative(&unknowns, &knowns, &u, &mut ju)
            .unwrap();
        let mut jtw = [0.0; 5];
        instance
            .get_adjoint_derivative(&unknowns, &knowns, &w, &mut jtw)
            .unwrap();
        let left: f64 = w.iter().zip(&ju).map(|(a, b)| a * b).sum();
        let right: f64 = jtw.iter().zip(&u).map(|(a, b)| a * b).sum();
        assert!(left.abs() > 1e-3, "a degenerate check: {left}");
        assert!(
            (left - right).abs() <= 1e-12 * left.abs(),
            "wᵀ(Ju) = {left}, (Jᵀw)ᵀu = {right}"
        );
    }

    #[test]
    fn an_adjoint_seed_that_is_not_finite_is_refused_and_nothing_written() {
        let instance = test_instance(InterfaceKind::CoSimulation);
        let mut sensitivity = [7.0];
        let refusal = instance
            .get_adjoint_derivative(&[vr::a_y], &[vr::delta], &[f64::NAN], &mut sensitivity)
            .unwrap_err();
        assert!(
            refusal.message().contains("the seed for a_y is NaN"),
            "{refusal}"
        );
        assert_eq!(sensitivity, [7.0]);
    }
}
