//! The blocks of the documentation page that come from the model description,
//! so that the page cannot drift from what the FMU declares: the variables by
//! role, units, the default experiment, the capabilities of both
//! interfaces and the log categories. docs/fmu.md places each and says what
//! it means.

use super::html::{Row, Table, code, escape};
use crate::model_description::{Interface, ModelDescription, ScalarVariable, Unit};

/// Which table a variable is listed in.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Role {
    Input,
    /// A state of the equations of motion: the variable a `derivative`
    /// attribute names, or an output with `initial="exact"`, whose start
    /// value is the initial condition.
    State,
    /// A variable with a `derivative` attribute.
    StateDerivative,
    Output,
    Parameter,
    /// A variable the project's annotation marks as an event indicator.
    EventIndicator,
    Other,
}

impl Role {
    fn of(description: &ModelDescription, position: usize, variable: &ScalarVariable) -> Role {
        if variable.causality == "input" {
            return Role::Input;
        }
        if variable.derivative.is_some() {
            return Role::StateDerivative;
        }
        if variable.event_indicator.is_some() {
            return Role::EventIndicator;
        }
        let is_state = description
            .variables
            .iter()
            .any(|other| other.derivative == Some(position + 1));
        match (variable.causality.as_str(), variable.initial.as_deref()) {
            _ if is_state => Role::State,
            ("output", Some("exact")) => Role::State,
            ("output", _) => Role::Output,
            ("parameter", _) => Role::Parameter,
            _ => Role::Other,
        }
    }
}

const VARIABLE_HEADERS: [&str; 11] = [
    "Name",
    "Value reference",
    "Derivative of",
    "Type",
    "Description",
    "Unit",
    "Start",
    "Min",
    "Max",
    "Nominal",
    "Depends directly on",
];

/// The table of the inputs; `None` (no section) when there are none.
pub fn inputs(description: &ModelDescription) -> Option<String> {
    variables(description, Role::Input)
}

pub fn states(description: &ModelDescription) -> Option<String> {
    variables(description, Role::State)
}

pub fn state_derivatives(description: &ModelDescription) -> Option<String> {
    variables(description, Role::StateDerivative)
}

pub fn outputs(description: &ModelDescription) -> Option<String> {
    variables(description, Role::Output)
}

pub fn parameters(description: &ModelDescription) -> Option<String> {
    variables(description, Role::Parameter)
}

/// The table of the event indicator variables, in the order of
/// `ModelVariables`; `None` when there are none.
pub fn event_indicator_variables(description: &ModelDescription) -> Option<String> {
    variables(description, Role::EventIndicator)
}

/// Variables of no role docs/fmu.md describes, in a section of their own
/// inside the one about variables, which stays either way.
pub fn other_variables(description: &ModelDescription) -> Option<String> {
    let section = variables(description, Role::Other).map(|table| {
        format!(
            "<section id=\"other-variables\">\n<h4>Other variables</h4>\n<p>Variables whose \
             causality is neither input, output nor parameter.</p>\n{table}</section>\n"
        )
    });
    Some(section.unwrap_or_default())
}

fn variables(description: &ModelDescription, role: Role) -> Option<String> {
    has_variables(description, role).then(|| variable_table(description, role))
}

fn has_variables(description: &ModelDescription, role: Role) -> bool {
    description
        .variables
        .iter()
        .enumerate()
        .any(|(position, variable)| Role::of(description, position, variable) == role)
}

fn variable_table(description: &ModelDescription, role: Role) -> String {
    let mut table = Table::new("variables", &VARIABLE_HEADERS);
    for (position, variable) in description.variables.iter().enumerate() {
        if Role::of(description, position, variable) == role {
            table.push(variable_row(description, position, variable));
        }
    }
    table.render()
}

fn variable_row(description: &ModelDescription, position: usize, variable: &ScalarVariable) -> Row {
    let attributes = description.effective_attributes(variable);
    let optional = |value: &Option<String>| value.as_deref().map(escape).unwrap_or_default();
    Row {
        id: Some(format!("variable-{}", variable.name)),
        cells: vec![
            code(&variable.name),
            escape(&variable.value_reference.to_string()),
            state_cell(description, variable),
            type_cell(variable),
            optional(&variable.description),
            unit_cell(
                attributes.unit.as_deref(),
                attributes.display_unit.as_deref(),
            ),
            start_cell(description, variable),
            optional(&attributes.min),
            optional(&attributes.max),
            optional(&attributes.nominal),
            dependencies_cell(description, position),
        ],
    }
}

/// For a state derivative, a link to the row of its state.
fn state_cell(description: &ModelDescription, variable: &ScalarVariable) -> String {
    let Some(index) = variable.derivative else {
        return String::new();
    };
    match description.variable_at(index) {
        Some(state) => variable_link(state),
        None => format!("index {index} (no such variable)"),
    }
}

/// The variable's name, linked to its row in the variable tables.
pub fn variable_link(variable: &ScalarVariable) -> String {
    format!(
        "<a href=\"#variable-{}\">{}</a>",
        escape(&variable.name),
        code(&variable.name)
    )
}

/// The value type over its variability, e.g. "Integer" over "discrete".
fn type_cell(variable: &ScalarVariable) -> String {
    let kind = match (variable.kind.as_str(), &variable.declared_type) {
        ("Enumeration", Some(declared)) => format!("Enumeration {}", code(declared)),
        (kind, _) => escape(kind),
    };
    format!(
        "{kind}<br /><small>{}</small>",
        escape(&variable.variability)
    )
}

/// "rad (display deg)": the unit values are in, and the one tools show.
fn unit_cell(unit: Option<&str>, display_unit: Option<&str>) -> String {
    match (unit, display_unit) {
        (Some(unit), Some(display)) if display != unit => {
            format!("{} (display {})", code(unit), code(display))
        }
        (Some(unit), _) => code(unit),
        (None, _) => String::new(),
    }
}

/// The start value; for an enumeration also the name of the item it selects.
fn start_cell(description: &ModelDescription, variable: &ScalarVariable) -> String {
    let Some(start) = &variable.start else {
        return String::new();
    };
    let item = variable
        .declared_type
        .as_deref()
        .and_then(|name| description.simple_type(name))
        .and_then(|simple_type| simple_type.items.iter().find(|item| item.value == *start));
    match item {
        Some(item) => format!("{} ({})", escape(start), code(&item.name)),
        None => escape(start),
    }
}

/// For outputs and state derivatives, the variables `ModelStructure` says
/// they depend on directly.
fn dependencies_cell(description: &ModelDescription, position: usize) -> String {
    let Some(unknown) = description.structure_unknown(position) else {
        return String::new();
    };
    let Some(dependencies) = &unknown.dependencies else {
        return "all (not declared)".to_string();
    };
    if dependencies.is_empty() {
        return "none".to_string();
    }
    dependencies
        .iter()
        .map(|&index| match description.variable_at(index) {
            Some(variable) => code(&variable.name),
            None => format!("index {index} (no such variable)"),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

pub fn units(description: &ModelDescription) -> Option<String> {
    Some(units_table(&description.units))
}

fn units_table(units: &[Unit]) -> String {
    let mut table = Table::new("units", &["Unit", "In SI base units", "Display units"]);
    for unit in units {
        table.push(Row {
            id: None,
            cells: vec![code(&unit.name), base_units(unit), display_units(unit)],
        });
    }
    table.render()
}

/// The `BaseUnit` exponents as a product, e.g. kg m<sup>2</sup> s<sup>-2</sup>.
fn base_units(unit: &Unit) -> String {
    let mut factors: Vec<String> = Vec::new();
    for (name, value) in &unit.base_unit {
        match name.as_str() {
            "factor" => factors.insert(0, escape(value)),
            "offset" => factors.push(format!("+ {}", escape(value))),
            _ if value == "1" => factors.push(escape(name)),
            _ => factors.push(format!("{}<sup>{}</sup>", escape(name), escape(value))),
        }
    }
    if factors.is_empty() {
        "1 (dimensionless)".to_string()
    } else {
        factors.join(" ")
    }
}

/// Each display unit with its conversion, which FMI defines as
/// `display value = factor * value + offset`.
fn display_units(unit: &Unit) -> String {
    unit.display_units
        .iter()
        .map(|display| {
            let factor = escape(display.factor.as_deref().unwrap_or("1"));
            let (name, base) = (code(&display.name), code(&unit.name));
            match display.offset.as_deref() {
                None => format!("{name}: 1 {base} = {factor} {name}"),
                Some(offset) => format!(
                    "{name}: x {base} = ({factor} x + {}) {name}",
                    escape(offset)
                ),
            }
        })
        .collect::<Vec<_>>()
        .join("<br />")
}

pub fn default_experiment(description: &ModelDescription) -> Option<String> {
    Some(match &description.default_experiment {
        Some(attributes) => attribute_table(attributes),
        None => "<p>The model declares no default experiment.</p>\n".to_string(),
    })
}

/// The attributes of `<ModelExchange>` and `<CoSimulation>` side by side, one
/// row per attribute name in the order the elements give them.
pub fn capabilities(description: &ModelDescription) -> Option<String> {
    capability_table(
        "capabilities",
        [&description.model_exchange, &description.co_simulation],
    )
}

/// The attributes of FMI 3.0's `ModelExchange` and `CoSimulation`, as the
/// FMI 3.0 model description translated from this one declares them.
pub fn fmi3_capabilities(description: &ModelDescription) -> Option<String> {
    match crate::model_description::fmi3_interfaces(description) {
        Ok((model_exchange, co_simulation)) => {
            capability_table("fmi3-capabilities", [&model_exchange, &co_simulation])
        }
        Err(error) => Some(format!(
            "<p>The FMI 3.0 model description cannot be written: {}</p>\n",
            escape(&error)
        )),
    }
}

/// The attributes of the interfaces `[model exchange, co-simulation]`, side
/// by side, in a table of the class `class`.
fn capability_table(class: &'static str, interfaces: [&Option<Interface>; 2]) -> Option<String> {
    if interfaces.iter().all(|interface| interface.is_none()) {
        return Some(
            "<p>The model description has neither a <code>ModelExchange</code> nor a \
             <code>CoSimulation</code> element.</p>\n"
                .to_string(),
        );
    }
    let value_of = |interface: &Option<Interface>, name: &str| -> Option<String> {
        let interface = interface.as_ref()?;
        if name == "modelIdentifier" {
            return Some(interface.model_identifier.clone());
        }
        interface
            .capabilities
            .iter()
            .find(|(key, _)| key == name)
            .map(|(_, value)| value.clone())
    };
    let mut names = vec!["modelIdentifier".to_string()];
    for interface in interfaces.iter().copied().flatten() {
        for (name, _) in &interface.capabilities {
            if !names.contains(name) {
                names.push(name.clone());
            }
        }
    }
    let mut table = Table::new(class, &["Attribute", "Model Exchange", "Co-Simulation"]);
    for name in &names {
        let mut cells = vec![code(name)];
        for interface in interfaces {
            cells.push(
                value_of(interface, name)
                    .map(|value| code(&value))
                    .unwrap_or_default(),
            );
        }
        table.push(Row { id: None, cells });
    }
    Some(table.render())
}

pub fn log_categories(description: &ModelDescription) -> Option<String> {
    let mut table = Table::new("log-categories", &["Category", "Description"]);
    for category in &description.log_categories {
        table.push(Row {
            id: None,
            cells: vec![
                code(&category.name),
                category
                    .description
                    .as_deref()
                    .map(escape)
                    .unwrap_or_default(),
            ],
        });
    }
    Some(table.render())
}

fn attribute_table(attributes: &[(String, String)]) -> String {
    let mut table = Table::new("attributes", &["Attribute", "Value"]);
    for (name, value) in attributes {
        table.push(Row {
            id: None,
            cells: vec![code(name), code(value)],
        });
    }
    table.render()
}
