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
    print!("{out}");
    // The host counts no instructions: the counts read zero.
    println!(
        "{{\"steps\":{},\"step_instructions\":{},\"step_instructions_max\":{},\
         \"qp_instructions\":{},\"redesign_instructions\":{},\"controller_bytes\":{},\
         \"workspace_bytes\":{},\"ok\":{}}}",
        summary.steps,
        summary.step_instructions,
        summary.step_instructions_max,
        summary.qp_instructions,
        summary.redesign_instructions,
        core::mem::size_of::<sequence::Law>(),
        core::mem::size_of::<sequence::Workspace>(),
        summary.ok
    );
    if !summary.ok {
        std::process::exit(1);
    }
}

#[cfg(target_os = "none")]
mod board {
    //! The board's side: clocks, output, stack measurement, exit.

    use core::fmt::Write;
    use core::sync::atomic::{AtomicU32, Ordering};

    use cortex_m::peripheral::syst::SystClkSource;
    use cortex_m::peripheral::{SCB, SYST};
    use cortex_m_rt::{entry, exception};
    use cortex_m_semihosting::{debug, hio};

    use firmware_common::lines::Lines;

    use crate::sequence;

    /// The core clock SysTick counts, Hz (the STM32F405's, as QEMU models it).
    const CORE_HZ: u64 = 168_000_000;
    /// SysTick's reload value: its full 24 bits.
    const RELOAD: u32 = 0x00ff_ffff;

    /// SysTick wrap-arounds so far.
    static WRAPS: AtomicU32 = AtomicU32::new(0);

    #[exception]
    fn SysTick() {
        WRAPS.fetch_add(1, Ordering::Relaxed);
    }

    /// Instructions from SysTick: with `-icount shift=0` QEMU runs one instruction per
    /// nanosecond, so ticks = instructions × `CORE_HZ` / 1e9.
    struct SysTickCounter;

    impl SysTickCounter {
        fn start(mut syst: SYST) -> Self {
            syst.set_clock_source(SystClkSource::Core);
            syst.set_reload(RELOAD);
            syst.clear_current();
            syst.enable_interrupt();
            syst.enable_counter();
            Self
        }

        fn ticks() -> u64 {
            cortex_m::interrupt::free(|_| {
                let mut current = SYST::get_current();
                let mut wraps = WRAPS.load(Ordering::Relaxed);
                // A wrap the handler has not counted yet (interrupts are masked here): count
                // it, and read the counter again so that the reading is after the wrap.
                if SCB::is_pendst_pending() {
                    wraps += 1;
                    current = SYST::get_current();
                }
                u64::from(wraps) * (u64::from(RELOAD) + 1) + u64::from(RELOAD - current)
            })
        }
    }

    impl sequence::Counter for SysTickCounter {
        fn instructions(&mut self) -> u64 {
            Self::ticks() * 1_000_000_000 / CORE_HZ
        }
    }

    /// The value cortex-m-rt paints the stack with at reset.
    const PAINT: u32 = 0xcccc_cccc;

    // The linker script's symbols; only their addresses are used.
    #[allow(unsafe_code)]
    unsafe extern "C" {
        /// Start of `.data`, the first static in RAM.
        static __sdata: u32;
        /// Top of the stack (the end of RAM).
        static _stack_start: u32;
        /// Bottom of the stack: the end of the statics.
        static _stack_end: u32;
    }

    /// Bytes of RAM the statics take (`.data`, `.bss`).
    fn static_ram() -> usize {
        (&raw const _stack_end) as usize - (&raw const __sdata) as usize
    }

    /// Bytes of the stack ever used: from its top down to the lowest word that lost its
    /// paint.
    #[allow(unsafe_code)]
    fn stack_high_water() -> usize {
        let top = (&raw const _stack_start) as usize;
        let mut p = (&raw const _stack_end) as usize;
        // SAFETY: [_stack_end, _stack_start) is the stack region the linker script reserves;
        // every word of it is mapped RAM, and reading a word has no side effect.
        while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
            p += 4;
        }
        top - p
    }

    fn exit(ok: bool) -> ! {
        debug::exit(if ok {
            debug::EXIT_SUCCESS
        } else {
            debug::EXIT_FAILURE
        });
        // Semihosting exit returns only without a debugger attached.
        loop {
            cortex_m::asm::wfi();
        }
    }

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
        let mut counter = SysTickCounter::start(core.SYST);
        if !sequence::init(law) {
            let _ = writeln!(out, "{{\"error\":\"invalid parameters\",\"ok\":false}}");
            let _ = out.flush();
            exit(false)
        }
        let summary = sequence::run(law, workspace, &mut counter, &mut out);
        let (statics, stack) = (static_ram(), stack_high_water());
        let _ = writeln!(
            out,
            "{{\"steps\":{},\"step_instructions\":{},\"step_instructions_max\":{},\
             \"qp_instructions\":{},\"redesign_instructions\":{},\"stack_high_water_bytes\":\
             {stack},\"static_ram_bytes\":{statics},\"ram_used_bytes\":{},\"controller_bytes\":{},\
             \"workspace_bytes\":{},\"core_hz\":{CORE_HZ},\"ok\":{}}}",
            summary.steps,
            summary.step_instructions,
            summary.step_instructions_max,
            summary.qp_instructions,
            summary.redesign_instructions,
            statics + stack,
            core::mem::size_of::<sequence::Law>(),
            core::mem::size_of::<sequence::Workspace>(),
            summary.ok
        );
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
