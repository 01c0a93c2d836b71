//! The JSON contract: docs/json.md against what each `--json` command prints.
//!
//! For every section of docs/json.md whose heading is a command with `--json`, the shape it
//! documents (the first code block or inline code span of the section that starts with `{`)
//! is parsed into a tree of keys, and the command is run once. Then
//!
//! - every key the command prints must be documented at the same place (path), and
//! - every documented key must be printed,
//!
//! so renaming, adding or dropping a key on either side fails here.
//!
//! How the documentation's notation is read:
//! - `{"a": …, "b"}`: object with keys `a` and `b` (a key without `:` is documented without a
//!   value shape); a bare word before `:` (`{key: {…}}`) is a map whose keys are data (the
//!   parameter names of `params --json`), checked only through their values.
//! - `[elem, …]`: an array; **arrays of objects** are checked element by element against the
//!   one documented element shape: a printed key must be documented for the element; a
//!   documented key must appear in at least one printed element (a key that only some elements
//!   carry, such as `derived_value`, passes when one element has it).
//! - `x | y`: alternatives; a key documented in only some alternatives is optional.
//! - `[, "k": …]` inside an object: an optional key (the command need not print it).
//! - `null | {…}`: the object's keys are required only where the command prints the object.
//! - An object or array left undescribed (`[…]`, `{…as in step…}`): `as in X` takes the shape of
//!   the key of the same name in section X; otherwise a printed key below it must be documented
//!   somewhere in the same section.
//!
//! Section-specific wiring, stated in the docs as prose and repeated here: `tf --all` is
//! `{"cylinders": [the tf object]}`, and the cylinder cases of `hurwitz` are wrapped as
//! `{"cylinders": [...]}` with the extra keys the section lists.

use std::collections::{BTreeMap, BTreeSet};

use assert_cmd::Command;
use serde_json::Value;

const DOC: &str = include_str!("../docs/json.md");

// ---------------------------------------------------------------------------------------------
// Reading docs/json.md

/// One documented shape.
#[derive(Debug, Clone, Default)]
struct Node {
    kind: Kind,
    /// Free text found inside the container (`…as in step…`).
    text: String,
}

#[derive(Debug, Clone, Default)]
enum Kind {
    /// A scalar, or a key documented without a value shape.
    #[default]
    Leaf,
    /// An object: key → (shape, optional).
    Object(BTreeMap<String, (Node, bool)>),
    /// An object whose keys are data; the shape of each value.
    Map(Box<Node>),
    /// An array; the shape of its elements (`None`: undescribed).
    Array(Option<Box<Node>>),
}

impl Node {
    fn leaf() -> Node {
        Node::default()
    }

    /// Two alternatives (`x | y`, or two elements of one array) as one shape.
    fn merge(self, other: Node) -> Node {
        let text = format!("{} {}", self.text, other.text).trim().to_string();
        let kind = match (self.kind, other.kind) {
            (Kind::Leaf, k) | (k, Kind::Leaf) => k,
            (Kind::Object(a), Kind::Object(b)) => {
                let mut out = BTreeMap::new();
                let keys: BTreeSet<String> = a.keys().chain(b.keys()).cloned().collect();
                for k in keys {
                    let merged = match (a.get(&k).cloned(), b.get(&k).cloned()) {
                        (Some((x, ox)), Some((y, oy))) => (x.merge(y), ox || oy),
                        // In only one alternative: optional.
                        (Some((x, _)), None) | (None, Some((x, _))) => (x, true),
                        (None, None) => unreachable!(),
                    };
                    out.insert(k, merged);
                }
                Kind::Object(out)
            }
            (Kind::Map(a), Kind::Map(b)) => Kind::Map(Box::new(a.merge(*b))),
            (Kind::Array(a), Kind::Array(b)) => Kind::Array(match (a, b) {
                (Some(x), Some(y)) => Some(Box::new(x.merge(*y))),
                (x, None) | (None, x) => x,
            }),
            (a, _) => a,
        };
        Node { kind, text }
    }

    /// The shape under `key`, searched depth first.
    fn find(&self, key: &str) -> Option<&Node> {
        match &self.kind {
            Kind::Object(m) => m
                .get(key)
                .map(|(n, _)| n)
                .or_else(|| m.values().find_map(|(n, _)| n.find(key))),
            Kind::Map(n) => n.find(key),
            Kind::Array(Some(n)) => n.find(key),
            _ => None,
        }
    }

    /// Every key anywhere in the shape.
    fn all_keys(&self, out: &mut BTreeSet<String>) {
        match &self.kind {
            Kind::Object(m) => {
                for (k, (n, _)) in m {
                    out.insert(k.clone());
                    n.all_keys(out);
                }
            }
            Kind::Map(n) => n.all_keys(out),
            Kind::Array(Some(n)) => n.all_keys(out),
            _ => {}
        }
    }

    fn undescribed(&self) -> bool {
        match &self.kind {
            Kind::Leaf | Kind::Array(None) => true,
            Kind::Object(m) => m.is_empty(),
            _ => false,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Str(String),
    Word(String),
    P(char),
}

fn tokens(s: &str) -> Vec<Tok> {
    let mut out = Vec::new();
    let mut it = s.chars().peekable();
    while let Some(c) = it.next() {
        match c {
            '"' => {
                let mut t = String::new();
                while let Some(c) = it.next() {
                    match c {
                        '\\' => t.extend(it.next()),
                        '"' => break,
                        c => t.push(c),
                    }
                }
                out.push(Tok::Str(t));
            }
            '{' | '}' | '[' | ']' | ':' | ',' | '|' => out.push(Tok::P(c)),
            c if c.is_whitespace() => {}
            c => {
                let mut w = String::from(c);
                while let Some(&n) = it.peek() {
                    if n.is_whitespace() || "{}[]:,|\"".contains(n) {
                        break;
                    }
                    w.push(n);
                    it.next();
                }
                out.push(Tok::Word(w));
            }
        }
    }
    out
}

struct Parser {
    toks: Vec<Tok>,
    i: usize,
}

impl Parser {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.i)
    }
    fn next(&mut self) -> Option<Tok> {
        let t = self.toks.get(self.i).cloned();
        self.i += 1;
        t
    }
    fn eat(&mut self, c: char) -> bool {
        if self.peek() == Some(&Tok::P(c)) {
            self.i += 1;
            true
        } else {
            false
        }
    }

    /// A value with its `|` alternatives.
    fn value(&mut self) -> Node {
        let mut n = self.one_value();
        while self.eat('|') {
            n = n.merge(self.one_value());
        }
        n
    }

    fn one_value(&mut self) -> Node {
        match self.next() {
            Some(Tok::P('{')) => self.object(),
            Some(Tok::P('[')) => self.array(),
            Some(Tok::Word(w)) => {
                // A value written as words ("b0·M", "…"), up to the next punctuation.
                let mut n = Node::leaf();
                n.text = w;
                while let Some(Tok::Word(w)) = self.peek().cloned() {
                    n.text.push(' ');
                    n.text.push_str(&w);
                    self.i += 1;
                }
                n
            }
            _ => Node::leaf(),
        }
    }

    /// After `{`: keys up to the matching `}`.
    fn object(&mut self) -> Node {
        let mut keys = BTreeMap::new();
        let mut map: Option<Node> = None;
        let mut text = String::new();
        self.members(&mut keys, &mut map, &mut text, '}', false);
        let kind = match map {
            Some(v) => Kind::Map(Box::new(v)),
            None => Kind::Object(keys),
        };
        Node { kind, text }
    }

    fn members(
        &mut self,
        keys: &mut BTreeMap<String, (Node, bool)>,
        map: &mut Option<Node>,
        text: &mut String,
        close: char,
        optional: bool,
    ) {
        while let Some(t) = self.next() {
            match t {
                Tok::P(c) if c == close => return,
                Tok::P(',') => {}
                Tok::Str(k) => {
                    let v = if self.eat(':') {
                        self.value()
                    } else {
                        Node::leaf()
                    };
                    keys.insert(k, (v, optional));
                }
                Tok::Word(w) if self.peek() == Some(&Tok::P(':')) => {
                    self.i += 1;
                    let _ = w;
                    *map = Some(self.value());
                }
                Tok::Word(w) => {
                    text.push_str(&w);
                    text.push(' ');
                }
                // `[, "k": …]` inside an object: optional keys.
                Tok::P('[') => self.members(keys, map, text, ']', true),
                Tok::P('{') => {
                    self.object();
                }
                _ => {}
            }
        }
    }

    /// After `[`: the elements up to the matching `]`, merged into one element shape.
    fn array(&mut self) -> Node {
        let mut elem: Option<Node> = None;
        let mut text = String::new();
        loop {
            match self.peek().cloned() {
                None => break,
                Some(Tok::P(']')) => {
                    self.i += 1;
                    break;
                }
                Some(Tok::P(',' | '|')) => self.i += 1,
                Some(Tok::Word(w)) => {
                    text.push_str(&w);
                    text.push(' ');
                    self.i += 1;
                }
                Some(_) => {
                    let v = self.value();
                    // Only containers describe the elements; scalars ("[b0]", "[1, …]") do not.
                    if !matches!(v.kind, Kind::Leaf) {
                        elem = Some(match elem {
                            Some(e) => e.merge(v),
                            None => v,
                        });
                    }
                }
            }
        }
        Node {
            kind: Kind::Array(elem.map(Box::new)),
            text,
        }
    }
}

fn parse(span: &str) -> Node {
    let mut p = Parser {
        toks: tokens(span),
        i: 0,
    };
    p.value()
}

/// The code of a Markdown text: fenced blocks and inline spans (which may cross lines).
fn code_spans(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find('`') {
        if rest[i..].starts_with("```") {
            let body = &rest[i + 3..];
            let body = &body[body.find('\n').map_or(0, |n| n + 1)..];
            let end = body.find("```").unwrap_or(body.len());
            out.push(body[..end].to_string());
            rest = &body[(end + 3).min(body.len())..];
        } else {
            let body = &rest[i + 1..];
            let end = body.find('`').unwrap_or(body.len());
            out.push(body[..end].to_string());
            rest = &body[(end + 1).min(body.len())..];
        }
    }
    out
}

/// One `## ` section of docs/json.md.
struct Section {
    heading: String,
    body: String,
}

fn sections() -> Vec<Section> {
    let mut out: Vec<Section> = Vec::new();
    for line in DOC.lines() {
        if let Some(h) = line.strip_prefix("## ") {
            out.push(Section {
                heading: h.to_string(),
                body: String::new(),
            });
        } else if let Some(s) = out.last_mut() {
            s.body.push_str(line);
            s.body.push('\n');
        }
    }
    out
}

/// The section whose heading is exactly `` `pumpgrind <cmd>` ``.
fn section(cmd: &str) -> Section {
    let want = format!("`pumpgrind {cmd}`");
    sections()
        .into_iter()
        .find(|s| s.heading == want)
        .unwrap_or_else(|| panic!("docs/json.md has no section {want}"))
}

/// The documented shape of a section: its first code that starts with `{`.
fn shape(s: &Section) -> Node {
    let span = code_spans(&s.body)
        .into_iter()
        .find(|c| c.trim_start().starts_with('{'))
        .unwrap_or_else(|| panic!("{}: no documented shape", s.heading));
    parse(&span)
}

/// The section's shape with its `as in X` references resolved.
fn documented(cmd: &str) -> (Node, BTreeSet<String>) {
    let s = section(cmd);
    let mut n = shape(&s);
    resolve(&mut n, None);
    let mut keys = BTreeSet::new();
    n.all_keys(&mut keys);
    (n, keys)
}

fn resolve(n: &mut Node, key: Option<&str>) {
    if let (Some(k), Some(i)) = (key, n.text.find("as in ")) {
        let other = n.text[i + 6..]
            .trim_matches(|c: char| !c.is_alphanumeric())
            .split(|c: char| !c.is_alphanumeric())
            .next()
            .unwrap_or("")
            .to_string();
        let heading = sections()
            .into_iter()
            .find(|s| s.heading.starts_with(&format!("`pumpgrind {other} ")))
            .unwrap_or_else(|| panic!("`as in {other}`: no such section"));
        let mut target = shape(&heading)
            .find(k)
            .unwrap_or_else(|| panic!("`as in {other}`: {other} documents no {k:?}"))
            .clone();
        resolve(&mut target, Some(k));
        *n = target;
        return;
    }
    match &mut n.kind {
        Kind::Object(m) => {
            for (k, (c, _)) in m.iter_mut() {
                resolve(c, Some(k));
            }
        }
        Kind::Map(c) => resolve(c, key),
        Kind::Array(Some(c)) => resolve(c, key),
        _ => {}
    }
}

fn object(keys: Vec<(&str, Node)>) -> Node {
    Node {
        kind: Kind::Object(
            keys.into_iter()
                .map(|(k, n)| (k.to_string(), (n, false)))
                .collect(),
        ),
        text: String::new(),
    }
}

fn array_of(n: Node) -> Node {
    Node {
        kind: Kind::Array(Some(Box::new(n))),
        text: String::new(),
    }
}

// ---------------------------------------------------------------------------------------------
// Checking an output against a shape

#[derive(Default)]
struct Report {
    /// Paths of printed keys that the documentation does not have.
    undocumented: BTreeSet<String>,
    /// Documented paths seen in the output.
    seen: BTreeSet<String>,
    /// Documented required paths (keys of objects the output printed as objects).
    required: BTreeSet<String>,
}

fn check(doc: &Node, out: &Value, path: &str, section_keys: &BTreeSet<String>, r: &mut Report) {
    match (&doc.kind, out) {
        (Kind::Object(keys), Value::Object(o)) if !keys.is_empty() => {
            for (k, (_, optional)) in keys {
                if !optional {
                    r.required.insert(format!("{path}.{k}"));
                }
            }
            for (k, v) in o {
                let p = format!("{path}.{k}");
                match keys.get(k) {
                    Some((child, _)) => {
                        r.seen.insert(p.clone());
                        check(child, v, &p, section_keys, r);
                    }
                    None => {
                        r.undocumented.insert(p);
                    }
                }
            }
        }
        (Kind::Map(child), Value::Object(o)) => {
            for v in o.values() {
                check(child, v, &format!("{path}.*"), section_keys, r);
            }
        }
        (Kind::Array(Some(child)), Value::Array(a)) => {
            for v in a {
                check(child, v, &format!("{path}[]"), section_keys, r);
            }
        }
        // Undescribed here: every key below must be documented somewhere in the section.
        _ if doc.undescribed() => loose(out, path, section_keys, r),
        // A documented container printed as a scalar (`null | {…}` printed as null): fine.
        (_, v) if !v.is_object() && !v.is_array() => {}
        (_, v) => {
            r.undocumented
                .insert(format!("{path} (printed {v}, documented {doc:?})"));
        }
    }
}

fn loose(out: &Value, path: &str, section_keys: &BTreeSet<String>, r: &mut Report) {
    match out {
        Value::Object(o) => {
            for (k, v) in o {
                let p = format!("{path}.{k}");
                if !section_keys.contains(k) {
                    r.undocumented.insert(p.clone());
                }
                loose(v, &p, section_keys, r);
            }
        }
        Value::Array(a) => {
            for v in a {
                loose(v, &format!("{path}[]"), section_keys, r);
            }
        }
        _ => {}
    }
}

/// The contract violations of `out` against `doc`, as readable lines (empty when it holds).
fn violations(doc: &Node, section_keys: &BTreeSet<String>, out: &Value) -> Vec<String> {
    let mut r = Report::default();
    check(doc, out, "", section_keys, &mut r);
    let mut v: Vec<String> = r
        .undocumented
        .iter()
        .map(|p| format!("printed but not documented: {p}"))
        .collect();
    v.extend(
        r.required
            .difference(&r.seen)
            .map(|p| format!("documented but not printed: {p}")),
    );
    v
}

fn run_json(args: &[&str]) -> Value {
    let out = Command::cargo_bin("pumpgrind")
        .expect("binary builds")
        .args(args)
        .arg("--json")
        .output()
        .expect("runs");
    assert!(
        out.status.code() == Some(0) || out.status.code() == Some(1),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

fn assert_contract(name: &str, doc: &Node, keys: &BTreeSet<String>, out: &Value) {
    let v = violations(doc, keys, out);
    assert!(
        v.is_empty(),
        "{name}: docs/json.md and the output differ:\n  {}",
        v.join("\n  ")
    );
}

fn contract(cmd: &str, args: &[&str]) {
    let (doc, keys) = documented(cmd);
    assert_contract(cmd, &doc, &keys, &run_json(args));
}

// ---------------------------------------------------------------------------------------------
// The commands

#[test]
fn every_json_section_is_checked() {
    // A section added to docs/json.md for a new command must get a test here.
    let checked = [
        "`pumpgrind tf --bore B --stroke L --json`",
        "`pumpgrind tf --all --json`",
        "`pumpgrind linearize --json`",
        "`pumpgrind valve --json`",
        "`pumpgrind force --json`",
        "`pumpgrind params --json`",
        "`pumpgrind hurwitz --json`",
        "`pumpgrind step --json`",
        "`pumpgrind bode --json`",
        "`pumpgrind tune --json`",
        "`pumpgrind disturb --json`",
        "`pumpgrind simulate --json`",
        "`pumpgrind size --json`",
        "`pumpgrind report --json`",
    ];
    for s in sections() {
        if s.heading.contains("--json") {
            assert!(
                checked.contains(&s.heading.as_str()),
                "unchecked section {}",
                s.heading
            );
        }
    }
}

#[test]
fn tf_one_cylinder() {
    contract(
        "tf --bore B --stroke L --json",
        &["tf", "--bore", "80", "--stroke", "100"],
    );
}

#[test]
fn tf_all() {
    let s = section("tf --all --json");
    let wrapper = shape(&s);
    let Kind::Object(m) = &wrapper.kind else {
        panic!("tf --all: not an object");
    };
    let (cyl, _) = &m["cylinders"];
    assert!(cyl.text.contains("as above"), "tf --all: {:?}", cyl.text);
    let (one, keys) = documented("tf --bore B --stroke L --json");
    let doc = object(vec![("cylinders", array_of(one))]);
    assert_contract("tf --all", &doc, &keys, &run_json(&["tf", "--all"]));
}

#[test]
fn linearize() {
    contract(
        "linearize --json",
        &["linearize", "--bore", "80", "--stroke", "100"],
    );
}

#[test]
fn valve() {
    contract("valve --json", &["valve", "--points", "11"]);
}

#[test]
fn force() {
    contract(
        "force --json",
        &[
            "force",
            "--depth-mm",
            "0.03",
            "--feed-m-min",
            "1.5",
            "--speed-m-min",
            "15",
        ],
    );
}

#[test]
fn params() {
    contract("params --json", &["params"]);
}

/// The extra keys of a hurwitz cylinder case: the section's code span that is only a list
/// of quoted keys.
fn hurwitz_cylinder_keys(s: &Section) -> Vec<String> {
    let list = code_spans(&s.body)
        .into_iter()
        .find(|c| {
            let t = tokens(c);
            t.len() >= 3
                && t.iter()
                    .all(|t| matches!(t, Tok::Str(_)) || *t == Tok::P(','))
        })
        .expect("hurwitz: the list of the cylinder keys");
    tokens(&list)
        .into_iter()
        .filter_map(|t| match t {
            Tok::Str(s) => Some(s),
            _ => None,
        })
        .collect()
}

#[test]
fn hurwitz_cylinders() {
    let s = section("hurwitz --json");
    assert!(s.body.contains("`{\"cylinders\": [...]}`"));
    let (mut case, mut keys) = documented("hurwitz --json");
    let Kind::Object(m) = &mut case.kind else {
        panic!("hurwitz: not an object");
    };
    for k in hurwitz_cylinder_keys(&s) {
        keys.insert(k.clone());
        m.insert(k, (Node::leaf(), false));
    }
    let doc = object(vec![("cylinders", array_of(case))]);
    assert_contract(
        "hurwitz (cylinders)",
        &doc,
        &keys,
        &run_json(&["hurwitz", "--bore", "80", "--stroke", "100"]),
    );
}

#[test]
fn hurwitz_polynomial() {
    // A zero row (roots ±j√2, ±j): the special-case entries are printed.
    contract("hurwitz --json", &["hurwitz", "--poly", "1 0 3 0 2"]);
}

#[test]
fn step() {
    contract("step --json", &["step", "--bore", "32", "--stroke", "100"]);
}

#[test]
fn bode() {
    contract("bode --json", &["bode", "--bore", "32", "--stroke", "100"]);
}

#[test]
fn tune() {
    contract("tune --json", &["tune", "--bore", "32", "--stroke", "100"]);
}

#[test]
fn disturb() {
    contract("disturb --json", &["disturb"]);
}

/// Both models and the sweep, on a short horizon (the test profile is slow on the nonlinear
/// plant).
#[test]
fn simulate() {
    contract(
        "simulate --json",
        &[
            "simulate",
            "--pid",
            "2.35687,0.0942748,0",
            "--t-final",
            "0.5s",
        ],
    );
}

/// The Eq. 1 example over the 16 cylinders: failing rows with null figures, passing rows,
/// and a recommendation.
#[test]
fn size() {
    contract("size --json", &["size", "--force", "373N"]);
}

/// The report's summary (its files are checked against the folder in tests/report.rs).
#[test]
fn report() {
    let dir = std::env::temp_dir().join(format!("pumpgrind-json-report-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("report");
    let out = out.to_str().unwrap();
    let v = run_json(&["report", "--out", out]);
    let (doc, keys) = documented("report --json");
    assert_contract("report --json", &doc, &keys, &v);
    assert_eq!(v["out"], out);
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// The checker itself

/// A renamed, a dropped and an added key are each caught, at any depth and inside arrays.
#[test]
fn the_check_catches_renamed_dropped_and_added_keys() {
    let (doc, keys) = documented("tf --bore B --stroke L --json");
    let good = serde_json::json!({
        "variant": "paper", "deviations": ["x"],
        "cylinder": {"bore_mm": 1, "rod_mm": 1, "stroke_mm": 1, "a1_m2": 1, "a2_m2": 1,
                     "v1_m3": 1, "v2_m3": 1},
        "valve": {"k1": 1, "k2": 0, "k3": 1, "k4": 0, "phi_supply": 1, "phi_exhaust": 1,
                  "regime_supply": "s", "regime_exhaust": "s", "critical_ratio": 0.5},
        "operating_point": {"held_force_n": 1, "p10_mpa": 1, "p20_mpa": 1, "dp_mpa": 1,
                            "load_n": null},
        "coefficients": {"b0": 1, "a3": 1, "a2": 1, "a1": 1, "air_spring_n_per_m": 1},
        "position": {"num": [1], "den": [1, 0], "poles": [{"re": 0, "im": 0}],
                     "cancelled": [], "dc_gain": {"kind": "integrating", "order": 1, "gain": 1}},
        "load": {"num": [1], "den": [1], "poles": [], "dc_gain": {"kind": "finite", "value": 1}},
        "force": {"num": [1], "den": [1, 0], "poles": [], "cancelled": [],
                  "dc_gain": {"kind": "integrating", "order": 1, "gain": 1}}
    });
    assert_eq!(violations(&doc, &keys, &good), Vec::<String>::new());

    let mut renamed = good.clone();
    let c = renamed["valve"].as_object_mut().unwrap();
    let v = c.remove("phi_supply").unwrap();
    c.insert("phi_sup".into(), v);
    let v = violations(&doc, &keys, &renamed);
    assert!(
        v.iter()
            .any(|l| l.contains("not documented: .valve.phi_sup")),
        "{v:?}"
    );
    assert!(
        v.iter()
            .any(|l| l.contains("not printed: .valve.phi_supply")),
        "{v:?}"
    );

    let mut in_array = good.clone();
    in_array["position"]["poles"][0] = serde_json::json!({"real": 0, "im": 0});
    let v = violations(&doc, &keys, &in_array);
    assert!(
        v.iter().any(|l| l.contains(".position.poles[].real")),
        "{v:?}"
    );
    assert!(
        v.iter().any(|l| l.contains(".position.poles[].re")),
        "{v:?}"
    );

    let mut dropped = good.clone();
    dropped.as_object_mut().unwrap().remove("deviations");
    assert!(!violations(&doc, &keys, &dropped).is_empty());
}

/// The notation of docs/json.md as this test reads it.
#[test]
fn the_notation_is_read_as_documented() {
    let n = parse(
        r#"{"a": 1, "b", "c": {"d": "x" | "y"}, "e"[, "f"],
                      "g": [{"h": 1} | {"i": 2}], "j": null | {"k"}}"#,
    );
    let Kind::Object(m) = &n.kind else { panic!() };
    assert_eq!(
        m.keys().cloned().collect::<Vec<_>>(),
        ["a", "b", "c", "e", "f", "g", "j"]
    );
    assert!(!m["e"].1 && m["f"].1, "f is optional");
    let Kind::Array(Some(g)) = &m["g"].0.kind else {
        panic!()
    };
    let Kind::Object(g) = &g.kind else { panic!() };
    assert!(g["h"].1 && g["i"].1, "alternatives are optional");
    let Kind::Object(j) = &m["j"].0.kind else {
        panic!()
    };
    assert!(j.contains_key("k"));
    let p = parse(r#"{"about", "parameters": {key: {"value"}}}"#);
    let Kind::Object(m) = &p.kind else { panic!() };
    assert!(matches!(m["parameters"].0.kind, Kind::Map(_)));
}
