//! The controller as firmware in the loop: `Controller<f32, N>` on QEMU's `mps2-an386`
//! (a Cortex-M4 with FPU), answering the host's plant through a mailbox in the board's PSRAM
//! (`wire::mailbox`), which the host maps from a file. `harness run --mode pil` builds it,
//! starts QEMU with it and bridges the mailbox to the plant.
//!
//! The board announces itself in the mailbox, then handles each request in place
//! (`firmware_common::pil`): set-up, control steps (with an on-board re-design at each phase
//! switch), and the stop, at which it measures its stack's high-water mark and exits. A
//! HardFault writes a fault record into the mailbox and exits with a failure.
//!
//! **Instruction counts.** The bridge's QEMU options (`pil.args`; not `qemu.args`, so that
//! `cargo run` does not start a board that would wait for a host forever) include
//! `-icount shift=6`: one
//! instruction per 64 ns of virtual time, while this board's SysTick runs at its 25 MHz
//! system clock, so a tick is 0.625 instructions (measured: 2·10⁶ instructions of a
//! two-instruction loop read 3,200,0xx ticks). At `shift=0` a tick would be 40 instructions.
//!
//! **The grid.** `N`, the controller's elements, is the build's environment variable
//! `CYBEROCTOPUS_CONTROLLER_ELEMENTS` (default 25, a board's few sensors; the harness always
//! sets it to its scenario's `controller_elements`); the board announces it in the mailbox,
//! and the bridge refuses a board of another grid than its scenario's.
//!
//! On the host this binary does nothing: the board's logic is `firmware-common`'s, tested
//! there.
#![cfg_attr(target_os = "none", no_std, no_main)]

#[cfg(not(target_os = "none"))]
fn main() {
    eprintln!(
        "firmware-mps2-an386 runs on QEMU's mps2-an386 with a host bridge: use \
         `harness run --mode pil`"
    );
}

#[cfg(target_os = "none")]
mod board {
    //! The board's side: the mailbox's address, the clock, the main loop, the fault handler.

    use cortex_m_rt::{ExceptionFrame, entry, exception};

    use controller::design::DesignWorkspace;
    #[cfg(feature = "estimator")]
    use controller::estimate::Estimator;
    #[cfg(feature = "integral")]
    use controller::integral::{IntegralSettings, Observer};
    use controller::law::Controller;
    use firmware_common::cortex::{self, SysTickCounter, exit};
    use firmware_common::pil::{Board, Eyes, Next};
    use wire::mailbox::{Answer, Code, Fault, Mailbox, Request, UsageMsg};

    /// The controller's elements (`CYBEROCTOPUS_CONTROLLER_ELEMENTS` at build time).
    const ELEMENTS: usize = firmware_step::ELEMENTS;

    /// Where the shared PSRAM starts (offset 0 of the host's file).
    const MAILBOX: usize = 0x2100_0000;
    /// The clock SysTick counts, Hz: the board's system clock as QEMU models it.
    const SYSCLK_HZ: u64 = 25_000_000;
    /// The `-icount` shift of `pil.args`.
    const ICOUNT_SHIFT: u32 = 6;

    // Both sides agree on the request's size at this arm's N (checked at compile time).
    const _: usize = Request::<ELEMENTS>::SIZE + Answer::SIZE;

    /// The mailbox, in the shared PSRAM.
    fn mailbox() -> &'static Mailbox<ELEMENTS> {
        // SAFETY: the PSRAM at `MAILBOX` is mapped RAM, 16 MiB, aligned, and holds nothing but
        // the mailbox; all zero (a valid `Mailbox`: every field is plain numbers and atomics)
        // until the host or this board writes it, and every access goes through its atomics
        // and seqlocks.
        #[allow(unsafe_code)]
        unsafe {
            &*(MAILBOX as *const Mailbox<ELEMENTS>)
        }
    }

    /// The controller and the re-design's work arrays, in `.bss`, never stack temporaries.
    static mut LAW: Controller<f32, ELEMENTS> = Controller::EMPTY;
    static mut WORKSPACE: DesignWorkspace<f32, ELEMENTS> = DesignWorkspace::EMPTY;
    /// The estimator, in `.bss` (a build with the `estimator` feature).
    #[cfg(feature = "estimator")]
    static mut ESTIMATOR: Estimator<f32, ELEMENTS> = Estimator::EMPTY;

    /// The integral action's observer, in `.bss` (a build with the `integral` feature); set up
    /// by the host's configuration.
    #[cfg(feature = "integral")]
    static mut OBSERVER: Observer<f32, ELEMENTS> = Observer::new(IntegralSettings {
        gain: 0.0,
        period: 0.0,
        damping: 0.0,
    });

    /// The estimator and its functions: the period's in `firmware-step`, compiled for speed.
    #[cfg(feature = "estimator")]
    fn eyes() -> Option<Eyes<'static, ELEMENTS>> {
        // SAFETY: called once, from `main`, which never returns; no interrupt handler touches
        // the static, and this is the only reference ever taken to it.
        #[allow(unsafe_code, clippy::deref_addrof)]
        let estimator = unsafe { &mut *(&raw mut ESTIMATOR) };
        Some(Eyes {
            estimator,
            init: Estimator::init,
            set_design: Estimator::set_design,
            sense: firmware_step::sense,
            actuated: firmware_step::actuated,
        })
    }

    /// No estimator: the board refuses sensors.
    #[cfg(not(feature = "estimator"))]
    fn eyes() -> Option<Eyes<'static, ELEMENTS>> {
        None
    }

    #[entry]
    fn main() -> ! {
        let Some(core) = cortex_m::Peripherals::take() else {
            exit(false)
        };
        // SAFETY: `main` runs once and never returns, no interrupt handler touches these
        // statics, and these are the only references ever taken to them.
        #[allow(unsafe_code, clippy::deref_addrof)]
        let (law, workspace) = unsafe { (&mut *(&raw mut LAW), &mut *(&raw mut WORKSPACE)) };
        let mut counter = SysTickCounter::<SYSCLK_HZ, ICOUNT_SHIFT>::start(core.SYST);
        let board = Board::new(law, workspace, firmware_step::step, eyes());
        // SAFETY: as for `LAW` above: the only reference ever taken to the static.
        #[cfg(feature = "integral")]
        #[allow(unsafe_code, clippy::deref_addrof)]
        let board = board.with_integral(unsafe { &mut *(&raw mut OBSERVER) });
        let mut board = board;
        let mailbox = mailbox();
        mailbox.announce();
        let mut seen = mailbox.request.seq();
        loop {
            let handled = mailbox
                .request
                .read_new(seen, |request| board.handle(request, &mut counter, usage));
            let (answer, next) = match handled {
                Ok(None) => continue,
                Ok(Some((seq, reply))) => {
                    seen = seq;
                    reply
                }
                Err(seq) => {
                    seen = seq;
                    let torn = Answer {
                        code: Code::Torn.into(),
                        ..Answer::EMPTY
                    };
                    (torn, Next::Wait)
                }
            };
            // SAFETY: the board is the answer slot's only writer.
            #[allow(unsafe_code)]
            unsafe {
                mailbox.answer.write(|a| *a = answer);
            }
            match next {
                Next::Wait => {}
                Next::Stop => exit(true),
                Next::Fault => cortex_m::asm::udf(),
            }
        }
    }

    /// The memory used so far.
    fn usage() -> UsageMsg {
        let stack = cortex::stack_high_water();
        UsageMsg {
            stack_high_water_bytes: stack as u32,
            ram_used_bytes: (cortex::static_ram() + stack) as u32,
        }
    }

    #[exception]
    #[allow(unsafe_code)]
    unsafe fn HardFault(frame: &ExceptionFrame) -> ! {
        // SAFETY: reading the System Control Block's fault status registers has no side
        // effect.
        let scb = unsafe { &*cortex_m::peripheral::SCB::PTR };
        let fault = Fault {
            pc: frame.pc(),
            lr: frame.lr(),
            xpsr: frame.xpsr(),
            cfsr: scb.cfsr.read(),
            hfsr: scb.hfsr.read(),
        };
        // SAFETY: the fault handler is the fault slot's only writer, and it runs once.
        unsafe { mailbox().fault.write(|f| *f = fault) };
        exit(false)
    }

    #[panic_handler]
    fn panic(_: &core::panic::PanicInfo) -> ! {
        // Never reached: the controller does not panic on data (its tests fuzz it). A panic
        // stops the board the way a fault does, with the record of an undefined instruction.
        cortex_m::asm::udf()
    }
}
