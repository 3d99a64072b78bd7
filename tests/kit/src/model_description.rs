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

    /// The variables with this causality, in the order of the description.
    pub fn with_causality<'a>(&'a self, causality: &'a str) -> impl Iterator<Item = &'a Variable> {
        self.variables
            .iter()
            .filter(move |v| v.causality == causality)
    }
}

/// Reads a model description from its XML text.
pub fn parse(xml: &str) -> ModelDescription {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut guid = String::new();
    let mut number_of_event_indicators = 0;
    let mut variables = Vec::new();
    let mut derivatives = Vec::new();
    let mut interfaces = Vec::new();
    let mut in_derivatives = false;
    let mut current: Option<Variable> = None;
    loop {
        let event = reader.read_event().expect("well-formed XML");
        let (element, closed) = match &event {
            Event::Start(e) => (e.clone(), false),
            Event::Empty(e) => (e.clone(), true),
            Event::End(e) if e.name().as_ref() == b"ScalarVariable" => {
                variables.extend(current.take());
                continue;
            }
            Event::End(e) if e.name().as_ref() == b"Derivatives" => {
                in_derivatives = false;
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let attribute = |name: &str| {
            element
                .try_get_attribute(name)
                .expect("a valid attribute")
                .map(|a| a.unescape_value().expect("text").into_owned())
        };
        let number = |name: &str| attribute(name).map(|v| v.parse::<f64>().expect("a number"));
        match element.name().as_ref() {
            b"fmiModelDescription" => {
                guid = attribute("guid").expect("a GUID");
                number_of_event_indicators = attribute("numberOfEventIndicators")
                    .map_or(0, |n| n.parse().expect("a number"));
            }
            interface @ (b"CoSimulation" | b"ModelExchange") => interfaces.push((
                String::from_utf8_lossy(interface).into_owned(),
                element
                    .attributes()
                    .map(|a| {
                        let a = a.expect("a valid attribute");
                        (
                            String::from_utf8_lossy(a.key.as_ref()).into_owned(),
                            a.unescape_value().expect("text").into_owned(),
                        )
                    })
                    .collect(),
            )),
            b"Derivatives" => in_derivatives = !closed,
            b"Unknown" if in_derivatives => derivatives.push(
                attribute("index")
                    .expect("an index")
                    .parse()
                    .expect("a number"),
            ),
            b"ScalarVariable" => {
                current = Some(Variable {
                    name: attribute("name").expect("a name"),
                    value_reference: attribute("valueReference")
                        .expect("a value reference")
                        .parse()
                        .expect("a number"),
                    causality: attribute("causality").unwrap_or_else(|| "local".into()),
                    variability: attribute("variability").unwrap_or_else(|| "continuous".into()),
                    kind: String::new(),
                    start: None,
                    min: None,
                    max: None,
                    nominal: None,
                    derivative: None,
                });
                if closed {
                    variables.extend(current.take());
                }
            }
            kind @ (b"Real" | b"Integer" | b"Boolean" | b"String") => {
                if let Some(variable) = current.as_mut() {
                    variable.kind = String::from_utf8_lossy(kind).into_owned();
                    variable.start = match attribute("start").as_deref() {
                        Some("true") => Some(1.0),
                        Some("false") => Some(0.0),
                        Some(text) => text.parse().ok(),
                        None => None,
                    };
                    variable.min = number("min");
                    variable.max = number("max");
                    variable.nominal = number("nominal");
                    variable.derivative = number("derivative").map(|i| i as usize);
                }
            }
            _ => {}
        }
    }
    ModelDescription {
        guid,
        variables,
        number_of_event_indicators,
        derivatives,
        interfaces,
    }
}
