//! One per-step loop of the bench's section 1, alone, for instruction counting:
//!
//! ```text
//! valgrind --tool=callgrind target/release/examples/step_cost WHAT N
//! ```
//!
//! with WHAT one of `plant`, `plant-direct`, `lqr`, `lqr-direct`, `flqr`, `flqr-direct`, or
//! `inprocess` (the in-process closed loop of section 2, `direct::InProcessLoop`). Run it
//! with N and 2N steps: the difference of the two totals divided by N is the cost of one step in
//! instructions, without the setup (loading, design), and it does not depend on the machine's
//! load the way a wall-clock time does.
//!
//! `step_cost runner SECONDS [TRIALS]` is the wall-clock side of goal 3: the bench's `log none`
//! paper_realistic run through `dipc_runner::exec::execute` (load, instantiate, init, loop,
//! metrics) and the in-process loop over the same horizon, interleaved trial by trial, with the
//! runner's phases and the FMU load alone; medians of the trials.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use dipc_bench::{direct, fmu_step, plans};
use fmi2_import::Fmu;

const H: f64 = 1e-3;

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let what = args.next().unwrap_or_default();
    let n: usize = args
        .next()
        .context("usage: step_cost WHAT N")?
        .parse()
        .context("N must be a step count")?;
    let dir = std::env::var_os("DIPC_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target/fmu"));
    let open = |name: &str| {
        let p = dir.join(name);
        Fmu::open(&p).with_context(|| format!("cannot open {}", p.display()))
    };
    if what == "runner" {
        let trials: usize = args.next().map_or(Ok(7), |s| s.parse())?;
        return runner_vs_inprocess(&dir, n as f64, trials);
    }
    let forces = direct::force_sequence(n, H);
    let meas = direct::measurement_sequence(n, H);
    let ns = match what.as_str() {
        "plant" => {
            let f = open("DipcPlant.fmu")?;
            fmu_step::plant_steps(&f, &forces, H, &direct::HANGING_START)?
        }
        "plant-direct" => direct::plant_steps(&forces, H, 2),
        "lqr" | "flqr" => {
            let f = open("FlqgController.fmu")?;
            let law = if what == "lqr" {
                plans::LAW_LQR
            } else {
                plans::LAW_FLQR
            };
            fmu_step::controller_steps(&f, &meas, H, law, plans::ESTIMATOR_HGO_KALMAN)?
        }
        "lqr-direct" | "flqr-direct" => {
            let law = if what == "lqr-direct" {
                plans::LAW_LQR
            } else {
                plans::LAW_FLQR
            };
            let cfg = direct::controller_config(direct::law_of(law), H);
            direct::controller_steps(&cfg, &meas)?
        }
        "inprocess" => {
            // The closed loop of section 2 (FLQR + hgo_kalman, noisy positions), N steps.
            let mut l =
                direct::InProcessLoop::new(dipc_model::control::Law::Flqr, n as f64 * H, H, 2)
                    .map_err(|e| anyhow::anyhow!("controller design: {e}"))?;
            let t0 = std::time::Instant::now();
            let out = l.run();
            std::hint::black_box(out);
            t0.elapsed().as_nanos() as f64 / n as f64
        }
        other => bail!("unknown loop `{other}`"),
    };
    println!("{what}: {ns:.0} ns/step over {n} steps");
    Ok(())
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Wall time of the no-MCAP runner and of the in-process loop over `stop` seconds, interleaved.
fn runner_vs_inprocess(dir: &std::path::Path, stop: f64, trials: usize) -> Result<()> {
    let plan = plans::log_none(plans::paper_realistic(
        &dir.join("DipcPlant.fmu"),
        &dir.join("FlqgController.fmu"),
        stop,
        H,
        plans::LAW_FLQR,
    ));
    let law = direct::law_of(plans::LAW_FLQR);
    dipc_bench::exp::time_execute(&plans::with_stop(plan.clone(), 1.0), 1, None)?;
    let (mut run, mut inproc, mut load) = (Vec::new(), Vec::new(), Vec::new());
    let mut open_each: Vec<f64> = Vec::new();
    let mut split: Vec<[f64; 3]> = Vec::new();
    let mut phases: Vec<[f64; 4]> = Vec::new();
    for _ in 0..trials {
        let t = dipc_bench::exp::time_execute(&plan, 1, None)?;
        if let Some((r, why)) = t.failed.first() {
            bail!("run `{r}` failed: {why}");
        }
        run.push(t.wall_s);
        let p = &t.phases;
        phases.push([p.prepare_s, p.init_s, p.loop_s, p.teardown_s]);
        let mut l = direct::InProcessLoop::new(law, stop, H, 2)
            .map_err(|e| anyhow::anyhow!("controller design: {e}"))?;
        let t0 = std::time::Instant::now();
        std::hint::black_box(l.run());
        inproc.push(t0.elapsed().as_secs_f64());
        load.push(dipc_bench::exp::time_load(&plan)?);
        let t0 = std::time::Instant::now();
        for f in ["DipcPlant.fmu", "FlqgController.fmu"] {
            drop(Fmu::open(&dir.join(f))?);
        }
        open_each.push(t0.elapsed().as_secs_f64());
        // The same execute in its three parts, as `execute` does them: load_fmus, the runs,
        // unload_fmus.
        let t0 = std::time::Instant::now();
        let fmus = dipc_runner::exec::load_fmus(&plan)?;
        let t1 = std::time::Instant::now();
        let opts = dipc_runner::exec::ExecOptions {
            jobs: 1,
            ..Default::default()
        };
        dipc_runner::exec::execute_loaded(&plan, &fmus, &opts, None, None)?;
        let t2 = std::time::Instant::now();
        dipc_runner::exec::unload_fmus(fmus);
        let t3 = std::time::Instant::now();
        split.push([
            (t1 - t0).as_secs_f64(),
            (t2 - t1).as_secs_f64(),
            (t3 - t2).as_secs_f64(),
        ]);
    }
    let sp = |i: usize| median(split.iter().map(|p| p[i] * 1e3).collect());
    println!(
        "execute split: load_fmus {:.2} ms, execute_loaded {:.2} ms, dropping the FMUs {:.2} ms",
        sp(0),
        sp(1),
        sp(2)
    );
    let ph = |i: usize| median(phases.iter().map(|p| p[i] * 1e3).collect());
    let (r, ip) = (median(run), median(inproc));
    println!(
        "runner {:.1} ms (prepare {:.2}, init {:.2}, loop {:.1}, teardown {:.2}; load alone {:.2}, \
         the two FMUs opened one after the other {:.2}) in-process {:.1} ms: ratio {:.3}, loop \
         alone {:.3}",
        r * 1e3,
        ph(0),
        ph(1),
        ph(2),
        ph(3),
        median(load) * 1e3,
        median(open_each) * 1e3,
        ip * 1e3,
        r / ip,
        ph(2) / 1e3 / ip
    );
    Ok(())
}
