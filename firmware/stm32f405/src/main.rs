//! The controller as firmware: `Controller<f32, 100>` (Hill on) on a Cortex-M4F laid out for an
//! STM32F405, fed arm states recorded from the plant during the reach experiment, with one reach
//! re-design on board. It reports over semihosting, one JSON line per result, and last a
//! summary line with `step_instructions`, `qp_instructions`, `redesign_instructions`,
//! `stack_high_water_bytes` and `ok`; it exits non-zero unless every output was finite and in
//! range.
//!
//! ```sh
//! cargo run --release -p firmware-stm32f405 --target thumbv7em-none-eabihf
//! ```
//!
//! The runner (`firmware/qemu-run`, with this board's options in `qemu.args`) is QEMU's
//! `netduinoplus2` with `-icount shift=0`: one
//! instruction per virtual nanosecond, so SysTick at the core clock (168 MHz) counts
//! instructions deterministically. (QEMU's DWT cycle counter reads 0.) The stack is painted at
//! reset (cortex-m-rt's `paint-stack`) and scanned at the end for its high-water mark.
//!
//! On the host the same sequence runs against the host's controller and prints the same lines
//! with zero instruction counts: `cargo run --release -p firmware-stm32f405`. The memory map
//! is this crate's `memory.x`; the control sequence is `firmware-common`'s.
#![cfg_attr(target_os = "none", no_std, no_main)]

use firmware_common::sequence;

#[cfg(not(target_os = "none"))]
fn main() {
    struct Zero;
    impl sequence::Counter for Zero {
        fn instructions(&mut self) -> u64 {
            0
        }
    }
    let mut law = Box::new(sequence::Law::EMPTY);
    let mut workspace = Box::new(sequence::Workspace::EMPTY);
    if !sequence::init(&mut law) {
        eprintln!("the default arm's parameters are invalid");
        std::process::exit(1);
    }
    let mut out = String::new();
    let summary = sequence::run(&mut law, &mut workspace, &mut Zero, &mut out);
    // The host counts no instructions and measures no memory: its counts read zero.
    let _ = summary.write(&mut out, None);
    print!("{out}");
    if !summary.ok {
        std::process::exit(1);
    }
}

#[cfg(target_os = "none")]
mod board {
    //! The board's side: its clock, output and memory; the counter, RAM use and exit are
    //! `firmware-common`'s.

    use core::fmt::Write;

    use cortex_m_rt::entry;
    use cortex_m_semihosting::hio;

    use firmware_common::cortex::{self, SysTickCounter, exit};
    use firmware_common::lines::Lines;

    use crate::sequence;

    /// The core clock SysTick counts, Hz (the STM32F405's, as QEMU models it).
    const CORE_HZ: u64 = 168_000_000;

    /// The controller and the re-design's work arrays, in `.bss` (all zero until set up in
    /// place), so that neither is ever a stack temporary.
    static mut LAW: sequence::Law = sequence::Law::EMPTY;
    static mut WORKSPACE: sequence::Workspace = sequence::Workspace::EMPTY;

    #[entry]
    fn main() -> ! {
        let Ok(stdout) = hio::hstdout() else {
            exit(false)
        };
        let mut out = Lines::new(stdout);
        let Some(core) = cortex_m::Peripherals::take() else {
            exit(false)
        };
        // SAFETY: `main` runs once and never returns, no interrupt handler touches these
        // statics, and these are the only references ever taken to them.
        // (Through raw pointers: a direct `&mut LAW` is a reference to a `static mut`.)
        #[allow(unsafe_code, clippy::deref_addrof)]
        let (law, workspace) = unsafe { (&mut *(&raw mut LAW), &mut *(&raw mut WORKSPACE)) };
        let mut counter = SysTickCounter::<CORE_HZ, 0>::start(core.SYST);
        if !sequence::init(law) {
            let _ = writeln!(out, "{{\"error\":\"invalid parameters\",\"ok\":false}}");
            let _ = out.flush();
            exit(false)
        }
        let summary = sequence::run(law, workspace, &mut counter, &mut out);
        let memory = sequence::Memory {
            stack_high_water_bytes: cortex::stack_high_water(),
            static_ram_bytes: cortex::static_ram(),
            core_hz: CORE_HZ,
        };
        let _ = summary.write(&mut out, Some(memory));
        let _ = out.flush();
        exit(summary.ok)
    }

    #[panic_handler]
    fn panic(info: &core::panic::PanicInfo) -> ! {
        if let Ok(mut out) = hio::hstdout() {
            let _ = writeln!(out, "{{\"panic\":\"{}\",\"ok\":false}}", info.message());
        }
        exit(false)
    }
}
