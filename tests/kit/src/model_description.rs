//! The model description as the tests need it: the variables with their
//! value references, types, ranges and nominals, the GUID and the state
//! vector's order. The one reader of `modelDescription.xml` in the kit.

/// One `ScalarVariable` of the model description.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub causality: String,
    pub variability: String,
    /// `Real`, `Integer`, `Boolean` or `String`.
    pub kind: String,
    pub start: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub nominal: Option<f64>,
    /// For a state derivative: the index (from 1) of the state it is the derivative of.
    pub derivative: Option<usize>,
    /// For an event indicator: its index (from 0) among the event indicators,
    /// from the project's annotation.
    pub event_indicator: Option<usize>,
    /// For an Integer that FMI 3.0 declares as an Enumeration: the type of
    /// its items, from the project's annotation.
    pub enumeration: Option<String>,
}

/// What a `modelDescription.xml` says.
#[derive(Debug)]
pub struct ModelDescription {
    pub guid: String,
    pub variables: Vec<Variable>,
    pub number_of_event_indicators: usize,
    /// `ModelStructure/Derivatives`: the indices (from 1) of the state
    /// derivatives, in the order of the continuous state vector.
    pub derivatives: Vec<usize>,
    /// The attributes of the `<CoSimulation>` and `<ModelExchange>` elements,
    /// by the element's name.
    pub interfaces: Vec<(String, Vec<(String, String)>)>,
}

impl ModelDescription {
    /// The variable called `name`, if there is one.
    pub fn find(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The variable called `name`; panics if there is none.
    pub fn variable(&self, name: &str) -> &Variable {
        self.variables
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("the model description has no variable {name:?}"))
    }

    /// The variable with this index (from 1), as `ModelStructure` counts.
    pub fn by_index(&self, index: usize) -> &Variable {
        &self.variables[index - 1]
    }

    /// The state derivatives, in the order of the continuous state vector.
    pub fn state_derivatives(&self) -> Vec<&Variable> {
        self.derivatives.iter().map(|&i| self.by_index(i)).collect()
    }

    /// The continuous states, in the order of the state vector of
    /// `fmi2GetContinuousStates`: each derivative's `derivative` attribute.
    pub fn continuous_states(&self) -> Vec<&Variable> {
        self.state_derivatives()
            .into_iter()
            .map(|d| self.by_index(d.derivative.expect("a state derivative names its state")))
            .collect()
    }

    /// An attribute of the `<CoSimulation>` or `<ModelExchange>` element (the
    /// `interface`); panics if the description has no such element.
    pub fn interface_attribute(&self, interface: &str, name: &str) -> Option<&str> {
        let (_, attributes) = self
            .interfaces
            .iter()
            .find(|(element, _)| element == interface)
            .unwrap_or_else(|| panic!("the model description has no <{interface}> element"));
        attributes
            .iter()
            .find(|(key, _)| key == name)
            .map(|(_, value)| value.as_str())
    }

    /// The event-indicator variables, in the order of their indices (FMI
    /// 3.0's `<EventIndicator>` elements, and `fmi3GetEventIndicators`).
    pub fn event_indicators(&self) -> Vec<&Variable> {
        let mut indicators: Vec<&Variable> = self
            .variables
            .iter()
            .filter(|v| v.event_indicator.is_some())
            .collect();
        indicators.sort_by_key(|v| v.event_indicator);
        indicators
    }

    /// The variables with this causality, in the order of the description.
    pub fn with_causality<'a>(&'a self, causality: &'a str) -> impl Iterator<Item = &'a Variable> {
        self.variables
            .iter()
            .filter(move |v| v.causality == causality)
    }
}

/// Reads a model description from its XML text with the workspace's reader,
/// the one the build script generates the FMU's tables with.
pub fn parse(xml: &str) -> ModelDescription {
    let read = model_description::ModelDescription::parse(xml)
        .unwrap_or_else(|error| panic!("the model description: {error}"));
    let variables = read
        .variables
        .iter()
        .map(|variable| {
            let attributes = read.effective_attributes(variable);
            Variable {
                name: variable.name.clone(),
                value_reference: variable.value_reference,
                causality: variable.causality.clone(),
                variability: variable.variability.clone(),
                kind: variable.kind.clone(),
                start: variable.start_number(),
                min: attributes.min_number(),
                max: attributes.max_number(),
                nominal: attributes.nominal_number(),
                derivative: variable.derivative,
                event_indicator: variable.event_indicator,
                enumeration: variable.enumeration.clone(),
            }
        })
        .collect();
    let interfaces = [
        ("CoSimulation", &read.co_simulation),
        ("ModelExchange", &read.model_exchange),
    ]
    .into_iter()
    .filter_map(|(element, interface)| {
        let interface = interface.as_ref()?;
        let mut attributes = vec![(
            "modelIdentifier".to_owned(),
            interface.model_identifier.clone(),
        )];
        attributes.extend(interface.capabilities.iter().cloned());
        Some((element.to_owned(), attributes))
    })
    .collect();
    ModelDescription {
        guid: read.guid.clone(),
        variables,
        number_of_event_indicators: read.number_of_event_indicators,
        derivatives: read
            .derivatives
            .iter()
            .map(|unknown| unknown.index)
            .collect(),
        interfaces,
    }
}
