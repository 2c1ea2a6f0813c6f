//! The report as data: sections of paragraphs, tables and figures, rendered once to HTML and once
//! to Markdown (same content), with every table also written as CSV and as JSON rows.

use serde_json::{Map, Value};

/// How a number is printed (the JSON keeps the full value).
#[derive(Clone, Copy, Debug)]
pub enum Fmt {
    /// Fixed decimals.
    Fix(usize),
    /// Fixed decimals with a sign.
    Signed(usize),
    /// Scientific, given decimals.
    Sci(usize),
    /// Whole number.
    Int,
    /// Fixed decimals when that shows the value, else scientific (for differences).
    Auto(usize),
}

#[derive(Clone, Debug)]
pub enum Cell {
    Text(String),
    Num(f64, Fmt),
}

impl Cell {
    pub fn text(s: impl Into<String>) -> Cell {
        Cell::Text(s.into())
    }

    /// A number; a missing run gives NaN, printed as a dash and written as null.
    pub fn num(v: Option<f64>, f: Fmt) -> Cell {
        Cell::Num(v.unwrap_or(f64::NAN), f)
    }

    pub fn shown(&self) -> String {
        match self {
            Cell::Text(s) => s.clone(),
            Cell::Num(v, _) if !v.is_finite() => "—".into(),
            Cell::Num(v, f) => fmt_num(*v, *f),
        }
    }

    fn json(&self) -> Value {
        match self {
            Cell::Text(s) => Value::String(s.clone()),
            Cell::Num(v, _) => serde_json::Number::from_f64(*v).map(Value::Number).unwrap_or(Value::Null),
        }
    }

    fn numeric(&self) -> bool {
        matches!(self, Cell::Num(..))
    }
}

pub fn fmt_num(v: f64, f: Fmt) -> String {
    if !v.is_finite() {
        return "—".into();
    }
    match f {
        Fmt::Fix(d) => format!("{v:.d$}"),
        Fmt::Signed(d) => format!("{v:+.d$}"),
        Fmt::Sci(d) => format!("{v:.d$e}"),
        Fmt::Int => format!("{}", v.round() as i64),
        Fmt::Auto(d) if v == 0.0 || v.abs() >= 10f64.powi(-(d as i32)) => format!("{v:+.d$}"),
        Fmt::Auto(_) => format!("{v:+.1e}"),
    }
}

/// A column: `key` names it in JSON and CSV (with its unit), `label` heads it in the report.
#[derive(Clone, Debug)]
pub struct Column {
    pub key: String,
    pub label: String,
}

#[derive(Clone, Debug)]
pub struct Table {
    /// File-name-safe identifier (data/ID.csv, key in paper-tables.json).
    pub id: String,
    pub caption: String,
    pub columns: Vec<Column>,
    pub rows: Vec<Vec<Cell>>,
}

impl Table {
    /// `cols`: (key, label) pairs.
    pub fn new(id: &str, caption: impl Into<String>, cols: &[(&str, &str)]) -> Table {
        Table {
            id: id.to_string(),
            caption: caption.into(),
            columns: cols.iter().map(|(k, l)| Column { key: k.to_string(), label: l.to_string() }).collect(),
            rows: vec![],
        }
    }

    pub fn row(&mut self, cells: Vec<Cell>) {
        debug_assert_eq!(cells.len(), self.columns.len(), "table {}", self.id);
        self.rows.push(cells);
    }

    pub fn json(&self) -> Value {
        let rows: Vec<Value> = self
            .rows
            .iter()
            .map(|r| {
                let mut m = Map::new();
                for (c, cell) in self.columns.iter().zip(r) {
                    m.insert(c.key.clone(), cell.json());
                }
                Value::Object(m)
            })
            .collect();
        serde_json::json!({ "caption": self.caption, "columns": self.columns.iter().map(|c| c.key.clone()).collect::<Vec<_>>(), "rows": rows })
    }

    /// CSV with the keys as header and full-precision numbers.
    pub fn csv(&self) -> String {
        let esc = |s: &str| if s.contains([',', '"', '\n']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() };
        let mut out = self.columns.iter().map(|c| esc(&c.key)).collect::<Vec<_>>().join(",");
        out.push('\n');
        for r in &self.rows {
            let line: Vec<String> = r
                .iter()
                .map(|c| match c {
                    Cell::Text(s) => esc(s),
                    Cell::Num(v, _) if v.is_finite() => format!("{v}"),
                    Cell::Num(..) => String::new(),
                })
                .collect();
            out.push_str(&line.join(","));
            out.push('\n');
        }
        out
    }
}

#[derive(Clone, Debug)]
pub enum Block {
    /// A paragraph; text in `backticks` is code.
    Para(String),
    /// A sub-heading inside a section.
    Heading(String),
    List(Vec<String>),
    Table(Table),
    /// An image (PNG or GIF) under the output directory, with an optional vector version.
    Figure { src: String, svg: Option<String>, caption: String },
}

#[derive(Clone, Debug)]
pub struct Section {
    /// Anchor.
    pub id: String,
    pub title: String,
    pub blocks: Vec<Block>,
}

impl Section {
    pub fn new(id: &str, title: &str) -> Section {
        Section { id: id.into(), title: title.into(), blocks: vec![] }
    }
    pub fn para(&mut self, s: impl Into<String>) {
        self.blocks.push(Block::Para(s.into()));
    }
    pub fn heading(&mut self, s: impl Into<String>) {
        self.blocks.push(Block::Heading(s.into()));
    }
    pub fn list(&mut self, items: Vec<String>) {
        self.blocks.push(Block::List(items));
    }
    pub fn table(&mut self, t: Table) {
        self.blocks.push(Block::Table(t));
    }
    /// A figure `figures/STEM.png` with its SVG.
    pub fn figure(&mut self, stem: &str, caption: impl Into<String>) {
        self.blocks.push(Block::Figure { src: format!("figures/{stem}.png"), svg: Some(format!("figures/{stem}.svg")), caption: caption.into() });
    }
    pub fn image(&mut self, src: &str, caption: impl Into<String>) {
        self.blocks.push(Block::Figure { src: src.into(), svg: None, caption: caption.into() });
    }
    pub fn tables(&self) -> impl Iterator<Item = &Table> {
        self.blocks.iter().filter_map(|b| if let Block::Table(t) = b { Some(t) } else { None })
    }
}

/// The whole report.
pub struct Doc {
    pub title: String,
    pub intro: Vec<String>,
    pub sections: Vec<Section>,
}

impl Doc {
    pub fn tables(&self) -> impl Iterator<Item = &Table> {
        self.sections.iter().flat_map(|s| s.tables())
    }

    pub fn markdown(&self) -> String {
        let mut o = format!("# {}\n\n", self.title);
        for p in &self.intro {
            o.push_str(&md_inline(p));
            o.push_str("\n\n");
        }
        o.push_str("## Contents\n\n");
        for s in &self.sections {
            o.push_str(&format!("- [{}](#{})\n", s.title, s.id));
        }
        o.push('\n');
        for s in &self.sections {
            o.push_str(&format!("<a id=\"{}\"></a>\n\n## {}\n\n", s.id, s.title));
            for b in &s.blocks {
                match b {
                    Block::Para(p) => {
                        o.push_str(&md_inline(p));
                        o.push_str("\n\n");
                    }
                    Block::Heading(h) => o.push_str(&format!("### {h}\n\n")),
                    Block::List(items) => {
                        for i in items {
                            o.push_str(&format!("- {}\n", md_inline(i)));
                        }
                        o.push('\n');
                    }
                    Block::Table(t) => o.push_str(&md_table(t)),
                    Block::Figure { src, svg, caption } => {
                        o.push_str(&format!("![{}]({src})\n\n", md_alt(caption)));
                        match svg {
                            Some(v) => o.push_str(&format!("*{}* ([SVG]({v}))\n\n", md_inline(caption))),
                            None => o.push_str(&format!("*{}*\n\n", md_inline(caption))),
                        }
                    }
                }
            }
        }
        o
    }

    pub fn html(&self) -> String {
        let mut o = String::new();
        o.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
        o.push_str(&format!("<title>{}</title>\n", esc(&self.title)));
        o.push_str(
            "<style>\nbody{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;line-height:1.45;color:#222}\n\
             table{border-collapse:collapse;margin:0.5em 0 1.5em;font-size:0.88em}\n\
             th,td{border:1px solid #bbb;padding:3px 7px;vertical-align:top}\nth{background:#eee}\n\
             td.n{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}\n\
             caption{caption-side:top;text-align:left;font-weight:bold;padding:4px 0}\n\
             figure{margin:1em 0 2em}\nfigure img{max-width:100%;border:1px solid #ddd}\nfigcaption{font-size:0.9em;color:#444}\n\
             code{background:#f3f3f3;padding:0 3px}\n</style>\n</head>\n<body>\n",
        );
        o.push_str(&format!("<h1>{}</h1>\n", esc(&self.title)));
        for p in &self.intro {
            o.push_str(&format!("<p>{}</p>\n", html_inline(p)));
        }
        o.push_str("<h2>Contents</h2>\n<ul>\n");
        for s in &self.sections {
            o.push_str(&format!("<li><a href=\"#{}\">{}</a></li>\n", s.id, esc(&s.title)));
        }
        o.push_str("</ul>\n");
        for s in &self.sections {
            o.push_str(&format!("<h2 id=\"{}\">{}</h2>\n", s.id, esc(&s.title)));
            for b in &s.blocks {
                match b {
                    Block::Para(p) => o.push_str(&format!("<p>{}</p>\n", html_inline(p))),
                    Block::Heading(h) => o.push_str(&format!("<h3>{}</h3>\n", esc(h))),
                    Block::List(items) => {
                        o.push_str("<ul>\n");
                        for i in items {
                            o.push_str(&format!("<li>{}</li>\n", html_inline(i)));
                        }
                        o.push_str("</ul>\n");
                    }
                    Block::Table(t) => o.push_str(&html_table(t)),
                    Block::Figure { src, svg, caption } => {
                        o.push_str(&format!("<figure><img src=\"{src}\" alt=\"{}\">", esc(caption)));
                        let extra = svg.as_ref().map(|v| format!(" (<a href=\"{v}\">SVG</a>)")).unwrap_or_default();
                        o.push_str(&format!("<figcaption>{}{extra}</figcaption></figure>\n", html_inline(caption)));
                    }
                }
            }
        }
        o.push_str("</body>\n</html>\n");
        o
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// `code` spans to <code>, the rest escaped.
fn html_inline(s: &str) -> String {
    s.split('`').enumerate().map(|(i, part)| if i % 2 == 1 { format!("<code>{}</code>", esc(part)) } else { esc(part) }).collect()
}

fn md_inline(s: &str) -> String {
    // Markdown keeps backticks; escape what would start emphasis or HTML.
    s.split('`')
        .enumerate()
        .map(|(i, part)| if i % 2 == 1 { format!("`{part}`") } else { md_escape(part) })
        .collect()
}

/// Escape what Markdown would read as emphasis or an HTML tag.
fn md_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    let mut it = s.chars().peekable();
    while let Some(c) = it.next() {
        match c {
            '*' => o.push_str("\\*"),
            '<' if it.peek().is_some_and(|n| n.is_ascii_alphabetic() || *n == '/' || *n == '!') => o.push_str("&lt;"),
            _ => o.push(c),
        }
    }
    o
}

fn md_alt(s: &str) -> String {
    s.replace(['[', ']'], "").replace('`', "")
}

fn md_cell(s: &str) -> String {
    md_inline(s).replace('|', "\\|").replace('\n', " ")
}

fn md_table(t: &Table) -> String {
    let mut o = format!("**{}**\n\n", md_inline(&t.caption));
    o.push_str("| ");
    o.push_str(&t.columns.iter().map(|c| md_cell(&c.label)).collect::<Vec<_>>().join(" | "));
    o.push_str(" |\n|");
    for (k, _) in t.columns.iter().enumerate() {
        let numeric = !t.rows.is_empty() && t.rows.iter().all(|r| r[k].numeric());
        o.push_str(if numeric { " ---: |" } else { " --- |" });
    }
    o.push('\n');
    for r in &t.rows {
        o.push_str("| ");
        o.push_str(&r.iter().map(|c| md_cell(&c.shown())).collect::<Vec<_>>().join(" | "));
        o.push_str(" |\n");
    }
    o.push('\n');
    o
}

fn html_table(t: &Table) -> String {
    let mut o = format!("<table id=\"t-{}\">\n<caption>{}</caption>\n<tr>", t.id, html_inline(&t.caption));
    for c in &t.columns {
        o.push_str(&format!("<th>{}</th>", html_inline(&c.label)));
    }
    o.push_str("</tr>\n");
    for r in &t.rows {
        o.push_str("<tr>");
        for c in r {
            if c.numeric() {
                o.push_str(&format!("<td class=\"n\">{}</td>", esc(&c.shown())));
            } else {
                o.push_str(&format!("<td>{}</td>", html_inline(&c.shown())));
            }
        }
        o.push_str("</tr>\n");
    }
    o.push_str("</table>\n");
    o
}
