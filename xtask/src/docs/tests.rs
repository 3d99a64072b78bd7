//! The documentation page is complete, correct about units, and safe against
//! markup in the model description.

use super::{render, render_fmi3};
use crate::model_description::ModelDescription;
use quick_xml::Reader;
use quick_xml::events::Event;

fn project_model_description() -> (String, ModelDescription) {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../modelDescription/modelDescription.xml"
    );
    let xml = std::fs::read_to_string(path).expect("the model description is readable");
    let description = ModelDescription::parse(&xml).expect("the model description parses");
    (xml, description)
}

/// The `<tr>` of a variable, from its id to the end of the row.
fn row_of<'page>(page: &'page str, name: &str) -> &'page str {
    let start = page
        .find(&format!("<tr id=\"variable-{name}\">"))
        .unwrap_or_else(|| panic!("no row for `{name}`"));
    let length = page[start..].find("</tr>").expect("the row ends");
    &page[start..start + length]
}

const SMALL: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Small" guid="{0}"
    description="Braces &amp; &lt;script&gt;alert('x')&lt;/script&gt;">
  <CoSimulation modelIdentifier="Small"/>
  <TypeDefinitions>
    <SimpleType name="Angle"><Real unit="rad" displayUnit="deg"/></SimpleType>
    <SimpleType name="Mode"><Enumeration>
      <Item name="Slow" value="1"/><Item name="Fast" value="2"/>
    </Enumeration></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="steer" valueReference="1" causality="input"
        description="Uses the type's unit">
      <Real declaredType="Angle" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="rate" valueReference="2" causality="output"
        description="Own unit wins">
      <Real declaredType="Angle" unit="rad/s" displayUnit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="mode" valueReference="3" causality="parameter" variability="fixed"
        description="a &lt; b &amp;&amp; c &gt; d">
      <Enumeration declaredType="Mode" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="hidden" valueReference="4" causality="local">
      <Integer/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="2" dependencies="1"/></Outputs></ModelStructure>
</fmiModelDescription>"#;

fn small_page() -> String {
    render(&ModelDescription::parse(SMALL).expect("the small model description parses"))
}

#[test]
fn every_scalar_variable_of_the_project_has_exactly_one_row() {
    let (xml, description) = project_model_description();
    let page = render(&description);
    let declared = xml.matches("<ScalarVariable ").count();
    assert_eq!(description.variables.len(), declared);
    for variable in &description.variables {
        let id = format!("<tr id=\"variable-{}\">", variable.name);
        assert_eq!(page.matches(&id).count(), 1, "rows for `{}`", variable.name);
    }
    assert_eq!(page.matches("<tr id=\"variable-").count(), declared);
}

#[test]
fn variables_of_any_causality_get_a_row() {
    let page = small_page();
    for name in ["steer", "rate", "mode", "hidden"] {
        row_of(&page, name);
    }
    assert!(page.contains("id=\"other-variables\""));
}

#[test]
fn the_unit_comes_from_the_declared_type_unless_the_variable_sets_its_own() {
    let page = small_page();
    assert!(
        row_of(&page, "steer").contains("<code>rad</code> (display <code>deg</code>)"),
        "{}",
        row_of(&page, "steer")
    );
    let rate = row_of(&page, "rate");
    assert!(rate.contains("<code>rad/s</code>"), "{rate}");
    assert!(!rate.contains("deg"), "{rate}");
}

#[test]
fn project_units_are_resolved_through_declared_types() {
    let (_, description) = project_model_description();
    let page = render(&description);
    let delta = row_of(&page, "delta");
    assert!(
        delta.contains("<code>rad</code> (display <code>deg</code>)"),
        "{delta}"
    );
    let w_mot = row_of(&page, "w_mot");
    assert!(
        w_mot.contains("<code>rad/s</code> (display <code>rpm</code>)"),
        "{w_mot}"
    );
    assert!(row_of(&page, "F_B").contains("<code>N</code>"));
}

#[test]
fn an_enumeration_start_value_names_its_item() {
    let page = small_page();
    assert!(row_of(&page, "mode").contains("2 (<code>Fast</code>)"));
}

#[test]
fn output_rows_name_their_direct_dependencies() {
    let page = small_page();
    assert!(row_of(&page, "rate").contains("<code>steer</code>"));
}

#[test]
fn text_from_the_model_description_is_escaped() {
    let page = small_page();
    assert!(!page.contains("<script>"));
    assert!(page.contains("Braces &amp; &lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt;"));
    assert!(page.contains("a &lt; b &amp;&amp; c &gt; d"));
}

#[test]
fn states_are_listed_before_the_other_outputs() {
    let (_, description) = project_model_description();
    let page = render(&description);
    let states = page
        .find("<section id=\"states\">")
        .expect("a states section");
    let outputs = page
        .find("<section id=\"outputs\">")
        .expect("an outputs section");
    assert!(states < outputs);
    let in_states = &page[states..outputs];
    for state in ["x", "y", "v", "beta", "psi", "w_z"] {
        assert!(
            in_states.contains(&format!("id=\"variable-{state}\"")),
            "{state}"
        );
    }
}

#[test]
fn the_low_speed_extension_is_described_with_its_parameters() {
    let (_, description) = project_model_description();
    let page = render(&description);
    let start = page
        .find("<section id=\"beyond-the-note\">")
        .expect("a section on what lies beyond the note");
    let section = &page[start..];
    let section = &section[..section.find("</section>").expect("the section ends")];
    for needle in ["w_idle", "v_blend", "beta_k", "lambda", "a_rest", "v = 0"] {
        assert!(section.contains(needle), "{needle}");
    }
    assert!(!page.contains("planned"));
}

#[test]
fn every_table_of_contents_link_has_a_target() {
    let (_, description) = project_model_description();
    let page = render(&description);
    for link in page.split("<a href=\"#").skip(1) {
        let id = &link[..link.find('"').expect("the link ends")];
        assert!(
            page.contains(&format!("id=\"{id}\"")),
            "no target for #{id}"
        );
    }
}

/// Balanced tags and valid character references; a browser is more lenient,
/// so this is stricter than HTML needs.
#[test]
fn the_page_is_well_formed() {
    let (_, description) = project_model_description();
    for page in [render(&description), small_page()] {
        let mut reader = Reader::from_str(&page);
        loop {
            match reader.read_event() {
                Ok(Event::Eof) => break,
                Ok(_) => {}
                Err(error) => panic!(
                    "not well-formed at byte {}: {error}",
                    reader.error_position()
                ),
            }
        }
    }
}

#[test]
fn the_icon_is_a_png_and_the_page_shows_it() {
    assert_eq!(&super::MODEL_ICON[..8], b"\x89PNG\r\n\x1a\n");
    let (_, description) = project_model_description();
    let page = render(&description);
    assert!(page.contains("<img src=\"data:image/png;base64,iVBORw0KGgo"));
}

#[test]
fn the_page_has_the_equations_of_motion_ii_constraints_and_parameter_sources() {
    let (_, description) = project_model_description();
    let page = render(&description);
    for id in [
        "equations-of-motion-ii",
        "constraints",
        "parameters-defaults",
    ] {
        assert!(page.contains(&format!("<section id=\"{id}\">")), "{id}");
    }
    assert!(page.contains("cAT1 = B*C*D/30"));
}

/// docs/model.md states the linear bicycle model's figures for the defaults in
/// its own words; they are recomputed here from the start values of the model
/// description, so that a changed default cannot leave the text behind.
#[test]
fn the_linear_model_figures_of_model_md_are_those_of_the_defaults() {
    let (_, description) = project_model_description();
    let start = |name: &str| -> f64 {
        description
            .variables
            .iter()
            .find(|v| v.name == name)
            .and_then(|v| v.start.as_deref())
            .and_then(|start| start.parse().ok())
            .unwrap_or_else(|| panic!("{name} has a numeric start value"))
    };
    let (m, l_f, l_r, g) = (start("m"), start("l_f"), start("l_r"), start("g"));
    let wheel_base = l_f + l_r;
    let c_f = start("B_f") * start("C_f") * start("D_f");
    let c_r = start("B_r") * start("C_r") * start("D_r");
    // K = m/L*(l_r/c_f - l_f/c_r) [rad/(m/s2)], times g and in degrees: deg/g.
    let understeer = m / wheel_base * (l_r / c_f - l_f / c_r) * g.to_degrees();
    let side_slip = m * l_f / (c_r * wheel_base) * g.to_degrees();
    let at = |axle: &str| start(&format!("cAT1_{axle}")) * std::f64::consts::FRAC_PI_2;
    let weight = m * g;
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/model.md"))
        .expect("docs/model.md is readable");
    let text = text.split_whitespace().collect::<Vec<_>>().join(" ");
    for figure in [
        format!("{c_f:.0} N/rad front and {c_r:.0} N/rad rear"),
        format!("understeer gradient is {understeer:.2} deg/g at the front wheel"),
        format!(
            "({:.1} deg/g at the steering wheel)",
            understeer * start("i_L")
        ),
        format!("side slip gradient {side_slip:.2} deg/g"),
        format!(
            "saturates at {:.0} N front and {:.0} N rear ({:.2} g)",
            at("f"),
            at("r"),
            (at("f") + at("r")) / weight
        ),
        format!(
            "magic formula at {:.0} N front and {:.0} N rear ({:.2} g)",
            start("D_f"),
            start("D_r"),
            (start("D_f") + start("D_r")) / weight
        ),
    ] {
        assert!(
            text.contains(&figure),
            "docs/model.md should say \"{figure}\", as the defaults give"
        );
    }
}

/// The HTML of the section with `id`, up to its end.
fn section_of<'page>(page: &'page str, id: &str) -> &'page str {
    let start = page
        .find(&format!("<section id=\"{id}\">"))
        .unwrap_or_else(|| panic!("no section `{id}`"));
    let length = page[start..].find("</section>").expect("the section ends");
    &page[start..start + length]
}

/// The cells of the table row whose first cell is `<code>{name}</code>`.
fn cells_of_row(html: &str, name: &str) -> Vec<String> {
    let start = html
        .find(&format!("<tr><td><code>{name}</code></td>"))
        .unwrap_or_else(|| panic!("no row `{name}`"));
    let row = &html[start..];
    let row = &row[..row.find("</tr>").expect("the row ends")];
    row.split("<td>")
        .skip(1)
        .map(|cell| cell.trim_end_matches("</td>").to_string())
        .collect()
}

/// SMALL with a continuous state and Model Exchange instead of Co-Simulation.
fn small_model_exchange_page() -> String {
    let xml = SMALL
        .replace(
            r#"<CoSimulation modelIdentifier="Small"/>"#,
            r#"<ModelExchange modelIdentifier="SmallME" providesDirectionalDerivative="true"/>"#,
        )
        .replace(
            r#"<ScalarVariable name="hidden" valueReference="4" causality="local">
      <Integer/>"#,
            r#"<ScalarVariable name="der(rate)" valueReference="4" causality="local">
      <Real derivative="2"/>"#,
        )
        .replace(
            "</Outputs></ModelStructure>",
            r#"</Outputs><Derivatives><Unknown index="4" dependencies="1 2"/></Derivatives></ModelStructure>"#,
        );
    render(&ModelDescription::parse(&xml).expect("the Model Exchange variant parses"))
}

#[test]
fn the_title_names_the_interfaces_the_model_description_declares() {
    let (_, description) = project_model_description();
    let page = render(&description);
    assert!(page.contains("<h1>SingleTrack: FMI 2.0 Model Exchange and Co-Simulation FMU</h1>"));
    assert!(small_page().contains("<h1>Small: FMI 2.0 Co-Simulation FMU</h1>"));
    assert!(small_model_exchange_page().contains("<h1>Small: FMI 2.0 Model Exchange FMU</h1>"));
}

#[test]
fn state_derivatives_have_their_own_table_between_the_states_and_the_outputs() {
    let (_, description) = project_model_description();
    let page = render(&description);
    let states = page.find("<section id=\"states\">").expect("states");
    let derivatives = page
        .find("<section id=\"state-derivatives\">")
        .expect("a state derivatives section");
    let outputs = page.find("<section id=\"outputs\">").expect("outputs");
    assert!(states < derivatives && derivatives < outputs);
    let section = section_of(&page, "state-derivatives");
    for state in ["x", "y", "v", "beta", "psi", "w_z"] {
        let row = row_of(&page, &format!("der({state})"));
        assert!(
            section.contains(row),
            "der({state}) is listed as a state derivative"
        );
        assert!(
            row.contains(&format!(
                "<a href=\"#variable-{state}\"><code>{state}</code></a>"
            )),
            "{row}"
        );
    }
    assert!(
        !page.contains("id=\"other-variables\""),
        "no variable is left over"
    );
}

#[test]
fn a_state_derivative_row_names_what_it_depends_on() {
    let (_, description) = project_model_description();
    let page = render(&description);
    // psi' = w_z (docs/model.md, equations of motion I): one dependency.
    let der_psi = row_of(&page, "der(psi)");
    let dependencies = &der_psi[der_psi.rfind("<td>").expect("a last cell")..];
    assert_eq!(dependencies, "<td><code>w_z</code></td>");
    // v' depends on the steering, the brake and the throttle directly.
    let der_v = row_of(&page, "der(v)");
    for input in ["delta", "F_B", "phi"] {
        assert!(der_v.contains(&format!("<code>{input}</code>")), "{der_v}");
    }
}

#[test]
fn the_capabilities_of_both_interfaces_are_side_by_side() {
    let (_, description) = project_model_description();
    let page = render(&description);
    let section = section_of(&page, "capabilities");
    assert!(section.contains("<th>Attribute</th><th>Model Exchange</th><th>Co-Simulation</th>"));
    let cells = |name| cells_of_row(section, name);
    assert_eq!(
        cells("modelIdentifier")[1..],
        ["<code>SingleTrack</code>", "<code>SingleTrack</code>"]
    );
    assert_eq!(
        cells("completedIntegratorStepNotNeeded")[1..],
        ["<code>true</code>", ""]
    );
    assert_eq!(
        cells("canHandleVariableCommunicationStepSize")[1..],
        ["", "<code>true</code>"]
    );
    assert_eq!(
        cells("providesDirectionalDerivative")[1..],
        ["<code>true</code>", "<code>true</code>"]
    );
}

#[test]
fn an_interface_the_model_description_lacks_gets_no_column_and_no_section() {
    let page = small_page();
    let section = section_of(&page, "capabilities");
    assert!(!section.contains("Model Exchange"), "{section}");
    assert!(!page.contains("<section id=\"model-exchange\">"));
    assert!(!page.contains("<section id=\"directional-derivatives\">"));
    let page = small_model_exchange_page();
    let section = section_of(&page, "capabilities");
    assert!(!section.contains("Co-Simulation"), "{section}");
    assert!(page.contains("<section id=\"model-exchange\">"));
    assert!(page.contains("<section id=\"directional-derivatives\">"));
}

#[test]
fn the_model_exchange_section_gives_the_states_in_the_order_of_the_derivatives() {
    let (_, description) = project_model_description();
    let page = render(&description);
    let section = section_of(&page, "model-exchange");
    let table = &section[section
        .find("<table class=\"continuous-states\">")
        .expect("a table of the continuous states")..];
    let table = &table[..table.find("</table>").expect("the table ends")];
    for (index, state) in ["x", "y", "v", "beta", "psi", "w_z"].iter().enumerate() {
        let row = format!(
            "<tr><td>{index}</td><td><a href=\"#variable-{state}\"><code>{state}</code></a>"
        );
        assert!(table.contains(&row), "{row}");
    }
    assert!(section.contains("6 continuous states"));
}

#[test]
fn the_model_exchange_section_gives_the_event_indicator_and_the_event_iteration() {
    let (_, description) = project_model_description();
    let page = render(&description);
    let section = section_of(&page, "model-exchange");
    // The FMU crate's PULL_AWAY_TIME; its own tests hold docs/fmu.md to it.
    let scale = 1.0;
    for needle in [
        "numberOfEventIndicators=\"2\"",
        "The second indicator, <code>cos(beta)</code>",
        &format!("z = v + {scale} s * max(a_rest, 0)"),
        "z = a_rest",
        "<code>z &gt; 0</code> exactly while the car rolls",
        "valuesOfContinuousStatesChanged = fmi2True",
        "newDiscreteStatesNeeded",
        "completedIntegratorStepNotNeeded=\"true\"",
        "nextEventTimeDefined",
    ] {
        assert!(section.contains(needle), "{needle}");
    }
}

#[test]
fn only_continuous_inputs_may_change_in_continuous_time_mode() {
    let (_, description) = project_model_description();
    let page = render(&description);
    let section = section_of(&page, "model-exchange");
    let link = |name: &str| format!("<a href=\"#variable-{name}\"><code>{name}</code></a>");
    let continuous = section
        .split("<p>")
        .find(|paragraph| paragraph.starts_with("The continuous inputs"))
        .expect("a paragraph on the continuous inputs");
    for input in ["delta", "F_B", "phi", "v_wind"] {
        assert!(continuous.contains(&link(input)), "{input}");
    }
    assert!(!continuous.contains(&link("gear")));
    let discrete = section
        .split("<p>")
        .find(|paragraph| paragraph.starts_with("The discrete input"))
        .expect("a paragraph on the discrete inputs");
    assert!(discrete.starts_with(&format!(
        "The discrete input {} changes only in event mode",
        link("gear")
    )));
}

#[test]
fn directional_derivatives_name_the_knowns_and_unknowns_of_each_interface() {
    let (_, description) = project_model_description();
    let page = render(&description);
    let section = section_of(&page, "directional-derivatives");
    let row = |interface: &str| -> Vec<String> {
        let start = section
            .find(&format!("<tr><td>{interface}</td>"))
            .unwrap_or_else(|| panic!("no row for {interface}"));
        let row = &section[start..];
        let row = &row[..row.find("</tr>").expect("the row ends")];
        row.split("<td>").skip(2).map(str::to_string).collect()
    };
    let link = |name: &str| format!("href=\"#variable-{name}\"");
    let model_exchange = row("Model Exchange");
    let co_simulation = row("Co-Simulation");
    for input in ["delta", "F_B", "phi", "v_wind"] {
        assert!(model_exchange[0].contains(&link(input)), "{input}");
        assert!(co_simulation[0].contains(&link(input)), "{input}");
    }
    for state in ["x", "y", "v", "beta", "psi", "w_z"] {
        assert!(model_exchange[0].contains(&link(state)), "{state}");
        assert!(!co_simulation[0].contains(&link(state)), "{state}");
        assert!(
            model_exchange[1].contains(&link(&format!("der({state})"))),
            "{state}"
        );
    }
    for not_known in ["gear", "m", "tyreModel"] {
        assert!(!model_exchange[0].contains(&link(not_known)), "{not_known}");
        assert!(!co_simulation[0].contains(&link(not_known)), "{not_known}");
    }
    for output in ["a_y", "F_sf", "delta_w"] {
        assert!(model_exchange[1].contains(&link(output)), "{output}");
        assert!(co_simulation[1].contains(&link(output)), "{output}");
    }
    assert!(section.contains("forward-mode automatic"));
}

#[test]
fn the_usage_shows_model_exchange_with_fmpy() {
    let (_, description) = project_model_description();
    let page = render(&description);
    let section = section_of(&page, "model-exchange");
    assert!(
        section.contains("fmi_type=&quot;ModelExchange&quot;"),
        "{section}"
    );
    assert!(!small_page().contains("fmi_type="));
}

// --- docs/*.md, the page's text -----------------------------------------------------------

use super::markdown::{self, Block, Source};

/// The headings of a Markdown file, read line by line outside code fences:
/// (level, title without backticks).
fn headings_of(markdown: &str) -> Vec<(usize, String)> {
    let mut headings = Vec::new();
    let mut in_code = false;
    for line in markdown.lines() {
        if line.starts_with("```") {
            in_code = !in_code;
            continue;
        }
        let level = line.chars().take_while(|&c| c == '#').count();
        if !in_code && (1..=6).contains(&level) && line[level..].starts_with(' ') {
            headings.push((level, line[level..].trim().replace('`', "")));
        }
    }
    headings
}

/// The text of the page's element that carries `id`, tags left out.
fn heading_text_at(page: &str, id: &str) -> String {
    let at = page
        .find(&format!("id=\"{id}\""))
        .unwrap_or_else(|| panic!("no element with the id `{id}`"));
    // The element is the heading itself, or the section the heading opens.
    let tag = page[..at].rfind('<').expect("the id is an attribute");
    let heading = if page[tag..].starts_with("<h") {
        &page[tag..]
    } else {
        let rest = &page[at..];
        &rest[rest.find("<h").expect("a heading")..]
    };
    let end = heading.find("</h").expect("the heading ends");
    let mut text = String::new();
    let mut in_tag = false;
    for character in heading[..end].chars() {
        match character {
            '<' => in_tag = true,
            '>' => in_tag = false,
            _ if !in_tag => text.push(character),
            _ => {}
        }
    }
    text.replace("&#39;", "'").replace("&amp;", "&")
}

#[test]
fn every_heading_of_docs_is_on_the_page_with_githubs_id() {
    let (_, description) = project_model_description();
    let page = render(&description);
    let mut count = 0;
    for source in &markdown::SOURCES {
        for (level, title) in headings_of(source.text) {
            let id = markdown::slug(&title);
            assert_eq!(
                heading_text_at(&page, &id),
                title,
                "{}: the heading `{}` {title}",
                source.path,
                "#".repeat(level)
            );
            if level <= 2 {
                assert!(
                    page.contains(&format!("<section class=\"part\" id=\"{id}\">"))
                        || page.contains(&format!("<section id=\"{id}\">")),
                    "{}: `{title}` is a section of its own",
                    source.path
                );
            }
            count += 1;
        }
    }
    assert!(count > 30, "{count} headings: the files were read");
}

#[test]
fn the_table_of_contents_lists_every_part_and_section_of_docs() {
    let (_, description) = project_model_description();
    let page = render(&description);
    let contents = &page[..page.find("</nav>").expect("a table of contents")];
    for source in &markdown::SOURCES {
        for (level, title) in headings_of(source.text) {
            let link = format!("<a href=\"#{}\">", markdown::slug(&title));
            assert_eq!(contents.contains(&link), level <= 2, "{title}");
        }
    }
}

#[test]
fn every_id_on_the_page_is_unique() {
    let (_, description) = project_model_description();
    for page in [
        render(&description),
        small_page(),
        small_model_exchange_page(),
    ] {
        let mut ids = std::collections::HashSet::new();
        for rest in page.split(" id=\"").skip(1) {
            let id = &rest[..rest.find('"').expect("the id ends")];
            assert!(
                ids.insert(id.to_string()),
                "two elements have the id `{id}`"
            );
        }
    }
}

#[test]
fn the_page_loads_nothing_from_outside() {
    let (_, description) = project_model_description();
    let page = render(&description);
    for tag in ["<script", "<link", "<iframe", "<object", "<embed", "url("] {
        assert!(!page.contains(tag), "{tag}");
    }
    for source in page.split(" src=\"").skip(1) {
        assert!(
            source.starts_with("data:image/png;base64,"),
            "{}",
            &source[..40]
        );
    }
}

#[test]
fn the_top_view_is_a_figure_with_its_caption() {
    let (_, description) = project_model_description();
    let page = render(&description);
    let figure = &page[page.find("<figure>").expect("a figure")..];
    let figure = &figure[..figure.find("</figure>").expect("the figure ends")];
    assert!(
        figure.contains("width=\"256\" height=\"256\" alt=\"Top view of the single track model\"")
    );
    assert!(
        figure.contains("<figcaption><em>Top view: one wheel per axle"),
        "{figure}"
    );
}

/// One Markdown file named `docs/test.md`, rendered with `blocks` and the
/// project's pictures.
fn render_test_file(text: &'static str, blocks: &[Block]) -> Result<markdown::Page, String> {
    let (_, description) = project_model_description();
    let sources = [Source {
        path: "docs/test.md",
        text,
    }];
    markdown::render(&sources, blocks, &super::IMAGES, true, &description)
}

fn shown(_: &ModelDescription) -> Option<String> {
    Some("<p>computed</p>\n".to_string())
}

fn nothing_to_show(_: &ModelDescription) -> Option<String> {
    None
}

#[test]
fn the_projects_docs_place_every_block_once() {
    let (_, description) = project_model_description();
    let page = markdown::render(
        &markdown::SOURCES,
        &super::BLOCKS,
        &super::IMAGES,
        true,
        &description,
    );
    assert!(page.is_ok(), "{}", page.err().unwrap_or_default());
}

#[test]
fn an_unknown_marker_is_refused_with_its_name_file_and_line() {
    let blocks = [Block {
        name: "inputs",
        render: shown,
    }];
    let problem = render_test_file(
        "# Title\n\n<!-- generated: inputs -->\n\n<!-- generated: tyre-curve -->\n",
        &blocks,
    )
    .err()
    .expect("an unknown marker is an error");
    assert!(problem.contains("docs/test.md: line 5"), "{problem}");
    assert!(problem.contains("tyre-curve"), "{problem}");
}

#[test]
fn a_block_without_its_marker_or_with_two_is_refused() {
    let blocks = [
        Block {
            name: "inputs",
            render: shown,
        },
        Block {
            name: "outputs",
            render: shown,
        },
    ];
    let missing = render_test_file("# Title\n\n<!-- generated: inputs -->\n", &blocks)
        .err()
        .expect("a missing block is an error");
    assert!(missing.contains("<!-- generated: outputs -->"), "{missing}");
    let twice = render_test_file(
        "# Title\n\n<!-- generated: inputs -->\n\n<!-- generated: outputs -->\n\n\
         <!-- generated: inputs -->\n",
        &blocks,
    )
    .err()
    .expect("a block placed twice is an error");
    assert!(
        twice.contains("2 markers `<!-- generated: inputs -->`"),
        "{twice}"
    );
}

#[test]
fn a_marker_is_replaced_by_its_block_and_a_block_with_nothing_drops_its_section() {
    let blocks = [
        Block {
            name: "computed",
            render: shown,
        },
        Block {
            name: "absent",
            render: nothing_to_show,
        },
    ];
    let page = render_test_file(
        "# Title\n\n## Kept\n\nText.\n\n<!-- generated: computed -->\n\n\
         <!-- a note for the repository's readers -->\n\n## Dropped\n\nMore.\n\n\
         <!-- generated: absent -->\n\n## After\n\nEnd.\n",
        &blocks,
    )
    .expect("the file renders");
    assert!(
        page.html
            .contains("<p>Text.</p>\n<p>computed</p>\n</section>"),
        "{}",
        page.html
    );
    assert!(
        !page.html.contains("Dropped") && !page.html.contains("More."),
        "{}",
        page.html
    );
    assert!(!page.html.contains("<!--"), "{}", page.html);
    let sections: Vec<&str> = page.contents[0]
        .sections
        .iter()
        .map(|section| section.id.as_str())
        .collect();
    assert_eq!(sections, ["kept", "after"]);
}

#[test]
fn what_the_page_cannot_show_is_refused() {
    for (text, complaint) in [
        (
            "Before the title.\n\n# Title\n",
            "before the file's `#` title",
        ),
        ("# Title\n\n<div>raw</div>\n", "raw HTML"),
        ("# Title\n\nSome <b>bold</b> text.\n", "inline HTML"),
        (
            "# Title\n\nSee [the README](../README.md).\n",
            "leads out of the page",
        ),
        (
            "# Title\n\nSee [this file](test.md), not a heading of it.\n",
            "leads out of the page",
        ),
        (
            "# Title\n\n![a picture](picture.png)\n",
            "not one the page can embed",
        ),
        (
            "# Title\n\nText ![inline](../xtask/src/docs/model.png)\n",
            "must begin its paragraph",
        ),
        (
            "# Title\n\n## Twice\n\n## Twice\n",
            "the id `twice` of an earlier one",
        ),
    ] {
        let problem = render_test_file(text, &[])
            .err()
            .unwrap_or_else(|| panic!("{text:?} renders"));
        assert!(problem.contains(complaint), "{text:?}: {problem}");
    }
}

#[test]
fn links_into_docs_become_links_within_the_page() {
    let (_, description) = project_model_description();
    let page = render(&description);
    assert!(page.contains("<a href=\"#beyond-the-note\">"));
    assert!(page.contains("<a href=\"#behaviour-an-importer-can-rely-on\">"));
    assert!(!page.contains(".md#"), "a link still names a file");
}

#[test]
fn formulas_and_examples_are_preformatted_and_escaped() {
    let (_, description) = project_model_description();
    let page = render(&description);
    assert!(page.contains("<pre class=\"formula\">x&#39;   = v * cos(psi - beta)\n"));
    assert!(page.contains("<pre class=\"code\">import numpy as np\n"));
    assert!(page.contains("-0.5 &lt;= delta &lt;= 0.5 [rad]"));
}

#[test]
fn the_inputs_docs_fmu_md_names_by_variability_are_the_model_descriptions() {
    let (_, description) = project_model_description();
    let page = render(&description);
    let section = section_of(&page, "model-exchange");
    let paragraph = |start: &str| -> String {
        section
            .split("<p>")
            .find(|paragraph| paragraph.starts_with(start))
            .unwrap_or_else(|| panic!("a paragraph on {start}"))
            .to_string()
    };
    let (continuous, discrete) = (
        paragraph("The continuous inputs"),
        paragraph("The discrete input"),
    );
    for input in description
        .variables
        .iter()
        .filter(|v| v.causality == "input")
    {
        let link = format!("href=\"#variable-{}\"", input.name);
        let is_continuous = input.variability == "continuous";
        assert_eq!(continuous.contains(&link), is_continuous, "{}", input.name);
        assert_eq!(discrete.contains(&link), !is_continuous, "{}", input.name);
    }
}

#[test]
fn the_counts_docs_fmu_md_writes_out_are_the_model_descriptions() {
    let (_, description) = project_model_description();
    let words = [
        "zero", "one", "two", "three", "four", "five", "six", "seven",
    ];
    let fmu = markdown::SOURCES[1].text;
    let states = words[description.continuous_states().len()];
    let indicators = words[description.number_of_event_indicators];
    assert!(
        fmu.contains(&format!("the {states} continuous states")),
        "{states}"
    );
    assert!(
        fmu.contains(&format!("{indicators} event indicators")),
        "{indicators}"
    );
}

#[test]
fn the_fmi3_page_differs_only_in_its_title_identity_and_footer() {
    let (_, description) = project_model_description();
    let fmi2 = render(&description);
    let fmi3 = render_fmi3(&description);
    let title = "SingleTrack: FMI 3.0 Model Exchange and Co-Simulation FMU";
    assert!(fmi3.contains(&format!("<title>{title}</title>")), "{title}");
    assert!(fmi3.contains(&format!("<h1>{title}</h1>")));
    assert!(fmi3.contains("<dt>Instantiation token</dt>"));
    assert!(!fmi3.contains("<dt>GUID</dt>"));
    assert!(fmi3.contains("translated from"));
    // Whatever lies between the header and the footer is the FMI 2.0 page's.
    let body = |page: &str| {
        let start = page.find("</header>").expect("a header");
        let end = page.find("<footer>").expect("a footer");
        page[start..end].to_string()
    };
    assert_eq!(body(&fmi2), body(&fmi3));
}

#[test]
fn the_fmi3_capabilities_are_those_of_the_translation() {
    let (_, description) = project_model_description();
    let page = render(&description);
    let start = page
        .find("<table class=\"fmi3-capabilities\">")
        .expect("the FMI 3.0 capabilities' table");
    let end = start + page[start..].find("</table>").expect("the table ends");
    let table = &page[start..end];
    for (attribute, model_exchange, co_simulation) in [
        ("providesAdjointDerivatives", "true", "true"),
        ("canGetAndSetFMUState", "true", "true"),
        ("needsCompletedIntegratorStep", "false", ""),
        ("hasEventMode", "", "false"),
    ] {
        let cell = |value: &str| {
            if value.is_empty() {
                "<td></td>".to_string()
            } else {
                format!("<td><code>{value}</code></td>")
            }
        };
        let row = format!(
            "<tr><td><code>{attribute}</code></td>{}{}</tr>",
            cell(model_exchange),
            cell(co_simulation)
        );
        assert!(table.contains(&row), "{row} in {table}");
    }
    assert!(
        !table.contains("canGetAndSetFMUstate"),
        "FMI 2.0's spelling"
    );
}

#[test]
fn the_drivers_page_is_docs_driver_md_with_its_links_to_the_cars_docs_as_text() {
    let (_, description) = project_model_description();
    let page = super::render_page(&super::DRIVER_PAGE, &description);
    assert!(
        page.contains("Stanley with feedforward"),
        "docs/driver.md's text"
    );
    assert!(
        !page.contains("href=\"model.md"),
        "no link out of the archive"
    );
    assert!(
        !page.contains("href=\"fmu.md"),
        "no link out of the archive"
    );
    assert!(page.contains("model.md"), "the link's text stays");
    assert!(
        page.contains("<code>docs/driver.md</code>"),
        "the footer names the source"
    );
    assert!(!page.contains("<code>docs/model.md</code>"), "and no other");
    assert!(
        !page.contains("href=\"#variable-"),
        "no links to variable tables the page lacks"
    );
}

#[test]
fn a_link_to_a_file_that_is_not_a_doc_still_leads_out_of_the_page() {
    let problem = render_test_file("# T\n\nSee [the notes](notes.md).\n", &[])
        .err()
        .expect("refused");
    assert!(problem.contains("leads out of the page"), "{problem}");
}
