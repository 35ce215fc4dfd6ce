//! A self-contained HTML page: inline CSS, inline SVG figures, tables, no script and no
//! asset from anywhere else, readable without JavaScript (and printable).

use std::fmt::Write;

use crate::experiments::Figure;

/// A table of the page: a caption, a header row and rows of cells (plain text, escaped
/// when rendered).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    pub caption: String,
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

/// Everything a report page shows, in order: the title, a fact table (status, timings),
/// links to the machine-readable documents, the figures with their captions, the tables,
/// and the specification as JSON.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReportPage {
    pub title: String,
    /// One line under the title.
    pub subtitle: String,
    /// (name, value) rows: kind, status, timings, ...
    pub facts: Vec<(String, String)>,
    /// (label, href) of the JSON documents and figure files; relative or path-only hrefs.
    pub links: Vec<(String, String)>,
    pub figures: Vec<Figure>,
    pub tables: Vec<Table>,
    /// The specification or request, pretty-printed JSON.
    pub spec: Option<String>,
}

/// The page's Content-Security-Policy: nothing is loaded from anywhere, no script runs;
/// only the inline style and inline SVG render.
pub const REPORT_CSP: &str = "default-src 'none'; style-src 'unsafe-inline'; img-src data:; base-uri 'none'; form-action 'none'";

const STYLE: &str = "\
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;margin:0 auto;\
max-width:72rem;padding:1.5rem;color:#1b1b1b;line-height:1.45}\
h1{font-size:1.6rem;margin:0 0 .2rem}h2{font-size:1.2rem;margin:2rem 0 .6rem;\
border-bottom:1px solid #ddd;padding-bottom:.2rem}.subtitle{color:#555;margin:0 0 1rem}\
table{border-collapse:collapse;margin:.4rem 0 1.2rem;font-size:.88rem}\
caption{text-align:left;font-weight:600;padding:.3rem 0}\
th,td{border:1px solid #ccc;padding:.2rem .5rem;text-align:right;white-space:nowrap}\
th{background:#f2f2f2}td:first-child,th:first-child{text-align:left}\
.facts th{text-align:left}figure{margin:1rem 0 2rem}figure svg{max-width:100%;height:auto}\
figcaption{color:#333;font-size:.92rem;max-width:60rem}\
pre{background:#f7f7f7;border:1px solid #ddd;padding:.6rem;overflow:auto;font-size:.8rem;\
max-height:30rem}.scroll{overflow-x:auto}ul.links{padding-left:1.2rem}";

/// Escapes text for HTML content and attribute values.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

impl ReportPage {
    /// The page as one HTML document.
    pub fn render(&self) -> String {
        let mut html = String::new();
        let title = escape(&self.title);
        let _ = write!(
            html,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <meta http-equiv=\"Content-Security-Policy\" content=\"{csp}\">\n\
             <title>{title}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n\
             <h1>{title}</h1>\n<p class=\"subtitle\">{subtitle}</p>\n",
            csp = escape(REPORT_CSP),
            subtitle = escape(&self.subtitle),
        );
        if !self.facts.is_empty() {
            html.push_str("<table class=\"facts\">\n");
            for (name, value) in &self.facts {
                let _ = writeln!(
                    html,
                    "<tr><th scope=\"row\">{}</th><td>{}</td></tr>",
                    escape(name),
                    escape(value)
                );
            }
            html.push_str("</table>\n");
        }
        if !self.links.is_empty() {
            html.push_str("<ul class=\"links\">\n");
            for (label, href) in &self.links {
                let _ = writeln!(
                    html,
                    "<li><a href=\"{}\">{}</a></li>",
                    escape(href),
                    escape(label)
                );
            }
            html.push_str("</ul>\n");
        }
        if !self.figures.is_empty() {
            html.push_str("<h2>Figures</h2>\n");
            for figure in &self.figures {
                let _ = writeln!(
                    html,
                    "<figure id=\"figure-{id}\">\n{svg}\n<figcaption><strong>{id}</strong>{sep}{caption}</figcaption>\n</figure>",
                    id = escape(&figure.name),
                    svg = strip_xml_declaration(&figure.svg),
                    sep = if figure.caption.is_empty() { "" } else { ": " },
                    caption = escape(&figure.caption),
                );
            }
        }
        if !self.tables.is_empty() {
            html.push_str("<h2>Tables</h2>\n");
            for table in &self.tables {
                render_table(&mut html, table);
            }
        }
        if let Some(spec) = &self.spec {
            let _ = writeln!(html, "<h2>Specification</h2>\n<pre>{}</pre>", escape(spec));
        }
        html.push_str("</body>\n</html>\n");
        html
    }
}

fn render_table(html: &mut String, table: &Table) {
    let _ = write!(
        html,
        "<div class=\"scroll\"><table>\n<caption>{}</caption>\n<thead><tr>",
        escape(&table.caption)
    );
    for cell in &table.header {
        let _ = write!(html, "<th scope=\"col\">{}</th>", escape(cell));
    }
    html.push_str("</tr></thead>\n<tbody>\n");
    for row in &table.rows {
        html.push_str("<tr>");
        for cell in row {
            let _ = write!(html, "<td>{}</td>", escape(cell));
        }
        html.push_str("</tr>\n");
    }
    html.push_str("</tbody>\n</table></div>\n");
}

/// An SVG document inlined in HTML: without its `<?xml ...?>` declaration, which HTML
/// does not allow there.
fn strip_xml_declaration(svg: &str) -> &str {
    let trimmed = svg.trim_start();
    match trimmed.strip_prefix("<?xml") {
        Some(rest) => rest.find("?>").map_or(trimmed, |end| &rest[end + 2..]),
        None => trimmed,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_svg_is_inlined_without_its_declaration() {
        let page = ReportPage {
            title: "a <b> & \"c\"".to_owned(),
            figures: vec![Figure {
                name: "runs".to_owned(),
                svg: "<?xml version=\"1.0\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\"></svg>"
                    .to_owned(),
                caption: "x < y".to_owned(),
            }],
            tables: vec![Table {
                caption: "t".to_owned(),
                header: vec!["method".to_owned()],
                rows: vec![vec!["<script>".to_owned()]],
            }],
            ..ReportPage::default()
        };
        let html = page.render();
        assert!(html.contains("<title>a &lt;b&gt; &amp; &quot;c&quot;</title>"));
        assert!(!html.contains("<?xml"));
        assert!(html.contains("<svg xmlns=\"http://www.w3.org/2000/svg\"></svg>"));
        assert!(html.contains("x &lt; y"));
        assert!(html.contains("<td>&lt;script&gt;</td>"));
        assert!(!html.contains("<script"));
    }
}
