//! Text → [`ast::Script`]: the pest parser, error recovery and syntax diagnostics.
//!
//! The file is parsed one top-level `item` (a line, or a `variant` block) at a time, so a syntax
//! error costs only its line and the next errors are still reported. Before pest runs, the
//! parenthesis depth of every line is bounded ([`MAX_DEPTH`]): pest's parser is recursive.

use crate::ast::*;
use crate::diag::{truncate, Diagnostic, Diagnostics, SourceFile};
use pest::iterators::Pair;
use pest::Parser;

#[derive(pest_derive::Parser)]
#[grammar = "grammar.pest"]
struct DslParser;

/// Deepest parenthesis nesting accepted in an expression.
pub const MAX_DEPTH: usize = 64;
/// Syntax errors reported before giving up on a file.
const MAX_SYNTAX_ERRORS: usize = 20;

/// Parse one file. All syntax errors found (up to a limit) are returned together.
pub fn parse(file: &SourceFile) -> Result<Script, Diagnostics> {
    let text = file.text.as_str();
    let mut diags = Diagnostics::default();
    check_depth(file, &mut diags);
    if !diags.is_empty() {
        return Err(diags);
    }
    // Literal tokens in the expected sets ("=", "->", keywords) make far better messages.
    pest::set_error_detail(true);
    let mut items = Vec::new();
    let mut pos = 0;
    while pos < text.len() {
        let rest = &text[pos..];
        match DslParser::parse(Rule::item, rest) {
            Ok(mut pairs) => {
                let Some(pair) = pairs.next() else { break };
                let end = pair.as_span().end();
                let mut repeated = Vec::new();
                items.push(item(pair, pos, &mut repeated));
                for (sp, msg) in repeated {
                    diags.push(file.error(sp, msg));
                }
                if end == 0 {
                    break;
                }
                pos += end;
            }
            Err(e) => {
                let at = match e.location {
                    pest::error::InputLocation::Pos(p) => p,
                    pest::error::InputLocation::Span((s, _)) => s,
                };
                diags.push(syntax_error(file, pos, at, &e));
                if diags.len() >= MAX_SYNTAX_ERRORS {
                    break;
                }
                pos = resume_after(text, pos, pos + at);
            }
        }
    }
    if diags.is_empty() {
        Ok(Script { items })
    } else {
        Err(diags)
    }
}

/// Where to continue after an error: the next line, or after the closing `}` of a broken block.
fn resume_after(text: &str, item_start: usize, error_at: usize) -> usize {
    let next_line = |from: usize| {
        text[from.min(text.len())..]
            .find('\n')
            .map(|i| from + i + 1)
            .unwrap_or(text.len())
    };
    let first_line_end = next_line(item_start);
    let head = &text[item_start..first_line_end];
    let opens_block = head.trim_start().starts_with("variant") && !head.contains('}');
    if opens_block {
        let mut p = first_line_end;
        while p < text.len() {
            let n = next_line(p);
            if text[p..n].trim_start().starts_with('}') {
                return n.max(next_line(error_at));
            }
            p = n;
        }
        return text.len();
    }
    next_line(error_at)
}

/// Bound the parenthesis depth of each logical line (strings and comments excluded).
fn check_depth(file: &SourceFile, diags: &mut Diagnostics) {
    let bytes = file.text.as_bytes();
    let (mut depth, mut in_str, mut in_comment) = (0usize, false, false);
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        match c {
            b'\n' => {
                let continued = i > 0 && bytes[i - 1] == b'\\' && !in_comment;
                if !continued {
                    depth = 0;
                }
                in_str = false;
                in_comment = false;
            }
            _ if in_comment => {}
            b'\\' if in_str => i += 1,
            b'"' => in_str = !in_str,
            _ if in_str => {}
            b'#' => in_comment = true,
            b'(' => {
                depth += 1;
                if depth > MAX_DEPTH {
                    diags.push(
                        file.error(
                            Span::new(i, i + 1),
                            format!("expression nests parentheses more than {MAX_DEPTH} deep"),
                        )
                        .with_hint("split the expression or remove redundant parentheses"),
                    );
                    if diags.len() >= MAX_SYNTAX_ERRORS {
                        return;
                    }
                    // Skip the rest of this line.
                    while i < bytes.len() && bytes[i] != b'\n' {
                        i += 1;
                    }
                    continue;
                }
            }
            b')' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
}

fn syntax_error(
    file: &SourceFile,
    base: usize,
    at: usize,
    e: &pest::error::Error<Rule>,
) -> Diagnostic {
    // The `item` rule may match nothing, so pest places the error at the start of the line and
    // lists what may start one; the attempts know how far a statement really got.
    // A misspelt keyword (`sett`) gets no further than its own word: report it as a whole.
    let attempts = e.parse_attempts();
    let first_word = file.text[(base + at).min(file.text.len())..]
        .find(|c: char| !(c.is_alphanumeric() || c == '_'))
        .unwrap_or(0);
    let further = attempts
        .as_ref()
        .filter(|a| a.max_position > at + first_word);
    let at = further.map_or(at, |a| a.max_position);
    let abs = base + at;
    let rest = &file.text[abs.min(file.text.len())..];
    let found = found_token(rest);
    let len = match found {
        Found::Token(t) => t.len(),
        _ => 1,
    };
    let mut words: Vec<String> = Vec::new();
    let mut push = |w: String| {
        if !words.contains(&w) {
            words.push(w);
        }
    };
    match further {
        Some(a) => {
            for cs in a.call_stacks() {
                // Inside a statement, another statement's keyword is never what is missing.
                if let Some(w) = cs.deepest.get_rule().and_then(|r| rule_words(*r)) {
                    if !is_statement_kw(w) {
                        push(w.to_string());
                    }
                }
            }
        }
        None => {
            if let pest::error::ErrorVariant::ParsingError { positives, .. } = &e.variant {
                for r in positives {
                    if let Some(w) = rule_words(*r) {
                        push(w.to_string());
                    }
                }
            }
        }
    }
    if let Some(attempts) = &attempts {
        for t in attempts.expected_tokens() {
            // `ParsingToken` is not exported; its Display is the literal for sensitive tokens.
            if let Some(w) = token_words(&t.to_string()) {
                push(w);
            }
        }
    }
    // Whitespace and identifier characters are never what the user is missing; sign and paren
    // tokens are implied by "a number".
    words.retain(|w| !matches!(w.as_str(), "`\t`" | "` `" | "`_`"));
    if words
        .iter()
        .any(|w| w == "a number" || w.starts_with("a value"))
    {
        words.retain(|w| !matches!(w.as_str(), "`(`" | "`+`" | "`-`"));
    }
    let keywords: Vec<&String> = words.iter().filter(|w| is_statement_kw(w)).collect();
    if keywords.len() > 3 || words.iter().any(|w| w == STATEMENTS) {
        // At the start of a line only a statement or a comment can come: say it once.
        words.clear();
        words.push(STATEMENTS.to_string());
    }
    // `set m."der(h) = 1`: the string runs to the end of the line.
    let line_start = file.text[..abs.min(file.text.len())]
        .rfind('\n')
        .map_or(0, |i| i + 1);
    let unclosed = matches!(found, Found::EndOfLine | Found::EndOfFile)
        && open_quote(&file.text[line_start..abs.min(file.text.len())]);
    if unclosed {
        words.clear();
        words.push("the closing `\"` of the string".into());
    }
    let expected = match words.len() {
        0 => "something else".to_string(),
        1 => words[0].clone(),
        n => format!("{} or {}", words[..n - 1].join(", "), words[n - 1]),
    };
    let found_text = match found {
        Found::Token(t) => format!("`{}`", truncate(t, 40)),
        Found::EndOfLine => "the end of the line".to_string(),
        Found::EndOfFile => "the end of the file".to_string(),
    };
    let mut d = file.error(
        Span::new(abs, abs + len),
        format!("expected {expected}, found {found_text}"),
    );
    if unclosed {
        d = d.with_hint("strings end on the line they start: add the closing `\"`");
    } else if let Some(h) = quote_hint(&file.text, abs)
        .or_else(|| syntax_hint(rest, &words))
        .or_else(|| block_hint(&file.text[..abs.min(file.text.len())], rest))
    {
        d = d.with_hint(h);
    }
    d
}

const STATEMENTS: &str = "a statement (`fmu`, `set`, `connect`, `stimulus`, `at`, `every`, `simulate`, `log`, `metric`, `expect`, `plot`, `variant`, `sweep`, `repeat`, `include`) or a comment";

fn is_statement_kw(w: &str) -> bool {
    matches!(
        w,
        "`include`"
            | "`fmu`"
            | "`set`"
            | "`connect`"
            | "`stimulus`"
            | "`at`"
            | "`every`"
            | "`simulate`"
            | "`log`"
            | "`metric`"
            | "`expect`"
            | "`variant`"
            | "`sweep`"
            | "`repeat`"
            | "`plot`"
    )
}

enum Found<'a> {
    Token(&'a str),
    EndOfLine,
    EndOfFile,
}

fn found_token(rest: &str) -> Found<'_> {
    let Some(c) = rest.chars().next() else {
        return Found::EndOfFile;
    };
    if c == '\n' || c == '\r' {
        return Found::EndOfLine;
    }
    if c.is_alphanumeric() || c == '_' {
        let end = rest
            .char_indices()
            .find(|(_, c)| !(c.is_alphanumeric() || *c == '_'))
            .map(|(i, _)| i)
            .unwrap_or(rest.len());
        Found::Token(&rest[..end])
    } else {
        Found::Token(&rest[..c.len_utf8()])
    }
}

/// Words people write for a statement the language spells differently.
const OTHER_WORDS: [(&str, &str); 8] = [
    (
        "run",
        "`simulate to 10 s step 1 ms` sets the run; `dipc run FILE` runs it",
    ),
    (
        "param",
        "parameters are set with `set instance.variable = value`",
    ),
    (
        "parameter",
        "parameters are set with `set instance.variable = value`",
    ),
    (
        "let",
        "parameters are set with `set instance.variable = value`",
    ),
    (
        "import",
        "other scripts are included with `include \"file.dipc\"`",
    ),
    (
        "assert",
        "checks on metrics are written `expect METRIC < VALUE`",
    ),
    (
        "instance",
        "FMU instances are declared with `fmu NAME = \"file.fmu\"`",
    ),
    ("sim", "did you mean `simulate`?"),
];

/// Whether a line (up to a point) leaves a string open: an odd number of unescaped `"` before
/// any comment.
fn open_quote(line: &str) -> bool {
    let mut open = false;
    let mut chars = line.chars();
    while let Some(c) = chars.next() {
        match c {
            '\\' if open => {
                chars.next();
            }
            '"' => open = !open,
            '#' if !open => return false,
            _ => {}
        }
    }
    open
}

/// `m.der(h)`: a variable name that the unquoted form cannot hold stops parsing at `at`, right
/// after `m.der`; the hint writes the whole name quoted, `m."der(h)"`. The name runs to the next
/// space, `,`, `=` or unmatched `)` outside brackets (`x[1,2]` keeps its comma).
fn quote_hint(text: &str, at: usize) -> Option<String> {
    let at = at.min(text.len());
    if text[at..].starts_with(":=") {
        return None;
    }
    let before = &text[..at];
    let path_char = |c: char| c.is_ascii_alphanumeric() || "_.[]*?".contains(c);
    let start = before
        .char_indices()
        .rev()
        .find(|&(_, c)| !path_char(c))
        .map_or(0, |(i, c)| i + c.len_utf8());
    let (instance, head) = before[start..].split_once('.')?;
    let mut first = instance.chars();
    if !first
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        || !first.all(|c| c.is_ascii_alphanumeric() || c == '_')
    {
        return None;
    }
    // `m.x[1,2]` stops at the comma, inside the bracket the head opened.
    let mut depth = head.chars().fold(0usize, |d, c| match c {
        '(' | '[' => d + 1,
        ')' | ']' => d.saturating_sub(1),
        _ => d,
    });
    let mut end = at;
    for (i, c) in text[at..].char_indices() {
        match c {
            '(' | '[' => depth += 1,
            ')' | ']' if depth > 0 => depth -= 1,
            _ if c == '\n' || c == '\r' => break,
            ')' | ']' | '"' | '#' | ';' | '{' | '}' => break,
            _ if depth == 0 && (c.is_whitespace() || c == ',' || c == '=') => break,
            _ => {}
        }
        end = at + i + c.len_utf8();
    }
    if end == at {
        return None;
    }
    let name = format!("{head}{}", &text[at..end]);
    Some(format!(
        "a variable name with other characters is written in quotes: `{instance}.{}`",
        crate::literal::quoted(&name)
    ))
}

/// Whether `name` can be written without quotes after `instance.`: the whole of it is what the
/// grammar's `var_name` (exact names) or `var_glob` (patterns: `log`, `connect`, `plot`) reads.
pub fn is_plain_name(name: &str, pattern: bool) -> bool {
    let rule = if pattern {
        Rule::var_glob
    } else {
        Rule::var_name
    };
    DslParser::parse(rule, name)
        .ok()
        .and_then(|mut p| p.next())
        .is_some_and(|p| p.as_str().len() == name.len())
}

fn syntax_hint(rest: &str, words: &[String]) -> Option<String> {
    if words.iter().any(|w| w == STATEMENTS) {
        let word = rest
            .split(|c: char| !(c.is_alphanumeric() || c == '_'))
            .next()
            .unwrap_or("");
        if let Some((_, h)) = OTHER_WORDS.iter().find(|(w, _)| *w == word) {
            return Some(h.to_string());
        }
    }
    if rest.starts_with(":=") && words.iter().any(|w| w == "`=`") {
        return Some("values are given with `=`: `set plant.m0 = 1 kg`".into());
    }
    if rest.starts_with('=') && words.iter().any(|w| w == "a number") {
        return Some(
            "arguments are written `name value`, without `=`: `pulse(amplitude 5 N, period 40 s)`"
                .into(),
        );
    }
    if rest.starts_with('"') && !rest.lines().next().unwrap_or("")[1..].contains('"') {
        return Some("strings end on the line they start: add the closing `\"`".into());
    }
    if words.iter().any(|w| w == "`->`") && rest.starts_with('=') {
        return Some("connections are written `connect a.y -> b.u`".into());
    }
    if words.iter().any(|w| w.starts_with("`instance.variable`")) {
        return Some("variables are named `instance.variable`, e.g. `plant.theta1`".into());
    }
    None
}

/// Hints that need what came before the error (`before`, the text up to it): a range written
/// with `to` in a `sweep`/`repeat`, a statement other than `set` inside a `variant { … }`.
fn block_hint(before: &str, rest: &str) -> Option<String> {
    let word = rest
        .split(|c: char| !(c.is_alphanumeric() || c == '_'))
        .next()
        .unwrap_or("");
    let line = before.rsplit('\n').next().unwrap_or("").trim_start();
    if word == "to" && (line.starts_with("sweep") || line.starts_with("repeat")) {
        return Some(
            "ranges are written `A .. B`: `sweep plant.theta1_start in 1 deg .. 10 deg step 1 deg`"
                .into(),
        );
    }
    // Inside an open `variant … {` block (no `}` since its `{`)?
    let open = before.rfind("variant").filter(|&v| {
        let block = &before[v..];
        block.contains('{') && !block.contains('}')
    });
    if open.is_some() && is_statement_kw(&format!("`{word}`")) && word != "set" {
        return Some(format!(
            "only `set` statements go inside a `variant {{ … }}`: put `{word}` on its own line \
             outside the block"
        ));
    }
    None
}

fn rule_words(r: Rule) -> Option<&'static str> {
    Some(match r {
        Rule::EOI => "the end of the line",
        Rule::item => STATEMENTS,
        Rule::ident | Rule::enum_item => "a name",
        Rule::var_ref | Rule::var_name => "`instance.variable`",
        Rule::pattern | Rule::var_glob => "`instance.variable` (wildcards `*` `?` allowed)",
        Rule::number | Rule::expr | Rule::term | Rule::factor | Rule::quantity | Rule::pi => {
            "a number"
        }
        Rule::paren => "`(`",
        Rule::sign => "a sign",
        Rule::integer => "an integer",
        Rule::unit => "a unit",
        Rule::add_op | Rule::mul_op => "an operator",
        Rule::string => "a quoted string",
        Rule::quoted_var => "a quoted name such as `\"der(h)\"`",
        Rule::value => "a value (number with unit, `true`/`false`, string or enumeration item)",
        Rule::boolean => "`true` or `false`",
        Rule::arrow => "`->`",
        Rule::assign_op => "`=` or `+=`",
        Rule::cmp_op => "a comparison (`<`, `<=`, `>`, `>=`)",
        Rule::call => "a call such as `pulse(amplitude 5 N, period 40 s)`",
        Rule::named_arg | Rule::named_word => "an argument `name value`",
        Rule::noise_spec => "`noise`",
        Rule::gain_opt => "`gain`",
        Rule::offset_opt => "`offset`",
        Rule::noise_std => "`std`",
        Rule::noise_snr => "`snr`",
        Rule::range => "a range `a .. b step s`",
        Rule::list => "a list `[a, b, ...]`",
        Rule::sweep_axis => "`instance.variable in ...`",
        Rule::sweep_vars => "`(instance.variable, ...)`",
        Rule::tuple_list => "a list of tuples `[(a, b), ...]`",
        Rule::sim_from => "`from`",
        Rule::sim_to => "`to`",
        Rule::sim_step => "`step`",
        Rule::sim_using => "`using`",
        Rule::sim_tolerance => "`tolerance`",
        Rule::all_inputs => "`instance.*`",
        Rule::log_file => "`to`",
        Rule::log_every => "`every`",
        Rule::log_none => "`none`",
        Rule::expect_for | Rule::plot_for => "`for`",
        Rule::aggregate | Rule::agg_fn => "`mean(metric)`, `max`, `min` or `fraction`",
        Rule::run_sel | Rule::label_sel | Rule::label_key => {
            "a run selector (a variant, `var=value` of a sweep or a quoted run name)"
        }
        Rule::set_stmt => "`set`",
        Rule::block_body => "`set`",
        _ => return None,
    })
}

/// Literal tokens from pest's detailed attempts: punctuation and keywords, in backticks.
fn token_words(token: &str) -> Option<String> {
    match token {
        "#" | "\\" | "." | "e" | "E" | "%" | "\"" | "BUILTIN_RULE" => None,
        t if t.contains("..") && t.chars().count() == 4 => None,
        t if t.chars().all(|c| c.is_ascii_digit()) => None,
        "\n" | "\r" | "\r\n" => Some("the end of the line".into()),
        // Unit-terminating words are tried by a negative lookahead; they are not expectations.
        "pi" | "true" | "false" => None,
        t => Some(format!("`{t}`")),
    }
}

// ---- pest pairs → AST ----------------------------------------------------------------------

fn span(p: &Pair<'_, Rule>, base: usize) -> Span {
    let s = p.as_span();
    Span::new(base + s.start(), base + s.end())
}

fn ident(p: Pair<'_, Rule>, base: usize) -> Ident {
    Spanned {
        span: span(&p, base),
        node: p.as_str().to_string(),
    }
}

/// `repeated` collects the options a statement gives twice (`simulate … step 1 ms step 2 ms`),
/// which the grammar accepts in any order.
fn item(p: Pair<'_, Rule>, base: usize, repeated: &mut Vec<(Span, String)>) -> Item {
    let mut stmt = None;
    let mut comment = None;
    for c in p.into_inner() {
        match c.as_rule() {
            Rule::comment => comment = Some(c.as_str().trim_end().to_string()),
            Rule::EOI => {}
            _ => {
                stmt = Some(Spanned {
                    span: span(&c, base),
                    node: statement(c, base, repeated),
                })
            }
        }
    }
    match (stmt, comment) {
        (Some(stmt), comment) => Item::Stmt { stmt, comment },
        (None, Some(c)) => Item::Comment(c),
        (None, None) => Item::Blank,
    }
}

fn string(p: Pair<'_, Rule>, base: usize) -> Spanned<String> {
    let sp = span(&p, base);
    let body = p.into_inner().next().map(|b| b.as_str()).unwrap_or("");
    let mut out = String::with_capacity(body.len());
    let mut chars = body.chars();
    while let Some(c) = chars.next() {
        if c == '\\' {
            match chars.next() {
                Some('n') => out.push('\n'),
                Some('t') => out.push('\t'),
                Some(o) => out.push(o),
                None => {}
            }
        } else {
            out.push(c);
        }
    }
    Spanned {
        node: out,
        span: sp,
    }
}

/// `instance.variable`, `instance."any name"` (unescaped) or `instance.*` (`all_inputs`).
fn var_path(p: Pair<'_, Rule>, base: usize) -> VarPath {
    let sp = span(&p, base);
    let mut inner = p.into_inner();
    let instance = ident(inner.next().expect("grammar: instance"), base);
    let variable = match inner.next() {
        Some(v) if v.as_rule() == Rule::quoted_var => string(v, base),
        Some(v) => ident(v, base),
        // `all_inputs`: the `*` is a literal of the rule.
        None => Spanned {
            node: "*".into(),
            span: Span::new(sp.end - 1, sp.end),
        },
    };
    VarPath {
        instance,
        variable,
        span: sp,
    }
}

fn uint(p: Pair<'_, Rule>, base: usize) -> Spanned<u64> {
    // Out-of-range integers saturate to u64::MAX; the checker (`Checker::uint`) re-reads the
    // source text and reports those that did not fit, and values that do not fit their use.
    Spanned {
        span: span(&p, base),
        node: p.as_str().parse().unwrap_or(u64::MAX),
    }
}

fn quantity(p: Pair<'_, Rule>, base: usize) -> Quantity {
    let sp = span(&p, base);
    let mut inner = p.into_inner();
    let e = expr(inner.next().expect("grammar: expr"), base);
    let unit = inner.next().map(|u| ident(u, base));
    Quantity {
        expr: e,
        unit,
        span: sp,
    }
}

fn expr(p: Pair<'_, Rule>, base: usize) -> Expr {
    let sp = span(&p, base);
    let mut inner = p.into_inner();
    let first = term(inner.next().expect("grammar: term"), base);
    let mut rest = Vec::new();
    while let Some(op) = inner.next() {
        let op = if op.as_str() == "+" {
            AddOp::Add
        } else {
            AddOp::Sub
        };
        let t = term(inner.next().expect("grammar: term after op"), base);
        rest.push((op, t));
    }
    Expr {
        first,
        rest,
        span: sp,
    }
}

fn term(p: Pair<'_, Rule>, base: usize) -> Term {
    let mut inner = p.into_inner();
    let first = factor(inner.next().expect("grammar: factor"), base);
    let mut rest = Vec::new();
    while let Some(op) = inner.next() {
        let op = if op.as_str() == "*" {
            MulOp::Mul
        } else {
            MulOp::Div
        };
        rest.push((op, factor(inner.next().expect("grammar: factor"), base)));
    }
    Term { first, rest }
}

fn factor(p: Pair<'_, Rule>, base: usize) -> Factor {
    let mut signs = Vec::new();
    let mut atom = Atom::Pi;
    for c in p.into_inner() {
        match c.as_rule() {
            Rule::sign => signs.push(c.as_str() == "-"),
            Rule::number => {
                let text = c.as_str().to_string();
                atom = Atom::Number(text.parse().unwrap_or(f64::NAN), text);
            }
            Rule::pi => atom = Atom::Pi,
            Rule::paren => {
                let e = c.into_inner().next().expect("grammar: paren expr");
                atom = Atom::Paren(Box::new(expr(e, base)));
            }
            _ => {}
        }
    }
    Factor { signs, atom }
}

fn value(p: Pair<'_, Rule>, base: usize) -> Value {
    let c = p.into_inner().next().expect("grammar: value");
    match c.as_rule() {
        Rule::quantity => Value::Quantity(quantity(c, base)),
        Rule::boolean => Value::Bool(Spanned {
            span: span(&c, base),
            node: c.as_str() == "true",
        }),
        Rule::string => Value::Str(string(c, base)),
        _ => Value::Enum(ident(c, base)),
    }
}

fn assign_op(p: &Pair<'_, Rule>) -> AssignOp {
    if p.as_str() == "+=" {
        AssignOp::Add
    } else {
        AssignOp::Set
    }
}

fn call(p: Pair<'_, Rule>, base: usize) -> Call {
    let sp = span(&p, base);
    let mut inner = p.into_inner();
    let name = ident(inner.next().expect("grammar: call name"), base);
    let args = inner
        .map(|a| match a.as_rule() {
            Rule::named_arg => {
                let mut i = a.into_inner();
                let key = ident(i.next().expect("grammar: key"), base);
                let value = quantity(i.next().expect("grammar: arg value"), base);
                CallArg::Named { key, value }
            }
            Rule::named_word => {
                let mut i = a.into_inner();
                let key = ident(i.next().expect("grammar: key"), base);
                let w = i.next().expect("grammar: word");
                let value = match w.as_rule() {
                    Rule::string => Value::Str(string(w, base)),
                    _ => Value::Enum(ident(w, base)),
                };
                CallArg::Word { key, value }
            }
            Rule::string => CallArg::Str(string(a, base)),
            _ => CallArg::Var(var_path(a, base)),
        })
        .collect();
    Call {
        name,
        args,
        span: sp,
    }
}

/// Children of a statement without its leading keyword token(s).
fn meaningful<'i>(p: Pair<'i, Rule>) -> impl Iterator<Item = Pair<'i, Rule>> {
    p.into_inner().filter(|c| {
        !matches!(
            c.as_rule(),
            Rule::kw_include
                | Rule::kw_fmu
                | Rule::kw_set
                | Rule::kw_connect
                | Rule::kw_with
                | Rule::kw_noise
                | Rule::kw_std
                | Rule::kw_snr
                | Rule::kw_power
                | Rule::kw_seed
                | Rule::kw_gain
                | Rule::kw_offset
                | Rule::kw_stimulus
                | Rule::kw_at
                | Rule::kw_every
                | Rule::kw_from
                | Rule::kw_to
                | Rule::kw_step
                | Rule::kw_using
                | Rule::kw_tolerance
                | Rule::kw_simulate
                | Rule::kw_log
                | Rule::kw_metric
                | Rule::kw_expect
                | Rule::kw_for
                | Rule::kw_variant
                | Rule::kw_sweep
                | Rule::kw_in
                | Rule::kw_repeat
                | Rule::kw_seeds
                | Rule::kw_plot
                | Rule::arrow
        )
    })
}

fn set_stmt(p: Pair<'_, Rule>, base: usize) -> SetStmt {
    let mut i = meaningful(p);
    let target = var_path(i.next().expect("grammar: set target"), base);
    let v = value(i.next().expect("grammar: set value"), base);
    SetStmt { target, value: v }
}

fn statement(p: Pair<'_, Rule>, base: usize, repeated: &mut Vec<(Span, String)>) -> Stmt {
    let rule = p.as_rule();
    match rule {
        Rule::include_stmt => {
            let s = meaningful(p).next().expect("grammar: include path");
            Stmt::Include {
                path: string(s, base),
            }
        }
        Rule::fmu_stmt => {
            let mut i = meaningful(p);
            let name = ident(i.next().expect("grammar: fmu name"), base);
            let path = string(i.next().expect("grammar: fmu path"), base);
            Stmt::Fmu { name, path }
        }
        Rule::set_stmt => Stmt::Set(set_stmt(p, base)),
        Rule::connect_stmt => {
            let mut i = meaningful(p);
            let from = var_path(i.next().expect("grammar: from"), base);
            let to = var_path(i.next().expect("grammar: to"), base);
            let options = i.map(|o| conn_option(o, base)).collect();
            Stmt::Connect { from, to, options }
        }
        Rule::stimulus_stmt => {
            let mut i = meaningful(p);
            let t = i.next().expect("grammar: target");
            let all_inputs = t.as_rule() == Rule::all_inputs;
            let target = var_path(t, base);
            let op = assign_op(&i.next().expect("grammar: op"));
            let signal = call(i.next().expect("grammar: signal"), base);
            Stmt::Stimulus {
                target,
                all_inputs,
                op,
                signal,
            }
        }
        Rule::at_stmt => {
            let mut times = Vec::new();
            let mut target = None;
            let mut op = AssignOp::Set;
            let mut val = None;
            for c in meaningful(p) {
                match c.as_rule() {
                    Rule::quantity if target.is_none() => times.push(quantity(c, base)),
                    Rule::value => val = Some(value(c, base)),
                    Rule::var_ref => target = Some(var_path(c, base)),
                    Rule::assign_op => op = assign_op(&c),
                    _ => {}
                }
            }
            Stmt::At {
                times,
                target: target.expect("grammar: at target"),
                op,
                value: val.expect("grammar: at value"),
            }
        }
        Rule::every_stmt => {
            let mut qs = Vec::new();
            let mut target = None;
            let mut op = AssignOp::Set;
            let mut val = None;
            let mut has_from = false;
            for c in p.into_inner() {
                match c.as_rule() {
                    Rule::kw_from => has_from = true,
                    Rule::quantity if target.is_none() => qs.push(quantity(c, base)),
                    Rule::value => val = Some(value(c, base)),
                    Rule::var_ref => target = Some(var_path(c, base)),
                    Rule::assign_op => op = assign_op(&c),
                    _ => {}
                }
            }
            let mut qs = qs.into_iter();
            let period = qs.next().expect("grammar: period");
            let from = if has_from { qs.next() } else { None };
            Stmt::Every {
                period,
                from,
                target: target.expect("grammar: every target"),
                op,
                value: val.expect("grammar: every value"),
            }
        }
        Rule::simulate_stmt => {
            let (mut from, mut to, mut step, mut tolerance, mut using) =
                (None, None, None, None, None);
            for c in meaningful(p) {
                let r = c.as_rule();
                let clause = span(&c, base);
                let inner = meaningful(c).next().expect("grammar: simulate clause");
                let twice = match r {
                    Rule::sim_from => from.replace(quantity(inner, base)).is_some(),
                    Rule::sim_to => to.replace(quantity(inner, base)).is_some(),
                    Rule::sim_step => step.replace(quantity(inner, base)).is_some(),
                    Rule::sim_tolerance => tolerance.replace(quantity(inner, base)).is_some(),
                    _ => using.replace(ident(inner, base)).is_some(),
                };
                if twice {
                    let word = match r {
                        Rule::sim_step => "step",
                        Rule::sim_tolerance => "tolerance",
                        _ => "using",
                    };
                    repeated.push((clause, format!("`simulate` gives `{word}` twice")));
                }
            }
            Stmt::Simulate {
                from,
                to: to.expect("grammar: simulate to"),
                step,
                tolerance,
                using,
            }
        }
        Rule::log_stmt => {
            let (mut file, mut patterns, mut every) = (None, Vec::new(), None);
            let mut none = None;
            for c in meaningful(p) {
                match c.as_rule() {
                    Rule::log_none => none = Some(span(&c, base)),
                    Rule::log_file => {
                        file = Some(string(meaningful(c).next().expect("grammar: file"), base))
                    }
                    Rule::log_every => {
                        every = Some(uint(meaningful(c).next().expect("grammar: n"), base))
                    }
                    _ => patterns.push(var_path(c, base)),
                }
            }
            Stmt::Log {
                none,
                file,
                patterns,
                every,
            }
        }
        Rule::metric_stmt => {
            let mut i = meaningful(p);
            let name = ident(i.next().expect("grammar: metric name"), base);
            let c = call(i.next().expect("grammar: metric call"), base);
            Stmt::Metric { name, call: c }
        }
        Rule::expect_stmt => {
            let mut i = meaningful(p);
            let s = i.next().expect("grammar: expect subject");
            let subject = match s.as_rule() {
                Rule::call => ExpectSubject::Call(call(s, base)),
                Rule::aggregate => {
                    let mut a = meaningful(s);
                    let function = ident(a.next().expect("grammar: aggregate function"), base);
                    let metric = ident(a.next().expect("grammar: aggregate metric"), base);
                    ExpectSubject::Aggregate { function, metric }
                }
                _ => ExpectSubject::Metric(ident(s, base)),
            };
            let opp = i.next().expect("grammar: cmp");
            let op = Spanned {
                span: span(&opp, base),
                node: match opp.as_str() {
                    "<" => CmpOp::Lt,
                    "<=" => CmpOp::Le,
                    ">" => CmpOp::Gt,
                    _ => CmpOp::Ge,
                },
            };
            let v = quantity(i.next().expect("grammar: expect value"), base);
            let runs = i.next().map(|f| run_sels(f, base)).unwrap_or_default();
            Stmt::Expect {
                subject,
                op,
                value: v,
                runs,
            }
        }
        Rule::variant_stmt => {
            let mut i = meaningful(p);
            let name = ident(i.next().expect("grammar: variant name"), base);
            let body_pair = i.next().expect("grammar: block");
            let body = body_pair
                .into_inner()
                .map(|c| match c.as_rule() {
                    Rule::comment => BlockItem::Comment(c.as_str().trim_end().to_string()),
                    _ => BlockItem::Set(Spanned {
                        span: span(&c, base),
                        node: set_stmt(c, base),
                    }),
                })
                .collect();
            Stmt::Variant { name, body }
        }
        Rule::sweep_stmt => {
            let axes = meaningful(p)
                .map(|a| {
                    let mut i = meaningful(a);
                    let first = i.next().expect("grammar: axis target");
                    let (target, tied) = if first.as_rule() == Rule::sweep_vars {
                        let mut vars = meaningful(first).map(|v| var_path(v, base));
                        let target = vars.next().expect("grammar: tied target");
                        (target, vars.collect())
                    } else {
                        (var_path(first, base), Vec::new())
                    };
                    let v = i.next().expect("grammar: axis values");
                    let values = if v.as_rule() == Rule::tuple_list {
                        SweepValues::Tuples(
                            v.into_inner()
                                .map(|t| Spanned {
                                    span: span(&t, base),
                                    node: t.into_inner().map(|x| value(x, base)).collect(),
                                })
                                .collect(),
                        )
                    } else if v.as_rule() == Rule::range {
                        let mut q = meaningful(v).map(|q| quantity(q, base));
                        SweepValues::Range {
                            from: q.next().expect("grammar: from"),
                            to: q.next().expect("grammar: to"),
                            step: q.next().expect("grammar: step"),
                        }
                    } else {
                        SweepValues::List(v.into_inner().map(|x| value(x, base)).collect())
                    };
                    SweepAxis {
                        target,
                        tied,
                        values,
                    }
                })
                .collect();
            Stmt::Sweep { axes }
        }
        Rule::repeat_stmt => {
            let mut i = meaningful(p);
            let first = uint(i.next().expect("grammar: first seed"), base);
            let last = uint(i.next().expect("grammar: last seed"), base);
            Stmt::Repeat { first, last }
        }
        Rule::plot_stmt => {
            let mut title = None;
            let mut signals = Vec::new();
            let mut runs = Vec::new();
            for c in meaningful(p) {
                match c.as_rule() {
                    Rule::string => title = Some(string(c, base)),
                    Rule::plot_for => runs = run_sels(c, base),
                    _ => signals.push(var_path(c, base)),
                }
            }
            Stmt::Plot {
                title: title.expect("grammar: plot title"),
                signals,
                runs,
            }
        }
        other => unreachable!("grammar: unexpected statement rule {other:?}"),
    }
}

/// The selectors of a `for` clause (`expect_for`, `plot_for`).
fn run_sels(p: Pair<'_, Rule>, base: usize) -> Vec<RunSel> {
    meaningful(p)
        .map(|sel| {
            let c = sel.into_inner().next().expect("grammar: run selector");
            match c.as_rule() {
                Rule::string => RunSel::Name(string(c, base)),
                Rule::label_sel => {
                    let mut i = c.into_inner();
                    let k = i.next().expect("grammar: label key");
                    let key = if k.as_rule() == Rule::label_key {
                        // `"p 1"` or `m."p 1"`: the key as the labels write it, `m.p 1`.
                        let sp = span(&k, base);
                        let mut parts = k.into_inner();
                        let first = parts.next().expect("grammar: label key part");
                        let node = match parts.next() {
                            Some(q) => format!("{}.{}", first.as_str(), string(q, base).node),
                            None => string(first, base).node,
                        };
                        Spanned { node, span: sp }
                    } else {
                        ident(k, base)
                    };
                    let v = i.next().expect("grammar: label value");
                    RunSel::Label {
                        key,
                        value: Spanned {
                            span: span(&v, base),
                            node: v.as_str().to_string(),
                        },
                    }
                }
                _ => RunSel::Variant(ident(c, base)),
            }
        })
        .collect()
}

fn conn_option(p: Pair<'_, Rule>, base: usize) -> ConnOption {
    let sp = span(&p, base);
    match p.as_rule() {
        Rule::noise_spec => {
            let mut level = None;
            let mut seed = None;
            for c in meaningful(p) {
                match c.as_rule() {
                    Rule::integer => seed = Some(uint(c, base)),
                    r => level = Some((r, c)),
                }
            }
            let (r, c) = level.expect("grammar: noise level");
            let mut q = meaningful(c).map(|q| quantity(q, base));
            if r == Rule::noise_std {
                ConnOption::NoiseStd {
                    std: q.next().expect("grammar: std"),
                    seed,
                    span: sp,
                }
            } else {
                ConnOption::NoiseSnr {
                    snr: q.next().expect("grammar: snr"),
                    power: q.next().expect("grammar: power"),
                    seed,
                    span: sp,
                }
            }
        }
        Rule::gain_opt => {
            ConnOption::Gain(quantity(meaningful(p).next().expect("grammar: gain"), base))
        }
        _ => ConnOption::Offset(quantity(
            meaningful(p).next().expect("grammar: offset"),
            base,
        )),
    }
}
