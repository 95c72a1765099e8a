//! The variable-binding rules: which FMU variable a plan may connect, drive, assign, log or
//! measure, stated once over fmi2-md's [`ScalarVariable`].
//!
//! Both sides apply the same functions: the DSL checker reports a [`BindingError`] at the span
//! of the statement that broke the rule (and adds a hint about what to write instead); the
//! runner's master reports it as a setup error before any FMI call, for plans that did not come
//! from the DSL. The error's `Display` is the one message of each rule.
//!
//! This module depends on `fmi2-md` directly rather than on a trait of its own: the rules are
//! about FMI causality, variability and base types, which is exactly what `fmi2-md` models, and
//! both users already hold `ScalarVariable`s.

use crate::{Connection, EventAction, Interpolation, Signal, StimulusMode, Value, VarRef};
use fmi2_md::{BaseType, Causality, Initial, ScalarVariable, Variability};

/// What drives an input: a connection, a stimulus (an `=`/`set` one for the one-driver rule),
/// or an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Driver {
    Connection,
    Stimulus,
    Event,
}

impl Driver {
    fn with_article(self) -> &'static str {
        match self {
            Driver::Connection => "a connection",
            Driver::Stimulus => "a stimulus",
            Driver::Event => "an event",
        }
    }
}

impl std::fmt::Display for Driver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Driver::Connection => "connection",
            Driver::Stimulus => "stimulus",
            Driver::Event => "event",
        })
    }
}

/// A broken binding rule; `Display` is the message both the checker and the master print.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BindingError {
    #[error("`{var}` has no type in its modelDescription")]
    Untyped { var: VarRef },
    #[error("cannot set `{var}`: it is {what}")]
    NotSettable { var: VarRef, what: &'static str },
    #[error("`{var}` is {ty} but is assigned {value}")]
    WrongValue {
        var: VarRef,
        ty: String,
        value: String,
    },
    #[error("a connection starts at an output, but `{var}` is {causality}")]
    NotOutput {
        var: VarRef,
        causality: &'static str,
    },
    #[error("{}", not_input(*.by, .var, .causality))]
    NotInput {
        var: VarRef,
        by: Driver,
        causality: &'static str,
    },
    #[error("`{from}` is {} but `{to}` is {}", .types.0, .types.1)]
    TypesDiffer {
        from: VarRef,
        to: VarRef,
        /// The type phrases of `from` and `to` (boxed to keep the error small).
        types: Box<(String, String)>,
    },
    #[error("gain, offset and noise apply to Real connections only; `{from}` is {ty}")]
    OptionsOnNonReal { from: VarRef, ty: String },
    #[error("{} drives Real inputs; `{var}` is {ty}", .by.with_article())]
    NotRealInput { var: VarRef, by: Driver, ty: String },
    #[error("a table drives `{var}`, {ty}, with {need}")]
    DiscreteTable {
        var: VarRef,
        ty: String,
        need: &'static str,
    },
    #[error("`+=` adds to Real and Integer inputs; `{var}` is {ty} (set it with `=`)")]
    AddToNonNumber { var: VarRef, ty: String },
    #[error("metrics need a Real signal; `{var}` is {ty}")]
    NotRealSignal { var: VarRef, ty: String },
    #[error("`{var}` is already driven by the {previous}{}", at(.previous_at))]
    AlreadyDriven {
        var: VarRef,
        previous: Driver,
        /// Where the first driver is written (`t.dipc:3`), when known.
        previous_at: Option<String>,
    },
    #[error("an event cannot change `{var}`: it is driven by the {previous}{}", at(.previous_at))]
    EventOnDriven {
        var: VarRef,
        previous: Driver,
        previous_at: Option<String>,
    },
}

fn not_input(by: Driver, var: &VarRef, causality: &str) -> String {
    match by {
        Driver::Connection => {
            format!("a connection ends at an input, but `{var}` is {causality}")
        }
        _ => format!(
            "{} must drive an input, but `{var}` is {causality}",
            by.with_article()
        ),
    }
}

fn at(place: &Option<String>) -> String {
    place
        .as_ref()
        .map(|p| format!(" at {p}"))
        .unwrap_or_default()
}

/// "an output", "a parameter", … as the messages name a causality.
pub fn causality_phrase(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "a parameter",
        Causality::CalculatedParameter => "a calculated parameter",
        Causality::Input => "an input",
        Causality::Output => "an output",
        Causality::Local => "a local variable",
        Causality::Independent => "the independent variable",
    }
}

/// "a Real", "an Integer", "an enumeration `ControlLaw`", "untyped".
pub fn type_phrase(sv: &ScalarVariable) -> String {
    match sv.base_type() {
        Some(BaseType::Enumeration) => format!(
            "an enumeration `{}`",
            sv.enumeration
                .as_ref()
                .map(|e| e.declared_type.as_str())
                .unwrap_or("?")
        ),
        Some(BaseType::Integer) => "an Integer".into(),
        Some(t) => format!("a {t}"),
        None => "untyped".into(),
    }
}

/// The variable's base type; a variable without a type element cannot be bound at all.
pub fn base_type(var: &VarRef, sv: &ScalarVariable) -> Result<BaseType, BindingError> {
    sv.base_type()
        .ok_or_else(|| BindingError::Untyped { var: var.clone() })
}

/// Whether a plan may assign the variable: a parameter or an input that is not a constant, or
/// an output or a local (a state, say) whose start the modelDescription declares
/// `initial="exact"` or `"approx"`, which FMI 2.0 (§2.2.7) lets an importer set before
/// initialization — as fmpy's start values and the master's assignments are.
pub fn is_settable(sv: &ScalarVariable) -> bool {
    if sv.variability() == Variability::Constant {
        return false;
    }
    match sv.causality() {
        Causality::Parameter | Causality::Input => true,
        Causality::Output | Causality::Local => {
            matches!(sv.initial, Some(Initial::Exact | Initial::Approx))
        }
        _ => false,
    }
}

/// A parameter assignment (`set`, a variant override, a sweep axis) may target only a
/// parameter, an input or a variable with a settable start ([`is_settable`]), never a
/// constant.
pub fn settable(var: &VarRef, sv: &ScalarVariable) -> Result<(), BindingError> {
    if is_settable(sv) {
        return Ok(());
    }
    let what = if sv.variability() == Variability::Constant {
        "a constant"
    } else {
        causality_phrase(sv.causality())
    };
    Err(BindingError::NotSettable {
        var: var.clone(),
        what,
    })
}

/// The value an assignment writes, in the variable's base type: a Real takes a Real or an
/// Integer (widened), an Integer or enumeration an Integer, a Boolean a Boolean, a String a
/// String. Checks [`settable`] first.
pub fn assigned_value(
    var: &VarRef,
    sv: &ScalarVariable,
    value: &Value,
) -> Result<Value, BindingError> {
    settable(var, sv)?;
    match (base_type(var, sv)?, value) {
        (BaseType::Real, Value::Real(x)) => Ok(Value::Real(*x)),
        (BaseType::Real, Value::Integer(x)) => Ok(Value::Real(*x as f64)),
        (BaseType::Integer | BaseType::Enumeration, Value::Integer(x)) => Ok(Value::Integer(*x)),
        (BaseType::Boolean, Value::Boolean(x)) => Ok(Value::Boolean(*x)),
        (BaseType::String, Value::String(x)) => Ok(Value::String(x.clone())),
        (_, v) => Err(BindingError::WrongValue {
            var: var.clone(),
            ty: type_phrase(sv),
            value: match v {
                Value::Real(x) => format!("the Real {x}"),
                Value::Integer(i) => format!("the Integer {i}"),
                Value::Boolean(b) => format!("`{b}`"),
                Value::String(s) => format!("the string {s:?}"),
            },
        }),
    }
}

/// A connection starts at an output.
pub fn connection_source(var: &VarRef, sv: &ScalarVariable) -> Result<(), BindingError> {
    if sv.causality() == Causality::Output {
        Ok(())
    } else {
        Err(BindingError::NotOutput {
            var: var.clone(),
            causality: causality_phrase(sv.causality()),
        })
    }
}

/// Connections, stimuli and events drive inputs.
pub fn driven_input(var: &VarRef, sv: &ScalarVariable, by: Driver) -> Result<(), BindingError> {
    if sv.causality() == Causality::Input {
        Ok(())
    } else {
        Err(BindingError::NotInput {
            var: var.clone(),
            by,
            causality: causality_phrase(sv.causality()),
        })
    }
}

/// Both ends of a connection have the same base type (any of the five: the master copies
/// Integers, enumerations, Booleans and Strings unchanged). Returns that type.
pub fn connection_types(
    from: &VarRef,
    fsv: &ScalarVariable,
    to: &VarRef,
    tsv: &ScalarVariable,
) -> Result<BaseType, BindingError> {
    match (fsv.base_type(), tsv.base_type()) {
        (Some(a), Some(b)) if a != b => Err(BindingError::TypesDiffer {
            from: from.clone(),
            to: to.clone(),
            types: Box::new((type_phrase(fsv), type_phrase(tsv))),
        }),
        (Some(a), Some(_)) => Ok(a),
        (None, _) => Err(BindingError::Untyped { var: from.clone() }),
        (_, None) => Err(BindingError::Untyped { var: to.clone() }),
    }
}

/// Gain, offset and noise are arithmetic on Reals: a connection of another type copies the
/// value unchanged (gain 1, offset 0, no noise).
pub fn connection_options(c: &Connection, ty: BaseType) -> Result<(), BindingError> {
    if ty == BaseType::Real || (c.gain == 1.0 && c.offset == 0.0 && c.noise.is_none()) {
        return Ok(());
    }
    Err(BindingError::OptionsOnNonReal {
        from: c.from.clone(),
        ty: match ty {
            BaseType::Integer => "an Integer".into(),
            BaseType::Enumeration => "an enumeration".into(),
            t => format!("a {t}"),
        },
    })
}

/// Every rule of one connection, in the order the checker reports them: source, sink, types,
/// options. Returns the connection's base type.
pub fn connection(
    c: &Connection,
    fsv: &ScalarVariable,
    tsv: &ScalarVariable,
) -> Result<BaseType, BindingError> {
    connection_source(&c.from, fsv)?;
    driven_input(&c.to, tsv, Driver::Connection)?;
    let ty = connection_types(&c.from, fsv, &c.to, tsv)?;
    connection_options(c, ty)?;
    Ok(ty)
}

/// Stimuli drive Real inputs (their signals are numbers in the input's unit); events drive
/// inputs of every type ([`event_value`]).
pub fn drivable(var: &VarRef, sv: &ScalarVariable, by: Driver) -> Result<(), BindingError> {
    driven_input(var, sv, by)?;
    if sv.base_type() == Some(BaseType::Real) {
        Ok(())
    } else {
        Err(BindingError::NotRealInput {
            var: var.clone(),
            by,
            ty: type_phrase(sv),
        })
    }
}

/// The rule for a stimulus with its signal: Real inputs take any signal; a table (a column of a
/// file, `interpolation hold`, no `unit`, set with `=`) also drives Integer, Enumeration and
/// Boolean inputs, whose values change only at its rows. Returns the input's base type.
pub fn stimulus_drivable(
    var: &VarRef,
    sv: &ScalarVariable,
    signal: &Signal,
    mode: StimulusMode,
) -> Result<BaseType, BindingError> {
    driven_input(var, sv, Driver::Stimulus)?;
    let ty = base_type(var, sv)?;
    let discrete = matches!(
        ty,
        BaseType::Integer | BaseType::Enumeration | BaseType::Boolean
    );
    match signal {
        _ if ty == BaseType::Real => Ok(ty),
        Signal::Table {
            interpolation,
            unit,
            ..
        } if discrete => {
            let why = if *interpolation != Interpolation::Hold {
                Some("`interpolation hold` (its values change only at the rows)")
            } else if unit.is_some() {
                Some("no `unit` (the cells are the values)")
            } else if mode != StimulusMode::Set {
                Some("`=` (a table cannot be added to it)")
            } else {
                None
            };
            match why {
                None => Ok(ty),
                Some(need) => Err(BindingError::DiscreteTable {
                    var: var.clone(),
                    ty: type_phrase(sv),
                    need,
                }),
            }
        }
        _ => Err(BindingError::NotRealInput {
            var: var.clone(),
            by: Driver::Stimulus,
            ty: type_phrase(sv),
        }),
    }
}

/// The value an event sets or adds, in the input's base type: an event drives an input of any
/// base type with a value of that type ([`assigned_value`]'s rule: an Integer widens to a Real,
/// an enumeration takes an Integer, the item's value), and `add` is arithmetic, so it applies
/// to Real and Integer inputs only (not to enumerations, Booleans or Strings).
pub fn event_value(
    var: &VarRef,
    sv: &ScalarVariable,
    action: EventAction,
    value: &Value,
) -> Result<Value, BindingError> {
    event_target(var, sv, action)?;
    assigned_value(var, sv, value)
}

/// The target half of [`event_value`]: an input, and for `add` a Real or an Integer. Returns
/// the input's base type.
pub fn event_target(
    var: &VarRef,
    sv: &ScalarVariable,
    action: EventAction,
) -> Result<BaseType, BindingError> {
    driven_input(var, sv, Driver::Event)?;
    let ty = base_type(var, sv)?;
    if action == EventAction::Add && !matches!(ty, BaseType::Real | BaseType::Integer) {
        return Err(BindingError::AddToNonNumber {
            var: var.clone(),
            ty: type_phrase(sv),
        });
    }
    Ok(ty)
}

/// One driver per input: a connection or a `set` stimulus takes an input no other connection or
/// `set` stimulus drives (`add` stimuli are not drivers and always may add), and an event
/// changes only the held value of an input neither drives. `previous` is the driver already
/// on the input, if any, and where it is written.
pub fn one_driver(
    var: &VarRef,
    by: Driver,
    previous: Option<(Driver, Option<String>)>,
) -> Result<(), BindingError> {
    let Some((previous, previous_at)) = previous else {
        return Ok(());
    };
    let var = var.clone();
    Err(match by {
        Driver::Event => BindingError::EventOnDriven {
            var,
            previous,
            previous_at,
        },
        _ => BindingError::AlreadyDriven {
            var,
            previous,
            previous_at,
        },
    })
}

/// Whether the variable can be logged: every typed variable (Strings are logged on change).
pub fn is_loggable(sv: &ScalarVariable) -> bool {
    sv.base_type().is_some()
}

/// A logged variable has a type element.
pub fn loggable(var: &VarRef, sv: &ScalarVariable) -> Result<(), BindingError> {
    base_type(var, sv).map(|_| ())
}

/// A metric's signal is a Real.
pub fn metric_signal(var: &VarRef, sv: &ScalarVariable) -> Result<(), BindingError> {
    if sv.base_type() == Some(BaseType::Real) {
        Ok(())
    } else {
        Err(BindingError::NotRealSignal {
            var: var.clone(),
            ty: type_phrase(sv),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi2_md::{BooleanVar, EnumerationVar, IntegerVar, RealVar, StringVar};

    fn vr(v: &str) -> VarRef {
        VarRef {
            instance: "m".into(),
            variable: v.into(),
        }
    }

    fn sv(c: Causality, v: Variability, t: BaseType) -> ScalarVariable {
        let mut s = ScalarVariable {
            name: "x".into(),
            causality: Some(c),
            variability: Some(v),
            ..Default::default()
        };
        match t {
            BaseType::Real => s.real = Some(RealVar::default()),
            BaseType::Integer => s.integer = Some(IntegerVar::default()),
            BaseType::Boolean => s.boolean = Some(BooleanVar::default()),
            BaseType::String => s.string = Some(StringVar::default()),
            BaseType::Enumeration => s.enumeration = Some(EnumerationVar::default()),
        }
        s
    }

    fn real(c: Causality) -> ScalarVariable {
        let v = if c == Causality::Parameter {
            Variability::Fixed
        } else {
            Variability::Continuous
        };
        sv(c, v, BaseType::Real)
    }

    fn conn(gain: f64, offset: f64) -> Connection {
        Connection {
            from: vr("y"),
            to: vr("u"),
            gain,
            offset,
            noise: None,
        }
    }

    #[test]
    fn outputs_and_locals_with_an_exact_or_approximate_start_are_settable() {
        let mut state = real(Causality::Local);
        assert!(
            settable(&vr("x"), &state).is_err(),
            "no initial: calculated"
        );
        for initial in [Initial::Exact, Initial::Approx] {
            state.initial = Some(initial);
            assert_eq!(settable(&vr("x"), &state), Ok(()));
        }
        state.initial = Some(Initial::Calculated);
        assert!(settable(&vr("x"), &state).is_err());
        let mut h = real(Causality::Output);
        h.initial = Some(Initial::Exact);
        assert_eq!(settable(&vr("h"), &h), Ok(()));
        h.variability = Some(Variability::Constant);
        assert!(settable(&vr("h"), &h).is_err(), "a constant never");
    }

    #[test]
    fn only_non_constant_parameters_and_inputs_are_settable() {
        assert_eq!(settable(&vr("p"), &real(Causality::Parameter)), Ok(()));
        assert_eq!(settable(&vr("u"), &real(Causality::Input)), Ok(()));
        let e = settable(&vr("y"), &real(Causality::Output)).unwrap_err();
        assert_eq!(e.to_string(), "cannot set `m.y`: it is an output");
        let e = settable(&vr("l"), &real(Causality::Local)).unwrap_err();
        assert_eq!(e.to_string(), "cannot set `m.l`: it is a local variable");
        let k = sv(Causality::Parameter, Variability::Constant, BaseType::Real);
        let e = settable(&vr("k"), &k).unwrap_err();
        assert_eq!(e.to_string(), "cannot set `m.k`: it is a constant");
    }

    #[test]
    fn an_assigned_value_must_fit_the_base_type_and_integers_widen_to_reals() {
        let p = real(Causality::Parameter);
        assert_eq!(
            assigned_value(&vr("p"), &p, &Value::Integer(2)),
            Ok(Value::Real(2.0))
        );
        let e = assigned_value(&vr("p"), &p, &Value::Boolean(true)).unwrap_err();
        assert_eq!(e.to_string(), "`m.p` is a Real but is assigned `true`");
        let n = sv(Causality::Parameter, Variability::Fixed, BaseType::Integer);
        assert_eq!(
            assigned_value(&vr("n"), &n, &Value::Integer(3)),
            Ok(Value::Integer(3))
        );
        let e = assigned_value(&vr("n"), &n, &Value::Real(0.5)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`m.n` is an Integer but is assigned the Real 0.5"
        );
        // Settable is checked before the type.
        let e = assigned_value(&vr("y"), &real(Causality::Output), &Value::Real(1.0));
        assert!(matches!(e, Err(BindingError::NotSettable { .. })), "{e:?}");
        let untyped = ScalarVariable {
            causality: Some(Causality::Parameter),
            ..Default::default()
        };
        let e = assigned_value(&vr("t"), &untyped, &Value::Real(1.0)).unwrap_err();
        assert_eq!(e.to_string(), "`m.t` has no type in its modelDescription");
    }

    #[test]
    fn a_connection_runs_from_an_output_to_an_input() {
        let (out, inp) = (real(Causality::Output), real(Causality::Input));
        assert_eq!(connection(&conn(2.0, 1.0), &out, &inp), Ok(BaseType::Real));
        let e = connection(&conn(1.0, 0.0), &inp, &inp).unwrap_err();
        assert_eq!(
            e.to_string(),
            "a connection starts at an output, but `m.y` is an input"
        );
        let e = connection(&conn(1.0, 0.0), &out, &out).unwrap_err();
        assert_eq!(
            e.to_string(),
            "a connection ends at an input, but `m.u` is an output"
        );
    }

    #[test]
    fn a_connection_joins_one_base_type_strings_included() {
        let int_out = sv(Causality::Output, Variability::Discrete, BaseType::Integer);
        let int_in = sv(Causality::Input, Variability::Discrete, BaseType::Integer);
        assert_eq!(
            connection(&conn(1.0, 0.0), &int_out, &int_in),
            Ok(BaseType::Integer)
        );
        let e = connection(&conn(1.0, 0.0), &int_out, &real(Causality::Input)).unwrap_err();
        assert_eq!(e.to_string(), "`m.y` is an Integer but `m.u` is a Real");
        let s_out = sv(Causality::Output, Variability::Discrete, BaseType::String);
        let s_in = sv(Causality::Input, Variability::Discrete, BaseType::String);
        assert_eq!(
            connection(&conn(1.0, 0.0), &s_out, &s_in),
            Ok(BaseType::String)
        );
        let e = connection(&conn(2.0, 0.0), &s_out, &s_in).unwrap_err();
        assert!(matches!(e, BindingError::OptionsOnNonReal { .. }), "{e}");
    }

    #[test]
    fn gain_offset_and_noise_apply_to_real_connections_only() {
        assert_eq!(connection_options(&conn(3.0, 0.5), BaseType::Real), Ok(()));
        assert_eq!(
            connection_options(&conn(1.0, 0.0), BaseType::Integer),
            Ok(())
        );
        let e = connection_options(&conn(2.0, 0.0), BaseType::Integer).unwrap_err();
        assert_eq!(
            e.to_string(),
            "gain, offset and noise apply to Real connections only; `m.y` is an Integer"
        );
        assert!(connection_options(&conn(1.0, 1.0), BaseType::Boolean).is_err());
        let mut noisy = conn(1.0, 0.0);
        noisy.noise = Some(crate::Noise {
            level: crate::NoiseLevel::Std(0.1),
            seed: 1,
        });
        assert!(connection_options(&noisy, BaseType::Boolean).is_err());
    }

    #[test]
    fn stimuli_drive_real_inputs_only() {
        let inp = real(Causality::Input);
        assert_eq!(drivable(&vr("u"), &inp, Driver::Stimulus), Ok(()));
        let e = drivable(&vr("y"), &real(Causality::Output), Driver::Stimulus).unwrap_err();
        assert_eq!(
            e.to_string(),
            "a stimulus must drive an input, but `m.y` is an output"
        );
        let b = sv(Causality::Input, Variability::Discrete, BaseType::Boolean);
        let e = drivable(&vr("b"), &b, Driver::Stimulus).unwrap_err();
        assert_eq!(
            e.to_string(),
            "a stimulus drives Real inputs; `m.b` is a Boolean"
        );
    }

    #[test]
    fn tables_held_between_rows_drive_integer_enumeration_and_boolean_inputs() {
        let disc = |t| sv(Causality::Input, Variability::Discrete, t);
        let table = |interpolation, unit: Option<crate::TableUnit>| Signal::Table {
            file: "in.csv".into(),
            column: "b".into(),
            interpolation,
            unit,
        };
        let (hold, set) = (table(Interpolation::Hold, None), StimulusMode::Set);
        for ty in [BaseType::Integer, BaseType::Enumeration, BaseType::Boolean] {
            assert_eq!(stimulus_drivable(&vr("b"), &disc(ty), &hold, set), Ok(ty));
        }
        let b = disc(BaseType::Boolean);
        let linear = table(Interpolation::Linear, None);
        let e = stimulus_drivable(&vr("b"), &b, &linear, set).unwrap_err();
        assert_eq!(
            e.to_string(),
            "a table drives `m.b`, a Boolean, with `interpolation hold` (its values change only \
             at the rows)"
        );
        let e = stimulus_drivable(&vr("b"), &b, &hold, StimulusMode::Add).unwrap_err();
        assert!(e.to_string().contains("`=`"), "{e}");
        let scaled = table(
            Interpolation::Hold,
            Some(crate::TableUnit {
                name: "k".into(),
                scale: 1e3,
                offset: 0.0,
            }),
        );
        assert!(stimulus_drivable(&vr("b"), &b, &scaled, set).is_err());
        // Other signals still drive Real inputs only; Strings take no stimulus at all.
        let e = stimulus_drivable(&vr("b"), &b, &Signal::Constant { value: 1.0 }, set).unwrap_err();
        assert_eq!(
            e.to_string(),
            "a stimulus drives Real inputs; `m.b` is a Boolean"
        );
        let text = disc(BaseType::String);
        assert!(stimulus_drivable(&vr("s"), &text, &hold, set).is_err());
        let r = real(Causality::Input);
        assert_eq!(
            stimulus_drivable(&vr("u"), &r, &linear, StimulusMode::Add),
            Ok(BaseType::Real)
        );
    }

    #[test]
    fn events_set_inputs_of_every_type_and_add_only_to_reals_and_integers() {
        let disc = |t| sv(Causality::Input, Variability::Discrete, t);
        let (set, add) = (EventAction::Set, EventAction::Add);
        let r = real(Causality::Input);
        assert_eq!(
            event_value(&vr("u"), &r, add, &Value::Integer(2)),
            Ok(Value::Real(2.0))
        );
        let i = disc(BaseType::Integer);
        assert_eq!(
            event_value(&vr("n"), &i, add, &Value::Integer(-3)),
            Ok(Value::Integer(-3))
        );
        let e = event_value(&vr("n"), &i, set, &Value::Real(0.5)).unwrap_err();
        assert!(matches!(e, BindingError::WrongValue { .. }), "{e}");
        let b = disc(BaseType::Boolean);
        assert_eq!(
            event_value(&vr("b"), &b, set, &Value::Boolean(true)),
            Ok(Value::Boolean(true))
        );
        let e = event_value(&vr("b"), &b, add, &Value::Boolean(true)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`+=` adds to Real and Integer inputs; `m.b` is a Boolean (set it with `=`)"
        );
        let s = disc(BaseType::String);
        assert_eq!(
            event_value(&vr("s"), &s, set, &Value::String("on".into())),
            Ok(Value::String("on".into()))
        );
        assert!(event_value(&vr("s"), &s, add, &Value::String("x".into())).is_err());
        let e = event_value(&vr("y"), &real(Causality::Output), set, &Value::Real(1.0));
        assert!(matches!(e, Err(BindingError::NotInput { .. })), "{e:?}");
    }

    #[test]
    fn an_input_has_one_driver_and_events_only_change_undriven_inputs() {
        assert_eq!(one_driver(&vr("u"), Driver::Connection, None), Ok(()));
        assert_eq!(one_driver(&vr("u"), Driver::Event, None), Ok(()));
        let e = one_driver(
            &vr("u"),
            Driver::Stimulus,
            Some((Driver::Connection, Some("t.dipc:3".into()))),
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "`m.u` is already driven by the connection at t.dipc:3"
        );
        let e = one_driver(&vr("u"), Driver::Event, Some((Driver::Stimulus, None))).unwrap_err();
        assert_eq!(
            e.to_string(),
            "an event cannot change `m.u`: it is driven by the stimulus"
        );
    }

    #[test]
    fn every_typed_variable_is_logged_and_metrics_need_reals() {
        assert_eq!(loggable(&vr("y"), &real(Causality::Output)), Ok(()));
        let b = sv(Causality::Output, Variability::Discrete, BaseType::Boolean);
        assert_eq!(loggable(&vr("b"), &b), Ok(()));
        let s = sv(Causality::Output, Variability::Discrete, BaseType::String);
        assert_eq!(loggable(&vr("s"), &s), Ok(()));
        assert_eq!(metric_signal(&vr("y"), &real(Causality::Output)), Ok(()));
        let e = metric_signal(&vr("b"), &b).unwrap_err();
        assert_eq!(
            e.to_string(),
            "metrics need a Real signal; `m.b` is a Boolean"
        );
    }
}
