//! What the boundary knows of an FMU's variables: their types, which each
//! face names in its standard's words, and their value references; what an
//! FMU's description of a variable must tell, and the admission of the values
//! an importer gives for it against its range.

use std::fmt::Display;

use crate::log::{Function, Log};
use crate::status::{Outcome, Refusal, Success};

/// An FMI value reference.
pub type ValueReference = u32;

/// The type of a variable; each FMI face names it in its standard's words
/// (`Real` and `Float64`, `Integer` and `Int32`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

/// What the boundary needs of one variable of an FMU's model description to
/// check what an importer gives for it: its name, type, range and whether it
/// is an input. Each FMU's generated `Variable` implements it, so that the
/// admission of values, their clamping and the messages about them are the
/// same for every FMU.
pub trait Described: Sized + 'static {
    /// The variable with this value reference, if there is one.
    fn find(vr: ValueReference) -> Option<&'static Self>;
    /// Its name in the model description.
    fn name(&self) -> &'static str;
    /// Its type.
    fn kind(&self) -> Kind;
    /// The `min` attribute, if the description gives one.
    fn min(&self) -> Option<f64>;
    /// The `max` attribute, if the description gives one.
    fn max(&self) -> Option<f64>;
    /// Whether its causality is `input`: an input outside its range is
    /// clamped, anything else outside it refused.
    fn is_input(&self) -> bool;

    /// Whether a value lies within `[min, max]`.
    fn contains(&self, value: f64) -> bool {
        self.min().is_none_or(|min| value >= min) && self.max().is_none_or(|max| value <= max)
    }

    /// The value moved into `[min, max]`.
    fn clamp(&self, value: f64) -> f64 {
        let value = self.min().map_or(value, |min| value.max(min));
        self.max().map_or(value, |max| value.min(max))
    }

    /// The range as text for messages, e.g. `[-0.5, 0.5]` or `[1, inf)`.
    fn range_text(&self) -> String {
        let min = self.min().map_or("(-inf".to_owned(), |m| format!("[{m}"));
        let max = self.max().map_or("inf)".to_owned(), |m| format!("{m}]"));
        format!("{min}, {max}")
    }
}

/// How a value given for a Real variable will be stored.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stored {
    AsGiven,
    Clamped(f64),
}

/// The variable behind `vr`, if it is of the FMI type `kind`; otherwise a
/// refusal that names the functions for its type in the logger's standard.
pub fn of_kind<V: Described>(
    logger: &impl Log,
    vr: ValueReference,
    kind: Kind,
) -> Outcome<&'static V> {
    let variable =
        V::find(vr).ok_or_else(|| format!("value reference {vr} is not a variable of this FMU"))?;
    if variable.kind() != kind {
        let name = |kind| logger.type_name(kind);
        return Err(Refusal::error(format!(
            "{} (value reference {vr}) is {}, not {}; use {}/{}",
            variable.name(),
            with_article(name(variable.kind())),
            with_article(name(kind)),
            logger.function_name(Function::Get(variable.kind())),
            logger.function_name(Function::Set(variable.kind()))
        )));
    }
    Ok(variable)
}

/// Reads or sets values of a type the face has and the model description
/// gives no variable of (FMI 3.0's `Float32`, `Binary`, `Clock`, ...): only
/// an empty request succeeds.
pub fn refuse_type<V: Described>(
    logger: &impl Log,
    vrs: &[ValueReference],
    type_name: &str,
) -> Outcome {
    let Some(&vr) = vrs.first() else {
        return Ok(Success::Ok);
    };
    let variable =
        V::find(vr).ok_or_else(|| format!("value reference {vr} is not a variable of this FMU"))?;
    Err(Refusal::error(format!(
        "{} (value reference {vr}) is {}, not {}; this FMU has no {type_name} variables; \
         use {}/{}",
        variable.name(),
        with_article(logger.type_name(variable.kind())),
        with_article(type_name),
        logger.function_name(Function::Get(variable.kind())),
        logger.function_name(Function::Set(variable.kind()))
    )))
}

/// Whether `value` may be stored in `variable`, and how: a finite value
/// within the range as given, outside it clamped for an input and refused
/// otherwise. `current` is the value the variable keeps if it is refused.
pub fn admit_real(variable: &impl Described, value: f64, current: f64) -> Outcome<Stored> {
    if !value.is_finite() {
        return Err(Refusal::error(format!(
            "{} = {value} is not a finite number; the value stays {current}",
            variable.name()
        )));
    }
    if variable.contains(value) {
        Ok(Stored::AsGiven)
    } else if variable.is_input() {
        Ok(Stored::Clamped(variable.clamp(value)))
    } else {
        Err(outside_range(variable, value, current))
    }
}

/// The value to store for `value` in an Integer variable: within the range
/// as given; outside it clamped for an input, refused otherwise (for a
/// parameter whose range is the set of its codes, a code it does not have).
/// `current` is the value the variable keeps if it is refused, if it has one.
pub fn admit_integer(variable: &impl Described, value: i32, current: Option<i32>) -> Outcome<i32> {
    let value_f64 = f64::from(value);
    if variable.contains(value_f64) {
        Ok(value)
    } else if variable.is_input() {
        // The range of an Integer is made of integers, so the clamped value is one.
        Ok(variable.clamp(value_f64) as i32)
    } else {
        let current = current.map_or("unset".to_owned(), |current| current.to_string());
        Err(outside_range(variable, value, current))
    }
}

/// The warning that an input was clamped from `given` to `stored`, which an
/// instance logs once per variable and run.
pub fn clamped_warning(
    variable: &impl Described,
    given: impl Display,
    stored: impl Display,
) -> String {
    format!(
        "{} = {given} is outside its range {}; using {stored} (further clamping of {} is not \
         logged again)",
        variable.name(),
        variable.range_text(),
        variable.name()
    )
}

fn outside_range(variable: &impl Described, value: impl Display, current: impl Display) -> Refusal {
    Refusal::error(format!(
        "{} = {value} is outside its range {}; the value stays {current}",
        variable.name(),
        variable.range_text()
    ))
}

fn with_article(word: &str) -> String {
    let article = if word.starts_with(['A', 'E', 'I', 'O', 'U']) {
        "an"
    } else {
        "a"
    };
    format!("{article} {word}")
}

/// The look-up and the [`Described`] implementation of an FMU's generated
/// table of variables, written once for every FMU: expanded in the module
/// that defines `struct Variable` (with the fields `name`, `value_reference`,
/// `kind`, `causality`, `min` and `max`, and a `Causality` with an `Input`)
/// and includes the build script's `VARIABLES` and `POSITIONS`.
///
/// It gives `Variable::find`, one look-up in `POSITIONS` (the FMI getters
/// and setters look up every value reference at every step),
/// `Variable::index`, and the `NO_VARIABLE` entry of `POSITIONS`.
#[macro_export]
macro_rules! variable_table {
    () => {
        impl Variable {
            /// The variable with this value reference, if there is one: one
            /// lookup in a table that the build script writes.
            pub fn find(vr: $crate::ValueReference) -> Option<&'static Variable> {
                match POSITIONS.get(usize::try_from(vr).ok()?) {
                    Some(&NO_VARIABLE) | None => None,
                    Some(&position) => Some(&VARIABLES[usize::from(position)]),
                }
            }

            /// Where this variable stands in [`VARIABLES`].
            pub fn index(&self) -> usize {
                usize::from(POSITIONS[self.value_reference as usize])
            }
        }

        /// What the boundary's admission of values needs of a variable: its
        /// range and whether it is an input (the range methods `contains`,
        /// `clamp` and `range_text` come with it).
        impl $crate::Described for Variable {
            fn find(vr: $crate::ValueReference) -> Option<&'static Variable> {
                Variable::find(vr)
            }

            fn name(&self) -> &'static str {
                self.name
            }

            fn kind(&self) -> $crate::Kind {
                self.kind
            }

            fn min(&self) -> Option<f64> {
                self.min
            }

            fn max(&self) -> Option<f64> {
                self.max
            }

            fn is_input(&self) -> bool {
                self.causality == Causality::Input
            }
        }

        /// The entry of `POSITIONS` for a value reference that names no variable.
        const NO_VARIABLE: u16 = u16::MAX;
    };
}
