//! `REPORT.html`: the reproduce report as one self-contained page. Each study is its text and
//! tables (its part of REPORT.md) beside the SVG figures it drew, inlined, so the page needs no
//! network and no other file.

use pulldown_cmark::{html, Options, Parser};

/// The page's style: tables and text on the left, figures on the right, one column on a
/// narrow screen.
const STYLE: &str = "body{font-family:sans-serif;margin:2em auto;max-width:110em;padding:0 1em;\
line-height:1.4;color:#222}section{display:grid;grid-template-columns:minmax(0,1fr) \
minmax(0,1fr);gap:2em;border-top:1px solid #ccc;padding-top:1em}@media(max-width:70em)\
{section{grid-template-columns:1fr}}table{border-collapse:collapse;font-size:0.85em;margin:\
0.5em 0}td,th{border:1px solid #bbb;padding:0.2em 0.5em;text-align:right}th{background:#eee}\
td:first-child,th:first-child{text-align:left}figure{margin:0 0 1.5em 0}figure svg{width:100%;\
height:auto}figcaption{font-size:0.85em;color:#555}code{font-size:0.9em}";

/// Markdown to HTML (tables on).
fn markdown_to_html(text: &str) -> String {
    let mut out = String::new();
    html::push_html(&mut out, Parser::new_ext(text, Options::ENABLE_TABLES));
    out
}

/// One study of the report: its markdown and the SVG figures it drew (file name, text).
pub struct Chunk {
    /// The study's part of REPORT.md.
    pub markdown: String,
    /// (file name, SVG text) of each figure, in the order drawn.
    pub figures: Vec<(String, String)>,
}

/// An SVG document as an inline element: without its XML declaration.
fn inline_svg(svg: &str) -> &str {
    match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    }
}

/// The page of the report's studies: each a section with its text and tables on the left and
/// its figures on the right.
pub fn render(title: &str, chunks: &[Chunk]) -> String {
    let mut body = String::new();
    for chunk in chunks.iter().filter(|c| !c.markdown.trim().is_empty()) {
        let figures: String = chunk
            .figures
            .iter()
            .map(|(name, svg)| {
                format!(
                    "<figure>{}<figcaption>{}</figcaption></figure>\n",
                    inline_svg(svg),
                    html_escape(name)
                )
            })
            .collect();
        body.push_str(&format!(
            "<section><div>\n{}</div><div>\n{figures}</div></section>\n",
            markdown_to_html(&chunk.markdown)
        ));
    }
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\
         <style>{STYLE}</style></head><body>\n{body}</body></html>\n",
        html_escape(title)
    )
}

fn html_escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    const SVG: &str = "<?xml version=\"1.0\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" \
                       width=\"10\" height=\"10\"><circle r=\"3\"/></svg>\n";

    fn svg(id: &str) -> (String, String) {
        (
            format!("{id}.svg"),
            SVG.replace("r=\"3\"", &format!("id=\"{id}\"")),
        )
    }

    #[test]
    fn studies_carry_their_own_figures_inline() {
        let chunks = [
            Chunk {
                markdown: "# Report\n\n## Table 2\n\n| mode | a |\n|---|---:|\n| 1 | 2.247 |\n"
                    .into(),
                figures: vec![],
            },
            Chunk {
                markdown: "## Fig. 4\n\ntext\n".into(),
                figures: vec![svg("fig4")],
            },
            Chunk {
                markdown: "\n".into(),
                figures: vec![svg("dropped")],
            },
            Chunk {
                markdown: "## Fig. 13\n\nroots\n".into(),
                figures: vec![svg("fig13_a"), svg("fig13_b")],
            },
        ];
        let page = render("t", &chunks);
        // Three studies with text (the empty one is left out with its figure), one table, each
        // figure once in its own study's section, without its XML declaration.
        assert_eq!(page.matches("<section>").count(), 3);
        assert_eq!(page.matches("<table>").count(), 1);
        assert!(page.contains(">2.247</td>"));
        assert_eq!(page.matches("<svg").count(), 3);
        assert!(!page.contains("<?xml") && !page.contains("dropped"));
        let at = |s: &str| page.find(s).unwrap();
        assert!(at("Table 2") < at("Fig. 4") && at("Fig. 4") < at("id=\"fig4\""));
        assert!(at("id=\"fig4\"") < at("Fig. 13") && at("Fig. 13") < at("id=\"fig13_a\""));
        assert!(at("id=\"fig13_a\"") < at("id=\"fig13_b\""));
        // Self-contained: no file or network reference.
        assert!(!page.contains("<img") && !page.contains("<link") && !page.contains("src="));
    }
}
