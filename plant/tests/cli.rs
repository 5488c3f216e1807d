//! `plant simulate`: the JSON summary and the rejection of bad options.

use std::process::Command;

fn simulate(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_plant"))
        .arg("simulate")
        .args(args)
        .output()
        .expect("run plant")
}

#[test]
fn summary_is_the_last_line_and_csv_has_every_node() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("plant-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("run.csv");
    let out = simulate(&[
        "--elements",
        "25",
        "--duration",
        "0.01",
        "--dt",
        "1e-5",
        "--activations",
        "0,1,0,0,0,0,0,0,0,0,0,0",
        "--hill",
        "off",
        "--damping",
        "8",
        "--tip-force",
        "0,0.001",
        "--every",
        "100",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    let last = stdout.lines().last().unwrap();
    let json: serde_json::Value = serde_json::from_str(last).unwrap();
    assert_eq!(json["steps"], 1000);
    for key in ["wall_s", "steps_per_s", "energy"] {
        assert!(json[key].as_f64().unwrap() > 0.0, "{key}");
    }
    let tip: Vec<f64> = serde_json::from_value(json["tip"].clone()).unwrap();
    assert_eq!(tip.len(), 2);
    assert!(tip[1] > 0.0, "LMt and an upward force lift the tip");

    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows[0].split(',').count(), 3 + 2 * 26);
    assert_eq!(rows.len(), 1 + 11, "header and t = 0, 1e-3, …, 1e-2");
    let final_row: Vec<f64> = rows[11].split(',').map(|v| v.parse().unwrap()).collect();
    assert!((final_row[0] - 0.01).abs() < 1e-12);
    assert_eq!(&final_row[1..3], &tip[..]);
    assert_eq!(
        &final_row[final_row.len() - 2..],
        &tip[..],
        "the tip is the last node"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_options_fail_with_a_message() {
    let cases: [&[&str]; 7] = [
        &["--activations", "0,1"],
        &["--activations", "0,0,0,0,0,0,0,0,0,0,0,1.5"],
        &["--elements", "1"],
        &["--dt", "-1e-5"],
        &["--duration", "nan"],
        &["--tip-force", "1,x"],
        &["--hill", "maybe"],
    ];
    for args in cases {
        let out = simulate(args);
        assert!(!out.status.success(), "{args:?} should fail");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("error"), "{args:?}: {stderr}");
        assert!(out.stdout.is_empty(), "{args:?} printed a summary");
    }
}

#[test]
fn blow_up_names_the_time_step() {
    let out = simulate(&["--dt", "2e-3", "--activations", "1,0,0,0,0,0,0,0,0,0,0,0"]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("time step") && stderr.contains("too large"),
        "{stderr}"
    );
}

/// A blow-up at a time step well below the stable estimate blames the load, not the step.
#[test]
fn blow_up_under_an_absurd_load_names_the_load() {
    let out = simulate(&["--duration", "0.05", "--tip-force", "1e9,0"]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("below the estimated stable") && stderr.contains("load"),
        "{stderr}"
    );
    assert!(!stderr.contains("too large"), "{stderr}");
}
