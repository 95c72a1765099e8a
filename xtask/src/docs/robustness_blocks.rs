//! The blocks of docs/robustness.md, from the study's metrics `recovered`, `fell_at`,
//! `ts_theta1`, `ts_theta2` and `rmse_theta1` and the runs' labels.

use super::*;
use dipc_report::robustness::{MISMATCH, NOISE_PREFIX, ROA};

/// 1/0 of `recovered`, `None` for a failed run or a missing metric (as the report).
fn recovered(r: &RunRecord) -> Option<bool> {
    r.metric("recovered").map(|v| v >= 0.5)
}

/// θ1 passed 90°: `fell_at` is finite.
fn fell(r: &RunRecord) -> bool {
    r.metric("fell_at").is_some_and(f64::is_finite)
}

/// The settling time of the slower link, when the run recovered (as the report).
fn settle(r: &RunRecord) -> Option<f64> {
    if recovered(r) != Some(true) {
        return None;
    }
    let t = r.metric("ts_theta1")?.max(r.metric("ts_theta2")?);
    t.is_finite().then_some(t)
}

/// The number at the start of a label such as `-57deg` or `0.35kg`.
fn label_number(s: &str) -> Option<f64> {
    let end = s
        .char_indices()
        .find(|&(i, c)| !(c.is_ascii_digit() || c == '.' || (i == 0 && (c == '-' || c == '+'))))
        .map_or(s.len(), |(i, _)| i);
    s[..end].parse().ok()
}

fn variant(r: &RunRecord) -> Option<&str> {
    r.labels.get("variant").map(String::as_str)
}

/// The (baseline, fuzzy) variant pair of an experiment: `X` and `FX`.
fn pair(e: &Experiment) -> Result<(String, String)> {
    let vs: BTreeSet<&str> = e.runs.iter().filter_map(variant).collect();
    vs.iter()
        .find(|v| vs.contains(format!("F{v}").as_str()))
        .map(|v| (v.to_string(), format!("F{v}")))
        .with_context(|| format!("`{}` has no variants X and FX", e.name))
}

/// "N fewer" / "N more" for a count `d` (this − other).
fn fewer_more(d: i64) -> String {
    match d {
        0 => "as many".into(),
        d if d < 0 => format!("{} fewer", -d),
        d => format!("{d} more"),
    }
}

/// The study's experiments in the order of `cargo xtask robustness`: runs, failed, not
/// recovered, of which fell. The totals close the table.
pub fn runs(ex: &Experiments) -> Result<String> {
    let mut md = String::from(
        "| experiment | runs | failed | not recovered | of which fell |\n|---|---:|---:|---:|---:|\n",
    );
    let mut total = [0usize; 4];
    for script in crate::robustness::scripts()? {
        let stem = script.file_stem().unwrap_or_default().to_string_lossy();
        let e = experiment(ex, &stem)?;
        let not_rec: Vec<&RunRecord> = e
            .runs
            .iter()
            .filter(|r| r.ok() && recovered(r) != Some(true))
            .collect();
        let row = [
            e.runs.len(),
            e.runs.iter().filter(|r| !r.ok()).count(),
            not_rec.len(),
            not_rec.iter().filter(|r| fell(r)).count(),
        ];
        let _ = writeln!(
            md,
            "| `{stem}` | {} | {} | {} | {} |",
            row[0], row[1], row[2], row[3]
        );
        for (t, v) in total.iter_mut().zip(row) {
            *t += v;
        }
    }
    let _ = writeln!(
        md,
        "| **all** | **{}** | **{}** | **{}** | **{}** |",
        total[0], total[1], total[2], total[3]
    );
    Ok(md)
}

/// One controller's region of attraction.
struct Region {
    variant: String,
    grid: BTreeMap<(i64, i64), Option<bool>>,
}

/// Grid coordinates in thousandths of a degree, exact for the labels' numbers.
fn key(x: f64) -> i64 {
    (x * 1000.0).round() as i64
}

fn regions(e: &Experiment) -> Result<[Region; 2]> {
    let (base, fuzzy) = pair(e)?;
    let region = |v: &str| Region {
        variant: v.to_string(),
        grid: e
            .runs
            .iter()
            .filter(|r| variant(r) == Some(v))
            .filter_map(|r| {
                let a = label_number(r.labels.get("plant.theta1_start")?)?;
                let b = label_number(r.labels.get("plant.theta2_start")?)?;
                Some(((key(a), key(b)), recovered(r)))
            })
            .collect(),
    };
    Ok([region(&base), region(&fuzzy)])
}

/// Largest `a` such that every point of the line with |coordinate| ≤ a recovered.
fn radius(line: &[(i64, Option<bool>)]) -> Option<f64> {
    let mut pts = line.to_vec();
    pts.sort_by_key(|p| p.0.abs());
    let mut best = None;
    for (i, p) in pts.iter().enumerate() {
        let a = p.0.abs();
        if pts[i..]
            .iter()
            .take_while(|q| q.0.abs() == a)
            .any(|q| q.1 != Some(true))
        {
            break;
        }
        best = Some(a as f64 / 1000.0);
    }
    best
}

impl Region {
    fn recovered(&self) -> usize {
        self.grid.values().filter(|r| **r == Some(true)).count()
    }

    fn radius_on(&self, on: impl Fn(i64, i64) -> Option<i64>) -> Option<f64> {
        let line: Vec<(i64, Option<bool>)> = self
            .grid
            .iter()
            .filter_map(|(&(a, b), r)| on(a, b).map(|c| (c, *r)))
            .collect();
        radius(&line)
    }

    /// Largest |θ1(0)| of a recovered point.
    fn widest(&self) -> Option<f64> {
        self.grid
            .iter()
            .filter(|(_, r)| **r == Some(true))
            .map(|(k, _)| k.0.abs() as f64 / 1000.0)
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
    }

    /// Points where this one recovers and `other` does not.
    fn only(&self, other: &Region) -> usize {
        self.grid
            .iter()
            .filter(|(k, r)| **r == Some(true) && other.grid.get(k) == Some(&Some(false)))
            .count()
    }
}

fn deg(v: Option<f64>) -> String {
    v.map_or("none".into(), |x| format!("{}°", num(x)))
}

fn pct(k: usize, n: usize) -> String {
    format!("{:.1} %", 100.0 * k as f64 / n.max(1) as f64)
}

/// The table of both ROA experiments, the differences between the laws and between the
/// loops, and when the runs that fell did.
pub fn roa(ex: &Experiments) -> Result<String> {
    let ideal = regions(experiment(ex, ROA[0])?)?;
    let noisy = regions(experiment(ex, ROA[1])?)?;
    let mut md = String::from(
        "| controller | recovered of the grid | largest recovered on θ1 = θ2 | on the θ1 axis | \
         on the θ2 axis | largest recovered \\|θ1(0)\\| | recovers where the other does not |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for [a, b] in [&ideal, &noisy] {
        for (r, other) in [(a, b), (b, a)] {
            let n = r.grid.len();
            let _ = writeln!(
                md,
                "| {} | {} of {n} ({}) | {} | {} | {} | {} | {} points |",
                r.variant,
                r.recovered(),
                pct(r.recovered(), n),
                deg(r.radius_on(|x, y| (x == y).then_some(x))),
                deg(r.radius_on(|x, y| (y == 0).then_some(x))),
                deg(r.radius_on(|x, y| (x == 0).then_some(y))),
                deg(r.widest()),
                r.only(other),
            );
        }
    }
    let law = |[b, f]: &[Region; 2]| {
        let d = f.recovered() as i64 - b.recovered() as i64;
        format!(
            "{} recovers {} grid points than {} ({} of the grid)",
            f.variant,
            fewer_more(d),
            b.variant,
            pct(d.unsigned_abs() as usize, b.grid.len())
        )
    };
    let lost = |i: &Region, n: &Region| {
        let (a, b) = (i.recovered() as f64, n.recovered() as f64);
        format!("{:.1} %", 100.0 * (a - b) / a.max(1.0))
    };
    let fell_at: Vec<f64> = [ROA[0], ROA[1]]
        .iter()
        .filter_map(|n| ex.get(*n))
        .flat_map(|e| e.runs.iter())
        .filter_map(|r| r.metric("fell_at").filter(|v| v.is_finite()))
        .collect();
    let _ = writeln!(
        md,
        "\n{}; {}. The noisy loop recovers {} fewer points than the ideal one with the linear \
         law ({} vs {}) and {} fewer with the fuzzy law ({} vs {}). Of the runs that fell, half \
         fell within {} s of the start (median `fell_at`).",
        law(&ideal),
        law(&noisy),
        lost(&ideal[0], &noisy[0]),
        noisy[0].variant,
        ideal[0].variant,
        lost(&ideal[1], &noisy[1]),
        noisy[1].variant,
        ideal[1].variant,
        median(fell_at).map_or("—".into(), num),
    );
    Ok(md)
}

fn median(mut xs: Vec<f64>) -> Option<f64> {
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    match n {
        0 => None,
        _ if n.is_multiple_of(2) => Some(0.5 * (xs[n / 2 - 1] + xs[n / 2])),
        _ => Some(xs[n / 2]),
    }
}

/// Nominal plant values of the mismatch study (examples/common/robustness_plant.dipc).
const NOMINAL: [(&str, f64); 4] = [
    ("plant.m1", 0.5),
    ("plant.m2", 0.3),
    ("plant.L1", 0.3),
    ("plant.L2", 0.2),
];

/// The families in the order the doc lists them; any other comes after.
const FAMILY_ORDER: [&str; 5] = ["m1", "m2", "L1", "L2", "L1+L2"];

/// family ("m1", "L1+L2") → scale (×1000) → variant → recovered; the nominal plant belongs to
/// every family at scale 1.
type Families = BTreeMap<String, BTreeMap<i64, BTreeMap<String, Option<bool>>>>;

/// The moved parameters of a run ("m1", "L1+L2"; "" for the nominal plant) and their scale.
fn family_of(r: &RunRecord) -> (String, i64) {
    let moved: Vec<(&str, f64)> = NOMINAL
        .iter()
        .filter_map(|(k, nom)| {
            let s = label_number(r.labels.get(*k)?)? / nom;
            ((s - 1.0).abs() > 1e-9).then(|| (k.trim_start_matches("plant."), s))
        })
        .collect();
    let name = moved.iter().map(|m| m.0).collect::<Vec<_>>().join("+");
    (
        name,
        moved
            .first()
            .map_or(1000, |m| (m.1 * 1000.0).round() as i64),
    )
}

fn families(exps: &[&Experiment]) -> Families {
    let mut fams = Families::new();
    let mut nominal = Vec::new();
    for r in exps.iter().flat_map(|e| e.runs.iter()) {
        let Some(v) = variant(r) else { continue };
        match family_of(r) {
            (f, _) if f.is_empty() => nominal.push((v.to_string(), recovered(r))),
            (f, s) => {
                fams.entry(f)
                    .or_default()
                    .entry(s)
                    .or_default()
                    .insert(v.to_string(), recovered(r));
            }
        }
    }
    for cells in fams.values_mut() {
        cells
            .entry(1000)
            .or_default()
            .extend(nominal.iter().cloned());
    }
    fams
}

/// Scales where `v` recovers: `a–b` when they are one contiguous run of the family's grid,
/// else listed; `none`.
fn range(cells: &BTreeMap<i64, BTreeMap<String, Option<bool>>>, v: &str) -> String {
    let idx: Vec<usize> = cells
        .values()
        .enumerate()
        .filter(|(_, m)| m.get(v) == Some(&Some(true)))
        .map(|(i, _)| i)
        .collect();
    let scales: Vec<f64> = cells.keys().map(|s| *s as f64 / 1000.0).collect();
    match (idx.first(), idx.last()) {
        (Some(&a), Some(&b)) if b - a + 1 == idx.len() => span(scales[a], scales[b]),
        (Some(_), Some(_)) => idx
            .iter()
            .map(|&i| num(scales[i]))
            .collect::<Vec<_>>()
            .join(", "),
        _ => "none".into(),
    }
}

fn count(cells: &BTreeMap<i64, BTreeMap<String, Option<bool>>>, v: &str) -> i64 {
    cells
        .values()
        .filter(|m| m.get(v) == Some(&Some(true)))
        .count() as i64
}

/// The recovered ranges per family and controller, the grid steps the fuzzy laws add, the
/// recovered plants, the ideal laws' differences where both recover, and the nominal plant's
/// settling times.
pub fn mismatch(ex: &Experiments) -> Result<String> {
    let exps = [experiment(ex, MISMATCH[0])?, experiment(ex, MISMATCH[1])?];
    let pairs = [pair(exps[0])?, pair(exps[1])?];
    let vs: Vec<&str> = pairs
        .iter()
        .flat_map(|(b, f)| [b.as_str(), f.as_str()])
        .collect();
    let fams = families(&exps);
    let mut order: Vec<&String> = FAMILY_ORDER
        .iter()
        .filter_map(|f| fams.get_key_value(*f).map(|kv| kv.0))
        .collect();
    order.extend(fams.keys().filter(|k| !FAMILY_ORDER.contains(&k.as_str())));
    let mut md = format!(
        "| family | {} |\n|---|{}\n",
        vs.join(" | "),
        "---|".repeat(vs.len())
    );
    for f in &order {
        let cells = &fams[*f];
        let row: Vec<String> = vs.iter().map(|v| range(cells, v)).collect();
        let _ = writeln!(md, "| {} | {} |", f.replace('+', " and "), row.join(" | "));
    }
    let steps = |(b, f): &(String, String)| {
        let d: Vec<String> = order
            .iter()
            .map(|fam| match count(&fams[*fam], f) - count(&fams[*fam], b) {
                0 => "0".into(),
                d => format!("{d:+}"),
            })
            .collect();
        format!("{f} − {b}: {}", d.join(", "))
    };
    let plants = |e: &Experiment, v: &str| {
        let rs: Vec<&RunRecord> = e.runs.iter().filter(|r| variant(r) == Some(v)).collect();
        let k = rs.iter().filter(|r| recovered(r) == Some(true)).count();
        format!("{v} {k} of {}", rs.len())
    };
    let _ =
        write!(
        md,
        "\nGrid steps (5 %) the fuzzy law recovers beyond the linear one, per family ({}): {}; \
         {}. Recovered plants: {}, {}, {}, {}.",
        order.iter().map(|f| f.replace('+', " and ")).collect::<Vec<_>>().join(", "),
        steps(&pairs[0]),
        steps(&pairs[1]),
        plants(exps[0], &pairs[0].0),
        plants(exps[0], &pairs[0].1),
        plants(exps[1], &pairs[1].0),
        plants(exps[1], &pairs[1].1),
    );
    md.push_str(&both_recover(exps[0], &pairs[0]));
    let nominal: Vec<String> = exps
        .iter()
        .flat_map(|e| e.runs.iter())
        .filter(|r| family_of(r).0.is_empty())
        .filter_map(|r| {
            Some(format!(
                "{} {} s",
                variant(r)?,
                settle(r).map_or("—".into(), num)
            ))
        })
        .collect();
    let _ = writeln!(
        md,
        " On the nominal plant the slower link settles (1° band) in: {}.",
        nominal.join(", ")
    );
    Ok(md)
}

/// Where both laws of the ideal pair recover: the spans of Ts(fuzzy) − Ts(base) and of the
/// relative difference of the RMSE of θ1.
fn both_recover(e: &Experiment, (b, f): &(String, String)) -> String {
    let plant = |r: &RunRecord| -> BTreeMap<String, String> {
        r.labels
            .iter()
            .filter(|(k, _)| *k != "variant")
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect()
    };
    let base: BTreeMap<_, &RunRecord> = e
        .runs
        .iter()
        .filter(|r| variant(r) == Some(b))
        .map(|r| (plant(r), r))
        .collect();
    let mut dts = Vec::new();
    let mut drmse = Vec::new();
    for rf in e.runs.iter().filter(|r| variant(r) == Some(f)) {
        let Some(rb) = base.get(&plant(rf)) else {
            continue;
        };
        if let (Some(tb), Some(tf)) = (settle(rb), settle(rf)) {
            dts.push(tf - tb);
        }
        if recovered(rb) == Some(true) && recovered(rf) == Some(true) {
            if let (Some(xb), Some(xf)) = (rb.metric("rmse_theta1"), rf.metric("rmse_theta1")) {
                drmse.push(100.0 * (xf - xb) / xb);
            }
        }
    }
    let (Some(t), Some(x)) = (min_max(dts.iter().copied()), min_max(drmse.iter().copied())) else {
        return format!(" No plant where both {b} and {f} recover.");
    };
    format!(
        " Where both {b} and {f} recover ({} plants), {f}'s settling time minus {b}'s spans \
         {:+.2} … {:+.2} s, and {f}'s RMSE of θ1 differs from {b}'s by {:+.1} % … {:+.1} %.",
        dts.len(),
        t.0,
        t.1,
        x.0,
        x.1
    )
}

/// Paired fuzzy − baseline over the seeds where both recovered, formatted as the report's
/// noise table: `±` the 95 % t half-width, bold when the interval excludes 0.
fn paired(b: &BTreeMap<String, &RunRecord>, f: &BTreeMap<String, &RunRecord>, m: &str) -> String {
    let d: Vec<f64> = b
        .iter()
        .filter_map(|(s, rb)| {
            let rf = f.get(s)?;
            if recovered(rb) != Some(true) || recovered(rf) != Some(true) {
                return None;
            }
            let d = rf.metric(m)? - rb.metric(m)?;
            d.is_finite().then_some(d)
        })
        .collect();
    match stats::mean_ci95(&d) {
        Some(i) if i.half_width.is_finite() => {
            let s = format!("{:+.4} ± {:.4} ({})", i.mean, i.half_width, i.n);
            if i.lo() > 0.0 || i.hi() < 0.0 {
                format!("**{s}**")
            } else {
                s
            }
        }
        Some(i) => format!("{:+.4} ({})", i.mean, i.n),
        None => "—".into(),
    }
}

/// Per SNR level: seeds, recovered and fell per law, and the paired differences of the
/// settling time and the RMSE of θ1.
pub fn noise(ex: &Experiments) -> Result<String> {
    let mut levels: Vec<(f64, &Experiment)> = ex
        .values()
        .filter_map(|e| Some((label_number(e.name.strip_prefix(NOISE_PREFIX)?)?, e)))
        .collect();
    if levels.is_empty() {
        bail!("no results of experiments `{NOISE_PREFIX}*`");
    }
    levels.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (b, f) = pair(levels[0].1)?;
    let mut md = format!(
        "| SNR [dB] | seeds | {b} recovered (fell) | {f} recovered (fell) | Ts θ1 {f} − {b} [s] | \
         RMSE θ1 {f} − {b} [rad] |\n|---:|---:|---|---|---:|---:|\n"
    );
    for (snr, e) in levels.iter().rev() {
        let by_seed = |v: &str| -> BTreeMap<String, &RunRecord> {
            e.runs
                .iter()
                .filter(|r| variant(r) == Some(v))
                .filter_map(|r| Some((r.labels.get("seed")?.clone(), r)))
                .collect()
        };
        let (rb, rf) = (by_seed(&b), by_seed(&f));
        let frac = |m: &BTreeMap<String, &RunRecord>| {
            let rec = m.values().filter(|r| recovered(r) == Some(true)).count();
            let fl = m.values().filter(|r| fell(r)).count();
            format!("{rec}/{} ({fl})", m.len())
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} |",
            num(*snr),
            rb.len().max(rf.len()),
            frac(&rb),
            frac(&rf),
            paired(&rb, &rf, "ts_theta1"),
            paired(&rb, &rf, "rmse_theta1"),
        );
    }
    md.push_str(
        "\n(Paired over the seeds where both recovered: mean ± half-width of the 95 % t \
         interval (pairs); **bold** when the interval excludes 0.)\n",
    );
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// An experiment as `dipc run` writes it: `runs` as (variant, labels, recovered,
    /// ts_theta1, rmse_theta1); ts_theta2 is ts_theta1 + 0.5.
    fn experiment(
        plan: &str,
        runs: &[(&str, serde_json::Value, bool, f64, f64)],
    ) -> (String, Experiment) {
        let runs: Vec<serde_json::Value> = runs
            .iter()
            .enumerate()
            .map(|(i, (v, labels, rec, ts, rmse))| {
                let mut labels = labels.clone();
                labels["variant"] = json!(v);
                json!({"name": format!("{v}#{i}"), "labels": labels, "status": "ok",
                       "error": null, "mcap": null, "metric_errors": {},
                       "metrics": {"recovered": if *rec { 1.0 } else { 0.0 },
                                   "fell_at": if *rec { json!("inf") } else { json!(0.25) },
                                   "ts_theta1": ts, "ts_theta2": ts + 0.5,
                                   "rmse_theta1": rmse}})
            })
            .collect();
        let names = [
            "recovered",
            "fell_at",
            "ts_theta1",
            "ts_theta2",
            "rmse_theta1",
        ];
        let text = json!({"plan": plan, "runner_version": "0.1.0", "metrics": names,
                          "runs": runs, "expectations": [], "success": true})
        .to_string();
        let e = dipc_report::load::parse_experiment(&text, Path::new("x.metrics.json"))
            .expect("a Results document");
        (plan.to_string(), e)
    }

    /// A 5 × 5 grid (−6° … 6°): the linear law recovers the inner 3 × 3 square, the fuzzy
    /// law the inner columns |θ1(0)| ≤ 3°.
    fn roa_grid<'a>(
        base: &'a str,
        fuzzy: &'a str,
    ) -> Vec<(&'a str, serde_json::Value, bool, f64, f64)> {
        let mut runs = Vec::new();
        for v in [base, fuzzy] {
            for a in [-6i32, -3, 0, 3, 6] {
                for b in [-6i32, -3, 0, 3, 6] {
                    let rec = a.abs() <= 3 && (v == fuzzy || b.abs() <= 3);
                    let labels = json!({"plant.theta1_start": format!("{a}deg"),
                                        "plant.theta2_start": format!("{b}deg")});
                    runs.push((v, labels, rec, 2.0, 0.1));
                }
            }
        }
        runs
    }

    #[test]
    fn the_roa_block_counts_regions_radii_and_differences_from_the_runs() {
        let ex: Experiments = [
            experiment(ROA[0], &roa_grid("LQR", "FLQR")),
            experiment(ROA[1], &roa_grid("LQG", "FLQG")),
        ]
        .into_iter()
        .collect();
        let md = roa(&ex).unwrap();
        assert!(
            md.contains("| LQR | 9 of 25 (36.0 %) | 3° | 3° | 3° | 3° | 0 points |"),
            "{md}"
        );
        assert!(
            md.contains("| FLQR | 15 of 25 (60.0 %) | 3° | 3° | 6° | 3° | 6 points |"),
            "{md}"
        );
        assert!(
            md.contains("FLQR recovers 6 more grid points than LQR (24.0 % of the grid)"),
            "{md}"
        );
        assert!(md.contains("half fell within 0.25 s"), "{md}");
        let e = roa(&[experiment(ROA[0], &roa_grid("LQR", "FLQR"))]
            .into_iter()
            .collect());
        assert!(format!("{:#}", e.err().unwrap()).contains("robustness_roa_noisy"));
    }

    #[test]
    fn the_noise_block_pairs_the_seeds_where_both_recovered() {
        // 5 seeds: FLQG settles 0.2 s sooner on each; it does not recover on seed 5.
        let mut runs = Vec::new();
        for s in 1..=5 {
            let ts = 5.0 + 0.1 * (s % 3) as f64;
            let labels = json!({"seed": s.to_string()});
            runs.push(("LQG", labels.clone(), true, ts, 0.12));
            runs.push(("FLQG", labels, s != 5, ts - 0.2, 0.11));
        }
        let ex: Experiments = [experiment("robustness_noise_snr40", &runs)]
            .into_iter()
            .collect();
        let md = noise(&ex).unwrap();
        assert!(
            md.contains("| 40 | 5 | 5/5 (0) | 4/5 (1) | **-0.2000 ± 0.0000 (4)** | **-0.0100 ± 0.0000 (4)** |"),
            "{md}"
        );
    }

    #[test]
    fn the_radius_is_the_largest_fully_recovered_half_width() {
        let (t, f) = (Some(true), Some(false));
        let line = [
            (-9000, f),
            (-6000, t),
            (-3000, t),
            (0, t),
            (3000, t),
            (6000, t),
            (9000, t),
        ];
        assert_eq!(radius(&line), Some(6.0));
        assert_eq!(radius(&[(0, f), (3000, t)]), None);
        assert_eq!(radius(&[(0, t), (3000, None), (-3000, t)]), Some(0.0));
    }

    #[test]
    fn a_contiguous_range_is_a_span_and_a_gapped_one_a_list() {
        let cells = |rec: &[bool]| -> BTreeMap<i64, BTreeMap<String, Option<bool>>> {
            rec.iter()
                .enumerate()
                .map(|(i, r)| (900 + 50 * i as i64, [("LQR".to_string(), Some(*r))].into()))
                .collect()
        };
        assert_eq!(
            range(&cells(&[false, true, true, true]), "LQR"),
            "0.95–1.05"
        );
        assert_eq!(range(&cells(&[true, false, true]), "LQR"), "0.9, 1");
        assert_eq!(range(&cells(&[false, false]), "LQR"), "none");
        assert_eq!(range(&cells(&[false, true]), "LQR"), "0.95");
    }
}
