//! Deterministic shards of a plan's run list, and putting shard results back together.
//!
//! Shard `K/N` holds the runs whose plan index `i` has `i % N == K` (round robin). Round robin
//! rather than contiguous blocks because a sweep's cost is not uniform along its run list: the
//! runs of one region of a grid (large initial angles that fall over early, or a slow controller
//! variant) sit next to each other, so contiguous blocks would give one shard all the slow runs;
//! interleaving spreads every region over all shards. Both are equally deterministic, and every
//! run keeps its name, labels and seed offset, so what it computes does not depend on its shard.
//!
//! [`merge`] rebuilds the unsharded results from shard results: runs back in plan order (run `i`
//! is the `i / N`-th run of shard `i % N`), expectations ordered by (expectation, run) as the
//! runner writes them, `success` recomputed. A per-run expectation's result is kept as its shard
//! wrote it; an aggregate one (`mean(m) < 3 s`, [`crate::expect`]) is evaluated again on the
//! merged runs, since the seeds of one group may be split over shards: each shard's result of it
//! carries the definition (function, bound, its runs of the group), so merge needs no plan. It refuses shards of different plans (content hash),
//! a missing or doubled shard, a shard with the wrong number of runs and a run present twice.

use std::collections::BTreeMap;

use crate::results::{ExpectationResult, Results, RunResult, ShardInfo};

/// `K/N`: the K-th (0-based) of N slices of the run list.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;

    /// `K/N` with 0 ≤ K < N.
    fn from_str(s: &str) -> Result<Shard, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("`{s}` is not a shard: expected K/N, e.g. 0/4"))?;
        let parse = |x: &str, what: &str| {
            x.trim()
                .parse::<usize>()
                .map_err(|_| format!("`{s}`: the {what} `{x}` is not a non-negative integer"))
        };
        let (index, count) = (parse(k, "shard index")?, parse(n, "shard count")?);
        if count == 0 {
            return Err(format!("`{s}`: the shard count must be at least 1"));
        }
        if index >= count {
            return Err(format!(
                "`{s}`: the shard index must be below the count (0 ≤ K < N)"
            ));
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// The whole plan as one shard.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Whether the run at plan index `i` belongs to this shard.
    pub fn contains(self, i: usize) -> bool {
        i % self.count == self.index
    }

    /// The plan indices of this shard's runs among `total`, ascending.
    pub fn run_indices(self, total: usize) -> impl Iterator<Item = usize> {
        (self.index..total).step_by(self.count)
    }

    /// How many of `total` runs this shard holds.
    pub fn len(self, total: usize) -> usize {
        total.saturating_sub(self.index).div_ceil(self.count)
    }

    /// Whether this shard holds none of `total` runs (more shards than runs).
    pub fn is_empty(self, total: usize) -> bool {
        self.len(total) == 0
    }

    /// The `shard` field of a results file.
    pub fn info(self, plan_runs: usize) -> ShardInfo {
        ShardInfo {
            count: self.count,
            index: self.index,
            plan_runs,
        }
    }
}

/// Why shard results cannot be merged; every message names the files involved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MergeError {
    #[error("nothing to merge")]
    Empty,
    #[error("`{file}` has no plan hash (written by an older dipc); rerun it with this one")]
    NoHash { file: String },
    #[error("`{a}` and `{b}` are results of different plans ({what})")]
    DifferentPlans { a: String, b: String, what: String },
    #[error("shard {index}/{count} is in both `{a}` and `{b}`")]
    DuplicateShard {
        index: usize,
        count: usize,
        a: String,
        b: String,
    },
    #[error("shard(s) {} of {count} missing (given: {})", missing.join(", "), given.join(", "))]
    MissingShards {
        count: usize,
        missing: Vec<String>,
        given: Vec<String>,
    },
    #[error(
        "`{file}` holds {found} runs, but shard {index}/{count} of a {plan_runs}-run plan has \
         {expected} (an unfinished shard?)"
    )]
    WrongRunCount {
        file: String,
        index: usize,
        count: usize,
        plan_runs: usize,
        found: usize,
        expected: usize,
    },
    #[error("run `{run}` is present twice: in `{a}` and in `{b}`")]
    DuplicateRun { run: String, a: String, b: String },
    #[error("`{file}`: expectation {expectation} names run `{run}`, which no shard holds")]
    UnknownRun {
        file: String,
        expectation: usize,
        run: String,
    },
}

/// Merge shard results (`(file name for messages, results)`, in any order) into the results of
/// the whole plan, as the unsharded `dipc run` writes them (its `shard` is `None`). A file without
/// a `shard` counts as shard 0/1. MCAP paths are kept as they are (the caller relocates them).
pub fn merge(files: Vec<(String, Results)>) -> Result<Results, MergeError> {
    let first = files.first().ok_or(MergeError::Empty)?;
    let (file0, r0) = (first.0.clone(), first.1.clone());
    let info_of = |r: &Results| {
        r.shard.unwrap_or(ShardInfo {
            count: 1,
            index: 0,
            plan_runs: r.runs.len(),
        })
    };
    let info0 = info_of(&r0);
    let mut by_index: BTreeMap<usize, (String, Results)> = BTreeMap::new();
    for (file, r) in files {
        if r.plan_hash.is_empty() {
            return Err(MergeError::NoHash { file });
        }
        let info = info_of(&r);
        let differ = |what: String| MergeError::DifferentPlans {
            a: file0.clone(),
            b: file.clone(),
            what,
        };
        if r.plan_hash != r0.plan_hash {
            return Err(differ(format!(
                "plan hashes {} and {}",
                r0.plan_hash, r.plan_hash
            )));
        }
        if r.plan != r0.plan || r.metrics != r0.metrics {
            return Err(differ("plan names or metric lists differ".into()));
        }
        if r.runner_version != r0.runner_version {
            return Err(differ(format!(
                "written by dipc {} and {}: rerun with one version",
                r0.runner_version, r.runner_version
            )));
        }
        if info.count != info0.count || info.plan_runs != info0.plan_runs {
            return Err(differ(format!(
                "split into {} and {} shards",
                info0.count, info.count
            )));
        }
        let expected = Shard {
            index: info.index,
            count: info.count,
        }
        .len(info.plan_runs);
        if r.runs.len() != expected {
            return Err(MergeError::WrongRunCount {
                file,
                index: info.index,
                count: info.count,
                plan_runs: info.plan_runs,
                found: r.runs.len(),
                expected,
            });
        }
        if let Some((a, _)) = by_index.get(&info.index) {
            return Err(MergeError::DuplicateShard {
                index: info.index,
                count: info.count,
                a: a.clone(),
                b: file,
            });
        }
        by_index.insert(info.index, (file, r));
    }
    let missing: Vec<String> = (0..info0.count)
        .filter(|k| !by_index.contains_key(k))
        .map(|k| format!("{k}/{}", info0.count))
        .collect();
    if !missing.is_empty() {
        return Err(MergeError::MissingShards {
            count: info0.count,
            missing,
            given: by_index.values().map(|(f, _)| f.clone()).collect(),
        });
    }
    // Runs back in plan order; names must be unique over all shards.
    let mut owner: BTreeMap<String, (String, usize)> = BTreeMap::new();
    let mut runs = Vec::with_capacity(info0.plan_runs);
    for i in 0..info0.plan_runs {
        let (file, r) = &by_index[&(i % info0.count)];
        let run = r.runs[i / info0.count].clone();
        if let Some((a, _)) = owner.get(&run.name) {
            return Err(MergeError::DuplicateRun {
                run: run.name,
                a: a.clone(),
                b: file.clone(),
            });
        }
        owner.insert(run.name.clone(), (file.clone(), i));
        runs.push(run);
    }
    let mut expectations = Vec::new();
    // Aggregates by (expectation, group): each shard's result covers only its own runs of the
    // group, so they are evaluated again on the group's runs from every shard.
    let mut aggregates: BTreeMap<(usize, String), (ExpectationResult, Vec<String>)> =
        BTreeMap::new();
    for (file, r) in by_index.values() {
        for e in &r.expectations {
            let names: Vec<&String> = match &e.aggregate {
                Some(over) => over.runs.iter().collect(),
                None => vec![&e.run],
            };
            if let Some(run) = names.iter().find(|n| !owner.contains_key(n.as_str())) {
                return Err(MergeError::UnknownRun {
                    file: file.clone(),
                    expectation: e.expectation,
                    run: run.to_string(),
                });
            }
            match &e.aggregate {
                None => expectations.push((e.expectation, owner[&e.run].1, e.clone())),
                Some(over) => {
                    let entry = aggregates
                        .entry((e.expectation, e.run.clone()))
                        .or_insert_with(|| (e.clone(), Vec::new()));
                    entry.1.extend(over.runs.iter().cloned());
                }
            }
        }
    }
    for ((index, group), (first, mut names)) in aggregates {
        names.sort_by_key(|n| owner[n].1);
        names.dedup();
        let members: Vec<&RunResult> = names.iter().map(|n| &runs[owner[n].1]).collect();
        let mut over = first.aggregate.expect("an aggregate's result");
        over.runs = names.clone();
        let at = names.first().map_or(0, |n| owner[n].1);
        let merged =
            crate::expect::over_group(index, &first.metric, first.text, group, over, &members);
        expectations.push((index, at, merged));
    }
    expectations.sort_by_key(|(e, i, _)| (*e, *i));
    let expectations: Vec<_> = expectations.into_iter().map(|(_, _, e)| e).collect();
    let success =
        runs.iter().all(|r| r.status.ran_to_its_end()) && expectations.iter().all(|e| e.holds);
    Ok(Results {
        expectations,
        metrics: r0.metrics,
        plan: r0.plan,
        plan_hash: r0.plan_hash,
        presentation: r0.presentation,
        runner_version: r0.runner_version,
        runs,
        shard: None,
        success,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::*;

    #[test]
    fn shards_parse_k_over_n_and_refuse_k_at_or_above_n() {
        assert_eq!("2/5".parse::<Shard>(), Ok(Shard { index: 2, count: 5 }));
        assert!("5/5"
            .parse::<Shard>()
            .unwrap_err()
            .contains("below the count"));
        assert!("0/0".parse::<Shard>().unwrap_err().contains("at least 1"));
        assert!("3".parse::<Shard>().unwrap_err().contains("expected K/N"));
        assert!("-1/4".parse::<Shard>().is_err());
    }

    #[test]
    fn shards_partition_the_run_list_round_robin() {
        for total in [0, 1, 7, 40, 41] {
            for count in 1..=9 {
                let mut seen = vec![0u32; total];
                for index in 0..count {
                    let s = Shard { index, count };
                    let idx: Vec<usize> = s.run_indices(total).collect();
                    assert_eq!(idx.len(), s.len(total), "{s} of {total}");
                    for i in idx {
                        assert!(s.contains(i));
                        seen[i] += 1;
                    }
                }
                assert!(seen.iter().all(|&c| c == 1), "{total} runs / {count}");
            }
        }
        let s = Shard { index: 1, count: 3 };
        assert_eq!(s.run_indices(8).collect::<Vec<_>>(), vec![1, 4, 7]);
    }

    fn run(name: &str, x: f64) -> RunResult {
        RunResult {
            error: None,
            labels: Default::default(),
            mcap: Some(format!("out/{name}.mcap")),
            metric_errors: Default::default(),
            metrics: [("m".to_string(), Some(MetricValue(x)))]
                .into_iter()
                .collect(),
            name: name.into(),
            status: RunOutcome::Ok,
            terminated: None,
        }
    }

    /// The whole plan's results: runs r0..r{n-1} with m = i, expectation 0 (m < 3) on every run,
    /// expectation 1 (m > 0) on r1 only.
    fn whole(n: usize) -> Results {
        let runs: Vec<RunResult> = (0..n).map(|i| run(&format!("r{i}"), i as f64)).collect();
        let mut expectations = vec![];
        for r in &runs {
            let x = r.metrics["m"].unwrap().0;
            expectations.push(ExpectationResult {
                actual: Some(MetricValue(x)),
                aggregate: None,
                expectation: 0,
                holds: x < 3.0,
                metric: "m".into(),
                run: r.name.clone(),
                text: "m < 3".into(),
            });
        }
        expectations.push(ExpectationResult {
            actual: Some(MetricValue(1.0)),
            aggregate: None,
            expectation: 1,
            holds: true,
            metric: "m".into(),
            run: "r1".into(),
            text: "m > 0".into(),
        });
        Results {
            expectations,
            metrics: vec!["m".into()],
            plan: "p".into(),
            plan_hash: "sha256:ab".into(),
            presentation: Default::default(),
            runner_version: "1".into(),
            success: n <= 3,
            runs,
            shard: None,
        }
    }

    /// What `dipc run --shard` writes for shard `k/count` of `whole`.
    fn slice(w: &Results, k: usize, count: usize) -> (String, Results) {
        let s = Shard { index: k, count };
        let runs: Vec<RunResult> = s
            .run_indices(w.runs.len())
            .map(|i| w.runs[i].clone())
            .collect();
        let names: Vec<&str> = runs.iter().map(|r| r.name.as_str()).collect();
        let expectations = w
            .expectations
            .iter()
            .filter(|e| names.contains(&e.run.as_str()))
            .cloned()
            .collect();
        let r = Results {
            expectations,
            runs,
            shard: Some(s.info(w.runs.len())),
            success: false,
            ..w.clone()
        };
        (format!("s{k}/p.metrics.json"), r)
    }

    #[test]
    fn merging_every_shard_in_any_order_gives_the_unsharded_results() {
        for (n, count) in [(7, 3), (5, 5), (3, 4), (6, 1)] {
            let w = whole(n);
            let mut shards: Vec<_> = (0..count).map(|k| slice(&w, k, count)).collect();
            shards.reverse();
            assert_eq!(merge(shards).unwrap(), w, "{n} runs in {count} shards");
        }
    }

    #[test]
    fn merge_refuses_a_missing_shard_naming_it_and_the_files_given() {
        let w = whole(7);
        let e = merge(vec![slice(&w, 0, 3), slice(&w, 2, 3)]).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("shard(s) 1/3 of 3 missing"), "{text}");
        assert!(
            text.contains("s0/p.metrics.json, s2/p.metrics.json"),
            "{text}"
        );
    }

    #[test]
    fn merge_refuses_shards_of_different_plans_naming_both_files() {
        let w = whole(4);
        let (f1, mut r1) = slice(&w, 1, 2);
        r1.plan_hash = "sha256:cd".into();
        let text = merge(vec![slice(&w, 0, 2), (f1, r1)])
            .unwrap_err()
            .to_string();
        assert!(
            text.contains(
                "`s0/p.metrics.json` and `s1/p.metrics.json` are results of different plans"
            ) && text.contains("sha256:ab and sha256:cd"),
            "{text}"
        );
        let text = merge(vec![slice(&w, 0, 2), slice(&w, 1, 3)])
            .unwrap_err()
            .to_string();
        assert!(text.contains("split into 2 and 3 shards"), "{text}");
    }

    #[test]
    fn merge_refuses_a_shard_given_twice_and_a_run_present_twice() {
        let w = whole(4);
        let (_, r) = slice(&w, 1, 2);
        let text = merge(vec![
            slice(&w, 0, 2),
            slice(&w, 1, 2),
            ("again.json".into(), r),
        ])
        .unwrap_err()
        .to_string();
        assert!(
            text.contains("shard 1/2 is in both `s1/p.metrics.json` and `again.json`"),
            "{text}"
        );
        let (f1, mut r1) = slice(&w, 1, 2);
        r1.runs[0].name = "r0".into();
        let text = merge(vec![slice(&w, 0, 2), (f1, r1)])
            .unwrap_err()
            .to_string();
        assert!(
            text.contains(
                "run `r0` is present twice: in `s0/p.metrics.json` and in `s1/p.metrics.json`"
            ),
            "{text}"
        );
    }

    /// Two groups (A, B) of four seeds each, with a mean and a fraction expectation, evaluated
    /// as the runner does on the whole run list and on each shard's slice.
    #[test]
    fn aggregates_are_evaluated_again_on_the_merged_runs_of_every_shard() {
        use crate::{Aggregate, CompareOp, Expectation};
        let mut runs = Vec::new();
        for g in ["A", "B"] {
            for s in 1..=4u64 {
                let mut r = run(&format!("{g}#seed{s}"), s as f64);
                r.labels.insert("seed".into(), s.to_string());
                runs.push(r);
            }
        }
        let defs: Vec<Expectation> = [(Aggregate::Mean, 2.6), (Aggregate::Fraction, 1.0)]
            .into_iter()
            .map(|(a, v)| Expectation {
                metric: "m".into(),
                op: CompareOp::Lt,
                value: v,
                runs: vec![],
                text: String::new(),
                aggregate: Some(a),
            })
            .collect();
        let mut w = whole(0);
        w.expectations = crate::expect::evaluate(&defs, &runs);
        w.runs = runs;
        w.success = false;
        // Mean of 1..4 is 2.5 in both groups: it holds only over all four seeds (shard 0/2 alone
        // has seeds 1 and 3, mean 2; shard 1/2 has 2 and 4, mean 3).
        assert_eq!(w.expectations[0].actual, Some(MetricValue(2.5)));
        let shards: Vec<_> = (0..2)
            .map(|k| {
                let (f, mut r) = slice(&w, k, 2);
                r.expectations = crate::expect::evaluate(&defs, &r.runs);
                (f, r)
            })
            .collect();
        assert_ne!(shards[1].1.expectations[0].actual, Some(MetricValue(2.5)));
        assert_eq!(merge(shards).unwrap(), w);
    }

    #[test]
    fn merge_refuses_a_shard_with_fewer_runs_than_its_slice() {
        let w = whole(7);
        let (f, mut r) = slice(&w, 0, 3);
        r.runs.pop();
        let text = merge(vec![(f, r), slice(&w, 1, 3), slice(&w, 2, 3)])
            .unwrap_err()
            .to_string();
        assert!(
            text.contains("holds 2 runs, but shard 0/3 of a 7-run plan has 3"),
            "{text}"
        );
    }
}
