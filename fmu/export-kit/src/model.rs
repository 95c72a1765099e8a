//! What a model author writes: a static [`ModelDef`] (the interface) and an implementation of
//! [`Model`] (the behaviour). Nothing here mentions C or pointers.
//!
//! Value references are dense per value space: Reals are `0..n_real`, Integers and Enumerations
//! share `0..n_int`, Booleans `0..n_bool`, Strings `0..n_string`. [`ModelDef::check`] enforces it,
//! so the kit can index its [`Values`] store directly by value reference.

use fmi2_md::rules::{allowed_initial, combination_is_legal};
pub use fmi2_md::{Causality, Initial, Variability};

/// The type and start value of a variable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    Real {
        start: Option<f64>,
        unit: Option<&'static str>,
        min: Option<f64>,
        max: Option<f64>,
    },
    Integer {
        start: Option<i32>,
        min: Option<i32>,
        max: Option<i32>,
    },
    Boolean {
        start: Option<bool>,
    },
    String {
        start: Option<&'static str>,
    },
    /// An enumeration; `declared_type` names an [`EnumDef`] of the model. Accessed with
    /// `fmi2Get/SetInteger`, so it lives in the Integer value space.
    Enumeration {
        declared_type: &'static str,
        start: Option<i32>,
    },
}

/// Which value space a variable's value reference indexes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Space {
    Real,
    Integer,
    Boolean,
    String,
}

impl Kind {
    pub const fn space(&self) -> Space {
        match self {
            Kind::Real { .. } => Space::Real,
            Kind::Integer { .. } | Kind::Enumeration { .. } => Space::Integer,
            Kind::Boolean { .. } => Space::Boolean,
            Kind::String { .. } => Space::String,
        }
    }
    pub fn has_start(&self) -> bool {
        match self {
            Kind::Real { start, .. } => start.is_some(),
            Kind::Integer { start, .. } | Kind::Enumeration { start, .. } => start.is_some(),
            Kind::Boolean { start } => start.is_some(),
            Kind::String { start } => start.is_some(),
        }
    }
    pub fn type_name(&self) -> &'static str {
        match self {
            Kind::Real { .. } => "Real",
            Kind::Integer { .. } => "Integer",
            Kind::Boolean { .. } => "Boolean",
            Kind::String { .. } => "String",
            Kind::Enumeration { .. } => "Enumeration",
        }
    }
}

/// Direct dependencies of an output (in `ModelStructure/Outputs`) or of an initial unknown (in
/// `ModelStructure/InitialUnknowns`), by variable name.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Deps {
    /// Unknown structure: the attribute is omitted, meaning "depends on all knowns".
    All,
    /// Exactly these knowns (inputs, or parameters with `initial="exact"`); empty means none.
    On(&'static [&'static str]),
}

/// One scalar variable of the model's interface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Var {
    pub name: &'static str,
    pub vr: u32,
    pub kind: Kind,
    pub causality: Causality,
    pub variability: Variability,
    /// `None` writes no `initial` attribute (required for inputs).
    pub initial: Option<Initial>,
    pub description: &'static str,
    /// Dependencies in `ModelStructure/Outputs` (used for outputs only).
    pub deps: Deps,
    /// Dependencies in `ModelStructure/InitialUnknowns` (outputs with initial approx/calculated,
    /// calculated parameters).
    pub initial_deps: Deps,
}

impl Var {
    const fn new(name: &'static str, vr: u32, kind: Kind) -> Self {
        Var {
            name,
            vr,
            kind,
            causality: Causality::Local,
            variability: Variability::Continuous,
            initial: Some(Initial::Calculated),
            description: "",
            deps: Deps::All,
            initial_deps: Deps::All,
        }
    }
    /// A Real without start value (set one with [`Var::start`] or a causality builder).
    pub const fn real(name: &'static str, vr: u32) -> Self {
        Var::new(
            name,
            vr,
            Kind::Real {
                start: None,
                unit: None,
                min: None,
                max: None,
            },
        )
    }
    pub const fn integer(name: &'static str, vr: u32) -> Self {
        Var::new(
            name,
            vr,
            Kind::Integer {
                start: None,
                min: None,
                max: None,
            },
        )
    }
    pub const fn boolean(name: &'static str, vr: u32) -> Self {
        Var::new(name, vr, Kind::Boolean { start: None })
    }
    pub const fn string(name: &'static str, vr: u32) -> Self {
        Var::new(name, vr, Kind::String { start: None })
    }
    pub const fn enumeration(name: &'static str, vr: u32, declared_type: &'static str) -> Self {
        Var::new(
            name,
            vr,
            Kind::Enumeration {
                declared_type,
                start: None,
            },
        )
    }

    /// An input (continuous for Reals, discrete otherwise); needs a start value.
    pub const fn input(mut self) -> Self {
        self.causality = Causality::Input;
        self.variability = match self.kind {
            Kind::Real { .. } => Variability::Continuous,
            _ => Variability::Discrete,
        };
        self.initial = None;
        self
    }
    /// A fixed parameter (`initial="exact"`), settable only before initialization ends.
    pub const fn parameter(mut self) -> Self {
        self.causality = Causality::Parameter;
        self.variability = Variability::Fixed;
        self.initial = Some(Initial::Exact);
        self
    }
    /// A tunable parameter: also settable between communication steps.
    pub const fn tunable(mut self) -> Self {
        self.causality = Causality::Parameter;
        self.variability = Variability::Tunable;
        self.initial = Some(Initial::Exact);
        self
    }
    /// An output computed by the model (`initial="calculated"`, no start value).
    pub const fn output(mut self) -> Self {
        self.causality = Causality::Output;
        self.variability = match self.kind {
            Kind::Real { .. } => Variability::Continuous,
            _ => Variability::Discrete,
        };
        self.initial = Some(Initial::Calculated);
        self
    }
    /// Make the variable discrete (changes only at communication points).
    pub const fn discrete(mut self) -> Self {
        self.variability = Variability::Discrete;
        self
    }
    pub const fn describe(mut self, description: &'static str) -> Self {
        self.description = description;
        self
    }
    pub const fn unit(mut self, unit: &'static str) -> Self {
        if let Kind::Real {
            start, min, max, ..
        } = self.kind
        {
            self.kind = Kind::Real {
                start,
                unit: Some(unit),
                min,
                max,
            };
        }
        self
    }
    /// Start value of a Real.
    pub const fn start(mut self, value: f64) -> Self {
        if let Kind::Real { unit, min, max, .. } = self.kind {
            self.kind = Kind::Real {
                start: Some(value),
                unit,
                min,
                max,
            };
        }
        self
    }
    /// Start value of an Integer or Enumeration.
    pub const fn start_int(mut self, value: i32) -> Self {
        self.kind = match self.kind {
            Kind::Integer { min, max, .. } => Kind::Integer {
                start: Some(value),
                min,
                max,
            },
            Kind::Enumeration { declared_type, .. } => Kind::Enumeration {
                declared_type,
                start: Some(value),
            },
            other => other,
        };
        self
    }
    pub const fn start_bool(mut self, value: bool) -> Self {
        if let Kind::Boolean { .. } = self.kind {
            self.kind = Kind::Boolean { start: Some(value) };
        }
        self
    }
    pub const fn start_str(mut self, value: &'static str) -> Self {
        if let Kind::String { .. } = self.kind {
            self.kind = Kind::String { start: Some(value) };
        }
        self
    }
    /// Inclusive bounds of a Real; values outside are refused by `fmi2SetReal`.
    pub const fn range(mut self, lo: f64, hi: f64) -> Self {
        if let Kind::Real { start, unit, .. } = self.kind {
            self.kind = Kind::Real {
                start,
                unit,
                min: Some(lo),
                max: Some(hi),
            };
        }
        self
    }
    /// Inclusive bounds of an Integer.
    pub const fn range_int(mut self, lo: i32, hi: i32) -> Self {
        if let Kind::Integer { start, .. } = self.kind {
            self.kind = Kind::Integer {
                start,
                min: Some(lo),
                max: Some(hi),
            };
        }
        self
    }
    /// Output dependencies (direct feedthrough from inputs) for `ModelStructure/Outputs`.
    pub const fn depends_on(mut self, deps: &'static [&'static str]) -> Self {
        self.deps = Deps::On(deps);
        self
    }
    /// Dependencies at initialization for `ModelStructure/InitialUnknowns`.
    pub const fn initially_depends_on(mut self, deps: &'static [&'static str]) -> Self {
        self.initial_deps = Deps::On(deps);
        self
    }

    /// Whether FMI 2.0 requires this variable in `ModelStructure/InitialUnknowns` (CS subset).
    pub fn is_initial_unknown(&self) -> bool {
        (self.causality == Causality::Output
            && matches!(self.initial, Some(Initial::Approx | Initial::Calculated)))
            || self.causality == Causality::CalculatedParameter
    }
}

/// A unit with its SI base-unit exponents: `value_SI = factor * value + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitDef {
    pub name: &'static str,
    /// Exponents of kg, m, s, A, K, mol, cd, rad.
    pub exponents: [i32; 8],
    pub factor: f64,
    pub offset: f64,
}

impl UnitDef {
    /// A coherent SI unit (factor 1, offset 0) from exponents of kg, m, s and rad.
    pub const fn si(name: &'static str, kg: i32, m: i32, s: i32, rad: i32) -> Self {
        UnitDef {
            name,
            exponents: [kg, m, s, 0, 0, 0, 0, rad],
            factor: 1.0,
            offset: 0.0,
        }
    }
}

/// An enumeration type (`TypeDefinitions/SimpleType/Enumeration`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnumDef {
    pub name: &'static str,
    pub description: &'static str,
    /// (item name, value, description)
    pub items: &'static [(&'static str, i32, &'static str)],
}

/// Log categories every kit FMU declares; a model may add its own after these.
pub const KIT_CATEGORIES: &[(&str, &str)] = &[
    (
        "logStatusWarning",
        "Messages of calls that return fmi2Warning (on by default)",
    ),
    (
        "logStatusDiscard",
        "Messages of calls that return fmi2Discard (on by default)",
    ),
    (
        "logStatusError",
        "Messages of calls that return fmi2Error (on by default)",
    ),
    (
        "logStatusFatal",
        "Messages of calls that return fmi2Fatal (on by default)",
    ),
    (
        "logCalls",
        "Every FMI call on this instance with its arguments; Get/Set calls with variable names and values (off by default)",
    ),
    ("logAll", "Everything, in every category (off by default)"),
];

/// A model-specific log category, in addition to the kit's own ([`KIT_CATEGORIES`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogCategoryDef {
    pub name: &'static str,
    pub description: &'static str,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultExperimentDef {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
    pub tolerance: Option<f64>,
}

/// Co-Simulation capability flags that depend on the model (the rest are fixed by the kit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capabilities {
    pub can_handle_variable_communication_step_size: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
}

/// The static interface of a model: the single source of truth for the XML, the value
/// references, get/set checks and the GUID.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelDef {
    pub model_name: &'static str,
    /// Also the binary's file stem: `binaries/linux64/<model_identifier>.so`.
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub author: &'static str,
    pub version: &'static str,
    pub variables: &'static [Var],
    pub units: &'static [UnitDef],
    pub enumerations: &'static [EnumDef],
    pub log_categories: &'static [LogCategoryDef],
    pub default_experiment: DefaultExperimentDef,
    pub capabilities: Capabilities,
    /// An HTML fragment for `documentation/index.html`: what the model is, its equations.
    pub documentation_html: &'static str,
}

impl ModelDef {
    pub fn variable(&self, name: &str) -> Option<&Var> {
        self.variables.iter().find(|v| v.name == name)
    }
    /// 1-based index into `ModelVariables`, as used by `ModelStructure`.
    pub fn index_of(&self, name: &str) -> Option<u32> {
        self.variables
            .iter()
            .position(|v| v.name == name)
            .map(|i| i as u32 + 1)
    }
    /// All log categories of the FMU as (name, description): the kit's [`KIT_CATEGORIES`]
    /// first, then the model's own. A category's position here is its index in the instance.
    pub fn log_categories_all(&self) -> impl Iterator<Item = (&'static str, &'static str)> {
        let own = self.log_categories;
        KIT_CATEGORIES
            .iter()
            .copied()
            .chain(own.iter().map(|c| (c.name, c.description)))
    }
    /// Number of value references in each space: (real, integer, boolean, string).
    /// A `const fn` (a `while` loop), so that the instance can know its number of Reals at
    /// compile time.
    pub const fn space_sizes(&self) -> [usize; 4] {
        let mut n = [0; 4];
        let mut i = 0;
        while i < self.variables.len() {
            n[space_index(self.variables[i].kind.space())] += 1;
            i += 1;
        }
        n
    }

    /// Check the definition against the FMI 2.0 rules the kit relies on. Every problem is listed.
    pub fn check(&self) -> Result<(), Vec<String>> {
        let mut p = Vec::new();
        if self.model_identifier.is_empty()
            || !self
                .model_identifier
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_')
            || self
                .model_identifier
                .starts_with(|c: char| c.is_ascii_digit())
        {
            p.push(format!(
                "modelIdentifier `{}` must be a C identifier",
                self.model_identifier
            ));
        }
        let mut names = std::collections::HashSet::new();
        for v in self.variables {
            if !names.insert(v.name) {
                p.push(format!("variable name `{}` is used twice", v.name));
            }
        }
        // Dense value references per space.
        for space in [Space::Real, Space::Integer, Space::Boolean, Space::String] {
            let mut vrs: Vec<u32> = self
                .variables
                .iter()
                .filter(|v| v.kind.space() == space)
                .map(|v| v.vr)
                .collect();
            vrs.sort_unstable();
            for (i, vr) in vrs.iter().enumerate() {
                if *vr != i as u32 {
                    p.push(format!(
                        "{space:?} value references must be 0..{} without gaps or duplicates, found {vrs:?}",
                        vrs.len()
                    ));
                    break;
                }
            }
        }
        for v in self.variables {
            self.check_var(v, &mut p);
        }
        for e in self.enumerations {
            if e.items.is_empty() {
                p.push(format!("enumeration `{}` has no items", e.name));
            }
        }
        let kit = KIT_CATEGORIES;
        for c in self.log_categories {
            if kit.iter().any(|(k, _)| *k == c.name) {
                p.push(format!(
                    "log category `{}` is already declared by the kit",
                    c.name
                ));
            }
        }
        let d = self.default_experiment;
        if !(d.step_size > 0.0 && d.stop_time > d.start_time) {
            p.push("DefaultExperiment needs stepSize > 0 and stopTime > startTime".into());
        }
        if p.is_empty() {
            Ok(())
        } else {
            Err(p)
        }
    }

    fn check_var(&self, v: &Var, p: &mut Vec<String>) {
        use Causality as C;
        use Initial as I;
        use Variability as V;
        // The FMI 2.0 table (fmi2-md's rules), plus the kit's own stricter requirements: no
        // `independent` variable, and `initial` always given explicitly where the standard
        // allows it (never left to its default).
        let legal = v.causality != C::Independent
            && combination_is_legal(v.causality, v.variability)
            && match (allowed_initial(v.causality, v.variability), v.initial) {
                (Some((allowed, _)), Some(i)) => allowed.contains(&i),
                (None, None) => true,
                _ => false,
            };
        if !legal {
            p.push(format!(
                "`{}`: causality {:?}, variability {:?}, initial {:?} is not a legal FMI 2.0 combination",
                v.name, v.causality, v.variability, v.initial
            ));
        }
        if v.variability == V::Continuous && !matches!(v.kind, Kind::Real { .. }) {
            p.push(format!("`{}`: only Reals can be continuous", v.name));
        }
        let needs_start =
            v.causality == C::Input || matches!(v.initial, Some(I::Exact | I::Approx));
        if needs_start && !v.kind.has_start() {
            p.push(format!("`{}` needs a start value", v.name));
        }
        if v.initial == Some(I::Calculated) && v.kind.has_start() {
            p.push(format!(
                "`{}` has initial=\"calculated\" and must not have a start value",
                v.name
            ));
        }
        match v.kind {
            Kind::Real {
                start,
                unit,
                min,
                max,
            } => {
                if let Some(u) = unit {
                    if !self.units.iter().any(|d| d.name == u) {
                        p.push(format!(
                            "`{}`: unit `{u}` is not in the unit definitions",
                            v.name
                        ));
                    }
                }
                if let Some(s) = start {
                    if !s.is_finite() || min.is_some_and(|m| s < m) || max.is_some_and(|m| s > m) {
                        p.push(format!(
                            "`{}`: start {s} is not finite or out of range",
                            v.name
                        ));
                    }
                }
            }
            Kind::Integer { start, min, max } => {
                if let Some(s) = start {
                    if min.is_some_and(|m| s < m) || max.is_some_and(|m| s > m) {
                        p.push(format!("`{}`: start {s} is out of range", v.name));
                    }
                }
            }
            Kind::Enumeration {
                declared_type,
                start,
            } => match self.enumerations.iter().find(|e| e.name == declared_type) {
                None => p.push(format!(
                    "`{}`: enumeration type `{declared_type}` is not defined",
                    v.name
                )),
                Some(e) => {
                    if let Some(s) = start {
                        if !e.items.iter().any(|i| i.1 == s) {
                            p.push(format!(
                                "`{}`: start {s} is not an item of `{declared_type}`",
                                v.name
                            ));
                        }
                    }
                }
            },
            Kind::Boolean { .. } | Kind::String { .. } => {}
        }
        for (what, deps) in [
            ("dependency", v.deps),
            ("initial dependency", v.initial_deps),
        ] {
            if let Deps::On(names) = deps {
                for n in names {
                    match self.variable(n) {
                        None => p.push(format!("`{}`: {what} `{n}` is not a variable", v.name)),
                        Some(k) => {
                            let known = k.causality == C::Input
                                || (what == "initial dependency"
                                    && k.causality == C::Parameter
                                    && k.initial == Some(I::Exact));
                            if !known {
                                p.push(format!(
                                    "`{}`: {what} `{n}` must be an input{}",
                                    v.name,
                                    if what == "initial dependency" {
                                        " or an exact parameter"
                                    } else {
                                        ""
                                    }
                                ));
                            }
                        }
                    }
                }
            }
        }
    }
}

pub(crate) const fn space_index(s: Space) -> usize {
    match s {
        Space::Real => 0,
        Space::Integer => 1,
        Space::Boolean => 2,
        Space::String => 3,
    }
}

/// The kit-owned value store, indexed by value reference within each space. The model reads its
/// inputs and parameters from it and writes its outputs into it; `fmi2Get*`/`fmi2Set*` copy in
/// and out. Strings are kept NUL-terminated so `fmi2GetString` can hand out pointers.
#[derive(Debug, PartialEq)]
pub struct Values {
    pub(crate) reals: Vec<f64>,
    pub(crate) ints: Vec<i32>,
    pub(crate) bools: Vec<bool>,
    pub(crate) strings: Vec<std::ffi::CString>,
    /// Per Real value reference: has the importer set it (`fmi2SetReal`) since instantiation or
    /// the last `fmi2Reset`? Lets a model tell a measured input from its start value.
    pub(crate) reals_set: Vec<bool>,
    /// The same for Integer (and Enumeration) value references (`fmi2SetInteger`).
    pub(crate) ints_set: Vec<bool>,
}

/// Written out (not derived) for `clone_from`: field by field, so that overwriting an FMU state
/// in place (`fmi2GetFMUstate` with a non-NULL state, `fmi2SetFMUstate`) reuses the buffers of
/// the Real, Integer and Boolean stores instead of allocating new ones.
impl Clone for Values {
    fn clone(&self) -> Self {
        Values {
            reals: self.reals.clone(),
            ints: self.ints.clone(),
            bools: self.bools.clone(),
            strings: self.strings.clone(),
            reals_set: self.reals_set.clone(),
            ints_set: self.ints_set.clone(),
        }
    }
    fn clone_from(&mut self, source: &Self) {
        self.reals.clone_from(&source.reals);
        self.ints.clone_from(&source.ints);
        self.bools.clone_from(&source.bools);
        self.strings.clone_from(&source.strings);
        self.reals_set.clone_from(&source.reals_set);
        self.ints_set.clone_from(&source.ints_set);
    }
}

impl Values {
    /// The start values of a definition (0 / false / "" where a variable has none).
    pub fn from_start(def: &ModelDef) -> Self {
        let [nr, ni, nb, ns] = def.space_sizes();
        let mut v = Values {
            reals: vec![0.0; nr],
            ints: vec![0; ni],
            bools: vec![false; nb],
            strings: vec![std::ffi::CString::default(); ns],
            reals_set: vec![false; nr],
            ints_set: vec![false; ni],
        };
        for var in def.variables {
            let i = var.vr as usize;
            match var.kind {
                Kind::Real { start, .. } => v.reals[i] = start.unwrap_or(0.0),
                Kind::Integer { start, .. } | Kind::Enumeration { start, .. } => {
                    v.ints[i] = start.unwrap_or(0)
                }
                Kind::Boolean { start } => v.bools[i] = start.unwrap_or(false),
                Kind::String { start } => {
                    // Interior NULs in a static start string are a definition bug; drop them.
                    let s: String = start.unwrap_or("").chars().filter(|c| *c != '\0').collect();
                    v.strings[i] = std::ffi::CString::new(s).unwrap_or_default();
                }
            }
        }
        v
    }
    #[inline]
    pub fn real(&self, vr: u32) -> f64 {
        self.reals[vr as usize]
    }
    #[inline]
    pub fn set_real(&mut self, vr: u32, value: f64) {
        self.reals[vr as usize] = value;
    }
    /// The `N` Reals with value references `first..first + N` (a model's vector input): one
    /// bounds check for all of them, where `N` calls of [`Values::real`] check each.
    #[inline]
    pub fn real_block<const N: usize>(&self, first: u32) -> [f64; N] {
        let f = first as usize;
        let mut out = [0.0; N];
        out.copy_from_slice(&self.reals[f..f + N]);
        out
    }
    /// Set the Reals with value references `first..first + values.len()` (a model's vector
    /// output), with one bounds check.
    #[inline]
    pub fn set_real_block(&mut self, first: u32, values: &[f64]) {
        let f = first as usize;
        self.reals[f..f + values.len()].copy_from_slice(values);
    }
    /// Whether the importer has set this Real (`fmi2SetReal`) since instantiation or the last
    /// `fmi2Reset`. In [`Model::initialize`] this says whether an input was set before
    /// initialization ended or still holds its start value.
    #[inline]
    pub fn real_was_set(&self, vr: u32) -> bool {
        self.reals_set[vr as usize]
    }
    #[inline]
    pub fn integer(&self, vr: u32) -> i32 {
        self.ints[vr as usize]
    }
    /// Whether the importer has set this Integer or Enumeration (`fmi2SetInteger`) since
    /// instantiation or the last `fmi2Reset` (see [`Values::real_was_set`]).
    #[inline]
    pub fn integer_was_set(&self, vr: u32) -> bool {
        self.ints_set[vr as usize]
    }
    #[inline]
    pub fn set_integer(&mut self, vr: u32, value: i32) {
        self.ints[vr as usize] = value;
    }
    #[inline]
    pub fn boolean(&self, vr: u32) -> bool {
        self.bools[vr as usize]
    }
    #[inline]
    pub fn set_boolean(&mut self, vr: u32, value: bool) {
        self.bools[vr as usize] = value;
    }
    /// A String value (always valid UTF-8: the kit refuses anything else in `fmi2SetString`).
    pub fn string(&self, vr: u32) -> &str {
        self.strings[vr as usize].to_str().unwrap_or("")
    }
}

/// The behaviour of a model. The kit calls these; the model never sees FMI.
///
/// - [`Model::initialize`] runs when initialization ends (and whenever an output is read during
///   initialization after a value changed): read parameters and start values, write the initial
///   outputs, return the model's run-time state or a reason why the parameters are unusable.
/// - [`Model::check_step`] runs before every [`Model::do_step`]: may the model take a step of
///   length `h` at all (a multiple of its sample period, a bounded amount of work)? An `Err` is
///   an argument error: `fmi2DoStep` returns `fmi2Error` and the instance stays as it was.
///   Must not allocate on success. The default accepts every `h`.
/// - [`Model::do_step`] advances from `t` to `t + h`: read inputs, write outputs. It must not
///   allocate on success (the kit checks outputs for NaN/Inf afterwards). An `Err` here is a
///   failure of the model and moves the instance to the `error` state.
/// - [`Model::save_state`]/[`Model::restore_state`] carry the *dynamic* state (what `initialize`
///   cannot recompute from the parameters) for serialized FMU states, bit for bit.
///
/// **Tunable parameters must be read from [`Values`] in every [`Model::do_step`]**, never cached
/// in `Self` by `initialize`. The kit rebuilds the model (calls `initialize` again) only for
/// changes made before initialization ends; after `fmi2ExitInitializationMode`, `fmi2Set*` on a
/// tunable parameter only updates the value store, so a model that cached it would keep stepping
/// with the old value. Restoring a serialized FMU state, on the other hand, runs `initialize` on
/// the saved values (then `restore_state`, see [`Model::from_saved`]), so such a model would also
/// behave differently after a restore than the instance it was saved from. Fixed parameters may
/// be cached: they cannot change after initialization.
pub trait Model: Clone + Sized + 'static {
    const DEFINITION: &'static ModelDef;
    fn initialize(values: &mut Values) -> Result<Self, String>;
    fn check_step(&self, h: f64) -> Result<(), String> {
        let _ = h;
        Ok(())
    }
    fn do_step(&mut self, values: &mut Values, t: f64, h: f64) -> Result<(), String>;
    fn save_state(&self, out: &mut Vec<f64>);
    fn restore_state(&mut self, saved: &[f64]) -> Result<(), String>;
    /// Rebuild the model from a serialized FMU state: `values` is the saved value store (with
    /// the parameters the model was built from), `saved` what [`Model::save_state`] wrote.
    /// The default runs [`Model::initialize`] on a scratch copy of `values`, then
    /// [`Model::restore_state`]. A model whose `initialize` does work that can fail or whose
    /// result may differ in the last bits between builds (a controller design with `libm`
    /// calls) overrides this and saves what it derived in `save_state` instead, so that a
    /// restored state is exactly the captured one.
    fn from_saved(values: &Values, saved: &[f64]) -> Result<Self, String> {
        let mut scratch = values.clone();
        let mut m = Self::initialize(&mut scratch)?;
        m.restore_state(saved)?;
        Ok(m)
    }
}
