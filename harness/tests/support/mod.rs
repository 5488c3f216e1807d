//! What the harness's end-to-end tests share: running `harness`, reading its outputs, and
//! waiting on and signalling processes.
#![allow(dead_code)] // Each test file uses its own subset.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

pub fn out_dir(name: &str) -> PathBuf {
    // In cargo's folder for integration tests' files (target/tmp), not the system's.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("cyberoctopus-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

pub fn harness(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("run harness")
}

pub fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("summary.json"))
        .expect("JSON")
}

/// The time series' rows, split into fields (t, tip, 12 activations, error ratio, error,
/// status, iterations, and a board's instructions in PIL).
pub fn rows(dir: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(dir.join("timeseries.csv"))
        .expect("timeseries.csv")
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect()
}

/// Writes scenario `text` to `dir/file` (creating `dir`); returns the file's path.
pub fn scenario_file(dir: &Path, file: &str, text: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join(file);
    std::fs::write(&path, text).unwrap();
    path
}

/// The bundled scenario `scenarios/<file>` with `keys` (top-level keys, then any tables) put
/// before its own tables.
pub fn bundled_with(file: &str, keys: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(file);
    let text = std::fs::read_to_string(path).unwrap();
    let (head, tables) = text.split_at(text.find("\n[").unwrap() + 1);
    format!("{head}{keys}{tables}")
}

/// Fails with the command's standard error unless it succeeded.
pub fn assert_ok(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

pub fn wait_for(what: &str, timeout: Duration, mut ready: impl FnMut() -> bool) {
    let start = Instant::now();
    while !ready() {
        assert!(start.elapsed() < timeout, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

pub fn alive(pid: u32) -> bool {
    // A zombie has exited; only a running process counts.
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .map(|s| s.split_whitespace().nth(2).is_none_or(|st| st != "Z"))
        .unwrap_or(false)
}

pub fn signal(sig: &str, pid: &str) {
    assert!(
        Command::new("kill")
            .args([sig, pid.trim()])
            .status()
            .unwrap()
            .success()
    );
}

/// CPU-bound processes, killed when dropped.
pub struct Load(Vec<Child>);

impl Load {
    /// Starts `count` processes of `yes`.
    pub fn start(count: usize) -> Self {
        Self(
            (0..count)
                .map(|_| {
                    Command::new("yes")
                        .stdin(Stdio::null())
                        .stdout(Stdio::null())
                        .spawn()
                        .expect("start `yes`")
                })
                .collect(),
        )
    }
}

impl Drop for Load {
    fn drop(&mut self) {
        for child in &mut self.0 {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// `harness run --quiet --mode MODE SCENARIO --out DIR`, which must succeed; its summary.
pub fn run_in(mode: &str, scenario: &Path, dir: &Path) -> Value {
    let out = harness(&[
        "run",
        "--quiet",
        "--mode",
        mode,
        scenario.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_ok(&out);
    summary(dir)
}

/// Starts `harness run --quiet --out DIR` plus `args` in the background, its standard error to
/// `dir/stderr` (a pipe would stay open while a stopped child of the run holds it).
pub fn spawn_run(args: &[&str], dir: &Path) -> Child {
    std::fs::create_dir_all(dir).unwrap();
    let stderr = std::fs::File::create(dir.join("stderr")).unwrap();
    Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(["run", "--quiet", "--out", dir.to_str().unwrap()])
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(stderr)
        .spawn()
        .unwrap()
}

/// The bytes a 32-bit little-endian ELF puts in flash: its allocated sections with contents
/// (vectors, code, read-only data and `.data`'s image; not `.bss`), as `llvm-size` counts
/// `text + data`.
pub fn flash_bytes(elf: &[u8]) -> u64 {
    let u16_at = |o: usize| u16::from_le_bytes([elf[o], elf[o + 1]]) as usize;
    let u32_at = |o: usize| u32::from_le_bytes(elf[o..o + 4].try_into().unwrap());
    assert_eq!(&elf[..6], b"\x7fELF\x01\x01", "a 32-bit little-endian ELF");
    let (offset, size, count) = (u32_at(0x20) as usize, u16_at(0x2e), u16_at(0x30));
    const ALLOC: u32 = 0x2;
    const NOBITS: u32 = 8;
    (0..count)
        .map(|k| offset + k * size)
        .filter(|&h| u32_at(h + 8) & ALLOC != 0 && u32_at(h + 4) != NOBITS)
        .map(|h| u64::from(u32_at(h + 20)))
        .sum()
}
