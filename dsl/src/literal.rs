//! How the DSL writes a string literal: in double quotes, with `"`, backslash, newline and tab
//! escaped. The formatter writes every string this way, and the parser's messages quote names
//! with it, so both spell a literal as the grammar reads it.

/// `s` as a DSL string literal.
pub fn quoted(s: &str) -> String {
    let mut o = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            '\n' => o.push_str("\\n"),
            '\t' => o.push_str("\\t"),
            c => o.push(c),
        }
    }
    o.push('"');
    o
}
