//! A run's logged `/fmu/<instance>` values as one CSV table in the style of the FMI Cross-Check
//! `_out.csv` files: a header row `"time","<instance>.<variable>",…`, one row per logged point,
//! comma-separated, names and Strings quoted (the `csv` crate's non-numeric quoting).
//!
//! Numbers: a Real is written with Rust's `{:?}` for f64, the shortest decimal that parses back to
//! the same bits (`0.1`, `1e-7`, `-0.0`; `NaN`, `inf`), so MCAP → CSV → f64 is exact; Integers
//! and enumerations as integers, Booleans as 0 and 1. `dipc export` and `dipc run --csv` write
//! the text this makes; the values come from [`crate::read`].

use dipc_plan::pattern::glob;

use crate::read::{FmuChannel, Values};
use crate::Kind;

/// Why no CSV could be made of a run's channels (the message says what to do).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct CsvError(pub String);

macro_rules! fail {
    ($($arg:tt)*) => { return Err(CsvError(format!($($arg)*))) };
}

/// One cell of a numeric column.
fn number(kind: Kind, x: f64) -> String {
    match kind {
        Kind::Real => format!("{x:?}"),
        // Integers, enumerations and Booleans are exact integers in the f64 they travel in.
        _ => format!("{}", x as i64),
    }
}

/// The CSV text of `channels`, keeping the variables whose `instance.variable` matches one of
/// `patterns` (all when empty). Returns the text and the number of value columns.
pub fn to_csv(channels: &[FmuChannel], patterns: &[String]) -> Result<(String, usize), CsvError> {
    csv_text(channels, patterns, Header::Qualified)
}

/// How the value columns are named: `instance.variable`, or the variable alone (one instance,
/// as the Cross-Check `_out.csv` of a single FMU and fmpy's result files name them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Header {
    Qualified,
    Bare,
}

pub fn csv_text(
    channels: &[FmuChannel],
    patterns: &[String],
    header: Header,
) -> Result<(String, usize), CsvError> {
    let Some(first) = channels.first() else {
        fail!("the file has no /fmu/<instance> channel: nothing was logged");
    };
    for c in channels {
        if c.times.len() != first.times.len()
            || c.times
                .iter()
                .zip(&first.times)
                .any(|(a, b)| a.to_bits() != b.to_bits())
        {
            fail!(
                "the instances `{}` and `{}` were logged at different times; export them one at a \
                 time with --variables",
                first.instance,
                c.instance
            );
        }
    }
    let mut columns: Vec<(String, &Values)> = Vec::new();
    for c in channels {
        for (name, values) in &c.variables {
            let full = format!("{}.{name}", c.instance);
            if patterns.is_empty() || patterns.iter().any(|p| glob(p, &full)) {
                let title = match header {
                    Header::Qualified => full,
                    Header::Bare => name.clone(),
                };
                columns.push((title, values));
            }
        }
    }
    check_every_pattern_matches(channels, patterns)?;
    if columns.is_empty() {
        fail!("the file has /fmu/<instance> channels but no logged variable in them");
    }
    let mut w = csv::WriterBuilder::new()
        .quote_style(csv::QuoteStyle::NonNumeric)
        .from_writer(Vec::new());
    let header = std::iter::once("time").chain(columns.iter().map(|c| c.0.as_str()));
    w.write_record(header)
        .map_err(|e| CsvError(e.to_string()))?;
    let mut row: Vec<String> = Vec::with_capacity(columns.len() + 1);
    for (r, t) in first.times.iter().enumerate() {
        row.clear();
        row.push(format!("{t:?}"));
        for (_, values) in &columns {
            row.push(match values {
                Values::Numbers(kind, v) => number(*kind, v[r]),
                Values::Strings(v) => v[r].clone(),
            });
        }
        w.write_record(&row).map_err(|e| CsvError(e.to_string()))?;
    }
    let bytes = w.into_inner().map_err(|e| CsvError(e.to_string()))?;
    let text = String::from_utf8(bytes).map_err(|e| CsvError(e.to_string()))?;
    Ok((text, columns.len()))
}

/// How many logged names an error lists before it says how many more there are.
const NAMES_SHOWN: usize = 12;

/// Refuse a pattern that matches no logged variable: silently exporting fewer columns than asked
/// for hides a typo (`plant.theta` for `plant.theta1`) until someone reads the CSV.
fn check_every_pattern_matches(
    channels: &[FmuChannel],
    patterns: &[String],
) -> Result<(), CsvError> {
    let logged: Vec<String> = channels
        .iter()
        .flat_map(|c| {
            c.variables
                .iter()
                .map(move |v| format!("{}.{}", c.instance, v.0))
        })
        .collect();
    let unmatched: Vec<&str> = patterns
        .iter()
        .filter(|p| !logged.iter().any(|name| glob(p, name)))
        .map(String::as_str)
        .collect();
    if unmatched.is_empty() {
        return Ok(());
    }
    fail!(
        "no logged variable matches {}; logged are: {}",
        unmatched.join(" "),
        name_list(&logged)
    )
}

/// `a, b, c`, or the first [`NAMES_SHOWN`] and `… and N more`.
fn name_list(names: &[String]) -> String {
    let shown = names.len().min(NAMES_SHOWN);
    let mut s = names[..shown].join(", ");
    if names.len() > shown {
        s.push_str(&format!(", … and {} more", names.len() - shown));
    }
    if names.is_empty() {
        s.push_str("(none)");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel(instance: &str, times: Vec<f64>, variables: Vec<(&str, Values)>) -> FmuChannel {
        FmuChannel {
            instance: instance.into(),
            times,
            variables: variables
                .into_iter()
                .map(|(n, v)| (n.to_string(), v))
                .collect(),
        }
    }

    #[test]
    fn reals_round_trip_bit_for_bit_and_other_types_are_integers_or_quoted() {
        let reals = vec![
            0.1,
            -0.0,
            1e-300,
            f64::MIN_POSITIVE / 3.0,
            1.0 / 3.0,
            123456789012345680.0,
            f64::MAX,
        ];
        let n = reals.len();
        let times: Vec<f64> = (0..n).map(|k| k as f64 * 0.1).collect();
        let chans = [
            channel(
                "a",
                times.clone(),
                vec![
                    ("x", Values::Numbers(Kind::Real, reals.clone())),
                    ("n", Values::Numbers(Kind::Int, vec![-3.0; n])),
                ],
            ),
            channel(
                "b",
                times.clone(),
                vec![
                    ("on", Values::Numbers(Kind::Bool, vec![1.0; n])),
                    ("s", Values::Strings(vec!["a, \"b\"".into(); n])),
                ],
            ),
        ];
        let (text, cols) = to_csv(&chans, &[]).unwrap();
        assert_eq!(cols, 4);
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some(r#""time","a.x","a.n","b.on","b.s""#));
        assert_eq!(lines.next(), Some(r#"0.0,0.1,-3,1,"a, ""b""""#));
        let mut rd = csv::Reader::from_reader(text.as_bytes());
        for (k, rec) in rd.records().enumerate() {
            let rec = rec.unwrap();
            let t: f64 = rec[0].parse().unwrap();
            let x: f64 = rec[1].parse().unwrap();
            assert_eq!(t.to_bits(), times[k].to_bits());
            assert_eq!(x.to_bits(), reals[k].to_bits(), "{}", &rec[1]);
            assert_eq!(&rec[4], "a, \"b\"");
        }
        // Patterns select columns.
        let (text, cols) = to_csv(&chans, &["b.*".into(), "a.x".into()]).unwrap();
        assert_eq!(cols, 3);
        assert!(
            text.starts_with("\"time\",\"a.x\",\"b.on\",\"b.s\"\n"),
            "{text}"
        );
        let e = to_csv(&chans, &["c.*".into()]).unwrap_err();
        assert!(
            e.to_string().starts_with("no logged variable matches c.*"),
            "{e}"
        );
    }

    #[test]
    fn a_pattern_that_matches_nothing_is_an_error_even_when_another_matches() {
        let chans = [channel(
            "a",
            vec![0.0],
            vec![
                ("x", Values::Numbers(Kind::Real, vec![1.0])),
                ("y", Values::Numbers(Kind::Real, vec![2.0])),
            ],
        )];
        let e = to_csv(&chans, &["a.x".into(), "a.z*".into()]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "no logged variable matches a.z*; logged are: a.x, a.y"
        );
    }

    #[test]
    fn the_list_of_logged_names_says_how_many_it_leaves_out() {
        let names: Vec<String> = (0..15).map(|k| format!("a.v{k}")).collect();
        let s = name_list(&names);
        assert!(s.starts_with("a.v0, a.v1, "), "{s}");
        assert!(s.ends_with("a.v11, … and 3 more"), "{s}");
        assert_eq!(name_list(&names[..2]), "a.v0, a.v1");
    }

    #[test]
    fn instances_logged_at_different_times_are_refused() {
        let chans = [
            channel("a", vec![0.0, 1.0], vec![]),
            channel("b", vec![0.0, 2.0], vec![]),
        ];
        assert!(to_csv(&chans, &[])
            .unwrap_err()
            .to_string()
            .contains("different times"));
        assert!(to_csv(&[], &[]).is_err());
    }
}
