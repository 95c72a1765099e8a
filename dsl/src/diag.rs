//! Source files, line/column lookup and compiler-style diagnostics.

use crate::ast::Span;

/// One loaded script file: its display name, its text and the offsets where lines start.
#[derive(Debug, Clone)]
pub struct SourceFile {
    pub name: String,
    pub text: String,
    line_starts: Vec<usize>,
}

impl SourceFile {
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> SourceFile {
        let text = text.into();
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        SourceFile {
            name: name.into(),
            text,
            line_starts,
        }
    }

    /// 1-based line and column (columns count characters) of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = floor_char_boundary(&self.text, offset.min(self.text.len()));
        let line = match self.line_starts.binary_search(&offset) {
            Ok(i) => i,
            Err(i) => i - 1,
        };
        let start = self.line_starts[line];
        let col = self.text[start..offset].chars().count() + 1;
        (line + 1, col)
    }

    /// The text of a 1-based line, without its line break.
    pub fn line_text(&self, line: usize) -> &str {
        let start = self.line_starts[line - 1];
        let end = self
            .line_starts
            .get(line)
            .map(|&e| e - 1)
            .unwrap_or(self.text.len());
        self.text[start..end].trim_end_matches('\r')
    }

    /// A diagnostic pointing at `span` in this file.
    pub fn error(&self, span: Span, message: impl Into<String>) -> Diagnostic {
        let (line, col) = self.line_col(span.start);
        let text = self.line_text(line);
        let (end_line, end_col) = self.line_col(span.end.max(span.start));
        let line_chars = text.chars().count();
        let end_col = if end_line == line {
            end_col
        } else {
            line_chars + 1
        };
        let len = end_col.saturating_sub(col).max(1);
        Diagnostic {
            file: self.name.clone(),
            line,
            col,
            message: message.into(),
            hint: None,
            snippet: Some(Snippet::window(text, col - 1, len)),
        }
    }
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// The source line shown under a diagnostic, cut to a window around the span for long lines.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Snippet {
    /// The (possibly shortened) line, with control characters replaced so that carets align.
    pub text: String,
    /// 0-based character offset of the underline in `text`.
    pub start: usize,
    /// Length of the underline in characters (at least 1).
    pub len: usize,
}

const WINDOW: usize = 140;

impl Snippet {
    fn window(line: &str, start: usize, len: usize) -> Snippet {
        let chars: Vec<char> = line
            .chars()
            .map(|c| if c.is_control() { ' ' } else { c })
            .collect();
        let (from, prefix) = if chars.len() > WINDOW && start > 60 {
            (start - 60, "…")
        } else {
            (0, "")
        };
        let to = (from + WINDOW).min(chars.len());
        let suffix = if to < chars.len() { "…" } else { "" };
        let mut text: String = prefix.to_string();
        text.extend(&chars[from..to]);
        text.push_str(suffix);
        let start = start - from + prefix.chars().count();
        let visible = (to - from + prefix.chars().count() + 1).saturating_sub(start);
        Snippet {
            text,
            start,
            len: len.min(visible).max(1),
        }
    }
}

/// One error, located in a source file. Construct with `..Default::default()` so that fields
/// added later do not break callers.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Diagnostic {
    pub file: String,
    /// 1-based line; 0 when the error is about the file as a whole (for instance unreadable).
    pub line: usize,
    /// 1-based column in characters.
    pub col: usize,
    pub message: String,
    pub hint: Option<String>,
    /// The source line with the span underlined.
    pub snippet: Option<Snippet>,
}

impl Diagnostic {
    /// An error about a whole file, with no source position.
    pub fn file_error(file: impl Into<String>, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            file: file.into(),
            message: message.into(),
            ..Default::default()
        }
    }

    pub fn with_hint(mut self, hint: impl Into<String>) -> Diagnostic {
        self.hint = Some(hint.into());
        self
    }
}

impl std::fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.line == 0 {
            writeln!(f, "{}: error: {}", self.file, self.message)?;
        } else {
            writeln!(
                f,
                "{}:{}:{}: error: {}",
                self.file, self.line, self.col, self.message
            )?;
        }
        let gutter = self.line.to_string();
        let pad = " ".repeat(gutter.len());
        if let Some(s) = &self.snippet {
            writeln!(f, "{pad} |")?;
            writeln!(f, "{gutter} | {}", s.text)?;
            writeln!(
                f,
                "{pad} | {}{}",
                " ".repeat(s.start),
                "^".repeat(s.len.max(1))
            )?;
        }
        if let Some(h) = &self.hint {
            writeln!(f, "{pad} = hint: {h}")?;
        }
        Ok(())
    }
}

/// All diagnostics of one compilation; `Display` renders them compiler-style.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Diagnostics {
    pub items: Vec<Diagnostic>,
}

impl Diagnostics {
    pub fn push(&mut self, d: Diagnostic) {
        self.items.push(d);
    }
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
    pub fn len(&self) -> usize {
        self.items.len()
    }
}

impl From<Diagnostic> for Diagnostics {
    fn from(d: Diagnostic) -> Self {
        Diagnostics { items: vec![d] }
    }
}

impl std::fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (i, d) in self.items.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{d}")?;
        }
        let n = self.items.len();
        if n > 1 {
            writeln!(f, "\n{n} errors")?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostics {}

/// Levenshtein distance, for "did you mean" hints. Long names get no suggestion (cost bound).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for i in 1..=a.len() {
        cur[0] = i;
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            cur[j] = (prev[j] + 1).min(cur[j - 1] + 1).min(prev[j - 1] + cost);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// `s` cut to its first `n` characters, with `…` when cut (names quoted in messages).
pub(crate) fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        let t: String = s.chars().take(n).collect();
        format!("{t}…")
    }
}

/// The closest candidate within a distance that scales with the name's length.
pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    if name.len() > 64 {
        return None;
    }
    let limit = (name.chars().count() / 3).max(1) + 1;
    candidates
        .into_iter()
        .filter(|c| c.len() <= 64)
        .map(|c| (edit_distance(name, c), c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_lines_and_characters_from_one() {
        let f = SourceFile::new("x", "ab\nπc d\n");
        assert_eq!(f.line_col(0), (1, 1));
        assert_eq!(f.line_col(3), (2, 1));
        // `d` is after a two-byte character: column counts characters.
        assert_eq!(f.line_col(7), (2, 4));
    }

    #[test]
    fn rendering_shows_location_source_line_caret_and_hint() {
        let f = SourceFile::new("a.dipc", "set plant.thta1 = 1\n");
        let d = f
            .error(Span::new(4, 15), "unknown variable")
            .with_hint("did you mean `theta1`?");
        let out = d.to_string();
        assert!(
            out.starts_with("a.dipc:1:5: error: unknown variable\n"),
            "{out}"
        );
        assert!(out.contains("1 | set plant.thta1 = 1\n"), "{out}");
        assert!(out.contains("  |     ^^^^^^^^^^^\n"), "{out}");
        assert!(out.contains("= hint: did you mean `theta1`?"), "{out}");
    }

    #[test]
    fn long_lines_are_windowed_around_the_span() {
        let line = format!("{}BAD{}", "x".repeat(5000), "y".repeat(5000));
        let f = SourceFile::new("a", line.clone());
        let d = f.error(Span::new(5000, 5003), "here");
        let s = d.snippet.unwrap();
        assert!(s.text.chars().count() < 200);
        let under: String = s.text.chars().skip(s.start).take(s.len).collect();
        assert_eq!(under, "BAD");
        assert_eq!(d.col, 5001);
    }

    #[test]
    fn suggestions_pick_the_nearest_name() {
        assert_eq!(
            did_you_mean("thta1", ["theta0", "theta1", "u"]),
            Some("theta1")
        );
        assert_eq!(did_you_mean("zzzzzz", ["theta0", "u"]), None);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }
}
