//! The library's layers (/work/shared/notes/architecture.md, the README's
//! library map), enforced from the source: every `crate::…` and `super::…`
//! path in `src/` (and, in a module's own files, the paths through its
//! child modules) is resolved to the file it points at. A file may use
//! only modules of lower layers (or its own module), and the files of one
//! module may not import each other in a circle.
//!
//! The checker reads the text, not the compiler's resolution: comments and
//! string literals are removed, `mod name { … }` blocks written inline (the
//! unit tests) are tracked so that their `super::` means their file, and a
//! path is resolved to the longest prefix that names a file module. A
//! module's `mod.rs`'s `pub use` lines are its façade (the re-exports), not
//! a dependency of the module on its children, and are not counted as edges.
//!
//! Inside the binary (`main.rs` and `cli/`), every `cli/<file>.rs` is its
//! own node: a command file (one per command) may use only the shared
//! helpers ([`CLI_HELPERS`]), a helper only other helpers, and a name taken
//! through `cli/mod.rs`'s re-exports counts as the helper's that defines it.
//! `main.rs` is the binary's root: it declares `mod cli` and calls
//! `cli::main`; nothing can import it, so it is left out.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Layer of every top-level module: each may use only lower layers. The
/// same table as the README's library map.
const LAYERS: &[(&str, u32)] = &[
    ("units", 0),
    ("input", 0),
    ("pose", 0),
    ("progress", 0),
    ("sampling", 0),
    ("estimate", 0),
    ("platform", 1),
    ("solve", 1),
    ("constraints", 2),
    ("model", 2),
    ("workspace", 3),
    ("poses", 3),
    ("tolerance", 4),
    ("design", 4),
    ("calibration", 5),
    ("report", 6),
    // The crate's one error wraps every wing's error with #[from], so it sits
    // above them all; the no-overwrite writer returns the report's error; the
    // work caps return the one error.
    ("error", 7),
    ("output", 7),
    ("work", 8),
    ("cli", 9),
];

/// The binary's shared helpers under `cli/`: argument structs, errors,
/// loading, output checks, printing. Every other `cli/<file>.rs` (except
/// the dispatch `cli/mod.rs`) is a command file, which may use these and
/// no other command file.
const CLI_HELPERS: &[&str] = &[
    "args",
    "calibration_args",
    "cli_error",
    "flags",
    // identify's JSON and text output (kept apart from its driver, the
    // file's one concept each)
    "identify_output",
    "io",
    "json",
    "load",
    "noise_args",
    "outputs",
    "print",
    "progress",
    "select_args",
    "values",
];

/// Whether `path` is a command file of the binary (`cli/ik.rs`), not a
/// helper or the dispatch.
fn is_command_file(path: &str) -> bool {
    match path
        .strip_prefix("cli/")
        .and_then(|f| f.strip_suffix(".rs"))
    {
        Some(name) => name != "mod" && !name.contains('/') && !CLI_HELPERS.contains(&name),
        None => false,
    }
}

/// One source file: its path under `src/` and its text.
struct Source {
    path: String,
    text: String,
}

/// A file's module path: `workspace/line.rs` → `[workspace, line]`,
/// `workspace/mod.rs` → `[workspace]`; `cli/…` are the binary's
/// (`[cli, …]`), where `crate::` means the binary crate; `lib.rs` (and
/// `main.rs`, the binary's root, left out of the check) are `[]`.
fn module_of(path: &str) -> Vec<String> {
    let p = path.trim_end_matches(".rs");
    let mut segs: Vec<String> = p.split('/').map(String::from).collect();
    if segs.last().map(|s| s == "mod").unwrap_or(false) {
        segs.pop();
    }
    if segs == ["lib"] || segs == ["main"] {
        return vec![];
    }
    segs
}

/// Remove comments, string and character literals (kept as empty `""` and
/// `' '`), so that only code remains; line breaks are kept.
fn strip(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < c.len() {
        let at = |k: usize| c.get(k).copied().unwrap_or('\0');
        if c[i] == '/' && at(i + 1) == '/' {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && at(i + 1) == '*' {
            let mut depth = 1;
            i += 2;
            while i < c.len() && depth > 0 {
                if c[i] == '/' && at(i + 1) == '*' {
                    depth += 1;
                    i += 1;
                } else if c[i] == '*' && at(i + 1) == '/' {
                    depth -= 1;
                    i += 1;
                } else if c[i] == '\n' {
                    out.push('\n');
                }
                i += 1;
            }
        } else if c[i] == 'r'
            && (at(i + 1) == '"' || (at(i + 1) == '#' && (at(i + 2) == '"' || at(i + 2) == '#')))
            && !(i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_'))
        {
            // raw string r#"…"#
            let mut j = i + 1;
            let mut hashes = 0;
            while at(j) == '#' {
                hashes += 1;
                j += 1;
            }
            j += 1; // the quote
            loop {
                if j >= c.len() {
                    break;
                }
                if c[j] == '"' && (0..hashes).all(|h| at(j + 1 + h) == '#') {
                    j += 1 + hashes;
                    break;
                }
                if c[j] == '\n' {
                    out.push('\n');
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c[i] == '"' {
            let mut j = i + 1;
            while j < c.len() && c[j] != '"' {
                if c[j] == '\\' {
                    j += 1;
                }
                if at(j) == '\n' {
                    out.push('\n');
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j + 1;
        } else if c[i] == '\'' && (at(i + 2) == '\'' || (at(i + 1) == '\\' && at(i + 3) == '\'')) {
            // a character literal ('x', '\n'); lifetimes ('a) are left alone
            out.push_str("' '");
            i += if at(i + 1) == '\\' { 4 } else { 3 };
            if at(i - 1) != '\'' {
                // '\u{…}': skip to the closing quote
                while i < c.len() && c[i] != '\'' {
                    i += 1;
                }
                i += 1;
            }
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// A use tree after `crate::`/`super::`: `a::b`, `a::{b, c::d}`, `a::*`,
/// flattened to its paths (a glob or a group stops at its prefix).
fn use_tree(s: &[char], mut i: usize, prefix: &[String], out: &mut Vec<Vec<String>>) -> usize {
    let mut path = prefix.to_vec();
    loop {
        while i < s.len() && s[i].is_whitespace() {
            i += 1;
        }
        if i < s.len() && s[i] == '{' {
            i += 1;
            loop {
                while i < s.len() && (s[i].is_whitespace() || s[i] == ',') {
                    i += 1;
                }
                if i >= s.len() || s[i] == '}' {
                    return i + 1;
                }
                i = use_tree(s, i, &path, out);
            }
        }
        let start = i;
        while i < s.len() && (s[i].is_alphanumeric() || s[i] == '_') {
            i += 1;
        }
        if i == start {
            // `*` or anything else ends the path at its prefix
            if i < s.len() && s[i] == '*' {
                i += 1;
            }
            out.push(path);
            return i;
        }
        path.push(s[start..i].iter().collect());
        let mut j = i;
        while j < s.len() && s[j].is_whitespace() {
            j += 1;
        }
        if s.get(j) == Some(&':') && s.get(j + 1) == Some(&':') {
            i = j + 2;
        } else {
            out.push(path);
            return i;
        }
    }
}

/// Every module path a file refers to, absolute (from the crate root),
/// with whether it sits on a `use` line.
fn references(
    file_module: &[String],
    children: &BTreeSet<String>,
    code: &str,
) -> Vec<(Vec<String>, bool)> {
    let s: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    // inline `mod name {` blocks: (brace depth at which they close)
    let mut inline: Vec<usize> = Vec::new();
    let mut depth = 0usize;
    let mut line_start = 0usize;
    let mut i = 0;
    let word_at = |i: usize, w: &str| -> bool {
        let wc: Vec<char> = w.chars().collect();
        s.len() >= i + wc.len()
            && s[i..i + wc.len()] == wc[..]
            && (i == 0 || !(s[i - 1].is_alphanumeric() || s[i - 1] == '_' || s[i - 1] == ':'))
            && s.get(i + wc.len())
                .map(|c| !(c.is_alphanumeric() || *c == '_'))
                .unwrap_or(true)
    };
    while i < s.len() {
        match s[i] {
            '\n' => {
                line_start = i + 1;
                i += 1;
                continue;
            }
            '{' => {
                depth += 1;
                i += 1;
                continue;
            }
            '}' => {
                if inline.last() == Some(&depth) {
                    inline.pop();
                }
                depth = depth.saturating_sub(1);
                i += 1;
                continue;
            }
            _ => {}
        }
        if word_at(i, "mod") {
            // `mod name {`: an inline module
            let mut j = i + 3;
            while j < s.len() && s[j].is_whitespace() {
                j += 1;
            }
            while j < s.len() && (s[j].is_alphanumeric() || s[j] == '_') {
                j += 1;
            }
            while j < s.len() && s[j].is_whitespace() {
                j += 1;
            }
            if s.get(j) == Some(&'{') {
                inline.push(depth + 1);
            }
            i += 3;
            continue;
        }
        let line: String = s[line_start..i].iter().collect();
        let t = line.trim_start();
        let on_use_line =
            t.starts_with("use ") || t.starts_with("pub use ") || t.starts_with("pub(");
        // the module the path starts from, and where its tree begins
        let mut base: Option<(Vec<String>, usize)> = None;
        if word_at(i, "crate") && s.get(i + 5) == Some(&':') && s.get(i + 6) == Some(&':') {
            base = Some((vec![], i + 7));
        } else if word_at(i, "self") && s.get(i + 4) == Some(&':') && s.get(i + 5) == Some(&':') {
            base = Some((file_module.to_vec(), i + 6));
        } else if word_at(i, "super") {
            let mut m = file_module.to_vec();
            // inside an inline module, the first `super` is the file itself
            let mut skip = inline.len();
            let mut j = i;
            while s
                .get(j..j + 7)
                .map(|w| w.iter().collect::<String>() == "super::")
                == Some(true)
            {
                if skip > 0 {
                    skip -= 1;
                } else {
                    m.pop();
                }
                j += 7;
            }
            if j > i {
                base = Some((m, j));
            }
        } else if s[i].is_alphabetic() {
            // a path through a child module: `line::LegFrame`
            let start = i;
            let mut j = i;
            while j < s.len() && (s[j].is_alphanumeric() || s[j] == '_') {
                j += 1;
            }
            let w: String = s[start..j].iter().collect();
            if children.contains(&w)
                && word_at(start, &w)
                && s.get(j) == Some(&':')
                && s.get(j + 1) == Some(&':')
                && inline.is_empty()
            {
                base = Some((file_module.to_vec(), start));
            } else {
                i = j.max(i + 1);
                continue;
            }
        }
        match base {
            Some((m, start)) => {
                let mut paths = Vec::new();
                i = use_tree(&s, start, &m, &mut paths);
                out.extend(paths.into_iter().map(|p| (p, on_use_line)));
            }
            None => i += 1,
        }
    }
    out
}

/// An import the layers forbid, or a circle, as a message.
fn check(sources: &[Source]) -> Vec<String> {
    // `main.rs`, the binary's root, shares `[]` with `lib.rs`; nothing can
    // import it
    let sources: Vec<&Source> = sources.iter().filter(|s| s.path != "main.rs").collect();
    let layer: BTreeMap<&str, u32> = LAYERS.iter().copied().collect();
    // file modules, by module path
    let files: BTreeMap<Vec<String>, &str> = sources
        .iter()
        .map(|s| (module_of(&s.path), s.path.as_str()))
        .collect();
    let facades = facades(&sources, &files);
    let mut problems = Vec::new();
    let mut edges: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
    for src in sources {
        let me = module_of(&src.path);
        let in_bin = src.path.starts_with("cli/");
        let children: BTreeSet<String> = files
            .keys()
            .filter(|k| k.len() == me.len() + 1 && k[..me.len()] == me[..])
            .map(|k| k[me.len()].clone())
            .collect();
        let Some(top) = me.first() else { continue };
        let Some(&mine) = layer.get(top.as_str()) else {
            problems.push(format!(
                "{}: module `{top}` has no layer in LAYERS",
                src.path
            ));
            continue;
        };
        for (path, on_use_line) in references(&me, &children, &strip(&src.text)) {
            if in_bin && !path.first().map(|p| p == "cli").unwrap_or(false) {
                // `crate::` in the binary is the binary crate; its modules
                // all live under cli/ (main.rs declares `mod cli`)
                continue;
            }
            let Some(target_top) = path.first() else {
                continue;
            };
            let Some(&theirs) = layer.get(target_top.as_str()) else {
                continue; // a crate-root item (`crate::Platform`) or an external name
            };
            if target_top != top && theirs >= mine {
                problems.push(format!(
                    "{}: uses `{}` (layer {theirs}) from `{top}` (layer {mine}): only lower layers may be used",
                    src.path,
                    path.join("::")
                ));
            }
            if target_top == top {
                // the file it points at: the longest prefix naming a file
                let target = (1..=path.len())
                    .rev()
                    .find_map(|k| files.get(&path[..k]).copied());
                // a name a module's façade imports from one of its children
                // is that child's: `super::Active` → `design/outcome.rs`
                let target = target.map(|t| {
                    let k = module_of(t).len();
                    path.get(k)
                        .and_then(|name| facades.get(t).and_then(|f| f.get(name)))
                        .copied()
                        .unwrap_or(t)
                });
                if let Some(t) = target {
                    // a module's `use` lines into its own children are its
                    // façade (wiring), not a dependency of its code
                    let facade = on_use_line && path.len() > me.len() && path[..me.len()] == me[..];
                    if t != src.path && !facade {
                        edges.entry(src.path.as_str()).or_default().insert(t);
                        // inside the binary: commands use helpers only (the
                        // dispatch, cli/mod.rs, calls the commands)
                        if in_bin && src.path != "cli/mod.rs" && is_command_file(t) {
                            let what = if is_command_file(&src.path) {
                                "a command file"
                            } else {
                                "a helper"
                            };
                            let p = format!(
                                "{}: {what} uses the command file {t} (`{}`): commands may use only the shared helpers (CLI_HELPERS)",
                                src.path,
                                path.join("::")
                            );
                            if !problems.contains(&p) {
                                problems.push(p);
                            }
                        }
                    }
                }
            }
        }
    }
    for cycle in circles(&edges) {
        problems.push(format!(
            "files import each other in a circle: {}",
            cycle.join(" → ")
        ));
    }
    problems
}

/// For every file with child modules, the names its `use` lines import from
/// a child, with that child's file: `pub use outcome::{Active, Kkt}` maps
/// `Active` and `Kkt` to `outcome.rs`; a glob maps the `pub` items the child
/// defines.
fn facades<'a>(
    sources: &[&'a Source],
    files: &BTreeMap<Vec<String>, &'a str>,
) -> BTreeMap<&'a str, BTreeMap<String, &'a str>> {
    let text: BTreeMap<&str, String> = sources
        .iter()
        .map(|s| (s.path.as_str(), strip(&s.text)))
        .collect();
    let mut out: BTreeMap<&str, BTreeMap<String, &str>> = BTreeMap::new();
    for src in sources {
        let me = module_of(&src.path);
        let children: BTreeSet<String> = files
            .keys()
            .filter(|k| k.len() == me.len() + 1 && k[..me.len()] == me[..])
            .map(|k| k[me.len()].clone())
            .collect();
        if children.is_empty() {
            continue;
        }
        let map = out.entry(src.path.as_str()).or_default();
        for stmt in text[src.path.as_str()].split(';') {
            let t = stmt.trim_start();
            if !(t.starts_with("use ") || t.starts_with("pub")) {
                continue;
            }
            let Some(rest) = t.find("use ").map(|k| &t[k + 4..]) else {
                continue;
            };
            let chars: Vec<char> = rest.chars().collect();
            let mut paths = Vec::new();
            use_tree(&chars, 0, &[], &mut paths);
            for p in paths {
                let Some(child) = p.first().filter(|c| children.contains(*c)) else {
                    continue;
                };
                let mut cm = me.clone();
                cm.push(child.clone());
                let Some(&cf) = files.get(&cm) else { continue };
                if p.len() >= 2 {
                    map.insert(p[p.len() - 1].clone(), cf);
                } else {
                    // a glob: the child's own pub items
                    let words: Vec<&str> = text[cf]
                        .split(|c: char| !(c.is_alphanumeric() || c == '_'))
                        .filter(|w| !w.is_empty())
                        .collect();
                    for w in words.windows(3) {
                        let kinds = ["fn", "struct", "enum", "const", "trait", "type", "static"];
                        if w[0] == "pub" && kinds.contains(&w[1]) {
                            map.insert(w[2].to_string(), cf);
                        }
                    }
                }
            }
        }
    }
    out
}

/// The strongly connected components of more than one file (Tarjan).
fn circles<'a>(edges: &BTreeMap<&'a str, BTreeSet<&'a str>>) -> Vec<Vec<&'a str>> {
    struct T<'a, 'e> {
        edges: &'e BTreeMap<&'a str, BTreeSet<&'a str>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on: BTreeSet<&'a str>,
        out: Vec<Vec<&'a str>>,
    }
    fn visit<'a>(t: &mut T<'a, '_>, v: &'a str) {
        let n = t.index.len();
        t.index.insert(v, n);
        t.low.insert(v, n);
        t.stack.push(v);
        t.on.insert(v);
        let next: Vec<&'a str> = t
            .edges
            .get(v)
            .map(|s| s.iter().copied().collect())
            .unwrap_or_default();
        for w in next {
            if !t.index.contains_key(w) {
                visit(t, w);
                let l = t.low[v].min(t.low[w]);
                t.low.insert(v, l);
            } else if t.on.contains(w) {
                let l = t.low[v].min(t.index[w]);
                t.low.insert(v, l);
            }
        }
        if t.low[v] == t.index[v] {
            let mut comp = Vec::new();
            while let Some(w) = t.stack.pop() {
                t.on.remove(w);
                comp.push(w);
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort_unstable();
                t.out.push(comp);
            }
        }
    }
    let mut t = T {
        edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        out: Vec::new(),
    };
    let nodes: Vec<&str> = edges.keys().copied().collect();
    for v in nodes {
        if !t.index.contains_key(v) {
            visit(&mut t, v);
        }
    }
    t.out
}

fn read_tree(root: &Path, dir: &Path, out: &mut Vec<Source>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            read_tree(root, &p, out);
        } else if p.extension().map(|e| e == "rs").unwrap_or(false) {
            out.push(Source {
                path: p
                    .strip_prefix(root)
                    .unwrap()
                    .to_string_lossy()
                    .replace('\\', "/"),
                text: std::fs::read_to_string(&p).unwrap(),
            });
        }
    }
}

#[test]
fn the_library_has_no_upward_import_and_no_circle() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut sources = Vec::new();
    read_tree(&root, &root, &mut sources);
    assert!(sources.len() > 100, "read {} files", sources.len());
    let problems = check(&sources);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn every_top_level_module_has_a_layer() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let lib = std::fs::read_to_string(root.join("lib.rs")).unwrap();
    let layer: BTreeMap<&str, u32> = LAYERS.iter().copied().collect();
    for line in strip(&lib).lines() {
        if let Some(name) = line.trim().strip_prefix("pub mod ") {
            let name = name.trim_end_matches(';').trim();
            assert!(layer.contains_key(name), "`{name}` has no layer");
        }
    }
}

fn src(path: &str, text: &str) -> Source {
    Source {
        path: path.into(),
        text: text.into(),
    }
}

#[test]
fn the_checker_finds_an_upward_import() {
    let ok = [
        src("workspace/mod.rs", "pub mod line;\npub use line::*;\n"),
        src(
            "workspace/line.rs",
            "use crate::platform::Platform;\nuse super::super::pose::Pose;\n",
        ),
        src("platform/mod.rs", "use crate::{units::Unit, input};\n"),
    ];
    assert_eq!(check(&ok), Vec::<String>::new());
    // an upward path in a use group, in code, and through `super::super`
    for text in [
        "use crate::{units::Unit, calibration::study};",
        "fn f() { let x = crate::design::run(); }",
        "use super::super::tolerance::draw;",
    ] {
        let bad = [src("workspace/line.rs", text)];
        let p = check(&bad);
        assert_eq!(p.len(), 1, "{text}: {p:?}");
        assert!(p[0].contains("only lower layers"), "{p:?}");
    }
    // the same layer is not lower
    assert_eq!(
        check(&[src("poses/mod.rs", "use crate::workspace::line;")]).len(),
        1
    );
    // comments, strings and doc links are not imports
    assert!(check(&[src(
        "workspace/line.rs",
        "/// see [`crate::calibration`]\n// crate::design\nconst S: &str = \"crate::report\";\n"
    )])
    .is_empty());
    // an inline test module's `super` is its file
    assert!(check(&[src(
        "units.rs",
        "#[cfg(test)]\nmod tests {\n    use super::*;\n    fn f() { let s = format!(\"{{}}\"); }\n}\n"
    )])
    .is_empty());
    // a module without a layer
    assert_eq!(check(&[src("newthing.rs", "")]).len(), 1);
}

#[test]
fn the_checker_finds_a_circle_between_files_of_one_module() {
    let files = |a: &str, b: &str| {
        vec![
            src(
                "tolerance/mod.rs",
                "pub mod a;\npub mod b;\npub use a::*;\npub use b::*;\n",
            ),
            src("tolerance/a.rs", a),
            src("tolerance/b.rs", b),
        ]
    };
    assert!(check(&files("use super::b::X;", "pub struct X;")).is_empty());
    let p = check(&files("use super::b::X;", "use crate::tolerance::a::Y;"));
    assert_eq!(p.len(), 1, "{p:?}");
    assert!(
        p[0].contains("circle") && p[0].contains("tolerance/a.rs"),
        "{p:?}"
    );
    // through the parent: b uses the façade's item, and mod.rs uses a in code
    let mut f = files("use super::b::X;", "use super::Z;");
    f[0].text.push_str("pub struct Z;\nfn g() { a::h(); }\n");
    assert_eq!(check(&f).len(), 1, "{:?}", check(&f));
    // a module root and its child: the root's trait calls the child in a
    // default method, the child names the trait (the old model circle)
    let root_child = |root: &str, child: &str| {
        vec![
            src("model/mod.rs", root),
            src("model/forward.rs", child),
            src(
                "model/kinematic.rs",
                "use super::forward::Fk;\npub trait K {}\n",
            ),
        ]
    };
    let p = check(&root_child(
        "pub mod forward;\npub mod kinematic;\npub trait T { fn f(&self) { forward::go(self) } }\n",
        "use super::T;\npub fn go<M: super::T + ?Sized>(m: &M) {}\n",
    ));
    assert_eq!(p.len(), 1, "{p:?}");
    assert!(
        p[0].contains("model/forward.rs") && p[0].contains("model/mod.rs"),
        "{p:?}"
    );
    // the same through a façade re-export: `super::T` is the root's only
    // when the root defines it; re-exported from a leaf, the circle is gone
    assert!(check(&root_child(
        "pub mod forward;\npub mod kinematic;\npub use kinematic::K;\n",
        "pub trait Fk {}\npub fn go<M: Fk + ?Sized>(m: &M) {}\n",
    ))
    .is_empty());
    // a child using the root's façade name that resolves to a sibling which
    // uses the child back is a circle too
    let p = check(&root_child(
        "pub mod forward;\npub mod kinematic;\npub use kinematic::K;\n",
        "use super::K;\npub trait Fk {}\n",
    ));
    assert_eq!(p.len(), 1, "{p:?}");
    assert!(
        p[0].contains("model/forward.rs") && p[0].contains("model/kinematic.rs"),
        "{p:?}"
    );
}

#[test]
fn the_checker_sees_each_cli_file_as_its_own_node() {
    // the dispatch, its façade of helpers, two commands and two helpers
    let bin = |ik: &str, fk: &str, print: &str| {
        vec![
            src("main.rs", "mod cli;\nfn main() { cli::main() }\n"),
            src(
                "cli/mod.rs",
                "mod cli_error;\nmod fk;\nmod ik;\nmod json;\nmod print;\npub use cli_error::*;\npub use json::print_json;\npub use print::*;\npub struct Global;\npub fn main() { ik::run(); fk::run(); }\n",
            ),
            src("cli/cli_error.rs", "pub enum CliError {}\n"),
            src("cli/json.rs", "pub fn print_json() {}\n"),
            src("cli/print.rs", print),
            src("cli/ik.rs", ik),
            src("cli/fk.rs", fk),
        ]
    };
    // commands using helpers, directly and through the façade: fine
    let ok = bin(
        "use super::{print_json, CliError};\npub fn run() {}\n",
        "use super::print::warn;\nuse crate::cli::json::print_json;\npub fn run() {}\n",
        "pub fn warn() {}\n",
    );
    assert_eq!(check(&ok), Vec::<String>::new());
    // a command file importing another and back: both named, and the circle
    let p = check(&bin(
        "use super::fk::Shared;\npub struct Other;\npub fn run() {}\n",
        "use super::ik::Other;\npub struct Shared;\npub fn run() {}\n",
        "pub fn warn() {}\n",
    ));
    assert_eq!(p.len(), 3, "{p:?}");
    assert!(
        p.iter()
            .any(|m| m.contains("circle") && m.contains("cli/fk.rs") && m.contains("cli/ik.rs")),
        "{p:?}"
    );
    assert!(
        p.iter()
            .any(|m| m.starts_with("cli/ik.rs: a command file uses the command file cli/fk.rs")),
        "{p:?}"
    );
    // one way only is refused too (commands use helpers only)
    let p = check(&bin(
        "use super::fk::Shared;\npub fn run() {}\n",
        "pub struct Shared;\npub fn run() {}\n",
        "pub fn warn() {}\n",
    ));
    assert_eq!(p.len(), 1, "{p:?}");
    // a helper using a command file
    let p = check(&bin(
        "pub struct Other;\npub fn run() {}\n",
        "pub fn run() {}\n",
        "use super::ik::Other;\npub fn warn() {}\n",
    ));
    assert_eq!(p.len(), 1, "{p:?}");
    assert!(p[0].contains("cli/print.rs: a helper uses"), "{p:?}");
    // a command using a name the dispatch itself defines, while the
    // dispatch calls the command: a circle through cli/mod.rs
    let p = check(&bin(
        "use super::Global;\npub fn run() {}\n",
        "pub fn run() {}\n",
        "pub fn warn() {}\n",
    ));
    assert_eq!(p.len(), 1, "{p:?}");
    assert!(
        p[0].contains("circle") && p[0].contains("cli/mod.rs") && p[0].contains("cli/ik.rs"),
        "{p:?}"
    );
}
