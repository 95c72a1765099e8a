//! The relative links of the project's Markdown (README.md, ARCHITECTURE.md, docs/*.md) point at
//! files that exist in the repository: a user's clone has nothing else (no `shared/`, no
//! `examples/drafts/`). Checked by a unit test, so `cargo test --workspace` (and CI) fails on a
//! broken link. Web links, `mailto:` and in-page anchors are not followed.

use std::path::{Path, PathBuf};

/// The Markdown files checked, relative to the repository root.
pub fn markdown_files(root: &Path) -> Vec<PathBuf> {
    let mut out = vec![root.join("README.md"), root.join("ARCHITECTURE.md")];
    if let Ok(entries) = std::fs::read_dir(root.join("docs")) {
        let mut docs: Vec<PathBuf> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|e| e == "md"))
            .collect();
        docs.sort();
        out.extend(docs);
    }
    out.retain(|p| p.is_file());
    out
}

/// The targets of the inline links `[text](target)` of a Markdown text, outside code spans and
/// fenced code blocks, with their line numbers.
pub fn link_targets(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut fenced = false;
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        // Drop code spans: a `[x](y)` inside backticks is text, not a link.
        let mut plain = String::with_capacity(line.len());
        let mut in_code = false;
        for c in line.chars() {
            if c == '`' {
                in_code = !in_code;
            } else if !in_code {
                plain.push(c);
            }
        }
        let mut rest = plain.as_str();
        while let Some(p) = rest.find("](") {
            let after = &rest[p + 2..];
            let Some(end) = after.find(')') else { break };
            let target = after[..end].trim();
            // `[text](path "title")`: the path only.
            let target = target.split_whitespace().next().unwrap_or("");
            out.push((i + 1, target.to_string()));
            rest = &after[end..];
        }
    }
    out
}

/// A link that leaves the page and is not to the web.
fn is_local(target: &str) -> bool {
    !(target.is_empty()
        || target.starts_with('#')
        || target.contains("://")
        || target.starts_with("mailto:"))
}

/// `file:line: target` for every relative link whose file does not exist.
pub fn broken_links(root: &Path) -> Vec<String> {
    let mut broken = Vec::new();
    for md in markdown_files(root) {
        let Ok(text) = std::fs::read_to_string(&md) else {
            continue;
        };
        let dir = md.parent().unwrap_or(root);
        for (line, target) in link_targets(&text) {
            if !is_local(&target) {
                continue;
            }
            let path = target.split('#').next().unwrap_or("");
            if !dir.join(path).exists() {
                let rel = md.strip_prefix(root).unwrap_or(&md);
                broken.push(format!("{}:{line}: {target}", rel.display()));
            }
        }
    }
    broken
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn link_targets_skip_code_and_keep_paths_without_titles() {
        let text = "see [a](docs/a.md#x) and `[b](no.md)`\n```\n[c](no.md)\n```\n\
                    [d](https://x.org) [e](e.md \"title\")\n";
        let t = link_targets(text);
        assert_eq!(
            t,
            [
                (1, "docs/a.md#x".to_string()),
                (5, "https://x.org".to_string()),
                (5, "e.md".to_string())
            ]
        );
    }

    #[test]
    fn a_missing_target_is_reported_with_its_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("docs")).unwrap();
        std::fs::write(dir.path().join("README.md"), "[ok](docs/x.md)\n").unwrap();
        std::fs::write(
            dir.path().join("docs/x.md"),
            "[up](../README.md) [gone](../examples/drafts/a.dipc)\n",
        )
        .unwrap();
        assert_eq!(
            broken_links(dir.path()),
            ["docs/x.md:1: ../examples/drafts/a.dipc"]
        );
    }

    #[test]
    fn every_relative_link_in_the_projects_docs_exists() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        assert!(markdown_files(&root).len() > 5, "docs not found");
        let broken = broken_links(&root);
        assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
    }
}
