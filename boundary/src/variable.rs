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

/// Whether every value reference in `vrs` is a variable of the FMI type
/// `kind`, before any value is read or set (for a type the FMU has no
/// variable of, only an empty request succeeds); the refusal of the first
/// that is not.
pub fn all_of_kind<V: Described>(logger: &impl Log, vrs: &[ValueReference], kind: Kind) -> Outcome {
    for &vr in vrs {
        of_kind::<V>(logger, vr, kind)?;
    }
    Ok(Success::Ok)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::RecordingLogger;

    /// Two variables as a model description could give them: an input
    /// steering angle in [-0.5, 0.5] and an Integer parameter code in 1..=2.
    #[derive(Debug, PartialEq)]
    struct Row {
        name: &'static str,
        kind: Kind,
        range: (Option<f64>, Option<f64>),
        input: bool,
    }

    static ROWS: [Row; 2] = [
        Row {
            name: "delta",
            kind: Kind::Real,
            range: (Some(-0.5), Some(0.5)),
            input: true,
        },
        Row {
            name: "code",
            kind: Kind::Integer,
            range: (Some(1.0), Some(2.0)),
            input: false,
        },
    ];

    impl Described for Row {
        fn find(vr: ValueReference) -> Option<&'static Row> {
            ROWS.get(usize::try_from(vr).ok()?)
        }
        fn name(&self) -> &'static str {
            self.name
        }
        fn kind(&self) -> Kind {
            self.kind
        }
        fn min(&self) -> Option<f64> {
            self.range.0
        }
        fn max(&self) -> Option<f64> {
            self.range.1
        }
        fn is_input(&self) -> bool {
            self.input
        }
    }

    #[test]
    fn an_input_outside_its_range_is_clamped_and_anything_else_outside_it_refused() {
        let (delta, code) = (&ROWS[0], &ROWS[1]);
        assert_eq!(admit_real(delta, 0.25, 0.0), Ok(Stored::AsGiven));
        assert_eq!(admit_real(delta, 0.7, 0.0), Ok(Stored::Clamped(0.5)));
        assert_eq!(admit_real(delta, -2.0, 0.0), Ok(Stored::Clamped(-0.5)));
        let refusal = admit_real(delta, f64::NAN, 0.1).unwrap_err();
        assert_eq!(
            refusal.message(),
            "delta = NaN is not a finite number; the value stays 0.1"
        );
        assert_eq!(admit_integer(code, 2, Some(1)), Ok(2));
        let refusal = admit_integer(code, 3, Some(1)).unwrap_err();
        assert_eq!(
            refusal.message(),
            "code = 3 is outside its range [1, 2]; the value stays 1"
        );
        assert_eq!(
            clamped_warning(delta, 0.7, 0.5),
            "delta = 0.7 is outside its range [-0.5, 0.5]; using 0.5 (further clamping of delta \
             is not logged again)"
        );
    }

    #[test]
    fn an_open_range_reads_as_an_interval_to_infinity() {
        let open = Row {
            name: "v",
            kind: Kind::Real,
            range: (Some(0.0), None),
            input: true,
        };
        assert_eq!(open.range_text(), "[0, inf)");
        assert!(open.contains(1e300));
        assert_eq!(open.clamp(-1.0), 0.0);
    }

    #[test]
    fn a_value_reference_of_another_type_or_of_none_is_refused_naming_the_functions() {
        let logger = RecordingLogger::default();
        assert_eq!(of_kind::<Row>(&logger, 0, Kind::Real), Ok(&ROWS[0]));
        let refusal = of_kind::<Row>(&logger, 1, Kind::Real).unwrap_err();
        assert_eq!(
            refusal.message(),
            "code (value reference 1) is an Int32, not a Float64; use GetInt32/SetInt32"
        );
        let refusal = of_kind::<Row>(&logger, 2, Kind::Real).unwrap_err();
        assert_eq!(
            refusal.message(),
            "value reference 2 is not a variable of this FMU"
        );
        assert_eq!(refuse_type::<Row>(&logger, &[], "Float32"), Ok(Success::Ok));
        let refusal = refuse_type::<Row>(&logger, &[0], "Float32").unwrap_err();
        assert_eq!(
            refusal.message(),
            "delta (value reference 0) is a Float64, not a Float32; this FMU has no Float32 \
             variables; use GetFloat64/SetFloat64"
        );
    }
}
