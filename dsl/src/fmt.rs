//! Canonical pretty-printing of a parsed file (`dipc fmt`): one statement per line, single spaces,
//! comma-separated arguments, comments kept, runs of blank lines collapsed to one.

use crate::ast::*;
use std::fmt::Write;

pub fn script(s: &Script) -> String {
    let mut out = String::new();
    let mut pending_blank = false;
    for item in &s.items {
        match item {
            Item::Blank => pending_blank = !out.is_empty(),
            Item::Comment(c) => {
                flush_blank(&mut out, &mut pending_blank);
                out.push_str(c.trim_end());
                out.push('\n');
            }
            Item::Stmt { stmt, comment } => {
                flush_blank(&mut out, &mut pending_blank);
                let text = statement(&stmt.node);
                out.push_str(&text);
                if let Some(c) = comment {
                    // A trailing comment after a multi-line block goes after its closing brace.
                    out.push_str("  ");
                    out.push_str(c.trim_end());
                }
                out.push('\n');
            }
        }
    }
    out
}

fn flush_blank(out: &mut String, pending: &mut bool) {
    if *pending {
        out.push('\n');
        *pending = false;
    }
}

fn statement(s: &Stmt) -> String {
    let mut o = String::new();
    match s {
        Stmt::Include { path } => {
            let _ = write!(o, "include {}", string(&path.node));
        }
        Stmt::Fmu { name, path } => {
            let _ = write!(o, "fmu {} = {}", name.node, string(&path.node));
        }
        Stmt::Set(set) => o.push_str(&set_stmt(set)),
        Stmt::Connect { from, to, options } => {
            let _ = write!(o, "connect {} -> {}", pattern(from), pattern(to));
            if !options.is_empty() {
                let opts: Vec<String> = options.iter().map(conn_option).collect();
                let _ = write!(o, " with {}", opts.join(", "));
            }
        }
        Stmt::Stimulus {
            target,
            all_inputs,
            op,
            signal,
        } => {
            let target = if *all_inputs {
                format!("{}.*", target.instance.node)
            } else {
                path(target)
            };
            let _ = write!(o, "stimulus {target} {} {}", assign(*op), call(signal));
        }
        Stmt::At {
            times,
            target,
            op,
            value,
        } => {
            let ts: Vec<String> = times.iter().map(quantity).collect();
            let _ = write!(
                o,
                "at {}: {} {} {}",
                ts.join(", "),
                path(target),
                assign(*op),
                self::value(value)
            );
        }
        Stmt::Every {
            period,
            from,
            target,
            op,
            value,
        } => {
            let _ = write!(o, "every {}", quantity(period));
            if let Some(f) = from {
                let _ = write!(o, " from {}", quantity(f));
            }
            let _ = write!(
                o,
                ": {} {} {}",
                path(target),
                assign(*op),
                self::value(value)
            );
        }
        Stmt::Simulate {
            from,
            to,
            step,
            tolerance,
            using,
        } => {
            o.push_str("simulate");
            if let Some(f) = from {
                let _ = write!(o, " from {}", quantity(f));
            }
            let _ = write!(o, " to {}", quantity(to));
            if let Some(s) = step {
                let _ = write!(o, " step {}", quantity(s));
            }
            if let Some(t) = tolerance {
                let _ = write!(o, " tolerance {}", quantity(t));
            }
            if let Some(u) = using {
                let _ = write!(o, " using {}", u.node);
            }
        }
        Stmt::Log {
            none,
            file,
            patterns,
            every,
        } => {
            o.push_str("log");
            if none.is_some() {
                o.push_str(" none");
            }
            if let Some(f) = file {
                let _ = write!(o, " to {}", string(&f.node));
            }
            for p in patterns {
                let _ = write!(o, " {}", pattern(p));
            }
            if let Some(n) = every {
                let _ = write!(o, " every {}", n.node);
            }
        }
        Stmt::Metric { name, call: c } => {
            let _ = write!(o, "metric {} = {}", name.node, call(c));
        }
        Stmt::Expect {
            subject,
            op,
            value,
            runs,
        } => {
            let subj = match subject {
                ExpectSubject::Metric(m) => m.node.clone(),
                ExpectSubject::Call(c) => call(c),
                ExpectSubject::Aggregate { function, metric } => {
                    format!("{}({})", function.node, metric.node)
                }
            };
            let _ = write!(o, "expect {subj} {} {}", op.node.symbol(), quantity(value));
            o.push_str(&for_clause(runs));
        }
        Stmt::Variant { name, body } => {
            let one_line = body.len() == 1 && matches!(body[0], BlockItem::Set(_));
            if one_line {
                if let BlockItem::Set(s) = &body[0] {
                    let _ = write!(o, "variant {} {{ {} }}", name.node, set_stmt(&s.node));
                }
            } else {
                let _ = writeln!(o, "variant {} {{", name.node);
                for b in body {
                    match b {
                        BlockItem::Comment(c) => {
                            let _ = writeln!(o, "    {}", c.trim_end());
                        }
                        BlockItem::Set(s) => {
                            let _ = writeln!(o, "    {}", set_stmt(&s.node));
                        }
                    }
                }
                o.push('}');
            }
        }
        Stmt::Sweep { axes } => {
            let a: Vec<String> = axes
                .iter()
                .map(|a| {
                    let vals = match &a.values {
                        SweepValues::Range { from, to, step } => format!(
                            "{} .. {} step {}",
                            quantity(from),
                            quantity(to),
                            quantity(step)
                        ),
                        SweepValues::List(l) => {
                            let v: Vec<String> = l.iter().map(value).collect();
                            format!("[{}]", v.join(", "))
                        }
                        SweepValues::Tuples(l) => {
                            let v: Vec<String> = l
                                .iter()
                                .map(|t| {
                                    let x: Vec<String> = t.node.iter().map(value).collect();
                                    format!("({})", x.join(", "))
                                })
                                .collect();
                            format!("[{}]", v.join(", "))
                        }
                    };
                    if a.tied.is_empty() {
                        format!("{} in {vals}", path(&a.target))
                    } else {
                        let vars: Vec<String> = std::iter::once(&a.target)
                            .chain(&a.tied)
                            .map(path)
                            .collect();
                        format!("({}) in {vals}", vars.join(", "))
                    }
                })
                .collect();
            let _ = write!(o, "sweep {}", a.join(", "));
        }
        Stmt::Repeat { first, last } => {
            let _ = write!(o, "repeat seeds {} .. {}", first.node, last.node);
        }
        Stmt::Plot {
            title,
            signals,
            runs,
        } => {
            let sigs: Vec<String> = signals.iter().map(pattern).collect();
            let _ = write!(o, "plot {} {}", string(&title.node), sigs.join(", "));
            o.push_str(&for_clause(runs));
        }
    }
    o
}

/// ` for A, alpha1=9, "run"` (empty without selectors).
fn for_clause(runs: &[RunSel]) -> String {
    if runs.is_empty() {
        return String::new();
    }
    let sels: Vec<String> = runs
        .iter()
        .map(|r| match r {
            RunSel::Variant(v) => v.node.clone(),
            RunSel::Label { key, value } if crate::parse::is_plain_name(&key.node, false) => {
                format!("{}={}", key.node, value.node)
            }
            RunSel::Label { key, value } => format!("{}={}", string(&key.node), value.node),
            RunSel::Name(n) => string(&n.node),
        })
        .collect();
    format!(" for {}", sels.join(", "))
}

fn set_stmt(s: &SetStmt) -> String {
    format!("set {} = {}", path(&s.target), value(&s.value))
}

fn assign(op: AssignOp) -> &'static str {
    match op {
        AssignOp::Set => "=",
        AssignOp::Add => "+=",
    }
}

/// An exact `instance.variable` (`set`, stimuli, events, metrics, sweeps).
fn path(p: &VarPath) -> String {
    format!("{}.{}", p.instance.node, variable(&p.variable.node, false))
}

/// `instance.pattern` where patterns are read (`connect`, `log`, `plot`).
fn pattern(p: &VarPath) -> String {
    format!("{}.{}", p.instance.node, variable(&p.variable.node, true))
}

/// The variable part of `instance.variable` as a script writes it: as it is when the unquoted
/// grammar reads it whole (`theta1`, `a.b[1]`; in a `pattern`, also `theta*`), else quoted with
/// the escapes of strings (`"der(h)"`, `"a b"`).
pub fn variable(name: &str, pattern: bool) -> String {
    if crate::parse::is_plain_name(name, pattern) {
        name.to_string()
    } else {
        string(name)
    }
}

pub use crate::literal::quoted;
use crate::literal::quoted as string;

fn conn_option(c: &ConnOption) -> String {
    let seed = |s: &Option<Spanned<u64>>| match s {
        Some(s) => format!(" seed {}", s.node),
        None => String::new(),
    };
    match c {
        ConnOption::NoiseStd { std, seed: s, .. } => {
            format!("noise std {}{}", quantity(std), seed(s))
        }
        ConnOption::NoiseSnr {
            snr,
            power,
            seed: s,
            ..
        } => format!(
            "noise snr {} power {}{}",
            quantity(snr),
            quantity(power),
            seed(s)
        ),
        ConnOption::Gain(q) => format!("gain {}", quantity(q)),
        ConnOption::Offset(q) => format!("offset {}", quantity(q)),
    }
}

fn call(c: &Call) -> String {
    let args: Vec<String> = c
        .args
        .iter()
        .map(|a| match a {
            CallArg::Named { key, value } => format!("{} {}", key.node, quantity(value)),
            CallArg::Word { key, value: v } => format!("{} {}", key.node, value(v)),
            CallArg::Var(v) => path(v),
            CallArg::Str(s) => string(&s.node),
        })
        .collect();
    format!("{}({})", c.name.node, args.join(", "))
}

fn value(v: &Value) -> String {
    match v {
        Value::Quantity(q) => quantity(q),
        Value::Bool(b) => b.node.to_string(),
        Value::Str(s) => string(&s.node),
        Value::Enum(e) => e.node.clone(),
    }
}

fn quantity(q: &Quantity) -> String {
    let mut o = String::new();
    expr(&q.expr, &mut o);
    if let Some(u) = &q.unit {
        o.push(' ');
        o.push_str(&u.node);
    }
    o
}

fn expr(e: &Expr, o: &mut String) {
    term(&e.first, o);
    for (op, t) in &e.rest {
        o.push_str(match op {
            AddOp::Add => " + ",
            AddOp::Sub => " - ",
        });
        term(t, o);
    }
}

fn term(t: &Term, o: &mut String) {
    factor(&t.first, o);
    for (op, f) in &t.rest {
        o.push(match op {
            MulOp::Mul => '*',
            MulOp::Div => '/',
        });
        factor(f, o);
    }
}

fn factor(f: &Factor, o: &mut String) {
    for &minus in &f.signs {
        o.push(if minus { '-' } else { '+' });
    }
    match &f.atom {
        Atom::Number(_, text) => o.push_str(text),
        Atom::Pi => o.push_str("pi"),
        Atom::Paren(e) => {
            o.push('(');
            expr(e, o);
            o.push(')');
        }
    }
}
