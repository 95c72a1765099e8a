//! `dipc simulate FMU.fmu [options]`: one FMU, simulated the way `fmpy simulate` and fmusim do it,
//! through the same script, plan and master as `dipc run` — not a second master. The options
//! become a `.dipc` script ([`script`]; `--print-script` prints it), which is compiled and run
//! like any other experiment; the logged values are written as an FMI Cross-Check
//! `<model>_out.csv` (`time` and the variables' own names), and on request kept as MCAP.
//!
//! Defaults (docs/simulate.md): start and stop from the DefaultExperiment (else 0 and start + 1,
//! as fmpy), the step from its stepSize (else fmpy's "round interval for 500–1000 points"), the
//! outputs logged at every step.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use dipc_plan::pattern::{glob, is_glob};
use fmi2_md::{BaseType, Causality, ModelDescription};

#[derive(clap::Args)]
pub struct Args {
    /// The FMU (FMI 2.0 Co-Simulation).
    pub fmu: PathBuf,
    /// Start time in s (default: the DefaultExperiment's startTime, else 0).
    #[arg(long = "start-time")]
    pub start_time: Option<f64>,
    /// Stop time in s (default: the DefaultExperiment's stopTime, else start + 1). Need not be a
    /// whole number of steps: the last step is then shorter (FMUs that can change their step).
    #[arg(long = "stop-time")]
    pub stop_time: Option<f64>,
    /// Communication step in s (default: the DefaultExperiment's stepSize, else a round step
    /// giving 500–1000 points, as fmpy chooses).
    #[arg(long = "step-size")]
    pub step_size: Option<f64>,
    /// Interval of the logged points in s, a whole number of steps (default: every step).
    #[arg(long = "output-interval")]
    pub output_interval: Option<f64>,
    /// Inputs from a CSV file: the first column is the time, every other column the input of
    /// that name (any type; a time repeated on two rows is a jump).
    #[arg(long = "input-file")]
    pub input_file: Option<PathBuf>,
    /// A start value, NAME=VALUE, as in a script's `set` (units allowed: `k=3 kN`); repeatable.
    #[arg(long = "start", value_name = "NAME=VALUE")]
    pub start: Vec<String>,
    /// Start values as `fmpy simulate` takes them: NAME VALUE [NAME VALUE ...].
    #[arg(long = "start-values", num_args = 2.., value_name = "NAME VALUE")]
    pub start_values: Vec<String>,
    /// Relative tolerance passed to fmi2SetupExperiment (default: none defined).
    #[arg(long, visible_alias = "relative-tolerance")]
    pub tolerance: Option<f64>,
    /// The CSV file of the results (default: `<model>_out.csv` in the working directory).
    #[arg(long = "output-file")]
    pub output_file: Option<PathBuf>,
    /// Variables to log, by name or pattern (`*`, `?`; `**` for every variable); default: the
    /// outputs.
    #[arg(long = "output-variables", num_args = 1..)]
    pub output_variables: Vec<String>,
    /// Also keep the run's MCAP file here (Foxglove, `dipc export`).
    #[arg(long)]
    pub mcap: Option<PathBuf>,
    /// Also draw the logged numeric variables over time, one panel each (at most 12), as this
    /// PNG (and an SVG beside it).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Run the FMU in a child process: a crash costs only the run, reported as `crashed`.
    #[arg(long)]
    pub isolate: bool,
    /// Instantiate the FMU with `loggingOn = true` (its messages go to the MCAP's /log).
    #[arg(long = "fmu-logging")]
    pub fmu_logging: bool,
    /// Print the `.dipc` script these options make, and run nothing.
    #[arg(long = "print-script")]
    pub print_script: bool,
}

/// The instance name the script gives the FMU.
const INSTANCE: &str = "model";

/// fmpy's `auto_interval(t)`: a power of ten near t/1000, scaled so that t spans 500–1000 of it.
fn auto_step(span: f64) -> f64 {
    let mut h = 10f64.powf(span.log10().round() - 3.0);
    let n = span / h;
    if n >= 2500.0 {
        h *= 5.0;
    } else if n >= 2000.0 {
        h *= 4.0;
    } else if n >= 1000.0 {
        h *= 2.0;
    } else if n <= 200.0 {
        h /= 5.0;
    } else if n <= 250.0 {
        h /= 4.0;
    } else if n <= 500.0 {
        h /= 2.0;
    }
    h
}

/// The times of the run: the options, else the DefaultExperiment, else fmpy's defaults.
pub fn times(args: &Args, md: &ModelDescription) -> Result<(f64, f64, f64)> {
    let de = md.default_experiment.as_ref();
    let start = args
        .start_time
        .or(de.and_then(|d| d.start_time))
        .unwrap_or(0.0);
    let stop = args
        .stop_time
        .or(de.and_then(|d| d.stop_time))
        .unwrap_or(start + 1.0);
    if !(start.is_finite() && stop.is_finite() && stop > start) {
        bail!("the stop time ({stop} s) must be after the start time ({start} s)");
    }
    let step = args
        .step_size
        .or(de.and_then(|d| d.step_size))
        .unwrap_or_else(|| auto_step(stop - start));
    if !(step.is_finite() && step > 0.0) {
        bail!("the step size must be finite and > 0, got {step}");
    }
    Ok((start, stop, step))
}

/// A number as the script writes it: the shortest text that reads back to the same f64.
fn num(x: f64) -> String {
    format!("{x:?}")
}

/// A string literal of the script language.
fn string(text: &str) -> String {
    let mut s = String::from("\"");
    for c in text.chars() {
        match c {
            '"' => s.push_str("\\\""),
            '\\' => s.push_str("\\\\"),
            '\n' => s.push_str("\\n"),
            '\t' => s.push_str("\\t"),
            c => s.push(c),
        }
    }
    s.push('"');
    s
}

/// `model.NAME`, the name quoted when it is not a plain one of the language.
fn var(name: &str) -> String {
    format!("{INSTANCE}.{}", dipc_dsl::variable_name(name))
}

/// The `.dipc` text of a simulation of the FMU at `fmu` (an absolute path) with these options.
pub fn script(args: &Args, fmu: &Path, md: &ModelDescription) -> Result<String> {
    let (start, stop, step) = times(args, md)?;
    let mut s = format!(
        "# `dipc simulate {}`, as a script (dipc simulate --print-script)\n",
        args.fmu.display()
    );
    s += &format!("fmu {INSTANCE} = {}\n", string(&fmu.display().to_string()));
    if !args.start_values.len().is_multiple_of(2) {
        bail!("--start-values takes pairs NAME VALUE; the last name has no value");
    }
    let pairs = args
        .start_values
        .chunks(2)
        .map(|p| (p[0].as_str(), p[1].as_str()));
    let mut assignments = Vec::new();
    for assignment in &args.start {
        let Some((name, value)) = assignment.split_once('=') else {
            bail!("--start {assignment}: expected NAME=VALUE");
        };
        assignments.push((name.trim(), value));
    }
    assignments.extend(pairs);
    for (name, value) in assignments {
        let assignment = format!("{name}={value}");
        let Some(sv) = md.variable(name) else {
            let names = md.variables().iter().map(|v| v.name.as_str());
            let hint = match dipc_dsl::diag::did_you_mean(name, names) {
                Some(near) => format!("; did you mean `{near}`?"),
                None => " (`dipc info` lists them)".into(),
            };
            bail!("--start {assignment}: the FMU has no variable `{name}`{hint}");
        };
        // A String start is text: quoted here, so that `--start label=abc` works.
        let value = match sv.base_type() {
            Some(BaseType::String) if !value.trim_start().starts_with('"') => string(value),
            _ => value.trim().to_string(),
        };
        s += &format!("set {} = {value}\n", var(name));
    }
    if let Some(file) = &args.input_file {
        let file = std::path::absolute(file)
            .with_context(|| format!("--input-file {}", file.display()))?;
        s += &format!(
            "stimulus {INSTANCE}.* = table({})\n",
            string(&file.display().to_string())
        );
    }
    s += &format!(
        "simulate from {} s to {} s step {} s",
        num(start),
        num(stop),
        num(step)
    );
    if let Some(tol) = args.tolerance {
        s += &format!(" tolerance {}", num(tol));
    }
    s += "\n";
    let logged: Vec<String> = logged_names(args, md)?.iter().map(|n| var(n)).collect();
    if logged.is_empty() {
        bail!("the FMU has no outputs: name the variables to log with --output-variables");
    }
    s += &format!("log {}", logged.join(" "));
    if let Some(interval) = args.output_interval {
        let every = (interval / step).round();
        if !(every >= 1.0 && (every * step - interval).abs() <= 1e-9 * step) {
            bail!(
                "--output-interval {interval} s is not a whole number of steps of {step} s; use \
                 {} s or {} s",
                num(step * every.max(1.0)),
                num(step * (every + 1.0).max(1.0))
            );
        }
        if every > 1.0 {
            s += &format!(" every {}", every as u64);
        }
    }
    s += "\n";
    Ok(s)
}

/// What the user should know before the results are compared with fmpy's: a last point that
/// the output interval skips, and input rows between communication points (fmpy would add a
/// communication point there; dipc applies them at the next point).
pub fn notes(args: &Args, md: &ModelDescription) -> Result<Vec<String>> {
    let (start, stop, step) = times(args, md)?;
    let sim = dipc_plan::Simulation {
        start,
        stop,
        step,
        algorithm: dipc_plan::Algorithm::GaussSeidel,
        tolerance: args.tolerance,
    };
    let grid = sim.grid();
    let mut notes = Vec::new();
    if let Some(interval) = args.output_interval {
        let every = (interval / step).round().max(1.0) as u64;
        if !grid.n.is_multiple_of(every) {
            notes.push(format!(
                "the run has {} steps, not a multiple of the output interval ({every} steps): \
                 its last point, t = {} s, is not logged",
                grid.n, grid.last
            ));
        }
    }
    if let Some(file) = &args.input_file {
        let mut rd = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_path(file)
            .with_context(|| format!("cannot read the input file `{}`", file.display()))?;
        for record in rd.records() {
            let Ok(record) = record else { break };
            let Some(Ok(t)) = record.get(0).map(str::parse::<f64>) else {
                break; // the table reader reports bad cells, with their place
            };
            if t > start && t < grid.last && sim.grid_index(t).is_err() {
                notes.push(format!(
                    "the input file has a row at t = {t} s, between communication points (step \
                     {step} s): dipc applies it at the next point, where fmpy would insert a \
                     communication point for an FMU that can change its step"
                ));
                break;
            }
        }
    }
    Ok(notes)
}

/// The variables to log, as fmpy takes `--output-variables`: names of variables of any
/// causality, or patterns over all of them (`*`, `?`; `**` alone: every variable), expanded
/// here so that the script lists them; default the outputs. A name or pattern that matches
/// nothing is an error with a suggestion.
fn logged_names<'a>(args: &Args, md: &'a ModelDescription) -> Result<Vec<&'a str>> {
    let all: Vec<&str> = md.variables().iter().map(|v| v.name.as_str()).collect();
    if args.output_variables.is_empty() {
        return Ok(md
            .variables()
            .iter()
            .filter(|v| v.causality() == Causality::Output)
            .map(|v| v.name.as_str())
            .collect());
    }
    let mut names: Vec<&str> = Vec::new();
    for p in &args.output_variables {
        let found: Vec<&str> = match p.as_str() {
            "**" => all.clone(),
            p if is_glob(p) => all.iter().copied().filter(|n| glob(p, n)).collect(),
            p => all.iter().copied().filter(|n| *n == p).collect(),
        };
        if found.is_empty() {
            let hint = match dipc_dsl::diag::did_you_mean(p, all.iter().copied()) {
                Some(near) => format!("; did you mean `{near}`?"),
                None => " (`dipc info` lists the variables)".into(),
            };
            bail!("--output-variables {p}: the FMU has no variable of that name{hint}");
        }
        for n in found {
            if !names.contains(&n) {
                names.push(n);
            }
        }
    }
    Ok(names)
}

/// `<model>_out.csv`, the Cross-Check name, from the modelDescription's modelName.
pub fn default_output(md: &ModelDescription) -> PathBuf {
    let safe: String = md
        .model_name
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    PathBuf::from(format!("{safe}_out.csv"))
}

/// Most panels `--plot` draws: more are listed as left out.
const MAX_PANELS: usize = 12;

/// `--plot FILE.png`: the logged numeric variables of the run, one panel each over time, drawn
/// by the report's figure code. Returns the files written and the variables left out.
pub fn plot(
    channels: &[dipc_runfiles::FmuChannel],
    md: &ModelDescription,
    png: &Path,
) -> Result<(Vec<PathBuf>, Vec<String>)> {
    use dipc_report::plots::{save, Panel, Series, StackedLines, BASELINE};
    use dipc_runfiles::Values;
    let mut panels = Vec::new();
    let mut left_out = Vec::new();
    for c in channels {
        for (name, values) in &c.variables {
            let Values::Numbers(_, ys) = values else {
                left_out.push(format!("{name} (a String)"));
                continue;
            };
            if panels.len() == MAX_PANELS {
                left_out.push(name.clone());
                continue;
            }
            let unit = md.variable(name).and_then(|v| v.unit(md));
            panels.push(Panel {
                y_label: match unit {
                    Some(u) => format!("{name} ({u})"),
                    None => name.clone(),
                },
                series: vec![Series {
                    label: name.clone(),
                    color: BASELINE,
                    points: c.times.iter().copied().zip(ys.iter().copied()).collect(),
                }],
            });
        }
    }
    if panels.is_empty() {
        bail!("--plot: no numeric variable was logged");
    }
    let fig = StackedLines {
        title: format!("{}: dipc simulate", md.model_name),
        x_label: "time (s)".into(),
        panels,
        markers: Vec::new(),
        marker_label: String::new(),
    };
    let dir = match png.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let stem = png
        .file_stem()
        .and_then(|s| s.to_str())
        .context("--plot needs a file name such as out.png")?;
    Ok((save(&fig, &dir, stem)?, left_out))
}
