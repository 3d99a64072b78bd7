//! docs/*.md, the repository's specification, rendered as the text of the
//! documentation page, so that the page and the repository say the same.
//!
//! What the Markdown becomes on the page:
//!
//! - A file's `#` heading opens a part of the page and each `##` heading a
//!   section in it (both `<section>`s), with the ids GitHub gives the
//!   headings: a link such as `fmu.md#model-exchange` works in the repository
//!   and, as `#model-exchange`, on the page. Deeper headings stay inside their
//!   section, one level down.
//! - A comment line `<!-- generated: NAME -->` is replaced by the [`Block`]
//!   NAME, computed from the model description; a block with nothing to show
//!   for it (no states, no Model Exchange) leaves out its whole section. Other
//!   comments are left out, and other raw HTML is refused, so that the page
//!   stays self-contained.
//! - Fenced code without a language is a formula, code with one an example.
//! - A paragraph that begins with an image is a figure, the rest of the
//!   paragraph its caption, and the image is embedded in the page.
//! - Inline code that names a variable links to its row in the variable tables.
//! - Links lead into docs/*.md or to the web, nowhere else: a page inside an
//!   FMU has no repository beside it.

use std::collections::{HashMap, HashSet};
use std::ops::Range;

use pulldown_cmark::html::push_html;
use pulldown_cmark::{CodeBlockKind, CowStr, Event, HeadingLevel, Options, Parser, Tag, TagEnd};

use super::html::escape;
use super::interface::variable_link;
use crate::model_description::ModelDescription;

/// A Markdown file of the repository, by its path from the workspace root.
pub struct Source {
    pub path: &'static str,
    pub text: &'static str,
}

/// docs/*.md in page order: the physics, then what an importer sees.
pub const SOURCES: [Source; 2] = [
    Source {
        path: "docs/model.md",
        text: include_str!("../../../docs/model.md"),
    },
    Source {
        path: "docs/fmu.md",
        text: include_str!("../../../docs/fmu.md"),
    },
];

/// The driver's page: its specification alone.
pub const DRIVER_SOURCES: [Source; 1] = [Source {
    path: "docs/driver.md",
    text: include_str!("../../../docs/driver.md"),
}];

/// A part of the page computed from the model description, placed where the
/// Markdown has `<!-- generated: NAME -->`. `None` says that the model
/// description has nothing of the kind, and leaves out the marker's section.
pub struct Block {
    pub name: &'static str,
    pub render: fn(&ModelDescription) -> Option<String>,
}

/// A PNG picture the Markdown may show, by its path from the workspace root.
pub struct Image {
    pub path: &'static str,
    pub png: &'static [u8],
}

/// A part or a section of the page, for the table of contents.
pub struct Entry {
    pub id: String,
    pub title: String,
    /// The sections of a part; none for a section.
    pub sections: Vec<Entry>,
}

/// The rendered Markdown: the page's main text and its table of contents.
pub struct Page {
    pub html: String,
    pub contents: Vec<Entry>,
}

/// Renders `sources` in order. Fails, naming the file and line, on what the
/// page cannot show: an unknown marker, raw HTML, a link out of docs/*.md, an
/// unknown image, two headings with one id; and on a block of `blocks` that no
/// marker places, or that two do.
pub fn render(
    sources: &[Source],
    blocks: &[Block],
    images: &[Image],
    link_variables: bool,
    description: &ModelDescription,
) -> Result<Page, String> {
    let mut context = Context {
        sources,
        blocks,
        images,
        link_variables,
        description,
        markers: HashMap::new(),
        ids: HashSet::new(),
    };
    let mut page = Page {
        html: String::new(),
        contents: Vec::new(),
    };
    for source in sources {
        FileRenderer::new(&mut context, source, &mut page)
            .run()
            .map_err(|problem| format!("{}: {problem}", source.path))?;
    }
    for block in blocks {
        match context.markers.get(block.name).copied().unwrap_or(0) {
            1 => {}
            0 => {
                return Err(format!(
                    "no `<!-- generated: {} -->` in {}: the page would lack that block",
                    block.name,
                    paths(sources)
                ));
            }
            count => {
                return Err(format!(
                    "{count} markers `<!-- generated: {} -->` in {}: a block has one place",
                    block.name,
                    paths(sources)
                ));
            }
        }
    }
    Ok(page)
}

/// The id GitHub gives a heading: lower case, punctuation dropped, spaces
/// turned into hyphens.
pub fn slug(title: &str) -> String {
    title
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|character| match character {
            ' ' => Some('-'),
            '-' | '_' => Some(character),
            _ if character.is_alphanumeric() => Some(character),
            _ => None,
        })
        .collect()
}

fn paths(sources: &[Source]) -> String {
    let paths: Vec<&str> = sources.iter().map(|source| source.path).collect();
    paths.join(", ")
}

/// What the files of one page share: the blocks and pictures to place, the
/// markers met so far, and the ids taken.
struct Context<'page> {
    sources: &'page [Source],
    blocks: &'page [Block],
    images: &'page [Image],
    link_variables: bool,
    description: &'page ModelDescription,
    markers: HashMap<&'static str, usize>,
    ids: HashSet<String>,
}

/// A part or section being written: its heading and the events of its text so
/// far, which are turned into HTML when it closes.
struct Open {
    id: String,
    title: String,
    title_html: String,
    events: Vec<Event<'static>>,
    omitted: bool,
}

impl Open {
    fn new(id: String, title: String, title_html: String) -> Self {
        Open {
            id,
            title,
            title_html,
            events: Vec::new(),
            omitted: false,
        }
    }

    fn body(&mut self) -> String {
        let mut html = String::new();
        push_html(&mut html, self.events.drain(..));
        html
    }
}

/// One file's events, walked once, written into the page.
struct FileRenderer<'run, 'page> {
    context: &'run mut Context<'page>,
    source: &'page Source,
    page: &'run mut Page,
    events: Vec<(Event<'static>, Range<usize>)>,
    next: usize,
    part: Option<Open>,
    /// The sections of the open part, written and listed.
    part_sections: (String, Vec<Entry>),
    section: Option<Open>,
    /// How many links the walk is inside: code in a link is not linked again.
    link_depth: usize,
    /// For each link the walk is inside, whether it was left out (a link to
    /// a file of docs/ that is not on the page): its text stays.
    left_out: Vec<bool>,
}

impl<'run, 'page> FileRenderer<'run, 'page> {
    fn new(context: &'run mut Context<'page>, source: &'page Source, page: &'run mut Page) -> Self {
        let events = Parser::new_ext(source.text, Options::ENABLE_TABLES)
            .into_offset_iter()
            .collect();
        FileRenderer {
            context,
            source,
            page,
            events,
            next: 0,
            part: None,
            part_sections: (String::new(), Vec::new()),
            section: None,
            link_depth: 0,
            left_out: Vec::new(),
        }
    }

    fn run(mut self) -> Result<(), String> {
        while let Some((event, range)) = self.take() {
            match event {
                Event::Start(Tag::Heading { level, .. }) => self.heading(level, &range)?,
                Event::Start(Tag::CodeBlock(kind)) => self.code_block(&kind, &range)?,
                Event::Start(Tag::HtmlBlock) => self.html_block(&range)?,
                Event::Start(Tag::Paragraph) if self.image_follows() => self.figure(&range)?,
                event => {
                    let event = self.inline(event, &range)?;
                    self.push(event, &range)?;
                }
            }
        }
        self.close_part();
        Ok(())
    }

    fn take(&mut self) -> Option<(Event<'static>, Range<usize>)> {
        let event = self.events.get(self.next).cloned();
        self.next += 1;
        event
    }

    /// The events up to `end`, which is consumed.
    fn take_until(&mut self, end: TagEnd) -> Vec<(Event<'static>, Range<usize>)> {
        let mut inner = Vec::new();
        while let Some((event, range)) = self.take() {
            if event == Event::End(end) {
                break;
            }
            inner.push((event, range));
        }
        inner
    }

    fn image_follows(&self) -> bool {
        matches!(
            self.events.get(self.next),
            Some((Event::Start(Tag::Image { .. }), _))
        )
    }

    fn line(&self, range: &Range<usize>) -> usize {
        self.source.text[..range.start].matches('\n').count() + 1
    }

    /// The open section, else the open part's introduction.
    fn open(&mut self, range: &Range<usize>) -> Result<&mut Open, String> {
        let line = self.line(range);
        self.section
            .as_mut()
            .or(self.part.as_mut())
            .ok_or_else(|| format!("line {line}: text before the file's `#` title"))
    }

    fn push(&mut self, event: Event<'static>, range: &Range<usize>) -> Result<(), String> {
        self.open(range)?.events.push(event);
        Ok(())
    }

    fn push_html(&mut self, html: String, range: &Range<usize>) -> Result<(), String> {
        self.push(Event::Html(CowStr::from(html)), range)
    }

    /// `#` opens a part, `##` a section; deeper headings are written where
    /// they stand, one level down, since the page's `<h1>` is its title.
    fn heading(&mut self, level: HeadingLevel, range: &Range<usize>) -> Result<(), String> {
        let line = self.line(range);
        let inner: Vec<Event> = self
            .take_until(TagEnd::Heading(level))
            .into_iter()
            .map(|(event, _)| match event {
                Event::SoftBreak => Event::Text(" ".into()),
                event => event,
            })
            .collect();
        let title: String = inner
            .iter()
            .filter_map(|event| match event {
                Event::Text(text) | Event::Code(text) => Some(text.as_ref()),
                _ => None,
            })
            .collect();
        let id = slug(&title);
        if !self.context.ids.insert(id.clone()) {
            return Err(format!(
                "line {line}: the heading \"{title}\" has the id `{id}` of an earlier one"
            ));
        }
        let mut title_html = String::new();
        push_html(&mut title_html, inner.into_iter());
        match level {
            HeadingLevel::H1 => {
                self.close_part();
                self.part = Some(Open::new(id, title, title_html));
            }
            HeadingLevel::H2 => {
                if self.part.is_none() {
                    return Err(format!("line {line}: a `##` section before the `#` title"));
                }
                self.close_section();
                self.section = Some(Open::new(id, title, title_html));
            }
            HeadingLevel::H6 => {
                return Err(format!(
                    "line {line}: a `######` heading would be the page's <h7>"
                ));
            }
            level => {
                let tag = format!("h{}", level as usize + 1);
                self.push_html(
                    format!("<{tag} id=\"{}\">{title_html}</{tag}>\n", escape(&id)),
                    range,
                )?;
            }
        }
        Ok(())
    }

    fn close_section(&mut self) {
        let Some(mut section) = self.section.take() else {
            return;
        };
        if section.omitted {
            return;
        }
        let body = section.body();
        let (html, entries) = &mut self.part_sections;
        html.push_str(&format!(
            "<section id=\"{}\">\n<h3>{}</h3>\n{body}</section>\n",
            escape(&section.id),
            section.title_html
        ));
        entries.push(Entry {
            id: section.id,
            title: section.title,
            sections: Vec::new(),
        });
    }

    fn close_part(&mut self) {
        self.close_section();
        let (sections, entries) = std::mem::take(&mut self.part_sections);
        let Some(mut part) = self.part.take() else {
            return;
        };
        if part.omitted {
            return;
        }
        let introduction = part.body();
        self.page.html.push_str(&format!(
            "<section class=\"part\" id=\"{}\">\n<h2>{}</h2>\n{introduction}{sections}</section>\n",
            escape(&part.id),
            part.title_html
        ));
        self.page.contents.push(Entry {
            id: part.id,
            title: part.title,
            sections: entries,
        });
    }

    /// Formulas and examples, escaped with the page's own escaping.
    fn code_block(&mut self, kind: &CodeBlockKind, range: &Range<usize>) -> Result<(), String> {
        let text: String = self
            .take_until(TagEnd::CodeBlock)
            .into_iter()
            .filter_map(|(event, _)| match event {
                Event::Text(text) => Some(text.to_string()),
                _ => None,
            })
            .collect();
        let class = match kind {
            CodeBlockKind::Fenced(language) if !language.trim().is_empty() => "code",
            _ => "formula",
        };
        self.push_html(
            format!(
                "<pre class=\"{class}\">{}</pre>\n",
                escape(text.trim_end_matches('\n'))
            ),
            range,
        )
    }

    /// A marker is replaced by its block; other comments are for the
    /// repository's readers only.
    fn html_block(&mut self, range: &Range<usize>) -> Result<(), String> {
        let line = self.line(range);
        let html: String = self
            .take_until(TagEnd::HtmlBlock)
            .into_iter()
            .filter_map(|(event, _)| match event {
                Event::Html(text) | Event::Text(text) => Some(text.to_string()),
                _ => None,
            })
            .collect();
        let html = html.trim();
        let Some(comment) = html
            .strip_prefix("<!--")
            .and_then(|rest| rest.strip_suffix("-->"))
        else {
            return Err(format!(
                "line {line}: raw HTML `{html}`: the page takes Markdown, and comments"
            ));
        };
        let Some(name) = comment.trim().strip_prefix("generated:") else {
            return Ok(());
        };
        let name = name.trim();
        let Some(block) = self.context.blocks.iter().find(|block| block.name == name) else {
            let known: Vec<&str> = self.context.blocks.iter().map(|block| block.name).collect();
            return Err(format!(
                "line {line}: unknown marker `<!-- generated: {name} -->`; the blocks are {}",
                known.join(", ")
            ));
        };
        *self.context.markers.entry(block.name).or_insert(0) += 1;
        match (block.render)(self.context.description) {
            Some(html) => self.push_html(html, range),
            None => {
                self.open(range)?.omitted = true;
                Ok(())
            }
        }
    }

    /// An image and the rest of its paragraph, the caption, as a `<figure>`.
    fn figure(&mut self, range: &Range<usize>) -> Result<(), String> {
        let line = self.line(range);
        let Some((Event::Start(Tag::Image { dest_url, .. }), _)) = self.take() else {
            unreachable!("`image_follows` saw the image");
        };
        let alternative: String = self
            .take_until(TagEnd::Image)
            .into_iter()
            .filter_map(|(event, _)| match event {
                Event::Text(text) | Event::Code(text) => Some(text.to_string()),
                _ => None,
            })
            .collect();
        let mut caption = Vec::new();
        for (event, range) in self.take_until(TagEnd::Paragraph) {
            caption.push(self.inline(event, &range)?);
        }
        // The line break between the image and its caption.
        while caption
            .first()
            .is_some_and(|event| *event == Event::HardBreak || text_is_blank(event))
        {
            caption.remove(0);
        }
        let png = self.image(&dest_url, line)?;
        let (width, height) = png_size(png).ok_or_else(|| {
            format!("line {line}: `{dest_url}` is no PNG file, the only kind the page embeds")
        })?;
        let mut caption_html = String::new();
        push_html(&mut caption_html, caption.into_iter());
        let caption_html = if caption_html.is_empty() {
            String::new()
        } else {
            format!("<figcaption>{caption_html}</figcaption>\n")
        };
        self.push_html(
            format!(
                "<figure>\n<img src=\"data:image/png;base64,{}\" width=\"{width}\" \
                 height=\"{height}\" alt=\"{}\" />\n{caption_html}</figure>\n",
                base64(png),
                escape(&alternative)
            ),
            range,
        )
    }

    /// The picture a Markdown image path names, relative to the file.
    fn image(&self, path: &str, line: usize) -> Result<&'static [u8], String> {
        let resolved = resolve(self.source.path, path);
        self.context
            .images
            .iter()
            .find(|image| image.path == resolved)
            .map(|image| image.png)
            .ok_or_else(|| {
                format!(
                    "line {line}: the image `{path}` ({resolved}) is not one the page can embed"
                )
            })
    }

    /// Inline events as the page writes them: links rewritten, variable
    /// names linked, soft line breaks as spaces.
    fn inline(
        &mut self,
        event: Event<'static>,
        range: &Range<usize>,
    ) -> Result<Event<'static>, String> {
        let line = self.line(range);
        Ok(match event {
            Event::Code(name) if self.link_depth == 0 && self.context.link_variables => {
                match self
                    .context
                    .description
                    .variables
                    .iter()
                    .find(|v| *v.name == *name)
                {
                    Some(variable) => Event::InlineHtml(CowStr::from(variable_link(variable))),
                    None => Event::Code(name),
                }
            }
            Event::SoftBreak => Event::Text(" ".into()),
            Event::InlineHtml(html) => {
                return Err(format!(
                    "line {line}: inline HTML `{html}`: the page takes Markdown, and a marker \
                     stands on a line of its own"
                ));
            }
            Event::Start(Tag::Image { dest_url, .. }) => {
                return Err(format!(
                    "line {line}: the image `{dest_url}` must begin its paragraph, which is then \
                     a figure with the rest as its caption"
                ));
            }
            Event::Start(Tag::Link {
                link_type,
                dest_url,
                title,
                id,
            }) => {
                self.link_depth += 1;
                let left_out = self.is_off_the_page(&dest_url);
                self.left_out.push(left_out);
                if left_out {
                    Event::Text(CowStr::from(""))
                } else {
                    Event::Start(Tag::Link {
                        link_type,
                        dest_url: CowStr::from(self.link_target(&dest_url, line)?),
                        title,
                        id,
                    })
                }
            }
            Event::End(TagEnd::Link) => {
                self.link_depth -= 1;
                if self.left_out.pop().unwrap_or(false) {
                    Event::Text(CowStr::from(""))
                } else {
                    Event::End(TagEnd::Link)
                }
            }
            event => event,
        })
    }

    /// Whether `target` is a Markdown file of docs/ that is not on this page
    /// (the driver's page links to the car's model.md): such a link is left
    /// out and its text kept, as the page inside an FMU has no repository
    /// beside it.
    fn is_off_the_page(&self, target: &str) -> bool {
        let file = target.split_once('#').map_or(target, |(file, _)| file);
        let file = resolve(self.source.path, file);
        let is_doc = SOURCES
            .iter()
            .chain(&DRIVER_SOURCES)
            .any(|source| source.path == file);
        is_doc
            && !self
                .context
                .sources
                .iter()
                .any(|source| source.path == file)
    }

    /// A link's target on the page: `model.md#x` becomes `#x`.
    fn link_target(&self, target: &str, line: usize) -> Result<String, String> {
        let external = ["#", "https://", "http://", "mailto:"];
        if external.iter().any(|prefix| target.starts_with(prefix)) {
            return Ok(target.to_string());
        }
        let (file, fragment) = target.split_once('#').unwrap_or((target, ""));
        let file = resolve(self.source.path, file);
        let is_source = self
            .context
            .sources
            .iter()
            .any(|source| source.path == file);
        if is_source && !fragment.is_empty() {
            Ok(format!("#{fragment}"))
        } else {
            Err(format!(
                "line {line}: the link `{target}` leads out of the page: link to a heading of \
                 {} (`file.md#heading`) or to the web",
                paths(self.context.sources)
            ))
        }
    }
}

fn text_is_blank(event: &Event) -> bool {
    matches!(event, Event::Text(text) if text.trim().is_empty())
}

/// `relative` from the file at `from`, both from the workspace root:
/// `resolve("docs/model.md", "../xtask/a.png")` is `xtask/a.png`.
fn resolve(from: &str, relative: &str) -> String {
    let mut parts: Vec<&str> = from.split('/').collect();
    parts.pop();
    for part in relative.split('/') {
        match part {
            "" | "." => {}
            ".." => {
                parts.pop();
            }
            part => parts.push(part),
        }
    }
    parts.join("/")
}

/// Width and height from a PNG file's header (its IHDR chunk comes first).
fn png_size(png: &[u8]) -> Option<(u32, u32)> {
    let signature: &[u8] = b"\x89PNG\r\n\x1a\n";
    if png.len() < 24 || &png[..8] != signature || &png[12..16] != b"IHDR" {
        return None;
    }
    let number = |at: usize| u32::from_be_bytes([png[at], png[at + 1], png[at + 2], png[at + 3]]);
    Some((number(16), number(20)))
}

/// Standard base64 (RFC 4648, with padding), for the pictures embedded in the
/// page.
fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut text = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let group = chunk
            .iter()
            .enumerate()
            .fold(0u32, |group, (index, &byte)| {
                group | u32::from(byte) << (16 - 8 * index)
            });
        for index in 0..4 {
            if index <= chunk.len() {
                text.push(char::from(
                    ALPHABET[(group >> (18 - 6 * index)) as usize & 63],
                ));
            } else {
                text.push('=');
            }
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::{base64, resolve, slug};

    #[test]
    fn base64_is_rfc_4648s() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    }

    #[test]
    fn heading_ids_are_githubs() {
        // What GitHub gives these headings, read off its rendering.
        assert_eq!(slug("The FMU's contract"), "the-fmus-contract");
        assert_eq!(slug("Parameters (defaults)"), "parameters-defaults");
        assert_eq!(slug("Equations of motion II"), "equations-of-motion-ii");
        assert_eq!(
            slug("State, inputs and sign conventions"),
            "state-inputs-and-sign-conventions"
        );
        assert_eq!(slug("The `fmi2_x` call - why"), "the-fmi2_x-call---why");
        assert_eq!(slug("Universität Bayreuth"), "universität-bayreuth");
    }

    #[test]
    fn paths_are_resolved_from_the_files_folder() {
        assert_eq!(resolve("docs/model.md", "fmu.md"), "docs/fmu.md");
        assert_eq!(resolve("docs/model.md", "./fmu.md"), "docs/fmu.md");
        assert_eq!(
            resolve("docs/model.md", "../xtask/src/docs/model.png"),
            "xtask/src/docs/model.png"
        );
    }
}
