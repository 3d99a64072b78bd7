//! Reads `modelDescription.xml` into plain structs, and checks what every
//! user of it relies on: the one reader of the workspace. The FMU's build
//! script generates the code's tables from it, the xtask packs, documents and
//! drives the FMU with it, and the raw-ABI tests look variables up in it.
//!
//! Numbers stay the strings the file spells them as, so the documentation
//! shows exactly what an importer reads; [`number`] and the `_number`
//! accessors give them as `f64`. Parsing checks that the description is
//! consistent (required attributes, value references and names used once, a
//! type element and, where FMI 2.0 needs one, a start value on every
//! variable, numbers that are numbers, declared types and derivatives that
//! exist); it is not a validator of the whole standard: fmpy's
//! `validate_fmu` checks the rest.
//!
//! The project's annotation of a variable (`<Tool name="SingleTrack">`, see
//! [`ANNOTATION_TOOL`]) says what FMI 2.0 has no words for: which variables
//! are the event indicators, and which Integers hold an Enumeration's codes.
//! With it, [`fmi3::fmi3_model_description`] writes the FMI 3.0 model
//! description from this FMI 2.0 one.

pub mod codegen;
pub mod fmi3;

use std::collections::{HashMap, HashSet};

use quick_xml::Reader;
use quick_xml::events::{BytesStart, Event};

/// Attribute names and values in document order.
pub type AttributeList = Vec<(String, String)>;

#[derive(Debug)]
pub struct ModelDescription {
    pub fmi_version: String,
    pub model_name: String,
    pub guid: String,
    pub description: Option<String>,
    pub author: Option<String>,
    pub version: Option<String>,
    pub copyright: Option<String>,
    pub license: Option<String>,
    pub generation_tool: Option<String>,
    /// `variableNamingConvention`, if given (FMI's default is `flat`).
    pub variable_naming_convention: Option<String>,
    /// Set when the FMU is packed, from the commit.
    pub generation_date_and_time: Option<String>,
    /// `numberOfEventIndicators`; 0 when the attribute is absent.
    pub number_of_event_indicators: usize,
    pub model_exchange: Option<Interface>,
    pub co_simulation: Option<Interface>,
    pub units: Vec<Unit>,
    pub types: Vec<SimpleType>,
    pub log_categories: Vec<LogCategory>,
    pub default_experiment: Option<AttributeList>,
    pub variables: Vec<ScalarVariable>,
    /// `<ModelStructure><Outputs>`.
    pub outputs: Vec<Unknown>,
    /// `<ModelStructure><Derivatives>`: their order is the order of the
    /// continuous states in Model Exchange's arrays.
    pub derivatives: Vec<Unknown>,
    /// `<ModelStructure><InitialUnknowns>`.
    pub initial_unknowns: Vec<Unknown>,
}

/// `<ModelExchange>` or `<CoSimulation>`: one interface the binary implements.
#[derive(Debug)]
pub struct Interface {
    pub model_identifier: String,
    /// Every other attribute of the element: the capability flags.
    pub capabilities: AttributeList,
}

#[derive(Debug)]
pub struct Unit {
    pub name: String,
    /// Exponents of the SI base units (and `factor`, `offset`).
    pub base_unit: AttributeList,
    pub display_units: Vec<DisplayUnit>,
}

#[derive(Debug)]
pub struct DisplayUnit {
    pub name: String,
    pub factor: Option<String>,
    pub offset: Option<String>,
}

/// The attributes a variable inherits from its declared type unless it sets
/// them itself (FMI 2.0, section 2.2.3).
#[derive(Clone, Debug, Default)]
pub struct TypeAttributes {
    pub quantity: Option<String>,
    pub unit: Option<String>,
    pub display_unit: Option<String>,
    pub min: Option<String>,
    pub max: Option<String>,
    pub nominal: Option<String>,
}

#[derive(Debug)]
pub struct SimpleType {
    pub name: String,
    pub description: Option<String>,
    /// `Real`, `Integer`, `Boolean`, `String` or `Enumeration`.
    pub kind: String,
    pub attributes: TypeAttributes,
    pub items: Vec<EnumerationItem>,
}

#[derive(Debug)]
pub struct EnumerationItem {
    pub name: String,
    pub value: String,
    pub description: Option<String>,
}

#[derive(Debug)]
pub struct LogCategory {
    pub name: String,
    pub description: Option<String>,
}

#[derive(Debug)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub description: Option<String>,
    pub causality: String,
    pub variability: String,
    pub initial: Option<String>,
    /// `Real`, `Integer`, `Boolean`, `String` or `Enumeration`.
    pub kind: String,
    pub declared_type: Option<String>,
    pub start: Option<String>,
    /// For a state derivative, the 1-based `ModelVariables` index of its
    /// state (the `derivative` attribute of `<Real>`).
    pub derivative: Option<usize>,
    pub attributes: TypeAttributes,
    /// For an event indicator, its 0-based position among the event
    /// indicators (the order of `fmi2GetEventIndicators`): the position of
    /// its `<EventIndicator variable="..."/>` in the project's annotation.
    pub event_indicator: Option<usize>,
    /// For an Integer that holds the codes of an Enumeration type, the name
    /// of that type, from the project's annotation
    /// `<Enumeration variable="..." declaredType="..."/>`: an Enumeration in
    /// FMI 3.0 and a Rust enum in the code, an Integer in FMI 2.0 (which
    /// libcosim reads).
    pub enumeration: Option<String>,
    /// The attributes of `<ScalarVariable>` and of its type element that the
    /// fields above do not hold (`canHandleMultipleSetPerTimeInstant`,
    /// `relativeQuantity`, `unbounded`, `reinit`), in document order.
    pub other_attributes: AttributeList,
}

/// The `name` of the `<Tool>` of `<VendorAnnotations>` that says what FMI 2.0
/// cannot: which variables are event indicators (FMI 3.0 declares them as
/// variables) and which Integers hold an Enumeration's codes. Its one child,
/// `<Variables>` (FMI 2.0 allows a tool one element), lists them:
///
/// ```xml
/// <Tool name="SingleTrack"><Variables>
///   <EventIndicator variable="z"/>
///   <Enumeration variable="law" declaredType="Law"/>
/// </Variables></Tool>
/// ```
///
/// It annotates the model description rather than each variable because
/// some importers (the `fmi` crate) refuse `<Annotations>` in a
/// `<ScalarVariable>`. Other tools' annotations are ignored; an element of
/// this one the reader does not know is an error.
pub const ANNOTATION_TOOL: &str = "SingleTrack";

/// One `<Unknown>` of `<ModelStructure>`: of `<Outputs>`, `<Derivatives>` or
/// `<InitialUnknowns>`.
#[derive(Debug)]
pub struct Unknown {
    /// 1-based index into `ModelVariables`.
    pub index: usize,
    /// 1-based indices of the variables this unknown depends on directly;
    /// `None` when the attribute is absent, which means "on everything".
    pub dependencies: Option<Vec<usize>>,
    /// `dependenciesKind` as written, one word per dependency, if given.
    pub dependencies_kind: Option<String>,
}

impl ModelDescription {
    /// Parses the text of a model description. Errors name the line.
    pub fn parse(xml: &str) -> Result<Self, String> {
        let mut parser = Parser::default();
        let mut reader = Reader::from_str(xml);
        loop {
            let event = reader.read_event().map_err(|error| {
                let line = line_of(xml, reader.error_position());
                format!("line {line}: the XML is not well-formed: {error}")
            })?;
            // Counted only for a message: counting every event's line would
            // take time quadratic in the length of the file.
            let position = reader.buffer_position();
            let at_line = |message: String| format!("line {}: {message}", line_of(xml, position));
            match event {
                Event::Start(element) => {
                    parser.open(&element, &reader).map_err(at_line)?;
                    parser.parents.push(element_name(&element));
                }
                Event::Empty(element) => parser.open(&element, &reader).map_err(at_line)?,
                Event::End(_) => {
                    let closed = parser.parents.pop();
                    parser.in_annotation &= closed.as_deref() != Some("Tool");
                }
                Event::Eof => break,
                _ => {}
            }
        }
        parser.finish()
    }

    pub fn simple_type(&self, name: &str) -> Option<&SimpleType> {
        self.types
            .iter()
            .find(|simple_type| simple_type.name == name)
    }

    /// The variable's unit, bounds and nominal value, taking those it does not
    /// set from its declared type.
    pub fn effective_attributes(&self, variable: &ScalarVariable) -> TypeAttributes {
        let declared = variable
            .declared_type
            .as_deref()
            .and_then(|name| self.simple_type(name));
        match declared {
            Some(simple_type) => variable.attributes.or_inherit(&simple_type.attributes),
            None => variable.attributes.clone(),
        }
    }

    /// The variable at a 1-based `ModelVariables` index, as `ModelStructure`
    /// counts them.
    pub fn variable_at(&self, index: usize) -> Option<&ScalarVariable> {
        index.checked_sub(1).and_then(|i| self.variables.get(i))
    }

    /// The `ModelStructure` entry, among the outputs and the derivatives, of
    /// the variable at a 0-based position: what it depends on while the
    /// model runs.
    pub fn structure_unknown(&self, position: usize) -> Option<&Unknown> {
        let index = position + 1;
        self.outputs
            .iter()
            .chain(&self.derivatives)
            .find(|unknown| unknown.index == index)
    }

    /// The continuous states and their derivatives, in the order of
    /// `ModelStructure/Derivatives`, which is the order of the arrays of
    /// `fmi2GetContinuousStates` and `fmi2GetDerivatives`. A derivative whose
    /// variable has no `derivative` attribute is left out.
    pub fn continuous_states(&self) -> Vec<ContinuousState<'_>> {
        self.derivatives
            .iter()
            .filter_map(|unknown| {
                let derivative = self.variable_at(unknown.index)?;
                let state = self.variable_at(derivative.derivative?)?;
                Some(ContinuousState { state, derivative })
            })
            .collect()
    }

    /// The event indicators, in the order of their indices (that of
    /// `fmi2GetEventIndicators`).
    pub fn event_indicators(&self) -> Vec<&ScalarVariable> {
        let mut indicators: Vec<&ScalarVariable> = self
            .variables
            .iter()
            .filter(|variable| variable.event_indicator.is_some())
            .collect();
        indicators.sort_by_key(|variable| variable.event_indicator);
        indicators
    }

    /// The 1-based `ModelVariables` index of a variable, as `ModelStructure`
    /// counts them.
    pub fn index_of(&self, variable: &ScalarVariable) -> Option<usize> {
        self.variables
            .iter()
            .position(|other| std::ptr::eq(other, variable))
            .map(|position| position + 1)
    }

    /// The variables of a list of `ModelStructure` unknowns, in its order.
    pub fn variables_of<'a>(
        &'a self,
        unknowns: &'a [Unknown],
    ) -> impl Iterator<Item = &'a ScalarVariable> {
        unknowns
            .iter()
            .filter_map(|unknown| self.variable_at(unknown.index))
    }
}

/// A continuous state of Model Exchange and the variable of its derivative.
#[derive(Debug)]
pub struct ContinuousState<'a> {
    pub state: &'a ScalarVariable,
    pub derivative: &'a ScalarVariable,
}

impl TypeAttributes {
    fn from_element(attributes: &mut Attributes) -> Self {
        TypeAttributes {
            quantity: attributes.take("quantity"),
            unit: attributes.take("unit"),
            display_unit: attributes.take("displayUnit"),
            min: attributes.take("min"),
            max: attributes.take("max"),
            nominal: attributes.take("nominal"),
        }
    }

    fn or_inherit(&self, declared: &TypeAttributes) -> TypeAttributes {
        let pick = |own: &Option<String>, inherited: &Option<String>| {
            own.clone().or_else(|| inherited.clone())
        };
        TypeAttributes {
            quantity: pick(&self.quantity, &declared.quantity),
            unit: pick(&self.unit, &declared.unit),
            display_unit: pick(&self.display_unit, &declared.display_unit),
            min: pick(&self.min, &declared.min),
            max: pick(&self.max, &declared.max),
            nominal: pick(&self.nominal, &declared.nominal),
        }
    }
}

const TYPE_ELEMENTS: [&str; 5] = ["Real", "Integer", "Boolean", "String", "Enumeration"];

/// The state of one pass over the document: what has been read so far, and
/// the names of the open elements, which decide what a child element means
/// (`<Real>` in a `<SimpleType>` is not `<Real>` in a `<ScalarVariable>`).
#[derive(Default)]
struct Parser {
    parents: Vec<String>,
    /// Whether the innermost open element is inside the project's
    /// `<Tool name="SingleTrack">` of `<VendorAnnotations>`.
    in_annotation: bool,
    /// The elements of the project's annotation, applied to the variables
    /// once they are read (`<VendorAnnotations>` comes before them).
    annotations: Vec<(String, Attributes)>,
    header: Option<Attributes>,
    model_exchange: Option<Interface>,
    co_simulation: Option<Interface>,
    units: Vec<Unit>,
    types: Vec<SimpleType>,
    log_categories: Vec<LogCategory>,
    default_experiment: Option<AttributeList>,
    variables: Vec<ScalarVariable>,
    outputs: Vec<Unknown>,
    derivatives: Vec<Unknown>,
    initial_unknowns: Vec<Unknown>,
}

impl Parser {
    fn open(&mut self, element: &BytesStart, reader: &Reader<&[u8]>) -> Result<(), String> {
        let name = element_name(element);
        let mut attributes = Attributes::read(element, reader)?;
        let parent = self.parents.last().map(String::as_str).unwrap_or("");
        match (parent, name.as_str()) {
            ("", "fmiModelDescription") => self.header = Some(attributes),
            ("fmiModelDescription", "ModelExchange") => {
                self.model_exchange = Some(read_interface(attributes, &name)?);
            }
            ("fmiModelDescription", "CoSimulation") => {
                self.co_simulation = Some(read_interface(attributes, &name)?);
            }
            ("fmiModelDescription", "DefaultExperiment") => {
                self.default_experiment = Some(attributes.into_list());
            }
            ("UnitDefinitions", "Unit") => self.units.push(Unit {
                name: attributes.required("name", &name)?,
                base_unit: Vec::new(),
                display_units: Vec::new(),
            }),
            ("Unit", "BaseUnit") => {
                if let Some(unit) = self.units.last_mut() {
                    unit.base_unit = attributes.into_list();
                }
            }
            ("Unit", "DisplayUnit") => {
                let display_unit = DisplayUnit {
                    name: attributes.required("name", &name)?,
                    factor: attributes.take("factor"),
                    offset: attributes.take("offset"),
                };
                if let Some(unit) = self.units.last_mut() {
                    unit.display_units.push(display_unit);
                }
            }
            ("TypeDefinitions", "SimpleType") => self.types.push(SimpleType {
                name: attributes.required("name", &name)?,
                description: attributes.take("description"),
                kind: String::new(),
                attributes: TypeAttributes::default(),
                items: Vec::new(),
            }),
            ("SimpleType", kind) if TYPE_ELEMENTS.contains(&kind) => {
                if let Some(simple_type) = self.types.last_mut() {
                    simple_type.kind = kind.to_string();
                    simple_type.attributes = TypeAttributes::from_element(&mut attributes);
                }
            }
            ("Enumeration", "Item") => {
                let item = EnumerationItem {
                    name: attributes.required("name", &name)?,
                    value: attributes.required("value", &name)?,
                    description: attributes.take("description"),
                };
                if let Some(simple_type) = self.types.last_mut() {
                    simple_type.items.push(item);
                }
            }
            ("LogCategories", "Category") => self.log_categories.push(LogCategory {
                name: attributes.required("name", &name)?,
                description: attributes.take("description"),
            }),
            ("ModelVariables", "ScalarVariable") => self.read_scalar_variable(attributes)?,
            ("ScalarVariable", kind) if TYPE_ELEMENTS.contains(&kind) => {
                if let Some(variable) = self.variables.last_mut() {
                    variable.kind = kind.to_string();
                    variable.declared_type = attributes.take("declaredType");
                    variable.start = attributes.take("start");
                    variable.derivative = attributes
                        .take("derivative")
                        .map(|index| parse_derivative(&index, &variable.name))
                        .transpose()?;
                    variable.attributes = TypeAttributes::from_element(&mut attributes);
                    variable.other_attributes.extend(attributes.into_list());
                }
            }
            ("Outputs", "Unknown") => self.outputs.push(read_unknown(attributes)?),
            ("Derivatives", "Unknown") => self.derivatives.push(read_unknown(attributes)?),
            ("InitialUnknowns", "Unknown") => {
                self.initial_unknowns.push(read_unknown(attributes)?);
            }
            ("VendorAnnotations", "Tool") if self.grandparent() == Some("fmiModelDescription") => {
                self.in_annotation = attributes.take("name").as_deref() == Some(ANNOTATION_TOOL);
            }
            ("Tool", "Variables") if self.in_annotation => {}
            ("Tool", _) if self.in_annotation => {
                return Err(format!(
                    "<Tool name=\"{ANNOTATION_TOOL}\"> holds <{name}>; it holds one \
                     <Variables> element, which lists the annotated variables"
                ));
            }
            ("Variables", _) if self.in_annotation => self.annotations.push((name, attributes)),
            _ => {}
        }
        Ok(())
    }

    /// The element before the parent in the chain of open elements.
    fn grandparent(&self) -> Option<&str> {
        let depth = self.parents.len();
        depth.checked_sub(2).map(|at| self.parents[at].as_str())
    }

    fn read_scalar_variable(&mut self, mut attributes: Attributes) -> Result<(), String> {
        let name = attributes.required("name", "ScalarVariable")?;
        let value_reference =
            attributes.required("valueReference", &format!("ScalarVariable `{name}`"))?;
        let value_reference = value_reference.parse().map_err(|_| {
            format!(
                "variable `{name}` has valueReference=\"{value_reference}\"; \
                 a value reference is an unsigned 32-bit integer"
            )
        })?;
        self.variables.push(ScalarVariable {
            name,
            value_reference,
            description: attributes.take("description"),
            causality: attributes
                .take("causality")
                .unwrap_or_else(|| "local".into()),
            variability: attributes
                .take("variability")
                .unwrap_or_else(|| "continuous".into()),
            initial: attributes.take("initial"),
            kind: String::new(),
            declared_type: None,
            start: None,
            derivative: None,
            attributes: TypeAttributes::default(),
            event_indicator: None,
            enumeration: None,
            other_attributes: attributes.into_list(),
        });
        Ok(())
    }

    fn finish(self) -> Result<ModelDescription, String> {
        let mut header = self.header.ok_or_else(|| {
            "the root element is not <fmiModelDescription>: this is not an FMI model description"
                .to_string()
        })?;
        let mut variables = self.variables;
        apply_annotations(&mut variables, self.annotations)?;
        let description = ModelDescription {
            fmi_version: header.required("fmiVersion", "fmiModelDescription")?,
            model_name: header.required("modelName", "fmiModelDescription")?,
            guid: header.required("guid", "fmiModelDescription")?,
            description: header.take("description"),
            author: header.take("author"),
            version: header.take("version"),
            copyright: header.take("copyright"),
            license: header.take("license"),
            generation_tool: header.take("generationTool"),
            variable_naming_convention: header.take("variableNamingConvention"),
            generation_date_and_time: header.take("generationDateAndTime"),
            number_of_event_indicators: header
                .take("numberOfEventIndicators")
                .map(|text| parse_count(&text))
                .transpose()?
                .unwrap_or(0),
            model_exchange: self.model_exchange,
            co_simulation: self.co_simulation,
            units: self.units,
            types: self.types,
            log_categories: self.log_categories,
            default_experiment: self.default_experiment,
            variables,
            outputs: self.outputs,
            derivatives: self.derivatives,
            initial_unknowns: self.initial_unknowns,
        };
        check_variables_are_declared_once(&description)?;
        check_variables_are_complete(&description)?;
        check_declared_types_exist(&description)?;
        check_derivatives_name_variables(&description)?;
        check_event_indicators(&description)?;
        check_enumeration_variables(&description)?;
        Ok(description)
    }
}

fn check_variables_are_declared_once(description: &ModelDescription) -> Result<(), String> {
    let mut references = HashMap::new();
    let mut names = HashSet::new();
    for variable in &description.variables {
        if let Some(first) = references.insert(variable.value_reference, &variable.name) {
            return Err(format!(
                "value reference {} is used by `{first}` and `{}`; every variable needs its own",
                variable.value_reference, variable.name
            ));
        }
        if !names.insert(variable.name.as_str()) {
            return Err(format!(
                "variable `{}` is declared twice; names must be unique",
                variable.name
            ));
        }
    }
    Ok(())
}

/// Every variable has its type element, a start value where FMI 2.0 needs
/// one (inputs, parameters and `initial="exact"`), and numbers where it
/// gives a Real's or an Integer's value or bound.
fn check_variables_are_complete(description: &ModelDescription) -> Result<(), String> {
    for variable in &description.variables {
        let name = &variable.name;
        if variable.kind.is_empty() {
            return Err(format!(
                "variable `{name}` has no type element; it needs one of <Real>, <Integer>, \
                 <Boolean>, <String> or <Enumeration>"
            ));
        }
        let needs_start = matches!(variable.causality.as_str(), "input" | "parameter")
            || variable.initial.as_deref() == Some("exact");
        if needs_start && variable.start.is_none() {
            return Err(format!(
                "variable `{name}` (causality=\"{}\"{}) has no start value; FMI 2.0 requires \
                 one for inputs, parameters and initial=\"exact\"",
                variable.causality,
                variable
                    .initial
                    .as_deref()
                    .map_or(String::new(), |i| format!(", initial=\"{i}\""))
            ));
        }
        let numeric = matches!(variable.kind.as_str(), "Real" | "Integer" | "Enumeration");
        let attributes = &variable.attributes;
        let values = [
            ("start", variable.start.as_ref().filter(|_| numeric)),
            ("min", attributes.min.as_ref()),
            ("max", attributes.max.as_ref()),
            ("nominal", attributes.nominal.as_ref()),
        ];
        for (attribute, text) in values {
            if let Some(text) = text {
                number(text).map_err(|error| format!("variable `{name}`: {attribute}{error}"))?;
            }
        }
    }
    Ok(())
}

/// A number of the model description: `=\"text\" is not a number` if it is none.
pub fn number(text: &str) -> Result<f64, String> {
    text.trim()
        .parse::<f64>()
        .map_err(|_| format!("=\"{text}\" is not a number"))
}

impl ScalarVariable {
    /// The start value as a number: a Real's, an Integer's or an
    /// Enumeration's as written, a Boolean's `true` as 1 and `false` as 0.
    pub fn start_number(&self) -> Option<f64> {
        match (self.kind.as_str(), self.start.as_deref()?.trim()) {
            ("Boolean", "true" | "1") => Some(1.0),
            ("Boolean", _) => Some(0.0),
            (_, text) => text.parse().ok(),
        }
    }
}

impl TypeAttributes {
    pub fn min_number(&self) -> Option<f64> {
        self.min.as_deref().and_then(|text| number(text).ok())
    }

    pub fn max_number(&self) -> Option<f64> {
        self.max.as_deref().and_then(|text| number(text).ok())
    }

    pub fn nominal_number(&self) -> Option<f64> {
        self.nominal.as_deref().and_then(|text| number(text).ok())
    }
}

fn check_declared_types_exist(description: &ModelDescription) -> Result<(), String> {
    for variable in &description.variables {
        if let Some(declared) = &variable.declared_type
            && description.simple_type(declared).is_none()
        {
            return Err(format!(
                "variable `{}` has declaredType=\"{declared}\", but TypeDefinitions has no \
                 SimpleType of that name",
                variable.name
            ));
        }
    }
    Ok(())
}

/// A `derivative` attribute must name a variable, so that the state of each
/// derivative can be looked up.
fn check_derivatives_name_variables(description: &ModelDescription) -> Result<(), String> {
    let count = description.variables.len();
    for variable in &description.variables {
        if let Some(index) = variable.derivative
            && index > count
        {
            return Err(format!(
                "variable `{}` has derivative=\"{index}\", but ModelVariables has only {count} \
                 variables",
                variable.name
            ));
        }
    }
    Ok(())
}

/// Marks the variables the project's annotation names: each event
/// indicator with its position among them, each Integer that holds an
/// Enumeration's codes with that type.
fn apply_annotations(
    variables: &mut [ScalarVariable],
    annotations: Vec<(String, Attributes)>,
) -> Result<(), String> {
    let mut indicators = 0;
    for (element, mut attributes) in annotations {
        let owner = format!("{element}> of <Tool name=\"{ANNOTATION_TOOL}\"");
        let name = attributes.required("variable", &owner)?;
        let Some(variable) = variables.iter_mut().find(|v| v.name == name) else {
            return Err(format!(
                "<{element} variable=\"{name}\"> of <Tool name=\"{ANNOTATION_TOOL}\"> names no \
                 variable of ModelVariables"
            ));
        };
        match element.as_str() {
            "EventIndicator" => {
                if variable.event_indicator.is_some() {
                    return Err(format!(
                        "`{name}` is listed twice as an event indicator; list each once, in \
                         the order of fmi2GetEventIndicators"
                    ));
                }
                variable.event_indicator = Some(indicators);
                indicators += 1;
            }
            "Enumeration" => {
                variable.enumeration = Some(attributes.required("declaredType", &owner)?);
            }
            _ => {
                return Err(format!(
                    "<Tool name=\"{ANNOTATION_TOOL}\"> has <{element} variable=\"{name}\">; the \
                     project's annotation knows <EventIndicator variable=\"...\"/> and \
                     <Enumeration variable=\"...\" declaredType=\"...\"/>"
                ));
            }
        }
    }
    Ok(())
}

/// The event indicators are local continuous Reals computed by the model.
fn check_event_indicators(description: &ModelDescription) -> Result<(), String> {
    for variable in description.event_indicators() {
        let name = &variable.name;
        if variable.kind != "Real"
            || variable.causality != "local"
            || variable.variability != "continuous"
            || variable.initial.as_deref() != Some("calculated")
        {
            return Err(format!(
                "the event indicator `{name}` is a {} {} {} variable with initial={:?}; an \
                 event indicator must be a Real with causality=\"local\", \
                 variability=\"continuous\" and initial=\"calculated\"",
                variable.variability, variable.causality, variable.kind, variable.initial
            ));
        }
    }
    Ok(())
}

/// An Integer annotated as holding an Enumeration's codes names an
/// Enumeration type of `TypeDefinitions`.
fn check_enumeration_variables(description: &ModelDescription) -> Result<(), String> {
    for variable in &description.variables {
        let Some(type_name) = &variable.enumeration else {
            continue;
        };
        if variable.kind != "Integer" {
            return Err(format!(
                "variable `{}` is annotated as holding the codes of {type_name}, but it is a {}; \
                 only an Integer can",
                variable.name, variable.kind
            ));
        }
        if description
            .simple_type(type_name)
            .is_none_or(|simple_type| simple_type.kind != "Enumeration")
        {
            return Err(format!(
                "variable `{}` holds the codes of {type_name}: TypeDefinitions needs a \
                 SimpleType {type_name} with an <Enumeration> and an Item for each code",
                variable.name
            ));
        }
    }
    Ok(())
}

/// `<ModelExchange>` or `<CoSimulation>`, whose `modelIdentifier` is required.
fn read_interface(mut attributes: Attributes, element: &str) -> Result<Interface, String> {
    let model_identifier = attributes.required("modelIdentifier", element)?;
    Ok(Interface {
        model_identifier,
        capabilities: attributes.into_list(),
    })
}

fn read_unknown(mut attributes: Attributes) -> Result<Unknown, String> {
    let index = attributes.required("index", "Unknown")?;
    let index = parse_index(&index)?;
    let dependencies = attributes
        .take("dependencies")
        .map(|list| list.split_whitespace().map(parse_index).collect())
        .transpose()?;
    Ok(Unknown {
        index,
        dependencies,
        dependencies_kind: attributes.take("dependenciesKind"),
    })
}

fn parse_derivative(text: &str, variable: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(index) if index > 0 => Ok(index),
        _ => Err(format!(
            "variable `{variable}` has derivative=\"{text}\"; it must be the positive index \
             of its state among the ScalarVariables, counted from 1"
        )),
    }
}

fn parse_count(text: &str) -> Result<usize, String> {
    text.parse::<usize>().map_err(|_| {
        format!("numberOfEventIndicators=\"{text}\" is not a non-negative whole number")
    })
}

fn parse_index(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(index) if index > 0 => Ok(index),
        _ => Err(format!(
            "ModelStructure index \"{text}\" is not a positive integer (indices count \
             ScalarVariables from 1)"
        )),
    }
}

/// An element's attributes, unescaped, from which the parser takes the ones
/// it knows.
struct Attributes(AttributeList);

impl Attributes {
    fn read(element: &BytesStart, reader: &Reader<&[u8]>) -> Result<Self, String> {
        let element_name = element_name(element);
        let mut list = Vec::new();
        for attribute in element.attributes() {
            let attribute = attribute
                .map_err(|error| format!("<{element_name}> has a malformed attribute: {error}"))?;
            let key = String::from_utf8_lossy(attribute.key.as_ref()).into_owned();
            let value = attribute
                .decode_and_unescape_value(reader.decoder())
                .map_err(|error| format!("<{element_name}> attribute `{key}`: {error}"))?;
            list.push((key, value.into_owned()));
        }
        Ok(Attributes(list))
    }

    fn take(&mut self, key: &str) -> Option<String> {
        let position = self.0.iter().position(|(name, _)| name == key)?;
        Some(self.0.remove(position).1)
    }

    fn required(&mut self, key: &str, owner: &str) -> Result<String, String> {
        self.take(key)
            .ok_or_else(|| format!("<{owner}> has no `{key}` attribute, which FMI 2.0 requires"))
    }

    fn into_list(self) -> AttributeList {
        self.0
    }
}

fn element_name(element: &BytesStart) -> String {
    String::from_utf8_lossy(element.name().as_ref()).into_owned()
}

/// The 1-based line of a byte offset, for error messages.
fn line_of(text: &str, offset: u64) -> usize {
    let offset = usize::try_from(offset)
        .unwrap_or(usize::MAX)
        .min(text.len());
    text.as_bytes()[..offset]
        .iter()
        .filter(|&&byte| byte == b'\n')
        .count()
        + 1
}

pub use fmi3::{fmi3_interfaces, fmi3_model_description};

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{1}">
  <CoSimulation modelIdentifier="M" canGetAndSetFMUstate="true"/>
  <TypeDefinitions>
    <SimpleType name="Angle"><Real unit="rad" displayUnit="deg" nominal="0.1"/></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="a" valueReference="1" causality="output">
      <Real declaredType="Angle" displayUnit="rad" nominal="2"/>
    </ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;

    #[test]
    fn a_variable_inherits_what_it_does_not_set_from_its_declared_type() {
        let description = ModelDescription::parse(MINIMAL).expect("valid XML");
        let attributes = description.effective_attributes(&description.variables[0]);
        assert_eq!(attributes.unit.as_deref(), Some("rad"));
        assert_eq!(attributes.display_unit.as_deref(), Some("rad"));
        assert_eq!(attributes.nominal.as_deref(), Some("2"));
    }

    #[test]
    fn capability_flags_exclude_the_model_identifier() {
        let description = ModelDescription::parse(MINIMAL).expect("valid XML");
        let co_simulation = description.co_simulation.expect("has CoSimulation");
        assert_eq!(co_simulation.model_identifier, "M");
        assert_eq!(
            co_simulation.capabilities,
            vec![("canGetAndSetFMUstate".to_string(), "true".to_string())]
        );
    }

    #[test]
    fn a_missing_value_reference_is_reported_with_its_line() {
        let xml = MINIMAL.replace(r#" valueReference="1""#, "");
        let error = ModelDescription::parse(&xml).expect_err("an error");
        assert!(error.starts_with("line 8:"), "{error}");
        assert!(error.contains("valueReference"), "{error}");
    }

    #[test]
    fn an_unknown_declared_type_is_an_error() {
        let xml = MINIMAL.replace(r#"declaredType="Angle""#, r#"declaredType="Angel""#);
        let error = ModelDescription::parse(&xml).expect_err("an error");
        assert!(error.contains("Angel"), "{error}");
    }

    #[test]
    fn the_project_model_description_parses() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../modelDescription.xml");
        let xml = std::fs::read_to_string(path).expect("the model description is readable");
        let description = ModelDescription::parse(&xml).expect("it parses");
        let outputs = description
            .variables
            .iter()
            .filter(|variable| variable.causality == "output")
            .count();
        assert!(outputs > 0);
        assert_eq!(
            description.outputs.len(),
            outputs,
            "every output is in ModelStructure"
        );
    }

    /// Two states, listed in `Derivatives` in the opposite order of
    /// `ModelVariables`, with one event indicator.
    const MODEL_EXCHANGE: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{1}" numberOfEventIndicators="1">
  <ModelExchange modelIdentifier="M" providesDirectionalDerivative="true"/>
  <ModelVariables>
    <ScalarVariable name="h" valueReference="1" causality="output" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="v" valueReference="2" causality="output" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="der(h)" valueReference="3"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="4"><Real derivative="2"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1" dependencies="1"/><Unknown index="2" dependencies="2"/></Outputs>
    <Derivatives><Unknown index="4" dependencies=""/><Unknown index="3" dependencies="2"/></Derivatives>
    <InitialUnknowns><Unknown index="3"/><Unknown index="4" dependencies=""/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn model_exchange_capabilities_are_read_like_co_simulations() {
        let description = ModelDescription::parse(MODEL_EXCHANGE).expect("valid XML");
        assert!(description.co_simulation.is_none());
        let model_exchange = description.model_exchange.expect("has ModelExchange");
        assert_eq!(model_exchange.model_identifier, "M");
        assert_eq!(
            model_exchange.capabilities,
            vec![(
                "providesDirectionalDerivative".to_string(),
                "true".to_string()
            )]
        );
        assert_eq!(description.number_of_event_indicators, 1);
    }

    #[test]
    fn without_the_attribute_there_is_no_event_indicator() {
        let description = ModelDescription::parse(MINIMAL).expect("valid XML");
        assert_eq!(description.number_of_event_indicators, 0);
        let xml = MODEL_EXCHANGE.replace(
            r#"numberOfEventIndicators="1""#,
            r#"numberOfEventIndicators="one""#,
        );
        let error = ModelDescription::parse(&xml).expect_err("an error");
        assert!(error.contains("numberOfEventIndicators=\"one\""), "{error}");
    }

    #[test]
    fn continuous_states_follow_the_order_of_the_derivatives() {
        let description = ModelDescription::parse(MODEL_EXCHANGE).expect("valid XML");
        let states: Vec<(&str, &str)> = description
            .continuous_states()
            .iter()
            .map(|pair| (pair.state.name.as_str(), pair.derivative.name.as_str()))
            .collect();
        assert_eq!(states, [("v", "der(v)"), ("h", "der(h)")]);
        assert_eq!(description.variables[2].derivative, Some(1));
        assert_eq!(description.variables[0].derivative, None);
    }

    #[test]
    fn derivatives_and_initial_unknowns_keep_their_dependencies() {
        let description = ModelDescription::parse(MODEL_EXCHANGE).expect("valid XML");
        let dependencies = |unknowns: &[Unknown]| -> Vec<Option<Vec<usize>>> {
            unknowns.iter().map(|u| u.dependencies.clone()).collect()
        };
        assert_eq!(
            dependencies(&description.derivatives),
            [Some(vec![]), Some(vec![2])]
        );
        assert_eq!(
            dependencies(&description.initial_unknowns),
            [None, Some(vec![])]
        );
        let der_h = description
            .structure_unknown(2)
            .expect("der(h) is a derivative");
        assert_eq!(der_h.dependencies, Some(vec![2]));
        let h = description.structure_unknown(0).expect("h is an output");
        assert_eq!(h.dependencies, Some(vec![1]));
    }

    #[test]
    fn a_derivative_of_no_variable_is_an_error() {
        let xml = MODEL_EXCHANGE.replace(r#"derivative="2""#, r#"derivative="9""#);
        let error = ModelDescription::parse(&xml).expect_err("an error");
        assert!(error.contains("`der(v)` has derivative=\"9\""), "{error}");
        let xml = MODEL_EXCHANGE.replace(r#"derivative="2""#, r#"derivative="0""#);
        let error = ModelDescription::parse(&xml).expect_err("an error");
        assert!(error.contains("counted from 1"), "{error}");
    }

    #[test]
    fn the_project_declares_six_continuous_states_and_two_event_indicators() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../modelDescription.xml");
        let xml = std::fs::read_to_string(path).expect("the model description is readable");
        let description = ModelDescription::parse(&xml).expect("it parses");
        assert!(description.model_exchange.is_some());
        assert!(description.co_simulation.is_some());
        assert_eq!(description.number_of_event_indicators, 2);
        let states: Vec<&str> = description
            .continuous_states()
            .iter()
            .map(|pair| pair.state.name.as_str())
            .collect();
        assert_eq!(states, ["x", "y", "v", "beta", "psi", "w_z"]);
        for pair in description.continuous_states() {
            assert_eq!(pair.derivative.name, format!("der({})", pair.state.name));
        }
        let derivatives = description
            .variables
            .iter()
            .filter(|variable| variable.derivative.is_some())
            .count();
        assert_eq!(description.derivatives.len(), derivatives);
        assert!(
            description.derivatives.iter().all(|d| description
                .initial_unknowns
                .iter()
                .any(|i| i.index == d.index)),
            "every derivative is an initial unknown"
        );
    }

    /// [`MODEL_EXCHANGE`] with its event indicator `z` and an Integer that
    /// holds the codes of an Enumeration type, both annotated, and an
    /// annotation of another tool.
    fn annotated() -> String {
        MODEL_EXCHANGE
            .replace(
                "<ModelVariables>",
                r#"<TypeDefinitions>
    <SimpleType name="Law"><Enumeration><Item name="A" value="1"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <VendorAnnotations>
    <Tool name="Other"><EventIndicator variable="h"/></Tool>
    <Tool name="SingleTrack"><Variables>
      <EventIndicator variable="z"/>
      <Enumeration variable="law" declaredType="Law"/>
    </Variables></Tool>
  </VendorAnnotations>
  <ModelVariables>"#,
            )
            .replace(
                "</ModelVariables>",
                r#"<ScalarVariable name="z" valueReference="5" causality="local" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="law" valueReference="6" causality="parameter" variability="fixed">
      <Integer start="1" min="1" max="1"/>
    </ScalarVariable>
  </ModelVariables>"#,
            )
    }

    #[test]
    fn the_project_annotation_marks_event_indicators_and_enumerations() {
        let description = ModelDescription::parse(&annotated()).expect("valid XML");
        let indicators: Vec<&str> = description
            .event_indicators()
            .iter()
            .map(|v| v.name.as_str())
            .collect();
        assert_eq!(indicators, ["z"], "not h, which another tool names");
        assert_eq!(description.variables[4].event_indicator, Some(0));
        assert_eq!(description.variables[5].event_indicator, None);
        assert_eq!(description.variables[5].enumeration.as_deref(), Some("Law"));
        assert_eq!(description.variables[4].enumeration, None);
    }

    #[test]
    fn event_indicators_are_numbered_in_the_order_of_the_annotation() {
        let xml = annotated().replace(
            r#"<EventIndicator variable="z"/>"#,
            r#"<EventIndicator variable="z"/><EventIndicator variable="der(v)"/>"#,
        );
        let xml = xml.replace(
            r#"<ScalarVariable name="der(v)" valueReference="4"><Real derivative="2"/>"#,
            r#"<ScalarVariable name="der(v)" valueReference="4" initial="calculated"><Real derivative="2"/>"#,
        );
        let description = ModelDescription::parse(&xml).expect("valid XML");
        let indicators: Vec<&str> = description
            .event_indicators()
            .iter()
            .map(|v| v.name.as_str())
            .collect();
        assert_eq!(
            indicators,
            ["z", "der(v)"],
            "not the order of ModelVariables"
        );
    }

    #[test]
    fn an_event_indicator_listed_twice_or_of_no_variable_is_an_error() {
        let xml = annotated().replace(
            r#"<EventIndicator variable="z"/>"#,
            r#"<EventIndicator variable="z"/><EventIndicator variable="z"/>"#,
        );
        let error = ModelDescription::parse(&xml).expect_err("an error");
        assert!(error.contains("`z` is listed twice"), "{error}");
        let xml = annotated().replace(r#"variable="z""#, r#"variable="zz""#);
        let error = ModelDescription::parse(&xml).expect_err("an error");
        assert!(
            error.contains(
                r#"<EventIndicator variable="zz"> of <Tool name="SingleTrack"> names no variable"#
            ),
            "{error}"
        );
    }

    #[test]
    fn an_event_indicator_must_be_a_calculated_local_real() {
        let xml = annotated().replace(
            r#"name="z" valueReference="5" causality="local""#,
            r#"name="z" valueReference="5" causality="output""#,
        );
        let error = ModelDescription::parse(&xml).expect_err("an error");
        assert!(
            error.contains("the event indicator `z` is a continuous output Real"),
            "{error}"
        );
    }

    #[test]
    fn an_enumeration_annotation_needs_an_integer_and_an_enumeration_type() {
        let xml = annotated().replace(r#"declaredType="Law""#, r#"declaredType="Law2""#);
        let error = ModelDescription::parse(&xml).expect_err("an error");
        assert!(
            error.contains("`law` holds the codes of Law2: TypeDefinitions needs"),
            "{error}"
        );
        let xml = annotated().replace(
            r#"<Integer start="1" min="1" max="1"/>"#,
            r#"<Real start="1"/>"#,
        );
        let error = ModelDescription::parse(&xml).expect_err("an error");
        assert!(error.contains("but it is a Real"), "{error}");
    }

    #[test]
    fn an_unknown_element_of_the_project_annotation_is_an_error() {
        let xml = annotated().replace(
            r#"<EventIndicator variable="z"/>"#,
            r#"<Indicator variable="z"/>"#,
        );
        let error = ModelDescription::parse(&xml).expect_err("an error");
        assert!(
            error.contains(r#"has <Indicator variable="z">; the project's annotation knows"#),
            "{error}"
        );
        let xml = annotated()
            .replace("<Variables>", "<Variables/><Other>")
            .replace("</Variables>", "</Other>");
        let error = ModelDescription::parse(&xml).expect_err("an error");
        assert!(error.contains("holds <Other>"), "{error}");
    }

    #[test]
    fn the_project_names_its_event_indicators_and_its_enumeration() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../modelDescription.xml");
        let xml = std::fs::read_to_string(path).expect("the model description is readable");
        let description = ModelDescription::parse(&xml).expect("it parses");
        let indicators: Vec<&str> = description
            .event_indicators()
            .iter()
            .map(|v| v.name.as_str())
            .collect();
        assert_eq!(indicators, ["z_motion", "z_heading"]);
        let enumerations: Vec<(&str, &str)> = description
            .variables
            .iter()
            .filter_map(|v| Some((v.name.as_str(), v.enumeration.as_deref()?)))
            .collect();
        assert_eq!(enumerations, [("tyreModel", "TyreModel")]);
    }

    #[test]
    fn a_value_reference_used_twice_is_an_error_naming_both_variables() {
        let xml = MODEL_EXCHANGE.replace(r#"valueReference="2""#, r#"valueReference="1""#);
        let error = ModelDescription::parse(&xml).expect_err("an error");
        assert!(
            error.contains("value reference 1 is used by `h` and `v`"),
            "{error}"
        );
    }

    #[test]
    fn a_state_without_a_start_value_is_an_error() {
        let xml = MODEL_EXCHANGE.replace(r#"<Real start="0"/>"#, "<Real/>");
        let error = ModelDescription::parse(&xml).expect_err("an error");
        assert!(
            error.contains("`v` (causality=\"output\", initial=\"exact\") has no start value"),
            "{error}"
        );
    }

    #[test]
    fn a_bound_that_is_no_number_is_an_error() {
        let xml = MINIMAL.replace(r#"nominal="2""#, r#"nominal="two""#);
        let error = ModelDescription::parse(&xml).expect_err("an error");
        assert!(
            error.contains("`a`: nominal=\"two\" is not a number"),
            "{error}"
        );
    }

    #[test]
    fn numbers_are_read_as_written_and_booleans_as_one_and_zero() {
        let description = ModelDescription::parse(MODEL_EXCHANGE).expect("valid XML");
        assert_eq!(description.variables[0].start_number(), Some(1.0));
        assert_eq!(description.variables[2].start_number(), None);
        let xml = MINIMAL.replace(
            r#"<Real declaredType="Angle" displayUnit="rad" nominal="2"/>"#,
            r#"<Boolean start="true"/>"#,
        );
        let description = ModelDescription::parse(&xml).expect("valid XML");
        assert_eq!(description.variables[0].start_number(), Some(1.0));
    }
}
