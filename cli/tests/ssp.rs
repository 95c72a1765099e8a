//! `dipc ssp` end to end on the packaged FMUs (`cargo xtask fmu` builds them into target/fmu/):
//! what SSP 1.0 cannot express is named in the warning, code pairs become Integer codes, and a
//! plan with several runs needs `--run`. tests/test_ssp.py runs the archive in fmpy and libcosim.

use std::io::Read;
use std::path::PathBuf;

fn fmu_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmu");
    assert!(
        d.join("DipcPlant.fmu").is_file(),
        "{} has no FMUs: run `cargo xtask fmu` first",
        d.display()
    );
    d.canonicalize().unwrap()
}

const SCRIPT: &str = "fmu plant = \"DipcPlant.fmu\"\nfmu ctrl = \"FlqgController.fmu\"\n\
    connect plant.theta0 -> ctrl.y_theta0 with noise std 1 mm seed 1\n\
    connect plant.theta1 -> ctrl.y_theta1\nconnect plant.theta2 -> ctrl.y_theta2\n\
    connect plant.dtheta* -> ctrl.y_dtheta* with gain 2\n\
    connect ctrl.u -> plant.u\n\
    set ctrl.law = FLQR\n\
    stimulus plant.F_dist = sine(amplitude 0.1 N, freq 2 Hz)\n\
    at 0.5 s: plant.shift_theta0 = 0.1 m\n\
    metric rms1 = rmse(plant.theta1)\n\
    simulate to 1 s step 1 ms using jacobi\n";

fn ssp(script: &str, extra: &[&str]) -> (std::process::Output, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let exp = dir.path().join("exp.dipc");
    std::fs::write(&exp, script).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dipc"))
        .arg("ssp")
        .arg(&exp)
        .arg("--out")
        .arg(dir.path().join("exp.ssp"))
        .arg("--fmu-path")
        .arg(fmu_dir())
        .args(extra)
        .output()
        .unwrap();
    (out, dir)
}

#[test]
fn every_part_ssp_cannot_express_is_named_in_the_warning() {
    let (out, _dir) = ssp(SCRIPT, &[]);
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(out.status.success(), "{err}");
    for part in [
        "the measurement noise on the connection plant.theta0 -> ctrl.y_theta0",
        "the gain 2 and offset 0 of the connection plant.dtheta1 -> ctrl.y_dtheta1",
        "the stimulus on plant.F_dist",
        "the event plant.shift_theta0 = 0.1 (SI units) at 0.5 s",
        "the metrics rms1",
        "the communication step 0.001 s",
    ] {
        assert!(err.contains(part), "missing {part:?} in:\n{err}");
    }
    assert!(!err.contains("Gauss-Seidel"), "the plan is Jacobi:\n{err}");
}

#[test]
fn a_code_pair_is_written_once_as_its_integer_code() {
    let (out, dir) = ssp(SCRIPT, &[]);
    assert!(out.status.success(), "{out:?}");
    let file = std::fs::File::open(dir.path().join("exp.ssp")).unwrap();
    let mut zip = zip::ZipArchive::new(file).unwrap();
    let mut ssd = String::new();
    zip.by_name("SystemStructure.ssd")
        .unwrap()
        .read_to_string(&mut ssd)
        .unwrap();
    let law_code = r#"<ssv:Parameter name="law_code"><ssv:Integer value="2"/></ssv:Parameter>"#;
    assert_eq!(ssd.matches(law_code).count(), 1, "{ssd}");
    assert!(!ssd.contains(r#"name="law""#), "{ssd}");
    assert!(zip.by_name("resources/FlqgController.fmu").is_ok());
}

#[test]
fn a_plan_with_several_runs_needs_run_and_names_them() {
    let script = format!("{SCRIPT}variant a {{ set ctrl.Ts = 1 ms }}\nvariant b {{ }}\n");
    let (out, _dir) = ssp(&script, &[]);
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(!out.status.success());
    assert!(
        err.contains("the plan has 2 runs; choose one with --run NAME (a, b)"),
        "{err}"
    );
    let (out, _dir) = ssp(&script, &["--run", "b"]);
    assert!(out.status.success(), "{out:?}");
    let (out, _dir) = ssp(&script, &["--run", "c"]);
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("the plan has no run `c`; its runs: a, b"),
        "{err}"
    );
}
