//! `documentation/index.html` of an FMU: one self-contained page (inline CSS,
//! no scripts, no external resources) describing the model and its interface.
//!
//! The text is the repository's specification, rendered by [`markdown`], so
//! that it exists once: docs/model.md and docs/fmu.md for the car
//! ([`CAR_PAGE`]), docs/driver.md for the driver ([`DRIVER_PAGE`]). Where the Markdown has a
//! marker, the page inserts a block computed from the model description
//! ([`BLOCKS`]: the variable tables of [`interface`], the lists of
//! [`model_exchange`] and [`directional_derivatives`]), so the page always
//! matches the `modelDescription.xml` packed beside it.

mod directional_derivatives;
mod html;
mod interface;
mod markdown;
mod model_exchange;

use crate::model_description::ModelDescription;
use html::{code, escape};
use markdown::{Block, Entry, Image};

/// The FMU's icon (`model.png` at the archive's root, FMI 2.0 section 2.4):
/// a top view of the single track model. Drawn by `examples/model_icon.py`
/// and committed, so that packaging needs no Python.
pub const MODEL_ICON: &[u8] = include_bytes!("model.png");

/// The pictures docs/*.md may show, embedded in the page.
const IMAGES: [Image; 1] = [Image {
    path: "xtask/src/docs/model.png",
    png: MODEL_ICON,
}];

/// Every block of the page, by the name of its marker
/// `<!-- generated: NAME -->` in docs/*.md.
const BLOCKS: [Block; 15] = [
    Block {
        name: "default-experiment",
        render: interface::default_experiment,
    },
    Block {
        name: "other-variables",
        render: interface::other_variables,
    },
    Block {
        name: "inputs",
        render: interface::inputs,
    },
    Block {
        name: "states",
        render: interface::states,
    },
    Block {
        name: "state-derivatives",
        render: interface::state_derivatives,
    },
    Block {
        name: "outputs",
        render: interface::outputs,
    },
    Block {
        name: "parameters",
        render: interface::parameters,
    },
    Block {
        name: "continuous-states",
        render: model_exchange::continuous_states,
    },
    Block {
        name: "event-indicators",
        render: model_exchange::event_indicators,
    },
    Block {
        name: "initial-unknowns",
        render: model_exchange::initial_unknowns,
    },
    Block {
        name: "directional-derivatives",
        render: directional_derivatives::knowns_and_unknowns,
    },
    Block {
        name: "units",
        render: interface::units,
    },
    Block {
        name: "capabilities",
        render: interface::capabilities,
    },
    Block {
        name: "log-categories",
        render: interface::log_categories,
    },
    Block {
        name: "fmi3-capabilities",
        render: interface::fmi3_capabilities,
    },
];

/// What a page is made of: the Markdown files in page order, the blocks
/// their markers place, the pictures they may show, and whether inline code
/// naming a variable links to its row of the generated variable tables
/// (which only a page with those blocks has).
pub struct PageText {
    pub sources: &'static [markdown::Source],
    pub blocks: &'static [Block],
    pub images: &'static [Image],
    pub link_variables: bool,
}

/// The car's page: the physics, then what an importer sees, with the tables
/// computed from the model description.
pub const CAR_PAGE: PageText = PageText {
    sources: &markdown::SOURCES,
    blocks: &BLOCKS,
    images: &IMAGES,
    link_variables: true,
};

/// The driver's page: its specification, whose tables are its own Markdown.
pub const DRIVER_PAGE: PageText = PageText {
    sources: &markdown::DRIVER_SOURCES,
    blocks: &[],
    images: &[],
    link_variables: false,
};

/// The archive a page goes into: the FMI 3.0 one gets the same text and
/// tables, under FMI 3.0's identity.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Archive {
    Fmi2,
    Fmi3,
}

/// The whole page of the car's FMI 2.0 archive.
#[cfg(test)]
pub fn render(description: &ModelDescription) -> String {
    render_for(&CAR_PAGE, description, Archive::Fmi2)
}

/// The page of the car's FMI 3.0 archive.
#[cfg(test)]
pub fn render_fmi3(description: &ModelDescription) -> String {
    render_for(&CAR_PAGE, description, Archive::Fmi3)
}

/// The whole page `text` of the FMI 2.0 archive with `description`.
pub fn render_page(text: &PageText, description: &ModelDescription) -> String {
    render_for(text, description, Archive::Fmi2)
}

/// The page of the FMI 3.0 archive, from the FMI 2.0 source its model
/// description is translated from: the same page but for its title, its
/// identity (FMI 3.0, the instantiation token) and its footer.
pub fn render_page_fmi3(text: &PageText, description: &ModelDescription) -> String {
    render_for(text, description, Archive::Fmi3)
}

fn render_for(page_text: &PageText, description: &ModelDescription, archive: Archive) -> String {
    let fmi_version = match archive {
        Archive::Fmi2 => description.fmi_version.as_str(),
        Archive::Fmi3 => "3.0",
    };
    let title = format!(
        "{}: FMI {fmi_version} {} FMU",
        description.model_name,
        interfaces(description)
    );
    // docs/*.md are compiled in, and the tests render them: a failure here is
    // a mistake in the Markdown that a test names.
    let text = markdown::render(
        page_text.sources,
        page_text.blocks,
        page_text.images,
        page_text.link_variables,
        description,
    )
    .unwrap_or_else(|problem| panic!("the documentation page cannot be rendered: {problem}"));

    let mut page = String::new();
    page.push_str(&head(&title));
    page.push_str(&header(&title, description, archive));
    page.push_str(&table_of_contents(&text.contents));
    page.push_str("<main>\n");
    page.push_str(&text.html);
    page.push_str("</main>\n");
    page.push_str(&footer(page_text, archive));
    page.push_str("</body>\n</html>\n");
    page
}

/// The interfaces the model description declares, for the title:
/// "Model Exchange and Co-Simulation".
fn interfaces(description: &ModelDescription) -> &'static str {
    match (&description.model_exchange, &description.co_simulation) {
        (Some(_), Some(_)) => "Model Exchange and Co-Simulation",
        (Some(_), None) => "Model Exchange",
        (None, Some(_)) => "Co-Simulation",
        (None, None) => "(no interface declared)",
    }
}

fn head(title: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\" />\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\" />\n\
         <title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n",
        escape(title)
    )
}

/// Title and identity: what a user checks first to see which FMU this is.
fn header(title: &str, description: &ModelDescription, archive: Archive) -> String {
    let (fmi_version, token) = match archive {
        Archive::Fmi2 => (description.fmi_version.as_str(), "GUID"),
        Archive::Fmi3 => ("3.0", "Instantiation token"),
    };
    let mut facts = vec![("FMI version", code(fmi_version))];
    if let Some(version) = &description.version {
        facts.push(("Model version", code(version)));
    }
    facts.push((token, code(&description.guid)));
    if let Some(tool) = &description.generation_tool {
        facts.push(("Generated by", escape(tool)));
    }
    let facts: String = facts
        .into_iter()
        .map(|(name, value)| format!("<dt>{}</dt><dd>{value}</dd>\n", escape(name)))
        .collect();
    let summary = description
        .description
        .as_deref()
        .map(|text| format!("<p class=\"summary\">{}</p>\n", escape(text)))
        .unwrap_or_default();
    format!(
        "<header>\n<h1>{}</h1>\n{summary}<dl class=\"identity\">\n{facts}</dl>\n</header>\n",
        escape(title)
    )
}

/// The parts of the page, each with its sections.
fn table_of_contents(parts: &[Entry]) -> String {
    let item = |entry: &Entry| {
        format!(
            "<a href=\"#{}\">{}</a>",
            escape(&entry.id),
            escape(&entry.title)
        )
    };
    let mut items = String::new();
    for part in parts {
        items.push_str(&format!("<li>{}", item(part)));
        if !part.sections.is_empty() {
            items.push_str("\n<ol>\n");
            for section in &part.sections {
                items.push_str(&format!("<li>{}</li>\n", item(section)));
            }
            items.push_str("</ol>\n");
        }
        items.push_str("</li>\n");
    }
    format!("<nav>\n<h2>Contents</h2>\n<ol>\n{items}</ol>\n</nav>\n")
}

/// Where the page comes from: its Markdown files and, with generated
/// blocks, the model description.
fn footer(text: &PageText, archive: Archive) -> String {
    let files: Vec<String> = text
        .sources
        .iter()
        .map(|source| format!("<code>{}</code>", source.path))
        .collect();
    let files = match files.as_slice() {
        [.., last] if files.len() > 1 => {
            format!("{} and {last}", files[..files.len() - 1].join(", "))
        }
        _ => files.join(""),
    };
    let tables = match (text.blocks.is_empty(), archive) {
        (true, _) => String::new(),
        (false, Archive::Fmi2) => ", the tables and figures come from the \
                                   <code>modelDescription.xml</code> in this archive"
            .to_string(),
        (false, Archive::Fmi3) => ", the tables and figures come from the FMI 2.0 \
                                   <code>modelDescription.xml</code> that this archive's FMI 3.0 \
                                   one is translated from, with the same names and value \
                                   references (a Real is a Float64 in FMI 3.0, an Integer an \
                                   Int32)"
            .to_string(),
    };
    format!(
        "<footer>\n<p>Generated by <code>cargo xtask fmu</code>: the text is the project's \
         {files}{tables}.</p>\n</footer>\n"
    )
}

/// Light and dark colour schemes follow the reader's system setting.
const STYLE: &str = r#"
:root {
  --text: #1d232b; --muted: #5a6573; --background: #ffffff; --surface: #f4f6f9;
  --border: #d8dee6; --accent: #1f5fa8; --status: #b26a00; --status-surface: #fff6e5;
  color-scheme: light dark;
}
@media (prefers-color-scheme: dark) {
  :root {
    --text: #e3e7ec; --muted: #9aa6b4; --background: #14181d; --surface: #1d232b;
    --border: #313a45; --accent: #7fb3ee; --status: #f0b050; --status-surface: #2b2414;
  }
}
* { box-sizing: border-box; }
body {
  margin: 0 auto; max-width: 72rem; padding: 2rem 1.5rem 4rem;
  font: 16px/1.55 system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue", sans-serif;
  color: var(--text); background: var(--background);
}
h1 { font-size: 2rem; margin: 0 0 0.5rem; }
h2 { font-size: 1.6rem; margin: 3rem 0 0.75rem; padding-bottom: 0.3rem;
     border-bottom: 2px solid var(--border); }
h3 { font-size: 1.3rem; margin: 2.25rem 0 0.6rem; padding-bottom: 0.25rem;
     border-bottom: 1px solid var(--border); }
h4 { font-size: 1.1rem; margin: 1.5rem 0 0.5rem; }
h5 { font-size: 1rem; margin: 1.25rem 0 0.4rem; }
a { color: var(--accent); }
code, pre { font-family: ui-monospace, "SFMono-Regular", Menlo, Consolas, monospace;
            font-size: 0.92em; }
pre { background: var(--surface); border: 1px solid var(--border); border-radius: 6px;
      padding: 0.9rem 1rem; overflow-x: auto; line-height: 1.45; }
pre.formula { border-left: 4px solid var(--accent); }
.summary { color: var(--muted); font-size: 1.1rem; margin-top: 0; }
dl.identity { display: grid; grid-template-columns: max-content 1fr; gap: 0.2rem 1rem;
              margin: 1rem 0; }
dl.identity dt { color: var(--muted); }
dl.identity dd { margin: 0; }
nav { background: var(--surface); border: 1px solid var(--border); border-radius: 6px;
      padding: 0.5rem 1.5rem 0.75rem; margin: 1.5rem 0; }
nav h2 { border: none; margin: 0.5rem 0; font-size: 1.1rem; }
nav ol { margin: 0; padding-left: 1.25rem; }
nav > ol { columns: 2 20rem; }
nav > ol > li { break-inside: avoid; margin-bottom: 0.5rem; }
table { border-collapse: collapse; width: 100%; margin: 0.75rem 0 1.5rem;
        font-size: 0.92rem; display: block; overflow-x: auto; }
th, td { border: 1px solid var(--border); padding: 0.35rem 0.6rem; text-align: left;
         vertical-align: top; }
th { background: var(--surface); white-space: nowrap; }
tbody tr:nth-child(even) { background: var(--surface); }
td:first-child { white-space: nowrap; }
tr:target { outline: 2px solid var(--accent); }
.status { border: 1px solid var(--status); border-left-width: 6px; border-radius: 6px;
          background: var(--status-surface); padding: 0.25rem 1rem; }
.status-label { color: var(--status); font-weight: 600; text-transform: uppercase;
                letter-spacing: 0.05em; font-size: 0.85rem; }
figure { float: right; margin: 0 0 1rem 1.5rem; max-width: 256px; }
figure img { display: block; border: 1px solid var(--border); border-radius: 6px;
             background: #ffffff; }
figcaption { color: var(--muted); font-size: 0.85rem; }
section { clear: both; }
footer { margin-top: 3rem; color: var(--muted); font-size: 0.9rem; }
"#;

#[cfg(test)]
mod tests;
