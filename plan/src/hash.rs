//! The content hash of a resolved plan: what identifies "the same experiment" across machines, so
//! that shards run on different nodes (with the FMUs at different absolute paths) can be checked
//! to belong together before their results are merged (`dipc merge`, `dipc run --resume`).
//!
//! The hash covers the plan's JSON with two changes: each instance's FMU path is replaced by a
//! digest of the FMU archive's content (the caller supplies it — the runner hashes the `.fmu`
//! file with SHA-256 — because the plan crate does not open archives), and `source` (the script's
//! path and text) is dropped: a script moved or reformatted resolves to the same plan. Everything
//! that decides a run's trajectory stays in: parameters, connections, stimuli with their seeds,
//! events, the grid, logging, metrics, expectations and the whole run list (names, overrides,
//! seed offsets, labels).

use sha2::Digest;

use crate::Plan;

/// `sha256:<hex>` over the plan with FMU paths replaced by `fmu_digest(path)` and without its
/// source. Same plan and same FMU contents → same hash, wherever the files are.
pub fn content_hash(plan: &Plan, fmu_digest: impl Fn(&str) -> String) -> String {
    let mut p = plan.clone();
    p.source = None;
    for inst in &mut p.instances {
        inst.fmu = format!("fmu-content:{}", fmu_digest(&inst.fmu));
    }
    let json = serde_json::to_string(&p).expect("plan serializes");
    let digest = sha2::Sha256::digest(json.as_bytes());
    let mut hex = String::with_capacity(7 + 64);
    hex.push_str("sha256:");
    for b in digest {
        hex.push_str(&format!("{b:02x}"));
    }
    hex
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plan read from JSON (so that fields added later with defaults do not break the test).
    fn plan(fmu: &str, source: Option<&str>, seed_offset: u64) -> Plan {
        let source = match source {
            Some(p) => serde_json::json!({"path": p, "text": "// script"}),
            None => serde_json::Value::Null,
        };
        let v = serde_json::json!({
            "version": crate::PLAN_VERSION, "name": "t", "source": source,
            "instances": [{"name": "plant", "fmu": fmu}],
            "parameters": [], "connections": [], "stimuli": [], "events": [],
            "simulation": {"start": 0.0, "stop": 1.0, "step": 0.001, "algorithm": "gauss_seidel"},
            "logging": {"file": "{run}.mcap", "variables": [], "decimation": 1},
            "metrics": [], "expectations": [],
            "runs": [{"name": "main", "overrides": [], "seed_offset": seed_offset, "labels": {}}]
        });
        serde_json::from_value(v).expect("a valid plan")
    }

    #[test]
    fn the_hash_ignores_fmu_paths_and_the_script_but_not_fmu_contents_or_runs() {
        let digest = |_: &str| "aa".to_string();
        let here = content_hash(
            &plan("/home/me/DipcPlant.fmu", Some("/home/me/x.dipc"), 0),
            digest,
        );
        let there = content_hash(&plan("/scratch/n7/DipcPlant.fmu", None, 0), digest);
        assert_eq!(here, there);
        assert!(
            here.starts_with("sha256:") && here.len() == 7 + 64,
            "{here}"
        );
        let other_fmu = content_hash(&plan("/home/me/DipcPlant.fmu", None, 0), |_| "bb".into());
        assert_ne!(here, other_fmu);
        let other_seed = content_hash(&plan("/home/me/DipcPlant.fmu", None, 1), digest);
        assert_ne!(here, other_seed);
    }
}
