//! Closed loop on the nonlinear plant (RK4 at 1 ms) with the controller at Ts = 1 ms: the four
//! configurations of the paper recover from θ1 = θ2 = π/6.

mod common;
use common::simulate;
use dipc_model::control::*;
use std::f64::consts::PI;

/// Position noise std (m, rad) for the realistic cases; velocity channels get 10× (ignored by the HGO).
const NOISE_STD: f64 = 1e-3;
const SEED: u64 = 20240611;

fn check(cfg: ControllerConfig, noise: f64) {
    let o = simulate(&cfg, PI / 6.0, 10.0, noise, SEED);
    assert!(!o.diverged, "{:?}/{:?}: {o}", cfg.law, cfg.estimator);
    assert!(
        o.final_angle < 1e-2,
        "{:?}/{:?}: {o}",
        cfg.law,
        cfg.estimator
    );
    assert!(o.final_cart < 0.5, "{:?}/{:?}: {o}", cfg.law, cfg.estimator);
}

#[test]
fn lqr_full_state_recovers_from_30_degrees() {
    check(ControllerConfig::default(), 0.0);
}

#[test]
fn flqr_full_state_recovers_from_30_degrees() {
    check(
        ControllerConfig {
            law: Law::Flqr,
            ..Default::default()
        },
        0.0,
    );
}

#[test]
fn lqg_with_hgo_recovers_from_30_degrees_with_noisy_positions() {
    check(
        ControllerConfig {
            estimator: Estimator::HgoKalman,
            ..Default::default()
        },
        NOISE_STD,
    );
}

#[test]
fn flqg_with_hgo_recovers_from_30_degrees_with_noisy_positions() {
    check(
        ControllerConfig {
            law: Law::Flqr,
            estimator: Estimator::HgoKalman,
            ..Default::default()
        },
        NOISE_STD,
    );
}

#[test]
fn kalman_and_hgo_alone_also_recover() {
    for law in [Law::Lqr, Law::Flqr] {
        check(
            ControllerConfig {
                law,
                estimator: Estimator::Kalman,
                ..Default::default()
            },
            NOISE_STD,
        );
        check(
            ControllerConfig {
                law,
                estimator: Estimator::Hgo,
                ..Default::default()
            },
            NOISE_STD,
        );
    }
}

#[test]
fn aggressive_lqr_does_not_recover_from_30_degrees() {
    // Why the defaults use R = 1: a fast design (R = 0.01) demands kN forces at t = 0 and throws
    // the pendulums out of the region where the linear design holds.
    let cfg = ControllerConfig {
        q: [10.0, 100.0, 100.0, 1.0, 1.0, 1.0],
        r: 0.01,
        ..Default::default()
    };
    assert!(simulate(&cfg, PI / 6.0, 10.0, 0.0, SEED).diverged);
}

#[test]
fn the_papers_printed_k_does_not_recover_from_30_degrees() {
    // ERRATA 10: the printed K stabilizes the linearization but not the nonlinear plant from π/6
    // (docs/controller.md); lqr_full_state_recovers_from_30_degrees is the same start with our K.
    let printed = ControllerConfig {
        gain_source: GainSource::Explicit,
        ..Default::default()
    };
    assert!(simulate(&printed, PI / 6.0, 10.0, 0.0, SEED).diverged);
    // From a small angle it does recover: the gain is stabilizing, only its region is small.
    let o = simulate(&printed, PI / 36.0, 10.0, 0.0, SEED);
    assert!(!o.diverged, "{o}");
}

/// Not an assertion but a report (ERRATA 10): what the paper's printed constants do on our plant.
/// Run with `cargo test -p dipc-model --test closed_loop -- --ignored --nocapture`.
#[test]
#[ignore]
fn report_paper_constants() {
    let paper_fuzzy = FuzzyConfig {
        k_e: 3.0,
        k_ec: 0.3,
        k_u: 32.0,
        auto_scale: false,
        ..Default::default()
    };
    let l2_03 = dipc_model::plant::PlantParams {
        l2_len: 0.3,
        ..Default::default()
    };
    for (name, cfg) in [
        (
            "paper K, LQR",
            ControllerConfig {
                gain_source: GainSource::Explicit,
                ..Default::default()
            },
        ),
        (
            "paper K, FLQR, paper K_E/K_EC/K_U",
            ControllerConfig {
                gain_source: GainSource::Explicit,
                law: Law::Flqr,
                fuzzy: paper_fuzzy,
                ..Default::default()
            },
        ),
        (
            "our K, FLQR, paper K_E/K_EC/K_U",
            ControllerConfig {
                law: Law::Flqr,
                fuzzy: paper_fuzzy,
                ..Default::default()
            },
        ),
        (
            "our K, FLQR, K_E = 3 auto",
            ControllerConfig {
                law: Law::Flqr,
                fuzzy: FuzzyConfig {
                    k_e: 3.0,
                    ..Default::default()
                },
                ..Default::default()
            },
        ),
    ] {
        for angle in [PI / 6.0, 0.2, 0.1, 0.05] {
            let o = simulate(&cfg, angle, 10.0, 0.0, SEED);
            println!("{name}, θ1 = θ2 = {angle:.3}: {o}");
        }
        let mut cfg3 = cfg;
        cfg3.design = l2_03;
        if Controller::new(&cfg3).is_ok() {
            let o = common::simulate_on(&l2_03, &cfg3, PI / 6.0, 10.0, 0.0, SEED);
            println!("{name}, L2 = 0.3 plant and design, π/6: {o}");
        }
    }
}
