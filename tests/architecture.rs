//! The layer rules of docs/architecture.md, checked on the source: the control core knows no
//! pneumatic or paper word, nothing below the app does I/O, and no command imports another.
//! (The crate boundary itself is enforced by the compiler: ctrlkit does not depend on
//! pumpgrind.)

use std::fs;
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let p = entry.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "rs") {
                out.push(p);
            }
        }
    }
    out.sort();
    assert!(!out.is_empty(), "no Rust files under {}", dir.display());
    out
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Lines of `files` (comments included: a doc comment that speaks of cylinders is a domain
/// word too) that contain one of `words`, case-insensitively, as `path:line: text`.
fn hits(files: &[PathBuf], words: &[&str]) -> Vec<String> {
    let mut out = Vec::new();
    for f in files {
        let text = fs::read_to_string(f).unwrap();
        for (i, line) in text.lines().enumerate() {
            // SVG's `stroke=`/`stroke_width` and an in-memory `std::io::Cursor` are neither a
            // piston's stroke nor I/O.
            let l = line
                .to_lowercase()
                .replace("stroke=", "")
                .replace("stroke_", "")
                .replace("std::io::cursor", "");
            if words.iter().any(|w| contains_word(&l, w)) {
                out.push(format!("{}:{}: {}", f.display(), i + 1, line.trim()));
            }
        }
    }
    out
}

/// `w` occurs in `line` at the start of a word ("table " in "Table 3", not in "stable ").
fn contains_word(line: &str, w: &str) -> bool {
    line.match_indices(w).any(|(i, _)| {
        !line[..i]
            .chars()
            .next_back()
            .is_some_and(|c| c.is_alphanumeric())
    })
}

#[test]
fn the_control_core_knows_no_domain_word() {
    let mut core = rust_files(&root().join("crates/ctrlkit/src"));
    core.extend(rust_files(&root().join("crates/ctrlkit/tests")));
    let words = [
        "pneumatic",
        "cylinder",
        "valve",
        "piston",
        "chamber",
        "grind",
        "stroke",
        "pumpgrind",
        "paper",
        "sanville",
        "table ",
        "fig. ",
        "eq. ",
        "section ",
        "erratum",
        "errata",
    ];
    let found = hits(&core, &words);
    assert!(
        found.is_empty(),
        "domain words in the core:\n{}",
        found.join("\n")
    );
    // The check itself can fail: the domain library does contain these words.
    assert!(!hits(&rust_files(&root().join("src/pneumatic")), &words).is_empty());
}

#[test]
fn nothing_below_the_app_does_io() {
    let mut files = rust_files(&root().join("crates/ctrlkit/src"));
    files.extend(
        rust_files(&root().join("src"))
            .into_iter()
            .filter(|p| !p.starts_with(root().join("src/app")) && !p.ends_with("main.rs")),
    );
    let io = [
        "std::fs",
        "std::io",
        "std::env",
        "std::process",
        "println!",
        "eprintln!",
        "print!(",
        "eprint!(",
        "file::create",
        "file::open",
    ];
    let found = hits(&files, &io);
    assert!(found.is_empty(), "I/O below the app:\n{}", found.join("\n"));
    assert!(!hits(&rust_files(&root().join("src/app")), &io).is_empty());
}

#[test]
fn no_command_imports_another() {
    let app = rust_files(&root().join("src/app"));
    let commands: Vec<&PathBuf> = app
        .iter()
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("cmd_"))
        })
        .collect();
    assert!(commands.len() >= 9, "{commands:?}");
    let mut found = Vec::new();
    for p in &app {
        let text = fs::read_to_string(p).unwrap();
        for (i, line) in text.lines().enumerate() {
            // `mod.rs` dispatches to the commands; nothing else names one.
            if !p.ends_with("app/mod.rs") && line.contains("cmd_") && line.contains("::") {
                found.push(format!("{}:{}: {}", p.display(), i + 1, line.trim()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "a command used outside mod.rs:\n{}",
        found.join("\n")
    );
}
