//! The blocks of docs/reproduction.md, from the paper experiments' metrics and the paper's
//! numbers (`docs/paper/paper_numbers.json`, as the report reads them).

use super::*;
use dipc_report::{HGO_SCAN, IDEAL, MONTE_CARLO, REALISTIC};

/// The 12 metrics of Tables 2 and 3: (metric, "Ts θ1", unit).
fn table_metrics() -> Vec<(String, String, &'static str)> {
    KINDS
        .iter()
        .flat_map(|(kind, name, _)| {
            JOINTS.iter().map(move |(var, sym, ju)| {
                (
                    format!("{kind}_{var}"),
                    format!("{name} {sym}"),
                    cells::unit(kind, ju),
                )
            })
        })
        .collect()
}

fn ours_text(e: &Experiment, run: &str, metric: &str) -> String {
    match cells::ours(Some(e), run, metric) {
        cells::Ours::Value(v) => num(v),
        other => other.text(),
    }
}

/// Table 2's cells: ours and the paper's for both controllers, and their ratios.
pub fn ideal(ex: &Experiments) -> Result<String> {
    let e = experiment(ex, IDEAL)?;
    let t = dipc_report::paper::load()?.tables["table2"].clone();
    let (b, p) = (t.baseline.as_str(), t.proposed.as_str());
    let mut md = format!(
        "| index | unit | {b} ours | {p} ours | {b} paper | {p} paper | {b} ours / paper | {p} ours / paper |\n\
         |---|---|---:|---:|---:|---:|---:|---:|\n"
    );
    for (m, name, unit) in table_metrics() {
        let ratio = |c: &str| match (cells::ours(Some(e), c, &m).value(), t.value(c, &m)) {
            (o, Some(pv)) if o.is_finite() && pv != 0.0 => format!("{}×", num(o / pv)),
            _ => "—".into(),
        };
        let paper = |c: &str| t.value(c, &m).map_or("—".into(), cells::paper_fmt);
        let _ = writeln!(
            md,
            "| {name} | {unit} | {} | {} | {} | {} | {} | {} |",
            ours_text(e, b, &m),
            ours_text(e, p, &m),
            paper(b),
            paper(p),
            ratio(b),
            ratio(p)
        );
    }
    Ok(md)
}

/// ERRATA 8: θ1's settling time with L2 = 0.3 m in plant and design model, and whether LQR
/// with the design model at 0.2 m fell over.
pub fn l2(ex: &Experiments) -> Result<String> {
    let e = experiment(ex, L2_EXPERIMENT)?;
    let mismatched = match e.run("LQR_design_L2_02").and_then(cells::fell_over) {
        Some(true) => "falls over (PO of θ1 or θ2 ≥ π/2 rad)",
        Some(false) => "does not fall over",
        None => "did not run",
    };
    Ok(format!(
        "`examples/section4_L2.dipc`: with L2 = 0.3 m in plant and design model θ1 settles in \
         {} s (LQR) and {} s (FLQR); with the plant at 0.3 m and the design model at 0.2 m, \
         LQR {mismatched}.\n",
        ours_text(e, "LQR", "ts_theta1"),
        ours_text(e, "FLQR", "ts_theta1"),
    ))
}

fn variant_of(r: &RunRecord) -> &str {
    r.labels
        .get("variant")
        .map(String::as_str)
        .unwrap_or_else(|| r.name.split('#').next().unwrap_or(&r.name))
}

/// The report's Monte Carlo pairing: per metric, proposed − baseline over the seeds where both
/// values are finite, its 95 % interval and the verdict; then the counts the report states,
/// the single realization's, and the range of θ1's settling time over every run.
pub fn monte_carlo(ex: &Experiments) -> Result<String> {
    let e = experiment(ex, MONTE_CARLO)?;
    let t = dipc_report::paper::load()?.tables["table3"].clone();
    let (b, p) = (t.baseline.as_str(), t.proposed.as_str());
    let by_seed = |v: &str, m: &str| -> BTreeMap<String, f64> {
        e.runs
            .iter()
            .filter(|r| variant_of(r) == v)
            .filter_map(|r| Some((r.labels.get("seed")?.clone(), r.metric(m)?)))
            .filter(|(_, x)| x.is_finite())
            .collect()
    };
    let mut md = format!(
        "| metric | unit | {p} − {b} paired mean ± 95 % (pairs) | verdict |\n|---|---|---:|---|\n"
    );
    let (mut lower, mut higher, mut neither, mut claims, mut confirmed) = (0, 0, 0, 0, 0);
    let units: BTreeMap<String, &str> = table_metrics()
        .into_iter()
        .map(|(m, _, u)| (m, u))
        .collect();
    for m in e.metric_names_or_keys() {
        let (mb, mp) = (by_seed(b, &m), by_seed(p, &m));
        let diffs: Vec<f64> = mp
            .iter()
            .filter_map(|(s, x)| Some(x - mb.get(s)?))
            .collect();
        let iv = stats::mean_ci95(&diffs).filter(|i| i.half_width.is_finite());
        let verdict = match iv {
            Some(i) if i.hi() < 0.0 => {
                lower += 1;
                format!("{p} lower")
            }
            Some(i) if i.lo() > 0.0 => {
                higher += 1;
                format!("{p} higher")
            }
            Some(_) => {
                neither += 1;
                "no significant difference".into()
            }
            None => "not enough pairs".into(),
        };
        let paper_lower = match (t.value(p, &m), t.value(b, &m)) {
            (Some(pp), Some(pb)) => cells::compare(pp, pb) == Some(Cmp::Better),
            _ => false,
        };
        claims += paper_lower as usize;
        confirmed += (paper_lower && iv.is_some_and(|i| i.hi() < 0.0)) as usize;
        let _ = writeln!(
            md,
            "| `{m}` | {} | {} | {verdict} |",
            units.get(&m).copied().unwrap_or("—"),
            cells::interval_text(stats::mean_ci95(&diffs)),
        );
    }
    let seeds: BTreeSet<&String> = e.runs.iter().filter_map(|r| r.labels.get("seed")).collect();
    let ts1 = min_max(
        e.runs
            .iter()
            .filter_map(|r| r.metric("ts_theta1"))
            .filter(|v| v.is_finite()),
    );
    let _ = writeln!(
        md,
        "\nOver {} seeds ({} runs), {p} is significantly lower in {lower} metrics, significantly \
         higher in {higher} and not distinguishable from {b} in {neither}; of the {claims} \
         metrics where the paper's {p} is lower, {confirmed} hold up beyond the seed-to-seed \
         spread. θ1 settles in {} s over all {} runs. In the single realization \
         (`{REALISTIC}`), {p} is lower than {b} in {} of 12 cells.",
        seeds.len(),
        e.runs.len(),
        ts1.map_or("—".into(), |(lo, hi)| span(lo, hi)),
        e.runs.len(),
        single_realization_lower(ex, b, p)?,
    );
    Ok(md)
}

/// Cells of Table 3 where our proposed controller is lower than our baseline (the report's
/// "lower in … in ours").
fn single_realization_lower(ex: &Experiments, b: &str, p: &str) -> Result<usize> {
    let e = experiment(ex, REALISTIC)?;
    Ok(table_metrics()
        .iter()
        .filter(|(m, _, _)| {
            let ob = cells::ours(Some(e), b, m).value();
            let op = cells::ours(Some(e), p, m).value();
            cells::compare(op, ob) == Some(Cmp::Better)
        })
        .count())
}

/// The scan's points, how many fell, θ1's settling range, and the paper's choice's rank
/// (1 + the number of strictly lower points, as the report) over the metrics.
pub fn hgo(ex: &Experiments) -> Result<String> {
    let e = experiment(ex, HGO_SCAN)?;
    let c = dipc_report::paper::load()?.constants;
    let points: Vec<((f64, f64), &RunRecord)> = e
        .runs
        .iter()
        .filter_map(|r| {
            Some((
                (
                    cells::sweep_label(r, "alpha1")?,
                    cells::sweep_label(r, "alpha2")?,
                ),
                r,
            ))
        })
        .collect();
    let fell = points
        .iter()
        .filter(|(_, r)| cells::fell_over(r) != Some(false))
        .count();
    let ts1 = min_max(
        points
            .iter()
            .filter_map(|(_, r)| r.metric("ts_theta1"))
            .filter(|v| v.is_finite()),
    );
    let ranks: Vec<usize> = e
        .metric_names_or_keys()
        .iter()
        .filter_map(|m| {
            let finite: Vec<((f64, f64), f64)> = points
                .iter()
                .filter_map(|(k, r)| r.metric(m).filter(|v| v.is_finite()).map(|v| (*k, v)))
                .collect();
            let pv = finite.iter().find(|(k, _)| *k == (c.alpha1, c.alpha2))?.1;
            Some(1 + finite.iter().filter(|(_, v)| *v < pv).count())
        })
        .collect();
    let (lo, hi) = (ranks.iter().min(), ranks.iter().max());
    Ok(format!(
        "`{HGO_SCAN}`: {} points, {fell} of them fell over or did not run; θ1 settles in {} s; \
         the paper's α1 = {}, α2 = {} ranks {} of {} over the {} metrics (rank 1: the lowest \
         value).\n",
        points.len(),
        ts1.map_or("—".into(), |(a, b)| span(a, b)),
        cells::paper_fmt(c.alpha1),
        cells::paper_fmt(c.alpha2),
        match (lo, hi) {
            (Some(a), Some(b)) if a == b => a.to_string(),
            (Some(a), Some(b)) => format!("{a}–{b}"),
            _ => "—".into(),
        },
        points.len(),
        ranks.len(),
    ))
}
