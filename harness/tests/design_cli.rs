//! `harness design`: the JSON interface and the rejection of nonsense.

use std::process::{Command, Output};

fn design(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_harness"))
        .arg("design")
        .args(args)
        .output()
        .expect("run harness")
}

fn last_json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(stdout.lines().last().expect("a summary line")).expect("JSON")
}

#[test]
fn reach_prints_the_documented_keys_and_writes_the_fields() {
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("design-{}.json", std::process::id()));
    let out = design(&[
        "reach",
        "--target",
        "0.10,0.12",
        "--hill",
        "off",
        "--out",
        path.to_str().unwrap(),
    ]);
    let json = last_json(&out);
    let alpha = json["alpha"].as_array().unwrap();
    assert_eq!(alpha.len(), 12);
    assert!(
        alpha
            .iter()
            .all(|a| (0.0..=1.0).contains(&a.as_f64().unwrap()))
    );
    for key in ["cost", "tip_distance", "wall_s"] {
        assert!(json[key].as_f64().unwrap() >= 0.0, "{key}");
    }
    assert!(json["iterations"].as_u64().unwrap() > 0);
    assert!(json["min_clearance"].is_null(), "a reach has no obstacle");
    assert!(json["tip_distance"].as_f64().unwrap() < 1e-3);
    let tip: Vec<f64> = serde_json::from_value(json["tip"].clone()).unwrap();
    assert!((tip[0] - 0.10).abs() < 1e-3 && (tip[1] - 0.12).abs() < 1e-3);

    let fields: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(fields["kappa"].as_array().unwrap().len(), 100);
    assert_eq!(fields["nu1"].as_array().unwrap().len(), 100);
    let x = fields["x"].as_array().unwrap();
    assert_eq!(x.len(), 101, "base and 100 free nodes");
    assert_eq!(x[0], 0.0);
    assert_eq!(fields["alpha"], json["alpha"]);
    std::fs::remove_file(&path).ok();
}

#[test]
fn an_unreachable_target_is_reported_not_an_error() {
    let json = last_json(&design(&["reach", "--target", "0.0,0.04", "--hill", "off"]));
    let d = json["tip_distance"].as_f64().unwrap();
    assert!(d > 1e-3, "the mouth is out of reach, tip distance {d}");
}

/// A target far outside the arm's reach (but within 10 L0) is designed like the mouth: the
/// best the muscles allow, every number finite, the status a success.
#[test]
fn a_far_target_is_designed_with_finite_numbers() {
    let json = last_json(&design(&["reach", "--target", "0.5,0.5", "--starts", "2"]));
    let d = json["tip_distance"].as_f64().unwrap();
    // The tip can be at most L0 = 0.2 m from the base, and the target is 0.71 m from it.
    assert!(d > 0.5 && d < 0.71, "tip distance {d}");
    assert_eq!(json["status"], "converged");
    for key in ["cost", "tip_distance", "iterations"] {
        assert!(
            json[key].as_f64().is_some_and(f64::is_finite),
            "{key}: {}",
            json[key]
        );
    }
}

#[test]
fn grasp_reports_a_clearance() {
    let json = last_json(&design(&["grasp", "--hill", "off", "--starts", "2"]));
    assert!(json["min_clearance"].as_f64().unwrap() >= -1e-6);
}

#[test]
fn nonsense_is_a_clear_error() {
    let cases: [(&[&str], &str); 7] = [
        (&["reach", "--target", "nan,0.1"], "not finite"),
        (
            &["reach", "--target=1e308,-1e308"],
            "within 2 m of the base",
        ),
        (&["grasp", "--center=1e300,0"], "within 2 m of the base"),
        (&["reach"], "--target"),
        (
            &["grasp", "--center", "0.01,0.0", "--radius", "0.02"],
            "contains the arm's base",
        ),
        (&["grasp", "--radius=-0.01"], "radius must be positive"),
        (
            &["reach", "--target", "0.1,0.1", "--starts", "0"],
            "--starts",
        ),
    ];
    for (args, needle) in cases {
        let out = design(args);
        assert!(!out.status.success(), "{args:?} should fail");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(out.stdout.is_empty());
    }
}

/// The mouth (0, 0.04) of Fig. 2a with a uniform muscle strength `--strength`: the design's
/// distance from it, m.
fn mouth_distance(hill: &str, strength: f64) -> f64 {
    let out = design(&[
        "reach",
        "--target",
        "0,0.04",
        "--hill",
        hill,
        "--strength",
        &strength.to_string(),
    ]);
    last_json(&out)["tip_distance"].as_f64().unwrap()
}

/// The strength threshold for the mouth, bisected (README and docs/MODEL.md §6.1): the table's
/// muscles stay 30.7 mm away with Hill on and 7.7 mm with Hill off; the smallest scales that
/// reach it within 1 mm are 1.348 (Hill on) and 1.050 (Hill off). Golden values of this code's
/// own designs, checked on either side of each threshold; the shipped `reach-paper.toml` uses
/// 1.5.
#[test]
fn the_mouth_needs_a_third_more_muscle_with_hill_on() {
    let far = mouth_distance("on", 1.0);
    assert!((far - 0.0307).abs() < 1e-4, "{far}");
    assert!((mouth_distance("off", 1.0) - 0.0077).abs() < 1e-4);
    assert!(mouth_distance("on", 1.34) > 1e-3);
    assert!(mouth_distance("on", 1.355) <= 1e-3);
    assert!(mouth_distance("off", 1.045) > 1e-3);
    assert!(mouth_distance("off", 1.055) <= 1e-3);
    assert!(mouth_distance("on", 1.5) < 1e-6);
}
