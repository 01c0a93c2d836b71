//! `pumpgrind report`: the design report. Everything is computed from the core, laid out in
//! the paper's order as [`doc::Block`]s, and written into a temporary folder that replaces the
//! output folder only when the whole report exists.

mod common;
mod contact;
mod doc;
mod physical;
mod sections;
mod sizing;

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};

use anyhow::Context as _;

use super::cli::ReportArgs;
use super::output::{self, TempPath};
use super::plot::{Figure, Format, render};
use super::{InputError, WriteError, render, units, variant};
use doc::Block;

/// The marker file that identifies a folder as a pumpgrind report.
const MARKER: &str = ".pumpgrind-report";

/// What the sections produce.
#[derive(Default)]
pub(super) struct Report {
    pub blocks: Vec<Block>,
    pub figures: Vec<(String, Figure)>,
    /// The tables written as CSV: file name, header, rows.
    pub data: Vec<(String, Vec<String>, Vec<Vec<String>>)>,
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
    pub fn data(&mut self, name: &str, header: &[&str], rows: &[Vec<String>]) {
        let header = header.iter().map(|s| s.to_string()).collect();
        self.data.push((name.into(), header, rows.to_vec()));
    }
}

pub fn run(a: &ReportArgs) -> anyhow::Result<String> {
    let target = units::duration("--target-settle", &a.target_settle).map_err(InputError)?;
    // The folder is checked, and its working folder created, before any work.
    let out = OutFolder::check(&a.out, a.force)?;
    let (set, params) = super::load_params(a.params.as_deref(), &a.model.valve)?;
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
    // One simulation in flight: a full-length trajectory is tens of MB while it lives (the
    // report keeps only its plotted points), so the peak must not grow with the cores.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .context("cannot start the report's worker threads")?;
    let op = super::operating(&a.model.operating)?;
    let k = super::contact(a.model.contact);
    let report = pool.install(|| sections::build(&set, &params, (v, k), op, target, &tick))?;

    let title = format!(
        "pumpgrind design report: constant-force pneumatic grinding end-effector (variant {})",
        v.name()
    );
    let names = write_files(&out, &report, &title, &tick)?;
    let n_figures = report.figures.len();
    out.commit()?;
    tick();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if a.json {
        #[derive(serde::Serialize)]
        struct Written {
            out: String,
            files: Vec<String>,
        }
        return render::json(&Written {
            out: a.out.display().to_string(),
            files: names,
        });
    }
    Ok(format!(
        "report written to {}/ ({} files: report.md, report.html, {} figures as PNG and SVG, {} tables and {} figures' data as CSV, and the marker {MARKER})\n",
        a.out.display(),
        names.len(),
        n_figures,
        report.data.len(),
        n_figures
    ))
}

/// Write every file of `report` into the working folder of `out`, each as soon as it exists
/// (so only the plotted points and the PNGs the HTML embeds stay in memory); their names.
fn write_files(
    out: &OutFolder,
    report: &Report,
    title: &str,
    tick: &dyn Fn(),
) -> anyhow::Result<Vec<String>> {
    let mut files = Files::new(out);
    files.put("report.md", doc::markdown(title, &report.blocks).as_bytes())?;
    let mut pngs: Vec<(String, Vec<u8>)> = Vec::new();
    for (stem, fig) in &report.figures {
        let png = render(fig, Format::Png)?;
        files.put(&format!("figures/{stem}.png"), &png)?;
        files.put(&format!("figures/{stem}.svg"), &render(fig, Format::Svg)?)?;
        // The data behind every figure, as plotted: one row per point.
        files.put(&format!("data/{stem}.csv"), figure_csv(fig)?.as_bytes())?;
        pngs.push((stem.clone(), png));
    }
    tick();
    let png_of = |stem: &str| pngs.iter().find(|(s, _)| s == stem).map(|(_, p)| p.clone());
    files.put(
        "report.html",
        doc::html(title, &report.blocks, &png_of).as_bytes(),
    )?;
    drop(pngs);
    for (name, header, rows) in &report.data {
        let csv = render::csv(header, rows)?;
        files.put(&format!("data/{name}"), csv.as_bytes())?;
    }
    files.put(
        MARKER,
        b"pumpgrind report folder: replaced whole by `pumpgrind report`\n",
    )?;
    Ok(files.names)
}

/// The report's files, written into the working folder one by one; a path given twice is an
/// internal error, so no file is ever written over another.
struct Files {
    dir: PathBuf,
    user: PathBuf,
    names: Vec<String>,
}

impl Files {
    fn new(out: &OutFolder) -> Self {
        Files {
            dir: out.tmp.path().to_path_buf(),
            user: out.user.clone(),
            names: Vec::new(),
        }
    }

    fn put(&mut self, rel: &str, bytes: &[u8]) -> anyhow::Result<()> {
        if self.names.iter().any(|r| r == rel) {
            anyhow::bail!("internal error: the report names {rel} twice");
        }
        // The folder was accepted before the work: a failure now is a failed write.
        let say = |what: String| WriteError(format!("--out {}: {what}", self.user.display()));
        let p = self.dir.join(rel);
        // Under the lock: the signal handler removes the folder only between two files.
        let _lock = output::critical();
        if let Some(dir) = p.parent() {
            std::fs::create_dir_all(dir).map_err(|e| say(format!("cannot create {rel}: {e}")))?;
        }
        std::fs::write(&p, bytes).map_err(|e| say(format!("cannot write {rel}: {e}")))?;
        self.names.push(rel.to_string());
        Ok(())
    }
}

/// The output folder, checked up front, with its working folder beside it.
struct OutFolder {
    /// As the user gave it (for messages).
    user: PathBuf,
    /// With every symlink resolved: the folder that is replaced.
    real: PathBuf,
    /// `<parent>/.<name>.tmp-<pid>`, created by [`OutFolder::check`], removed on any exit.
    tmp: TempPath,
}

/// `<parent>/.<name>.<what>-<pid>`: a working name beside the output folder.
fn sibling(real: &Path, what: &str, pid: u32) -> PathBuf {
    let name = real
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "report".into());
    output::parent_of(real).join(format!(".{name}.{what}-{pid}"))
}

impl OutFolder {
    /// Refuse an output that cannot be written, the current folder or one of its ancestors,
    /// or an existing folder that is not a report; remove what a crashed run left; create the
    /// working folder (which proves the parent writable).
    fn check(out: &Path, force: bool) -> Result<Self, InputError> {
        let say = |what: String| InputError(format!("--out {}: {what}", out.display()));
        if out.as_os_str().is_empty() {
            return Err(InputError("--out: the path is empty; give a folder".into()));
        }
        if out.as_os_str() == "-" {
            return Err(InputError(
                "--out -: a report is a folder of files, it cannot go to stdout; give a folder, e.g. --out report"
                    .into(),
            ));
        }
        let real = match std::fs::metadata(out) {
            Ok(m) if m.is_dir() => std::fs::canonicalize(out)
                .map_err(|e| say(format!("cannot resolve the path: {e}")))?,
            Ok(_) => return Err(say("exists and is not a folder".into())),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let parent = output::parent_of(out);
                if !parent.is_dir() {
                    return Err(say(format!(
                        "the folder {} does not exist",
                        parent.display()
                    )));
                }
                let Some(name) = out.file_name() else {
                    return Err(say("give a folder name".into()));
                };
                std::fs::canonicalize(&parent)
                    .map_err(|e| say(format!("cannot resolve the path: {e}")))?
                    .join(name)
            }
            Err(e) => return Err(say(format!("cannot examine the path: {e}"))),
        };
        // Replacing the folder we are in (or any ancestor, or /) would move it away.
        if real.parent().is_none() {
            return Err(say(
                "is the root folder; give a new folder, e.g. --out report".into(),
            ));
        }
        if let Ok(cwd) = std::env::current_dir().and_then(std::fs::canonicalize)
            && cwd.starts_with(&real)
        {
            return Err(say(
                "is the current folder or one of its parents; give a new folder, e.g. --out report"
                    .into(),
            ));
        }
        if real.is_dir() {
            let empty = std::fs::read_dir(&real)
                .map(|mut d| d.next().is_none())
                .unwrap_or(false);
            if !force && !empty && !real.join(MARKER).exists() {
                return Err(say(
                    "the folder exists and is not a previous pumpgrind report; use --force to replace it"
                        .into(),
                ));
            }
        }
        clean_stale(&real);
        // A parent that keeps what is created in it (append-only) would keep the working
        // folder too: the move into place fails only after the work.
        output::probe_dir(&output::parent_of(&real)).map_err(say)?;
        let tmp = TempPath::new(sibling(&real, "tmp", std::process::id()));
        {
            let _lock = output::critical();
            std::fs::create_dir(tmp.path()).map_err(|e| {
                say(format!(
                    "cannot create the report beside it, in {}: {e}",
                    output::parent_of(&real).display()
                ))
            })?;
        }
        Ok(OutFolder {
            user: out.to_path_buf(),
            real,
            tmp,
        })
    }

    /// Move the complete working folder into place, replacing a previous report only now.
    fn commit(self) -> anyhow::Result<()> {
        let _lock = output::critical();
        replace_dir(self.tmp.path(), &self.real)
            .map_err(|e| WriteError(format!("--out {}: {e}", self.user.display())))?;
        Ok(())
    }
}

/// Remove the working folders a crashed run left beside `real` (their process is gone); when
/// the crash came between moving the previous report aside and moving the new one in, put
/// the previous one back first.
fn clean_stale(real: &Path) {
    let Some(name) = real.file_name().map(|n| n.to_string_lossy().to_string()) else {
        return;
    };
    let Ok(entries) = std::fs::read_dir(output::parent_of(real)) else {
        return;
    };
    let mut stale: Vec<(PathBuf, bool)> = Vec::new();
    for e in entries.flatten() {
        let n = e.file_name().to_string_lossy().to_string();
        for (what, old) in [("tmp", false), ("old", true)] {
            if let Some(pid) = n.strip_prefix(&format!(".{name}.{what}-"))
                && let Ok(pid) = pid.parse::<u32>()
                && pid != std::process::id()
                && !output::pid_alive(pid)
            {
                stale.push((e.path(), old));
            }
        }
    }
    for (p, old) in stale {
        if old && !real.exists() && p.join(MARKER).exists() {
            let _ = std::fs::rename(&p, real);
        } else {
            let _ = std::fs::remove_dir_all(&p);
        }
    }
}

/// Move `tmp` into place as `out`, replacing a previous folder only now that the new one is
/// complete.
fn replace_dir(tmp: &Path, out: &Path) -> Result<(), String> {
    if out.exists() {
        let old = sibling(out, "old", std::process::id());
        let _ = std::fs::remove_dir_all(&old);
        std::fs::rename(out, &old)
            .map_err(|e| format!("cannot move the previous report aside: {e}"))?;
        if let Err(e) = std::fs::rename(tmp, out) {
            // Put the previous report back: never leave no report behind.
            let _ = std::fs::rename(&old, out);
            return Err(format!("cannot move the report into place: {e}"));
        }
        let _ = std::fs::remove_dir_all(&old);
    } else {
        std::fs::rename(tmp, out).map_err(|e| format!("cannot move the report into place: {e}"))?;
    }
    Ok(())
}

/// A figure's plotted points: panel, series, x, y (7 significant digits: the points as drawn;
/// the exact metrics are in the tables), the names quoted.
fn figure_csv(fig: &Figure) -> anyhow::Result<String> {
    let mut out = render::Csv::new(["panel", "series", "x", "y"])?;
    for p in &fig.panels {
        for s in &p.series {
            out.key([p.title.as_str(), s.label.as_str()])?;
            for (x, y) in s.x.iter().zip(&s.y) {
                out.numbers(&[*x, *y], Some(6))?;
            }
        }
    }
    out.finish()
}
