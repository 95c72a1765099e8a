//! `dipc run --csv` and `dipc export` end to end on the packaged FMUs (`cargo xtask fmu`): the CSV
//! holds every logged value of the MCAP file, Reals bit for bit, in both MCAP encodings.

use std::path::{Path, PathBuf};
use std::process::Command;

use dipc_runfiles::{read_fmu_channels, Values};

fn fmu_dir() -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmu/DipcPlant.fmu");
    assert!(
        p.is_file(),
        "{} is missing: run `cargo xtask fmu` first",
        p.display()
    );
    p.canonicalize().unwrap().parent().unwrap().to_path_buf()
}

fn dipc(args: &[&str]) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_dipc"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "dipc {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The CSV's columns as (header, cells).
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut rd = csv::Reader::from_path(path).unwrap();
    let header = rd.headers().unwrap().iter().map(str::to_string).collect();
    let rows = rd
        .records()
        .map(|r| r.unwrap().iter().map(str::to_string).collect())
        .collect();
    (header, rows)
}

#[test]
fn run_csv_holds_every_logged_value_of_the_mcap_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("loop.dipc");
    std::fs::write(
        &script,
        format!(
            "fmu plant = \"{0}/DipcPlant.fmu\"\nfmu ctrl = \"{0}/FlqgController.fmu\"\n\
             set plant.theta1_start = 10 deg\n\
             connect plant.theta* -> ctrl.y_theta*\nconnect plant.dtheta* -> ctrl.y_dtheta*\n\
             connect ctrl.u -> plant.u\nstimulus plant.F_dist = sine(amplitude 1 N, freq 3 Hz)\n\
             simulate to 0.3 s step 1 ms\n",
            fmu_dir().display()
        ),
    )
    .unwrap();
    for encoding in ["ros1", "json"] {
        let out = dir.path().join(encoding);
        let out_s = out.to_str().unwrap();
        dipc(&[
            "run",
            script.to_str().unwrap(),
            "--out",
            out_s,
            "--quiet",
            "--csv",
            "--mcap-encoding",
            encoding,
        ]);
        // A single-run plan without `log to`: its files are named after the plan.
        let mcap = out.join("loop.mcap");
        let channels = read_fmu_channels(&std::fs::read(&mcap).unwrap()).unwrap();
        let (header, rows) = read_csv(&out.join("loop.csv"));
        let mut want = vec!["time".to_string()];
        for c in &channels {
            want.extend(
                c.variables
                    .iter()
                    .map(|v| format!("{}.{}", c.instance, v.0)),
            );
        }
        assert_eq!(header, want, "{encoding}");
        assert!(header.contains(&"plant.theta1".to_string()));
        assert_eq!(rows.len(), 301);
        let mut col = 1;
        let mut nontrivial = 0;
        for c in &channels {
            for (name, values) in &c.variables {
                for (r, row) in rows.iter().enumerate() {
                    let t: f64 = row[0].parse().unwrap();
                    assert_eq!(t.to_bits(), c.times[r].to_bits());
                    match values {
                        Values::Numbers(_, v) => {
                            let x: f64 = row[col].parse().unwrap();
                            assert_eq!(x.to_bits(), v[r].to_bits(), "{encoding} {name} row {r}");
                            nontrivial += usize::from(x != x.round());
                        }
                        Values::Strings(v) => assert_eq!(row[col], v[r]),
                    }
                }
                col += 1;
            }
        }
        assert!(nontrivial > 1000, "the values are not all integers");
        // `dipc export` with patterns: the same cells for the columns it keeps.
        let csv2 = out.join("theta.csv");
        dipc(&[
            "export",
            mcap.to_str().unwrap(),
            "--csv",
            csv2.to_str().unwrap(),
            "--variables",
            "plant.theta?",
            "ctrl.u",
        ]);
        let (h2, rows2) = read_csv(&csv2);
        assert_eq!(
            h2,
            [
                "time",
                "plant.theta0",
                "plant.theta1",
                "plant.theta2",
                "ctrl.u"
            ]
        );
        // Every row, every kept column (zip alone would pass on an empty file).
        assert_eq!(rows2.len(), rows.len(), "{encoding}");
        for (k, name) in h2.iter().enumerate() {
            let j = header.iter().position(|h| h == name).unwrap();
            for (r, (a, b)) in rows.iter().zip(&rows2).enumerate() {
                assert_eq!(a[j], b[k], "{encoding} {name} row {r}");
            }
        }
    }
}
