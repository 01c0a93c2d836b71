//! `pumpgrind report`: the design report. Everything is computed from the core, laid out in
//! the paper's order as [`doc::Block`]s, and written into a temporary folder that replaces the
//! output folder only when the whole report exists.

mod common;
mod doc;
mod sections;

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use rayon::prelude::*;
use serde_json::json;

use super::cli::ReportArgs;
use super::plot::{Figure, Format, render};
use super::{InputError, json, params_file, units, variant};
use doc::Block;

/// The marker file that identifies a folder as a pumpgrind report.
const MARKER: &str = ".pumpgrind-report";

/// What the sections produce.
#[derive(Default)]
pub(super) struct Report {
    pub blocks: Vec<Block>,
    pub figures: Vec<(String, Figure)>,
    pub data: Vec<(String, String)>,
}

impl Report {
    pub fn h(&mut self, level: u8, text: impl Into<String>) {
        self.blocks.push(Block::Heading(level, text.into()));
    }
    pub fn p(&mut self, text: impl Into<String>) {
        self.blocks.push(Block::Para(text.into()));
    }
    pub fn list(&mut self, items: Vec<String>) {
        self.blocks.push(Block::List(items));
    }
    pub fn table(&mut self, header: &[&str], rows: Vec<Vec<String>>) {
        self.blocks.push(Block::Table(
            header.iter().map(|s| s.to_string()).collect(),
            rows,
        ));
    }
    pub fn figure(&mut self, stem: &str, caption: impl Into<String>, fig: Figure) {
        self.blocks.push(Block::Figure(stem.into(), caption.into()));
        self.figures.push((stem.into(), fig));
    }
    pub fn data(&mut self, name: &str, content: String) {
        self.data.push((name.into(), content));
    }
}

pub fn run(a: &ReportArgs) -> anyhow::Result<String> {
    let target = units::duration("--target-settle", &a.target_settle).map_err(InputError)?;
    check_out(&a.out, a.force)?;
    let (set, params) = params_file::load(a.params.as_deref())?;
    let v = variant(a.model.variant);
    let bar = (std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::with_draw_target(
            Some(sections::STEPS + 2),
            indicatif::ProgressDrawTarget::stderr(),
        );
        b.set_message("report");
        b
    });
    let tick = || {
        if let Some(b) = &bar {
            b.inc(1);
        }
    };
    let report = sections::build(&set, &params, v, target, &tick)?;

    // Render every figure (in parallel), then write the folder.
    let rendered: Vec<(String, Vec<u8>, Vec<u8>)> = report
        .figures
        .par_iter()
        .map(|(stem, fig)| -> anyhow::Result<_> {
            Ok((
                stem.clone(),
                render(fig, Format::Png)?,
                render(fig, Format::Svg)?,
            ))
        })
        .collect::<anyhow::Result<_>>()?;
    tick();
    let title = format!(
        "pumpgrind design report: constant-force pneumatic grinding end-effector (variant {})",
        v.name()
    );
    let md = doc::markdown(&title, &report.blocks);
    let png_of = |stem: &str| {
        rendered
            .iter()
            .find(|(s, _, _)| s == stem)
            .map(|(_, p, _)| p.clone())
    };
    let html = doc::html(&title, &report.blocks, &png_of);

    let tmp = sibling(&a.out, "tmp");
    let _ = std::fs::remove_dir_all(&tmp);
    let written = (|| -> anyhow::Result<Vec<String>> {
        std::fs::create_dir_all(tmp.join("figures"))
            .with_context(|| format!("cannot create {}", tmp.display()))?;
        std::fs::create_dir_all(tmp.join("data"))?;
        let mut files = Vec::new();
        let mut put = |rel: String, bytes: &[u8]| -> anyhow::Result<()> {
            std::fs::write(tmp.join(&rel), bytes).with_context(|| format!("cannot write {rel}"))?;
            files.push(rel);
            Ok(())
        };
        put("report.md".into(), md.as_bytes())?;
        put("report.html".into(), html.as_bytes())?;
        for (stem, png, svg) in &rendered {
            put(format!("figures/{stem}.png"), png)?;
            put(format!("figures/{stem}.svg"), svg)?;
        }
        for (name, content) in &report.data {
            put(format!("data/{name}"), content.as_bytes())?;
        }
        // The data behind every figure, as plotted: one row per point.
        for (stem, fig) in &report.figures {
            put(format!("data/{stem}.csv"), figure_csv(fig).as_bytes())?;
        }
        put(
            MARKER.into(),
            b"pumpgrind report folder: replaced whole by `pumpgrind report`\n",
        )?;
        Ok(files)
    })();
    let files = match written {
        Ok(f) => f,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e);
        }
    };
    replace_dir(&tmp, &a.out)?;
    tick();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if a.json {
        return json::to_string(&json!({
            "out": a.out.display().to_string(),
            "files": files,
        }));
    }
    Ok(format!(
        "report written to {}/ ({} files: report.md, report.html, {} figures as PNG and SVG, {} tables and {} figures' data as CSV)\n",
        a.out.display(),
        files.len(),
        rendered.len(),
        report.data.len(),
        rendered.len()
    ))
}

/// `<parent>/.<name>.<what>-<pid>`: a working name beside the output folder.
fn sibling(out: &Path, what: &str) -> PathBuf {
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "report".into());
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    parent.join(format!(".{name}.{what}-{}", std::process::id()))
}

/// Refuse an output that cannot be written, or an existing folder that is not a report.
fn check_out(out: &Path, force: bool) -> Result<(), InputError> {
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !parent.is_dir() {
        return Err(InputError(format!(
            "--out {}: the directory {} does not exist",
            out.display(),
            parent.display()
        )));
    }
    if out.exists() {
        if !out.is_dir() {
            return Err(InputError(format!(
                "--out {}: exists and is not a folder",
                out.display()
            )));
        }
        let empty = std::fs::read_dir(out)
            .map(|mut d| d.next().is_none())
            .unwrap_or(false);
        if !force && !empty && !out.join(MARKER).exists() {
            return Err(InputError(format!(
                "--out {}: the folder exists and is not a previous pumpgrind report; use --force to replace it",
                out.display()
            )));
        }
    }
    Ok(())
}

/// Move `tmp` into place as `out`, replacing a previous folder only now that the new one is
/// complete.
fn replace_dir(tmp: &Path, out: &Path) -> anyhow::Result<()> {
    if out.exists() {
        let old = sibling(out, "old");
        let _ = std::fs::remove_dir_all(&old);
        std::fs::rename(out, &old)
            .with_context(|| format!("cannot move the previous {} aside", out.display()))?;
        if let Err(e) = std::fs::rename(tmp, out) {
            // Put the previous report back: never leave no report behind.
            let _ = std::fs::rename(&old, out);
            let _ = std::fs::remove_dir_all(tmp);
            return Err(e)
                .with_context(|| format!("cannot move the report into {}", out.display()));
        }
        let _ = std::fs::remove_dir_all(&old);
    } else {
        std::fs::rename(tmp, out)
            .with_context(|| format!("cannot move the report into {}", out.display()))?;
    }
    Ok(())
}

/// A figure's plotted points: panel, series, x, y (7 significant digits: the points as drawn;
/// the exact metrics are in the tables).
fn figure_csv(fig: &Figure) -> String {
    let quote = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
    let mut o = String::from("panel,series,x,y\n");
    for p in &fig.panels {
        for s in &p.series {
            for (x, y) in s.x.iter().zip(&s.y) {
                o.push_str(&format!(
                    "{},{},{x:.6e},{y:.6e}\n",
                    quote(&p.title),
                    quote(&s.label)
                ));
            }
        }
    }
    o
}
