//! The experiments the bench times, as resolved plans.
//!
//! When the lead's `examples/paper_realistic.dipc` / `examples/hgo_scan.dipc` exist they are
//! compiled through the DSL ([`compile_example`]); until then (and as the definition the in-process
//! loop mirrors) [`paper_realistic`] and [`hgo_sweep`] build equivalent plans in code: the plant and
//! controller FMUs in a Gauss–Seidel loop, noisy position measurements (40 dB SNR of a 0.01 rad²
//! signal, σ = 1e-3), the controller's velocities from its HGO, the 0.5 m cart shift every 40 s,
//! 1 ms steps and every output of both FMUs logged at full rate.

use std::collections::BTreeMap;
use std::path::Path;

use dipc_plan::{
    Algorithm, Assignment, Band, Connection, Event, EventAction, EventTimes, Instance, Logging,
    Metric, MetricKind, Noise, NoiseLevel, Plan, Run, Simulation, Value, VarRef, Window,
    PLAN_VERSION,
};

/// FMU enumeration values (`docs/fmu-interface.md`).
pub const LAW_LQR: i32 = 1;
pub const LAW_FLQR: i32 = 2;
pub const ESTIMATOR_HGO_KALMAN: i32 = 4;

/// Initial pendulum angles of the paper's Section 4, x(0) = [0, π/6, π/6, 0, 0, 0].
pub const THETA_START: f64 = std::f64::consts::FRAC_PI_6;
/// Measurement noise: SNR 40 dB relative to a stated power of 0.01 rad², i.e. σ = 1e-3.
pub const SNR_DB: f64 = 40.0;
pub const SIGNAL_POWER: f64 = 0.01;
/// Cart shift (m) applied every `SHIFT_PERIOD` seconds from `SHIFT_PERIOD` on.
pub const SHIFT: f64 = 0.5;
pub const SHIFT_PERIOD: f64 = 40.0;
/// Seeds of the three noisy connections θ0, θ1, θ2.
pub const NOISE_SEEDS: [u64; 3] = [1, 2, 3];

fn var(instance: &str, variable: &str) -> VarRef {
    VarRef {
        instance: instance.into(),
        variable: variable.into(),
    }
}

fn set(instance: &str, variable: &str, value: Value) -> Assignment {
    Assignment {
        target: var(instance, variable),
        value,
    }
}

/// The closed loop of Section 4.2 (realistic case), `stop` seconds at `step`, control law `law`
/// (FLQR = the paper's FLQG with `hgo_kalman`), one run named `main`.
pub fn paper_realistic(plant_fmu: &Path, ctrl_fmu: &Path, stop: f64, step: f64, law: i32) -> Plan {
    let connections = (0..3)
        .map(|i| Connection {
            from: var("plant", &format!("theta{i}")),
            to: var("ctrl", &format!("y_theta{i}")),
            gain: 1.0,
            offset: 0.0,
            noise: Some(Noise {
                level: NoiseLevel::Snr {
                    snr_db: SNR_DB,
                    signal_power: SIGNAL_POWER,
                },
                seed: NOISE_SEEDS[i],
            }),
        })
        .chain(std::iter::once(Connection {
            from: var("ctrl", "u"),
            to: var("plant", "u"),
            gain: 1.0,
            offset: 0.0,
            noise: None,
        }))
        .collect();
    let events = if stop >= SHIFT_PERIOD {
        vec![Event {
            target: var("plant", "shift_theta0"),
            action: EventAction::Add,
            value: dipc_plan::Value::Real(SHIFT),
            when: EventTimes::Every {
                first: SHIFT_PERIOD,
                period: SHIFT_PERIOD,
            },
        }]
    } else {
        vec![]
    };
    let window_end = stop.min(SHIFT_PERIOD);
    let metrics = ["theta0", "theta1", "theta2"]
        .iter()
        .flat_map(|s| {
            [
                Metric {
                    name: format!("ts_{s}"),
                    signal: var("plant", s),
                    kind: MetricKind::SettlingTime {
                        band: Band::PercentOfPeak(2.0),
                    },
                    reference: 0.0,
                    window: Some(Window {
                        from: 0.0,
                        to: window_end,
                    }),
                },
                Metric {
                    name: format!("rmse_{s}"),
                    signal: var("plant", s),
                    kind: MetricKind::Rmse,
                    reference: 0.0,
                    window: None,
                },
            ]
        })
        .collect();
    Plan {
        version: PLAN_VERSION,
        name: "bench_paper_realistic".into(),
        source: None,
        instances: vec![
            Instance {
                name: "plant".into(),
                fmu: plant_fmu.display().to_string(),
            },
            Instance {
                name: "ctrl".into(),
                fmu: ctrl_fmu.display().to_string(),
            },
        ],
        parameters: vec![
            set("plant", "theta1_start", Value::Real(THETA_START)),
            set("plant", "theta2_start", Value::Real(THETA_START)),
            set("ctrl", "Ts", Value::Real(step)),
            set("ctrl", "estimator", Value::Integer(ESTIMATOR_HGO_KALMAN)),
            set("ctrl", "law", Value::Integer(law)),
        ],
        connections,
        stimuli: vec![],
        events,
        simulation: Simulation {
            start: 0.0,
            stop,
            step,
            algorithm: Algorithm::GaussSeidel,
            tolerance: None,
        },
        logging: Logging {
            output: dipc_plan::LogOutput::Mcap,
            file: "{run}.mcap".into(),
            variables: vec![],
            decimation: 1,
        },
        metrics,
        expectations: vec![],
        runs: vec![Run::new("main", vec![])],
        presentation: Default::default(),
    }
}

/// HGO ε values of the sweep (8).
pub const SWEEP_EPS: [f64; 8] = [0.004, 0.006, 0.008, 0.01, 0.012, 0.015, 0.02, 0.03];
/// HGO α1 values of the sweep (6; α2 = 6 fixed, so α1 ≤ 9 gives real poles, above complex ones).
pub const SWEEP_ALPHA1: [f64; 6] = [4.0, 6.0, 9.0, 12.0, 16.0, 20.0];

/// The 8 × 6 HGO grid (ε × α1) over [`paper_realistic`] with the FLQR law, `stop` seconds each.
pub fn hgo_sweep(plant_fmu: &Path, ctrl_fmu: &Path, stop: f64, step: f64) -> Plan {
    let mut plan = paper_realistic(plant_fmu, ctrl_fmu, stop, step, LAW_FLQR);
    plan.name = "bench_hgo_sweep".into();
    plan.runs = SWEEP_EPS
        .iter()
        .flat_map(|&eps| {
            SWEEP_ALPHA1.iter().map(move |&a1| Run {
                name: format!("eps={eps},alpha1={a1}"),
                overrides: vec![
                    set("ctrl", "eps", Value::Real(eps)),
                    set("ctrl", "alpha1", Value::Real(a1)),
                ],
                seed_offset: 0,
                labels: BTreeMap::from([
                    ("eps".to_string(), eps.to_string()),
                    ("alpha1".to_string(), a1.to_string()),
                ]),
            })
        })
        .collect();
    plan
}

/// The grid a sweep plan's runs span, from their labels: "8 × 6 grid of eps × alpha1", the
/// axis that varies slowest first (the DSL's and [`hgo_sweep`]'s order), each named by the part
/// of its label after the last `.`. Runs without labels: "N runs".
pub fn grid_label(plan: &Plan) -> String {
    let keys: std::collections::BTreeSet<&String> =
        plan.runs.iter().flat_map(|r| r.labels.keys()).collect();
    // (changes between consecutive runs, distinct values, name) per label.
    let mut axes: Vec<(usize, usize, &str)> = keys
        .into_iter()
        .map(|k| {
            let vals: Vec<Option<&String>> = plan.runs.iter().map(|r| r.labels.get(k)).collect();
            let changes = vals.windows(2).filter(|w| w[0] != w[1]).count();
            let distinct = vals.iter().collect::<std::collections::BTreeSet<_>>().len();
            (changes, distinct, k.rsplit('.').next().unwrap_or(k))
        })
        .collect();
    axes.sort_by_key(|&(changes, _, _)| changes);
    if axes.is_empty() {
        return format!("{} runs", plan.runs.len());
    }
    let sizes: Vec<String> = axes.iter().map(|a| a.1.to_string()).collect();
    let names: Vec<&str> = axes.iter().map(|a| a.2).collect();
    format!("{} grid of {}", sizes.join(" × "), names.join(" × "))
}

/// Why an example script could not be turned into a plan.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct ExampleError {
    pub path: String,
    pub message: String,
}

/// Compile a DSL script through `dipc-dsl`, the modelDescriptions read by the runner's importer.
pub fn compile_example(path: &Path, fmu_search_path: &[&Path]) -> Result<Plan, ExampleError> {
    let loader =
        |p: &Path| fmi2_import::read_model_description(p).map_err(|e| fmi2_import::error_chain(&e));
    let opts = dipc_dsl::CompileOptions {
        fmu_search_path: fmu_search_path.iter().map(|p| p.to_path_buf()).collect(),
        load_description: &loader,
    };
    dipc_dsl::compile_file(path, &opts).map_err(|d| ExampleError {
        path: path.display().to_string(),
        message: d.to_string(),
    })
}

/// Keep one run of `plan`: the first whose labels mention `prefer` (e.g. `FLQG`), else the first.
pub fn single_run(mut plan: Plan, prefer: &str) -> Plan {
    let idx = plan
        .runs
        .iter()
        .position(|r| r.name.contains(prefer) || r.labels.values().any(|v| v == prefer))
        .unwrap_or(0);
    let run = plan.runs.swap_remove(idx);
    plan.runs = vec![run];
    plan
}

/// `plan` with `log none`: no MCAP file and no logged rows; the runner reads only what the
/// connections and metrics use. Goal 2 and goal 3 of issue 17 compare against this run.
pub fn log_none(mut plan: Plan) -> Plan {
    plan.logging.output = dipc_plan::LogOutput::None;
    plan
}

/// `plan` shortened (or lengthened) to `stop` seconds; events past the new stop are dropped so
/// the plan stays valid.
pub fn with_stop(mut plan: Plan, stop: f64) -> Plan {
    plan.simulation.stop = plan.simulation.start + stop;
    let end = plan.simulation.stop;
    plan.events.retain(|e| match &e.when {
        EventTimes::At(ts) => ts.iter().any(|&t| t <= end),
        EventTimes::Every { first, .. } => *first <= end,
    });
    for e in &mut plan.events {
        if let EventTimes::At(ts) = &mut e.when {
            ts.retain(|&t| t <= end);
        }
    }
    plan.metrics
        .retain(|m| m.window.as_ref().is_none_or(|w| w.to <= end));
    let kept: std::collections::BTreeSet<_> = plan.metrics.iter().map(|m| m.name.clone()).collect();
    plan.expectations.retain(|x| kept.contains(&x.metric));
    plan
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fmus() -> (&'static Path, &'static Path) {
        (
            Path::new("/nowhere/DipcPlant.fmu"),
            Path::new("/nowhere/FlqgController.fmu"),
        )
    }

    #[test]
    fn paper_realistic_is_a_valid_120_s_plan_at_1_ms() {
        let (p, c) = fmus();
        let plan = paper_realistic(p, c, 120.0, 1e-3, LAW_FLQR);
        plan.check().unwrap();
        assert_eq!(plan.step_count(), 120_000);
        assert_eq!(plan.runs.len(), 1);
        assert!(plan.logging.variables.is_empty(), "every output is logged");
        assert_eq!(plan.logging.decimation, 1);
    }

    #[test]
    fn paper_realistic_measures_the_three_positions_with_independent_noise() {
        let (p, c) = fmus();
        let plan = paper_realistic(p, c, 120.0, 1e-3, LAW_FLQR);
        let noisy: Vec<_> = plan
            .connections
            .iter()
            .filter_map(|c| c.noise.as_ref().map(|n| (c.to.variable.clone(), n.seed)))
            .collect();
        assert_eq!(
            noisy,
            vec![
                ("y_theta0".to_string(), 1),
                ("y_theta1".to_string(), 2),
                ("y_theta2".to_string(), 3)
            ]
        );
        assert!(plan
            .connections
            .iter()
            .all(|c| !c.to.variable.starts_with("y_dtheta")));
    }

    #[test]
    fn the_cart_shift_event_is_dropped_when_the_run_ends_before_it() {
        let (p, c) = fmus();
        assert_eq!(paper_realistic(p, c, 120.0, 1e-3, LAW_LQR).events.len(), 1);
        let short = paper_realistic(p, c, 10.0, 1e-3, LAW_LQR);
        assert!(short.events.is_empty());
        short.check().unwrap();
    }

    #[test]
    fn grid_label_names_the_axes_slowest_first_with_their_sizes() {
        let (p, c) = fmus();
        let mut plan = hgo_sweep(p, c, 20.0, 1e-3);
        assert_eq!(grid_label(&plan), "8 × 6 grid of eps × alpha1");
        // DSL-style keys (instance.variable), the other axis order: the label follows the runs.
        plan.runs = (0..3)
            .flat_map(|i| {
                (0..2).map(move |j| Run {
                    name: format!("{i}-{j}"),
                    overrides: vec![],
                    seed_offset: 0,
                    labels: BTreeMap::from([
                        ("ctrl.alpha1".to_string(), j.to_string()),
                        ("ctrl.alpha2".to_string(), i.to_string()),
                    ]),
                })
            })
            .collect();
        assert_eq!(grid_label(&plan), "3 × 2 grid of alpha2 × alpha1");
        plan.runs.iter_mut().for_each(|r| r.labels.clear());
        assert_eq!(grid_label(&plan), "6 runs");
    }

    #[test]
    fn hgo_sweep_has_48_distinct_runs_covering_the_grid() {
        let (p, c) = fmus();
        let plan = hgo_sweep(p, c, 20.0, 1e-3);
        plan.check().unwrap();
        assert_eq!(plan.runs.len(), 48);
        let eps: std::collections::BTreeSet<_> =
            plan.runs.iter().map(|r| r.labels["eps"].clone()).collect();
        let a1: std::collections::BTreeSet<_> = plan
            .runs
            .iter()
            .map(|r| r.labels["alpha1"].clone())
            .collect();
        assert_eq!((eps.len(), a1.len()), (8, 6));
    }

    #[test]
    fn single_run_prefers_the_named_variant() {
        let (p, c) = fmus();
        let mut plan = hgo_sweep(p, c, 20.0, 1e-3);
        plan.runs[5].name = "FLQG#seed1".into();
        let one = single_run(plan, "FLQG");
        assert_eq!(one.runs.len(), 1);
        assert_eq!(one.runs[0].name, "FLQG#seed1");
    }

    #[test]
    fn with_stop_drops_what_lies_past_the_new_end_and_stays_valid() {
        let (p, c) = fmus();
        let plan = with_stop(paper_realistic(p, c, 120.0, 1e-3, LAW_FLQR), 10.0);
        plan.check().unwrap();
        assert_eq!(plan.step_count(), 10_000);
        assert!(plan.events.is_empty());
        assert!(plan.metrics.iter().all(|m| m.kind == MetricKind::Rmse));
    }
}
