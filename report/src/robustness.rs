//! The robustness study's sections (issue 16, `docs/robustness.md`), written when its experiments
//! are in the directory: the regions of attraction (`robustness_roa`, `robustness_roa_noisy`), the
//! model mismatch (`robustness_mismatch`, `robustness_mismatch_noisy`) and the noise levels
//! (`robustness_noise_snr<NN>`, one experiment per level).
//!
//! Everything is read from the runs' labels (the sweep coordinates as written in the scripts) and
//! their metrics `recovered` (1/0), `ts_theta1`, `ts_theta2` and `rmse_theta1`. A controller pair
//! is a variant `X` and its fuzzy counterpart `FX` (LQR/FLQR, LQG/FLQG).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::cells::fmt;
use crate::document::Ctx;
use crate::load::{Experiment, RunRecord};
use crate::plots::{self, Heatmap, Palette};
use crate::sections::SectionStatus;
use crate::stats;

pub const ROA: [&str; 2] = ["robustness_roa", "robustness_roa_noisy"];
pub const MISMATCH: [&str; 2] = ["robustness_mismatch", "robustness_mismatch_noisy"];
pub const NOISE_PREFIX: &str = "robustness_noise_snr";

/// Experiments these sections cover (the generic "Other experiments" list leaves them out).
pub fn is_robustness(name: &str) -> bool {
    ROA.contains(&name) || MISMATCH.contains(&name) || name.starts_with(NOISE_PREFIX)
}

/// The number at the start of a label such as `-57deg` or `0.35kg`.
fn label_number(s: &str) -> Option<f64> {
    let end = s
        .char_indices()
        .find(|&(i, c)| !(c.is_ascii_digit() || c == '.' || (i == 0 && (c == '-' || c == '+'))))
        .map_or(s.len(), |(i, _)| i);
    s[..end].parse().ok()
}

/// 1/0 of `recovered`, `None` for a failed run or a missing metric.
fn recovered(r: &RunRecord) -> Option<bool> {
    r.metric("recovered").map(|v| v >= 0.5)
}

/// The settling time of the slower link, when the run recovered.
fn settle(r: &RunRecord) -> Option<f64> {
    if recovered(r) != Some(true) {
        return None;
    }
    let a = r.metric("ts_theta1")?;
    let b = r.metric("ts_theta2")?;
    Some(a.max(b)).filter(|v| v.is_finite())
}

/// The (baseline, fuzzy) variant pair of an experiment: `X` and `FX`.
fn pair(e: &Experiment) -> Option<(String, String)> {
    let vs: Vec<&String> = e
        .runs
        .iter()
        .filter_map(|r| r.labels.get("variant"))
        .collect();
    let base = vs.iter().find(|v| vs.contains(&&format!("F{v}")))?;
    Some((base.to_string(), format!("F{base}")))
}

fn runs_of<'a>(e: &'a Experiment, variant: &'a str) -> impl Iterator<Item = &'a RunRecord> {
    e.runs
        .iter()
        .filter(move |r| r.labels.get("variant").map(String::as_str) == Some(variant))
}

fn save(ctx: &mut Ctx, fig: &impl plots::Figure, stem: &str) -> String {
    match plots::save(fig, &ctx.fig_dir, stem) {
        Ok(paths) => {
            ctx.figures.extend(paths);
            format!("![{stem}](figures/{stem}.png)\n\n")
        }
        Err(e) => {
            ctx.warnings
                .push(format!("figure `{stem}` not drawn: {e:#}"));
            String::new()
        }
    }
}

/// Writes every robustness section whose experiments are present; nothing when none is.
pub fn sections(ctx: &mut Ctx, md: &mut String) {
    let present: Vec<Experiment> = ctx
        .experiments
        .values()
        .filter(|e| is_robustness(&e.name))
        .cloned()
        .collect();
    if present.is_empty() {
        return;
    }
    md.push_str("## Robustness (beyond the paper)\n\n");
    md.push_str(
        "The study of `docs/robustness.md`: from which initial states each controller recovers, \
         how much plant–model mismatch it survives, and how the comparison moves with the noise \
         level. *Recovered*: both links within ±90° for the whole 15 s run, and over its last 2 s \
         both links within 1° and the cart within 1 cm of the origin.\n\n",
    );
    for name in ROA {
        if let Some(e) = present.iter().find(|e| e.name == name) {
            roa(ctx, md, e);
        }
    }
    for name in MISMATCH {
        if let Some(e) = present.iter().find(|e| e.name == name) {
            mismatch(ctx, md, e);
        }
    }
    let noise: Vec<&Experiment> = present
        .iter()
        .filter(|e| e.name.starts_with(NOISE_PREFIX))
        .collect();
    if !noise.is_empty() {
        noise_levels(ctx, md, &noise);
    }
}

/// Largest `a` on the grid such that every point of the line with |coordinate| ≤ a recovered.
fn radius(line: &[(f64, Option<bool>)]) -> Option<f64> {
    let mut pts: Vec<(f64, Option<bool>)> = line.to_vec();
    pts.sort_by(|a, b| a.0.abs().total_cmp(&b.0.abs()));
    let mut best = None;
    let mut i = 0;
    while i < pts.len() {
        let a = pts[i].0.abs();
        let same: Vec<_> = pts[i..]
            .iter()
            .take_while(|p| p.0.abs() == a)
            .copied()
            .collect();
        if same.iter().all(|p| p.1 == Some(true)) {
            best = Some(a);
        } else {
            break;
        }
        i += same.len();
    }
    best
}

fn roa(ctx: &mut Ctx, md: &mut String, e: &Experiment) {
    let title = format!("Region of attraction: {}", e.name);
    let _ = writeln!(md, "### {title}\n");
    let (k1, k2) = ("plant.theta1_start", "plant.theta2_start");
    let Some((base, fuzzy)) = pair(e) else {
        md.push_str("No controller pair (X and FX variants) in this experiment.\n\n");
        ctx.sections.push((
            title,
            SectionStatus::Partial(vec!["no controller pair".into()]),
        ));
        return;
    };
    // (variant) → (θ1°, θ2°) → run
    let mut grid: BTreeMap<&str, BTreeMap<(i64, i64), &RunRecord>> = BTreeMap::new();
    let key = |x: f64| (x * 1000.0).round() as i64;
    for r in &e.runs {
        let (Some(v), Some(a), Some(b)) = (
            r.labels.get("variant"),
            r.labels.get(k1).and_then(|s| label_number(s)),
            r.labels.get(k2).and_then(|s| label_number(s)),
        ) else {
            continue;
        };
        grid.entry(v.as_str())
            .or_default()
            .insert((key(a), key(b)), r);
    }
    let mut xs: Vec<i64> = grid.values().flat_map(|g| g.keys().map(|k| k.0)).collect();
    let mut ys: Vec<i64> = grid.values().flat_map(|g| g.keys().map(|k| k.1)).collect();
    xs.sort();
    xs.dedup();
    ys.sort();
    ys.dedup();
    let unkey = |k: i64| k as f64 / 1000.0;
    let failed = e.runs.iter().filter(|r| !r.ok()).count();
    let _ = writeln!(
        md,
        "{} runs: θ1(0) × θ2(0) on a {} × {} grid ({}° … {}°), controllers {base} and {fuzzy}.{}\n",
        e.runs.len(),
        xs.len(),
        ys.len(),
        fmt(unkey(xs[0])),
        fmt(unkey(*xs.last().unwrap_or(&0))),
        if failed > 0 {
            format!(" {failed} runs failed (grey, counted as not recovered).")
        } else {
            String::new()
        }
    );
    md.push_str(
        "| controller | recovered | fraction | largest recovered |θ| on θ1 = θ2 | on the θ1 axis (θ2 = 0) | on the θ2 axis (θ1 = 0) |\n\
         |---|---|---|---|---|---|\n",
    );
    let deg = |v: Option<f64>| v.map_or("none".to_string(), |x| format!("{}°", fmt(x)));
    for v in [&base, &fuzzy] {
        let Some(g) = grid.get(v.as_str()) else {
            continue;
        };
        let n = g.len();
        let rec = g.values().filter(|r| recovered(r) == Some(true)).count();
        let line = |f: &dyn Fn(i64, i64) -> Option<i64>| -> Vec<(f64, Option<bool>)> {
            g.iter()
                .filter_map(|(&(a, b), r)| f(a, b).map(|c| (unkey(c), recovered(r))))
                .collect()
        };
        let diag = line(&|a, b| (a == b).then_some(a));
        let ax1 = line(&|a, b| (b == 0).then_some(a));
        let ax2 = line(&|a, b| (a == 0).then_some(b));
        let _ = writeln!(
            md,
            "| {v} | {rec} of {n} | {:.1} % | {} | {} | {} |",
            100.0 * rec as f64 / n.max(1) as f64,
            deg(radius(&diag)),
            deg(radius(&ax1)),
            deg(radius(&ax2)),
        );
    }
    md.push_str(
        "\n(\"largest recovered\": the largest a such that every grid point of that line with \
         |θ| ≤ a recovered, both signs.)\n\n",
    );
    // Heat maps: the slower link's settling time where it recovered; grey where it fell.
    for v in [&base, &fuzzy] {
        let Some(g) = grid.get(v.as_str()) else {
            continue;
        };
        // Every grid position is a point, so that one missing in this variant shows as failed.
        let points: Vec<(f64, f64, Option<f64>)> = ys
            .iter()
            .flat_map(|&b| {
                xs.iter()
                    .map(move |&a| (unkey(a), unkey(b), g.get(&(a, b)).and_then(|r| settle(r))))
            })
            .collect();
        let h = Heatmap::from_points(
            &format!("{}: {v}, settling time (grey: fell)", e.name),
            "θ1(0) [deg]",
            "θ2(0) [deg]",
            "max(Ts θ1, Ts θ2) [s], 1° band",
            &points,
            Palette::Viridis,
        );
        md.push_str(&save(ctx, &h, &format!("{}_{v}", e.name)));
    }
    // Where one recovers and the other does not.
    let (gb, gf) = (grid.get(base.as_str()), grid.get(fuzzy.as_str()));
    if let (Some(gb), Some(gf)) = (gb, gf) {
        let (mut only_f, mut only_b) = (0, 0);
        let mut compare = |a: i64, b: i64| -> Option<f64> {
            let rb = recovered(gb.get(&(a, b))?)?;
            let rf = recovered(gf.get(&(a, b))?)?;
            Some(match (rf, rb) {
                (true, false) => {
                    only_f += 1;
                    1.0
                }
                (false, true) => {
                    only_b += 1;
                    -1.0
                }
                _ => 0.0,
            })
        };
        let mut points: Vec<(f64, f64, Option<f64>)> = Vec::new();
        for &b in &ys {
            for &a in &xs {
                points.push((unkey(a), unkey(b), compare(a, b)));
            }
        }
        let _ = writeln!(
            md,
            "{fuzzy} recovers and {base} does not at **{only_f}** grid points; {base} recovers \
             and {fuzzy} does not at **{only_b}** (red: only {fuzzy}, blue: only {base}, white: \
             both or neither).\n"
        );
        let mut h = Heatmap::from_points(
            &format!("{}: {fuzzy} vs {base}", e.name),
            "θ1(0) [deg]",
            "θ2(0) [deg]",
            &format!("+1 only {fuzzy}, −1 only {base}"),
            &points,
            Palette::Diverging,
        );
        h.symmetric = true;
        md.push_str(&save(ctx, &h, &format!("{}_difference", e.name)));
    }
    ctx.sections.push((
        title,
        if failed > 0 {
            SectionStatus::Partial(vec![format!("{failed} runs failed")])
        } else {
            SectionStatus::Complete
        },
    ));
}

/// Nominal plant values of the mismatch study (examples/common/robustness_plant.dipc).
const NOMINAL: [(&str, f64); 4] = [
    ("plant.m1", 0.5),
    ("plant.m2", 0.3),
    ("plant.L1", 0.3),
    ("plant.L2", 0.2),
];

fn mismatch(ctx: &mut Ctx, md: &mut String, e: &Experiment) {
    let title = format!("Model mismatch: {}", e.name);
    let _ = writeln!(md, "### {title}\n");
    let Some((base, fuzzy)) = pair(e) else {
        ctx.sections.push((
            title,
            SectionStatus::Partial(vec!["no controller pair".into()]),
        ));
        return;
    };
    // family ("m1", "L1+L2", …) → scale (×1000) → variant → run
    type Cells<'a> = BTreeMap<i64, BTreeMap<&'a str, &'a RunRecord>>;
    let mut fams: BTreeMap<String, Cells<'_>> = BTreeMap::new();
    let mut nominal: Vec<&RunRecord> = Vec::new();
    for r in &e.runs {
        let Some(v) = r.labels.get("variant") else {
            continue;
        };
        let mut moved = Vec::new();
        for (k, nom) in NOMINAL {
            let Some(x) = r.labels.get(k).and_then(|s| label_number(s)) else {
                continue;
            };
            let s = x / nom;
            if (s - 1.0).abs() > 1e-9 {
                moved.push((k.trim_start_matches("plant."), s));
            }
        }
        if moved.is_empty() {
            nominal.push(r);
            continue;
        }
        let fam = moved.iter().map(|m| m.0).collect::<Vec<_>>().join("+");
        let s = (moved[0].1 * 1000.0).round() as i64;
        fams.entry(fam)
            .or_default()
            .entry(s)
            .or_default()
            .insert(v.as_str(), r);
    }
    for fam in fams.values_mut() {
        for r in &nominal {
            if let Some(v) = r.labels.get("variant") {
                fam.entry(1000).or_default().insert(v.as_str(), r);
            }
        }
    }
    let _ = writeln!(
        md,
        "{} runs from θ1(0) = θ2(0) = π/6; the controllers' design model stays nominal. Per \
         family the scale of the plant parameter(s), then for each controller: recovered (✓/✗), \
         the slower link's settling time (1° band) and the RMSE of θ1 over the run.\n",
        e.runs.len()
    );
    md.push_str("| family | scales where ");
    let _ = writeln!(
        md,
        "{base} recovers | scales where {fuzzy} recovers |\n|---|---|---|"
    );
    let range = |cells: &Cells<'_>, v: &str| -> String {
        let ok: Vec<f64> = cells
            .iter()
            .filter(|(_, m)| m.get(v).and_then(|r| recovered(r)) == Some(true))
            .map(|(s, _)| *s as f64 / 1000.0)
            .collect();
        match (ok.first(), ok.last()) {
            (Some(a), Some(b)) if ok.len() == cells.len() => format!("all ({a}–{b})"),
            (Some(_), Some(_)) => ok.iter().map(|x| fmt(*x)).collect::<Vec<_>>().join(", "),
            _ => "none".into(),
        }
    };
    for (fam, cells) in &fams {
        let _ = writeln!(
            md,
            "| {fam} | {} | {} |",
            range(cells, &base),
            range(cells, &fuzzy)
        );
    }
    md.push('\n');
    let cell = |r: Option<&&RunRecord>| -> String {
        let Some(r) = r else {
            return "— | — | —".into();
        };
        match recovered(r) {
            None => "failed | — | —".into(),
            Some(rec) => format!(
                "{} | {} | {}",
                if rec { "✓" } else { "✗" },
                settle(r).map_or("—".into(), |x| format!("{x:.2} s")),
                r.metric("rmse_theta1")
                    .filter(|_| rec)
                    .map_or("—".into(), |x| format!("{x:.4}")),
            ),
        }
    };
    for (fam, cells) in &fams {
        let _ = writeln!(
            md,
            "**{fam}**\n\n| scale | {base} | Ts | RMSE θ1 [rad] | {fuzzy} | Ts | RMSE θ1 [rad] |\n|---|---|---|---|---|---|---|"
        );
        for (s, m) in cells {
            let _ = writeln!(
                md,
                "| {} | {} | {} |",
                fmt(*s as f64 / 1000.0),
                cell(m.get(base.as_str())),
                cell(m.get(fuzzy.as_str()))
            );
        }
        md.push('\n');
    }
    ctx.sections.push((title, SectionStatus::Complete));
}

fn noise_levels(ctx: &mut Ctx, md: &mut String, exps: &[&Experiment]) {
    let title = "Noise level".to_string();
    let _ = writeln!(md, "### {title}\n");
    let mut levels: Vec<(f64, &Experiment)> = exps
        .iter()
        .filter_map(|e| Some((label_number(e.name.strip_prefix(NOISE_PREFIX)?)?, *e)))
        .collect();
    levels.sort_by(|a, b| a.0.total_cmp(&b.0));
    md.push_str(
        "One experiment per SNR (noise on the three position measurements relative to a signal \
         power of 0.01), each over its seeds; \"recovered\" counts the seeds that recovered, \
         \"fell\" those where θ1 passed 90° (the others stayed up but outside the band); the two controllers of a seed see the same noise, \
         so the differences are paired: mean of (fuzzy − baseline) over the seeds where both \
         recovered, ± the half-width of its 95 % t interval. A difference whose interval excludes \
         0 is marked **bold**.\n\n",
    );
    let Some((base, fuzzy)) = levels.first().and_then(|(_, e)| pair(e)) else {
        ctx.sections.push((
            title,
            SectionStatus::Partial(vec!["no controller pair".into()]),
        ));
        return;
    };
    let _ = writeln!(
        md,
        "| SNR [dB] | seeds | {base} recovered | {fuzzy} recovered | Ts {base} [s] | Ts {fuzzy} [s] | ΔTs [s] | RMSE θ1 {base} | RMSE θ1 {fuzzy} | ΔRMSE θ1 |\n|---|---|---|---|---|---|---|---|---|---|"
    );
    let ci = |xs: &[f64]| -> String {
        match stats::mean_ci95(xs) {
            Some(i) if i.half_width.is_finite() => format!("{:.4} ± {:.4}", i.mean, i.half_width),
            Some(i) => format!("{:.4}", i.mean),
            None => "—".into(),
        }
    };
    let diff = |xs: &[f64]| -> String {
        match stats::mean_ci95(xs) {
            Some(i) if i.half_width.is_finite() => {
                let s = format!("{:+.4} ± {:.4}", i.mean, i.half_width);
                if i.lo() > 0.0 || i.hi() < 0.0 {
                    format!("**{s}**")
                } else {
                    s
                }
            }
            Some(i) => format!("{:+.4}", i.mean),
            None => "—".into(),
        }
    };
    for (snr, e) in &levels {
        let seed_of = |r: &RunRecord| r.labels.get("seed").cloned();
        let b: BTreeMap<String, &RunRecord> = runs_of(e, &base)
            .filter_map(|r| Some((seed_of(r)?, r)))
            .collect();
        let f: BTreeMap<String, &RunRecord> = runs_of(e, &fuzzy)
            .filter_map(|r| Some((seed_of(r)?, r)))
            .collect();
        // Not recovered is either fell (a link passed 90°) or did not settle into the band.
        let frac = |m: &BTreeMap<String, &RunRecord>| {
            let rec = m.values().filter(|r| recovered(r) == Some(true)).count();
            let fell = m
                .values()
                .filter(|r| r.metric("fell_at").is_some_and(f64::is_finite))
                .count();
            format!("{rec}/{} ({fell} fell)", m.len())
        };
        let vals = |m: &BTreeMap<String, &RunRecord>, name: &str| -> Vec<f64> {
            m.values()
                .filter(|r| recovered(r) == Some(true))
                .filter_map(|r| r.metric(name))
                .collect()
        };
        let paired = |name: &str| -> Vec<f64> {
            b.iter()
                .filter_map(|(s, rb)| {
                    let rf = f.get(s)?;
                    if recovered(rb) != Some(true) || recovered(rf) != Some(true) {
                        return None;
                    }
                    let d = rf.metric(name)? - rb.metric(name)?;
                    d.is_finite().then_some(d)
                })
                .collect()
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            fmt(*snr),
            b.len().max(f.len()),
            frac(&b),
            frac(&f),
            ci(&vals(&b, "ts_theta1")),
            ci(&vals(&f, "ts_theta1")),
            diff(&paired("ts_theta1")),
            ci(&vals(&b, "rmse_theta1")),
            ci(&vals(&f, "rmse_theta1")),
            diff(&paired("rmse_theta1")),
        );
    }
    md.push_str("\n(Ts: settling time of θ1 to a 1° band; RMSE of θ1 in rad over the 15 s.)\n\n");
    ctx.sections.push((title, SectionStatus::Complete));
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;
    use std::path::Path;

    fn write(dir: &Path, plan: &str, runs: Vec<serde_json::Value>) {
        let names = [
            "recovered",
            "fell_at",
            "ts_theta1",
            "ts_theta2",
            "rmse_theta1",
        ];
        let v = json!({"plan": plan, "runner_version": "0.1.0", "metrics": names,
                       "runs": runs, "expectations": [], "success": true});
        std::fs::write(dir.join(format!("{plan}.metrics.json")), v.to_string()).unwrap();
    }

    fn run(
        name: String,
        labels: serde_json::Value,
        rec: bool,
        ts: f64,
        rmse: f64,
    ) -> serde_json::Value {
        json!({"name": name, "labels": labels, "status": "ok", "error": null, "mcap": null,
               "metric_errors": {},
               "metrics": {"recovered": if rec { 1.0 } else { 0.0 },
                           "fell_at": if rec { json!("inf") } else { json!(0.2) },
                           "ts_theta1": ts, "ts_theta2": ts + 0.5, "rmse_theta1": rmse}})
    }

    #[test]
    fn roa_mismatch_and_noise_sections_come_from_the_runs() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        // ROA on a 5 × 5 grid: LQR recovers the inner 3 × 3 square, FLQR the inner columns.
        let mut runs = Vec::new();
        for v in ["LQR", "FLQR"] {
            for a in [-6i32, -3, 0, 3, 6] {
                for b in [-6i32, -3, 0, 3, 6] {
                    let rec = if v == "LQR" {
                        a.abs() <= 3 && b.abs() <= 3
                    } else {
                        a.abs() <= 3
                    };
                    runs.push(run(
                        format!("{v}#{a},{b}"),
                        json!({"variant": v, "plant.theta1_start": format!("{a}deg"),
                               "plant.theta2_start": format!("{b}deg")}),
                        rec,
                        2.0,
                        0.1,
                    ));
                }
            }
        }
        write(d, "robustness_roa", runs);
        // Mismatch: m1 scaled 0.9, 1, 1.1; LQR falls at 0.9.
        let mut runs = Vec::new();
        for v in ["LQR", "FLQR"] {
            for m1 in ["0.45", "0.5", "0.55"] {
                runs.push(run(
                    format!("{v}#{m1}"),
                    json!({"variant": v, "plant.m1": format!("{m1}kg"), "plant.m2": "0.3kg",
                           "plant.L1": "0.3m", "plant.L2": "0.2m"}),
                    !(v == "LQR" && m1 == "0.45"),
                    5.0,
                    0.12,
                ));
            }
        }
        write(d, "robustness_mismatch", runs);
        // Noise at 40 dB: 5 seeds, FLQG settles 0.2 s sooner on every seed (paired).
        let mut runs = Vec::new();
        for s in 1..=5 {
            let ts = 5.0 + 0.1 * (s % 3) as f64;
            let labels = |v: &str| json!({"variant": v, "seed": s.to_string()});
            runs.push(run(format!("LQG#seed{s}"), labels("LQG"), true, ts, 0.12));
            runs.push(run(
                format!("FLQG#seed{s}"),
                labels("FLQG"),
                s != 5,
                ts - 0.2,
                0.11,
            ));
        }
        write(d, "robustness_noise_snr40", runs);

        let summary = crate::generate(d).unwrap();
        let md = std::fs::read_to_string(&summary.report).unwrap();
        assert!(
            md.contains("| LQR | 9 of 25 | 36.0 % | 3° | 3° | 3° |"),
            "{md}"
        );
        assert!(
            md.contains("| FLQR | 15 of 25 | 60.0 % | 3° | 3° | 6° |"),
            "{md}"
        );
        assert!(md.contains("FLQR recovers and LQR does not at **6** grid points; LQR recovers and FLQR does not at **0**"));
        for f in [
            "robustness_roa_LQR",
            "robustness_roa_FLQR",
            "robustness_roa_difference",
        ] {
            assert!(d.join(format!("figures/{f}.png")).is_file(), "{f}");
        }
        assert!(md.contains("| m1 | 1, 1.1 | all (0.9–1.1) |"), "{md}");
        // FLQG recovered on 4 seeds, 1 fell; the paired ΔTs is exactly −0.2 on those 4.
        assert!(
            md.contains("| 40 | 5 | 5/5 (0 fell) | 4/5 (1 fell) |"),
            "{md}"
        );
        assert!(md.contains("**-0.2000 ± 0.0000**"), "{md}");
        // The robustness experiments are not listed again under "Other experiments".
        assert!(!md.contains("### `robustness_roa`"), "{md}");
    }

    #[test]
    fn labels_read_as_their_leading_number() {
        assert_eq!(label_number("-57deg"), Some(-57.0));
        assert_eq!(label_number("0.35kg"), Some(0.35));
        assert_eq!(label_number("60"), Some(60.0));
        assert_eq!(label_number("deg"), None);
    }

    #[test]
    fn the_radius_is_the_largest_fully_recovered_half_width() {
        let t = Some(true);
        let f = Some(false);
        // recovered on [-6, 6], then only +9: the radius is 6
        let line = [
            (-9.0, f),
            (-6.0, t),
            (-3.0, t),
            (0.0, t),
            (3.0, t),
            (6.0, t),
            (9.0, t),
        ];
        assert_eq!(radius(&line), Some(6.0));
        assert_eq!(radius(&[(0.0, f), (3.0, t)]), None);
        assert_eq!(radius(&[(0.0, t), (3.0, None), (-3.0, t)]), Some(0.0));
    }
}
