//! `cargo xtask grid-table`: docs/PIL.md's table of the controller's grids, from processor-in-
//! the-loop runs of the reach and the grasp at each grid of `controller::GRIDS` (QEMU's
//! instruction counts, the board's RAM, the firmware's flash from `llvm-size`, the closed
//! loop's accuracy), printed as Markdown.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use controller::GRIDS;
use serde_json::Value;

use crate::{Result, THUMB, llvm_size, root};

/// Cycles per instruction of the step's loops on a Cortex-M4 (docs/PIL.md, "Cycles"): 1.5 for
/// the compiler's loads and multiplies to 2.4 over a whole step.
const CPI: [f64; 2] = [1.5, 2.4];

/// One grid's runs.
struct Grid {
    elements: usize,
    reach: Value,
    grasp: Value,
    flash: u64,
}

/// Runs the reach and the grasp in PIL at every grid into `target/grid-table`, then prints
/// the two tables.
pub fn grid_table() -> Result {
    let out = root().join("target/grid-table");
    let grids = GRIDS
        .iter()
        .map(|&nc| measure(&out, nc))
        .collect::<Result<Vec<_>>>()?;
    print!("{}", cost_table(&grids));
    println!();
    print!("{}", accuracy_table(&grids));
    Ok(())
}

fn measure(out: &Path, nc: usize) -> Result<Grid> {
    let run = |scenario: &str| -> Result<Value> {
        let dir = out.join(format!("{scenario}-nc{nc}"));
        let path = blocking(out, scenario)?;
        let path = path.to_string_lossy();
        let nc = nc.to_string();
        let dir_text = dir.to_string_lossy();
        let args = [
            "run",
            "--release",
            "-q",
            "-p",
            "harness",
            "--",
            "run",
            &*path,
            "--mode",
            "pil",
            "--quiet",
            "--controller-elements",
            &nc,
            "--out",
            &dir_text,
        ];
        eprintln!("xtask: cargo {}", args.join(" "));
        // The summary goes to summary.json; the harness's copy on standard output is dropped.
        let status = Command::new("cargo")
            .args(args)
            .current_dir(root())
            .stdout(Stdio::null())
            .status()
            .map_err(|e| format!("cannot run cargo: {e}"))?;
        if !status.success() {
            return Err(format!(
                "the PIL run of {scenario} at NC = {nc} failed ({status})"
            ));
        }
        let text = std::fs::read_to_string(dir.join("summary.json"))
            .map_err(|e| format!("{}: {e}", dir.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", dir.display()))
    };
    let reach = run("reach")?;
    let grasp = run("grasp")?;
    let folder = if nc == 100 {
        "pil".to_owned()
    } else {
        format!("pil-nc{nc}")
    };
    let elf = root().join(format!(
        "target/{folder}/{THUMB}/firmware/firmware-mps2-an386"
    ));
    Ok(Grid {
        elements: nc,
        reach,
        grasp,
        flash: flash(&elf)?,
    })
}

/// `scenarios/<scenario>.toml` with its re-designs made at once (`redesign = "blocking"`), in
/// `out`: the table compares every grid's plain firmware (`target/pil-nc<NC>`) and its
/// re-designs' whole cost, where by default the coarse grids re-design anytime on a firmware
/// of their own (docs/PIL.md has those runs apart).
fn blocking(out: &Path, scenario: &str) -> Result<PathBuf> {
    let source = root().join(format!("scenarios/{scenario}.toml"));
    let text =
        std::fs::read_to_string(&source).map_err(|e| format!("{}: {e}", source.display()))?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let path = out.join(format!("{scenario}.toml"));
    // A top-level key, so first: the scenario's tables follow.
    std::fs::write(&path, format!("redesign = \"blocking\"\n{text}"))
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}

/// The firmware's flash: `.text`, `.rodata` and the vector table (llvm-size's `text`).
fn flash(elf: &PathBuf) -> Result<u64> {
    let tool = llvm_size().ok_or("no llvm-size (rustup component add llvm-tools)")?;
    let out = Command::new(tool)
        .arg(elf)
        .output()
        .map_err(|e| format!("llvm-size: {e}"))?;
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .nth(1)
        .and_then(|l| l.split_whitespace().next())
        .and_then(|t| t.parse().ok())
        .ok_or_else(|| format!("llvm-size: no size of {}", elf.display()))
}

fn u(v: &Value) -> u64 {
    v.as_u64().unwrap_or_default()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// `n` instructions and their estimated cycles, in thousands.
fn with_cycles(n: u64) -> String {
    let k = n as f64 / 1e3;
    format!("{k:.1} k ({:.0}–{:.0} k)", k * CPI[0], k * CPI[1])
}

fn cost_table(grids: &[Grid]) -> String {
    let mut t = String::from(
        "| NC | step, median (est. cycles) | step, max over reach and grasp (est. cycles) | \
         QP not converged (reach, grasp) | re-designs (reach 1, reach 2, grasp) | RAM | flash |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for g in grids {
        let max = u(&g.reach["instructions"]["max"]).max(u(&g.grasp["instructions"]["max"]));
        let redesigns: Vec<String> = [
            &g.reach["redesign_instructions"][0],
            &g.reach["redesign_instructions"][1],
            &g.grasp["redesign_instructions"][0],
        ]
        .iter()
        .map(|v| format!("{:.1} M", u(v) as f64 / 1e6))
        .collect();
        let ram = u(&g.reach["ram_used_bytes"]).max(u(&g.grasp["ram_used_bytes"]));
        t.push_str(&format!(
            "| {} | {} | {} | {}, {} | {} | {:.1} KiB | {:.1} KiB |\n",
            g.elements,
            with_cycles(u(&g.reach["instructions"]["p50"])),
            with_cycles(max),
            u(&g.reach["qp_failures"]),
            u(&g.grasp["qp_failures"]),
            redesigns.join(", "),
            ram as f64 / 1024.0,
            g.flash as f64 / 1024.0,
        ));
    }
    t
}

fn accuracy_table(grids: &[Grid]) -> String {
    let mut t = String::from(
        "| NC | reach 1: tip to target / to design (mm) | reach 2: tip to target / to design \
         (mm) | error ratio, reach 1 / 2 | grasp: max penetration (µm) | grasp: distal to \
         design (mm) |\n|---|---|---|---|---|---|\n",
    );
    for g in grids {
        let p = |i: usize, key: &str| f(&g.reach["phases"][i][key]) * 1e3;
        t.push_str(&format!(
            "| {} | {:.3} / {:.3} | {:.2} / {:.3} | {:.1e} / {:.1e} | {:.2} | {:.4} |\n",
            g.elements,
            p(0, "final_tip_distance"),
            p(0, "final_to_design_distance"),
            p(1, "final_tip_distance"),
            p(1, "final_to_design_distance"),
            f(&g.reach["phases"][0]["error_ratio_end"]),
            f(&g.reach["phases"][1]["error_ratio_end"]),
            f(&g.grasp["max_penetration"]) * 1e6,
            f(&g.grasp["distal_to_design_max"]) * 1e3,
        ));
    }
    t
}
