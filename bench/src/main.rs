//! `dipc-bench`: every measurement of issue 8 in one run, printed as one table with ratios against
//! baselines measured in the same run (medians of repeated trials, ± half the range).
//!
//! `cargo run --release -p dipc-bench` (add `--quick` for a fast smoke run, `--sweep-only` for
//! section 3 alone: the sweep, where each run's time goes, instance reuse). Needs
//! `{DipcPlant,FlqgController}.fmu` (`cargo xtask fmu`) in `--fmu-dir`, else `$DIPC_FMU_DIR`
//! (set by `cargo xtask bench`), else `target/fmu`; sections whose FMU is missing say so and are
//! skipped. Peak memory is measured in child processes of this binary
//! (`--child-plan`), so each figure is that of one run or one sweep alone.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use anyhow::{bail, Context, Result};
use clap::Parser;
use dipc_bench::alloc::{self, CountingAlloc};
use dipc_bench::direct::{self, InProcessLoop};
use dipc_bench::exp::{self, ExecTiming};
use dipc_bench::stats::{interleave, repeat, Summary};
use dipc_bench::{fmu_step, peers, plans};
use dipc_runfiles::{ChunkCompression, McapOptions, MessageEncoding};
use fmi2_import::Fmu;

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

#[derive(Parser)]
#[command(
    name = "dipc-bench",
    about = "Benchmarks of the DIPC FMUs and the dipc runner"
)]
struct Args {
    /// Short horizons and few trials (a smoke run of every section, not for the record).
    #[arg(long)]
    quick: bool,
    /// Directory holding DipcPlant.fmu and FlqgController.fmu (default: $DIPC_FMU_DIR, else
    /// <workspace>/target/fmu).
    #[arg(long)]
    fmu_dir: Option<PathBuf>,
    /// Python interpreter with fmpy, libcosimpy and ecospy (default:
    /// <workspace>/.venv/bin/python).
    #[arg(long)]
    python: Option<PathBuf>,
    /// The `dipc` binary timed with and without --isolate beside the peers (default: the one
    /// next to this binary, built by `cargo build --release -p dipc-cli`).
    #[arg(long)]
    dipc: Option<PathBuf>,
    /// Skip the peer masters (fmpy, libcosim, Ecos) and the `dipc run` CLI rows.
    #[arg(long, alias = "no-fmpy")]
    no_peers: bool,
    /// Where the MCAP files of timed runs are written (and deleted).
    #[arg(long)]
    scratch: Option<PathBuf>,
    /// Also write the results as a Markdown table to this file.
    #[arg(long)]
    markdown: Option<PathBuf>,
    /// Internal: execute this plan JSON once and print the peak RSS (memory section).
    #[arg(long, hide = true)]
    child_plan: Option<PathBuf>,
    /// Internal: --child-plan runs the plan with `log none` (the bench's no-MCAP row; for
    /// profiling the master alone).
    #[arg(long, hide = true)]
    child_no_mcap: bool,
    /// Write the paper_realistic plan the bench times (JSON) to this file and exit (for
    /// profiling: `perf record dipc-bench --child-plan FILE`).
    #[arg(long)]
    dump_plan: Option<PathBuf>,
    /// Only section 3, the sweep (for working on sweep setup: `--sweep-only`).
    #[arg(long)]
    sweep_only: bool,
    /// Internal: parallel runs for --child-plan.
    #[arg(long, hide = true, default_value_t = 0)]
    child_jobs: usize,
}

/// Trial counts and horizons.
struct Budget {
    step_n: usize,
    step_trials: usize,
    run_stop: f64,
    run_trials: usize,
    /// Rounds of the interleaved runs behind goals 2 and 3 (MCAP, `log none`, in-process).
    ratio_trials: usize,
    peer_stop: f64,
    peer_trials: usize,
    sweep_stop: f64,
    sweep_trials: usize,
    alloc_n: u64,
    codec_trials: usize,
    /// The long run of the memory section (one simulated hour).
    long_stop: f64,
}

impl Budget {
    fn new(quick: bool) -> Budget {
        if quick {
            Budget {
                step_n: 5_000,
                step_trials: 3,
                run_stop: 20.0,
                run_trials: 2,
                ratio_trials: 2,
                peer_stop: 2.0,
                peer_trials: 1,
                sweep_stop: 1.0,
                sweep_trials: 1,
                alloc_n: 1_000,
                codec_trials: 1,
                long_stop: 240.0,
            }
        } else {
            Budget {
                step_n: 20_000,
                step_trials: 7,
                run_stop: 120.0,
                run_trials: 5,
                ratio_trials: 9,
                peer_stop: 10.0,
                peer_trials: 3,
                sweep_stop: 20.0,
                sweep_trials: 3,
                alloc_n: 5_000,
                codec_trials: 3,
                long_stop: 3600.0,
            }
        }
    }
}

const H: f64 = 1e-3;

/// The printed report: lines of sections, and the targets with PASS/MISS.
#[derive(Default)]
struct Report {
    lines: Vec<(String, String, String)>,
    targets: Vec<(String, String, Option<bool>)>,
}

impl Report {
    fn section(&mut self, title: &str) {
        println!("\n== {title} ==");
        self.lines
            .push((format!("**{title}**"), String::new(), String::new()));
    }
    fn row(&mut self, what: &str, value: String, note: String) {
        println!("  {what:<52} {value:>22}  {note}");
        self.lines.push((what.to_string(), value, note));
    }
    fn skip(&mut self, what: &str, why: &str) {
        // One line: diagnostics span several.
        let first = why.lines().find(|l| !l.trim().is_empty()).unwrap_or(why);
        self.row(what, "skipped".into(), first.trim().to_string());
    }
    fn target(&mut self, what: &str, measured: String, pass: Option<bool>) {
        self.targets.push((what.to_string(), measured, pass));
    }
    fn markdown(&self, header: &str) -> String {
        let mut s = format!("{header}\n\n| measurement | value | note |\n|---|---:|---|\n");
        for (a, b, c) in &self.lines {
            s += &format!("| {a} | {b} | {c} |\n");
        }
        s += "\n| target | measured | result |\n|---|---:|---|\n";
        for (a, b, p) in &self.targets {
            s += &format!("| {a} | {b} | {} |\n", verdict(*p));
        }
        s
    }
}

fn verdict(p: Option<bool>) -> &'static str {
    match p {
        Some(true) => "PASS",
        Some(false) => "MISS",
        None => "n/a",
    }
}

fn pm(s: &Summary, unit: &str, digits: usize) -> String {
    format!(
        "{:.*} {unit} ± {:.0}%",
        digits,
        s.median,
        s.spread_percent()
    )
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("bench/ has a parent")
        .to_path_buf()
}

fn main() -> ExitCode {
    match real_main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn real_main() -> Result<()> {
    let args = Args::parse();
    let scratch = args.scratch.clone().unwrap_or_else(std::env::temp_dir);
    if let Some(plan) = &args.child_plan {
        return child(plan, args.child_jobs, &scratch, args.child_no_mcap);
    }
    let ws = workspace();
    let fmu_dir = args
        .fmu_dir
        .clone()
        .or_else(|| {
            std::env::var_os("DIPC_FMU_DIR")
                .filter(|d| !d.is_empty())
                .map(PathBuf::from)
        })
        .unwrap_or_else(|| ws.join("target/fmu"));
    let plant_path = fmu_dir.join("DipcPlant.fmu");
    let ctrl_path = fmu_dir.join("FlqgController.fmu");
    let b = Budget::new(args.quick);
    if let Some(path) = &args.dump_plan {
        let plan = plans::paper_realistic(&plant_path, &ctrl_path, b.run_stop, H, plans::LAW_FLQR);
        std::fs::write(path, plan.to_json())?;
        return Ok(());
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("model name"))
                .map(|v| v.trim_start_matches([' ', '\t', ':']).to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let header = format!(
        "dipc-bench{}: {cores} cores, {cpu}; medians of repeated trials ± half the range",
        if args.quick { " --quick" } else { "" }
    );
    println!("{header}");
    let mut r = Report::default();

    let open = |p: &Path| -> Result<Fmu, String> {
        if !p.is_file() {
            return Err(format!("{} not found (run `cargo xtask fmu`)", p.display()));
        }
        Fmu::open(p).map_err(|e| format!("{}: {e}", p.display()))
    };
    let plant = open(&plant_path);
    let ctrl = open(&ctrl_path);

    let both = plant.is_ok() && ctrl.is_ok();
    if !args.sweep_only {
        // ---- 1. doStep through the C ABI vs the Rust model ----
        r.section("1. cost per step: FMU through the C ABI vs the Rust model called directly");
        step_costs(&mut r, &b, &plant, &ctrl)?;

        // ---- 2. paper_realistic: runner vs in-process loop vs the peers (fmpy, libcosim, Ecos) ----
        r.section(
            "2. paper_realistic (FLQG, hgo_kalman, noisy positions, 1 ms, every output to MCAP)",
        );
        if both {
            closed_loop(&mut r, &b, &ws, &plant_path, &ctrl_path, &scratch, &args)?;
        } else {
            let why = ctrl
                .as_ref()
                .err()
                .or(plant.as_ref().err())
                .unwrap()
                .clone();
            r.skip("runner, in-process loop, peers", &why);
            r.target("runner ≥ 1000× real time with logging", "-".into(), None);
            r.target("runner ≤ 1.5× in-process loop time", "-".into(), None);
            r.target(
                "MCAP (zstd) run ≤ 1.3× the run without MCAP",
                "-".into(),
                None,
            );
            r.target(
                "runner without MCAP ≤ 1.6× in-process loop time",
                "-".into(),
                None,
            );
            r.target("runner ≥ 20× faster than fmpy loop", "-".into(), None);
        }
    }

    // ---- 3. the HGO sweep, 1 core vs all ----
    let sweep_plan = if both {
        // The title names the grid actually timed: the example's, or the fallback's.
        let (plan, source, example_error) = sweep_plan(&b, &ws, &plant_path, &ctrl_path);
        r.section(&format!(
            "3. HGO sweep ({}), 1 core vs all cores",
            plans::grid_label(&plan)
        ));
        if let Some(e) = example_error {
            r.skip("examples/hgo_scan.dipc", &e);
        }
        sweep(&mut r, &b, &plan, source, &scratch, cores)?;
        Some(plan)
    } else {
        r.section("3. HGO sweep, 1 core vs all cores");
        r.skip("sweep", "needs both FMUs");
        r.target("sweep ≥ 1.8× faster on 2 cores", "-".into(), None);
        r.target(
            "hgo_scan wall (jobs=1, pinned) / Σ loop time ≤ 1.15×",
            "-".into(),
            None,
        );
        None
    };

    // ---- 4. memory and allocations ----
    if !args.sweep_only {
        r.section("4. peak memory (VmHWM of a child process) and allocations per step");
        if both {
            let run_plan =
                plans::paper_realistic(&plant_path, &ctrl_path, b.run_stop, H, plans::LAW_FLQR);
            let long_plan =
                plans::paper_realistic(&plant_path, &ctrl_path, b.long_stop, H, plans::LAW_FLQR);
            memory(&mut r, &run_plan, &long_plan, sweep_plan.as_ref(), &scratch)?;
            allocations(&mut r, &run_plan, b.alloc_n)?;
        } else {
            r.skip("memory and allocations", "needs both FMUs");
            r.target("master loop allocations per step = 0", "-".into(), None);
        }
    }

    println!("\n== targets ==");
    for (what, measured, pass) in &r.targets {
        println!("  {what:<52} {measured:>22}  {}", verdict(*pass));
    }
    if let Some(md) = &args.markdown {
        std::fs::write(md, r.markdown(&header))
            .with_context(|| format!("cannot write {}", md.display()))?;
        println!("\n(markdown written to {})", md.display());
    }
    Ok(())
}

fn step_costs(
    r: &mut Report,
    b: &Budget,
    plant: &Result<Fmu, String>,
    ctrl: &Result<Fmu, String>,
) -> Result<()> {
    let forces = direct::force_sequence(b.step_n, H);
    let substeps = match plant {
        Ok(f) => fmu_step::plant_substeps(f, H).context("plant FMU substeps")?,
        Err(_) => 2,
    };
    let plant_direct = repeat::<()>(1, b.step_trials, || {
        Ok(direct::plant_steps(&forces, H, substeps))
    })
    .unwrap();
    match plant {
        Ok(f) => {
            let fmu = repeat(1, b.step_trials, || {
                fmu_step::plant_steps(f, &forces, H, &direct::HANGING_START)
            })
            .context("plant FMU steps")?;
            r.row(
                "DipcPlant: fmi2SetReal u + fmi2DoStep + fmi2GetReal ×6",
                pm(&fmu, "ns", 0),
                format!("{substeps} RK4 substeps"),
            );
            r.row(
                "dipc_model::plant::integrate (same substeps)",
                pm(&plant_direct, "ns", 0),
                String::new(),
            );
            r.row(
                "  ratio FMU / direct",
                format!("{:.2}×", fmu.median / plant_direct.median),
                "FFI + get/set + the FMU's energy output".into(),
            );
        }
        Err(why) => {
            r.skip("DipcPlant through the C ABI", why);
            r.row(
                "dipc_model::plant::integrate",
                pm(&plant_direct, "ns", 0),
                String::new(),
            );
        }
    }
    let meas = direct::measurement_sequence(b.step_n, H);
    for (name, law) in [("FLQR", plans::LAW_FLQR), ("LQR", plans::LAW_LQR)] {
        let cfg = direct::controller_config(direct::law_of(law), H);
        let d = repeat(1, b.step_trials, || direct::controller_steps(&cfg, &meas))
            .map_err(|e| anyhow::anyhow!("controller design: {e}"))?;
        match ctrl {
            Ok(f) => {
                let fmu = repeat(1, b.step_trials, || {
                    fmu_step::controller_steps(f, &meas, H, law, plans::ESTIMATOR_HGO_KALMAN)
                })
                .context("controller FMU steps")?;
                r.row(
                    &format!("FlqgController {name}+hgo_kalman: set y ×3 + doStep + get u"),
                    pm(&fmu, "ns", 0),
                    String::new(),
                );
                r.row(
                    &format!("dipc_model Controller::update ({name}+hgo_kalman)"),
                    pm(&d, "ns", 0),
                    String::new(),
                );
                r.row(
                    "  ratio FMU / direct",
                    format!("{:.2}×", fmu.median / d.median),
                    String::new(),
                );
            }
            Err(why) => {
                r.skip(&format!("FlqgController {name} through the C ABI"), why);
                r.row(
                    &format!("dipc_model Controller::update ({name}+hgo_kalman)"),
                    pm(&d, "ns", 0),
                    String::new(),
                );
            }
        }
    }
    Ok(())
}

fn rt_summary(timings: &[ExecTiming]) -> Summary {
    Summary::of(
        &timings
            .iter()
            .map(|t| t.realtime_factor())
            .collect::<Vec<_>>(),
    )
    .expect("at least one timing")
}

/// One execution of a one-run `plan` (MCAP under `scratch`, none without), failing if the run
/// did not complete.
fn timed_run(plan: &dipc_plan::Plan, scratch: Option<&Path>) -> Result<ExecTiming> {
    completed(plan, exp::time_execute(plan, 1, scratch)?)
}

/// `t`, or an error naming the first run of `plan` that did not complete.
fn completed(plan: &dipc_plan::Plan, t: ExecTiming) -> Result<ExecTiming> {
    if let Some((run, why)) = t.failed.first() {
        bail!("run `{run}` of `{}` did not complete: {why}", plan.name);
    }
    Ok(t)
}

fn time_plan(
    plan: &dipc_plan::Plan,
    jobs: usize,
    trials: usize,
    scratch: Option<&Path>,
) -> Result<Vec<ExecTiming>> {
    time_plan_with(plan, jobs, trials, scratch, Default::default())
}

fn time_plan_with(
    plan: &dipc_plan::Plan,
    jobs: usize,
    trials: usize,
    scratch: Option<&Path>,
    mcap: McapOptions,
) -> Result<Vec<ExecTiming>> {
    time_plan_reusing(plan, jobs, trials, scratch, mcap, Default::default())
}

fn time_plan_reusing(
    plan: &dipc_plan::Plan,
    jobs: usize,
    trials: usize,
    scratch: Option<&Path>,
    mcap: McapOptions,
    reuse: dipc_runner::exec::ReusePolicy,
) -> Result<Vec<ExecTiming>> {
    let mut v = Vec::new();
    for _ in 0..trials {
        let t = exp::time_execute_reusing(plan, jobs, scratch, mcap, reuse)?;
        v.push(completed(plan, t)?);
    }
    Ok(v)
}

fn closed_loop(
    r: &mut Report,
    b: &Budget,
    ws: &Path,
    plant_path: &Path,
    ctrl_path: &Path,
    scratch: &Path,
    args: &Args,
) -> Result<()> {
    let plan = plans::paper_realistic(plant_path, ctrl_path, b.run_stop, H, plans::LAW_FLQR);
    // Warm-up (page cache of the FMUs, first dlopen), then the timed trials.
    exp::time_execute(&plans::with_stop(plan.clone(), 1.0), 1, Some(scratch))?;
    // The three runs the goal ratios compare (full MCAP, `log none`, the in-process loop) are
    // timed interleaved, one of each per round in a rotating order, so that their ratios compare
    // trials of the same rounds of a noisy host (`stats::interleave`).
    let bare_plan = plans::log_none(plan.clone());
    let substeps = fmu_step::plant_substeps(&Fmu::open(plant_path)?, H)?;
    let law = direct::law_of(plans::LAW_FLQR);
    let mut mcap_bytes = 0;
    let mut with_mcap = || -> Result<f64> {
        let t = timed_run(&plan, Some(scratch))?;
        mcap_bytes = t.mcap_bytes; // the same plan every time: the same file
        Ok(t.realtime_factor())
    };
    let mut without_mcap = || -> Result<f64> { Ok(timed_run(&bare_plan, None)?.realtime_factor()) };
    let mut in_process = || -> Result<f64> {
        let mut l = InProcessLoop::new(law, b.run_stop, H, substeps)
            .map_err(|e| anyhow::anyhow!("controller design: {e}"))?;
        let t0 = std::time::Instant::now();
        let out = l.run();
        let wall = t0.elapsed().as_secs_f64();
        std::hint::black_box(out);
        Ok(out.steps as f64 * H / wall)
    };
    let [rt, bare, inproc] = interleave(
        1,
        b.ratio_trials,
        [&mut with_mcap, &mut without_mcap, &mut in_process],
    )?;
    r.row(
        &format!(
            "runner (dipc_runner::exec, {} s, MCAP) [sim s / wall s]",
            b.run_stop
        ),
        pm(&rt, "×RT", 0),
        format!(
            "{:.1} MB MCAP (ROS 1 messages), load + run + metrics + write",
            mcap_bytes as f64 / 1e6
        ),
    );
    for (label, mcap) in [
        (
            "  same, uncompressed chunks (--mcap-compression none)",
            McapOptions {
                compression: ChunkCompression::None,
                ..Default::default()
            },
        ),
        (
            "  same, lz4 chunks (--mcap-compression lz4)",
            McapOptions {
                compression: ChunkCompression::Lz4,
                ..Default::default()
            },
        ),
        (
            "  same, JSON messages (--mcap-encoding json)",
            McapOptions {
                encoding: MessageEncoding::Json,
                ..Default::default()
            },
        ),
    ] {
        let t = time_plan_with(&plan, 1, b.run_trials, Some(scratch), mcap)?;
        r.row(
            label,
            pm(&rt_summary(&t), "×RT", 0),
            format!("{:.1} MB MCAP", t[0].mcap_bytes as f64 / 1e6),
        );
    }

    // Where the runner's time goes: the same plan with `log none`, and the FMU loading alone.
    r.row(
        "  same, `log none` (no MCAP, no rows; only what connections and metrics use is read)",
        pm(&bare, "×RT", 0),
        format!(
            "MCAP costs {:.2} µs per step",
            1e6 * H * (1.0 / rt.median - 1.0 / bare.median)
        ),
    );
    let mcap_ratio = bare.median / rt.median;
    r.row(
        "  runner time with MCAP / without",
        format!("{mcap_ratio:.2}×"),
        "issue 17 goal 2: ≤ 1.3×".into(),
    );
    let load_ms = repeat(0, b.run_trials, || exp::time_load(&plan).map(|s| s * 1e3))?;
    r.row(
        "  loading both FMUs (unzip, sha256, dlopen) per execute",
        pm(&load_ms, "ms", 0),
        format!(
            "= {:.2} µs per step over {} s",
            1e3 * load_ms.median / (b.run_stop / H),
            b.run_stop
        ),
    );

    // The same number of runner-shaped JSON messages through each MCAP compression setting.
    let points = (b.run_stop / H).round() as u64;
    let mut base = f64::NAN;
    for codec in dipc_bench::codec::Codec::ALL {
        let dir = tempfile::tempdir_in(scratch)?;
        let file = dir.path().join("codec.mcap");
        let mut bytes = 0;
        let s = repeat(0, b.codec_trials, || {
            dipc_bench::codec::write_run(codec, &file, points, H).map(|(w, n)| {
                bytes = n;
                1e6 * w / points as f64
            })
        })?;
        let note = if codec == dipc_bench::codec::Codec::FormatOnly {
            base = s.median;
            String::new()
        } else {
            format!(
                "{:.1} MB; {:.2} µs/step above formatting",
                bytes as f64 / 1e6,
                s.median - base
            )
        };
        r.row(
            &format!("  MCAP alone: {}", codec.label()),
            pm(&s, "µs/step", 2),
            note,
        );
    }

    let example = ws.join("examples/paper_realistic.dipc");
    let mut headline = rt;
    if example.is_file() {
        let fmu_dir = plant_path.parent().unwrap_or(Path::new("."));
        match plans::compile_example(&example, &[fmu_dir]) {
            Ok(p) => {
                let one = plans::with_stop(plans::single_run(p, "FLQG"), b.run_stop);
                let name = one.runs[0].name.clone();
                let t = time_plan(&one, 1, b.run_trials, Some(scratch))?;
                let s = rt_summary(&t);
                r.row(
                    &format!("examples/paper_realistic.dipc run `{name}`"),
                    pm(&s, "×RT", 0),
                    "the lead's script, one run".into(),
                );
                headline = s;
            }
            Err(e) => r.skip("examples/paper_realistic.dipc", &e.to_string()),
        }
    } else {
        r.row(
            "examples/paper_realistic.dipc",
            "absent".into(),
            "the equivalent plan above is used".into(),
        );
    }

    r.row(
        "in-process Rust loop (no FFI, no logging)",
        pm(&inproc, "×RT", 0),
        String::new(),
    );
    let time_ratio = inproc.median / rt.median;
    r.row(
        "  runner time / in-process time",
        format!("{time_ratio:.2}×"),
        String::new(),
    );
    let bare_ratio = inproc.median / bare.median;
    r.row(
        "  runner time without MCAP / in-process time",
        format!("{bare_ratio:.2}×"),
        "issue 17 goal 3: ≤ 1.6×".into(),
    );

    // The peers, each on the same closed loop over the same horizon, in this run.
    let vs_fmpy = peer_rows(r, b, ws, plant_path, ctrl_path, scratch, args, &rt, &bare);
    r.target(
        "runner ≥ 1000× real time with logging",
        format!("{:.0}×", headline.median),
        Some(headline.median >= 1000.0),
    );
    r.target(
        "runner ≤ 1.5× in-process loop time",
        format!("{time_ratio:.2}×"),
        Some(time_ratio <= 1.5),
    );
    r.target(
        "MCAP (zstd) run ≤ 1.3× the run without MCAP",
        format!("{mcap_ratio:.2}×"),
        Some(mcap_ratio <= 1.3),
    );
    r.target(
        "runner without MCAP ≤ 1.6× in-process loop time",
        format!("{bare_ratio:.2}×"),
        Some(bare_ratio <= 1.6),
    );
    r.target(
        "runner ≥ 20× faster than fmpy loop",
        vs_fmpy.map_or("-".into(), |v| format!("{v:.1}×")),
        vs_fmpy.map(|v| v >= 20.0),
    );
    Ok(())
}

/// One peer row of section 2: the script, its arguments beyond the loop's, and what it is.
struct Peer {
    tool: &'static str,
    script: &'static str,
    extra: peers::ExtraArgs<'static>,
    what: &'static str,
    /// It writes every variable at every step: compared with the runner's full MCAP alone.
    logs: bool,
    /// It runs each FMU outside the master's process: also compared with `dipc run --isolate`.
    isolated: bool,
}

const PEERS: [Peer; 6] = [
    Peer {
        tool: "fmpy",
        script: "bench/fmpy_loop.py",
        extra: &[],
        what: "FMU2Slave loop in Python, no logging",
        logs: false,
        isolated: false,
    },
    Peer {
        tool: "libcosim",
        script: "bench/libcosim_loop.py",
        extra: &["--observer", "none"],
        what: "C++ fixed-step master, no observer",
        logs: false,
        isolated: false,
    },
    Peer {
        tool: "libcosim",
        script: "bench/libcosim_loop.py",
        extra: &["--observer", "file"],
        what: "C++ fixed-step master + file observer (CSV of every variable)",
        logs: true,
        isolated: false,
    },
    Peer {
        tool: "Ecos",
        script: "bench/ecos_loop.py",
        extra: &["--mode", "none"],
        what: "C++ fixed-step master, in-process, no logging",
        logs: false,
        isolated: false,
    },
    Peer {
        tool: "Ecos",
        script: "bench/ecos_loop.py",
        extra: &["--mode", "csv"],
        what: "C++ fixed-step master + CSV writer (every variable, 6 decimals)",
        logs: true,
        isolated: false,
    },
    Peer {
        tool: "Ecos",
        script: "bench/ecos_loop.py",
        extra: &["--mode", "proxyfmu"],
        what: "C++ fixed-step master, each FMU in a proxyfmu process, no logging",
        logs: false,
        isolated: true,
    },
];

/// The peer rows: `dipc run` as a process with and without `--isolate`, then each of [`PEERS`]
/// with its ratios against the runner's `rt` (full MCAP) and `bare` (`log none`) speeds; returns
/// the runner's ratio to fmpy (an issue-8 target).
#[allow(clippy::too_many_arguments)]
fn peer_rows(
    r: &mut Report,
    b: &Budget,
    ws: &Path,
    plant_path: &Path,
    ctrl_path: &Path,
    scratch: &Path,
    args: &Args,
    rt: &Summary,
    bare: &Summary,
) -> Option<f64> {
    let isolated_cli = if args.no_peers {
        r.skip("dipc run (CLI) with and without --isolate", "--no-peers");
        None
    } else {
        dipc_cli_rows(r, b, plant_path, ctrl_path, scratch, args)
    };
    let python = peers::find_python(ws, args.python.as_deref());
    // The runner on the peers' horizon, timed right before and after each peer: on a shared
    // host the ratio of these is the one measured in the same minute.
    let beside = plans::paper_realistic(plant_path, ctrl_path, b.peer_stop, H, plans::LAW_FLQR);
    let beside_bare = plans::log_none(beside.clone());
    let mut vs_fmpy = None;
    for p in &PEERS {
        let label = format!("{} ({})", p.tool, p.what);
        if args.no_peers {
            r.skip(&label, "--no-peers");
            continue;
        }
        let py = match &python {
            Ok(py) => py,
            Err(e) => {
                r.skip(&label, &e.to_string());
                continue;
            }
        };
        let (plan, out) = if p.logs {
            (&beside, Some(scratch))
        } else {
            (&beside_bare, None)
        };
        let before = runner_loop_speeds(plan, out, b.peer_trials);
        let res = peers::run(
            py,
            &ws.join(p.script),
            plant_path,
            ctrl_path,
            b.peer_stop,
            H,
            b.peer_trials,
            plans::LAW_FLQR,
            plans::ESTIMATOR_HGO_KALMAN,
            p.extra,
        );
        let after = runner_loop_speeds(plan, out, b.peer_trials);
        let f = match res {
            Ok(f) => f,
            Err(e) => {
                r.skip(&label, &e.to_string());
                continue;
            }
        };
        let s = peer_row(r, p, &f, b.peer_stop);
        let ratio = section2_ratio_row(r, p, rt, bare, &s);
        beside_ratio_row(
            r,
            p,
            before.and_then(|x| after.map(|y| [x, y].concat())),
            &s,
        );
        if p.isolated {
            isolated_ratio_row(r, p.tool, isolated_cli.as_ref(), &s);
        }
        if p.tool == "fmpy" {
            vs_fmpy = Some(ratio);
        }
    }
    vs_fmpy
}

/// The peer's own row (speed, µs per step, what its script checked); returns its speed.
fn peer_row(r: &mut Report, p: &Peer, f: &peers::PeerTiming, stop: f64) -> Summary {
    let s = peer_speed(f);
    let per_step = format!(
        "{:.1} µs/step; Python {}",
        1e6 * H / s.median,
        f.python_version
    );
    let note = match &f.check {
        Some(c) => format!("{per_step}; {c}"),
        None => per_step,
    };
    r.row(
        &format!("{} {} ({}; {stop} s)", p.tool, f.tool_version, p.what),
        pm(&s, "×RT", 1),
        note,
    );
    s
}

/// The runner's section-2 speeds (`rt` with MCAP, `bare` without) against the peer's `s`;
/// returns the MCAP ratio.
fn section2_ratio_row(r: &mut Report, p: &Peer, rt: &Summary, bare: &Summary, s: &Summary) -> f64 {
    // Logging against logging where the peer logs; the runner's full MCAP against a peer that
    // logs nothing is the conservative comparison.
    let ratio = rt.median / s.median;
    r.row(
        &format!("  runner with MCAP / {} speed", p.tool),
        format!("{ratio:.1}×"),
        if p.logs {
            "both write every output at every step".into()
        } else {
            format!(
                "runner without MCAP / {}: {:.1}×",
                p.tool,
                bare.median / s.median
            )
        },
    );
    ratio
}

/// Simulated seconds per wall second of each trial of a peer.
fn peer_speed(f: &peers::PeerTiming) -> Summary {
    Summary::of(
        &f.wall_s
            .iter()
            .map(|w| f.steps as f64 * H / w)
            .collect::<Vec<_>>(),
    )
    .expect("peer trials")
}

/// The runner's speed over its step loop alone (plus the MCAP writer's drain when it logs), as
/// the peers time theirs, in `trials` executions of `plan`; MCAP under `out` if given.
fn runner_loop_speeds(
    plan: &dipc_plan::Plan,
    out: Option<&Path>,
    trials: usize,
) -> Result<Vec<f64>> {
    (0..trials)
        .map(|_| {
            let t = timed_run(plan, out)?;
            Ok(t.sim_s / (t.phases.loop_s + t.phases.drain_s))
        })
        .collect()
}

/// The peer against the runner timed just before and after it (`speeds`).
fn beside_ratio_row(r: &mut Report, p: &Peer, speeds: Result<Vec<f64>>, peer: &Summary) {
    let label = format!(
        "  runner {} timed around it, step loops / {} speed",
        if p.logs { "with MCAP" } else { "`log none`" },
        p.tool
    );
    match speeds.map(|v| Summary::of(&v)) {
        Ok(Some(x)) => r.row(
            &label,
            format!("{:.1}×", x.median / peer.median),
            format!(
                "runner {} over its step loop{}, as the peer's is timed",
                pm(&x, "×RT", 0),
                if p.logs { " + MCAP drain" } else { "" }
            ),
        ),
        Ok(None) => r.skip(&label, "no runner trials"),
        Err(e) => r.skip(&label, &format!("{e:#}")),
    }
}

/// `dipc run --isolate` against a peer that runs its FMUs out of process.
fn isolated_ratio_row(r: &mut Report, tool: &str, dipc: Option<&Summary>, peer: &Summary) {
    match dipc {
        Some(d) => r.row(
            &format!("  dipc run --isolate / {tool} speed"),
            format!("{:.1}×", d.median / peer.median),
            "dipc's whole process (start, load, run, MCAP) against the peer's step loop alone"
                .into(),
        ),
        None => r.skip(
            &format!("  dipc run --isolate / {tool} speed"),
            "no dipc run --isolate row",
        ),
    }
}

/// `dipc run PLAN.json` as a user runs it, with and without `--isolate` (the run in a child
/// process of the CLI; its FMUs stay in that child's process), on the bench's paper_realistic
/// plan over the peers' horizon: wall time of the whole `dipc` process (start, load, run,
/// metrics, MCAP), trials interleaved. Returns the `--isolate` speed, `None` (with a skipped
/// row) if the binary is missing or a run fails.
fn dipc_cli_rows(
    r: &mut Report,
    b: &Budget,
    plant_path: &Path,
    ctrl_path: &Path,
    scratch: &Path,
    args: &Args,
) -> Option<Summary> {
    let plan = plans::paper_realistic(plant_path, ctrl_path, b.peer_stop, H, plans::LAW_FLQR);
    let timed = dipc_binary(args.dipc.as_deref()).and_then(|dipc| {
        let json = tempfile::Builder::new()
            .suffix(".json")
            .tempfile_in(scratch)
            .map_err(|e| e.to_string())?;
        std::fs::write(json.path(), plan.to_json()).map_err(|e| e.to_string())?;
        let sim_s = plan.simulation.stop - plan.simulation.start;
        let mut plain = || time_dipc_run(&dipc, json.path(), scratch, false, sim_s);
        let mut isolated = || time_dipc_run(&dipc, json.path(), scratch, true, sim_s);
        interleave(1, b.ratio_trials, [&mut plain, &mut isolated]).map(|s| (dipc, s))
    });
    let (dipc, [plain, isolated]) = match timed {
        Ok(t) => t,
        Err(why) => {
            r.skip("dipc run (CLI) with and without --isolate", &why);
            return None;
        }
    };
    r.row(
        &format!("dipc run PLAN.json (CLI, MCAP; {} s)", b.peer_stop),
        pm(&plain, "×RT", 0),
        format!(
            "{}: whole process (start, load, run, metrics, MCAP)",
            dipc.display()
        ),
    );
    r.row(
        &format!(
            "dipc run PLAN.json --isolate (the run in a child process; {} s)",
            b.peer_stop
        ),
        pm(&isolated, "×RT", 0),
        format!(
            "isolation costs {:.1} ms per run",
            1e3 * b.peer_stop * (1.0 / isolated.median - 1.0 / plain.median)
        ),
    );
    Some(isolated)
}

/// `--dipc`, else the `dipc` binary beside this one (the same target directory and profile).
fn dipc_binary(explicit: Option<&Path>) -> Result<PathBuf, String> {
    if let Some(p) = explicit {
        return Ok(p.to_path_buf());
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot find dipc-bench: {e}"))?;
    let dipc = exe.with_file_name(format!("dipc{}", std::env::consts::EXE_SUFFIX));
    if dipc.is_file() {
        Ok(dipc)
    } else {
        Err(format!(
            "{} not found (cargo build --release -p dipc-cli, or pass --dipc)",
            dipc.display()
        ))
    }
}

/// One `dipc run` of `plan_json` into a fresh directory under `scratch`: simulated seconds per
/// wall second of the process; an error with its stderr's end unless every run completed.
fn time_dipc_run(
    dipc: &Path,
    plan_json: &Path,
    scratch: &Path,
    isolate: bool,
    sim_s: f64,
) -> Result<f64, String> {
    let out = tempfile::Builder::new()
        .prefix("dipc-bench-cli-")
        .tempdir_in(scratch)
        .map_err(|e| e.to_string())?;
    let mut cmd = Command::new(dipc);
    cmd.arg("run")
        .arg(plan_json)
        .arg("--out")
        .arg(out.path())
        .args(["--quiet", "--jobs", "1"]);
    if isolate {
        cmd.arg("--isolate");
    }
    let t0 = std::time::Instant::now();
    let o = cmd
        .output()
        .map_err(|e| format!("cannot run {}: {e}", dipc.display()))?;
    let wall = t0.elapsed().as_secs_f64();
    // Exit 0: every run completed (docs/runner.md, "Exit codes").
    if !o.status.success() {
        let stderr = String::from_utf8_lossy(&o.stderr);
        let tail: Vec<&str> = stderr.lines().rev().take(3).collect();
        return Err(format!(
            "dipc run{} failed ({}): {}",
            if isolate { " --isolate" } else { "" },
            o.status,
            tail.into_iter().rev().collect::<Vec<_>>().join(" / ")
        ));
    }
    Ok(sim_s / wall)
}

/// The sweep to time: `examples/hgo_scan.dipc` if it compiles, else the fallback grid of
/// [`plans::hgo_sweep`]; with where it came from and why the example was not used, if it exists
/// and failed.
fn sweep_plan(
    b: &Budget,
    ws: &Path,
    plant_path: &Path,
    ctrl_path: &Path,
) -> (dipc_plan::Plan, &'static str, Option<String>) {
    let example = ws.join("examples/hgo_scan.dipc");
    let fallback = || plans::hgo_sweep(plant_path, ctrl_path, b.sweep_stop, H);
    let fallback_source = "the equivalent plan in bench/src/plans.rs";
    if !example.is_file() {
        return (fallback(), fallback_source, None);
    }
    let fmu_dir = plant_path.parent().unwrap_or(Path::new("."));
    match plans::compile_example(&example, &[fmu_dir]) {
        Ok(p) => (
            plans::with_stop(p, b.sweep_stop),
            "examples/hgo_scan.dipc",
            None,
        ),
        Err(e) => (fallback(), fallback_source, Some(e.to_string())),
    }
}

fn sweep(
    r: &mut Report,
    b: &Budget,
    plan: &dipc_plan::Plan,
    source: &str,
    scratch: &Path,
    cores: usize,
) -> Result<()> {
    let runs = plan.runs.len();
    // "1 core" is one CPU: jobs = 1 alone would still let each run's MCAP writer thread use
    // the other core. Both are shown; the target is judged against the pinned one.
    let (one, pinned) =
        dipc_bench::affinity::on_one_cpu(|| time_plan(plan, 1, b.sweep_trials, Some(scratch)));
    let one = one?;
    let one_free = time_plan(plan, 1, b.sweep_trials, Some(scratch))?;
    let all = time_plan(plan, 0, b.sweep_trials, Some(scratch))?;
    let wall = |t: &[ExecTiming]| {
        Summary::of(&t.iter().map(|x| x.wall_s).collect::<Vec<_>>()).expect("trials")
    };
    let (w1, w1_free, wn) = (wall(&one), wall(&one_free), wall(&all));
    r.row(
        &format!(
            "{runs} runs × {} s, jobs = 1, {} [wall]",
            b.sweep_stop,
            if pinned {
                "pinned to one CPU"
            } else {
                "NOT pinned (no affinity control)"
            }
        ),
        pm(&w1, "s", 2),
        source.to_string(),
    );
    r.row(
        &format!(
            "{runs} runs × {} s, jobs = 1, unpinned (writer threads on the other core) [wall]",
            b.sweep_stop
        ),
        pm(&w1_free, "s", 2),
        format!(
            "speed-up of all cores over this: {:.2}×",
            w1_free.median / wn.median
        ),
    );
    r.row(
        &format!(
            "{runs} runs × {} s, jobs = {cores} (all cores) [wall]",
            b.sweep_stop
        ),
        pm(&wn, "s", 2),
        String::new(),
    );
    let speedup = w1.median / wn.median;
    r.row("  speed-up", format!("{speedup:.2}×"), String::new());
    // Goal 4 of issue 17: what a sweep's run costs outside its step loop. The baseline is the
    // sum of the runs' loop times as the runner measures them (RunTiming), where a run's loop
    // time is its step loop *including waiting for the MCAP writer to write what the loop
    // produced* (`loop_s + drain_s`): pinned to one CPU the writer thread shares the core with
    // the loop, so where the writing lands (during the loop or after it) is the scheduler's
    // choice, and writing the rows is logging cost (goal 2), not setup. The ratio's excess over
    // 1 is then setup, initialization, teardown, finalizing the file and loading the FMUs once
    // per sweep. The same ratio of a `log none` sweep (no writer at all) is shown beside it.
    let phase = |t: &[ExecTiming], f: fn(&dipc_runner::exec::RunTiming) -> f64| {
        Summary::of(&t.iter().map(|x| f(&x.phases)).collect::<Vec<_>>()).expect("trials")
    };
    let loops = phase(&one, |p| p.loop_s + p.drain_s);
    let m = |f: fn(&dipc_runner::exec::RunTiming) -> f64| phase(&one, f).median * 1e3;
    r.row(
        "  Σ of the runs' loop times (step loop + MCAP writer drain)",
        pm(&loops, "s", 2),
        format!(
            "Σ: step loops {:.0} ms + drains {:.0} ms; outside them: prepare {:.0} ms, \
             init {:.0} ms, teardown {:.0} ms, file finish {:.0} ms",
            m(|p| p.loop_s),
            m(|p| p.drain_s),
            m(|p| p.prepare_s),
            m(|p| p.init_s),
            m(|p| p.teardown_s),
            m(|p| p.finish_s),
        ),
    );
    let ratio_of = |t: &[ExecTiming]| {
        let v: Vec<f64> = t
            .iter()
            .map(|x| x.wall_s / (x.phases.loop_s + x.phases.drain_s))
            .collect();
        Summary::of(&v).expect("trials")
    };
    let ratio = ratio_of(&one);
    r.row(
        "  hgo_scan wall (jobs=1, pinned) / Σ loop time",
        format!("{:.3}× ± {:.0}%", ratio.median, ratio.spread_percent()),
        "per trial, then the median".into(),
    );
    let quiet = plans::log_none(plan.clone());
    let (none, _) =
        dipc_bench::affinity::on_one_cpu(|| time_plan(&quiet, 1, b.sweep_trials, Some(scratch)));
    let none = none?;
    let ratio_none = ratio_of(&none);
    r.row(
        "  the same with `log none` (no MCAP): wall / Σ loop time",
        format!(
            "{:.3}× ± {:.0}%",
            ratio_none.median,
            ratio_none.spread_percent()
        ),
        {
            let n = |f: fn(&dipc_runner::exec::RunTiming) -> f64| phase(&none, f).median * 1e3;
            format!(
                "wall {}, Σ step loops {}; outside them: prepare {:.0} ms, init {:.0} ms, \
                 teardown {:.0} ms",
                pm(&wall(&none), "s", 2),
                pm(&phase(&none, |p| p.loop_s), "s", 2),
                n(|p| p.prepare_s),
                n(|p| p.init_s),
                n(|p| p.teardown_s),
            )
        },
    );
    let (load_ms, _) = dipc_bench::affinity::on_one_cpu(|| {
        repeat(0, b.sweep_trials, || exp::time_load(plan).map(|s| s * 1e3))
    });
    r.row(
        "  loading the FMUs once per sweep (unzip, sha256, dlopen; pinned)",
        pm(&load_ms?, "ms", 0),
        String::new(),
    );
    // The same sweep with every instance made afresh: what reusing them saves.
    let (fresh, _) = dipc_bench::affinity::on_one_cpu(|| {
        time_plan_reusing(
            plan,
            1,
            b.sweep_trials,
            Some(scratch),
            Default::default(),
            dipc_runner::exec::ReusePolicy::Never,
        )
    });
    let fresh = fresh?;
    r.row(
        "  the same without instance reuse: wall / Σ loop time",
        {
            let x = ratio_of(&fresh);
            format!("{:.3}× ± {:.0}%", x.median, x.spread_percent())
        },
        format!(
            "Σ init {:.0} ms (with reuse {:.0} ms, {} of {} instances reused)",
            phase(&fresh, |p| p.init_s).median * 1e3,
            m(|p| p.init_s),
            one[0].phases.instances_reused,
            runs * plan.instances.len()
        ),
    );
    r.target(
        "hgo_scan wall (jobs=1, pinned) / Σ loop time ≤ 1.15×",
        format!("{:.3}×", ratio.median),
        pinned.then_some(ratio.median <= 1.15),
    );
    Ok(())
}

/// Execute one plan in this process (child side of the memory section).
fn child(plan_path: &Path, jobs: usize, scratch: &Path, log_none: bool) -> Result<()> {
    let text = std::fs::read_to_string(plan_path)?;
    let mut plan = dipc_plan::Plan::from_json(&text)?;
    if log_none {
        plan = plans::log_none(plan);
    }
    let out = (!log_none).then_some(scratch);
    let t = exp::time_execute(&plan, jobs, out)?;
    let hwm = exp::peak_rss_kib().context("no VmHWM in /proc/self/status")?;
    println!(
        "VMHWM_KIB={hwm} STEPS={} FAILED={}",
        t.steps,
        t.failed.len()
    );
    Ok(())
}

fn child_peak(plan: &dipc_plan::Plan, jobs: usize, scratch: &Path) -> Result<u64> {
    let file = tempfile::Builder::new()
        .suffix(".json")
        .tempfile_in(scratch)?;
    std::fs::write(file.path(), plan.to_json())?;
    let out = Command::new(std::env::current_exe()?)
        .arg("--child-plan")
        .arg(file.path())
        .args(["--child-jobs", &jobs.to_string()])
        .arg("--scratch")
        .arg(scratch)
        .output()?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        bail!("child failed: {}", String::from_utf8_lossy(&out.stderr));
    }
    stdout
        .split_whitespace()
        .find_map(|w| w.strip_prefix("VMHWM_KIB="))
        .and_then(|v| v.parse().ok())
        .with_context(|| format!("child printed no VMHWM_KIB: {stdout}"))
}

fn memory(
    r: &mut Report,
    run_plan: &dipc_plan::Plan,
    long_plan: &dipc_plan::Plan,
    sweep_plan: Option<&dipc_plan::Plan>,
    scratch: &Path,
) -> Result<()> {
    let kib = child_peak(run_plan, 1, scratch)?;
    r.row(
        &format!(
            "peak RSS, one paper_realistic run ({} s)",
            run_plan.simulation.stop
        ),
        format!("{:.1} MiB", kib as f64 / 1024.0),
        "whole process: binary, 2 FMUs, trace, MCAP writer".into(),
    );
    let long_kib = child_peak(long_plan, 1, scratch)?;
    let mib = long_kib as f64 / 1024.0;
    r.row(
        &format!(
            "peak RSS, one paper_realistic run ({} s, every output at full rate to MCAP)",
            long_plan.simulation.stop
        ),
        format!("{mib:.1} MiB"),
        format!(
            "{:.2}× the {} s run's",
            long_kib as f64 / kib as f64,
            run_plan.simulation.stop
        ),
    );
    r.target(
        &format!("peak RSS of a {} s run < 64 MiB", long_plan.simulation.stop),
        format!("{mib:.1} MiB"),
        Some(mib < 64.0),
    );
    if let Some(sp) = sweep_plan {
        let kib = child_peak(sp, 0, scratch)?;
        r.row(
            &format!(
                "peak RSS, the sweep ({} runs × {} s, all cores)",
                sp.runs.len(),
                sp.simulation.stop - sp.simulation.start
            ),
            format!("{:.1} MiB", kib as f64 / 1024.0),
            String::new(),
        );
    }
    Ok(())
}

fn allocations(r: &mut Report, plan: &dipc_plan::Plan, n: u64) -> Result<()> {
    let (a1, s1) = exp::master_allocations(plan, n)?;
    let (a2, s2) = exp::master_allocations(plan, 2 * n)?;
    if (s1, s2) != (n, 2 * n) {
        bail!(
            "allocation runs completed {s1} and {s2} steps, expected {n} and {}",
            2 * n
        );
    }
    let per = alloc::per_step(a1, a2, n);
    r.row(
        "master::simulate allocations per step, (a(2N) − a(N)) / N",
        format!("{per:.4}"),
        format!("a({n}) = {a1}, a({}) = {a2}; Rust side only", 2 * n),
    );
    let law = direct::law_of(plans::LAW_FLQR);
    let in1 = alloc::count(|| InProcessLoop::new(law, n as f64 * H, H, 2).map(|mut l| l.run())).0;
    let in2 =
        alloc::count(|| InProcessLoop::new(law, 2.0 * n as f64 * H, H, 2).map(|mut l| l.run())).0;
    r.row(
        "in-process loop allocations per step",
        format!("{:.4}", alloc::per_step(in1, in2, n)),
        "plant integrate + Controller::update".into(),
    );
    r.target(
        "master loop allocations per step = 0",
        format!("{per:.4}"),
        Some(per == 0.0),
    );
    Ok(())
}
