//! What every Cortex-M board of this firmware shares: an instruction counter from SysTick
//! under QEMU's `-icount`, the RAM the statics and the stack take, and the exit to the host.
//! Only on bare-metal targets.
//!
//! **Counting instructions.** With `-icount shift=S`, QEMU runs one guest instruction per
//! `2^S` ns of virtual time, and SysTick (clocked from the core) ticks at the board's clock
//! `HZ` in that virtual time. So instructions = ticks · 10⁹ / (`HZ` · 2^S). The counter keeps a
//! 64-bit count over SysTick's 24-bit wrap-arounds (its interrupt, a few instructions each, is
//! counted with the code it interrupts).
//!
//! [`SysTickCounter::restart`] restarts the count: writing SysTick's current value restarts its
//! tick grid at that instruction, so that a count taken from there on depends only on the
//! instructions run, never on when the region started (for instance after waiting for the
//! host for an unknown time).

use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::{SCB, SYST};
use cortex_m_rt::exception;
use cortex_m_semihosting::debug;

/// SysTick's reload value: its full 24 bits.
const RELOAD: u32 = 0x00ff_ffff;

/// SysTick wrap-arounds since the last start.
static WRAPS: AtomicU32 = AtomicU32::new(0);

#[exception]
fn SysTick() {
    WRAPS.fetch_add(1, Ordering::Relaxed);
}

/// Instructions executed, from SysTick clocked at `HZ` (Hz) under `-icount shift=SHIFT`.
/// Both are constants, so that the conversion from ticks divides by a constant: by a power of
/// two (a shift) on a board whose ratio reduces to one (the mps2-an386's, 5/8), which then
/// needs no 64-bit division routine.
pub struct SysTickCounter<const HZ: u64, const SHIFT: u32> {
    syst: SYST,
}

/// The greatest common divisor, at compile time.
const fn gcd(mut a: u64, mut b: u64) -> u64 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

impl<const HZ: u64, const SHIFT: u32> SysTickCounter<HZ, SHIFT> {
    /// Virtual nanoseconds per second and SysTick ticks per virtual nanosecond times 2^S,
    /// reduced: instructions = ticks · `NUMERATOR` / `DENOMINATOR`.
    const NUMERATOR: u64 = 1_000_000_000 / gcd(1_000_000_000, HZ << SHIFT);
    const DENOMINATOR: u64 = (HZ << SHIFT) / gcd(1_000_000_000, HZ << SHIFT);

    /// Starts SysTick on the core clock.
    pub fn start(mut syst: SYST) -> Self {
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(RELOAD);
        syst.clear_current();
        syst.enable_interrupt();
        syst.enable_counter();
        Self { syst }
    }

    /// Restarts the count at zero, on a tick grid that starts here.
    pub fn restart(&mut self) {
        cortex_m::interrupt::free(|_| {
            self.syst.clear_current();
            // The counter reads 0 until its next tick reloads it: wait for that (at most one
            // tick, always the same number of instructions after the write).
            while SYST::get_current() == 0 {}
            SCB::clear_pendst();
            WRAPS.store(0, Ordering::Relaxed);
        });
    }

    /// SysTick ticks since the start or the last restart.
    pub fn ticks(&self) -> u64 {
        cortex_m::interrupt::free(|_| {
            let mut current = SYST::get_current();
            let mut wraps = WRAPS.load(Ordering::Relaxed);
            // A wrap the handler has not counted yet (interrupts are masked here): count it,
            // and read the counter again so that the reading is after the wrap.
            if SCB::is_pendst_pending() {
                wraps += 1;
                current = SYST::get_current();
            }
            u64::from(wraps) * (u64::from(RELOAD) + 1) + u64::from(RELOAD - current)
        })
    }

    /// Instructions since the start or the last restart.
    pub fn instructions(&self) -> u64 {
        self.ticks() * Self::NUMERATOR / Self::DENOMINATOR
    }
}

impl<const HZ: u64, const SHIFT: u32> crate::sequence::Counter for SysTickCounter<HZ, SHIFT> {
    fn instructions(&mut self) -> u64 {
        SysTickCounter::instructions(self)
    }

    fn restart(&mut self) {
        SysTickCounter::restart(self);
    }
}

/// The value cortex-m-rt paints the stack with at reset (its `paint-stack` feature).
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
pub fn static_ram() -> usize {
    (&raw const _stack_end) as usize - (&raw const __sdata) as usize
}

/// Bytes of the stack ever used: from its top down to the lowest word that lost its paint.
#[allow(unsafe_code)]
pub fn stack_high_water() -> usize {
    let top = (&raw const _stack_start) as usize;
    let mut p = (&raw const _stack_end) as usize;
    // SAFETY: [_stack_end, _stack_start) is the stack region the linker script reserves;
    // every word of it is mapped RAM, and reading a word has no side effect.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    top - p
}

/// Ends the program: QEMU exits with status 0 if `ok`, else 1 (semihosting).
pub fn exit(ok: bool) -> ! {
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
