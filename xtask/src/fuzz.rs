//! `cargo xtask fuzz`: run every fuzz target of `fuzz/` (cargo-fuzz on nightly, libFuzzer) for a
//! fixed time each, print what each run reached (executions, coverage) and fail with the
//! reproducer's path when a target crashes.
//!
//! It installs nothing: it checks `cargo +nightly fuzz --version` first and says what to install.
//! Builds go to `fuzz/target` (a workspace of its own, built by nightly with coverage flags, so it
//! never invalidates the stable builds in the workspace's target directory). libFuzzer writes the
//! inputs it finds into the first corpus directory it is given, so each target gets a working
//! corpus `<target dir>/fuzz/corpus/<name>` first and the committed seeds `fuzz/corpus/<name>`
//! second, read only: a run never dirties the tree, and a local rerun resumes from everything
//! found before. Crash reproducers and the full logs go to `<target dir>/fuzz/` too.

use crate::cmd::{self, workspace_root};
use anyhow::{bail, Context, Result};
use std::path::Path;
use std::process::Command;

/// Fuzzing time per target, unless `--seconds` says otherwise.
const DEFAULT_SECONDS: u64 = 60;
/// An input slower than this is a failure (a hang), reported as a crash would be.
const INPUT_TIMEOUT_SECONDS: u64 = 10;
/// libFuzzer's memory ceiling per process; one input sizing a huge allocation fails the target.
const RSS_LIMIT_MB: u64 = 2048;
/// No sanitizer: the fuzzed code is safe Rust, so AddressSanitizer would only slow it; panics
/// and aborts are caught without it.
const SANITIZER: &str = "none";

#[derive(clap::Args)]
pub struct Args {
    /// Seconds of fuzzing per target (libFuzzer's -max_total_time)
    #[arg(long, default_value_t = DEFAULT_SECONDS)]
    pub seconds: u64,
    /// Run only this target (repeatable; default: every fuzz/fuzz_targets/*.rs)
    #[arg(long = "only", value_name = "TARGET")]
    pub only: Vec<String>,
    /// Build with debug assertions and overflow checks (cargo-fuzz's `-a`). Off by default: the
    /// targets then run the code as `dipc` ships it (release, wrapping arithmetic), so a crash is
    /// one users can hit; on, they also stop at overflows, the `mcap` crate's among them, which
    /// wrap harmlessly in release builds.
    #[arg(long)]
    pub debug_assertions: bool,
    /// libFuzzer's random seed (default: a new one each run). `cargo xtask test` fixes it, so
    /// that a crash CI finds starts from the same mutations when it is rerun here.
    #[arg(long)]
    pub seed: Option<u64>,
}

impl Default for Args {
    fn default() -> Args {
        Args {
            seconds: DEFAULT_SECONDS,
            only: Vec::new(),
            debug_assertions: false,
            seed: None,
        }
    }
}

/// What one target's run reached, from libFuzzer's last status line.
#[derive(Debug, Default, PartialEq)]
struct Stats {
    execs: u64,
    cov: u64,
    ft: u64,
    corpus: u64,
}

pub fn run_fuzz(args: Args) -> Result<()> {
    check_tools()?;
    let fuzz_dir = workspace_root().join("fuzz");
    let targets = select(all_targets(&fuzz_dir)?, &args.only)?;
    let work = cmd::target_dir()?.join("fuzz");
    cmd::run(
        "cargo +nightly fuzz build",
        &mut nightly_fuzz(&fuzz_dir, "build", args.debug_assertions),
    )?;
    let mut rows = Vec::new();
    let mut crashes = Vec::new();
    for t in &targets {
        let (stats, crash) = run_target(&fuzz_dir, &work, t, &args)?;
        if let Some(c) = crash {
            crashes.push(c);
        }
        rows.push((t.clone(), stats));
    }
    print_table(&rows, args.seconds);
    if !crashes.is_empty() {
        bail!("fuzzing failed:\n{}", crashes.join("\n"));
    }
    Ok(())
}

/// The rustup proxy's `cargo +nightly fuzz <sub> --sanitizer none -O|-a --fuzz-dir fuzz
/// --target-dir fuzz/target` (the build directory given so that CARGO_TARGET_DIR, set on CI, does
/// not send the nightly builds into the stable ones' directory). The variables cargo sets for
/// xtask name the stable toolchain; left in, cargo-fuzz would call stable's cargo, which refuses
/// the nightly flags.
fn nightly_fuzz(fuzz_dir: &Path, sub: &str, debug_assertions: bool) -> Command {
    let mut c = Command::new("cargo");
    c.args(["+nightly", "fuzz", sub, "--sanitizer", SANITIZER])
        .arg(if debug_assertions {
            "--debug-assertions"
        } else {
            "--release"
        })
        .arg("--fuzz-dir")
        .arg(fuzz_dir)
        .arg("--target-dir")
        .arg(fuzz_dir.join("target"))
        .current_dir(workspace_root())
        .env_remove("CARGO")
        .env_remove("RUSTC")
        .env_remove("RUSTDOC")
        .env_remove("RUSTUP_TOOLCHAIN");
    c
}

/// Fail, saying what to install, unless `cargo +nightly fuzz` works.
pub fn check_tools() -> Result<()> {
    let out = Command::new("cargo")
        .args(["+nightly", "fuzz", "--version"])
        .env_remove("CARGO")
        .env_remove("RUSTUP_TOOLCHAIN")
        .output();
    let why = match out {
        Ok(o) if o.status.success() => {
            eprintln!(
                "== xtask: {}",
                String::from_utf8_lossy(&o.stdout).trim_end()
            );
            return Ok(());
        }
        Ok(o) => String::from_utf8_lossy(&o.stderr).trim_end().to_string(),
        Err(e) => format!("cannot start cargo: {e}"),
    };
    bail!(
        "`cargo +nightly fuzz --version` failed:\n{why}\n\ncargo xtask fuzz needs the nightly \
         toolchain and cargo-fuzz; install them with\n  rustup toolchain install nightly \
         --profile minimal\n  cargo install cargo-fuzz --locked"
    )
}

/// Every `fuzz/fuzz_targets/*.rs`, by name, sorted.
fn all_targets(fuzz_dir: &Path) -> Result<Vec<String>> {
    let dir = fuzz_dir.join("fuzz_targets");
    let mut names = Vec::new();
    for e in std::fs::read_dir(&dir).with_context(|| format!("reading {}", dir.display()))? {
        let p = e?.path();
        if p.extension().is_some_and(|x| x == "rs") {
            if let Some(stem) = p.file_stem() {
                names.push(stem.to_string_lossy().into_owned());
            }
        }
    }
    names.sort();
    Ok(names)
}

/// The targets `--only` names (each must exist), or all.
fn select(all: Vec<String>, only: &[String]) -> Result<Vec<String>> {
    if only.is_empty() {
        return Ok(all);
    }
    if let Some(bad) = only.iter().find(|o| !all.contains(o)) {
        bail!(
            "no fuzz target `{bad}`; the targets are: {}",
            all.join(", ")
        );
    }
    Ok(all.into_iter().filter(|t| only.contains(t)).collect())
}

/// Fuzz `target` for `args.seconds`; its stats, and a description of the crash if there was one.
fn run_target(
    fuzz_dir: &Path,
    work: &Path,
    target: &str,
    args: &Args,
) -> Result<(Stats, Option<String>)> {
    let seconds = args.seconds;
    let corpus = work.join("corpus").join(target);
    let artifacts = work.join("artifacts").join(target);
    let logs = work.join("logs");
    for d in [&corpus, &artifacts, &logs] {
        std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
    }
    let log_path = logs.join(format!("{target}.log"));
    let log = std::fs::File::create(&log_path)
        .with_context(|| format!("creating {}", log_path.display()))?;
    eprintln!(
        "\n== xtask: fuzz {target} for {seconds} s (log: {})",
        log_path.display()
    );
    let status = nightly_fuzz(fuzz_dir, "run", args.debug_assertions)
        .arg(target)
        .arg(&corpus)
        .arg(fuzz_dir.join("corpus").join(target))
        .arg("--")
        .arg(format!("-max_total_time={seconds}"))
        .arg(format!("-timeout={INPUT_TIMEOUT_SECONDS}"))
        .arg(format!("-rss_limit_mb={RSS_LIMIT_MB}"))
        .args(args.seed.map(|n| format!("-seed={n}")))
        // After cargo-fuzz's own -artifact_prefix (fuzz/artifacts/), which libFuzzer overrides
        // with the last one given: reproducers stay out of the tree.
        .arg(format!("-artifact_prefix={}/", artifacts.display()))
        .stdout(log.try_clone()?)
        .stderr(log)
        .status()
        .with_context(|| format!("could not start cargo +nightly fuzz run {target}"))?;
    let text = std::fs::read_to_string(&log_path).unwrap_or_default();
    let stats = last_stats(&text).unwrap_or_default();
    if status.success() {
        return Ok((stats, None));
    }
    let tail: Vec<&str> = text.lines().rev().take(40).collect();
    for line in tail.iter().rev() {
        eprintln!("   {line}");
    }
    let crash = match reproducer(&text) {
        Some(path) => format!(
            "  {target}: crashed ({status}); reproducer {path}\n    rerun it: cargo +nightly \
             fuzz run --fuzz-dir fuzz --sanitizer {SANITIZER} {} {target} {path}\n    log: {}",
            if args.debug_assertions { "-a" } else { "-O" },
            log_path.display()
        ),
        None => format!(
            "  {target}: failed ({status}) without a reproducer (a build error?); log: {}",
            log_path.display()
        ),
    };
    Ok((stats, Some(crash)))
}

/// The numbers of libFuzzer's last status line (`#N  DONE  cov: C ft: F corp: K/…`).
fn last_stats(log: &str) -> Option<Stats> {
    let line = log
        .lines()
        .rev()
        .find(|l| l.starts_with('#') && l.contains(" cov: "))?;
    let field = |key: &str| -> Option<u64> {
        let rest = &line[line.find(key)? + key.len()..];
        let digits: String = rest
            .trim_start()
            .chars()
            .take_while(char::is_ascii_digit)
            .collect();
        digits.parse().ok()
    };
    Some(Stats {
        execs: line[1..]
            .split(|c: char| !c.is_ascii_digit())
            .next()?
            .parse()
            .ok()?,
        cov: field("cov:")?,
        ft: field("ft:")?,
        corpus: field("corp:")?,
    })
}

/// The input libFuzzer saved for a crash, timeout or out-of-memory (`Test unit written to P`).
fn reproducer(log: &str) -> Option<String> {
    const MARK: &str = "Test unit written to ";
    log.lines()
        .rev()
        .find_map(|l| l.find(MARK).map(|i| l[i + MARK.len()..].trim().to_string()))
}

fn print_table(rows: &[(String, Stats)], seconds: u64) {
    eprintln!("\n== xtask: fuzzing, {seconds} s per target");
    eprintln!(
        "{:<16} {:>12} {:>9} {:>8} {:>8} {:>8}",
        "target", "executions", "exec/s", "cov", "ft", "corpus"
    );
    for (t, s) in rows {
        eprintln!(
            "{:<16} {:>12} {:>9} {:>8} {:>8} {:>8}",
            t,
            s.execs,
            s.execs / seconds.max(1),
            s.cov,
            s.ft,
            s.corpus
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LOG: &str = "#14\tINITED cov: 2327 ft: 5426 corp: 13/57Kb exec/s: 0 rss: 42Mb\n\
        #167679\tREDUCE cov: 4165 ft: 13245 corp: 1386/6111Kb lim: 22255 exec/s: 8383 rss: 43Mb\n\
        #170001\tDONE   cov: 4170 ft: 13300 corp: 1390/6120Kb lim: 22255 exec/s: 8500 rss: 43Mb\n\
        Done 170001 runs in 20 second(s)\n";

    #[test]
    fn the_last_status_line_gives_the_numbers() {
        let s = last_stats(LOG).unwrap();
        assert_eq!(
            s,
            Stats {
                execs: 170001,
                cov: 4170,
                ft: 13300,
                corpus: 1390
            }
        );
        assert_eq!(last_stats("no fuzzer ran\n"), None);
    }

    #[test]
    fn the_reproducer_is_the_path_libfuzzer_wrote() {
        let log = "thread panicked at x.rs:1\n==1== ERROR: libFuzzer: deadly signal\n\
            artifact_prefix='/t/a/'; Test unit written to /t/a/crash-0a1b\nBase64: AA==\n";
        assert_eq!(reproducer(log).as_deref(), Some("/t/a/crash-0a1b"));
        assert_eq!(reproducer(LOG), None);
    }

    #[test]
    fn only_must_name_existing_targets() {
        let all = vec!["a".to_string(), "b".to_string()];
        assert_eq!(select(all.clone(), &[]).unwrap(), all);
        assert_eq!(select(all.clone(), &["b".into()]).unwrap(), ["b"]);
        let e = select(all, &["c".into()]).unwrap_err().to_string();
        assert!(
            e.contains("no fuzz target `c`") && e.contains("a, b"),
            "{e}"
        );
    }
}
