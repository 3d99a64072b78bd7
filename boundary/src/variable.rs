//! What the boundary knows of an FMU's variables: their types, which each
//! face names in its standard's words, and their value references.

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
