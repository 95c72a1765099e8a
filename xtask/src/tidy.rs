//! `cargo xtask test`'s tidy step: the shape of the code, checked on the source text.
//!
//! - **No module cycles inside a crate.** Each `.rs` file under a crate's `src/` is a module
//!   (`a/b.rs` and `a/b/mod.rs` are `a::b`); a file depends on the modules its code names through
//!   `crate::…`, `super::…` or one of its own child modules (`steps::step_instance`). A path to
//!   an item of a module the file itself lies in (its parent, grandparent, crate root) is not an
//!   edge: a child module is part of its parent, as Rust declares it. Any other loop — two
//!   siblings naming each other, or a longer ring — is reported with its files.
//!   The cycles there were when the rule came are listed in [`KNOWN_CYCLES`]: the list can only
//!   shrink (a listed cycle that is gone must leave it), and any other cycle fails.
//! - **No non-test code file over [`MAX_LINES`] lines**, counting the lines before a trailing
//!   `#[cfg(test)] mod tests`. Files over it today are listed in [`OVERSIZE`] with the size they
//!   may not exceed, so they can shrink and never grow; a file below its ceiling by a margin is
//!   reported too, so the list is kept true.
//!
//! Test-only code (`tests/`, a trailing `mod tests`, a file declared `#[cfg(test)] mod x;`) is
//! not checked.

use anyhow::{bail, Result};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Lines of non-test code a source file may have.
pub const MAX_LINES: usize = 1000;

/// Files over [`MAX_LINES`] when the rule came (issue 28), each with the size it may not exceed.
/// Splitting one removes its line here.
pub const OVERSIZE: &[(&str, usize)] = &[
    ("bench/src/main.rs", 1400),
    ("dsl/src/parse.rs", 1140),
    ("plan/src/lib.rs", 1140),
    ("report/src/tables.rs", 1160),
];

/// Module cycles there were when the rule came (issue 28), as the check prints them; breaking
/// one removes its line here, and a new cycle fails the check.
pub const KNOWN_CYCLES: &[&str] = &[];

/// Child modules that `text` declares test-only (`#[cfg(test)]` then `mod name;`).
fn test_only_children(text: &str) -> Vec<String> {
    let lines: Vec<&str> = text.lines().map(str::trim).collect();
    lines
        .windows(2)
        .filter(|w| w[0] == "#[cfg(test)]")
        .filter_map(|w| {
            let rest = w[1].strip_prefix("mod ")?.strip_suffix(';')?;
            Some(rest.trim().to_string())
        })
        .collect()
}

/// The lines of `text` before a trailing `#[cfg(test)]` + `mod tests` (all lines when none).
pub fn code_lines(text: &str) -> usize {
    let lines: Vec<&str> = text.lines().collect();
    for (i, pair) in lines.windows(2).enumerate() {
        if pair[0].trim() == "#[cfg(test)]" && pair[1].trim_start().starts_with("mod tests") {
            return i;
        }
    }
    lines.len()
}

/// The text of `code` without comments and string literals (so `crate::x` in a doc comment or
/// a message is not a dependency), and without a trailing test module.
fn code_only(text: &str) -> String {
    let body: Vec<&str> = text.lines().take(code_lines(text)).collect();
    let mut out = String::new();
    for line in body {
        let mut in_str = false;
        let mut prev = ' ';
        let mut chars = line.chars().peekable();
        while let Some(c) = chars.next() {
            if in_str {
                if c == '"' && prev != '\\' {
                    in_str = false;
                }
                prev = if prev == '\\' && c == '\\' { ' ' } else { c };
                continue;
            }
            if c == '/' && chars.peek() == Some(&'/') {
                break;
            }
            if c == '"' {
                in_str = true;
                prev = ' ';
                continue;
            }
            out.push(c);
        }
        out.push('\n');
    }
    out
}

/// The module path of a source file relative to its crate's `src/` (`[]` for the crate root).
fn module_of(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap_or_default();
    let stem = last.trim_end_matches(".rs");
    if !matches!(stem, "lib" | "main" | "mod") {
        parts.push(stem.to_string());
    }
    parts
}

/// Paths the code names: each maximal `a::b::c` run of identifiers, with `{…}` groups of a `use`
/// expanded one level (`crate::{x, y::z}` → `crate::x`, `crate::y::z`).
fn paths_in(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let bytes: Vec<char> = code.chars().collect();
    let mut i = 0;
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    while i < bytes.len() {
        if !ident(bytes[i]) || (i > 0 && (ident(bytes[i - 1]) || bytes[i - 1] == ':')) {
            i += 1;
            continue;
        }
        let mut path = Vec::new();
        let mut j = i;
        loop {
            let s = j;
            while j < bytes.len() && ident(bytes[j]) {
                j += 1;
            }
            path.push(bytes[s..j].iter().collect::<String>());
            if j + 2 < bytes.len() && bytes[j] == ':' && bytes[j + 1] == ':' {
                j += 2;
                if bytes[j] == '{' {
                    // one level of a use group
                    let end = bytes[j..]
                        .iter()
                        .position(|&c| c == '}')
                        .map_or(bytes.len(), |p| j + p);
                    let inner: String = bytes[j + 1..end].iter().collect();
                    for item in inner.split(',') {
                        let mut p = path.clone();
                        p.extend(
                            item.split("::")
                                .map(|s| s.trim().to_string())
                                .take_while(|s| !s.is_empty() && s.chars().all(ident)),
                        );
                        out.push(p);
                    }
                    j = end;
                    path.clear();
                    break;
                }
                if j < bytes.len() && ident(bytes[j]) {
                    continue;
                }
            }
            break;
        }
        if path.len() > 1 {
            out.push(path);
        }
        i = j.max(i + 1);
    }
    out
}

/// The module a path names, resolved against the crate's modules from `here`: the longest
/// prefix that is a module (`crate::a::b::Item` → `a::b`).
fn target_module(
    path: &[String],
    here: &[String],
    children: &BTreeSet<String>,
    modules: &BTreeSet<Vec<String>>,
) -> Option<Vec<String>> {
    let (mut base, rest): (Vec<String>, &[String]) = match path[0].as_str() {
        "crate" => (Vec::new(), &path[1..]),
        "super" => {
            let mut b = here.to_vec();
            let mut rest = path;
            while rest.first().is_some_and(|s| s == "super") {
                b.pop();
                rest = &rest[1..];
            }
            (b, rest)
        }
        "self" => (here.to_vec(), &path[1..]),
        first if children.contains(first) => (here.to_vec(), path),
        _ => return None,
    };
    // The deepest module along the path (`super::Item` names `base` itself).
    let mut found = modules.contains(&base).then(|| base.clone());
    for seg in rest {
        base.push(seg.clone());
        if !modules.contains(&base) {
            break;
        }
        found = Some(base.clone());
    }
    found
}

/// Module → the modules it depends on (edges to itself and to its ancestors left out).
pub fn module_graph(
    files: &BTreeMap<Vec<String>, String>,
) -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
    let modules: BTreeSet<Vec<String>> = files.keys().cloned().collect();
    let mut graph = BTreeMap::new();
    for (here, text) in files {
        let children: BTreeSet<String> = modules
            .iter()
            .filter(|m| m.len() == here.len() + 1 && m.starts_with(here))
            .map(|m| m[here.len()].clone())
            .collect();
        let mut deps = BTreeSet::new();
        for path in paths_in(&code_only(text)) {
            if let Some(m) = target_module(&path, here, &children, &modules) {
                if !here.starts_with(&m) {
                    deps.insert(m);
                }
            }
        }
        graph.insert(here.clone(), deps);
    }
    graph
}

/// Every cycle of the graph, one per strongly connected component of more than one module,
/// as a list of its modules.
pub fn cycles(graph: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>) -> Vec<Vec<Vec<String>>> {
    // Kosaraju-free: for each node, the set it reaches; a and b are in one cycle when each
    // reaches the other. The graphs are a few dozen modules, so the quadratic walk is fine.
    let reach = |from: &Vec<String>| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.clone()];
        while let Some(n) = stack.pop() {
            for d in graph.get(&n).into_iter().flatten() {
                if seen.insert(d.clone()) {
                    stack.push(d.clone());
                }
            }
        }
        seen
    };
    let reaches: BTreeMap<&Vec<String>, BTreeSet<Vec<String>>> =
        graph.keys().map(|k| (k, reach(k))).collect();
    let mut done = BTreeSet::new();
    let mut out = Vec::new();
    for a in graph.keys() {
        if done.contains(a) || !reaches[a].contains(a) {
            continue;
        }
        let ring: Vec<Vec<String>> = graph
            .keys()
            .filter(|b| reaches[a].contains(*b) && reaches[*b].contains(a))
            .cloned()
            .collect();
        done.extend(ring.iter().cloned());
        out.push(ring);
    }
    out
}

fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            rs_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Check every crate's `src/` under `root` (the workspace members' directories).
pub fn check(root: &Path, crate_dirs: &[PathBuf]) -> Result<()> {
    let mut problems = Vec::new();
    let mut seen_oversize = BTreeSet::new();
    let mut seen_cycles = BTreeSet::new();
    for dir in crate_dirs {
        let src = dir.join("src");
        let mut paths = Vec::new();
        rs_files(&src, &mut paths);
        paths.sort();
        let mut files = BTreeMap::new();
        let mut shown_of = BTreeMap::new();
        for p in &paths {
            let rel = p.strip_prefix(&src).unwrap_or(p);
            // A second binary under src/bin is a crate of its own.
            if rel.starts_with("bin") {
                continue;
            }
            let shown = p.strip_prefix(root).unwrap_or(p).display().to_string();
            shown_of.insert(module_of(rel), shown);
            files.insert(module_of(rel), std::fs::read_to_string(p)?);
        }
        let test_only: BTreeSet<Vec<String>> = files
            .iter()
            .flat_map(|(m, text)| {
                test_only_children(text).into_iter().map(move |c| {
                    let mut child = m.clone();
                    child.push(c);
                    child
                })
            })
            .collect();
        files.retain(|m, _| !test_only.iter().any(|t| m.starts_with(t)));
        for (m, text) in &files {
            let shown = &shown_of[m];
            let n = code_lines(text);
            match OVERSIZE.iter().find(|(f, _)| f == shown) {
                Some(&(_, ceiling)) => {
                    seen_oversize.insert(shown.clone());
                    if n > ceiling {
                        problems.push(format!(
                            "{shown}: {n} lines of non-test code, over its ceiling {ceiling} in \
                             xtask/src/tidy.rs (split it)"
                        ));
                    } else if n <= MAX_LINES {
                        problems.push(format!(
                            "{shown}: {n} lines now, within {MAX_LINES}: remove it from OVERSIZE \
                             in xtask/src/tidy.rs"
                        ));
                    }
                }
                None if n > MAX_LINES => problems.push(format!(
                    "{shown}: {n} lines of non-test code (at most {MAX_LINES}): split it by concern"
                )),
                None => {}
            }
        }
        for ring in cycles(&module_graph(&files)) {
            let names: Vec<String> = ring
                .iter()
                .map(|m| {
                    if m.is_empty() {
                        "(crate root)".into()
                    } else {
                        m.join("::")
                    }
                })
                .collect();
            let cycle = format!(
                "{}: {}",
                dir.strip_prefix(root).unwrap_or(dir).display(),
                names.join(" ↔ ")
            );
            if KNOWN_CYCLES.contains(&cycle.as_str()) {
                seen_cycles.insert(cycle);
            } else {
                problems.push(format!(
                    "{cycle}: modules that depend on each other around a loop (move what they \
                     share into a module both use, or merge them)"
                ));
            }
        }
    }
    for c in KNOWN_CYCLES {
        if !seen_cycles.contains(*c) {
            problems.push(format!(
                "{c}: listed in KNOWN_CYCLES (xtask/src/tidy.rs) but no longer a cycle: remove it"
            ));
        }
    }
    for (f, _) in OVERSIZE {
        if !seen_oversize.contains(*f) {
            problems.push(format!(
                "{f}: listed in OVERSIZE (xtask/src/tidy.rs) but not found"
            ));
        }
    }
    if !problems.is_empty() {
        bail!(
            "tidy: {} problem(s):\n  {}",
            problems.len(),
            problems.join("\n  ")
        );
    }
    eprintln!(
        "\n== xtask: tidy: no module cycles, no file over {MAX_LINES} lines beyond the listed ones"
    );
    Ok(())
}

/// The tidy step of `cargo xtask test`: every workspace crate (from `cargo metadata`).
pub fn run() -> Result<()> {
    let out = crate::cmd::cargo()
        .args(["metadata", "--no-deps", "--format-version", "1"])
        .output()?;
    if !out.status.success() {
        bail!(
            "cargo metadata failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let metadata: serde_json::Value = serde_json::from_slice(&out.stdout)?;
    let dirs: Vec<PathBuf> = metadata["packages"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|p| {
            Some(
                Path::new(p["manifest_path"].as_str()?)
                    .parent()?
                    .to_path_buf(),
            )
        })
        .collect();
    check(&crate::cmd::workspace_root(), &dirs)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn files(list: &[(&str, &str)]) -> BTreeMap<Vec<String>, String> {
        list.iter()
            .map(|(p, t)| (module_of(Path::new(p)), t.to_string()))
            .collect()
    }

    #[test]
    fn two_siblings_that_name_each_other_are_a_cycle() {
        let f = files(&[
            ("lib.rs", "mod a; mod b;"),
            ("a.rs", "use crate::b::Thing;\n"),
            ("b.rs", "fn f() { super::a::g() }\n"),
        ]);
        let c = cycles(&module_graph(&f));
        assert_eq!(c, vec![vec![vec!["a".to_string()], vec!["b".to_string()]]]);
    }

    #[test]
    fn a_child_using_its_parent_and_a_ring_through_a_group_import() {
        // child → parent is not an edge; a → b → c → a through `use crate::{…}` is a ring.
        let f = files(&[
            ("lib.rs", "mod a; mod b; mod c; use a::X;"),
            ("a.rs", "mod inner; use inner::Y; use crate::{b::Z, Root};"),
            ("a/inner.rs", "use super::Q; use crate::a::W;"),
            ("b.rs", "use crate::c;"),
            (
                "c.rs",
                "// crate::a in a comment is nothing\nfn g() { crate::a::f(\"crate::b\") }",
            ),
        ]);
        let g = module_graph(&f);
        assert!(g[&vec!["a".to_string(), "inner".to_string()]].is_empty());
        let c = cycles(&g);
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].len(), 3, "{c:?}");
    }

    #[test]
    fn no_cycle_when_dependencies_point_one_way() {
        let f = files(&[
            ("lib.rs", "mod a; mod b;"),
            ("a.rs", "use crate::b::Thing; // crate::a\n"),
            ("b.rs", "const S: &str = \"crate::a::x\";\n"),
        ]);
        assert!(cycles(&module_graph(&f)).is_empty());
    }

    #[test]
    fn code_lines_stop_at_the_trailing_test_module() {
        assert_eq!(code_lines("a\nb\n#[cfg(test)]\nmod tests {\n}\n"), 2);
        assert_eq!(code_lines("a\nb\n"), 2);
    }
}
