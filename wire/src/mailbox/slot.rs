//! The seqlock both directions of the mailbox use: one writer, readers that take a value only
//! if they saw it whole.

use core::cell::UnsafeCell;
use core::sync::atomic::{AtomicU32, Ordering, fence};

/// A value with one writer and readers that check it whole: a seqlock.
///
/// The writer makes the sequence number odd, writes the value and makes it even again, so an
/// even number that is the same before and after a read means the read saw one whole value.
/// The number starts at 0 and grows by 2 per write.
#[repr(C)]
pub struct Slot<T> {
    seq: AtomicU32,
    _pad: u32,
    value: UnsafeCell<T>,
}

// SAFETY: every access to `value` goes through the seqlock protocol: one writer (the side
// that owns the slot's direction) and readers that discard a read the writer overlapped.
#[allow(unsafe_code)]
unsafe impl<T: Send> Sync for Slot<T> {}

impl<T> Slot<T> {
    /// A slot holding `value`, sequence number 0.
    pub const fn new(value: T) -> Self {
        Self {
            seq: AtomicU32::new(0),
            _pad: 0,
            value: UnsafeCell::new(value),
        }
    }

    /// The sequence number: even when no write is under way, 2 × the writes so far.
    pub fn seq(&self) -> u32 {
        self.seq.load(Ordering::Acquire)
    }

    /// Writes the value in place with `fill`, then publishes it.
    ///
    /// # Safety
    /// The caller is the slot's only writer: no other write to this slot, from this side or
    /// the peer, may overlap this one.
    #[allow(unsafe_code)]
    pub unsafe fn write(&self, fill: impl FnOnce(&mut T)) {
        let s = self.seq.load(Ordering::Relaxed);
        self.seq.store(s.wrapping_add(1), Ordering::Relaxed);
        fence(Ordering::Release);
        // SAFETY: the caller is the only writer, and readers discard what they read while
        // the number is odd or changes under them.
        fill(unsafe { &mut *self.value.get() });
        self.seq.store(s.wrapping_add(2), Ordering::Release);
    }

    /// Reads the value in place with `read` if a write newer than `seen` (a sequence number
    /// from before) is complete; `Some((number, what read returned))` if the read saw one
    /// whole value, `None` if nothing new is there yet. `Err(number)` if a write overlapped
    /// the read: what `read` returned is then discarded.
    #[allow(unsafe_code)]
    pub fn read_new<R>(
        &self,
        seen: u32,
        read: impl FnOnce(&T) -> R,
    ) -> Result<Option<(u32, R)>, u32> {
        let before = self.seq.load(Ordering::Acquire);
        if before == seen || before % 2 == 1 {
            return Ok(None);
        }
        // SAFETY: a shared reference for the duration of `read`; a concurrent write would be
        // a broken protocol, which the second load detects, and the result is then dropped.
        let r = read(unsafe { &*self.value.get() });
        fence(Ordering::Acquire);
        let after = self.seq.load(Ordering::Relaxed);
        if after == before {
            Ok(Some((before, r)))
        } else {
            Err(after)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slot_reads_only_new_whole_values() {
        let slot = Slot::new(0u64);
        assert_eq!(slot.read_new(0, |v| *v), Ok(None));
        // SAFETY: this test is the only writer.
        #[allow(unsafe_code)]
        unsafe {
            slot.write(|v| *v = 7)
        };
        assert_eq!(slot.read_new(0, |v| *v), Ok(Some((2, 7))));
        assert_eq!(slot.read_new(2, |v| *v), Ok(None));
        // A write that overlaps the read is detected (a peer's write, as its sequence number
        // moving under the read).
        let torn = slot.read_new(0, |v| {
            slot.seq.fetch_add(2, Ordering::Relaxed);
            *v
        });
        assert_eq!(torn, Err(4));
        // A write under way reads as nothing new.
        slot.seq.store(5, Ordering::Relaxed);
        assert_eq!(slot.read_new(4, |v| *v), Ok(None));
    }
}
