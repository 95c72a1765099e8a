//! Fuzz target: a CSV table file as `table(...)` stimuli read it (`Table::from_reader` in
//! dipc-runner), then sampled as the master samples it.
//! Input: one flag byte (bits 0-1: the cells' kind, bit 2: linear interpolation, bit 3: a unit
//! conversion that can overflow), then the file; the column read is the header's second name.
//! Invariants: no panic; a table that loads has rows; every sample is finite, and with `hold` an
//! Integer table gives i32 integers and a Boolean one 0 or 1 (what the master writes into the FMU);
//! sampling in any order gives the same value as a fresh table (the cursor is only a speed-up).
#![no_main]

use dipc_plan::{Interpolation, TableUnit};
use dipc_runner::stimuli::table::{Cells, Table};
use libfuzzer_sys::fuzz_target;

/// Times the master could ask for, in an order that goes forward, back and jumps.
const TIMES: [f64; 12] = [
    0.0, 0.5, 1.0, 2.5, 5.0, 1e9, -1.0, 0.25, 1e300, -1e300, 3.0, 6.0,
];

fuzz_target!(|data: &[u8]| {
    let Some((&flags, csv)) = data.split_first() else {
        return;
    };
    let cells = match flags & 3 {
        1 => Cells::Integer,
        2 => Cells::Boolean,
        _ => Cells::Real,
    };
    let interpolation = if flags & 4 != 0 {
        Interpolation::Linear
    } else {
        Interpolation::Hold
    };
    let column = second_header_name(csv);
    let Ok(mut table) = Table::from_reader("fuzz.csv", csv, &column, interpolation, cells) else {
        return;
    };
    if flags & 8 != 0 {
        let unit = TableUnit {
            name: "big".into(),
            scale: 1e300,
            offset: -1.0,
        };
        match table.converted("fuzz.csv", &unit) {
            Ok(t) => table = t,
            Err(_) => return,
        }
    }
    assert!(!table.is_empty(), "a loaded table has rows");
    let fresh = table.clone();
    for t in TIMES {
        let v = table.sample(t);
        assert!(v.is_finite(), "sample({t}) = {v}");
        if interpolation == Interpolation::Hold && flags & 8 == 0 {
            check_kind(cells, v, t);
        }
        let again = fresh.clone().sample(t);
        assert_eq!(
            v.to_bits(),
            again.to_bits(),
            "sample({t}) after other samples is {v}, on a fresh table {again}"
        );
    }
});

/// The value a held Integer or Boolean table hands the master fits the input's type.
fn check_kind(cells: Cells, v: f64, t: f64) {
    match cells {
        Cells::Real => {}
        Cells::Integer => assert!(
            v.fract() == 0.0 && v >= i32::MIN as f64 && v <= i32::MAX as f64,
            "Integer table: sample({t}) = {v}"
        ),
        Cells::Boolean => assert!(v == 0.0 || v == 1.0, "Boolean table: sample({t}) = {v}"),
    }
}

/// The second comma-separated name of the first line, as written (quotes and all: a quoted
/// header then names a column that is not there, which is an error path worth reaching too).
fn second_header_name(csv: &[u8]) -> String {
    let first = csv.split(|&b| b == b'\n').next().unwrap_or_default();
    let name = first.split(|&b| b == b',').nth(1).unwrap_or(b"F");
    String::from_utf8_lossy(name).trim().to_string()
}
