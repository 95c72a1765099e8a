//! Expectations over seeds end to end through the `dipc` binary (issue 30): a closed loop of two
//! variants × `repeat seeds 1 .. 4` with `expect mean(...)`, `max(...)` and `fraction(...)`; the
//! results hold one aggregate result per variant, its value the one computed here from the runs'
//! metrics, and `run --shard` + `merge` gives the same results as the unsharded run. Also: a plan
//! whose every run fails in setup leaves no empty run journal behind.
//! Needs the packaged FMUs (`cargo xtask fmu`).

mod support;
use support::*;

use std::path::{Path, PathBuf};

fn header() -> String {
    let p = fmu_dir();
    format!(
        "fmu plant = \"{p}/DipcPlant.fmu\"\nfmu ctrl = \"{p}/FlqgController.fmu\"\n",
        p = p.display()
    )
}

/// Two variants × 4 noise seeds, 1 s each; the FLQR `max` bound is below its worst seed.
fn seeds_script(dir: &Path) -> PathBuf {
    let text = format!(
        "{h}connect plant.theta* -> ctrl.y_theta* with noise snr 30 dB power 0.01 seed 7\n\
         connect ctrl.u -> plant.u\nset ctrl.estimator = hgo\nset plant.theta1_start = 10 deg\n\
         variant LQR {{ set ctrl.law = LQR }}\nvariant FLQR {{ set ctrl.law = FLQR }}\n\
         repeat seeds 1 .. 4\nsimulate to 1 s step 1 ms\nlog none\n\
         metric rmse_theta1 = rmse(plant.theta1)\n\
         metric rec = recovered(plant.theta1, tail 0.1 s)\n\
         expect mean(rmse_theta1) < 1 rad\n\
         expect fraction(rec) >= 0 %\n\
         expect max(rmse_theta1) < 1e-9 rad for FLQR\n",
        h = header()
    );
    let path = dir.join("agg.dipc");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn aggregates_give_one_result_per_group_and_sharded_runs_merge_to_the_same() {
    let tmp = tempfile::tempdir().unwrap();
    let script = seeds_script(tmp.path());
    let s = script.to_str().unwrap();
    let o = dipc(tmp.path(), &["run", s, "--out", "whole", "--quiet"]);
    // The FLQR `max` bound fails: exit 1, and the message names the group and the value.
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains("expectation failed for the runs of `FLQR`: expect max(rmse_theta1)")
            && text(&o).contains("(actual max of 4 runs "),
        "{}",
        text(&o)
    );
    let whole_path = tmp.path().join("whole/agg.metrics.json");
    let r = json(&whole_path);
    let runs = r["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 8);
    assert!(runs.iter().all(|x| x["status"] == "ok"), "{r}");
    let values = |group: &str, metric: &str| -> Vec<f64> {
        runs.iter()
            .filter(|x| x["labels"]["variant"] == group)
            .map(|x| x["metrics"][metric].as_f64().unwrap())
            .collect()
    };
    let ex = r["expectations"].as_array().unwrap();
    let of = |index: u64| -> Vec<&serde_json::Value> {
        ex.iter().filter(|e| e["expectation"] == index).collect()
    };
    // One result per variant, named after it, in plan order.
    let mean = of(0);
    assert_eq!(
        mean.iter()
            .map(|e| e["run"].as_str().unwrap())
            .collect::<Vec<_>>(),
        ["LQR", "FLQR"]
    );
    for e in &mean {
        let group = e["run"].as_str().unwrap();
        let v = values(group, "rmse_theta1");
        let want = v.iter().sum::<f64>() / v.len() as f64;
        let got = e["actual"].as_f64().unwrap();
        assert!(
            (got - want).abs() <= 1e-12 * want.abs(),
            "{group}: {got} vs {want}"
        );
        assert_eq!(e["holds"], true);
        assert_eq!(e["aggregate"]["function"], "mean");
        let members: Vec<String> = (1..=4).map(|k| format!("{group}#seed{k}")).collect();
        assert_eq!(e["aggregate"]["runs"], serde_json::json!(members));
    }
    for e in of(1) {
        let v = values(e["run"].as_str().unwrap(), "rec");
        let share = v.iter().filter(|x| **x != 0.0).count() as f64 / 4.0;
        assert_eq!(e["actual"].as_f64().unwrap(), share, "{e}");
    }
    let max = of(2);
    assert_eq!(max.len(), 1, "`for FLQR` selects one group");
    let worst = values("FLQR", "rmse_theta1")
        .into_iter()
        .fold(f64::MIN, f64::max);
    assert_eq!(max[0]["actual"].as_f64().unwrap(), worst);
    assert_eq!(max[0]["holds"], false);
    assert_eq!(r["success"], false);

    // Shard 0/2 holds seeds 1 and 3 of each variant, 1/2 seeds 2 and 4: each shard's own
    // aggregate differs from the whole's, the merge evaluates it again on all four.
    let mut dirs = vec![];
    for k in 0..2 {
        let d = format!("s{k}");
        let o = dipc(
            tmp.path(),
            &[
                "run",
                s,
                "--out",
                &d,
                "--quiet",
                "--shard",
                &format!("{k}/2"),
            ],
        );
        assert!(
            o.status.code() == Some(0) || o.status.code() == Some(1),
            "{}",
            text(&o)
        );
        let shard = json(&tmp.path().join(&d).join("agg.metrics.json"));
        assert_eq!(
            shard["expectations"][0]["aggregate"]["runs"]
                .as_array()
                .unwrap()
                .len(),
            2
        );
        assert_ne!(shard["expectations"][0]["actual"], mean[0]["actual"]);
        dirs.push(d);
    }
    let o = dipc(
        tmp.path(),
        &["merge", &dirs[1], &dirs[0], "--out", "merged"],
    );
    // The FLQR `max` bound fails: exit 1, as for the unsharded run.
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let merged = json(&tmp.path().join("merged/agg.metrics.json"));
    assert_eq!(merged["expectations"], r["expectations"]);
    assert_eq!(merged, r, "the merged file is the unsharded one");
    // The report counts an aggregate's results per group of seeds.
    let o = dipc(tmp.path(), &["report", "merged"]);
    assert!(o.status.success(), "{}", text(&o));
    let md = std::fs::read_to_string(tmp.path().join("merged/report.md")).unwrap();
    assert!(
        md.contains("- `expect mean(rmse_theta1) < 1 rad`: holds in 2 of 2 group(s) of seeds"),
        "{md}"
    );
}

#[test]
fn a_plan_whose_every_run_fails_in_setup_leaves_no_empty_journal() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("bad.csv"), "t,F\n0,1\n0.5,abc\n").unwrap();
    let text_ = format!(
        "{h}connect plant.theta* -> ctrl.y_theta*\nconnect ctrl.u -> plant.u\n\
         stimulus plant.F_dist = table(\"bad.csv\", column \"F\", interpolation linear)\n\
         repeat seeds 1 .. 2\nsimulate to 0.1 s step 1 ms\nlog none\n",
        h = header()
    );
    let script = tmp.path().join("bad.dipc");
    std::fs::write(&script, text_).unwrap();
    let o = dipc(
        tmp.path(),
        &["run", script.to_str().unwrap(), "--out", "out", "--quiet"],
    );
    assert!(!o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("abc"),
        "the bad cell is named: {}",
        text(&o)
    );
    let journal = tmp.path().join("out/bad.runs.jsonl");
    assert!(
        !journal.exists(),
        "{} was left behind ({} bytes)",
        journal.display(),
        std::fs::metadata(&journal).map_or(0, |m| m.len())
    );
}
