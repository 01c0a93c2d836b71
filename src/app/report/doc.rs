//! The report as a list of blocks, rendered to Markdown and to self-contained HTML from the
//! same source, so the two never disagree.

use base64::Engine as _;

/// One block of the report.
#[derive(Debug, Clone)]
pub enum Block {
    /// A heading of the given level (1–3).
    Heading(u8, String),
    /// A paragraph (plain text; `code` spans in backticks are kept).
    Para(String),
    /// A bullet list.
    List(Vec<String>),
    /// A table: header cells and rows.
    Table(Vec<String>, Vec<Vec<String>>),
    /// A figure: its file stem (figures/STEM.png and .svg) and caption.
    Figure(String, String),
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Inline markup: `code` spans only.
fn inline_html(s: &str) -> String {
    let mut out = String::new();
    for (i, part) in escape(s).split('`').enumerate() {
        if i % 2 == 1 {
            out.push_str("<code>");
            out.push_str(part);
            out.push_str("</code>");
        } else {
            out.push_str(part);
        }
    }
    out
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// Markdown, with figures linked as figures/STEM.png.
pub fn markdown(title: &str, blocks: &[Block]) -> String {
    let mut o = format!("# {title}\n\n");
    for b in blocks {
        match b {
            Block::Heading(l, t) => {
                o.push_str(&format!("{} {t}\n\n", "#".repeat(*l as usize + 1)));
            }
            Block::Para(t) => o.push_str(&format!("{t}\n\n")),
            Block::List(items) => {
                for i in items {
                    o.push_str(&format!("- {i}\n"));
                }
                o.push('\n');
            }
            Block::Table(h, rows) => {
                o.push_str(&format!(
                    "| {} |\n",
                    h.iter().map(|c| md_cell(c)).collect::<Vec<_>>().join(" | ")
                ));
                o.push_str(&format!("|{}\n", "---|".repeat(h.len())));
                for r in rows {
                    o.push_str(&format!(
                        "| {} |\n",
                        r.iter().map(|c| md_cell(c)).collect::<Vec<_>>().join(" | ")
                    ));
                }
                o.push('\n');
            }
            Block::Figure(stem, caption) => {
                o.push_str(&format!(
                    "![{caption}](figures/{stem}.png)\n\n*{caption}* ([SVG](figures/{stem}.svg))\n\n"
                ));
            }
        }
    }
    o
}

/// Self-contained HTML: every figure embedded as a PNG data URI, no external resources.
pub fn html(title: &str, blocks: &[Block], png: &dyn Fn(&str) -> Option<Vec<u8>>) -> String {
    let mut o = String::new();
    o.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    o.push_str(&format!("<title>{}</title>\n", escape(title)));
    o.push_str(
        "<style>\nbody{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}\n\
         table{border-collapse:collapse;margin:1em 0;font-size:0.9em}\n\
         th,td{border:1px solid #bbb;padding:0.25em 0.6em;text-align:left}\n\
         th{background:#eee}td.n{text-align:right}\n\
         figure{margin:1.5em 0}figure img{max-width:100%;height:auto;border:1px solid #ddd}\n\
         figcaption{font-style:italic;margin-top:0.4em}code{background:#f3f3f3;padding:0 0.2em}\n</style>\n",
    );
    o.push_str("</head>\n<body>\n");
    o.push_str(&format!("<h1>{}</h1>\n", escape(title)));
    for b in blocks {
        match b {
            Block::Heading(l, t) => {
                let l = l + 1;
                o.push_str(&format!("<h{l}>{}</h{l}>\n", inline_html(t)));
            }
            Block::Para(t) => o.push_str(&format!("<p>{}</p>\n", inline_html(t))),
            Block::List(items) => {
                o.push_str("<ul>\n");
                for i in items {
                    o.push_str(&format!("<li>{}</li>\n", inline_html(i)));
                }
                o.push_str("</ul>\n");
            }
            Block::Table(h, rows) => {
                o.push_str("<table>\n<tr>");
                for c in h {
                    o.push_str(&format!("<th>{}</th>", inline_html(c)));
                }
                o.push_str("</tr>\n");
                for r in rows {
                    o.push_str("<tr>");
                    for c in r {
                        // Numbers right-aligned, text left-aligned.
                        let numeric = c.trim().parse::<f64>().is_ok() || c == "inf" || c == "—";
                        let class = if numeric { " class=\"n\"" } else { "" };
                        o.push_str(&format!("<td{class}>{}</td>", inline_html(c)));
                    }
                    o.push_str("</tr>\n");
                }
                o.push_str("</table>\n");
            }
            Block::Figure(stem, caption) => {
                let src = png(stem)
                    .map(|b| {
                        format!(
                            "data:image/png;base64,{}",
                            base64::engine::general_purpose::STANDARD.encode(b)
                        )
                    })
                    .unwrap_or_default();
                o.push_str(&format!(
                    "<figure id=\"{stem}\"><img src=\"{src}\" alt=\"{}\"><figcaption>{}</figcaption></figure>\n",
                    escape(caption),
                    inline_html(caption)
                ));
            }
        }
    }
    o.push_str("</body>\n</html>\n");
    o
}
