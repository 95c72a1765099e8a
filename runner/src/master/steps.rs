//! What the master does with the status of each fmi2DoStep (docs/master-algorithm.md, "Step
//! statuses"): [`step_instance`] maps it to going on, a [`Termination`] (the FMU asked to end) or
//! a [`RunFailure`]; [`StepWarnings`] counts fmi2Warning returns in the loop without allocating;
//! after the run, those counts and the String values that could not be kept whole
//! ([`string_notes`]) become `/log` records. A NaN read after a step is named out of the loop's
//! way by `Prepared::nan_output`.

use std::collections::BTreeMap;

use fmi2_md::BaseType;

use super::{Prepared, RunFailure, STRING_CAPACITY};
use fmi2_import::{Fmu, Instance, LogRecord};

/// An FMU asked to end the simulation: fmi2DoStep returned fmi2Discard and
/// fmi2GetBooleanStatus(fmi2Terminated) was true. The run ends cleanly at the last communication
/// point every instance reached (docs/master-algorithm.md, "Step statuses").
#[derive(Debug, Clone, PartialEq)]
pub struct Termination {
    pub instance: String,
    /// `t_k`, the start of the step that returned fmi2Discard.
    pub step_from: f64,
    /// fmi2GetRealStatus(fmi2LastSuccessfulTime) (NaN when the FMU does not answer).
    pub last_successful_time: f64,
    /// The FMU reached `t_{k+1}` before asking: the step counts, point `k + 1` is the last one.
    /// Otherwise point `k` is.
    pub step_completed: bool,
}

impl std::fmt::Display for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "instance `{}` asked to end the simulation (fmi2DoStep from t = {} s returned \
             fmi2Discard with fmi2Terminated true",
            self.instance, self.step_from
        )?;
        if !self.last_successful_time.is_nan() {
            write!(
                f,
                ", fmi2LastSuccessfulTime = {} s",
                self.last_successful_time
            )?;
        }
        f.write_str(")")
    }
}

/// `/log` warnings about String values the master could not keep whole: values cut to
/// [`STRING_CAPACITY`], and logged variables whose change log ran out of room.
pub(super) fn string_notes(p: &Prepared, fmus: &BTreeMap<String, Fmu>) -> Vec<LogRecord> {
    let mut out = Vec::new();
    let note = |instance: &str, time: f64, message: String| LogRecord {
        time,
        instance: instance.to_string(),
        status: fmi2_import::Status::Warning,
        category: "master".into(),
        message,
    };
    for (i, name) in p.names.iter().enumerate() {
        let md = fmus[name].description();
        let var_name = |vr: u32| {
            md.variables()
                .iter()
                .find(|v| v.value_reference == vr && v.base_type() == Some(BaseType::String))
                .map_or_else(|| format!("vr {vr}"), |v| v.name.clone())
        };
        for (vr, buf) in p.outs[i].s_vr.iter().zip(&p.outs[i].s_val) {
            if buf.truncated {
                out.push(note(
                    name,
                    p.trace.start,
                    format!(
                        "String output `{}` had values longer than {STRING_CAPACITY} bytes; the \
                         master kept, logged and passed on their first {STRING_CAPACITY} bytes",
                        var_name(*vr)
                    ),
                ));
            }
        }
    }
    for li in &p.trace.instances {
        for (j, col) in li.strings.iter().enumerate() {
            let Some(col) = col else { continue };
            let Some(k) = col.refused_point() else {
                continue;
            };
            let t = p.trace.time(k);
            out.push(note(
                &li.instance,
                t,
                format!(
                    "String output `{}` changed more than its log holds ({} bytes of changes, or too many): \
                     from t = {t} s on it is logged as an empty string",
                    li.vars[j].name,
                    col.byte_capacity()
                ),
            ));
        }
    }
    out
}

/// fmi2Warning returns of fmi2DoStep per instance: how many, and the first step's time. Counted
/// in the loop (no allocation), turned into `/log` records after the run.
pub(super) struct StepWarnings {
    per_instance: Vec<(u64, f64)>,
}

impl StepWarnings {
    pub(super) fn new(n: usize) -> StepWarnings {
        StepWarnings {
            per_instance: vec![(0, f64::NAN); n],
        }
    }

    #[inline]
    fn note(&mut self, i: usize, t: f64) {
        let (n, first) = &mut self.per_instance[i];
        if *n == 0 {
            *first = t;
        }
        *n += 1;
    }

    pub(super) fn records(&self, names: &[String]) -> Vec<LogRecord> {
        self.per_instance
            .iter()
            .zip(names)
            .filter(|((n, _), _)| *n > 0)
            .map(|(&(n, first), name)| LogRecord {
                time: first,
                instance: name.clone(),
                status: fmi2_import::Status::Warning,
                category: "master".into(),
                message: format!(
                    "fmi2DoStep returned fmi2Warning {n} time{} (first in the step from t = \
                     {first} s); the run went on",
                    if n == 1 { "" } else { "s" }
                ),
            })
            .collect()
    }
}

impl Prepared {
    /// The failure of a read that brought a NaN: the first NaN output of instance `i`.
    #[cold]
    #[inline(never)]
    pub(super) fn nan_output(
        &self,
        i: usize,
        inst: &Instance,
        step_from: f64,
        t: f64,
    ) -> RunFailure {
        let o = &self.outs[i];
        let j = o.r_val.iter().position(|x| x.is_nan()).unwrap_or(0);
        let vr = o.r_vr[j];
        let md = inst.fmu().description();
        let variable = md
            .variables()
            .iter()
            .find(|v| v.value_reference == vr && v.real.is_some())
            .map(|v| v.name.clone())
            .unwrap_or_else(|| format!("vr {vr}"));
        RunFailure::NaN {
            instance: self.names[i].clone(),
            variable,
            time: t,
            step_from,
        }
    }
}

/// What one fmi2DoStep did, when it did not fail.
pub(super) enum Stepped {
    Done,
    Ended(Termination),
}

/// `t_last` reached the communication point `t_next` (up to rounding in the FMU's own clock).
fn reached(t_last: f64, t_next: f64, h: f64) -> bool {
    (t_last - t_next).abs() <= 1e-6 * h
}

/// One fmi2DoStep of instance `i` from `t` over `h`, with the statuses mapped as in
/// docs/master-algorithm.md: OK goes on; Warning is counted and goes on; Discard ends the run
/// when the FMU asks to terminate and fails it otherwise; Pending, Error and Fatal fail it.
#[inline]
pub(super) fn step_instance(
    inst: &mut Instance,
    i: usize,
    t: f64,
    h: f64,
    warnings: &mut StepWarnings,
) -> Result<Stepped, RunFailure> {
    use fmi2_import::Status;
    match inst.do_step(t, h) {
        Ok(Status::Warning) => {
            warnings.note(i, t);
            Ok(Stepped::Done)
        }
        Ok(_) => Ok(Stepped::Done),
        Err(e) if e.status == Status::Discard => {
            if !inst.terminated_status()? {
                return Err(RunFailure::Discarded(e));
            }
            // The FMU may not answer; then the step is taken as not done.
            let last = inst.last_successful_time().unwrap_or(f64::NAN);
            Ok(Stepped::Ended(Termination {
                instance: e.instance,
                step_from: t,
                last_successful_time: last,
                step_completed: reached(last, t + h, h),
            }))
        }
        Err(e) if e.status == Status::Pending => Err(RunFailure::Pending(e)),
        Err(e) => Err(e.into()),
    }
}
