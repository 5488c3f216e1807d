//! Link set-up of the `firmware` example for bare-metal Cortex-M targets: writes the STM32F405
//! memory map (`memory.x`, which cortex-m-rt's `link.x` includes) into `OUT_DIR` and points the
//! examples' linker at it. Only this package's examples see these flags, so a firmware that
//! depends on the library keeps its own `memory.x`. Nothing happens on hosted targets.

use std::env;
use std::fs;
use std::path::PathBuf;

/// STM32F405 (QEMU's `netduinoplus2`): 1 MiB of flash, 128 KiB of SRAM (the 64 KiB CCM RAM is
/// left unused, so that the budget is the one a board without it has).
const MEMORY_X: &str = "\
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM : ORIGIN = 0x20000000, LENGTH = 128K
}
";

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if env::var("CARGO_CFG_TARGET_OS").as_deref() != Ok("none") {
        return;
    }
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::write(out.join("memory.x"), MEMORY_X).expect("OUT_DIR is writable");
    println!("cargo:rustc-link-arg-examples=-L{}", out.display());
    println!("cargo:rustc-link-arg-examples=-Tlink.x");
}
