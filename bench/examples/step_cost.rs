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
