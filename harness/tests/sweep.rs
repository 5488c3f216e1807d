//! `harness sweep` and `harness sweep-merge` end to end: the shipped smoke sweep, its rerun,
//! its shards merged, a row against the same scenario run on its own, and bad input.

mod support;

use std::path::{Path, PathBuf};

use support::{assert_ok, harness, out_dir, run_in, scenario_file};

fn smoke() -> String {
    format!(
        "{}/../scenarios/sweep-smoke.toml",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn sweep(spec: &str, out: &Path, extra: &[&str]) {
    let mut args = vec!["sweep", spec, "--quiet", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    assert_ok(&harness(&args));
}

fn read(dir: &Path, file: &str) -> String {
    std::fs::read_to_string(dir.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// The cells of `runs.csv`, header first.
fn cells(dir: &Path) -> Vec<Vec<String>> {
    read(dir, "runs.csv")
        .lines()
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect()
}

fn column(table: &[Vec<String>], name: &str) -> usize {
    table[0]
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn the_smoke_sweep_reruns_and_merges_identically() {
    let root = out_dir("sweep-smoke");
    let (one, two) = (root.join("one"), root.join("two"));
    sweep(&smoke(), &one, &[]);
    sweep(&smoke(), &two, &["--jobs", "1"]);
    assert_eq!(
        read(&one, "runs.csv"),
        read(&two, "runs.csv"),
        "a rerun differs"
    );
    assert_eq!(read(&one, "sweep.json"), read(&two, "sweep.json"));

    let shards: Vec<PathBuf> = (1..=3).map(|k| root.join(format!("shard{k}"))).collect();
    for (k, dir) in shards.iter().enumerate() {
        sweep(&smoke(), dir, &["--shard", &format!("{}/3", k + 1)]);
    }
    let merged = root.join("merged");
    let mut args = vec!["sweep-merge", "--out", merged.to_str().unwrap()];
    // In an order of their own: the merge sorts the rows.
    for dir in [&shards[2], &shards[0], &shards[1]] {
        args.push(dir.to_str().unwrap());
    }
    assert_ok(&harness(&args));
    assert_eq!(
        read(&one, "runs.csv"),
        read(&merged, "runs.csv"),
        "merged shards differ"
    );
    assert_eq!(read(&one, "sweep.json"), read(&merged, "sweep.json"));
    assert_eq!(read(&merged, "wall.csv").lines().count(), 9);
    for figure in ["error-distribution.png", "tip-error-sensor.delay.png"] {
        assert!(merged.join(figure).is_file(), "{figure}");
    }
    // Shard 2 of 3 holds runs 1, 4 and 7.
    let runs: Vec<String> = cells(&shards[1])[1..]
        .iter()
        .map(|r| r[0].clone())
        .collect();
    assert_eq!(runs, ["1", "4", "7"]);

    let table = cells(&one);
    assert_eq!(table.len(), 9, "8 runs and a header");
    let expected = "run,case,plant.youngs_modulus,sensor.angle_noise,sensor.delay,\
                    sensor.position_noise,seed,status,success,phase1_tip_to_target,\
                    phase1_tip_to_design,phase1_error_ratio,phase1_settle_s,max_penetration,\
                    qp_failures";
    assert_eq!(table[0].join(","), expected);
    let status = column(&table, "status");
    let success = column(&table, "success");
    let tip = column(&table, "phase1_tip_to_design");
    let summary: serde_json::Value = serde_json::from_str(&read(&one, "sweep.json")).unwrap();
    let mut succeeded = 0;
    for row in &table[1..] {
        assert_eq!(row[status], "ok");
        let d: f64 = row[tip].parse().unwrap();
        assert!(d.is_finite() && d > 0.0);
        assert_eq!(
            row[success] == "true",
            d <= 0.06,
            "success is the tolerance's verdict"
        );
        succeeded += usize::from(d <= 0.06);
    }
    assert_eq!(summary["succeeded"], succeeded);
    assert_eq!(summary["runs"], 8);
    // Cases × grid, the last key fastest: run 5 is noisy, E × 0.8, a delay of 2.
    assert_eq!(table[6][..7].join(","), "5,noisy,0.8,0.00001,2,0.000001,0");
}

/// A row of the sweep is the run of its scenario on its own, in HIL: the same distance to
/// the bit.
#[test]
fn a_row_is_its_scenario_run_on_its_own() {
    let root = out_dir("sweep-row");
    sweep(&smoke(), &root.join("sweep"), &[]);
    let table = cells(&root.join("sweep"));
    let scenario = scenario_file(
        &root,
        "run5.toml",
        r#"name = "run5"
duration = 0.5
[[phases]]
start = 0.0
reach = [0.10, 0.12]
[plant]
youngs_modulus = 0.8
[sensor]
position_noise = 1e-6
angle_noise = 1e-5
delay = 2
seed = 0
"#,
    );
    let summary = run_in("hil", &scenario, &root.join("run5"));
    let phase = &summary["phases"][0];
    let row = &table[6];
    for (key, col) in [
        ("final_to_design_distance", "phase1_tip_to_design"),
        ("final_tip_distance", "phase1_tip_to_target"),
        ("error_ratio_end", "phase1_error_ratio"),
    ] {
        let from_sweep: f64 = row[column(&table, col)].parse().unwrap();
        assert_eq!(phase[key].as_f64().unwrap(), from_sweep, "{key}");
    }
    assert_eq!(
        summary["qp_failures"].as_u64().unwrap().to_string(),
        row[column(&table, "qp_failures")]
    );
    // The settling time, from the run's own time series: the first step after the last one
    // farther than the sweep's tolerance (0.06 m) from the target.
    let series = read(&root.join("run5"), "timeseries.csv");
    let steps: Vec<(f64, f64)> = series
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<f64> = l.split(',').take(3).map(|v| v.parse().unwrap()).collect();
            (c[0], (c[1] - 0.10).hypot(c[2] - 0.12))
        })
        .collect();
    let first_in = steps
        .iter()
        .rposition(|&(_, d)| d > 0.06)
        .map_or(0, |i| i + 1);
    let expected = steps
        .get(first_in)
        .map(|&(t, _)| t.to_string())
        .unwrap_or_default();
    assert_eq!(row[column(&table, "phase1_settle_s")], expected);
    assert!(!expected.is_empty(), "the tip comes within 0.06 m in 0.5 s");
}

/// A spec with `body` after a name and a one-phase scenario; the command's error text.
fn refused(body: &str, extra: &[&str]) -> String {
    let dir = out_dir("sweep-bad");
    let spec = scenario_file(
        &dir,
        "spec.toml",
        &format!(
            "name = \"bad\"\n{body}\n[scenario]\nduration = 0.01\nphases = [{{ start = 0.0, \
             reach = [0.1, 0.12] }}]\n"
        ),
    );
    let mut args = vec!["sweep", spec.to_str().unwrap(), "--quiet", "--out"];
    let out = dir.join("out");
    args.push(out.to_str().unwrap());
    args.extend_from_slice(extra);
    let done = harness(&args);
    assert!(!done.status.success(), "accepted: {body} {extra:?}");
    assert!(
        !out.join("runs.csv").exists(),
        "a refused sweep wrote its table"
    );
    String::from_utf8_lossy(&done.stderr).into_owned()
}

#[test]
fn bad_specs_are_refused_with_the_reason() {
    for (body, extra, says) in [
        ("colour = 1", &[][..], "unknown field"),
        (
            "[grid]\n\"plant.stiffness\" = [1.0]",
            &[],
            "`plant.stiffness` is not a scenario setting",
        ),
        (
            "[grid]\n\"plant\" = [1.0]",
            &[],
            "is not a number, a boolean or a word",
        ),
        (
            "[grid]\n\"sensor.delay\" = [0.5]",
            &[],
            "`sensor.delay` takes an integer",
        ),
        ("[grid]\n\"hill\" = [1]", &[], "`hill` takes a boolean"),
        ("[grid]\n\"plant.damping\" = []", &[], "has no values"),
        (
            "[grid]\n\"plant.damping\" = [100.0]",
            &[],
            "run 0: invalid scenario",
        ),
        ("tolerance = -1.0", &[], "`tolerance`"),
        ("replicates = 0", &[], "`replicates`"),
        (
            "replicates = 10000\n[grid]\n\"sensor.delay\" = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10]",
            &[],
            "more than 100000 runs",
        ),
        (
            "[monte_carlo]\ndraws = 2\nuniform = { \"plant.damping\" = [2.0, 1.0] }",
            &[],
            "low < high",
        ),
        ("[[cases]]\nname = \"a,b\"", &[], "without commas"),
        ("[grid]\n\"name\" = [\"x\"]", &[], "`name` is not a setting"),
        (
            "[monte_carlo]\ndraws = 2\nuniform = { \"plant.damping\" = [-1e308, 1e308] }",
            &[],
            "low < high",
        ),
        (
            "[grid]\n\"sensor.delay\" = [0, 1]\n\"sensor.seed\" = [0, 1]\n\"actuator.seed\" = [0, 1]\n\"plant.damping\" = [1.0, 2.0]\n\"plant.density\" = [1.0, 2.0]\n\"plant.radii\" = [1.0, 2.0]\n\"plant.youngs_modulus\" = [1.0, 2.0]\n\"plant.shear_modulus\" = [1.0, 2.0]\n\"plant.hill_width\" = [1.0, 2.0]\n\"plant.longitudinal_strength\" = [1.0, 2.0]\n\"plant.transverse_strength\" = [1.0, 2.0]\n\"sensor.position_noise\" = [0.0, 1e-6]\n\"sensor.angle_noise\" = [0.0, 1e-6]\n\"sensor.velocity_noise\" = [0.0, 1e-6]\n\"sensor.angular_velocity_noise\" = [0.0, 1e-6]\n\"sensor.position_step\" = [0.0, 1e-6]\n\"sensor.angle_step\" = [0.0, 1e-6]",
            &[],
            "more than 100000 runs",
        ),
        ("", &["--shard", "0/2"], "K/N"),
        ("", &["--shard", "3/2"], "K/N"),
        ("", &["--jobs", "0"], "--jobs"),
    ] {
        let err = refused(body, extra);
        assert!(err.contains(says), "{body} {extra:?}: {err}");
    }
}

#[test]
fn merges_of_the_wrong_shards_are_refused() {
    let root = out_dir("sweep-merge-bad");
    let spec = scenario_file(
        &root,
        "spec.toml",
        "name = \"tiny\"\n[scenario]\nduration = 0.01\nphases = [{ start = 0.0, reach = \
         [0.1, 0.12] }]\n[grid]\n\"plant.damping\" = [0.5, 1.0, 2.0]\n",
    );
    let spec = spec.to_str().unwrap();
    let dir = |name: &str| root.join(name);
    sweep(spec, &dir("a1"), &["--shard", "1/2"]);
    sweep(spec, &dir("a2"), &["--shard", "2/2"]);
    sweep(spec, &dir("b1"), &["--shard", "1/3"]);
    let merge = |dirs: &[&str]| {
        let out = dir("merged");
        let mut args = vec!["sweep-merge", "--out", out.to_str().unwrap()];
        let paths: Vec<String> = dirs.iter().map(|d| dir(d).display().to_string()).collect();
        args.extend(paths.iter().map(String::as_str));
        harness(&args)
    };
    assert_ok(&merge(&["a1", "a2"]));
    assert_eq!(cells(&dir("merged")).len(), 4);
    for (dirs, says) in [
        (&["a1"][..], "shard 2/2 is missing"),
        (&["a1", "a1"], "given twice"),
        (&["a1", "b1"], "split the sweep differently"),
        (&["a1", "nowhere"], "cannot read"),
    ] {
        let out = merge(dirs);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && err.contains(says),
            "{dirs:?}: {err}"
        );
    }
    // A shard record that is no share of a sweep, and a shard of another base scenario.
    let record = read(&dir("a2"), "shard.json");
    std::fs::write(
        dir("a2").join("shard.json"),
        record.replace("\"k\": 2", "\"k\": 0"),
    )
    .unwrap();
    let err = String::from_utf8_lossy(&merge(&["a1", "a2"]).stderr).into_owned();
    assert!(err.contains("is not a share of a sweep"), "{err}");
    std::fs::write(dir("a2").join("shard.json"), record).unwrap();
    let base = read(&dir("a2"), "scenario.toml");
    std::fs::write(
        dir("a2").join("scenario.toml"),
        base.replace("0.01", "0.02"),
    )
    .unwrap();
    let err = String::from_utf8_lossy(&merge(&["a1", "a2"]).stderr).into_owned();
    assert!(err.contains("another base scenario"), "{err}");
    std::fs::write(dir("a2").join("scenario.toml"), base).unwrap();
    assert_ok(&merge(&["a1", "a2"]));
    // A shard whose table lost a row.
    let text = read(&dir("a2"), "runs.csv");
    let cut: String = text.lines().take(1).map(|l| format!("{l}\n")).collect();
    std::fs::write(dir("a2").join("runs.csv"), cut).unwrap();
    let err = String::from_utf8_lossy(&merge(&["a1", "a2"]).stderr).into_owned();
    assert!(err.contains("does not hold its share"), "{err}");
}

/// The Slurm script of docs/SWEEPS.md, run as its array's tasks would be (Slurm's variables set by
/// hand), then merged: the unsharded sweep's table.
#[test]
fn the_slurm_array_script_shards_the_sweep() {
    let root = out_dir("sweep-slurm");
    sweep(&smoke(), &root.join("whole"), &[]);
    let script = format!("{}/../scripts/sweep-slurm.sh", env!("CARGO_MANIFEST_DIR"));
    let shards = root.join("array");
    for task in 3..=4 {
        let status = std::process::Command::new("bash")
            .args([&script, &smoke(), shards.to_str().unwrap()])
            .env("HARNESS", env!("CARGO_BIN_EXE_harness"))
            .env("SLURM_ARRAY_TASK_ID", task.to_string())
            .env("SLURM_ARRAY_TASK_MIN", "3")
            .env("SLURM_ARRAY_TASK_COUNT", "2")
            .env("SLURM_CPUS_PER_TASK", "1")
            .status()
            .unwrap();
        assert!(status.success());
    }
    let merged = root.join("merged");
    let dirs = [shards.join("shard-1-of-2"), shards.join("shard-2-of-2")];
    let mut args = vec!["sweep-merge", "--out", merged.to_str().unwrap()];
    args.extend(dirs.iter().map(|d| d.to_str().unwrap()));
    assert_ok(&harness(&args));
    assert_eq!(
        read(&root.join("whole"), "runs.csv"),
        read(&merged, "runs.csv")
    );
}

/// The shipped studies expand as docs/SWEEPS.md says (running them takes a minute each).
#[test]
fn the_shipped_studies_expand() {
    let dir = format!("{}/../scenarios", env!("CARGO_MANIFEST_DIR"));
    for (file, runs, columns) in [
        ("sweep-tolerance.toml", 48, 11),
        ("sweep-noise.toml", 28, 1),
        ("sweep-smoke.toml", 8, 4),
        ("sweep-grid-noise.toml", 40, 2),
    ] {
        let plan = harness::sweep::spec::Plan::load(Path::new(&dir).join(file).as_path())
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(
            (plan.runs.len(), plan.columns.len()),
            (runs, columns),
            "{file}"
        );
        assert!(
            plan.runs
                .iter()
                .all(|r| harness::setup::Setup::of(&r.scenario).clock.periods > 0)
        );
    }
}
