//! The resolved experiment plan: the one data structure the DSL produces and the runner consumes.
//!
//! Everything in a plan is explicit and already checked: FMU paths are absolute, variables are named
//! exactly (no globs), enumeration literals are integers, units are converted to SI, sweeps and
//! variants are expanded into a flat list of [`Run`]s. The JSON form (`dipc plan EXP --json`) is
//! described by `schemas/plan.schema.json`; the Python referee (fmpy suite) reads the same JSON.
//! [`results`] is the other contract: `<plan>.metrics.json`, what a run of the plan produced
//! (`schemas/results.schema.json`).
//!
//! Data flow: `dsl` lowers text to a [`Plan`]; `runner` executes each [`Run`] of it. Neither side
//! adds meaning the other does not know about: a field here is the whole contract.

pub mod binding;
pub mod expect;

use serde::{Deserialize, Serialize};

pub mod hash;
pub mod markers;
pub mod pattern;
pub mod presentation;
pub mod results;
pub mod shard;

pub use presentation::{DisplayUnit, Plot, PlotSignal, Presentation};

/// Version of the plan format, bumped on any incompatible change.
pub const PLAN_VERSION: u32 = 1;

/// A complete, resolved experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    /// Always [`PLAN_VERSION`].
    pub version: u32,
    /// Experiment name (file stem of the script by default); names output files.
    pub name: String,
    /// The experiment's source text and path, recorded in the MCAP metadata.
    #[serde(default)]
    pub source: Option<Source>,
    /// FMU instances, in declaration order.
    pub instances: Vec<Instance>,
    /// Parameter / start-value assignments applied before initialization, in order.
    #[serde(default)]
    pub parameters: Vec<Assignment>,
    /// Output → input connections, in the order used by Gauss–Seidel.
    #[serde(default)]
    pub connections: Vec<Connection>,
    /// Signals driving unconnected inputs.
    #[serde(default)]
    pub stimuli: Vec<Stimulus>,
    /// Timed changes of input values.
    #[serde(default)]
    pub events: Vec<Event>,
    pub simulation: Simulation,
    pub logging: Logging,
    #[serde(default)]
    pub metrics: Vec<Metric>,
    #[serde(default)]
    pub expectations: Vec<Expectation>,
    /// The runs to execute: at least one. Variants, sweep points and seed repetitions, expanded.
    pub runs: Vec<Run>,
    /// Plots and display units for people ([`presentation`]); the runner ignores it.
    #[serde(default, skip_serializing_if = "Presentation::is_empty")]
    pub presentation: Presentation,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Source {
    pub path: String,
    pub text: String,
}

/// One FMU instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Instance {
    /// Instance name, unique in the plan (`plant`, `ctrl`).
    pub name: String,
    /// Absolute path of the `.fmu` archive.
    pub fmu: String,
}

/// `instance.variable`, both names exact.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VarRef {
    pub instance: String,
    pub variable: String,
}

impl std::fmt::Display for VarRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}.{}", self.instance, self.variable)
    }
}

/// A typed value; enumeration items are already resolved to their integer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl std::fmt::Display for Value {
    /// As a script writes it: `0.5`, `3`, `true`, `"text"` (an enumeration shows its integer).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Real(x) => write!(f, "{x}"),
            Value::Integer(i) => write!(f, "{i}"),
            Value::Boolean(b) => write!(f, "{b}"),
            Value::String(s) => write!(f, "{s:?}"),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Assignment {
    pub target: VarRef,
    pub value: Value,
}

/// `from` (an output) drives `to` (an input): `to = gain * from + offset + noise`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Connection {
    pub from: VarRef,
    pub to: VarRef,
    #[serde(default = "one")]
    pub gain: f64,
    #[serde(default)]
    pub offset: f64,
    /// Additive measurement noise, sampled once per communication step.
    #[serde(default)]
    pub noise: Option<Noise>,
}

fn one() -> f64 {
    1.0
}

/// White Gaussian noise. The runner logs every sample it applies (MCAP channel `/stimulus/...`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Noise {
    pub level: NoiseLevel,
    /// The experiment's seed. The generator's key is a hash of this seed, the source's
    /// [`NoiseSourceId`] and the run's `seed_offset` (`docs/stimuli.md`), so two sources or two
    /// repetitions never share a stream, whatever seeds the author picks.
    pub seed: u64,
}

/// What a noise source is attached to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum NoiseSite {
    /// The `noise` of a connection, named by the connection's input (`to`): an input has one
    /// connection at most.
    Connection,
    /// A stimulus whose signal is `noise`, named by its target; [`Plan::check`] refuses two noise
    /// stimuli on one input.
    Stimulus,
}

impl NoiseSite {
    /// The word that enters the generator's key (`docs/stimuli.md`).
    pub fn as_str(self) -> &'static str {
        match self {
            NoiseSite::Connection => "connection",
            NoiseSite::Stimulus => "stimulus",
        }
    }
}

/// The identity of a noise source within its plan: unique there ([`Plan::check`]), and one of the
/// three inputs of its generator's key (with the seed and the run's `seed_offset`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct NoiseSourceId<'a> {
    pub site: NoiseSite,
    pub target: &'a VarRef,
}

impl<'a> NoiseSourceId<'a> {
    pub fn connection(to: &'a VarRef) -> Self {
        NoiseSourceId {
            site: NoiseSite::Connection,
            target: to,
        }
    }
    pub fn stimulus(target: &'a VarRef) -> Self {
        NoiseSourceId {
            site: NoiseSite::Stimulus,
            target,
        }
    }
}

impl std::fmt::Display for NoiseSourceId<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} `{}`", self.site.as_str(), self.target)
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum NoiseLevel {
    /// Standard deviation in the signal's SI unit.
    Std(f64),
    /// Signal-to-noise ratio in dB relative to a stated signal power (mean square, SI unit²):
    /// `std = sqrt(signal_power / 10^(snr_db/10))`.
    Snr { snr_db: f64, signal_power: f64 },
}

/// A signal applied to an input (`mode = set`) or added to what drives it (`mode = add`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stimulus {
    pub target: VarRef,
    pub signal: Signal,
    #[serde(default)]
    pub mode: StimulusMode,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StimulusMode {
    #[default]
    Set,
    Add,
}

/// Time signals, all in SI units, `t` in seconds of simulation time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Signal {
    Constant {
        value: f64,
    },
    /// `before` for t < time, `after` from time on.
    Step {
        time: f64,
        before: f64,
        after: f64,
    },
    /// 0 before `start`, then `slope * (t - start)`, held at `slope * (stop - start)` after `stop`.
    Ramp {
        start: f64,
        slope: f64,
        #[serde(default)]
        stop: Option<f64>,
    },
    /// `offset + amplitude * sin(2π freq_hz t + phase)`.
    Sine {
        amplitude: f64,
        freq_hz: f64,
        #[serde(default)]
        phase: f64,
        #[serde(default)]
        offset: f64,
    },
    /// `amplitude` during [start + k·period, start + k·period + width), else 0; without a
    /// period, one pulse: `amplitude` during [start, start + width).
    PulseTrain {
        amplitude: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        period: Option<f64>,
        width: f64,
        #[serde(default)]
        start: f64,
    },
    Noise(Noise),
    /// A column of a CSV file, read once when the run is set up: the first column is the time
    /// in s (strictly increasing), the first row names the columns, `column` is one of them (its
    /// values in the input's unit unless `unit` says otherwise). Between rows: [`Interpolation`]; before the first and after
    /// the last row the end values hold (`docs/stimuli.md`).
    Table {
        /// Absolute path of the CSV file (the DSL resolves it against the script's directory).
        file: String,
        column: String,
        #[serde(default)]
        interpolation: Interpolation,
        /// The column's values are in another unit than the input's (the DSL's `unit`
        /// argument): the input gets `scale · cell + offset`. Absent: the cells are in the
        /// input's unit and are used as they are.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        unit: Option<TableUnit>,
    },
}

/// The unit of a [`Signal::Table`]'s column, and the affine map from it to the input's unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableUnit {
    /// The unit's name as written in the script (for messages and the report).
    pub name: String,
    pub scale: f64,
    #[serde(default)]
    pub offset: f64,
}

/// How a [`Signal::Table`] goes from one row to the next.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// Straight lines between the rows.
    #[default]
    Linear,
    /// Each row's value until the next row's time (zero-order hold).
    Hold,
}

/// At given times (or every period), set or add a value to an input.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Event {
    pub target: VarRef,
    pub action: EventAction,
    /// The value set or added, in the input's base type (enumeration items as their integer;
    /// `add` only on Reals and Integers, [`binding::event_value`]). In JSON a Real is a plain
    /// number, as in plans before typed events; the other types are written like
    /// [`Value`]s (`{"integer": 2}`, `{"boolean": true}`, `{"string": "on"}`).
    #[serde(with = "event_value")]
    pub value: Value,
    pub when: EventTimes,
}

/// `Event::value` in JSON: a Real as a plain number, any other [`Value`] tagged.
mod event_value {
    use super::Value;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Repr {
        Number(f64),
        Typed(Value),
    }

    pub fn serialize<S: Serializer>(v: &Value, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Value::Real(x) => s.serialize_f64(*x),
            other => other.serialize(s),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Value, D::Error> {
        Ok(match Repr::deserialize(d)? {
            Repr::Number(x) => Value::Real(x),
            Repr::Typed(v) => v,
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventAction {
    Set,
    Add,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum EventTimes {
    /// Explicit times in seconds.
    At(Vec<f64>),
    /// `first, first + period, ...` up to the stop time.
    Every { first: f64, period: f64 },
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Simulation {
    pub start: f64,
    pub stop: f64,
    /// Communication step. Times are `start + k * step`, computed from the integer k (no
    /// accumulated drift); when `stop - start` is not a whole number of steps, one shorter final
    /// step ends the run at `stop` ([`Simulation::grid`]).
    pub step: f64,
    #[serde(default)]
    pub algorithm: Algorithm,
    /// Relative tolerance for the FMUs' own solvers, passed to `fmi2SetupExperiment`
    /// (`toleranceDefined` true); `None`: not defined, the FMU chooses.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
}

impl Simulation {
    /// The number n of communication steps, when `stop - start` is a whole number of steps:
    /// `|start + n·step − stop| ≤ 1e-9·step` plus a few ulps of the largest time involved (the
    /// rounding of `start + n·step` itself). The error text says what to change.
    pub fn whole_steps(&self) -> Result<u64, String> {
        let (start, stop, h) = (self.start, self.stop, self.step);
        let span = stop - start;
        let steps = span / h;
        if !(steps.is_finite() && steps < 1.8e19) {
            return Err(format!(
                "simulation span {span} s over step {h} s gives {steps} steps (too many)"
            ));
        }
        let n = steps.round();
        let tol = 1e-9 * h + 8.0 * f64::EPSILON * start.abs().max(stop.abs());
        if n < 1.0 || (start + n * h - stop).abs() > tol {
            let lo = steps.floor().max(1.0);
            let hi = steps.ceil().max(1.0);
            let near = |k: f64| start + k * h;
            let hint = if lo == hi {
                format!("stop = {}", near(lo))
            } else {
                format!("stop = {} or {}", near(lo), near(hi))
            };
            return Err(format!(
                "simulation stop − start = {span} s is not a whole number of steps of {h} s \
                 ({steps} steps); use {hint}, or a step that divides the duration"
            ));
        }
        Ok(n as u64)
    }
}

/// Tolerance, as a fraction of the communication step, within which an event time counts as a
/// communication point (and as inside `[start, stop]`).
pub const GRID_TOLERANCE: f64 = 1e-9;

/// Tolerance (s) of metric window edges against the communication points `start + k·step`.
pub const WINDOW_TOLERANCE: f64 = 1e-9;

/// Why an event time does not map to a communication point (see [`Simulation::grid_index`]).
#[derive(Debug, Clone, PartialEq)]
pub enum GridError {
    /// Not finite, or outside `[start, stop]`.
    Outside { time: f64, start: f64, stop: f64 },
    /// Between the communication points `below` and `above`.
    OffGrid { time: f64, below: f64, above: f64 },
    /// An `every` period that is not finite, or shorter than one communication step.
    Period { period: f64, step: f64 },
}

impl std::fmt::Display for GridError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            GridError::Outside { time, start, stop } => {
                write!(f, "time {time} s is outside the run [{start}, {stop}] s")
            }
            GridError::OffGrid { time, below, above } => write!(
                f,
                "time {time} s is not a communication point; the nearest are {below} s and {above} s"
            ),
            GridError::Period { period, step } => write!(
                f,
                "period {period} s is shorter than one communication step ({step} s)"
            ),
        }
    }
}

/// The communication points of a run: `t_k = start + k·step` for k < n, and `t_n = last`,
/// which is `start + n·step` when the span is a whole number of steps and `stop` when the final
/// step is shorter (as fmpy and fmusim end such a run). Computed once, `Copy`, so the loop and the
/// writers ask it for a time without dividing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    pub start: f64,
    pub step: f64,
    /// The number n of communication steps, the shorter final one included.
    pub n: u64,
    /// `t_n`.
    pub last: f64,
    /// Whether the final step is shorter than `step`.
    pub short_final_step: bool,
}

impl Grid {
    /// Time of communication point k (0..=n).
    #[inline]
    pub fn point(&self, k: u64) -> f64 {
        if k >= self.n {
            self.last
        } else {
            self.start + k as f64 * self.step
        }
    }

    /// Whether an FMU is handed two step sizes (whole steps and a shorter final one), which
    /// needs `canHandleVariableCommunicationStepSize`. A run of one shorter step uses one size.
    pub fn needs_variable_step(&self) -> bool {
        self.short_final_step && self.n > 1
    }
}

impl Simulation {
    /// The grid of communication points: whole steps while they fit (within the tolerance of
    /// [`Simulation::whole_steps`]), then, when the span is not a whole number of steps, one
    /// shorter step to `stop`.
    pub fn grid(&self) -> Grid {
        let (start, stop, h) = (self.start, self.stop, self.step);
        let steps = (stop - start) / h;
        let n = steps.round();
        // Whole when start + n·h is stop within 1e-9 of the step plus the rounding of the
        // product, or within fmpy's `isclose` (1e-9 of the time itself), so that a remainder
        // fmpy takes for rounding does not become a step of 1e-7 s here.
        let whole = start + n * h;
        let tol = (1e-9 * h + 8.0 * f64::EPSILON * start.abs().max(stop.abs()))
            .max(1e-9 * whole.abs().max(stop.abs()));
        if n >= 1.0 && (whole - stop).abs() <= tol {
            return Grid {
                start,
                step: h,
                n: n as u64,
                last: start + n * h,
                short_final_step: false,
            };
        }
        // Whole steps that end before stop (by more than the tolerance), then the short one.
        let mut whole = steps.floor().max(0.0);
        while whole > 0.0 && start + whole * h >= stop - tol {
            whole -= 1.0;
        }
        Grid {
            start,
            step: h,
            n: whole as u64 + 1,
            last: stop,
            short_final_step: true,
        }
    }

    /// The number n of communication steps, a shorter final one included ([`Simulation::grid`]).
    pub fn step_count(&self) -> u64 {
        self.grid().n
    }

    /// Time of communication point k ([`Grid::point`]).
    pub fn point(&self, k: u64) -> f64 {
        self.grid().point(k)
    }

    /// The index k (0..=n) of the communication point at `time`, within
    /// [`GRID_TOLERANCE`]`·step`. This is the rule the runner applies to event times.
    pub fn grid_index(&self, time: f64) -> Result<u64, GridError> {
        let g = self.grid();
        let (start, step, n) = (self.start, self.step, g.n);
        let tol = GRID_TOLERANCE * step;
        let stop = g.point(n);
        if !(time.is_finite() && time >= start - tol && time <= stop + tol) {
            return Err(GridError::Outside { time, start, stop });
        }
        // The stop point first: after a shorter final step it is nearer t_{n-1} than t_n in
        // units of the step, and rounding would miss it.
        let k = if (time - g.last).abs() <= tol {
            n
        } else {
            ((time - start) / step).round().clamp(0.0, n as f64) as u64
        };
        if (g.point(k) - time).abs() > tol {
            let below = ((time - start) / step).floor().clamp(0.0, n as f64) as u64;
            return Err(GridError::OffGrid {
                time,
                below: g.point(below),
                above: g.point((below + 1).min(n)),
            });
        }
        Ok(k)
    }

    /// Calls `each` with the communication point of every occurrence of `when`, in order: the
    /// listed times, or `first, first + period, …` (computed as `first + i·period`) while not past
    /// the stop. The error carries the index of the failing occurrence (0 = the first time). An
    /// `every` must have a finite period of at least one step, and its first time inside the run.
    pub fn event_points(
        &self,
        when: &EventTimes,
        mut each: impl FnMut(u64),
    ) -> Result<(), (usize, GridError)> {
        match *when {
            EventTimes::At(ref times) => {
                for (i, &t) in times.iter().enumerate() {
                    each(self.grid_index(t).map_err(|e| (i, e))?);
                }
            }
            EventTimes::Every { first, period } => {
                let tol = GRID_TOLERANCE * self.step;
                if !(period.is_finite() && period >= self.step - tol) {
                    let e = GridError::Period {
                        period,
                        step: self.step,
                    };
                    return Err((0, e));
                }
                let stop = self.point(self.step_count()) + tol;
                each(self.grid_index(first).map_err(|e| (0, e))?);
                // Each occurrence lands on a later point (or fails), so at most n + 1 rounds.
                for i in 1usize.. {
                    let t = first + i as f64 * period;
                    if t > stop {
                        break;
                    }
                    each(self.grid_index(t).map_err(|e| (i, e))?);
                }
            }
        }
        Ok(())
    }

    /// `Ok` when a metric window lies inside the run, `[start, start + n·step]`, and holds at least
    /// one communication point, both within [`WINDOW_TOLERANCE`] (the runner's rule for windows).
    pub fn check_window(&self, w: &Window) -> Result<(), String> {
        let tol = WINDOW_TOLERANCE;
        let (first, last) = (self.start, self.point(self.step_count()));
        if !(w.from.is_finite() && w.to.is_finite() && w.from <= w.to) {
            return Err(format!("window [{}, {}] s is empty", w.from, w.to));
        }
        if w.from < first - tol || w.to > last + tol {
            return Err(format!(
                "window [{}, {}] s reaches outside the run [{first}, {last}] s",
                w.from, w.to
            ));
        }
        // The first point at or after `from - tol`, then: is it at or before `to + tol`?
        let n = self.step_count();
        let guess = ((w.from - tol - first) / self.step)
            .ceil()
            .clamp(0.0, n as f64) as u64;
        let mut k = guess.saturating_sub(1);
        while k < n && self.point(k) < w.from - tol {
            k += 1;
        }
        if !(self.point(k) >= w.from - tol && self.point(k) <= w.to + tol) {
            return Err(format!(
                "window [{}, {}] s holds no communication point (step {} s)",
                w.from, w.to, self.step
            ));
        }
        Ok(())
    }
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Algorithm {
    /// Instances stepped in declaration order; each input is refreshed from the latest outputs
    /// just before its instance steps.
    #[default]
    GaussSeidel,
    /// All inputs refreshed from the outputs of the previous communication point, then all step.
    Jacobi,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Logging {
    /// Whether a run writes its log (`log none` in the DSL: metrics only). Absent in older plans,
    /// which all wrote an MCAP file.
    #[serde(default)]
    pub output: LogOutput,
    /// MCAP file name pattern, relative to the output directory: `{plan}` is replaced by the plan
    /// name and `{run}` by the run name ([`Plan::mcap_file_name`]; default [`DEFAULT_MCAP_FILE`]).
    pub file: String,
    /// Variables to log, exact names. Empty means every output of every instance.
    #[serde(default)]
    pub variables: Vec<VarRef>,
    /// Log every n-th communication point (1 = all). The initial point is always logged.
    #[serde(default = "one_u32")]
    pub decimation: u32,
}

fn one_u32() -> u32 {
    1
}

/// Where a run's log goes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LogOutput {
    /// One MCAP file per run (`Logging::file`).
    #[default]
    Mcap,
    /// No file and no logged variables: the run records only what its metrics read (a large
    /// sweep that needs only its metrics table).
    None,
}

/// The MCAP file pattern of a plan without `log to`: named after the plan, so that experiments
/// sharing an output directory never write each other's files (`x.mcap` for a single run,
/// `x-<run>.mcap` for several).
pub const DEFAULT_MCAP_FILE: &str = "{plan}.mcap";

impl Logging {
    /// `false` for `log none`: the runner creates no file and keeps no logged rows.
    pub fn writes_file(&self) -> bool {
        self.output == LogOutput::Mcap
    }
}

/// A metric computed on a logged signal over the full-rate trajectory (not the decimated one).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Metric {
    /// Unique name, used by expectations and report columns (`ts_theta1`).
    pub name: String,
    pub signal: VarRef,
    pub kind: MetricKind,
    /// Reference value the error is taken against (default 0).
    #[serde(default)]
    pub reference: f64,
    /// Time window the metric looks at; defaults to the whole run.
    #[serde(default)]
    pub window: Option<Window>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Window {
    pub from: f64,
    pub to: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MetricKind {
    /// First time after which |e| stays inside the band until the window end; seconds from window start.
    SettlingTime { band: Band },
    /// max |e| over the window.
    Overshoot,
    /// mean |e| over the trailing `tail` seconds of the window.
    SteadyStateError { tail: f64 },
    /// sqrt(mean e²) over the window.
    Rmse,
    /// max |signal| (no reference).
    MaxAbs,
    /// signal value at the window end.
    Final,
    /// 1 when the run recovered, else 0: every bound's signal (the metric's `signal` with
    /// `limit`/`band`, then each of `also`) stays within its limit over the whole window and
    /// inside its band over the window's trailing `tail` seconds (`docs/metrics.md`).
    Recovered {
        /// |signal| ≤ limit over the window; `None`: no limit.
        #[serde(default)]
        limit: Option<f64>,
        /// |signal| ≤ band over the tail.
        band: f64,
        /// Length (s) of the final window, at the end of the metric window.
        tail: f64,
        /// Further signals, each with its own limit and band.
        #[serde(default)]
        also: Vec<RecoveryBound>,
    },
    /// Time (s, from the window start) at which |e| first crosses `level`, interpolated
    /// linearly between samples; `+∞` when it never does (`docs/metrics.md`).
    FirstCrossing {
        level: f64,
        #[serde(default)]
        direction: CrossingDirection,
    },
}

/// One further signal of a [`MetricKind::Recovered`] metric.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecoveryBound {
    pub signal: VarRef,
    #[serde(default)]
    pub limit: Option<f64>,
    pub band: f64,
}

/// Which crossing a [`MetricKind::FirstCrossing`] looks for.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CrossingDirection {
    /// |e| goes from ≤ level to > level (`first_exceed`).
    #[default]
    Exceeds,
    /// |e| goes from > level to ≤ level (`first_enter`).
    Enters,
}

impl Metric {
    /// Every signal the metric reads: its `signal`, then those of a recovery metric's `also`.
    pub fn signals(&self) -> impl Iterator<Item = &VarRef> {
        let also: &[RecoveryBound] = match &self.kind {
            MetricKind::Recovered { also, .. } => also,
            _ => &[],
        };
        std::iter::once(&self.signal).chain(also.iter().map(|b| &b.signal))
    }

    /// A recovery metric's further bounds (`also`), each as the one-signal `recovered` metric
    /// whose verdict it is (same name, window and tail); the metric's value is the minimum of
    /// its own verdict and theirs. Empty for every other kind.
    pub fn recovery_bounds(&self) -> Vec<(VarRef, Metric)> {
        let MetricKind::Recovered { tail, also, .. } = &self.kind else {
            return Vec::new();
        };
        also.iter()
            .map(|b| {
                let metric = Metric {
                    name: self.name.clone(),
                    signal: b.signal.clone(),
                    kind: MetricKind::Recovered {
                        limit: b.limit,
                        band: b.band,
                        tail: *tail,
                        also: Vec::new(),
                    },
                    reference: self.reference,
                    window: self.window.clone(),
                };
                (b.signal.clone(), metric)
            })
            .collect()
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Band {
    /// Percent of the peak |e| in the window.
    PercentOfPeak(f64),
    /// Absolute half-width in the signal's unit.
    Absolute(f64),
}

/// `metric op value` must hold for every run (or the runs whose name matches `runs`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Expectation {
    pub metric: String,
    pub op: CompareOp,
    pub value: f64,
    /// Exact run names this applies to; empty = all runs.
    #[serde(default)]
    pub runs: Vec<String>,
    /// The source text of the expectation, for messages.
    #[serde(default)]
    pub text: String,
    /// `mean(m) < 3 s` and the like: the bound applies to this function of the metric over each
    /// group of (selected) runs that differ only in their seed ([`expect`]), not to every run.
    /// Left out of the JSON when `None`, so plans without it read and write as before.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub aggregate: Option<Aggregate>,
}

/// What an aggregate expectation computes over the runs of one group (variant × sweep point).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Aggregate {
    Mean,
    Max,
    Min,
    /// The share (0 to 1) of the group's runs whose value is true: nonzero and not NaN (a
    /// `recovered` metric is 1 or 0).
    Fraction,
}

impl Aggregate {
    pub const ALL: [Aggregate; 4] = [
        Aggregate::Mean,
        Aggregate::Max,
        Aggregate::Min,
        Aggregate::Fraction,
    ];

    /// The word of the DSL and the JSON.
    pub fn name(self) -> &'static str {
        match self {
            Aggregate::Mean => "mean",
            Aggregate::Max => "max",
            Aggregate::Min => "min",
            Aggregate::Fraction => "fraction",
        }
    }

    /// The word back to the function (`None` for any other word).
    pub fn from_name(word: &str) -> Option<Aggregate> {
        Aggregate::ALL.into_iter().find(|a| a.name() == word)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CompareOp {
    Lt,
    Le,
    Gt,
    Ge,
}

impl CompareOp {
    pub fn holds(self, lhs: f64, rhs: f64) -> bool {
        match self {
            CompareOp::Lt => lhs < rhs,
            CompareOp::Le => lhs <= rhs,
            CompareOp::Gt => lhs > rhs,
            CompareOp::Ge => lhs >= rhs,
        }
    }
    pub fn symbol(self) -> &'static str {
        match self {
            CompareOp::Lt => "<",
            CompareOp::Le => "<=",
            CompareOp::Gt => ">",
            CompareOp::Ge => ">=",
        }
    }
}

/// One execution of the plan: a variant, a sweep point, a seed repetition, or their product.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Run {
    /// Unique, file-name safe (`LQR`, `alpha1=9,alpha2=6`, `FLQG#seed3`).
    pub name: String,
    /// Assignments applied after the plan's `parameters` (later wins).
    #[serde(default)]
    pub overrides: Vec<Assignment>,
    /// The repetition's number, one of the three inputs of every noise generator's key (with the
    /// source's seed and identity; `docs/stimuli.md`): runs with different offsets draw
    /// independent noise.
    #[serde(default)]
    pub seed_offset: u64,
    /// Labels for grouping in reports: `variant`, `sweep` coordinates, `seed`.
    #[serde(default)]
    pub labels: std::collections::BTreeMap<String, String>,
}

impl Run {
    /// A run named `name` with these overrides, repetition 0, no labels.
    pub fn new(name: impl Into<String>, overrides: Vec<Assignment>) -> Run {
        Run {
            name: name.into(),
            overrides,
            seed_offset: 0,
            labels: Default::default(),
        }
    }

    /// The run name as it appears in output file names (the runner's MCAP files): `/`, `\` and
    /// NUL become `_`. [`Plan::check`] refuses plans in which two runs share this form.
    pub fn file_safe_name(&self) -> String {
        file_safe(&self.name)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    #[error("plan JSON is invalid")]
    Json(#[from] serde_json::Error),
    #[error("plan version {found} is not supported (this build reads version {PLAN_VERSION})")]
    Version { found: u32 },
    #[error("plan is inconsistent: {0}")]
    Invalid(String),
}

impl Plan {
    pub fn from_json(text: &str) -> Result<Plan, PlanError> {
        let plan: Plan = serde_json::from_str(text)?;
        plan.check()?;
        Ok(plan)
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("plan serializes")
    }

    /// Every noise source of the plan, in plan order: the noisy connections, then the noise
    /// stimuli. Their identities are unique once [`Plan::check`] holds.
    pub fn noise_sources(&self) -> impl Iterator<Item = (NoiseSourceId<'_>, &Noise)> {
        let conns = self
            .connections
            .iter()
            .filter_map(|c| Some((NoiseSourceId::connection(&c.to), c.noise.as_ref()?)));
        let stims = self.stimuli.iter().filter_map(|s| match &s.signal {
            Signal::Noise(n) => Some((NoiseSourceId::stimulus(&s.target), n)),
            _ => None,
        });
        conns.chain(stims)
    }

    /// Structural checks that do not need the FMUs (those are the DSL checker's job).
    pub fn check(&self) -> Result<(), PlanError> {
        let bad = |m: String| Err(PlanError::Invalid(m));
        if self.version != PLAN_VERSION {
            return Err(PlanError::Version {
                found: self.version,
            });
        }
        let s = &self.simulation;
        if !(s.step.is_finite() && s.step > 0.0) {
            return bad(format!("simulation step must be > 0, got {}", s.step));
        }
        if !(s.start.is_finite() && s.stop.is_finite() && s.stop > s.start) {
            return bad(format!(
                "simulation stop ({}) must be after start ({})",
                s.stop, s.start
            ));
        }
        let steps = (s.stop - s.start) / s.step;
        if !(steps.is_finite() && steps < 1.8e19) {
            return bad(format!(
                "simulation span {} s over step {} s gives {steps} steps (too many)",
                s.stop - s.start,
                s.step
            ));
        }
        if let Some(tol) = s.tolerance {
            if !(tol.is_finite() && tol > 0.0) {
                return bad(format!(
                    "simulation tolerance must be finite and > 0, got {tol}"
                ));
            }
        }
        if self.runs.is_empty() {
            return bad("a plan needs at least one run".into());
        }
        let mut names = std::collections::BTreeSet::new();
        for i in &self.instances {
            if !names.insert(&i.name) {
                return bad(format!("instance `{}` is declared twice", i.name));
            }
        }
        let known = |v: &VarRef| names.contains(&v.instance);
        let all_refs = self
            .parameters
            .iter()
            .map(|a| &a.target)
            .chain(self.connections.iter().flat_map(|c| [&c.from, &c.to]))
            .chain(self.stimuli.iter().map(|s| &s.target))
            .chain(self.events.iter().map(|e| &e.target))
            .chain(self.logging.variables.iter())
            .chain(self.metrics.iter().flat_map(|m| m.signals()))
            .chain(
                self.runs
                    .iter()
                    .flat_map(|r| r.overrides.iter().map(|a| &a.target)),
            );
        for v in all_refs {
            if !known(v) {
                return bad(format!("`{v}` names an instance that is not declared"));
            }
        }
        let mut run_names = std::collections::BTreeSet::new();
        let mut file_names = std::collections::BTreeMap::new();
        for r in &self.runs {
            if !run_names.insert(&r.name) {
                return bad(format!("run `{}` appears twice", r.name));
            }
            if let Some(other) = file_names.insert(r.file_safe_name(), &r.name) {
                return bad(format!(
                    "runs `{other}` and `{}` would write the same files (`{}`): rename one",
                    r.name,
                    r.file_safe_name()
                ));
            }
        }
        let metric_names: std::collections::BTreeSet<_> =
            self.metrics.iter().map(|m| &m.name).collect();
        if metric_names.len() != self.metrics.len() {
            return bad("metric names must be unique".into());
        }
        for e in &self.expectations {
            if !metric_names.contains(&e.metric) {
                return bad(format!("expectation uses unknown metric `{}`", e.metric));
            }
        }
        // A noise stream is keyed by its source's identity: two sources with one identity would
        // draw the same samples if their seeds were equal. Refuse them whatever the seeds.
        let mut sources = std::collections::BTreeSet::new();
        for (id, _) in self.noise_sources() {
            if !sources.insert(id) {
                return bad(match id.site {
                    NoiseSite::Connection => {
                        format!("`{}` is driven by two noisy connections", id.target)
                    }
                    NoiseSite::Stimulus => format!(
                        "`{}` has two noise stimuli; use one noise with std = sqrt(std1² + std2²) \
                         (the sum of independent Gaussian noises)",
                        id.target
                    ),
                });
            }
        }
        if self.logging.decimation == 0 {
            return bad("logging decimation must be >= 1".into());
        }
        // `presentation` is not checked: the runner ignores it, and a plan edited by hand (runs
        // or metrics removed) keeps working; readers skip names they do not find.
        // Before the run, not after it: a window the run cannot fill is a plan error.
        for m in &self.metrics {
            if let Some(w) = &m.window {
                s.check_window(w)
                    .map_err(|e| PlanError::Invalid(format!("metric `{}`: {e}", m.name)))?;
            }
        }
        Ok(())
    }

    /// Number of communication steps n, a shorter final one included ([`Simulation::grid`]).
    pub fn step_count(&self) -> u64 {
        self.simulation.step_count()
    }

    /// File name of a run's MCAP, relative to the output directory: `logging.file` with `{plan}`
    /// and `{run}` replaced (by names with `/`, `\` and NUL made `_`); with several runs and no
    /// `{run}` in the pattern, `-<run>` is inserted before the extension so files do not collide.
    pub fn mcap_file_name(&self, run: &Run) -> String {
        let run_name = run.file_safe_name();
        let pattern = self.logging.file.replace("{plan}", &file_safe(&self.name));
        if pattern.contains("{run}") {
            pattern.replace("{run}", &run_name)
        } else if self.runs.len() > 1 {
            match pattern.rsplit_once('.') {
                Some((stem, ext)) => format!("{stem}-{run_name}.{ext}"),
                None => format!("{pattern}-{run_name}"),
            }
        } else {
            pattern
        }
    }
}

/// `name` with the characters a file name cannot hold (`/`, `\`, NUL) replaced by `_`.
fn file_safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if matches!(c, '/' | '\\' | '\0') {
                '_'
            } else {
                c
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn minimal() -> Plan {
        Plan {
            version: PLAN_VERSION,
            name: "t".into(),
            source: None,
            instances: vec![Instance {
                name: "plant".into(),
                fmu: "/x/DipcPlant.fmu".into(),
            }],
            parameters: vec![],
            connections: vec![],
            stimuli: vec![],
            events: vec![],
            simulation: Simulation {
                start: 0.0,
                stop: 1.0,
                step: 0.001,
                algorithm: Algorithm::GaussSeidel,
                tolerance: None,
            },
            logging: Logging {
                output: LogOutput::Mcap,
                file: "t.mcap".into(),
                variables: vec![],
                decimation: 1,
            },
            metrics: vec![],
            expectations: vec![],
            runs: vec![Run {
                name: "main".into(),
                overrides: vec![],
                seed_offset: 0,
                labels: Default::default(),
            }],
            presentation: Default::default(),
        }
    }

    #[test]
    fn an_event_value_is_a_plain_number_for_reals_and_tagged_for_other_types() {
        let ev = |value| Event {
            target: VarRef {
                instance: "plant".into(),
                variable: "u".into(),
            },
            action: EventAction::Set,
            value,
            when: EventTimes::At(vec![0.5]),
        };
        let json = |e: &Event| serde_json::to_value(e).unwrap()["value"].clone();
        assert_eq!(json(&ev(Value::Real(0.1))), serde_json::json!(0.1));
        assert_eq!(
            json(&ev(Value::Integer(3))),
            serde_json::json!({"integer": 3})
        );
        assert_eq!(
            json(&ev(Value::String("on".into()))),
            serde_json::json!({"string": "on"})
        );
        for v in [
            Value::Real(0.1),
            Value::Real(-1e300),
            Value::Integer(-7),
            Value::Boolean(true),
            Value::String("a \"b\"".into()),
        ] {
            let e = ev(v);
            let back: Event = serde_json::from_str(&serde_json::to_string(&e).unwrap()).unwrap();
            assert_eq!(back, e);
        }
        // Plans written before typed events: a bare number, also an integral one.
        let old = r#"{"target": {"instance": "plant", "variable": "u"}, "action": "add",
                      "value": 2, "when": {"at": [0.5]}}"#;
        let e: Event = serde_json::from_str(old).unwrap();
        assert_eq!(e.value, Value::Real(2.0));
        let bad = old.replace("2,", r#"{"integer": 1.5},"#);
        assert!(serde_json::from_str::<Event>(&bad).is_err());
    }

    #[test]
    fn json_round_trip_preserves_the_plan() {
        let mut p = minimal();
        p.connections.push(Connection {
            from: VarRef {
                instance: "plant".into(),
                variable: "theta1".into(),
            },
            to: VarRef {
                instance: "plant".into(),
                variable: "u".into(),
            },
            gain: 2.0,
            offset: 0.0,
            noise: Some(Noise {
                level: NoiseLevel::Snr {
                    snr_db: 30.0,
                    signal_power: 0.01,
                },
                seed: 4,
            }),
        });
        let back = Plan::from_json(&p.to_json()).unwrap();
        assert_eq!(back, p);
    }

    #[test]
    fn step_count_is_exact_for_non_representable_steps() {
        let mut p = minimal();
        p.simulation.stop = 120.0;
        assert_eq!(p.step_count(), 120_000);
    }

    #[test]
    fn a_fractional_step_count_ends_with_one_shorter_step_at_stop() {
        let mut p = minimal();
        // 20-sim's 4π stop over 0.1 s: 125 whole steps, then one of 0.0663706143592 s.
        p.simulation.stop = 12.5663706143592;
        p.simulation.step = 0.1;
        p.check().unwrap();
        let g = p.simulation.grid();
        assert_eq!((g.n, g.short_final_step), (126, true));
        assert!(g.needs_variable_step());
        assert_eq!(g.point(125), 125.0 * 0.1);
        assert_eq!(g.point(126), 12.5663706143592);
        assert_eq!(p.simulation.grid_index(12.5663706143592), Ok(126));
        assert!(matches!(
            p.simulation.grid_index(12.55),
            Err(GridError::OffGrid { below, above, .. }) if below == 12.5 && above == 12.5663706143592
        ));
        // whole_steps still names the nearest whole stop times (the message of a refusal)
        let err = p.simulation.whole_steps().unwrap_err();
        assert!(err.contains("not a whole number of steps"), "{err}");
        assert!(err.contains("stop = 12.5 or 12.600000000000001"), "{err}");
        // a step larger than the span: one short step, one step size
        p.simulation.stop = 0.05;
        let g = p.simulation.grid();
        assert_eq!((g.n, g.last, g.needs_variable_step()), (1, 0.05, false));
        // within the tolerance, a span is whole: the last point is start + n·step as before
        p.simulation.stop = 1.0 + 1e-12;
        let g = p.simulation.grid();
        assert_eq!((g.n, g.short_final_step, g.last), (10, false, 10.0 * 0.1));
        // ... and within fmpy's isclose of the time itself (not a final step of 1e-7 s)
        p.simulation.stop = 1000.0000001;
        let g = p.simulation.grid();
        assert_eq!((g.n, g.short_final_step), (10_000, false));
        // a final step shorter than half a step: an event at the stop is on its point
        p.simulation.stop = 1.02;
        let g = p.simulation.grid();
        assert_eq!((g.n, g.last), (11, 1.02));
        assert_eq!(p.simulation.grid_index(1.02), Ok(11));
        assert_eq!(p.simulation.grid_index(1.0), Ok(10));
    }

    #[test]
    fn whole_step_counts_are_accepted_despite_binary_rounding() {
        let mut p = minimal();
        for (start, stop, step, n) in [
            (0.0, 120.0, 0.001, 120_000),
            (0.0, 0.3, 0.1, 3),
            (0.1, 0.7, 0.1, 6),
            (0.0, 1e7, 1e-3, 10_000_000_000u64),
            (5.0, 5.001, 0.001, 1),
        ] {
            p.simulation.start = start;
            p.simulation.stop = stop;
            p.simulation.step = step;
            p.check()
                .unwrap_or_else(|e| panic!("{start}..{stop} step {step}: {e}"));
            assert_eq!(p.step_count(), n);
        }
    }

    #[test]
    fn undeclared_instance_is_rejected() {
        let mut p = minimal();
        p.parameters.push(Assignment {
            target: VarRef {
                instance: "ctrl".into(),
                variable: "Ts".into(),
            },
            value: Value::Real(0.01),
        });
        let err = p.check().unwrap_err().to_string();
        assert!(err.contains("ctrl.Ts"), "{err}");
    }

    #[test]
    fn run_names_that_collide_as_file_names_are_rejected() {
        let mut p = minimal();
        let template = p.runs[0].clone();
        let run = |name: &str| Run {
            name: name.into(),
            ..template.clone()
        };
        p.runs = vec![run("a/b"), run("a-b")];
        p.check().unwrap();
        p.runs.push(run("a_b"));
        let err = p.check().unwrap_err().to_string();
        assert!(err.contains("`a/b` and `a_b`"), "{err}");
        p.runs = vec![run("x\\y"), run("x\0y")];
        let err = p.check().unwrap_err().to_string();
        assert!(err.contains("would write the same files (`x_y`)"), "{err}");
        assert_eq!(run("p/q\\r\0s").file_safe_name(), "p_q_r_s");
    }

    fn sim(start: f64, stop: f64, step: f64) -> Simulation {
        Simulation {
            start,
            stop,
            step,
            algorithm: Algorithm::GaussSeidel,
            tolerance: None,
        }
    }

    #[test]
    fn grid_index_accepts_rounded_points_and_names_the_neighbours_of_others() {
        let s = sim(0.0, 120.0, 0.001);
        assert_eq!(s.grid_index(0.3), Ok(300));
        assert_eq!(s.grid_index(0.0), Ok(0));
        assert_eq!(s.grid_index(120.0), Ok(120_000));
        assert_eq!(s.grid_index(0.1 + 0.2), Ok(300));
        match s.grid_index(0.0005) {
            Err(GridError::OffGrid { below, above, .. }) => {
                assert_eq!((below, above), (0.0, 0.001))
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            s.grid_index(120.001),
            Err(GridError::Outside { .. })
        ));
        assert!(matches!(
            s.grid_index(-0.001),
            Err(GridError::Outside { .. })
        ));
        assert!(matches!(
            s.grid_index(f64::NAN),
            Err(GridError::Outside { .. })
        ));
        let s = sim(0.1, 0.7, 0.1);
        assert_eq!(s.grid_index(0.7), Ok(6));
    }

    #[test]
    fn event_points_expand_every_and_report_the_failing_occurrence() {
        let s = sim(0.0, 1.0, 0.1);
        let mut ks = vec![];
        let every = |first, period| EventTimes::Every { first, period };
        s.event_points(&every(0.2, 0.3), |k| ks.push(k)).unwrap();
        assert_eq!(ks, [2, 5, 8]);
        ks.clear();
        s.event_points(&EventTimes::At(vec![0.5, 0.1]), |k| ks.push(k))
            .unwrap();
        assert_eq!(ks, [5, 1]);
        // 0.15 s is not a multiple of the step: the second occurrence (0.35 s) is off the grid
        let e = s.event_points(&every(0.2, 0.15), |_| {}).unwrap_err();
        assert!(matches!(e, (1, GridError::OffGrid { .. })), "{e:?}");
        let e = s.event_points(&every(0.2, 0.05), |_| {}).unwrap_err();
        assert!(matches!(e, (0, GridError::Period { .. })), "{e:?}");
        let e = s.event_points(&every(1.5, 0.1), |_| {}).unwrap_err();
        assert!(matches!(e, (0, GridError::Outside { .. })), "{e:?}");
        let e = s
            .event_points(&EventTimes::At(vec![0.1, 0.25]), |_| {})
            .unwrap_err();
        assert!(matches!(e, (1, GridError::OffGrid { .. })), "{e:?}");
    }

    #[test]
    fn windows_must_lie_inside_the_run_and_hold_a_point() {
        let s = sim(0.0, 10.0, 0.5);
        let w = |from, to| Window { from, to };
        assert!(s.check_window(&w(0.0, 10.0)).is_ok());
        assert!(s.check_window(&w(2.2, 2.6)).is_ok());
        assert!(s.check_window(&w(2.5, 2.5)).is_ok());
        let e = s.check_window(&w(5.0, 12.0)).unwrap_err();
        assert!(e.contains("outside the run [0, 10]"), "{e}");
        let e = s.check_window(&w(-1.0, 2.0)).unwrap_err();
        assert!(e.contains("outside the run"), "{e}");
        let e = s.check_window(&w(2.1, 2.4)).unwrap_err();
        assert!(e.contains("no communication point"), "{e}");
        let e = s.check_window(&w(3.0, 2.0)).unwrap_err();
        assert!(e.contains("is empty"), "{e}");
    }

    #[test]
    fn check_refuses_a_metric_window_the_run_cannot_fill() {
        let mut p = minimal();
        p.metrics = vec![Metric {
            name: "rmse_late".into(),
            signal: VarRef {
                instance: "plant".into(),
                variable: "theta1".into(),
            },
            kind: MetricKind::Rmse,
            reference: 0.0,
            window: Some(Window { from: 0.5, to: 2.0 }),
        }];
        let e = p.check().unwrap_err().to_string();
        assert!(e.contains("metric `rmse_late`"), "{e}");
        assert!(e.contains("outside the run"), "{e}");
        p.metrics[0].window = Some(Window { from: 0.5, to: 1.0 });
        p.check().unwrap();
    }

    #[test]
    fn two_noise_stimuli_on_one_input_are_refused_whatever_their_seeds() {
        let mut p = minimal();
        let u = VarRef {
            instance: "plant".into(),
            variable: "u".into(),
        };
        let noise = |seed| Noise {
            level: NoiseLevel::Std(0.1),
            seed,
        };
        let stim = |seed| Stimulus {
            target: u.clone(),
            signal: Signal::Noise(noise(seed)),
            mode: StimulusMode::Add,
        };
        // A noisy connection and a noise stimulus on one input are two sources of two kinds.
        p.connections.push(Connection {
            from: VarRef {
                instance: "plant".into(),
                variable: "theta1".into(),
            },
            to: u.clone(),
            gain: 1.0,
            offset: 0.0,
            noise: Some(noise(1)),
        });
        p.stimuli.push(stim(1));
        p.check().unwrap();
        let ids: Vec<String> = p.noise_sources().map(|(id, _)| id.to_string()).collect();
        assert_eq!(ids, ["connection `plant.u`", "stimulus `plant.u`"]);
        p.stimuli.push(stim(2));
        let err = p.check().unwrap_err().to_string();
        assert!(err.contains("`plant.u` has two noise stimuli"), "{err}");
        // A deterministic stimulus next to the noise is no second noise source.
        p.stimuli[1].signal = Signal::Constant { value: 1.0 };
        p.check().unwrap();
    }

    #[test]
    fn zero_step_is_rejected() {
        let mut p = minimal();
        p.simulation.step = 0.0;
        let err = p.check().unwrap_err().to_string();
        assert!(err.contains("simulation step must be > 0, got 0"), "{err}");
    }
}
