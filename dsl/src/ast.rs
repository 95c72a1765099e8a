//! The syntax tree of one script file, with byte spans into that file's text.
//!
//! The tree keeps comments and blank lines so that `format_str` can print it back. Expressions are
//! stored flat (sums of products of signed atoms) so that only parentheses nest; their depth is
//! bounded before parsing, so walking or dropping a tree never recurses deeply.

// A tree is built once per file; boxing variants would only add noise.
#![allow(clippy::large_enum_variant)]

/// A byte range `start..end` in the text of one file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Span {
    pub start: usize,
    pub end: usize,
}

impl Span {
    pub fn new(start: usize, end: usize) -> Span {
        Span { start, end }
    }
    /// From the start of `self` to the end of `other`.
    pub fn start_to(self, other: Span) -> Span {
        Span::new(self.start, other.end.max(self.start))
    }
}

/// A node with the span of its source text.
#[derive(Debug, Clone, PartialEq)]
pub struct Spanned<T> {
    pub node: T,
    pub span: Span,
}

pub type Ident = Spanned<String>;

/// `instance.variable`, or with `*`/`?` wildcards in the variable part for patterns. The
/// variable is the FMI name itself: `m."der(h)"` is unquoted and unescaped to `der(h)`, its span
/// covering the quotes ([`crate::fmt::variable`] writes it back, quoted when it needs quotes).
#[derive(Debug, Clone, PartialEq)]
pub struct VarPath {
    pub instance: Ident,
    pub variable: Ident,
    pub span: Span,
}

/// One parsed file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Script {
    pub items: Vec<Item>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// An empty line (kept so that the formatter can keep paragraphs).
    Blank,
    /// A comment on a line of its own; the text includes the `#`.
    Comment(String),
    /// A statement and the comment after it on the same line.
    Stmt {
        stmt: Spanned<Stmt>,
        comment: Option<String>,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AssignOp {
    Set,
    Add,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Stmt {
    Include {
        path: Spanned<String>,
    },
    Fmu {
        name: Ident,
        path: Spanned<String>,
    },
    Set(SetStmt),
    Connect {
        from: VarPath,
        to: VarPath,
        options: Vec<ConnOption>,
    },
    Stimulus {
        target: VarPath,
        /// `instance.* = table("file.csv")`: every value column of the file drives the input of
        /// its name (`target.variable` is then `*`; a quoted `m."*"` names a variable `*`).
        all_inputs: bool,
        op: AssignOp,
        signal: Call,
    },
    At {
        times: Vec<Quantity>,
        target: VarPath,
        op: AssignOp,
        value: Value,
    },
    Every {
        period: Quantity,
        from: Option<Quantity>,
        target: VarPath,
        op: AssignOp,
        value: Value,
    },
    Simulate {
        from: Option<Quantity>,
        to: Quantity,
        step: Option<Quantity>,
        /// `tolerance 1e-6`: the FMUs' relative tolerance.
        tolerance: Option<Quantity>,
        using: Option<Ident>,
    },
    Log {
        /// `log none`: the span of `none`; no file, patterns or decimation then.
        none: Option<Span>,
        file: Option<Spanned<String>>,
        patterns: Vec<VarPath>,
        every: Option<Spanned<u64>>,
    },
    Metric {
        name: Ident,
        call: Call,
    },
    Expect {
        subject: ExpectSubject,
        op: Spanned<CmpOp>,
        value: Quantity,
        runs: Vec<RunSel>,
    },
    Variant {
        name: Ident,
        body: Vec<BlockItem>,
    },
    Sweep {
        axes: Vec<SweepAxis>,
    },
    Repeat {
        first: Spanned<u64>,
        last: Spanned<u64>,
    },
    /// `plot "title" a.x, b.y* [for SEL, ...]`: a figure of the report.
    Plot {
        title: Spanned<String>,
        signals: Vec<VarPath>,
        runs: Vec<RunSel>,
    },
}

/// Which runs a `for` clause selects.
#[derive(Debug, Clone, PartialEq)]
pub enum RunSel {
    /// The runs of a variant.
    Variant(Ident),
    /// The runs at a sweep coordinate: label key (`alpha1` or `ctrl.alpha1`; quoted, `"p 1"` or
    /// `m."p 1"`, for a name that needs quotes, here unquoted) = value as the labels write it
    /// (`9`, `5deg`).
    Label { key: Ident, value: Spanned<String> },
    /// One run, by its exact name.
    Name(Spanned<String>),
}

impl RunSel {
    pub fn span(&self) -> Span {
        match self {
            RunSel::Variant(i) => i.span,
            RunSel::Label { key, value } => key.span.start_to(value.span),
            RunSel::Name(n) => n.span,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct SetStmt {
    pub target: VarPath,
    pub value: Value,
}

#[derive(Debug, Clone, PartialEq)]
pub enum BlockItem {
    Comment(String),
    Set(Spanned<SetStmt>),
}

#[derive(Debug, Clone, PartialEq)]
pub enum ConnOption {
    NoiseStd {
        std: Quantity,
        seed: Option<Spanned<u64>>,
        span: Span,
    },
    NoiseSnr {
        snr: Quantity,
        power: Quantity,
        seed: Option<Spanned<u64>>,
        span: Span,
    },
    Gain(Quantity),
    Offset(Quantity),
}

/// `name(arg, key value, ...)`: signals and metrics.
#[derive(Debug, Clone, PartialEq)]
pub struct Call {
    pub name: Ident,
    pub args: Vec<CallArg>,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum CallArg {
    Named {
        key: Ident,
        value: Quantity,
    },
    /// `key "text"` or `key word` (a table's `column "F"`, `interpolation linear`).
    Word {
        key: Ident,
        value: Value,
    },
    Var(VarPath),
    /// A positional string (a table's file).
    Str(Spanned<String>),
}

#[derive(Debug, Clone, PartialEq)]
pub enum ExpectSubject {
    Metric(Ident),
    Call(Call),
    /// `mean(ts1)`: the function (`mean`, `max`, `min`, `fraction`) and the metric's name.
    Aggregate {
        function: Ident,
        metric: Ident,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CmpOp {
    Lt,
    Le,
    Gt,
    Ge,
}

impl CmpOp {
    pub fn symbol(self) -> &'static str {
        match self {
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
            CmpOp::Gt => ">",
            CmpOp::Ge => ">=",
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct SweepAxis {
    pub target: VarPath,
    /// The further variables of a tied axis `(target, tied...) in ...`: they move with `target`.
    pub tied: Vec<VarPath>,
    pub values: SweepValues,
}

#[derive(Debug, Clone, PartialEq)]
pub enum SweepValues {
    Range {
        from: Quantity,
        to: Quantity,
        step: Quantity,
    },
    List(Vec<Value>),
    /// `[(a, b), (c, d)]`, the values of a tied axis, one tuple per point.
    Tuples(Vec<Spanned<Vec<Value>>>),
}

#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Quantity(Quantity),
    Bool(Spanned<bool>),
    Str(Spanned<String>),
    Enum(Ident),
}

impl Value {
    pub fn span(&self) -> Span {
        match self {
            Value::Quantity(q) => q.span,
            Value::Bool(b) => b.span,
            Value::Str(s) => s.span,
            Value::Enum(e) => e.span,
        }
    }
}

/// An arithmetic expression with an optional unit that scales the whole expression.
#[derive(Debug, Clone, PartialEq)]
pub struct Quantity {
    pub expr: Expr,
    pub unit: Option<Ident>,
    pub span: Span,
}

/// `term (± term)*`
#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    pub first: Term,
    pub rest: Vec<(AddOp, Term)>,
    pub span: Span,
}

/// `factor (*/ factor)*`
#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    pub first: Factor,
    pub rest: Vec<(MulOp, Factor)>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AddOp {
    Add,
    Sub,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MulOp {
    Mul,
    Div,
}

/// Signs (`-`/`+`, innermost last) applied to an atom.
#[derive(Debug, Clone, PartialEq)]
pub struct Factor {
    /// The signs in source order (`true` = minus).
    pub signs: Vec<bool>,
    pub atom: Atom,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Atom {
    /// The number and its source text (printed back unchanged).
    Number(f64, String),
    Pi,
    Paren(Box<Expr>),
}

impl Expr {
    /// Evaluate in f64. Recursion only follows parentheses, whose depth is bounded at parse time.
    pub fn eval(&self) -> f64 {
        let mut acc = self.first.eval();
        for (op, t) in &self.rest {
            let v = t.eval();
            match op {
                AddOp::Add => acc += v,
                AddOp::Sub => acc -= v,
            }
        }
        acc
    }
}

impl Term {
    fn eval(&self) -> f64 {
        let mut acc = self.first.eval();
        for (op, f) in &self.rest {
            let v = f.eval();
            match op {
                MulOp::Mul => acc *= v,
                MulOp::Div => acc /= v,
            }
        }
        acc
    }
}

impl Factor {
    fn eval(&self) -> f64 {
        let v = match &self.atom {
            Atom::Number(v, _) => *v,
            Atom::Pi => std::f64::consts::PI,
            Atom::Paren(e) => e.eval(),
        };
        if self.signs.iter().filter(|&&minus| minus).count() % 2 == 1 {
            -v
        } else {
            v
        }
    }
}
