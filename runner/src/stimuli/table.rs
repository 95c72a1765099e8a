//! `table` signals: one column of a CSV file, read and checked once when the run is set up
//! ([`Table::load`]), then sampled per communication point without allocating
//! ([`Table::sample`], a cursor that moves forward with the master's increasing times).
//!
//! The file (`docs/stimuli.md`, "Tables"): a header row naming the columns, then one row per
//! time; the first column is the time in s and must not decrease, and a time given on two rows
//! in a row is a jump (the FMI Cross-Check and fmpy convention: the first row's value is
//! approached up to that time, the second holds from it); cells are decimal numbers (surrounding
//! spaces allowed), finite, or `true`/`false` (1/0). The cells of an Integer or Enumeration
//! input must be integers in the i32 range, those of a Boolean input 0 or 1 ([`Cells`]). Before
//! the first and after the last time the end values hold. Errors name the file, the line and the
//! column (both from 1) of the bad cell. Parsing is the `csv` crate's (RFC 4180 quoting; every
//! row as long as the header).

use std::path::Path;

use dipc_plan::{Interpolation, TableUnit};

use super::{StimulusError, EDGE_TOLERANCE};

/// What the cells of a column must be: the base type of the input it drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cells {
    Real,
    /// Integer or Enumeration: integers in the i32 range.
    Integer,
    /// 0 or 1 (`true`/`false` read as 1/0).
    Boolean,
}

/// The rows of one column, ready to sample.
#[derive(Debug, Clone)]
pub struct Table {
    times: Vec<f64>,
    values: Vec<f64>,
    interpolation: Interpolation,
    /// Index of the last row whose time is at or before the last sampled time (0 before).
    cursor: usize,
}

impl Table {
    /// Read `column` of the CSV file at `path`, its cells of the kind `cells`.
    pub fn load(
        path: &Path,
        column: &str,
        interpolation: Interpolation,
        cells: Cells,
    ) -> Result<Table, StimulusError> {
        let name = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|e| StimulusError::Table {
            place: name.clone(),
            message: format!("cannot read the table: {e}"),
        })?;
        Table::from_reader(&name, file, column, interpolation, cells)
    }

    /// [`Table::load`] from any reader; `name` is the file name the errors give.
    pub fn from_reader(
        name: &str,
        reader: impl std::io::Read,
        column: &str,
        interpolation: Interpolation,
        cells: Cells,
    ) -> Result<Table, StimulusError> {
        let err = |place: String, message: String| StimulusError::Table { place, message };
        let at = |line: u64| format!("{name}:{line}");
        let cell = |line: u64, col: usize| format!("{name}:{line}:{}", col + 1);
        let mut rd = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_reader(reader);
        let csv_err = |e: csv::Error| {
            let line = e.position().map_or(1, |p| p.line());
            let message = match e.kind() {
                csv::ErrorKind::UnequalLengths {
                    expected_len, len, ..
                } => format!("the row has {len} fields, the header {expected_len}"),
                csv::ErrorKind::Utf8 { .. } => "the row is not UTF-8 text".to_string(),
                _ => e.to_string(),
            };
            err(at(line), message)
        };
        let header = rd.headers().map_err(csv_err)?.clone();
        if header.len() < 2 {
            return Err(err(
                at(1),
                format!(
                    "the header names {} column(s); a table needs the time in the first column \
                     and at least one value column",
                    header.len()
                ),
            ));
        }
        let names: Vec<&str> = header.iter().collect();
        let Some(j) = names
            .iter()
            .skip(1)
            .position(|h| *h == column)
            .map(|j| j + 1)
        else {
            let hint = if names[0] == column {
                " (the first column is the time)".to_string()
            } else {
                String::new()
            };
            return Err(err(
                at(1),
                format!(
                    "no value column `{column}`{hint}; the header names {}",
                    names[1..]
                        .iter()
                        .map(|h| format!("`{h}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ));
        };
        let number =
            |text: &str, line: u64, col: usize, what: &str| -> Result<f64, StimulusError> {
                // true/false are values (1/0), never times.
                let boolean = |word: &str| col > 0 && text.eq_ignore_ascii_case(word);
                match text.parse::<f64>() {
                    Ok(x) if x.is_finite() => Ok(x),
                    _ if boolean("true") => Ok(1.0),
                    _ if boolean("false") => Ok(0.0),
                    _ => Err(err(
                        cell(line, col),
                        format!("{what} `{}` is not a finite number", truncated(text)),
                    )),
                }
            };
        let of_kind = |x: f64, text: &str, line: u64| -> Result<f64, StimulusError> {
            let fits = match cells {
                Cells::Real => return Ok(x),
                Cells::Integer => {
                    x.fract() == 0.0 && (i32::MIN as f64..=i32::MAX as f64).contains(&x)
                }
                Cells::Boolean => x == 0.0 || x == 1.0,
            };
            if fits {
                return Ok(x);
            }
            let want = match cells {
                Cells::Integer => "an integer (the input is an Integer or an Enumeration)",
                _ => "0, 1, true or false (the input is a Boolean)",
            };
            Err(err(
                cell(line, j),
                format!("the value `{}` is not {want}", truncated(text)),
            ))
        };
        let (mut times, mut values) = (Vec::new(), Vec::new());
        let mut record = csv::StringRecord::new();
        while rd.read_record(&mut record).map_err(csv_err)? {
            let line = record.position().map_or(0, |p| p.line());
            let t = number(&record[0], line, 0, "the time")?;
            if let Some(&prev) = times.last() {
                // A repeated time is a jump; a third row at that time would be ambiguous.
                let jump_before = times.len() >= 2 && times[times.len() - 2] == prev;
                if t < prev || (t == prev && jump_before) {
                    let why = if t < prev {
                        format!("the time {t} s decreases (the row before has {prev} s)")
                    } else {
                        format!("the time {t} s is on a third row; a jump is two rows")
                    };
                    return Err(err(
                        cell(line, 0),
                        format!("{why}; times must increase, a time repeated once is a jump"),
                    ));
                }
            }
            times.push(t);
            let text = &record[j];
            values.push(of_kind(number(text, line, j, "the value")?, text, line)?);
        }
        if times.is_empty() {
            return Err(err(at(1), "the table has a header but no rows".into()));
        }
        Ok(Table {
            times,
            values,
            interpolation,
            cursor: 0,
        })
    }

    /// The same rows with each value taken from the column's unit to the input's
    /// (`scale · cell + offset`, the DSL's `unit` argument), once, at setup. `name` is the file
    /// name an error gives (a scale that overflows a cell to infinity).
    pub fn converted(mut self, name: &str, unit: &TableUnit) -> Result<Table, StimulusError> {
        for v in &mut self.values {
            let cell = *v;
            *v = cell * unit.scale + unit.offset;
            if !v.is_finite() {
                return Err(StimulusError::Table {
                    place: name.to_string(),
                    message: format!(
                        "the value {cell} {} is not a finite number in the input's unit",
                        unit.name
                    ),
                });
            }
        }
        Ok(self)
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Always false: a table has at least one row.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// The value at time `t` (s). `hold`: the value of the last row whose time is reached
    /// (within [`EDGE_TOLERANCE`], as the edges of `step`); `linear`: the straight line between
    /// the rows around `t`. Before the first row and after the last, the end values. Amortized
    /// O(1) for increasing `t`; any order is right.
    pub fn sample(&mut self, t: f64) -> f64 {
        let (ts, vs) = (&self.times, &self.values);
        let last = ts.len() - 1;
        if self.cursor > 0 && t + EDGE_TOLERANCE < ts[self.cursor] {
            // Back in time: start again.
            self.cursor = 0;
        }
        while self.cursor < last && ts[self.cursor + 1] <= t + EDGE_TOLERANCE {
            self.cursor += 1;
        }
        let i = self.cursor;
        if i == last || t <= ts[0] {
            return vs[i];
        }
        match self.interpolation {
            Interpolation::Hold => vs[i],
            Interpolation::Linear => {
                let (t0, t1, v0, v1) = (ts[i], ts[i + 1], vs[i], vs[i + 1]);
                if t <= t0 {
                    return v0;
                }
                // Weights, as fmpy's `Input.interpolate` computes them (so an input file gives
                // both the same bits), which is also exact at both rows: w0 = 1 gives v0 and
                // w0 = 0 gives v1 (`v0 + (v1 − v0)·1` need not).
                let w0 = (t1 - t) / (t1 - t0);
                w0 * v0 + (1.0 - w0) * v1
            }
        }
    }
}

fn truncated(s: &str) -> String {
    match s.char_indices().nth(40) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str, column: &str, i: Interpolation) -> Result<Table, StimulusError> {
        Table::from_reader("wind.csv", text.as_bytes(), column, i, Cells::Real)
    }

    const WIND: &str = "time,F,G\n0,0,5\n1,10,6\n3,-10,7\n";

    #[test]
    fn linear_interpolates_between_rows_and_holds_the_end_values_outside() {
        let mut tb = table(WIND, "F", Interpolation::Linear).unwrap();
        let got: Vec<f64> = [-1.0, 0.0, 0.25, 1.0, 2.0, 2.5, 3.0, 4.0]
            .iter()
            .map(|&t| tb.sample(t))
            .collect();
        assert_eq!(got, [0.0, 0.0, 2.5, 10.0, 0.0, -5.0, -10.0, -10.0]);
        // Going back in time gives the same values.
        assert_eq!(tb.sample(0.5), 5.0);
        assert_eq!(tb.sample(0.0), 0.0);
    }

    #[test]
    fn a_unit_maps_every_cell_once_and_the_interpolation_follows() {
        // Affine, so interpolating the converted cells is converting the interpolated cells.
        let unit = TableUnit {
            name: "x".into(),
            scale: 0.5,
            offset: -1.0,
        };
        let mut tb = table(WIND, "F", Interpolation::Linear)
            .unwrap()
            .converted("wind.csv", &unit)
            .unwrap();
        let got: Vec<f64> = [0.0, 0.25, 1.0, 2.0, 3.0, 9.0]
            .iter()
            .map(|&t| tb.sample(t))
            .collect();
        assert_eq!(got, [-1.0, 0.25, 4.0, -1.0, -6.0, -6.0]);
        let huge = TableUnit {
            name: "Gx".into(),
            scale: f64::MAX,
            offset: 0.0,
        };
        let e = table(WIND, "F", Interpolation::Linear)
            .unwrap()
            .converted("wind.csv", &huge)
            .unwrap_err()
            .to_string();
        assert!(e.contains("wind.csv") && e.contains("10 Gx"), "{e}");
    }

    #[test]
    fn hold_keeps_each_value_until_the_next_time_with_the_edge_tolerance() {
        let mut tb = table(WIND, "G", Interpolation::Hold).unwrap();
        assert_eq!(tb.sample(-5.0), 5.0);
        assert_eq!(tb.sample(0.999), 5.0);
        // 3·(1/3) style rounding: a grid time a few ulps short of a row's time reaches it.
        assert_eq!(tb.sample(1.0 - 1e-12), 6.0);
        assert_eq!(tb.sample(2.99), 6.0);
        assert_eq!(tb.sample(3.0), 7.0);
        assert_eq!(tb.sample(1e9), 7.0);
        assert_eq!(tb.len(), 3);
    }

    #[test]
    fn cells_may_be_quoted_and_spaced_and_one_row_is_a_constant() {
        let mut tb = table("\"t\",\"F\"\n 2.5 ,\"4\"\n", "F", Interpolation::Linear).unwrap();
        assert_eq!(tb.sample(0.0), 4.0);
        assert_eq!(tb.sample(9.0), 4.0);
    }

    fn message(text: &str, column: &str) -> String {
        table(text, column, Interpolation::Linear)
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn a_bad_cell_is_named_by_file_line_and_column() {
        assert_eq!(
            message("time,F\n0,1\n1,abc\n", "F"),
            "wind.csv:3:2: the value `abc` is not a finite number"
        );
        assert_eq!(
            message("time,F\n0,1\nx,2\n", "F"),
            "wind.csv:3:1: the time `x` is not a finite number"
        );
        assert_eq!(
            message("time,F\n0,1\n1,inf\n", "F"),
            "wind.csv:3:2: the value `inf` is not a finite number"
        );
        assert_eq!(
            message("time,F\n0,1\n2,1\n1,3\n", "F"),
            "wind.csv:4:1: the time 1 s decreases (the row before has 2 s); times must \
             increase, a time repeated once is a jump"
        );
        assert_eq!(
            message("time,F\n0,1\n2,1\n2,3\n2,4\n", "F"),
            "wind.csv:5:1: the time 2 s is on a third row; a jump is two rows; times must \
             increase, a time repeated once is a jump"
        );
        assert_eq!(
            message("time,F\n0,1\n1\n", "F"),
            "wind.csv:3: the row has 1 fields, the header 2"
        );
    }

    #[test]
    fn a_repeated_time_is_a_jump_whose_second_value_holds_from_that_time() {
        // MapleSim's CoupledClutches input: 0 until 0.9 s, then 1.
        let text = "time,x\n0,0\n0.9,0\n0.9,1\n2,1\n";
        let mut lin = table(text, "x", Interpolation::Linear).unwrap();
        let mut hold = table(text, "x", Interpolation::Hold).unwrap();
        for (t, want) in [
            (0.0, 0.0),
            (0.5, 0.0),
            (0.9 - 1e-6, 0.0),
            (0.9, 1.0),
            (1.5, 1.0),
        ] {
            assert_eq!(lin.sample(t), want, "linear at {t}");
            assert_eq!(hold.sample(t), want, "hold at {t}");
        }
        // A ramp up to the jump: the line leads to the first value at that time.
        let mut ramp = table("t,x\n0,0\n1,2\n1,-5\n3,-5\n", "x", Interpolation::Linear).unwrap();
        assert_eq!(ramp.sample(0.5), 1.0);
        assert_eq!(ramp.sample(1.0), -5.0);
        assert_eq!(ramp.sample(0.25), 0.5, "back in time");
    }

    fn typed(text: &str, cells: Cells) -> Result<Table, String> {
        Table::from_reader("in.csv", text.as_bytes(), "b", Interpolation::Hold, cells)
            .map_err(|e| e.to_string())
    }

    #[test]
    fn boolean_and_integer_columns_take_their_own_cells_only() {
        let mut b = typed("t,b\n0,false\n1,TRUE\n2,0\n3,1\n", Cells::Boolean).unwrap();
        let got: Vec<f64> = (0..4).map(|t| b.sample(t as f64)).collect();
        assert_eq!(got, [0.0, 1.0, 0.0, 1.0]);
        assert_eq!(
            typed("t,b\n0,0\n1,2\n", Cells::Boolean).unwrap_err(),
            "in.csv:3:2: the value `2` is not 0, 1, true or false (the input is a Boolean)"
        );
        let mut i = typed("t,b\n0,-2147483648\n1,2147483647\n", Cells::Integer).unwrap();
        assert_eq!(
            (i.sample(0.0), i.sample(1.0)),
            (-2147483648.0, 2147483647.0)
        );
        assert!(
            typed("t,b\ntrue,1\n", Cells::Boolean).is_err(),
            "a time is a number"
        );
        assert_eq!(
            typed("t,b\n0,1.5\n", Cells::Integer).unwrap_err(),
            "in.csv:2:2: the value `1.5` is not an integer (the input is an Integer or an \
             Enumeration)"
        );
        assert!(typed("t,b\n0,3e9\n", Cells::Integer).is_err(), "beyond i32");
        // A Real column takes any finite number, and true/false as 1/0.
        assert!(typed("t,b\n0,1.5\n1,true\n", Cells::Real).is_ok());
    }

    #[test]
    fn a_missing_column_lists_the_value_columns() {
        assert_eq!(
            message(WIND, "H"),
            "wind.csv:1: no value column `H`; the header names `F`, `G`"
        );
        assert!(message(WIND, "time").contains("the first column is the time"));
        assert!(message("time\n0\n", "time").contains("at least one value column"));
        assert_eq!(
            message("time,F\n", "F"),
            "wind.csv:1: the table has a header but no rows"
        );
        let e = Table::load(
            Path::new("/nonexistent/wind.csv"),
            "F",
            Interpolation::Hold,
            Cells::Real,
        );
        assert!(e
            .unwrap_err()
            .to_string()
            .starts_with("/nonexistent/wind.csv: cannot read the table"));
    }
}
