//! The trace of a run: what the master records while it steps (logged rows per instance,
//! metric samples, stimulus samples, String logs), in [`Column`]s the MCAP writer reads as they
//! grow.

use super::*;

/// One logged variable of an instance channel.
#[derive(Debug, Clone)]
pub struct LoggedVar {
    pub name: String,
    pub kind: Kind,
    pub unit: Option<String>,
    pub description: Option<String>,
}

/// The logged (decimated) rows of one instance.
#[derive(Debug, Clone)]
pub struct LoggedInstance {
    pub instance: String,
    pub model_name: String,
    pub vars: Vec<LoggedVar>,
    /// Row-major, `vars.len()` values per logged point (integers and booleans stored as f64;
    /// a String as the index of its value in `strings`, NaN when it could not be kept);
    /// shared with the MCAP writer thread while the run goes on.
    pub rows: Arc<Column>,
    /// Per variable, the values of a String variable, stored when they change (`None` for the
    /// other types).
    pub strings: Vec<Option<Arc<StringColumn>>>,
}

impl LoggedInstance {
    /// Logged String value `e` of variable `j` (a row's value for it), `None` if not kept.
    pub fn string(&self, j: usize, e: f64) -> Option<String> {
        let col = self.strings.get(j)?.as_ref()?;
        if e.is_nan() || e < 0.0 || e as usize >= col.len() {
            return None;
        }
        let mut out = Vec::new();
        col.read_into(e as usize, &mut out);
        Some(String::from_utf8_lossy(&out).into_owned())
    }
}

/// One metric of the plan, evaluated while the run goes on from its signal's full-rate values at
/// points `0 ..= completed` (in bounded memory: [`Accumulator`]; fed a block of points at a time,
/// complete when the run has ended).
#[derive(Debug, Clone)]
pub struct MetricTrace {
    pub var: VarRef,
    pub accumulator: Accumulator,
    /// A `recovered` metric's further signals (`Metric::recovery_bounds`), in plan order.
    pub bounds: Vec<BoundTrace>,
    /// Its signal in the [`MetricBlock`].
    pub(super) signal: usize,
}

/// One further signal of a `recovered` metric, with the accumulator of its own verdict.
#[derive(Debug, Clone)]
pub struct BoundTrace {
    pub accumulator: Accumulator,
    pub(super) signal: usize,
}

/// The exact samples applied to one input target, points `0 .. completed`.
#[derive(Debug, Clone)]
pub struct StimulusTrace {
    pub target: VarRef,
    /// The stimulus/noise part added by the master (see the algorithm document).
    pub values: Arc<Column>,
    /// The value passed to fmi2SetReal (pushed after `values`: its length is what is complete).
    pub applied: Arc<Column>,
}

/// Everything a run produced, in memory.
#[derive(Debug, Clone)]
pub struct Trace {
    pub start: f64,
    pub step: f64,
    pub n_steps: u64,
    /// The times of the communication points (a shorter final step ends at stop).
    pub grid: Grid,
    /// Index of the last communication point whose outputs were read (`None`: initialization
    /// did not complete).
    pub completed: Option<u64>,
    pub decimation: u32,
    /// Indices k of the logged rows, shared by all instances (as f64, exact below 2^53), pushed
    /// after the rows' values: its length is the number of complete rows.
    pub logged_k: Arc<Column>,
    pub instances: Vec<LoggedInstance>,
    /// The plan's metrics, in plan order.
    pub metrics: Vec<MetricTrace>,
    pub stimuli: Vec<StimulusTrace>,
    pub messages: Vec<LogRecord>,
}

impl Trace {
    /// `t_k` exactly as the master computes it.
    pub fn time(&self, k: u64) -> f64 {
        self.grid.point(k)
    }
    /// Full-rate times `t_0 ..= t_completed`.
    pub fn times(&self) -> Vec<f64> {
        match self.completed {
            Some(c) => (0..=c).map(|k| self.time(k)).collect(),
            None => Vec::new(),
        }
    }
    /// Tell the loop that nobody reads the rows and samples (e.g. the MCAP file could not be
    /// created): streaming pushes then never wait for a reader.
    pub fn close_columns(&self) {
        self.logged_k.close();
        for i in &self.instances {
            i.rows.close();
        }
        for s in &self.stimuli {
            s.values.close();
            s.applied.close();
        }
    }

    /// Each metric's value over the points that ran (plan order).
    pub fn metric_values(&self) -> Vec<(String, Result<f64, MetricError>)> {
        self.metrics
            .iter()
            .map(|m| {
                // Recovered only if every bound recovered: the minimum of the 1/0 verdicts.
                let value = m.accumulator.finish().and_then(|own| {
                    m.bounds
                        .iter()
                        .try_fold(own, |all, b| Ok(all.min(b.accumulator.finish()?)))
                });
                (m.accumulator.name().to_string(), value)
            })
            .collect()
    }
    /// Logged values of `instance.variable` at the logged points (`None` also when the trace
    /// kept no whole rows: [`Retention::Stream`] or [`Retention::Discard`]).
    pub fn logged(&self, instance: &str, variable: &str) -> Option<Vec<f64>> {
        if self.logged_k.is_ring() || self.logged_k.capacity() == 0 {
            return None;
        }
        let li = self.instances.iter().find(|i| i.instance == instance)?;
        let j = li.vars.iter().position(|v| v.name == variable)?;
        let w = li.vars.len();
        Some(
            (0..self.logged_k.len())
                .map(|r| li.rows.get(r * w + j))
                .collect(),
        )
    }
}

/// The row value of a logged String: the index of `value` in `col`, stored anew only when it
/// differs from the last one; NaN from the first value that found no room on (point `k`).
#[inline]
pub(super) fn log_string(col: &StringColumn, value: &[u8], k: u64) -> f64 {
    if col.refused_at().is_some() {
        return f64::NAN;
    }
    let n = col.len();
    if n > 0 && col.equals(n - 1, value) {
        return (n - 1) as f64;
    }
    col.push(value).map_or_else(
        || {
            col.note_refused_point(k);
            f64::NAN
        },
        |e| e as f64,
    )
}
