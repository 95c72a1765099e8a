//! Scale-out end to end through the `dipc` binary: `run --shard` + `merge` against the unsharded
//! run, merge refusals, `--resume`, `--isolate` with a crashing and a hanging test FMU
//! (`tests/fixtures/crash_fmu.c`), `recover` of MCAP files cut short or left by a SIGKILL, and
//! `--reuse` (instances reset between a sweep's runs) against fresh instances.
//! Needs the packaged FMUs (`cargo xtask fmu`) and a C compiler (`$CC`, default `cc`).

mod support;
use support::*;

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A Monte Carlo script of `seeds` noise seeds, `stop` seconds each, in `dir`.
fn mc_script(dir: &Path, seeds: u32, stop: f64, noise_seed: u32) -> PathBuf {
    let f = fmu_dir();
    let text = format!(
        "fmu plant = \"{p}/DipcPlant.fmu\"\nfmu ctrl = \"{p}/FlqgController.fmu\"\n\
         connect plant.theta* -> ctrl.y_theta* with noise snr 30 dB power 0.01 seed {noise_seed}\n\
         connect ctrl.u -> plant.u\nset ctrl.estimator = hgo\nset plant.theta1_start = 10 deg\n\
         repeat seeds 1 .. {seeds}\nsimulate to {stop} s step 1 ms\n\
         log to \"{{run}}.mcap\" plant.theta1 ctrl.u\n\
         metric rmse_theta1 = rmse(plant.theta1)\nmetric ts = settling_time(plant.theta1, band 2 %)\n\
         expect rmse_theta1 < 0.0915 rad\n",
        p = f.display()
    );
    let path = dir.join(format!("mc{noise_seed}.dipc"));
    std::fs::write(&path, text).unwrap();
    path
}

/// `dipc run` of an `mc_script` plan ran every run to its end, and its exit code is the one its
/// results call for: 0 when every expectation holds, 1 when one fails (the scripts' RMSE bound
/// fails for some seeds), never an error.
fn assert_ran(o: &Output, results: &Path) {
    let text_ = text(o);
    let r: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(results).unwrap_or_else(|e| panic!("{e}: {text_}")),
    )
    .unwrap();
    assert!(
        r["runs"]
            .as_array()
            .unwrap()
            .iter()
            .all(|run| run["status"] == "ok"),
        "{text_}"
    );
    let want = if r["success"] == true { 0 } else { 1 };
    assert_eq!(o.status.code(), Some(want), "{text_}");
}

/// Every message of an MCAP file, per topic in sequence order, and its metadata records: what a
/// file holds, independent of how the writer thread interleaved the channels into chunks.
type Content = (
    BTreeMap<String, Vec<(u32, u64, Vec<u8>)>>,
    BTreeMap<String, BTreeMap<String, String>>,
);

fn content(path: &Path) -> Content {
    let bytes = std::fs::read(path).unwrap();
    let mut msgs: BTreeMap<String, Vec<(u32, u64, Vec<u8>)>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        msgs.entry(m.channel.topic.clone()).or_default().push((
            m.sequence,
            m.log_time,
            m.data.to_vec(),
        ));
    }
    for v in msgs.values_mut() {
        v.sort();
    }
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let md = summary
        .metadata_indexes
        .iter()
        .map(|i| {
            let m = mcap::read::metadata(&bytes, i).unwrap();
            (m.name, m.metadata)
        })
        .collect();
    (msgs, md)
}

#[test]
fn sharded_runs_merge_into_exactly_the_unsharded_results_with_the_same_mcap_contents() {
    let tmp = tempfile::tempdir().unwrap();
    let script = mc_script(tmp.path(), 11, 1.0, 10);
    let s = script.to_str().unwrap();
    let (whole, parts, merged) = (
        tmp.path().join("w"),
        tmp.path().join("p"),
        tmp.path().join("m"),
    );
    for d in [&whole, &parts, &merged] {
        std::fs::create_dir_all(d).unwrap();
    }
    // The same relative --out from different directories: the results must then be equal byte
    // for byte, MCAP paths included.
    let o = dipc(&whole, &["run", s, "--out", "out", "--quiet"]);
    let whole_json = std::fs::read_to_string(whole.join("out/mc10.metrics.json")).unwrap();
    assert!(
        whole_json.contains("\"holds\": false"),
        "a failing expectation is merged too"
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let mut dirs = vec![];
    for k in 0..4 {
        let d = format!("s{k}");
        let o = dipc(
            &parts,
            &[
                "run",
                s,
                "--out",
                &d,
                "--quiet",
                "--shard",
                &format!("{k}/4"),
            ],
        );
        assert_ran(&o, &parts.join(&d).join("mc10.metrics.json"));
        let shard = std::fs::read_to_string(parts.join(&d).join("mc10.metrics.json")).unwrap();
        assert!(shard.contains(&format!("\"index\": {k}")), "{shard}");
        dirs.push(parts.join(d).display().to_string());
    }
    let mut args = vec!["merge"];
    args.extend(dirs.iter().rev().map(String::as_str));
    args.extend(["--out", "out"]);
    let o = dipc(&merged, &args);
    assert!(
        text(&o).contains("merged 11 runs of plan `mc10`"),
        "{}",
        text(&o)
    );
    let merged_json = std::fs::read_to_string(merged.join("out/mc10.metrics.json")).unwrap();
    assert_eq!(merged_json, whole_json);
    let names: Vec<_> = std::fs::read_dir(whole.join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().ends_with(".mcap"))
        .collect();
    assert_eq!(names.len(), 11);
    for n in names {
        assert_eq!(
            content(&whole.join("out").join(&n)),
            content(&merged.join("out").join(&n)),
            "{n:?}"
        );
    }
    // The report reads the merged directory.
    let o = dipc(&merged, &["report", "out"]);
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn merge_refuses_a_missing_shard_and_shards_of_another_plan_naming_the_files() {
    let tmp = tempfile::tempdir().unwrap();
    let a = mc_script(tmp.path(), 4, 0.2, 10);
    let b = mc_script(tmp.path(), 4, 0.2, 11);
    for (script, k, out) in [(&a, 0, "a0"), (&a, 1, "a1"), (&a, 2, "a2"), (&b, 1, "b1")] {
        let o = dipc(
            tmp.path(),
            &[
                "run",
                script.to_str().unwrap(),
                "--out",
                out,
                "--quiet",
                "--shard",
                &format!("{k}/3"),
            ],
        );
        assert_ran(
            &o,
            &tmp.path().join(out).join(format!(
                "{}.metrics.json",
                script.file_stem().unwrap().to_str().unwrap()
            )),
        );
    }
    let o = dipc(tmp.path(), &["merge", "a0", "a2", "--out", "m"]);
    assert_eq!(o.status.code(), Some(2));
    let t = text(&o);
    assert!(
        t.contains("shard(s) 1/3 of 3 missing") && t.contains("a0/mc10.metrics.json"),
        "{t}"
    );
    // Another plan: the same names, but b's noise has another seed and so another hash.
    std::fs::rename(
        tmp.path().join("b1/mc11.metrics.json"),
        tmp.path().join("b1/mc10.metrics.json"),
    )
    .unwrap();
    let o = dipc(tmp.path(), &["merge", "a0", "b1", "a2", "--out", "m"]);
    let t = text(&o);
    assert!(
        t.contains(
            "`a0/mc10.metrics.json` and `b1/mc10.metrics.json` are results of different plans"
        ),
        "{t}"
    );
    let o = dipc(tmp.path(), &["merge", "a0", "a1", "a1", "a2", "--out", "m"]);
    let t = text(&o);
    assert!(t.contains("shard 1/3 is in both"), "{t}");
    assert!(!tmp.path().join("m/mc10.metrics.json").exists());
}

#[test]
fn merge_refuses_an_interrupted_shard_naming_it_and_the_resume_that_finishes_it() {
    let tmp = tempfile::tempdir().unwrap();
    let script = mc_script(tmp.path(), 4, 0.2, 10);
    let s = script.to_str().unwrap();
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
        assert_ran(&o, &tmp.path().join(&d).join("mc10.metrics.json"));
    }
    // Shard 1 as Ctrl-C leaves it: its last run `interrupted`.
    let file = tmp.path().join("s1/mc10.metrics.json");
    let mut r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let runs = r["runs"].as_array_mut().unwrap();
    let last = runs.last_mut().unwrap();
    last["status"] = "interrupted".into();
    let name = last["name"].as_str().unwrap().to_string();
    std::fs::write(&file, serde_json::to_string_pretty(&r).unwrap()).unwrap();
    let o = dipc(tmp.path(), &["merge", "s0", "s1", "--out", "m"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let t = text(&o);
    assert!(
        t.contains(&format!(
            "`s1/mc10.metrics.json` holds 1 interrupted run(s) (`{name}`, …)"
        )) && t.contains("--shard 1/2 --resume --out s1"),
        "{t}"
    );
    assert!(!tmp.path().join("m/mc10.metrics.json").exists(), "{t}");
}

#[test]
fn a_shard_run_or_resumed_into_another_shards_directory_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let script = mc_script(tmp.path(), 4, 0.2, 10);
    let s = script.to_str().unwrap();
    let o = dipc(
        tmp.path(),
        &["run", s, "--out", "s0", "--quiet", "--shard", "0/2"],
    );
    assert_ran(&o, &tmp.path().join("s0/mc10.metrics.json"));
    let results = tmp.path().join("s0/mc10.metrics.json");
    let before = std::fs::read_to_string(&results).unwrap();
    for extra in [&["--resume"][..], &[][..]] {
        let mut args = vec!["run", s, "--out", "s0", "--quiet", "--shard", "1/2"];
        args.extend(extra);
        let o = dipc(tmp.path(), &args);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", text(&o));
        let t = text(&o);
        assert!(
            t.contains("holds the results of shard 0/2 of this plan, and this is shard 1/2")
                && t.contains("each shard into its own directory"),
            "{extra:?}: {t}"
        );
        assert_eq!(std::fs::read_to_string(&results).unwrap(), before);
    }
    // Killed before it wrote its results: the journal tells whose runs are here.
    std::fs::remove_file(&results).unwrap();
    let o = dipc(
        tmp.path(),
        &[
            "run", s, "--out", "s0", "--quiet", "--shard", "1/2", "--resume",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("records 2 run(s) that shard 1/2 does not execute"),
        "{}",
        text(&o)
    );
    // Its own shard resumes there.
    let o = dipc(
        tmp.path(),
        &["run", s, "--out", "s0", "--shard", "0/2", "--resume"],
    );
    assert!(
        text(&o).contains("(2 resumed from earlier results)"),
        "{}",
        text(&o)
    );
}

#[test]
fn resume_reruns_only_the_runs_without_a_finalized_mcap_and_reproduces_the_results() {
    let tmp = tempfile::tempdir().unwrap();
    let script = mc_script(tmp.path(), 5, 1.0, 10);
    let s = script.to_str().unwrap();
    let o = dipc(tmp.path(), &["run", s, "--out", "out", "--quiet"]);
    assert_ran(&o, &tmp.path().join("out/mc10.metrics.json"));
    let out = tmp.path().join("out");
    let before = std::fs::read_to_string(out.join("mc10.metrics.json")).unwrap();
    // seed2: its file gone; seed3: cut short (a killed writer), then rebuilt by `dipc recover`,
    // which must not count as finished; seed4: a file of another run under its name.
    std::fs::remove_file(out.join("seed2.mcap")).unwrap();
    let full = std::fs::read(out.join("seed3.mcap")).unwrap();
    std::fs::write(out.join("seed3.mcap"), &full[..full.len() * 2 / 3]).unwrap();
    assert!(dipc(tmp.path(), &["recover", "out/seed3.mcap"])
        .status
        .success());
    std::fs::copy(out.join("seed5.mcap"), out.join("seed4.mcap")).unwrap();
    let o = dipc(tmp.path(), &["run", s, "--out", "out", "--resume"]);
    let t = text(&o);
    assert!(t.contains("2 run(s) resumed from earlier results"), "{t}");
    assert_eq!(
        std::fs::read_to_string(out.join("mc10.metrics.json")).unwrap(),
        before
    );
    for n in ["seed2", "seed3", "seed4"] {
        let bytes = std::fs::read(out.join(format!("{n}.mcap"))).unwrap();
        assert!(
            mcap::Summary::read(&bytes).unwrap().is_some(),
            "{n} rewritten whole"
        );
    }
    // Everything is complete now.
    let o = dipc(tmp.path(), &["run", s, "--out", "out", "--resume"]);
    assert!(text(&o).contains("5 run(s) resumed"), "{}", text(&o));
    // Results of another plan in the directory are refused, not mixed in.
    let other = mc_script(tmp.path(), 5, 1.0, 12);
    std::fs::copy(out.join("mc10.metrics.json"), out.join("mc12.metrics.json")).unwrap();
    std::fs::remove_file(out.join("mc10.runs.jsonl")).unwrap();
    let o = dipc(
        tmp.path(),
        &["run", other.to_str().unwrap(), "--out", "out", "--resume"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("holds results of another plan"),
        "{}",
        text(&o)
    );
}

/// The crash fixture, compiled and zipped into `dir/Crash.fmu`.
fn crash_fmu(dir: &Path) -> PathBuf {
    let fixtures = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let so = dir.join("Crash.so");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let o = Command::new(&cc)
        .args(["-shared", "-fPIC", "-O1", "-fvisibility=hidden", "-o"])
        .arg(&so)
        .arg(fixtures.join("crash_fmu.c"))
        .output()
        .unwrap_or_else(|e| panic!("cannot run the C compiler `{cc}`: {e}"));
    assert!(o.status.success(), "{}", text(&o));
    let path = dir.join("Crash.fmu");
    let mut z = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    let opts = zip::write::SimpleFileOptions::default().unix_permissions(0o644);
    z.start_file("modelDescription.xml", opts).unwrap();
    z.write_all(&std::fs::read(fixtures.join("crash_modelDescription.xml")).unwrap())
        .unwrap();
    z.start_file("binaries/linux64/Crash.so", opts).unwrap();
    z.write_all(&std::fs::read(&so).unwrap()).unwrap();
    z.finish().unwrap();
    path
}

#[test]
fn isolated_runs_report_a_segfault_an_abort_and_a_hang_and_the_others_complete() {
    let tmp = tempfile::tempdir().unwrap();
    let fmu = crash_fmu(tmp.path());
    let script = tmp.path().join("crash.dipc");
    std::fs::write(
        &script,
        format!(
            "fmu crash = \"{}\"\nset crash.crash_at = 0.05 s\nsweep crash.mode in [0, 1, 2, 3, 0]\n\
             simulate to 0.2 s step 10 ms\nlog to \"{{run}}.mcap\" crash.y\n\
             metric y_end = final(crash.y)\n",
            fmu.display()
        ),
    )
    .unwrap();
    let started = std::time::Instant::now();
    let o = dipc(
        tmp.path(),
        &[
            "run",
            script.to_str().unwrap(),
            "--out",
            "out",
            "--quiet",
            "--isolate",
            "--run-timeout",
            "3",
        ],
    );
    assert!(started.elapsed().as_secs() < 60, "the hang was not cut off");
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(tmp.path().join("out/crash.metrics.json")).unwrap(),
    )
    .unwrap();
    let runs = json["runs"].as_array().unwrap();
    let statuses: Vec<&str> = runs.iter().map(|r| r["status"].as_str().unwrap()).collect();
    assert_eq!(
        statuses,
        ["ok", "crashed", "crashed", "timed_out", "ok"],
        "{json:#}"
    );
    let err = |i: usize| runs[i]["error"].as_str().unwrap_or_default().to_string();
    assert!(err(1).contains("signal 11 (SIGSEGV)"), "{}", err(1));
    assert!(err(2).contains("signal 6 (SIGABRT)"), "{}", err(2));
    assert!(err(3).contains("no result after 3 s"), "{}", err(3));
    assert_eq!(runs[4]["metrics"]["y_end"].as_f64(), Some(0.2));
    assert!(runs[4]["mcap"].is_string() && runs[1]["mcap"].is_null());
    // Without isolation the segfault takes the whole process down.
    let o = dipc(
        tmp.path(),
        &[
            "run",
            script.to_str().unwrap(),
            "--out",
            "inproc",
            "--quiet",
        ],
    );
    assert_eq!(o.status.code(), None, "killed by a signal: {}", text(&o));
}

/// Messages the indexed view of a file serves (summary → chunk indexes → chunks).
fn indexed_message_count(bytes: &[u8]) -> u64 {
    let summary = mcap::Summary::read(bytes).unwrap().expect("a summary");
    let mut n = 0;
    for ci in &summary.chunk_indexes {
        n += summary.stream_chunk(bytes, ci).unwrap().count() as u64;
    }
    assert_eq!(summary.stats.as_ref().unwrap().message_count, n);
    n
}

#[test]
fn recover_makes_files_cut_at_any_offset_indexed_and_keeps_whole_chunks() {
    let tmp = tempfile::tempdir().unwrap();
    // 20 s at 1 ms: several chunks.
    let script = mc_script(tmp.path(), 1, 20.0, 10);
    let o = dipc(
        tmp.path(),
        &["run", script.to_str().unwrap(), "--out", "out", "--quiet"],
    );
    assert_ran(&o, &tmp.path().join("out/mc10.metrics.json"));
    let full = std::fs::read(tmp.path().join("out/seed1.mcap")).unwrap();
    let total = indexed_message_count(&full);
    let mut last = 0;
    for frac in [0.05, 0.3, 0.6, 0.9, 0.999] {
        let cut = (full.len() as f64 * frac) as usize;
        let path = tmp.path().join(format!("cut{cut}.mcap"));
        std::fs::write(&path, &full[..cut]).unwrap();
        assert!(
            mcap::Summary::read(&full[..cut]).is_err()
                || mcap::Summary::read(&full[..cut]).unwrap().is_none()
        );
        let o = dipc(tmp.path(), &["recover", path.to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o));
        assert!(text(&o).contains("lost:"), "{}", text(&o));
        let n = indexed_message_count(&std::fs::read(&path).unwrap());
        // A cut in the summary section (the last 0.1 %) loses no message.
        assert!(n >= last && n <= total, "cut at {cut}: {n} of {total}");
        if frac < 0.9 {
            assert!(n < total, "cut at {cut}: {n} of {total}");
        }
        last = n;
    }
    assert!(
        last > total / 2,
        "most chunks survive a cut near the end: {last} of {total}"
    );
}

#[test]
fn recover_rebuilds_the_file_of_a_sigkilled_run_as_an_indexed_file() {
    let tmp = tempfile::tempdir().unwrap();
    let script = mc_script(tmp.path(), 1, 600.0, 10);
    let mut child = Command::new(env!("CARGO_BIN_EXE_dipc"))
        .current_dir(tmp.path())
        .args(["run", script.to_str().unwrap(), "--out", "out", "--quiet"])
        .spawn()
        .unwrap();
    let file = tmp.path().join("out/seed1.mcap");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while std::fs::metadata(&file).map_or(0, |m| m.len()) < 3_000_000 {
        assert!(
            std::time::Instant::now() < deadline,
            "the run did not write 3 MB"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before the kill"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let killed = std::fs::read(&file).unwrap();
    assert!(
        mcap::Summary::read(&killed).map_or(true, |s| s.is_none()),
        "no summary after a kill"
    );
    let o = dipc(
        tmp.path(),
        &["recover", "out/seed1.mcap", "--out", "rec.mcap"],
    );
    assert!(o.status.success(), "{}", text(&o));
    let rec = std::fs::read(tmp.path().join("rec.mcap")).unwrap();
    let n = indexed_message_count(&rec);
    assert!(n > 10_000, "{}: {n} messages", text(&o));
    // The rebuilt file says it was recovered, so `--resume` would not take it for a finished run.
    let summary = mcap::Summary::read(&rec).unwrap().unwrap();
    assert!(summary
        .metadata_indexes
        .iter()
        .any(|m| m.name == "dipc.recovered"));
}

#[test]
fn reusing_instances_between_runs_gives_the_same_files_byte_for_byte_as_fresh_ones() {
    let dir = tempfile::tempdir().unwrap();
    let script = mc_script(dir.path(), 4, 1.0, 3);
    let script = script.to_str().unwrap();
    let mut files: BTreeMap<&str, BTreeMap<String, Vec<u8>>> = BTreeMap::new();
    for policy in ["never", "kit", "always"] {
        // The same relative --out from different directories, so the results name the same
        // MCAP paths; the short runs miss the script's expectation (exit 1) in every policy.
        let cwd = dir.path().join(policy);
        std::fs::create_dir_all(&cwd).unwrap();
        let out = cwd.join("out");
        let args = ["run", script, "--out", "out", "--jobs", "1"];
        let o = dipc(&cwd, &[&args[..], &["--reuse", policy]].concat());
        assert_eq!(o.status.code(), Some(1), "{policy}: {}", text(&o));
        // The policy took effect: one worker runs the 4 runs, so with reuse the last 3 runs
        // take the 2 instances of the run before, reset (and `never` reuses none).
        let said = text(&o).contains("6 of 8 instances were an earlier run's, reset (--reuse)");
        assert_eq!(said, policy != "never", "{policy}: {}", text(&o));
        let mut got = BTreeMap::new();
        for e in std::fs::read_dir(&out).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if name.ends_with(".mcap") || name.ends_with(".metrics.json") {
                got.insert(name, std::fs::read(&p).unwrap());
            }
        }
        assert_eq!(got.len(), 5, "{policy}: {:?}", got.keys());
        files.insert(policy, got);
    }
    // The metrics and every MCAP file, byte for byte (the writer's output depends on the plan only).
    assert_eq!(files["kit"], files["never"]);
    assert_eq!(files["always"], files["never"]);
    let o = dipc(
        dir.path(),
        &["run", script, "--out", "x", "--reuse", "sometimes"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("unknown reuse policy `sometimes` (never, kit, always)"),
        "{}",
        text(&o)
    );
}
