//! Results that cannot be mixed up, through the `dipc` binary: experiments sharing an output
//! directory keep their own files (named after the plan) and a run that would overwrite another
//! plan's file is refused; `dipc report` draws a run only from an MCAP whose `dipc.origin` names
//! that plan and run; a copied results directory reads its own files, never the original's.
//! Needs the packaged FMUs (`cargo xtask fmu`).

mod support;
use support::*;

use std::path::{Path, PathBuf};

/// A one-run closed loop starting at `theta1` degrees, with an optional `log to` file.
fn script(dir: &Path, name: &str, theta1_deg: f64, log_to: Option<&str>) -> PathBuf {
    let f = fmu_dir();
    let log = match log_to {
        Some(file) => format!("log to \"{file}\" plant.theta1 ctrl.u\n"),
        None => "log plant.theta1 ctrl.u\n".into(),
    };
    let text = format!(
        "fmu plant = \"{p}/DipcPlant.fmu\"\nfmu ctrl = \"{p}/FlqgController.fmu\"\n\
         connect plant.theta* -> ctrl.y_theta*\nconnect plant.dtheta* -> ctrl.y_dtheta*\n\
         connect ctrl.u -> plant.u\nset plant.theta1_start = {theta1_deg} deg\n\
         simulate to 0.3 s step 1 ms\n{log}metric peak = max_abs(plant.theta1)\n\
         plot \"Link 1\" plant.theta1\n",
        p = f.display()
    );
    let path = dir.join(format!("{name}.dipc"));
    std::fs::write(&path, text).unwrap();
    path
}

/// The `dipc.origin` record of an MCAP file: (plan, run).
fn origin(path: &Path) -> (String, String) {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let idx = summary
        .metadata_indexes
        .iter()
        .find(|i| i.name == "dipc.origin")
        .expect("a dipc.origin record");
    let md = mcap::read::metadata(&bytes, idx).unwrap().metadata;
    (md["plan"].clone(), md["run"].clone())
}

fn results(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn experiments_sharing_an_output_directory_keep_their_own_files() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    for (name, deg) in [("a", 10.0), ("b", 5.0)] {
        let s = script(d, name, deg, None);
        let o = dipc(d, &["run", s.to_str().unwrap(), "--out", "o", "--quiet"]);
        assert!(o.status.success(), "{}", text(&o));
    }
    // Single-run plans without `log to`: `<plan>.mcap`, named relative to the results file.
    for name in ["a", "b"] {
        let r = results(&d.join(format!("o/{name}.metrics.json")));
        assert_eq!(r["runs"][0]["mcap"], format!("{name}.mcap"));
        assert_eq!(
            origin(&d.join(format!("o/{name}.mcap"))),
            (name.to_string(), "main".to_string())
        );
    }
    // A third plan whose `log to` names a's file is refused, and a's file is left alone.
    let before = std::fs::read(d.join("o/a.mcap")).unwrap();
    let c = script(d, "c", 7.0, Some("a.mcap"));
    let o = dipc(d, &["run", c.to_str().unwrap(), "--out", "o", "--quiet"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let t = text(&o);
    assert!(
        t.contains("`o/a.mcap` holds run `main` of plan `a`, and plan `c` would overwrite it")
            && t.contains("its own --out"),
        "{t}"
    );
    assert_eq!(std::fs::read(d.join("o/a.mcap")).unwrap(), before);
    assert!(!d.join("o/c.metrics.json").exists());
    // The same plan again into its own directory is a rerun: allowed.
    let a = d.join("a.dipc");
    let o = dipc(d, &["run", a.to_str().unwrap(), "--out", "o", "--quiet"]);
    assert!(o.status.success(), "{}", text(&o));

    // The report draws each experiment from its own file.
    let o = dipc(d, &["report", "o"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(d.join("o/figures/a_plot1.svg").is_file() && d.join("o/figures/b_plot1.svg").is_file());
    // b's file where a's results name theirs (what an older dipc left after `run a; run b`
    // into one directory): a's section must not draw b's trajectory.
    std::fs::copy(d.join("o/b.mcap"), d.join("o/a.mcap")).unwrap();
    std::fs::remove_dir_all(d.join("o/figures")).unwrap();
    let o = dipc(d, &["report", "o"]);
    let t = text(&o);
    assert!(
        t.contains("`o/a.mcap` holds run `main` of plan `b`")
            && t.contains("its trajectories are not drawn"),
        "{t}"
    );
    assert!(!d.join("o/figures/a_plot1.svg").exists(), "{t}");
    assert!(d.join("o/figures/b_plot1.svg").is_file(), "{t}");
}

#[test]
fn a_copied_results_directory_reads_its_own_files_not_the_originals() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let s = script(d, "a", 10.0, None);
    std::fs::create_dir(d.join("work")).unwrap();
    // `--out ../o03` from another directory: the results must not keep that path.
    let o = dipc(
        &d.join("work"),
        &["run", s.to_str().unwrap(), "--out", "../o03", "--quiet"],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        results(&d.join("o03/a.metrics.json"))["runs"][0]["mcap"],
        "a.mcap"
    );
    // `cp -r o03 tr`, then the copy's MCAP is damaged while the original stays intact.
    std::fs::create_dir(d.join("tr")).unwrap();
    for f in ["a.metrics.json", "a.mcap"] {
        std::fs::copy(d.join("o03").join(f), d.join("tr").join(f)).unwrap();
    }
    std::fs::write(d.join("tr/a.mcap"), b"not an MCAP file").unwrap();
    let o = dipc(d, &["report", "tr"]);
    let t = text(&o);
    assert!(t.contains("`tr/a.mcap` is not an MCAP file"), "{t}");
    assert!(!d.join("tr/figures/a_plot1.svg").exists(), "{t}");
    let o = dipc(d, &["report", "o03"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(d.join("o03/figures/a_plot1.svg").is_file());
}
