//! The controller as firmware in the loop: `Controller<f32, N>` on QEMU's `mps2-an386`
//! (a Cortex-M4 with FPU), answering the host's plant through a mailbox in the board's PSRAM
//! (`wire::mailbox`), which the host maps from a file. `harness run --mode pil` builds it,
//! starts QEMU with it and bridges the mailbox to the plant.
//!
//! The board announces itself in the mailbox, then handles each request in place
//! (`firmware_common::pil`) in the period's interrupt (TIMER0, IRQ 8): set-up, control steps
//! (with an on-board re-design at each phase switch), and the stop, at which it measures its
//! stack's high-water mark and exits. Thread mode is the background: with the `anytime`
//! feature it runs a phase's re-design (`firmware_common::redesign`) in the time each period
//! leaves after its step, the interrupt taking the rest of the period's budget back with the
//! timer, so that the law keeps its period while the board designs (docs/PIL.md); without it
//! it sleeps. A HardFault writes a fault record into the mailbox and exits with a failure.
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

    use core::sync::atomic::{AtomicPtr, Ordering};

    use cortex_m::interrupt::InterruptNumber;
    use cortex_m::peripheral::NVIC;
    use cortex_m_rt::{ExceptionFrame, entry, exception};

    use controller::design::DesignWorkspace;
    #[cfg(feature = "estimator")]
    use controller::estimate::Estimator;
    #[cfg(feature = "integral")]
    use controller::integral::{IntegralSettings, Observer};
    use controller::law::Controller;
    use firmware_common::cortex::{self, SysTickCounter, exit};
    use firmware_common::pil::{Board, Eyes, Next};
    use firmware_step::{Law, StaticModel};
    use wire::mailbox::{Answer, Code, Command, Fault, Mailbox, Request, UsageMsg};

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

    /// The controller (its model in `firmware_step`'s static) and the re-design's work
    /// arrays, in `.bss`, never stack temporaries.
    static mut LAW: Law = Controller::holding(StaticModel);
    /// The board on this firmware's law.
    type TheBoard = Board<'static, ELEMENTS, StaticModel>;
    static mut WORKSPACE: DesignWorkspace<f32, ELEMENTS> = DesignWorkspace::EMPTY;
    /// A period's instruction budget, the re-design's slice included: half the 1 ms period
    /// at 168 MHz.
    const BUDGET: u64 = 84_000;
    /// Instructions of the budget kept for closing a period after its slice: the interrupt's
    /// entry, the slice's count and the answer's write (a few hundred; the periods' counts
    /// are measured and reported, never assumed).
    const CLOSING: u64 = 2_000;

    /// The period's interrupt: TIMER0 of the CMSDK APB subsystem, IRQ 8 (QEMU's `mps2.c`).
    #[derive(Clone, Copy)]
    struct Period;

    /// [`Period`]'s interrupt number.
    const PERIOD_IRQ: i16 = 8;

    // SAFETY: TIMER0's interrupt on this board, within its NVIC's lines.
    #[allow(unsafe_code)]
    unsafe impl InterruptNumber for Period {
        fn number(self) -> u16 {
            PERIOD_IRQ as u16
        }
    }

    /// The period's interrupt's priority: below SysTick's (0).
    const PERIOD_PRIORITY: u8 = 0x40;

    /// The deadline of a period's slice: TIMER0 counting the system clock down to its
    /// interrupt.
    mod deadline {
        /// TIMER0's registers.
        const BASE: usize = 0x4000_0000;
        const CTRL: usize = BASE;
        const VALUE: usize = BASE + 0x4;
        const RELOAD: usize = BASE + 0x8;
        const INTCLEAR: usize = BASE + 0xc;
        /// CTRL: enable, interrupt enable.
        const ENABLE: u32 = 1 | 1 << 3;
        /// Timer ticks per instruction, as a fraction: the system clock's 25 MHz against
        /// `-icount shift=6`'s 64 ns an instruction, 1.6 ticks.
        const TICKS: (u32, u32) = (8, 5);
        const _: () = assert!(
            TICKS.0 as u64 * 1_000_000_000
                == TICKS.1 as u64 * (super::SYSCLK_HZ << super::ICOUNT_SHIFT)
        );

        fn put(register: usize, value: u32) {
            // SAFETY: TIMER0's registers are mapped at `BASE`; writing them has no effect
            // beyond the timer.
            #[allow(unsafe_code)]
            unsafe {
                core::ptr::write_volatile(register as *mut u32, value)
            };
        }

        /// Interrupts after `instructions` more (at most a period's budget; in 32 bits, so
        /// that the board needs no 64-bit division routine).
        pub fn arm(instructions: u32) {
            let ticks = instructions.min(super::BUDGET as u32) * TICKS.0 / TICKS.1;
            put(CTRL, 0);
            put(RELOAD, u32::MAX);
            put(VALUE, ticks.max(1));
            put(INTCLEAR, 1);
            put(CTRL, ENABLE);
        }

        /// Stops the timer and clears its interrupt.
        pub fn disarm() {
            put(CTRL, 0);
            put(INTCLEAR, 1);
            cortex_m::peripheral::NVIC::unpend(super::Period);
        }
    }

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
            // With an anytime re-design a design is adopted in a control step, so its shapes
            // are compiled for speed (10 KB more flash); otherwise the re-design's count
            // carries them, compiled for size.
            #[cfg(feature = "anytime")]
            set_design: firmware_step::set_design,
            #[cfg(not(feature = "anytime"))]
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
        let Some(mut core) = cortex_m::Peripherals::take() else {
            exit(false)
        };
        // SAFETY: `main` runs once and never returns, and these are the only references ever
        // taken to these statics; from here on only the period's interrupt uses them.
        #[allow(unsafe_code, clippy::deref_addrof)]
        let (law, workspace) = unsafe { (&mut *(&raw mut LAW), &mut *(&raw mut WORKSPACE)) };
        let counter = SysTickCounter::<SYSCLK_HZ, ICOUNT_SHIFT>::start(core.SYST);
        let board = Board::new(law, workspace, firmware_step::step, eyes());
        // SAFETY: as for `LAW` above: the only reference ever taken to the static.
        #[cfg(feature = "integral")]
        #[allow(unsafe_code, clippy::deref_addrof)]
        let board = board.with_integral(unsafe { &mut *(&raw mut OBSERVER) });
        let board = jobs::attach(board);
        let mailbox = mailbox();
        mailbox.announce();
        let mut serving = Serving {
            board,
            counter,
            seen: mailbox.request.seq(),
            open: None,
            resumed: 0,
            waiting: None,
        };
        // `main` never returns, so the state outlives every interrupt; from here on only the
        // interrupt touches it.
        SERVING.store(&raw mut serving, Ordering::Release);
        // SAFETY: the interrupt's handler and its state are in place.
        #[allow(unsafe_code)]
        unsafe {
            // Below SysTick, so that the instruction counter sees every wrap-around.
            core.NVIC.set_priority(Period, PERIOD_PRIORITY);
            NVIC::unmask(Period);
        }
        NVIC::pend(Period);
        background()
    }

    /// The background: runs the re-designs the period's interrupt posts, else sleeps.
    fn background() -> ! {
        loop {
            if !jobs::run_posted() {
                cortex_m::asm::wfi();
            }
        }
    }

    /// The anytime re-design (a build with the `anytime` feature): its statics, and the
    /// background that runs it.
    #[cfg(feature = "anytime")]
    mod jobs {
        use core::sync::atomic::{AtomicU8, AtomicU32, Ordering};

        use cortex_m::peripheral::NVIC;

        use controller::design::DesignWorkspace;
        use controller::math::WRENCH;
        use controller::model::{MUSCLES, ModelStore, MuscleFields};
        use firmware_common::redesign::{self, Handoff, Job};
        use firmware_step::StaticModel;

        use super::{BUDGET, CLOSING, ELEMENTS, Period, TheBoard};

        /// Instructions a period keeps for a trim move's rest strains, which its step's
        /// context takes (`firmware_common::trim`), besides [`CLOSING`]: they took 12,950 at
        /// most at 25 elements (docs/PIL.md), 1.24× that.
        const REST_ROOM: u64 = 16_000;

        /// The re-design's hand-overs to the step.
        static HANDOFF: Handoff<ELEMENTS> = Handoff::new();
        /// The background's state: no re-design, one posted, one running.
        static JOB_STATE: AtomicU8 = AtomicU8::new(IDLE);
        /// The number of the re-design the board wants now ([`Board::current_job`]), which the
        /// interrupt sets after each request: a running job of another number ends early.
        static CURRENT: AtomicU32 = AtomicU32::new(0);
        const IDLE: u8 = 0;
        const POSTED: u8 = 1;
        const RUNNING: u8 = 2;
        /// The posted re-design (the interrupt writes it only while idle), and its own work
        /// arrays; it reads the law's model in place ([`StaticModel`], which only a set-up
        /// writes, and a set-up waits while a re-design runs).
        static mut JOB: Option<Job> = None;
        static mut JOB_WORKSPACE: DesignWorkspace<f32, ELEMENTS> = DesignWorkspace::EMPTY;
        static mut JOB_FIELDS: MuscleFields<f32, ELEMENTS> = [[[0.0; WRENCH]; ELEMENTS]; MUSCLES];

        /// Runs the re-design the period's interrupt posted, if any, in the time its periods
        /// leave, then has the interrupt answer the open period at once; whether one ran.
        pub fn run_posted() -> bool {
            let posted = cortex_m::interrupt::free(|_| {
                let posted = JOB_STATE.load(Ordering::Acquire) == POSTED;
                if posted {
                    JOB_STATE.store(RUNNING, Ordering::Relaxed);
                }
                posted
            });
            // SAFETY: posted, now running: the interrupt wrote the job and leaves it alone until
            // the state is idle again (read in place, not copied onto this stack).
            #[allow(unsafe_code, clippy::deref_addrof)]
            let Some(job) = posted
                .then(|| unsafe { (*(&raw const JOB)).as_ref() })
                .flatten()
            else {
                return false;
            };
            // SAFETY: running: nothing else touches the re-design's statics, the interrupt
            // rebuilds the model only while idle (a set-up waits, `defer_setup`), and it takes
            // the hand-overs, preempting this loop.
            #[allow(unsafe_code, clippy::deref_addrof)]
            unsafe {
                let arrays = (&mut *(&raw mut JOB_WORKSPACE), &mut *(&raw mut JOB_FIELDS));
                let stale = || CURRENT.load(Ordering::Acquire) != job.number;
                redesign::run(StaticModel.get(), job, arrays, &HANDOFF, &stale);
            }
            // Release: the job's reads of its statics and of the model stay before it (`post`
            // and a set-up overwrite them once they see idle).
            JOB_STATE.store(IDLE, Ordering::Release);
            NVIC::pend(Period);
            true
        }

        /// Whether a re-design is posted or running.
        pub fn busy() -> bool {
            JOB_STATE.load(Ordering::Relaxed) != IDLE
        }

        /// Whether a set-up must wait: a re-design is posted or running on the model it
        /// rebuilds. If so, the re-design is told to end before its next start (a number no
        /// job has yet: the board's next is `current_job + 1`, and the set-up takes that one
        /// past), and it has the interrupt look at the request again when it ends.
        pub fn defer_setup(board: &TheBoard) -> bool {
            // Acquire: once idle, the job's reads of the model are over.
            if JOB_STATE.load(Ordering::Acquire) == IDLE {
                return false;
            }
            CURRENT.store(board.current_job().wrapping_add(1), Ordering::Release);
            true
        }

        /// The board with the anytime re-design.
        pub fn attach(board: TheBoard) -> TheBoard {
            // SAFETY: the board handles requests only in the period's interrupt, which preempts
            // the background loop that runs the re-designs on `HANDOFF`, never the other way
            // round.
            #[allow(unsafe_code)]
            unsafe {
                board.with_anytime(&HANDOFF)
            }
        }

        /// Posts the job the board asks for, if the background is idle (else it waits with
        /// the board until the running one ends), `used` instructions into the period: a
        /// trim's move only if the period leaves [`REST_ROOM`] for its rest strains.
        pub fn post(board: &mut TheBoard, used: u64) {
            CURRENT.store(board.current_job(), Ordering::Release);
            if JOB_STATE.load(Ordering::Acquire) != IDLE {
                return;
            }
            let room = used + REST_ROOM + CLOSING <= BUDGET;
            // SAFETY: idle: the background does not touch its statics until the state says
            // posted, and it does not run while this interrupt does.
            #[allow(unsafe_code, clippy::deref_addrof)]
            unsafe {
                let Some(job) = board.take_job(&mut *(&raw mut JOB_WORKSPACE), room) else {
                    return;
                };
                JOB = Some(job);
            }
            JOB_STATE.store(POSTED, Ordering::Release);
        }
    }

    /// No anytime re-design: every design is made at once.
    #[cfg(not(feature = "anytime"))]
    mod jobs {
        use super::TheBoard;

        pub fn run_posted() -> bool {
            false
        }

        pub fn busy() -> bool {
            false
        }

        pub fn defer_setup(_: &TheBoard) -> bool {
            false
        }

        pub fn attach(board: TheBoard) -> TheBoard {
            board
        }

        pub fn post(_: &mut TheBoard, _: u64) {}
    }

    /// What the period's interrupt keeps: the board, the counter, the last request seen and
    /// the period whose answer waits for the end of its slice.
    struct Serving {
        board: TheBoard,
        counter: SysTickCounter<SYSCLK_HZ, ICOUNT_SHIFT>,
        seen: u32,
        /// The answer of a step whose period's slice a re-design is using.
        open: Option<Answer>,
        /// The count at which that slice began.
        resumed: u64,
        /// The count at which a set-up began to wait for a running re-design, if one waits.
        waiting: Option<u64>,
    }

    /// The period's interrupt's state, in `main`'s frame (which never returns): null until
    /// `main` has set it up.
    static SERVING: AtomicPtr<Serving> = AtomicPtr::new(core::ptr::null_mut());

    #[exception]
    #[allow(unsafe_code)]
    unsafe fn DefaultHandler(irqn: i16) {
        if irqn != PERIOD_IRQ {
            return;
        }
        // SAFETY: null, or `main`'s state, set before this interrupt was unmasked, which
        // lives as long as the program and which only this handler uses (it does not nest).
        if let Some(serving) = unsafe { SERVING.load(Ordering::Acquire).as_mut() } {
            serve(serving);
        }
    }

    /// The period's interrupt: closes the open period (its slice is over, or the re-design
    /// ended), then answers requests until a step leaves time to a re-design.
    fn serve(s: &mut Serving) {
        deadline::disarm();
        let mailbox = mailbox();
        if let Some(mut answer) = s.open.take() {
            let end = s.counter.instructions();
            s.board.ran_job(end - s.resumed);
            answer.period_instructions = end as u32;
            write(mailbox, &answer);
        }
        loop {
            let handled = mailbox.request.read_new(s.seen, |request| {
                let setup = request.command == u32::from(Command::Configure);
                if setup && jobs::defer_setup(&s.board) {
                    s.waiting.get_or_insert(s.counter.instructions());
                    return None;
                }
                let waited = s.waiting.take().map(|from| s.counter.instructions() - from);
                let (mut answer, next) = s.board.handle(request, &mut s.counter, usage);
                if setup {
                    answer.period_instructions =
                        waited.unwrap_or(0).min(u64::from(u32::MAX)) as u32;
                }
                Some((answer, next))
            });
            let (answer, next) = match handled {
                Ok(None) => continue,
                // A set-up waits for the re-design on its model to end, which pends this
                // interrupt again; the request stays unseen until then.
                Ok(Some((_, None))) => return,
                Ok(Some((seq, Some(reply)))) => {
                    s.seen = seq;
                    reply
                }
                Err(seq) => {
                    s.seen = seq;
                    let torn = Answer {
                        code: Code::Torn.into(),
                        ..Answer::EMPTY
                    };
                    (torn, Next::Wait)
                }
            };
            match next {
                Next::Wait => {}
                Next::Stop => {
                    write(mailbox, &answer);
                    exit(true)
                }
                Next::Fault => {
                    write(mailbox, &answer);
                    cortex_m::asm::udf()
                }
            }
            jobs::post(&mut s.board, s.counter.instructions());
            // A step (the only answer with a period count) leaves the rest of its period's
            // budget to a running re-design.
            let used = s.counter.instructions();
            if jobs::busy() && answer.period_instructions != 0 && used + CLOSING < BUDGET {
                s.open = Some(answer);
                // The slice is counted from the count the budget was checked at, so that the
                // deadline below is what the check allowed.
                s.resumed = used;
                deadline::arm((BUDGET - CLOSING - used) as u32);
                return;
            }
            write(mailbox, &answer);
        }
    }

    fn write(mailbox: &Mailbox<ELEMENTS>, answer: &Answer) {
        // SAFETY: the period's interrupt is the answer slot's only writer.
        #[allow(unsafe_code)]
        unsafe {
            mailbox.answer.write(|a| *a = *answer);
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
