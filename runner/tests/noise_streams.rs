//! Noise streams are independent by construction (docs/stimuli.md): every example plan keys each of
//! its noise sources and repetitions to a stream of its own, and the master applies exactly the
//! samples of the documented reference generator, repetition by repetition.

mod common;

use std::collections::BTreeMap;

use common::*;
use dipc_plan::*;
use dipc_runner::master::{simulate, RunContext};
use dipc_runner::stimuli::NoiseSource;

#[test]
fn no_two_noise_streams_of_any_example_plan_coincide() {
    let options = fixture_options();
    let files = example_scripts();
    let mut streams_of = BTreeMap::new();
    for f in &files {
        let plan =
            dipc_dsl::compile_file(f, &options).unwrap_or_else(|d| panic!("{}: {d}", f.display()));
        // The first 8 samples of every (source, repetition) of the plan. Runs that differ only in
        // variant or sweep point share the repetition's noise on purpose (paired comparisons), so
        // the repetitions are the distinct seed offsets.
        let offsets: std::collections::BTreeSet<u64> =
            plan.runs.iter().map(|r| r.seed_offset).collect();
        let mut seen: BTreeMap<Vec<u64>, String> = BTreeMap::new();
        for &offset in &offsets {
            for (id, noise) in plan.noise_sources() {
                let unit = Noise {
                    level: NoiseLevel::Std(1.0),
                    seed: noise.seed,
                };
                let mut src = NoiseSource::new(&unit, id, offset).unwrap();
                let head: Vec<u64> = (0..8).map(|_| src.next().to_bits()).collect();
                let who = format!("{id} (seed {}) at seed offset {offset}", noise.seed);
                if let Some(other) = seen.insert(head, who.clone()) {
                    panic!("{}: {other} and {who} draw the same noise", f.display());
                }
            }
        }
        let name = f.file_stem().unwrap().to_string_lossy().into_owned();
        streams_of.insert(name, seen.len());
    }
    // The test sees the Monte Carlo plan: 3 noisy channels × 10 repetitions, and the 3-channel ×
    // 5-seed sweep of the feature examples (15 streams, shared by its 18 sweep points).
    assert_eq!(streams_of.get("paper_realistic_mc"), Some(&30));
    assert_eq!(streams_of.get("09_sweep_seeds"), Some(&15));
    assert_eq!(streams_of.get("paper_realistic"), Some(&3));
}

/// Two repetitions (offsets 0 and 5) of a plan with a noisy connection and a noise stimulus that
/// have the same seed. Every applied sample equals the generator's, and its first ones equal the
/// values the Python reference of `docs/stimuli.md` (appendix) printed for the same triples.
#[test]
fn two_repetitions_apply_the_reference_generators_samples() {
    let mut p = lag_plan(&["a", "b"], 1.0, 0.1);
    let noise = Noise {
        level: NoiseLevel::Std(0.5),
        seed: 42,
    };
    p.connections = vec![Connection {
        from: var("a", "y"),
        to: var("b", "u"),
        gain: 0.0,
        offset: 0.0,
        noise: Some(noise.clone()),
    }];
    p.stimuli = vec![Stimulus {
        target: var("a", "u"),
        signal: Signal::Noise(noise.clone()),
        mode: StimulusMode::Set,
    }];
    let run = |name: &str, seed_offset| Run {
        seed_offset,
        ..Run::new(name, vec![])
    };
    p.runs = vec![run("r0", 0), run("r5", 5)];
    p.check().unwrap();
    let fmus = dipc_runner::exec::load_fmus(&p).unwrap();
    let ctx = RunContext::new(&fmus);
    // noise(42, source, offset, 0.5) of the appendix, samples 0, 1, 2 and 9.
    let reference: [(&str, u64, [f64; 4]); 4] = [
        (
            "a.u",
            0,
            [
                -0.2417576299114531,
                -0.5656405103454396,
                -0.2940643846248698,
                -0.2843645754904834,
            ],
        ),
        (
            "a.u",
            5,
            [
                0.028499556812378528,
                0.6706476813225797,
                -0.21166590365209165,
                0.40375800130795947,
            ],
        ),
        (
            "b.u",
            0,
            [
                0.5702306871917152,
                -0.3942600660114524,
                -0.627021557715663,
                -0.05480007503163163,
            ],
        ),
        (
            "b.u",
            5,
            [
                0.007735256804314096,
                0.23116750647420495,
                -0.04933332198711263,
                0.3647129716989571,
            ],
        ),
    ];
    let mut applied = BTreeMap::new();
    for r in &p.runs {
        let res = simulate(&p, r, &ctx).unwrap();
        assert!(res.failure.is_none(), "{:?}", res.failure);
        for st in &res.trace.stimuli {
            let id = if st.target.instance == "a" {
                NoiseSourceId::stimulus(&st.target)
            } else {
                NoiseSourceId::connection(&st.target)
            };
            let mut gen = NoiseSource::new(&noise, id, r.seed_offset).unwrap();
            let got: Vec<f64> = (0..st.values.len()).map(|k| st.values.get(k)).collect();
            assert_eq!(got.len(), 10);
            for (k, &x) in got.iter().enumerate() {
                assert_eq!(x.to_bits(), gen.next().to_bits(), "{} {} k={k}", r.name, id);
                // gain 0 and a set stimulus: the applied input is the noise sample itself
                assert_eq!(st.applied.get(k), x);
            }
            applied.insert((st.target.to_string(), r.seed_offset), got);
        }
    }
    for (target, offset, want) in reference {
        let got = &applied[&(target.to_string(), offset)];
        for (&k, v) in [0usize, 1, 2, 9].iter().zip(want) {
            // Python's math is the platform libm: a few ulps.
            assert!(
                (got[k] - v).abs() <= 4.0 * f64::EPSILON,
                "{target} offset {offset} sample {k}: {} vs {v}",
                got[k]
            );
        }
    }
    let streams: Vec<&Vec<f64>> = applied.values().collect();
    assert_eq!(streams.len(), 4);
    for i in 0..4 {
        for j in i + 1..4 {
            assert!(streams[i].iter().all(|x| !streams[j].contains(x)));
        }
    }
}

/// Samples per stream for the correlation tests: the bound 5/√N is 0.035.
const CORR_SAMPLES: usize = 20_000;

fn draw(noise: &Noise, id: NoiseSourceId<'_>, offset: u64, n: usize) -> Vec<f64> {
    let mut src = NoiseSource::new(noise, id, offset).unwrap();
    (0..n).map(|_| src.next()).collect()
}

/// The sample correlation of `a[k]` with `b[k + lag]` (both standardized over the overlap).
fn correlation(a: &[f64], b: &[f64], lag: usize) -> f64 {
    let (a, b) = (&a[..a.len() - lag], &b[lag..]);
    let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
    let (ma, mb) = (mean(a), mean(b));
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

/// The largest |correlation| of `a` and `b` over lags −10..=10 (either leading).
fn max_cross_correlation(a: &[f64], b: &[f64]) -> (f64, i64) {
    (0..=10)
        .flat_map(|lag| {
            [
                (correlation(a, b, lag), lag as i64),
                (correlation(b, a, lag), -(lag as i64)),
            ]
        })
        .map(|(r, lag)| (r.abs(), lag))
        .fold((0.0, 0), |best, x| if x.0 > best.0 { x } else { best })
}

/// Distinct values (above) do not make streams independent: a stream that is another shifted by
/// one sample, or a repetition that replays its neighbour's samples a step later, would pass.
/// Every pair of the Monte Carlo plan's 30 streams (3 noisy channels × 10 repetitions) is
/// uncorrelated at lags −10..10 within 5/√N, each stream is white (lags 1..10) with unit
/// variance, and the detector itself catches a one-sample shift.
#[test]
fn the_monte_carlo_streams_are_uncorrelated_across_channels_repetitions_and_lags() {
    let unit = |seed| Noise {
        level: NoiseLevel::Std(1.0),
        seed,
    };
    let options = fixture_options();
    let plan = dipc_dsl::compile_file(&root().join("examples/paper_realistic_mc.dipc"), &options)
        .unwrap_or_else(|d| panic!("{d}"));
    let offsets: std::collections::BTreeSet<u64> =
        plan.runs.iter().map(|r| r.seed_offset).collect();
    let mut streams = Vec::new();
    for &offset in &offsets {
        for (id, noise) in plan.noise_sources() {
            let who = format!("{id} at offset {offset}");
            streams.push((who, draw(&unit(noise.seed), id, offset, CORR_SAMPLES)));
        }
    }
    assert_eq!(streams.len(), 30);
    let bound = 5.0 / (CORR_SAMPLES as f64).sqrt();
    for (who, x) in &streams {
        let var = x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64;
        assert!((var - 1.0).abs() < 0.05, "{who}: variance {var}");
        for lag in 1..=10 {
            let r = correlation(x, x, lag);
            assert!(
                r.abs() < bound,
                "{who}: autocorrelation {r:.4} at lag {lag}"
            );
        }
    }
    for i in 0..streams.len() {
        for j in i + 1..streams.len() {
            let (r, lag) = max_cross_correlation(&streams[i].1, &streams[j].1);
            assert!(
                r < bound,
                "{} and {}: correlation {r:.4} at lag {lag} (bound {bound:.4})",
                streams[i].0,
                streams[j].0
            );
        }
    }
    // The detector: a copy shifted by one sample is found, at its lag.
    let x = &streams[0].1;
    let shifted: Vec<f64> = std::iter::once(0.0)
        .chain(x[..x.len() - 1].iter().copied())
        .collect();
    let (r, lag) = max_cross_correlation(x, &shifted);
    assert!(
        r > 0.99 && lag == 1,
        "a shifted copy went unseen: {r} at {lag}"
    );
}
