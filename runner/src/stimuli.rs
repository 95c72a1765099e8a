//! Stimuli: the time signals, noise sources and timed events the master applies to FMU inputs.
//!
//! Everything here is built once from the plan ([`SignalSource::new`], [`NoiseSource::new`],
//! [`EventSchedule::new`], which validate and may allocate) and then queried once per communication
//! point without allocating ([`SignalSource::sample`], [`NoiseSource::next`],
//! [`EventSchedule::due`]).
//!
//! Determinism and independence: each noise source draws from its own ChaCha8 stream
//! (`rand_chacha::ChaCha8Rng`, a portable, value-stable generator) whose 32-byte key is the SHA-256
//! of the triple (seed, source identity, seed offset) — [`noise_key`]. The identity
//! ([`NoiseSourceId`]: the connection's input or the stimulus's target) is unique in a plan, so no
//! two sources and no two repetitions share a stream, whatever seeds the experiment chooses. The
//! key is derived once, when the source is built. Uniform doubles take the top 53 bits of
//! `next_u64`; Gaussian variates come from Box–Muller evaluated with the pure-Rust `libm` crate
//! (not the platform libm), so the same plan gives bit-identical samples on every machine. The
//! definitions, and a reference implementation in Python, are in `docs/stimuli.md`.
//!
//! Parts: this file holds the signals and the noise; [`table`] the CSV tables of `table`
//! signals (read and checked at setup); [`events`] the event schedule.

use dipc_plan::{Noise, NoiseLevel, NoiseSourceId, Signal, VarRef};
use rand_chacha::rand_core::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sha2::{Digest, Sha256};

pub mod events;
pub mod table;
pub use events::{EventSchedule, EventValue, ScheduledEvent};

/// Domain tag of the key derivation, versioned: a change of the derivation changes the tag.
pub const NOISE_KEY_TAG: &[u8] = b"dipc-fmu noise v1";

/// The ChaCha8 key of a noise source: SHA-256 over `NOISE_KEY_TAG`, a zero byte, `seed` and
/// `seed_offset` as u64 little-endian, then the site word (`connection` / `stimulus`), the
/// target's instance and variable names, each as its UTF-8 length (u64 little-endian) followed by
/// its bytes. Length prefixes keep `a.b` + `c` apart from `a` + `b.c`.
pub fn noise_key(seed: u64, source: NoiseSourceId<'_>, seed_offset: u64) -> [u8; 32] {
    let mut h = Sha256::new();
    h.update(NOISE_KEY_TAG);
    h.update([0u8]);
    h.update(seed.to_le_bytes());
    h.update(seed_offset.to_le_bytes());
    for part in [
        source.site.as_str(),
        source.target.instance.as_str(),
        source.target.variable.as_str(),
    ] {
        h.update((part.len() as u64).to_le_bytes());
        h.update(part.as_bytes());
    }
    h.finalize().into()
}

/// Edges of step and pulse signals count as reached when `t` is within this many seconds of them,
/// so that a grid time `start + k·step` that rounds a few ulps short of an edge is on it.
pub const EDGE_TOLERANCE: f64 = 1e-9;

/// An invalid stimulus or event in the plan. Each message names the offending field and the rule.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StimulusError {
    #[error("{what}: `{field}` must be {rule}, got {value}")]
    InvalidParameter {
        /// The signal kind or noise level (`sine signal`, `noise std`...).
        what: &'static str,
        field: &'static str,
        rule: &'static str,
        value: f64,
    },
    #[error(
        "noise with snr_db = {snr_db} and signal_power = {signal_power} has a standard deviation \
         that is not finite; use a larger snr_db"
    )]
    NoiseStdNotFinite { snr_db: f64, signal_power: f64 },
    #[error(
        "communication grid is invalid (start = {start}, step = {step}); start must be finite and \
         step finite and > 0"
    )]
    InvalidGrid { start: f64, step: f64 },
    /// A `table` signal's CSV file: `place` is `file`, `file:line` or `file:line:column` (the
    /// bad cell), lines and columns counted from 1.
    #[error("{place}: {message}")]
    Table { place: String, message: String },
    #[error("event #{index} on `{target}`: {message}")]
    InvalidEvent {
        index: usize,
        target: String,
        message: String,
    },
    #[error(
        "event #{index} on `{target}`: time {time} s is outside the simulation [{start}, {stop}] s; \
         move it inside or remove it"
    )]
    EventOutsideRun {
        index: usize,
        target: String,
        time: f64,
        start: f64,
        stop: f64,
    },
    #[error(
        "event #{index} on `{target}`: time {time} s is not a communication point (step {step} s); \
         the nearest ones are {below} s and {above} s"
    )]
    EventOffGrid {
        index: usize,
        target: String,
        time: f64,
        step: f64,
        below: f64,
        above: f64,
    },
}

fn check(
    what: &'static str,
    field: &'static str,
    rule: &'static str,
    value: f64,
    ok: bool,
) -> Result<(), StimulusError> {
    if ok {
        Ok(())
    } else {
        Err(StimulusError::InvalidParameter {
            what,
            field,
            rule,
            value,
        })
    }
}

fn finite(what: &'static str, field: &'static str, value: f64) -> Result<(), StimulusError> {
    check(what, field, "finite", value, value.is_finite())
}

/// White Gaussian noise with a fixed standard deviation, one sample per call.
#[derive(Debug, Clone)]
pub struct NoiseSource {
    rng: ChaCha8Rng,
    std: f64,
    /// The second Box–Muller variate, used by the next call.
    spare: Option<f64>,
}

impl NoiseSource {
    /// Validates the level and keys the generator with [`noise_key`]`(noise.seed, source,
    /// seed_offset)` (stream 0, counter 0).
    pub fn new(
        noise: &Noise,
        source: NoiseSourceId<'_>,
        seed_offset: u64,
    ) -> Result<Self, StimulusError> {
        let std = match noise.level {
            NoiseLevel::Std(s) => {
                check(
                    "noise std",
                    "std",
                    "finite and >= 0",
                    s,
                    s.is_finite() && s >= 0.0,
                )?;
                s
            }
            NoiseLevel::Snr {
                snr_db,
                signal_power,
            } => {
                finite("noise snr", "snr_db", snr_db)?;
                check(
                    "noise snr",
                    "signal_power",
                    "finite and >= 0",
                    signal_power,
                    signal_power.is_finite() && signal_power >= 0.0,
                )?;
                let s = std_from_snr(snr_db, signal_power);
                if !s.is_finite() {
                    return Err(StimulusError::NoiseStdNotFinite {
                        snr_db,
                        signal_power,
                    });
                }
                s
            }
        };
        Ok(NoiseSource {
            rng: ChaCha8Rng::from_seed(noise_key(noise.seed, source, seed_offset)),
            std,
            spare: None,
        })
    }

    /// The standard deviation of the samples, in the signal's unit.
    pub fn std(&self) -> f64 {
        self.std
    }

    /// The next sample, `std · z` with `z ~ N(0, 1)`. Never allocates.
    #[allow(clippy::should_implement_trait)] // the master's API; an endless Iterator adds nothing
    pub fn next(&mut self) -> f64 {
        let z = match self.spare.take() {
            Some(z) => z,
            None => {
                // u1 in (0, 1] so that ln(u1) is finite; u2 in [0, 1).
                let u1 = ((self.rng.next_u64() >> 11) + 1) as f64 * TWO_POW_M53;
                let u2 = (self.rng.next_u64() >> 11) as f64 * TWO_POW_M53;
                let r = libm::sqrt(-2.0 * libm::log(u1));
                let phi = 2.0 * std::f64::consts::PI * u2;
                self.spare = Some(r * libm::sin(phi));
                r * libm::cos(phi)
            }
        };
        self.std * z
    }
}

const TWO_POW_M53: f64 = 1.0 / (1u64 << 53) as f64;

/// `std = sqrt(signal_power / 10^(snr_db / 10))`, evaluated with `libm` for portability.
pub fn std_from_snr(snr_db: f64, signal_power: f64) -> f64 {
    libm::sqrt(signal_power / libm::pow(10.0, snr_db / 10.0))
}

/// A validated [`Signal`], ready to be sampled at communication points.
#[derive(Debug, Clone)]
pub struct SignalSource {
    kind: Kind,
}

#[derive(Debug, Clone)]
enum Kind {
    Constant(f64),
    Step {
        time: f64,
        before: f64,
        after: f64,
    },
    Ramp {
        start: f64,
        slope: f64,
        stop: f64,
    },
    Sine {
        amplitude: f64,
        omega: f64,
        phase: f64,
        offset: f64,
    },
    Pulse {
        amplitude: f64,
        period: Option<f64>,
        width: f64,
        start: f64,
    },
    Noise(Box<NoiseSource>),
    Table(table::Table),
}

impl SignalSource {
    /// Validates the signal's parameters; `target` (the stimulus's input, which names a noise
    /// source: [`NoiseSourceId::stimulus`]) and `seed_offset` only matter for noise.
    pub fn new(signal: &Signal, target: &VarRef, seed_offset: u64) -> Result<Self, StimulusError> {
        SignalSource::for_input(signal, target, seed_offset, table::Cells::Real)
    }

    /// [`SignalSource::new`] for an input whose base type makes a table's cells `cells` (only
    /// tables drive non-Real inputs: `dipc_plan::binding::stimulus_drivable`).
    pub fn for_input(
        signal: &Signal,
        target: &VarRef,
        seed_offset: u64,
        cells: table::Cells,
    ) -> Result<Self, StimulusError> {
        let kind = match *signal {
            Signal::Constant { value } => {
                finite("constant signal", "value", value)?;
                Kind::Constant(value)
            }
            Signal::Step {
                time,
                before,
                after,
            } => {
                let w = "step signal";
                finite(w, "time", time)?;
                finite(w, "before", before)?;
                finite(w, "after", after)?;
                Kind::Step {
                    time,
                    before,
                    after,
                }
            }
            Signal::Ramp { start, slope, stop } => {
                let w = "ramp signal";
                finite(w, "start", start)?;
                finite(w, "slope", slope)?;
                let stop = match stop {
                    Some(s) => {
                        check(
                            w,
                            "stop",
                            "finite and >= start",
                            s,
                            s.is_finite() && s >= start,
                        )?;
                        s
                    }
                    None => f64::INFINITY,
                };
                Kind::Ramp { start, slope, stop }
            }
            Signal::Sine {
                amplitude,
                freq_hz,
                phase,
                offset,
            } => {
                let w = "sine signal";
                finite(w, "amplitude", amplitude)?;
                check(
                    w,
                    "freq_hz",
                    "finite and >= 0",
                    freq_hz,
                    freq_hz.is_finite() && freq_hz >= 0.0,
                )?;
                finite(w, "phase", phase)?;
                finite(w, "offset", offset)?;
                Kind::Sine {
                    amplitude,
                    omega: 2.0 * std::f64::consts::PI * freq_hz,
                    phase,
                    offset,
                }
            }
            Signal::PulseTrain {
                amplitude,
                period,
                width,
                start,
            } => {
                let w = "pulse_train signal";
                finite(w, "amplitude", amplitude)?;
                finite(w, "start", start)?;
                if let Some(period) = period {
                    check(
                        w,
                        "period",
                        "finite and > 0",
                        period,
                        period.is_finite() && period > 0.0,
                    )?;
                }
                // One pulse (no period) may be as wide as it likes.
                let most = period.unwrap_or(f64::INFINITY);
                check(
                    w,
                    "width",
                    "> 0 and <= period",
                    width,
                    width.is_finite() && width > 0.0 && width <= most,
                )?;
                Kind::Pulse {
                    amplitude,
                    period,
                    width,
                    start,
                }
            }
            Signal::Noise(ref n) => Kind::Noise(Box::new(NoiseSource::new(
                n,
                NoiseSourceId::stimulus(target),
                seed_offset,
            )?)),
            Signal::Table {
                ref file,
                ref column,
                interpolation,
                ref unit,
            } => {
                let path = std::path::Path::new(file);
                let rows = table::Table::load(path, column, interpolation, cells)?;
                Kind::Table(match unit {
                    Some(u) => rows.converted(file, u)?,
                    None => rows,
                })
            }
        };
        Ok(SignalSource { kind })
    }

    /// Value at communication time t (s). Noise draws its next sample on each call: the master calls
    /// this exactly once per communication point, in increasing time order.
    pub fn sample(&mut self, t: f64) -> f64 {
        match self.kind {
            Kind::Constant(v) => v,
            Kind::Step {
                time,
                before,
                after,
            } => {
                if t < time - EDGE_TOLERANCE {
                    before
                } else {
                    after
                }
            }
            Kind::Ramp { start, slope, stop } => {
                if t <= start {
                    0.0
                } else {
                    slope * (t.min(stop) - start)
                }
            }
            Kind::Sine {
                amplitude,
                omega,
                phase,
                offset,
            } => offset + amplitude * libm::sin(omega * t + phase),
            Kind::Pulse {
                amplitude,
                period,
                width,
                start,
            } => {
                let since = t - start;
                if since < -EDGE_TOLERANCE {
                    return 0.0;
                }
                // Index of the period t is in, nudged so that a rising edge a rounding error
                // ahead of t still counts as reached; one pulse has only period 0.
                let phase = match period {
                    Some(period) => {
                        let k = libm::floor((since + EDGE_TOLERANCE) / period);
                        since - k * period
                    }
                    None => since,
                };
                if phase < width - EDGE_TOLERANCE {
                    amplitude
                } else {
                    0.0
                }
            }
            Kind::Noise(ref mut n) => n.next(),
            Kind::Table(ref mut tb) => tb.sample(t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noise(std: f64, seed: u64) -> Noise {
        Noise {
            level: NoiseLevel::Std(std),
            seed,
        }
    }

    fn target(instance: &str, variable: &str) -> VarRef {
        VarRef {
            instance: instance.into(),
            variable: variable.into(),
        }
    }

    /// `count` samples of a noise stimulus on `a.u`.
    fn draws(n: &Noise, offset: u64, count: usize) -> Vec<f64> {
        draws_at(n, NoiseSourceId::stimulus(&target("a", "u")), offset, count)
    }

    fn new_source(n: &Noise) -> Result<NoiseSource, StimulusError> {
        NoiseSource::new(n, NoiseSourceId::stimulus(&target("a", "u")), 0)
    }

    fn draws_at(n: &Noise, id: NoiseSourceId<'_>, offset: u64, count: usize) -> Vec<f64> {
        let mut src = NoiseSource::new(n, id, offset).unwrap();
        (0..count).map(|_| src.next()).collect()
    }

    /// Standard normal CDF, from `libm::erf` (independent of the generator under test).
    fn phi(x: f64) -> f64 {
        0.5 * (1.0 + libm::erf(x / std::f64::consts::SQRT_2))
    }

    #[test]
    fn noise_mean_and_variance_match_the_requested_std() {
        let n = 100_000usize;
        let sigma = 0.3;
        let x = draws(&noise(sigma, 7), 0, n);
        let nf = n as f64;
        let mean = x.iter().sum::<f64>() / nf;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (nf - 1.0);
        // 5 standard errors of each estimator for Gaussian data.
        assert!(mean.abs() < 5.0 * sigma / nf.sqrt(), "mean {mean}");
        let var_se = sigma * sigma * (2.0 / (nf - 1.0)).sqrt();
        assert!((var - sigma * sigma).abs() < 5.0 * var_se, "var {var}");
    }

    #[test]
    fn noise_is_gaussian_by_kolmogorov_smirnov() {
        let n = 100_000usize;
        let mut x = draws(&noise(1.0, 11), 0, n);
        x.sort_by(f64::total_cmp);
        let nf = n as f64;
        let d = x
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                let f = phi(v);
                (f - i as f64 / nf)
                    .abs()
                    .max(((i + 1) as f64 / nf - f).abs())
            })
            .fold(0.0, f64::max);
        // Critical value for alpha = 0.001 is 1.95/sqrt(n).
        assert!(d < 1.95 / nf.sqrt(), "KS statistic {d}");
    }

    #[test]
    fn noise_consecutive_samples_are_uncorrelated() {
        // Box–Muller pairs share a radius; check the lag-1 correlation including those pairs.
        let n = 100_000usize;
        let x = draws(&noise(1.0, 3), 0, n);
        let r: f64 = x.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / (n - 1) as f64;
        assert!(r.abs() < 5.0 / (n as f64).sqrt(), "lag-1 correlation {r}");
    }

    /// Values printed by the independent Python implementation in the appendix of
    /// `docs/stimuli.md` (SHA-256 from `hashlib`, ChaCha with 8 rounds written from RFC 7539's
    /// quarter round, Box–Muller with Python's `math`), for seed 42, a noise stimulus on `a.u`,
    /// offset 5. They pin the generator contract the docs state, across machines and dependency
    /// updates.
    #[test]
    fn generator_matches_the_documented_reference_implementation() {
        let u = target("a", "u");
        let key = noise_key(42, NoiseSourceId::stimulus(&u), 5);
        let hex: String = key.iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(
            hex,
            "3a3ebc46063ee5c6bd2de8a81606f2a5f7f59ad9b5848c0dea0ac000dc2364d1"
        );
        let mut rng = ChaCha8Rng::from_seed(key);
        let words: Vec<u64> = (0..40).map(|_| rng.next_u64()).collect();
        let want = [
            (0, 0x67f607c8a3127474_u64),
            (1, 0x3e450589ae5929e8),
            (7, 0x8bfd5801d921a7d4),
            (8, 0x625d1b64175a1ecc),
            (31, 0x3eb277600b9a73cb),
            (32, 0x19fde03aab9b8882),
            (39, 0x74f6e0b47f366a1e),
        ];
        for (i, w) in want {
            assert_eq!(words[i], w, "u64 #{i}");
        }
        let x = draws(&noise(0.5, 42), 5, 40);
        let want = [
            (0, 0.028499556812378528),
            (1, 0.6706476813225797),
            (2, -0.21166590365209165),
            (3, -0.8677393388109859),
            (15, 0.7416143822313825),
            (16, -0.22520609424425192),
            (17, -0.30280590115740974),
            (39, 0.19712429009739896),
        ];
        // Python's math module is the platform libm: allow a few ulps there, not in the bits above.
        for (i, v) in want {
            assert!(
                (x[i] - v).abs() <= 4.0 * f64::EPSILON,
                "sample #{i}: {} vs {v}",
                x[i]
            );
        }
    }

    #[test]
    fn same_seed_source_and_offset_give_bit_identical_noise() {
        let a = draws(&noise(1.0, 42), 5, 1000);
        let b = draws(&noise(1.0, 42), 5, 1000);
        assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    }

    /// The defect of the former `seed + offset` seeding: repetition k of the source with seed s + 1
    /// drew the samples of repetition k + 1 of the source with seed s. Seed and offset now enter
    /// the key separately, and the source's identity with them.
    #[test]
    fn seed_offset_and_source_each_give_a_stream_of_its_own() {
        let n = 64;
        let (u, v) = (target("a", "u"), target("a", "v"));
        let mut streams = Vec::new();
        for id in [
            NoiseSourceId::stimulus(&u),
            NoiseSourceId::stimulus(&v),
            NoiseSourceId::connection(&u),
        ] {
            for seed in [0, 1, 2, u64::MAX] {
                for offset in [0, 1, 2, u64::MAX] {
                    streams.push((
                        (id, seed, offset),
                        draws_at(&noise(1.0, seed), id, offset, n),
                    ));
                }
            }
        }
        for (i, (wa, a)) in streams.iter().enumerate() {
            for (wb, b) in &streams[i + 1..] {
                // Not one sample in common (at any lag), which also rules out shifted copies.
                let common = a.iter().filter(|x| b.contains(x)).count();
                assert_eq!(common, 0, "{wa:?} and {wb:?} share {common} samples");
            }
        }
    }

    #[test]
    fn names_enter_the_key_length_prefixed() {
        // `a.b` + `c` and `a` + `b.c` print alike (`a.b.c`) but are different sources.
        let (x, y) = (target("a.b", "c"), target("a", "b.c"));
        assert_eq!(x.to_string(), y.to_string());
        assert_ne!(
            noise_key(1, NoiseSourceId::connection(&x), 0),
            noise_key(1, NoiseSourceId::connection(&y), 0)
        );
    }

    #[test]
    fn std_scales_the_same_underlying_sequence() {
        let a = draws(&noise(1.0, 9), 0, 50);
        let b = draws(&noise(0.25, 9), 0, 50);
        assert!(a.iter().zip(&b).all(|(x, y)| (0.25 * x - y).abs() == 0.0));
    }

    #[test]
    fn snr_level_gives_the_documented_std() {
        let n = Noise {
            level: NoiseLevel::Snr {
                snr_db: 20.0,
                signal_power: 0.04,
            },
            seed: 0,
        };
        // 20 dB = factor 100 in power: std = sqrt(0.04 / 100) = 0.02.
        let s = new_source(&n).unwrap().std();
        assert!((s - 0.02).abs() < 1e-15, "{s}");
        let n = Noise {
            level: NoiseLevel::Snr {
                snr_db: 0.0,
                signal_power: 2.0,
            },
            seed: 0,
        };
        assert!((new_source(&n).unwrap().std() - 2f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn zero_std_noise_is_exactly_zero() {
        assert!(draws(&noise(0.0, 1), 0, 100).iter().all(|&v| v == 0.0));
    }

    #[test]
    fn invalid_noise_levels_are_rejected_with_the_field_named() {
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            let e = new_source(&noise(bad, 0)).unwrap_err();
            assert!(e.to_string().contains("`std`"), "{e}");
        }
        let snr = |snr_db, signal_power| Noise {
            level: NoiseLevel::Snr {
                snr_db,
                signal_power,
            },
            seed: 0,
        };
        let e = new_source(&snr(f64::NAN, 1.0)).unwrap_err();
        assert!(e.to_string().contains("snr_db"), "{e}");
        let e = new_source(&snr(10.0, -1.0)).unwrap_err();
        assert!(e.to_string().contains("signal_power"), "{e}");
        let e = new_source(&snr(-4000.0, 1.0)).unwrap_err();
        assert!(matches!(e, StimulusError::NoiseStdNotFinite { .. }), "{e}");
    }

    fn src(s: Signal) -> SignalSource {
        SignalSource::new(&s, &target("a", "u"), 0).unwrap()
    }

    #[test]
    fn constant_is_constant() {
        let mut s = src(Signal::Constant { value: -2.5 });
        assert_eq!(s.sample(0.0), -2.5);
        assert_eq!(s.sample(1e6), -2.5);
    }

    #[test]
    fn step_switches_at_its_time() {
        let mut s = src(Signal::Step {
            time: 0.3,
            before: 1.0,
            after: 4.0,
        });
        assert_eq!(s.sample(0.2), 1.0);
        assert_eq!(s.sample(0.3 - 1e-6), 1.0);
        assert_eq!(s.sample(0.3), 4.0);
        assert_eq!(s.sample(0.5), 4.0);
    }

    #[test]
    fn step_at_a_grid_time_that_rounds_short_is_on() {
        // The master computes t_k = k * step; the user writes the decimal time 3k / 10.
        // (0.3 is stored below its decimal value, so many k * 0.3 fall short of 3k / 10.)
        let mut short = 0;
        for k in 1..2000u32 {
            let time = f64::from(3 * k) / 10.0;
            let t = f64::from(k) * 0.3;
            short += usize::from(t < time);
            let mut s = src(Signal::Step {
                time,
                before: 0.0,
                after: 1.0,
            });
            assert_eq!(s.sample(t), 1.0, "k = {k}");
            assert_eq!(s.sample(t - 0.05), 0.0, "k = {k}");
        }
        assert!(
            short > 0,
            "the grid must hit some times from below for this test to bite"
        );
    }

    #[test]
    fn ramp_is_zero_then_linear_then_held() {
        let mut s = src(Signal::Ramp {
            start: 1.0,
            slope: 2.0,
            stop: Some(3.0),
        });
        assert_eq!(s.sample(0.0), 0.0);
        assert_eq!(s.sample(1.0), 0.0);
        assert_eq!(s.sample(2.0), 2.0);
        assert_eq!(s.sample(3.0), 4.0);
        assert_eq!(s.sample(10.0), 4.0);
        let mut open = src(Signal::Ramp {
            start: 0.0,
            slope: -0.5,
            stop: None,
        });
        assert_eq!(open.sample(100.0), -50.0);
    }

    #[test]
    fn sine_has_its_phase_offset_and_frequency() {
        let mut s = src(Signal::Sine {
            amplitude: 2.0,
            freq_hz: 0.5,
            phase: std::f64::consts::FRAC_PI_2,
            offset: 1.0,
        });
        // cos form: 1 + 2 cos(pi t).
        assert!((s.sample(0.0) - 3.0).abs() < 1e-12);
        assert!((s.sample(0.5) - 1.0).abs() < 1e-12);
        assert!((s.sample(1.0) + 1.0).abs() < 1e-12);
        assert!((s.sample(2.0) - 3.0).abs() < 1e-12);
        let t = 0.123;
        let want = 1.0 + 2.0 * (std::f64::consts::PI * t).cos();
        assert!((s.sample(t) - want).abs() < 1e-12);
    }

    #[test]
    fn pulse_train_is_high_during_width_of_each_period() {
        let mut s = src(Signal::PulseTrain {
            amplitude: 5.0,
            period: Some(0.1),
            width: 0.03,
            start: 1.0,
        });
        assert_eq!(s.sample(0.99), 0.0, "before start");
        assert_eq!(s.sample(1.0), 5.0, "rising edge");
        assert_eq!(s.sample(1.02), 5.0, "inside");
        assert_eq!(s.sample(1.03), 0.0, "falling edge is exclusive");
        assert_eq!(s.sample(1.05), 0.0, "low part");
        // Rising edges far out, where (t - start) / period rounds below an integer.
        for k in [3u32, 7, 29, 993, 1003] {
            let t = 1.0 + f64::from(k) * 0.1;
            assert_eq!(s.sample(t), 5.0, "rising edge {k} at t = {t}");
            assert_eq!(s.sample(t + 0.03), 0.0, "falling edge {k}");
            assert_eq!(s.sample(t + 0.01), 5.0, "inside pulse {k}");
        }
    }

    #[test]
    fn pulse_train_with_full_width_is_on_after_start() {
        let mut s = src(Signal::PulseTrain {
            amplitude: 1.0,
            period: Some(0.2),
            width: 0.2,
            start: 0.0,
        });
        assert!((0..100).all(|k| s.sample(k as f64 * 0.013) == 1.0));
    }

    #[test]
    fn a_pulse_without_period_is_one_pulse() {
        let mut s = src(Signal::PulseTrain {
            amplitude: 5.0,
            period: None,
            width: 0.5,
            start: 2.0,
        });
        let got: Vec<f64> = [0.0, 1.9, 2.0, 2.4, 2.5, 3.0, 2.0 + 1e6]
            .iter()
            .map(|&t| s.sample(t))
            .collect();
        assert_eq!(got, [0.0, 0.0, 5.0, 5.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn noise_signal_draws_one_sample_per_call() {
        let n = noise(0.5, 77);
        let mut s = SignalSource::new(&Signal::Noise(n.clone()), &target("a", "u"), 3).unwrap();
        let got: Vec<f64> = (0..10).map(|k| s.sample(k as f64)).collect();
        assert_eq!(got, draws(&n, 3, 10));
    }

    #[test]
    fn invalid_signal_parameters_are_rejected_with_the_field_named() {
        let cases = [
            (
                Signal::PulseTrain {
                    amplitude: 1.0,
                    period: Some(0.0),
                    width: 0.0,
                    start: 0.0,
                },
                "period",
            ),
            (
                Signal::PulseTrain {
                    amplitude: 1.0,
                    period: Some(1.0),
                    width: 2.0,
                    start: 0.0,
                },
                "width",
            ),
            (
                Signal::PulseTrain {
                    amplitude: 1.0,
                    period: Some(1.0),
                    width: -0.5,
                    start: 0.0,
                },
                "width",
            ),
            (
                Signal::Ramp {
                    start: 2.0,
                    slope: 1.0,
                    stop: Some(1.0),
                },
                "stop",
            ),
            (
                Signal::Sine {
                    amplitude: 1.0,
                    freq_hz: -1.0,
                    phase: 0.0,
                    offset: 0.0,
                },
                "freq_hz",
            ),
            (
                Signal::Step {
                    time: f64::NAN,
                    before: 0.0,
                    after: 1.0,
                },
                "time",
            ),
            (
                Signal::Constant {
                    value: f64::INFINITY,
                },
                "value",
            ),
        ];
        for (sig, field) in cases {
            let e = SignalSource::new(&sig, &target("a", "u"), 0).unwrap_err();
            assert!(
                e.to_string().contains(&format!("`{field}`")),
                "{sig:?}: {e}"
            );
        }
    }
}
